"""A spec's `[robot]` table (a URDF and its closures) with its `[task]` table (joint moves).

    [robot]
    urdf = "../urdf/examples/five_bar.urdf"       # relative to the spec file
    closures = "../urdf/examples/five_bar_3d.yaml"
    end_frame = "tip_1"                           # optional
    [task]
    kind = "rest_to_rest"
    waypoints = [[0.0, 0.0], [0.35, -0.15], [0.0, 0.0]]   # rad, one row per waypoint
    move_time = 0.4                               # s, > 0
    dwell = 0.1                                   # s, >= 0 (default 0)

The task is `t3kr.experiments.joint_task.rest_to_rest_task` on the robot loaded once per process.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from t3kr import checks
from t3kr.errors import ParameterError, T3KRError
from t3kr.experiments.campaign.task_source import TASK_KINDS, TaskParameter, TaskSource, load_robot
from t3kr.experiments.joint_task import parameter_names


def robot_source(robot: Any, task: Any, base: Path) -> TaskSource:
    """The source of a `[robot]` table with its `[task]` table.

    Raises:
        ParameterError: a missing or unknown key, a missing file, a robot that does not load,
            waypoints of the wrong width or a bad duration; the message names the key.
    """
    if not isinstance(robot, Mapping):
        raise ParameterError(f"robot: expected a table with urdf, closures (and end_frame), got {robot!r}")
    unknown = [key for key in robot if key not in ("urdf", "closures", "end_frame")]
    if unknown:
        raise ParameterError(f"robot.{unknown[0]}: unknown key; valid: urdf, closures, end_frame")
    paths = {}
    for key in ("urdf", "closures"):
        if key not in robot:
            raise ParameterError(f"robot.{key}: required key missing from the [robot] table")
        if not isinstance(robot[key], str):
            raise ParameterError(f"robot.{key}: expected a file name, got {robot[key]!r}")
        path = (base / robot[key]).resolve()
        if not path.is_file():
            raise ParameterError(f"robot.{key}: no file {robot[key]!r} (looked for {path})")
        paths[key] = str(path)
    end_frame = robot.get("end_frame")
    if end_frame is not None and not isinstance(end_frame, str):
        raise ParameterError(f"robot.end_frame: expected a frame name, got {end_frame!r}")
    try:
        loaded = load_robot(paths["urdf"], paths["closures"], end_frame)
    except T3KRError as error:
        raise ParameterError(f"robot: {error}") from None
    if not isinstance(task, Mapping):
        raise ParameterError(f"task: with a [robot] table, expected a [task] table (kind = ...), got {task!r}")
    unknown = [key for key in task if key not in ("kind", "waypoints", "move_time", "dwell")]
    if unknown:
        raise ParameterError(f"task.{unknown[0]}: unknown key; valid: kind, waypoints, move_time, dwell")
    kind = task.get("kind")
    if kind not in TASK_KINDS:
        raise ParameterError(f"task.kind: expected one of {', '.join(TASK_KINDS)}, got {kind!r}")
    waypoints = _waypoints(task.get("waypoints"), loaded.n_actuated, list(loaded.joint_names))
    move_time = _duration(task, "move_time", required=True)
    dwell = _duration(task, "dwell", required=False)
    roles = parameter_names(loaded)
    bounds = {"dwell": (0.0, True), "payload_mass": (0.0, True)}
    parameters = tuple(TaskParameter(name, role, *bounds.get(name, (0.0, False))) for name, role in roles.items())
    return TaskSource(
        "rest_to_rest", urdf=paths["urdf"], closures=paths["closures"], end_frame=end_frame,
        waypoints=waypoints, move_time=move_time, dwell=dwell, parameters=parameters,
    )  # fmt: skip


def _waypoints(value: Any, width: int, joints: list[str]) -> tuple[tuple[float, ...], ...]:
    if not (isinstance(value, list) and len(value) >= 2 and all(isinstance(row, list) for row in value)):
        raise ParameterError(f"task.waypoints: expected at least two rows of {width} angles [rad], got {value!r}")
    for index, row in enumerate(value):
        if len(row) != width:
            raise ParameterError(
                f"task.waypoints: row {index} {row!r} has {len(row)} values, expected {width} (one per actuated "
                f"joint {joints})"
            )
        for item in row:
            checks.real(f"task.waypoints: an angle of row {index} {row!r}", item, unit="rad")
    return tuple(tuple(float(item) for item in row) for row in value)


def _duration(task: Mapping, key: str, required: bool) -> float:
    if key not in task:
        if required:
            raise ParameterError(f"task.{key}: required key missing from the [task] table")
        return 0.0
    if key == "move_time":
        return checks.positive(f"task.{key}", task[key], "s")
    return checks.nonnegative(f"task.{key}", task[key], "s")
