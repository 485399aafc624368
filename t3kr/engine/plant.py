"""The plant of any closed-loop robot: its tree under the closures, integrated in time.

The state is the full tree (q, v). Each step of length h is one RK4 step
(`t3kr.engine.integration.rk4_step`) of v̇ = constraintDynamics(q, v, τ) with the actuator
efforts held; every `projection_interval` steps the robot's `Assembler` projects the state
back onto the closed mechanism (actuated positions and rates kept, passive joints re-solved
from the integrated ones, v = S q̇_a), so the closure residual stays at round-off for any run
length. Every robot gets joint friction (`JointFriction`, evaluated at every RK4 stage), an
external wrench on the end frame, and payload changes during a run.

Derivation: docs/theory.md#integration-of-the-closed-loop-plant
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from t3kr import checks
from t3kr.engine.constraints import Acceleration
from t3kr.engine.friction import JointFriction
from t3kr.engine.integration import rk4_step
from t3kr.engine.robot import POSE_ROWS, ClosedLoopRobot
from t3kr.engine.state import PlantState
from t3kr.errors import DivergenceError, ParameterError, T3KRError


class ClosedLoopPlant(PlantState):
    """A simulated closed-loop robot (satisfies `t3kr.engine.Plant` and `AcceptsWrench`).

    Args:
        robot: the robot; the plant works on `robot.copy()` (a payload changes the copy only).
        step: RK4 step [s]; `advance(tau, duration)` takes ceil(duration / step) steps.
        projection_interval: RK4 steps between two projections onto the closures (>= 1).
        payload_frame: the frame a payload sits on (the robot's end frame if None).
        friction: joint friction, evaluated at every RK4 stage from the stage's rates;
            None or all-zero for the frictionless robot.
        friction_joints: the passive joints with viscous friction (all passive joints if
            None; a tree's virtual joints have none).
        payload_mass: mass [kg] at the payload frame after each `reset`.
        copy_robot: False to work on `robot` itself (a caller that built it for this plant).

    Attributes:
        n_actuators: n_a.
        robot: the plant's robot.
        friction: the friction, None if frictionless.
    """

    def __init__(
        self,
        robot: ClosedLoopRobot,
        step: float = 1e-3,
        projection_interval: int = 10,
        payload_frame: str | None = None,
        *,
        friction: JointFriction | None = None,
        friction_joints: Sequence[str] | None = None,
        payload_mass: float = 0.0,
        copy_robot: bool = True,
    ) -> None:
        super().__init__(robot.n_actuated, step, payload_mass)
        self.projection_interval = checks.integer("projection_interval", projection_interval, low=1)
        self.robot = robot.copy() if copy_robot else robot
        model = self.robot.model
        frame_name = payload_frame or robot.end_frame
        if not model.existFrame(frame_name):
            raise ParameterError(f"{robot.source}: no frame {frame_name!r} to carry a payload")
        self.payload_frame = frame_name
        frame = model.frames[model.getFrameId(frame_name)]
        self._payload_joint, self._payload_point = frame.parentJoint, frame.placement.translation.copy()
        self._bare_inertia = model.inertias[frame.parentJoint].copy()
        self._end_frame = model.getFrameId(robot.end_frame)
        self._actuated = self.robot.actuated
        self._pose_index = self.robot.pose_index
        self._tau_full = np.zeros(model.nv)
        self._held = self.robot.constraints.acceleration_reading(self._tau_full)
        self._velocity = np.zeros(model.nv)
        self._since_projection = 0
        self._wrench = np.zeros(4)
        self.friction = None if friction is None or friction.is_zero else friction
        if friction_joints is None:
            self._friction_index = self.robot.passive
        else:
            self._friction_index = self.robot.joint_indices(friction_joints, "friction joint(s)")

    @property
    def model(self) -> pin.Model:
        """The plant's `pin.Model` (with its payload)."""
        return self.robot.model

    # --- state ---------------------------------------------------------------------

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None, guess: np.ndarray | None = None) -> None:
        """Place the robot at actuated positions q with rates q̇ (zero if None), shapes (n_a,).

        Everything else is cleared: the payload is set back to the `payload_mass` given at
        construction, the plate wrench to zero, the last torque (`friction_power`) to zero,
        so that what follows a reset does not depend on what came before it.

        Args:
            q: actuated positions [rad or m].
            qd: actuated rates [rad/s or m/s].
            guess: a full configuration, shape (nq,), whose assembly mode is taken (the
                robot's reference mode if None: its assembled neutral configuration, or
                the working mode of a closed-form assembler).

        Raises:
            ParameterError: q or q̇ is not n_a finite values.
            WorkspaceError, SingularityError: q cannot be assembled.
        """
        q, qd = self._reset_values(q, qd)
        self._configuration, self._velocity = self.robot.assembler.assemble(q, qd, guess)
        self._since_projection = 0
        self._tau_full[:] = 0.0  # in place: `_held` reads it
        self._wrench = np.zeros(4)
        self._restore_payload()

    @property
    def configuration(self) -> np.ndarray:
        """Joint positions of the whole tree, shape (nq,) (a copy)."""
        return self._require_state().copy()

    @property
    def velocity(self) -> np.ndarray:
        """Joint velocities of the whole tree, shape (nv,) (a copy)."""
        self._require_state()
        return self._velocity.copy()

    @property
    def pose(self) -> np.ndarray:
        """End frame X = [x, y, z, ψ] [m, rad], ψ its rotation about the world z-axis, shape (4,)."""
        if self._pose_index is not None:
            return self._require_state()[self._pose_index]
        return self.robot.frame_pose(self._require_state())

    @property
    def pose_rate(self) -> np.ndarray:
        """Ẋ = [ẋ, ẏ, ż, ω_z] of the end frame [m/s, rad/s], shape (4,)."""
        configuration = self._require_state()
        if self._pose_index is not None:
            return self._velocity[self._pose_index]
        model, data = self.model, self.robot.data
        pin.forwardKinematics(model, data, configuration, self._velocity)
        pin.updateFramePlacements(model, data)
        twist = pin.getFrameVelocity(model, data, self._end_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.array([*twist.linear, twist.angular[2]])

    def _apply_payload(self, mass: float) -> None:
        point = pin.Inertia(mass, self._payload_point, np.zeros((3, 3)))
        self.model.inertias[self._payload_joint] = self._bare_inertia + point

    # --- external wrench and friction -----------------------------------------------

    @property
    def plate_wrench(self) -> np.ndarray:
        """External wrench on the end frame: force [N] (x, y, z) and torque about z [N·m]."""
        return self._wrench.copy()

    def set_plate_wrench(self, wrench: np.ndarray) -> None:
        """Apply an external wrench at the end frame's origin, held until changed.

        Args:
            wrench: (F_x, F_y, F_z) [N] in the base frame and the torque about z [N·m],
                shape (4,); its generalised force is J_Xᵀ w, J_X the x, y, z, ω_z rows of
                the end frame's Jacobian at each RK4 stage (w itself on the pose joints of
                a robot that has them).

        Raises:
            ParameterError: not 4 finite values.
        """
        self._wrench = checks.vector("plate wrench", wrench, 4, unit="N, N, N, N·m").copy()
        if self._pose_index is not None:
            self._tau_full[self._pose_index] = self._wrench

    def _wrench_force(self, q: np.ndarray) -> np.ndarray:
        return self.robot.tree_frame_jacobian(q)[POSE_ROWS].T @ self._wrench

    def friction_power(self) -> float:
        """Power dissipated by friction at the current state under the last torque [W], >= 0."""
        if self.friction is None:
            return 0.0
        self._require_state()
        qd, passive = self._velocity[self._actuated], self._velocity[self._friction_index]
        tau = self._tau_full[self._actuated]
        return float(self.friction.actuated_torque(qd, tau) @ qd + self.friction.passive_torque(passive) @ passive)

    # --- dynamics ------------------------------------------------------------------

    def _acceleration(self, tau: np.ndarray) -> Acceleration:
        """a(q, v) of the tree under efforts τ (shape (n_a,)), the wrench and friction."""
        self._tau_full[self._actuated] = tau
        friction, base = self.friction, self._tau_full
        by_jacobian = self._pose_index is None and bool(self._wrench.any())
        if friction is None and not by_jacobian:
            return self._held  # reads `_tau_full`, so it is built once
        stage = base.copy()
        constrained = self.robot.constraints.acceleration_reading(stage)
        actuated, passive = self._actuated, self._friction_index
        source = stage if by_jacobian else base

        def acceleration(q: np.ndarray, v: np.ndarray) -> np.ndarray:
            if by_jacobian:
                np.add(base, self._wrench_force(q), out=stage)
            if friction is not None:  # re-evaluated at every RK4 stage from its rates
                stage[actuated] = source[actuated] - friction.actuated_torque(v[actuated], tau)
                stage[passive] = source[passive] - friction.passive_torque(v[passive])
            return constrained(q, v)

        return acceleration

    def acceleration(self, tau: np.ndarray) -> np.ndarray:
        """Actuated accelerations q̈_a [rad/s² or m/s²], shape (n_a,), at the current state under τ."""
        configuration = self._require_state()
        tau = np.asarray(tau, dtype=float)
        return self._acceleration(tau)(configuration, self._velocity)[self._actuated]

    def advance(self, tau: np.ndarray, duration: float) -> None:
        """Integrate for `duration` [s] with actuator efforts τ, shape (n_a,), held.

        Raises:
            ParameterError: `duration` is not a finite time > 0.
            DivergenceError: τ or the state became non-finite, or the state left the
                assembly (or reached a singularity); the message gives the state before
                the failing step.
        """
        tau = self._torque(tau)
        steps, h = self._substeps(duration)
        self._require_state()
        acceleration = self._acceleration(tau)
        actuated, assemble = self._actuated, self.robot.assembler.assemble
        for _ in range(steps):
            q_next, v_next = rk4_step(acceleration, self._require_state(), self._velocity, h)
            if not math.isfinite(q_next @ q_next + v_next @ v_next):
                self._diverged("non-finite state")
            self._since_projection += 1
            if self._since_projection >= self.projection_interval:
                try:
                    self._configuration, self._velocity = assemble(q_next[actuated], v_next[actuated], q_next)
                except T3KRError as error:
                    self._diverged(str(error))
                self._since_projection = 0
            else:
                self._configuration, self._velocity = q_next, v_next

    def _diverged(self, reason: str) -> None:
        raise DivergenceError(f"the plant diverged ({reason})", q=self.q, qd=self.qd, pose=self.pose)

    # --- diagnostics ---------------------------------------------------------------

    def closure_residual(self) -> float:
        """Largest closure gap of the current state [m or rad]."""
        return self.robot.closure_residual(self._require_state())

    def energy(self) -> tuple[float, float]:
        """Kinetic and potential energy (T, V) of the current state [J] (rotors included)."""
        return self.robot.energy(self._require_state(), self._velocity)
