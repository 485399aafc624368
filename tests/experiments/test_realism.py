"""The plant effects of the realistic preset, and the fairness fixes, on short closed loops."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from t3kr.control import FiniteDifference, IrcController, JointReference
from t3kr.control.base import shifted_reference

from t3kr.errors import ParameterError
from t3kr.experiments.actuator import Actuator, DriveState
from t3kr.experiments.disturbance import Disturbance, wrench_at
from t3kr.experiments.presets import EFFECTS, PRESETS, describe_plant, preset_conditions
from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Conditions, Scenario
from t3kr.experiments.simulation import Saturation, Sensor, simulate

REFERENCE_TABLE = Path(__file__).parents[1] / "data" / "paper_preset_seed0.json"


# --- encoders -------------------------------------------------------------------------


def test_quantiser_rounds_to_the_nearest_count():
    quantum = 2 * math.pi / 2**20
    sensor = Sensor(noise_std=0.0, quantum=quantum)
    angles = np.random.default_rng(0).uniform(-1.0, 1.0, size=(1000, 4))
    read = sensor.quantise(angles)
    np.testing.assert_allclose(read / quantum, np.round(read / quantum), atol=1e-6)  # whole counts
    assert np.abs(read - angles).max() <= quantum / 2 * (1 + 1e-9)
    assert np.abs(read - angles).max() > 0.45 * quantum  # not finer than the resolution
    assert Sensor(quantum=0.0).quantise(angles) is angles


def test_encoder_bits_are_per_motor_turn_behind_the_reducer():
    conditions = Conditions(encoder_bits=20, gear_ratio=12.0)
    assert conditions.sensor().quantum == pytest.approx(2 * math.pi / (2**20 * 12))
    with pytest.raises(ParameterError, match="encoder_bits"):
        Conditions(encoder_bits=0)


# --- drive: delay and lag -------------------------------------------------------------


def test_delay_applies_each_command_whole_periods_later():
    drive = DriveState(Actuator(delay_periods=2), n=1)
    applied = []
    for k in range(6):
        drive.command(np.array([float(k + 1)]))
        applied.append(drive.apply([1e-3])[0][0])
    assert applied == [1.0, 1.0, 1.0, 2.0, 3.0, 4.0]  # at rest under the first command, then shifted


def test_current_loop_lag_has_a_first_order_step_response():
    bandwidth = 500.0
    tc = 1 / (2 * math.pi * bandwidth)
    drive = DriveState(Actuator(bandwidth_hz=bandwidth), n=1)
    drive.command(np.zeros(1))
    drive.apply([1e-3])
    drive.command(np.ones(1))  # unit step
    h = 1e-5
    means = np.array(drive.apply([h] * 100))[:, 0]
    t_mid = (np.arange(100) + 0.5) * h
    np.testing.assert_allclose(means, 1 - np.exp(-t_mid / tc), atol=1e-4)  # the mean over each h
    assert drive.torque[0] == pytest.approx(1 - math.exp(-1e-3 / tc), rel=1e-12)
    mean_over = drive.apply([tc])[0][0]  # from 1 − e^{-T_end/tc}: exact mean of the exponential
    start = 1 - math.exp(-1e-3 / tc)
    assert mean_over == pytest.approx(1 - (1 - start) * (1 - math.exp(-1)), rel=1e-12)


@pytest.mark.parametrize("kwargs", [{"delay_periods": -1}, {"delay_periods": 1.5}, {"bandwidth_hz": 0.0}])
def test_bad_actuator_raises(kwargs):
    with pytest.raises(ParameterError, match="Actuator"):
        Actuator(**kwargs)


# --- a plant that is exactly the ultra-local model --------------------------------------


class DoubleIntegrator:
    """q̈ = τ / inertia per joint, exact under a held torque (the ultra-local model with F = 0)."""

    def __init__(self, inertia: float = 2.0) -> None:
        self.inertia = inertia
        self.payload_mass = 0.0
        self.step_size = 1e-3
        self.received = []

    def reset(self, q, qd):
        self.q, self.qd = np.array(q, dtype=float), np.array(qd, dtype=float)

    def advance(self, tau, duration):
        acceleration = np.asarray(tau) / self.inertia
        self.received.append((np.array(tau), duration))
        self.q = self.q + self.qd * duration + 0.5 * acceleration * duration**2
        self.qd = self.qd + acceleration * duration

    def set_payload(self, mass):
        self.payload_mass = mass

    @property
    def pose(self):
        return self.q

    @property
    def pose_rate(self):
        return self.qd


class SpyIrc(IrcController):
    """IRC that records each F̂."""

    def _on_reset(self, reference):
        super()._on_reset(reference)
        self.f_hats = []
        estimate = self._f_estimator.estimate

        def spy(*args):
            value = estimate(*args)
            self.f_hats.append(value.copy())
            return value

        self._f_estimator.estimate = spy


def _step_reference(n=200, dt=1e-3, amplitude=0.02):
    t = np.arange(n) * dt
    s = np.clip(t / 0.05, 0, 1)
    q = amplitude * (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * np.ones((1, 4))
    qd = np.gradient(q, dt, axis=0)
    return JointReference(t=t, q=q, qd=qd, qdd=np.gradient(qd, dt, axis=0))


@pytest.mark.parametrize("actuator", [Actuator(), Actuator(delay_periods=1)])
def test_estimator_uses_the_applied_torque_under_saturation_and_delay(actuator):
    """On q̈ = τ/m with α = 1/m and the ZOH-exact estimator, F̂ is 0 only if it subtracts what was applied."""
    reference = _step_reference()
    f_hat = {}
    for mode in ("applied", "commanded"):
        controller = SpyIrc(estimator=FiniteDifference("held"))
        controller.gains = type(controller.gains)(alpha=0.5)
        plant = DoubleIntegrator(inertia=2.0)
        run = simulate(
            plant,
            controller,
            reference,
            sensor=Sensor(noise_std=0.0),
            saturation=Saturation(2.0),
            actuator=actuator,
            estimator_input=mode,
        )
        assert np.any(np.abs(run.tau) >= 2.0 - 1e-12)  # the limit is reached
        for (tau, _), recorded in zip(plant.received, run.tau[:-1], strict=True):
            np.testing.assert_array_equal(tau, recorded)  # the run records what the plant got
        f_hat[mode] = np.array(controller.f_hats[3:])
    np.testing.assert_allclose(f_hat["applied"], 0.0, atol=1e-6)
    assert np.abs(f_hat["commanded"]).max() > 1.0


# --- feedforward at mid-period ---------------------------------------------------------


def test_shifted_reference_is_exact_on_a_cubic():
    dt = 1e-3
    t = np.arange(50) * dt
    coefficients = np.array([0.3, -2.0, 5.0, 40.0])  # q = c0 + c1 t + c2 t² + c3 t³

    def motion(time):
        c0, c1, c2, c3 = coefficients
        return (
            c0 + c1 * time + c2 * time**2 + c3 * time**3,
            c1 + 2 * c2 * time + 3 * c3 * time**2,
            2 * c2 + 6 * c3 * time,
        )

    q, qd, qdd = (np.repeat(x[:, None], 2, axis=1) for x in motion(t))
    shifted = shifted_reference(JointReference(t=t, q=q, qd=qd, qdd=qdd), 0.5)
    for got, want in zip((shifted.q, shifted.qd, shifted.qdd), motion(t[:-1] + dt / 2), strict=True):
        np.testing.assert_allclose(got[:-1, 0], want, rtol=1e-10, atol=1e-12)


def test_feedforward_offset_and_estimator_term_reach_the_controllers():
    scenario = Scenario(1, Conditions(feedforward_offset=0.5, estimator_input_term="held"))
    assert scenario.controller("FF-RISE").feedforward_offset == 0.5
    assert scenario.controller("FF-ST-SMC").feedforward_offset == 0.5
    assert scenario.controller("IRC").estimator == FiniteDifference("held")
    assert Scenario(1).controller("IRC").estimator == FiniteDifference("previous")


# --- disturbance ------------------------------------------------------------------------


def test_disturbance_window():
    push = Disturbance(start=0.3, duration=0.2, force=(50.0, 0.0, 0.0))
    assert wrench_at([push], 0.29).tolist() == [0, 0, 0, 0]
    assert wrench_at([push], 0.3).tolist() == [50, 0, 0, 0]
    assert wrench_at([push], 0.5).tolist() == [0, 0, 0, 0]
    with pytest.raises(ParameterError, match="duration"):
        Disturbance(start=0.0, duration=0.0)


# --- presets ---------------------------------------------------------------------------


def test_paper_preset_is_the_default_conditions():
    assert preset_conditions("paper") == Conditions()
    realistic = preset_conditions("realistic")
    assert realistic.gear_ratio == 12 and realistic.saturation and realistic.delay_periods == 1
    assert realistic.friction_coulomb > 0 and realistic.encoder_bits == 20 and realistic.current_bandwidth_hz
    with pytest.raises(ParameterError, match="unknown preset"):
        preset_conditions("lab")
    with pytest.raises(ParameterError, match="unknown condition"):
        preset_conditions("paper", friction=1.0)
    line = describe_plant(realistic.as_dict())
    assert "Preset realistic" in line and "Coulomb 4 N·m" in line and "previous (αU(k−1)" in line
    assert set(PRESETS) == {"paper", "realistic"} and "friction only" in EFFECTS


def test_paper_preset_gives_exactly_todays_table():
    """Scenario 1 and 2, seed 0: the numbers of main before the plant effects (tests/data).

    To 1e-9 relative: the file was written on another machine, whose CPU and math library
    may round the last bits of a 1,806-step closed loop differently."""
    reference = json.loads(REFERENCE_TABLE.read_text())
    for number in (1, 2):
        scenario = Scenario(number, preset_conditions("paper"))
        for name in PAPER_CONTROLLERS:
            run = scenario.run(name, seed=0)
            want = reference[f"{number}/{name}"]
            indices = run.indices()
            got = {
                "rmse_x_mm": indices.rmse_x_mm,
                "rmse_j_deg": indices.rmse_j_deg,
                "tau_sum": run.tau.sum(),
                "tau_sq": (run.tau**2).sum(),
                "q_sum": run.q.sum(),
            }
            for key, value in want.items():
                assert got[key] == pytest.approx(value, rel=1e-9, abs=0), f"S{number} {name} {key}"
