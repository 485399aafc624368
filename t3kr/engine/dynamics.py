"""Reduced, actuated-joint dynamics of a closed mechanism by nullspace projection.

With the tree's velocity v = S q̇_a on the closed mechanism (S[act] = I, J S = 0):
M_a = Sᵀ M S, C_a = Sᵀ (C S + M Ṡ), G_a = Sᵀ g. With no closure, S = I and these are
Pinocchio's own M, C, g.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class ReducedDynamics:
    """Actuated-joint dynamics M q̈ + C q̇ + G = τ at one state (shapes n×n, n×n, n)."""

    M: np.ndarray
    C: np.ndarray
    G: np.ndarray


def project_dynamics(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    selection: np.ndarray,
    selection_rate: np.ndarray,
) -> ReducedDynamics:
    """The tree's M, C, g at (q, v) projected on the actuated joints by v = S q̇_a.

    Args:
        model: the tree.
        data: its data (overwritten).
        q: configuration, shape (nq,).
        v: velocity, shape (nv,), equal to S q̇_a.
        selection: S, shape (nv, n_a).
        selection_rate: Ṡ, shape (nv, n_a).
    """
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    coriolis = pin.computeCoriolisMatrix(model, data, q, v)
    gravity = pin.computeGeneralizedGravity(model, data, q)
    return ReducedDynamics(
        M=selection.T @ mass @ selection,
        C=selection.T @ (coriolis @ selection + mass @ selection_rate),
        G=selection.T @ gravity,
    )
