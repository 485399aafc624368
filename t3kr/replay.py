"""Watchable runs: one self-contained HTML file that replays a run, or compares several.

`write_replay` turns saved runs into a meshcat scene and writes it in the format of
meshcat's static export: the viewer's JavaScript bundle that ships in the `meshcat`
package, inlined, followed by the scene as msgpack-encoded meshcat commands. The file
opens from disk in any WebGL browser with no network and no server.

The scene, all on one time line driven by meshcat's animation player (Controls, top
right → Animations: play, pause, reset, a time slider):

- the robot drawn from its URDF's visual geometry, posed at the run's true joint angles
  q, keyed at the display rate: for a T3KR run the primitives of its URDF (`RobotVisual`,
  the closures solved by `T3KR.assemble`), for a run of a serial arm of example-robot-data
  (its metadata names the robot, `SerialRobot.metadata()`) the arm's own meshes
  (`t3kr.replay_serial.SerialRobotVisual`); both are `RobotDrawing`s, and `robot_drawing`
  picks one from the runs' metadata;
- the reference TCP (or end-effector) path X_d and the actual one X as lines, the target
  P_f if the run has one;
- each thrown object: waiting at its pick point, carried at the TCP, then flying its
  drag-free ballistic path from the plant's true state at release to the target height,
  where it stays;
- with several runs (a comparison), the first run's robot solid, the others as
  translucent ghosts in their controller's colour, every run's TCP path and objects in
  that colour, and a legend saying which colour is which controller. A mesh file is
  embedded once: a serial arm's ghosts are copies of the solid robot's meshes, made by
  the page after the scene is loaded (`_Scene.copy_object`).

Two differences from `meshcat.Visualizer.static_html`, which asks a running meshcat server
for the same text: the commands are built here without a server, and they are decoded
synchronously in the order written (meshcat's export wraps each in an asynchronous
`fetch` of a data URL, so the order and the moment the scene is complete are not fixed).
The page also reads a time from its URL fragment: `replay.html#t=1.25` opens paused at
t = 1.25 s (a link to a moment of a run; the browser test uses it).
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np
import pinocchio as pin
import umsgpack

from t3kr.errors import ModelFileError, ParameterError, RunFileError, T3KRError
from t3kr.robot import T3KR
from t3kr.run import Run
from t3kr.serial_robot import SerialRobot
from t3kr.trajectory.ballistics import ballistic_position, landing_point
from t3kr.urdf import generate_urdf

with warnings.catch_warnings():
    # meshcat 0.3.2 imports zmq.eventloop.ioloop (for its server), deprecated since pyzmq 17.
    warnings.filterwarnings("ignore", message="zmq.eventloop.ioloop is deprecated", category=DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation, AnimationClip, AnimationTrack
    from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform
    from meshcat.path import Path as MeshcatPath

__all__ = [
    "DISPLAY_FPS",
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

DISPLAY_FPS = 30.0
"""Default display rate of the replay's animation [frames/s]."""
REPLAY_KEYS = ("t", "q", "X", "X_d", "release_times", "release_states")
"""Arrays of a run file that a replay needs (`payload`, if present, gives the pick times)."""
REPLAY_METADATA = ("controller", "scenario", "target")
"""Metadata entries that a replay of a T3KR run needs."""
SERIAL_REPLAY_METADATA = ("robot", "joint_names")
"""Metadata entries that a replay of a serial arm's run needs (`SerialRobot.metadata()` gives
them; "controller", "seed" and "target" are used if present)."""
T3KR_JOINTS = 4
"""Actuated joints of the T3KR: a T3KR run's q has shape (N, 4)."""

MESHCAT_BUNDLE = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
"""The meshcat viewer's JavaScript bundle, inlined in every replay."""
MESHCAT_FOV_DEG = 75.0
"""Vertical field of view of meshcat's default camera [deg] (fixed by the viewer)."""

ROOT = "/meshcat/t3kr"
"""Scene path under which everything of a replay lives."""
VIEW_DIRECTION = np.array([-1.0, -0.4, 0.5])
"""World direction from the point looked at to the camera (normalized on use)."""
GHOST_OPACITY = 0.3
BACKGROUND_CSS = "linear-gradient(#ffffff, #d5dae1)"
"""The page's background, seen through the viewer's transparent canvas."""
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
"""Colour of each controller: the same as in the figures (`t3kr.plots.COLORS`, tab10)."""
SPARE_COLORS = ("#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
"""Colours for controllers not in `CONTROLLER_COLORS` or seen twice."""
OBJECT_RADIUS = 0.035
"""Drawn radius of a 0.1 kg object [m] (radius ∝ mass^(1/3); large enough to show
around the TCP body while carried)."""

_Y_TO_Z = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
"""R_x(90°): turns three.js's y-axis cylinder into the URDF's z-axis cylinder."""


class ReplayError(T3KRError, ValueError):
    """Runs that cannot be replayed together, or a broken meshcat installation."""


# --- the robot's visual geometry -------------------------------------------------------


class _ZCylinder(mg.Cylinder):
    """A cylinder along its z-axis (URDF, coal), drawn by three.js whose cylinders are along y."""

    def intrinsic_transform(self) -> np.ndarray:
        # meshcat flattens this matrix row by row and three.js reads it column by column.
        return _Y_TO_Z.T


def _hex(color: str) -> int:
    return int(color.lstrip("#"), 16)


def _rgba_to_int(rgba: np.ndarray) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def primitive_shape(geometry_object: pin.GeometryObject) -> mg.Geometry:
    """The meshcat geometry of a visual geometry object that is a cylinder, box or sphere.

    Raises:
        ModelFileError: it is another shape (the message names the geometry).
    """
    shape = geometry_object.geometry
    kind = type(shape).__name__
    if kind == "Cylinder":
        return _ZCylinder(2.0 * float(shape.halfLength), float(shape.radius))
    if kind == "Box":
        return mg.Box((2.0 * np.asarray(shape.halfSide, dtype=float)).tolist())
    if kind == "Sphere":
        return mg.Sphere(float(shape.radius))
    raise ModelFileError(
        f"visual geometry {geometry_object.name!r} is a {kind}: the replay draws cylinders, boxes and spheres"
    )


class RobotDrawing(Protocol):
    """What a replay draws of a robot: G meshcat objects, each posed at the joint angles q.

    Implemented by `RobotVisual` (the T3KR's URDF primitives) and
    `t3kr.replay_serial.SerialRobotVisual` (a serial arm's own meshes).

    Attributes:
        names: geometry object names, shape (G,); scene paths are `<group>/<name>`.
        moving: whether each geometry moves with the joints (False: fixed to the base), (G,).
        n_joints: n, the number of joint angles of a pose: q has shape (n,), a run's (N, n).
        title: the robot, as the page title and legend name it ("T3KR", "ur5 (example-robot-data)").
        point_name: what X and X_d are the path of ("TCP", "end-effector (tool0)").
        copy_for_ghosts: True: a ghost of a comparison is a copy of the solid robot's
            objects made by the page (large meshes are embedded once); False: `meshes`
            are asked for each ghost in its colour.
    """

    names: tuple[str, ...]
    moving: np.ndarray
    n_joints: int
    title: str
    point_name: str
    copy_for_ghosts: bool

    def meshes(self, color: str | None = None, opacity: float = 1.0) -> list[mg.Object]:
        """New meshcat objects, one per geometry (in `names` order), in their own colours or `color`."""
        ...

    def placements(self, q: np.ndarray) -> np.ndarray:
        """Homogeneous transforms world ← geometry [m], shape (G, 4, 4), at joint angles q, shape (n,)."""
        ...

    def extent_points(self, q: np.ndarray) -> np.ndarray:
        """World points [m], shape (M, 3), that the view must contain for the poses q, shape (F, n)."""
        ...


class RobotVisual:
    """The visual geometry of the robot's URDF as meshcat objects, posed at actuated angles.

    A `RobotDrawing` of the T3KR.

    Args:
        robot: the robot (its URDF file if it was loaded from one, else the URDF generated
            from its parameters); `T3KR()` if None.

    Attributes:
        names: geometry object names, shape (G,).
        colors: material colours RGBA in [0, 1], shape (G, 4).
        moving: whether each geometry moves with the joints (False: fixed to the base), (G,).

    Raises:
        ModelFileError: a visual geometry is not a cylinder, box or sphere (the replay
            draws primitives only; the message names the geometry).
    """

    n_joints = T3KR_JOINTS
    title = "T3KR"
    point_name = "TCP"
    copy_for_ghosts = False

    def __init__(self, robot: T3KR | None = None) -> None:
        self.robot = robot or T3KR()
        model = self.robot.closed_loop.model
        source = self.robot.closed_loop.source
        if Path(source).is_file():
            geometry_model = pin.buildGeomFromUrdf(model, source, pin.GeometryType.VISUAL)
        else:
            geometry_model = pin.buildGeomFromUrdfString(
                model, generate_urdf(self.robot.params), pin.GeometryType.VISUAL
            )
        self._model = model
        self._data = model.createData()
        self._geometry_model = geometry_model
        self._geometry_data = pin.GeometryData(geometry_model)
        objects = geometry_model.geometryObjects
        self.names = tuple(o.name for o in objects)
        self.colors = np.array([np.asarray(o.meshColor, dtype=float) for o in objects])
        self.moving = np.array([o.parentJoint != 0 for o in objects])
        self._shapes = [primitive_shape(o) for o in objects]

    def meshes(self, color: str | None = None, opacity: float = 1.0) -> list[mg.Mesh]:
        """New meshcat meshes, one per geometry object (in `names` order).

        Args:
            color: one colour (`"#rrggbb"`) for all, or None for the URDF materials.
            opacity: in (0, 1]; below 1 the material is transparent (a ghost).
        """
        meshes = []
        for shape, rgba in zip(self._shapes, self.colors, strict=True):
            value = _hex(color) if color is not None else _rgba_to_int(rgba)
            material = mg.MeshPhongMaterial(color=value, opacity=float(opacity), transparent=opacity < 1.0)
            meshes.append(mg.Mesh(shape, material))
        return meshes

    def placements(self, q: np.ndarray) -> np.ndarray:
        """World placements of every geometry object at actuated angles q.

        Args:
            q: actuated joint angles [rad], shape (4,).

        Returns:
            Homogeneous transforms world ← geometry [m], shape (G, 4, 4).

        Raises:
            DivergenceError, SingularityError: q is not an assembly of the mechanism.
        """
        configuration = self.robot.assemble(q).configuration
        pin.forwardKinematics(self._model, self._data, configuration)
        pin.updateGeometryPlacements(self._model, self._data, self._geometry_model, self._geometry_data)
        return np.array([placement.homogeneous for placement in self._geometry_data.oMg])

    def tcp_position(self, q: np.ndarray) -> np.ndarray:
        """TCP position [m], shape (3,), at actuated angles q [rad], shape (4,)."""
        return self.robot.forward_kinematics(q)[:3]

    def extent_points(self, q: np.ndarray) -> np.ndarray:
        """Points of the fixed base [m], shape (M, 3), whatever q: with the TCP paths they frame the T3KR."""
        return _base_points(self)


# --- camera ------------------------------------------------------------------------------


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


def _base_points(visual: RobotVisual) -> np.ndarray:
    """Points of the fixed base geometry (its placement centres and a ring of its radius)."""
    placements = visual.placements(np.zeros(4))[~visual.moving]
    centres = placements[:, :3, 3]
    ring = np.array([[np.cos(a), np.sin(a), 0.0] for a in np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)])
    reach = float(np.max(np.linalg.norm(centres[:, :2], axis=1))) + 0.05
    return np.vstack([centres, centres.mean(axis=0) + reach * ring])


EXTENT_SAMPLES = 24
"""Poses of a run at which `scene_points` asks the robot for its extent."""


def scene_points(runs: Sequence[Run], visual: RobotDrawing) -> np.ndarray:
    """Points a replay of `runs` must show [m], shape (M, 3): robot, TCP paths, flights, target."""
    points = []
    for run in runs:
        samples = np.unique(np.linspace(0, run.t.shape[0] - 1, EXTENT_SAMPLES).round().astype(int))
        points += [visual.extent_points(run.q[samples]), run.X[:, :3], run.X_d[:, :3]]
        if "target" in run.metadata:
            points.append(np.asarray(run.metadata["target"], dtype=float)[None, :])
            for flight in flights(run):
                points.append(flight.path(16))
    points = np.vstack(points)
    return points[np.all(np.isfinite(points), axis=1)]


def default_camera(runs: Sequence[Run], visual: RobotDrawing | None = None) -> Camera:
    """The camera of a replay of `runs`: it sees `scene_points(runs)`."""
    return camera_for_points(scene_points(runs, visual or robot_drawing(runs)))


# --- runs --------------------------------------------------------------------------------


def is_serial_run(run: Run) -> bool:
    """Whether `run` is of a serial arm (its metadata names the robot) rather than of the T3KR."""
    return "robot" in run.metadata


def check_replay_run(run: Run, name: str) -> Run:
    """Check that `run` has what a replay draws; return it.

    A T3KR run needs the metadata of `REPLAY_METADATA` and q of shape (N, 4); a serial
    arm's run (`is_serial_run`) those of `SERIAL_REPLAY_METADATA` and q of shape (N, n)
    with n its number of joint names. The target, if there is one, is 3 finite coordinates.

    Args:
        run: the run.
        name: how the messages name it (its file, or "run 2").

    Raises:
        RunFileError: a metadata entry is missing, or an array has the wrong shape or is
            not finite (the message names the key and both shapes).
    """
    serial = is_serial_run(run)
    missing = [key for key in (SERIAL_REPLAY_METADATA if serial else REPLAY_METADATA) if key not in run.metadata]
    if missing:
        raise RunFileError(f"run {name} lacks the metadata key(s) {', '.join(missing)} that a replay needs")
    if "target" in run.metadata:
        target = np.asarray(run.metadata["target"], dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise RunFileError(
                f"run {name}: metadata target = {run.metadata['target']!r}: expected 3 finite coordinates [m]"
            )
    if run.t.ndim != 1 or run.t.shape[0] < 2:
        raise RunFileError(f"run {name}: t has shape {run.t.shape}: expected (N,) with N >= 2")
    if not (np.all(np.isfinite(run.t)) and np.all(np.diff(run.t) > 0.0)):
        raise RunFileError(f"run {name}: t is not finite and strictly increasing")
    if run.release_times.ndim != 1:
        raise RunFileError(f"run {name}: release_times has shape {run.release_times.shape}: expected (K,)")
    n, k = run.t.shape[0], run.release_times.shape[0]
    if serial and not (
        isinstance(run.metadata["joint_names"], list) and all(isinstance(j, str) for j in run.metadata["joint_names"])
    ):
        raise RunFileError(
            f"run {name}: metadata joint_names = {run.metadata['joint_names']!r}: expected a list of names"
        )
    joints = len(run.metadata["joint_names"]) if serial else T3KR_JOINTS
    expected = {"q": (n, joints), "X": (n, 4), "X_d": (n, 4), "release_states": (k, 8)}
    if k == 0 and run.release_states.size == 0:
        expected.pop("release_states")  # no throw: an empty array of any shape
    for key, shape in expected.items():
        actual = getattr(run, key).shape
        if actual != shape:
            raise RunFileError(
                f"run {name}: {key} has shape {actual}: expected {shape} (N = len(t), K = len(release_times))"
            )
    for key in ("q", "X"):
        if not np.all(np.isfinite(getattr(run, key))):
            raise RunFileError(f"run {name}: {key} is not finite")
    return run


def load_replay_run(source: Path | Run, name: str | None = None) -> Run:
    """A run to replay: read from a file (only the keys a replay needs) or given, and checked.

    Raises:
        RunFileError: the file is missing, unreadable, or lacks a key of `REPLAY_KEYS` or
            of the metadata (`check_replay_run`), or an array has the wrong shape (the
            message names the file).
    """
    if isinstance(source, Run):
        return check_replay_run(source, name or "given")
    path = Path(source)
    return check_replay_run(Run.load(path, required=REPLAY_KEYS), str(path))


@dataclass(frozen=True)
class Flight:
    """One thrown object: picked, carried at the TCP, released, flying, landed.

    Attributes:
        index: object number, from 0.
        mass: its mass [kg] (metadata "masses"; 0.1 if absent).
        pick_time: when the payload carrying it rose [s] (the previous release if the run has no payload).
        release_time: release instant [s].
        release_position: TCP position at release [m], shape (3,).
        release_velocity: TCP velocity at release [m/s], shape (3,).
        landing_time: when it reaches the target's height [s] (release + 1 s if it never does).
        landing_position: where [m], shape (3,).
    """

    index: int
    mass: float
    pick_time: float
    release_time: float
    release_position: np.ndarray
    release_velocity: np.ndarray
    landing_time: float
    landing_position: np.ndarray = field(repr=False)

    def path(self, samples: int) -> np.ndarray:
        """Points of the flight from release to landing [m], shape (samples, 3)."""
        s = np.linspace(0.0, self.landing_time - self.release_time, samples)
        return ballistic_position(self.release_position, self.release_velocity, s)


def _pick_time(run: Run, release_time: float, previous: float) -> float:
    """When the object released at `release_time` was picked: where the payload last rose."""
    payload = run.payload
    if payload.shape == run.t.shape:
        before = np.flatnonzero((run.t[1:] <= release_time + 1e-12) & (payload[:-1] <= 0.0) & (payload[1:] > 0.0))
        if before.size:
            return float(run.t[before[-1] + 1])
    return previous


def flights(run: Run) -> list[Flight]:
    """The run's thrown objects, from its true release states (non-finite ones are left out).

    A run without a target (metadata "target": where the objects land) has none.
    """
    if "target" not in run.metadata:
        return []
    target_z = float(np.asarray(run.metadata["target"], dtype=float)[2])
    masses = list(run.metadata.get("masses", []))
    result = []
    previous = float(run.t[0])
    for k, (release_time, state) in enumerate(zip(run.release_times, run.release_states, strict=True)):
        release_time = float(release_time)
        if not np.all(np.isfinite(state[:7])):
            continue
        position, velocity = state[:3].copy(), state[4:7].copy()
        try:
            flight_time, landing = landing_point(position, velocity, target_z)
        except ParameterError:  # never reaches the target height: fly one second
            flight_time = 1.0
            landing = ballistic_position(position, velocity, flight_time)
        mass = float(masses[k]) if k < len(masses) else 0.1
        result.append(
            Flight(
                k,
                mass,
                _pick_time(run, release_time, previous),
                release_time,
                position,
                velocity,
                release_time + float(flight_time),
                landing,
            )
        )
        previous = release_time
    return result


def object_positions(run: Run, flight: Flight, times: np.ndarray) -> np.ndarray:
    """Where a thrown object is drawn at `times` [s], shape (M,) → (M, 3) [m].

    At its pick point (the TCP at the pick time) before the pick, at the TCP until the
    release, on its ballistic path until it reaches the target height, then there.
    """
    tcp = np.column_stack([np.interp(times, run.t, run.X[:, i]) for i in range(3)])
    pick = np.array([np.interp(flight.pick_time, run.t, run.X[:, i]) for i in range(3)])
    positions = tcp.copy()
    positions[times < flight.pick_time] = pick
    flying = (times >= flight.release_time) & (times <= flight.landing_time)
    positions[flying] = ballistic_position(
        flight.release_position, flight.release_velocity, times[flying] - flight.release_time
    )
    positions[times > flight.landing_time] = flight.landing_position
    return positions


def _rmse_x_mm(run: Run) -> float:
    error = run.X_d[:, :3] - run.X[:, :3]
    error = error[np.all(np.isfinite(error), axis=1)]
    return 1e3 * math.sqrt(float(np.mean(np.sum(error**2, axis=1)))) if error.size else math.nan


# --- the scene -----------------------------------------------------------------------------


def _meshcat_path(path: str) -> MeshcatPath:
    return MeshcatPath(tuple(part for part in path.split("/") if part))


def translation(p: np.ndarray) -> np.ndarray:
    """The homogeneous transform, shape (4, 4), of a translation by p [m], shape (3,)."""
    matrix = np.eye(4)
    matrix[:3, 3] = p
    return matrix


class _Scene:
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
        self._send(SetObject(obj, path=_meshcat_path(path)))

    def set_transform(self, path: str, matrix: np.ndarray) -> None:
        self._send(SetTransform(np.asarray(matrix, dtype=float), _meshcat_path(path)))

    def set_property(self, path: str, key: str, value) -> None:
        self._send(SetProperty(key, value, _meshcat_path(path)))

    def set_animation(self, animation: Animation) -> None:
        self._send(SetAnimation(animation, play=True, repetitions=1))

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
                "color": _hex(color),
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
    return mg.LineSegments(mg.PointsGeometry(vertices.T.copy()), mg.LineBasicMaterial(color=_hex(FLOOR_COLOR)))


def setup_view(sink, camera: Camera, floor: mg.LineSegments) -> None:
    """Background, floor grid, no axes, and the camera, on a meshcat scene `sink`.

    `sink` has `set_object(path, obj)`, `set_transform(path, matrix)` and
    `set_property(path, key, value)` (`_Scene` here, a live visualizer in `t3kr.live`).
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
    material = mg.LineBasicMaterial(color=_hex(color), opacity=opacity, transparent=opacity < 1.0)
    return mg.Line(mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32)), material)


def draw_target(sink, target: np.ndarray) -> None:
    """The target P_f [m], shape (3,), as a disc and a point on a meshcat scene `sink`."""
    disc = mg.Mesh(_ZCylinder(0.004, 0.05), mg.MeshPhongMaterial(color=_hex(TARGET_COLOR), opacity=0.8))
    sink.set_object(f"{ROOT}/target/disc", disc)
    sink.set_object(f"{ROOT}/target/point", mg.Mesh(mg.Sphere(0.012), mg.MeshPhongMaterial(color=_hex(TARGET_COLOR))))
    sink.set_transform(f"{ROOT}/target", translation(target))


def _frame_times(t_end: float, fps: float) -> np.ndarray:
    """Display frames 0, 1/fps, … and t_end [s]."""
    times = np.arange(int(math.floor(t_end * fps + 1e-9)) + 1) / fps
    if t_end - times[-1] > 1e-9:
        times = np.append(times, t_end)
    return times


def _transform_clip(transforms: np.ndarray, times: np.ndarray, fps: float) -> AnimationClip:
    """A clip keying position and quaternion of transforms (F, 4, 4) at times (F,) [s]."""
    frames = (times * fps).tolist()
    positions = transforms[:, :3, 3].tolist()
    quaternions = [pin.Quaternion(matrix[:3, :3]).coeffs().tolist() for matrix in transforms]  # x, y, z, w
    return AnimationClip(
        tracks={
            "position": AnimationTrack("position", "vector3", frames, positions),
            "quaternion": AnimationTrack("quaternion", "quaternion", frames, quaternions),
        },
        fps=fps,
    )


def _position_clip(positions: np.ndarray, times: np.ndarray, fps: float) -> AnimationClip:
    frames = (times * fps).tolist()
    track = AnimationTrack("position", "vector3", frames, positions.tolist())
    return AnimationClip(tracks={"position": track}, fps=fps)


@dataclass
class _Entry:
    run: Run
    label: str
    color: str
    solid: bool


def _entries(runs: list[Run]) -> list[_Entry]:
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
        entries.append(_Entry(run, label, color, solid=i == 0))
    return entries


SERIAL_FLOOR_Z = 0.0
"""Height of the floor grid under a serial arm without a target: its base plane [m]."""


def _build(entries: list[_Entry], fps: float, visual: RobotDrawing, camera: Camera) -> _Scene:
    scene = _Scene()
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
        placements = np.array([visual.placements(row) for row in q])  # (F, G, 4, 4)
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
            scene.set_object(f"{path}/ball", mg.Mesh(mg.Sphere(radius), mg.MeshPhongMaterial(color=_hex(color))))
            keys = np.union1d(times, [flight.pick_time, flight.release_time, min(flight.landing_time, t_end)])
            keys = keys[(keys >= 0.0) & (keys <= t_end)]
            positions = object_positions(run, flight, keys)
            scene.set_transform(path, translation(positions[0]))
            animation.clips[_meshcat_path(path)] = _position_clip(positions, keys, fps)
            flight_line = path_line(flight.path(60), color, 0.6)
            scene.set_object(f"{ROOT}/flight_paths_{i}/object_{flight.index + 1}", flight_line)
    scene.set_animation(animation)
    return scene


# --- the page -------------------------------------------------------------------------------

_STYLE = """
body { margin: 0; }
#meshcat-pane { width: 100vw; height: 100vh; overflow: hidden; background: %s; }
#t3kr-legend { position: absolute; left: 10px; bottom: 10px; padding: 8px 10px;
  background: rgba(255, 255, 255, 0.88); border: 1px solid #ccc; border-radius: 4px;
  font: 13px/1.45 sans-serif; color: #222; pointer-events: none; }
#t3kr-legend h1 { font-size: 14px; margin: 0 0 4px 0; }
#t3kr-legend .row { white-space: nowrap; }
#t3kr-legend .swatch { display: inline-block; width: 22px; height: 10px; margin-right: 6px;
  vertical-align: middle; border: 1px solid rgba(0, 0, 0, 0.25); }
#t3kr-legend .line { height: 0; border: 0; border-top: 2px solid; }
#t3kr-legend .hint { margin-top: 4px; color: #666; font-size: 11px; }
"""

_LOADER = """
(function () {
  var commands = %s;
  for (var i = 0; i < commands.length; i++) {
    var text = atob(commands[i]);
    var bytes = new Uint8Array(text.length);
    for (var j = 0; j < text.length; j++) { bytes[j] = text.charCodeAt(j); }
    viewer.handle_command_bytearray(bytes);
  }
  // Copies of objects (a serial arm's ghosts): the source's geometries, shared, in new materials.
  var copies = %s;
  function recolour(material, copy) {
    var result = material.clone();
    if (result.color) { result.color.setHex(copy.color); }
    result.transparent = copy.opacity < 1.0;
    result.opacity = copy.opacity;
    return result;
  }
  copies.forEach(function (copy) {
    var object = viewer.scene_tree.find(copy.source.concat(["<object>"])).object.clone();
    object.traverse(function (node) {
      if (Array.isArray(node.material)) {
        node.material = node.material.map(function (m) { return recolour(m, copy); });
      } else if (node.material) {
        node.material = recolour(node.material, copy);
      }
    });
    viewer.scene_tree.find(copy.path.concat(["<object>"])).set_object(object);
  });
  viewer.set_dirty();
  // Show the animation controls, with the long scene tree folded.
  viewer.gui.open();
  if (viewer.gui.__folders && viewer.gui.__folders["Scene"]) { viewer.gui.__folders["Scene"].close(); }
  // "#t=1.25" in the URL: pause the animation at 1.25 s.
  function seekFromHash() {
    var t = parseFloat(new URLSearchParams(window.location.hash.slice(1)).get("t"));
    if (!isFinite(t)) { return; }
    viewer.animator.pause();
    viewer.animator.seek(t);
    viewer.animator.display_progress(t);
  }
  seekFromHash();
  window.addEventListener("hashchange", seekFromHash);
})();
"""


def _swatch(color: str, text: str, kind: str = "box", opacity: float = 1.0) -> str:
    style = f"border-top-color: {color};" if kind == "line" else f"background: {color}; opacity: {opacity:g};"
    css = "swatch line" if kind == "line" else "swatch"
    return f'<div class="row"><span class="{css}" style="{style}"></span>{html.escape(text)}</div>'


def _summary(run: Run) -> str:
    parts = [f"RMSE_x {_rmse_x_mm(run):.3f} mm"]
    run_flights = flights(run)
    if run_flights:
        target = np.asarray(run.metadata["target"], dtype=float)
        misses = [1e3 * float(np.linalg.norm(f.landing_position[:2] - target[:2])) for f in run_flights]
        parts.append("landing error " + " / ".join(f"{m:.1f}" for m in misses) + " mm")
    return ", ".join(parts)


def _heading(run: Run, visual: RobotDrawing) -> str:
    """What the runs are of: "Scenario 1" (a T3KR run), "ur5 (example-robot-data)" (a serial arm's)."""
    scenario = run.metadata.get("scenario")
    if not is_serial_run(run):
        return f"Scenario {scenario}"
    return visual.title + (f", scenario {scenario}" if scenario is not None else "")


def _legend(entries: list[_Entry], visual: RobotDrawing) -> str:
    run = entries[0].run
    heading, point = _heading(run, visual), visual.point_name
    rows = []
    if len(entries) == 1:
        seed = f", seed {run.metadata['seed']}" if "seed" in run.metadata else ""
        title = f"{heading}: {entries[0].label}{seed}"
        rows.append(_swatch(REFERENCE_COLOR, f"reference {point} path X_d", "line"))
        rows.append(_swatch(entries[0].color, f"actual {point} path X ({_summary(run)})", "line"))
        for flight in flights(run):
            text = f"object {flight.index + 1} ({flight.mass:g} kg), released at {flight.release_time:.3f} s"
            rows.append(_swatch(OBJECT_COLORS[flight.index % len(OBJECT_COLORS)], text))
    else:
        title = f"{heading}: {len(entries)} runs compared"
        rows.append(_swatch(REFERENCE_COLOR, f"reference {point} path X_d", "line"))
        for entry in entries:
            role = "solid robot" if entry.solid else "ghost"
            drawn = f"{point} path, objects" if flights(entry.run) else f"{point} path"
            rows.append(
                _swatch(
                    entry.color,
                    f"{entry.label} — {role}, {drawn} ({_summary(entry.run)})",
                    opacity=1.0 if entry.solid else 0.55,
                )
            )
    if "target" in run.metadata:
        rows.append(_swatch(TARGET_COLOR, "target P_f"))
    hint = (
        "Controls (top right) → Animations: play, pause, reset, time slider; "
        "#t=1.2 after the file name opens paused at 1.2 s."
    )
    return (
        f'<div id="t3kr-legend"><h1>{html.escape(title)}</h1>{"".join(rows)}'
        f'<div class="hint">{html.escape(hint)}</div></div>'
    )


def _page(scene: _Scene, title: str, legend: str) -> str:
    try:
        bundle = MESHCAT_BUNDLE.read_text(encoding="utf-8")
    except OSError as error:
        raise ReplayError(
            f"meshcat's viewer bundle {MESHCAT_BUNDLE} cannot be read ({error}): reinstall meshcat"
        ) from error
    commands = json.dumps([base64.b64encode(command).decode("ascii") for command in scene.commands])
    copies = json.dumps(scene.copies)
    return "\n".join(
        [
            "<!DOCTYPE html>",
            "<html>",
            f'<head><meta charset="utf-8"><title>{html.escape(title)}</title>',
            f"<style>{_STYLE % BACKGROUND_CSS}</style></head>",
            "<body>",
            '<div id="meshcat-pane"></div>',
            legend,
            f"<script>\n{bundle}\n</script>",
            '<script>\nvar viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));\n'
            + _LOADER % (commands, copies)
            + "</script>",
            "</body>",
            "</html>",
            "",
        ]
    )


def robot_drawing(
    runs: Sequence[Run], robot: T3KR | SerialRobot | None = None, names: Sequence[str] | None = None
) -> RobotDrawing:
    """The drawing of the robot that `runs` (of one robot) are of, picked from their metadata.

    T3KR runs: `RobotVisual(robot)`. Runs of a serial arm (`is_serial_run`: metadata
    "robot", as `SerialRobot.metadata()` writes it): its own meshes,
    `t3kr.replay_serial.SerialRobotVisual`, of `robot` if given, else of the arm of
    example-robot-data that the metadata names. `names` name the runs in messages.

    Raises:
        ReplayError: `robot` is not the robot of the runs.
        RunFileError: the runs name an arm that is not in the catalogue, or one whose
            joints are not those of the runs (`t3kr.replay_serial.serial_robot_of`).
    """
    if not is_serial_run(runs[0]):
        if isinstance(robot, SerialRobot):
            raise ReplayError(f"the runs are of the T3KR, and the robot given is the serial arm {robot.name!r}")
        return RobotVisual(robot)
    from t3kr.replay_serial import SerialRobotVisual, serial_robot_of  # imports t3kr.replay

    name = runs[0].metadata["robot"]
    if isinstance(robot, T3KR):
        raise ReplayError(f"the runs are of the serial arm {name!r}, and the robot given is a T3KR")
    if robot is not None and robot.name != name:
        raise ReplayError(f"the runs are of the serial arm {name!r}, and the robot given is {robot.name!r}")
    return SerialRobotVisual(serial_robot_of(runs, robot, names))


def _task(run: Run) -> str:
    """What a comparison's runs must share: "scenario 1" (T3KR), "ur5" (a serial arm)."""
    if not is_serial_run(run):
        return f"scenario {run.metadata['scenario']}"
    scenario = f" scenario {run.metadata['scenario']}" if "scenario" in run.metadata else ""
    return f"{run.metadata['robot']}{scenario}"


def write_replay(
    run_paths_or_runs: Sequence[Path | Run],
    out: Path,
    *,
    overwrite: bool = False,
    fps: float = DISPLAY_FPS,
    robot: T3KR | SerialRobot | None = None,
    camera: Camera | None = None,
) -> Path:
    """Write the replay of one run, or the comparison of several runs of one scenario.

    The runs are of the T3KR, or of a serial arm of example-robot-data (their metadata
    names it; see `robot_drawing`), drawn with its own meshes.

    Args:
        run_paths_or_runs: run files (`.npz` from `Run.save`) or `Run` objects. One run:
            its replay. Several: a comparison; the first run's robot is solid, the others
            are ghosts, and a legend names each colour's controller.
        out: the HTML file to write (".html" is appended if it has another suffix).
        overwrite: replace `out` if it exists.
        fps: display rate of the animation [frames/s], > 0; the robot is keyed at this
            rate whatever the run's sample rate, which bounds the file size.
        robot: the robot whose URDF is drawn: a `T3KR` for T3KR runs (`T3KR()` if None),
            a `SerialRobot` for a serial arm's (loaded by the name in the metadata if None).
        camera: the camera; `default_camera(runs)` if None.

    Returns:
        The path written.

    Raises:
        FileExistsError: `out` exists and `overwrite` is False.
        RunFileError: a run file is missing, unreadable, or lacks what a replay needs (the
            message names the file and the missing keys), or names a robot that cannot
            be loaded.
        ReplayError: no run, runs of different scenarios or robots to compare, or a
            `robot` that is not the runs'.
        ParameterError: `fps` is not a finite positive number.
    """
    out = Path(out)
    if out.suffix.lower() not in (".html", ".htm"):
        out = out.with_suffix(".html")
    if out.exists() and not overwrite:
        raise FileExistsError(f"{out} exists; pass overwrite=True (or --overwrite) to replace it")
    fps = float(fps)
    if not (math.isfinite(fps) and fps > 0.0):
        raise ParameterError(f"fps = {fps!r} frames/s: expected a finite value > 0")
    if len(run_paths_or_runs) == 0:
        raise ReplayError("write_replay needs at least one run")
    runs = [load_replay_run(source, f"run {i + 1}") for i, source in enumerate(run_paths_or_runs)]
    names = [str(s) if not isinstance(s, Run) else f"run {i + 1}" for i, s in enumerate(run_paths_or_runs)]
    tasks = [_task(run) for run in runs]
    if len(set(tasks)) > 1:
        if not any(is_serial_run(run) for run in runs):
            listing = ", ".join(f"{name} is {task}" for name, task in zip(names, tasks, strict=True))
            raise ReplayError(f"a comparison overlays runs of one scenario: {listing}")
        kinds = [task if is_serial_run(run) else f"T3KR {task}" for run, task in zip(runs, tasks, strict=True)]
        listing = ", ".join(f"{name} is of {kind}" for name, kind in zip(names, kinds, strict=True))
        raise ReplayError(f"a comparison overlays runs of one robot and scenario: {listing}")
    visual = robot_drawing(runs, robot, names)
    camera = camera or default_camera(runs, visual)
    entries = _entries(runs)
    scene = _build(entries, fps, visual, camera)
    heading = _heading(runs[0], visual) if is_serial_run(runs[0]) else f"T3KR scenario {runs[0].metadata['scenario']}"
    title = f"{heading}: " + ", ".join(entry.label for entry in entries)
    text = _page(scene, title, _legend(entries, visual))
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".part")
    partial.write_text(text, encoding="utf-8")
    os.replace(partial, out)
    return out
