"""The stages of `simulate` on a toy plant: the event schedule, sensor, drive, checks, recorder."""

from __future__ import annotations

import math

import numpy as np
import pytest
from t3kr.control import JointReference

from t3kr.engine import Plant
from t3kr.errors import DivergenceError, ParameterError
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.disturbance import Disturbance
from t3kr.experiments.simulation import Sensor, simulate
from t3kr.experiments.simulation.schedule import TIME_TOLERANCE, _split_points, period_segments

DT = 1e-3


class ToyPlant:
    """Two unit masses (q̈ = τ), integrated exactly; logs every call."""

    n_actuators = 2

    def __init__(self, step: float = DT, blow_up_at: float = math.inf) -> None:
        self.step_size = step
        self.blow_up_at = blow_up_at
        self.log: list[tuple[str, float]] = []
        self.time = 0.0
        self._q = self._qd = np.zeros(2)
        self.payload_mass = 0.0

    def reset(self, q, qd=None) -> None:
        self._q, self._qd = np.array(q, dtype=float), np.zeros(2) if qd is None else np.array(qd, dtype=float)

    def advance(self, tau, duration) -> None:
        if self.time + duration > self.blow_up_at:
            raise DivergenceError("the toy plant blew up")
        self._q = self._q + duration * self._qd + 0.5 * duration**2 * tau
        self._qd = self._qd + duration * tau
        self.time += duration
        self.log.append(("advance", duration))

    q = property(lambda self: self._q)
    qd = property(lambda self: self._qd)
    pose = property(lambda self: np.full(4, np.nan))
    pose_rate = property(lambda self: np.full(4, np.nan))

    def set_payload(self, mass) -> None:
        self.payload_mass = mass
        self.log.append(("payload", self.time))


class Hold:
    """Zero torque, or `value` from sample `from_k` on."""

    name = "hold"

    def __init__(self, value: float = 0.0, from_k: int = 10**9) -> None:
        self.value, self.from_k, self.seen = value, from_k, []

    def reset(self, reference) -> None:
        self.seen = []

    def step(self, k, q, qd):
        self.seen.append((q.copy(), qd.copy()))
        return np.full(2, self.value if k >= self.from_k else 0.0)


def still(n: int = 50) -> JointReference:
    t = DT * np.arange(n)
    return JointReference(t=t, q=np.zeros((n, 2)), qd=np.zeros((n, 2)), qdd=np.zeros((n, 2)))


def test_the_toy_plant_is_a_plant():
    assert isinstance(ToyPlant(), Plant)


def _walk(changes, dt, n_samples, sub_steps):
    """Every period walked one by one, as the simulator did before the schedule's shortcut."""
    splits, pending = _split_points(changes, dt, n_samples), list(changes)
    while pending and pending[0] <= TIME_TOLERANCE:
        pending.pop(0)
    periods = []
    for k in range(n_samples):
        start, end = k * dt, (k + 1) * dt
        instants = [*splits[k], end] if k in splits else [end]
        if sub_steps > 1:
            grid = [start + (end - start) * (i + 1) / sub_steps for i in range(sub_steps - 1)]
            instants = sorted(set(instants) | {g for g in grid if all(abs(g - c) > 1e-12 for c in instants)})
        segments = []
        for instant in instants:
            due = bool(pending) and pending[0] <= instant + 1e-12
            while pending and pending[0] <= instant + 1e-12:
                pending.pop(0)
            segments.append((instant - start, instant, due))
            start = instant
        periods.append(tuple(segments))
    return periods


@pytest.mark.parametrize("sub_steps", [1, 3])
@pytest.mark.parametrize("seed", range(5))
def test_the_schedule_shortcut_gives_the_periods_of_a_period_by_period_walk(seed, sub_steps):
    rng = np.random.default_rng(seed)
    n = 200
    on_samples = DT * rng.integers(0, n, 4) + rng.choice([0.0, 1e-13, -1e-13, 2e-12], 4)  # at or near a sample
    inside = rng.uniform(0.0, n * DT, 4)
    changes = sorted({0.0, *on_samples.clip(0.0).tolist(), *inside.tolist(), n * DT + 0.5})
    assert period_segments(changes, DT, n, sub_steps) == _walk(changes, DT, n, sub_steps)


def test_a_payload_change_inside_a_period_splits_its_integration():
    plant = ToyPlant()
    simulate(plant, Hold(), still(), payload_schedule=[(0.0104, 1.5)], sensor=Sensor(0.0))
    index = plant.log.index(("payload", pytest.approx(0.0104)))
    before, after = plant.log[index - 1][1], plant.log[index + 1][1]
    assert before == pytest.approx(0.0004) and after == pytest.approx(0.0006)
    assert sum(1 for kind, _ in plant.log if kind == "advance") == 49 + 1


def test_a_lagged_drive_cuts_each_period_into_the_plants_steps():
    plant = ToyPlant(step=DT / 4)
    run = simulate(plant, Hold(1.0, 0), still(), actuator=Actuator(bandwidth_hz=200.0), sensor=Sensor(0.0))
    assert len(plant.log) == 4 * 49
    tau_c = 1.0 / (2 * math.pi * 200.0)
    assert run.tau[0] == pytest.approx([1.0, 1.0])  # at rest under the first command
    assert np.all(run.tau <= 1.0 + 1e-12) and np.allclose(run.tau[-1], 1.0, atol=math.exp(-DT / tau_c))


def test_the_sensor_quantises_and_differences_its_readings():
    plant = ToyPlant()
    reference = still()
    controller = Hold(1.0, 0)
    run = simulate(plant, controller, reference, sensor=Sensor(noise_std=0.0, quantum=1e-6))
    assert np.allclose(run.q_meas / 1e-6, np.round(run.q_meas / 1e-6), atol=1e-9)
    rates = np.array([qd for _, qd in controller.seen])
    assert np.array_equal(rates[1:], (run.q_meas[1:] - run.q_meas[:-1]) / DT) and np.all(rates[0] == 0.0)


def test_disturbances_need_a_plant_that_takes_a_wrench():
    with pytest.raises(ParameterError, match="set_plate_wrench.*ToyPlant"):
        simulate(ToyPlant(), Hold(), still(), disturbances=[Disturbance(0.01, 0.01, (1.0, 0.0, 0.0))])


def test_a_controller_divergence_carries_the_state_and_the_run():
    with pytest.raises(DivergenceError) as raised:
        simulate(ToyPlant(), Hold(np.nan, 10), still(), sensor=Sensor(0.0))
    error = raised.value
    assert error.reason == "hold diverged" and error.detail == "non-finite torque"
    assert error.time == pytest.approx(10 * DT) and np.isnan(error.tau).all() and np.array_equal(error.q, [0.0, 0.0])
    assert error.run.t.shape == (10,) and error.run.metadata["diverged"] == {
        "time_s": error.time,
        "reason": "hold diverged",
        "message": str(error),
    }


def test_a_tracking_error_names_its_size_and_the_limit():
    with pytest.raises(DivergenceError, match=r"hold diverged at t = .*\(joint error 0\.5\d* rad > 0\.5 rad\)"):
        simulate(ToyPlant(), Hold(1e3, 0), still(), sensor=Sensor(0.0))


def test_a_plant_divergence_keeps_the_plants_message_as_its_detail():
    with pytest.raises(DivergenceError) as raised:
        simulate(ToyPlant(blow_up_at=0.0205), Hold(), still(), payload_schedule=[(0.0203, 1.0)], sensor=Sensor(0.0))
    error = raised.value
    assert error.detail == "the toy plant blew up" and error.headline == "hold diverged at t = 0.0203 s"
    assert np.array_equal(error.tau, [0.0, 0.0]) and error.run.t.shape == (21,)
    assert isinstance(error.__cause__, DivergenceError)
