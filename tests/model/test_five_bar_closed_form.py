"""The five-bar's reduced dynamics against a closed-form planar derivation (no Pinocchio).

In the x–z plane a link's direction at pitch φ (a rotation about +y) is e(φ) = (cos φ, −sin φ).
Crank n turns about its base A_n at pitch φ_n = φ_n⁰ + q_n; its elbow is
E_n = A_n + l₁ e(φ_n); the tip P is the lower intersection of the circles of radius l₂
about E₁ and E₂, and the distal pitches ψ_n follow. Velocities: Ė_n = l₁ e'(φ_n) q̇_n and the
closure E₁ + l₂ e(ψ₁) = E₂ + l₂ e(ψ₂) gives l₂ [e'(ψ₁), −e'(ψ₂)] ψ̇ = Ė₂ − Ė₁. Then, from the
uniform rods' centres and pitch rates, M = Σ m J_cᵀ J_c + I J_ωᵀ J_ω, G = Σ m g ∂z_c/∂q, and
C q̇ by Christoffel symbols of M (finite differences of this closed-form M).
"""

import math

import numpy as np
import pytest

from t3kr.engine.loading import load_closed_loop
from t3kr.model.example_robots import FIVE_BAR, ROD_RADIUS, example_path

GRAVITY = 9.81
P = FIVE_BAR
D, L1, L2 = P["base_width"], P["crank"], P["distal"]
SPREAD = math.radians(P["spread"])
BASES = (np.array([-0.5 * D, 0.0]), np.array([0.5 * D, 0.0]))
PITCH0 = (math.atan2(math.cos(SPREAD), -math.sin(SPREAD)), math.atan2(math.cos(SPREAD), math.sin(SPREAD)))


def e(phi):
    return np.array([math.cos(phi), -math.sin(phi)])


def e_prime(phi):
    return np.array([-math.sin(phi), -math.cos(phi)])


def rod_inertia(mass, length):
    return mass * length**2 / 12.0 + 0.25 * mass * ROD_RADIUS**2


def jacobians(q):
    """[(mass, inertia, J_c (2×2), J_ω (2,))] of the four rods at actuated angles q."""
    phi = [PITCH0[n] + q[n] for n in range(2)]
    elbows = [BASES[n] + L1 * e(phi[n]) for n in range(2)]
    chord = elbows[1] - elbows[0]
    span = np.linalg.norm(chord)
    normal = np.array([-chord[1], chord[0]]) / span
    tip = 0.5 * (elbows[0] + elbows[1]) + math.sqrt(L2**2 - 0.25 * span**2) * normal
    if tip[1] > 0.5 * (elbows[0][1] + elbows[1][1]):
        tip = tip - 2.0 * math.sqrt(L2**2 - 0.25 * span**2) * normal
    psi = [math.atan2(-(tip - elbows[n])[1], (tip - elbows[n])[0]) for n in range(2)]
    elbow_rates = [np.outer(L1 * e_prime(phi[n]), np.eye(2)[n]) for n in range(2)]  # dE_n/dq, 2×2
    closure = np.column_stack([L2 * e_prime(psi[0]), -L2 * e_prime(psi[1])])
    psi_rates = np.linalg.solve(closure, elbow_rates[1] - elbow_rates[0])  # dψ/dq, 2×2
    bodies = []
    for n in range(2):
        bodies.append((P["crank_mass"], rod_inertia(P["crank_mass"], L1), 0.5 * elbow_rates[n], np.eye(2)[n]))
        centre = elbow_rates[n] + np.outer(0.5 * L2 * e_prime(psi[n]), psi_rates[n])
        bodies.append((P["distal_mass"], rod_inertia(P["distal_mass"], L2), centre, psi_rates[n]))
    return bodies


def mass_matrix(q):
    return sum(m * jc.T @ jc + inertia * np.outer(jw, jw) for m, inertia, jc, jw in jacobians(q))


def gravity(q):
    return sum(m * GRAVITY * jc[1] for m, _, jc, _ in jacobians(q))


def coriolis_times_rate(q, qd, eps=1e-6):
    dM = [(mass_matrix(q + eps * np.eye(2)[k]) - mass_matrix(q - eps * np.eye(2)[k])) / (2 * eps) for k in range(2)]
    return np.array(
        [sum((dM[k][i, j] - 0.5 * dM[i][j, k]) * qd[j] * qd[k] for j in range(2) for k in range(2)) for i in range(2)]
    )


@pytest.fixture(scope="module")
def five_bar():
    return load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))


@pytest.mark.parametrize("q", [(0.0, 0.0), (0.3, -0.2), (-0.25, -0.4), (0.5, 0.35)])
def test_reduced_dynamics_match_the_closed_form(five_bar, q):
    q = np.array(q)
    qd = np.array([1.3, -0.7])
    mass, coriolis, weight = five_bar.dynamics(q, qd)
    np.testing.assert_allclose(mass, mass_matrix(q), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(weight, gravity(q), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(coriolis @ qd, coriolis_times_rate(q, qd), rtol=1e-6, atol=1e-8)


def test_the_closed_form_is_not_trivially_equal():
    # A check that could fail: the closed form at one state is not that of another.
    assert np.abs(mass_matrix(np.array([0.3, -0.2])) - mass_matrix(np.zeros(2))).max() > 1e-4
    assert np.abs(gravity(np.array([0.3, -0.2])) - gravity(np.zeros(2))).max() > 1e-2
