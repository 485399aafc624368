"""The engine's plant features (friction, end-frame wrench, payload) and the shared state checks."""

import numpy as np
import pytest

from t3kr.engine.friction import JointFriction
from t3kr.engine.loading import load_closed_loop
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.errors import ParameterError
from t3kr.model.example_robots import example_path
from t3kr.serial import SerialPlant, load_robot

HOLD_ATOL = 1e-9
"""Largest drift [rad] of a robot held still by its static torque over the test's time."""


def five_bar():
    return load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))


def delta():
    return load_closed_loop(example_path("delta.urdf"), example_path("delta.yaml"))


def test_a_bad_step_is_refused_by_every_plant():
    with pytest.raises(ParameterError, match="integration step"):
        ClosedLoopPlant(five_bar(), step=-1.0)
    with pytest.raises(ParameterError, match="integration step"):
        SerialPlant(load_robot("ur5"), step=float("nan"))


def test_friction_dissipates_on_any_robot():
    robot = five_bar()
    friction = JointFriction(coulomb=0.05, viscous=0.02, passive_viscous=0.01)
    plant = ClosedLoopPlant(robot, step=2.5e-4, friction=friction)
    free = ClosedLoopPlant(robot, step=2.5e-4)
    q0, qd0 = np.array([0.2, -0.1]), np.array([1.0, -1.0])
    for each in (plant, free):
        each.reset(q0, qd0)
    energy = sum(plant.energy())
    for _ in range(20):
        assert plant.friction_power() >= 0.0
        plant.advance(np.zeros(2), 5e-3)
        free.advance(np.zeros(2), 5e-3)
        assert sum(plant.energy()) < energy  # friction only takes energy out
        energy = sum(plant.energy())
    assert sum(free.energy()) - sum(plant.energy()) > 1e-4


def test_an_end_frame_wrench_is_held_by_the_jacobian_transpose_torque():
    robot = delta()
    plant = ClosedLoopPlant(robot)
    q_a = robot.neutral[robot.actuated] + np.array([0.1, -0.05, 0.0])
    plant.reset(q_a)
    wrench = np.array([4.0, -2.0, 6.0, 0.0])
    jacobian = robot.frame_jacobian(q_a, guess=robot.neutral)[[0, 1, 2, 5]]
    hold = robot.G(q_a) - jacobian.T @ wrench
    plant.set_plate_wrench(wrench)
    np.testing.assert_array_equal(plant.plate_wrench, wrench)
    plant.advance(hold, 0.1)
    np.testing.assert_allclose(plant.q, q_a, atol=HOLD_ATOL)
    plant.set_plate_wrench(np.zeros(4))
    plant.advance(hold, 0.05)
    assert np.abs(plant.q - q_a).max() > 1e-4  # without the wrench it moves
    with pytest.raises(ParameterError, match=r"plate wrench must have shape \(4,\)"):
        plant.set_plate_wrench(np.zeros(3))
