"""Base parameters: the combinations of parameters that the dynamics can identify (QR).

A regressor W (rows × n, stacked over many generic samples of (q, q̇, q̈)) has rank
b ≤ n. QR with column pivoting (Businger & Golub 1965; Gautier, "Numerical calculation
of the base inertial parameters of robots", 1991) gives

    W Π = Q [R₁ R₂],   R₁ (b × b) upper triangular and invertible,

so that with φ₁ the b parameters of the independent columns and φ₂ the others,

    W φ = W₁ (φ₁ + K φ₂),   K = R₁⁻¹ R₂:

the base parameters are θ_b = φ₁ + K φ₂, and every dependent parameter only acts
through them. For the T3KR, the seven physical parameters of `standard_parameters`
give b = 5 base parameters, and the Codourey θ is an invertible regrouping of them
(θ = P φ has rank 5 with the same row space): θ itself is a set of base parameters.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .conditioning import ZERO_COLUMN_TOLERANCE
from .errors import IdentificationError

BASE_TOLERANCE = 1e-8
"""|R_ii| below this times max |R_ii| (with unit-norm columns) counts as a dependent column."""


def pivoted_qr(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """QR with column pivoting by Householder reflections: A[:, perm] = Q R.

    At each step the remaining column of largest norm is brought forward, so |R_ii|
    decreases along the diagonal.

    Args:
        matrix: A, shape (m, n), m >= n.

    Returns:
        Q (m × n, orthonormal columns), R (n × n, upper triangular), perm (n,).
    """
    a = np.array(matrix, dtype=float)
    m, n = a.shape
    if m < n:
        raise IdentificationError(f"pivoted QR needs at least as many rows as columns, got {a.shape}")
    perm = np.arange(n)
    reflectors = []
    for k in range(n):
        norms = np.linalg.norm(a[k:, k:], axis=0)
        j = k + int(np.argmax(norms))
        a[:, [k, j]] = a[:, [j, k]]
        perm[[k, j]] = perm[[j, k]]
        x = a[k:, k]
        alpha = -np.copysign(np.linalg.norm(x), x[0]) if x[0] != 0 else -np.linalg.norm(x)
        v = x.copy()
        v[0] -= alpha
        norm_v = np.linalg.norm(v)
        if norm_v > 0:
            v /= norm_v
            a[k:, k:] -= 2.0 * np.outer(v, v @ a[k:, k:])
        reflectors.append(v)
    r = np.triu(a[:n, :n])
    q = np.eye(m, n)
    for k in reversed(range(n)):
        v = reflectors[k]
        q[k:, :] -= 2.0 * np.outer(v, v @ q[k:, :])
    return q, r, perm


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """Which parameters are identifiable, and in which combinations.

    Attributes:
        names: names of the n parameters of W's columns.
        independent: indices of the b independent columns (φ₁), shape (b,).
        dependent: indices of the n − b others (φ₂), shape (n − b,).
        combination: K, shape (b, n − b): θ_b = φ₁ + K φ₂.
    """

    names: tuple[str, ...]
    independent: np.ndarray
    dependent: np.ndarray
    combination: np.ndarray

    @property
    def rank(self) -> int:
        """b, the number of base parameters."""
        return int(self.independent.shape[0])

    def from_parameters(self, values: np.ndarray) -> np.ndarray:
        """θ_b = φ₁ + K φ₂ of a parameter vector φ, shape (n,) → (b,)."""
        values = np.asarray(values, dtype=float)
        return values[self.independent] + self.combination @ values[self.dependent]

    def reduced(self, observation: np.ndarray) -> np.ndarray:
        """The independent columns W₁ of W, shape (rows, b): W φ = W₁ θ_b."""
        return np.asarray(observation)[:, self.independent]

    def expressions(self, digits: int = 4) -> list[str]:
        """Each base parameter written out, e.g. "I_arm + 0.0009·I_act + 0.1067·m_f"."""
        out = []
        for row, i in enumerate(self.independent):
            terms = [self.names[i]]
            for column, j in enumerate(self.dependent):
                c = self.combination[row, column]
                if abs(c) > 10.0 ** (-digits - 2):
                    terms.append(f"{'+' if c > 0 else '−'} {abs(c):.{digits}g}·{self.names[j]}")
            out.append(" ".join(terms))
        return out


def base_parameters(observation: np.ndarray, names: Sequence[str], tolerance: float = BASE_TOLERANCE) -> BaseParameters:
    """Base parameters of W by pivoted QR (module docstring).

    Args:
        observation: W, shape (rows, n), over generic samples (random states give the
            structural rank; a poor excitation gives a lower rank).
        names: the n parameter names.
        tolerance: relative threshold on |R_ii| (W's columns are scaled to unit norm
            first, so it does not depend on the units).

    Raises:
        IdentificationError: W has fewer rows than columns, or a column of zeros only
            (a parameter that never acts is not a base parameter of anything).
    """
    matrix = np.asarray(observation, dtype=float)
    if matrix.ndim != 2 or len(names) != matrix.shape[1]:
        raise IdentificationError(f"W must have shape (rows, {len(names)}), got {matrix.shape}")
    norms = np.linalg.norm(matrix, axis=0)
    idle = norms <= ZERO_COLUMN_TOLERANCE * norms.max()
    if np.any(idle):
        raise IdentificationError(
            f"parameters {[names[int(i)] for i in np.flatnonzero(idle)]} never act on these data "
            "(zero columns, up to round-off)"
        )
    scaled = matrix / norms
    _, r, perm = pivoted_qr(scaled)
    diagonal = np.abs(np.diag(r))
    rank = int(np.sum(diagonal > tolerance * diagonal[0]))
    r1, r2 = r[:rank, :rank], r[:rank, rank:]
    # K in the scaled coordinates, then back to the parameters' own units.
    k_scaled = np.linalg.solve(r1, r2)
    independent, dependent = perm[:rank], perm[rank:]
    combination = k_scaled * norms[dependent][None, :] / norms[independent][:, None]
    order = np.argsort(independent)
    return BaseParameters(
        names=tuple(names),
        independent=independent[order],
        dependent=np.sort(dependent),
        combination=combination[order][:, np.argsort(dependent)],
    )
