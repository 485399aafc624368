"""Loading a closed-loop robot from files: the URDF, the closure file, and half-joint welds.

Half-joint welds. example-parallel-robots often cuts a loop at a revolute joint by giving
each side its own revolute "half-joint" about the same axis, each carrying a massless
frame link, and welding the two frames with a 6D closure. The welded pair is then one
body on two coaxial revolute joints: besides the mechanism's motions it can spin about
their common axis while every other body stands still (one more degree of freedom than
the actuators, per such weld). That freedom is real kinematically, but the spinning body
has no inertia, so it carries no dynamics: the convention means one revolute joint. So
`load_closed_loop` locks one of the two half-joints (the one holding the closure's second
frame, at its assembled angle, `pin.buildReducedModel`): the weld then closes the loop
through the other, a revolute closure with the right mobility. A spin with inertia is a
real rotor and is left alone (the mobility check refuses the model and says why).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

from t3kr.engine.assembly import newton_on_closures
from t3kr.engine.closures import ClosureSpec, read_closures
from t3kr.engine.constraints import LoopConstraints
from t3kr.engine.robot import RANK_TOLERANCE, ClosedLoopRobot
from t3kr.errors import ModelFileError

MASSLESS_SPIN = 1e-9
"""Kinetic energy of a unit spin rate [J per (rad/s)²] below which the spinning body is massless."""


def read_urdf(path: Path) -> str:
    """Text of a URDF file, checked to be well-formed XML with a <robot> root.

    Raises:
        ModelFileError: missing, unreadable or malformed file.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ModelFileError(f"cannot read URDF file {path}: {error.strerror or error}") from error
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise ModelFileError(f"URDF file {path} is not well-formed XML: {error}") from error
    if root.tag != "robot":
        raise ModelFileError(f"URDF file {path} has root <{root.tag}>, expected <robot>")
    return text


def massless_spins(model: pin.Model, spec: ClosureSpec, source: str = "model") -> tuple[list[str], np.ndarray]:
    """The half-joints to lock: the joint of the second frame of each massless-spin weld.

    A weld (6D closure) spins when the joints of its two frames move it alike (their
    columns of the closure Jacobian are parallel: two coaxial revolute joints); the spin
    is massless when its kinetic energy at a unit rate is below `MASSLESS_SPIN`.

    Args:
        model: the tree.
        spec: its closures.
        source: how messages name it.

    Returns:
        The joint names (none if the closures cannot be met near the neutral configuration:
        `ClosedLoopRobot` then reports it) and the assembled configuration to lock them at,
        shape (nq,).
    """
    neutral = pin.neutral(model)
    try:
        constraints = LoopConstraints(model, spec, source)
    except ModelFileError:
        return [], neutral  # ClosedLoopRobot names the problem
    q = newton_on_closures(constraints, neutral, np.arange(model.nv))
    if q is None:
        return [], neutral
    jacobian = constraints.jacobian(q)
    mass = pin.crba(model, model.createData(), q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    actuated = {model.getJointId(name) for name in spec.actuated_joints if model.existJointName(name)}
    locked = []
    for closure in spec.closures:
        if closure.kind != "6D":
            continue
        joints = [model.frames[model.getFrameId(name)].parentJoint for name in (closure.frame_a, closure.frame_b)]
        if 0 in joints or joints[0] == joints[1] or actuated & set(joints):
            continue
        columns = [model.joints[joint].idx_v for joint in joints]
        block = jacobian[:, columns]
        _, singular, right = np.linalg.svd(block)
        if singular[1] > RANK_TOLERANCE * max(1.0, singular[0]):
            continue  # the two joints do not move the weld alike: no spin
        spin = np.zeros(model.nv)
        spin[columns] = right[-1]
        if spin @ mass @ spin < MASSLESS_SPIN:
            locked.append(model.names[joints[1]])
    return locked, q


def load_closed_loop(urdf_path, closures_path, end_frame: str | None = None) -> ClosedLoopRobot:
    """A closed-loop robot from a URDF (one-dimensional joints) and its closure file.

    A weld of two massless revolute half-joints is taken as the revolute closure it means
    (module docstring): one of them is locked, and named in `robot.locked_joints`.

    Args:
        urdf_path: the open tree; mesh paths relative to its folder or `package://`.
        closures_path: the closures (`t3kr.engine.closures`), with 3D and 6D types.
        end_frame: the frame a run records and a payload sits on (default: the first
            frame of the first closure).

    Raises:
        ModelFileError: see `ClosedLoopRobot`; also an unreadable file or one Pinocchio
            cannot parse.
    """
    urdf_path, closures_path = Path(urdf_path), Path(closures_path)
    text = read_urdf(urdf_path)  # a readable, well-formed URDF, or a ModelFileError naming it
    files = (urdf_path.resolve(), closures_path.resolve())
    return robot_from_texts(text, read_closures(closures_path), str(urdf_path), end_frame, files)


def robot_from_texts(
    urdf_text: str,
    spec: ClosureSpec,
    source: str,
    end_frame: str | None = None,
    files: tuple[Path, Path] | None = None,
) -> ClosedLoopRobot:
    """A closed-loop robot from the text of its URDF and its parsed closures (`load_closed_loop`'s rules).

    Args:
        urdf_text: the open tree, as URDF text.
        spec: its closures (`read_closures` or `parse_closures`).
        source: where the text comes from, for messages (a file name, "the URDF of run r").
        end_frame: as in `load_closed_loop`.
        files: the (URDF, closures) files it was read from, if any (`ClosedLoopRobot.files`).

    Raises:
        ModelFileError: text Pinocchio cannot parse, or see `ClosedLoopRobot`.
    """
    try:
        model = pin.buildModelFromXML(urdf_text)
    except (RuntimeError, ValueError) as error:
        raise ModelFileError(f"Pinocchio cannot build a model from {source}: {error}") from error
    locked: list[str] = []
    if all(model.joints[j].nq == model.joints[j].nv == 1 for j in range(1, model.njoints)):
        locked, assembled = massless_spins(model, spec, source)
        if locked:
            model = pin.buildReducedModel(model, [model.getJointId(name) for name in locked], assembled)
    return ClosedLoopRobot(model, spec, source, end_frame, files, locked_joints=locked)
