"""`t3kr run`, `campaign`, `tune` and `reproduce` with a controller named by its path, and its errors as one line."""

import json
import os
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from t3kr.cli import main
from t3kr.experiments.run import Run

PATH = "foreign_controllers:TestsPd"


def _spec(tmp_path, controllers, extra="", name="spec.toml"):
    path = tmp_path / name
    path.write_text(
        textwrap.dedent(
            f"""
            scenario = 1
            controllers = {json.dumps(controllers)}
            samples = 2
            seed = 3
            bootstrap_resamples = 100
            {extra}
            [vary]
            noise_std = {{loguniform = [1e-7, 1e-5]}}
            [fixed]
            duration = 0.2
            """
        )
    )
    return path


def test_run_writes_the_plugins_run_file_under_its_label(foreign_controllers, tmp_path, capsys):
    gains = tmp_path / "gains.json"
    gains.write_text(json.dumps({PATH: {"kp": 900.0}}))
    argv = ["run", "--scenario", "1", "--duration", "0.2", "--controller", PATH, "--gains", str(gains)]
    argv += ["--out", str(tmp_path)]
    assert main(argv) == 0
    assert "RMSE_x" in capsys.readouterr().out
    run = Run.load(tmp_path / "s1_tests-pd_seed0.npz")
    assert run.metadata["controller"] == "tests-pd" and run.metadata["gains"]["kp"] == 900.0
    assert run.t[-1] == pytest.approx(0.2)


@pytest.mark.slow
def test_a_campaign_on_a_dask_worker_imports_the_plugin_by_its_path(foreign_controllers, tmp_path, capsys):
    pytest.importorskip("distributed")
    spec = _spec(tmp_path, [PATH, "PD"], extra=f'[gains."{PATH}"]\nkp = 900.0')
    out = tmp_path / "campaign"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1"]) == 0
    report = (out / "report.md").read_text()
    assert "| tests-pd | 2 |" in report and "median ratio to tests-pd" in report
    import pyarrow.parquet as pq

    table = pq.read_table(out / "runs.parquet").to_pylist()
    assert sorted({row["controller"] for row in table}) == ["PD", "tests-pd"]
    assert {row["status"] for row in table} == {"ok"}
    assert all(np.isfinite(row["rmse_x_mm"]) for row in table)
    assert json.loads((out / "spec.json").read_text())["controllers"] == [PATH, "PD"]
    capsys.readouterr()


@pytest.mark.slow
def test_tune_studies_the_plugin_and_labels_its_rows(foreign_controllers, tmp_path, capsys):
    pytest.importorskip("optuna")
    spec = _spec(tmp_path, ["PD"])
    out = tmp_path / "tuning"
    argv = ["tune", "--controllers", PATH, "PD", "--trials", "3", "--sampler", "random", "--train", str(spec)]
    assert main([*argv, "--out", str(out), "--heldout-samples", "2"]) == 0
    assert "| tests-pd | 3 (" in capsys.readouterr().out
    heldout = json.loads((out / "heldout.json").read_text())
    assert heldout["describe"]["tests-pd tuned"]["runs"] == 2
    tuned = json.loads((out / "gains.json").read_text())[PATH]["tuned"]
    assert set(tuned) == {"kp", "kd"}


BAD = {
    "run, module missing": (["run", "--scenario", "1", "--controller", "missing_module:Pd"], "missing_module:Pd"),
    "run, no colon": (["run", "--scenario", "1", "--controller", "foreign_controllers.TestsPd"], "has no ':'"),
    "run, no step": (["run", "--scenario", "1", "--controller", "foreign_controllers:NoStep"], "no method step"),
    "run, syntax error": (["run", "--scenario", "1", "--controller", "broken_syntax:Broken"], "SyntaxError"),
    "run, name not a string": (["run", "--scenario", "1", "--controller", "foreign_controllers:NumberName"], "got 7"),
    "run, gains file": (["run", "--scenario", "1", "--gains", "{tmp}/gains.json"], "'foreign_controllers:Missing'"),
    "reproduce, bad space": (["reproduce", "--controllers", "foreign_controllers:InvertedSpace"], "0 < low < high"),
    "tune, untunable": (["tune", "--controllers", "foreign_controllers:Untunable", "--train", "{tmp}/spec.toml"],
                        "cannot be tuned"),
    "tune, default outside": (["tune", "--controllers", "foreign_controllers:DefaultOutside", "--train",
                               "{tmp}/spec.toml"], "DefaultOutside.kp = 2500.0 is outside"),
    "campaign, no name": (["campaign", "{tmp}/noname.toml", "--out", "{tmp}/c"], "controllers: controller"),
    "campaign, gains of a missing path": (["campaign", "{tmp}/gains.toml", "--out", "{tmp}/c"],
                                          "gains.foreign_controllers:Missing: "),
}  # fmt: skip


@pytest.fixture(scope="module")
def bad_outcomes(plugin_folders, tmp_path_factory):
    """Every case of `BAD`, each its own `t3kr` process (four at a time), the plug-ins on PYTHONPATH."""
    tmp_path = tmp_path_factory.mktemp("bad_plugins")
    (tmp_path / "gains.json").write_text(json.dumps({"foreign_controllers:Missing": {"kp": 1.0}}))
    _spec(tmp_path, ["PD"])
    _spec(tmp_path, ["foreign_controllers:NoName"], name="noname.toml")
    _spec(tmp_path, ["PD"], '[gains."foreign_controllers:Missing"]\nkp = 1.0', name="gains.toml")
    paths = os.pathsep.join([*plugin_folders, *filter(None, [os.environ.get("PYTHONPATH")])])
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "PYTHONPATH": paths}

    def one(case):
        argv = [arg.replace("{tmp}", str(tmp_path)) for arg in BAD[case][0]]
        return subprocess.run([sys.executable, "-m", "t3kr.cli", *argv], capture_output=True, text=True,
                              timeout=300, cwd=tmp_path, env=env)  # fmt: skip

    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(zip(BAD, pool.map(one, BAD), strict=True))


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_broken_plugin_on_the_command_line_is_one_line_naming_it(case, bad_outcomes):
    result = bad_outcomes[case]
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(lines) == 1 and lines[0].startswith("t3kr"), result.stderr
    assert BAD[case][1] in lines[0], lines[0]
