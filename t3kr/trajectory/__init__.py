"""Cartesian motion profiles and the pick-and-throw task.

Layer: imports `t3kr.errors`, `t3kr.control` (the joint reference it samples) and
`t3kr.model` (inverse kinematics); `t3kr.experiments` and above build on it.
"""

from t3kr.trajectory.ballistics import (
    GRAVITY,
    Throw,
    ballistic_position,
    ballistic_velocity,
    landing_error,
    landing_point,
    release_for_target,
)
from t3kr.trajectory.joint_moves import rest_to_rest_moves
from t3kr.trajectory.path import CartesianPath, Dwell, LinearSegment, PathEvent, Segment
from t3kr.trajectory.scurve import MotionLimits, SCurve, min_distance

__all__ = [
    "GRAVITY",
    "CartesianPath",
    "Dwell",
    "LinearSegment",
    "MotionLimits",
    "PathEvent",
    "SCurve",
    "Segment",
    "Throw",
    "ballistic_position",
    "ballistic_velocity",
    "landing_error",
    "landing_point",
    "min_distance",
    "release_for_target",
    "rest_to_rest_moves",
]
