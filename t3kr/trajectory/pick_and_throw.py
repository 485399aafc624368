"""The pick-and-throw task of the paper (§5.2) and its joint-space reference.

From home, pick object 1, accelerate in a straight line to its release point and throw
it into the target P_f outside the workspace, brake straight ahead, pick object 2, …,
and return home. Each throw's release point and velocity make the drag-free flight land
on P_f (`release_for_target`). Scenario 1 limits the Cartesian acceleration to 4.2 G,
Scenario 2 to 9 G, on the same task.

The task geometry is [ours] (the paper's is not public): picks on a row at z = −1.0 m,
home at z = −0.85 m, and the target 1.1 m away in −y, 0.15 m below the picks.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from t3kr import checks
from t3kr.control import JointReference
from t3kr.errors import ParameterError, SingularityError, T3KRError, WorkspaceError
from t3kr.model.kinematics import SERIAL_MARGIN, SINGULAR_CONDITION, Kinematics
from t3kr.model.parameters import STANDARD_GRAVITY_G
from t3kr.model.robot import T3KR
from t3kr.trajectory.ballistics import Throw, release_for_target
from t3kr.trajectory.path import CartesianPath, Dwell, LinearSegment, PathEvent
from t3kr.trajectory.scurve import MotionLimits


@dataclass(frozen=True)
class PickAndThrowTask:
    """Geometry and limits of a pick-and-throw task (positions in m, in the base frame).

    Attributes:
        home: start and end point of the TCP, shape (3,).
        picks: pick point of each object, shape (K, 3).
        masses: mass of each object [kg], shape (K,).
        target: P_f, where every object must land, shape (3,) (outside the workspace).
        acceleration_g: Cartesian acceleration limit [G] (4.2 in Scenario 1, 9 in 2).
        jerk_time: time to ramp the acceleration from 0 to its limit [s]: jerk limit =
            acceleration / jerk_time.
        velocity: Cartesian velocity limit of the transfer motions [m/s].
        release_distance: length of each throw's straight run from pick to release [m].
        release_elevation: elevation of that run above the horizontal [rad].
        grasp_time: dwell at each pick, during which the object is grasped [s].
        settle_time: dwell at home at the start and at the end [s].
    """

    home: tuple[float, float, float] = (0.0, 0.0, -0.85)
    picks: tuple[tuple[float, float, float], ...] = ((-0.15, 0.15, -1.0), (0.0, 0.18, -1.0), (0.15, 0.15, -1.0))
    masses: tuple[float, ...] = (0.05, 0.10, 0.15)
    target: tuple[float, float, float] = (0.0, -1.1, -1.15)
    acceleration_g: float = 4.2
    jerk_time: float = 0.02
    velocity: float = 3.0
    release_distance: float = 0.22
    release_elevation: float = math.radians(35.0)
    grasp_time: float = 0.1
    settle_time: float = 0.05

    def __post_init__(self) -> None:
        picks = np.asarray(self.picks, dtype=float)
        if picks.ndim != 2 or picks.shape[1] != 3 or picks.shape[0] < 1:
            raise ParameterError(f"picks must have shape (K, 3), K >= 1, got {picks.shape}")
        if len(self.masses) != picks.shape[0]:
            raise ParameterError(f"masses must give one mass per pick ({picks.shape[0]}), got {self.masses!r}")
        for i, mass in enumerate(self.masses):
            checks.nonnegative(f"masses[{i}]", mass, "kg")
        for name in ("acceleration_g", "jerk_time", "velocity", "release_distance", "grasp_time"):
            checks.positive(f"PickAndThrowTask.{name}", getattr(self, name))
        checks.nonnegative("PickAndThrowTask.settle_time", self.settle_time, "s")

    @property
    def limits(self) -> MotionLimits:
        """Jerk, acceleration and velocity limits of the Cartesian motion."""
        acceleration = self.acceleration_g * STANDARD_GRAVITY_G
        return MotionLimits(jerk=acceleration / self.jerk_time, acceleration=acceleration, velocity=self.velocity)


def scenario_task(scenario: int) -> PickAndThrowTask:
    """The task of Scenario 1 (4.2 G) or Scenario 2 (9 G)."""
    accelerations = {1: 4.2, 2: 9.0}
    checks.choice("scenario", scenario, tuple(accelerations))
    return PickAndThrowTask(acceleration_g=accelerations[scenario])


@dataclass(frozen=True, eq=False)
class PickAndThrowPlan:
    """A task turned into a Cartesian path with its throws and payload events.

    Attributes:
        task: the task.
        path: the TCP path, with events "pick k" and "release k" (k = 1..K).
        throws: the designed throw of each object.
    """

    task: PickAndThrowTask
    path: CartesianPath
    throws: tuple[Throw, ...]

    def payload_schedule(self) -> list[tuple[float, float]]:
        """(time [s], payload mass [kg]) changes: each object from its pick to its release."""
        times = self.path.event_times
        schedule = []
        for k, mass in enumerate(self.task.masses, start=1):
            schedule.append((times[f"pick {k}"], float(mass)))
            schedule.append((times[f"release {k}"], 0.0))
        return schedule

    @property
    def release_times(self) -> np.ndarray:
        """Release time of each object [s], shape (K,)."""
        times = self.path.event_times
        return np.array([times[f"release {k}"] for k in range(1, len(self.throws) + 1)])


def plan_pick_and_throw(task: PickAndThrowTask) -> PickAndThrowPlan:
    """Design every throw and chain the motion: home → (pick, throw, brake) × K → home.

    Raises:
        ParameterError: a throw is impossible under the limits (the message says why).
    """
    limits = task.limits
    home = np.asarray(task.home, dtype=float)
    segments: list[LinearSegment | Dwell] = []
    events: list[PathEvent] = []
    throws = []
    position = home
    if task.settle_time > 0:
        segments.append(Dwell(home, task.settle_time))
    for k, pick in enumerate(np.asarray(task.picks, dtype=float), start=1):
        throw = release_for_target(
            pick, task.target, distance=task.release_distance, elevation=task.release_elevation, limits=limits
        )
        throws.append(throw)
        segments.append(LinearSegment(position, pick, limits))
        events.append(PathEvent(f"pick {k}", len(segments)))
        segments.append(Dwell(pick, task.grasp_time))
        # The run to the release cruises at the release speed: the object leaves at peak speed.
        run_limits = dataclasses.replace(limits, velocity=min(limits.velocity, throw.speed))
        segments.append(throw.segment(run_limits))
        events.append(PathEvent(f"release {k}", len(segments) - 1, at="end"))
        brake = LinearSegment.stopping(throw.release_point, throw.release_velocity, limits)
        segments.append(brake)
        position = brake.end
    segments.append(LinearSegment(position, home, limits))
    if task.settle_time > 0:
        segments.append(Dwell(home, task.settle_time))
    return PickAndThrowPlan(task=task, path=CartesianPath(tuple(segments), tuple(events)), throws=tuple(throws))


@dataclass(frozen=True, eq=False)
class SampledReference:
    """A plan sampled at the control period, in Cartesian and joint space.

    Attributes:
        plan: the plan it samples.
        joints: q_d, q̇_d, q̈_d [rad, rad/s, rad/s²], shape (N, 4) each.
        pose: X_d = [x, y, z, ψ], shape (N, 4).
        pose_rate: Ẋ_d, shape (N, 4).
        pose_acceleration: Ẍ_d, shape (N, 4).
    """

    plan: PickAndThrowPlan
    joints: JointReference
    pose: np.ndarray
    pose_rate: np.ndarray
    pose_acceleration: np.ndarray

    @property
    def t(self) -> np.ndarray:
        """Sample times [s], shape (N,)."""
        return self.joints.t

    def head(self, n: int) -> SampledReference:
        """The first `n` samples (at least 2, at most all of them)."""
        n = min(len(self.t), max(2, n))
        joints = self.joints
        return dataclasses.replace(
            self,
            joints=type(joints)(joints.t[:n], joints.q[:n], joints.qd[:n], joints.qdd[:n]),
            pose=self.pose[:n],
            pose_rate=self.pose_rate[:n],
            pose_acceleration=self.pose_acceleration[:n],
        )


def sample_reference(robot: T3KR, plan: PickAndThrowPlan, dt: float) -> SampledReference:
    """Sample a plan every `dt` [s] and map it to joint space (IK, J, J̇), with ψ = 0.

    q_d = IK(X_d), q̇_d = J⁻¹ Ẋ_d, q̈_d = J⁻¹ (Ẍ_d − J̇ q̇_d).

    Raises:
        WorkspaceError: a point of the path is unreachable (names the time and the point).
        SingularityError: a point is near a singularity.
    """
    t, p, v, a, _ = plan.path.sample(dt)
    n = t.shape[0]
    pose = np.zeros((n, 4))
    pose_rate = np.zeros((n, 4))
    pose_acceleration = np.zeros((n, 4))
    pose[:, :3], pose_rate[:, :3], pose_acceleration[:, :3] = p, v, a
    try:
        q, qd, qdd = _joints_along(robot.kinematics, pose, pose_rate, pose_acceleration)
    except T3KRError:  # a sample is out of reach or singular: find it and name it
        q, qd, qdd = _joints_one_by_one(robot.kinematics, t, pose, pose_rate, pose_acceleration)
    return SampledReference(
        plan=plan,
        joints=JointReference(t=t, q=q, qd=qd, qdd=qdd),
        pose=pose,
        pose_rate=pose_rate,
        pose_acceleration=pose_acceleration,
    )


def _joints_along(kin: Kinematics, pose: np.ndarray, pose_rate: np.ndarray, pose_acceleration: np.ndarray):
    """q, q̇, q̈ (N, 4) of the poses (N, 4) and their rates, all samples at once.

    q by the closed-form IK; q̇ = B⁻¹ A Ẋ; q̈ = B⁻¹ (A Ẍ + Ȧ Ẋ − Ḃ q̇), which is
    J⁻¹ (Ẍ − J̇ q̇) with J̇ = A⁻¹ (Ḃ − Ȧ J), without a solve.

    Raises:
        T3KRError: a sample is unreachable, singular or near a singularity (unnamed: the
            caller names it).
    """
    geometry = kin.geometry
    half, la, lf = 0.5 * geometry.subplate_distance, geometry.arm_length, geometry.forearm_length
    cpsi, spsi = np.cos(pose[:, 3:4]), np.sin(pose[:, 3:4])
    # w = B_i − A_i in world axes, then in chain axes (radial, tangential, z).
    wx = pose[:, 0:1] + kin.signs * (half * cpsi) + kin._constant_x
    wy = pose[:, 1:2] + kin.signs * (half * spsi) + kin._constant_y
    wz = pose[:, 2:3] + kin._constant_z
    w_radial = kin._cos_alpha * wx + kin._sin_alpha * wy
    rho = np.hypot(w_radial, wz)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = (wx * wx + wy * wy + wz * wz + la * la - lf * lf) / (2.0 * la) / rho
    if not np.all(np.abs(ratio) <= 1.0):
        raise WorkspaceError("a sample is out of reach")
    q = -np.arctan2(wz, w_radial) - np.arccos(ratio)
    cq, sq = np.cos(q), np.sin(q)
    fz = wz + la * sq
    fr = w_radial - la * cq
    ft = kin._cos_alpha * wy - kin._sin_alpha * wx
    fx = kin._cos_alpha * fr - kin._sin_alpha * ft
    fy = kin._sin_alpha * fr + kin._cos_alpha * ft
    v0x, v0y = -half * spsi, half * cpsi
    a_matrix = np.stack([fx, fy, fz, kin.signs * (v0x * fx + v0y * fy)], axis=2)
    b_diagonal = -la * (sq * fr + cq * fz)
    if np.any(np.abs(b_diagonal) / (la * lf) < SERIAL_MARGIN):
        raise SingularityError("a sample is at a serial singularity")
    if not np.all(np.linalg.cond(a_matrix) < SINGULAR_CONDITION):
        raise SingularityError("a sample is near a parallel singularity")
    qd = np.einsum("nij,nj->ni", a_matrix, pose_rate) / b_diagonal
    # ḟ = Ṗ + s V0 ψ̇ − ȧ, with ȧ = (u × a) q̇ = −L_a (sin q e_r + cos q e_z) q̇.
    psid = pose_rate[:, 3:4]
    fx_d = pose_rate[:, 0:1] + kin.signs * v0x * psid + la * sq * qd * kin._cos_alpha
    fy_d = pose_rate[:, 1:2] + kin.signs * v0y * psid + la * sq * qd * kin._sin_alpha
    fz_d = pose_rate[:, 2:3] + la * cq * qd
    fr_d = kin._cos_alpha * fx_d + kin._sin_alpha * fy_d
    # Ȧ row: [ḟ, s (ḟ·V0 + f·V̇0)], V̇0 = −(d/2)(cos ψ, sin ψ) ψ̇; ḃ = d/dt(−L_a (sin q f_r + cos q f_z)).
    a_rate_psi = kin.signs * (v0x * fx_d + v0y * fy_d - half * psid * (cpsi * fx + spsi * fy))
    a_rate_x = fx_d * pose_rate[:, 0:1] + fy_d * pose_rate[:, 1:2] + fz_d * pose_rate[:, 2:3] + a_rate_psi * psid
    b_rate = -la * (cq * qd * fr + sq * fr_d - sq * qd * fz + cq * fz_d)
    qdd = (np.einsum("nij,nj->ni", a_matrix, pose_acceleration) + a_rate_x - b_rate * qd) / b_diagonal
    return q, qd, qdd


def _joints_one_by_one(kin: Kinematics, t, pose, pose_rate, pose_acceleration):
    """As `_joints_along`, one sample at a time: raises the error that names the first bad sample."""
    n = t.shape[0]
    q, qd, qdd = np.empty((n, 4)), np.empty((n, 4)), np.empty((n, 4))
    for i in range(n):
        try:
            q[i] = kin.inverse(pose[i])
            a_matrix, b_diagonal = kin.velocity_matrices(pose[i], q[i])
            qd[i] = (a_matrix @ pose_rate[i]) / b_diagonal  # J⁻¹ = B⁻¹ A
            _, jac_rate = kin.jacobian_derivative(pose[i], q[i], qd[i])  # checks regularity
        except T3KRError as error:
            raise type(error)(f"the path at t = {t[i]:.4f} s: {error}") from error
        qdd[i] = (a_matrix @ (pose_acceleration[i] - jac_rate @ qd[i])) / b_diagonal
    return q, qd, qdd


__all__ = [
    "PickAndThrowPlan",
    "PickAndThrowTask",
    "SampledReference",
    "plan_pick_and_throw",
    "sample_reference",
    "scenario_task",
]
