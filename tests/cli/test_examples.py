"""Each example runs on a shortened setting (one controller)."""

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", ["throw_at_4g", "throw_at_9g"])
def test_example_runs(name, capsys):
    assert load(name).main(["--controllers", "irc"]) == 0
    out = capsys.readouterr().out
    assert "| irc |" in out


@pytest.mark.parametrize(("name", "options"), [("five_bar", ["--closure", "6d"]), ("delta3", [])])
def test_closed_loop_examples_run_and_write_a_replay(name, options, tmp_path, capsys):
    replay = tmp_path / f"{name}.html"
    argv = [
        *options,
        "--controllers",
        "FF-RISE",
        "--move-time",
        "0.1",
        "--replay",
        str(replay),
        "--save",
        str(tmp_path),
    ]
    assert load(name).main(argv) == 0
    out = capsys.readouterr().out
    assert "| FF-RISE |" in out and "energy drift" in out
    assert replay.stat().st_size > 10_000
    assert list(tmp_path.glob("*.npz"))


def test_plot_example_writes_its_figure(tmp_path, capsys):
    out = tmp_path / "errors.png"
    assert load("plot_tracking_errors").main(["--controllers", "irc", "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert "IRC: RMSE_x" in capsys.readouterr().out
