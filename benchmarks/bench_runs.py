"""Closed-loop runs against the floor of the plant design (issue: speed of runs).

The floor is what one Scenario 1 run cannot avoid: one RK4 step per control period, i.e.
N × 4 `pin.constraintDynamics` calls (N = 1,806 samples), with the constraint datas in a
`pin.StdVec_RigidConstraintData`. Each paper controller's full run on a fresh `Scenario`
(a new feedforward model, so its table is built inside the run) is timed in the same
process and given as a ratio to the floor. Times are the best of `--repeat` tries, in CPU
time of this process (the machine is shared: read the ratios, not the absolute times).

What depends on the geometry only (the single-state CasADi functions, the regressor of the
inverse dynamics along the reference) is built once per process and shared: a fresh run is
timed with those built ("warm", as every run of a campaign but each worker's first), and
once after `clear_shared_builds()` ("cold", the first run of a process).

A campaign sample builds the controllers' model under its own conditions and that model's
feedforward table for each feedforward controller (`Scenario.with_model_conditions`, then
`controller(name).reset(reference)`): its cost is the mean over `--samples` samples with
random group inertia errors, for the Pinocchio and the Codourey model.

Run: python benchmarks/bench_runs.py
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from floor import floor_function
from t3kr.control import feedforward_torque

from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Scenario
from t3kr.model.shared_builds import clear_shared_builds

FEEDFORWARD_CONTROLLERS = ("FF-RISE", "FF-ST-SMC")


def cpu_time(function) -> float:
    """CPU time of this process over one call of `function` [s]."""
    start = time.process_time()
    function()
    return time.process_time() - start


class Timer:
    """Times functions and the floor beside them: before each try, the floor is timed once more.

    The floor's time is the smallest of all its tries, so that a drift of the machine's load
    moves the floor and the functions alike.

    Args:
        floor: the floor's function.
    """

    def __init__(self, floor) -> None:
        self._floor = floor
        self.floor_times: list[float] = []

    @property
    def floor_time(self) -> float:
        """The floor's best CPU time so far [s]."""
        return min(self.floor_times)

    def best(self, function, repeat: int) -> float:
        """Smallest CPU time of this process over `repeat` calls of `function` [s]."""
        best = float("inf")
        for _ in range(repeat):
            self.floor_times.append(cpu_time(self._floor))
            best = min(best, cpu_time(function))
        return best


def sample_conditions(scenario: Scenario, count: int, ff_model: str) -> list:
    """`count` campaign-like conditions: the scenario's, with random group inertia errors in ±25%."""
    rng = np.random.default_rng(0)
    groups = ("actuator", "rear_arm", "forearm", "plate")
    return [
        dataclasses.replace(
            scenario.conditions,
            ff_model=ff_model,
            **{f"{group}_inertia_error": float(rng.uniform(-0.25, 0.25)) for group in groups},
        )
        for _ in range(count)
    ]


def sample_cost(scenario: Scenario, conditions: list) -> None:
    """What a campaign sample builds: the controllers' model under each conditions, and its feedforward tables."""
    reference = scenario.reference.joints
    for condition in conditions:
        derived = scenario.with_model_conditions(condition)
        for name in FEEDFORWARD_CONTROLLERS:
            derived.controller(name).reset(reference)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="tries per measurement (best is kept)")
    parser.add_argument("--samples", type=int, default=20, help="campaign samples per model-cost measurement")
    args = parser.parse_args(argv)

    scenario = Scenario(1)
    reference = scenario.reference.joints
    n_samples = reference.q.shape[0]
    floor = floor_function(scenario)
    timer = Timer(floor)
    best_of = timer.best

    rows, cold_rows = [], []
    for name in PAPER_CONTROLLERS:
        fresh = iter([Scenario(1) for _ in range(args.repeat + 1)])  # each try builds its own model and table
        clear_shared_builds()
        cold_rows.append((name, best_of(lambda fresh=fresh, name=name: next(fresh).run(name, seed=0), 1)))
        rows.append((name, best_of(lambda fresh=fresh, name=name: next(fresh).run(name, seed=0), args.repeat)))
    Scenario(1).run("IRC", engine="lockstep")  # loads the compiled lanes once (numba's cache)
    lane_rows = []
    for name in PAPER_CONTROLLERS:
        fresh = iter([Scenario(1) for _ in range(args.repeat)])
        run = lambda fresh=fresh, name=name: next(fresh).run(name, seed=0, engine="lockstep")  # noqa: E731
        lane_rows.append((name, best_of(run, args.repeat)))

    sample_rows = []
    for ff_model in ("pinocchio", "codourey"):
        conditions = sample_conditions(scenario, args.samples, ff_model)
        clear_shared_builds()
        cold = best_of(lambda conditions=conditions: sample_cost(scenario, conditions[:1]), 1)
        warm = best_of(lambda conditions=conditions: sample_cost(scenario, conditions), args.repeat) / len(conditions)
        sample_rows.append((ff_model, cold, warm))

    tries = iter([Scenario(1).model for _ in range(args.repeat + 1)])
    clear_shared_builds()
    cold_table_time = best_of(lambda: feedforward_torque(next(tries), reference), 1)
    table_time = best_of(lambda: feedforward_torque(next(tries), reference), args.repeat)

    q, qd = np.asarray(reference.q), np.asarray(reference.qd)
    along_time = best_of(lambda: scenario.model.dynamics_along(q, qd), args.repeat)

    def single_state():
        for k in range(0, n_samples, 20):
            scenario.model._cache.clear()
            scenario.model.dynamics(q[k], qd[k])

    single_time = best_of(single_state, args.repeat) / len(range(0, n_samples, 20))

    floor_time = timer.floor_time
    plant_run = scenario.run("IRC", seed=0)
    duration = float(plant_run.t[-1])
    step_ms = scenario.conditions.plant_step * 1e3
    print(f"Scenario 1: {n_samples} samples ({duration:.3f} s), plant step {step_ms:g} ms\n")
    print("| what | time [ms] | ratio to the floor |")
    print("|---|---|---|")
    print(f"| floor: {n_samples} × 4 constraintDynamics | {floor_time * 1e3:.1f} | 1.00 |")
    for (name, value), (_, cold) in zip(rows, cold_rows, strict=True):
        print(f"| {name} full run, fresh Scenario | {value * 1e3:.1f} | {value / floor_time:.2f} |")
        print(f"| {name} full run, fresh Scenario, cold process caches | {cold * 1e3:.1f} | {cold / floor_time:.2f} |")
    for name, value in lane_rows:
        what = f"{name} full run, fresh Scenario, lockstep (a lane of one)"
        print(f"| {what} | {value * 1e3:.1f} | {value / floor_time:.2f} |")
    for ff_model, cold, warm in sample_rows:
        what = f"campaign sample: {ff_model} model + {len(FEEDFORWARD_CONTROLLERS)} feedforward tables"
        print(f"| {what} | {warm * 1e3:.2f} | {warm / floor_time:.3f} |")
        print(f"| {what}, cold process caches | {cold * 1e3:.1f} | {cold / floor_time:.2f} |")
    table = f"feedforward table of a new model ({n_samples} samples)"
    print(f"| {table} | {table_time * 1e3:.1f} | {table_time / floor_time:.3f} |")
    cold = cold_table_time
    print(f"| feedforward table, cold process caches (regressor built) | {cold * 1e3:.1f} | {cold / floor_time:.2f} |")
    print(f"| dynamics_along: M, C, G at {n_samples} states | {along_time * 1e3:.1f} | {along_time / floor_time:.2f} |")
    print(
        f"\nreduced dynamics per state: {table_time / n_samples * 1e6:.1f} µs in the feedforward table, "
        f"{along_time / n_samples * 1e6:.1f} µs for (M, C, G) along the trajectory, "
        f"{single_time * 1e6:.0f} µs for one state alone (`dynamics`)"
    )
    irc = dict(rows)["IRC"]
    print(f"closed-loop real-time factor, IRC run (CPU): {duration / irc:.1f}x; floor {duration / floor_time:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
