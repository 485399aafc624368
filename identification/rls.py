"""Recursive least squares with exponential forgetting, for vector measurements.

Model y_k = Φ_k θ + e_k, with y_k ∈ R^m, Φ_k ∈ R^{m×n}, e_k white with covariance R_k
(r I, or diag(r_k) for measurements of unequal, time-varying quality).
With forgetting factor λ ∈ (0, 1], the estimate minimises Σ_k λ^{K−k} ‖y_k − Φ_k θ‖²/r
plus the prior's weight, recursively (Ljung & Söderström, 1983):

    K_k = P_{k−1} Φ_kᵀ (λ R_k + Φ_k P_{k−1} Φ_kᵀ)⁻¹
    θ_k = θ_{k−1} + K_k (y_k − Φ_k θ_{k−1})
    P_k = (P_{k−1} − K_k Φ_k P_{k−1}) / λ

The memory is about 1/(1 − λ) samples: λ trades how fast a change of θ is followed
against how much noise passes. The state is explicit (`RlsState`), the update a pure
function (`rls_update`), and `RecursiveLeastSquares` a thin object around them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError

from .errors import IdentificationError


@dataclass(frozen=True, eq=False)
class RlsState:
    """θ_k and P_k.

    Attributes:
        theta: estimate, shape (n,).
        covariance: P, shape (n, n), symmetric positive definite (in units of r).
    """

    theta: np.ndarray
    covariance: np.ndarray


def rls_update(
    state: RlsState,
    regressor: np.ndarray,
    measurement: np.ndarray,
    forgetting: float,
    noise_variance: float | np.ndarray = 1.0,
) -> RlsState:
    """One RLS step (module docstring).

    Args:
        state: θ_{k−1}, P_{k−1}.
        regressor: Φ_k, shape (m, n).
        measurement: y_k, shape (m,).
        forgetting: λ in (0, 1].
        noise_variance: the variance of each measurement's noise (> 0): a scalar r
            (R_k = r I) or shape (m,) (R_k = diag).

    Returns:
        θ_k, P_k.
    """
    phi = np.atleast_2d(np.asarray(regressor, dtype=float))
    y = np.atleast_1d(np.asarray(measurement, dtype=float))
    if phi.shape != (y.shape[0], state.theta.shape[0]):
        raise IdentificationError(
            f"RLS regressor must have shape ({y.shape[0]}, {state.theta.shape[0]}), got {phi.shape}"
        )
    p = state.covariance
    p_phi_t = p @ phi.T
    variance = np.broadcast_to(np.asarray(noise_variance, dtype=float), y.shape)
    if not np.all(variance > 0):
        raise IdentificationError(f"RLS noise variances must be > 0, got {noise_variance!r}")
    innovation_covariance = forgetting * np.diag(variance) + phi @ p_phi_t
    gain = np.linalg.solve(innovation_covariance, p_phi_t.T).T
    theta = state.theta + gain @ (y - phi @ state.theta)
    covariance = (p - gain @ phi @ p) / forgetting
    return RlsState(theta=theta, covariance=0.5 * (covariance + covariance.T))


class RecursiveLeastSquares:
    """RLS estimator with forgetting: `update(Φ_k, y_k)` once per sample.

    Args:
        initial: θ_0, shape (n,).
        initial_std: prior standard deviation of each parameter, shape (n,) or scalar,
            in the parameters' units (P_0 = diag(initial_std²) / r).
        forgetting: λ in (0, 1]; `forgetting_for_memory` converts a memory time.
        noise_std: standard deviation of each measurement's noise, √r (> 0).
    """

    def __init__(
        self, initial: np.ndarray, initial_std: np.ndarray | float, forgetting: float, noise_std: float = 1.0
    ) -> None:
        theta = np.atleast_1d(np.asarray(initial, dtype=float)).copy()
        std = np.broadcast_to(np.asarray(initial_std, dtype=float), theta.shape)
        checks.real("RLS forgetting factor", forgetting, low=0.0, high=1.0, low_open=True)
        checks.positive("RLS noise_std", noise_std)
        if not np.all(np.isfinite(std) & (std > 0)):
            raise ParameterError(f"RLS initial_std must be > 0, got {initial_std!r}")
        self.forgetting = float(forgetting)
        self.noise_variance = float(noise_std) ** 2
        self._initial = RlsState(theta=theta, covariance=np.diag(std**2) / self.noise_variance)
        self.state = self._initial

    def reset(self) -> None:
        """Back to the prior."""
        self.state = self._initial

    @property
    def theta(self) -> np.ndarray:
        """Current estimate, shape (n,) (a copy)."""
        return self.state.theta.copy()

    @property
    def std(self) -> np.ndarray:
        """√diag(P) · √r: the estimate's standard deviation if the noise model holds, shape (n,)."""
        return np.sqrt(np.diag(self.state.covariance) * self.noise_variance)

    def update(
        self, regressor: np.ndarray, measurement: np.ndarray, relative_variance: float | np.ndarray = 1.0
    ) -> np.ndarray:
        """Take in one sample (Φ_k, y_k) and return the new estimate, shape (n,).

        Args:
            regressor: Φ_k, shape (m, n).
            measurement: y_k, shape (m,).
            relative_variance: this sample's noise variance over r, scalar or shape (m,)
                (> 1 trusts it less).
        """
        variance = self.noise_variance * np.asarray(relative_variance, dtype=float)
        self.state = rls_update(self.state, regressor, measurement, self.forgetting, variance)
        return self.theta


def forgetting_for_memory(memory: float, dt: float) -> float:
    """λ = 1 − dt / memory: the forgetting factor whose memory is `memory` [s] at period dt [s]."""
    checks.positive("RLS sample period dt", dt, "s")
    if not checks.positive("RLS memory", memory, "s") > dt:
        raise ParameterError(f"RLS memory ({memory!r} s) must exceed the sample period ({dt!r} s) > 0")
    return 1.0 - dt / memory
