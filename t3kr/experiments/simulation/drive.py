"""The drive stage: a period's command through the `Actuator` (delay, current-loop lag).

An ideal drive hands the command to the plant over the whole period. Otherwise the
`DriveState` gives the mean torque over each sub-interval of the period (they differ under
a lag, which is why a lagged period is cut into the plant's own steps: `sub_steps`), and
the plant receives over the period their time-weighted mean.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from t3kr.engine import Plant
from t3kr.experiments.actuator import Actuator, DriveState
from t3kr.experiments.simulation.schedule import Segment


def sub_steps(actuator: Actuator, plant: Plant, dt: float) -> int:
    """Equal sub-intervals a period of `dt` [s] is cut into: the plant's steps under a lag, else 1."""
    if actuator.bandwidth_hz is None:
        return 1
    return max(1, int(np.ceil(dt / plant.step_size - 1e-9)))


def drive_stage(
    actuator: Actuator, n: int, periods: Sequence[tuple[Segment, ...]], dt: float, applied: np.ndarray
) -> IdealDrive | LaggedDrive:
    """The drive stage of `actuator`: an `IdealDrive` if it has no delay and no lag, else a `LaggedDrive`.

    Args:
        actuator: the drive's dynamics.
        n: number of joints.
        periods: the sub-intervals of every period k < N (`EventSchedule.periods`).
        dt: control period [s].
        applied: where the torque applied over each period is written [N·m], shape (N, n)
            (the recorder's array).
    """
    return IdealDrive(applied) if actuator.is_ideal else LaggedDrive(actuator, n, periods, dt, applied)


class IdealDrive:
    """The command is the torque, over the whole period (see `drive_stage` for the arguments)."""

    def __init__(self, applied: np.ndarray) -> None:
        self._applied = applied

    def apply(self, k: int, command: np.ndarray) -> tuple[np.ndarray, None]:
        """The torque over period k [N·m], shape (n,): the command; None: the same on every sub-interval."""
        self._applied[k] = command
        return command, None


class LaggedDrive:
    """A drive with delay or lag: a torque per sub-interval (see `drive_stage` for the arguments)."""

    def __init__(
        self, actuator: Actuator, n: int, periods: Sequence[tuple[Segment, ...]], dt: float, applied: np.ndarray
    ) -> None:
        self._lag = actuator.bandwidth_hz is not None
        self._state = DriveState(actuator, n)
        self._dt = dt
        self._applied = applied
        self._durations = [np.array([length for length, _, _ in segments]) for segments in periods]

    def apply(self, k: int, command: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """The mean torque over period k [N·m], shape (n,), and the mean over each of its sub-intervals."""
        self._state.command(command)
        durations = self._durations[k]
        means = self._state.apply(durations)
        tau = means[0] if not self._lag else durations @ np.array(means) / self._dt
        self._applied[k] = tau
        return tau, means
