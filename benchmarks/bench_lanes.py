"""The lockstep engine against the floor: lane cost at B = 1 … 1,000, and the 999-run campaign.

In one process: the floor of one Scenario 1 run (N × 4 `pin.constraintDynamics`, see
`floor.py`), then for each paper controller the CPU time per run of B runs in lanes
(`run_lanes` of B prepared runs with noise seeds 0 … B − 1, everything from the controllers'
reset to the `Run`s), as a ratio to the floor; and the CPU time per run of the single engine
on the same runs. Then the issue's 999-run campaign (`bench_campaign.py`'s spec: Scenario 1,
the paper's three controllers, per-group inertia errors and noise varied) on 2 local workers
with the lockstep engine: its wall time, and, unless `--skip-single`, the single engine's on
the same spec and the largest relative difference of their `runs.parquet` indices.

Usage: python benchmarks/bench_lanes.py [--lanes 1 10 100 1000] [--repeat 2] [--skip-campaign]
       [--skip-single] [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from floor import best_of, floor_function

from t3kr.experiments.lockstep import run_lanes
from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Scenario

INDICES = ("rmse_x_mm", "rmse_j_deg", "peak_torque_nm", "rms_torque_nm", "torque_noise_nm", "max_landing_error_mm")


def lane_cost(task, controller: str, lanes: int, repeat: int) -> float:
    """CPU time per run [s] of `lanes` runs of `controller` in lockstep (best of `repeat`)."""

    def batch() -> None:
        outcomes = run_lanes([task.prepare(controller, seed=seed) for seed in range(lanes)])
        if any(isinstance(outcome, Exception) for outcome in outcomes):
            raise RuntimeError(f"{controller}: a lane diverged")

    return best_of(batch, repeat) / lanes


def single_cost(task, controller: str, runs: int, repeat: int) -> float:
    """CPU time per run [s] of the single engine on the same runs."""
    return best_of(lambda: [task.prepare(controller, seed=seed).simulate() for seed in range(runs)], repeat) / runs


def campaign(out: Path, engine: str) -> tuple[float, object]:
    """Wall time [s] of the 999-run campaign on 2 workers, and its table."""
    from bench_campaign import SPEC

    from t3kr.experiments.campaign import CampaignSpec, run_campaign

    spec = CampaignSpec.from_dict(SPEC)
    start = time.perf_counter()
    result = run_campaign(spec, out, workers=2, engine=engine)
    return time.perf_counter() - start, result.table


def largest_difference(first, second) -> float:
    """Largest relative difference of the index columns of two campaign tables, row by row."""

    def rows(table):
        data = table.to_pydict()
        keys = list(zip(data["sample"], data["controller"], strict=True))
        return {key: [data[name][i] for name in INDICES] for i, key in enumerate(keys)}

    a, b = rows(first), rows(second)
    if a.keys() != b.keys():
        return float("inf")
    worst = 0.0
    for key, values in a.items():
        x, y = np.array(values, dtype=float), np.array(b[key], dtype=float)
        same_nan = np.isnan(x) & np.isnan(y)
        scale = np.maximum(np.abs(x), 1e-300)
        worst = max(worst, float(np.max(np.where(same_nan, 0.0, np.abs(x - y) / scale))))
    return worst


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lanes", type=int, nargs="+", default=[1, 10, 100, 1000], help="batch sizes B")
    parser.add_argument("--repeat", type=int, default=2, help="tries per measurement (best is kept)")
    parser.add_argument("--single-runs", type=int, default=5, help="runs of the single engine per controller")
    parser.add_argument("--skip-campaign", action="store_true", help="no 999-run campaign")
    parser.add_argument("--skip-single", action="store_true", help="the campaign with the lockstep engine only")
    parser.add_argument("--out", help="folder for the campaigns (default: a temporary one)")
    args = parser.parse_args(argv)

    scenario = Scenario(1)
    task = scenario.task()
    floor = floor_function(scenario)
    run_lanes([task.prepare("IRC")])  # loads the compiled lanes once (numba's cache), as any first call does
    floor_time = best_of(floor, 3)
    rows = []
    for controller in PAPER_CONTROLLERS:
        single = single_cost(task, controller, args.single_runs, args.repeat)
        costs = [lane_cost(task, controller, lanes, args.repeat) for lanes in args.lanes]
        rows.append((controller, single, costs))
    floor_time = min(floor_time, best_of(floor, 3))  # again: the load drifts
    print(f"floor: {floor_time * 1e3:.1f} ms CPU ({task.reference.q.shape[0]} × 4 constraintDynamics)\n")
    print("| controller | single engine | " + " | ".join(f"B = {lanes}" for lanes in args.lanes) + " |")
    print("|---|---|" + "---|" * len(args.lanes))
    for controller, single, costs in rows:
        cells = " | ".join(f"{cost / floor_time:.3f}" for cost in costs)
        print(f"| {controller} | {single / floor_time:.2f} | {cells} |")
    print("\n(CPU time per run as a ratio to the floor)")

    if not args.skip_campaign:
        with tempfile.TemporaryDirectory() as temporary:
            base = Path(args.out or temporary)
            lockstep_s, lockstep_table = campaign(base / "lockstep", "lockstep")
            print(f"\n999-run campaign, 2 workers, lockstep engine: {lockstep_s:.1f} s wall")
            if not args.skip_single:
                single_s, single_table = campaign(base / "single", "single")
                print(f"999-run campaign, 2 workers, single engine: {single_s:.1f} s wall")
                difference = largest_difference(lockstep_table, single_table)
                print(f"largest relative difference of the indices: {difference:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
