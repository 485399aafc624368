"""Identification on the simulated plant, closed loop, with noisy sensors (a few seconds each)."""

import numpy as np
import pytest
from t3kr.identification import (
    design_excitation,
    excitation_reference,
    nominal_model,
    posture_grid,
    process,
    run_experiment,
    sequential_least_squares,
    static_experiment,
    validate,
    weighted_least_squares,
)

from t3kr import T3KR, CodoureyModel, RobotParameters
from t3kr.model.codourey import THETA_NAMES, codourey_theta
from t3kr.trajectory.pick_and_throw import plan_pick_and_throw, sample_reference, scenario_task

SPREAD_FACTOR = 2.0
"""The brief: spread over seeds and reported std agree within this factor."""


@pytest.mark.slow
def test_identified_model_predicts_the_plant_better_than_the_nominal_one(params, nominal, design):
    reference, pose = excitation_reference(design.trajectory, nominal, 1e-3, periods=2)
    _, measured = run_experiment(params, reference, cartesian_reference=pose, rng=np.random.default_rng(0))
    static = static_experiment(params, nominal, posture_grid(), hold=0.1, rng=np.random.default_rng(1))
    data = process(measured, nominal)
    estimate = sequential_least_squares(
        (static.observation, static.torque_vector),
        (data.observation, data.torque_vector),
        THETA_NAMES,
        ("k_arm", "m_g"),
        scale=nominal.theta,
    )
    # Gravity is exact in the Codourey model, so the static postures give it to 1e-3.
    np.testing.assert_allclose(estimate.theta[3:], codourey_theta(params)[3:], rtol=1e-3)

    # Validation on another trajectory: the pick-and-throw path of Scenario 1.
    task = sample_reference(T3KR(params), plan_pick_and_throw(scenario_task(1)), 1e-3)
    _, other = run_experiment(params, task.joints, cartesian_reference=task.pose, rng=np.random.default_rng(2))
    validation = validate(
        other,
        {
            "identified": CodoureyModel(params, theta=estimate.theta),
            "nominal Codourey": nominal,
            "nominal Pinocchio": T3KR(params.with_inertia_error(1.25)),
        },
    )
    identified = validation.errors["identified"]
    for name in ("nominal Codourey", "nominal Pinocchio"):
        assert np.all(identified.rms < validation.errors[name].rms), (name, identified.rms, validation.errors[name].rms)
    assert np.all(identified.relative < 0.04)


@pytest.mark.slow
def test_spread_over_seeds_agrees_with_the_reported_std():
    """On the plant with forearms lumped at their ends (which the Codourey model matches
    exactly), with sensor noise: what is left in the residual is noise, and the WLS
    standard deviations then describe the spread of the estimates over noise seeds.

    The noise is on the torque sensor (0.5 N·m) with the default encoder noise: white,
    as the formula assumes. (Large encoder noise alone gives a residual that is the
    double derivative of filtered noise, blue rather than white; the formula then
    overestimates the spread, see `least_squares`.)
    """
    params = RobotParameters().with_lumped_forearms()
    nominal = nominal_model(params)
    design = design_excitation(nominal, period=1.0, harmonics=5, starts=6, iterations=30)
    reference, _ = excitation_reference(design.trajectory, nominal, 1e-3, periods=1)
    estimates, stds = [], []
    for seed in range(16):
        _, measured = run_experiment(params, reference, torque_noise_std=0.5, rng=np.random.default_rng(seed))
        data = process(measured, nominal)
        estimate = weighted_least_squares(data.observation, data.torque_vector, THETA_NAMES, scale=nominal.theta)
        estimates.append(estimate.theta)
        stds.append(estimate.std)
    ratio = np.std(estimates, axis=0, ddof=1) / np.mean(stds, axis=0)
    print("spread / reported std:", dict(zip(THETA_NAMES, ratio.round(2), strict=True)))
    assert np.all((1.0 / SPREAD_FACTOR < ratio) & (ratio < SPREAD_FACTOR)), dict(zip(THETA_NAMES, ratio, strict=True))
    # And the estimates are unbiased to within their spread.
    bias = np.mean(estimates, axis=0) - codourey_theta(params)
    assert np.all(np.abs(bias) < 3.0 * np.mean(stds, axis=0)), bias / np.mean(stds, axis=0)
