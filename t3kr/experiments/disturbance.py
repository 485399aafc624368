"""External disturbances on the plate: the paper's D(t) (eq. 9) as a wrench over a time window."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from t3kr.errors import ParameterError


@dataclass(frozen=True)
class Disturbance:
    """A constant wrench on the traveling plate, at the TCP, from `start` for `duration`.

    Attributes:
        start: time it begins [s], >= 0.
        duration: how long it lasts [s], > 0.
        force: (F_x, F_y, F_z) in the base frame [N].
        torque_z: torque about the vertical axis [N·m].
    """

    start: float
    duration: float
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    torque_z: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.start) and self.start >= 0):
            raise ParameterError(f"Disturbance.start must be >= 0 s, got {self.start!r}")
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise ParameterError(f"Disturbance.duration must be > 0 s, got {self.duration!r}")
        force = tuple(float(f) for f in self.force)
        if len(force) != 3 or not all(math.isfinite(f) for f in force):
            raise ParameterError(f"Disturbance.force must be 3 finite values [N], got {self.force!r}")
        if not math.isfinite(self.torque_z):
            raise ParameterError(f"Disturbance.torque_z must be finite [N·m], got {self.torque_z!r}")
        object.__setattr__(self, "force", force)

    @property
    def end(self) -> float:
        """Time it ends [s]."""
        return self.start + self.duration

    @property
    def wrench(self) -> np.ndarray:
        """(F_x, F_y, F_z, τ_z) [N, N, N, N·m], shape (4,)."""
        return np.array([*self.force, self.torque_z])


def wrench_at(disturbances: Sequence[Disturbance], time: float) -> np.ndarray:
    """Sum of the wrenches active on [time, next change), shape (4,) [N, N, N, N·m]."""
    total = np.zeros(4)
    for disturbance in disturbances:
        if disturbance.start <= time + 1e-12 < disturbance.end:
            total += disturbance.wrench
    return total
