"""The example plug-in ``adrc_control:ADRC``: its observer, its closed loop and its contract."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from adrc_control import ADRC, AdrcGains, discrete_eso_gains, eso_matrices
from t3kr.control import Controller, JointReference

import t3kr
from t3kr.errors import ParameterError, T3KRError
from t3kr.experiments.simulation import simulate

if sys.version_info >= (3, 11):
    import tomllib
else:
    import tomli as tomllib

PLUGINS = Path(__file__).resolve().parents[2] / "examples" / "plugins"
DT = 1e-3


def hold_reference(q0, steps, dt=DT):
    """q_d constant at q0, shape (steps, n)."""
    q0 = np.asarray(q0, dtype=float)
    q = np.tile(q0, (steps, 1))
    return JointReference(np.arange(steps) * dt, q, np.zeros_like(q), np.zeros_like(q))


def sine_reference(steps, n, dt=DT, amplitude=0.3):
    t = np.arange(steps) * dt
    w = 2.0 * np.pi * (1.0 + 0.4 * np.arange(n))
    phase = np.outer(t, w) + np.arange(n)
    return JointReference(
        t, amplitude * np.sin(phase), amplitude * w * np.cos(phase), -amplitude * w**2 * np.sin(phase)
    )


def run_double_integrator(controller, reference, f, b, q0, *, actuator_scale=1.0, observe=True, dt=DT):
    """q̈ = f + b·τ_applied, τ_applied = actuator_scale·u held over each period, integrated exactly.

    Returns the positions (N, n), the computed torques (N, n) and the final estimate (3, n).
    """
    steps, n = reference.q.shape
    q, qd = np.array(q0, dtype=float), reference.qd[0].copy()
    controller.reset(reference)
    qs, us = np.empty((steps, n)), np.empty((steps, n))
    for k in range(steps):
        qs[k] = q
        us[k] = controller.step(k, q.copy(), qd.copy())
        applied = actuator_scale * us[k]
        if observe:
            controller.observe_applied(applied)
        acc = f + b * applied
        q, qd = q + dt * qd + 0.5 * dt**2 * acc, qd + dt * acc
    return qs, us, controller.estimate


# The observer


@pytest.mark.parametrize("omega_o", [20.0, 300.0, 1000.0, 3000.0])
def test_the_discrete_observer_has_its_triple_pole_at_the_image_of_minus_omega_o(omega_o):
    a, _, _ = eso_matrices(AdrcGains(omega_o=omega_o), DT, 2)
    beta = math.exp(-omega_o * DT)
    for j in range(2):
        np.testing.assert_allclose(np.poly(a[:, :, j]), np.poly([beta] * 3), rtol=0, atol=1e-12)


def test_the_discrete_gains_tend_to_the_continuous_ones_for_a_short_period():
    omega_o, dt = 100.0, 1e-6
    gains = np.array(discrete_eso_gains(omega_o, dt)) / dt
    np.testing.assert_allclose(gains, [3 * omega_o, 3 * omega_o**2, omega_o**3], rtol=1e-3)


@pytest.mark.parametrize("n", [1, 4, 7])
def test_the_observer_converges_to_a_constant_disturbance_in_closed_loop(n):
    rng = np.random.default_rng(n)
    f = rng.uniform(-50.0, 50.0, n)  # rad/s², e.g. gravity over the inertia
    q0 = rng.uniform(-0.5, 0.5, n)
    controller = ADRC(omega_o=200.0, omega_c=40.0, b0=1.3)
    _, _, estimate = run_double_integrator(controller, hold_reference(q0 + 0.1, 1000), f, 1.3, q0)
    np.testing.assert_allclose(estimate[2], f, rtol=1e-6, atol=1e-6)  # f̂ → f
    np.testing.assert_allclose(estimate[0], q0 + 0.1, rtol=0, atol=1e-9)  # and q → q_d


def test_the_observer_subtracts_the_applied_torque_not_the_computed_one():
    # A drive that delivers 60% of the command: with observe_applied, f̂ is the true f; without,
    # f̂ also carries the missing torque, f − 0.4·b₀·u.
    f, q0, b0 = np.array([10.0, -20.0]), np.zeros(2), 2.0
    kwargs = {"f": f, "b": b0, "q0": q0, "actuator_scale": 0.6}
    _, us, told = run_double_integrator(ADRC(omega_o=200.0, omega_c=30.0, b0=b0), hold_reference(q0, 1500), **kwargs)
    np.testing.assert_allclose(told[2], f, rtol=1e-6)
    kwargs["observe"] = False
    _, us, untold = run_double_integrator(ADRC(omega_o=200.0, omega_c=30.0, b0=b0), hold_reference(q0, 1500), **kwargs)
    np.testing.assert_allclose(untold[2], f - 0.4 * b0 * us[-1], rtol=1e-6)


# The closed loop


def tracking_errors(b_true, dt, seconds=2.0):
    """max_j |q_d − q| per sample on q̈ = f + b_true·u, started 0.05 rad off the reference."""
    reference = sine_reference(int(round(seconds / dt)), 3, dt)
    f = np.array([30.0, -9.81, 5.0])
    controller = ADRC(omega_o=400.0, omega_c=60.0, b0=1.0)
    qs, _, _ = run_double_integrator(controller, reference, f, b_true, reference.q[0] + 0.05, dt=dt)
    return np.abs(reference.q - qs).max(axis=1)


def test_the_tracking_error_converges_to_the_sampling_floor_on_a_matching_plant():
    # q̈ = f + b₀u: what remains after the transient is the ZOH's (q̈_d held over a period),
    # first order in dt.
    coarse, fine = tracking_errors(1.0, DT), tracking_errors(1.0, DT / 2)
    assert coarse[0] == pytest.approx(0.05)
    floor_coarse, floor_fine = coarse[len(coarse) // 2 :].max(), fine[len(fine) // 2 :].max()
    assert floor_coarse < 2e-3 * coarse[0]
    assert 1.8 < floor_coarse / floor_fine < 2.2


@pytest.mark.parametrize("b_true", [0.5, 2.0])
def test_the_tracking_error_stays_small_with_a_wrong_input_gain(b_true):
    # b ≠ b₀: the observer lumps (b − b₀)u into f, which now varies with the motion.
    errors = tracking_errors(b_true, DT)
    assert errors[len(errors) // 2 :].max() < 0.05 * errors[0]


@pytest.fixture(scope="module")
def short_t3kr():
    return t3kr.Scenario(1, t3kr.Conditions(duration=0.3))


def test_finite_and_bounded_on_a_short_t3kr_closed_loop(short_t3kr):
    scenario = short_t3kr

    def run(controller):
        return simulate(
            scenario.make_plant(),
            controller,
            scenario.reference.joints,
            sensor=scenario.conditions.sensor(),
            rng=np.random.default_rng(0),
            cartesian_reference=scenario.reference.pose,
        )

    adrc, irc = run(ADRC(model=scenario.model)), run(scenario.controller("IRC"))
    assert adrc.tau.shape == scenario.reference.joints.q.shape and np.all(np.isfinite(adrc.tau))
    # Bounded: no more torque than IRC needs on the same loop (the task's peak, not a chatter).
    assert np.abs(adrc.tau).max() < 1.5 * np.abs(irc.tau).max()
    assert np.abs(adrc.q_d - adrc.q).max() < math.radians(0.5)
    assert 0.0 < adrc.indices().rmse_x_mm < 1.0


# The contract


def test_it_is_a_controller_and_ignores_its_model():
    assert isinstance(ADRC(), Controller)
    assert isinstance(ADRC.name, str) and ADRC.name == "ADRC"
    reference = sine_reference(50, 2)
    torques = []
    for model in (None, object()):
        controller = ADRC(model=model)
        controller.reset(reference)
        torques.append([controller.step(k, reference.q[k] + 1e-3, reference.qd[k]) for k in range(5)])
    np.testing.assert_array_equal(torques[0], torques[1])


def test_the_measured_rate_is_not_used():
    reference, rng = sine_reference(100, 3), np.random.default_rng(1)
    a, b = ADRC(), ADRC()
    a.reset(reference), b.reset(reference)
    for k in range(100):
        q = reference.q[k] + rng.normal(0.0, 1e-4, 3)
        np.testing.assert_array_equal(a.step(k, q, np.zeros(3)), b.step(k, q, rng.normal(0.0, 1e3, 3)))


def test_the_returned_torque_belongs_to_the_caller():
    controller, reference = ADRC(), sine_reference(10, 2)
    controller.reset(reference)
    first = controller.step(0, reference.q[0], reference.qd[0])
    kept = first.copy()
    first[:] = 1e9  # the caller may overwrite it
    second = controller.step(1, reference.q[1], reference.qd[1])
    assert second is not first and np.all(np.abs(second) < 1e6)
    controller.reset(reference)
    np.testing.assert_array_equal(controller.step(0, reference.q[0], reference.qd[0]), kept)


def test_per_joint_gains_equal_to_a_scalar_give_the_scalar_controller():
    reference = sine_reference(200, 3)
    scalar, vector = ADRC(omega_o=500.0), ADRC(omega_o=np.full(3, 500.0))
    scalar.reset(reference), vector.reset(reference)
    for k in range(200):
        q = reference.q[k] + 1e-3
        np.testing.assert_allclose(vector.step(k, q, q), scalar.step(k, q, q), rtol=1e-12, atol=1e-12)


def test_the_step_contract_is_enforced():
    controller, reference = ADRC(), sine_reference(5, 2)
    with pytest.raises(T3KRError, match="reset"):
        controller.step(0, reference.q[0], reference.qd[0])
    with pytest.raises(ParameterError, match="JointReference"):
        controller.reset(reference.q)
    controller.reset(reference)
    with pytest.raises(ParameterError, match=r"shape \(2,\)"):
        controller.step(0, np.zeros(3), np.zeros(3))
    controller.step(0, reference.q[0], reference.qd[0])
    with pytest.raises(ParameterError, match="consecutive"):
        controller.step(2, reference.q[2], reference.qd[2])
    with pytest.raises(ParameterError, match="outside the reference"):
        controller.step(5, reference.q[0], reference.qd[0])


@pytest.mark.parametrize("name", ["omega_o", "omega_c", "b0"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "10", None, True, [[1.0]], []])
def test_bad_gains_raise_naming_the_gain_and_the_value(name, value):
    with pytest.raises(ParameterError, match=rf"^ADRC\.{name} ") as raised:
        ADRC(**{name: value})
    assert f"got {value!r}" in str(raised.value)


def test_per_joint_gains_must_agree_in_length_and_with_the_joints():
    with pytest.raises(ParameterError, match="different lengths"):
        ADRC(omega_o=[100.0, 200.0], b0=[1.0, 1.0, 1.0])
    with pytest.raises(ParameterError, match=r"ADRC\.b0 has 3 entries for 2 joints"):
        ADRC(b0=[1.0, 1.0, 1.0]).reset(sine_reference(5, 2))


def test_the_gain_space_is_log_uniform_bounds_that_contain_the_defaults():
    defaults = AdrcGains()
    assert set(ADRC.GAIN_SPACE) == {"omega_o", "omega_c", "b0"}
    for name, (low, high) in ADRC.GAIN_SPACE.items():
        assert math.isfinite(high) and 0.0 < low < high, name
        assert low <= getattr(defaults, name) <= high, name
        ADRC(**{name: low}), ADRC(**{name: high})  # the bounds themselves are valid gains


def test_the_package_and_its_specs_are_declared():
    project = tomllib.loads((PLUGINS / "pyproject.toml").read_text(encoding="utf-8"))
    assert project["tool"]["setuptools"]["packages"] == ["adrc_control"]
    for spec in ("campaign_adrc.toml", "tune_adrc.toml"):
        document = tomllib.loads((PLUGINS / spec).read_text(encoding="utf-8"))
        assert document["scenario"] == 1
        assert set(document["controllers"]) == {"adrc_control:ADRC", "IRC", "FF-RISE"}
