"""The thrown objects of a run: picked, carried at the TCP, released, flying, landed."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from t3kr.errors import ParameterError
from t3kr.experiments.run import Run
from t3kr.trajectory.ballistics import ballistic_position, landing_point


@dataclass(frozen=True)
class Flight:
    """One thrown object: picked, carried at the TCP, released, flying, landed.

    Attributes:
        index: object number, from 0.
        mass: its mass [kg] (metadata "masses"; 0.1 if absent).
        pick_time: when the payload carrying it rose [s] (the previous release if the run has no payload).
        release_time: release instant [s].
        release_position: TCP position at release [m], shape (3,).
        release_velocity: TCP velocity at release [m/s], shape (3,).
        landing_time: when it reaches the target's height [s] (release + 1 s if it never does).
        landing_position: where [m], shape (3,).
    """

    index: int
    mass: float
    pick_time: float
    release_time: float
    release_position: np.ndarray
    release_velocity: np.ndarray
    landing_time: float
    landing_position: np.ndarray = field(repr=False)

    def path(self, samples: int) -> np.ndarray:
        """Points of the flight from release to landing [m], shape (samples, 3)."""
        s = np.linspace(0.0, self.landing_time - self.release_time, samples)
        return ballistic_position(self.release_position, self.release_velocity, s)


def _pick_time(run: Run, release_time: float, previous: float) -> float:
    """When the object released at `release_time` was picked: where the payload last rose."""
    payload = run.payload
    if payload.shape == run.t.shape:
        before = np.flatnonzero((run.t[1:] <= release_time + 1e-12) & (payload[:-1] <= 0.0) & (payload[1:] > 0.0))
        if before.size:
            return float(run.t[before[-1] + 1])
    return previous


def flights(run: Run) -> list[Flight]:
    """The run's thrown objects, from its true release states (non-finite ones are left out).

    A run without a target (metadata "target": where the objects land) has none.
    """
    if "target" not in run.metadata:
        return []
    target_z = float(np.asarray(run.metadata["target"], dtype=float)[2])
    masses = list(run.metadata.get("masses", []))
    result = []
    previous = float(run.t[0])
    for k, (release_time, state) in enumerate(zip(run.release_times, run.release_states, strict=True)):
        release_time = float(release_time)
        if not np.all(np.isfinite(state[:7])):
            continue
        position, velocity = state[:3].copy(), state[4:7].copy()
        try:
            flight_time, landing = landing_point(position, velocity, target_z)
        except ParameterError:  # never reaches the target height: fly one second
            flight_time = 1.0
            landing = ballistic_position(position, velocity, flight_time)
        mass = float(masses[k]) if k < len(masses) else 0.1
        result.append(
            Flight(
                k,
                mass,
                _pick_time(run, release_time, previous),
                release_time,
                position,
                velocity,
                release_time + float(flight_time),
                landing,
            )
        )
        previous = release_time
    return result


def object_positions(run: Run, flight: Flight, times: np.ndarray) -> np.ndarray:
    """Where a thrown object is drawn at `times` [s], shape (M,) → (M, 3) [m].

    At its pick point (the TCP at the pick time) before the pick, at the TCP until the
    release, on its ballistic path until it reaches the target height, then there.
    """
    tcp = np.column_stack([np.interp(times, run.t, run.X[:, i]) for i in range(3)])
    pick = np.array([np.interp(flight.pick_time, run.t, run.X[:, i]) for i in range(3)])
    positions = tcp.copy()
    positions[times < flight.pick_time] = pick
    flying = (times >= flight.release_time) & (times <= flight.landing_time)
    positions[flying] = ballistic_position(
        flight.release_position, flight.release_velocity, times[flying] - flight.release_time
    )
    positions[times > flight.landing_time] = flight.landing_position
    return positions
