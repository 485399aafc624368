"""Campaigns on any task: `task = "module:callable"`, `[robot]` with `[task]`, and the true plant varied by name."""

import dataclasses
import json
import textwrap
from pathlib import Path

import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.campaign import load_spec, run_campaign
from t3kr.experiments.campaign.runner import plan_batches, run_batch
from t3kr.experiments.campaign.sampling import Distribution
from t3kr.experiments.campaign.spec import CampaignSpec
from t3kr.experiments.campaign.task_source import CONDITION_ROLES
from t3kr.experiments.conditions import Conditions
from t3kr.experiments.tuning.objective import evaluate
from t3kr.experiments.tuning.training import draw_samples

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "campaign_five_bar.toml"
ROBOT = {
    "urdf": "urdf/examples/five_bar.urdf",
    "closures": "urdf/examples/five_bar_3d.yaml",
    "end_frame": "tip_1",
}
TASK = {"kind": "rest_to_rest", "waypoints": [[0.0, 0.0], [0.35, -0.15], [0.0, 0.0]], "move_time": 0.2, "dwell": 0.02}
BASE = {"controllers": ["PD", "CT"], "samples": 2, "seed": 0, "fixed": {"plant_step": 2.5e-4, "noise_std": 0.0}}

TASKS_MODULE = """
import numpy as np
import t3kr
from t3kr.model.example_robots import example_path

ROBOT = t3kr.load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"), end_frame="tip_1")


def five_bar(distal_scale=1.0, speed=1.0, conditions=None):
    task = t3kr.rest_to_rest_task(
        ROBOT, [[0.0, 0.0], [0.3, 0.1]], move_time=0.2 / speed, conditions=conditions,
        parameters={"link_mass_scale.distal_1": distal_scale},
    )
    roles = {"distal_scale": "plant", "speed": "task"}
    return t3kr.Task(**{**{f: getattr(task, f) for f in task.__dataclass_fields__}, "parameter_roles": roles})


def needs_mass(mass):
    return five_bar()


def not_a_task(scale=1.0):
    return {"scale": scale}


def broken(scale=1.0):
    raise RuntimeError("no robot here")
"""


def robot_spec(**changes) -> CampaignSpec:
    return CampaignSpec.from_dict({**BASE, "robot": ROBOT, "task": TASK, **changes}, base=ROOT)


@pytest.fixture
def tasks_module(tmp_path, monkeypatch):
    (tmp_path / "campaign_test_tasks.py").write_text(TASKS_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    return "campaign_test_tasks"


def rows_of(spec: CampaignSpec) -> list[dict]:
    return [row for batch in plan_batches(spec, done=set()) for row in run_batch(spec, batch)]


def test_the_five_bar_example_validates_and_its_varied_link_mass_changes_the_results():
    spec = load_spec(EXAMPLE)
    assert spec.scenario is None and spec.task.kind == "rest_to_rest" and spec.controllers == ("PD", "CT")
    assert spec.roles()["link_mass_scale.distal_1"] == "plant" and spec.roles()["noise_std"] == "sensor"
    by_scale = {}
    for scale in (1.0, 1.6):  # the example's [vary] entry, drawn at one value each time
        short = dataclasses.replace(
            spec,
            samples=1,
            vary={"link_mass_scale.distal_1": Distribution("choice", (scale,))},
            fixed={**spec.fixed, "duration": 0.4, "noise_std": 0.0, "payload_mass": 0.0},
        )
        rows = rows_of(short)
        assert [row["status"] for row in rows] == ["ok"] * 2, rows
        assert all(row["link_mass_scale.distal_1"] == scale for row in rows)
        by_scale.update({(row["controller"], scale): row["rmse_x_mm"] for row in rows})
    assert by_scale[("CT", 1.6)] > 5 * by_scale[("CT", 1.0)]  # the model does not know the heavier link
    assert by_scale[("PD", 1.6)] != by_scale[("PD", 1.0)]
    assert all(row["max_landing_error_mm"] != row["max_landing_error_mm"] for row in rows)  # NaN: nothing thrown


def test_every_conditions_field_says_what_it_shapes():
    assert set(CONDITION_ROLES) == {field.name for field in dataclasses.fields(Conditions)}
    assert set(CONDITION_ROLES.values()) == {"plant", "model", "sensor", "drive", "controller", "task"}
    assert CONDITION_ROLES["friction_coulomb"] == "plant" and CONDITION_ROLES["inertia_error"] == "model"


def test_the_spec_written_to_the_folder_reads_back_as_the_same_spec():
    spec = robot_spec(vary={"payload_mass": {"uniform": [0.0, 0.1]}})
    again = CampaignSpec.from_dict(json.loads(json.dumps(spec.as_dict())))
    assert again.as_dict() == spec.as_dict() and again.task == spec.task


def test_a_task_callable_gets_its_parameters_and_the_conditions(tasks_module):
    spec = CampaignSpec.from_dict(
        {**BASE, "task": f"{tasks_module}:five_bar", "vary": {"distal_scale": {"choice": [1.0, 1.5]}},
         "fixed": {**BASE["fixed"], "speed": 2.0}}
    )  # fmt: skip
    assert spec.roles() == {"distal_scale": "plant", "speed": "task", "plant_step": "plant", "noise_std": "sensor"}
    rows = rows_of(spec)
    assert [row["status"] for row in rows] == ["ok"] * 4, rows
    assert len({row["rmse_x_mm"] for row in rows if row["controller"] == "CT"}) == 2


def test_the_t3kr_scenario_varies_its_true_body_masses_and_its_speed():
    spec = CampaignSpec.from_dict(
        {"scenario": 1, "controllers": ["IRC"], "samples": 2, "seed": 0, "fixed": {"duration": 0.05},
         "vary": {"mass_scale.rear_arms": {"uniform": [0.8, 1.2]}, "acceleration_g": {"uniform": [3.0, 4.2]}}}
    )  # fmt: skip
    assert spec.roles()["mass_scale.rear_arms"] == "plant" and spec.roles()["acceleration_g"] == "task"
    rows = rows_of(spec)
    assert [row["status"] for row in rows] == ["ok", "ok"] and rows[0]["rmse_x_mm"] != rows[1]["rmse_x_mm"]


def test_tuning_samples_run_on_the_five_bar():
    samples = draw_samples(robot_spec(vary={"link_mass_scale.crank_1": {"uniform": [0.9, 1.1]}}))
    assert samples[0].scenario is None and "link_mass_scale.crank_1" in samples[0].parameters
    result = evaluate("PD", {}, samples)
    assert result.diverged is None and len(result.rmse_x_mm) == 2 and result.rmse_x_mm[0] != result.rmse_x_mm[1]


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"vary": {"link_mass": {"uniform": [1, 2]}}}, r"vary.link_mass: unknown .* link_mass_scale.distal_1"),
        ({"vary": {"link_mass_scale.tip_1": {"uniform": [1, 2]}}}, "vary.link_mass_scale.tip_1: unknown"),
        ({"vary": {"link_mass_scale.crank_1": {"uniform": [-1, 2]}}}, "vary.link_mass_scale.crank_1: .*reaches -1"),
        ({"fixed": {"payload_mass": -0.1}}, r"fixed.payload_mass must be >= 0, got -0.1"),
        ({"robot": {"closures": ROBOT["closures"]}}, "robot.urdf: required key missing"),
        ({"robot": {**ROBOT, "urdf": "nowhere.urdf"}}, "robot.urdf: no file 'nowhere.urdf'"),
        ({"robot": {**ROBOT, "closures": "none.yaml"}}, "robot.closures: no file 'none.yaml'"),
        ({"robot": {**ROBOT, "mesh": "x"}}, "robot.mesh: unknown key; valid: urdf, closures, end_frame"),
        ({"robot": {**ROBOT, "end_frame": "hand"}}, "robot: .*end frame 'hand' is not in the model"),
        ({"scenario": 1}, "scenario and task: both given"),
        ({"task": {**TASK, "waypoints": [[0.0, 0.0, 0.0], [0.1, 0.1, 0.1]]}}, "task.waypoints: row 0 .* expected 2"),
        ({"task": {**TASK, "waypoints": [[0.0, 0.0]]}}, "task.waypoints: expected at least two rows"),
        ({"task": {**TASK, "move_time": -0.5}}, r"task.move_time must be > 0 s, got -0.5"),
        ({"task": {**TASK, "dwell": -1}}, r"task.dwell must be >= 0 s, got -1"),
        ({"task": {k: v for k, v in TASK.items() if k != "move_time"}}, "task.move_time: required key missing"),
        ({"task": {**TASK, "kind": "circle"}}, "task.kind: expected one of rest_to_rest, got 'circle'"),
        ({"task": {**TASK, "speed": 2}}, "task.speed: unknown key"),
        ({"vary": {"friction_coulomb": {"uniform": [0, 1]}}}, "vary.friction_coulomb: a condition of the T3KR's"),
        ({"fixed": {"rear_arm_inertia_error": 0.1}}, "fixed.rear_arm_inertia_error: a condition of the T3KR's"),
        ({"preset": "realistic"}, "preset.friction_coulomb: a condition of the T3KR's scenarios only"),
    ],
)
def test_bad_robot_specs_are_one_line_errors_naming_the_key(changes, match):
    with pytest.raises(ParameterError, match=match) as error:
        robot_spec(**changes)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize(
    ("document", "match"),
    [
        ({"task": "no_such_package.tasks:five_bar"}, "task = 'no_such_package.tasks:five_bar': cannot import"),
        ({"task": "just_a_name"}, "task: expected 'package.module:callable', got 'just_a_name'"),
        ({"task": "{module}:missing"}, "task = '{module}:missing': '{module}' has no callable 'missing'"),
        ({"task": "{module}:not_a_task"}, "task = '{module}:not_a_task' returned dict, expected a t3kr.Task"),
        ({"task": "{module}:broken"}, "task = '{module}:broken' failed .*RuntimeError: no robot here"),
        ({"task": "{module}:needs_mass"}, "task = '{module}:needs_mass' failed"),
        ({"task": "{module}:five_bar", "vary": {"mass": {"uniform": [1, 2]}}}, "vary.mass: unknown .* distal_scale"),
        ({"task": "{module}:five_bar", "robot": ROBOT}, r"task: with a \[robot\] table, expected a \[task\] table"),
        ({"robot": ROBOT}, r"robot: a \[robot\] table needs a \[task\] table"),
        ({"task": TASK}, r"task: a \[task\] table needs a \[robot\] table"),
        ({"scenario": 1, "robot": ROBOT, "task": TASK}, "scenario and task: both given"),
        ({"scenario": 1, "vary": {"mass_scale.arms": {"uniform": [1, 2]}}}, "vary.mass_scale.arms: unknown .* plate"),
        ({}, r"scenario: required key missing .*\(or task = "),
    ],
)
def test_bad_task_sources_are_one_line_errors_naming_the_key(tasks_module, document, match):
    document = json.loads(json.dumps(document).replace("{module}", tasks_module))
    with pytest.raises(ParameterError, match=match.replace("{module}", tasks_module)) as error:
        CampaignSpec.from_dict({**BASE, **document}, base=ROOT)
    assert "\n" not in str(error.value)


@pytest.mark.slow
def test_a_five_bar_campaign_on_two_workers_reports_which_quantities_are_the_plants(tmp_path):
    text = EXAMPLE.read_text().replace("samples = 64", "samples = 4").replace("move_time = 0.6", "move_time = 0.2")
    text += textwrap.dedent(
        """
        duration = 0.3
        "model_link_mass_scale.distal_2" = 1.1
        """
    )
    text = text.replace('"../urdf/examples/', f'"{ROOT / "urdf" / "examples"}/')
    path = tmp_path / "five_bar.toml"
    path.write_text(text)
    spec = load_spec(path)
    result = run_campaign(spec, tmp_path / "out", workers=2)
    assert result.table.num_rows == 8 and set(result.table.column("status").to_pylist()) == {"ok"}
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["plant_varied"] == ["link_mass_scale.distal_1", "payload_mass"]
    assert summary["model_varied"] == ["model_link_mass_scale.crank_1", "model_link_mass_scale.crank_2"]
    assert summary["roles"]["model_link_mass_scale.distal_2"] == "model" and summary["task"].startswith("rest_to_rest")
    report = (tmp_path / "out" / "report.md").read_text()
    assert report.startswith("# Campaign: rest_to_rest on five_bar.urdf, 4 samples × 2 controllers")
    assert (
        "the true plant: `link_mass_scale.distal_1`, `payload_mass`; the controllers' model: "
        "`model_link_mass_scale.crank_1`, `model_link_mass_scale.crank_2`; the sensor: `noise_std`"
    ) in report
