"""Joint-space reference trajectory sampled at the control period."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError

_SPACING_RTOL = 1e-6
"""Largest deviation of a time step from the mean step, relative to the mean step."""


def _as_readonly(name: str, value: object, shape: tuple[int, ...] | None, ndim: int) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"JointReference.{name} must be a real array, got {value!r}") from exc
    if arr.ndim != ndim or (shape is not None and arr.shape != shape):
        expected = shape if shape is not None else f"{ndim}-D"
        raise ParameterError(f"JointReference.{name} must have shape {expected}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise ParameterError(f"JointReference.{name} is not finite at index {bad}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class JointReference:
    """Desired joint motion, sampled once per control period.

    Row k is the reference at time t[k]; a controller's ``step(k, ...)`` reads row k.
    The arrays are stored as read-only float64 copies.

    Attributes:
        t: sample times [s], shape (N,), N >= 2, uniform spacing = control period.
        q: desired joint positions q_d [rad], shape (N, n).
        qd: desired joint velocities q̇_d [rad/s], shape (N, n).
        qdd: desired joint accelerations q̈_d [rad/s²], shape (N, n).

    Raises:
        ParameterError: an array has the wrong shape (the message gives the expected
            and the actual shape), is not finite, or t is not uniformly increasing.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    def __post_init__(self) -> None:
        t = _as_readonly("t", self.t, None, 1)
        if t.shape[0] < 2:
            raise ParameterError(f"JointReference.t needs at least 2 samples, got {t.shape[0]}")
        q = _as_readonly("q", self.q, None, 2)
        if q.shape[0] != t.shape[0] or q.shape[1] < 1:
            raise ParameterError(
                f"JointReference.q must have shape ({t.shape[0]}, n) with n >= 1 "
                f"(one row per sample of t), got {q.shape}"
            )
        qd = _as_readonly("qd", self.qd, q.shape, 2)
        qdd = _as_readonly("qdd", self.qdd, q.shape, 2)
        steps = np.diff(t)
        dt = (t[-1] - t[0]) / (t.shape[0] - 1)
        if not dt > 0.0:
            raise ParameterError(f"JointReference.t must be increasing, got t[0] = {t[0]}, t[-1] = {t[-1]}")
        worst = int(np.argmax(np.abs(steps - dt)))
        if abs(steps[worst] - dt) > _SPACING_RTOL * dt:
            raise ParameterError(
                f"JointReference.t must be uniformly spaced (the control period): "
                f"mean step {dt} s, but t[{worst + 1}] - t[{worst}] = "
                f"{steps[worst]} s"
            )
        for name, arr in (("t", t), ("q", q), ("qd", qd), ("qdd", qdd)):
            object.__setattr__(self, name, arr)

    @property
    def dt(self) -> float:
        """Control period [s]: the mean spacing of t."""
        return float((self.t[-1] - self.t[0]) / (self.t.shape[0] - 1))

    @property
    def n(self) -> int:
        """Number of actuated joints."""
        return int(self.q.shape[1])


# Quintic rest-to-rest law: move i from q_i to q_{i+1} in T, q(t) = q_i + (q_{i+1} − q_i) s(t/T),
# s(u) = 10u³ − 15u⁴ + 6u⁵ (rest at each waypoint), then a dwell. Shared by the serial arms'
# references (with their limits) and the closed-loop robots' (`t3kr.trajectory`).


def rest_to_rest_moves(
    waypoints: np.typing.ArrayLike, move_time: float, dt: float, dwell: float = 0.0
) -> JointReference:
    """Quintic rest-to-rest moves through `waypoints`, sampled at the control period.

    Args:
        waypoints: joint positions [rad or m], shape (K, n), K >= 2; row 0 is the start.
        move_time: duration T of each move [s], > 0.
        dt: control period [s], > 0.
        dwell: rest after each move [s], >= 0.

    Returns:
        N = round((K − 1)(T + dwell)/dt) + 1 samples from t = 0.

    Raises:
        ParameterError: bad shapes, non-finite waypoints or bad durations.
    """
    waypoints = np.asarray(waypoints, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[0] < 2 or not np.all(np.isfinite(waypoints)):
        raise ParameterError(f"waypoints must be finite, of shape (K, n) with K >= 2, got {waypoints.shape}")
    move_time, dt = checks.positive("move_time", move_time, "s"), checks.positive("dt", dt, "s")
    dwell = checks.nonnegative("dwell", dwell, "s")
    period = move_time + dwell
    n_moves = waypoints.shape[0] - 1
    t = np.arange(int(round(n_moves * period / dt)) + 1) * dt
    move = np.minimum((t // period).astype(int), n_moves - 1)
    u = np.clip((t - move * period) / move_time, 0.0, 1.0)
    s = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    s_rate = 30.0 * u**2 * (1.0 - u) ** 2 / move_time
    s_acc = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / move_time**2
    delta = waypoints[move + 1] - waypoints[move]
    return JointReference(t, waypoints[move] + delta * s[:, None], delta * s_rate[:, None], delta * s_acc[:, None])
