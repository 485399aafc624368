"""Run files as untrusted input: random, truncated and mutated bytes give a Run or a RunFileError.

`Run.load` and `t3kr replay` must never escape with another exception (EOFError,
BadZipFile, zlib.error, a numpy allocation error, ...), and a run they accept is finite.
"""

import io
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from t3kr.cli import main
from t3kr.errors import RunFileError
from t3kr.experiments.run import Run


@pytest.fixture(scope="module")
def valid_bytes(tmp_path_factory, robot, synthetic_t3kr_run):
    path = tmp_path_factory.mktemp("fuzz") / "valid.npz"
    synthetic_t3kr_run(robot, duration=0.3, rate=100.0).save(path)
    return path.read_bytes()


def _load(tmp_path, data: bytes):
    path = tmp_path / "candidate.npz"
    path.write_bytes(data)
    try:
        run = Run.load(path)
    except RunFileError:
        return None
    for key in ("t", "q", "tau", "X"):
        assert np.all(np.isfinite(getattr(run, key)))
    return run


FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(data=st.binary(max_size=4096))
def test_random_bytes_are_a_run_file_error(tmp_path, data):
    assert _load(tmp_path, data) is None


@FUZZ
@given(fraction=st.floats(0.0, 1.0, exclude_max=True))
def test_truncated_run_files_are_a_run_file_error(tmp_path, valid_bytes, fraction):
    assert _load(tmp_path, valid_bytes[: int(fraction * len(valid_bytes))]) is None


@FUZZ
@given(edits=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 255)), min_size=1, max_size=8))
def test_mutated_run_files_load_or_are_a_run_file_error(tmp_path, valid_bytes, edits):
    data = bytearray(valid_bytes)
    for where, value in edits:
        data[int(where * len(data))] = value
    _load(tmp_path, bytes(data))


def _uncompressed(valid_bytes) -> bytes:
    """The same run, stored without compression: mutations then reach the .npy headers and data."""
    with np.load(io.BytesIO(valid_bytes)) as archive:
        arrays = {key: archive[key] for key in archive.files}
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


@FUZZ
@given(edits=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 255)), min_size=1, max_size=8))
def test_mutated_uncompressed_run_files_load_or_are_a_run_file_error(tmp_path, valid_bytes, edits):
    data = bytearray(_uncompressed(valid_bytes))
    for where, value in edits:
        data[int(where * len(data))] = value
    _load(tmp_path, bytes(data))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    cut=st.floats(0.0, 1.0, exclude_max=True),
    edits=st.lists(st.tuples(st.floats(0.0, 1.0, exclude_max=True), st.integers(0, 255)), max_size=4),
)
def test_replay_of_a_damaged_file_is_exit_2_with_one_line(tmp_path, capsys, valid_bytes, cut, edits):
    data = bytearray(_uncompressed(valid_bytes))
    for where, value in edits:
        data[int(where * len(data))] = value
    path = tmp_path / "damaged.npz"
    path.write_bytes(bytes(data[: max(1, int(cut * len(data)))]))
    capsys.readouterr()
    status = main(["replay", str(path), "-o", str(tmp_path / "r.html"), "--overwrite"])
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1


def test_replay_subprocess_on_a_truncated_file(tmp_path, valid_bytes):
    path = tmp_path / "truncated.npz"
    path.write_bytes(valid_bytes[: len(valid_bytes) // 2])
    done = subprocess.run(
        [sys.executable, "-m", "t3kr.cli", "replay", str(path), "-o", str(tmp_path / "r.html")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "truncated.npz" in done.stderr
