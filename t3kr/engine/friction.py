"""Joint friction of a robot's drives and passive joints (the effects a rigid model misses).

Per actuated joint, at the joint side of the reducer, with q̇ the joint rate [rad/s] and τ
the drive torque [N·m] the motor delivers through the reducer:

    τ_f(q̇, τ) = [F_c + F_s exp(−(q̇/v_s)²) + (1 − η)|τ|] tanh(q̇/v_ε) + b q̇

- F_c: Coulomb friction (bearings, seals, gear teeth) [N·m];
- F_s, v_s: the Stribeck excess of static over Coulomb friction and its velocity;
- η: gearbox efficiency, a load-dependent Coulomb term (1 − η)|τ| (the usual model of a
  gear's mesh losses: a loss proportional to the transmitted torque);
- b: viscous friction [N·m·s/rad];
- v_ε: the sign function is smoothed by tanh(q̇/v_ε) so the dynamics stay smooth and RK4
  keeps its order; below |q̇| ≈ v_ε the friction is a steep viscous one, not a true stiction.

The passive joints (the T3KR's: the forearms' universal joints at the elbows; the plant
says which joints are real, not virtual) get viscous friction b_p q̇_p only. Every term
opposes the motion: the friction power τ_f·q̇ + b_p|q̇_p|² is >= 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from t3kr import checks


@dataclass(frozen=True)
class JointFriction:
    """Friction at the actuated joints (joint side of the reducer) and the passive joints.

    Defaults are all zero (the frictionless plant of the paper preset); the realistic
    preset's values are in `t3kr.experiments.presets`.

    Attributes:
        coulomb: F_c, Coulomb friction per actuated joint [N·m], >= 0.
        viscous: b, viscous friction per actuated joint [N·m·s/rad], >= 0.
        stribeck: F_s, excess of static over Coulomb friction [N·m], >= 0 (0: no Stribeck).
        stribeck_velocity: v_s, decay velocity of the Stribeck term [rad/s], > 0.
        smoothing_velocity: v_ε of tanh(q̇/v_ε), the smoothed sign [rad/s], > 0
            [ours: 0.01 rad/s, a hundredth of the task's joint rates (~1–5 rad/s), so
            friction is at full level over almost the whole motion].
        efficiency: η of the gearbox, in (0, 1]; the mesh loss is (1 − η)|τ| (1: lossless).
        passive_viscous: b_p, viscous friction at each passive (elbow) revolute joint
            [N·m·s/rad], >= 0.
    """

    coulomb: float = 0.0
    viscous: float = 0.0
    stribeck: float = 0.0
    stribeck_velocity: float = 0.1
    smoothing_velocity: float = 0.01
    efficiency: float = 1.0
    passive_viscous: float = 0.0

    def __post_init__(self) -> None:
        for name in ("coulomb", "viscous", "stribeck", "passive_viscous"):
            checks.nonnegative(f"JointFriction.{name}", getattr(self, name))
        for name in ("stribeck_velocity", "smoothing_velocity"):
            checks.positive(f"JointFriction.{name}", getattr(self, name), "rad/s")
        checks.real("JointFriction.efficiency", self.efficiency, low=0.0, high=1.0, low_open=True)

    @property
    def is_zero(self) -> bool:
        """True if every term vanishes (the plant is frictionless)."""
        return (
            self.coulomb == 0
            and self.viscous == 0
            and self.stribeck == 0
            and self.efficiency == 1
            and self.passive_viscous == 0
        )

    def actuated_torque(self, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Friction torque τ_f at the actuated joints [N·m], shape (n,), opposing q̇.

        Args:
            qd: actuated joint rates [rad/s], shape (n,).
            tau: drive torques at the joints [N·m], shape (n,) (for the gear's mesh loss).
        """
        level = self.coulomb + (1.0 - self.efficiency) * np.abs(tau)
        if self.stribeck:
            level = level + self.stribeck * np.exp(-((qd / self.stribeck_velocity) ** 2))
        return level * np.tanh(qd / self.smoothing_velocity) + self.viscous * qd

    def passive_torque(self, qd_passive: np.ndarray) -> np.ndarray:
        """Viscous friction torque at the passive joints [N·m], shape of `qd_passive` [rad/s]."""
        return self.passive_viscous * qd_passive

    def regressor_columns(self, qd: np.ndarray) -> np.ndarray:
        """The identification regressor of F_c and b per joint: τ_f = Φ [F_c; b] (no Stribeck, η = 1).

        Args:
            qd: actuated joint rates [rad/s], shape (N, n).

        Returns:
            Φ, shape (N, n, 2n): column j is tanh(q̇_j/v_ε) on joint j, column n + j is q̇_j.
        """
        qd = np.asarray(qd, dtype=float)
        samples, n = qd.shape
        phi = np.zeros((samples, n, 2 * n))
        joints = np.arange(n)
        phi[:, joints, joints] = np.tanh(qd / self.smoothing_velocity)
        phi[:, joints, n + joints] = qd
        return phi


class FrictionCompensated:
    """A dynamics model plus joint friction, for the feedforward of the model-based controllers.

    M and G are the wrapped model's; C gains the diagonal D(q̇) with D_jj = τ_f,j(q̇)/q̇_j
    (Coulomb and viscous only, its limit F_c/v_ε + b at q̇_j = 0), so that
    C(q, q̇)q̇ = C_model(q, q̇)q̇ + τ_f(q̇): the feedforward M q̈_d + C q̇_d + G compensates
    the friction along the reference. Not for energy properties (D is dissipative, not skew).

    Args:
        model: any model with M(q), C(q, qd), G(q) (e.g. an identified `CodoureyModel`).
        coulomb: F_c per joint [N·m], shape (n,).
        viscous: b per joint [N·m·s/rad], shape (n,).
        smoothing_velocity: v_ε of tanh(q̇/v_ε) [rad/s].
    """

    def __init__(self, model, coulomb, viscous, smoothing_velocity: float = 0.01) -> None:
        self.model = model
        self.coulomb = np.asarray(coulomb, dtype=float)
        self.viscous = np.asarray(viscous, dtype=float)
        self.smoothing_velocity = checks.positive("smoothing_velocity", smoothing_velocity, "rad/s")

    def friction(self, qd: np.ndarray) -> np.ndarray:
        """τ_f(q̇) = F_c tanh(q̇/v_ε) + b q̇ [N·m], shape (n,)."""
        return self.coulomb * np.tanh(qd / self.smoothing_velocity) + self.viscous * qd

    def M(self, q: np.ndarray) -> np.ndarray:
        """Mass matrix of the wrapped model [kg·m²], shape (n, n)."""
        return self.model.M(q)

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis matrix of the wrapped model plus the friction diagonal, shape (n, n)."""
        qd = np.asarray(qd, dtype=float)
        v = self.smoothing_velocity
        small = np.abs(qd) < 1e-9
        ratio = np.where(small, 1.0 / v, np.tanh(qd / v) / np.where(small, 1.0, qd))
        return self.model.C(q, qd) + np.diag(self.coulomb * ratio + self.viscous)

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque of the wrapped model [N·m], shape (n,)."""
        return self.model.G(q)
