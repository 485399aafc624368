"""Static postures: the robot held still at a few poses, which pins the gravity parameters.

At rest τ = G(q) = −k cos q + Jᵀ(0, 0, g m_g, 0): only k_arm and m_g act, and this part of
the Codourey model is exact for the plant (gravity share ½). Without static data, least
squares lets k_arm and m_g absorb part of the Codourey model's inertial approximation
error (they move by several percent), and the model then errs at rest, by more than a
100 g object weighs. Stacked with the exciting trajectory in one weighted least squares
(`stack_blocks`), the postures' small residuals give their rows a large weight, so
gravity comes from them and inertia from the motion. This is the usual static test of
identification practice.

Each posture is held for `hold` seconds under the controller; the angles and torques are
averaged over the second half of the hold, after the closed loop has settled.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from t3kr.control import Controller, JointReference

from t3kr.errors import ParameterError
from t3kr.experiments.simulation import DEFAULT_NOISE_STD
from t3kr.model.codourey import CodoureyModel
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import RobotParameters

from .excitation import ExcitationLimits
from .experiment import run_experiment
from .processing import StackedRows, regressor_along


def posture_grid(limits: ExcitationLimits | None = None, fraction: float = 0.8) -> np.ndarray:
    """Poses at the corners of the box shrunk by `fraction`, and its centre, shape (9, 4).

    ψ alternates between ±fraction·half_range_ψ from corner to corner.
    """
    limits = limits or ExcitationLimits()
    if not (0.0 <= fraction <= 1.0):
        raise ParameterError(f"fraction must be in [0, 1], got {fraction!r}")
    centre, half = np.asarray(limits.centre), fraction * np.asarray(limits.half_range)
    poses = [centre.copy()]
    for index, signs in enumerate(itertools.product((-1.0, 1.0), repeat=3)):
        pose = centre.copy()
        pose[:3] += np.asarray(signs) * half[:3]
        pose[3] += (1.0 if index % 2 else -1.0) * half[3]
        poses.append(pose)
    return np.array(poses)


@dataclass(frozen=True, eq=False)
class StaticData(StackedRows):
    """Averaged angles and torques at each posture.

    Attributes:
        poses: commanded poses [m, rad], shape (P, 4).
        q: mean measured angles [rad], shape (P, 4).
        tau: mean measured torques [N·m], shape (P, 4).
        regressor: Y(q, 0, 0) at each posture, shape (P, 4, 5).
    """

    poses: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    regressor: np.ndarray


def static_experiment(
    params: RobotParameters,
    model: CodoureyModel,
    poses: np.ndarray,
    *,
    hold: float = 0.2,
    dt: float = 1e-3,
    controller: Controller | None = None,
    noise_std: float = DEFAULT_NOISE_STD,
    torque_noise_std: float = 0.0,
    rng: np.random.Generator | None = None,
    **plant_effects: Any,
) -> StaticData:
    """Hold the plant at each pose and average what the sensors see (module docstring).

    Args:
        params: the robot.
        model: the Codourey model whose regressor is used.
        poses: poses to hold [m, rad], shape (P, 4).
        hold: time at each pose [s].
        dt: control period [s].
        controller: the controller (computed torque on the nominal model if None).
        noise_std: encoder noise [rad].
        torque_noise_std: torque sensor noise [N·m].
        rng: noise generator (`default_rng(0)` if None).
        **plant_effects: `friction`, `quantum` of `run_experiment`.

    Raises:
        WorkspaceError: a pose is out of reach.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    if poses.ndim != 2 or poses.shape[1] != 4 or poses.shape[0] < 1:
        raise ParameterError(f"poses must have shape (P, 4), got {poses.shape}")
    steps = int(round(hold / dt))
    if steps < 4:
        raise ParameterError(f"hold ({hold} s) must last at least 4 control periods ({dt} s)")
    rng = np.random.default_rng(0) if rng is None else rng
    kinematics = Kinematics(params.geometry)
    t = dt * np.arange(steps + 1)
    angles, torques = [], []
    for pose in poses:
        q = kinematics.inverse(pose)
        kinematics.check_regular(pose, q)
        still = np.tile(q, (t.shape[0], 1))
        reference = JointReference(t, still, np.zeros_like(still), np.zeros_like(still))
        _, measured = run_experiment(
            params,
            reference,
            controller=controller,
            noise_std=noise_std,
            torque_noise_std=torque_noise_std,
            rng=rng,
            **plant_effects,
        )
        settled = slice(t.shape[0] // 2, None)
        angles.append(measured.q[settled].mean(axis=0))
        torques.append(measured.tau[settled].mean(axis=0))
    q = np.array(angles)
    zeros = np.zeros_like(q)
    return StaticData(poses=poses, q=q, tau=np.array(torques), regressor=regressor_along(model, q, zeros, zeros))
