"""A campaign spec's values: `Conditions` fields and their kinds, presets, gains tables."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from t3kr.errors import ParameterError
from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.gains_file import load_gains
from t3kr.experiments.scenarios import Conditions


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


def coerce(where: str, value: Any, kind: str) -> Any:
    """`value` as a field of `kind` takes it ("float", "int", "bool", "str", "tuple", "any").

    Raises:
        ParameterError: a value of another type; names `where`, the expected type and the value.
    """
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


def gains_table(
    value: Any, base: Path, controllers: tuple[str, ...], plugins: Mapping[str, str] | None = None
) -> dict[str, dict[str, float]]:
    """The spec's `gains`: a JSON file (relative to `base`) or a table per controller, checked by name.

    Raises:
        ParameterError: not a file name or table, or a gain its controller does not take.
    """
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
        values = {key: coerce(f"gains.{name}.{key}", number, "float") for key, number in entry.items()}
        try:
            choice.build(_StubModel(), **values)
        except (ParameterError, TypeError) as error:
            raise ParameterError(f"gains.{name}: {error}") from error
        gains[choice.label] = values
    return gains
