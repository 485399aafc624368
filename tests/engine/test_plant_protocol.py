"""Every plant of the toolkit satisfies the `Plant` protocol that `simulate` relies on."""

import numpy as np
import pytest

from t3kr.engine import AcceptsWrench, DescribedRobot, Plant, ShowsItsRobot
from t3kr.engine.loading import load_closed_loop
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.engine.state import PlantState
from t3kr.errors import DivergenceError, ParameterError, T3KRError
from t3kr.model.example_robots import example_path
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR
from t3kr.serial import SerialPlant, load_robot

T3KR_HOME = T3KR().inverse_kinematics([0.0, 0.0, -0.9, 0.0])


def _five_bar_plant():
    return ClosedLoopPlant(load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml")))


def _mujoco_plant():
    mujoco = pytest.importorskip("t3kr.mujoco")
    return mujoco.MujocoPlant()


PLANTS = {
    "T3KR": (T3KRPlant, T3KR_HOME),
    "five-bar": (_five_bar_plant, np.zeros(2)),  # the URDF's neutral configuration is an assembly
    "UR5": (lambda: SerialPlant(load_robot("ur5")), np.zeros(6)),
    "MuJoCo T3KR": (_mujoco_plant, T3KR_HOME),
}


@pytest.mark.parametrize("name", list(PLANTS))
def test_every_plant_is_a_plant(name):
    factory, q = PLANTS[name]
    plant = factory()
    plant.reset(q)  # Python 3.11's isinstance reads the state properties, which need a state
    assert isinstance(plant, Plant), name
    assert plant.n_actuators == len(q) and plant.step_size > 0
    plant.advance(np.zeros(len(q)), 1e-3)
    assert plant.q.shape == plant.qd.shape == (len(q),)
    assert np.shape(plant.pose) == np.shape(plant.pose_rate) == (4,)


def test_the_t3kr_plant_takes_a_wrench_on_its_plate():
    plant = T3KRPlant()
    plant.reset(T3KR_HOME)
    assert isinstance(plant, AcceptsWrench)


def test_an_object_without_advance_is_not_a_plant():
    class Frozen:
        n_actuators, step_size, payload_mass = 1, 1e-3, 0.0
        q = qd = np.zeros(1)
        pose = pose_rate = np.zeros(4)

        def reset(self, q, qd=None): ...

        def set_payload(self, mass): ...

    assert not isinstance(Frozen(), Plant)


@pytest.mark.parametrize(("name", "described"), [("T3KR", False), ("five-bar", True), ("UR5", True)])
def test_the_plants_of_other_robots_show_a_robot_that_describes_itself(name, described):
    factory, q = PLANTS[name]
    plant = factory()
    plant.reset(q)
    assert isinstance(plant, ShowsItsRobot) and isinstance(plant.robot, DescribedRobot)
    if described:
        assert plant.robot.metadata()["joint_names"] and plant.robot.metadata()["robot"]
    else:  # the T3KR's engine robot is built from its parameters: a T3KR run replays by default
        assert plant.robot.metadata() == {}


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
