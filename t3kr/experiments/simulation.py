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

import numpy as np

from t3kr.control import Controller, JointReference
from t3kr.errors import DivergenceError, ParameterError
from t3kr.experiments.run import Run

DEFAULT_NOISE_STD = 1e-6
"""Default standard deviation of the joint-angle measurement noise [rad] [ours]: the
quantisation noise of a 22-bit absolute encoder (2π/2²² / √12 ≈ 4.3e-7 rad) with margin."""

MAX_TRACKING_ERROR = 0.5
"""A joint error above this [rad] stops the run as diverged."""


@dataclass(frozen=True)
class Sensor:
    """Joint encoders with white noise.

    Attributes:
        noise_std: standard deviation of the noise on each measured angle [rad], >= 0.
    """

    noise_std: float = DEFAULT_NOISE_STD

    def __post_init__(self) -> None:
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ParameterError(f"Sensor.noise_std must be >= 0 rad, got {self.noise_std!r}")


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
    plant,
    controller: Controller,
    reference: JointReference,
    *,
    sensor: Sensor | None = None,
    rng: np.random.Generator | None = None,
    payload_schedule: Sequence[tuple[float, float]] = (),
    saturation: Saturation | None = None,
    cartesian_reference: np.ndarray | None = None,
    release_times: Sequence[float] = (),
    metadata: dict | None = None,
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
    dt = reference.dt
    n_samples, n = reference.q.shape
    schedule = sorted((float(t), float(m)) for t, m in payload_schedule)
    releases = sorted(float(t) for t in release_times)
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
        if limit is not None:
            tau = np.clip(tau, -limit, limit)
        torque[k] = tau
        error = q_reference[k] - q_now
        # One dot product checks that τ is finite (NaN/inf propagate; a finite |τ|² does not).
        if not (math.isfinite(tau @ tau) and error.max() < MAX_TRACKING_ERROR and error.min() > -MAX_TRACKING_ERROR):
            time = k * dt
            raise DivergenceError(
                f"{getattr(controller, 'name', 'controller')} diverged at t = {time:.4f} s: "
                f"q = {np.array2string(q_now, precision=5)} rad, q̇ = {np.array2string(qd_now, precision=3)} rad/s, "
                f"τ = {np.array2string(tau, precision=2)} N·m, max |e| = {np.abs(error).max():.3g} rad"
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
                raise DivergenceError(f"{name} diverged at t = {start:.4f} s: {error}") from error
            if upcoming <= instant + 1e-12:
                apply_changes_at(instant)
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
