"""`t3kr.Task`: the T3KR's scenarios and joint moves on any closed-loop robot, as values run the same way."""

import dataclasses

import numpy as np
import pytest

import t3kr
from t3kr.engine import Plant
from t3kr.errors import ParameterError
from t3kr.experiments.joint_task import massive_links, parameter_names, scaled_links
from t3kr.model.example_robots import example_path

WAYPOINTS = np.array([[0.0, 0.0], [0.35, -0.15], [0.0, 0.0]])
"""Crank angles of the five-bar [rad]."""


@pytest.fixture(scope="module")
def five_bar():
    return t3kr.load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"), end_frame="tip_1")


def short_five_bar_task(robot, **parameters):
    conditions = t3kr.Conditions(plant_step=2.5e-4, noise_std=0.0)
    return t3kr.rest_to_rest_task(
        robot, WAYPOINTS, move_time=0.25, dwell=0.05, conditions=conditions, parameters=parameters
    )


def test_a_scenario_as_a_task_runs_exactly_as_the_scenario():
    scenario = t3kr.Scenario(1, t3kr.Conditions(duration=0.1))
    task = scenario.task()
    assert isinstance(task, t3kr.Task) and task.n_joints == 4 and "landing_error_mm" in task.indices
    direct, through_task = scenario.run("FF-RISE", seed=3), task.run("FF-RISE", seed=3)
    for key in ("q", "tau", "X", "X_d", "payload"):
        np.testing.assert_array_equal(getattr(direct, key), getattr(through_task, key))
    assert through_task.metadata["task"] == "scenario 1" and through_task.metadata["controller"] == "FF-RISE"


def test_the_t3kr_plants_masses_scale_while_the_controllers_model_stays_nominal():
    scenario = t3kr.Scenario(1, t3kr.Conditions(duration=0.1))
    heavy = scenario.task({"rear_arms": 1.3, "plate": 1.2})
    plant = heavy.plant()
    assert plant.params.inertias.arm_mass == pytest.approx(1.3 * 3.28) and plant.params.inertias.is_exact
    assert plant.params.inertias.plate_mass == pytest.approx(1.2 * 5.68)
    assert heavy.model is scenario.model and heavy.role("mass_scale.rear_arms") == "plant"
    nominal, scaled = scenario.task().run("IRC", seed=0), heavy.run("IRC", seed=0)
    assert not np.array_equal(nominal.tau, scaled.tau)
    with pytest.raises(ParameterError, match="unknown body group 'arms'; valid: actuators"):
        scenario.task({"arms": 1.1})
    with pytest.raises(ParameterError, match="mass scale of plate must be > 0, got 0"):
        scenario.task({"plate": 0})


def test_a_link_mass_scale_changes_that_link_only(five_bar):
    assert massive_links(five_bar) == ("crank_1", "distal_1", "crank_2", "distal_2")
    scaled = scaled_links(five_bar, {"distal_1": 0.5, "crank_2": 2.0})
    masses = {five_bar.model.names[j]: (five_bar.model.inertias[j], scaled.model.inertias[j]) for j in range(1, 5)}
    assert masses["elbow_1"][1].mass == pytest.approx(0.1) and masses["motor_2"][1].mass == pytest.approx(0.6)
    np.testing.assert_allclose(masses["elbow_1"][1].inertia, 0.5 * masses["elbow_1"][0].inertia)
    np.testing.assert_allclose(masses["elbow_1"][1].lever, masses["elbow_1"][0].lever)
    assert masses["motor_1"][1] == masses["motor_1"][0] and masses["elbow_2"][1] == masses["elbow_2"][0]
    with pytest.raises(ParameterError, match="link 'base_link' has no mass .* links with a mass: crank_1"):
        scaled_links(five_bar, {"base_link": 2.0})


def test_rest_to_rest_is_a_task_on_any_closed_loop_robot(five_bar):
    task = short_five_bar_task(five_bar)
    plant = task.plant()
    plant.reset(task.reference.q[0])
    assert isinstance(plant, Plant) and task.plant() is not plant
    assert task.cartesian_reference.shape == (task.reference.q.shape[0], 4) and task.end_frame == "tip_1"
    run = task.run("CT", seed=0)
    assert run.indices().rmse_x_mm < 0.1  # computed torque on an exact model, no noise
    assert run.metadata["closed_loop"]["end_frame"] == "tip_1" and run.metadata["task_parameters"]["move_time"] == 0.25
    delta = t3kr.load_closed_loop(example_path("delta.urdf"), example_path("delta.yaml"), end_frame="plate")
    moves = np.array([[0.0, 0.0, 0.0], [0.3, 0.3, 0.3]])
    on_delta = t3kr.rest_to_rest_task(delta, moves, 0.1, conditions=t3kr.Conditions(duration=0.05))
    assert on_delta.run("PD", seed=0).tau.shape == (51, 3)


def test_the_true_plants_link_mass_changes_the_results_and_the_model_does_not_know(five_bar):
    nominal = short_five_bar_task(five_bar).run("CT", seed=0).indices().rmse_x_mm
    heavier = short_five_bar_task(five_bar, **{"link_mass_scale.distal_1": 1.6}).run("CT", seed=0)
    model_only = short_five_bar_task(five_bar, **{"model_link_mass_scale.distal_1": 1.6}).run("CT", seed=0)
    assert heavier.indices().rmse_x_mm > 10 * nominal and model_only.indices().rmse_x_mm > 10 * nominal
    payload = short_five_bar_task(five_bar, payload_mass=0.05).run("CT", seed=0)
    assert payload.payload[0] == pytest.approx(0.05) and payload.indices().rmse_x_mm > 3 * nominal
    roles = parameter_names(five_bar)
    assert roles["link_mass_scale.distal_1"] == "plant" and roles["model_link_mass_scale.distal_1"] == "model"
    assert roles["move_time"] == "task" and roles["payload_mass"] == "plant"


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"plant": None}, "Task.plant must be callable"),
        ({"cartesian_reference": np.zeros((3, 4))}, r"Task.cartesian_reference has shape \(3, 4\), expected"),
        ({"indices": ("rmse_x_mm", "itae")}, "Task.indices: unknown index 'itae'; valid: rmse_x_mm"),
        ({"parameter_roles": {"k": "robot"}}, "Task.parameter_roles: .*'robot'"),
        ({"payload_schedule": ((9.0, 0.1),)}, r"Task.payload_schedule entry \(9.0, 0.1\)"),
        ({"conditions": t3kr.Conditions(saturation=True)}, "saturation is on but the task has no torque_limit"),
    ],
)
def test_a_bad_task_is_refused_naming_the_field(five_bar, change, match):
    task = short_five_bar_task(five_bar)
    fields = {field.name: getattr(task, field.name) for field in dataclasses.fields(task)}
    with pytest.raises(ParameterError, match=match):
        t3kr.Task(**{**fields, **change})


def test_bad_joint_moves_are_refused(five_bar):
    with pytest.raises(ParameterError, match=r"waypoints must have shape \(K, 2\) .* got \(2, 3\)"):
        t3kr.rest_to_rest_task(five_bar, np.zeros((2, 3)), 0.3)
    with pytest.raises(ParameterError, match="move_time must be > 0 s"):
        t3kr.rest_to_rest_task(five_bar, WAYPOINTS, -0.3)
    with pytest.raises(ParameterError, match="unknown parameter 'link_mass_scale.tip_1'; valid: move_time"):
        t3kr.rest_to_rest_task(five_bar, WAYPOINTS, 0.3, parameters={"link_mass_scale.tip_1": 2.0})
