import numpy as np
import pytest
from t3kr.identification import CartesianToJoint

from t3kr import T3KR, CodoureyModel
from t3kr.errors import WorkspaceError


def test_cartesian_to_joint_matches_the_kinematics_and_the_regressor(workspace_grid, mapper, nominal):
    robot = T3KR()
    rng = np.random.default_rng(0)
    poses = workspace_grid[::7]
    rates = rng.normal(size=poses.shape)
    accelerations = 20.0 * rng.normal(size=poses.shape)
    motion = mapper(poses, rates, accelerations)
    for k, pose in enumerate(poses):
        q = robot.inverse_kinematics(pose)
        jac, jac_rate = robot.kinematics.jacobian_derivative(pose, q, motion.qd[k])
        qd = np.linalg.solve(jac, rates[k])
        qdd = np.linalg.solve(jac, accelerations[k] - jac_rate @ qd)
        np.testing.assert_allclose(motion.q[k], q, atol=1e-12)
        np.testing.assert_allclose(motion.qd[k], qd, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(motion.qdd[k], qdd, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(motion.regressor[k], nominal.regressor(q, qd, qdd), rtol=1e-9, atol=1e-10)


def test_regressor_is_the_jacobian_of_the_torque_in_theta(nominal):
    """τ is linear in θ: τ(θ) = Y θ for random θ, not just the model's own."""
    q = T3KR().inverse_kinematics([0.1, -0.05, -0.95, 0.2])
    rng = np.random.default_rng(4)
    qd, qdd = rng.normal(size=4), 30.0 * rng.normal(size=4)
    regressor = nominal.regressor(q, qd, qdd)
    for _ in range(3):
        theta = rng.uniform(0.1, 10.0, size=5)
        tau = np.asarray(nominal.inverse_dynamics_theta_fn(q, qd, qdd, theta)).ravel()
        np.testing.assert_allclose(regressor @ theta, tau, rtol=1e-12, atol=1e-12)


def test_a_pose_out_of_reach_names_the_sample_and_the_chain():
    mapper = CartesianToJoint(CodoureyModel())
    poses = np.array([[0.0, 0.0, -0.9, 0.0], [0.0, 0.0, -2.5, 0.0]])
    with pytest.raises(WorkspaceError, match="sample 1 .* chain"):
        mapper(poses, np.zeros((2, 4)), np.zeros((2, 4)))
