"""Gain files: JSON gains per controller, read with every value checked."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path


def load_gains(path: Path, plugins: Mapping[str, str] | None = None) -> dict[str, dict]:
    """Gains per controller label from a JSON file.

    Accepts {"IRC": {"lam": 300, "Ks": [20, 22, 22, 20], ...}, ...} (a gain is a number, or
    a list of one number per joint where the controller takes per-joint gains) or the
    `gains.json` of `t3kr tune` ({"IRC": {"tuned": {...}, "table2": {...}, ...}}), whose
    "tuned" set is taken. A controller is named as anywhere else: a built-in label or short
    name, or a plug-in's "package.module:Class" (or its label, if `plugins` maps it to its path).

    Args:
        path: the JSON file.
        plugins: {label: path} of the plug-ins named elsewhere (e.g. in the same spec).

    Raises:
        ParameterError: unreadable file, or a controller or gain it does not know, or a
            gain that is not a number or a list of numbers (booleans, strings and nulls
            are refused, not read as 1.0 / NaN).
    """
    from t3kr.errors import ParameterError
    from t3kr.experiments.controllers import resolve_controller

    try:
        document = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise ParameterError(f"cannot read gains from {path}: {error}") from error
    if not isinstance(document, dict):
        raise ParameterError(f"gains file {path} must hold a mapping of controller names to gains")
    gains = {}
    for name, entry in document.items():
        values = entry.get("tuned", entry) if isinstance(entry, dict) else None
        if not isinstance(values, dict):
            raise ParameterError(f"gains file {path}: the entry of {name!r} is not a mapping of gains")
        try:
            label = resolve_controller(name, plugins).label
        except ParameterError as error:
            raise ParameterError(f"gains file {path}: {error}") from None
        gains[label] = {key: _gain_value(path, name, key, value) for key, value in values.items()}
    return gains


def _gain_value(path: Path, controller: str, key: str, value):
    from t3kr import checks
    from t3kr.errors import ParameterError

    if checks.is_real(value):
        return float(value)
    if isinstance(value, list) and value and all(checks.is_real(v) for v in value):
        return [float(v) for v in value]
    raise ParameterError(
        f"gains file {path}: {controller}.{key} = {json.dumps(value)}: expected a number or a non-empty list "
        "of numbers (one per joint)"
    )
