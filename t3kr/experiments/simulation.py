"""Closed-loop simulation: a controller, a sensor and the ground-truth plant.

Per control period k (period dt): the sensor reads the plant's joint angles with white
noise (and quantises them if it has a resolution), the measured velocity is the backward
difference of the measured angles (the same for every controller), the controller computes
a torque, optional saturation clips it, the drive (`Actuator`: delay, current-loop lag)
turns it into the torque the plant receives, and the plant integrates. The controller is
told the torque the plant received over the period (its mean), if it asks for it
(`observe_applied`): the ultra-local estimator then subtracts the input actually applied,
after saturation, delay and lag. External disturbances set a wrench on the plate over
their windows. Payload changes (grasp,
release) happen at their exact times inside a period: the plant's integration is split
there. A run that leaves the valid state stops with a `DivergenceError` giving the time
and the state.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from t3kr.control import Controller, JointReference
from t3kr.errors import DivergenceError, ParameterError
from t3kr.experiments.actuator import Actuator, DriveState
from t3kr.experiments.disturbance import Disturbance, wrench_at
from t3kr.experiments.run import Run

DEFAULT_NOISE_STD = 1e-6
"""Default standard deviation of the joint-angle measurement noise [rad] [ours]: the
quantisation noise of a 22-bit absolute encoder (2π/2²² / √12 ≈ 4.3e-7 rad) with margin."""

MAX_TRACKING_ERROR = 0.5
"""A joint error above this [rad] stops the run as diverged."""


def _is_real(value: object) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


@dataclass(frozen=True)
class Sensor:
    """Joint encoders with white noise and an optional resolution.

    Attributes:
        noise_std: standard deviation of the noise on each measured angle [rad], >= 0.
        quantum: resolution of the measured angle at the joint [rad], >= 0 (0: none); the
            reading is rounded to the nearest multiple, after the noise. An encoder of b bits
            per motor turn behind an N:1 reducer has quantum 2π/(2^b N).
    """

    noise_std: float = DEFAULT_NOISE_STD
    quantum: float = 0.0

    def __post_init__(self) -> None:
        if not (_is_real(self.noise_std) and math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ParameterError(f"Sensor.noise_std must be >= 0 rad, got {self.noise_std!r}")
        if not (math.isfinite(self.quantum) and self.quantum >= 0):
            raise ParameterError(f"Sensor.quantum must be >= 0 rad, got {self.quantum!r}")

    def quantise(self, angle: np.ndarray) -> np.ndarray:
        """The reading of `angle` [rad]: the nearest multiple of `quantum` (unchanged if 0)."""
        if self.quantum == 0.0:
            return angle
        return self.quantum * np.round(angle / self.quantum)


@dataclass(frozen=True)
class Saturation:
    """Actuator torque limit.

    Attributes:
        limit: largest |τ| at the joint [N·m] (28.9 · gear ratio for the T3KR).
    """

    limit: float

    def __post_init__(self) -> None:
        if not (_is_real(self.limit) and math.isfinite(self.limit) and self.limit > 0):
            raise ParameterError(f"Saturation.limit must be > 0 N·m, got {self.limit!r}")


def simulate(
    plant: Any,  # any object with the T3KRPlant interface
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
        plant: the plant: `reset(q, qd)`, `advance(tau, duration)`, `set_payload(mass)`,
            properties `q`, `qd`, `pose`, `pose_rate` (e.g. `T3KRPlant`).
        controller: the controller; `reset(reference)` is called here.
        reference: the joint reference at the control period (its `dt`).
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
        DivergenceError: the torque or the state became non-finite, or a joint error
            exceeded `MAX_TRACKING_ERROR`; the message gives the time and the state.
    """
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
    dt = reference.dt
    n_samples, n = reference.q.shape
    duration = float(reference.t[-1])
    cartesian_reference = _checked_cartesian(cartesian_reference, n_samples)
    schedule = sorted(_checked_event(event, duration) for event in payload_schedule)
    releases = sorted(_checked_time(t, duration, "release_times") for t in release_times)
    disturbances = tuple(disturbances)
    disturbance_times = {d.start for d in disturbances} | {d.end for d in disturbances}
    change_times = sorted({t for t, _ in schedule} | set(releases) | disturbance_times)
    actuator = actuator or Actuator()
    drive = DriveState(actuator, n)
    sub_steps = max(1, int(np.ceil(dt / getattr(plant, "step_size", dt) - 1e-9))) if actuator.bandwidth_hz else 1
    observe = getattr(controller, "observe_applied", None) if estimator_input == "applied" else None

    q_true = np.empty((n_samples, n))
    qd_true = np.empty((n_samples, n))
    q_meas = np.empty((n_samples, n))
    torque = np.empty((n_samples, n))
    pose = np.empty((n_samples, 4))
    pose_rate = np.empty((n_samples, 4))
    payload = np.empty(n_samples)
    release_states = np.full((len(releases), 8), np.nan)

    plant.reset(reference.q[0], reference.qd[0])
    controller.reset(reference)
    noise = rng.normal(0.0, sensor.noise_std, size=(n_samples, n)) if sensor.noise_std > 0 else np.zeros((n_samples, n))
    limit = saturation.limit if saturation is not None else None
    schedule_index = 0
    release_index = 0

    def apply_changes_at(instant: float) -> None:
        nonlocal schedule_index, release_index
        if disturbances:
            plant.set_plate_wrench(wrench_at(disturbances, instant))
        while release_index < len(releases) and releases[release_index] <= instant + 1e-12:
            release_states[release_index, :4] = plant.pose
            release_states[release_index, 4:] = plant.pose_rate
            release_index += 1
        while schedule_index < len(schedule) and schedule[schedule_index][0] <= instant + 1e-12:
            plant.set_payload(schedule[schedule_index][1])
            schedule_index += 1

    def record(count: int) -> Run | None:
        """The run of the first `count` samples (None below two: no period to replay)."""
        if count < 2:
            return None
        cut = slice(0, count)
        return Run(
            t=reference.t[cut].copy(),
            q_d=np.asarray(reference.q)[cut].copy(),
            qd_d=np.asarray(reference.qd)[cut].copy(),
            qdd_d=np.asarray(reference.qdd)[cut].copy(),
            q=q_true[cut].copy(),
            qd=qd_true[cut].copy(),
            q_meas=q_meas[cut].copy(),
            tau=torque[cut].copy(),
            X_d=np.full((count, 4), np.nan) if cartesian_reference is None else cartesian_reference[cut].copy(),
            X=pose[cut].copy(),
            Xd=pose_rate[cut].copy(),
            payload=payload[cut].copy(),
            release_times=np.asarray(releases),
            release_states=release_states.copy(),
            metadata=dict(metadata or {}),
        )

    pending_changes = list(change_times)

    def next_change() -> float:
        while pending_changes and pending_changes[0] <= time_done + 1e-12:
            pending_changes.pop(0)
        return pending_changes[0] if pending_changes else math.inf

    apply_changes_at(0.0)
    time_done = 0.0
    upcoming = next_change()
    # Periods with a change inside (payload, release, disturbance edge): their split points, found
    # once; with a drive lag, the plant's own steps too (the lagged torque changes within a period).
    splits: dict[int, list[float]] = {}
    for instant in change_times:
        for k in range(math.floor(instant / dt) - 1, math.floor(instant / dt) + 2):
            if 0 <= k < n_samples - 1 and k * dt < instant < (k + 1) * dt - 1e-12:
                splits.setdefault(k, []).append(instant)
    q_reference = reference.q
    quantise = sensor.quantise if sensor.quantum > 0 else None
    previous_measurement = q_reference[0] + noise[0]
    if quantise is not None:
        previous_measurement = quantise(previous_measurement)
    step = controller.step
    shape = (n,)
    ideal_drive = actuator.is_ideal
    for k in range(n_samples):
        q_now, qd_now = plant.q, plant.qd
        q_true[k], qd_true[k] = q_now, qd_now
        pose[k], pose_rate[k] = plant.pose, plant.pose_rate
        payload[k] = plant.payload_mass
        measured = q_now + noise[k]
        if quantise is not None:
            measured = quantise(measured)
        q_meas[k] = measured
        measured_rate = (measured - previous_measurement) / dt
        previous_measurement = measured
        command = step(k, measured, measured_rate)
        if type(command) is not np.ndarray or command.shape != shape or command.dtype.kind != "f":  # named if wrong
            command = _checked_torque(controller, command, n)
        if limit is not None:
            command = np.clip(command, -limit, limit)
        error = q_reference[k] - q_now
        # One dot product checks that τ is finite (NaN/inf propagate; a finite |τ|² does not).
        if not (
            math.isfinite(command @ command) and error.max() < MAX_TRACKING_ERROR and error.min() > -MAX_TRACKING_ERROR
        ):
            time = k * dt
            raise _diverged(
                f"{getattr(controller, 'name', 'controller')} diverged at t = {time:.4f} s: "
                f"q = {np.array2string(q_now, precision=5)} rad, q̇ = {np.array2string(qd_now, precision=3)} rad/s, "
                f"τ = {np.array2string(command, precision=2)} N·m, max |e| = {np.abs(error).max():.3g} rad",
                time,
                record(k),
            )
        start, end = k * dt, (k + 1) * dt
        instants = [*splits[k], end] if k in splits else [end]
        if sub_steps > 1:
            grid = [start + (end - start) * (i + 1) / sub_steps for i in range(sub_steps - 1)]
            instants = sorted(set(instants) | {g for g in grid if all(abs(g - c) > 1e-12 for c in instants)})
        if ideal_drive:
            tau, means = command, None
        else:
            drive.command(command)
            durations = np.diff([start, *instants])
            means = drive.apply(durations)
            tau = means[0] if actuator.bandwidth_hz is None else durations @ np.array(means) / dt
        torque[k] = tau
        if observe is not None:
            observe(tau)
        if k == n_samples - 1:
            break
        # Integrate to the next sample, stopping at the changes inside the period.
        for index, instant in enumerate(instants):
            try:
                plant.advance(tau if means is None else means[index], instant - start)
            except DivergenceError as error:
                name = getattr(controller, "name", "controller")
                raise _diverged(f"{name} diverged at t = {start:.4f} s: {error}", start, record(k + 1)) from error
            if upcoming <= instant + 1e-12:
                apply_changes_at(instant)
                time_done = instant
                upcoming = next_change()
            start = instant
    complete = record(n_samples)
    assert complete is not None  # n_samples >= 2: JointReference requires it
    return complete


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


def _checked_time(value: object, duration: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"simulate: {name} entry {value!r}: expected a time [s]")
    value = float(value)
    if not (math.isfinite(value) and 0.0 <= value <= duration):
        raise ParameterError(f"simulate: {name} entry {value!r} s is outside the reference's [0, {duration:g}] s")
    return value


def _checked_event(event: Any, duration: float) -> tuple[float, float]:
    try:
        instant, mass = event
    except (TypeError, ValueError):
        raise ParameterError(f"simulate: payload_schedule entry {event!r}: expected (time [s], mass [kg])") from None
    instant = _checked_time(instant, duration, "payload_schedule")
    if isinstance(mass, bool) or not isinstance(mass, (int, float, np.integer, np.floating)) or not mass >= 0:
        raise ParameterError(f"simulate: payload_schedule mass {mass!r}: expected a finite mass >= 0 kg")
    if not math.isfinite(mass):
        raise ParameterError(f"simulate: payload_schedule mass {mass!r}: expected a finite mass >= 0 kg")
    return instant, float(mass)


def _checked_torque(controller: Controller, tau: object, n: int) -> np.ndarray:
    name = getattr(controller, "name", type(controller).__name__)
    try:
        array = np.asarray(tau, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            f"controller {name} returned {type(tau).__name__} {tau!r}: expected joint torques, shape ({n},)"
        ) from None
    if array.shape != (n,):
        raise ParameterError(f"controller {name} returned torques of shape {array.shape}: expected ({n},)")
    return array


def _diverged(message: str, time: float, run: Run | None) -> DivergenceError:
    error = DivergenceError(message)
    error.time = time
    if run is not None:
        run.metadata["diverged"] = {"time_s": time, "message": message}
        error.run = run
    return error
