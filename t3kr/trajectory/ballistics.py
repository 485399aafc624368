r"""Drag-free ballistics of a thrown object and the design of a throw.

World frame: z up, gravity :math:`g = 9.81` m/s² along −z. A released object
follows :math:`p(t) = p_r + v_r t + \tfrac12 \mathbf{g} t^2`,
:math:`\mathbf{g} = (0, 0, -g)`.

A throw (:func:`release_for_target`) is a straight move from the pick point to
a release point :math:`p_r`, leaving :math:`p_r` with velocity :math:`v_r`
along that line, such that the flight passes through a target outside the
workspace.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from t3kr import checks
from t3kr.errors import ParameterError
from t3kr.model.parameters import GRAVITY
from t3kr.trajectory.path import LinearSegment
from t3kr.trajectory.scurve import MotionLimits, min_distance

__all__ = [
    "GRAVITY",
    "Throw",
    "ballistic_position",
    "ballistic_velocity",
    "landing_error",
    "landing_point",
    "release_for_target",
]


def _vector(name: str, value: npt.ArrayLike) -> np.ndarray:
    arr = np.array(value, dtype=float)
    if arr.shape != (3,):
        raise ParameterError(f"{name} has shape {arr.shape}: expected shape (3,)")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} = {arr!r}: expected finite values")
    return arr


def ballistic_position(p0: npt.ArrayLike, v0: npt.ArrayLike, t: npt.ArrayLike, g: float = GRAVITY) -> np.ndarray:
    """Position of a drag-free projectile.

    Args:
        p0: Position at t = 0 [m], shape (3,).
        v0: Velocity at t = 0 [m/s], shape (3,).
        t: Times since release [s], scalar or shape (N,).
        g: Gravity [m/s²], > 0, along −z.

    Returns:
        Positions [m], shape (3,) for a scalar ``t``, else (N, 3).
    """
    p0, v0 = _vector("p0", p0), _vector("v0", v0)
    g = checks.positive("g", g, "m/s²")
    t = np.asarray(t, dtype=float)[..., None]
    return p0 + v0 * t + 0.5 * np.array([0.0, 0.0, -g]) * t**2


def ballistic_velocity(v0: npt.ArrayLike, t: npt.ArrayLike, g: float = GRAVITY) -> np.ndarray:
    """Velocity of a drag-free projectile.

    Args:
        v0: Velocity at t = 0 [m/s], shape (3,).
        t: Times since release [s], scalar or shape (N,).
        g: Gravity [m/s²], > 0, along −z.

    Returns:
        Velocities [m/s], shape (3,) for a scalar ``t``, else (N, 3).
    """
    v0 = _vector("v0", v0)
    g = checks.positive("g", g, "m/s²")
    t = np.asarray(t, dtype=float)[..., None]
    return v0 + np.array([0.0, 0.0, -g]) * t


def landing_point(
    p0: npt.ArrayLike, v0: npt.ArrayLike, target_z: float, g: float = GRAVITY
) -> tuple[float, np.ndarray]:
    """Where a projectile reaches the height ``target_z`` on its way down.

    Solves z0 + v_z t − ½ g t² = target_z for its larger root t ≥ 0.

    Args:
        p0: Position at release [m], shape (3,).
        v0: Velocity at release [m/s], shape (3,).
        target_z: Height of the landing plane [m].
        g: Gravity [m/s²], > 0, along −z.

    Returns:
        (t, p): time of flight [s] and landing point [m], shape (3,).

    Raises:
        ParameterError: The flight never reaches ``target_z`` (its apex is below it).
    """
    p0, v0 = _vector("p0", p0), _vector("v0", v0)
    g = checks.positive("g", g, "m/s²")
    target_z = float(target_z)
    if not math.isfinite(target_z):
        raise ParameterError(f"target_z = {target_z!r} m: expected a finite height")
    vz = v0[2]
    disc = vz * vz + 2.0 * g * (p0[2] - target_z)
    apex = p0[2] + max(vz, 0.0) ** 2 / (2.0 * g)
    if disc < 0.0:
        raise ParameterError(
            f"target_z = {target_z!r} m is above the apex of the flight ({apex:.6g} m): the object never reaches it"
        )
    t = (vz + math.sqrt(disc)) / g
    if t < 0.0:
        raise ParameterError(
            f"target_z = {target_z!r} m is above the release height {p0[2]!r} m and the "
            f"object moves down (v_z = {vz!r} m/s): it never reaches it"
        )
    return t, ballistic_position(p0, v0, t, g)


def landing_error(
    release_point: npt.ArrayLike,
    release_velocity: npt.ArrayLike,
    target: npt.ArrayLike,
    g: float = GRAVITY,
) -> float:
    """Miss distance of a throw: the landing point at the target height vs the target.

    This is the task-level index of a throw: from the actual state of the robot
    at release, where does the object cross the target's height on its way down?

    Args:
        release_point: Position at release [m], shape (3,).
        release_velocity: Velocity at release [m/s], shape (3,).
        target: Target point [m], shape (3,).
        g: Gravity [m/s²], > 0, along −z.

    Returns:
        Distance [m] between the landing point and the target (horizontal, since
        both are at the target height).

    Raises:
        ParameterError: The flight never reaches the target height.
    """
    target = _vector("target", target)
    _, point = landing_point(release_point, release_velocity, target[2], g)
    return float(np.linalg.norm(point - target))


@dataclass(frozen=True, eq=False)
class Throw:
    """A designed throw: straight move pick → release, then a free flight to the target.

    Attributes:
        release_point: Release point p_r [m], shape (3,).
        release_velocity: Velocity at release v_r [m/s], shape (3,), along pick → p_r.
        flight_time: Time from release to the target [s].
        pick: Pick point [m], shape (3,).
        target: Target point [m], shape (3,).
    """

    release_point: np.ndarray
    release_velocity: np.ndarray
    flight_time: float
    pick: np.ndarray
    target: np.ndarray

    def __post_init__(self) -> None:
        for name in ("release_point", "release_velocity", "pick", "target"):
            arr = _vector(name, getattr(self, name))
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "flight_time", checks.positive("flight_time", self.flight_time, "s"))

    @property
    def speed(self) -> float:
        """Release speed |v_r| [m/s]."""
        return float(np.linalg.norm(self.release_velocity))

    @property
    def direction(self) -> np.ndarray:
        """Unit direction of the throw (pick → release), shape (3,)."""
        return self.release_velocity / self.speed

    def segment(self, limits: MotionLimits, v_start: float = 0.0) -> LinearSegment:
        """The robot's motion of this throw: pick → release point, ending at the release speed.

        Args:
            limits: Jerk, acceleration and velocity limits along the line.
            v_start: Speed at the pick point [m/s] (0 for a pick at rest).

        Returns:
            The segment, whose end velocity is ``release_velocity``.

        Raises:
            ParameterError: The limits do not allow reaching the release speed
                over the release distance (see :class:`SCurve`).
        """
        return LinearSegment(self.pick, self.release_point, limits, v_start=v_start, v_end=self.speed)


def release_for_target(
    pick: npt.ArrayLike,
    target: npt.ArrayLike,
    *,
    distance: float,
    elevation: float,
    max_speed: float = math.inf,
    limits: MotionLimits | None = None,
    descending: bool = True,
    g: float = GRAVITY,
) -> Throw:
    r"""Design a throw from ``pick`` into ``target``.

    The release point is :math:`p_r = p + \ell d` with
    :math:`d = (\cos\theta\, e_h, \sin\theta)`, :math:`e_h` the horizontal unit
    vector from the pick toward the target, :math:`\ell` the release distance and
    :math:`\theta` the elevation; so :math:`p_r` lies in the vertical plane
    through pick and target. With :math:`\Delta h > 0` the horizontal and
    :math:`\Delta z` the vertical offset of the target from :math:`p_r`, the
    flight at speed v along d satisfies :math:`\Delta h = v\cos\theta\, t` and
    :math:`\Delta z = v\sin\theta\, t - \tfrac12 g t^2`, hence

    .. math::
        v^2 = \frac{g\,\Delta h^2}{2\cos^2\theta\,(\Delta h\tan\theta - \Delta z)},
        \qquad t = \frac{\Delta h}{v\cos\theta}.

    A solution needs :math:`\tan\theta > \Delta z / \Delta h` (the line points
    above the target); the object arrives from above (descending) when
    :math:`\tan\theta > 2\Delta z / \Delta h`.

    Args:
        pick: Pick point [m], shape (3,).
        target: Target point [m], shape (3,), outside the workspace.
        distance: Release distance ℓ = |p_r − pick| [m], > 0.
        elevation: Elevation θ of the line pick → p_r above the horizontal [rad],
            in (0, π/2).
        max_speed: Largest admissible release speed [m/s].
        limits: If given, also check that the release speed is within
            ``limits.velocity`` and reachable from rest over ``distance``.
        descending: Require the object to reach the target on its way down
            (as into a bin); if False, an ascending pass is accepted.
        g: Gravity [m/s²], > 0, along −z.

    Returns:
        The throw (release point, release velocity, flight time).

    Raises:
        ParameterError: No such throw exists: the target is vertically above or
            below the pick, behind the release point, too high for the
            elevation, or needs a speed above ``max_speed`` or the limits.
    """
    pick = _vector("pick", pick)
    target = _vector("target", target)
    distance = checks.positive("distance", distance, "m")
    elevation = float(elevation)
    if not math.isfinite(elevation) or not 0.0 < elevation < math.pi / 2:
        raise ParameterError(f"elevation = {elevation!r} rad: expected an upward angle in (0, pi/2)")
    max_speed = float(max_speed)
    if math.isnan(max_speed) or max_speed <= 0.0:
        raise ParameterError(f"max_speed = {max_speed!r} m/s: expected a value > 0")
    g = checks.positive("g", g, "m/s²")

    horizontal = target[:2] - pick[:2]
    reach = float(np.linalg.norm(horizontal))
    if reach < 1e-9:
        raise ParameterError(
            f"target = {target!r} m is vertically above or below pick = {pick!r} m: "
            "no horizontal direction to throw along"
        )
    e_h = horizontal / reach
    cos_t, sin_t = math.cos(elevation), math.sin(elevation)
    direction = np.array([cos_t * e_h[0], cos_t * e_h[1], sin_t])
    release_point = pick + distance * direction

    dh = reach - distance * cos_t
    dz = float(target[2] - release_point[2])
    if dh <= 0.0:
        raise ParameterError(
            f"target = {target!r} m is behind the release point {release_point!r} m "
            f"(horizontal offset {dh:.6g} m): shorten the release distance {distance!r} m "
            "or raise the elevation"
        )
    lift = dh * math.tan(elevation) - dz
    if lift <= 0.0:
        needed = math.atan2(dz, dh)
        raise ParameterError(
            f"elevation = {elevation!r} rad is not upward enough: the target is "
            f"{dz:.6g} m above the release point at {dh:.6g} m horizontally, the "
            f"elevation must exceed {needed:.6g} rad"
        )
    if descending and dh * math.tan(elevation) <= 2.0 * dz:
        needed = math.atan2(2.0 * dz, dh)
        raise ParameterError(
            f"elevation = {elevation!r} rad reaches target = {target!r} m on the way up "
            f"(target above reach of a descending flight): the elevation must exceed "
            f"{needed:.6g} rad, or pass descending=False"
        )
    speed = math.sqrt(g * dh * dh / (2.0 * cos_t * cos_t * lift))
    if speed > max_speed:
        raise ParameterError(
            f"release speed {speed:.6g} m/s needed for target = {target!r} m exceeds max_speed = {max_speed!r} m/s"
        )
    if limits is not None:
        if not isinstance(limits, MotionLimits):
            raise ParameterError(f"limits = {limits!r}: expected a MotionLimits instance")
        if speed > limits.velocity:
            raise ParameterError(
                f"release speed {speed:.6g} m/s needed for target = {target!r} m exceeds "
                f"the velocity limit {limits.velocity!r} m/s"
            )
        needed_distance = min_distance(0.0, speed, limits)
        if needed_distance > distance:
            raise ParameterError(
                f"release distance {distance!r} m is too short to reach the release speed "
                f"{speed:.6g} m/s from rest: needs at least {needed_distance:.6g} m under "
                f"jerk <= {limits.jerk!r} m/s³ and acceleration <= {limits.acceleration!r} m/s²"
            )
    flight_time = dh / (speed * cos_t)
    return Throw(
        release_point=release_point,
        release_velocity=speed * direction,
        flight_time=flight_time,
        pick=pick,
        target=target,
    )
