"""`simulate_lanes`: B closed-loop runs advanced together, one lane per run.

The stages and their order are `t3kr.experiments.simulation.simulate`'s, on arrays with a
leading lane axis: per period k the recorder takes every lane's true state, the sensors
read it, the controllers compute their torques in one call (checked, saturated; a lane
whose torque is not finite or whose joint error exceeds `MAX_TRACKING_ERROR` stops), the
drives turn them into the applied torques, the controllers are told them if they ask, and
the plants are integrated to the next sample, split at the shared event instants. A lane
that diverges is recorded as `simulate` would (a `DivergenceError` with its time, state
and run so far) and dropped from the batch; the others go on.

What the lanes of one batch share: the reference, the event instants (payload changes,
releases, disturbance edges; each lane has its own payload masses and wrenches), the
drive's delay and whether it lags, the encoder resolution, whether torques saturate and
the estimator's input. Everything else is the lane's own: the plant's parameters, the
controller (gains, model), the noise seed and level, the saturation limit, the lag.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from t3kr.control import JointReference
from t3kr.engine.lanes import PlantLanes
from t3kr.errors import DivergenceError, ParameterError
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.disturbance import Disturbance, wrench_at
from t3kr.experiments.lockstep.drive import LaneDrive
from t3kr.experiments.run import Run
from t3kr.experiments.simulation.control_stage import MAX_TRACKING_ERROR, Saturation
from t3kr.experiments.simulation.schedule import TIME_TOLERANCE, checked_event, checked_time, period_segments
from t3kr.experiments.simulation.sensor import Sensor

if TYPE_CHECKING:
    from t3kr.control import LaneController

Outcome = Run | DivergenceError
"""What a lane gives: its run, or the divergence that stopped it (carrying the run so far)."""


def simulate_lanes(
    plants: PlantLanes,
    controllers: LaneController,
    reference: JointReference,
    *,
    sensors: Sequence[Sensor],
    rngs: Sequence[np.random.Generator],
    payload_schedules: Sequence[Sequence[tuple[float, float]]],
    saturations: Sequence[Saturation | None],
    actuators: Sequence[Actuator],
    disturbances: Sequence[Sequence[Disturbance]],
    metadata: Sequence[dict[str, Any]],
    cartesian_reference: np.ndarray | None = None,
    release_times: Sequence[float] = (),
    estimator_input: str = "applied",
) -> list[Outcome]:
    """Run B lanes in lockstep; lane b equals `simulate` with the b-th of every per-lane argument.

    Args:
        plants: the lanes' plants (fresh; `reset` is called here).
        controllers: the lanes' controllers (`reset(reference)` is called here).
        reference: the joint reference shared by the lanes, N samples of n joints.
        sensors: each lane's encoders (one resolution for all).
        rngs: each lane's noise generator.
        payload_schedules: each lane's (time [s], mass [kg]) changes, at the same times in every lane.
        saturations: each lane's torque limit, all None or none None.
        actuators: each lane's drive (one delay for all; all lagged or none).
        disturbances: each lane's wrenches on the end frame, over the same windows in every lane.
        metadata: stored with each lane's run.
        cartesian_reference: X_d, shape (N, 4), or None.
        release_times: times [s] at which every lane's end-frame state is recorded.
        estimator_input: "applied" or "commanded", as in `simulate`.

    Returns:
        Each lane's `Run`, or its `DivergenceError`, in lane order.

    Raises:
        ParameterError: per-lane arguments of the wrong length, or lanes that cannot share a
            batch (the message names what differs).
    """
    lanes = plants.n_lanes
    per_lane = {
        "controllers": controllers.n_lanes,
        "sensors": len(sensors),
        "rngs": len(rngs),
        "payload_schedules": len(payload_schedules),
        "saturations": len(saturations),
        "actuators": len(actuators),
        "disturbances": len(disturbances),
        "metadata": len(metadata),
    }
    wrong = {name: size for name, size in per_lane.items() if size != lanes}
    if wrong:
        raise ParameterError(f"simulate_lanes: {lanes} plant lanes, but {wrong} (one entry per lane expected)")
    if estimator_input not in ("applied", "commanded"):
        raise ParameterError(f"estimator_input must be 'applied' or 'commanded', got {estimator_input!r}")
    return _Batch(
        plants, controllers, reference, sensors, rngs, payload_schedules, saturations, actuators, disturbances,
        metadata, cartesian_reference, release_times, estimator_input == "applied",
    ).run()  # fmt: skip


def _shared(name: str, values: Sequence[Any]) -> Any:
    """The one value every lane has, or ParameterError naming what differs."""
    first = values[0]
    for lane, value in enumerate(values):
        if value != first:
            raise ParameterError(f"simulate_lanes: lanes 0 and {lane} differ in {name} ({first!r} != {value!r})")
    return first


class _Batch:
    """The state of one lockstep batch: the stages of `simulate` over B lanes."""

    def __init__(
        self,
        plants: PlantLanes,
        controllers: LaneController,
        reference: JointReference,
        sensors: Sequence[Sensor],
        rngs: Sequence[np.random.Generator],
        payload_schedules: Sequence[Sequence[tuple[float, float]]],
        saturations: Sequence[Saturation | None],
        actuators: Sequence[Actuator],
        disturbances: Sequence[Sequence[Disturbance]],
        metadata: Sequence[dict[str, Any]],
        cartesian_reference: np.ndarray | None,
        release_times: Sequence[float],
        observe: bool,
    ) -> None:
        self.plants, self.controllers, self.reference = plants, controllers, reference
        self.dt = dt = reference.dt
        n_samples, n = reference.q.shape
        lanes = plants.n_lanes
        duration = float(reference.t[-1])
        # Events: shared instants, per-lane values.
        schedules = [sorted(checked_event(event, duration) for event in schedule) for schedule in payload_schedules]
        self.payload_times = _shared("payload change times", [tuple(t for t, _ in s) for s in schedules])
        self.payload_masses = np.array([[m for _, m in s] for s in schedules]).reshape(lanes, -1)
        self.releases = sorted(checked_time(t, duration, "release_times") for t in release_times)
        windows = _shared(
            "disturbance windows", [tuple(sorted((d.start, d.end) for d in lane)) for lane in disturbances]
        )
        self.disturbances = [tuple(lane) for lane in disturbances]
        self.has_wrench = bool(windows)
        edges = {edge for window in windows for edge in window}
        changes = sorted(set(self.payload_times) | set(self.releases) | edges)
        lagged = _shared("drive lag (on or off)", [a.bandwidth_hz is not None for a in actuators])
        sub_steps = max(1, int(np.ceil(dt / plants.step_size - 1e-9))) if lagged else 1
        self.periods = period_segments(changes, dt, n_samples, sub_steps)
        self.plain = [s[0][0] if len(s) == 1 and not s[0][2] else None for s in self.periods]
        self.drive = LaneDrive(actuators, n, self.periods, dt)
        # Sensors: each lane's noise drawn at once, as SensorStage does.
        self.quantum = _shared("encoder resolution", [sensor.quantum for sensor in sensors])
        noise = np.zeros((n_samples, lanes, n))
        for lane, (sensor, rng) in enumerate(zip(sensors, rngs, strict=True)):
            if sensor.noise_std > 0:
                noise[:, lane] = rng.normal(0.0, sensor.noise_std, size=(n_samples, n))
        self.noise = noise
        limits = [None if s is None else s.limit for s in saturations]
        if any(limit is None for limit in limits) and not all(limit is None for limit in limits):
            raise ParameterError("simulate_lanes: saturation must be on in every lane or in none")
        self.limit = None if limits[0] is None else np.array(limits, dtype=float)[:, None]
        self.observe = observe and controllers.observes_applied
        # Records, time-major (N, B, ·).
        self.q, self.qd = np.empty((n_samples, lanes, n)), np.empty((n_samples, lanes, n))
        self.q_meas, self.tau = np.empty((n_samples, lanes, n)), np.empty((n_samples, lanes, n))
        self.pose, self.pose_rate = np.empty((n_samples, lanes, 4)), np.empty((n_samples, lanes, 4))
        self.payload = np.empty((n_samples, lanes))
        self.release_states = np.full((lanes, len(self.releases), 8), np.nan)
        self.cartesian = None if cartesian_reference is None else np.asarray(cartesian_reference, dtype=float)
        if self.cartesian is not None and self.cartesian.shape != (n_samples, 4):
            raise ParameterError(
                f"simulate_lanes: cartesian_reference has shape {self.cartesian.shape}, expected ({n_samples}, 4)"
            )
        self.metadata = list(metadata)
        self.outcomes: list[Outcome | None] = [None] * lanes
        self.live = np.arange(lanes)  # original lane of each dense position
        self.rows: slice | np.ndarray = slice(None)  # where the dense lanes are written in the records
        self.next_payload = self.next_release = 0

    # --- the loop --------------------------------------------------------------------

    def run(self) -> list[Outcome]:
        reference, dt = self.reference, self.dt
        n_samples = reference.q.shape[0]
        q_reference = reference.q
        self.plants.reset(np.broadcast_to(reference.q[0], (self.plants.n_lanes, reference.n)),
                          np.broadcast_to(reference.qd[0], (self.plants.n_lanes, reference.n)))  # fmt: skip
        self.controllers.reset(reference)
        previous = self._reading(np.broadcast_to(reference.q[0], self.noise.shape[1:]), 0)
        self._apply(0.0)
        last = n_samples - 1
        for k in range(n_samples):
            if not self.live.size:
                break
            rows = self.rows
            plants = self.plants
            q = plants.q
            self.q[k, rows], self.qd[k, rows] = q, plants.qd
            self.pose[k, rows], self.pose_rate[k, rows] = plants.pose, plants.pose_rate
            self.payload[k, rows] = plants.payload_mass
            measured = self._reading(q, k)
            self.q_meas[k, rows] = measured
            rate = (measured - previous) / dt
            previous = measured
            command = self.controllers.step(k, measured, rate)
            if type(command) is not np.ndarray or command.shape != q.shape or command.dtype.kind != "f":
                command = self._checked(command, q.shape)
            if self.limit is not None:
                command = np.clip(command, -self.limit, self.limit)
            error = q_reference[k] - q
            bad = ~(
                np.isfinite(np.einsum("bi,bi->b", command, command)) & (np.abs(error).max(axis=1) < MAX_TRACKING_ERROR)
            )
            if bad.any():
                self._stop_at_command(k, bad, q, command, error)
                keep = np.flatnonzero(~bad)
                q, command, previous = q[keep], command[keep], previous[keep]
                self._keep(keep)
                if not self.live.size:
                    break
            tau, means = self.drive.apply(k, command)
            self.tau[k, self.rows] = tau
            if self.observe:
                self.controllers.observe_applied(tau)
            if k < last:
                previous = self._advance(k, tau, means, previous)
        return self._outcomes(n_samples)

    def _reading(self, q: np.ndarray, k: int) -> np.ndarray:
        noise = self.noise[k] if isinstance(self.rows, slice) else self.noise[k, self.live]
        measured = q + noise
        if self.quantum > 0:
            measured = self.quantum * np.round(measured / self.quantum)
        return measured

    def _advance(self, k: int, tau: np.ndarray, means: list[np.ndarray] | None, previous: np.ndarray) -> np.ndarray:
        duration = self.plain[k]
        if duration is not None and means is None:
            failed = self.plants.advance(tau, duration)
            if failed:
                previous = self._stop_in_plant(k, 0, tau, failed, previous)
            return previous
        for index, (duration, instant, due) in enumerate(self.periods[k]):
            torque = tau if means is None else means[index]
            failed = self.plants.advance(torque, duration)
            if failed:
                keep = self._kept(failed)
                previous = self._stop_in_plant(k, index, torque, failed, previous)
                tau = tau[keep]
                means = None if means is None else [mean[keep] for mean in means]
                if not self.live.size:
                    return previous
            if due:
                self._apply(instant)
        return previous

    def _apply(self, instant: float) -> None:
        """The changes due by `instant` [s]: every lane's wrench, the releases, the payloads."""
        plants = self.plants
        if self.has_wrench:
            plants.set_plate_wrench(np.array([wrench_at(self.disturbances[lane], instant) for lane in self.live]))
        while self.next_release < len(self.releases) and self.releases[self.next_release] <= instant + TIME_TOLERANCE:
            self.release_states[self.live, self.next_release, :4] = plants.pose
            self.release_states[self.live, self.next_release, 4:] = plants.pose_rate
            self.next_release += 1
        times = self.payload_times
        while self.next_payload < len(times) and times[self.next_payload] <= instant + TIME_TOLERANCE:
            plants.set_payload(self.payload_masses[self.live, self.next_payload])
            self.next_payload += 1

    # --- lanes that stop -------------------------------------------------------------

    def _kept(self, failed: dict[int, str]) -> np.ndarray:
        return np.array([lane for lane in range(self.live.size) if lane not in failed], dtype=int)

    def _keep(self, keep: np.ndarray) -> None:
        self.live = self.live[keep]
        self.rows = self.live
        if not keep.size:  # every lane stopped: the run ends here, nothing left to keep
            return
        if self.limit is not None:
            self.limit = self.limit[keep]
        self.plants.keep(keep)
        self.controllers.keep(keep)
        self.drive.keep(keep)

    def _stop_at_command(self, k: int, bad: np.ndarray, q: np.ndarray, command: np.ndarray, error: np.ndarray) -> None:
        for position in np.flatnonzero(bad):
            lane = int(self.live[position])
            torque = command[position]
            largest = float(np.abs(error[position]).max())
            why = (
                "non-finite torque"
                if not math.isfinite(torque @ torque)
                else f"joint error {largest:.3g} rad > {MAX_TRACKING_ERROR:g} rad"
            )
            fields = {"time": k * self.dt, "q": q[position], "qd": self.qd[k, lane], "tau": torque, "detail": why}
            self.outcomes[lane] = self._diverged(lane, f"{self.controllers.name} diverged", fields, count=k)

    def _stop_in_plant(
        self, k: int, index: int, tau: np.ndarray, failed: dict[int, str], previous: np.ndarray
    ) -> np.ndarray:
        start = k * self.dt if index == 0 else self.periods[k][index - 1][1]
        q, qd, pose = self.plants.q, self.plants.qd, self.plants.pose
        for position, reason in sorted(failed.items()):
            lane = int(self.live[position])
            detail = reason if reason.startswith("the plant diverged") else f"the plant diverged ({reason})"
            fields = {"time": start, "q": q[position], "qd": qd[position], "tau": tau[position],
                      "pose": pose[position], "detail": detail}  # fmt: skip
            self.outcomes[lane] = self._diverged(lane, f"{self.controllers.name} diverged", fields, count=k + 1)
        keep = self._kept(failed)
        self._keep(keep)
        return previous[keep]

    def _diverged(self, lane: int, reason: str, fields: dict[str, Any], count: int) -> DivergenceError:
        message = DivergenceError.message_of(reason, **fields)
        record = {"time_s": float(fields["time"]), "reason": reason, "message": message}
        run = self._run(lane, count, record) if count >= 2 else None
        return DivergenceError(reason, **fields, run=run)

    def _checked(self, command: object, shape: tuple[int, ...]) -> np.ndarray:
        name = self.controllers.name
        try:
            array = np.asarray(command, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(
                f"controller {name} returned {type(command).__name__}: expected torques {shape}"
            ) from None
        if array.shape != shape:
            raise ParameterError(f"controller {name} returned torques of shape {array.shape}: expected {shape}")
        return array

    # --- the records -------------------------------------------------------------------

    def _run(self, lane: int, count: int, diverged: dict[str, Any] | None = None, records=None) -> Run:
        """Lane `lane`'s run of its first `count` samples, from the records (lane-major ones if given)."""
        cut = slice(0, count)
        reference = self.reference
        metadata = dict(self.metadata[lane])
        if diverged is not None:
            metadata["diverged"] = diverged
        q, qd, q_meas, tau, pose, pose_rate, payload = (
            [array[lane, cut] for array in records]
            if records is not None
            else [array[cut, lane] for array in self._records()]
        )
        return Run(
            t=reference.t[cut].copy(),
            q_d=np.asarray(reference.q)[cut].copy(),
            qd_d=np.asarray(reference.qd)[cut].copy(),
            qdd_d=np.asarray(reference.qdd)[cut].copy(),
            q=q.copy(),
            qd=qd.copy(),
            q_meas=q_meas.copy(),
            tau=tau.copy(),
            X_d=np.full((count, 4), np.nan) if self.cartesian is None else self.cartesian[cut].copy(),
            X=pose.copy(),
            Xd=pose_rate.copy(),
            payload=payload.copy(),
            release_times=np.asarray(self.releases),
            release_states=self.release_states[lane].copy(),
            metadata=metadata,
        )

    def _records(self) -> tuple[np.ndarray, ...]:
        """The time-major records (N, B, ·): q, q̇, the readings, τ, X, Ẋ, the payload."""
        return self.q, self.qd, self.q_meas, self.tau, self.pose, self.pose_rate, self.payload

    def _outcomes(self, n_samples: int) -> list[Outcome]:
        # One transpose per record makes each finished lane's arrays contiguous to copy.
        lane_major = [np.ascontiguousarray(np.swapaxes(array, 0, 1)) for array in self._records()]
        for lane in self.live:
            self.outcomes[int(lane)] = self._run(int(lane), n_samples, records=lane_major)
        return [outcome for outcome in self.outcomes if outcome is not None]
