"""The plant stage: the plant integrated over a period, sub-interval by sub-interval."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from t3kr.engine import Plant
from t3kr.errors import DivergenceError
from t3kr.experiments.simulation.recorder import Recorder
from t3kr.experiments.simulation.schedule import EventSchedule, Segment


class PlantStage:
    """Advances the plant between the split instants of each period, making the changes due.

    Args:
        plant: the plant.
        schedule: the run's changes and the sub-intervals of its periods.
        dt: control period [s].
        name: the controller's name, for the error of a divergence.
        recorder: the run so far, for the error of a divergence.
    """

    def __init__(self, plant: Plant, schedule: EventSchedule, dt: float, name: str, recorder: Recorder) -> None:
        self._advance = plant.advance
        self._periods: Sequence[tuple[Segment, ...]] = schedule.periods
        # The length of each period that is one sub-interval with no change due (most are), else None.
        self._plain = [
            segments[0][0] if len(segments) == 1 and not segments[0][2] else None for segments in self._periods
        ]
        self._apply = schedule.apply
        self._dt = dt
        self._name = name
        self._recorder = recorder

    def advance(self, k: int, tau: np.ndarray, means: list[np.ndarray] | None) -> None:
        """Integrate period k under τ [N·m], shape (n,), or the drive's `means` per sub-interval.

        Raises:
            DivergenceError: the plant diverged; it carries the run up to sample k.
        """
        duration = self._plain[k]
        if duration is not None and means is None:
            try:
                self._advance(tau, duration)
            except DivergenceError as error:
                raise self._diverged(k, 0, tau, error) from error
            return
        advance, apply = self._advance, self._apply
        for index, (duration, instant, due) in enumerate(self._periods[k]):
            try:
                advance(tau if means is None else means[index], duration)
            except DivergenceError as error:
                raise self._diverged(k, index, tau if means is None else means[index], error) from error
            if due:
                apply(instant)

    def _diverged(self, k: int, index: int, tau: np.ndarray, cause: DivergenceError) -> DivergenceError:
        start = k * self._dt if index == 0 else self._periods[k][index - 1][1]
        fields = {"time": start, "q": cause.q, "qd": cause.qd, "tau": tau, "pose": cause.pose, "detail": cause.reason}
        return self._recorder.diverged(f"{self._name} diverged", fields, count=k + 1)
