"""Cost of the T3KR model calls and the plant's real-time factor (issue: model benchmark).

Run: python benchmarks/bench_model.py
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

import t3kr


def per_call_us(function, repeat: int) -> float:
    function()
    start = time.perf_counter()
    for _ in range(repeat):
        function()
    return (time.perf_counter() - start) / repeat * 1e6


def main() -> int:
    robot = t3kr.T3KR()
    pose = np.array([0.1, -0.05, -0.9, 0.05])
    q = robot.inverse_kinematics(pose)
    qd = np.array([1.0, -0.5, 0.3, 0.2])
    tau = np.array([30.0, -10.0, 5.0, 12.0])
    state = robot.assemble(q, qd)
    closed = robot.closed_loop
    tau_full = closed.actuated_torque(tau)

    plant = t3kr.T3KRPlant()
    plant.reset(q)
    hold = robot.G(q)

    rows = [
        ("inverse_kinematics", per_call_us(lambda: robot.inverse_kinematics(pose), 3000)),
        ("forward_kinematics (warm)", per_call_us(lambda: robot.forward_kinematics(q), 3000)),
        ("jacobian", per_call_us(lambda: robot.jacobian(q), 2000)),
        ("dynamics (M, C, G), computed", per_call_us(lambda: robot.reduced_dynamics(q, qd), 300)),
        ("dynamics (M, C, G), cached along a trajectory", per_call_us(lambda: robot.dynamics(q, qd), 3000)),
        ("forward_dynamics", per_call_us(lambda: robot.forward_dynamics(q, qd, tau), 1000)),
        (
            "pin.constraintDynamics (floor)",
            per_call_us(
                lambda: pin.constraintDynamics(
                    closed.model,
                    closed.data,
                    state.configuration,
                    state.velocity,
                    tau_full,
                    closed.constraint_models,
                    closed.constraint_datas,
                    closed.proximal,
                ),
                5000,
            ),
        ),
        ("plant assembly (projection)", per_call_us(lambda: plant.assembly.assemble(q, qd, pose), 3000)),
        ("plant.advance over 1 ms", per_call_us(lambda: plant.advance(hold, 1e-3), 3000)),
    ]
    codourey = t3kr.CodoureyModel()
    rows.append(("Codourey M(q) (CasADi)", per_call_us(lambda: codourey.M(q), 2000)))

    plant.reset(q)
    steps = 5000
    start = time.perf_counter()
    for _ in range(steps):
        plant.advance(hold, 1e-3)
    wall = time.perf_counter() - start
    print("| call | µs |")
    print("|---|---|")
    for name, value in rows:
        print(f"| {name} | {value:.1f} |")
    print(
        f"\nplant real-time factor at 1 ms steps: {steps * 1e-3 / wall:.1f}x "
        f"(closure residual after {steps} steps: {plant.closure_residual():.1e} m)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
