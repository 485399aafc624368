import numpy as np
import pytest
from t3kr.identification import (
    ExcitationLimits,
    FourierTrajectory,
    IllConditionedError,
    check_motion,
    complete_coefficients,
    design_excitation,
    excitation_condition,
)

from t3kr.errors import ParameterError

DERIVATIVE_RTOL = 1e-6


def test_fourier_motion_starts_at_rest_and_is_periodic(design):
    trajectory = design.trajectory
    pose, rate, acceleration = trajectory.evaluate(np.array([0.0, trajectory.period]))
    np.testing.assert_allclose(rate, 0.0, atol=1e-12)
    np.testing.assert_allclose(acceleration, 0.0, atol=1e-9)
    np.testing.assert_allclose(pose[0], pose[1], atol=1e-12)


def test_fourier_derivatives_match_finite_differences(design):
    trajectory = design.trajectory
    t = np.linspace(0.05, 0.95, 7)
    h = 1e-5
    pose_plus, rate_plus, _ = trajectory.evaluate(t + h)
    pose_minus, rate_minus, _ = trajectory.evaluate(t - h)
    _, rate, acceleration = trajectory.evaluate(t)
    scale_rate, scale_acceleration = np.abs(rate).max(), np.abs(acceleration).max()
    np.testing.assert_allclose((pose_plus - pose_minus) / (2 * h), rate, atol=DERIVATIVE_RTOL * scale_rate)
    np.testing.assert_allclose(
        (rate_plus - rate_minus) / (2 * h), acceleration, atol=DERIVATIVE_RTOL * scale_acceleration
    )


def test_coefficients_that_do_not_start_at_rest_are_refused():
    coefficients = complete_coefficients(np.ones((4, 2, 3)))
    coefficients[0, 0, 0] += 0.1
    with pytest.raises(ParameterError, match="start at rest"):
        FourierTrajectory(np.zeros(4), coefficients, 1.0)


def test_designed_excitation_is_within_the_limits_and_well_conditioned(design, mapper):
    limits = design.limits
    # Checked again on a grid ten times finer than the design's.
    check, _ = check_motion(design.trajectory, mapper, limits, design.sample_period / 10)
    assert check.violations(limits, rtol=1e-3) == []
    assert design.condition < 30.0
    np.testing.assert_allclose(
        excitation_condition(design.trajectory, mapper, design.sample_period), design.condition, rtol=1e-12
    )
    # The search only ever improves on its best candidate.
    assert np.all(np.diff(design.history) <= 0.0)


def test_optimised_excitation_beats_the_random_start(nominal):
    start = design_excitation(nominal, starts=1, iterations=0, rng=np.random.default_rng(5))
    optimised = design_excitation(nominal, starts=1, iterations=60, rng=np.random.default_rng(5))
    assert optimised.condition < start.condition


def test_an_excitation_without_rotation_is_reported_as_rank_deficient(nominal):
    flat = ExcitationLimits(half_range=(0.2, 0.2, 0.175, 0.0))
    with pytest.raises(IllConditionedError, match=r"rank deficient.*I_psi") as info:
        design_excitation(nominal, flat, starts=2, iterations=0)
    assert info.value.rank == 4 and info.value.names[np.argmax(np.abs(info.value.weak_direction))] == "I_psi"


def test_an_excitation_with_a_tiny_rotation_is_reported_as_ill_conditioned(nominal):
    tiny = ExcitationLimits(half_range=(0.2, 0.2, 0.175, 1e-5))
    with pytest.raises(IllConditionedError, match=r"ill-conditioned.*I_psi"):
        design_excitation(nominal, tiny, starts=2, iterations=0)
