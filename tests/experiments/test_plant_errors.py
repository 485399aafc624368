"""The true robot's errors (`Conditions.payload_mass_error`, `plant_*_error`): the plant changes, the model does not."""

import numpy as np
import pytest

import t3kr
from t3kr.errors import ParameterError
from t3kr.experiments.campaign import CampaignSpec
from t3kr.experiments.campaign.sampling import sample_conditions
from t3kr.experiments.campaign.task_source import CONDITION_ROLES
from t3kr.experiments.conditions import PLANT_ERROR_FIELDS
from t3kr.experiments.lockstep import run_lanes
from t3kr.experiments.lockstep.batches import batch_key, plant_lanes
from t3kr.model.example_robots import example_path
from t3kr.model.lanes import T3KRLanes

PLANT_ERRORS = {
    "payload_mass_error": 0.5,
    "plant_actuator_inertia_error": 0.2,
    "plant_rear_arm_mass_error": 0.15,
    "plant_forearm_mass_error": -0.1,
    "plant_plate_mass_error": -0.2,
}
DURATION = 0.35
"""[s]: the first pick (0.23 s in Scenario 1) is inside, so the payload error acts."""


def irc_rmse_x(**fields) -> float:
    return t3kr.Scenario(1, t3kr.Conditions(duration=DURATION, **fields)).run("IRC", seed=0).indices().rmse_x_mm


def test_the_plant_errors_scale_the_true_robot_and_its_payloads():
    nominal = t3kr.Scenario(1, t3kr.Conditions(duration=DURATION))
    perturbed = t3kr.Scenario(1, t3kr.Conditions(duration=DURATION, **PLANT_ERRORS))
    true, base = perturbed.make_plant().params.inertias, nominal.params.inertias
    assert true.is_exact  # a plant error is the robot itself, not a model error
    assert true.actuator_inertia == pytest.approx(1.2 * base.actuator_inertia)
    assert (true.arm_mass, true.arm_inertia) == pytest.approx((1.15 * base.arm_mass, 1.15 * base.arm_inertia))
    assert true.forearm_mass == pytest.approx(0.9 * base.forearm_mass)
    assert (true.plate_mass, true.subplate_mass, true.tcp_inertia_z) == pytest.approx(
        (0.8 * base.plate_mass, 0.8 * base.subplate_mass, 0.8 * base.tcp_inertia_z)
    )
    masses = [mass for _, mass in perturbed.task().payload_schedule]
    assert masses == pytest.approx([1.5 * mass for _, mass in nominal.task().payload_schedule]) and max(masses) > 0
    # A task's own mass scales multiply the conditions' plant errors.
    heavier = perturbed.task({"rear_arms": 2.0}).plant().params.inertias
    assert heavier.arm_mass == pytest.approx(2.0 * 1.15 * base.arm_mass)


def test_a_perturbed_plant_changes_irc_while_model_errors_do_not():
    nominal = irc_rmse_x()
    for name, error in PLANT_ERRORS.items():
        assert abs(irc_rmse_x(**{name: error}) - nominal) > 1e-6 * nominal, name
    model_only = {"inertia_error": 1.0, "rear_arm_inertia_error": 0.2, "plate_inertia_error": -0.2}
    np.testing.assert_allclose(irc_rmse_x(**model_only), nominal, rtol=1e-12)  # IRC uses no model


def test_the_controllers_model_is_built_from_the_nominal_robot():
    nominal = t3kr.Scenario(1, t3kr.Conditions(duration=0.1))
    perturbed = t3kr.Scenario(1, t3kr.Conditions(duration=0.1, **PLANT_ERRORS))
    assert perturbed.model.params == nominal.model.params
    q, qd = nominal.reference.joints.q[40], nominal.reference.joints.qd[40]
    a, b = perturbed.controller("FF-RISE").model, nominal.controller("FF-RISE").model
    np.testing.assert_allclose(a.M(q), b.M(q), rtol=1e-14, atol=0)
    np.testing.assert_allclose(a.C(q, qd) @ qd + a.G(q), b.C(q, qd) @ qd + b.G(q), rtol=1e-14, atol=0)


def test_the_engines_agree_on_a_perturbed_plant():
    task = t3kr.Scenario(1, t3kr.Conditions(duration=DURATION, **PLANT_ERRORS)).task()
    names = ("IRC", "FF-RISE")
    for name, lanes in zip(names, run_lanes([task.prepare(name, seed=2) for name in names]), strict=True):
        single = task.run(name, seed=2)
        assert np.max(np.abs(lanes.q - single.q)) < 1e-9, name
        np.testing.assert_allclose(lanes.payload, single.payload, rtol=1e-12, atol=0)


def test_a_campaign_varying_the_plant_puts_its_lanes_in_one_batch():
    spec = CampaignSpec.from_dict(
        {
            "scenario": 1,
            "controllers": ["IRC"],
            "samples": 3,
            "seed": 5,
            "vary": {
                "payload_mass_error": {"uniform": [-0.2, 0.2]},
                "plant_rear_arm_mass_error": {"uniform": [-0.1, 0.1]},
                "plant_plate_mass_error": {"uniform": [-0.1, 0.1]},
                "rear_arm_inertia_error": {"uniform": [-0.25, 0.25]},
            },
            "fixed": {"duration": 0.1},
        }
    )
    assert spec.roles()["plant_rear_arm_mass_error"] == "plant" and spec.roles()["rear_arm_inertia_error"] == "model"
    prepared = []
    for index in range(spec.samples):
        sample = sample_conditions(spec, index)
        prepared.append(spec.task.build(sample.conditions, sample.parameters).prepare("IRC", seed=sample.noise_seed))
    arm_masses = {run.plant.params.inertias.arm_mass for run in prepared}
    assert len(arm_masses) == spec.samples  # each lane its own true robot ...
    assert len({batch_key(run, {}) for run in prepared}) == 1  # ... in one batch
    assert isinstance(plant_lanes([run.plant for run in prepared]), T3KRLanes)


def test_every_plant_error_has_the_plant_role():
    for name in ("payload_mass_error", *PLANT_ERROR_FIELDS.values()):
        assert CONDITION_ROLES[name] == "plant"


@pytest.mark.parametrize("name", ["payload_mass_error", *PLANT_ERROR_FIELDS.values()])
@pytest.mark.parametrize("value", [-1.0, -1.5, float("nan")])
def test_a_plant_error_at_or_below_minus_one_is_refused_by_name(name, value):
    with pytest.raises(ParameterError, match=name):
        t3kr.Conditions(**{name: value})


def test_another_robot_refuses_the_t3kr_plant_errors():
    robot = t3kr.load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"), end_frame="tip_1")
    waypoints = np.array([[0.0, 0.0], [0.35, -0.15]])
    with pytest.raises(ParameterError, match="plant_forearm_mass_error"):
        t3kr.rest_to_rest_task(robot, waypoints, 0.2, conditions=t3kr.Conditions(plant_forearm_mass_error=0.1))


def test_the_mujoco_plant_carries_the_plant_errors():
    pytest.importorskip("mujoco")
    conditions = t3kr.Conditions(duration=0.1, plant="mujoco")
    nominal = t3kr.Scenario(1, conditions).make_plant()
    heavy = t3kr.Scenario(1, t3kr.Conditions(duration=0.1, plant="mujoco", plant_rear_arm_mass_error=0.25)).make_plant()
    added = heavy.model.body_mass.sum() - nominal.model.body_mass.sum()
    np.testing.assert_allclose(added, 4 * 0.25 * nominal.params.inertias.arm_mass, rtol=1e-9)
