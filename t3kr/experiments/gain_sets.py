"""Gain sets as data: a gain dataclass as a JSON-ready dict (the run metadata, the gains files).

Tuning lives in `t3kr.experiments.tuning` (`t3kr tune`, Optuna).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np


def gains_dict(gains: Any) -> dict:
    """A gain dataclass as a JSON-ready dict (per-joint vectors as lists)."""
    return {field.name: np.asarray(getattr(gains, field.name)).tolist() for field in dataclasses.fields(gains)}
