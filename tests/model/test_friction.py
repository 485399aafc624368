"""Friction, reducer and plate wrench in the ground-truth plant."""

import numpy as np
import pytest

from t3kr.engine.friction import JointFriction
from t3kr.errors import ParameterError
from t3kr.model.parameters import Drive, RobotParameters
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR

HOME = np.array([0.0, 0.0, -0.9, 0.0])

FRICTION = JointFriction(coulomb=4.0, viscous=1.0, stribeck=1.0, efficiency=0.95, passive_viscous=0.05)


def test_friction_opposes_motion_and_is_zero_at_rest():
    qd = np.array([-2.0, -0.001, 0.0, 3.0])
    tau = np.array([10.0, -5.0, 0.0, 100.0])
    torque = FRICTION.actuated_torque(qd, tau)
    assert np.all(torque * qd >= 0)
    assert torque[2] == 0.0
    # Coulomb + Stribeck decay + mesh loss + viscous at 3 rad/s (Stribeck negligible there)
    np.testing.assert_allclose(torque[3], 4.0 + 0.05 * 100.0 + 3.0, rtol=1e-6)


@pytest.mark.parametrize("field, value", [("coulomb", -1.0), ("efficiency", 0.0), ("smoothing_velocity", 0.0)])
def test_bad_friction_raises(field, value):
    with pytest.raises(ParameterError, match=field):
        JointFriction(**{field: value})


def test_power_balance_with_friction():
    """d(T + V)/dt = τ·q̇ − friction power, integrated over 0.15 s, to integration accuracy."""
    robot = T3KR()
    q0 = robot.inverse_kinematics(HOME)
    _, _, gravity = robot.dynamics(q0, np.zeros(4))
    tau = gravity + np.array([20.0, 20.0, 10.0, 10.0])  # accelerates every joint
    plant = T3KRPlant(step=2.5e-4, friction=FRICTION)
    plant.reset(q0, np.array([1.0, 1.0, 0.5, 0.5]))
    dt, steps = 1e-3, 100
    plant.set_plate_wrench(np.zeros(4))
    energy = [sum(plant.energy())]
    drive, friction = [], []
    plant.acceleration(tau)  # sets the torque the friction power is evaluated with
    for _ in range(steps):
        drive.append(tau @ plant.qd)
        friction.append(plant.friction_power())
        plant.advance(tau, dt)
        energy.append(sum(plant.energy()))
    drive.append(tau @ plant.qd)
    friction.append(plant.friction_power())

    def simpson(values):
        v = np.asarray(values)
        return dt / 3 * (v[0] + v[-1] + 4 * v[1:-1:2].sum() + 2 * v[2:-1:2].sum())

    dissipated = simpson(friction)
    assert dissipated > 1.0  # friction matters here: more than 1 J over the run
    assert energy[-1] - energy[0] == pytest.approx(simpson(drive) - dissipated, abs=1e-8 * dissipated)
    frictionless = T3KRPlant(step=2.5e-4)
    frictionless.reset(q0, np.array([1.0, 1.0, 0.5, 0.5]))
    frictionless.advance(tau, dt * steps)
    assert sum(frictionless.energy()) - energy[-1] > 1.0  # friction took out more than 1 J


def test_reducer_reflects_rotor_inertia_into_M():
    """M(q) with an N:1 reducer is M(q) with N = 1 plus (N² − 1)·I_act on the diagonal."""
    params = RobotParameters()
    geared = RobotParameters(drive=Drive(gear_ratio=12.0))
    q = T3KR(params).inverse_kinematics(np.array([0.05, -0.1, -0.95, 0.1]))
    m1, _, _ = T3KR(params).dynamics(q, np.zeros(4))
    m12, _, _ = T3KR(geared).dynamics(q, np.zeros(4))
    np.testing.assert_allclose(m12 - m1, (144.0 - 1.0) * params.inertias.actuator_inertia * np.eye(4), atol=1e-12)
    assert geared.drive.joint_torque_limit == pytest.approx(12 * 28.9)


def test_plate_wrench_acts_as_jacobian_transpose():
    """A force and torque on the plate equal the joint torques Jᵀ W (virtual work)."""
    robot = T3KR()
    q0 = robot.inverse_kinematics(np.array([0.1, 0.05, -0.95, 0.05]))
    plant = T3KRPlant()
    plant.reset(q0)
    wrench = np.array([30.0, -20.0, 50.0, 3.0])
    tau = np.array([1.0, 2.0, 3.0, 4.0])
    plant.set_plate_wrench(wrench)
    with_wrench = plant.acceleration(tau)
    plant.set_plate_wrench(np.zeros(4))
    equivalent = plant.acceleration(tau + robot.jacobian(q0).T @ wrench)
    np.testing.assert_allclose(with_wrench, equivalent, rtol=1e-8, atol=1e-8)
    with pytest.raises(ParameterError, match="plate wrench"):
        plant.set_plate_wrench(np.zeros(3))


def test_friction_compensated_model_adds_friction_to_the_feedforward():
    from t3kr.engine.friction import FrictionCompensated

    robot = T3KR()
    q = robot.inverse_kinematics(HOME)
    model = FrictionCompensated(robot, coulomb=[4.0, 3.0, 2.0, 1.0], viscous=[1.0, 0.5, 0.2, 0.1])
    for qd in (np.array([1.0, -2.0, 0.0, 1e-12]), np.zeros(4)):
        want = robot.C(q, qd) @ qd + model.friction(qd)
        np.testing.assert_allclose(model.C(q, qd) @ qd, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(model.M(q), robot.M(q))
    np.testing.assert_array_equal(model.G(q), robot.G(q))
