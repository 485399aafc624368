"""Rest-to-rest joint moves through waypoints, as a `Task` on any closed-loop robot.

`rest_to_rest_task(robot, waypoints, move_time)` gives a `Task` whose reference is the
quintic law of `t3kr.control.reference.rest_to_rest_moves` at the control period, whose
plant is the robot's `ClosedLoopPlant` and whose controllers use the robot's own reduced
dynamics with the paper's gains carried over by joint inertia
(`t3kr.experiments.closed_loop_task.transferred_gains`).

Its parameters, by name (what a campaign's `[vary]` takes for such a task):

- `move_time` [s], `dwell` [s]: the task's speed and its rests;
- `payload_mass` [kg]: a mass on the end frame of the true plant for the whole run;
- `link_mass_scale.<link>`: factor s > 0 on the mass and inertia of one link of the true
  plant (its centre of mass stays); the controllers' model keeps the nominal link;
- `model_link_mass_scale.<link>`: the same factor on the controllers' model only.

`<link>` is any link of the URDF with a mass (`massive_links`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from t3kr import checks
from t3kr.control import JointReference
from t3kr.control.reference import rest_to_rest_moves
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.errors import ParameterError
from t3kr.experiments.closed_loop_task import transferred_gains
from t3kr.experiments.conditions import Conditions
from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.task import Task

PLANT_LINK_SCALE = "link_mass_scale"
MODEL_LINK_SCALE = "model_link_mass_scale"

T3KR_ONLY_CONDITIONS = (
    "inertia_error",
    "ff_model",
    "identified_theta",
    "identified_friction",
    "actuator_inertia_error",
    "rear_arm_inertia_error",
    "forearm_inertia_error",
    "plate_inertia_error",
    "friction_coulomb",
    "friction_viscous",
    "friction_stribeck",
    "passive_viscous",
    "gear_efficiency",
    "disturbance_force",
    "payload_masses",
    "payload_mass_error",
    "plant_actuator_inertia_error",
    "plant_rear_arm_mass_error",
    "plant_forearm_mass_error",
    "plant_plate_mass_error",
    "plant",
    "saturation",
)
"""`Conditions` fields that only the T3KR's scenarios model (its model errors, plant effects,
throws and torque limit); a joint-move task on another robot refuses them away from their defaults."""


def unsupported_conditions(conditions: Conditions) -> list[str]:
    """The fields of `T3KR_ONLY_CONDITIONS` that `conditions` sets away from their defaults."""
    defaults = Conditions()
    return [name for name in T3KR_ONLY_CONDITIONS if getattr(conditions, name) != getattr(defaults, name)]


def _floats(text: str | None, count: int) -> np.ndarray:
    values = np.array([float(item) for item in (text or "").split()] or [0.0] * count)
    return values if values.size == count else np.zeros(count)


def link_inertias(robot: ClosedLoopRobot) -> dict[str, pin.Inertia]:
    """Each massive link's inertia in its own frame, read from the robot's URDF: {link: pin.Inertia}.

    Raises:
        ParameterError: the robot was not loaded from a URDF file (`robot.files` is None).
    """
    if robot.files is None:
        raise ParameterError(f"{robot.source}: link masses are read from the URDF; the robot has no file")
    inertias = {}
    for link in ElementTree.parse(str(robot.files[0])).getroot().iter("link"):
        inertial = link.find("inertial")
        if inertial is None or (mass := inertial.find("mass")) is None:
            continue
        value = float(mass.get("value", "0"))
        if not value > 0:
            continue
        origin = inertial.find("origin")
        xyz = _floats(None if origin is None else origin.get("xyz"), 3)
        rpy = _floats(None if origin is None else origin.get("rpy"), 3)
        entry = inertial.find("inertia")
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        i = {key: float(entry.get(key, "0")) if entry is not None else 0.0 for key in keys}
        tensor = np.array(
            [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
        )
        rotation = pin.rpy.rpyToMatrix(*rpy)
        inertias[link.get("name", "")] = pin.Inertia(value, xyz, rotation @ tensor @ rotation.T)
    return inertias


def massive_links(robot: ClosedLoopRobot) -> tuple[str, ...]:
    """The links of the robot's URDF that have a mass (those a mass scale can name)."""
    return tuple(link_inertias(robot))


def scaled_links(robot: ClosedLoopRobot, scales: Mapping[str, float]) -> ClosedLoopRobot:
    """A copy of `robot` whose links' masses and inertias are multiplied by `scales` {link: s > 0}.

    Raises:
        ParameterError: a link without mass or not in the URDF (names the valid ones), or s ≤ 0.
    """
    if not scales:
        return robot
    inertias = link_inertias(robot)
    model = pin.Model(robot.model)
    for link, scale in scales.items():
        if link not in inertias:
            raise ParameterError(
                f"link {link!r} has no mass in {robot.source}; links with a mass: {', '.join(inertias)}"
            )
        checks.positive(f"mass scale of link {link!r}", scale)
        frame = model.frames[model.getFrameId(link, pin.FrameType.BODY)]
        link_parameters = frame.placement.act(inertias[link]).toDynamicParameters()
        joint_parameters = model.inertias[frame.parentJoint].toDynamicParameters()
        # Dynamic parameters are linear in the inertia: the joint keeps whatever else is welded to it.
        scaled = joint_parameters + (scale - 1.0) * link_parameters
        model.inertias[frame.parentJoint] = pin.Inertia.FromDynamicParameters(scaled)
    return ClosedLoopRobot(model, robot.spec, robot.source, robot.end_frame, robot.files)


def _fresh(robot: ClosedLoopRobot) -> ClosedLoopRobot:
    """A copy with its own Pinocchio data and dynamics cache, for one controller or one reference."""
    return robot.copy()


def parameter_names(robot: ClosedLoopRobot) -> dict[str, str]:
    """Every parameter `rest_to_rest_task` takes by name → its role ("task", "plant", "model")."""
    names = {"move_time": "task", "dwell": "task", "payload_mass": "plant"}
    for link in massive_links(robot):
        names[f"{PLANT_LINK_SCALE}.{link}"] = "plant"
        names[f"{MODEL_LINK_SCALE}.{link}"] = "model"
    return names


def rest_to_rest_task(
    robot: ClosedLoopRobot,
    waypoints: np.typing.ArrayLike,
    move_time: float,
    dwell: float = 0.0,
    conditions: Conditions | None = None,
    parameters: Mapping[str, float] | None = None,
    plant_step: float | None = None,
) -> Task:
    """Quintic rest-to-rest moves through `waypoints` on `robot`, as a `Task`.

    Args:
        robot: the closed-loop robot (`t3kr.load_closed_loop`), nominal.
        waypoints: actuated joint positions [rad or m], shape (K, n_a), K >= 2; row 0 is the start.
        move_time: duration of each move [s], > 0.
        dwell: rest after each move [s], >= 0.
        conditions: run conditions (control rate, plant step, sensor, drive, the controllers'
            discretisation, duration; defaults if None); the fields of `T3KR_ONLY_CONDITIONS`
            must keep their defaults.
        parameters: named parameters of the module docstring (`payload_mass`,
            `link_mass_scale.<link>`, `model_link_mass_scale.<link>`, and `move_time`,
            `dwell`, which override the arguments).
        plant_step: the plant's RK4 step [s] (the conditions' `plant_step` if None).

    Raises:
        ParameterError: waypoints of the wrong width (not n_a columns), bad durations, an
            unknown parameter (names the valid ones), an impossible value, or a T3KR-only condition.
    """
    conditions = conditions or Conditions()
    unsupported = unsupported_conditions(conditions)
    if unsupported:
        raise ParameterError(
            f"rest_to_rest on {robot.name}: {', '.join(unsupported)} model(s) the T3KR only; keep the default(s)"
        )
    parameters = dict(parameters or {})
    valid = parameter_names(robot)
    unknown = [key for key in parameters if key not in valid]
    if unknown:
        raise ParameterError(f"rest_to_rest: unknown parameter {unknown[0]!r}; valid: {', '.join(valid)}")
    move_time = float(parameters.get("move_time", move_time))
    dwell = float(parameters.get("dwell", dwell))
    waypoints = np.asarray(waypoints, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[1] != robot.n_actuated:
        raise ParameterError(
            f"rest_to_rest: waypoints must have shape (K, {robot.n_actuated}) for the actuated joints "
            f"{list(robot.joint_names)}, got {waypoints.shape}"
        )
    reference = rest_to_rest_moves(waypoints, move_time, conditions.control_period, dwell=dwell)
    if conditions.duration is not None:
        count = int(math.floor(conditions.duration / conditions.control_period + 1e-9)) + 1
        if count < reference.t.shape[0]:
            arrays = (reference.t, reference.q, reference.qd, reference.qdd)
            reference = JointReference(*(np.asarray(array)[:count] for array in arrays))
    payload = checks.nonnegative("rest_to_rest: payload_mass", parameters.get("payload_mass", 0.0), "kg")
    plant_robot = scaled_links(robot, _scales(parameters, PLANT_LINK_SCALE))
    model_robot = scaled_links(robot, _scales(parameters, MODEL_LINK_SCALE))
    step = conditions.plant_step if plant_step is None else plant_step
    # Gains from the nominal robot, whatever the sample: a campaign compares controllers, not retunings.
    nominal_gains: dict[str, Any] = {}

    def controller_factory(name: str, **options: Any):
        choice = resolve_controller(name)
        if choice.is_plugin:  # a plug-in's own defaults: no paper gains to carry over
            return choice.build(_fresh(model_robot), **options)
        key = choice.key
        if key not in nominal_gains:
            nominal_gains[key] = transferred_gains(_fresh(robot), key, reference)
        defaults = {"gains": nominal_gains[key], **choice.condition_options(conditions)}
        return choice.build(_fresh(model_robot), **{**defaults, **options})

    return Task(
        name=f"rest_to_rest {robot.name}",
        plant=lambda: ClosedLoopPlant(plant_robot, step=step),
        controller_factory=controller_factory,
        reference=reference,
        model=model_robot,
        cartesian_reference=_fresh(robot).poses(reference.q),
        end_frame=robot.end_frame,
        payload_schedule=((0.0, payload),) if payload > 0 else (),
        parameters={"move_time": move_time, "dwell": dwell, "waypoints": waypoints.tolist(), **parameters},
        parameter_roles={key: valid[key] for key in valid},
        conditions=conditions,
        metadata=robot.metadata(),
    )


def _scales(parameters: Mapping[str, float], prefix: str) -> dict[str, float]:
    return {key.split(".", 1)[1]: value for key, value in parameters.items() if key.startswith(prefix + ".")}
