"""The MuJoCo plant beside the Pinocchio plant: real-time factor, closure error, accuracy.

Both plants replay the same open-loop torque history (0.2 s at 1 kHz, the robot moves by
~0.1 rad) and, for speed, IRC's Scenario 1 in closed loop. Accuracy is the largest joint
difference from the Pinocchio plant at 0.05 ms steps (converged: 0.5 ms and 0.1 ms agree
to 5e-13 rad). Times are CPU time of this process, best of 3 (the machine is shared); each
is also given as a ratio to a floor measured here, one `pin.constraintDynamics` call.

Run: python benchmarks/bench_mujoco.py
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from floor import best_of

import t3kr
from t3kr.experiments.scenarios import Conditions, Scenario
from t3kr.mujoco import MujocoPlant


def replay(plant, q0: np.ndarray, torques: np.ndarray) -> tuple[np.ndarray, float]:
    plant.reset(q0)
    trajectory, worst = [plant.q], 0.0
    for tau in torques:
        plant.advance(tau, 1e-3)
        trajectory.append(plant.q)
        worst = max(worst, plant.closure_residual())
    return np.array(trajectory), worst


def main() -> int:
    robot = t3kr.T3KR()
    q0 = robot.inverse_kinematics([0.05, -0.03, -0.9, 0.1])
    t = np.arange(200) * 1e-3
    torques = robot.G(q0) + np.outer(np.sin(2 * np.pi * 5 * t), [20.0, -15.0, 10.0, -5.0])
    torques += np.outer(np.cos(2 * np.pi * 3 * t), [5.0, 8.0, -6.0, 4.0])
    reference, _ = replay(t3kr.T3KRPlant(step=5e-5), q0, torques)

    closed = robot.closed_loop
    state = robot.assemble(q0, np.array([1.0, -0.5, 0.3, 0.2]))
    tau_full = closed.actuated_torque(torques[0])

    def floor_batch():
        for _ in range(1000):
            pin.constraintDynamics(
                closed.model, closed.data, state.configuration, state.velocity, tau_full,
                closed.constraint_models, closed.constraint_datas, closed.proximal,
            )  # fmt: skip

    floor_us = best_of(floor_batch, 3) / 1000 * 1e6
    plants = [
        ("Pinocchio, RK4 1 ms + projection", lambda: t3kr.T3KRPlant(step=1e-3)),
        ("Pinocchio, RK4 0.5 ms + projection (scenarios)", lambda: t3kr.T3KRPlant(step=5e-4)),
        ("MuJoCo, RK4 1 ms, timeconst 2 ms", lambda: MujocoPlant(step=1e-3, solref=(2e-3, 1.0))),
        ("MuJoCo, RK4 0.5 ms, timeconst 1 ms", lambda: MujocoPlant(step=5e-4, solref=(1e-3, 1.0))),
        ("MuJoCo, RK4 0.2 ms, timeconst 0.4 ms (default)", lambda: MujocoPlant()),
        ("MuJoCo, RK4 0.1 ms, timeconst 0.2 ms", lambda: MujocoPlant(step=1e-4, solref=(2e-4, 1.0))),
        (
            "MuJoCo, implicitfast 0.1 ms, timeconst 0.2 ms",
            lambda: MujocoPlant(step=1e-4, solref=(2e-4, 1.0), integrator="implicitfast"),
        ),
    ]
    print(f"floor: one pin.constraintDynamics call = {floor_us:.1f} µs (CPU)")
    print(
        "| plant | max |Δq| over 0.2 s [rad] | max closure gap [m] | µs per 1 ms period | × floor | real-time factor |"
    )
    print("|---|---|---|---|---|---|")
    for label, make in plants:
        plant = make()
        trajectory, closure = replay(plant, q0, torques)
        error = np.abs(trajectory - reference).max()
        plant.reset(q0)

        def advance_batch(plant=plant):
            plant.reset(q0)
            for tau in torques:
                plant.advance(tau, 1e-3)

        period_us = best_of(advance_batch, 3) / len(torques) * 1e6
        print(
            f"| {label} | {error:.1e} | {closure:.1e} | {period_us:.0f} | {period_us / floor_us:.1f} "
            f"| {1e3 / period_us:.1f} |"
        )

    print("\nIRC, Scenario 1 (1.8 s, 1 kHz), whole closed loop, CPU time, best of 3:")
    print("| plant | RMSE_x [mm] | run time [s] | × floor per period |")
    print("|---|---|---|---|")
    for engine in ("pinocchio", "mujoco"):
        scenario = Scenario(1, Conditions(plant=engine))
        runs = []
        seconds = best_of(lambda scenario=scenario, runs=runs: runs.append(scenario.run("IRC", seed=0)), 3)
        per_period = seconds / len(runs[0].t) * 1e6 / floor_us
        print(f"| {engine} | {runs[0].indices().rmse_x_mm:.6f} | {seconds:.2f} | {per_period:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
