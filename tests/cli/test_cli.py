import json

import pytest

from t3kr.cli import main


@pytest.mark.slow
def test_reproduce_json_has_the_documented_shape(tmp_path, capsys):
    out = tmp_path / "results"
    assert main(["reproduce", "--out", str(out), "--seeds", "1", "--json"]) == 0
    results = json.loads(capsys.readouterr().out)
    for scenario in ("1", "2"):
        for name in ("IRC", "FF-RISE", "FF-ST-SMC"):
            row = results["scenarios"][scenario][name]
            assert row["rmse_x_mm"] > 0 and row["rmse_j_deg"] > 0
            assert len(row["peak_torque_nm"]) == 4
            assert len(row["landing_error_mm"]) == 3
    conditions = results["conditions"]
    assert conditions["saturation"] is False
    assert conditions["control_period_s"] == pytest.approx(1e-3)
    assert conditions["inertia_error"] == 1.25
    assert conditions["noise_std"] > 0
    assert conditions["gains"]["IRC"]["alpha"] == 1.6
    for name in (
        "table.md",
        "table.csv",
        "results.json",
        "fig2_path_s1.png",
        "fig_errors_s2.png",
        "fig_torques_s1.png",
    ):
        assert (out / name).is_file()
    assert len(list((out / "runs").glob("*.npz"))) == 6
    # A second call must not overwrite the results without --overwrite.
    assert main(["reproduce", "--out", str(out), "--seeds", "1"]) == 2
    assert "not empty" in capsys.readouterr().err


def test_run_writes_a_run_file_and_reports_the_indices(tmp_path, capsys):
    assert main(["run", "--scenario", "1", "--controller", "ff-rise", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "RMSE_x" in out and "saturation off" in out
    run_file = tmp_path / "s1_ff-rise_seed0.npz"
    assert run_file.is_file()
    html = tmp_path / "replay.html"
    assert main(["replay", str(run_file), "-o", str(html)]) == 0
    assert html.stat().st_size > 100_000
    assert main(["replay", str(run_file), "-o", str(html)]) == 2  # no silent overwrite
    assert "exists" in capsys.readouterr().err


def test_unknown_controller_is_a_clear_error(tmp_path, capsys):
    assert main(["run", "--scenario", "1", "--controller", "lqr", "--out", str(tmp_path)]) == 2
    assert "unknown controller 'lqr'" in capsys.readouterr().err


def test_info_prints_the_model_summary(capsys):
    assert main(["info"]) == 0
    assert "point closures" in capsys.readouterr().out


@pytest.mark.slow
def test_identify_then_run_with_the_identified_model(tmp_path, capsys):
    folder = tmp_path / "identified"
    assert main(["identify", "--out", str(folder)]) == 0
    assert "parameters.json" in capsys.readouterr().out
    assert (folder / "parameters.json").is_file() and (folder / "validation.png").is_file()
    assert (
        main(
            [
                "run",
                "--scenario",
                "1",
                "--controller",
                "ff-rise",
                "--ff-model",
                "identified",
                "--identified",
                str(folder),
                "--out",
                str(tmp_path / "runs"),
            ]
        )
        == 0
    )
    assert "RMSE_x" in capsys.readouterr().out


def test_a_diverging_controller_is_a_row_of_the_table_not_a_crash(tmp_path):
    from t3kr.experiments.scenarios import Conditions
    from t3kr.jobs.reproduce import reproduce

    # With the torque limit enforced and no reducer, the 4.2 G task is infeasible.
    results = reproduce(
        tmp_path / "out",
        seeds=1,
        conditions=Conditions(saturation=True),
        scenarios=(1,),
        controllers=("IRC", "FF-RISE"),
        replays=False,
        figures=False,
    )
    row = results["scenarios"]["1"]["IRC"]
    assert row["rmse_x_mm"] is None and "diverged at t =" in row["diverged"][0]
    assert "diverged" in (tmp_path / "out" / "table.md").read_text()
    import csv

    with (tmp_path / "out" / "table.csv").open() as handle:
        rows = {row["controller"]: row for row in csv.DictReader(handle)}
    assert rows["IRC"]["status"] == "diverged" and "diverged at t =" in rows["IRC"]["divergence"]
    assert rows["IRC"]["rmse_x_mm"] == ""
    assert (tmp_path / "out" / "runs" / "s1_irc_seed0.npz").is_file()  # the partial run, replayable


def test_a_diverging_run_is_saved_up_to_its_divergence_and_replayable(tmp_path, capsys):
    from t3kr.experiments.run import Run

    # Saturated at 28.9 N·m with no reducer, IRC cannot follow the 4.2 G task.
    assert main(["run", "--scenario", "1", "--saturation", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "diverged at t =" in err and "saved in" in err
    run = Run.load(tmp_path / "s1_irc_seed0.npz")
    diverged = run.metadata["diverged"]
    assert run.t[-1] < diverged["time_s"] + 1e-9 and "diverged at t =" in diverged["message"]
    assert main(["replay", str(tmp_path / "s1_irc_seed0.npz"), "-o", str(tmp_path / "r.html")]) == 0


def test_version_is_the_installed_distributions(capsys):
    from importlib.metadata import version

    import t3kr

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"t3kr {version('t3kr')}"
    assert t3kr.__version__ == version("t3kr")


@pytest.mark.parametrize(
    "failure",
    [
        OSError(28, "No space left on device"),
        PermissionError(13, "Permission denied"),
        NotADirectoryError(20, "Not a directory"),
        MemoryError(),
        KeyboardInterrupt(),
    ],
    ids=["disk full", "no permission", "not a directory", "out of memory", "interrupt"],
)
def test_any_file_system_failure_or_interrupt_is_one_line_and_exit_2(monkeypatch, capsys, failure):
    import t3kr.cli.commands as commands

    def fail(args):
        raise failure

    monkeypatch.setattr(commands, "_info", fail)
    assert main(["info"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("t3kr info: ")


def test_presets_and_effect_options_reach_the_conditions():
    from t3kr.cli.commands import _conditions, build_parser
    from t3kr.experiments.presets import preset_conditions

    parser = build_parser()
    paper = _conditions(parser.parse_args(["reproduce"]))
    assert paper == preset_conditions("paper")
    realistic = _conditions(parser.parse_args(["reproduce", "--preset", "realistic"]))
    assert realistic == preset_conditions("realistic")
    custom = _conditions(
        parser.parse_args(
            [
                "run",
                "--scenario",
                "1",
                "--preset",
                "realistic",
                "--no-saturation",
                "--friction-coulomb",
                "2",
                "--disturbance-force",
                "10",
                "0",
                "0",
                "--payloads",
                "0.5",
                "1",
                "2",
                "--estimator-term",
                "held",
                "--feedforward-offset",
                "0.5",
                "--delay-periods",
                "0",
                "--encoder-bits",
                "18",
            ]
        )
    )
    assert not custom.saturation and custom.friction_coulomb == 2.0 and custom.gear_ratio == 12.0
    assert custom.disturbance_force == (10.0, 0.0, 0.0) and custom.payload_masses == (0.5, 1.0, 2.0)
    assert custom.estimator_input_term == "held" and custom.feedforward_offset == 0.5
    assert custom.delay_periods == 0 and custom.encoder_bits == 18


def test_reproduce_realistic_states_its_conditions(tmp_path, capsys):
    out = tmp_path / "results"
    args = ["reproduce", "--preset", "realistic", "--out", str(out), "--seeds", "1", "--controllers", "IRC"]
    assert main([*args, "--json"]) == 0
    results = json.loads(capsys.readouterr().out)
    conditions = results["conditions"]
    assert conditions["preset"] == "realistic" and conditions["gear_ratio"] == 12.0
    assert conditions["saturation"] is True and conditions["delay_periods"] == 1
    assert conditions["encoder_quantum_rad"] > 0 and conditions["friction_coulomb"] > 0
    assert results["scenarios"]["1"]["IRC"]["rmse_x_mm"] > 0
    table = (out / "table.md").read_text()
    assert "Preset realistic" in table and "input term previous" in table and "drive delay 1" in table


def test_reproduce_and_run_take_a_duration_for_a_quick_smoke_run(tmp_path, capsys):
    from t3kr.experiments.run import Run

    out = tmp_path / "smoke"
    assert main(["reproduce", "--out", str(out), "--seeds", "1", "--duration", "0.2"]) == 0
    run = Run.load(out / "runs" / "s2_irc_seed0.npz")
    assert run.t[-1] == pytest.approx(0.2) and run.metadata["conditions"]["duration"] == 0.2
    assert main(["run", "--scenario", "1", "--duration", "0.1", "--out", str(tmp_path)]) == 0
    assert Run.load(tmp_path / "s1_irc_seed0.npz").t[-1] == pytest.approx(0.1)
    for bad in ("0", "-1"):
        with pytest.raises(SystemExit) as stopped:
            main(["run", "--scenario", "1", "--duration", bad, "--out", str(tmp_path / "bad")])
        assert stopped.value.code == 2 and "--duration" in capsys.readouterr().err
