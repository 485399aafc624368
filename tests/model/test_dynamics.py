import numpy as np
import pytest

from t3kr import T3KR, ParameterError, RobotParameters

POSES = [[0.0, 0.0, -0.9, 0.0], [0.15, -0.1, -1.0, 0.2], [-0.2, 0.15, -0.8, -0.25]]
RATES = np.array([1.0, -2.0, 0.5, 1.5])


@pytest.mark.parametrize("pose", POSES)
def test_mass_matrix_is_symmetric_positive_definite(robot, pose):
    mass = robot.M(robot.inverse_kinematics(pose))
    np.testing.assert_allclose(mass, mass.T, atol=1e-12)
    assert np.linalg.eigvalsh(mass).min() > 0.1


@pytest.mark.parametrize("pose", POSES)
def test_mass_matrix_rate_minus_twice_coriolis_is_skew(robot, pose):
    q = robot.inverse_kinematics(pose)
    h = 1e-6
    mass_rate = (robot.M(q + h * RATES) - robot.M(q - h * RATES)) / (2 * h)
    skew = mass_rate - 2 * robot.C(q, RATES)
    np.testing.assert_allclose(skew, -skew.T, atol=1e-6 * np.abs(mass_rate).max())


@pytest.mark.parametrize("pose", POSES)
def test_reduced_dynamics_reproduce_constraint_dynamics(robot, pose):
    q = robot.inverse_kinematics(pose)
    tau = np.array([30.0, -10.0, 5.0, 12.0])
    mass, coriolis, gravity = robot.dynamics(q, RATES)
    reduced = np.linalg.solve(mass, tau - coriolis @ RATES - gravity)
    np.testing.assert_allclose(robot.forward_dynamics(q, RATES, tau), reduced, rtol=1e-9, atol=1e-9)


def test_closure_residual_is_round_off_after_assembly(robot):
    state = robot.assemble(robot.inverse_kinematics(POSES[1]), RATES)
    assert robot.closed_loop.closure_residual(state.configuration) < 1e-12
    assert np.max(np.abs(robot.closed_loop.constraints.jacobian(state.configuration) @ state.velocity)) < 1e-10


def test_gravity_is_the_gradient_of_the_potential_energy(robot):
    q = robot.inverse_kinematics(POSES[1])
    h = 1e-6
    numeric = [
        (robot.energy(q + h * e, np.zeros(4))[1] - robot.energy(q - h * e, np.zeros(4))[1]) / (2 * h) for e in np.eye(4)
    ]
    np.testing.assert_allclose(robot.G(q), numeric, rtol=1e-6)


def test_kinetic_energy_is_the_reduced_quadratic_form(robot):
    q = robot.inverse_kinematics(POSES[2])
    kinetic, _ = robot.energy(q, RATES)
    np.testing.assert_allclose(kinetic, 0.5 * RATES @ robot.M(q) @ RATES, rtol=1e-10)


def test_payload_adds_its_weight_at_the_tcp(robot):
    q = robot.inverse_kinematics(POSES[0])
    loaded = robot.with_payload(0.1)
    jac = robot.jacobian(q)
    np.testing.assert_allclose(loaded.G(q) - robot.G(q), jac.T @ [0, 0, 0.1 * 9.81, 0], atol=1e-10)


def test_inertia_error_scales_inertia_but_keeps_weights(robot):
    q = robot.inverse_kinematics(POSES[1])
    uncertain = robot.with_inertia_error(1.25)
    np.testing.assert_allclose(uncertain.G(q), robot.G(q), rtol=1e-12)
    assert np.all(np.diag(uncertain.M(q)) > np.diag(robot.M(q)))


def test_negative_payload_is_rejected(robot):
    with pytest.raises(ParameterError, match="payload"):
        robot.with_payload(-1.0)


def test_parameters_validate_their_fields():
    from t3kr import Drive, Inertias

    with pytest.raises(ParameterError, match="arm_mass"):
        Inertias(arm_mass=-1.0)
    with pytest.raises(ParameterError, match="gear_ratio"):
        Drive(gear_ratio=0.0)
    with pytest.raises(ParameterError, match="inertia scale"):
        RobotParameters().with_inertia_error(-2.0)


def test_gear_ratio_reflects_rotor_inertia():
    geared = T3KR(RobotParameters(drive=__import__("t3kr").Drive(gear_ratio=10.0)))
    direct = T3KR()
    q = direct.inverse_kinematics(POSES[0])
    np.testing.assert_allclose(np.diag(geared.M(q) - direct.M(q)), (100.0 - 1.0) * 0.000969 * np.ones(4), rtol=1e-9)
