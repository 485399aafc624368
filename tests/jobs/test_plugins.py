"""`reproduce` with a controller named by its path: its rows, run files and replays carry its `name`."""

import json

import numpy as np

from t3kr.engine.loading import load_closed_loop
from t3kr.experiments.closed_loop_task import run_controller
from t3kr.experiments.run import Run
from t3kr.experiments.scenarios import Conditions
from t3kr.jobs.reproduce import reproduce
from t3kr.model.example_robots import example_path
from t3kr.trajectory import rest_to_rest_moves


def test_reproduce_labels_a_plugin_by_its_name(foreign_controllers, tmp_path):
    path = f"{foreign_controllers}:TestsPd"
    out = tmp_path / "results"
    results = reproduce(
        out,
        seeds=1,
        conditions=Conditions(duration=0.2),
        scenarios=(1,),
        controllers=[path, "PD"],
        figures=False,
        replays=False,
        gains={"tests-pd": {"kp": 900.0}},
    )
    assert set(results["scenarios"]["1"]) == {"tests-pd", "PD"}
    assert results["conditions"]["gains"]["tests-pd"] == {"kp": 900.0, "kd": 100.0}
    assert Run.load(out / "runs" / "s1_tests-pd_seed0.npz").metadata["controller"] == "tests-pd"
    assert "| tests-pd |" in (out / "table.md").read_text()
    assert json.loads((out / "manifest.json").read_text())["config"]["controllers"] == [path, "PD"]


def test_a_closed_loop_robot_runs_a_plugin_by_its_path(foreign_controllers):
    five_bar = load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))
    reference = rest_to_rest_moves(np.array([[0.0, 0.0], [0.2, -0.1]]), 0.05, 1e-3)
    run, residual = run_controller(
        five_bar, f"{foreign_controllers}:TestsPd", reference, 1e-3, gains={"kp": 25.0, "kd": 1.0}
    )
    assert run.metadata["controller"] == "tests-pd"
    assert np.isfinite(run.indices().rmse_j_deg) and residual < 1e-6
