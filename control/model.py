"""Joint-space dynamics model protocol and the feedforward torque it gives."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from t3kr.errors import ParameterError

from .reference import JointReference


@runtime_checkable
class DynamicsModel(Protocol):
    """Joint-space model M(q)q̈ + C(q, q̇)q̇ + G(q) = τ used by the model-based controllers.

    The controllers only call these three methods; any object that has them fits
    (a Codourey model, a reduced Pinocchio model, a toy model in a test).
    """

    def M(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix [kg·m²], shape (n, n), at joint positions q [rad], shape (n,)."""
        ...

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis/centrifugal matrix [kg·m²/s], shape (n, n), at q [rad] and q̇ [rad/s]."""
        ...

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque [N·m], shape (n,), at joint positions q [rad], shape (n,)."""
        ...


@runtime_checkable
class TrajectoryDynamicsModel(Protocol):
    """A model that also gives the inverse dynamics at many states at once (optional).

    `feedforward_torque` uses it when the model has it: one vectorised evaluation along
    the reference instead of N calls of M, C and G.
    """

    def inverse_dynamics_along(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ = M(q)q̈ + C(q, q̇)q̇ + G(q) [N·m], shape (N, n), for q, q̇, q̈ of shape (N, n)."""
        ...


@runtime_checkable
class StateDynamicsModel(Protocol):
    """A model that gives M, C and G at one state in one evaluation (optional).

    Computed torque uses it when the model has it: one evaluation per step instead of three.
    """

    def dynamics(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M (n, n) [kg·m²], C (n, n) [kg·m²/s], G (n,) [N·m]) at q [rad] and q̇ [rad/s], shape (n,)."""
        ...


class LaneInverseDynamics(Protocol):
    """The inverse dynamics of B models (one per lane) at B states, in one call.

    Built by a lane model's `lane_inverse_dynamics` (see :class:`LaneDynamicsModel`).
    """

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ_j = M_j(q_j)q̈_j + C_j(q_j, q̇_j)q̇_j + G_j(q_j) [N·m], shape (B, n), inputs of shape (B, n)."""
        ...

    def take(self, index: np.ndarray) -> LaneInverseDynamics:
        """The same for the lanes `index` only (distinct lane numbers, in their new order)."""
        ...


@runtime_checkable
class LaneDynamicsModel(Protocol):
    """A model that can evaluate itself and other models as lanes, all at once (optional).

    Computed torque in lanes uses it when lane 0's model has it and accepts every lane's
    model; it falls back to one evaluation per lane otherwise.
    """

    def lane_inverse_dynamics(self, models: Sequence[object]) -> LaneInverseDynamics | None:
        """The lanes' inverse dynamics, lane j by `models[j]`; None if it cannot take them all."""
        ...


StateTerms = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]
"""(q, q̇) -> (M, C, G) of one model at one state."""


def state_terms(model: DynamicsModel) -> StateTerms:
    """(q, q̇) -> (M(q), C(q, q̇), G(q)): the model's `dynamics` if it has one, else M, C and G.

    The two give the same numbers for a model whose `dynamics` is what M, C and G return
    (the T3KR's: M and G do not depend on the rates it is evaluated at).
    """
    if isinstance(model, StateDynamicsModel):
        return model.dynamics

    def terms(q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return model.M(q), model.C(q, qd), model.G(q)

    return terms


def check_model(model: object, q: np.ndarray, qd: np.ndarray) -> None:
    """Evaluate the model once and check the shapes of M, C and G.

    Args:
        model: the object to check against :class:`DynamicsModel`.
        q: joint positions [rad], shape (n,).
        qd: joint velocities [rad/s], shape (n,).

    Raises:
        ParameterError: the object lacks M, C or G, or one of them returns an
            array of the wrong shape (expected and actual shapes in the message).
    """
    if not isinstance(model, DynamicsModel):
        raise ParameterError(f"the model must have methods M(q), C(q, qd) and G(q), got {type(model).__name__}")
    n = q.shape[0]
    for label, value, shape in (
        ("M(q)", model.M(q), (n, n)),
        ("C(q, qd)", model.C(q, qd), (n, n)),
        ("G(q)", model.G(q), (n,)),
    ):
        actual = np.shape(value)
        if actual != shape:
            raise ParameterError(f"model.{label} must have shape {shape}, got {actual}")


def _checked(table: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(table)):
        k = int(np.argwhere(~np.isfinite(table))[0, 0])
        raise ParameterError(f"{what} is not finite at sample k = {k}")
    table.setflags(write=False)
    return table


def feedforward_torque(model: DynamicsModel, reference: JointReference) -> np.ndarray:
    """Inverse-dynamics feedforward along the reference, computed once per trajectory.

    τ_ff[k] = M(q_d[k]) q̈_d[k] + C(q_d[k], q̇_d[k]) q̇_d[k] + G(q_d[k]), by the model's
    `inverse_dynamics_along` if it has one (`TrajectoryDynamicsModel`), else sample by sample.
    The vectorised path does not evaluate M, C and G (a model may build what they need
    on their first call); it checks the table's shape instead.

    Args:
        model: joint-space dynamics model.
        reference: desired motion, N samples of n joints.

    Returns:
        Feedforward torque [N·m], shape (N, n), read-only.

    Raises:
        ParameterError: the model lacks M, C or G, returns wrong shapes or a non-finite torque.
    """
    q, qd, qdd = reference.q, reference.qd, reference.qdd
    if isinstance(model, DynamicsModel) and isinstance(model, TrajectoryDynamicsModel):
        with np.errstate(over="ignore", invalid="ignore"):  # reported below, with the sample
            tau = np.array(model.inverse_dynamics_along(q, qd, qdd), dtype=float)
        if tau.shape != q.shape:
            raise ParameterError(f"model.inverse_dynamics_along must have shape {q.shape}, got {tau.shape}")
        return _checked(tau, "feedforward torque")
    check_model(model, q[0], qd[0])
    tau = np.empty_like(q)
    with np.errstate(over="ignore", invalid="ignore"):  # reported below, with the sample
        for k in range(q.shape[0]):
            # C first: a model that caches per state (T3KR) then has M and G at hand.
            tau[k] = model.C(q[k], qd[k]) @ qd[k] + model.M(q[k]) @ qdd[k] + model.G(q[k])
    return _checked(tau, "feedforward torque")


def gravity_torque(model: DynamicsModel, reference: JointReference) -> np.ndarray:
    """Gravity torque along the reference, G(q_d[k]), computed once per trajectory.

    Args:
        model: joint-space dynamics model.
        reference: desired motion, N samples of n joints.

    By the model's `inverse_dynamics_along` at rest (q̇ = q̈ = 0) if it has one
    (`TrajectoryDynamicsModel`), else sample by sample with G.

    Returns:
        Gravity torque [N·m], shape (N, n), read-only.

    Raises:
        ParameterError: the model lacks M, C or G, returns wrong shapes or a non-finite torque.
    """
    q = reference.q
    if isinstance(model, DynamicsModel) and isinstance(model, TrajectoryDynamicsModel):
        rest = np.zeros_like(q)
        with np.errstate(over="ignore", invalid="ignore"):  # reported below, with the sample
            tau = np.array(model.inverse_dynamics_along(q, rest, rest), dtype=float)
        if tau.shape != q.shape:
            raise ParameterError(f"model.inverse_dynamics_along must have shape {q.shape}, got {tau.shape}")
        return _checked(tau, "gravity torque")
    check_model(model, q[0], reference.qd[0])
    tau = np.empty_like(q)
    with np.errstate(over="ignore", invalid="ignore"):  # reported below, with the sample
        for k in range(q.shape[0]):
            tau[k] = model.G(q[k])
    return _checked(tau, "gravity torque")
