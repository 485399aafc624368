"""The front door: a controller written outside the toolkit, on a robot of someone's files, with a
task of its own, through `t3kr run`, `t3kr campaign` and `t3kr tune` by one spec and nothing else."""

import json
import shutil
import textwrap

import numpy as np
import pytest

from t3kr.cli import main
from t3kr.experiments.run import Run
from t3kr.model.example_robots import example_path

PATH = "foreign_controllers:TestsPd"


@pytest.fixture
def spec(tmp_path):
    """A spec over a copy of the five-bar's files under names nobody here wrote (the package's are not used)."""
    robot = tmp_path / "their_robot"
    robot.mkdir()
    shutil.copy(example_path("five_bar.urdf"), robot / "linkage.urdf")
    shutil.copy(example_path("five_bar_3d.yaml"), robot / "linkage.yaml")
    path = tmp_path / "experiment.toml"
    path.write_text(
        textwrap.dedent(
            f"""
            controllers = ["{PATH}", "PD"]
            samples = 2
            seed = 1
            bootstrap_resamples = 100

            [robot]
            urdf = "their_robot/linkage.urdf"
            closures = "their_robot/linkage.yaml"
            end_frame = "tip_1"

            [task]
            kind = "rest_to_rest"
            waypoints = [[0.0, 0.0], [0.3, -0.1], [0.0, 0.0]]
            move_time = 0.3
            dwell = 0.05

            [gains."{PATH}"]
            kp = 100.0
            kd = 2.0

            [vary]
            "link_mass_scale.distal_1" = {{uniform = [0.7, 1.6]}}

            [fixed]
            plant_step = 2.5e-4
            """
        )
    )
    return path


def test_run_takes_the_specs_task_robot_and_plugin(foreign_controllers, spec, tmp_path, capsys):
    out = tmp_path / "runs"
    assert main(["run", "--spec", str(spec), "--sample", "1", "--out", str(out)]) == 0
    assert "tests-pd: RMSE_x" in capsys.readouterr().out
    run = Run.load(out / "experiment_sample1_tests-pd.npz")
    assert run.metadata["controller"] == "tests-pd" and run.metadata["gains"] == {"kp": 100.0, "kd": 2.0}
    assert run.q.shape[1] == 2 and np.isfinite(run.indices().rmse_x_mm)
    shutil.rmtree(spec.parent / "their_robot")  # the run file carries its robot: it replays without the files
    assert main(["replay", str(out / "experiment_sample1_tests-pd.npz"), "-o", str(tmp_path / "r.html")]) == 0


@pytest.mark.slow
def test_campaign_and_tune_take_the_same_spec(foreign_controllers, spec, tmp_path, capsys):
    pytest.importorskip("distributed")
    pytest.importorskip("optuna")
    campaign = tmp_path / "campaign"
    assert main(["campaign", str(spec), "--out", str(campaign), "--workers", "1"]) == 0
    import pyarrow.parquet as pq

    rows = pq.read_table(campaign / "runs.parquet").to_pylist()
    assert sorted(row["controller"] for row in rows) == ["PD", "PD", "tests-pd", "tests-pd"]
    assert {row["status"] for row in rows} == {"ok"}
    assert "link_mass_scale.distal_1" in json.loads((campaign / "summary.json").read_text())["plant_varied"]
    tuning = tmp_path / "tuning"
    argv = ["tune", "--train", str(spec), "--controllers", "tests-pd", "--trials", "3", "--sampler", "random"]
    assert main([*argv, "--heldout-samples", "2", "--out", str(tuning)]) == 0
    tuned = json.loads((tuning / "gains.json").read_text())[PATH]["tuned"]  # named by its label in the spec
    assert set(tuned) == {"kp", "kd"}
    capsys.readouterr()


@pytest.mark.parametrize(
    ("extra", "match"),
    [(["--seed", "7"], "--seed"), (["--noise", "1e-3"], "--noise"), (["--preset", "realistic"], "--preset")],
)
def test_run_with_a_spec_refuses_the_options_the_spec_gives(foreign_controllers, spec, tmp_path, capsys, extra, match):
    assert main(["run", "--spec", str(spec), *extra, "--out", str(tmp_path / "runs")]) == 2
    assert match in capsys.readouterr().err and not (tmp_path / "runs").exists()


def test_a_sample_needs_a_spec(tmp_path, capsys):
    assert main(["run", "--scenario", "1", "--sample", "3", "--out", str(tmp_path)]) == 2
    assert "--sample 3: only with --spec" in capsys.readouterr().err
