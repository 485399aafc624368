"""T3KR: control research toolkit for a Delta-like parallel robot with four actuators.

Quick start:
    >>> import t3kr
    >>> robot = t3kr.T3KR()
    >>> q = robot.inverse_kinematics([0.0, 0.0, -0.9, 0.0])
    >>> run = t3kr.Scenario(1).run("irc", seed=0)     # the paper's Scenario 1, 4.2 G
    >>> run.indices().rmse_x_mm
    >>> task = t3kr.Scenario(1).task()                 # the same, as a `t3kr.Task` value
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _distribution_version

from t3kr.engine.friction import FrictionCompensated, JointFriction
from t3kr.engine.loading import load_closed_loop
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.engine.protocol import Plant
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.errors import (
    DivergenceError,
    ModelFileError,
    ParameterError,
    RunFileError,
    SingularityError,
    T3KRError,
    WorkspaceError,
)
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.disturbance import Disturbance
from t3kr.experiments.joint_task import rest_to_rest_task
from t3kr.experiments.presets import preset_conditions
from t3kr.experiments.run import Run
from t3kr.experiments.scenarios import Conditions, Scenario
from t3kr.experiments.simulation import Saturation, Sensor, simulate
from t3kr.experiments.task import Task
from t3kr.model.codourey import CodoureyModel
from t3kr.model.parameters import Drive, Geometry, Inertias, RobotParameters
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR

try:
    __version__: str = _distribution_version("t3kr")
    """The installed distribution's version; it is written once, in pyproject.toml."""
except PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"

__all__ = [
    "ClosedLoopPlant",
    "ClosedLoopRobot",
    "Actuator",
    "CodoureyModel",
    "Conditions",
    "DivergenceError",
    "Disturbance",
    "Drive",
    "FrictionCompensated",
    "Geometry",
    "Inertias",
    "JointFriction",
    "ModelFileError",
    "ParameterError",
    "Plant",
    "RobotParameters",
    "Run",
    "RunFileError",
    "Saturation",
    "Scenario",
    "Sensor",
    "SingularityError",
    "T3KR",
    "T3KRError",
    "T3KRPlant",
    "Task",
    "WorkspaceError",
    "load_closed_loop",
    "preset_conditions",
    "rest_to_rest_task",
    "simulate",
]
