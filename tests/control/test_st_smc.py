import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from t3kr.control import StSmcGains, st_smc_initial_state, st_smc_step

s_values = arrays(float, st.integers(1, 5), elements=st.floats(-1e3, 1e3))


@given(s=s_values)
def test_super_twisting_is_odd_in_s_from_a_zero_integral(s):
    gains = StSmcGains()
    u_plus, _ = st_smc_step(gains, st_smc_initial_state(s.size), s, 1e-3)
    u_minus, _ = st_smc_step(gains, st_smc_initial_state(s.size), -s, 1e-3)
    np.testing.assert_allclose(u_minus, -u_plus, rtol=1e-15, atol=0)


@given(s=s_values)
def test_super_twisting_terms_match_eq_13(s):
    gains, dt = StSmcGains(K1=1.0, K2=2.0, K3=3.0), 1e-3
    state = st_smc_initial_state(s.size)._replace(integral=np.full(s.size, 0.5))
    u, nxt = st_smc_step(gains, state, s, dt)
    expected = 1.0 * s + 2.0 * np.sqrt(np.abs(s)) * np.sign(s) + 0.5
    np.testing.assert_allclose(u, expected, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(nxt.integral, 0.5 + dt * 3.0 * np.sign(s), rtol=1e-15)


def test_on_the_sliding_surface_only_the_integral_acts():
    state = st_smc_initial_state(2)._replace(integral=np.array([1.0, -2.0]))
    u, _ = st_smc_step(StSmcGains(), state, np.zeros(2), 1e-3)
    np.testing.assert_array_equal(u, [1.0, -2.0])
