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
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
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
        if not (math.isfinite(self.limit) and self.limit > 0):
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
    if estimator_input not in ("applied", "commanded"):
        raise ParameterError(f"estimator_input must be 'applied' or 'commanded', got {estimator_input!r}")
    dt = reference.dt
    n_samples, n = reference.q.shape
    schedule = sorted((float(t), float(m)) for t, m in payload_schedule)
    releases = sorted(float(t) for t in release_times)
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
        if limit is not None:
            command = np.clip(command, -limit, limit)
        error = q_reference[k] - q_now
        # One dot product checks that τ is finite (NaN/inf propagate; a finite |τ|² does not).
        if not (
            math.isfinite(command @ command)
            and error.max() < MAX_TRACKING_ERROR
            and error.min() > -MAX_TRACKING_ERROR
        ):
            time = k * dt
            raise DivergenceError(
                f"{getattr(controller, 'name', 'controller')} diverged at t = {time:.4f} s: "
                f"q = {np.array2string(q_now, precision=5)} rad, q̇ = {np.array2string(qd_now, precision=3)} rad/s, "
                f"τ = {np.array2string(command, precision=2)} N·m, max |e| = {np.abs(error).max():.3g} rad"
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
                raise DivergenceError(f"{name} diverged at t = {start:.4f} s: {error}") from error
            if upcoming <= instant + 1e-12:
                apply_changes_at(instant)
                time_done = instant
                upcoming = next_change()
            start = instant
    return Run(
        t=reference.t.copy(),
        q_d=np.asarray(reference.q).copy(),
        qd_d=np.asarray(reference.qd).copy(),
        qdd_d=np.asarray(reference.qdd).copy(),
        q=q_true,
        qd=qd_true,
        q_meas=q_meas,
        tau=torque,
        X_d=np.full((n_samples, 4), np.nan) if cartesian_reference is None else np.asarray(cartesian_reference).copy(),
        X=pose,
        Xd=pose_rate,
        payload=payload,
        release_times=np.asarray(releases),
        release_states=release_states,
        metadata=dict(metadata or {}),
    )
