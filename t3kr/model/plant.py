"""The ground-truth plant of the T3KR: the closed-loop engine's plant with its accelerators.

`T3KRPlant` is a `t3kr.engine.plant.ClosedLoopPlant` on the T3KR's tree (integration
scheme: RK4 of `constraintDynamics`, projection onto the closures every
`projection_interval` steps). What is the T3KR's here is only what the engine is given:
the closed-form projection (`ClosedFormAssembly`: Newton on the four closures for the
pose, every passive joint and rate in closed form), the TCP's virtual x, y, z, ψ joints
as the plate's pose and the place of the plate wrench, the elbows as the passive joints
with friction, and the parameters' payload.

Derivation: docs/theory.md#integration-of-the-closed-loop-plant
"""

from __future__ import annotations

from typing import cast

import numpy as np

from t3kr.engine.friction import JointFriction
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.errors import ParameterError
from t3kr.model.assembly import Assembly, ClosedFormAssembly
from t3kr.model.build import build_closed_loop_model
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import RobotParameters

ELBOW_JOINTS = tuple(f"elbow_{i}_{side}" for side in "ab" for i in range(1, 5))
"""The forearms' universal joints: the T3KR's real passive joints (the others are virtual)."""


class T3KRPlant(ClosedLoopPlant):
    """Simulated T3KR: the ground truth that controllers are run against.

    Args:
        params: robot parameters (defaults if None). Any payload in them is the payload
            at reset; `set_payload` changes it during a run.
        step: integration step [s]; `advance(tau, duration)` takes
            ceil(duration / step) RK4 steps.
        projection_interval: RK4 steps between two projections onto the closed
            mechanism (1 projects after every step). Between projections the closure
            residual grows by round-off only (the acceleration-level constraint holds
            at every stage), so the default of 10 keeps it far below 1e-10 m.
        friction: joint friction (`JointFriction`), evaluated at every RK4 stage from the
            stage's rates; None or all-zero for the frictionless robot.

    Attributes:
        params: the parameters.
        closed_loop: the plant's `ClosedLoopRobot` (the same as `robot`).
        kinematics: the T3KR's kinematics.
        assembly: its closed-form `Assembly`.
    """

    def __init__(
        self,
        params: RobotParameters | None = None,
        step: float = 1e-3,
        projection_interval: int = 10,
        friction: JointFriction | None = None,
    ) -> None:
        params = params or RobotParameters()
        if not params.inertias.is_exact:
            raise ParameterError(
                "the plant is the robot itself: its inertia_scale must be 1 and its group inertia errors 0, got "
                f"{params.inertias} (use them for controller models only)"
            )
        robot = build_closed_loop_model(params.with_payload(0.0))
        super().__init__(
            robot,
            step,
            projection_interval,
            friction=friction,
            friction_joints=ELBOW_JOINTS,
            payload_mass=params.inertias.payload_mass,
            copy_robot=False,  # built for this plant alone
        )
        self.params = params
        self.closed_loop = self.robot
        closed_form = cast(ClosedFormAssembly, self.robot.assembler)  # what build_closed_loop_model plugs in
        self.kinematics: Kinematics = closed_form.kinematics
        self.assembly: Assembly = closed_form.closed_form

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None, guess: np.ndarray | None = None) -> None:
        """Place the robot at joint angles q [rad] with rates q̇ [rad/s] (zero if None), shapes (4,).

        The working assembly mode is taken (forward kinematics from the central pose) unless
        `guess`, a tree configuration of shape (nq,), gives another; the payload is set
        back to the parameters' one.

        Raises:
            ParameterError: q or q̇ is not 4 finite values.
            WorkspaceError, SingularityError: q is not a regular assembly.
        """
        super().reset(q, qd, guess)
