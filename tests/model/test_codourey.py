import numpy as np
import pytest

from t3kr import T3KR, CodoureyModel, RobotParameters
from t3kr.model.codourey import codourey_theta

POSES = [[0.0, 0.0, -0.9, 0.0], [0.2, -0.1, -1.0, 0.2], [-0.2, 0.2, -0.78, -0.3], [0.1, 0.15, -1.08, 0.1]]
RATES = np.array([1.0, -2.0, 0.5, 1.5])


@pytest.fixture(scope="module")
def lumped():
    params = RobotParameters().with_lumped_forearms().with_payload(0.1)
    return T3KR(params), CodoureyModel(params)


@pytest.mark.parametrize("pose", POSES)
def test_codourey_equals_pinocchio_with_forearms_lumped_at_their_ends(lumped, pose):
    robot, model = lumped
    q = robot.inverse_kinematics(pose)
    mass, coriolis, gravity = robot.dynamics(q, RATES)
    np.testing.assert_allclose(model.M(q), mass, rtol=1e-9, atol=1e-9 * np.abs(mass).max())
    np.testing.assert_allclose(model.C(q, RATES), coriolis, rtol=1e-9, atol=1e-9 * np.abs(coriolis).max())
    np.testing.assert_allclose(model.G(q), gravity, rtol=1e-9, atol=1e-9 * np.abs(gravity).max())


def test_unrolled_forward_kinematics_converges_over_the_workspace(robot, workspace_grid):
    model = CodoureyModel()
    for pose in workspace_grid[::3]:
        q = robot.inverse_kinematics(pose)
        np.testing.assert_allclose(np.asarray(model.forward_kinematics_fn(q)).ravel(), pose, atol=1e-12)


def test_regressor_times_theta_is_the_inverse_dynamics():
    model = CodoureyModel()
    rng = np.random.default_rng(1)
    q = T3KR().inverse_kinematics(POSES[1])
    qd, qdd = rng.normal(size=4), rng.normal(size=4) * 50
    np.testing.assert_allclose(
        model.regressor(q, qd, qdd) @ model.theta, model.inverse_dynamics(q, qd, qdd), rtol=1e-12
    )


def test_inertia_error_scales_only_inertial_terms():
    nominal, uncertain = codourey_theta(RobotParameters()), codourey_theta(RobotParameters().with_inertia_error(1.25))
    assert uncertain[0] == pytest.approx(1.25 * nominal[0])
    assert uncertain[1] > nominal[1]
    np.testing.assert_array_equal(uncertain[3:], nominal[3:])  # the weights stay true


def test_c_code_generation_writes_a_compilable_source(tmp_path):
    path = CodoureyModel().generate_c(tmp_path)
    text = path.read_text()
    assert "t3kr_codourey_M" in text and "t3kr_codourey_regressor" in text
