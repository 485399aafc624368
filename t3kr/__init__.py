"""T3KR: control research toolkit for a Delta-like parallel robot with four actuators.

Quick start:
    >>> import t3kr
    >>> robot = t3kr.T3KR()
    >>> q = robot.inverse_kinematics([0.0, 0.0, -0.9, 0.0])
"""

from t3kr.codourey import CodoureyModel
from t3kr.errors import (
    DivergenceError,
    ModelFileError,
    ParameterError,
    RunFileError,
    SingularityError,
    T3KRError,
    WorkspaceError,
)
from t3kr.parameters import Drive, Geometry, Inertias, RobotParameters
from t3kr.plant import T3KRPlant
from t3kr.robot import T3KR
from t3kr.simulation import Saturation, Sensor, simulate

__all__ = [
    "CodoureyModel",
    "DivergenceError",
    "Drive",
    "Geometry",
    "Inertias",
    "ModelFileError",
    "ParameterError",
    "RobotParameters",
    "RunFileError",
    "Saturation",
    "Sensor",
    "SingularityError",
    "T3KR",
    "T3KRError",
    "T3KRPlant",
    "WorkspaceError",
    "simulate",
]
