"""Joint-space references for a serial arm: rest-to-rest quintic moves through waypoints.

Each move from waypoint q_i to q_{i+1} is q(t) = q_i + (q_{i+1} − q_i) s(t/T),
s(u) = 10u³ − 15u⁴ + 6u⁵, so position, velocity and acceleration are continuous and the
arm is at rest (q̇ = q̈ = 0) at every waypoint; each move is followed by a dwell. Peak
rate and acceleration of a move of Δ in T: 15Δ/(8T) and 10Δ/(√3 T²).

Timeline: move i (0-based) starts at i (T + dwell) and arrives at i (T + dwell) + T
(`arrival_times`); the reference ends at the end of the last dwell.
"""

from __future__ import annotations

import numpy as np

from t3kr import checks
from t3kr.control import JointReference
from t3kr.control.reference import rest_to_rest_moves
from t3kr.errors import ParameterError
from t3kr.serial.robot import SerialRobot


def arrival_times(n_moves: int, move_time: float, dwell: float = 0.0) -> np.ndarray:
    """Times [s] at which each move reaches its waypoint, shape (n_moves,)."""
    return np.arange(n_moves) * (move_time + dwell) + move_time


def point_to_point_reference(
    robot: SerialRobot, waypoints: np.ndarray, move_time: float, dt: float, dwell: float = 0.0
) -> JointReference:
    """Rest-to-rest quintic moves through `waypoints`, sampled at the control period.

    Args:
        robot: the arm; the reference is checked against its position and rate limits.
        waypoints: joint positions [rad or m], shape (K, n), K >= 2; row 0 is the start.
        move_time: duration T of each move [s], > 0.
        dt: control period [s], > 0.
        dwell: rest after each move [s], >= 0.

    Returns:
        The reference, N = round(duration / dt) + 1 samples from t = 0, with
        duration = (K − 1)(T + dwell).

    Raises:
        ParameterError: bad shapes or durations, or the reference leaves the joint's
            position or rate limits (the message names the joint, the time and the limit).
    """
    waypoints = np.asarray(waypoints, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[0] < 2 or waypoints.shape[1] != robot.n:
        raise ParameterError(
            f"{robot.name}: waypoints must have shape (K, {robot.n}) with K >= 2, got {waypoints.shape}"
        )
    if not np.all(np.isfinite(waypoints)):
        raise ParameterError(f"{robot.name}: waypoints must be finite")
    move_time, dt = checks.positive("move_time", move_time, "s"), checks.positive("dt", dt, "s")
    dwell = checks.nonnegative("dwell", dwell, "s")
    reference = rest_to_rest_moves(waypoints, move_time, dt, dwell)
    check_within_limits(robot, reference)
    return reference


def check_within_limits(robot: SerialRobot, reference: JointReference) -> None:
    """Check a reference against the arm's position and rate limits.

    Raises:
        ParameterError: a joint leaves its range or exceeds its rate limit (the message
            names the joint, the first sample's time, the value and the limit).
    """
    if reference.n != robot.n:
        raise ParameterError(f"{robot.name}: the reference has {reference.n} joints, the robot {robot.n}")
    checks = (
        ("position", reference.q < robot.lower_limit, reference.q, robot.lower_limit),
        ("position", reference.q > robot.upper_limit, reference.q, robot.upper_limit),
        ("rate", np.abs(reference.qd) > robot.velocity_limit, reference.qd, robot.velocity_limit),
    )
    for what, violated, values, limits in checks:
        if violated.any():
            k, j = (int(i) for i in np.argwhere(violated)[0])
            raise ParameterError(
                f"{robot.name}: the reference leaves the {what} limit of joint {robot.joint_names[j]!r} at "
                f"t = {reference.t[k]:.4f} s: {values[k, j]:.4g} against the limit {limits[j]:.4g}"
            )
