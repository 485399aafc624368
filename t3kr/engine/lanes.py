"""Plants in lanes: B runs of one robot advanced together, one lane per run.

A lockstep simulator steps many runs at once, each in its own lane with its own plant
parameters. `PlantLanes` is what it needs of such a batch: the members of `Plant` with a
leading lane axis, a per-lane report of the lanes that failed instead of an exception, and
`keep` to drop the lanes that stopped. The T3KR has a vectorised batch in closed form
(`t3kr.model.lanes.T3KRLanes`); any other plant runs in lanes through `PerLanePlants`,
one ordinary plant per lane (correct, at the single plant's cost).

Shapes: B = `n_lanes`, n = `n_actuators`; the units are those of `Plant`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from t3kr.engine.protocol import AcceptsWrench, Plant
from t3kr.errors import DivergenceError, ParameterError


@runtime_checkable
class PlantLanes(Protocol):
    """B plants of one robot advanced together (the lane axis first in every array).

    Attributes:
        n_actuators: n, actuated joints per lane.
        step_size: the integration step [s] of every lane.
    """

    n_actuators: int
    step_size: float

    @property
    def n_lanes(self) -> int:
        """B, the number of lanes (`keep` changes it)."""
        ...

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Place lane b at actuated positions q[b] with rates qd[b] (zero if None), shapes (B, n)."""
        ...

    def advance(self, tau: np.ndarray, duration: float) -> dict[int, str]:
        """Integrate every lane for `duration` [s] under its torques τ[b], shape (B, n), held.

        Returns:
            {lane: reason} for the lanes whose state left the valid set; such a lane keeps
            the state it had before its failing step (empty if every lane is fine).
        """
        ...

    @property
    def q(self) -> np.ndarray:
        """Actuated positions, shape (B, n)."""
        ...

    @property
    def qd(self) -> np.ndarray:
        """Actuated rates, shape (B, n)."""
        ...

    @property
    def pose(self) -> np.ndarray:
        """End-frame poses [x, y, z, ψ], shape (B, 4)."""
        ...

    @property
    def pose_rate(self) -> np.ndarray:
        """End-frame pose rates, shape (B, 4)."""
        ...

    @property
    def payload_mass(self) -> np.ndarray:
        """Payload of each lane [kg], shape (B,)."""
        ...

    def set_payload(self, mass: np.ndarray | float) -> None:
        """Set each lane's payload [kg], shape (B,) or one value for all; the state is continuous."""
        ...

    def set_plate_wrench(self, wrench: np.ndarray) -> None:
        """Hold a wrench on each lane's end frame, shape (B, 4), until changed."""
        ...

    def keep(self, lanes: np.ndarray) -> None:
        """Keep only the lanes at these indices, in this order (B becomes len(lanes))."""
        ...


class PerLanePlants:
    """Any plants in lanes: one ordinary `Plant` per lane, advanced one after the other.

    Args:
        plants: the lanes' plants (fresh, one per lane, all with n actuators).

    Raises:
        ParameterError: no plant, or plants of different numbers of actuators.
    """

    def __init__(self, plants: Sequence[Plant]) -> None:
        self._plants = list(plants)
        if not self._plants:
            raise ParameterError("PerLanePlants needs at least one plant")
        sizes = {plant.n_actuators for plant in self._plants}
        if len(sizes) != 1:
            raise ParameterError(f"PerLanePlants: the plants have {sorted(sizes)} actuators; one batch has one robot")
        self.n_actuators = sizes.pop()
        self.step_size = float(self._plants[0].step_size)

    @property
    def n_lanes(self) -> int:
        """B."""
        return len(self._plants)

    @property
    def plants(self) -> list[Plant]:
        """The lanes' plants, in lane order."""
        return list(self._plants)

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Reset every lane's plant (see `PlantLanes.reset`)."""
        q = np.asarray(q, dtype=float)
        rates = np.zeros_like(q) if qd is None else np.asarray(qd, dtype=float)
        if q.shape != (self.n_lanes, self.n_actuators) or rates.shape != q.shape:
            raise ParameterError(
                f"PerLanePlants.reset: q and qd must have shape ({self.n_lanes}, {self.n_actuators}), "
                f"got {q.shape} and {rates.shape}"
            )
        for plant, position, rate in zip(self._plants, q, rates, strict=True):
            plant.reset(position, rate)

    def advance(self, tau: np.ndarray, duration: float) -> dict[int, str]:
        """Advance every lane's plant in turn (see `PlantLanes.advance`)."""
        failed: dict[int, str] = {}
        for lane, (plant, torque) in enumerate(zip(self._plants, tau, strict=True)):
            try:
                plant.advance(torque, duration)
            except DivergenceError as error:
                failed[lane] = error.reason
        return failed

    @property
    def q(self) -> np.ndarray:
        """Actuated positions, shape (B, n)."""
        return np.array([plant.q for plant in self._plants])

    @property
    def qd(self) -> np.ndarray:
        """Actuated rates, shape (B, n)."""
        return np.array([plant.qd for plant in self._plants])

    @property
    def pose(self) -> np.ndarray:
        """End-frame poses, shape (B, 4)."""
        return np.array([plant.pose for plant in self._plants])

    @property
    def pose_rate(self) -> np.ndarray:
        """End-frame pose rates, shape (B, 4)."""
        return np.array([plant.pose_rate for plant in self._plants])

    @property
    def payload_mass(self) -> np.ndarray:
        """Payloads [kg], shape (B,)."""
        return np.array([plant.payload_mass for plant in self._plants])

    def set_payload(self, mass: np.ndarray | float) -> None:
        """Set each lane's payload (see `PlantLanes.set_payload`)."""
        masses = np.broadcast_to(np.asarray(mass, dtype=float), (self.n_lanes,))
        for plant, value in zip(self._plants, masses, strict=True):
            plant.set_payload(float(value))

    def set_plate_wrench(self, wrench: np.ndarray) -> None:
        """Hold a wrench on each lane's end frame (every plant must accept one).

        Raises:
            ParameterError: a plant that takes no wrench.
        """
        for plant, value in zip(self._plants, np.asarray(wrench, dtype=float), strict=True):
            if not isinstance(plant, AcceptsWrench):
                raise ParameterError(f"a plant of type {type(plant).__name__} takes no wrench (set_plate_wrench)")
            plant.set_plate_wrench(value)

    def keep(self, lanes: np.ndarray) -> None:
        """Keep only the lanes at these indices, in this order."""
        self._plants = [self._plants[int(lane)] for lane in lanes]
