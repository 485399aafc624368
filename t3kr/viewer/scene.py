"""The scene of a replay: meshcat commands that draw the robots, paths and objects, and animate them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import umsgpack

from t3kr.experiments.run import Run
from t3kr.viewer._meshcat import (
    Animation,
    AnimationClip,
    MeshcatPath,
    SetAnimation,
    SetObject,
    SetProperty,
    SetTransform,
    mg,
)
from t3kr.viewer.camera import Camera, scene_points
from t3kr.viewer.drawing import RobotDrawing, ZCylinder, hex_color
from t3kr.viewer.flights import flights, object_positions
from t3kr.viewer.packing import PackedTrack, packb

ROOT = "/meshcat/t3kr"
"""Scene path under which everything of a replay lives."""
GHOST_OPACITY = 0.3
REFERENCE_COLOR = "#111111"
FLOOR_COLOR = "#a7adb5"
FLOOR_SPACING = 0.1
"""Spacing of the floor grid, drawn at the target's height [m]."""
TARGET_COLOR = "#f2b705"
OBJECT_COLORS = ("#00a6c8", "#c2185b", "#7cb342", "#6a1b9a", "#795548")
"""Colours of the thrown objects in a single replay (object 1, 2, ...)."""
CONTROLLER_COLORS = {
    "IRC": "#d62728",
    "FF-RISE": "#1f77b4",
    "FF-ST-SMC": "#2ca02c",
    "iPID": "#ff7f0e",
    "CT": "#9467bd",
    "PD": "#7f7f7f",
}
"""Colour of each controller: the same as in the figures (`t3kr.experiments.figures.COLORS`, tab10)."""
SPARE_COLORS = ("#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
"""Colours for controllers not in `CONTROLLER_COLORS` or seen twice."""
OBJECT_RADIUS = 0.035
"""Drawn radius of a 0.1 kg object [m] (radius ∝ mass^(1/3); large enough to show
around the TCP body while carried)."""


def _meshcat_path(path: str) -> MeshcatPath:
    return MeshcatPath(tuple(part for part in path.split("/") if part))


def translation(p: np.ndarray) -> np.ndarray:
    """The homogeneous transform, shape (4, 4), of a translation by p [m], shape (3,)."""
    matrix = np.eye(4)
    matrix[:3, 3] = p
    return matrix


class Scene:
    """The scene of a replay, as the page builds it.

    meshcat commands in the order they are to run, msgpack-encoded as meshcat sends them,
    then the copies of objects that the page makes (`copy_object`).
    """

    def __init__(self) -> None:
        self.commands: list[bytes] = []
        self.copies: list[dict] = []

    def _send(self, command) -> None:
        self.commands.append(umsgpack.packb(command.lower()))

    def set_object(self, path: str, obj: mg.Object) -> None:
        """Put `obj` at the scene path `path`."""
        self._send(SetObject(obj, path=_meshcat_path(path)))

    def set_transform(self, path: str, matrix: np.ndarray) -> None:
        """Place `path` by the homogeneous transform `matrix`, shape (4, 4) [m]."""
        self._send(SetTransform(np.asarray(matrix, dtype=float), _meshcat_path(path)))

    def set_property(self, path: str, key: str, value) -> None:
        """Set a property (visible, position, ...) of the object at `path`."""
        self._send(SetProperty(key, value, _meshcat_path(path)))

    def set_animation(self, animation: Animation) -> None:
        """Load `animation` on the page's player, played once (its keys packed by `t3kr.viewer.packing`)."""
        self.commands.append(packb(SetAnimation(animation, play=True, repetitions=1).lower()))

    def copy_object(self, source: str, path: str, color: str, opacity: float) -> None:
        """Have the page copy the object at `source` to `path` in `color` ("#rrggbb") and `opacity`.

        The copy shares the source's geometry (embedded once) and gets its own materials;
        the page makes it after running the commands, so `path`'s transform and animation
        are commands like any other.
        """
        self.copies.append(
            {
                "source": list(_meshcat_path(source).entries),
                "path": list(_meshcat_path(path).entries),
                "color": hex_color(color),
                "opacity": float(opacity),
            }
        )


def floor_grid(points: np.ndarray, floor_z: float, spacing: float = FLOOR_SPACING) -> mg.LineSegments:
    """A square grid at height `floor_z` [m] under the points (M, 3) [m], `spacing` [m] apart."""
    low = np.floor((points[:, :2].min(axis=0) - 0.2) / spacing) * spacing
    high = np.ceil((points[:, :2].max(axis=0) + 0.2) / spacing) * spacing
    xs = np.arange(low[0], high[0] + spacing / 2, spacing)
    ys = np.arange(low[1], high[1] + spacing / 2, spacing)
    segments = [[(x, low[1], floor_z), (x, high[1], floor_z)] for x in xs]
    segments += [[(low[0], y, floor_z), (high[0], y, floor_z)] for y in ys]
    vertices = np.asarray(segments, dtype=np.float32).reshape(-1, 3)
    return mg.LineSegments(mg.PointsGeometry(vertices.T.copy()), mg.LineBasicMaterial(color=hex_color(FLOOR_COLOR)))


def setup_view(sink, camera: Camera, floor: mg.LineSegments) -> None:
    """Background, floor grid, no axes, and the camera, on a meshcat scene `sink`.

    `sink` has `set_object(path, obj)`, `set_transform(path, matrix)` and
    `set_property(path, key, value)` (`Scene` here, a live visualizer in `t3kr.viewer.live`).
    Everything of the robot goes under `ROOT`, shifted so that the camera's target is at
    the origin, about which meshcat's orbit controls turn. meshcat's own 20 m grid is
    hidden: in headless Chromium's software WebGL only its far part was drawn (its lines
    run behind the camera), and a floor sized to the scene, at the target's height,
    reads better.
    """
    sink.set_property("/Background", "visible", False)  # the canvas is clear: the page shows
    sink.set_property("/Grid", "visible", False)
    sink.set_property("/Axes", "visible", False)
    sink.set_object(f"{ROOT}/floor", floor)
    offset = camera.position - camera.target
    # The camera lives in meshcat's y-up frame "rotated" = R_x(90°) of the world.
    sink.set_property("/Cameras/default/rotated/<object>", "position", [offset[0], offset[2], -offset[1]])
    sink.set_transform(ROOT, translation(-camera.target))


def path_line(points: np.ndarray, color: str, opacity: float = 1.0) -> mg.Line:
    """A polyline through the finite rows of `points` [m], shape (M, 3), colour "#rrggbb"."""
    points = np.asarray(points, dtype=float)
    points = points[np.all(np.isfinite(points), axis=1)]
    material = mg.LineBasicMaterial(color=hex_color(color), opacity=opacity, transparent=opacity < 1.0)
    return mg.Line(mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32)), material)


def draw_target(sink, target: np.ndarray) -> None:
    """The target P_f [m], shape (3,), as a disc and a point on a meshcat scene `sink`."""
    disc = mg.Mesh(ZCylinder(0.004, 0.05), mg.MeshPhongMaterial(color=hex_color(TARGET_COLOR), opacity=0.8))
    sink.set_object(f"{ROOT}/target/disc", disc)
    point = mg.Mesh(mg.Sphere(0.012), mg.MeshPhongMaterial(color=hex_color(TARGET_COLOR)))
    sink.set_object(f"{ROOT}/target/point", point)
    sink.set_transform(f"{ROOT}/target", translation(target))


def _frame_times(t_end: float, fps: float) -> np.ndarray:
    """Display frames 0, 1/fps, … and t_end [s]."""
    times = np.arange(int(math.floor(t_end * fps + 1e-9)) + 1) / fps
    if t_end - times[-1] > 1e-9:
        times = np.append(times, t_end)
    return times


def _transform_clip(transforms: np.ndarray, times: np.ndarray, fps: float) -> AnimationClip:
    """A clip keying position and quaternion of transforms (F, 4, 4) at times (F,) [s]."""
    frames = times * fps
    positions = transforms[:, :3, 3]
    quaternions = np.array([pin.Quaternion(matrix[:3, :3]).coeffs() for matrix in transforms])  # x, y, z, w
    return AnimationClip(
        tracks={
            "position": PackedTrack("position", "vector3", frames, positions),
            "quaternion": PackedTrack("quaternion", "quaternion", frames, quaternions),
        },
        fps=fps,
    )


def _position_clip(positions: np.ndarray, times: np.ndarray, fps: float) -> AnimationClip:
    track = PackedTrack("position", "vector3", times * fps, positions)
    return AnimationClip(tracks={"position": track}, fps=fps)


def _placements(visual: RobotDrawing, q: np.ndarray) -> np.ndarray:
    """Placements (F, G, 4, 4) at the poses q (F, n): in one go if the drawing can (`placements_along`)."""
    along = getattr(visual, "placements_along", None)
    return along(q) if along is not None else np.array([visual.placements(row) for row in q])


@dataclass
class Entry:
    """One run of a replay: its legend label, its colour, and whether its robot is solid or a ghost."""

    run: Run
    label: str
    color: str
    solid: bool


def entries_of(runs: list[Run]) -> list[Entry]:
    """The runs as entries: the first solid, each controller in its colour (a spare one if seen twice)."""
    controllers = [str(run.metadata.get("controller", f"run {i + 1}")) for i, run in enumerate(runs)]
    entries, used = [], set()
    spare = iter(SPARE_COLORS * (1 + len(runs)))
    for i, (run, controller) in enumerate(zip(runs, controllers, strict=True)):
        label = controller
        if controllers.count(controller) > 1:
            label += f" (seed {run.metadata['seed']})" if "seed" in run.metadata else f" (run {i + 1})"
        color = CONTROLLER_COLORS.get(controller)
        while color is None or color in used:
            color = next(spare)
        used.add(color)
        entries.append(Entry(run, label, color, solid=i == 0))
    return entries


SERIAL_FLOOR_Z = 0.0
"""Height of the floor grid under a serial arm without a target: its base plane [m]."""


def build_scene(entries: list[Entry], fps: float, visual: RobotDrawing, camera: Camera) -> Scene:
    """The scene of `entries`: view, reference path, target, and each run's robot, path and objects, animated."""
    scene = Scene()
    points = scene_points([entry.run for entry in entries], visual)
    per_entry = [flights(entry.run) for entry in entries]
    t_end = max(
        max([float(entry.run.t[-1])] + [flight.landing_time for flight in entry_flights])
        for entry, entry_flights in zip(entries, per_entry, strict=True)
    )
    metadata = entries[0].run.metadata
    target = np.asarray(metadata["target"], dtype=float) if "target" in metadata else None
    setup_view(scene, camera, floor_grid(points, float(target[2]) if target is not None else SERIAL_FLOOR_Z))
    times = _frame_times(t_end, fps)
    single = len(entries) == 1
    animation = Animation(default_framerate=fps)

    scene.set_object(f"{ROOT}/reference_path", path_line(entries[0].run.X_d[:, :3], REFERENCE_COLOR))
    if target is not None:
        draw_target(scene, target)

    for i, (entry, entry_flights) in enumerate(zip(entries, per_entry, strict=True)):
        run = entry.run
        q = np.column_stack([np.interp(times, run.t, run.q[:, j]) for j in range(run.q.shape[1])])
        placements = _placements(visual, q)  # (F, G, 4, 4)
        group = f"{ROOT}/robot" if entry.solid else f"{ROOT}/ghost_{i}"
        if entry.solid:
            meshes = visual.meshes()
        elif visual.copy_for_ghosts:
            meshes = None  # copies of the solid robot's, made by the page
        else:
            meshes = visual.meshes(entry.color, GHOST_OPACITY)
        for g, name in enumerate(visual.names):
            if not visual.moving[g] and not entry.solid:
                continue  # the base is the same for every run
            if meshes is None:
                scene.copy_object(f"{ROOT}/robot/{name}", f"{group}/{name}", entry.color, GHOST_OPACITY)
            else:
                scene.set_object(f"{group}/{name}", meshes[g])
            scene.set_transform(f"{group}/{name}", placements[0, g])
            if visual.moving[g]:
                animation.clips[_meshcat_path(f"{group}/{name}")] = _transform_clip(placements[:, g], times, fps)
        scene.set_object(f"{ROOT}/tcp_path_{i}", path_line(run.X[:, :3], entry.color))
        for flight in entry_flights:
            color = OBJECT_COLORS[flight.index % len(OBJECT_COLORS)] if single else entry.color
            radius = OBJECT_RADIUS * (max(flight.mass, 1e-3) / 0.1) ** (1.0 / 3.0)
            path = f"{ROOT}/objects_{i}/object_{flight.index + 1}"
            scene.set_object(f"{path}/ball", mg.Mesh(mg.Sphere(radius), mg.MeshPhongMaterial(color=hex_color(color))))
            keys = np.union1d(times, [flight.pick_time, flight.release_time, min(flight.landing_time, t_end)])
            keys = keys[(keys >= 0.0) & (keys <= t_end)]
            positions = object_positions(run, flight, keys)
            scene.set_transform(path, translation(positions[0]))
            animation.clips[_meshcat_path(path)] = _position_clip(positions, keys, fps)
            flight_line = path_line(flight.path(60), color, 0.6)
            scene.set_object(f"{ROOT}/flight_paths_{i}/object_{flight.index + 1}", flight_line)
    scene.set_animation(animation)
    return scene
