"""Periodic Cartesian excitation: a finite Fourier series per plate coordinate.

For each coordinate c of X = [x, y, z, ψ] (Swevers et al., IEEE T-RA 1997, written in
Cartesian space so that the workspace box is a bound on each coordinate):

    X_c(t)  = X̄_c + Σ_{k=1..H} [a_ck sin(kωt) − b_ck cos(kωt)] / (kω)
    Ẋ_c(t)  = Σ_k a_ck cos(kωt) + b_ck sin(kωt)
    Ẍ_c(t)  = Σ_k kω [−a_ck sin(kωt) + b_ck cos(kωt)]

with ω = 2π / period. The series is periodic with mean X̄, and it starts and ends every
period at rest with zero acceleration, Ẋ(0) = Σ_k a_k = 0 and Ẍ(0) = ω Σ_k k b_k = 0,
because the first harmonic's coefficients are fixed by the others:
a_c1 = −Σ_{k≥2} a_ck, b_c1 = −Σ_{k≥2} k b_ck. The free coefficients are the design
variables of `design_excitation`; scaling the coefficients of a coordinate scales its
excursion about the mean and keeps both conditions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError


def complete_coefficients(free: np.ndarray) -> np.ndarray:
    """Coefficients (a, b) of all H harmonics from those of harmonics 2..H.

    Args:
        free: shape (4, 2, H − 1): per coordinate, a_k and b_k for k = 2..H.

    Returns:
        shape (4, 2, H): with a_1 = −Σ a_k and b_1 = −Σ k b_k (rest start).
    """
    free = np.asarray(free, dtype=float)
    if free.ndim != 3 or free.shape[:2] != (4, 2):
        raise ParameterError(f"free coefficients must have shape (4, 2, H - 1), got {free.shape}")
    orders = np.arange(2, free.shape[2] + 2)
    first = np.stack([-free[:, 0].sum(axis=1), -(free[:, 1] * orders).sum(axis=1)], axis=1)
    return np.concatenate([first[:, :, None], free], axis=2)


@dataclass(frozen=True, eq=False)
class FourierTrajectory:
    """A periodic plate motion that starts at rest (see the module docstring).

    Attributes:
        mean: X̄ = [x, y, z, ψ] about which the plate moves [m, rad], shape (4,).
        coefficients: (a_ck, b_ck) [m/s or rad/s], shape (4, 2, H): index 0 of axis 1
            is a, index 1 is b; they must satisfy Σ a_k = 0 and Σ k b_k = 0.
        period: T = 2π/ω [s].
    """

    mean: np.ndarray
    coefficients: np.ndarray
    period: float

    def __post_init__(self) -> None:
        mean = np.array(self.mean, dtype=float)
        coefficients = np.array(self.coefficients, dtype=float)
        if mean.shape != (4,) or not np.all(np.isfinite(mean)):
            raise ParameterError(f"FourierTrajectory.mean must be 4 finite values, got {self.mean!r}")
        if coefficients.ndim != 3 or coefficients.shape[:2] != (4, 2) or coefficients.shape[2] < 2:
            raise ParameterError(
                f"FourierTrajectory.coefficients must have shape (4, 2, H) with H >= 2, got {coefficients.shape}"
            )
        if not np.all(np.isfinite(coefficients)):
            raise ParameterError("FourierTrajectory.coefficients must be finite")
        checks.positive("FourierTrajectory.period", self.period, "s")
        orders = np.arange(1, coefficients.shape[2] + 1)
        scale = max(1.0, float(np.abs(coefficients).max()))
        rate0 = coefficients[:, 0].sum(axis=1)
        acceleration0 = (coefficients[:, 1] * orders).sum(axis=1)
        if np.abs(rate0).max() > 1e-9 * scale or np.abs(acceleration0).max() > 1e-9 * scale * orders[-1]:
            raise ParameterError(
                "FourierTrajectory.coefficients must start at rest (Σ a_k = 0 and Σ k b_k = 0 per "
                f"coordinate), got Σ a_k = {rate0}, Σ k b_k = {acceleration0}; use complete_coefficients"
            )
        mean.setflags(write=False)
        coefficients.setflags(write=False)
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "coefficients", coefficients)

    @property
    def harmonics(self) -> int:
        """H, the number of harmonics."""
        return int(self.coefficients.shape[2])

    @property
    def omega(self) -> float:
        """Fundamental pulsation ω [rad/s]."""
        return 2.0 * math.pi / self.period

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """X, Ẋ, Ẍ at times t [s], shape (N,) → three arrays of shape (N, 4)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        orders = np.arange(1, self.harmonics + 1)
        phase = self.omega * np.outer(t, orders)  # (N, H)
        sin, cos = np.sin(phase), np.cos(phase)
        a, b = self.coefficients[:, 0], self.coefficients[:, 1]  # (4, H)
        kw = self.omega * orders
        pose = self.mean + sin @ (a / kw).T - cos @ (b / kw).T
        rate = cos @ a.T + sin @ b.T
        acceleration = -sin @ (a * kw).T + cos @ (b * kw).T
        return pose, rate, acceleration

    def sample(self, dt: float, periods: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """t, X, Ẋ, Ẍ every dt [s] over `periods` periods, both ends included.

        Raises:
            ParameterError: dt does not divide the period (to within 1e-9 relative),
                which the periodic data need, or periods < 1.
        """
        if not (isinstance(periods, int) and periods >= 1):
            raise ParameterError(f"periods must be an integer >= 1, got {periods!r}")
        steps = self.period / dt
        if not (dt > 0 and abs(steps - round(steps)) <= 1e-9 * steps):
            raise ParameterError(f"dt = {dt!r} s must divide the period {self.period} s")
        t = dt * np.arange(periods * round(steps) + 1)
        return (t, *self.evaluate(t))

    def scaled(self, factors: np.ndarray) -> FourierTrajectory:
        """The same motion with the excursion of each coordinate scaled, factors shape (4,)."""
        factors = np.asarray(factors, dtype=float).reshape(4, 1, 1)
        return FourierTrajectory(self.mean, self.coefficients * factors, self.period)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready description."""
        return {
            "mean": self.mean.tolist(),
            "coefficients_a": self.coefficients[:, 0].tolist(),
            "coefficients_b": self.coefficients[:, 1].tolist(),
            "period_s": self.period,
        }
