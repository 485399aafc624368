"""Ground-truth plant of an open-chain arm: Pinocchio's forward dynamics integrated by RK4.

`SerialPlant` offers the plant interface of `t3kr.experiments.simulation.simulate` (the one
`T3KRPlant` has), so the simulator, the controllers and the indices run unchanged on
any arm of `t3kr.serial.catalog`:

    >>> robot = load_robot("ur5")
    >>> plant = SerialPlant(robot, step=5e-4)
    >>> run = simulate(plant, controller, reference, cartesian_reference=robot.poses(reference.q))

Integration: one classical Runge–Kutta 4 step of q̈ = aba(q, q̇, τ) per `step` with
the torque held (Featherstone's articulated-body algorithm: no mass matrix is formed or
inverted). Every joint is one-dimensional, so q + h q̇ is the exact update of the
configuration. The URDF's joint damping and friction are not modelled (`aba` ignores
them) and joint limits are not enforced; the simulator stops a run whose tracking error
becomes large.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from t3kr.engine.state import PlantState
from t3kr.errors import DivergenceError
from t3kr.serial.robot import SerialRobot, add_point_mass, pose_of


class SerialPlant(PlantState):
    """Simulated serial arm: the ground truth that controllers run against.

    Args:
        robot: the arm (its model is copied; the robot is not changed).
        step: integration step [s], > 0; `advance(tau, duration)` takes
            ceil(duration / step) RK4 steps.
        payload_mass: mass [kg] carried at the end effector after `reset`, >= 0;
            `set_payload` changes it during a run.

    Raises:
        ParameterError: a value is out of range.
    """

    def __init__(self, robot: SerialRobot, step: float = 1e-3, payload_mass: float = 0.0) -> None:
        super().__init__(robot.n, step, payload_mass)
        self.robot = robot
        self._model = pin.Model(robot.model)
        self._data = self._model.createData()
        self._frame_id = robot.end_effector_index
        self._bare_inertia = self._model.inertias[self._model.frames[self._frame_id].parentJoint].copy()
        self._velocity = np.zeros(robot.n)
        self._cartesian: tuple[np.ndarray, np.ndarray] | None = None

    # --- state ----------------------------------------------------------------------

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Place the arm at q [rad or m] with rates q̇ (zero if None), both shape (n,).

        The payload is set back to the `payload_mass` given at construction.

        Raises:
            ParameterError: q or q̇ has the wrong shape or is not finite.
        """
        self._configuration, self._velocity = self._reset_values(q, qd)
        self._cartesian = None
        self._restore_payload()

    @property
    def pose(self) -> np.ndarray:
        """End-effector pose X = [x, y, z, ψ] [m, rad] in the base frame, shape (4,).

        ψ = atan2(R₁₀, R₀₀), the yaw of the end-effector frame.
        """
        return self._cartesian_state()[0].copy()

    @property
    def pose_rate(self) -> np.ndarray:
        """Ẋ = [ẋ, ẏ, ż, ψ̇] [m/s, rad/s], shape (4,), the exact time derivative of `pose`."""
        return self._cartesian_state()[1].copy()

    def _cartesian_state(self) -> tuple[np.ndarray, np.ndarray]:
        if self._cartesian is None:
            model, data = self._model, self._data
            pin.forwardKinematics(model, data, self._require_state(), self._velocity)
            placement = pin.updateFramePlacement(model, data, self._frame_id)
            twist = pin.getFrameVelocity(model, data, self._frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            self._cartesian = (pose_of(placement), _pose_rate(placement.rotation, twist))
        return self._cartesian

    def _apply_payload(self, mass: float) -> None:
        add_point_mass(self._model, self._frame_id, self._bare_inertia, mass)

    # --- dynamics -------------------------------------------------------------------

    def acceleration(self, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations q̈ [rad/s²], shape (n,), at the current state under τ [N·m]."""
        configuration = self._require_state()
        return pin.aba(self._model, self._data, configuration, self._velocity, np.asarray(tau, dtype=float)).copy()

    def advance(self, tau: np.ndarray, duration: float) -> None:
        """Integrate for `duration` [s] with joint torques τ [N·m], shape (n,), held.

        Raises:
            ParameterError: `duration` is not a finite time > 0.
            DivergenceError: τ or the state is not finite (the message gives the state
                before the failing step).
        """
        tau = self._torque(tau)
        steps, h = self._substeps(duration)
        q, v = self._require_state(), self._velocity
        half, sixth = 0.5 * h, h / 6.0
        model, data, aba = self._model, self._data, pin.aba
        for _ in range(steps):
            a1 = aba(model, data, q, v, tau).copy()
            v2 = v + half * a1
            a2 = aba(model, data, q + half * v, v2, tau).copy()
            v3 = v + half * a2
            a3 = aba(model, data, q + half * v2, v3, tau).copy()
            v4 = v + h * a3
            a4 = aba(model, data, q + h * v3, v4, tau)
            q_next = q + sixth * (v + 2.0 * (v2 + v3) + v4)
            v_next = v + sixth * (a1 + 2.0 * (a2 + a3) + a4)
            if not (np.isfinite(q_next).all() and np.isfinite(v_next).all()):
                raise DivergenceError("the plant diverged (non-finite state)", q=q, qd=v)
            q, v = q_next, v_next
        self._configuration, self._velocity = q, v
        self._cartesian = None

    def energy(self) -> tuple[float, float]:
        """Kinetic and potential energy (T, V) of the current state [J], payload included."""
        q = self._require_state()
        kinetic = pin.computeKineticEnergy(self._model, self._data, q, self._velocity)
        return float(kinetic), float(pin.computePotentialEnergy(self._model, self._data, q))


def _pose_rate(rotation: np.ndarray, twist: pin.Motion) -> np.ndarray:
    """[ẋ, ẏ, ż, ψ̇] from the frame's world-aligned twist; ψ̇ = d/dt atan2(R₁₀, R₀₀).

    With Ṙ = [ω]×R: ψ̇ = ω_z − R₂₀ (ω_x R₀₀ + ω_y R₁₀) / (R₀₀² + R₁₀²); ω_z where the
    yaw is undefined (the frame's x axis along the base z axis).
    """
    omega = twist.angular
    r00, r10, r20 = rotation[0, 0], rotation[1, 0], rotation[2, 0]
    planar = r00 * r00 + r10 * r10
    yaw_rate = omega[2] - r20 * (omega[0] * r00 + omega[1] * r10) / planar if planar > 1e-12 else omega[2]
    return np.array([*twist.linear, yaw_rate])
