import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from t3kr.control import (
    Algebraic,
    FiniteDifference,
    UltraLocalEstimator,
    algebraic_weights,
    estimate_f,
    finite_difference_weights,
)

windows = st.integers(3, 41)
periods = st.sampled_from([1e-4, 2.5e-4, 1e-3, 5e-3])
coefficient = st.floats(-10.0, 10.0)


def _window_times(m, dt, t0):
    return t0 + np.arange(m) * dt


@given(m=windows, dt=periods, a=coefficient, b=coefficient, c=coefficient, t0=st.floats(-1.0, 1.0))
def test_algebraic_estimator_is_exact_on_quadratics(m, dt, a, b, c, t0):
    w = algebraic_weights(m, dt)
    t = _window_times(m, dt, t0)
    y = (a + b * t + c * t**2)[:, None]
    f_hat = estimate_f(w, y, np.zeros((m - 1, 1)), alpha=1.6)
    # round-off: |y| ≲ 30 over weights of order 1/T²
    atol = 1e-13 * 30.0 * np.abs(w.y).sum()
    np.testing.assert_allclose(f_hat, [2.0 * c], rtol=1e-9, atol=atol)


@given(m=windows, dt=periods, F=coefficient, u=coefficient, alpha=st.floats(0.1, 10.0), q0=coefficient, v0=coefficient)
def test_algebraic_estimator_recovers_F_under_a_constant_input(m, dt, F, u, alpha, q0, v0):
    # q̈ = F + αu with u constant: y = q0 + v0 σ + (F + αu)σ²/2.
    w = algebraic_weights(m, dt)
    s = np.arange(m) * dt
    y = (q0 + v0 * s + 0.5 * (F + alpha * u) * s**2)[:, None]
    f_hat = estimate_f(w, y, np.full((m - 1, 1), u), alpha)
    atol = 1e-13 * (abs(q0) + abs(v0) + 100.0) * np.abs(w.y).sum()
    np.testing.assert_allclose(f_hat, [F], rtol=1e-9, atol=atol)


def _zoh_ultra_local(F, alpha, inputs, dt, q0=0.3, v0=-0.2, rates=False):
    """Samples of q̈ = F + αU (and of q̇ if rates), U held over each period, exactly."""
    q, v, ys, vs = q0, v0, [q0], [v0]
    for u in inputs:
        a = F + alpha * u
        q, v = q + dt * v + 0.5 * dt**2 * a, v + dt * a
        ys.append(q)
        vs.append(v)
    return (np.array(ys), np.array(vs)) if rates else np.array(ys)


@settings(max_examples=50)
@given(m=windows, F=coefficient, alpha=st.floats(0.1, 10.0), data=st.data())
def test_estimators_are_exact_on_the_sampled_ultra_local_model(m, F, alpha, data):
    dt = 1e-3
    extra = data.draw(st.integers(0, 5))  # inputs before the window must not matter
    inputs = data.draw(arrays(float, m - 1 + extra, elements=st.floats(-20.0, 20.0)))
    y = _zoh_ultra_local(F, alpha, inputs, dt)
    w = algebraic_weights(m, dt)
    f_hat = estimate_f(w, y[-m:, None], inputs[-(m - 1) :, None], alpha)
    atol = 1e-12 * np.abs(w.y).sum()
    np.testing.assert_allclose(f_hat, [F], rtol=1e-9, atol=atol)


def test_window_of_three_is_the_second_difference():
    dt = 1e-3
    alg, fd = algebraic_weights(3, dt), finite_difference_weights(dt, "held")
    np.testing.assert_allclose(alg.y, np.array([1.0, -2.0, 1.0]) / dt**2, rtol=1e-12)
    np.testing.assert_allclose(alg.u, fd.u, rtol=1e-12)
    np.testing.assert_allclose(fd.u, [0.5, 0.5], rtol=1e-12)


def test_previous_input_term_is_eq_2_literally():
    w = finite_difference_weights(1e-3)  # default: "previous"
    y = np.array([[0.0], [1e-6], [3e-6]])
    u = np.array([[4.0], [7.0]])
    f_hat = estimate_f(w, y, u, alpha=2.0)
    np.testing.assert_allclose(f_hat, [(3e-6 - 2e-6) / 1e-6 - 2.0 * 7.0], rtol=1e-12)


@pytest.mark.parametrize(("m", "tolerance"), [(5, 0.10), (11, 0.03), (21, 0.01), (41, 0.003)])
def test_input_weights_approach_the_continuous_kernel(m, tolerance):
    # (30/T⁵)∫(T−σ)²σ² dσ over each hold interval, docs/theory.md#discretisation-of-the-f-estimators.
    dt = 1e-3
    T = (m - 1) * dt
    edges = np.arange(m) * dt

    def primitive(x):
        return T**2 * x**3 / 3 - T * x**4 / 2 + x**5 / 5

    kernel = 30.0 / T**5 * np.diff(primitive(edges))
    w = algebraic_weights(m, dt)
    np.testing.assert_allclose(w.u.sum(), 1.0, rtol=1e-12)
    assert np.max(np.abs(w.u - kernel)) <= tolerance * np.max(kernel)


def test_output_weights_approach_the_continuous_kernel():
    m, dt = 201, 1e-4
    T = (m - 1) * dt
    s = np.arange(m) * dt
    kernel = 60.0 / T**5 * ((T - s) ** 2 - 4 * s * (T - s) + s**2) * dt
    w = algebraic_weights(m, dt)
    assert np.max(np.abs(w.y[1:-1] - kernel[1:-1])) <= 1e-3 * np.max(np.abs(kernel))


def test_running_estimator_start_up_then_full_window():
    dt, F, alpha = 1e-3, -7.0, 1.6
    rng = np.random.default_rng(1)
    inputs = rng.uniform(-5, 5, 30)
    y, v = _zoh_ultra_local(F, alpha, inputs, dt, rates=True)
    for spec in (FiniteDifference("held"), Algebraic(window=11)):
        est = UltraLocalEstimator(spec, dt, 1)
        for k in range(30):
            f_hat = est.estimate(np.array([y[k]]), np.array([v[k]]), alpha)
            if k == 0:
                assert np.array_equal(f_hat, [0.0]), "F̂ = 0 at the first sample"
            else:
                np.testing.assert_allclose(f_hat, [F], rtol=1e-6)
            est.record_input(np.array([inputs[k]]))
        est.reset()
        assert np.array_equal(est.estimate(np.array([y[0]]), np.array([v[0]]), alpha), [0.0])


def test_running_estimator_matches_the_pure_function_per_joint():
    dt, n, m = 1e-3, 3, 7
    rng = np.random.default_rng(2)
    ys, us = rng.standard_normal((40, n)), rng.standard_normal((40, n))
    alpha = np.array([0.5, 1.0, 2.0])
    est = UltraLocalEstimator(Algebraic(window=m), dt, n)
    w = algebraic_weights(m, dt)
    for k in range(40):
        f_hat = est.estimate(ys[k], np.zeros(n), alpha)
        if k >= m - 1:
            expected = estimate_f(w, ys[k - m + 1 : k + 1], us[k - m + 1 : k], alpha)
            np.testing.assert_allclose(f_hat, expected, rtol=1e-12, atol=1e-9)
        est.record_input(us[k])
