"""Errors of the identification package, in the toolkit's one error tree (`T3KRError`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from t3kr.errors import T3KRError


class IdentificationError(T3KRError, ValueError):
    """Identification data or settings that cannot give an estimate (names the problem)."""


class IllConditionedError(IdentificationError):
    """The observation matrix does not determine every parameter.

    Raised instead of returning a least-squares answer when the regressor stacked over
    the data is rank deficient or its condition number exceeds the accepted bound.

    Attributes:
        condition: condition number of the column-scaled observation matrix (inf if
            rank deficient).
        rank: numerical rank found.
        n_parameters: number of parameters sought.
        max_condition: the bound that was exceeded.
        weak_direction: the right singular vector of the smallest singular value,
            shape (n_parameters,): the combination of parameters the data do not see.
        names: parameter names, in the order of `weak_direction`.
    """

    def __init__(
        self,
        condition: float,
        rank: int,
        n_parameters: int,
        max_condition: float,
        weak_direction: np.ndarray,
        names: Sequence[str],
        context: str = "",
    ) -> None:
        self.condition = float(condition)
        self.rank = int(rank)
        self.n_parameters = int(n_parameters)
        self.max_condition = float(max_condition)
        self.weak_direction = np.asarray(weak_direction, dtype=float)
        self.names = tuple(names)
        order = np.argsort(-np.abs(self.weak_direction))
        terms = [f"{self.weak_direction[i]:+.3f}·{self.names[i]}" for i in order if abs(self.weak_direction[i]) >= 0.1]
        what = (
            f"rank deficient (rank {self.rank} < {self.n_parameters} parameters)"
            if self.rank < self.n_parameters
            else f"ill-conditioned (condition number {self.condition:.3g} > {self.max_condition:.3g})"
        )
        prefix = f"{context}: " if context else ""
        super().__init__(
            f"{prefix}the observation matrix is {what}; the data do not determine the "
            f"combination {' '.join(terms)} (column-scaled smallest singular direction). "
            "Excite the motion that this combination needs, or fix those parameters."
        )
