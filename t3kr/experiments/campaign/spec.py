"""A campaign's specification: the TOML file, validated once at the boundary.

    scenario = 1                              # 1: 4.2 G, 2: 9 G; or task = "pkg.module:callable", or [robot] + [task]
    controllers = ["IRC", "FF-RISE", "FF-ST-SMC"]    # or a plug-in's "package.module:Class"
    samples = 333                             # sampled conditions; each runs every controller
    seed = 0
    preset = "paper"                          # optional
    reference = "FF-RISE"                     # optional: paired statistics against it (default: the first)

    [vary]                                    # any `Conditions` field or task parameter, by name
    rear_arm_inertia_error = {uniform = [-0.25, 0.25]}
    noise_std = {loguniform = [1e-7, 1e-5]}

    [fixed]                                   # any other `Conditions` field or task parameter
    control_rate = 1000.0

The task (`scenario`, `task`, `[robot]` + `[task]`) and its parameters: `task_source`.

Other optional keys: `gains` (a JSON file of gains per controller, like `t3kr run --gains`,
relative to the spec file, or a table `[gains.IRC]`), `samples_per_task` (samples sent to a
worker at once, default 1), `bootstrap_resamples` (default 2000), `description`.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the `campaign` extra installs tomli
    import tomli as tomllib

from t3kr import checks
from t3kr.errors import ParameterError
from t3kr.experiments.campaign.robot_table import robot_source
from t3kr.experiments.campaign.sampling import Distribution, parse_distribution
from t3kr.experiments.campaign.spec_values import coerce, condition_fields, gains_table, preset_conditions
from t3kr.experiments.campaign.task_source import (
    CONDITION_ROLES,
    TaskSource,
    call_task,
    callable_source,
    scenario_source,
    with_roles,
)
from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.joint_task import T3KR_ONLY_CONDITIONS, unsupported_conditions
from t3kr.experiments.scenarios import Conditions

SPEC_KEYS = (
    "scenario",
    "task",
    "robot",
    "controllers",
    "samples",
    "seed",
    "preset",
    "reference",
    "gains",
    "samples_per_task",
    "bootstrap_resamples",
    "description",
    "vary",
    "fixed",
)
"""Top-level keys of a campaign file."""

REQUIRED_KEYS = ("controllers", "samples", "seed")


def _integer(document: Mapping, key: str, low: int) -> int:
    return checks.integer(key, document[key], low=low)


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign (see the module docstring for the file).

    Attributes:
        scenario: 1 (4.2 G) or 2 (9 G), or None for another task.
        controllers: labels ("IRC", "FF-RISE", …, a plug-in's `name`), each run on every sample.
        samples: number of sampled conditions (runs = samples × controllers).
        seed: campaign seed; sample i's draw depends only on (seed, i).
        vary: {Conditions field: Distribution}.
        fixed: {Conditions field: value}, on top of the preset.
        preset: preset name ("paper" …) or None (the defaults).
        reference: the controller the others are paired against.
        gains: {controller: {gain: value}} overriding Table 2's.
        samples_per_task: samples a worker runs per task (all their controllers).
        bootstrap_resamples: resamples of the bootstrap intervals.
        description: free text, copied into the report.
        source: the task and its parameters (the scenario's if None and `scenario` is given).
        plugins: {label: "package.module:Class"} of the controllers named by import path.
    """

    scenario: int | None
    controllers: tuple[str, ...]
    samples: int
    seed: int
    vary: dict[str, Distribution] = dataclasses.field(default_factory=dict)
    fixed: dict[str, Any] = dataclasses.field(default_factory=dict)
    preset: str | None = None
    reference: str = ""
    gains: dict[str, dict[str, float]] = dataclasses.field(default_factory=dict)
    samples_per_task: int = 1
    bootstrap_resamples: int = 2000
    description: str = ""
    source: TaskSource | None = None
    plugins: dict[str, str] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.source is None:
            object.__setattr__(self, "source", scenario_source(self.scenario))

    @property
    def task(self) -> TaskSource:
        """The task source (`source`, never None once built)."""
        return cast(TaskSource, self.source)

    def base_conditions(self) -> Conditions:
        """The preset's conditions with the fixed `Conditions` values: every sample starts from them."""
        fields = condition_fields()
        fixed = {key: value for key, value in self.fixed.items() if key in fields}
        return dataclasses.replace(preset_conditions(self.preset), **fixed)

    def fixed_parameters(self) -> dict[str, Any]:
        """The fixed values of the task's own parameters (not `Conditions` fields)."""
        return {key: value for key, value in self.fixed.items() if key not in condition_fields()}

    def field_kind(self, key: str) -> str:
        """The kind of a `[vary]` or `[fixed]` name: a `Conditions` field's, or "float"/"any" for a task parameter."""
        fields = condition_fields()
        if key in fields:
            return fields[key]
        parameter = self.task.parameter(key)
        return "float" if parameter is not None and parameter.numeric else "any"

    def roles(self) -> dict[str, str]:
        """What each varied and fixed quantity shapes: "plant", "model", "task", "sensor", "drive", "controller"."""
        roles = {}
        for key in [*self.vary, *self.fixed]:
            parameter = self.task.parameter(key)
            roles[key] = parameter.role if parameter is not None else CONDITION_ROLES.get(key, "conditions")
        return roles

    @property
    def runs(self) -> int:
        """Number of runs: samples × controllers."""
        return self.samples * len(self.controllers)

    def as_dict(self) -> dict:
        """JSON-ready form (stored as DIR/spec.json; `--resume` checks it is unchanged).

        A plug-in is written by its path, so that `from_dict` reads the form back.
        """
        values = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        values["controllers"] = [self.plugins.get(name, name) for name in self.controllers]
        del values["source"], values["plugins"]
        source = self.task
        if source.kind != "scenario":
            del values["scenario"]
        if source.kind == "callable":
            values["task"] = source.target
        elif source.kind != "scenario":
            values["robot"] = {"urdf": source.urdf, "closures": source.closures}
            if source.end_frame is not None:
                values["robot"]["end_frame"] = source.end_frame
            values["task"] = {
                "kind": source.kind,
                "waypoints": [list(row) for row in source.waypoints],
                "move_time": source.move_time,
                "dwell": source.dwell,
            }
        values["vary"] = {key: distribution.as_dict() for key, distribution in self.vary.items()}
        values["fixed"] = {key: list(value) if isinstance(value, tuple) else value for key, value in self.fixed.items()}
        return json.loads(json.dumps(values))

    @classmethod
    def from_dict(cls, document: Mapping[str, Any], base: Path = Path()) -> CampaignSpec:
        """Validate a parsed campaign file.

        Args:
            document: the TOML document as a mapping.
            base: folder that relative paths (the gains file, the robot's files) start from.

        Raises:
            ParameterError: an unknown or missing key, a bad distribution, an impossible
                value; the one-line message names the key.
        """
        unknown = [key for key in document if key not in SPEC_KEYS]
        if unknown:
            raise ParameterError(f"{unknown[0]}: unknown key in a campaign spec; valid: {', '.join(SPEC_KEYS)}")
        missing = [key for key in REQUIRED_KEYS if key not in document]
        if missing:
            raise ParameterError(f"{missing[0]}: required key missing from the campaign spec")
        source = _task_source(document, base)
        names = document["controllers"]
        if not (isinstance(names, list) and names and all(isinstance(name, str) for name in names)):
            raise ParameterError(f"controllers: expected a non-empty list of names, got {names!r}")
        try:
            choices = [resolve_controller(name) for name in names]
        except ParameterError as error:
            raise ParameterError(f"controllers: {error}") from None
        controllers = tuple(choice.label for choice in choices)
        plugins = {choice.label: choice.source for choice in choices if choice.is_plugin}
        if len(set(controllers)) != len(controllers):
            raise ParameterError(f"controllers: each controller once, got {names!r}")
        try:
            reference = resolve_controller(document.get("reference", controllers[0]), plugins).label
        except ParameterError as error:
            raise ParameterError(f"reference: {error}") from None
        if reference not in controllers:
            raise ParameterError(f"reference: {reference!r} is not one of the controllers {list(controllers)}")
        preset = document.get("preset")
        if preset is not None and not isinstance(preset, str):
            raise ParameterError(f"preset: expected a name, got {preset!r}")
        base_conditions = preset_conditions(preset)
        fields = condition_fields()
        fixed = _fixed(document.get("fixed", {}), fields, base_conditions, source)
        start = dataclasses.replace(base_conditions, **{key: value for key, value in fixed.items() if key in fields})
        vary = _vary(document.get("vary", {}), fields, fixed, start, source)
        if source.kind == "callable":
            source = _checked_callable(source, start, fixed, vary)
        if source.kind == "rest_to_rest":
            _check_t3kr_only(start, vary, fixed, source)
        return cls(
            scenario=source.scenario,
            controllers=controllers,
            samples=_integer(document, "samples", 1),
            seed=_integer(document, "seed", 0),
            vary=vary,
            fixed=fixed,
            preset=preset,
            reference=reference,
            gains=gains_table(document.get("gains", {}), base, controllers, plugins),
            samples_per_task=_integer(document, "samples_per_task", 1) if "samples_per_task" in document else 1,
            bootstrap_resamples=_integer(document, "bootstrap_resamples", 100)
            if "bootstrap_resamples" in document
            else 2000,
            description=str(document.get("description", "")),
            source=source,
            plugins=plugins,
        )


def _task_source(document: Mapping, base: Path) -> TaskSource:
    """The task of a spec: `scenario`, `task` (an import path) or `[robot]` with `[task]`."""
    given = [key for key in ("scenario", "task", "robot") if key in document]
    if "scenario" in given and len(given) > 1:
        other = given[1]
        raise ParameterError(
            f"scenario and {other}: both given ({document['scenario']!r} and {document[other]!r}); a spec names "
            "one task: scenario = 1|2, task = 'package.module:callable', or a [robot] table with a [task] table"
        )
    if not given:
        raise ParameterError(
            "scenario: required key missing from the campaign spec (or task = 'package.module:callable', or a "
            "[robot] table with a [task] table)"
        )
    if given == ["scenario"]:
        return scenario_source(document["scenario"])
    if "robot" in document:
        if "task" not in document:
            raise ParameterError("robot: a [robot] table needs a [task] table (kind = 'rest_to_rest', waypoints, ...)")
        return robot_source(document["robot"], document["task"], base)
    task = document["task"]
    if isinstance(task, Mapping):
        raise ParameterError(f"task: a [task] table needs a [robot] table (urdf, closures), got task = {dict(task)!r}")
    return callable_source(task)


def _check_t3kr_only(start: Conditions, vary: dict, fixed: dict, source: TaskSource) -> None:
    """Refuse the T3KR-only conditions (friction, model errors, throws, ...) for joint moves on another robot."""
    varied = [key for key in vary if key in T3KR_ONLY_CONDITIONS]
    for key in varied + unsupported_conditions(start):
        table = "vary" if key in vary else "fixed" if key in fixed else "preset"
        raise ParameterError(
            f"{table}.{key}: a condition of the T3KR's scenarios only, not of {source.label} "
            f"(value {getattr(start, key)!r}); valid for this task: its own parameters and the other Conditions fields"
        )


def _checked_callable(source: TaskSource, start: Conditions, fixed: dict, vary: dict) -> TaskSource:
    """Call the task once (fixed values, each varied one at its first extreme); its roles from the Task."""
    values = {key: value for key, value in fixed.items() if source.parameter(key) is not None}
    values.update({key: dist.extremes()[0] for key, dist in vary.items() if source.parameter(key) is not None})
    return with_roles(source, call_task(source.target, start, values))


def _table(document: Any, name: str) -> Mapping:
    if not isinstance(document, Mapping):
        raise ParameterError(f"{name}: expected a table, got {document!r}")
    return document


def _valid_names(fields: dict[str, str], source: TaskSource) -> str:
    own = [parameter.name for parameter in source.parameters]
    return f"valid: the task's {', '.join(own) or '(none)'}; a Conditions field: {', '.join(fields)}"


def _fixed(document: Any, fields: dict[str, str], base: Conditions, source: TaskSource) -> dict[str, Any]:
    fixed = {}
    for key, value in _table(document, "fixed").items():
        parameter = source.parameter(key)
        if parameter is not None:
            fixed[key] = parameter.check(f"fixed.{key}", value)
            continue
        if key not in fields:
            raise ParameterError(f"fixed.{key}: unknown condition or task parameter; {_valid_names(fields, source)}")
        fixed[key] = coerce(f"fixed.{key}", value, fields[key])
        try:
            dataclasses.replace(base, **{key: fixed[key]})
        except ParameterError as error:
            raise ParameterError(f"fixed.{key}: {error}") from None
    return fixed


def _vary(
    document: Any, fields: dict[str, str], fixed: dict, start: Conditions, source: TaskSource
) -> dict[str, Distribution]:
    vary = {}
    for key, value in _table(document, "vary").items():
        parameter = source.parameter(key)
        if parameter is None and key not in fields:
            raise ParameterError(f"vary.{key}: unknown condition or task parameter; {_valid_names(fields, source)}")
        if key in fixed:
            raise ParameterError(f"vary.{key}: also in [fixed]; a field is either fixed or varied")
        if parameter is not None:
            distribution = parse_distribution(key, value, numeric=parameter.numeric)
            for extreme in distribution.extremes():
                parameter.check(f"vary.{key}: {distribution.kind} reaches {extreme!r}", extreme)
            vary[key] = distribution
            continue
        distribution = parse_distribution(key, value, numeric=fields[key] == "float")
        if distribution.kind == "choice":
            choices = tuple(coerce(f"vary.{key}", item, fields[key]) for item in distribution.parameters)
            distribution = Distribution("choice", choices)
        for extreme in distribution.extremes():
            try:
                dataclasses.replace(start, **{key: extreme})
            except ParameterError as error:
                raise ParameterError(f"vary.{key}: {distribution.kind} reaches {extreme!r}: {error}") from None
        vary[key] = distribution
    return vary


def load_spec(path: Path) -> CampaignSpec:
    """Read and validate a campaign TOML file.

    Raises:
        ParameterError: the file is missing or not TOML, or any `CampaignSpec.from_dict` error.
    """
    path = Path(path)
    try:
        document = tomllib.loads(path.read_text())
    except OSError as error:
        raise ParameterError(f"cannot read the campaign spec {path}: {error.strerror or error}") from None
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"campaign spec {path} is not valid TOML: {error}") from None
    return CampaignSpec.from_dict(document, base=path.parent)
