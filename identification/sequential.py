"""Two-step identification: gravity from static postures, then inertia from the motion.

Step 1 solves the static block (τ = G(q) at rest) for the parameters that act at rest,
θ_S = (k_arm, m_g), by `weighted_least_squares`. Step 2 subtracts their torque from the
motion's and solves for the others, θ_D = (I_b, m_t, I_ψ):

    y_D − W_D,S θ̂_S = W_D,D θ_D + ρ.

Step 1's uncertainty is carried into step 2: with A the weighted pseudo-inverse of step
2 (θ̂_D = A (y_D − W_D,S θ̂_S)),

    Cov(θ̂_D) = Cov(θ̂_D | θ_S) + A W_D,S Cov(θ̂_S) W_D,Sᵀ Aᵀ,
    Cov(θ̂_D, θ̂_S) = −A W_D,S Cov(θ̂_S).

Why two steps rather than one stacked fit: the Codourey model's inertia terms are an
approximation of the bar forearms (about 2%), its gravity terms are exact; a joint fit
lets the gravity parameters absorb part of the inertial error, because the motion rows
outnumber the static rows by a hundred to one (`static` module docstring).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .conditioning import DEFAULT_MAX_CONDITION
from .errors import IdentificationError
from .least_squares import LeastSquaresEstimate, weighted_least_squares


def sequential_least_squares(
    static: tuple[np.ndarray, np.ndarray],
    motion: tuple[np.ndarray, np.ndarray],
    names: Sequence[str],
    static_parameters: Sequence[str],
    n_joints: int = 4,
    max_condition: float = DEFAULT_MAX_CONDITION,
    scale: np.ndarray | None = None,
) -> LeastSquaresEstimate:
    """Static block for `static_parameters`, then the motion for the rest (module docstring).

    Args:
        static: (W_S, y_S) of the static postures, shapes (n_joints·P, n) and (n_joints·P,).
        motion: (W_D, y_D) of the exciting motion, shapes (n_joints·M, n) and (n_joints·M,).
        names: the n parameter names (columns of both W).
        static_parameters: the names identified from the static block.
        n_joints: joints per sample.
        max_condition: largest accepted condition number of each step's matrix.
        scale: column scaling of the checks, shape (n,), e.g. nominal θ (see
            `weighted_least_squares`); unit-norm columns if None.

    Returns:
        The estimate of all n parameters, with the full covariance; `residual_std` holds
        the static block's per-joint values, then the motion's; `condition` is that of
        the motion step.

    Raises:
        IllConditionedError: either step's matrix is rank deficient or ill-conditioned
            (the message says which step).
        IdentificationError: unknown parameter names or mismatched shapes.
    """
    names = tuple(names)
    unknown = [name for name in static_parameters if name not in names]
    if unknown or not static_parameters or len(set(static_parameters)) == len(names):
        raise IdentificationError(
            f"static_parameters must be a proper subset of {names}, got {tuple(static_parameters)}"
        )
    s = np.array([names.index(name) for name in static_parameters])
    d = np.array([i for i in range(len(names)) if i not in s])
    static_matrix, static_torque = (np.asarray(a, dtype=float) for a in static)
    motion_matrix, motion_torque = (np.asarray(a, dtype=float) for a in motion)
    for label, matrix in (("static", static_matrix), ("motion", motion_matrix)):
        if matrix.ndim != 2 or matrix.shape[1] != len(names):
            raise IdentificationError(f"{label} W must have {len(names)} columns, got shape {matrix.shape}")

    scales = (None, None) if scale is None else (np.asarray(scale)[s], np.asarray(scale)[d])
    first = weighted_least_squares(
        static_matrix[:, s],
        static_torque,
        [names[i] for i in s],
        n_joints=n_joints,
        max_condition=max_condition,
        scale=scales[0],
    )
    known = motion_matrix[:, s] @ first.theta
    second = weighted_least_squares(
        motion_matrix[:, d],
        motion_torque - known,
        [names[i] for i in d],
        n_joints=n_joints,
        max_condition=max_condition,
        scale=scales[1],
    )
    # A W_D,S, with A the weighted pseudo-inverse of step 2 (the weights it used).
    weights = second.row_weights
    coupling = np.linalg.lstsq(
        motion_matrix[:, d] * weights[:, None], motion_matrix[:, s] * weights[:, None], rcond=None
    )[0]
    covariance = np.zeros((len(names), len(names)))
    covariance[np.ix_(s, s)] = first.covariance
    covariance[np.ix_(d, d)] = second.covariance + coupling @ first.covariance @ coupling.T
    cross = -coupling @ first.covariance
    covariance[np.ix_(d, s)] = cross
    covariance[np.ix_(s, d)] = cross.T
    theta = np.zeros(len(names))
    theta[s], theta[d] = first.theta, second.theta
    return LeastSquaresEstimate(
        theta=theta,
        std=np.sqrt(np.diag(covariance)),
        covariance=covariance,
        names=names,
        residual_std=np.concatenate([first.residual_std, second.residual_std]),
        condition=second.condition,
        rows=first.rows + second.rows,
        row_weights=np.concatenate([first.row_weights, second.row_weights]),
    )
