"""A serial arm of example-robot-data in a replay: its own meshes, posed at its joint angles.

`SerialRobotVisual` is the `t3kr.viewer.replay.RobotDrawing` of an arm of `t3kr.serial`; the
replay uses it for every run whose metadata names a robot (`SerialRobot.metadata()`),
so `write_replay` and `t3kr replay RUN.npz` work unchanged on those runs:

    >>> run = simulate(SerialPlant(robot), controller, reference, metadata=robot.metadata(), ...)
    >>> write_replay([run], "ur5.html")                  # the UR5's own meshes

The visual geometry is the URDF's (`SerialRobot.visual_model`), loaded as
`pinocchio.visualize.MeshcatVisualizer` loads it, but embedded in the file rather than
sent to a server:

- a Collada mesh (.dae) keeps the materials of the file (meshcat's `_meshfile_object`:
  the UR5's grey links and blue rings), unless the URDF overrides the material; images
  the file refers to are replaced by a 1×1 white PNG, so the page asks for no file and
  the file's colours show (textures are not drawn). The file is sent as one document
  per geometry it places (`collada_parts`), grouped: meshcat 0.3.2 merges the nodes of a
  file into one geometry and loses the materials of a node that has several (the UR5's
  joint housings are not drawn; fixed in meshcat's PR #170, not in the bundle it ships);
- STL and OBJ meshes, and overridden Collada ones, take the URDF's colour (`meshColor`);
- boxes, cylinders and spheres are drawn as in the T3KR replay.

The URDF's mesh scale is the object's own matrix (`meshScale`, as the visualizer applies
it), so the animation keys only the placement world ← geometry (`oMg`). Each file is
read when the drawing is made and embedded once in a replay: a comparison's ghosts are
copies made by the page.
"""

from __future__ import annotations

import base64
import struct
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

import numpy as np
import pinocchio as pin

from t3kr.errors import ModelFileError, ParameterError, RunFileError
from t3kr.experiments.run import Run
from t3kr.serial.catalog import UnknownRobotError, example_robot_data_version
from t3kr.serial.robot import SerialRobot, load_robot
from t3kr.viewer._meshcat import mg
from t3kr.viewer.collada import collada_images, collada_parts
from t3kr.viewer.drawing import hex_color, primitive_shape, rgba_color

__all__ = [
    "MESH_FORMATS",
    "MeshFileObject",
    "ScaledMeshGeometry",
    "SerialRobotVisual",
    "collada_images",
    "collada_parts",
    "serial_robot_of",
]

MESH_FORMATS = {".dae": "dae", ".stl": "stl", ".obj": "obj"}
"""Mesh file suffixes that the viewer reads, and meshcat's name of each format."""
PRIMITIVES = ("Box", "Cylinder", "Sphere")
"""Shapes (coal classes) that are drawn as meshcat primitives."""


def _png_white_pixel() -> bytes:
    """A 1×1 opaque white PNG image."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0)  # 1×1, 8-bit RGB
    pixels = zlib.compress(b"\x00\xff\xff\xff")  # filter byte 0, one white pixel
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", pixels) + chunk(b"IEND", b"")


WHITE_PIXEL_URL = "data:image/png;base64," + base64.b64encode(_png_white_pixel()).decode("ascii")
"""What every image a Collada file refers to is replaced with."""


def _column_major(matrix: np.ndarray) -> list[float]:
    """The 16 entries of a 4×4 matrix in three.js's order (column by column)."""
    return np.asarray(matrix, dtype=float).T.flatten().tolist()


def _scale_matrix(scale: np.ndarray) -> np.ndarray:
    return np.diag([*np.asarray(scale, dtype=float), 1.0])


class MeshFileObject(mg.Object):
    """A mesh file drawn with its own materials: a group of meshcat `_meshfile_object`s.

    Args:
        parts: the file's text, as one or several documents drawn together
            (`collada_parts`).
        mesh_format: "dae" or "obj" (a value of `MESH_FORMATS`).
        scale: scale along the mesh's x, y, z axes, shape (3,) (the URDF's `meshScale`).
        resources: file name → URL of each file that the mesh refers to (images),
            resolved by the page instead of the file system.
    """

    def __init__(self, parts: Sequence[str], mesh_format: str, scale: np.ndarray, resources: dict[str, str]) -> None:
        mg.SceneElement.__init__(self)
        self.parts = list(parts)
        self.mesh_format = mesh_format
        self.scale = np.asarray(scale, dtype=float)
        self.resources = dict(resources)
        self._part_ids = [mg.SceneElement().uuid for _ in self.parts]

    def lower(self) -> dict:
        """The object as meshcat's `set_object` command carries it."""
        children = [
            {
                "uuid": uuid,
                "type": "_meshfile_object",
                "format": self.mesh_format,
                "data": part,
                "resources": self.resources,
                "matrix": _column_major(np.eye(4)),
            }
            for uuid, part in zip(self._part_ids, self.parts, strict=True)
        ]
        return {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": [],
            "materials": [],
            "object": {
                "uuid": self.uuid,
                "type": "Group",
                "matrix": _column_major(_scale_matrix(self.scale)),
                "children": children,
            },
        }


class ScaledMeshGeometry(mg.MeshGeometry):
    """The geometry of a mesh file (`_meshfile_geometry`), scaled along its axes, for a material of ours.

    Args:
        contents: the file's text (dae, obj) or its bytes as meshcat packs them (stl).
        mesh_format: a value of `MESH_FORMATS`.
        scale: scale along the mesh's x, y, z axes, shape (3,).
    """

    def __init__(self, contents, mesh_format: str, scale: np.ndarray) -> None:
        super().__init__(contents, mesh_format)
        self.scale = np.asarray(scale, dtype=float)

    def intrinsic_transform(self) -> np.ndarray:
        """The scale, as the object's matrix (meshcat sends it row by row, three.js reads columns)."""
        return _scale_matrix(self.scale).T

    def lower(self, object_data) -> dict:
        """The geometry as meshcat's `set_object` command carries it."""
        return {**super().lower(object_data), "type": "_meshfile_geometry"}


def _read_mesh(geometry_object: pin.GeometryObject) -> tuple[str, object]:
    """(format, contents) of a geometry object's mesh file, read once."""
    path = Path(geometry_object.meshPath)
    mesh_format = MESH_FORMATS.get(path.suffix.lower())
    if mesh_format is None:
        raise ModelFileError(
            f"visual geometry {geometry_object.name!r}: {path} is not a mesh the viewer reads "
            f"({', '.join(MESH_FORMATS)}) nor a {', '.join(PRIMITIVES).lower()}"
        )
    try:
        if mesh_format == "stl":
            return mesh_format, mg.StlMeshGeometry.from_file(str(path)).contents  # bytes, packed
        return mesh_format, path.read_text(encoding="utf-8", errors="replace")
    except OSError as error:
        raise ModelFileError(f"visual geometry {geometry_object.name!r}: cannot read {path}: {error}") from error


class VisualArm(Protocol):
    """What `SerialRobotVisual` reads of its arm: a `SerialRobot`, or a view of another robot's tree."""

    @property
    def n(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def end_effector(self) -> str: ...
    @property
    def model(self) -> pin.Model: ...


class SerialRobotVisual:
    """A serial arm's visual geometry, its own meshes, as meshcat objects posed at joint angles.

    A `t3kr.viewer.replay.RobotDrawing`; `copy_for_ghosts` is True (a mesh is embedded once).

    Args:
        robot: the arm (a `SerialRobot`, or a `VisualArm` with its `geometry_model`).
        geometry_model: its visual geometry, on `robot.model`; `robot.visual_model` if None.

    Attributes:
        names: geometry object names, shape (G,).
        colors: the URDF's colours RGBA in [0, 1], shape (G, 4) (a Collada file's own
            materials are drawn instead, unless the URDF overrides them).
        moving: whether each geometry moves with the joints (False: fixed to the base), (G,).
        scales: mesh scale along each geometry's axes, shape (G, 3).
        files: the mesh file of each geometry, or None for a primitive, shape (G,).

    Raises:
        ModelFileError: a geometry is neither a box, cylinder or sphere nor a readable
            .dae, .stl or .obj file, or a primitive is scaled (the message names it).
    """

    copy_for_ghosts = True

    def __init__(self, robot: VisualArm, geometry_model: pin.GeometryModel | None = None) -> None:
        if geometry_model is None:
            if not isinstance(robot, SerialRobot):
                raise ParameterError(f"{robot.name}: the visual geometry of an arm that is not a SerialRobot is needed")
            geometry_model = robot.visual_model
        self.robot = robot
        self.n_joints = robot.n
        self.title = f"{robot.name} (example-robot-data)"
        self.point_name = f"end-effector ({robot.end_effector})"
        self._model = robot.model
        self._data = robot.model.createData()
        self._geometry_model = geometry_model
        self._geometry_data = pin.GeometryData(self._geometry_model)
        objects = list(self._geometry_model.geometryObjects)
        self.names = tuple(o.name for o in objects)
        self.colors = np.array([np.asarray(o.meshColor, dtype=float) for o in objects]).reshape(-1, 4)
        self.moving = np.array([o.parentJoint != 0 for o in objects], dtype=bool)
        self.scales = np.array([np.asarray(o.meshScale, dtype=float) for o in objects]).reshape(-1, 3)
        self._own_materials = [not o.overrideMaterial for o in objects]
        self._meshes: list[tuple[str, object] | None] = []
        files: list[Path | None] = []
        for o, scale in zip(objects, self.scales, strict=True):
            if type(o.geometry).__name__ in PRIMITIVES:
                if not np.allclose(scale, 1.0):
                    raise ModelFileError(f"visual geometry {o.name!r} is a scaled primitive (scale {scale})")
                primitive_shape(o)  # the kind is drawable
                self._meshes.append(None)
                files.append(None)
            else:
                self._meshes.append(_read_mesh(o))
                files.append(Path(o.meshPath))
        self._parts: list[list[str] | None] = [
            collada_parts(mesh[1]) if mesh is not None and mesh[0] == "dae" and isinstance(mesh[1], str) else None
            for mesh in self._meshes
        ]
        self.files = tuple(files)
        self._corners = np.array([_aabb_corners(o) for o in objects]).reshape(-1, 8, 3)

    def meshes(self, color: str | None = None, opacity: float = 1.0) -> list[mg.Object]:
        """New meshcat objects, one per geometry object (in `names` order), embedding the meshes.

        Args:
            color: one colour (`"#rrggbb"`) for all, or None for the robot's own colours.
            opacity: in (0, 1]; below 1 the material is transparent (a ghost).
        """
        objects: list[mg.Object] = []
        for g, geometry_object in enumerate(self._geometry_model.geometryObjects):
            rgba = self.colors[g]
            alpha = float(opacity) * (float(rgba[3]) if color is None else 1.0)
            material = mg.MeshPhongMaterial(
                color=hex_color(color) if color is not None else rgba_color(rgba),
                opacity=alpha,
                transparent=alpha < 1.0,
            )
            mesh = self._meshes[g]
            if mesh is None:
                objects.append(mg.Mesh(primitive_shape(geometry_object), material))
                continue
            mesh_format, contents = mesh
            parts = self._parts[g]  # not None for a Collada file (read as text)
            own = color is None and self._own_materials[g] and opacity >= 1.0
            if mesh_format == "dae" and parts is not None and isinstance(contents, str) and own:
                resources = dict.fromkeys(collada_images(contents), WHITE_PIXEL_URL)
                objects.append(MeshFileObject(parts, mesh_format, self.scales[g], resources))
            else:
                objects.append(mg.Mesh(ScaledMeshGeometry(contents, mesh_format, self.scales[g]), material))
        return objects

    def placements(self, q: np.ndarray) -> np.ndarray:
        """World placements of every geometry object at joint positions q.

        Args:
            q: joint positions [rad or m], shape (n,).

        Returns:
            Homogeneous transforms world ← geometry [m], shape (G, 4, 4) (the mesh scale
            is not in them: it is the objects' own).

        Raises:
            ParameterError: q does not have shape (n,).
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.n_joints,):
            raise ParameterError(f"{self.robot.name}: q must have shape ({self.n_joints},), got {q.shape}")
        pin.forwardKinematics(self._model, self._data, q)
        pin.updateGeometryPlacements(self._model, self._data, self._geometry_model, self._geometry_data)
        return np.array([placement.homogeneous for placement in self._geometry_data.oMg]).reshape(-1, 4, 4)

    def end_effector_position(self, q: np.ndarray) -> np.ndarray:
        """End-effector position [m], shape (3,), at joint positions q, shape (n,)."""
        if not isinstance(self.robot, SerialRobot):  # a view of another robot's tree: no pose
            raise ParameterError(f"{self.robot.name}: the end-effector position is that of a SerialRobot")
        return self.robot.pose(q)[:3]

    def extent_points(self, q: np.ndarray) -> np.ndarray:
        """Corners of every geometry's bounding box at each pose of q (F, n) [m], shape (F·G·8, 3)."""
        points = []
        for row in np.atleast_2d(np.asarray(q, dtype=float)):
            placements = self.placements(row)
            points.append(np.einsum("gij,gkj->gki", placements[:, :3, :3], self._corners) + placements[:, None, :3, 3])
        return np.concatenate(points).reshape(-1, 3)


def _aabb_corners(geometry_object: pin.GeometryObject) -> np.ndarray:
    """The 8 corners of a geometry's bounding box in its own frame [m], shape (8, 3) (its origin if unknown)."""
    shape = geometry_object.geometry
    try:
        shape.computeLocalAABB()
        low, high = np.asarray(shape.aabb_local.min_, dtype=float), np.asarray(shape.aabb_local.max_, dtype=float)
    except (AttributeError, RuntimeError):
        return np.zeros((8, 3))
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
        return np.zeros((8, 3))
    return np.array([[(low, high)[i >> k & 1][k] for k in range(3)] for i in range(8)])


def serial_robot_of(
    runs: Sequence[Run], robot: SerialRobot | None = None, names: Sequence[str] | None = None
) -> SerialRobot:
    """The arm that runs of a serial arm are of: `robot`, or loaded by the name in their metadata.

    Args:
        runs: runs whose metadata has "robot" and "joint_names" (`SerialRobot.metadata()`).
        robot: the arm, if already loaded.
        names: how messages name the runs (their files); "run 1", … if None.

    Raises:
        RunFileError: the metadata names a robot source other than example-robot-data, or
            a robot not in the catalogue, or joint names that are not the arm's (the
            message names the run and both lists).
    """
    names = list(names) if names is not None else [f"run {i + 1}" for i in range(len(runs))]
    first = runs[0].metadata
    source = first.get("robot_source", "example-robot-data")
    if source != "example-robot-data":
        raise RunFileError(
            f"run {names[0]} is of {first['robot']!r} from {source!r}: a replay draws the arms of example-robot-data"
        )
    if robot is None:
        try:
            robot = load_robot(str(first["robot"]))
        except UnknownRobotError as error:
            raise RunFileError(f"run {names[0]}: {error}") from error
    for name, run in zip(names, runs, strict=True):
        joints = tuple(run.metadata["joint_names"])
        if joints != robot.joint_names:
            raise RunFileError(
                f"run {name}: its joints {list(joints)} are not those of {robot.name} in example-robot-data "
                f"{example_robot_data_version()}: {list(robot.joint_names)}"
            )
    return robot
