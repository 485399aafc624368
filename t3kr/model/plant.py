"""The ground-truth plant: the closed-loop Pinocchio model of the T3KR, integrated in time.

Integration scheme. The state is the full tree (q, v); each step of length h is one
classical Runge–Kutta 4 step of v̇ = constraintDynamics(q, v, τ) with the torque held,
followed by a projection onto the closed mechanism: the actuated angles and rates are
kept, the pose is corrected by Newton on the closures and every passive joint and rate
is recomputed in closed form (`Assembly.assemble`). Why this scheme:

- RK4 is fourth-order accurate for the smooth, non-stiff dynamics of a rigid mechanism
  with a torque held over a control period, so one step per 1 ms period conserves
  energy to ~1e-9 relative on the passive robot (see tests), at four
  `constraintDynamics` calls per step;
- the projection removes the drift that any integrator of the index-1 (acceleration
  level) constrained dynamics accumulates: the closure residual stays at round-off
  (~1e-14 m) for any run length, with no Baumgarte gains to tune; it runs every few
  steps (`projection_interval`), since the drift over a few steps is itself round-off;
- the actuated coordinates are the minimal coordinates of the mechanism, so keeping
  them in the projection is exactly integrating the reduced dynamics M_a q̈ = τ − C_a q̇ − G_a.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from t3kr.errors import DivergenceError, ParameterError, T3KRError
from t3kr.model.assembly import Assembly
from t3kr.model.build import PAYLOAD_JOINT, build_closed_loop_model, set_payload
from t3kr.model.friction import JointFriction
from t3kr.model.integration import rk4_step
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import RobotParameters


class T3KRPlant:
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
    """

    n_actuators = 4

    def __init__(
        self,
        params: RobotParameters | None = None,
        step: float = 1e-3,
        projection_interval: int = 10,
        friction: JointFriction | None = None,
    ) -> None:
        params = params or RobotParameters()
        if isinstance(step, bool) or not (isinstance(step, (int, float)) and np.isfinite(step) and step > 0):
            raise ParameterError(f"integration step must be > 0 s, got {step!r}")
        if not (isinstance(projection_interval, int) and projection_interval >= 1):
            raise ParameterError(f"projection_interval must be an integer >= 1, got {projection_interval!r}")
        if not params.inertias.is_exact:
            raise ParameterError(
                "the plant is the robot itself: its inertia_scale must be 1 and its group inertia errors 0, got "
                f"{params.inertias} (use them for controller models only)"
            )
        self.params = params
        self.step_size = float(step)
        self.projection_interval = projection_interval
        self.closed_loop = build_closed_loop_model(params.with_payload(0.0))
        self.kinematics = Kinematics(params.geometry)
        self.assembly = Assembly(self.closed_loop.model, self.kinematics)
        model = self.closed_loop.model
        self._bare_tcp_inertia = model.inertias[model.getJointId(PAYLOAD_JOINT)].copy()
        self._initial_payload = params.inertias.payload_mass
        self._payload = 0.0
        self._tau_full = np.zeros(model.nv)
        self._actuated = self.closed_loop.actuated
        self._pose_index = self.assembly.pose_index
        self._configuration: np.ndarray | None = None
        self._velocity = np.zeros(model.nv)
        self._steps_since_projection = 0
        self.friction = None if friction is None or friction.is_zero else friction
        self._passive = np.concatenate([self.assembly.elbow_a, self.assembly.elbow_b])
        self._plate_wrench = np.zeros(4)

    # --- state ---------------------------------------------------------------------

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Place the robot at joint angles q [rad] with rates q̇ [rad/s] (zero if None)."""
        q = np.asarray(q, dtype=float)
        qd = np.zeros(4) if qd is None else np.asarray(qd, dtype=float)
        for name, value in (("q", q), ("qd", qd)):
            if value.shape != (4,) or not np.all(np.isfinite(value)):
                raise ParameterError(f"plant reset: {name} must be 4 finite values, got {value!r}")
        pose = self.kinematics.forward(q)
        self.kinematics.check_regular(pose, q)
        self._project(q, qd, pose)
        self.set_payload(self._initial_payload)

    def _project(self, q: np.ndarray, qd: np.ndarray, pose_guess: np.ndarray) -> None:
        state = self.assembly.assemble(q, qd, pose_guess)
        self._configuration, self._velocity = state.configuration, state.velocity
        self._steps_since_projection = 0

    def _require_state(self) -> np.ndarray:
        if self._configuration is None:
            raise T3KRError("the plant has no state yet: call reset(q) first")
        return self._configuration

    @property
    def configuration(self) -> np.ndarray:
        """Joint positions of the whole Pinocchio tree, shape (nq,) (a copy)."""
        return self._require_state().copy()

    @property
    def velocity(self) -> np.ndarray:
        """Joint velocities of the whole Pinocchio tree, shape (nv,) (a copy)."""
        self._require_state()
        return self._velocity.copy()

    @property
    def q(self) -> np.ndarray:
        """Actuated joint angles [rad], shape (4,)."""
        return self._require_state()[self._actuated]

    @property
    def qd(self) -> np.ndarray:
        """Actuated joint rates [rad/s], shape (4,)."""
        self._require_state()
        return self._velocity[self._actuated]

    @property
    def pose(self) -> np.ndarray:
        """X = [x, y, z, ψ] [m, rad]."""
        return self._require_state()[self._pose_index]

    @property
    def pose_rate(self) -> np.ndarray:
        """Ẋ [m/s, rad/s]."""
        self._require_state()
        return self._velocity[self._pose_index]

    @property
    def payload_mass(self) -> float:
        """Mass carried at the TCP [kg]."""
        return self._payload

    def set_payload(self, mass: float) -> None:
        """Attach (mass > 0) or release (mass = 0) a payload at the TCP [kg].

        The velocity is continuous: a grasp or release changes the inertia, not the state.
        """
        if isinstance(mass, bool) or not isinstance(mass, (int, float, np.integer, np.floating)):
            raise ParameterError(f"payload mass must be a number >= 0 kg, got {mass!r}")
        if not (np.isfinite(mass) and mass >= 0):
            raise ParameterError(f"payload mass must be >= 0 kg, got {mass!r}")
        set_payload(self.closed_loop.model, self._bare_tcp_inertia, float(mass))
        self._payload = float(mass)

    @property
    def plate_wrench(self) -> np.ndarray:
        """External wrench on the plate at the TCP: force [N] (x, y, z) and torque about z [N·m]."""
        return self._plate_wrench.copy()

    def set_plate_wrench(self, wrench: np.ndarray) -> None:
        """Apply an external wrench at the TCP, held until changed (the paper's D(t), eq. 9).

        Args:
            wrench: (F_x, F_y, F_z) [N] in the base frame and the torque about z [N·m], shape (4,);
                it enters as the generalised force of the TCP's virtual x, y, z, ψ joints.
        """
        wrench = np.asarray(wrench, dtype=float)
        if wrench.shape != (4,) or not np.all(np.isfinite(wrench)):
            raise ParameterError(f"plate wrench must be 4 finite values [N, N, N, N·m], got {wrench!r}")
        self._plate_wrench = wrench.copy()
        self._tau_full[self._pose_index] = wrench

    def friction_power(self) -> float:
        """Power dissipated by friction at the current state under the last torque [W], >= 0."""
        if self.friction is None:
            return 0.0
        self._require_state()
        qd = self._velocity[self._actuated]
        passive = self._velocity[self._passive]
        tau = self._tau_full[self._actuated]
        return float(self.friction.actuated_torque(qd, tau) @ qd + self.friction.passive_torque(passive) @ passive)

    # --- dynamics ------------------------------------------------------------------

    def acceleration(self, tau: np.ndarray) -> np.ndarray:
        """Actuated joint accelerations q̈ [rad/s²] at the current state under torques τ."""
        configuration = self._require_state()
        tau = np.asarray(tau, dtype=float)
        self._tau_full[self._actuated] = tau
        generalised = self._tau_full
        if self.friction is not None:
            generalised = self._tau_full.copy()
            generalised[self._actuated] -= self.friction.actuated_torque(self.qd, tau)
            generalised[self._passive] -= self.friction.passive_torque(self._velocity[self._passive])
        full = self.closed_loop.constrained_acceleration(configuration, self._velocity, generalised)
        return full[self._actuated]

    def advance(self, tau: np.ndarray, duration: float) -> None:
        """Integrate for `duration` [s] with joint torques τ [N·m], shape (4,), held.

        Raises:
            ParameterError: `duration` is not a finite time > 0.
            DivergenceError: the state became non-finite, left the assembly or reached a
                parallel singularity; the message gives the state before the failing step.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (4,) or not np.isfinite(tau).all():
            raise DivergenceError(f"torque command must be 4 finite values [N·m], got {tau!r}")
        if isinstance(duration, bool) or not (
            isinstance(duration, (int, float, np.integer, np.floating)) and math.isfinite(duration) and duration > 0
        ):
            raise ParameterError(f"advance: duration must be a finite time > 0 s, got {duration!r}")
        self._require_state()
        steps = max(1, math.ceil(duration / self.step_size - 1e-9))
        h = duration / steps
        self._tau_full[self._actuated] = tau
        model, data = self.closed_loop.model, self.closed_loop.data
        constraints, datas = self.closed_loop.constraint_models, self.closed_loop.constraint_datas
        prox, tau_full, actuated = self.closed_loop.proximal, self._tau_full, self._actuated
        friction = self.friction

        if friction is None:

            def acceleration(q: np.ndarray, v: np.ndarray) -> np.ndarray:
                return pin.constraintDynamics(model, data, q, v, tau_full, constraints, datas, prox)

        else:  # the friction torques are re-evaluated at every RK4 stage from its rates
            passive, stage_tau = self._passive, tau_full.copy()

            def acceleration(q: np.ndarray, v: np.ndarray) -> np.ndarray:
                stage_tau[actuated] = tau - friction.actuated_torque(v[actuated], tau)
                stage_tau[passive] = tau_full[passive] - friction.passive_torque(v[passive])
                return pin.constraintDynamics(model, data, q, v, stage_tau, constraints, datas, prox)

        for _ in range(steps):
            q_next, v_next = rk4_step(acceleration, self._require_state(), self._velocity, h)
            if not math.isfinite(q_next @ q_next + v_next @ v_next):
                self._diverged("non-finite state")
            self._steps_since_projection += 1
            if self._steps_since_projection >= self.projection_interval:
                try:
                    self._project(q_next[actuated], v_next[actuated], q_next[self._pose_index])
                except T3KRError as error:
                    self._diverged(str(error))
            else:
                self._configuration, self._velocity = q_next, v_next

    def _diverged(self, reason: str) -> None:
        raise DivergenceError(
            f"the plant diverged ({reason}) from q = {np.array2string(self.q, precision=6)} rad, "
            f"q̇ = {np.array2string(self.qd, precision=4)} rad/s, X = {np.array2string(self.pose, precision=6)}"
        )

    # --- diagnostics ---------------------------------------------------------------

    def closure_residual(self) -> float:
        """Largest closure gap of the current state [m] (from Pinocchio's frames)."""
        return float(np.max(np.abs(self.closed_loop.closure_residual(self._require_state()))))

    def energy(self) -> tuple[float, float]:
        """Kinetic and potential energy (T, V) of the current state [J], rotors included."""
        configuration = self._require_state()
        kinetic = self.closed_loop.kinetic_energy(configuration, self._velocity)
        return kinetic, self.closed_loop.potential_energy(configuration)
