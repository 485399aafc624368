"""Tables of the lanes (`t3kr.model.lanes`): each lane's inertial numbers, read from its Pinocchio model.

The drivers (`lanes_numpy`, `lanes_numba`) read two arrays: per chain, shape
(CHAIN_FIELDS, B, 4) (the arm about its axis with its rotor, the forearm about its centre
of mass and about its elbow), and per lane, shape (LANE_FIELDS, B) (the plate's mass,
first moment and inertia about z, the payload's point, gravity, friction). Which bodies
carry mass is checked: the arms, the forearms, the two sub-plates and the TCP body.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from t3kr.engine.friction import JointFriction
from t3kr.errors import ParameterError
from t3kr.model.build import PAYLOAD_JOINT, build_closed_loop_model
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import RobotParameters
from t3kr.model.urdf import TCP_FRAME

OK, NO_ASSEMBLY, PARALLEL, SERIAL, NON_FINITE, NON_FINITE_TORQUE = 0, 1, 2, 3, 4, 5
"""Status of a lane after an evaluation or a step (OK is 0: a nonzero status is a failure)."""

# Rows of the per-chain table, shape (CHAIN_FIELDS, B, 4).
(ARM_AXIS, ARM_MX, ARM_MZ, FOREARM_MASS, FCX, FCY, FCZ,
 IXX, IYY, IZZ, IXY, IXZ, IYZ, EXX, EYY, EZZ, EXY, EXZ, EYZ, CHAIN_FIELDS) = range(20)  # fmt: skip
# Rows of the per-lane table, shape (LANE_FIELDS, B).
(PLATE_MASS, PLATE_HX, PLATE_HY, PLATE_IZZ, PAYLOAD_X, PAYLOAD_Y, GRAVITY, COULOMB, VISCOUS, STRIBECK,
 STRIBECK_VELOCITY, SMOOTHING_VELOCITY, EFFICIENCY, PASSIVE_VISCOUS, LANE_FIELDS) = range(15)  # fmt: skip


@dataclass(frozen=True)
class ChainGeometry:
    """The geometry every lane shares, per chain (arrays of shape (4,)) and scalars [m]."""

    ca: np.ndarray
    sa: np.ndarray
    signs: np.ndarray
    kx: np.ndarray
    ky: np.ndarray
    kz: np.ndarray
    la: float
    lf: float
    half: float


def chain_geometry(kinematics: Kinematics) -> ChainGeometry:
    """The lanes' shared geometry from the kinematics of the robot."""
    geometry = kinematics.geometry
    return ChainGeometry(
        ca=kinematics._cos_alpha.copy(),
        sa=kinematics._sin_alpha.copy(),
        signs=kinematics.signs.copy(),
        kx=kinematics._constant_x.copy(),
        ky=kinematics._constant_y.copy(),
        kz=kinematics._constant_z.copy(),
        la=geometry.arm_length,
        lf=geometry.forearm_length,
        half=0.5 * geometry.subplate_distance,
    )


def chain_inertias(model: pin.Model, n: int) -> list[float]:
    """One chain's row of the per-chain table (arm about its axis, forearm about its COM and its elbow)."""
    arm_id = model.getJointId(f"actuator_{n}")
    arm = model.inertias[arm_id]
    lever = arm.lever
    axis_inertia = arm.inertia[1, 1] + arm.mass * (lever[0] ** 2 + lever[2] ** 2)
    armature = model.armature[model.joints[arm_id].idx_v]
    forearm = model.inertias[model.getJointId(f"elbow_{n}_b")]
    c, com_inertia = forearm.lever, forearm.inertia
    elbow_inertia = com_inertia + forearm.mass * (c @ c * np.eye(3) - np.outer(c, c))
    row = [0.0] * CHAIN_FIELDS
    row[ARM_AXIS], row[ARM_MX], row[ARM_MZ] = axis_inertia + armature, arm.mass * lever[0], arm.mass * lever[2]
    row[FOREARM_MASS], row[FCX], row[FCY], row[FCZ] = forearm.mass, c[0], c[1], c[2]
    for rows, tensor in (
        ((IXX, IYY, IZZ, IXY, IXZ, IYZ), com_inertia),
        ((EXX, EYY, EZZ, EXY, EXZ, EYZ), elbow_inertia),
    ):
        for field, (i, j) in zip(rows, ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)), strict=True):
            row[field] = float(tensor[i, j])
    return row


def lane_tables(
    label: str,
    params: RobotParameters,
    friction: JointFriction | None,
    model: pin.Model | None = None,
    payload_on_model: float = 0.0,
) -> tuple[list[list[float]], list[float]]:
    """(per-chain rows (4, CHAIN_FIELDS), per-lane row (LANE_FIELDS,)) of one lane, from its Pinocchio model.

    Args:
        label: how messages name the lane ("lane 3").
        params: its parameters (exact inertias; its payload is not read here).
        friction: its friction, or None.
        model: its tree, e.g. a `T3KRPlant`'s (built from `params` if None, ~13 ms).
        payload_on_model: the payload [kg] `model` carries at the TCP (taken off its TCP body).

    Raises:
        ParameterError: a body with mass that the lanes' dynamics has no place for, or
            gravity not along −z.
    """
    if model is None:
        model = build_closed_loop_model(params.with_payload(0.0)).model
    handled = {model.getJointId(f"actuator_{n}") for n in range(1, 5)}
    handled |= {model.getJointId(f"elbow_{n}_b") for n in range(1, 5)}
    handled |= {model.getJointId(name) for name in ("subplate_plus_z", "subplate_minus_z", PAYLOAD_JOINT)}
    for joint_id in range(1, model.njoints):
        mass = model.inertias[joint_id].mass
        if joint_id not in handled and mass != 0.0:
            raise ParameterError(
                f"{label}: the body of joint {model.names[joint_id]!r} has mass {mass} kg; the lanes' dynamics "
                "has the arms, forearms, sub-plates and the TCP body only"
            )
    gravity = model.gravity.linear
    if gravity[0] != 0.0 or gravity[1] != 0.0:
        raise ParameterError(f"{label}: gravity must point along −z, got {gravity}")
    chains = [chain_inertias(model, n) for n in range(1, 5)]
    lane = [0.0] * LANE_FIELDS
    point = model.frames[model.getFrameId(TCP_FRAME)].placement.translation
    # The TCP body's mass, first moment and inertia about its origin (additive: the payload comes off).
    tcp = model.inertias[model.getJointId(PAYLOAD_JOINT)].toDynamicParameters()
    tcp -= pin.Inertia(payload_on_model, point, np.zeros((3, 3))).toDynamicParameters()
    half = 0.5 * params.geometry.subplate_distance
    plus = model.inertias[model.getJointId("subplate_plus_z")].mass
    minus = model.inertias[model.getJointId("subplate_minus_z")].mass
    lane[PLATE_MASS] = tcp[0] + plus + minus
    # First moment of the plate about the TCP in the ψ body's frame: the TCP body's and the sub-plates'.
    lane[PLATE_HX] = tcp[1] + half * (plus - minus)
    lane[PLATE_HY] = tcp[2]
    lane[PLATE_IZZ] = tcp[9] + (plus + minus) * half**2
    lane[PAYLOAD_X], lane[PAYLOAD_Y] = point[0], point[1]
    lane[GRAVITY] = -gravity[2]
    f = friction or JointFriction()
    lane[COULOMB], lane[VISCOUS], lane[STRIBECK] = f.coulomb, f.viscous, f.stribeck
    lane[STRIBECK_VELOCITY], lane[SMOOTHING_VELOCITY] = f.stribeck_velocity, f.smoothing_velocity
    lane[EFFICIENCY], lane[PASSIVE_VISCOUS] = f.efficiency, f.passive_viscous
    return chains, lane


def failure_reason(status: int, q: np.ndarray, pose: np.ndarray) -> str:
    """The message of a failed lane, in the words of the plant's errors."""
    if status == NO_ASSEMBLY:
        return (
            f"the closures cannot be met at q = {np.array2string(q, precision=6)} rad "
            f"(no assembly near X = {np.array2string(pose, precision=6)})"
        )
    if status == PARALLEL:
        return f"parallel singularity near X = {np.array2string(pose, precision=6)} (Hadamard ratio of A too small)"
    if status == SERIAL:
        return f"serial singularity (a chain's arm and forearm aligned) near q = {np.array2string(q, precision=6)} rad"
    if status == NON_FINITE:
        return "non-finite state"
    if status == NON_FINITE_TORQUE:
        return "non-finite torque command"
    raise ValueError(f"no failure has status {status}")
