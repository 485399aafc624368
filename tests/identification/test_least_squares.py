import numpy as np
import pytest
from t3kr.identification import (
    IllConditionedError,
    sequential_least_squares,
    stack_blocks,
    weighted_least_squares,
)

from t3kr.model.codourey import THETA_NAMES

EXACT_RTOL = 1e-8
"""The brief's bound for noise-free data from the Codourey model itself."""


def test_noise_free_codourey_data_give_theta_back(exact_data):
    estimate = weighted_least_squares(exact_data.W, exact_data.y, THETA_NAMES)
    np.testing.assert_allclose(estimate.theta, exact_data.theta, rtol=EXACT_RTOL)


def test_noise_free_two_step_identification_gives_theta_back(exact_data, mapper):
    still = exact_data.motion.q[::10]
    static_regressor = mapper(*_rest_states(mapper, still)).regressor
    static_torque = np.einsum("nij,j->ni", static_regressor, exact_data.theta)
    estimate = sequential_least_squares(
        (static_regressor.reshape(-1, 5), static_torque.reshape(-1)),
        (exact_data.W, exact_data.y),
        THETA_NAMES,
        ("k_arm", "m_g"),
    )
    np.testing.assert_allclose(estimate.theta, exact_data.theta, rtol=EXACT_RTOL)


def _rest_states(mapper, q):
    """Poses at joint angles q (by the Codourey FK), at rest."""
    pose = np.asarray(mapper.model.forward_kinematics_fn.map(q.shape[0])(q.T)).T
    return pose, np.zeros_like(pose), np.zeros_like(pose)


def test_reported_std_matches_the_spread_over_noise_draws(exact_data):
    """Gaussian torque noise, different σ per joint: the WLS std is the spread of θ̂."""
    rng = np.random.default_rng(0)
    sigma = np.tile([0.2, 0.5, 1.0, 0.3], exact_data.y.shape[0] // 4)
    estimates, stds = [], []
    for _ in range(200):
        noisy = exact_data.y + sigma * rng.normal(size=sigma.shape)
        estimate = weighted_least_squares(exact_data.W, noisy, THETA_NAMES)
        estimates.append(estimate.theta)
        stds.append(estimate.std)
    ratio = np.std(estimates, axis=0, ddof=1) / np.mean(stds, axis=0)
    np.testing.assert_allclose(ratio, 1.0, atol=0.2)  # 200 draws: the sample std is within ±15%


def test_estimation_error_scales_with_the_noise(exact_data):
    errors = []
    for level in (0.01, 0.1, 1.0):
        noise = level * np.random.default_rng(7).normal(size=exact_data.y.shape)
        estimate = weighted_least_squares(exact_data.W, exact_data.y + noise, THETA_NAMES)
        errors.append(np.abs(estimate.theta - exact_data.theta) / exact_data.theta)
    np.testing.assert_allclose(errors[1], 10 * errors[0], rtol=1e-6)
    np.testing.assert_allclose(errors[2], 10 * errors[1], rtol=1e-6)


def test_two_step_covariance_carries_the_static_uncertainty(exact_data, mapper):
    """Monte Carlo over noisy static and motion data: the propagated std is the spread."""
    rng = np.random.default_rng(1)
    still = exact_data.motion.q[::8]
    static_regressor = mapper(*_rest_states(mapper, still)).regressor.reshape(-1, 5)
    static_torque = static_regressor @ exact_data.theta
    estimates, stds = [], []
    for _ in range(150):
        static = (static_regressor, static_torque + 0.2 * rng.normal(size=static_torque.shape))
        motion = (exact_data.W, exact_data.y + 0.5 * rng.normal(size=exact_data.y.shape))
        estimate = sequential_least_squares(static, motion, THETA_NAMES, ("k_arm", "m_g"))
        estimates.append(estimate.theta)
        stds.append(estimate.std)
    ratio = np.std(estimates, axis=0, ddof=1) / np.mean(stds, axis=0)
    np.testing.assert_allclose(ratio, 1.0, atol=0.25)


def test_a_rank_deficient_motion_is_an_error_not_an_answer(planar_trajectory, mapper):
    _, pose, rate, acceleration = planar_trajectory.sample(0.01)
    motion = mapper(pose, rate, acceleration)
    torque = np.einsum("nij,j->ni", motion.regressor, mapper.model.theta).reshape(-1)
    with pytest.raises(IllConditionedError, match=r"least squares: .*rank deficient.*I_psi"):
        weighted_least_squares(motion.observation_matrix(), torque, THETA_NAMES)


def test_stacked_blocks_are_weighted_by_their_own_residuals(exact_data):
    rng = np.random.default_rng(3)
    half = 4 * (exact_data.y.shape[0] // 8)
    first = (exact_data.W[:half], exact_data.y[:half] + 0.01 * rng.normal(size=half))
    second = (exact_data.W[half:], exact_data.y[half:] + 1.0 * rng.normal(size=exact_data.y.shape[0] - half))
    matrix, torque, groups = stack_blocks([first, second])
    estimate = weighted_least_squares(matrix, torque, THETA_NAMES, groups=groups)
    assert estimate.residual_std.shape == (8,)
    np.testing.assert_allclose(estimate.residual_std[:4], 0.01, rtol=0.3)
    np.testing.assert_allclose(estimate.residual_std[4:], 1.0, rtol=0.3)
