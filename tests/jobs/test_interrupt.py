"""Ctrl-C during `t3kr reproduce`: the folder is marked incomplete, `--resume` finishes it.

A short setting (one controller, twelve seeds, 250 Hz, both scenarios: 24 runs): SIGINT
is sent as soon as the first run file appears, while the others are still to do (with fewer
runs a fast machine finished the job before the signal arrived). The output folder must not exist, its
`.partial` sibling must say it is incomplete, and `--resume` must finish it without
redoing the finished runs, with the same tables as an uninterrupted call.
"""

import json
import signal
import subprocess
import sys
import time

import pytest

from t3kr.cli import main
from t3kr.experiments.records import verify


def _finished(folder):
    """The run files under their final names (a write in progress has a hidden temporary name)."""
    return [path for path in folder.glob("runs/*.npz") if not path.name.startswith(".")]


SEEDS = 12
RUNS = 2 * SEEDS  # both scenarios
ARGS = ["reproduce", "--seeds", str(SEEDS), "--controllers", "PD", "--control-rate", "250"]


@pytest.mark.slow
def test_sigint_leaves_an_incomplete_folder_that_resume_finishes(tmp_path, capsys):
    out = tmp_path / "results"
    staging = tmp_path / "results.partial"
    command = [sys.executable, "-m", "t3kr.cli", *ARGS, "--out", str(out)]
    # A shell that starts a job in the background (`cmd &`) leaves SIGINT ignored in it, and Python
    # then installs no KeyboardInterrupt handler: give the child the default disposition back.
    process = subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 600
    while not _finished(staging):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "no run file written in 600 s"
        time.sleep(0.01)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=300)
    assert process.returncode == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "interrupted" in err and "--resume" in err
    assert not out.exists()
    manifest = json.loads((staging / "manifest.json").read_text())
    assert manifest["complete"] is False and (staging / "INCOMPLETE.txt").is_file()
    finished = {path.name: path.stat().st_mtime_ns for path in _finished(staging)}
    assert 1 <= len(finished) < RUNS

    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=900)
    assert resumed.returncode == 0, resumed.stderr
    assert not staging.exists() and verify(out) == []
    for name, mtime in finished.items():
        assert (out / "runs" / name).stat().st_mtime_ns == mtime, f"{name} was run again"
    assert len(_finished(out)) == RUNS

    reference = tmp_path / "uninterrupted"
    assert main([*ARGS, "--out", str(reference)]) == 0
    capsys.readouterr()
    for table in ("table.csv", "table.md"):
        assert (out / table).read_text() == (reference / table).read_text()
