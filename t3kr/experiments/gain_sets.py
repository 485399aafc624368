"""Gain sets as data: a gain dataclass as a JSON-ready dict (the run metadata, the gains files).

Tuning lives in `t3kr.experiments.tuning` (`t3kr tune`, Optuna).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np


def gains_dict(gains: Any) -> dict:
    """A gain dataclass as a JSON-ready dict (per-joint vectors as lists)."""
    return {field.name: np.asarray(getattr(gains, field.name)).tolist() for field in dataclasses.fields(gains)}


def recorded_gains(gains: Any) -> dict[str, Any]:
    """A controller's `gains` as a run's metadata records them: a gain dataclass or a mapping, else {}."""
    if dataclasses.is_dataclass(gains) and not isinstance(gains, type):
        return gains_dict(gains)
    if isinstance(gains, Mapping):
        return {str(key): np.asarray(value).tolist() for key, value in gains.items()}
    return {}
