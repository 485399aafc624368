"""Bad inputs on the command line: each ends in one line on stderr and exit status 2, no traceback.

Every case runs `t3kr` in a subprocess, as a user would; all of them fail before any
simulation (option types, the budget, the output folder and input files are checked first).
"""

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

GOOD_RUN = ["run", "--scenario", "1"]


def _files(tmp):
    (tmp / "empty.npz").write_bytes(b"")
    (tmp / "text.npz").write_text("not a run\n")
    (tmp / "truncated.npz").write_bytes(b"PK\x03\x04" + b"\x00" * 40)
    (tmp / "a_file").write_text("x")
    (tmp / "folder.npz").mkdir()
    (tmp / "user").mkdir()
    (tmp / "user" / "notes.txt").write_text("mine")
    gains = {
        "bool": {"IRC": {"lam": True}},
        "string": {"IRC": {"lam": "150"}},
        "null": {"IRC": {"lam": None}},
        "nested": {"IRC": {"lam": [[1, 2]]}},
        "toplist": [1, 2],
        "unknown": {"IRC": {"nope": 1.0}},
        "badcontroller": {"LQR": {"lam": 1.0}},
    }
    for name, content in gains.items():
        (tmp / f"gains_{name}.json").write_text(json.dumps(content))
    (tmp / "gains_broken.json").write_text("{not json")
    (tmp / "ident").mkdir()
    (tmp / "ident" / "parameters.json").write_text("[1, 2, 3]")


CASES = {
    # option values
    "scenario out of choices": GOOD_RUN[:2] + ["3"],
    "unknown command": ["frobnicate"],
    "control rate huge": GOOD_RUN + ["--control-rate", "1e12"],
    "control rate nan": GOOD_RUN + ["--control-rate", "nan"],
    "control rate negative": GOOD_RUN + ["--control-rate", "-100"],
    "control rate over the memory budget": GOOD_RUN + ["--control-rate", "900000"],
    "control rate not a number": GOOD_RUN + ["--control-rate", "fast"],
    "seed negative": GOOD_RUN + ["--seed", "-1"],
    "seed not an integer": GOOD_RUN + ["--seed", "1.5"],
    "noise negative": GOOD_RUN + ["--noise", "-1e-6"],
    "noise infinite": GOOD_RUN + ["--noise", "inf"],
    "inertia error zero": GOOD_RUN + ["--inertia-error", "0"],
    "gear ratio negative": GOOD_RUN + ["--gear-ratio", "-2"],
    "unknown controller": GOOD_RUN + ["--controller", "lqr"],
    "seeds zero": ["reproduce", "--seeds", "0"],
    "seeds negative": ["reproduce", "--seeds", "-3"],
    "seeds over the time budget": ["reproduce", "--seeds", "10000"],
    "reproduce unknown controller": ["reproduce", "--controllers", "LQR"],
    "fps zero": ["replay", "{tmp}/empty.npz", "--fps", "0"],
    # input files
    "replay missing file": ["replay", "{tmp}/missing.npz", "-o", "{tmp}/r.html"],
    "replay empty file": ["replay", "{tmp}/empty.npz", "-o", "{tmp}/r.html"],
    "replay text file": ["replay", "{tmp}/text.npz", "-o", "{tmp}/r.html"],
    "replay truncated zip": ["replay", "{tmp}/truncated.npz", "-o", "{tmp}/r.html"],
    "replay a folder": ["replay", "{tmp}/folder.npz", "-o", "{tmp}/r.html"],
    "gains missing": GOOD_RUN + ["--out", "{tmp}/o", "--gains", "{tmp}/nope.json"],
    "gains broken json": GOOD_RUN + ["--out", "{tmp}/o", "--gains", "{tmp}/gains_broken.json"],
    "gain boolean": GOOD_RUN + ["--out", "{tmp}/o", "--gains", "{tmp}/gains_bool.json"],
    "gain string": GOOD_RUN + ["--out", "{tmp}/o", "--gains", "{tmp}/gains_string.json"],
    "gain null": GOOD_RUN + ["--out", "{tmp}/o", "--gains", "{tmp}/gains_null.json"],
    "gain nested list": GOOD_RUN + ["--out", "{tmp}/o", "--gains", "{tmp}/gains_nested.json"],
    "gains a list": GOOD_RUN + ["--out", "{tmp}/o", "--gains", "{tmp}/gains_toplist.json"],
    "gains unknown controller": GOOD_RUN + ["--out", "{tmp}/o", "--gains", "{tmp}/gains_badcontroller.json"],
    "identified folder missing": GOOD_RUN
    + ["--out", "{tmp}/o", "--ff-model", "identified", "--identified", "{tmp}/nowhere"],
    "identified file of the wrong type": GOOD_RUN
    + ["--out", "{tmp}/o", "--ff-model", "identified", "--identified", "{tmp}/ident"],
    # output folders
    "run out is a file": GOOD_RUN + ["--out", "{tmp}/a_file"],
    "run out under a file": GOOD_RUN + ["--out", "{tmp}/a_file/sub"],
    "replay output under a file": ["replay", "{tmp}/empty.npz", "-o", "{tmp}/a_file/r.html"],
    "reproduce out is a file": ["reproduce", "--out", "{tmp}/a_file"],
    "reproduce into a user's folder": ["reproduce", "--out", "{tmp}/user"],
    "reproduce --overwrite never deletes a user's folder": ["reproduce", "--out", "{tmp}/user", "--overwrite"],
    "reproduce --resume with nothing to resume": ["reproduce", "--out", "{tmp}/fresh", "--resume"],
    "identify out is a file": ["identify", "--out", "{tmp}/a_file"],
}


def _run(files, case):
    argv = [arg.replace("{tmp}", str(files)) for arg in CASES[case]]
    return subprocess.run(
        [sys.executable, "-m", "t3kr.cli", *argv],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=files,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Every case, run as its own process; four at a time (most of each is the import)."""
    files = tmp_path_factory.mktemp("bad_inputs")
    _files(files)
    with ThreadPoolExecutor(max_workers=4) as pool:
        done = dict(zip(CASES, pool.map(lambda case: _run(files, case), CASES), strict=True))
    return files, done


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_cli_input_is_one_line_and_exit_2(case, outcomes):
    files, done = outcomes
    result = done[case]
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("t3kr"), lines
    assert (files / "user" / "notes.txt").read_text() == "mine"
