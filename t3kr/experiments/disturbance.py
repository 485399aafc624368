"""External disturbances on the plate: the paper's D(t) (eq. 9) as a wrench over a time window."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from t3kr import checks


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
        checks.nonnegative("Disturbance.start", self.start, "s")
        checks.positive("Disturbance.duration", self.duration, "s")
        force = tuple(float(f) for f in checks.vector("Disturbance.force", self.force, 3, unit="N"))
        checks.real("Disturbance.torque_z", self.torque_z, unit="N·m")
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
