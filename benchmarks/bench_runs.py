"""Closed-loop runs against the floor of the plant design (issue: speed of runs).

The floor is what one Scenario 1 run cannot avoid: one RK4 step per control period, i.e.
N × 4 `pin.constraintDynamics` calls (N = 1,806 samples), with the constraint datas in a
`pin.StdVec_RigidConstraintData`. Each paper controller's full run on a fresh `Scenario`
(a new feedforward model, so its table is built inside the run) is timed in the same
process and given as a ratio to the floor. Times are the best of `--repeat` tries, in CPU
time of this process (the machine is shared: read the ratios, not the absolute times).

Run: python benchmarks/bench_runs.py
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin
from t3kr.control import feedforward_torque

from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Scenario


def best_of(function, repeat: int) -> float:
    """Smallest CPU time of this process over `repeat` calls of `function` [s]."""
    best = float("inf")
    for _ in range(repeat):
        start = time.process_time()
        function()
        best = min(best, time.process_time() - start)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="tries per measurement (best is kept)")
    args = parser.parse_args(argv)

    scenario = Scenario(1)
    reference = scenario.reference.joints
    n_samples = reference.q.shape[0]
    robot = scenario.robot
    closed = robot.closed_loop
    states = [robot.assemble(q, qd) for q, qd in zip(reference.q[::50], reference.qd[::50], strict=True)]
    configurations = [states[k // 50].configuration for k in range(n_samples)]
    velocities = [states[k // 50].velocity for k in range(n_samples)]
    tau_full = closed.actuated_torque(np.array([30.0, -10.0, 5.0, 12.0]))
    constraints = closed.constraints
    model, data, cmodels, cdatas, prox = (
        closed.model, constraints.data, constraints.constraint_models, constraints.constraint_datas,
        constraints.proximal,
    )  # fmt: skip
    dynamics = pin.constraintDynamics

    def floor():
        for q, v in zip(configurations, velocities, strict=True):
            for _ in range(4):
                dynamics(model, data, q, v, tau_full, cmodels, cdatas, prox)

    floor_time = best_of(floor, args.repeat)

    rows = []
    for name in PAPER_CONTROLLERS:
        fresh = iter([Scenario(1) for _ in range(args.repeat)])  # each try builds its own table
        rows.append((name, best_of(lambda fresh=fresh, name=name: next(fresh).run(name, seed=0), args.repeat)))

    models = [Scenario(1).model for _ in range(args.repeat)]
    tries = iter(models)
    table_time = best_of(lambda: feedforward_torque(next(tries), reference), args.repeat)

    q, qd = np.asarray(reference.q), np.asarray(reference.qd)
    along_time = best_of(lambda: scenario.model.dynamics_along(q, qd), args.repeat)

    def single_state():
        for k in range(0, n_samples, 20):
            scenario.model._cache.clear()
            scenario.model.dynamics(q[k], qd[k])

    single_time = best_of(single_state, args.repeat) / len(range(0, n_samples, 20))

    floor_time = min(floor_time, best_of(floor, args.repeat))  # again: the load of the machine drifts
    plant_run = scenario.run("IRC", seed=0)
    duration = float(plant_run.t[-1])
    step_ms = scenario.conditions.plant_step * 1e3
    print(f"Scenario 1: {n_samples} samples ({duration:.3f} s), plant step {step_ms:g} ms\n")
    print("| what | time [ms] | ratio to the floor |")
    print("|---|---|---|")
    print(f"| floor: {n_samples} × 4 constraintDynamics | {floor_time * 1e3:.1f} | 1.00 |")
    for name, value in rows:
        print(f"| {name} full run, fresh Scenario | {value * 1e3:.1f} | {value / floor_time:.2f} |")
    print(f"| feedforward table ({n_samples} samples) | {table_time * 1e3:.1f} | {table_time / floor_time:.2f} |")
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
