"""Build the T3KR as a robot of the closed-loop engine, from its URDF and closure file.

The engine's `ClosedLoopRobot` gets the T3KR's accelerators: its closed-form assembly
(`ClosedFormAssembly`), the TCP's virtual joints as the pose of the end frame, and an
assembled configuration to start from (so no Newton runs at construction).
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pinocchio as pin

from t3kr.engine.closures import parse_closures, read_closures
from t3kr.engine.loading import read_urdf
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.errors import ModelFileError
from t3kr.model.assembly import ClosedFormAssembly
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import RobotParameters
from t3kr.model.urdf import (
    DEFAULT_CLOSURES,
    DEFAULT_URDF,
    POSE_JOINTS,
    T3KR_CLOSURE_TYPES,
    TCP_FRAME,
    generate_closures,
    generate_urdf,
)

PAYLOAD_JOINT = "psi"
"""The payload sits at the origin of the TCP body, the child of this joint."""

INERTIAL_JOINT_GROUPS = (("actuator_", "rear_arms"), ("elbow_", "forearms"), ("subplate_", "plate"), ("psi", "plate"))
"""Joint-name prefix → the body group whose model-only inertia factor its body carries
(`Inertias.inertia_factor`); the rotor inertia (armature) is the "actuators" group."""


def _tree_robot(urdf_params: RobotParameters, urdf_path: Path | None, closures_path: Path | None) -> ClosedLoopRobot:
    """The parsed tree as a checked engine robot with the T3KR's accelerators, before any inertia change."""
    if urdf_path is None and generate_urdf(urdf_params) == generate_urdf(RobotParameters()):
        urdf_path, closures_path = DEFAULT_URDF, DEFAULT_CLOSURES
    if urdf_path is not None:
        if closures_path is None:
            raise ModelFileError(f"URDF {urdf_path} was given without its closure file")
        text = read_urdf(urdf_path)
        closures = read_closures(closures_path, T3KR_CLOSURE_TYPES)
        source = str(urdf_path)
    else:
        text = generate_urdf(urdf_params)
        closures = parse_closures(generate_closures(urdf_params), "generated closures", T3KR_CLOSURE_TYPES)
        source = "generated T3KR URDF"
    try:
        model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as error:
        raise ModelFileError(f"Pinocchio cannot build a model from {source}: {error}") from error
    missing = [name for name in (*closures.actuated_joints, PAYLOAD_JOINT) if not model.existJointName(name)]
    if missing:
        raise ModelFileError(f"{source} has no joint(s) {missing} (the actuators and '{PAYLOAD_JOINT}', the payload's)")
    assembly = ClosedFormAssembly(model, Kinematics(urdf_params.geometry))
    return ClosedLoopRobot(
        model,
        closures,
        source,
        end_frame=TCP_FRAME,
        assembler=assembly,
        neutral=assembly.home(),
        pose_joints=POSE_JOINTS,
    )


# Every run builds a plant: the generated trees are parsed and checked once (files given by
# path are read each time, they may change).
_cached_tree_robot = functools.lru_cache(maxsize=16)(_tree_robot)


def build_closed_loop_model(
    params: RobotParameters,
    urdf_path: Path | None = None,
    closures_path: Path | None = None,
) -> ClosedLoopRobot:
    """The T3KR tree with its closures, gravity, rotor inertia, payload and inertia scale.

    The engine's `ClosedLoopRobot` carries the T3KR's accelerators: its closed-form
    assembly and the TCP's x, y, z, ψ joints as the pose of the end frame ("tcp").

    Args:
        params: parameters; when they shape the same URDF as the defaults and no path is
            given, the committed `urdf/t3kr.urdf` and `urdf/t3kr_closures.yaml` are loaded.
        urdf_path: a URDF file to load instead of generating one from `params`.
        closures_path: the closure file that goes with `urdf_path`.

    Raises:
        ModelFileError: a missing or malformed file, one Pinocchio cannot parse, or a
            tree that is not the T3KR's (a closure, an actuated or a pose joint missing).
    """
    inertias = params.inertias
    # Payload and inertia errors are applied to the built model, not written in the URDF.
    urdf_params = dataclasses.replace(params, inertias=dataclasses.replace(inertias.exact(), payload_mass=0.0))
    tree = (_cached_tree_robot if urdf_path is None else _tree_robot)(urdf_params, urdf_path, closures_path)
    robot = tree.copy()  # a copy: the caller's payload and scale must not reach the cache
    model = robot.model
    model.gravity.linear = np.array([0.0, 0.0, -params.gravity])
    for joint_id in range(1, model.njoints):
        for prefix, group in INERTIAL_JOINT_GROUPS:
            scale = inertias.inertia_factor(group)
            if model.names[joint_id].startswith(prefix) and scale != 1.0:
                body = model.inertias[joint_id]
                model.inertias[joint_id] = pin.Inertia(scale * body.mass, body.lever, scale * body.inertia)
    model.armature[robot.actuated] = inertias.inertia_factor("actuators") * params.reflected_actuator_inertia
    if inertias.payload_mass > 0.0:
        set_payload(model, model.inertias[model.getJointId(PAYLOAD_JOINT)].copy(), inertias.payload_mass)
    return robot


def set_payload(model: pin.Model, bare_tcp_inertia: pin.Inertia, mass: float) -> None:
    """Set the TCP body's inertia to `bare_tcp_inertia` plus a point mass `mass` [kg] at the TCP."""
    joint_id = model.getJointId(PAYLOAD_JOINT)
    model.inertias[joint_id] = bare_tcp_inertia + pin.Inertia(mass, np.zeros(3), np.zeros((3, 3)))
