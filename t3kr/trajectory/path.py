"""Cartesian paths: straight segments with S-curve profiles, played back to back.

A :class:`CartesianPath` is a sequence of segments (a :class:`LinearSegment`
moves the TCP along a straight line, a :class:`Dwell` holds it still), where
each segment starts where the previous one ended, with the same velocity
vector. Named :class:`PathEvent` s (a pick at the start of a segment, a release
at the end of one) are turned into times. Positions are in the world frame [m].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from t3kr import checks
from t3kr.errors import ParameterError
from t3kr.trajectory.scurve import MotionLimits, SCurve, min_distance

__all__ = [
    "CartesianPath",
    "Dwell",
    "LinearSegment",
    "PathEvent",
    "Segment",
]

#: Tolerance on the position [m] where consecutive segments meet.
POSITION_TOLERANCE = 1e-9
#: Tolerance on the velocity [m/s] where consecutive segments meet.
VELOCITY_TOLERANCE = 1e-9


def _point(name: str, value: npt.ArrayLike) -> np.ndarray:
    """Validate a Cartesian point [m] of shape (3,) and return a read-only copy."""
    arr = np.array(value, dtype=float)
    if arr.shape != (3,):
        raise ParameterError(f"{name} has shape {arr.shape}: expected a point of shape (3,)")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{name} = {arr!r}: expected finite coordinates [m]")
    arr.setflags(write=False)
    return arr


def _times(t: npt.ArrayLike) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ParameterError(f"t contains non-finite times: {t[~np.isfinite(t)][:5]!r}")
    return t


@dataclass(frozen=True, eq=False)
class LinearSegment:
    """Straight-line motion from ``start`` to ``end`` with a jerk-limited profile.

    The TCP moves along the unit direction u = (end − start)/|end − start| with
    the arc length s(t) of an :class:`SCurve`: p = start + s u, v = ṡ u, a = s̈ u.

    Attributes:
        start: Start point [m], shape (3,).
        end: End point [m], shape (3,), distinct from ``start``.
        limits: Jerk, acceleration and velocity limits along the line.
        v_start: Speed at the start [m/s], ≥ 0, along u.
        v_end: Speed at the end [m/s], ≥ 0, along u (the release speed of a throw).
        curve: The arc-length profile (computed).

    Raises:
        ParameterError: A point is malformed, the points coincide, or the
            profile is infeasible (see :class:`SCurve`).
    """

    start: np.ndarray
    end: np.ndarray
    limits: MotionLimits
    v_start: float = 0.0
    v_end: float = 0.0
    curve: SCurve = field(init=False, repr=False)

    def __post_init__(self) -> None:
        start = _point("start", self.start)
        end = _point("end", self.end)
        length = float(np.linalg.norm(end - start))
        if length <= 0.0:
            raise ParameterError(
                f"start = end = {start!r}: a linear segment needs two distinct points (use Dwell to hold a point)"
            )
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "end", end)
        curve = SCurve(length, self.limits, v_start=self.v_start, v_end=self.v_end)
        object.__setattr__(self, "curve", curve)
        object.__setattr__(self, "v_start", curve.v_start)
        object.__setattr__(self, "v_end", curve.v_end)

    @classmethod
    def stopping(
        cls,
        start: npt.ArrayLike,
        velocity: npt.ArrayLike,
        limits: MotionLimits,
        margin: float = 0.0,
    ) -> LinearSegment:
        """Segment that brakes to rest from ``velocity``, straight ahead.

        This is the motion after a release: it continues along the release
        velocity and stops in the shortest distance the limits allow, plus
        ``margin``.

        Args:
            start: Start point [m], shape (3,).
            velocity: Velocity at the start [m/s], shape (3,), non-zero.
            limits: Jerk, acceleration and velocity limits.
            margin: Extra distance [m] beyond the braking distance, ≥ 0.

        Returns:
            The segment, ending at rest.

        Raises:
            ParameterError: The velocity is zero or the margin is negative.
        """
        start = _point("start", start)
        vel = _point("velocity", velocity)
        speed = float(np.linalg.norm(vel))
        if speed <= 0.0:
            raise ParameterError("velocity = 0 m/s: a stopping segment needs a non-zero velocity")
        margin = float(margin)
        if not math.isfinite(margin) or margin < 0.0:
            raise ParameterError(f"margin = {margin!r} m: expected a finite value >= 0")
        distance = min_distance(speed, 0.0, limits) + margin
        return cls(start, start + distance * vel / speed, limits, v_start=speed, v_end=0.0)

    @property
    def length(self) -> float:
        """Length of the segment [m]."""
        return self.curve.length

    @property
    def direction(self) -> np.ndarray:
        """Unit direction u from start to end, shape (3,)."""
        return (self.end - self.start) / self.curve.length

    @property
    def duration(self) -> float:
        """Duration of the segment [s]."""
        return self.curve.duration

    @property
    def start_velocity(self) -> np.ndarray:
        """Velocity vector at the start [m/s], shape (3,)."""
        return self.v_start * self.direction

    @property
    def end_velocity(self) -> np.ndarray:
        """Velocity vector at the end [m/s], shape (3,)."""
        return self.v_end * self.direction

    def states(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration and jerk at times ``t`` from the segment start.

        Args:
            t: Times [s] from the start of the segment, shape (N,); the state is
                held outside [0, duration].

        Returns:
            (p, v, a, j): position [m], velocity [m/s], acceleration [m/s²] and
            jerk [m/s³], each of shape (N, 3).
        """
        s, sd, sdd, sddd = self.curve.sample(_times(t))
        u = self.direction
        p = self.start + s[..., None] * u
        # Snap to the exact end point once the profile is over.
        p = np.where((np.asarray(t) >= self.duration)[..., None], self.end, p)
        return p, sd[..., None] * u, sdd[..., None] * u, sddd[..., None] * u

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t`` from the segment start.

        Args:
            t: Times [s] from the start of the segment, shape (N,).

        Returns:
            (p, v, a): position [m], velocity [m/s], acceleration [m/s²], each (N, 3).
        """
        p, v, a, _ = self.states(t)
        return p, v, a


@dataclass(frozen=True, eq=False)
class Dwell:
    """Hold a point at rest for a given time (e.g. while grasping an object).

    Attributes:
        point: The held point [m], shape (3,).
        duration: Holding time [s], > 0.
    """

    point: np.ndarray
    duration: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _point("point", self.point))
        duration = float(self.duration)
        if not math.isfinite(duration) or duration <= 0.0:
            raise ParameterError(f"duration = {duration!r} s: expected a finite value > 0")
        object.__setattr__(self, "duration", duration)

    @property
    def start(self) -> np.ndarray:
        """Start point [m], shape (3,)."""
        return self.point

    @property
    def end(self) -> np.ndarray:
        """End point [m], shape (3,)."""
        return self.point

    @property
    def start_velocity(self) -> np.ndarray:
        """Velocity at the start [m/s], zero, shape (3,)."""
        return np.zeros(3)

    @property
    def end_velocity(self) -> np.ndarray:
        """Velocity at the end [m/s], zero, shape (3,)."""
        return np.zeros(3)

    def states(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Held position and zero derivatives, each of shape (N, 3) for ``t`` of shape (N,)."""
        t = _times(t)
        p = np.broadcast_to(self.point, t.shape + (3,)).copy()
        zero = np.zeros(t.shape + (3,))
        return p, zero, zero.copy(), zero.copy()

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Held position, zero velocity and acceleration, each (N, 3)."""
        p, v, a, _ = self.states(t)
        return p, v, a


#: A segment of a :class:`CartesianPath`.
Segment = LinearSegment | Dwell


@dataclass(frozen=True)
class PathEvent:
    """A named instant of a path, at the start or the end of one segment.

    Attributes:
        name: Event name, e.g. ``"pick 1"`` or ``"release 1"``; unique in a path.
        segment: Index of the segment in the path (0-based, negative counts from the end).
        at: ``"start"`` or ``"end"`` of that segment.
    """

    name: str
    segment: int
    at: Literal["start", "end"] = "start"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"name = {self.name!r}: expected a non-empty string")
        object.__setattr__(self, "segment", checks.integer("segment", self.segment))
        if self.at not in ("start", "end"):
            raise ParameterError(f"at = {self.at!r} for event {self.name!r}: expected 'start' or 'end'")


@dataclass(frozen=True, eq=False)
class CartesianPath:
    """Segments played back to back, with named events.

    Consecutive segments must meet: segment k+1 starts where segment k ends
    (within ``POSITION_TOLERANCE`` m) with the same velocity vector (within
    ``VELOCITY_TOLERANCE`` m/s), so position and velocity are continuous;
    acceleration is continuous too since every segment starts and ends at zero
    acceleration.

    Attributes:
        segments: The segments, in order (at least one); any sequence is stored
            as a tuple.
        events: Named instants (any sequence, stored as a tuple); names must be
            unique.

    Raises:
        ParameterError: No segment, a gap or velocity jump between segments, an
            event index out of range, or a repeated event name.
    """

    segments: tuple[Segment, ...]
    events: tuple[PathEvent, ...] = ()

    def __post_init__(self) -> None:
        segments = tuple(self.segments)
        events = tuple(self.events)
        if not segments:
            raise ParameterError("segments is empty: a path needs at least one segment")
        for k, seg in enumerate(segments):
            if not isinstance(seg, (LinearSegment, Dwell)):
                raise ParameterError(f"segments[{k}] = {seg!r}: expected a LinearSegment or a Dwell")
        for k in range(1, len(segments)):
            prev, seg = segments[k - 1], segments[k]
            gap = float(np.linalg.norm(seg.start - prev.end))
            if gap > POSITION_TOLERANCE:
                raise ParameterError(
                    f"segments[{k}] starts at {seg.start!r} m but segments[{k - 1}] ends at "
                    f"{prev.end!r} m (gap {gap:.3g} m)"
                )
            jump = float(np.linalg.norm(seg.start_velocity - prev.end_velocity))
            if jump > VELOCITY_TOLERANCE:
                raise ParameterError(
                    f"velocity jump of {jump:.3g} m/s between segments[{k - 1}] (ends with "
                    f"{prev.end_velocity!r} m/s) and segments[{k}] (starts with "
                    f"{seg.start_velocity!r} m/s)"
                )
        names: set[str] = set()
        for ev in events:
            if not isinstance(ev, PathEvent):
                raise ParameterError(f"events contains {ev!r}: expected PathEvent instances")
            if ev.name in names:
                raise ParameterError(f"event name {ev.name!r} is used more than once")
            names.add(ev.name)
            if not -len(segments) <= ev.segment < len(segments):
                raise ParameterError(
                    f"event {ev.name!r} refers to segment {ev.segment}, but the path has {len(segments)} segments"
                )
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "events", events)

    @property
    def boundaries(self) -> np.ndarray:
        """Start time of each segment and the end time of the path [s], shape (K + 1,)."""
        durations = [seg.duration for seg in self.segments]
        return np.concatenate([[0.0], np.cumsum(durations)])

    @property
    def duration(self) -> float:
        """Total duration of the path [s]."""
        return float(self.boundaries[-1])

    @property
    def event_times(self) -> dict[str, float]:
        """Time of each named event [s], in the order the events were given."""
        bounds = self.boundaries
        n = len(self.segments)
        times = {}
        for ev in self.events:
            k = ev.segment % n
            times[ev.name] = float(bounds[k] if ev.at == "start" else bounds[k + 1])
        return times

    def states(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """State of the path at arbitrary times (held outside [0, duration]).

        Args:
            t: Times [s] from the start of the path, shape (N,).

        Returns:
            (p, v, a, j): position [m], velocity [m/s], acceleration [m/s²] and
            jerk [m/s³], each of shape (N, 3).
        """
        t = _times(t)
        bounds = self.boundaries
        idx = np.clip(np.searchsorted(bounds, t, side="right") - 1, 0, len(self.segments) - 1)
        out = [np.empty(t.shape + (3,)) for _ in range(4)]
        for k, seg in enumerate(self.segments):
            mask = idx == k
            if not np.any(mask):
                continue
            for arr, part in zip(out, seg.states(t[mask] - bounds[k]), strict=True):
                arr[mask] = part
        p, v, a, j = out
        return p, v, a, j

    def sample(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Sample the path on the uniform grid t_k = k dt, k = 0..n.

        The grid starts at t = 0 and its last point is the first grid point at
        or after the end (t_n ≥ duration > t_{n−1}, up to rounding), where the
        path holds its final state; the step stays exactly ``dt`` so that the
        samples can feed a controller running at 1/dt.

        Args:
            dt: Sampling period [s], > 0.

        Returns:
            (t, p, v, a, j): times [s] of shape (N,), and position [m], velocity
            [m/s], acceleration [m/s²] and jerk [m/s³] of shape (N, 3).

        Raises:
            ParameterError: ``dt`` is not a finite positive number.
        """
        dt = float(dt)
        if not math.isfinite(dt) or dt <= 0.0:
            raise ParameterError(f"dt = {dt!r} s: expected a finite value > 0")
        n = math.ceil(self.duration / dt - 1e-9)
        t = np.arange(n + 1) * dt
        p, v, a, j = self.states(t)
        return t, p, v, a, j
