"""Weighted least squares with the standard deviation of each estimate (Gautier's IDIM-WLS).

With y = W θ + ρ stacked over the samples, the equations fall into blocks g of r_g
rows with their own error level: by default one block per joint, and one per joint
and per experiment when several experiments are stacked (e.g. an exciting trajectory
and static postures, `stack_blocks`):

1. ordinary least squares θ_OLS = argmin ‖y − W θ‖;
2. per block, the residual variance σ_g² = ‖y_g − W_g θ_OLS‖² / (r_g (1 − n/r))
   (the block's share of the r − n degrees of freedom);
3. every row of block g is divided by σ_g and the weighted problem is solved:
   θ̂ = argmin Σ_g ‖(y_g − W_g θ)/σ_g‖²;
4. the covariance of θ̂ is Σ = s² (W̃ᵀ W̃)⁻¹, W̃ the weighted matrix and s² the
   weighted residual variance (≈ 1), and std(θ̂_i) = √Σ_ii.

The standard deviations assume residuals that are zero-mean, uncorrelated and
independent of W. They then describe the spread of θ̂ over repeated experiments: with
white torque-sensor noise on a plant the model matches, the spread over seeds is 1.0 to
1.5 times the reported std (tests/identification; the decimated noise is not quite
white). Two cases break the assumption:

- encoder noise reaches the residual through q̈, twice differentiated: its spectrum
  rises as f⁴ up to the filter's cutoff, far from the regressor's low frequencies, so the
  formula overestimates the spread (by up to ten times in our runs): it is conservative;
- when the residual is mostly model error (the Codourey approximation on the bar-forearm
  plant) rather than noise, it repeats from seed to seed: the std then measures how much
  the model misses, not a spread over seeds, and the estimates differ from the physical
  values by more than it.

Before solving, the observation matrix is checked (`check_conditioning`): a rank
deficient or ill-conditioned W raises `IllConditionedError` instead of a silent answer.
The solve itself is by QR of the weighted matrix, never by the normal equations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .conditioning import DEFAULT_MAX_CONDITION, check_conditioning
from .errors import IdentificationError


@dataclass(frozen=True, eq=False)
class LeastSquaresEstimate:
    """θ̂ with its uncertainty.

    Attributes:
        theta: estimates, shape (n,), in the units of the columns of W.
        std: their standard deviations, shape (n,).
        covariance: Σ, shape (n, n).
        names: parameter names, length n.
        residual_std: σ_g of each block after the weighted fit [N·m], shape (G,), in the
            order of the sorted block labels.
        condition: condition number of W with the check's column scaling.
        rows: number of equations used.
        row_weights: 1/σ_g of each row's block, as used in the fit, shape (rows,).
    """

    theta: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    names: tuple[str, ...]
    residual_std: np.ndarray
    condition: float
    rows: int
    row_weights: np.ndarray

    def __post_init__(self) -> None:
        for name in ("theta", "std", "covariance", "residual_std", "row_weights"):
            getattr(self, name).setflags(write=False)

    @property
    def relative_std(self) -> np.ndarray:
        """Std / |θ̂|, shape (n,) (inf where θ̂ = 0)."""
        with np.errstate(divide="ignore"):
            return self.std / np.abs(self.theta)

    def residual(self, observation: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """Y − W θ̂ for another data set (e.g. validation), shape (rows,)."""
        return np.asarray(torque, dtype=float) - np.asarray(observation, dtype=float) @ self.theta


def _solve(matrix: np.ndarray, vector: np.ndarray) -> np.ndarray:
    q, r = np.linalg.qr(matrix)
    return np.linalg.solve(r, q.T @ vector)


def stack_blocks(
    blocks: Sequence[tuple[np.ndarray, np.ndarray]], n_joints: int = 4
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack several experiments' (W, y) and label every row with its block.

    Args:
        blocks: (W_e, y_e) per experiment, rows sample after sample as in
            `weighted_least_squares`.
        n_joints: joints per sample.

    Returns:
        W, y and the block of each row, e · n_joints + joint.
    """
    if not blocks:
        raise IdentificationError("stack_blocks needs at least one (W, y) pair")
    matrices, vectors, groups = [], [], []
    for index, (matrix, vector) in enumerate(blocks):
        matrix, vector = np.asarray(matrix, dtype=float), np.asarray(vector, dtype=float)
        if matrix.ndim != 2 or vector.shape != (matrix.shape[0],) or matrix.shape[0] % n_joints:
            raise IdentificationError(
                f"block {index}: W must be ({n_joints}·M, n) and y ({n_joints}·M,), "
                f"got {matrix.shape} and {vector.shape}"
            )
        matrices.append(matrix)
        vectors.append(vector)
        groups.append(index * n_joints + np.arange(matrix.shape[0]) % n_joints)
    if len({m.shape[1] for m in matrices}) != 1:
        raise IdentificationError(f"blocks have different numbers of parameters: {[m.shape[1] for m in matrices]}")
    return np.vstack(matrices), np.concatenate(vectors), np.concatenate(groups)


def weighted_least_squares(
    observation: np.ndarray,
    torque: np.ndarray,
    names: Sequence[str],
    groups: np.ndarray | None = None,
    n_joints: int = 4,
    max_condition: float = DEFAULT_MAX_CONDITION,
    scale: np.ndarray | None = None,
) -> LeastSquaresEstimate:
    """Solve y = W θ by weighted least squares, blocks weighted by their residuals.

    Args:
        observation: W, shape (rows, n); with the default blocks, rows sample after
            sample (row n_joints·k + j is joint j at sample k).
        torque: y [N·m], shape (rows,), in the same order.
        names: the n parameter names.
        groups: block label of every row, shape (rows,) (e.g. from `stack_blocks`);
            one block per joint (row % n_joints) if None.
        n_joints: J, joints per sample (for the default blocks).
        max_condition: largest accepted condition number of W, columns scaled by `scale`.
        scale: column scaling of the check, e.g. nominal θ (`conditioning`): with it, a
            parameter whose torque is tiny next to the others' is reported too; unit-norm
            columns if None (only the numerical conditioning is checked).

    Raises:
        IllConditionedError: W is rank deficient or worse conditioned than `max_condition`.
        IdentificationError: shapes that do not match, or too few equations.
    """
    matrix = np.asarray(observation, dtype=float)
    vector = np.asarray(torque, dtype=float)
    if matrix.ndim != 2 or vector.shape != (matrix.shape[0],):
        raise IdentificationError(
            f"observation must be (rows, n) and torque (rows,), got {matrix.shape} and {vector.shape}"
        )
    rows, n = matrix.shape
    if len(names) != n:
        raise IdentificationError(f"{len(names)} names for {n} parameters")
    if groups is None:
        if rows % n_joints:
            raise IdentificationError(f"{rows} rows are not a whole number of {n_joints}-joint samples")
        groups = np.arange(rows) % n_joints
    groups = np.asarray(groups)
    if groups.shape != (rows,):
        raise IdentificationError(f"groups must have shape ({rows},), got {groups.shape}")
    _, groups = np.unique(groups, return_inverse=True)
    counts = np.bincount(groups)
    if rows <= n or counts.min() < 2:
        raise IdentificationError(
            f"{rows} equations in blocks of {counts.min()} to {counts.max()} rows are too few "
            f"to estimate {n} parameters with residuals"
        )
    if not np.all(np.isfinite(vector)):
        raise IdentificationError("torque vector is not finite")
    result = check_conditioning(matrix, tuple(names), max_condition, context="least squares", scale=scale)

    dof = counts * (1.0 - n / rows)

    def block_std(residual: np.ndarray) -> np.ndarray:
        return np.sqrt(np.bincount(groups, weights=residual**2) / dof)

    theta_ols = _solve(matrix, vector)
    sigma = block_std(vector - matrix @ theta_ols)
    if np.any(sigma == 0.0):
        # A block explained to round-off (noise-free data): weight it like the worst
        # block instead of infinitely.
        floor = max(sigma.max(), np.finfo(float).tiny)
        sigma = np.where(sigma > 0.0, sigma, floor)
    weights = 1.0 / sigma[groups]
    weighted = matrix * weights[:, None]
    theta = _solve(weighted, vector * weights)
    weighted_residual = (vector - matrix @ theta) * weights
    variance = float(weighted_residual @ weighted_residual) / (rows - n)
    _, r = np.linalg.qr(weighted)
    r_inverse = np.linalg.solve(r, np.eye(n))
    covariance = variance * (r_inverse @ r_inverse.T)
    return LeastSquaresEstimate(
        theta=theta,
        std=np.sqrt(np.diag(covariance)),
        covariance=covariance,
        names=tuple(names),
        residual_std=block_std(vector - matrix @ theta),
        condition=result.condition,
        rows=int(rows),
        row_weights=weights,
    )
