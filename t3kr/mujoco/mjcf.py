"""MJCF of the T3KR, translated link by link from the URDF that `t3kr.model.urdf` generates.

The MuJoCo model is the same tree as the Pinocchio one, by construction: every URDF link
with a one-DOF joint becomes a body with a hinge or a slide of the same name, its
inertial block is copied as is (mass, centre of mass, principal inertia in the link
frame), and a massless link fixed to its parent (a closure frame) becomes a site. So
the bodies, masses, COMs and inertias are the URDF's, not a second transcription.

On top of the tree:
- the six point closures of `t3kr.model.urdf.generate_closures` as `connect` equalities
  between two sites (both anchors explicit: MuJoCo's body/anchor form would take the
  second anchor from the reference configuration qpos0 = 0, which is not an assembly);
- the rotor inertia N²·I_act as the `armature` of the actuated joints, as the Pinocchio
  loader does (`model.armature`);
- the payload as extra mass at the origin of the TCP body (`tcp`), as `set_payload` does;
- a `motor` (ctrl = joint torque [N·m], unlimited) on each actuated joint;
- contacts off and joint limits left out: Pinocchio's plant has neither.

MuJoCo's constraints are soft: each closure row obeys a spring–damper reference
acceleration a_ref = −b·(J v) − k·r set by `solref`, mixed with the unconstrained motion
by the impedance d of `solimp`. The defaults here come from `studies/mujoco_settings.py`
(closure error and energy drift against the timestep and the stiffness).
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET

from t3kr import checks
from t3kr.engine.closures import parse_closures
from t3kr.errors import ModelFileError, ParameterError
from t3kr.model.build import PAYLOAD_JOINT
from t3kr.model.file_numbers import format_numbers as _fmt
from t3kr.model.parameters import RobotParameters
from t3kr.model.urdf import ACTUATED_JOINTS, T3KR_CLOSURE_TYPES, generate_closures, generate_urdf

INTEGRATORS = ("RK4", "implicitfast", "implicit", "Euler")
"""Values of MuJoCo's `option/integrator` that `mjcf` accepts."""

DEFAULT_INTEGRATOR = "RK4"
DEFAULT_TIMESTEP = 2e-4
"""MuJoCo step [s]: 5 RK4 steps per 1 ms control period (`studies/mujoco_settings.py`: 4e-9 rad
from the Pinocchio plant over the 0.2 s replay, closures within 1.3e-9 m, energy drift 1e-8)."""
DEFAULT_SOLREF = (4e-4, 1.0)
"""Closure time constant 2 × the step (MuJoCo's stiffest stable choice, k = 1/τ² = 6.25e6 1/s²),
critically damped."""
DEFAULT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
"""Impedance d = 0.9999 everywhere, MuJoCo's largest: the residual softness R = (1 − d)/d · A."""

_JOINT_TYPES = {"revolute": "hinge", "continuous": "hinge", "prismatic": "slide"}


def _numbers(text: str | None, default: str = "0 0 0") -> tuple[float, ...]:
    return tuple(float(v) for v in (text or default).split())


def _find(element: ET.Element, tag: str) -> ET.Element:
    """The child `tag` of a generated URDF element (ModelFileError if it has none)."""
    child = element.find(tag)
    if child is None:
        raise ModelFileError(f"URDF <{element.tag} name={element.get('name')!r}> has no <{tag}>")
    return child


def _attr(element: ET.Element, key: str) -> str:
    """The attribute `key` of a generated URDF element (ModelFileError if it has none)."""
    value = element.get(key)
    if value is None:
        raise ModelFileError(f"URDF <{element.tag} name={element.get('name')!r}> has no {key!r} attribute")
    return value


def _rpy_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of the URDF rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def _frame(element: ET.Element, xyz: tuple, rpy: tuple) -> None:
    if any(xyz):
        element.set("pos", _fmt(*xyz))
    if any(rpy):
        element.set("quat", _fmt(*_rpy_quaternion(*rpy)))


def _visuals(link: ET.Element, body: ET.Element, colors: dict[str, str]) -> None:
    """Visual geoms of a URDF link (no mass, no contact: inertias come from <inertial>)."""
    for visual in link.findall("visual"):
        origin = visual.find("origin")
        xyz = _numbers(origin.get("xyz") if origin is not None else None)
        rpy = _numbers(origin.get("rpy") if origin is not None else None)
        shape = _find(visual, "geometry")[0]
        geom = ET.SubElement(body, "geom", contype="0", conaffinity="0", group="1")
        if shape.tag == "cylinder":
            geom.set("type", "cylinder")
            geom.set("size", _fmt(float(_attr(shape, "radius")), 0.5 * float(_attr(shape, "length"))))
        elif shape.tag == "box":
            geom.set("type", "box")
            geom.set("size", _fmt(*(0.5 * v for v in _numbers(shape.get("size")))))
        else:
            geom.set("type", "sphere")
            geom.set("size", _fmt(float(_attr(shape, "radius"))))
        _frame(geom, xyz, rpy)
        material = visual.find("material")
        material_name = material.get("name") if material is not None else None
        if material_name is not None and material_name in colors:
            geom.set("rgba", colors[material_name])


def _check_options(integrator: str, timestep: float, solref: tuple, solimp: tuple) -> None:
    checks.choice("integrator", integrator, INTEGRATORS)
    checks.positive("timestep", timestep, "s")
    if len(solref) != 2 or not all(math.isfinite(v) for v in solref) or (solref[0] < 0) != (solref[1] < 0):
        raise ParameterError(
            f"solref must be (timeconst > 0, dampratio) or direct (-stiffness, -damping), got {solref!r}"
        )
    if len(solimp) != 5 or not (0 < solimp[0] < 1 and 0 < solimp[1] < 1 and solimp[2] >= 0):
        raise ParameterError(f"solimp must be (dmin, dmax, width, midpoint, power) with 0 < d < 1, got {solimp!r}")


def mjcf(
    params: RobotParameters | None = None,
    *,
    integrator: str = DEFAULT_INTEGRATOR,
    timestep: float = DEFAULT_TIMESTEP,
    solref: tuple[float, float] = DEFAULT_SOLREF,
    solimp: tuple[float, ...] = DEFAULT_SOLIMP,
    iterations: int = 50,
    tolerance: float = 1e-12,
) -> str:
    """MJCF text of the closed-loop T3KR for `params` (defaults if None).

    Args:
        params: robot parameters; the payload in them is put on the TCP body. Their
            `inertia_scale` must be 1 (the scale is for controllers' models, not a robot).
        integrator: MuJoCo integrator, "RK4" (default) or "implicitfast" (or "implicit", "Euler").
        timestep: MuJoCo step [s].
        solref: closure `solref`: (time constant [s], damping ratio) or, negative, the
            direct (−stiffness [1/s²], −damping [1/s]).
        solimp: closure `solimp` (dmin, dmax, width [m], midpoint, power).
        iterations: Newton solver iterations per step.
        tolerance: solver tolerance (relative cost improvement at which it stops).

    Raises:
        ParameterError: an option outside its range, or an inertia scale other than 1.
    """
    params = params or RobotParameters()
    _check_options(integrator, timestep, tuple(solref), tuple(solimp))
    if params.inertias.inertia_scale != 1.0:
        raise ParameterError(
            f"mjcf describes the robot itself: inertia_scale must be 1, got {params.inertias.inertia_scale}"
        )
    payload = params.inertias.payload_mass
    bare = dataclasses.replace(params, inertias=dataclasses.replace(params.inertias, payload_mass=0.0))
    urdf = ET.fromstring(generate_urdf(bare))
    closures = parse_closures(generate_closures(bare), "generated closures", T3KR_CLOSURE_TYPES)
    colors = {_attr(m, "name"): _attr(_find(m, "color"), "rgba") for m in urdf.findall("material")}
    links = {_attr(link, "name"): link for link in urdf.findall("link")}
    children: dict[str, list[ET.Element]] = {}
    for joint in urdf.findall("joint"):
        children.setdefault(_attr(_find(joint, "parent"), "link"), []).append(joint)
    closure_frames = {name for c in closures.closures for name in (c.frame_a, c.frame_b)}
    tcp_link = next(_attr(_find(j, "child"), "link") for j in urdf.findall("joint") if j.get("name") == PAYLOAD_JOINT)

    root = ET.Element("mujoco", model="t3kr")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    option = ET.SubElement(
        root,
        "option",
        timestep=_fmt(timestep),
        integrator=integrator,
        gravity=_fmt(0.0, 0.0, -params.gravity),
        solver="Newton",
        iterations=str(int(iterations)),
        tolerance=_fmt(tolerance),
        jacobian="dense",
    )
    ET.SubElement(option, "flag", contact="disable", energy="enable")
    worldbody = ET.SubElement(root, "worldbody")
    _visuals(links["base_link"], worldbody, colors)

    def collapsible(link_name: str) -> ET.Element | None:
        """The one moving joint out of a massless link at its origin (MuJoCo stacks it in the child body)."""
        joints = children.get(link_name, [])
        if links[link_name].find("inertial") is not None or link_name in closure_frames or len(joints) != 1:
            return None
        origin = _find(joints[0], "origin")
        if joints[0].get("type") == "fixed" or any(_numbers(origin.get("xyz"))) or any(_numbers(origin.get("rpy"))):
            return None
        return joints[0]

    def add_children(link_name: str, body: ET.Element) -> None:
        for joint in children.get(link_name, []):
            child_name = _attr(_find(joint, "child"), "link")
            origin = _find(joint, "origin")
            xyz, rpy = _numbers(origin.get("xyz")), _numbers(origin.get("rpy"))
            kind = joint.get("type")
            if kind == "fixed" and links[child_name].find("inertial") is None and child_name not in children:
                site = ET.SubElement(body, "site", name=child_name, size="0.005")
                _frame(site, xyz, rpy)
                continue
            # MuJoCo refuses massless moving bodies: a chain of massless links joined at one
            # point (the universal joint's cross, the x–y–z–ψ chain) becomes one body with
            # its joints in order, each axis in the frame the previous joints moved: the same kinematics.
            chain, merged = [joint] if kind != "fixed" else [], [child_name]
            while (following := collapsible(merged[-1])) is not None:
                chain.append(following)
                merged.append(_attr(_find(following, "child"), "link"))
            child_name = merged[-1]
            element = ET.SubElement(body, "body", name=child_name)
            _frame(element, xyz, rpy)
            inertial = links[child_name].find("inertial")
            mass = float(_attr(_find(inertial, "mass"), "value")) if inertial is not None else 0.0
            mass += payload if child_name == tcp_link else 0.0
            if mass > 0.0:
                if inertial is None:  # the payload on a massless TCP link: no origin or inertia to copy
                    raise ModelFileError(f"URDF link {child_name!r} carries the payload but has no <inertial>")
                inertia = _find(inertial, "inertia")
                ET.SubElement(
                    element,
                    "inertial",
                    pos=_fmt(*_numbers(_find(inertial, "origin").get("xyz"))),
                    mass=_fmt(mass),
                    diaginertia=_fmt(*(float(_attr(inertia, k)) for k in ("ixx", "iyy", "izz"))),
                )
            for moving in chain:
                moving_type = moving.get("type")
                if moving_type is None or moving_type not in _JOINT_TYPES:
                    raise ParameterError(
                        f"URDF joint {moving.get('name')!r} of type {moving.get('type')!r}: no MuJoCo match"
                    )
                hinge = ET.SubElement(
                    element,
                    "joint",
                    name=_attr(moving, "name"),
                    type=_JOINT_TYPES[moving_type],
                    axis=_fmt(*_numbers(_find(moving, "axis").get("xyz"))),
                    limited="false",
                )
                if moving.get("name") in ACTUATED_JOINTS:
                    hinge.set("armature", _fmt(params.reflected_actuator_inertia))
            if child_name in closure_frames:  # a closure on a body's origin: a site there
                ET.SubElement(element, "site", name=child_name, size="0.005")
            for name in merged:
                _visuals(links[name], element, colors)
            add_children(child_name, element)

    add_children("base_link", worldbody)
    equality = ET.SubElement(root, "equality")
    for closure in closures.closures:
        ET.SubElement(
            equality,
            "connect",
            name=f"{closure.frame_a}__{closure.frame_b}",
            site1=closure.frame_a,
            site2=closure.frame_b,
            solref=_fmt(*solref),
            solimp=_fmt(*solimp),
        )
    actuators = ET.SubElement(root, "actuator")
    for name in closures.actuated_joints:
        ET.SubElement(actuators, "motor", name=name, joint=name, gear="1", ctrllimited="false")
    ET.indent(root, space="  ")
    header = "<!-- Generated by t3kr.mujoco.mjcf() from t3kr.model.urdf.generate_urdf(); do not edit by hand. -->\n"
    return header + ET.tostring(root, encoding="unicode") + "\n"
