"""Fair retuning: the same automatic search, with the same budget, for every controller.

Table 2's gains were tuned by hand on the authors' model; ours differs (geometry, noise,
sampling). Starting from Table 2, each controller's gains get a coordinate search in
log scale: try each gain ×f and ×1/f, keep the best, sweep again; when a sweep brings
nothing, f ← √f. Objective: RMSE_x of Scenario 1, noise seed 0, at the default
conditions; a diverged run scores +∞. Every controller gets exactly `--budget` runs.
The tuned gains are then evaluated on both scenarios with other seeds (1, 2).

IRC with the algebraic estimator of F ("IRC-alg", window 5 samples) is tuned the same
way, starting from Table 2 with its own α (0.6, from studies/alpha_scan.py: Table 2's
1.6 is too large for the estimator's delay, DESIGN §3).

Run: python studies/tune_gains.py [--budget 30] [--out studies/tuned_gains.json]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from tqdm import tqdm

from t3kr.errors import DivergenceError
from t3kr.experiments.gain_search import coordinate_search, gains_dict
from t3kr.experiments.scenarios import Scenario

CONTROLLERS = ("IRC", "FF-RISE", "FF-ST-SMC", "IRC-alg")


def score(scenario: Scenario, name: str, gains, seed: int = 0) -> float:
    """RMSE_x [mm] of one run with a gain dataclass, +∞ if it diverges."""
    try:
        return scenario.run(name, seed=seed, gains=gains).indices().rmse_x_mm
    except DivergenceError:
        return math.inf


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=30, help="runs per controller (default 30)")
    parser.add_argument("--out", type=Path, default=None, help="write the tuned gains as JSON here")
    args = parser.parse_args(argv)

    train = Scenario(1)
    tuned = {}
    with tqdm(total=args.budget * len(CONTROLLERS), desc="tuning runs") as bar:
        for name in CONTROLLERS:
            start = train.controller(name).gains
            result = coordinate_search(
                lambda gains, name=name: score(train, name, gains),
                start,
                args.budget,
                on_evaluation=lambda: bar.update(1),
            )
            tuned[name] = {
                "table2": gains_dict(start),
                "tuned": gains_dict(result.gains),
                "train_rmse_x_mm": result.score,
                "runs": result.evaluations,
            }

    print(
        "| controller | gain set | "
        + " | ".join(["S1 RMSE_x [mm]", "S1 RMSE_J [deg]", "S2 RMSE_x [mm]", "S2 RMSE_J [deg]"])
        + " | gains |"
    )
    print("|---|---|---|---|---|---|---|")
    scenarios = {1: train, 2: Scenario(2)}
    for name, entry in tuned.items():
        for label in ("table2", "tuned"):
            cells = []
            for scenario in scenarios.values():
                values = []
                for seed in (1, 2):
                    try:
                        indices = scenario.run(name, seed=seed, **entry[label]).indices()
                        values.append((indices.rmse_x_mm, indices.rmse_j_deg))
                    except DivergenceError:
                        values.append((math.inf, math.inf))
                mean = np.mean(values, axis=0)
                cells += [f"{mean[0]:.4f}", f"{mean[1]:.5f}"] if np.all(np.isfinite(mean)) else ["diverged", ""]
            text = ", ".join(f"{key}={value:.4g}" for key, value in entry[label].items())
            print(f"| {name} | {'Table 2' if label == 'table2' else 'tuned'} | {' | '.join(cells)} | {text} |")
    if args.out is not None:
        args.out.write_text(json.dumps(tuned, indent=2))
        print(f"\ntuned gains written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
