"""Plants, models and references shared by the controller tests, served by the ``kit`` fixture.

The project runs pytest with ``--import-mode=importlib``, so test modules cannot
import a sibling helper module; they take these helpers from the fixture instead.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from t3kr.control import Controller, JointReference


def sine_reference(
    steps: int, n: int, dt: float, amplitude: float = 0.2, base_hz: float = 1.0, offset: float = 0.0
) -> JointReference:
    """q_d = offset + amplitude·sin(ω_i t + i), ω_i = 2π·base_hz·(1 + 0.3 i), exact derivatives."""
    t = np.arange(steps) * dt
    i = np.arange(n)
    w = 2.0 * np.pi * base_hz * (1.0 + 0.3 * i)
    phase = np.outer(t, w) + i
    q = offset + amplitude * np.sin(phase)
    qd = amplitude * w * np.cos(phase)
    qdd = -amplitude * w**2 * np.sin(phase)
    return JointReference(t, q, qd, qdd)


class LinearMassPlant:
    """M q̈ + g = τ with M diagonal and g a constant "gravity" torque, integrated exactly
    for a torque held over each period (zero-order hold).
    """

    def __init__(self, inertia: np.ndarray, gravity: np.ndarray) -> None:
        self.inertia = np.asarray(inertia, dtype=float)
        self.gravity = np.asarray(gravity, dtype=float)

    def advance(
        self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, t: float, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        acc = (tau - self.gravity) / self.inertia
        return q + dt * qd + 0.5 * dt**2 * acc, qd + dt * acc


class DiagonalModel:
    """DynamicsModel of a LinearMassPlant (M diagonal, C = 0, G constant), maybe mis-scaled."""

    def __init__(self, inertia: np.ndarray, gravity: np.ndarray) -> None:
        self._M = np.diag(np.asarray(inertia, dtype=float))
        self._C = np.zeros_like(self._M)
        self._G = np.asarray(gravity, dtype=float)

    def M(self, q: np.ndarray) -> np.ndarray:
        return self._M

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        return self._C

    def G(self, q: np.ndarray) -> np.ndarray:
        return self._G


class UltraLocalPlant:
    """q̈ = F(t) + α_true U, F(t) = c + A sin(ω t + φ) (unknown to the controller),
    integrated exactly for U held over each period.
    """

    def __init__(
        self, alpha: np.ndarray | float, c: np.ndarray, A: np.ndarray, omega: np.ndarray, phi: np.ndarray
    ) -> None:
        self.alpha = alpha
        self.c, self.A, self.omega, self.phi = c, A, omega, phi

    def F(self, t: float) -> np.ndarray:
        return self.c + self.A * np.sin(self.omega * t + self.phi)

    def advance(
        self, q: np.ndarray, qd: np.ndarray, u: np.ndarray, t: float, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        w, ph, A = self.omega, self.phi, self.A
        a_held = self.c + self.alpha * u
        cos0, cos1 = np.cos(w * t + ph), np.cos(w * (t + dt) + ph)
        sin0, sin1 = np.sin(w * t + ph), np.sin(w * (t + dt) + ph)
        dv = a_held * dt - (A / w) * (cos1 - cos0)
        dq = qd * dt + 0.5 * a_held * dt**2 + (A / w) * (dt * cos0 - (sin1 - sin0) / w)
        return q + dq, qd + dv


def closed_loop(
    controller: Controller, plant: object, reference: JointReference, q0: np.ndarray, qd0: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Run the loop over the whole reference; return (q, tau), both of shape (N, n)."""
    controller.reset(reference)
    steps, dt = reference.t.shape[0], reference.dt
    qs = np.empty_like(reference.q)
    taus = np.empty_like(reference.q)
    q, qd = np.array(q0, dtype=float), np.array(qd0, dtype=float)
    for k in range(steps):
        qs[k] = q
        tau = controller.step(k, q, qd)
        taus[k] = tau
        q, qd = plant.advance(q, qd, tau, reference.t[k], dt)  # type: ignore[attr-defined]
    return qs, taus


@pytest.fixture(scope="session")
def kit() -> SimpleNamespace:
    """The helpers above: sine_reference, LinearMassPlant, DiagonalModel, UltraLocalPlant,
    closed_loop."""
    return SimpleNamespace(
        sine_reference=sine_reference,
        LinearMassPlant=LinearMassPlant,
        DiagonalModel=DiagonalModel,
        UltraLocalPlant=UltraLocalPlant,
        closed_loop=closed_loop,
    )
