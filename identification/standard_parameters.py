"""The physical ("standard") parameters of the T3KR and how the Codourey θ groups them.

The Codourey model is linear in θ = (I_b, m_t, I_ψ, k_arm, m_g) (`t3kr.model.codourey`), and θ
is itself linear in the physical masses and inertias φ of the robot, θ = P φ:

| θ | = | in terms of φ |
|---|---|---|
| I_b [kg·m²] | | s (N² I_act + I_arm + r L_a² m_f) |
| m_t [kg] | | m_plate + 4 s (1 − r) m_f |
| I_ψ [kg·m²] | | I_tcp + 2 (d/2)² m_sub + 4 s (1 − r) (d/2)² m_f |
| k_arm [N·m] | | g (L_a/2 m_arm + r_g L_a m_f) |
| m_g [kg] | | m_plate + 4 (1 − r_g) m_f |

with φ = (I_act, I_arm, m_arm, m_f, m_plate, m_sub, I_tcp) (`STANDARD_NAMES`; m_plate
includes any payload), N the gear ratio, r and r_g the forearm's inertia and gravity
shares at the elbow, s the model-only inertia scale (1 for the robot), d the sub-plate
distance. Seven physical parameters act through five combinations only: the regressor
in φ, Y P, has rank 5 (`base_parameters` finds it by QR), so the data can give θ but
never, e.g., I_act apart from I_arm. The plant has no friction, so there are no
friction parameters.
"""

from __future__ import annotations

import numpy as np

from t3kr.model.parameters import RobotParameters

STANDARD_NAMES = ("I_act", "I_arm", "m_arm", "m_f", "m_plate", "m_sub", "I_tcp")
"""Physical parameters φ: rotor inertia (motor side), rear arm inertia about its axis,
rear arm mass, forearm mass (one chain), plate mass with payload, one sub-plate's mass,
TCP body inertia about z."""

STANDARD_UNITS = ("kg·m²", "kg·m²", "kg", "kg", "kg", "kg", "kg·m²")


def standard_parameters(params: RobotParameters) -> np.ndarray:
    """φ of `params`, shape (7,), in the order of `STANDARD_NAMES`."""
    inertias = params.inertias
    return np.array(
        [
            inertias.actuator_inertia,
            inertias.arm_inertia,
            inertias.arm_mass,
            inertias.forearm_mass,
            inertias.plate_mass + inertias.payload_mass,
            inertias.subplate_mass,
            inertias.tcp_inertia_z,
        ]
    )


def grouping_matrix(params: RobotParameters) -> np.ndarray:
    """P, shape (5, 7), with θ = P φ (module docstring); it depends on geometry and shares only."""
    inertias, geometry = params.inertias, params.geometry
    s, r, r_g = inertias.inertia_scale, inertias.forearm_inertia_share, inertias.forearm_gravity_share
    la, half, g = geometry.arm_length, 0.5 * geometry.subplate_distance, params.gravity
    n2 = params.drive.gear_ratio**2
    return np.array(
        [
            #  I_act   I_arm  m_arm       m_f                     m_plate m_sub       I_tcp
            [s * n2, s, 0.0, s * r * la**2, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 4.0 * s * (1.0 - r), 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 4.0 * s * (1.0 - r) * half**2, 0.0, 2.0 * half**2, 1.0],
            [0.0, 0.0, g * la / 2.0, g * r_g * la, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 4.0 * (1.0 - r_g), 1.0, 0.0, 0.0],
        ]
    )


def standard_regressor(regressor: np.ndarray, params: RobotParameters) -> np.ndarray:
    """Y P: the regressor in the physical parameters, from Y of shape (..., 4, 5) → (..., 4, 7)."""
    return np.asarray(regressor, dtype=float) @ grouping_matrix(params)
