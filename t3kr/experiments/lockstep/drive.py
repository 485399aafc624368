"""The drive stage of lanes: each lane's command through its `Actuator` (delay, current-loop lag).

The same law as `t3kr.experiments.actuator.DriveState`, on arrays of shape (B, n): the lanes
of one batch share the delay (the length of the delay line) and whether there is a lag (it
cuts the periods into the plant's steps); each lane has its own lag time constant.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numpy as np

from t3kr.errors import ParameterError
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.simulation.schedule import Segment


class LaneDrive:
    """The drives of B lanes (ideal, delayed or lagged).

    Args:
        actuators: each lane's drive; all with the same `delay_periods`, and all with a lag
            or none.
        n: joints per lane.
        periods: the sub-intervals of every period (`EventSchedule.periods`), shared by the lanes.
        dt: control period [s].

    Raises:
        ParameterError: lanes of different delays, or lagged and unlagged lanes together.
    """

    def __init__(self, actuators: Sequence[Actuator], n: int, periods: Sequence[tuple[Segment, ...]], dt: float):
        delays = {actuator.delay_periods for actuator in actuators}
        lagged = {actuator.bandwidth_hz is not None for actuator in actuators}
        if len(delays) != 1 or len(lagged) != 1:
            raise ParameterError(
                f"LaneDrive: one batch needs one delay and one kind of drive, got delays {sorted(delays)} "
                f"and {'lagged and unlagged' if len(lagged) > 1 else 'one kind'} drives"
            )
        self.is_ideal = actuators[0].is_ideal
        self._delay = delays.pop()
        self._lag = lagged.pop()
        self._time_constant = np.array([[actuator.time_constant] for actuator in actuators])
        self._n = n
        self._dt = dt
        self._durations = [np.array([length for length, _, _ in segments]) for segments in periods]
        self._line: deque[np.ndarray] = deque()
        self._torque: np.ndarray | None = None
        self._input = np.zeros((len(actuators), n))

    def apply(self, k: int, command: np.ndarray) -> tuple[np.ndarray, list[np.ndarray] | None]:
        """The mean torque over period k [N·m], (B, n), and the means over its sub-intervals (None if ideal)."""
        if self.is_ideal:
            return command, None
        u = np.array(command, dtype=float)
        if self._torque is None:  # at rest under the first command, as DriveState
            self._torque = u.copy()
            self._line.extend(u.copy() for _ in range(self._delay))
        self._line.append(u)
        c = self._input = self._line.popleft()
        durations = self._durations[k]
        if not self._lag:
            self._torque = c.copy()
            return c, [c.copy() for _ in durations]
        means = []
        tc, torque = self._time_constant, self._torque
        for h in durations:
            decay = np.exp(-h / tc)
            gap = torque - c
            means.append(c + gap * (tc / h) * (1.0 - decay) if h > 0 else torque.copy())
            torque = self._torque = c + gap * decay
        return np.einsum("s,sbn->bn", durations, np.array(means)) / self._dt, means

    def keep(self, lanes: np.ndarray) -> None:
        """Keep only the lanes at these indices, in this order."""
        self._time_constant = self._time_constant[lanes]
        self._line = deque(entry[lanes] for entry in self._line)
        self._input = self._input[lanes]
        if self._torque is not None:
            self._torque = self._torque[lanes]
