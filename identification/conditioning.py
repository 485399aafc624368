"""Condition number and numerical rank of an observation matrix, and the check that uses them.

The condition number of W (rows × n) depends on the units of θ, so it is always taken
on W D for a diagonal column scaling D, which changes nothing in the least-squares
estimate itself:

- `scale=None` (equilibrated): D makes every column unit 2-norm. This needs no prior
  knowledge and is within a factor √n of the smallest condition number over all column
  scalings (van der Sluis, 1969); it is the one the rank and conditioning checks use.
- `scale=θ₀` (relative): D = diag(|θ₀|) for nominal values θ₀, so that the columns are
  the torques each parameter contributes. Its condition number bounds how much a
  relative torque error can grow into the relative errors δθ_i/θ_i, so a parameter with
  a small torque contribution (here I_ψ) makes it large: the excitation design minimises
  this one.

A column of zeros (a parameter the motion does not touch) makes W rank deficient: its
condition number is infinite. So does a column that is zero up to round-off: with W in
SI units, a column whose norm is below `ZERO_COLUMN_TOLERANCE` times the largest one is
taken as zero (unit-norm scaling would otherwise blow its round-off up into a column
that looks independent).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import IdentificationError, IllConditionedError

DEFAULT_MAX_CONDITION = 1e3
"""Largest accepted condition number of the column-scaled observation matrix [ours]: the
excitation `identify` designs gives about 7 (unit-norm columns) and 12 (relative); above
1e3, a relative error of 1e-3 in the torques can move an estimate by its own size."""

ZERO_COLUMN_TOLERANCE = 1e-10
"""A column of W (SI units) with a norm below this times the largest column's is round-off."""

RANK_TOLERANCE = 1e-10
"""Singular values of the column-scaled matrix below this (relative to the largest) count as zero."""


@dataclass(frozen=True, eq=False)
class Conditioning:
    """How well an observation matrix W (rows × n) determines n parameters.

    Attributes:
        condition: σ_max / σ_min of the column-scaled W (inf if rank deficient).
        rank: numerical rank of W.
        singular_values: singular values of the column-scaled W, shape (n,), descending.
        weak_direction: right singular vector of the smallest one, shape (n,), in the
            column-scaled coordinates (unit norm, largest entry positive).
        column_norms: 2-norm of each column of W, shape (n,).
        scaled_by: "unit-norm columns" or "nominal parameters".
    """

    condition: float
    rank: int
    singular_values: np.ndarray
    weak_direction: np.ndarray
    column_norms: np.ndarray
    scaled_by: str


def conditioning(observation: np.ndarray, scale: np.ndarray | None = None) -> Conditioning:
    """Condition number, rank and weakest parameter direction of W, shape (rows, n).

    Args:
        observation: W, shape (rows, n), rows >= n.
        scale: column scaling, shape (n,), nonzero (e.g. nominal θ); unit-norm columns if None.

    Raises:
        IdentificationError: W is not a finite 2-D array with at least as many rows as
            columns, or `scale` has the wrong shape or a zero.
    """
    matrix = np.asarray(observation, dtype=float)
    if matrix.ndim != 2 or matrix.shape[0] < matrix.shape[1] or matrix.shape[1] == 0:
        raise IdentificationError(
            f"observation matrix must have shape (rows, n) with rows >= n >= 1, got {matrix.shape}"
        )
    if not np.all(np.isfinite(matrix)):
        row = int(np.argwhere(~np.isfinite(matrix))[0][0])
        raise IdentificationError(f"observation matrix is not finite (first at row {row})")
    norms = np.linalg.norm(matrix, axis=0)
    idle = norms <= ZERO_COLUMN_TOLERANCE * norms.max()
    matrix = np.where(idle, 0.0, matrix)
    norms = np.where(idle, 0.0, norms)
    if scale is None:
        factors = 1.0 / np.where(norms > 0.0, norms, 1.0)
    else:
        factors = np.abs(np.asarray(scale, dtype=float))
        if factors.shape != (matrix.shape[1],) or not np.all(np.isfinite(factors) & (factors > 0)):
            raise IdentificationError(f"column scale must be {matrix.shape[1]} finite nonzero values, got {scale!r}")
    _, singular, right = np.linalg.svd(matrix * factors, full_matrices=False)
    rank = int(np.sum(singular > RANK_TOLERANCE * singular[0])) if singular[0] > 0 else 0
    condition = float(singular[0] / singular[-1]) if rank == matrix.shape[1] else float("inf")
    weak = right[-1]
    weak = weak * np.sign(weak[np.argmax(np.abs(weak))])
    return Conditioning(
        condition=condition,
        rank=rank,
        singular_values=singular,
        weak_direction=weak,
        column_norms=norms,
        scaled_by="unit-norm columns" if scale is None else "nominal parameters",
    )


def condition_number(observation: np.ndarray, scale: np.ndarray | None = None) -> float:
    """Condition number of the column-scaled W (inf if rank deficient); see `conditioning`."""
    return conditioning(observation, scale).condition


def check_conditioning(
    observation: np.ndarray,
    names: Sequence[str],
    max_condition: float = DEFAULT_MAX_CONDITION,
    context: str = "",
    scale: np.ndarray | None = None,
) -> Conditioning:
    """Return W's conditioning, or raise if it cannot determine every parameter.

    Args:
        observation: W, shape (rows, n).
        names: the n parameter names (for the error message).
        max_condition: largest accepted condition number (column-scaled), > 1.
        context: what W comes from, prefixed to the error message.
        scale: column scaling (see `conditioning`); unit-norm columns if None.

    Raises:
        IllConditionedError: W is rank deficient or its condition number exceeds
            `max_condition`; the error names the combination of parameters left undetermined.
    """
    result = conditioning(observation, scale)
    if len(names) != result.weak_direction.shape[0]:
        raise IdentificationError(f"{len(names)} names for {result.weak_direction.shape[0]} parameters")
    if not (max_condition > 1.0):
        raise IdentificationError(f"max_condition must be > 1, got {max_condition!r}")
    if result.rank < len(names) or not result.condition <= max_condition:
        raise IllConditionedError(
            result.condition, result.rank, len(names), max_condition, result.weak_direction, names, context
        )
    return result
