"""Any closed-loop robot in a replay: its URDF's visual geometry, posed at its actuated values.

A run of a `t3kr.engine.robot.ClosedLoopRobot` stores `robot.metadata()`: the robot's
name and joint names (so the replay treats it as the serial arms' runs: q of shape
(N, n_a)) and "closed_loop", the text of the URDF and closure files it was loaded from,
so that the run replays wherever it is copied, without the files (meshes, if the URDF
draws any, are looked for in the URDF's recorded folder). Runs saved before the texts
were recorded name the files by path, and are loaded from there. The drawing
assembles the full tree at each frame (Newton warm-started from the previous frame, so
the assembly mode of the run is kept) and poses the URDF's visuals, primitives and
meshes (.dae, .stl, .obj) alike, with `t3kr.viewer.serial_drawing.SerialRobotVisual`'s code.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from t3kr.engine.closures import parse_closures
from t3kr.engine.loading import load_closed_loop, robot_from_texts
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.errors import ModelFileError, ParameterError, RunFileError
from t3kr.experiments.run import Run
from t3kr.viewer.serial_drawing import SerialRobotVisual


def is_closed_loop_run(run: Run) -> bool:
    """Whether `run` is of a generic closed-loop robot (its metadata has "closed_loop")."""
    return "closed_loop" in run.metadata


@dataclass(frozen=True)
class _TreeView:
    """The tree of a closed-loop robot as the `VisualArm` that `SerialRobotVisual` draws."""

    n: int
    name: str
    end_effector: str
    model: pin.Model


class ClosedLoopVisual(SerialRobotVisual):
    """The visual geometry of a closed-loop robot's URDF, posed at actuated values (a `RobotDrawing`).

    Args:
        robot: the robot.
        urdf_text: the text of its URDF; None: read from the file it was loaded from (`robot.files`).
        mesh_folders: folders where the URDF's relative and `package://` mesh paths are
            looked for, with `urdf_text` (the URDF's own folder otherwise).

    Raises:
        ModelFileError: no URDF text and no URDF file, or a geometry cannot be drawn.
    """

    def __init__(self, robot: ClosedLoopRobot, urdf_text: str | None = None, mesh_folders: Sequence[str] = ()) -> None:
        if urdf_text is None:
            if not robot.files:
                raise ModelFileError(f"{robot.source}: a replay draws a robot loaded from a URDF file or text")
            urdf = Path(robot.files[0])
            urdf_text, mesh_folders = urdf.read_text(encoding="utf-8"), [str(urdf.parent)]
        try:
            geometry = pin.buildGeomFromUrdfString(
                robot.model, urdf_text, pin.GeometryType.VISUAL, package_dirs=list(mesh_folders)
            )
        except (RuntimeError, ValueError) as error:
            raise ModelFileError(f"{robot.source}: cannot build its visual geometry: {error}") from error
        adapter = _TreeView(n=robot.model.nv, name=robot.name, end_effector=robot.end_frame, model=robot.model)
        super().__init__(adapter, geometry)
        self.closed_loop = robot
        self.n_joints = robot.n_actuated
        self.title = f"{robot.name} (closed loop)"
        self.point_name = f"end frame ({robot.end_frame})"
        self._last = robot.neutral.copy()

    def placements(self, q: np.ndarray) -> np.ndarray:
        """World ← geometry transforms [m], shape (G, 4, 4), at actuated values q, shape (n_a,).

        Raises:
            ParameterError: q does not have shape (n_a,).
            WorkspaceError: q cannot be assembled.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_joints,):
            raise ParameterError(f"{self.closed_loop.name}: q must have shape ({self.n_joints},), got {q.shape}")
        configuration, _ = self.closed_loop.assemble(q, guess=self._last)
        self._last = configuration
        pin.forwardKinematics(self._model, self._data, configuration)
        pin.updateGeometryPlacements(self._model, self._data, self._geometry_model, self._geometry_data)
        return np.array([placement.homogeneous for placement in self._geometry_data.oMg]).reshape(-1, 4, 4)


def closed_loop_visual_of(
    runs: Sequence[Run], robot: ClosedLoopRobot | None = None, names: Sequence[str] | None = None
) -> ClosedLoopVisual:
    """The drawing of closed-loop runs: of `robot`, or of the robot their metadata records.

    Raises:
        RunFileError: the recorded robot cannot be rebuilt, or the runs' joints are not the robot's.
    """
    if robot is not None:
        return ClosedLoopVisual(closed_loop_robot_of(runs, robot, names))
    robot = closed_loop_robot_of(runs, None, names)
    entry = runs[0].metadata["closed_loop"]
    if not _has_texts(entry):
        return ClosedLoopVisual(robot)
    folder = entry.get("mesh_folder")
    folders = [folder] if isinstance(folder, str) and folder and Path(folder).is_dir() else []
    try:
        return ClosedLoopVisual(robot, entry["urdf_text"], folders)
    except ModelFileError as error:
        name = names[0] if names else "run 1"
        raise RunFileError(f"run {name}: cannot draw its closed-loop robot {robot.name!r}: {error}") from error


def _has_texts(entry: Any) -> bool:
    return isinstance(entry, dict) and all(isinstance(entry.get(key), str) and entry[key] for key in TEXT_KEYS)


TEXT_KEYS = ("urdf_text", "closures_text")
"""Entries of metadata["closed_loop"] that hold the robot's files (`ClosedLoopRobot.metadata()`)."""


def closed_loop_robot_of(
    runs: Sequence[Run], robot: ClosedLoopRobot | None = None, names: Sequence[str] | None = None
) -> ClosedLoopRobot:
    """The robot that closed-loop runs are of: `robot`, or rebuilt from their metadata.

    From the recorded texts of its URDF and closure files if the metadata has them, else
    (a run saved before they were recorded) from the files it names.

    Raises:
        RunFileError: the robot cannot be rebuilt, or the runs' joints are not the robot's.
    """
    names = list(names) if names is not None else [f"run {i + 1}" for i in range(len(runs))]
    if robot is None:
        entry = runs[0].metadata["closed_loop"]
        try:
            robot = _recorded_robot(entry, names[0]) if _has_texts(entry) else _robot_from_files(entry)
        except (ModelFileError, KeyError, TypeError) as error:
            shown = {key: value for key, value in entry.items() if key not in TEXT_KEYS} if _has_texts(entry) else entry
            raise RunFileError(f"run {names[0]}: cannot load its closed-loop robot ({shown!r}): {error}") from error
    for name, run in zip(names, runs, strict=True):
        joints = tuple(run.metadata.get("joint_names", ()))
        if joints != robot.joint_names:
            raise RunFileError(
                f"run {name}: its joints {list(joints)} are not those of {robot.name}: {robot.joint_names}"
            )
    return robot


def _recorded_robot(entry: dict, run_name: str) -> ClosedLoopRobot:
    source = f"{entry.get('urdf') or 'the URDF'} recorded in run {run_name}"
    spec = parse_closures(
        entry["closures_text"], f"{entry.get('closures') or 'the closures'} recorded in run {run_name}"
    )
    return robot_from_texts(entry["urdf_text"], spec, source, entry.get("end_frame"))


def _robot_from_files(entry: dict) -> ClosedLoopRobot:
    return load_closed_loop(entry["urdf"], entry["closures"], entry.get("end_frame"))
