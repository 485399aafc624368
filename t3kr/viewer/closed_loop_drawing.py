"""Any closed-loop robot in a replay: its URDF's visual geometry, posed at its actuated values.

A run of a `t3kr.engine.robot.ClosedLoopRobot` stores `robot.metadata()`: the robot's
name and joint names (so the replay treats it as the serial arms' runs: q of shape
(N, n_a)) and "closed_loop", the URDF and closure files it was loaded from. The drawing
assembles the full tree at each frame (Newton warm-started from the previous frame, so
the assembly mode of the run is kept) and poses the URDF's visuals, primitives and
meshes (.dae, .stl, .obj) alike, with `t3kr.viewer.serial_drawing.SerialRobotVisual`'s code.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from t3kr.engine.loading import load_closed_loop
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
        robot: the robot, loaded from a URDF file (`robot.files`).

    Raises:
        ModelFileError: the robot has no URDF file, or a geometry cannot be drawn.
    """

    def __init__(self, robot: ClosedLoopRobot) -> None:
        if not robot.files:
            raise ModelFileError(f"{robot.source}: a replay draws a robot loaded from a URDF file")
        urdf = Path(robot.files[0])
        geometry = pin.buildGeomFromUrdf(
            robot.model, str(urdf), pin.GeometryType.VISUAL, package_dirs=[str(urdf.parent)]
        )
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


def closed_loop_robot_of(
    runs: Sequence[Run], robot: ClosedLoopRobot | None = None, names: Sequence[str] | None = None
) -> ClosedLoopRobot:
    """The robot that closed-loop runs are of: `robot`, or loaded from the files in their metadata.

    Raises:
        RunFileError: the files cannot be loaded, or the runs' joints are not the robot's.
    """
    names = list(names) if names is not None else [f"run {i + 1}" for i in range(len(runs))]
    if robot is None:
        entry = runs[0].metadata["closed_loop"]
        try:
            robot = load_closed_loop(entry["urdf"], entry["closures"], entry.get("end_frame"))
        except (ModelFileError, KeyError, TypeError) as error:
            raise RunFileError(f"run {names[0]}: cannot load its closed-loop robot ({entry!r}): {error}") from error
    for name, run in zip(names, runs, strict=True):
        joints = tuple(run.metadata.get("joint_names", ()))
        if joints != robot.joint_names:
            raise RunFileError(
                f"run {name}: its joints {list(joints)} are not those of {robot.name}: {robot.joint_names}"
            )
    return robot
