"""`simulate`: the closed loop, one control period at a time, through its named stages.

Per period k: the recorder takes the plant's true state; the sensor reads the angles; the
controller computes a torque (checked, saturated, and the run stopped if it diverged); the
drive turns it into the torque the plant receives, which the controller is told if it
asks (`observe_applied`); the plant is integrated to the next sample, split at the
changes of the event schedule.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from t3kr.control import Controller, JointReference
from t3kr.engine import Plant
from t3kr.errors import ParameterError
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.disturbance import Disturbance
from t3kr.experiments.run import Run
from t3kr.experiments.simulation.control_stage import ControllerStage, Saturation
from t3kr.experiments.simulation.drive import drive_stage, sub_steps
from t3kr.experiments.simulation.plant_stage import PlantStage
from t3kr.experiments.simulation.recorder import Recorder
from t3kr.experiments.simulation.schedule import EventSchedule
from t3kr.experiments.simulation.sensor import Sensor, SensorStage


def simulate(
    plant: Plant,
    controller: Controller,
    reference: JointReference,
    *,
    sensor: Sensor | None = None,
    rng: np.random.Generator | None = None,
    payload_schedule: Sequence[tuple[float, float]] = (),
    saturation: Saturation | None = None,
    cartesian_reference: np.ndarray | None = None,
    release_times: Sequence[float] | np.ndarray = (),
    metadata: dict[str, Any] | None = None,
    actuator: Actuator | None = None,
    disturbances: Sequence[Disturbance] = (),
    estimator_input: str = "applied",
) -> Run:
    """Run `controller` on `plant` along `reference` and record everything.

    Args:
        plant: the plant (`t3kr.engine.Plant`; an `AcceptsWrench` one for disturbances).
        controller: the controller; `reset(reference)` is called here.
        reference: the joint reference at the control period (its `dt`), N samples of n joints.
        sensor: measurement noise (the default noise level if None).
        rng: random generator of the noise (seeded by the caller for repeatable runs);
            `numpy.random.default_rng(0)` if None.
        payload_schedule: (time [s], payload mass [kg]) changes, in time order.
        saturation: torque limit, or None for no saturation.
        cartesian_reference: X_d, shape (N, 4), stored for Cartesian indices.
        release_times: times [s] at which the plant's TCP state is recorded (throws).
        metadata: scenario, controller and conditions, stored with the run.
        actuator: delay and current-loop lag of the drive (ideal if None).
        disturbances: wrenches on the plate over time windows.
        estimator_input: "applied" tells the controller (`observe_applied(tau)`, if it has
            it) the mean torque the plant received over each period; "commanded" does not,
            so a model-free controller subtracts its own unclipped, undelayed command.
            The run records the applied torque in `tau` either way.

    Raises:
        ParameterError: an argument of the wrong type or range (the message names it).
        DivergenceError: the torque or the state became non-finite, or a joint error
            exceeded `MAX_TRACKING_ERROR`; it carries the time, the state and the run so far.
    """
    sensor, rng, actuator = _checked_options(sensor, rng, saturation, estimator_input, actuator)
    dt, (n_samples, n) = reference.dt, reference.q.shape
    cartesian_reference = _checked_cartesian(cartesian_reference, n_samples)
    schedule = EventSchedule(
        plant, payload_schedule, release_times, disturbances, reference.t, dt, sub_steps(actuator, plant, dt)
    )
    recorder = Recorder(plant, reference, cartesian_reference, schedule.releases, schedule.release_states, metadata)
    plant.reset(reference.q[0], reference.qd[0])
    controller.reset(reference)
    readings = SensorStage(sensor, rng, reference.q[0], n_samples, dt, recorder.q_meas)
    schedule.apply(0.0)
    control = ControllerStage(controller, reference, saturation, estimator_input == "applied", recorder)
    drive = drive_stage(actuator, n, schedule.periods, dt, recorder.tau)
    integrate = PlantStage(plant, schedule, dt, control.name, recorder)
    sample, read, command, apply, advance, observe = (
        recorder.sample, readings.read, control.command, drive.apply, integrate.advance, control.observe
    )  # fmt: skip
    last = n_samples - 1
    for k in range(n_samples):
        q = sample(k)
        measured, rate = read(k, q)
        tau, means = apply(k, command(k, measured, rate, q))
        if observe is not None:
            observe(tau)
        if k < last:
            advance(k, tau, means)
    return recorder.run(n_samples)  # n_samples >= 2: JointReference requires it


def _checked_options(
    sensor: object, rng: object, saturation: object, estimator_input: str, actuator: Actuator | None
) -> tuple[Sensor, np.random.Generator, Actuator]:
    sensor = sensor or Sensor()
    rng = np.random.default_rng(0) if rng is None else rng
    if not isinstance(sensor, Sensor):
        raise ParameterError(f"simulate: sensor must be a Sensor, got {type(sensor).__name__}")
    if saturation is not None and not isinstance(saturation, Saturation):
        raise ParameterError(f"simulate: saturation must be a Saturation or None, got {type(saturation).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise ParameterError(f"simulate: rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if estimator_input not in ("applied", "commanded"):
        raise ParameterError(f"estimator_input must be 'applied' or 'commanded', got {estimator_input!r}")
    return sensor, rng, actuator or Actuator()


def _checked_cartesian(cartesian_reference: np.ndarray | None, n_samples: int) -> np.ndarray | None:
    if cartesian_reference is None:
        return None
    array = np.asarray(cartesian_reference, dtype=float)
    if array.shape != (n_samples, 4):
        raise ParameterError(
            f"simulate: cartesian_reference has shape {array.shape}, expected ({n_samples}, 4) "
            "(one pose [x, y, z, ψ] per reference sample)"
        )
    if not np.all(np.isfinite(array)):
        raise ParameterError("simulate: cartesian_reference must be finite")
    return array
