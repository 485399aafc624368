import numpy as np
import pytest

from t3kr import DivergenceError, RobotParameters, T3KRPlant

CENTRAL = np.array([0.02, -0.01, -0.88, 0.0])


def test_passive_drop_conserves_energy(robot):
    plant = T3KRPlant()
    plant.reset(robot.inverse_kinematics(CENTRAL))
    kinetic0, potential0 = plant.energy()
    z0 = plant.pose[2]
    for _ in range(120):
        plant.advance(np.zeros(4), 1e-3)
    kinetic, potential = plant.energy()
    assert 0.02 < z0 - plant.pose[2] < 0.2  # a few centimetres, clear of the boundary
    assert abs((kinetic + potential) - (kinetic0 + potential0)) < 1e-6 * (kinetic - kinetic0)
    assert plant.closure_residual() < 1e-10


def test_without_gravity_a_small_velocity_conserves_kinetic_energy(robot):
    plant = T3KRPlant(RobotParameters().without_gravity())
    plant.reset(robot.inverse_kinematics(CENTRAL), np.array([0.05, -0.03, 0.02, 0.01]))
    kinetic0, _ = plant.energy()
    for _ in range(1000):
        plant.advance(np.zeros(4), 1e-3)
    kinetic, _ = plant.energy()
    assert abs(kinetic - kinetic0) < 1e-8 * kinetic0
    assert plant.closure_residual() < 1e-10


def test_power_balance_with_a_torque_history(robot):
    plant = T3KRPlant()
    plant.reset(robot.inverse_kinematics(CENTRAL))
    t = np.arange(300) * 1e-3
    torques = robot.G(plant.q) + 8.0 * np.sin(2 * np.pi * np.outer(t, [3.0, 4.0, 5.0, 6.0]))
    energy = [sum(plant.energy())]
    work = 0.0
    for tau in torques:
        qd_before = plant.qd
        plant.advance(tau, 1e-3)
        work += 0.5 * 1e-3 * tau @ (qd_before + plant.qd)  # trapezoid on τ·q̇ with τ held
        energy.append(sum(plant.energy()))
    gained = energy[-1] - energy[0]
    assert abs(gained - work) < 1e-4 * (abs(work) + 1.0)
    assert plant.closure_residual() < 1e-10


def test_payload_is_attached_and_released_during_a_run(robot):
    plant = T3KRPlant()
    q0 = robot.inverse_kinematics(CENTRAL)
    plant.reset(q0)
    gravity_hold = robot.G(q0)
    bare = plant.acceleration(gravity_hold)
    plant.set_payload(0.15)
    loaded = plant.acceleration(gravity_hold)
    assert np.linalg.norm(bare) < 1e-8 < np.linalg.norm(loaded)
    plant.set_payload(0.0)
    np.testing.assert_allclose(plant.acceleration(gravity_hold), bare, atol=1e-10)


def test_closure_residual_stays_at_round_off_over_ten_seconds(robot):
    plant = T3KRPlant()
    plant.reset(robot.inverse_kinematics(CENTRAL))
    q0 = plant.q
    hold = robot.G(q0)
    worst = 0.0
    for k in range(10_000):
        phase = 2 * np.pi * k * 1e-3
        target = robot.inverse_kinematics(
            CENTRAL + 0.05 * np.array([np.sin(phase), np.cos(phase), np.sin(2 * phase), 0])
        )
        plant.advance(hold + 2000.0 * (target - plant.q) - 60.0 * plant.qd, 1e-3)
        if k % 500 == 0:
            worst = max(worst, plant.closure_residual())
    assert worst < 1e-10


def test_non_finite_torque_stops_with_the_state(robot):
    plant = T3KRPlant()
    plant.reset(robot.inverse_kinematics(CENTRAL))
    with pytest.raises(DivergenceError, match="finite"):
        plant.advance(np.array([np.nan, 0, 0, 0]), 1e-3)


def test_runaway_stops_with_an_error_not_nan(robot):
    plant = T3KRPlant()
    plant.reset(robot.inverse_kinematics(CENTRAL))
    with pytest.raises(DivergenceError, match="diverged.*q = "):
        for _ in range(2000):
            plant.advance(np.array([400.0, -400.0, 400.0, -400.0]), 1e-3)
