"""`t3kr leaderboard` end to end on a tiny board: records, resume, and the spec's errors."""

import json

import pytest

pytest.importorskip("optuna")

from t3kr.cli import main  # noqa: E402
from t3kr.errors import OutputExistsError, ParameterError  # noqa: E402
from t3kr.experiments.leaderboard import load_leaderboard  # noqa: E402
from t3kr.jobs import leaderboard as runner_module  # noqa: E402
from t3kr.jobs.leaderboard import run_leaderboard  # noqa: E402

TRAIN = """
scenario = 1
controllers = ["IRC"]
samples = 2
seed = 0
preset = "paper"
[vary]
noise_std = {loguniform = [1e-7, 1e-5]}
[fixed]
duration = 0.2
"""

BOARD = """
description = "tiny"
controllers = ["IRC", "FF-RISE"]
reference = "FF-RISE"
seeds = 2
trials = 2
heldout_samples = 3
[tuning]
sampler = "random"
[boards.s1]
base = "train.toml"
"""


def write_spec(folder, text=BOARD, train=TRAIN):
    (folder / "train.toml").write_text(train)
    (folder / "board.toml").write_text(text)
    return folder / "board.toml"


def test_a_tiny_leaderboard_writes_a_complete_record(tmp_path):
    record = run_leaderboard(write_spec(tmp_path), tmp_path / "out")
    out = tmp_path / "out"
    assert json.loads((out / "manifest.json").read_text())["complete"] is True
    board = record["boards"]["s1"]
    # 2 entries × (2 seeds tuned + defaults) × 3 held-out conditions
    rows = (out / "s1" / "heldout.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 3 * 3
    assert set(board["entries"]) == {"IRC · tuned", "IRC · defaults", "FF-RISE · tuned", "FF-RISE · defaults"}
    assert sorted(row["rank"] for row in board["entries"].values()) == [1, 2, 3, 4]
    assert board["reference"] == "FF-RISE · tuned"
    for seeds in board["tuning"].values():
        assert set(seeds) == {0, 1}
        assert all(row["completed"] + row["failed"] >= 2 or row["reached_trials"] is False for row in seeds.values())
    budget = board["torque_budget"]["max_torque_noise_nm"]
    assert budget > 0 and board["torque_budget"]["reference"] == "FF-RISE"
    studies = list((out / "s1" / "tuning").glob("*/seed_*/results/tuning.json"))
    assert len(studies) == 2
    for study in studies:  # one budget for all
        assert json.loads(study.read_text())["torque_budget"]["max_torque_noise_nm"] == budget
    for name in ("report.md", "leaderboard.json", "s1/ecdf.png", "s1/wins.png", "s1/best_so_far.png"):
        assert (out / name).stat().st_size > 0
    assert "| rank | entry |" in (out / "report.md").read_text()
    assert record["provenance"]["commit"] is None or len(record["provenance"]["commit"]) == 40


def test_an_interrupted_leaderboard_resumes_without_redoing_its_studies(tmp_path, monkeypatch):
    spec = write_spec(tmp_path)
    fresh = run_leaderboard(spec, tmp_path / "fresh")
    real = runner_module._evaluate_board

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner_module, "_evaluate_board", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_leaderboard(spec, tmp_path / "out")
    assert (tmp_path / "out.partial" / "s1" / "tuning").is_dir()
    monkeypatch.setattr(runner_module, "_evaluate_board", real)
    told = []
    import t3kr.experiments.tuning.runner as tuning_runner

    original = tuning_runner._tell
    monkeypatch.setattr(tuning_runner, "_tell", lambda *a: (told.append(a), original(*a)))
    resumed = run_leaderboard(spec, tmp_path / "out", resume=True)
    assert told == []  # every study had its budget: none was run again
    for name, row in fresh["boards"]["s1"]["entries"].items():
        again = resumed["boards"]["s1"]["entries"][name]
        assert again["median_rmse_x_mm"] == pytest.approx(row["median_rmse_x_mm"], rel=1e-9)
    with pytest.raises(OutputExistsError):
        run_leaderboard(spec, tmp_path / "out")


def test_the_spec_is_checked(tmp_path):
    spec = write_spec(tmp_path)
    loaded = load_leaderboard(spec)
    assert [entry.label for entry in loaded.entries] == ["IRC", "FF-RISE"]
    assert loaded.heldout_seed_of("s1") == 1000
    bad = {
        "unknown key 'sed'": "sed = 1\n" + BOARD,
        "reference 'PD'": BOARD.replace('reference = "FF-RISE"', 'reference = "PD"'),
        "is the training seed": "heldout_seed = 0\n" + BOARD,
        "boards.s2": BOARD + '[boards.s2]\nbase = "train.toml"\nscenario = 7\n',
        "seeds": BOARD.replace("seeds = 2", "seeds = 0"),
    }
    for message, text in bad.items():
        with pytest.raises(ParameterError, match=message):
            load_leaderboard(write_spec(tmp_path, text))


def test_a_board_merges_its_vary_into_its_base(tmp_path):
    text = BOARD + '[boards.s2]\nbase = "train.toml"\nscenario = 2\nvary = {inertia_error = {uniform = [1.0, 1.2]}}\n'
    loaded = load_leaderboard(write_spec(tmp_path, text))
    assert set(loaded.boards["s2"]["vary"]) == {"noise_std", "inertia_error"}
    assert loaded.training_spec("s2").scenario == 2


def test_an_entry_with_its_own_conditions(tmp_path):
    text = BOARD.replace('["IRC", "FF-RISE"]', '["FF-RISE"]').replace("seeds = 2", "seeds = 1")
    text += '[[entries]]\nlabel = "FF-RISE (Codourey)"\ncontroller = "FF-RISE"\nfixed = {ff_model = "codourey"}\n'
    record = run_leaderboard(write_spec(tmp_path, text), tmp_path / "out")
    entries = record["boards"]["s1"]["entries"]
    assert {"FF-RISE (Codourey) · tuned", "FF-RISE · tuned"} <= set(entries)
    assert (tmp_path / "out" / "s1" / "tuning" / "ff_rise_codourey" / "seed_0").is_dir()
    plain, codourey = entries["FF-RISE · defaults"], entries["FF-RISE (Codourey) · defaults"]
    assert plain["median_rmse_x_mm"] != pytest.approx(codourey["median_rmse_x_mm"], rel=1e-6)


def test_the_command(tmp_path, capsys):
    spec = write_spec(tmp_path, BOARD.replace("seeds = 2", "seeds = 1"))
    assert main(["leaderboard", str(spec), "--out", str(tmp_path / "out")]) == 0
    assert "# Leaderboard" in capsys.readouterr().out
    assert main(["leaderboard", str(spec), "--out", str(tmp_path / "out")]) == 2
    assert "--overwrite" in capsys.readouterr().err


def test_an_identified_entry_takes_its_model_per_board(tmp_path):
    from t3kr.identification.result import THETA_NAMES

    from t3kr.jobs.leaderboard import entry_conditions

    folder = tmp_path / "identified"
    folder.mkdir()
    theta = [0.1 * (i + 1) for i in range(len(THETA_NAMES))]
    (folder / "parameters.json").write_text(json.dumps({"names": list(THETA_NAMES), "theta": theta, "conditions": {}}))
    text = BOARD + '[[entries]]\nlabel = "FF-RISE (identified)"\ncontroller = "FF-RISE"\nidentified = "identified"\n'
    spec = load_leaderboard(write_spec(tmp_path, text))
    entry = spec.entries[-1]
    assert entry.group == "ff_rise_identified"
    fixed = entry_conditions(entry, "s1")
    assert fixed["ff_model"] == "identified" and fixed["identified_friction"] is None
    assert fixed["identified_theta"] == pytest.approx(tuple(theta))
    missing = text.replace('identified = "identified"', 'identified = {s1 = "nowhere"}')
    with pytest.raises(ParameterError, match="nowhere does not exist"):
        load_leaderboard(write_spec(tmp_path, missing))
    with pytest.raises(ParameterError, match="one per board"):
        load_leaderboard(write_spec(tmp_path, text.replace('identified = "identified"', "identified = 3")))
