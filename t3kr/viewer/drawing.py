"""What a replay draws of a robot: the `RobotDrawing` contract and the T3KR's URDF primitives."""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np
import pinocchio as pin

from t3kr.errors import ModelFileError, T3KRError
from t3kr.model.dynamics_along import TrajectoryState
from t3kr.model.robot import T3KR
from t3kr.model.urdf import generate_urdf
from t3kr.viewer._meshcat import mg

T3KR_JOINTS = 4
"""Actuated joints of the T3KR: a T3KR run's q has shape (N, 4)."""

_Y_TO_Z = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
"""R_x(90°): turns three.js's y-axis cylinder into the URDF's z-axis cylinder."""


class ZCylinder(mg.Cylinder):
    """A cylinder along its z-axis (URDF, coal), drawn by three.js whose cylinders are along y."""

    def intrinsic_transform(self) -> np.ndarray:
        """R_x(90°) as meshcat sends it, shape (4, 4)."""
        # meshcat flattens this matrix row by row and three.js reads it column by column.
        return _Y_TO_Z.T


def hex_color(color: str) -> int:
    """The integer of a "#rrggbb" colour, as meshcat takes it."""
    return int(color.lstrip("#"), 16)


def rgba_color(rgba: np.ndarray) -> int:
    """The integer colour of RGBA in [0, 1], shape (4,) (alpha dropped), as meshcat takes it."""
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
        return ZCylinder(2.0 * float(shape.halfLength), float(shape.radius))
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
    `t3kr.viewer.serial_drawing.SerialRobotVisual` (a serial arm's own meshes).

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
            value = hex_color(color) if color is not None else rgba_color(rgba)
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

    def placements_along(self, q: np.ndarray) -> np.ndarray:
        """`placements` at F poses, shape (F, G, 4, 4), the mechanism assembled for all at once.

        Args:
            q: actuated joint angles [rad], shape (F, 4).
        """
        try:
            configurations = TrajectoryState(self.robot.assembly, q, np.zeros_like(q)).configuration
        except T3KRError:  # not an assembly somewhere: one pose at a time names it
            return np.array([self.placements(row) for row in q])
        model, data, geometry_model, geometry_data = self._model, self._data, self._geometry_model, self._geometry_data
        placements = np.empty((q.shape[0], len(self.names), 4, 4))
        for frame, configuration in enumerate(configurations):
            pin.forwardKinematics(model, data, configuration)
            pin.updateGeometryPlacements(model, data, geometry_model, geometry_data)
            placements[frame] = [placement.homogeneous for placement in geometry_data.oMg]
        return placements

    def tcp_position(self, q: np.ndarray) -> np.ndarray:
        """TCP position [m], shape (3,), at actuated angles q [rad], shape (4,)."""
        return self.robot.forward_kinematics(q)[:3]

    def extent_points(self, q: np.ndarray) -> np.ndarray:
        """Points of the fixed base [m], shape (M, 3), whatever q: with the TCP paths they frame the T3KR."""
        return base_points(self)


def base_points(visual: RobotVisual) -> np.ndarray:
    """Points of the fixed base geometry (its placement centres and a ring of its radius)."""
    placements = visual.placements(np.zeros(4))[~visual.moving]
    centres = placements[:, :3, 3]
    ring = np.array([[np.cos(a), np.sin(a), 0.0] for a in np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)])
    reach = float(np.max(np.linalg.norm(centres[:, :2], axis=1))) + 0.05
    return np.vstack([centres, centres.mean(axis=0) + reach * ring])
