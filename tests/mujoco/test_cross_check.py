"""MuJoCo against the Pinocchio model and plant, from the same parameters."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

import t3kr  # noqa: E402
from t3kr.experiments.scenarios import Conditions, Scenario  # noqa: E402
from t3kr.mujoco import MujocoPlant  # noqa: E402


def test_reduced_mass_and_gravity_match_pinocchio_at_50_poses(robot, workspace_poses):
    plant = MujocoPlant()
    worst_mass = worst_gravity = 0.0
    for pose in workspace_poses:
        q = robot.inverse_kinematics(pose)
        mass, gravity = plant.reduced_mass_and_gravity(q)
        expected_mass, _, expected_gravity = robot.dynamics(q, np.zeros(4))
        worst_mass = max(worst_mass, np.abs(mass - expected_mass).max() / np.abs(expected_mass).max())
        worst_gravity = max(worst_gravity, np.abs(gravity - expected_gravity).max() / np.abs(expected_gravity).max())
    print(f"reduced M, G: largest relative difference {worst_mass:.1e}, {worst_gravity:.1e} over 50 poses")
    assert worst_mass < 1e-6 and worst_gravity < 1e-6


def test_reduced_mass_follows_the_payload(robot, central_pose):
    q = robot.inverse_kinematics(central_pose)
    plant = MujocoPlant()
    plant.reset(q)
    plant.set_payload(0.15)
    mass, gravity = plant.reduced_mass_and_gravity(q)
    expected_mass, _, expected_gravity = robot.with_payload(0.15).dynamics(q, np.zeros(4))
    np.testing.assert_allclose(mass, expected_mass, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(gravity, expected_gravity, rtol=1e-9)


def _replay(plant, q0, torques, period):
    plant.reset(q0)
    trajectory = [plant.q]
    for tau in torques:
        plant.advance(tau, period)
        trajectory.append(plant.q)
    return np.array(trajectory)


def test_an_open_loop_torque_history_gives_the_same_joint_trajectory(torque_history):
    q0, torques, period = torque_history
    pinocchio = _replay(t3kr.T3KRPlant(step=1e-4), q0, torques, period)
    plant = MujocoPlant()
    mujoco = _replay(plant, q0, torques, period)
    assert np.abs(pinocchio - pinocchio[0]).max() > 0.05  # the robot does move (rad)
    difference = np.abs(mujoco - pinocchio).max()
    print(f"open loop, 0.2 s: max |q_mujoco - q_pinocchio| = {difference:.1e} rad")
    assert difference < 1e-6
    assert plant.closure_residual() < 1e-8


def test_passive_drop_closure_and_energy_drift_of_the_default_settings(robot, central_pose):
    plant = MujocoPlant()
    plant.reset(robot.inverse_kinematics(central_pose))
    start = sum(plant.energy())
    z0, worst = plant.pose[2], 0.0
    for _ in range(120):
        plant.advance(np.zeros(4), 1e-3)
        worst = max(worst, plant.closure_residual())
    kinetic, potential = plant.energy()
    drift = abs(kinetic + potential - start) / kinetic
    print(f"passive drop, 0.12 s: closure residual <= {worst:.1e} m, energy drift {drift:.1e} of the kinetic energy")
    assert 0.02 < z0 - plant.pose[2] < 0.2
    assert worst < 1e-9
    assert drift < 1e-6


@pytest.mark.slow
def test_irc_scenario_1_rmse_matches_the_pinocchio_plant():
    rmse = {}
    for engine in ("pinocchio", "mujoco"):
        run = Scenario(1, Conditions(plant=engine)).run("IRC", seed=0)
        assert run.metadata["conditions"]["plant"] == engine
        rmse[engine] = run.indices().rmse_x_mm
    print(f"IRC, Scenario 1: RMSE_x {rmse['mujoco']:.6f} mm (MuJoCo) vs {rmse['pinocchio']:.6f} mm (Pinocchio)")
    assert rmse["mujoco"] == pytest.approx(rmse["pinocchio"], rel=1e-2)
