"""An open-chain Pinocchio arm loaded from example-robot-data, and its joint-space model.

    >>> robot = load_robot("ur5")
    >>> model = robot.dynamics_model(inertia_scale=1.25)   # what a controller is given
    >>> M, C, G = model.M(robot.home), model.C(robot.home, qd), model.G(robot.home)

`SerialRobot` holds the loaded `pin.Model` (never modified: plants and dynamics models
work on copies), its visual `GeometryModel`, the package folders of its meshes, the end
effector frame, the joint limits and a home configuration. `SerialDynamics` is the
`DynamicsModel` (M, C, G) that model-based controllers take, built with Pinocchio's
`crba`, `computeCoriolisMatrix` and `computeGeneralizedGravity`; it can carry the same
kind of error as the T3KR's controller model (docs/design.md#inertia-error): a factor on the inertial
terms, true weights, payload unknown.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from t3kr import checks
from t3kr.errors import ModelFileError, ParameterError
from t3kr.serial.catalog import RobotEntry, example_robot_data_version, robot_entry, robots_directory


def _readonly(values: np.ndarray) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


def frame_index(model: pin.Model, name: str) -> int:
    """Index of the frame `name` in `model.frames`, the body frame if several have that name.

    Raises:
        ModelFileError: no frame has that name.
    """
    matches = [index for index, frame in enumerate(model.frames) if frame.name == name]
    if not matches:
        raise ModelFileError(f"the model {model.name!r} has no frame {name!r}")
    bodies = [index for index in matches if model.frames[index].type == pin.FrameType.BODY]
    return (bodies or matches)[0]


def add_point_mass(model: pin.Model, frame: int, bare_inertia: pin.Inertia, mass: float) -> None:
    """Set the inertia of `frame`'s parent joint body to `bare_inertia` plus a point mass.

    Args:
        model: the model to change (in place).
        frame: index of the frame at which the point mass sits.
        bare_inertia: the body's inertia without the point mass (in its joint frame).
        mass: the point mass [kg], >= 0.

    Raises:
        ParameterError: mass is negative or not finite.
    """
    mass = checks.nonnegative("payload mass", mass, "kg")
    placement = model.frames[frame]
    point = pin.Inertia(float(mass), placement.placement.translation.copy(), np.zeros((3, 3)))
    model.inertias[placement.parentJoint] = bare_inertia + point


def scale_inertias(model: pin.Model, scale: float) -> pin.Model:
    """A copy of `model` whose link masses and rotational inertias are multiplied by `scale`.

    The centres of mass stay where they are, so every inertial term (M, and C with it)
    scales by `scale`; so would the weights, which is why `SerialDynamics` takes G from
    the unscaled model.
    """
    scaled = pin.Model(model)
    for joint in range(1, model.njoints):
        inertia = model.inertias[joint]
        scaled.inertias[joint] = pin.Inertia(scale * inertia.mass, inertia.lever.copy(), scale * inertia.inertia)
    return scaled


class SerialDynamics:
    """Joint-space model M(q)q̈ + C(q, q̇)q̇ + G(q) = τ of a serial arm, from Pinocchio.

    Satisfies `t3kr.control.DynamicsModel`. With `inertia_scale = s` it is the T3KR's
    kind of model error: M and C are those of the arm whose link masses and inertias
    are multiplied by s, G uses the true masses (the weights are known), and a payload
    is included only if given (by default it is unknown to the model).

    Args:
        robot: the arm.
        inertia_scale: factor on the inertial terms, > 0 (1.25 = the paper's 25% error).
        payload_mass: mass [kg] that the model assumes at the end effector, >= 0; it
            enters M, C and G unscaled.

    Raises:
        ParameterError: a value is out of range.
    """

    def __init__(self, robot: SerialRobot, inertia_scale: float = 1.0, payload_mass: float = 0.0) -> None:
        self.inertia_scale = checks.positive("inertia_scale", inertia_scale)
        self.robot = robot
        self.payload_mass = float(payload_mass)
        frame = robot.end_effector_index
        self._inertial = scale_inertias(robot.model, self.inertia_scale)
        self._weights = pin.Model(robot.model)
        for model in (self._inertial, self._weights):
            joint = model.frames[frame].parentJoint
            add_point_mass(model, frame, model.inertias[joint].copy(), self.payload_mass)
        self._inertial_data = self._inertial.createData()
        self._weights_data = self._weights.createData()

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.robot.n

    def M(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix [kg·m² for revolute joints], shape (n, n), at q [rad], shape (n,)."""
        upper = pin.crba(self._inertial, self._inertial_data, np.asarray(q, dtype=float))
        return np.triu(upper) + np.triu(upper, 1).T

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis/centrifugal matrix [kg·m²/s], shape (n, n), with Ṁ − 2C skew-symmetric."""
        matrix = pin.computeCoriolisMatrix(
            self._inertial, self._inertial_data, np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        )
        return matrix.copy()

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque [N·m], shape (n,), at q [rad], shape (n,), with the true masses."""
        return pin.computeGeneralizedGravity(self._weights, self._weights_data, np.asarray(q, dtype=float)).copy()


@dataclass(frozen=True, eq=False)
class SerialRobot:
    """A fixed-base open-chain arm: its Pinocchio model and what a simulation needs of it.

    Build with `load_robot(name)`. The model is the ground truth; do not change it in
    place (the plant and the dynamics models work on copies).

    Attributes:
        name: catalogue name, e.g. "ur5".
        model: the Pinocchio model (locked joints removed), every joint one-dimensional.
        urdf_path: the URDF it was built from.
        package_dirs: folders that resolve the URDF's ``package://`` mesh paths.
        end_effector: frame whose pose the plant reports and that carries the payload.
        home: rest configuration [rad or m], shape (n,), read-only.
        locked_joints: joints held fixed, (name, value) pairs, as in the catalogue.
        end_effector_index: index of the end-effector frame in `model.frames` (set
            from `end_effector`).
    """

    name: str
    model: pin.Model
    urdf_path: Path
    package_dirs: tuple[Path, ...]
    end_effector: str
    home: np.ndarray
    locked_joints: tuple[tuple[str, float], ...] = field(default=())
    end_effector_index: int = field(init=False)
    _data: pin.Data = field(init=False, repr=False)  # the model's work data, set by __post_init__

    def __post_init__(self) -> None:
        model = self.model
        if model.nq != model.nv or any(model.joints[j].nq != 1 for j in range(1, model.njoints)):
            shapes = {model.names[j]: model.joints[j].shortname() for j in range(1, model.njoints)}
            raise ModelFileError(f"{self.urdf_path}: every joint must be one-dimensional (nq = nv), got {shapes}")
        home = _readonly(self.home)
        if home.shape != (model.nq,):
            raise ParameterError(f"{self.name}: home must have shape ({model.nq},), got {home.shape}")
        object.__setattr__(self, "home", home)
        object.__setattr__(self, "_data", model.createData())
        object.__setattr__(self, "end_effector_index", frame_index(model, self.end_effector))

    # --- description ----------------------------------------------------------------

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.model.nv)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names, in the order of q."""
        return tuple(self.model.names[1:])

    @property
    def lower_limit(self) -> np.ndarray:
        """Lowest joint positions [rad or m], shape (n,); −inf where the URDF gives no range."""
        return self._limits()[0]

    @property
    def upper_limit(self) -> np.ndarray:
        """Highest joint positions [rad or m], shape (n,); +inf where the URDF gives no range."""
        return self._limits()[1]

    @property
    def velocity_limit(self) -> np.ndarray:
        """Largest |q̇| [rad/s or m/s], shape (n,); +inf where the URDF gives 0 (none)."""
        limit = np.where(self.model.velocityLimit > 0, self.model.velocityLimit, np.inf)
        return _readonly(limit)

    @property
    def effort_limit(self) -> np.ndarray:
        """Largest |τ| [N·m or N], shape (n,); +inf where the URDF gives 0 (none)."""
        return _readonly(np.where(self.model.effortLimit > 0, self.model.effortLimit, np.inf))

    def _limits(self) -> tuple[np.ndarray, np.ndarray]:
        lower, upper = self.model.lowerPositionLimit, self.model.upperPositionLimit
        ranged = upper > lower  # lower = upper (e.g. 0, 0) is how some URDFs say "no limit"
        return _readonly(np.where(ranged, lower, -np.inf)), _readonly(np.where(ranged, upper, np.inf))

    @functools.cached_property
    def visual_model(self) -> pin.GeometryModel:
        """The visual geometry (the robot's meshes), built on first use (about 0.5 s)."""
        full = pin.buildModelFromUrdf(str(self.urdf_path))
        geometry = pin.buildGeomFromUrdf(
            full, str(self.urdf_path), pin.GeometryType.VISUAL, package_dirs=[str(p) for p in self.package_dirs]
        )
        if not self.locked_joints:
            return geometry
        _, reduced = pin.buildReducedModel(full, geometry, *_locking(full, self.locked_joints))
        return reduced

    def metadata(self) -> dict:
        """JSON-ready description, stored with a run so that a replay can rebuild the robot.

        With the URDF's effort limits, `torque_limit_nm` [N·m or N] (None where it gives none).
        """
        return {
            "robot": self.name,
            "robot_source": "example-robot-data",
            "example_robot_data_version": example_robot_data_version(),
            "urdf": str(self.urdf_path),
            "package_dirs": [str(p) for p in self.package_dirs],
            "end_effector": self.end_effector,
            "joint_names": list(self.joint_names),
            "locked_joints": {name: value for name, value in self.locked_joints},
            "torque_limit_nm": [float(value) if np.isfinite(value) else None for value in self.effort_limit],
        }

    # --- kinematics and dynamics ----------------------------------------------------

    def pose(self, q: np.ndarray) -> np.ndarray:
        """End-effector pose X = [x, y, z, ψ] [m, rad] in the base frame, shape (4,).

        ψ is the yaw of the end-effector frame, atan2(R₁₀, R₀₀) (rotation about the
        base z axis, in (−π, π]).
        """
        q = self._checked(q, "q")
        pin.framesForwardKinematics(self.model, self._data, q)
        return pose_of(self._data.oMf[self.end_effector_index])

    def poses(self, q: np.ndarray) -> np.ndarray:
        """End-effector poses along a joint trajectory q, shape (N, n) → X, shape (N, 4)."""
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != self.n:
            raise ParameterError(f"{self.name}: q must have shape (N, {self.n}), got {q.shape}")
        return np.array([self.pose(row) for row in q])

    def dynamics_model(self, inertia_scale: float = 1.0, payload_mass: float = 0.0) -> SerialDynamics:
        """The joint-space model M, C, G for a controller (see `SerialDynamics`)."""
        return SerialDynamics(self, inertia_scale=inertia_scale, payload_mass=payload_mass)

    def _checked(self, value: np.ndarray, label: str) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        if array.shape != (self.n,):
            raise ParameterError(f"{self.name}: {label} must have shape ({self.n},), got {array.shape}")
        return array


def pose_of(placement: pin.SE3) -> np.ndarray:
    """[x, y, z, ψ] [m, rad] of a placement, ψ = atan2(R₁₀, R₀₀), shape (4,)."""
    rotation = placement.rotation
    x, y, z = placement.translation
    return np.array([x, y, z, math.atan2(rotation[1, 0], rotation[0, 0])])


def _locking(model: pin.Model, locked: tuple[tuple[str, float], ...]) -> tuple[list[int], np.ndarray]:
    reference = pin.neutral(model)
    ids = []
    for name, value in locked:
        if not model.existJointName(name):
            raise ModelFileError(f"the joint to lock {name!r} is not in the model")
        joint = model.getJointId(name)
        ids.append(joint)
        reference[model.joints[joint].idx_q] = value
    return ids, reference


def load_robot(name: str) -> SerialRobot:
    """Load an arm of example-robot-data 6 by name, without its loaders package.

    Args:
        name: a name of `available_robots()`, e.g. "ur5", "panda", "double_pendulum".

    Returns:
        The robot, with the model of its URDF (grippers' fingers locked) and the
        package folder of its meshes.

    Raises:
        UnknownRobotError: the name is not in the catalogue (the message lists the names).
        ModelFileError: example-robot-data is not installed, or the URDF is missing or
            not a fixed-base arm of one-dimensional joints.
    """
    entry: RobotEntry = robot_entry(name)
    robots = robots_directory()
    urdf = robots / entry.urdf
    if not urdf.is_file():
        raise ModelFileError(
            f"robot {name!r}: {urdf} does not exist (example-robot-data {example_robot_data_version()})"
        )
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError) as error:
        raise ModelFileError(f"robot {name!r}: Pinocchio cannot read {urdf}: {error}") from error
    if entry.locked_joints:
        model = pin.buildReducedModel(model, *_locking(model, entry.locked_joints))
    return SerialRobot(
        name=entry.name,
        model=model,
        urdf_path=urdf,
        package_dirs=(robots.parent.parent,),
        end_effector=entry.end_effector,
        home=np.array(entry.home),
        locked_joints=entry.locked_joints,
    )
