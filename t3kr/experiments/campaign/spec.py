"""A campaign's specification: the TOML file, validated once at the boundary.

    scenario = 1                              # 1: 4.2 G, 2: 9 G
    controllers = ["IRC", "FF-RISE", "FF-ST-SMC"]    # or a plug-in's "package.module:Class"
    samples = 333                             # sampled conditions; each runs every controller
    seed = 0
    preset = "paper"                          # optional
    reference = "FF-RISE"                     # optional: paired statistics against it (default: the first)

    [vary]                                    # any `Conditions` field, by name
    rear_arm_inertia_error = {uniform = [-0.25, 0.25]}
    noise_std = {loguniform = [1e-7, 1e-5]}

    [fixed]                                   # any other `Conditions` field
    control_rate = 1000.0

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
from typing import Any

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the `campaign` extra installs tomli
    import tomli as tomllib

from t3kr.errors import ParameterError
from t3kr.experiments.campaign.sampling import Distribution, parse_distribution
from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.gains_file import load_gains
from t3kr.experiments.scenarios import Conditions

SPEC_KEYS = (
    "scenario",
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

REQUIRED_KEYS = ("scenario", "controllers", "samples", "seed")


def condition_fields() -> dict[str, str]:
    """Every `Conditions` field a campaign can fix or vary → its kind ("float", "int", "bool", "str", "tuple").

    Read from the dataclass, so fields added to `Conditions` become variable by name.
    """
    kinds = {}
    for field in dataclasses.fields(Conditions):
        annotation = str(field.type)
        for kind in ("tuple", "bool", "float", "int", "str"):
            if kind in annotation:
                kinds[field.name] = kind
                break
        else:
            kinds[field.name] = "any"
    return kinds


def _coerce(where: str, value: Any, kind: str) -> Any:
    if kind == "float" and not isinstance(value, bool) and isinstance(value, (int, float)):
        return float(value)
    if kind == "int" and isinstance(value, int) and not isinstance(value, bool):
        return value
    if (kind == "bool" and isinstance(value, bool)) or (kind == "str" and isinstance(value, str)) or kind == "any":
        return value
    if kind == "tuple" and isinstance(value, (list, tuple)):
        return tuple(value)
    expected = {"float": "a number", "int": "an integer", "bool": "true or false", "str": "a string"}
    raise ParameterError(f"{where}: expected {expected.get(kind, 'a list')}, got {value!r}")


def preset_conditions(name: str | None) -> Conditions:
    """The conditions of a named preset: "paper" (today's defaults) or one `t3kr.experiments.presets` defines.

    Raises:
        ParameterError: an unknown preset (names it and the valid ones).
    """
    if name is None or name == "paper":
        try:
            from t3kr.experiments import presets  # issue 12 (realism); absent before it lands
        except ImportError:
            return Conditions()
    else:
        try:
            from t3kr.experiments import presets
        except ImportError:
            raise ParameterError(f"preset: unknown preset {name!r}; valid: paper") from None
    for attribute in ("preset_conditions", "conditions", "preset"):
        function = getattr(presets, attribute, None)
        if callable(function):
            try:
                return function(name or "paper")
            except ParameterError as error:
                raise ParameterError(f"preset: {error}") from None
    table = getattr(presets, "PRESETS", {})
    if (name or "paper") not in table:
        raise ParameterError(f"preset: unknown preset {name!r}; valid: {', '.join(table) or 'paper'}")
    value = table[name or "paper"]
    return value if isinstance(value, Conditions) else Conditions(**value)


class _StubModel:
    """A 4-joint dynamics model used only to check gain names when the spec is read."""

    def M(self, q):  # noqa: N802 - the protocol's name
        return np.eye(4)

    def C(self, q, qd):  # noqa: N802
        return np.zeros((4, 4))

    def G(self, q):  # noqa: N802
        return np.zeros(4)


def _gains(
    value: Any, base: Path, controllers: tuple[str, ...], plugins: Mapping[str, str]
) -> dict[str, dict[str, float]]:
    if isinstance(value, str):
        value = load_gains((base / value).resolve(), plugins)
    if not isinstance(value, Mapping):
        raise ParameterError(f"gains: expected a JSON file name or a table per controller, got {value!r}")
    gains = {}
    for name, entry in value.items():
        entry = entry.get("tuned", entry) if isinstance(entry, Mapping) else entry
        if not isinstance(entry, Mapping):
            raise ParameterError(f"gains.{name}: expected a table of gains, got {entry!r}")
        try:
            choice = resolve_controller(name, plugins)
        except ParameterError as error:
            raise ParameterError(f"gains.{name}: {error}") from None
        if choice.label not in controllers:
            continue
        values = {key: _coerce(f"gains.{name}.{key}", number, "float") for key, number in entry.items()}
        try:
            choice.build(_StubModel(), **values)
        except (ParameterError, TypeError) as error:
            raise ParameterError(f"gains.{name}: {error}") from error
        gains[choice.label] = values
    return gains


def _integer(document: Mapping, key: str, low: int) -> int:
    value = document[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ParameterError(f"{key}: expected an integer >= {low}, got {value!r}")
    return value


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign (see the module docstring for the file).

    Attributes:
        scenario: 1 (4.2 G) or 2 (9 G).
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
        plugins: {label: "package.module:Class"} of the controllers named by import path.
    """

    scenario: int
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
    plugins: dict[str, str] = dataclasses.field(default_factory=dict)

    def base_conditions(self) -> Conditions:
        """The preset's conditions with the fixed values: every sample starts from them."""
        return dataclasses.replace(preset_conditions(self.preset), **self.fixed)

    @property
    def runs(self) -> int:
        """Number of runs: samples × controllers."""
        return self.samples * len(self.controllers)

    def as_dict(self) -> dict:
        """JSON-ready form (stored as DIR/spec.json; `--resume` checks it is unchanged).

        A plug-in is written by its path, so that `from_dict` reads the form back.
        """
        values = {
            field.name: getattr(self, field.name) for field in dataclasses.fields(self) if field.name != "plugins"
        }
        values["controllers"] = [self.plugins.get(name, name) for name in self.controllers]
        values["vary"] = {key: distribution.as_dict() for key, distribution in self.vary.items()}
        values["fixed"] = {key: list(value) if isinstance(value, tuple) else value for key, value in self.fixed.items()}
        return json.loads(json.dumps(values))

    @classmethod
    def from_dict(cls, document: Mapping[str, Any], base: Path = Path()) -> CampaignSpec:
        """Validate a parsed campaign file.

        Args:
            document: the TOML document as a mapping.
            base: folder that relative paths (the gains file) start from.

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
        scenario = document["scenario"]
        if scenario not in (1, 2) or isinstance(scenario, bool):
            raise ParameterError(f"scenario: expected 1 (4.2 G) or 2 (9 G), got {scenario!r}")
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
        fixed = _fixed(document.get("fixed", {}), fields, base_conditions)
        start = dataclasses.replace(base_conditions, **fixed)
        vary = _vary(document.get("vary", {}), fields, fixed, start)
        return cls(
            scenario=scenario,
            controllers=controllers,
            samples=_integer(document, "samples", 1),
            seed=_integer(document, "seed", 0),
            vary=vary,
            fixed=fixed,
            preset=preset,
            reference=reference,
            gains=_gains(document.get("gains", {}), base, controllers, plugins),
            samples_per_task=_integer(document, "samples_per_task", 1) if "samples_per_task" in document else 1,
            bootstrap_resamples=_integer(document, "bootstrap_resamples", 100)
            if "bootstrap_resamples" in document
            else 2000,
            description=str(document.get("description", "")),
            plugins=plugins,
        )


def _table(document: Any, name: str) -> Mapping:
    if not isinstance(document, Mapping):
        raise ParameterError(f"{name}: expected a table, got {document!r}")
    return document


def _fixed(document: Any, fields: dict[str, str], base: Conditions) -> dict[str, Any]:
    fixed = {}
    for key, value in _table(document, "fixed").items():
        if key not in fields:
            raise ParameterError(f"fixed.{key}: unknown condition; valid: {', '.join(fields)}")
        fixed[key] = _coerce(f"fixed.{key}", value, fields[key])
        try:
            dataclasses.replace(base, **{key: fixed[key]})
        except ParameterError as error:
            raise ParameterError(f"fixed.{key}: {error}") from None
    return fixed


def _vary(document: Any, fields: dict[str, str], fixed: dict, start: Conditions) -> dict[str, Distribution]:
    vary = {}
    for key, value in _table(document, "vary").items():
        if key not in fields:
            raise ParameterError(f"vary.{key}: unknown condition; valid: {', '.join(fields)}")
        if key in fixed:
            raise ParameterError(f"vary.{key}: also in [fixed]; a field is either fixed or varied")
        distribution = parse_distribution(key, value, numeric=fields[key] == "float")
        if distribution.kind == "choice":
            choices = tuple(_coerce(f"vary.{key}", item, fields[key]) for item in distribution.parameters)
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
