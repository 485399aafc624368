"""Where a campaign's task comes from, and the names its `[vary]` and `[fixed]` tables take.

A campaign (or a tuning spec) names its task in one of three ways:

    scenario = 1                                  # the T3KR's Scenario 1 (4.2 G) or 2 (9 G)

    task = "my_package.tasks:my_task"             # any callable returning a `t3kr.Task`

    [robot]                                       # any closed-loop robot of a URDF ...
    urdf = "../urdf/examples/five_bar.urdf"       # paths relative to the spec file
    closures = "../urdf/examples/five_bar_3d.yaml"
    end_frame = "tip_1"                           # optional
    [task]                                        # ... with joint moves through waypoints
    kind = "rest_to_rest"
    waypoints = [[0.0, 0.0], [0.35, -0.15], [0.0, 0.0]]   # rad, one row per waypoint
    move_time = 0.4                               # s, each move
    dwell = 0.1                                   # s, rest after each move (default 0)

Besides `Conditions`' fields, `[vary]` and `[fixed]` take the task's own parameters
(`TaskSource.parameters`), each with its role: "task" (the reference and events), "plant"
(the true robot) or "model" (the controllers' model):

- scenario: `acceleration_g` (task) and `mass_scale.<group>` (plant) for the groups
  actuators, rear_arms, forearms and plate (`RobotParameters.with_body_mass_scales`);
- rest_to_rest: `move_time`, `dwell` (task), `payload_mass` (plant), and per link with a mass
  `link_mass_scale.<link>` (plant) and `model_link_mass_scale.<link>` (model);
- a callable: its keyword parameters (other than `conditions`, which it is given if it takes
  it); their roles are those of the returned task's `parameter_roles`.

Tasks are built once per worker process and key of values (`build_task`), like the scenarios.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from t3kr import checks
from t3kr.errors import ParameterError
from t3kr.experiments.conditions import Conditions
from t3kr.experiments.joint_task import rest_to_rest_task
from t3kr.experiments.scenarios import BODY_GROUPS, Scenario
from t3kr.experiments.task import Task

TASK_KINDS = ("rest_to_rest",)
"""Kinds of a `[task]` table."""

CONDITION_ROLES = {
    **dict.fromkeys(
        ("inertia_error", "ff_model", "identified_theta", "identified_friction", "actuator_inertia_error",
         "rear_arm_inertia_error", "forearm_inertia_error", "plate_inertia_error"),
        "model",
    ),
    **dict.fromkeys(
        ("plant", "plant_step", "friction_coulomb", "friction_viscous", "friction_stribeck", "friction_smoothing",
         "passive_viscous", "gear_efficiency", "gear_ratio", "disturbance_force", "disturbance_start",
         "disturbance_duration", "payload_masses", "payload_mass_error", "plant_actuator_inertia_error",
         "plant_rear_arm_mass_error", "plant_forearm_mass_error", "plant_plate_mass_error"),
        "plant",
    ),
    **dict.fromkeys(("noise_std", "encoder_bits"), "sensor"),
    **dict.fromkeys(("delay_periods", "current_bandwidth_hz", "saturation"), "drive"),
    **dict.fromkeys(
        ("control_rate", "estimator_input", "estimator_input_term", "feedforward_offset"), "controller"
    ),
    **dict.fromkeys(("duration", "preset"), "task"),
}  # fmt: skip
"""Each `Conditions` field → what it shapes: "plant" (the true robot), "model" (the controllers'
model), "sensor", "drive", "controller" (its rate and discretisation) or "task"."""


@dataclass(frozen=True)
class TaskParameter:
    """One named parameter of a task.

    Attributes:
        name: its name in `[vary]` and `[fixed]`.
        role: "task", "plant" or "model".
        low: the value must be > low (or >= low if `inclusive`); None: any number.
        inclusive: whether `low` itself is allowed.
        numeric: whether it takes a number (else any TOML value, e.g. for a callable).
    """

    name: str
    role: str
    low: float | None = 0.0
    inclusive: bool = False
    numeric: bool = True

    def check(self, where: str, value: Any) -> Any:
        """`value` as the parameter takes it (a float if numeric).

        Raises:
            ParameterError: not a finite number, or below the bound; names `where` and the value.
        """
        if not self.numeric:
            return value
        return checks.real(where, value, low=self.low, low_open=not self.inclusive)


@dataclass(frozen=True)
class TaskSource:
    """A campaign's task, as read from its spec (picklable: it travels to the workers).

    Attributes:
        kind: "scenario", "callable" or "rest_to_rest".
        scenario: 1 or 2 for kind "scenario".
        target: "package.module:callable" for kind "callable".
        urdf: the robot's URDF, an absolute path (kind "rest_to_rest").
        closures: its closure file, an absolute path.
        end_frame: the robot's end frame, or None (the first closure's first frame).
        waypoints: actuated joint positions [rad], one row per waypoint.
        move_time: duration of each move [s].
        dwell: rest after each move [s].
        parameters: the named parameters the task takes.
    """

    kind: str
    scenario: int | None = None
    target: str = ""
    urdf: str = ""
    closures: str = ""
    end_frame: str | None = None
    waypoints: tuple[tuple[float, ...], ...] = ()
    move_time: float = 0.0
    dwell: float = 0.0
    parameters: tuple[TaskParameter, ...] = ()

    def parameter(self, name: str) -> TaskParameter | None:
        """The task parameter `name`, or None."""
        return next((parameter for parameter in self.parameters if parameter.name == name), None)

    @property
    def label(self) -> str:
        """A short description for reports ("scenario 1", "rest_to_rest on five_bar.urdf", …)."""
        if self.kind == "scenario":
            return f"scenario {self.scenario}"
        if self.kind == "callable":
            return f"task {self.target}"
        return f"{self.kind} on {Path(self.urdf).name}"

    def as_dict(self) -> dict:
        """JSON-ready form (the parameters by name → role)."""
        values = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        values["waypoints"] = [list(row) for row in self.waypoints]
        values["parameters"] = {parameter.name: parameter.role for parameter in self.parameters}
        return values

    def build(self, conditions: Conditions, values: Mapping[str, Any]) -> Task:
        """The task under `conditions` with parameter `values` (cached per process; see `build_task`)."""
        return build_task(self, conditions, values)


def scenario_source(number: Any) -> TaskSource:
    """The source of the T3KR's scenario `number` (1 or 2).

    Raises:
        ParameterError: `number` is not 1 or 2.
    """
    if number not in (1, 2) or isinstance(number, bool):
        raise ParameterError(f"scenario: expected 1 (4.2 G) or 2 (9 G), got {number!r}")
    parameters = (TaskParameter("acceleration_g", "task"),) + tuple(
        TaskParameter(f"mass_scale.{group}", "plant") for group in BODY_GROUPS
    )
    return TaskSource("scenario", scenario=number, parameters=parameters)


def import_callable(target: Any, where: str = "task") -> Callable[..., Any]:
    """The callable named "package.module:attribute".

    Raises:
        ParameterError: not of that form, the module does not import, or no such callable.
    """
    if not isinstance(target, str) or target.count(":") != 1 or not all(target.split(":")):
        raise ParameterError(f"{where}: expected 'package.module:callable', got {target!r}")
    module_name, attribute = target.split(":")
    try:
        module = importlib.import_module(module_name)
    except Exception as error:  # noqa: BLE001 - any import failure is the plug-in's, named here
        raise ParameterError(
            f"{where} = {target!r}: cannot import {module_name!r} ({type(error).__name__}: {error})"
        ) from None
    value: Any = module
    for part in attribute.split("."):
        value = getattr(value, part, None)
    if not callable(value):
        raise ParameterError(f"{where} = {target!r}: {module_name!r} has no callable {attribute!r}")
    return value


def callable_source(target: Any) -> TaskSource:
    """The source of a task callable: its keyword parameters are the task's parameters."""
    function = import_callable(target)
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):
        return TaskSource("callable", target=target)
    parameters = []
    for parameter in signature.parameters.values():
        if parameter.name == "conditions" or parameter.kind in (parameter.VAR_POSITIONAL, parameter.VAR_KEYWORD):
            continue
        default = parameter.default
        numeric = default is parameter.empty or (isinstance(default, (int, float)) and not isinstance(default, bool))
        parameters.append(TaskParameter(parameter.name, "task", low=None, numeric=numeric))
    return TaskSource("callable", target=target, parameters=tuple(parameters))


def with_roles(source: TaskSource, task: Task) -> TaskSource:
    """`source` with its parameters' roles read from a task it built (`Task.parameter_roles`)."""
    parameters = tuple(dataclasses.replace(p, role=task.role(p.name)) for p in source.parameters)
    return dataclasses.replace(source, parameters=parameters)


@functools.lru_cache(maxsize=4)
def load_robot(urdf: str, closures: str, end_frame: str | None):
    """The closed-loop robot of these files, loaded once per process."""
    from t3kr.engine.loading import load_closed_loop

    return load_closed_loop(urdf, closures, end_frame=end_frame)


MODEL_AND_RUN_FIELDS = frozenset(
    {
        "noise_std",
        "inertia_error",
        "saturation",
        "ff_model",
        "plant_step",
        "plant",
        "identified_theta",
        "actuator_inertia_error",
        "rear_arm_inertia_error",
        "forearm_inertia_error",
        "plate_inertia_error",
        "preset",
        "friction_coulomb",
        "friction_viscous",
        "friction_stribeck",
        "friction_smoothing",
        "passive_viscous",
        "gear_efficiency",
        "encoder_bits",
        "delay_periods",
        "current_bandwidth_hz",
        "disturbance_force",
        "disturbance_start",
        "disturbance_duration",
        "estimator_input",
        "estimator_input_term",
        "feedforward_offset",
        "identified_friction",
        "payload_mass_error",
        "plant_actuator_inertia_error",
        "plant_rear_arm_mass_error",
        "plant_forearm_mass_error",
        "plant_plate_mass_error",
    }
)
"""Condition fields that shape neither the nominal robot, nor the plan, nor the reference (the
plant errors are applied when the task is built, `Scenario.task`): samples that
differ only in these share one scenario per worker (`Scenario.with_model_conditions`). A field
not listed (e.g. one added to `Conditions` later) rebuilds the scenario: slower, never wrong."""


@functools.lru_cache(maxsize=8)
def _shared_scenario(number: int, shared: Conditions, acceleration_g: float | None = None) -> Scenario:
    """The scenario a worker process builds once per (number, conditions that shape the reference)."""
    return Scenario(number, shared, acceleration_g=acceleration_g)


def scenario_for(number: int, conditions: Conditions, acceleration_g: float | None = None) -> Scenario:
    """Scenario `number` under `conditions`, built from this process's cached one when possible."""
    defaults = Conditions()
    shared = dataclasses.replace(conditions, **{key: getattr(defaults, key) for key in MODEL_AND_RUN_FIELDS})
    try:
        hash(shared)
    except TypeError:  # a field value that cannot be a cache key: no sharing, still correct
        return Scenario(number, conditions, acceleration_g=acceleration_g)
    return _shared_scenario(number, shared, acceleration_g).with_model_conditions(conditions)


def build_task(source: TaskSource, conditions: Conditions, values: Mapping[str, Any]) -> Task:
    """The task of `source` under `conditions` with the task parameters `values`.

    Raises:
        ParameterError: an unknown parameter, or a callable that fails or returns no `Task`.
    """
    unknown = [key for key in values if source.parameter(key) is None]
    if unknown:
        valid = ", ".join(parameter.name for parameter in source.parameters) or "none"
        raise ParameterError(f"{source.label}: unknown task parameter {unknown[0]!r}; valid: {valid}")
    if source.kind == "scenario":
        assert source.scenario is not None
        scenario = scenario_for(source.scenario, conditions, values.get("acceleration_g"))
        scales = {key.split(".", 1)[1]: value for key, value in values.items() if key.startswith("mass_scale.")}
        return scenario.task(scales)
    if source.kind == "rest_to_rest":
        robot = load_robot(source.urdf, source.closures, source.end_frame)
        return rest_to_rest_task(robot, source.waypoints, source.move_time, source.dwell, conditions, values)
    return call_task(source.target, conditions, values)


def call_task(target: str, conditions: Conditions, values: Mapping[str, Any]) -> Task:
    """`target(**values)` (with `conditions=` if it takes it), checked to be a `Task`.

    Raises:
        ParameterError: the callable does not import, raises, or returns something else than a Task.
    """
    function = import_callable(target)
    keywords = dict(values)
    try:
        if "conditions" in inspect.signature(function).parameters:
            keywords["conditions"] = conditions
    except (TypeError, ValueError):
        pass
    try:
        task = function(**keywords)
    except Exception as error:  # noqa: BLE001 - a failing plug-in is named, with its error
        raise ParameterError(f"task = {target!r} failed with {dict(values)}: {type(error).__name__}: {error}") from None
    if not isinstance(task, Task):
        raise ParameterError(f"task = {target!r} returned {type(task).__name__}, expected a t3kr.Task")
    return task
