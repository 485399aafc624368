"""Runs in the browser: self-contained meshcat replays and comparisons, and a live view.

One concept per module: `drawing` (what a replay draws of a robot: the `RobotDrawing`
contract and the T3KR's URDF primitives), `serial_drawing` (a serial arm's own meshes),
`runs` (the runs a replay accepts, and the drawing of their robot), `flights` (the thrown
objects), `camera`, `scene` (the meshcat commands and the animation), `page` (the HTML
page), `replay` (`write_replay`, which puts them together) and `live` (a run streamed to a
meshcat server on 127.0.0.1).

Layer: imports `t3kr.errors`, `t3kr.model`, `t3kr.serial`, `t3kr.trajectory` and
`t3kr.experiments` (the `Run` records it draws); nothing below imports it, and only
`t3kr.jobs` and `t3kr.cli` above do.
"""

from t3kr.errors import ReplayError
from t3kr.viewer.camera import Camera, camera_for_points, default_camera, scene_points
from t3kr.viewer.drawing import RobotDrawing, RobotVisual, primitive_shape
from t3kr.viewer.flights import Flight, flights, object_positions
from t3kr.viewer.page import MESHCAT_BUNDLE
from t3kr.viewer.replay import DISPLAY_FPS, write_replay
from t3kr.viewer.runs import (
    REPLAY_KEYS,
    REPLAY_METADATA,
    SERIAL_REPLAY_METADATA,
    check_replay_run,
    is_serial_run,
    load_replay_run,
    robot_drawing,
)
from t3kr.viewer.scene import CONTROLLER_COLORS, draw_target, floor_grid, path_line, setup_view, translation

__all__ = [
    "CONTROLLER_COLORS",
    "DISPLAY_FPS",
    "MESHCAT_BUNDLE",
    "REPLAY_KEYS",
    "REPLAY_METADATA",
    "SERIAL_REPLAY_METADATA",
    "Camera",
    "Flight",
    "ReplayError",
    "RobotDrawing",
    "RobotVisual",
    "camera_for_points",
    "check_replay_run",
    "default_camera",
    "draw_target",
    "flights",
    "floor_grid",
    "is_serial_run",
    "load_replay_run",
    "object_positions",
    "path_line",
    "primitive_shape",
    "robot_drawing",
    "scene_points",
    "setup_view",
    "translation",
    "write_replay",
]
