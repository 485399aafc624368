"""`T3KRLanes`: B T3KR plants advanced together by the exact reduced dynamics of the closed chain.

Each lane is one T3KR with its own parameters (masses, payload, friction, gravity); all
lanes share one geometry. The state of a lane is its actuated angles and rates (q, q̇),
shape (4,) each, and the scheme is classical RK4 of M_a(q) q̈ = τ − C_a q̇ − G_a − τ_f + Jᵀw
with τ held, the terms in closed form (`t3kr.model.lane_formulas`): at every stage the pose
follows by Newton on the four closures (warm-started from the lane's last pose), the
passive joints and their rates in closed form, and the dynamics of every body with mass
(the arms with their rotors, the forearms as full rigid bodies on their universal joints,
the two sub-plates, the TCP body and the payload). Its inertial numbers are read from the
lane's Pinocchio model (`build_closed_loop_model`), so a lane is the same robot as
`T3KRPlant(params)`: the tests hold q̈ to `pin.constraintDynamics` and a run to the plant's.

Two drivers evaluate the same formulas: numba (compiled, lane by lane; used when numba is
installed) and numpy (vectorised over lanes, the fallback). Choose one with `backend`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from t3kr import checks
from t3kr.engine.friction import JointFriction
from t3kr.errors import ParameterError, SingularityError, T3KRError, WorkspaceError
from t3kr.model import lanes_numba, lanes_numpy  # numba's compiled if numba is installed
from t3kr.model.kinematics import Kinematics
from t3kr.model.lane_tables import NON_FINITE_TORQUE, OK, chain_geometry, failure_reason, lane_tables
from t3kr.model.parameters import RobotParameters
from t3kr.model.plant import T3KRPlant

BACKENDS = ("numba", "numpy")
"""The drivers `T3KRLanes` can run on."""


def default_backend() -> str:
    """The driver a `T3KRLanes` takes by default: "numba" if numba imports, else "numpy"."""
    return "numba" if lanes_numba.COMPILED else "numpy"


class T3KRLanes:
    """B T3KR plants advanced together by the exact reduced dynamics (closed form, vectorised over lanes).

    Args:
        params: each lane's parameters (exact inertias, as a plant's; one geometry for all);
            a lane's payload in them is its payload at reset.
        step: RK4 step [s]; `advance(tau, duration)` takes ceil(duration / step) steps.
        friction: each lane's joint friction (None: frictionless), or None for no friction.
        backend: "numba", "numpy", or None for `default_backend()`.

    Attributes:
        n_lanes: B.
        n_actuators: 4.
        step_size: the step [s].
        backend: the driver in use.

    Raises:
        ParameterError: no lane, a lane whose geometry differs from lane 0's, inexact
            inertias, a friction list of another length, a bad step, or an unknown backend.
    """

    n_actuators = 4

    def __init__(
        self,
        params: Sequence[RobotParameters],
        step: float = 1e-3,
        friction: Sequence[JointFriction | None] | None = None,
        *,
        backend: str | None = None,
    ) -> None:
        self._setup(list(params), step, friction, backend, None)

    def _setup(self, params, step, friction, backend, models) -> None:
        """The constructor's work; `models`: each lane's (pin.Model, payload on it) to read, or None to build them."""
        if not params:
            raise ParameterError("T3KRLanes needs at least one lane's parameters, got none")
        frictions = [None] * len(params) if friction is None else list(friction)
        if len(frictions) != len(params):
            raise ParameterError(f"friction: one per lane ({len(params)}) or None, got {len(frictions)}")
        self.backend = checks.choice("backend", backend or default_backend(), BACKENDS)
        if self.backend == "numba" and not lanes_numba.COMPILED:
            raise ParameterError("backend 'numba' needs the numba package (pip install numba)")
        self.step_size = checks.positive("integration step", step, "s")
        geometry = params[0].geometry
        chains, lanes, cache = [], [], {}
        for k, (lane_params, lane_friction) in enumerate(zip(params, frictions, strict=True)):
            if not isinstance(lane_params, RobotParameters):
                raise ParameterError(f"lane {k}: parameters must be RobotParameters, got {type(lane_params).__name__}")
            if lane_params.geometry != geometry:
                raise ParameterError(f"lane {k}: geometry {lane_params.geometry} differs from lane 0's {geometry}")
            if not lane_params.inertias.is_exact:
                raise ParameterError(f"lane {k}: a plant's inertia_scale must be 1 and its group errors 0")
            if lane_friction is not None and not isinstance(lane_friction, JointFriction):
                raise ParameterError(f"lane {k}: friction must be a JointFriction or None")
            if models is not None:  # the plant's own model: nothing to build
                chain_rows, lane_row = lane_tables(f"lane {k}", lane_params, lane_friction, *models[k])
            else:
                key = (lane_params.with_payload(0.0), lane_friction)
                if key not in cache:  # a campaign's lanes often share parameters: one model each (~13 ms)
                    cache[key] = lane_tables(f"lane {k}", lane_params, lane_friction)
                chain_rows, lane_row = cache[key]
            chains.append(chain_rows)
            lanes.append(lane_row)
        self._chain = np.ascontiguousarray(np.transpose(np.array(chains), (2, 0, 1)))  # (fields, B, 4)
        self._lane = np.ascontiguousarray(np.array(lanes).T)  # (fields, B)
        self.kinematics = Kinematics(geometry)
        self._geometry = chain_geometry(self.kinematics)
        self._initial_payload = np.array([p.inertias.payload_mass for p in params], dtype=float)
        self._payload = self._initial_payload.copy()
        self._wrench = np.zeros((len(params), 4))
        self._q: np.ndarray | None = None
        self._qd = np.zeros((len(params), 4))
        self._pose = np.zeros((len(params), 4))
        self._rate: np.ndarray | None = None
        # The compiled driver's kinematics at each lane's q (valid flags 0 until a step computes them).
        self._kinematics, self._fresh = lanes_numba.kinematics_cache(len(params))

    @classmethod
    def from_plants(cls, plants: Sequence[T3KRPlant], *, backend: str | None = None) -> T3KRLanes:
        """Lanes of the same robots as `plants` (their params, friction and step; one step for all).

        The inertial numbers are read from the plants' own models (nothing is built); each
        lane's payload at reset is its plant's parameters' one, as the plant's.

        Raises:
            ParameterError: no plant, or plants with different steps.
        """
        plants = list(plants)
        if not plants:
            raise ParameterError("T3KRLanes.from_plants needs at least one plant, got none")
        steps = {plant.step_size for plant in plants}
        if len(steps) != 1:
            raise ParameterError(f"the plants' steps differ ({sorted(steps)} s): lanes advance with one step")
        for k, plant in enumerate(plants):
            if not isinstance(plant, T3KRPlant):
                raise ParameterError(f"plant {k}: a T3KRPlant is needed, got {type(plant).__name__}")
        lanes = cls.__new__(cls)
        models = [(plant.model, plant.payload_mass) for plant in plants]
        lanes._setup([p.params for p in plants], plants[0].step_size, [p.friction for p in plants], backend, models)
        return lanes

    @property
    def n_lanes(self) -> int:
        """B, the number of lanes."""
        return int(self._lane.shape[1])

    # --- inputs --------------------------------------------------------------------

    def _lanes_array(self, name: str, value: object, unit: str, *, finite: bool = True) -> np.ndarray:
        """`value` as a float array of shape (B, 4); ParameterError naming it otherwise."""
        try:
            array = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(
                name=name, value=value, expected=f"numbers [{unit}], shape ({self.n_lanes}, 4)"
            ) from None
        if array.shape != (self.n_lanes, 4):
            raise ParameterError(
                f"{name} must have shape ({self.n_lanes}, 4) [{unit}], got {array.shape}",
                name=name, value=value, expected=f"shape ({self.n_lanes}, 4)",
            )  # fmt: skip
        if finite and not np.isfinite(array).all():
            lane = int(np.argwhere(~np.isfinite(array))[0, 0])
            raise ParameterError(
                f"{name} must be finite, got {array[lane]} at lane {lane}", name=name, value=value, expected="finite"
            )
        return array

    def _require_state(self) -> np.ndarray:
        if self._q is None:
            raise T3KRError("the lanes have no state yet: call reset(q) first")
        return self._q

    # --- state ---------------------------------------------------------------------

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Place every lane at angles q [rad] with rates q̇ [rad/s] (zero if None), shapes (B, 4).

        Each lane takes the working assembly mode (forward kinematics from the central pose,
        as `T3KRPlant.reset`); its payload goes back to its parameters' one, the wrench to 0.

        Raises:
            ParameterError: q or q̇ is not (B, 4) finite values.
            WorkspaceError, SingularityError: a lane's q is not a regular assembly (the
                message names the lane).
        """
        q = self._lanes_array("lanes reset: q", q, "rad")
        qd = np.zeros_like(q) if qd is None else self._lanes_array("lanes reset: qd", qd, "rad/s")
        pose = np.empty_like(q)
        for k in range(self.n_lanes):
            try:
                pose[k] = self.kinematics.forward(q[k])
                self.kinematics.check_regular(pose[k], q[k])
            except WorkspaceError as error:
                raise WorkspaceError(f"lane {k}: {error}", pose=error.pose, q=error.q, chain=error.chain) from error
            except SingularityError as error:
                raise SingularityError(f"lane {k}: {error}") from error
        # The pose to the lanes' own Newton tolerance (the plant's projection's), and their checks.
        zeros = np.zeros_like(q)
        _, pose, _, status, _ = lanes_numpy.evaluate(
            self._geometry, self._chain, self._lane, self._payload, q, qd, zeros, zeros, pose, dynamics=False
        )
        if status.any():
            k = int(np.flatnonzero(status)[0])
            raise SingularityError(f"lane {k}: {failure_reason(int(status[k]), q[k], pose[k])}")
        self._q, self._qd, self._pose = q, qd, pose
        self._rate = None  # Ẋ, computed on first read (the compiled steps keep it up to date)
        self._fresh[:] = 0
        self._payload = self._initial_payload.copy()
        self._wrench = np.zeros((self.n_lanes, 4))

    @property
    def q(self) -> np.ndarray:
        """Actuated angles [rad], shape (B, 4) (a copy)."""
        return self._require_state().copy()

    @property
    def qd(self) -> np.ndarray:
        """Actuated rates [rad/s], shape (B, 4) (a copy)."""
        self._require_state()
        return self._qd.copy()

    @property
    def pose(self) -> np.ndarray:
        """TCP pose X = [x, y, z, ψ] [m, rad] of each lane, shape (B, 4) (a copy)."""
        self._require_state()
        return self._pose.copy()

    @property
    def pose_rate(self) -> np.ndarray:
        """Ẋ = [ẋ, ẏ, ż, ω_z] = J q̇ [m/s, rad/s] of each lane, shape (B, 4)."""
        return self._current_rate().copy()

    def _current_rate(self) -> np.ndarray:
        """Ẋ of the current states, computed once per state (the compiled steps keep it up to date)."""
        q = self._require_state()
        if self._rate is None:
            zeros = np.zeros_like(q)
            _, _, self._rate, _, _ = lanes_numpy.evaluate(
                self._geometry, self._chain, self._lane, self._payload, q, self._qd, zeros, zeros, self._pose,
                dynamics=False,
            )  # fmt: skip
        return self._rate

    @property
    def payload_mass(self) -> np.ndarray:
        """Mass carried at the TCP of each lane [kg], shape (B,) (a copy)."""
        return self._payload.copy()

    def set_payload(self, mass: np.ndarray | float) -> None:
        """Attach (> 0) or release (0) a point mass [kg] at each lane's TCP: one value, or shape (B,).

        The rates are continuous: a grasp or a release changes the inertia, not the state.

        Raises:
            ParameterError: not finite values >= 0 of shape () or (B,).
        """
        masses = np.array(mass, dtype=float)
        if masses.shape not in ((), (self.n_lanes,)):
            raise ParameterError(f"payload mass must be one value or shape ({self.n_lanes},) [kg], got {masses.shape}")
        if not (np.isfinite(masses).all() and (masses >= 0.0).all()):
            raise ParameterError(f"payload mass must be finite values >= 0 kg, got {masses}")
        self._payload = np.broadcast_to(masses, (self.n_lanes,)).copy()

    @property
    def plate_wrench(self) -> np.ndarray:
        """External wrench on each lane's TCP: F_x, F_y, F_z [N] and torque about z [N·m], shape (B, 4)."""
        return self._wrench.copy()

    def set_plate_wrench(self, wrench: np.ndarray) -> None:
        """Apply an external wrench at each lane's TCP, held until changed, shape (B, 4).

        Its generalised force on the actuated joints is Jᵀ w (base-frame force, torque about z).

        Raises:
            ParameterError: not (B, 4) finite values.
        """
        self._wrench = self._lanes_array("plate wrench", wrench, "N, N, N, N·m")

    def keep(self, lanes: np.ndarray) -> None:
        """Keep only these lanes, in this order (the others are dropped; indices renumber from 0).

        Args:
            lanes: distinct lane indices, shape (K,), 1 <= K <= B.

        Raises:
            ParameterError: not distinct integers in [0, B), or none.
        """
        index = np.asarray(lanes)
        if (
            index.ndim != 1
            or index.size == 0
            or not np.issubdtype(index.dtype, np.integer)
            or index.min() < 0
            or index.max() >= self.n_lanes
            or np.unique(index).size != index.size
        ):
            raise ParameterError(f"keep: lanes must be distinct integers in [0, {self.n_lanes}), got {lanes!r}")
        self._chain = np.ascontiguousarray(self._chain[:, index])
        self._lane = np.ascontiguousarray(self._lane[:, index])
        self._initial_payload = self._initial_payload[index]
        self._payload = self._payload[index]
        self._wrench = self._wrench[index]
        self._qd, self._pose = self._qd[index], self._pose[index]
        self._rate = None if self._rate is None else self._rate[index]
        self._kinematics, self._fresh = self._kinematics[index], self._fresh[index]
        if self._q is not None:
            self._q = self._q[index]

    # --- dynamics ------------------------------------------------------------------

    def acceleration(self, tau: np.ndarray) -> np.ndarray:
        """Q̈ [rad/s²] of every lane at its current state under drive torques τ [N·m], shapes (B, 4).

        With the lanes' friction, payload and plate wrench, as `T3KRPlant.acceleration`.

        Raises:
            ParameterError: τ is not (B, 4) finite values.
        """
        q = self._require_state()
        tau = self._lanes_array("torque tau", tau, "N·m")
        if self.backend == "numba":
            return lanes_numba.acceleration(self._geometry, self._chain, self._lane, self._payload, q, self._qd,
                                            tau, self._wrench, self._pose, self._kinematics, self._fresh)  # fmt: skip
        qdd, *_ = lanes_numpy.evaluate(self._geometry, self._chain, self._lane, self._payload, q, self._qd, tau,
                                       self._wrench, self._pose)  # fmt: skip
        return qdd

    def advance(self, tau: np.ndarray, duration: float) -> dict[int, str]:
        """Integrate every lane for `duration` [s] with drive torques τ [N·m], shape (B, 4), held.

        Takes ceil(duration / step − 1e-9) RK4 steps of equal length (as a plant does).

        Returns:
            {lane: reason} of the lanes that failed: a non-finite torque or state, closures
            that cannot be met, a parallel or serial singularity. A failed lane is left at the
            state before its failing step (for a non-finite torque: unchanged); the others
            advance normally. Empty when every lane is fine.

        Raises:
            ParameterError: τ is not of shape (B, 4), or `duration` is not a finite time > 0.
        """
        q = self._require_state()
        tau = np.ascontiguousarray(tau, dtype=float)  # no copy if it is one; a NaN is its lane's failure
        if tau.shape != (self.n_lanes, 4):
            tau = self._lanes_array("torque tau", tau, "N·m", finite=False)
        if not (type(duration) is float and 0.0 < duration < math.inf):
            duration = checks.positive("advance: duration", duration, "s")
        steps = max(1, math.ceil(duration / self.step_size - 1e-9))
        h = duration / steps
        if self.backend == "numba":
            # In place: a lane's state changes only when its step succeeds.
            status = np.zeros(self.n_lanes, dtype=np.int64)
            rate = self._current_rate()  # a lane whose step fails keeps its own
            lanes_numba.advance(self._geometry, self._chain, self._lane, self._payload, q, self._qd, self._pose,
                                rate, tau, self._wrench, h, steps, status, self._kinematics, self._fresh)  # fmt: skip
            qd, pose = self._qd, self._pose
        else:
            status = np.where(np.isfinite(tau).all(axis=1), OK, NON_FINITE_TORQUE)
            qd, pose = self._qd, self._pose
            for _ in range(steps):
                active = status == OK
                if not active.any():
                    break
                held = np.where(active[:, None], tau, 0.0)  # a lane stopped by a NaN torque computes on zeros
                tables = (self._geometry, self._chain, self._lane, self._payload)
                q_next, qd_next, pose_next, step_status = lanes_numpy.rk4_step(
                    *tables, q, qd, pose, held, self._wrench, h
                )
                moved = active & (step_status == OK)
                q = np.where(moved[:, None], q_next, q)
                qd = np.where(moved[:, None], qd_next, qd)
                pose = np.where(moved[:, None], pose_next, pose)
                status = np.where(active, step_status, status)
            self._rate = None
            self._fresh[:] = 0  # the compiled driver's cache does not follow the numpy driver's steps
        self._q, self._qd, self._pose = q, qd, pose
        if not status.any():  # OK is 0
            return {}
        return {int(k): failure_reason(int(status[k]), q[k], pose[k]) for k in np.flatnonzero(status)}
