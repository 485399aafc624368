"""Model-free control on the ultra-local model q̈ = F + αU (paper eq. 1–3, ν = 2)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from ._lane_estimator import LaneEstimator
from ._validation import GainValue
from .base import GainsT, _TrackingBase
from .estimators import EstimatorSpec, UltraLocalEstimator, as_estimator_spec
from .reference import JointReference


def mfc_input(alpha: GainValue, f_hat: np.ndarray, qdd_d: np.ndarray, u_c: np.ndarray) -> np.ndarray:
    """Model-free control input U(k) = (−F̂(k) + q̈_d(k) + U_c(k))/α (paper eq. 3).

    Args:
        alpha: α [rad/s² per N·m], scalar or shape (n,).
        f_hat: estimate of F at sample k [rad/s²], shape (n,).
        qdd_d: desired acceleration q̈_d(k) [rad/s²], shape (n,).
        u_c: feedback term U_c(k) [rad/s²], shape (n,).

    Returns:
        U(k) [N·m], shape (n,).
    """
    return (qdd_d + u_c - f_hat) / alpha


class ModelFreeController(_TrackingBase[GainsT]):
    """Base of the "intelligent" controllers: F̂ from an estimator, then eq. 3.

    At each sample: F̂(k) from the measured q (and the inputs already applied;
    the measured q̇ only at start-up, see :class:`UltraLocalEstimator`),
    U(k) = (−F̂(k) + q̈_d(k) + U_c(k))/α, and U(k) is recorded for the next
    estimates. Subclasses give U_c through ``_feedback`` and ``_reset_feedback``.
    The gain set must have a field ``alpha``.

    Args:
        estimator: F estimator design, or its name ("finite-difference", "algebraic").
    """

    def __init__(self, estimator: EstimatorSpec | str) -> None:
        super().__init__()
        self.estimator = as_estimator_spec(estimator)
        self._f_estimator: UltraLocalEstimator | None = None

    def _on_reset(self, reference: JointReference) -> None:
        self._f_estimator = UltraLocalEstimator(self.estimator, reference.dt, reference.n)
        self._reset_feedback(reference)

    def _reset_feedback(self, reference: JointReference) -> None:
        raise NotImplementedError

    def _on_reset_lanes(self, reference: JointReference, lanes: Sequence[Any]) -> None:
        self._f_estimator = LaneEstimator(self.estimator, reference.dt, (len(lanes), reference.n))
        self._reset_feedback(reference)

    def _on_keep_lanes(self, index: np.ndarray) -> None:
        cast(LaneEstimator, self._f_estimator).keep(index)
        self._keep_feedback(index)

    def _keep_feedback(self, index: np.ndarray) -> None:
        raise NotImplementedError

    def _feedback(self, e1: np.ndarray, e1_dot: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torque for sample k (see :class:`~t3kr.control.Controller`)."""
        e1, e1_dot = self._errors(k, q, qd)
        est = self._f_estimator
        alpha = self.gains.alpha  # type: ignore[attr-defined]
        f_hat = est.estimate(q, qd, alpha)  # type: ignore[union-attr]
        u = mfc_input(alpha, f_hat, self._qdd_d[k], self._feedback(e1, e1_dot))
        est.record_input(u)  # type: ignore[union-attr]
        return u

    def observe_applied(self, tau: np.ndarray) -> None:
        """Learn the torque the plant actually received over the last period [N·m], shape (n,).

        The simulator calls this after each ``step`` (after saturation, delay and lag), so
        that F̂(k + 1) subtracts the applied input, not the computed one (eq. 2 assumes
        they are equal). Without this call the computed U(k) is used.
        """
        self._f_estimator.correct_last_input(np.asarray(tau, dtype=float))  # type: ignore[union-attr]
