import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from t3kr.control import (
    FfRiseController,
    IrcController,
    IrcGains,
    RiseGains,
    rise_initial_state,
    rise_step,
)

finite = st.floats(-1e3, 1e3, allow_nan=False)
positive = st.floats(1e-3, 1e3)
non_negative = st.floats(0.0, 1e3)
rise_gains = st.builds(RiseGains, lam=positive, Lambda=non_negative, Ks=positive, beta=non_negative)


@given(gains=rise_gains, e2_0=arrays(float, st.integers(1, 6), elements=finite), dt=st.floats(1e-5, 1e-1))
def test_rise_output_is_exactly_zero_at_t0_for_any_initial_error(gains, e2_0, dt):
    u, state = rise_step(gains, rise_initial_state(e2_0), e2_0, dt)
    assert np.array_equal(u, np.zeros_like(e2_0))
    assert np.all(np.isfinite(state.integral))


@given(gains=rise_gains, e2=arrays(float, (8, 3), elements=finite), dt=st.floats(1e-5, 1e-2))
def test_rise_increments_follow_the_derivative_of_eq_7(gains, e2, dt):
    # U(k+1) - U(k) = (Ks + 1)(e2(k+1) - e2(k)) + dt[(Ks + 1)Λ e2(k) + β sgn(e2(k))]
    state = rise_initial_state(e2[0])
    us = []
    for row in e2:
        u, state = rise_step(gains, state, row, dt)
        us.append(u)
    ks1 = gains.Ks + 1.0
    expected = ks1 * np.diff(e2, axis=0) + dt * (ks1 * gains.Lambda * e2[:-1] + gains.beta * np.sign(e2[:-1]))
    scale = 1.0 + np.abs(np.array(us)).max() + np.abs(expected).max()
    np.testing.assert_allclose(np.diff(us, axis=0), expected, rtol=0, atol=1e-9 * scale)


def test_rise_integral_of_a_constant_error_grows_linearly():
    gains, dt, e2 = RiseGains(), 1e-3, np.array([0.2, -0.1])
    state = rise_initial_state(e2)
    for k in range(50):
        u, state = rise_step(gains, state, e2, dt)
        rate = (gains.Ks + 1) * gains.Lambda * e2 + gains.beta * np.sign(e2)
        np.testing.assert_allclose(u, k * dt * rate, rtol=1e-12, atol=1e-15)


def test_rise_accepts_per_joint_gains():
    gains = RiseGains(Ks=[1.0, 3.0], beta=[0.0, 1.0])
    e2 = np.array([1.0, 1.0])
    u, state = rise_step(gains, rise_initial_state(np.zeros(2)), e2, 0.5)
    np.testing.assert_allclose(u, [2.0, 4.0], rtol=1e-15)
    np.testing.assert_allclose(state.integral, 0.5 * np.array([2 * 0.3, 4 * 0.3 + 1.0]), rtol=1e-15)


@settings(max_examples=30, deadline=None)
@given(dq=arrays(float, 3, elements=st.floats(-0.5, 0.5)), dqd=arrays(float, 3, elements=st.floats(-5.0, 5.0)))
def test_ff_rise_torque_at_t0_is_exactly_the_feedforward(kit, dq, dqd):
    ref = kit.sine_reference(20, 3, 1e-3)
    controller = FfRiseController(kit.DiagonalModel([0.8, 1.5, 2.5], [4.0, -3.0, 6.0]))
    controller.reset(ref)
    tau = controller.step(0, ref.q[0] - dq, ref.qd[0] - dqd)
    assert np.array_equal(tau, controller.feedforward[0])


@settings(max_examples=30, deadline=None)
@given(dq=arrays(float, 3, elements=st.floats(-0.5, 0.5)), dqd=arrays(float, 3, elements=st.floats(-5.0, 5.0)))
def test_irc_feedback_is_zero_at_t0(kit, dq, dqd):
    # F̂ = 0 before the estimator has 3 samples and U_c(t0) = 0, so U(0) = q̈_d(0)/α.
    ref = kit.sine_reference(20, 3, 1e-3)
    controller = IrcController(IrcGains(alpha=[1.0, 2.0, 4.0]))
    controller.reset(ref)
    u = controller.step(0, ref.q[0] - dq, ref.qd[0] - dqd)
    np.testing.assert_allclose(u, ref.qdd[0] / np.array([1.0, 2.0, 4.0]), rtol=1e-15, atol=0)
