"""Closed-loop simulation: a controller, a sensor and the ground-truth plant.

Per control period k (period dt): the sensor reads the plant's joint angles with white
noise, the measured velocity is the backward difference of the measured angles (the same
for every controller), the controller computes a torque, optional saturation clips it,
and the plant integrates with the torque held for one period. Payload changes (grasp,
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
    """Joint encoders with white noise.

    Attributes:
        noise_std: standard deviation of the noise on each measured angle [rad], >= 0.
    """

    noise_std: float = DEFAULT_NOISE_STD

    def __post_init__(self) -> None:
        if not (_is_real(self.noise_std) and math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ParameterError(f"Sensor.noise_std must be >= 0 rad, got {self.noise_std!r}")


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
    dt = reference.dt
    n_samples, n = reference.q.shape
    duration = float(reference.t[-1])
    cartesian_reference = _checked_cartesian(cartesian_reference, n_samples)
    schedule = sorted(_checked_event(event, duration) for event in payload_schedule)
    releases = sorted(_checked_time(t, duration, "release_times") for t in release_times)
    change_times = sorted({t for t, _ in schedule} | set(releases))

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

    def next_change() -> float:
        pending = [t for t, _ in schedule[schedule_index : schedule_index + 1]]
        return min(releases[release_index : release_index + 1] + pending, default=math.inf)

    apply_changes_at(0.0)
    # Periods with a payload change or a release inside: their split points, found once.
    splits: dict[int, list[float]] = {}
    for instant in change_times:
        for k in range(math.floor(instant / dt) - 1, math.floor(instant / dt) + 2):
            if 0 <= k < n_samples - 1 and k * dt < instant < (k + 1) * dt - 1e-12:
                splits.setdefault(k, []).append(instant)
    upcoming = next_change()
    q_reference = reference.q
    previous_measurement = q_reference[0] + noise[0]
    step = controller.step
    shape = (n,)
    for k in range(n_samples):
        q_now, qd_now = plant.q, plant.qd
        q_true[k], qd_true[k] = q_now, qd_now
        pose[k], pose_rate[k] = plant.pose, plant.pose_rate
        payload[k] = plant.payload_mass
        measured = q_now + noise[k]
        q_meas[k] = measured
        measured_rate = (measured - previous_measurement) / dt
        previous_measurement = measured
        tau = step(k, measured, measured_rate)
        if type(tau) is not np.ndarray or tau.shape != shape or tau.dtype.kind != "f":  # named if wrong
            tau = _checked_torque(controller, tau, n)
        if limit is not None:
            tau = np.clip(tau, -limit, limit)
        torque[k] = tau
        error = q_reference[k] - q_now
        # One dot product checks that τ is finite (NaN/inf propagate; a finite |τ|² does not).
        if not (math.isfinite(tau @ tau) and error.max() < MAX_TRACKING_ERROR and error.min() > -MAX_TRACKING_ERROR):
            time = k * dt
            raise _diverged(
                f"{getattr(controller, 'name', 'controller')} diverged at t = {time:.4f} s: "
                f"q = {np.array2string(q_now, precision=5)} rad, q̇ = {np.array2string(qd_now, precision=3)} rad/s, "
                f"τ = {np.array2string(tau, precision=2)} N·m, max |e| = {np.abs(error).max():.3g} rad",
                time,
                record(k),
            )
        if k == n_samples - 1:
            break
        # Integrate to the next sample, stopping at payload changes and releases inside it.
        start, end = k * dt, (k + 1) * dt
        for instant in (*splits[k], end) if k in splits else (end,):
            try:
                plant.advance(tau, instant - start)
            except DivergenceError as error:
                name = getattr(controller, "name", "controller")
                raise _diverged(f"{name} diverged at t = {start:.4f} s: {error}", start, record(k + 1)) from error
            if upcoming <= instant + 1e-12:
                apply_changes_at(instant)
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
