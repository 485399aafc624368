"""Model-free control on a plant that is exactly its ultra-local model q̈ = F(t) + αU."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from t3kr.control import (
    Algebraic,
    FiniteDifference,
    IpidController,
    IrcController,
    IrcGains,
    mfc_input,
)

DT = 1e-3
ESTIMATORS = [FiniteDifference(), FiniteDifference("held"), Algebraic(window=7)]


def _controllers(estimator):
    # IRC with Table 2 gains but a faster integral (Λ = 10 1/s): with Λ = 0.3 the
    # e2(t0) offset of eq. 7 is removed with a 3.3 s time constant.
    return [IpidController(estimator=estimator), IrcController(IrcGains(Lambda=10.0), estimator=estimator)]


def test_mfc_input_is_eq_3():
    u = mfc_input(
        np.array([2.0, 4.0]), f_hat=np.array([1.0, -1.0]), qdd_d=np.array([3.0, 3.0]), u_c=np.array([0.5, 1.0])
    )
    np.testing.assert_allclose(u, [(3.0 + 0.5 - 1.0) / 2.0, (3.0 + 1.0 + 1.0) / 4.0], rtol=1e-15)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    c=arrays(float, 2, elements=st.floats(-50.0, 50.0)),
    offset=arrays(float, 2, elements=st.floats(0.01, 0.05)),
    sign=st.sampled_from([-1.0, 1.0]),
)
@pytest.mark.parametrize("estimator", ESTIMATORS, ids=str)
def test_mfc_converges_with_an_unknown_constant_F(kit, estimator, c, offset, sign):
    ref = kit.sine_reference(1500, 2, DT)
    plant = kit.UltraLocalPlant(1.6, c, np.zeros(2), np.ones(2), np.zeros(2))
    e0 = sign * offset
    for controller in _controllers(estimator):
        q, _ = kit.closed_loop(controller, plant, ref, ref.q[0] - e0, ref.qd[0])
        tail = np.abs(ref.q - q)[-300:].max()
        # the floor, ~1e-4 rad, is the reference's own sampling (q̈_d held over a period)
        assert tail < max(0.02 * np.abs(e0).max(), 2e-4), controller.name


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    A=arrays(float, 2, elements=st.floats(-40.0, 40.0)),
    hz=arrays(float, 2, elements=st.floats(0.5, 3.0)),
    phi=arrays(float, 2, elements=st.floats(0.0, 6.0)),
)
@pytest.mark.parametrize("estimator", ESTIMATORS, ids=str)
def test_mfc_tracks_despite_an_unknown_time_varying_F(kit, estimator, A, hz, phi):
    # Started on the reference with Table 2 gains: the error stays at the level set
    # by the estimator's lag on F, far below what F alone would cause.
    ref = kit.sine_reference(1500, 2, DT)
    plant = kit.UltraLocalPlant(1.6, np.array([-20.0, 15.0]), A, 2 * np.pi * hz, phi)
    lag = 4e-3 if isinstance(estimator, Algebraic) else 1e-3  # ~ the estimator delay [s]
    f_rate = np.max(np.abs(A) * 2 * np.pi * hz)  # max |Ḟ| [rad/s³]
    f0 = np.max(np.abs(plant.F(0.0)))  # [rad/s²]
    for controller in (IrcController(estimator=estimator), IpidController(estimator=estimator)):
        q, u = kit.closed_loop(controller, plant, ref, ref.q[0], ref.qd[0])
        err = np.abs(ref.q - q).max()
        # |e1| <~ (F error ≈ Ḟ·lag) / (position gain ≈ 2700 rad/s² per rad)
        #   + the start-up kick: F̂(0) = 0, so F(0) acts alone over the first period
        #     (measured ≈ 1.3e-5 rad per rad/s² of F(0), left to RISE's slow Λ mode)
        #   + the floor of the sampled reference (~1e-4 rad)
        assert err < 3.0 * f_rate * lag / 2700.0 + 2e-5 * f0 + 1e-4, controller.name
        assert np.all(np.isfinite(u))


def test_exact_F_gives_the_same_loop_for_both_estimators(kit):
    # With constant F both ZOH-matched estimators are exact after start-up: the loops agree.
    ref = kit.sine_reference(800, 2, DT)
    plant = kit.UltraLocalPlant(1.6, np.array([-20.0, 15.0]), np.zeros(2), np.ones(2), np.zeros(2))
    runs = [
        kit.closed_loop(IrcController(estimator=est), plant, ref, ref.q[0] + 0.01, ref.qd[0])[1]
        for est in (FiniteDifference("held"), Algebraic(window=9))
    ]
    np.testing.assert_allclose(runs[0][9:], runs[1][9:], rtol=1e-6, atol=1e-6)
