import numpy as np
import pytest

from t3kr import ParameterError, SingularityError, WorkspaceError


def test_ik_then_fk_is_identity_over_the_workspace(robot, workspace_grid):
    worst = 0.0
    for pose in workspace_grid:
        q = robot.inverse_kinematics(pose)
        recovered = robot.forward_kinematics(q)
        worst = max(worst, float(np.max(np.abs(recovered - pose))))
    assert worst < 1e-12


def test_fk_from_a_cold_start_finds_the_same_assembly(robot):
    pose = np.array([0.2, -0.15, -1.0, 0.2])
    q = robot.inverse_kinematics(pose)
    np.testing.assert_allclose(robot.forward_kinematics(q, guess=[0.0, 0.0, -0.85, 0.0]), pose, atol=1e-12)


def test_ik_meets_every_closure(robot, workspace_grid):
    kin = robot.kinematics
    for pose in workspace_grid[::5]:
        q = robot.inverse_kinematics(pose)
        np.testing.assert_allclose(kin.closure_residual(pose, q), 0.0, atol=1e-14)


def test_q_zero_is_near_the_documented_height(robot):
    q = robot.inverse_kinematics([0.0, 0.0, -0.69, 0.0])
    assert np.all(np.abs(q) < 0.02)


@pytest.mark.parametrize("pose", [[0.1, -0.05, -0.9, 0.1], [-0.25, 0.2, -1.1, -0.2], [0.0, 0.3, -0.8, 0.0]])
def test_jacobian_matches_finite_differences_of_fk(robot, pose):
    q = robot.inverse_kinematics(pose)
    jac = robot.jacobian(q)
    step = 1e-6
    numeric = np.empty((4, 4))
    for j in range(4):
        dq = np.zeros(4)
        dq[j] = step
        numeric[:, j] = (robot.kinematics.forward(q + dq, pose) - robot.kinematics.forward(q - dq, pose)) / (2 * step)
    np.testing.assert_allclose(jac, numeric, atol=1e-8)


@pytest.mark.parametrize("pose", [[0.1, -0.05, -0.9, 0.1], [-0.25, 0.2, -1.1, -0.2]])
def test_jacobian_derivative_matches_finite_differences(robot, pose):
    q = robot.inverse_kinematics(pose)
    qd = np.array([1.0, -0.5, 0.3, 0.2])
    _, jac_rate = robot.jacobian_derivative(q, qd)
    h = 1e-6
    numeric = (robot.jacobian(q + h * qd) - robot.jacobian(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(jac_rate, numeric, atol=1e-7 * np.abs(jac_rate).max())


def test_unreachable_pose_names_the_pose_and_the_chain(robot):
    with pytest.raises(WorkspaceError, match=r"chain \d.*|outside the workspace") as info:
        robot.inverse_kinematics([0.0, 0.0, -1.5, 0.0])
    assert "-1.5" in str(info.value)
    with pytest.raises(WorkspaceError, match="chain 1"):
        robot.inverse_kinematics([0.9, 0.9, -0.9, 0.0])


def test_near_singular_pose_raises_with_the_condition_number(robot):
    with pytest.raises(SingularityError, match=r"cond\(A\) = "):
        robot.inverse_kinematics([0.0, 0.0, -0.9, np.pi / 2])


def test_fk_of_a_configuration_that_does_not_assemble_is_a_workspace_error(robot):
    with pytest.raises(WorkspaceError, match="did not converge"):
        robot.forward_kinematics(np.array([-1.5, 1.5, -1.5, 1.5]))


@pytest.mark.parametrize("bad", [[0.0, 0.0, -0.9], [0.0, np.nan, -0.9, 0.0]])
def test_malformed_pose_is_a_parameter_error(robot, bad):
    with pytest.raises(ParameterError, match="pose X"):
        robot.inverse_kinematics(bad)
