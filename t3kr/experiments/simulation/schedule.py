"""The event schedule: payload changes, releases and disturbance edges, and where they split a period.

A change happens at its exact time, inside a control period if need be: the plant's
integration over that period is split there. With a drive lag the period is also cut
into the plant's own steps (`sub_steps`), since the lagged torque changes within it.
Everything that depends on time alone (the sub-intervals of every period and after which
of them changes are due) is worked out once, before the run; what depends on the state
(the TCP state at a release) is done when the run gets there (`apply`).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from t3kr import checks
from t3kr.engine import AcceptsWrench, Plant
from t3kr.errors import ParameterError
from t3kr.experiments.disturbance import Disturbance, wrench_at

TIME_TOLERANCE = 1e-12
"""Two instants closer than this [s] are the same instant."""

Segment = tuple[float, float, bool]
"""One sub-interval of a period: (duration [s], end instant [s], whether changes are due at its end)."""


class EventSchedule:
    """The changes of one run, and the sub-intervals of each control period.

    Args:
        plant: the plant the changes are made on (an `AcceptsWrench` if there are disturbances).
        payload_schedule: (time [s], payload mass [kg]) changes.
        release_times: times [s] at which the plant's TCP state is recorded (throws).
        disturbances: wrenches on the end frame over time windows.
        t: the reference's sample times [s], shape (N,), period dt.
        dt: control period [s].
        sub_steps: equal sub-intervals each period is cut into (1: none).

    Attributes:
        releases: the release times, sorted, shape (K,).
        release_states: the TCP pose and pose rate at each release, shape (K, 8) (NaN until
            the run reaches it).
        periods: for each period k < N, its `Segment`s in time order (the last one, after
            the last sample, is never integrated: its lengths weigh the drive's last torque).

    Raises:
        ParameterError: a payload change or release outside [0, t[-1]], or not a (time,
            mass >= 0) pair (the message names the entry); disturbances on a plant that
            takes no wrench.
    """

    def __init__(
        self,
        plant: Plant,
        payload_schedule: Sequence[tuple[float, float]],
        release_times: Sequence[float] | np.ndarray,
        disturbances: Sequence[Disturbance],
        t: np.ndarray,
        dt: float,
        sub_steps: int,
    ) -> None:
        duration = float(t[-1])
        self._payload = sorted(checked_event(event, duration) for event in payload_schedule)
        self.releases = sorted(checked_time(time, duration, "release_times") for time in release_times)
        self._disturbances = tuple(disturbances)
        if self._disturbances and not isinstance(plant, AcceptsWrench):
            raise ParameterError(
                f"simulate: disturbances need a plant that takes a wrench (set_plate_wrench), "
                f"got {type(plant).__name__}"
            )
        self._plant = plant
        self.release_states = np.full((len(self.releases), 8), np.nan)
        self._next_payload = self._next_release = 0
        edges = {d.start for d in self._disturbances} | {d.end for d in self._disturbances}
        changes = sorted({time for time, _ in self._payload} | set(self.releases) | edges)
        self.periods = period_segments(changes, dt, t.shape[0], sub_steps)

    def apply(self, instant: float) -> None:
        """Make the changes due by `instant` [s]: the wrench, the releases, the payload."""
        plant = self._plant
        if self._disturbances:
            cast(AcceptsWrench, plant).set_plate_wrench(wrench_at(self._disturbances, instant))
        while self._next_release < len(self.releases) and self.releases[self._next_release] <= instant + TIME_TOLERANCE:
            self.release_states[self._next_release, :4] = plant.pose
            self.release_states[self._next_release, 4:] = plant.pose_rate
            self._next_release += 1
        while (
            self._next_payload < len(self._payload) and self._payload[self._next_payload][0] <= instant + TIME_TOLERANCE
        ):
            plant.set_payload(self._payload[self._next_payload][1])
            self._next_payload += 1


def period_segments(changes: list[float], dt: float, n_samples: int, sub_steps: int) -> list[tuple[Segment, ...]]:
    """The sub-intervals of the N periods (see `EventSchedule.periods`).

    Most periods are one sub-interval with no change due: those are made at once, and
    only the others (a change inside or at the end, or a lag's sub-steps) one by one.
    """
    splits = _split_points(changes, dt, n_samples)
    starts = (np.arange(n_samples) * dt).tolist()  # k·dt and (k + 1)·dt: the same float64 products as k * dt
    ends = (np.arange(1, n_samples + 1) * dt).tolist()
    periods: list[tuple[Segment, ...]] = [((end - start, end, False),) for start, end in zip(starts, ends, strict=True)]
    pending = iter([*changes, math.inf])
    upcoming = next(pending)  # the first change after t = 0 (changes at 0 are made before the run)
    while upcoming <= TIME_TOLERANCE:
        upcoming = next(pending)
    reach = (np.asarray(ends) + TIME_TOLERANCE).tolist()  # a change at or before reach[k] is due in period k
    split = sorted(splits)
    k = 0
    while k < n_samples:
        if sub_steps == 1:  # jump to the next period with a split or a change due
            next_split = bisect.bisect_left(split, k)
            k_split = split[next_split] if next_split < len(split) else n_samples
            k = min(bisect.bisect_left(reach, upcoming, lo=k), k_split)
            if k >= n_samples:
                break
        start = starts[k]
        segments = []
        for instant in _instants(start, ends[k], splits.get(k, []), sub_steps):
            due = upcoming <= instant + TIME_TOLERANCE
            while upcoming <= instant + TIME_TOLERANCE:  # every change made at this instant
                upcoming = next(pending)
            segments.append((instant - start, instant, due))
            start = instant
        periods[k] = tuple(segments)
        k += 1
    return periods


def _instants(start: float, end: float, splits: list[float], sub_steps: int) -> list[float]:
    """The ends of the sub-intervals of the period [start, end] [s]: its split points, sub-steps and end."""
    instants = [*splits, end]
    if sub_steps > 1:
        grid = [start + (end - start) * (i + 1) / sub_steps for i in range(sub_steps - 1)]
        instants = sorted(set(instants) | {g for g in grid if all(abs(g - c) > TIME_TOLERANCE for c in instants)})
    return instants


def _split_points(changes: list[float], dt: float, n_samples: int) -> dict[int, list[float]]:
    """Period k → the changes strictly inside it, for the periods that have any."""
    splits: dict[int, list[float]] = {}
    for instant in changes:
        for k in range(math.floor(instant / dt) - 1, math.floor(instant / dt) + 2):
            if 0 <= k < n_samples - 1 and k * dt < instant < (k + 1) * dt - TIME_TOLERANCE:
                splits.setdefault(k, []).append(instant)
    return splits


def checked_time(value: object, duration: float, name: str) -> float:
    """`value` as a time [s] in [0, duration].

    Raises:
        ParameterError: not a real number, or outside [0, duration].
    """
    return checks.real(f"simulate: {name} entry", value, low=0.0, high=duration, unit="s")


def checked_event(event: Any, duration: float) -> tuple[float, float]:
    """A payload change (time [s] in [0, duration], mass [kg] >= 0, finite).

    Raises:
        ParameterError: not such a pair (the message names the entry).
    """
    try:
        instant, mass = event
    except (TypeError, ValueError):
        raise ParameterError(f"simulate: payload_schedule entry {event!r}: expected (time [s], mass [kg])") from None
    instant = checked_time(instant, duration, "payload_schedule")
    return instant, checks.nonnegative("simulate: payload_schedule mass", mass, "kg")
