"""The drive between the controller and the joint: computation delay and current-loop lag.

A command U(k) computed at sample k reaches the current loop `delay_periods` periods later
(0: at once, today's ideal drive); the current loop is a first-order lag of time constant
T = 1/(2π f_c) on the torque, f_c its bandwidth. Between samples the lag's input is held, so
over a sub-interval of length h starting from torque τ0 with input c the torque is exactly
τ(s) = c + (τ0 − c) e^{−s/T}, and its mean, which the plant receives over that sub-interval,
is c + (τ0 − c)(T/h)(1 − e^{−h/T}).

Before the first sample the drive is taken to hold the first command already (the robot at
rest under it), so a delay does not drop the robot for its first periods.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from t3kr import checks
from t3kr.errors import T3KRError


@dataclass(frozen=True)
class Actuator:
    """Drive dynamics seen by the plant.

    Attributes:
        delay_periods: whole control periods between the sample a torque is computed at and
            the period it is applied over, >= 0 (0 = ideal; 1 = the usual one-sample
            computation delay of a real controller) [ours].
        bandwidth_hz: current-loop bandwidth f_c [Hz], > 0, or None for no lag (ideal).
    """

    delay_periods: int = 0
    bandwidth_hz: float | None = None

    def __post_init__(self) -> None:
        checks.integer("Actuator.delay_periods", self.delay_periods, low=0)
        if self.bandwidth_hz is not None:
            checks.positive("Actuator.bandwidth_hz", self.bandwidth_hz, "Hz")

    @property
    def is_ideal(self) -> bool:
        """True without delay and lag: the plant gets each command over its own period."""
        return self.delay_periods == 0 and self.bandwidth_hz is None

    @property
    def time_constant(self) -> float:
        """T = 1/(2π f_c) [s], 0 without lag."""
        return 0.0 if self.bandwidth_hz is None else 1.0 / (2.0 * math.pi * self.bandwidth_hz)


class DriveState:
    """Running state of an `Actuator`: the delay line and the lagged torque.

    Call `command(u)` once per period with the (saturated) command, then `apply(durations)`
    for the sub-intervals of that period: it returns the mean torque over each.

    Args:
        actuator: the drive's dynamics.
        n: number of joints.
    """

    def __init__(self, actuator: Actuator, n: int) -> None:
        self.actuator = actuator
        self._n = n
        self._line: deque[np.ndarray] = deque()
        self._torque: np.ndarray | None = None
        self._input = np.zeros(n)

    def command(self, u: np.ndarray) -> None:
        """Push the command of this sample [N·m], shape (n,)."""
        u = np.array(u, dtype=float)
        if self._torque is None:  # at rest under the first command (see the module doc)
            self._torque = u.copy()
            self._line.extend(u.copy() for _ in range(self.actuator.delay_periods))
        self._line.append(u)
        self._input = self._line.popleft()

    @property
    def torque(self) -> np.ndarray:
        """Torque at the drive's output now [N·m], shape (n,)."""
        return np.zeros(self._n) if self._torque is None else self._torque.copy()

    def apply(self, durations: Sequence[float] | np.ndarray) -> list[np.ndarray]:
        """Advance over consecutive sub-intervals [s]; the mean torque over each [N·m], shape (n,)."""
        c = self._input
        tc = self.actuator.time_constant
        if tc == 0.0:
            self._torque = c.copy()
            return [c.copy() for _ in durations]
        torque = self._torque
        if torque is None:
            raise T3KRError("DriveState.apply before any command: call command(u) first")
        means = []
        for h in durations:
            decay = math.exp(-h / tc)
            gap = torque - c
            means.append(c + gap * (tc / h) * (1.0 - decay) if h > 0 else torque.copy())
            torque = self._torque = c + gap * decay
        return means
