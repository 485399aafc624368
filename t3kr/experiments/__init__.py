"""Closed-loop experiments: the simulator, run records and their indices, the paper's scenarios.

One concept per module: `simulation` (`simulate`: a plant, a controller, a reference, a
sensor → a `Run`), `run` (the `Run` record, its indices, saving and loading), `conditions`
(the `Conditions` of a run), `controllers` (a controller's label and factory from its name or
import path), `task` (`Task`: what a controller runs on, for any robot), `scenarios` (the
paper's Scenarios 1 and 2, `Scenario.task()`), `joint_task` (`rest_to_rest_task`: joint moves
on any closed-loop robot), `gain_sets` (gain sets as
JSON-ready data) and `figures` (the paper's figures from runs); the subpackages `campaign`
(Monte-Carlo campaigns on Dask, extra `[campaign]`) and `tuning` (Optuna studies, extra
`[tune]`) are imported on their own.

Layer: imports `t3kr.errors`, `t3kr.control`, `t3kr.model`, `t3kr.serial` and
`t3kr.trajectory`; `t3kr.identification`, `t3kr.viewer`, `t3kr.jobs` and `t3kr.cli` build on it.
"""

from t3kr.experiments.controllers import ControllerChoice, resolve_controller
from t3kr.experiments.gain_sets import gains_dict
from t3kr.experiments.run import Indices, Run, improvement
from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Conditions, Scenario
from t3kr.experiments.simulation import Saturation, Sensor, simulate
from t3kr.experiments.task import Task

__all__ = [
    "PAPER_CONTROLLERS",
    "Conditions",
    "ControllerChoice",
    "Indices",
    "Run",
    "Saturation",
    "Scenario",
    "Sensor",
    "Task",
    "gains_dict",
    "improvement",
    "resolve_controller",
    "simulate",
]
