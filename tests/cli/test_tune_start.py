"""`t3kr tune` at its start: the spec's controllers by default, and a failed start leaves `--out` as found."""

import json
import textwrap

import pytest

from t3kr.cli import main

pytest.importorskip("optuna")

REFUSED = ["--sampler", "cmaes", "--max-torque-noise", "5"]  # CMA-ES takes no constraints: refused at the start


@pytest.fixture
def spec(tmp_path):
    path = tmp_path / "train.toml"
    path.write_text(
        textwrap.dedent(
            """
            scenario = 1
            controllers = ["PD", "CT"]
            samples = 1
            seed = 0
            [fixed]
            duration = 0.1
            """
        )
    )
    return path


def test_a_failed_start_leaves_no_folder_and_the_retry_is_not_refused(spec, tmp_path, capsys):
    out = tmp_path / "tuning"
    assert main(["tune", "--train", str(spec), "--trials", "1", *REFUSED, "--out", str(out)]) == 2
    assert "cmaes" in capsys.readouterr().err
    assert not out.exists()
    assert main(["tune", "--train", str(spec), "--trials", "1", "--heldout-samples", "0", "--out", str(out)]) == 0


def test_a_failed_start_keeps_what_the_folder_held(spec, tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    argv = ["tune", "--train", str(spec), "--trials", "1", *REFUSED, "--resume", "--out", str(out)]
    assert main(argv) == 2
    assert [path.name for path in out.iterdir()] == ["notes.txt"] and (out / "notes.txt").read_text() == "mine"


def test_tune_takes_the_specs_controllers_unless_told(spec, tmp_path, capsys):
    out = tmp_path / "tuning"
    assert main(["tune", "--train", str(spec), "--trials", "1", "--heldout-samples", "0", "--out", str(out)]) == 0
    assert sorted(json.loads((out / "gains.json").read_text())) == ["CT", "PD"]
    other = tmp_path / "other"
    argv = ["tune", "--train", str(spec), "--controllers", "PD", "--trials", "1", "--heldout-samples", "0"]
    assert main([*argv, "--out", str(other)]) == 0
    assert sorted(json.loads((other / "gains.json").read_text())) == ["PD"]
    capsys.readouterr()


def test_the_torque_budget_options(spec, tmp_path, capsys):
    base = ["tune", "--train", str(spec), "--controllers", "PD", "--trials", "1", "--heldout-samples", "0"]
    assert main([*base, "--out", str(tmp_path / "default")]) == 0
    tuning = json.loads((tmp_path / "default" / "tuning.json").read_text())
    assert tuning["settings"]["sampler"] == "tpe" and tuning["torque_budget"]["factor"] == 3.0
    assert tuning["torque_budget"]["max_torque_noise_nm"] > 0
    assert "did not reach" not in (tmp_path / "default" / "report.md").read_text()
    for off in (["--no-torque-budget"], ["--max-torque-noise", "none"]):
        out = tmp_path / off[-1].strip("-")
        assert main([*base, *off, "--sampler", "cmaes", "--out", str(out)]) == 0
        assert json.loads((out / "tuning.json").read_text())["torque_budget"]["max_torque_noise_nm"] is None
    assert main([*base, "--max-torque-noise", "2.5", "--max-failed", "3", "--out", str(tmp_path / "abs")]) == 0
    tuning = json.loads((tmp_path / "abs" / "tuning.json").read_text())
    assert tuning["torque_budget"]["max_torque_noise_nm"] == 2.5 and tuning["settings"]["max_failed"] == 3
    with pytest.raises(SystemExit):  # one budget option at a time
        main([*base, "--torque-budget", "2", "--no-torque-budget", "--out", str(tmp_path / "both")])
    capsys.readouterr()
