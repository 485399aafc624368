import numpy as np
import pytest
from t3kr.identification import (
    DataChain,
    IdentificationError,
    Measurements,
    ProcessingSettings,
    lowpass_taps,
    process,
    zero_phase,
)

from t3kr import CodoureyModel
from t3kr.errors import ParameterError

RATE = 1000.0


def test_lowpass_passes_the_band_without_delay_and_stops_above():
    taps = lowpass_taps(50.0, RATE, 40.0)
    np.testing.assert_allclose(taps.sum(), 1.0, rtol=1e-12)
    np.testing.assert_allclose(taps, taps[::-1], atol=0.0)
    t = np.arange(4000) / RATE
    inner = slice(500, -500)
    slow = np.sin(2 * np.pi * 5.0 * t)
    np.testing.assert_allclose(zero_phase(slow, taps)[inner], slow[inner], atol=2e-3)  # no phase shift
    fast = np.sin(2 * np.pi * 150.0 * t)
    assert np.abs(zero_phase(fast, taps)[inner]).max() < 3e-3  # −50 dB in the stop band
    ramp = 3.0 + 2.0 * t
    np.testing.assert_allclose(zero_phase(ramp, taps), ramp, atol=1e-12)  # ends extended by odd reflection


def test_settings_that_would_alias_are_refused():
    with pytest.raises(ParameterError, match="alias"):
        ProcessingSettings(parallel_cutoff=None, decimation=5)
    with pytest.raises(ParameterError, match="decimated Nyquist"):
        ProcessingSettings(parallel_cutoff=40.0, parallel_transition=20.0, decimation=20).check_rate(RATE)


def test_held_torque_is_the_mean_of_the_two_periods_around_a_sample():
    chain = DataChain(ProcessingSettings(), 1e-3, 2000)
    tau = np.arange(2000.0)[:, None] * np.ones((1, 4))
    np.testing.assert_allclose(chain.held_torque(tau)[1:], tau[1:] - 0.5)


def test_processed_noise_free_data_satisfy_the_model(params, design, mapper):
    """Data of the Codourey model along the excitation, sampled at 1 kHz: after the data
    chain, τ ≈ Y θ to the chain's own error (filters and differences), 1e-3 of the torque."""
    model = CodoureyModel(params)
    t, pose, rate, acceleration = design.trajectory.sample(1e-3, periods=2)
    motion = mapper(pose, rate, acceleration)
    tau = np.einsum("nij,j->ni", motion.regressor, model.theta)
    # The torque of a zero-order hold whose mean over each period gives the motion.
    held = np.empty_like(tau)
    held[:-1] = 0.5 * (tau[:-1] + tau[1:])
    held[-1] = tau[-1]
    data = process(Measurements(t=t, q=motion.q, tau=held, payload=np.zeros(t.shape)), model)
    residual = data.tau - np.einsum("nij,j->ni", data.regressor, model.theta)
    assert np.sqrt(np.mean(residual**2)) < 1e-3 * np.sqrt(np.mean(data.tau**2))
    assert data.t[1] - data.t[0] == pytest.approx(1e-2)
    assert data.latency > 0


def test_a_record_shorter_than_the_filters_is_refused():
    with pytest.raises(IdentificationError, match="too few"):
        DataChain(ProcessingSettings(), 1e-3, 200)
