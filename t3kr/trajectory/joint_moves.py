"""Joint-space references for any robot: rest-to-rest quintic moves through waypoints.

Move i from q_i to q_{i+1} in T: q(t) = q_i + (q_{i+1} − q_i) s(t/T), s(u) = 10u³ − 15u⁴ + 6u⁵
(rest at each waypoint), followed by a dwell; the same law as `t3kr.serial.reference`,
without a serial arm's limits, for the closed-loop robots of `t3kr.model.mechanism`.
"""

from __future__ import annotations

import math

import numpy as np

from t3kr.control import JointReference
from t3kr.errors import ParameterError


def rest_to_rest_moves(waypoints, move_time: float, dt: float, dwell: float = 0.0) -> JointReference:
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
    for label, value in (("move_time", move_time), ("dt", dt)):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(f"{label} must be > 0 s, got {value!r}")
    if not (math.isfinite(dwell) and dwell >= 0):
        raise ParameterError(f"dwell must be >= 0 s, got {dwell!r}")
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
