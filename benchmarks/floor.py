"""The floor of one Scenario 1 run, shared by the benchmarks that give their times as ratios to it.

The floor is what one run cannot avoid with the exact plant: one RK4 step per control period,
i.e. N × 4 `pin.constraintDynamics` calls (N = 1,806 samples), the constraint datas in a
`pin.StdVec_RigidConstraintData`, on states along the reference. Times are CPU times of this
process, the best of `repeat` tries (the machine is shared: read the ratios).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from t3kr.experiments.scenarios import Scenario


def best_of(function: Callable[[], object], repeat: int) -> float:
    """Smallest CPU time of this process over `repeat` calls of `function` [s]."""
    best = float("inf")
    for _ in range(repeat):
        start = time.process_time()
        function()
        best = min(best, time.process_time() - start)
    return best


def floor_function(scenario: Scenario | None = None) -> Callable[[], None]:
    """One run's floor as a function: N × 4 `constraintDynamics` along Scenario 1's reference."""
    scenario = scenario or Scenario(1)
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

    def floor() -> None:
        for q, v in zip(configurations, velocities, strict=True):
            for _ in range(4):
                dynamics(model, data, q, v, tau_full, cmodels, cdatas, prox)

    return floor
