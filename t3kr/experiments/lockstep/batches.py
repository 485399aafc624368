"""`run_lanes`: many prepared runs, grouped into lockstep batches, each run's outcome in order.

Runs go into one batch when they can share it (`simulate_lanes`: the same reference and
event instants, drive kind, encoder resolution, saturation on or off, estimator input, the
same controller class and the same kind of plant); each batch is cut into chunks of at
most `max_lanes` lanes. The T3KR's plants run in `T3KRLanes` (its exact dynamics in closed
form, vectorised over lanes); any other plant in `PerLanePlants`; the built-in controllers
step all their lanes in one call, any other controller lane by lane (`stack_controllers`).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from typing import Any, Protocol

import numpy as np

from t3kr.control import Controller, stack_controllers
from t3kr.engine import DescribedRobot, Plant, ShowsItsRobot
from t3kr.engine.lanes import PerLanePlants, PlantLanes
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.disturbance import Disturbance
from t3kr.experiments.lockstep.simulate import Outcome, simulate_lanes
from t3kr.experiments.simulation import Saturation, Sensor
from t3kr.model.shared_builds import array_digest

MAX_LANES = 256
"""Lanes per batch by default: past a few hundred the lane cost no longer falls, and memory grows."""


class PreparedRun(Protocol):
    """What the lanes read of a prepared run (`t3kr.experiments.task.PreparedRun` is one).

    Its `task` gives the reference, the Cartesian reference, the events and the conditions.
    """

    @property
    def task(self) -> Any:
        """The task: reference, Cartesian reference, events, conditions."""
        ...

    @property
    def plant(self) -> Plant:
        """A fresh plant."""
        ...

    @property
    def controller(self) -> Controller:
        """A fresh controller."""
        ...

    @property
    def sensor(self) -> Sensor:
        """The encoders."""
        ...

    @property
    def rng(self) -> np.random.Generator:
        """The noise's generator, seeded."""
        ...

    @property
    def saturation(self) -> Saturation | None:
        """The torque limit, or None."""
        ...

    @property
    def actuator(self) -> Actuator:
        """The drive."""
        ...

    @property
    def disturbances(self) -> tuple[Disturbance, ...]:
        """The wrenches on the end frame."""
        ...

    @property
    def metadata(self) -> dict[str, Any]:
        """Stored with the run."""
        ...


def plant_lanes(plants: Sequence[Plant]) -> PlantLanes:
    """The lanes of these plants: `T3KRLanes` for T3KR plants, else `PerLanePlants`."""
    from t3kr.model.lanes import T3KRLanes
    from t3kr.model.plant import T3KRPlant

    if all(type(plant) is T3KRPlant for plant in plants):
        return T3KRLanes.from_plants(plants)  # type: ignore[arg-type]  # all T3KRPlant, checked above
    return PerLanePlants(plants)


def _plant_kind(plant: Plant) -> Hashable:
    from t3kr.model.plant import T3KRPlant

    if type(plant) is T3KRPlant:
        return ("t3kr", plant.params.geometry, plant.step_size)
    return ("per-lane", type(plant), plant.n_actuators)


def batch_key(run: PreparedRun, digests: dict[int, Hashable]) -> Hashable:
    """What runs must share to go into one batch (see the module doc)."""
    task = run.task
    reference = task.reference
    if id(task) not in digests:
        cartesian = task.cartesian_reference
        digests[id(task)] = (
            array_digest(reference.t, reference.q, reference.qd, reference.qdd),
            None if cartesian is None else array_digest(cartesian),
        )
    return (
        digests[id(task)],
        tuple(time for time, _ in task.payload_schedule),
        task.release_times,
        tuple(sorted((d.start, d.end) for d in run.disturbances)),
        run.actuator.delay_periods,
        run.actuator.bandwidth_hz is not None,
        run.sensor.quantum,
        run.saturation is None,
        task.conditions.estimator_input,
        type(run.controller),
        _plant_kind(run.plant),
    )


def _robot_metadata(plant: Plant) -> dict[str, Any]:
    robot = plant.robot if isinstance(plant, ShowsItsRobot) else None
    return robot.metadata() if isinstance(robot, DescribedRobot) else {}


def run_batch(runs: Sequence[PreparedRun]) -> list[Outcome]:
    """Run prepared runs that share a batch (one `batch_key`) in lockstep.

    Raises:
        ParameterError: runs that cannot share a batch.
    """
    task = runs[0].task
    return simulate_lanes(
        plant_lanes([run.plant for run in runs]),
        stack_controllers([run.controller for run in runs]),
        task.reference,
        sensors=[run.sensor for run in runs],
        rngs=[run.rng for run in runs],
        payload_schedules=[run.task.payload_schedule for run in runs],
        saturations=[run.saturation for run in runs],
        actuators=[run.actuator for run in runs],
        disturbances=[run.disturbances for run in runs],
        metadata=[{**_robot_metadata(run.plant), **run.metadata} for run in runs],
        cartesian_reference=task.cartesian_reference,
        release_times=task.release_times,
        estimator_input=task.conditions.estimator_input,
    )


def run_lanes(runs: Sequence[PreparedRun], max_lanes: int = MAX_LANES) -> list[Outcome]:
    """Every prepared run's outcome (its `Run`, or its `DivergenceError`), in the order given.

    Equal to `[run.simulate() for run in runs]` (with each divergence returned, not raised),
    to integration round-off: 1e-9 rad on the T3KR's joint trajectories.

    Args:
        runs: prepared runs (`Task.prepare`), of any tasks.
        max_lanes: the largest batch.
    """
    digests: dict[int, Hashable] = {}
    groups: dict[Hashable, list[int]] = {}
    for index, run in enumerate(runs):
        groups.setdefault(batch_key(run, digests), []).append(index)
    outcomes: list[Outcome | None] = [None] * len(runs)
    for indices in groups.values():
        for start in range(0, len(indices), max_lanes):
            chunk = indices[start : start + max_lanes]
            for index, outcome in zip(chunk, run_batch([runs[i] for i in chunk]), strict=True):
                outcomes[index] = outcome
    return [outcome for outcome in outcomes if outcome is not None]
