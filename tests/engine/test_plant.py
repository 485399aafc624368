"""The engine's plant features (friction, end-frame wrench, payload) and the shared state checks."""

import numpy as np
import pytest

from t3kr.engine.friction import JointFriction
from t3kr.engine.loading import load_closed_loop
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.engine.state import PlantState
from t3kr.errors import DivergenceError, ParameterError, T3KRError
from t3kr.model.example_robots import example_path
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR
from t3kr.serial import SerialPlant, load_robot

HOLD_ATOL = 1e-9
"""Largest drift [rad] of a robot held still by its static torque over the test's time."""


def five_bar():
    return load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))


def delta():
    return load_closed_loop(example_path("delta.urdf"), example_path("delta.yaml"))


def _mujoco_plant():
    mujoco = pytest.importorskip("t3kr.mujoco")
    return mujoco.MujocoPlant()


T3KR_HOME = T3KR().inverse_kinematics([0.0, 0.0, -0.9, 0.0])
PLANTS = {
    "T3KR": (T3KRPlant, T3KR_HOME),
    "five-bar": (lambda: ClosedLoopPlant(five_bar()), np.zeros(2)),
    "UR5": (lambda: SerialPlant(load_robot("ur5")), np.zeros(6)),
    "MuJoCo T3KR": (_mujoco_plant, T3KR_HOME),
}


@pytest.mark.parametrize("name", list(PLANTS))
def test_every_plant_shares_the_state_checks(name):
    factory, q = PLANTS[name]
    plant = factory()
    assert isinstance(plant, PlantState)
    with pytest.raises(T3KRError, match="call reset"):
        _ = plant.q
    with pytest.raises(ParameterError, match=rf"q must be {len(q)} finite values"):
        plant.reset(np.zeros(len(q) + 1))
    with pytest.raises(ParameterError, match="qd must be"):
        plant.reset(q, np.full(len(q), np.nan))
    plant.reset(q)
    with pytest.raises(ParameterError, match="payload mass must be >= 0 kg"):
        plant.set_payload(-1.0)
    with pytest.raises(ParameterError, match="a finite number"):
        plant.set_payload(True)
    with pytest.raises(ParameterError, match="duration must be > 0 s"):
        plant.advance(np.zeros(len(q)), 0.0)
    with pytest.raises(DivergenceError, match="finite values"):
        plant.advance(np.full(len(q), np.inf), 1e-3)
    plant.set_payload(0.2)
    assert plant.payload_mass == 0.2
    plant.reset(q)
    assert plant.payload_mass == 0.0  # back to the construction's payload
    np.testing.assert_array_equal(plant.q, q)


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
