"""Bad inputs at the public entry points: a ParameterError that names the argument and carries the value.

One row per case: (the call, the `name` the error carries, a fragment of its message).
"""

import numpy as np
import pytest
from t3kr.control import Algebraic
from t3kr.control.reference import rest_to_rest_moves
from t3kr.identification.processing import ProcessingSettings
from t3kr.identification.rls import forgetting_for_memory

import t3kr
from t3kr.engine.friction import JointFriction
from t3kr.errors import ParameterError, WorkspaceError
from t3kr.experiments.actuator import Actuator
from t3kr.experiments.disturbance import Disturbance
from t3kr.experiments.scenarios import Conditions, Scenario
from t3kr.experiments.simulation import Saturation, Sensor
from t3kr.experiments.tuning.space import Bounds
from t3kr.model.parameters import Drive, Geometry, Inertias, RobotParameters
from t3kr.trajectory.ballistics import ballistic_position
from t3kr.trajectory.pick_and_throw import PickAndThrowTask, scenario_task
from t3kr.viewer.replay import write_replay

HOME = np.array([0.0, 0.0, -0.9, 0.0])


@pytest.fixture(scope="module")
def robot():
    return t3kr.T3KR()


@pytest.fixture(scope="module")
def scenario():
    return Scenario(1)


CASES = {
    "IK of a string": (lambda r, s: r.inverse_kinematics("abcd"), "pose X", "pose X must be 4 numbers, got 'abcd'"),
    "energy overflowing": (
        lambda r, s: r.energy(r.inverse_kinematics(HOME), [1e200] * 4),
        "joint rates qd",
        "beyond what the energy can represent",
    ),
    "energy of a string rate": (lambda r, s: r.energy(np.zeros(4), "abcd"), "joint rates qd", "4 numbers"),
    "seed -1": (lambda r, s: s.run("irc", seed=-1), "seed", "seed must be an integer >= 0, got -1"),
    "seed 1.5": (lambda r, s: s.run("irc", seed=1.5), "seed", "seed must be an integer >= 0, got 1.5"),
    "seed True": (lambda r, s: s.run("irc", seed=True), "seed", "got True"),
    "payload a bool": (lambda r, s: r.with_payload(True), "payload mass", "a finite number >= 0 kg"),
    "inertia scale 0": (lambda r, s: RobotParameters().with_inertia_error(0), "inertia scale", "> 0"),
    "mass scale NaN": (
        lambda r, s: RobotParameters().with_body_mass_scales(plate=float("nan")),
        "mass scale of plate",
        "a finite number > 0",
    ),
    "arm length < 0": (lambda r, s: Geometry(arm_length=-0.1), "Geometry.arm_length", "must be > 0"),
    "forearm share > 1": (
        lambda r, s: Inertias(forearm_inertia_share=1.5),
        "Inertias.forearm_inertia_share",
        "in [0, 1]",
    ),
    "gear ratio 0": (lambda r, s: Drive(gear_ratio=0.0), "Drive.gear_ratio", "> 0"),
    "sensor noise < 0": (lambda r, s: Sensor(noise_std=-1.0), "Sensor.noise_std", ">= 0 rad"),
    "saturation 0": (lambda r, s: Saturation(0.0), "Saturation.limit", "> 0 N·m"),
    "actuator delay 1.5": (lambda r, s: Actuator(delay_periods=1.5), "Actuator.delay_periods", "an integer >= 0"),
    "disturbance force of 2": (
        lambda r, s: Disturbance(start=0.0, duration=0.1, force=(1.0, 2.0)),
        "Disturbance.force",
        r"shape (3,)",
    ),
    "encoder bits 0": (lambda r, s: Conditions(encoder_bits=0), "encoder_bits", "an integer in [1, 40]"),
    "unknown plant": (lambda r, s: Conditions(plant="bullet"), "plant", "got 'bullet'"),
    "feedforward offset 2": (lambda r, s: Conditions(feedforward_offset=2.0), "feedforward_offset", "in [0, 1]"),
    "friction efficiency 0": (lambda r, s: JointFriction(efficiency=0.0), "JointFriction.efficiency", "in (0, 1]"),
    "plant step 0": (lambda r, s: t3kr.T3KRPlant(step=0.0), "integration step", "> 0 s"),
    "move time 0": (lambda r, s: rest_to_rest_moves(np.zeros((2, 4)), 0.0, 1e-3), "move_time", "> 0 s"),
    "window 2": (lambda r, s: Algebraic(window=2), "Algebraic.window", "an integer >= 3"),
    "task mass < 0": (lambda r, s: PickAndThrowTask(masses=(-1.0, 0.0, 0.0)), "masses[0]", ">= 0 kg"),
    "scenario 3": (lambda r, s: scenario_task(3), "scenario", "one of 1, 2"),
    "gravity 0": (lambda r, s: ballistic_position(np.zeros(3), np.zeros(3), 0.1, g=0.0), "g", "> 0 m/s²"),
    "replay fps": (lambda r, s: write_replay([], "/nonexistent/r.html", fps=-5), "fps", "fps must be"),
    "gain bounds": (lambda r, s: Bounds(0.0, 10.0), "gain bounds' low", "must be"),
    "RLS memory": (lambda r, s: forgetting_for_memory(0.5, -1e-3), "RLS sample period dt", "must be"),
    "parallel cutoff": (
        lambda r, s: ProcessingSettings(parallel_cutoff=float("nan")),
        "ProcessingSettings.parallel_cutoff",
        "must be",
    ),
}


@pytest.mark.parametrize("case", CASES)
def test_a_bad_input_raises_a_parameter_error_with_its_data(case, robot, scenario):
    call, name, fragment = CASES[case]
    with pytest.raises(ParameterError) as info:
        call(robot, scenario)
    assert info.value.name == name
    assert fragment in str(info.value)


def test_a_plant_refuses_a_bad_duration_at_advance():
    plant = t3kr.T3KRPlant()
    robot = t3kr.T3KR()
    plant.reset(robot.inverse_kinematics(HOME))
    for duration in (0.0, -1.0, float("nan"), True, "1e-3"):
        with pytest.raises(ParameterError) as info:
            plant.advance(np.zeros(4), duration)
        assert info.value.name == "advance: duration" and info.value.value is duration


def test_a_workspace_error_carries_the_pose_and_the_chain(robot):
    with pytest.raises(WorkspaceError) as info:
        robot.inverse_kinematics([0.9, 0.9, -0.9, 0.0])
    assert info.value.chain == 1
    np.testing.assert_array_equal(info.value.pose, [0.9, 0.9, -0.9, 0.0])
    with pytest.raises(WorkspaceError) as info:
        robot.forward_kinematics([-1.5, 1.5, -1.5, 1.5])
    np.testing.assert_array_equal(info.value.q, [-1.5, 1.5, -1.5, 1.5])
