"""The plant of any closed-loop robot: its tree under the closures, integrated in time.

Same scheme as the T3KR plant (`t3kr.model.plant`), and the same RK4 step
(`t3kr.model.integration.rk4_step`): the state is the full tree (q, v);
each step of length h is one classical RK4 step of v̇ = constraintDynamics(q, v, τ)
with the actuator efforts held, and every `projection_interval` steps the state is
projected back onto the closed mechanism: the actuated positions and rates are kept,
the passive joints are found by Newton on the closures from the integrated ones (so the
assembly mode is kept) and the velocity is v = S q̇_a. The actuated coordinates are the
mechanism's minimal coordinates, so this integrates its reduced dynamics; the closure
residual stays at round-off with no Baumgarte gains.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from t3kr.errors import DivergenceError, ParameterError, T3KRError
from t3kr.model.integration import rk4_step
from t3kr.model.mechanism import ClosedLoopRobot


class ClosedLoopPlant:
    """A simulated closed-loop robot with the plant interface of `t3kr.simulate`.

    Args:
        robot: the robot; the plant works on a copy of its model (a payload changes the
            copy only).
        step: RK4 step [s]; `advance(tau, duration)` takes ceil(duration / step) steps.
        projection_interval: RK4 steps between two projections onto the closures (>= 1).
        payload_frame: the frame a payload sits on (the robot's end frame if None).

    Attributes:
        n_actuators: n_a.
    """

    def __init__(
        self,
        robot: ClosedLoopRobot,
        step: float = 1e-3,
        projection_interval: int = 10,
        payload_frame: str | None = None,
    ) -> None:
        if not (np.isfinite(step) and step > 0):
            raise ParameterError(f"integration step must be > 0 s, got {step!r}")
        if not (isinstance(projection_interval, int) and projection_interval >= 1):
            raise ParameterError(f"projection_interval must be an integer >= 1, got {projection_interval!r}")
        self.robot = ClosedLoopRobot(pin.Model(robot.model), robot.spec, robot.source, robot.end_frame, robot.files)
        self.step_size = float(step)
        self.projection_interval = projection_interval
        self.n_actuators = robot.n_actuated
        model = self.robot.model
        frame_name = payload_frame or robot.end_frame
        if not model.existFrame(frame_name):
            raise ParameterError(f"{robot.source}: no frame {frame_name!r} to carry a payload")
        self.payload_frame = frame_name
        frame = model.frames[model.getFrameId(frame_name)]
        self._payload_joint, self._payload_point = frame.parentJoint, frame.placement.translation.copy()
        self._bare_inertia = model.inertias[frame.parentJoint].copy()
        self._end_frame = model.getFrameId(robot.end_frame)
        self._payload = 0.0
        self._tau_full = np.zeros(model.nv)
        self._configuration: np.ndarray | None = None
        self._velocity = np.zeros(model.nv)
        self._since_projection = 0

    @property
    def model(self) -> pin.Model:
        """The plant's `pin.Model` (with its payload)."""
        return self.robot.model

    # --- state ---------------------------------------------------------------------

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None, guess: np.ndarray | None = None) -> None:
        """Place the robot at actuated positions q with rates q̇ (zero if None), shapes (n_a,).

        Args:
            q: actuated positions [rad or m].
            qd: actuated rates [rad/s or m/s].
            guess: a full configuration, shape (nq,), whose assembly mode is taken (the
                robot's assembled neutral configuration if None).

        Raises:
            WorkspaceError: q cannot be assembled.
        """
        guess = self.robot.neutral if guess is None else guess
        self._configuration, self._velocity = self.robot.assemble(q, qd, guess)
        self._since_projection = 0

    def _state(self) -> np.ndarray:
        if self._configuration is None:
            raise T3KRError("the plant has no state yet: call reset(q) first")
        return self._configuration

    @property
    def configuration(self) -> np.ndarray:
        """Joint positions of the whole tree, shape (nq,) (a copy)."""
        return self._state().copy()

    @property
    def velocity(self) -> np.ndarray:
        """Joint velocities of the whole tree, shape (nv,) (a copy)."""
        self._state()
        return self._velocity.copy()

    @property
    def q(self) -> np.ndarray:
        """Actuated positions [rad or m], shape (n_a,)."""
        return self._state()[self.robot.actuated]

    @property
    def qd(self) -> np.ndarray:
        """Actuated rates [rad/s or m/s], shape (n_a,)."""
        self._state()
        return self._velocity[self.robot.actuated]

    @property
    def pose(self) -> np.ndarray:
        """End frame X = [x, y, z, ψ] [m, rad], ψ its rotation about the world z-axis, shape (4,)."""
        model, data = self.model, self.robot.data
        pin.framesForwardKinematics(model, data, self._state())
        placement = data.oMf[self._end_frame]
        rotation = placement.rotation
        return np.array([*placement.translation, math.atan2(rotation[1, 0], rotation[0, 0])])

    @property
    def pose_rate(self) -> np.ndarray:
        """Ẋ = [ẋ, ẏ, ż, ω_z] of the end frame [m/s, rad/s], shape (4,)."""
        model, data = self.model, self.robot.data
        pin.forwardKinematics(model, data, self._state(), self._velocity)
        pin.updateFramePlacements(model, data)
        twist = pin.getFrameVelocity(model, data, self._end_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return np.array([*twist.linear, twist.angular[2]])

    @property
    def payload_mass(self) -> float:
        """Mass carried at the payload frame's origin [kg]."""
        return self._payload

    def set_payload(self, mass: float) -> None:
        """Attach (mass > 0) or release (0) a point mass [kg] at the payload frame's origin."""
        if not (np.isfinite(mass) and mass >= 0):
            raise ParameterError(f"payload mass must be >= 0 kg, got {mass!r}")
        point = pin.Inertia(float(mass), self._payload_point, np.zeros((3, 3)))
        self.model.inertias[self._payload_joint] = self._bare_inertia + point
        self._payload = float(mass)

    # --- dynamics ------------------------------------------------------------------

    def advance(self, tau: np.ndarray, duration: float) -> None:
        """Integrate for `duration` [s] with actuator efforts τ, shape (n_a,), held.

        Raises:
            DivergenceError: the state became non-finite or left the assembly; the message
                gives the actuated state before the failing step.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.n_actuators,) or not np.all(np.isfinite(tau)):
            raise DivergenceError(f"effort command must be {self.n_actuators} finite values, got {tau!r}")
        self._state()
        steps = max(1, int(np.ceil(duration / self.step_size - 1e-9)))
        h = duration / steps
        actuated = self.robot.actuated
        self._tau_full[actuated] = tau
        dynamics, tau_full = self.robot.constraints.acceleration, self._tau_full

        def acceleration(q: np.ndarray, v: np.ndarray) -> np.ndarray:
            return dynamics(q, v, tau_full)

        for _ in range(steps):
            q_next, v_next = rk4_step(acceleration, self._state(), self._velocity, h)
            if not math.isfinite(q_next @ q_next + v_next @ v_next):
                self._diverged("non-finite state")
            self._since_projection += 1
            if self._since_projection >= self.projection_interval:
                try:
                    self._configuration, self._velocity = self.robot.assemble(
                        q_next[actuated], v_next[actuated], q_next
                    )
                except T3KRError as error:
                    self._diverged(str(error))
                self._since_projection = 0
            else:
                self._configuration, self._velocity = q_next, v_next

    def _diverged(self, reason: str) -> None:
        raise DivergenceError(
            f"the plant diverged ({reason}) from q = {np.array2string(self.q, precision=6)}, "
            f"q̇ = {np.array2string(self.qd, precision=4)}"
        )

    # --- diagnostics ---------------------------------------------------------------

    def closure_residual(self) -> float:
        """Largest closure gap of the current state [m or rad]."""
        return self.robot.closure_residual(self._state())

    def energy(self) -> tuple[float, float]:
        """Kinetic and potential energy (T, V) of the current state [J]."""
        return self.robot.energy(self._state(), self._velocity)
