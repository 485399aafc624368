import numpy as np
import pytest
from t3kr.identification import (
    ProcessedData,
    RecursiveLeastSquares,
    estimate_payload,
    forgetting_for_memory,
)

from t3kr.errors import ParameterError


def test_rls_without_forgetting_is_batch_least_squares():
    rng = np.random.default_rng(0)
    theta = np.array([1.0, -2.0, 0.5])
    rls = RecursiveLeastSquares(np.zeros(3), 1e4, forgetting=1.0)
    regressors, measurements = [], []
    for _ in range(60):
        phi = rng.normal(size=(4, 3))
        y = phi @ theta + 0.1 * rng.normal(size=4)
        rls.update(phi, y)
        regressors.append(phi)
        measurements.append(y)
    batch = np.linalg.lstsq(np.vstack(regressors), np.concatenate(measurements), rcond=None)[0]
    np.testing.assert_allclose(rls.theta, batch, rtol=1e-6, atol=1e-7)  # the prior weighs 1e-8


def test_rls_with_forgetting_follows_a_step_within_a_few_memories():
    rng = np.random.default_rng(1)
    dt, memory = 1e-3, 0.02
    rls = RecursiveLeastSquares(np.zeros(1), 1.0, forgetting_for_memory(memory, dt), noise_std=0.01)
    estimates = []
    for k in range(400):
        value = 0.0 if k < 200 else 0.15
        phi = rng.uniform(0.5, 2.0, size=(4, 1))
        estimates.append(rls.update(phi, phi[:, 0] * value + 0.01 * rng.normal(size=4))[0])
    np.testing.assert_allclose(estimates[199], 0.0, atol=5e-3)
    np.testing.assert_allclose(estimates[200 + int(5 * memory / dt)], 0.15, atol=5e-3)


def test_bad_rls_settings_are_refused():
    with pytest.raises(ParameterError, match="forgetting"):
        RecursiveLeastSquares(np.zeros(1), 1.0, forgetting=1.5)
    with pytest.raises(ParameterError, match="memory"):
        forgetting_for_memory(1e-4, 1e-3)


def test_payload_estimate_follows_picks_and_releases_on_exact_data(exact_data):
    """Torques of the Codourey model with a payload that comes and goes: exact data, so
    the estimate settles on each mass within a few memories."""
    motion = exact_data.motion
    n = motion.q.shape[0]
    dt = 0.005
    payload = np.where((np.arange(n) > n // 4) & (np.arange(n) < n // 2), 0.1, 0.0)
    payload[3 * n // 4 :] = 0.05
    mass_column = motion.regressor[:, :, 1] + motion.regressor[:, :, 4]
    tau = np.einsum("nij,j->ni", motion.regressor, exact_data.theta) + payload[:, None] * mass_column
    data = ProcessedData(
        t=dt * np.arange(n),
        q=motion.q,
        qd=motion.qd,
        qdd=motion.qdd,
        regressor=motion.regressor,
        tau=tau,
        payload=payload,
        latency=0.0,
    )
    track = estimate_payload(data, exact_data.theta, memory=0.02, model_error=0.0)
    for phase in track.settled_errors(settle=0.12):  # six memories
        assert phase["max_error_kg"] < 1e-3, phase
