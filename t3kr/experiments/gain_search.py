"""Equal-budget gain search, so that every controller of a comparison is tuned alike."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class SearchResult:
    """Outcome of `coordinate_search`.

    Attributes:
        gains: the best gain set found (same class as the start).
        score: its objective value (lower is better; +∞ for a diverged run).
        evaluations: objective evaluations used, the start included.
    """

    gains: Any
    score: float
    evaluations: int


def coordinate_search(
    objective: Callable[[Any], float],
    start: Any,
    budget: int,
    factor: float = 2.0,
    on_evaluation: Callable[[], None] | None = None,
) -> SearchResult:
    """Coordinate search in log scale over the fields of a frozen gain dataclass.

    Each gain in turn is tried ×f and ×1/f (a per-joint gain as a whole vector); the
    best trial is kept; after a sweep with no improvement f ← √f. Exactly `budget`
    evaluations are made (or fewer if `budget` < 1 + 2 × fields on the first sweep is
    not reached), so controllers compared with the same budget get the same effort.

    Args:
        objective: gains → score to minimise (return math.inf for a diverged run).
        start: the first gain set, e.g. the paper's Table 2.
        budget: evaluations allowed, >= 1.
        factor: first multiplicative step, > 1.
        on_evaluation: called after each evaluation (e.g. a progress bar's update).
    """
    if budget < 1 or not factor > 1.0:
        raise ValueError(f"budget must be >= 1 and factor > 1, got {budget!r} and {factor!r}")
    tick = on_evaluation or (lambda: None)
    best, best_score = start, objective(start)
    used = 1
    tick()
    while used < budget:
        improved = False
        for field in dataclasses.fields(best):
            for multiplier in (factor, 1.0 / factor):
                if used >= budget:
                    break
                value = np.asarray(getattr(best, field.name), dtype=float) * multiplier
                trial = dataclasses.replace(best, **{field.name: value if value.ndim else float(value)})
                score = objective(trial)
                used += 1
                tick()
                if score < best_score:
                    best, best_score, improved = trial, score, True
        if not improved:
            factor = math.sqrt(factor)
    return SearchResult(best, best_score, used)


def gains_dict(gains: Any) -> dict:
    """A gain dataclass as a JSON-ready dict (per-joint vectors as lists)."""
    return {field.name: np.asarray(getattr(gains, field.name)).tolist() for field in dataclasses.fields(gains)}
