"""The replay's camera: where it stands so that it sees the whole run."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from t3kr.errors import ParameterError
from t3kr.experiments.run import Run
from t3kr.viewer.drawing import RobotDrawing
from t3kr.viewer.flights import flights
from t3kr.viewer.runs import robot_drawing

MESHCAT_FOV_DEG = 75.0
"""Vertical field of view of meshcat's default camera [deg] (fixed by the viewer)."""
VIEW_DIRECTION = np.array([-1.0, -0.4, 0.5])
"""World direction from the point looked at to the camera (normalized on use)."""


@dataclass(frozen=True)
class Camera:
    """Where the replay's camera is; meshcat orbits it about `target`, z up.

    Attributes:
        target: world point the camera looks at [m], shape (3,).
        position: world position of the camera [m], shape (3,).
    """

    target: np.ndarray
    position: np.ndarray

    def __post_init__(self) -> None:
        for name in ("target", "position"):
            value = np.array(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ParameterError(f"camera {name} = {value!r}: expected 3 finite coordinates [m]")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if np.linalg.norm(self.position - self.target) < 1e-6:
            raise ParameterError(f"camera position {self.position} coincides with its target: no view direction")

    @property
    def fov_deg(self) -> float:
        """Vertical field of view [deg]: meshcat's viewer fixes it."""
        return MESHCAT_FOV_DEG


def camera_for_points(points: np.ndarray, direction: np.ndarray = VIEW_DIRECTION) -> Camera:
    """A camera that sees every point of `points` [m], shape (M, 3), from `direction`."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    points = points[np.all(np.isfinite(points), axis=1)]
    low, high = points.min(axis=0), points.max(axis=0)
    target = 0.5 * (low + high)
    radius = max(0.5 * float(np.linalg.norm(high - low)), 0.1)
    distance = 1.05 * radius / math.sin(math.radians(MESHCAT_FOV_DEG) / 2.0)
    direction = np.asarray(direction, dtype=float)
    return Camera(target=target, position=target + distance * direction / np.linalg.norm(direction))


EXTENT_SAMPLES = 24
"""Poses of a run at which `scene_points` asks the robot for its extent."""


def scene_points(runs: Sequence[Run], visual: RobotDrawing) -> np.ndarray:
    """Points a replay of `runs` must show [m], shape (M, 3): robot, TCP paths, flights, target."""
    parts = []
    for run in runs:
        samples = np.unique(np.linspace(0, run.t.shape[0] - 1, EXTENT_SAMPLES).round().astype(int))
        parts += [visual.extent_points(run.q[samples]), run.X[:, :3], run.X_d[:, :3]]
        if "target" in run.metadata:
            parts.append(np.asarray(run.metadata["target"], dtype=float)[None, :])
            for flight in flights(run):
                parts.append(flight.path(16))
    points = np.vstack(parts)
    return points[np.all(np.isfinite(points), axis=1)]


def default_camera(runs: Sequence[Run], visual: RobotDrawing | None = None) -> Camera:
    """The camera of a replay of `runs`: it sees `scene_points(runs)`."""
    return camera_for_points(scene_points(runs, visual or robot_drawing(runs)))
