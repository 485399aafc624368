"""Cost of the T3KR model calls and the plant's real-time factor (issue: model benchmark).

Times are the best of 3 batches, in CPU time of this process (the machine is shared);
the real-time factor is given in wall and CPU time.

Run: python benchmarks/bench_model.py
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

import t3kr


def per_call_us(function, repeat: int) -> float:
    function()
    best = float("inf")
    for _ in range(3):
        start = time.process_time()
        for _ in range(repeat):
            function()
        best = min(best, time.process_time() - start)
    return best / repeat * 1e6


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

    def floor():
        pin.constraintDynamics(
            closed.model, closed.data, state.configuration, state.velocity, tau_full,
            closed.constraint_models, closed.constraint_datas, closed.proximal,
        )  # fmt: skip

    def new_state():  # the memo emptied: the single-state path itself
        robot._cache.clear()
        robot.dynamics(q, qd)

    def reference():
        robot.reduced_dynamics(q, qd)

    codourey = t3kr.CodoureyModel()
    rows = [
        ("inverse_kinematics", per_call_us(lambda: robot.inverse_kinematics(pose), 2000)),
        ("forward_kinematics (warm)", per_call_us(lambda: robot.forward_kinematics(q), 2000)),
        ("jacobian", per_call_us(lambda: robot.jacobian(q), 1000)),
        ("reduced_dynamics (M, C, G), the Pinocchio reference", per_call_us(reference, 200)),
        ("dynamics (M, C, G) at one new state", per_call_us(new_state, 2000)),
        ("dynamics (M, C, G), memoised state", per_call_us(lambda: robot.dynamics(q, qd), 2000)),
        ("forward_dynamics", per_call_us(lambda: robot.forward_dynamics(q, qd, tau), 500)),
        ("pin.constraintDynamics (floor)", per_call_us(floor, 3000)),
        ("plant projection (assembly)", per_call_us(lambda: plant.assembly.assemble(q, qd, pose), 2000)),
        ("plant.advance over one 1 ms control period", per_call_us(lambda: plant.advance(hold, 1e-3), 2000)),
        ("Codourey M(q) (CasADi)", per_call_us(lambda: codourey.M(q), 1000)),
    ]

    plant.reset(q)
    steps = 2000
    wall, cpu = [], []
    for _ in range(3):
        start, start_cpu = time.perf_counter(), time.process_time()
        for _ in range(steps):
            plant.advance(hold, 1e-3)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)

    floor_us = dict(rows)["pin.constraintDynamics (floor)"]
    print("| call | µs | × floor |")
    print("|---|---|---|")
    for name, value in rows:
        print(f"| {name} | {value:.1f} | {value / floor_us:.1f} |")
    print(
        f"\nplant real-time factor at 1 ms steps: {steps * 1e-3 / min(wall):.1f}x wall, "
        f"{steps * 1e-3 / min(cpu):.1f}x CPU (closure residual after {3 * steps} steps: "
        f"{plant.closure_residual():.1e} m)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
