r"""Jerk-limited (S-curve) 1-D motion profile with non-zero boundary velocities.

The profile moves a scalar coordinate :math:`s` from 0 to :math:`L > 0` with
boundary velocities :math:`v_0, v_1 \ge 0` and zero acceleration at both ends.
The jerk is piecewise constant, :math:`j \in \{+J, 0, -J\}`, over up to seven
phases (Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines and
Robots*, 2008, §3.4)::

    phase   1    2    3    4     5    6    7
    jerk   +J    0   -J    0    -J    0   +J
           \___ accelerate __/ cruise \__ decelerate __/
           v0 -> v_peak              v_peak -> v1

so the position is a piecewise third-order polynomial, the acceleration is
piecewise linear and bounded by A, and the velocity is bounded by V.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from t3kr import checks
from t3kr.errors import ParameterError

__all__ = ["MotionLimits", "SCurve", "min_distance"]

#: Number of bisection steps used to find the peak velocity (far more than the
#: ~55 needed to reach the resolution of a double on [0, V]).
_BISECTION_STEPS = 200

#: Relative slack on the minimum distance: a length computed from points (e.g.
#: |end − start| of a braking segment built at exactly the braking distance)
#: may fall short of it by round-off; within this slack the request is accepted
#: as the minimum-distance profile.
DISTANCE_RTOL = 1e-9


@dataclass(frozen=True)
class MotionLimits:
    """Kinematic limits of a motion profile, applied along the path.

    Attributes:
        jerk: Maximum absolute jerk J [m/s³], > 0.
        acceleration: Maximum absolute acceleration A [m/s²], > 0
            (e.g. 4.2 G = 41.2 m/s², 9 G = 88.3 m/s²).
        velocity: Maximum speed V [m/s], > 0.
    """

    jerk: float
    acceleration: float
    velocity: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "jerk", checks.positive("jerk", self.jerk, "m/s³"))
        object.__setattr__(
            self,
            "acceleration",
            checks.positive("acceleration", self.acceleration, "m/s²"),
        )
        object.__setattr__(self, "velocity", checks.positive("velocity", self.velocity, "m/s"))


def _velocity_change(dv: float, limits: MotionLimits) -> tuple[float, float]:
    """Phase durations of a minimum-time velocity change of size ``dv`` ≥ 0.

    The change starts and ends at zero acceleration: jerk ±J for ``t_jerk`` each,
    with a constant-acceleration plateau of ``t_const`` in between when the
    acceleration limit is reached (``dv ≥ A²/J``).

    Returns:
        (t_jerk, t_const) [s]; the change lasts ``2 t_jerk + t_const``.
    """
    jerk, acc = limits.jerk, limits.acceleration
    if dv <= 0.0:
        return 0.0, 0.0
    if dv * jerk >= acc * acc:
        return acc / jerk, dv / acc - acc / jerk
    return math.sqrt(dv / jerk), 0.0


def _change_distance(v_from: float, v_to: float, limits: MotionLimits) -> float:
    """Distance [m] covered by a minimum-time velocity change between two speeds."""
    t_jerk, t_const = _velocity_change(abs(v_to - v_from), limits)
    # The acceleration profile is symmetric, so the mean speed is the mid speed.
    return 0.5 * (v_from + v_to) * (2.0 * t_jerk + t_const)


def min_distance(v_start: float, v_end: float, limits: MotionLimits) -> float:
    """Shortest distance in which a profile can go from ``v_start`` to ``v_end``.

    This is the length of the direct, minimum-time velocity change (no cruise)
    under the jerk and acceleration limits; e.g. ``min_distance(v, 0, limits)``
    is the braking distance from speed ``v``.

    Args:
        v_start: Speed at the start [m/s], 0 ≤ v_start ≤ limits.velocity.
        v_end: Speed at the end [m/s], 0 ≤ v_end ≤ limits.velocity.
        limits: Jerk, acceleration and velocity limits.

    Returns:
        The distance [m], ≥ 0.

    Raises:
        ParameterError: A speed is negative, not finite or above the velocity limit.
    """
    _check_boundary_speed("v_start", v_start, limits)
    _check_boundary_speed("v_end", v_end, limits)
    return _change_distance(float(v_start), float(v_end), limits)


def _check_boundary_speed(name: str, value: float, limits: MotionLimits) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0.0:
        raise ParameterError(f"{name} = {value!r} m/s: expected a finite speed >= 0")
    if value > limits.velocity:
        raise ParameterError(f"{name} = {value!r} m/s exceeds the velocity limit {limits.velocity!r} m/s")
    return value


@dataclass(frozen=True)
class SCurve:
    r"""Time-optimal jerk-limited profile from s = 0 to s = L.

    Given the limits, the profile accelerates from ``v_start`` to a peak speed
    :math:`v_p \ge \max(v_0, v_1)`, cruises at :math:`v_p`, and decelerates to
    ``v_end``. If the distance allows, :math:`v_p = V` with a cruise phase;
    otherwise :math:`v_p < V` is the unique speed whose acceleration and
    deceleration distances add up to L (the distance is strictly increasing in
    :math:`v_p`, so it is found by bisection). Each velocity change reaches the
    acceleration limit A when its size is at least :math:`A^2/J`, else it is a
    pure jerk-up/jerk-down change with a lower peak acceleration.

    Attributes:
        length: Distance L to travel [m], > 0.
        limits: Jerk, acceleration and velocity limits.
        v_start: Speed at s = 0 [m/s], 0 ≤ v_start ≤ V.
        v_end: Speed at s = L [m/s], 0 ≤ v_end ≤ V (non-zero for a throw).
        peak_velocity: Cruise speed v_p [m/s] (computed).
        phase_durations: Durations of the seven phases [s], shape (7,) (computed;
            phases that do not occur have zero duration).

    Raises:
        ParameterError: A value is out of range, a boundary speed exceeds V, or
            L is shorter than ``min_distance(v_start, v_end, limits)`` (beyond
            a relative round-off slack of ``DISTANCE_RTOL``).
    """

    length: float
    limits: MotionLimits
    v_start: float = 0.0
    v_end: float = 0.0
    peak_velocity: float = field(init=False)
    phase_durations: np.ndarray = field(init=False, repr=False, compare=False)
    _jerks: np.ndarray = field(init=False, repr=False, compare=False)
    _t_knots: np.ndarray = field(init=False, repr=False, compare=False)
    _s_knots: np.ndarray = field(init=False, repr=False, compare=False)
    _v_knots: np.ndarray = field(init=False, repr=False, compare=False)
    _a_knots: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.limits, MotionLimits):
            raise ParameterError(f"limits = {self.limits!r}: expected a MotionLimits instance")
        length = checks.positive("length", self.length, "m")
        v0 = _check_boundary_speed("v_start", self.v_start, self.limits)
        v1 = _check_boundary_speed("v_end", self.v_end, self.limits)
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "v_start", v0)
        object.__setattr__(self, "v_end", v1)

        v_peak, t_cruise = self._peak_velocity(length, v0, v1, self.limits)
        tj_a, tc_a = _velocity_change(v_peak - v0, self.limits)
        tj_d, tc_d = _velocity_change(v_peak - v1, self.limits)
        durations = np.array([tj_a, tc_a, tj_a, t_cruise, tj_d, tc_d, tj_d])
        jerk = self.limits.jerk
        jerks = np.array([jerk, 0.0, -jerk, 0.0, -jerk, 0.0, jerk])

        # State at each phase boundary, by exact integration of the cubic pieces.
        t_k = np.zeros(8)
        s_k = np.zeros(8)
        v_k = np.zeros(8)
        a_k = np.zeros(8)
        v_k[0] = v0
        for i, (dt, j) in enumerate(zip(durations, jerks, strict=True)):
            t_k[i + 1] = t_k[i] + dt
            s_k[i + 1] = s_k[i] + v_k[i] * dt + a_k[i] * dt**2 / 2.0 + j * dt**3 / 6.0
            v_k[i + 1] = v_k[i] + a_k[i] * dt + j * dt**2 / 2.0
            a_k[i + 1] = a_k[i] + j * dt

        for name, arr in (
            ("phase_durations", durations),
            ("_jerks", jerks),
            ("_t_knots", t_k),
            ("_s_knots", s_k),
            ("_v_knots", v_k),
            ("_a_knots", a_k),
        ):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "peak_velocity", v_peak)

    @staticmethod
    def _peak_velocity(length: float, v0: float, v1: float, limits: MotionLimits) -> tuple[float, float]:
        """Peak speed [m/s] and cruise duration [s] that cover ``length`` exactly."""
        low = max(v0, v1)

        def distance(v_peak: float) -> float:
            return _change_distance(v0, v_peak, limits) + _change_distance(v_peak, v1, limits)

        d_low = distance(low)
        if d_low > length * (1.0 + DISTANCE_RTOL):
            raise ParameterError(
                f"length = {length!r} m is too short to go from v_start = {v0!r} m/s to "
                f"v_end = {v1!r} m/s under jerk <= {limits.jerk!r} m/s³ and acceleration "
                f"<= {limits.acceleration!r} m/s²: needs at least {d_low!r} m"
            )
        if d_low >= length:
            return low, 0.0
        high = limits.velocity
        d_high = distance(high)
        if d_high <= length:
            return high, (length - d_high) / high
        # distance() is continuous and strictly increasing on [low, high]:
        # keep distance(lo) <= length < distance(hi).
        lo, hi, d_lo = low, high, d_low
        for _ in range(_BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            d_mid = distance(mid)
            if d_mid <= length:
                lo, d_lo = mid, d_mid
            else:
                hi = mid
        if lo > 0.0:
            # A (sub-rounding) cruise phase closes the distance exactly.
            return lo, (length - d_lo) / lo
        return hi, 0.0

    @property
    def duration(self) -> float:
        """Total duration T of the profile [s]."""
        return float(self._t_knots[-1])

    @property
    def peak_acceleration(self) -> float:
        """Largest absolute acceleration reached [m/s²] (≤ limits.acceleration)."""
        return float(np.max(np.abs(self._a_knots)))

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Evaluate the profile at the given times (vectorised).

        Outside [0, T] the state is held: s = 0, v = v_start before the start,
        s = L, v = v_end after the end, with zero acceleration and jerk.

        Args:
            t: Times [s], any shape, typically (N,).

        Returns:
            (s, v, a, j): position [m], velocity [m/s], acceleration [m/s²] and
            jerk [m/s³], each of the shape of ``t``.

        Raises:
            ParameterError: A time is not finite.
        """
        t = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(t)):
            raise ParameterError(f"t contains non-finite times: {t[~np.isfinite(t)][:5]!r}")
        idx = np.clip(np.searchsorted(self._t_knots, t, side="right") - 1, 0, 6)
        tau = t - self._t_knots[idx]
        j = self._jerks[idx]
        a0 = self._a_knots[idx]
        v0 = self._v_knots[idx]
        s = self._s_knots[idx] + v0 * tau + a0 * tau**2 / 2.0 + j * tau**3 / 6.0
        v = v0 + a0 * tau + j * tau**2 / 2.0
        a = a0 + j * tau
        before = t < 0.0
        after = t >= self.duration
        s = np.where(before, 0.0, np.where(after, self.length, s))
        v = np.where(before, self.v_start, np.where(after, self.v_end, v))
        a = np.where(before | after, 0.0, a)
        j = np.where(before | after, 0.0, j)
        return s, v, a, j
