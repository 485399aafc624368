"""Per-group relative inertia errors of a controller's model (actuators, rear arms, forearms, plate)."""

import numpy as np
import pytest

from t3kr import T3KR, CodoureyModel, RobotParameters
from t3kr.errors import ParameterError
from t3kr.model.codourey import codourey_theta
from t3kr.model.plant import T3KRPlant

POSE = [0.1, -0.05, -0.95, 0.1]
RATES = np.array([1.0, -2.0, 0.5, 1.5])
ERRORS = {"actuators": 0.2, "rear_arms": -0.25, "forearms": 0.1, "plate": -0.15}


def test_group_factors_multiply_the_scale_except_on_the_plate():
    inertias = RobotParameters().with_inertia_error(1.25).with_group_inertia_errors(**ERRORS).inertias
    assert inertias.inertia_factor("actuators") == pytest.approx(1.25 * 1.2)
    assert inertias.inertia_factor("rear_arms") == pytest.approx(1.25 * 0.75)
    assert inertias.inertia_factor("forearms") == pytest.approx(1.25 * 1.1)
    assert inertias.inertia_factor("plate") == pytest.approx(0.85)
    assert not inertias.is_exact and inertias.exact().is_exact


def test_zero_errors_change_nothing():
    params = RobotParameters().with_inertia_error(1.25)
    np.testing.assert_array_equal(codourey_theta(params.with_group_inertia_errors()), codourey_theta(params))


def test_codourey_and_pinocchio_agree_with_group_errors_on_lumped_forearms():
    params = RobotParameters().with_lumped_forearms().with_group_inertia_errors(**ERRORS)
    robot, model = T3KR(params), CodoureyModel(params)
    q = robot.inverse_kinematics(POSE)
    mass, coriolis, gravity = robot.dynamics(q, RATES)
    np.testing.assert_allclose(model.M(q), mass, rtol=1e-9, atol=1e-9 * np.abs(mass).max())
    np.testing.assert_allclose(model.C(q, RATES), coriolis, rtol=1e-9, atol=1e-9 * np.abs(coriolis).max())
    np.testing.assert_allclose(model.G(q), gravity, rtol=1e-9, atol=1e-9 * np.abs(gravity).max())


def test_each_group_error_moves_the_mass_matrix_linearly_and_keeps_the_weights(robot):
    q = robot.inverse_kinematics(POSE)
    nominal_m, _, nominal_g = robot.dynamics(q, RATES)
    for group in ERRORS:
        plus = T3KR(RobotParameters().with_group_inertia_errors(**{group: 0.2})).dynamics(q, RATES)
        minus = T3KR(RobotParameters().with_group_inertia_errors(**{group: -0.2})).dynamics(q, RATES)
        assert np.abs(plus[0] - nominal_m).max() > 1e-6, group  # the group matters
        np.testing.assert_allclose(plus[0] + minus[0], 2 * nominal_m, rtol=1e-9, atol=1e-12)  # linear in the error
        np.testing.assert_allclose(plus[2], nominal_g, rtol=1e-12, atol=1e-12)  # weights stay true


@pytest.mark.parametrize("value", [-1.0, -1.5, float("nan")])
def test_impossible_errors_raise(value):
    with pytest.raises(ParameterError, match="forearm_inertia_error"):
        RobotParameters().with_group_inertia_errors(forearms=value)


def test_the_plant_refuses_a_model_error():
    with pytest.raises(ParameterError, match="plant is the robot itself"):
        T3KRPlant(RobotParameters().with_group_inertia_errors(plate=0.1))
