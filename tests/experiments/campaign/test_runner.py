"""The runner on real Dask clusters bound to 127.0.0.1: worker counts, resume after SIGKILL, a scheduler."""

import json
import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.campaign import load_spec, run_campaign
from t3kr.experiments.campaign.results import RUNS, read_table
from t3kr.experiments.campaign.runner import LOCAL_CLUSTER_CONFIG, dask_client

pytestmark = pytest.mark.slow

TIMEOUT = 180.0
"""Upper bound on any subprocess of these tests [s]."""


@pytest.fixture(scope="module")
def reference_tables(tmp_path_factory, tiny_text):
    """The tiny campaign on 1 and on 2 local workers."""
    folder = tmp_path_factory.mktemp("campaigns")
    (folder / "tiny.toml").write_text(tiny_text)
    spec = load_spec(folder / "tiny.toml")
    tables = {}
    for workers in (1, 2):
        result = run_campaign(spec, folder / f"w{workers}", workers=workers)
        tables[workers] = result
    return folder, spec, tables


def test_one_and_two_workers_give_identical_tables(comparable, reference_tables):
    _, spec, tables = reference_tables
    one, two = tables[1].table, tables[2].table
    assert one.num_rows == spec.runs and set(one.column("status").to_pylist()) == {"ok"}
    assert comparable(one) == comparable(two)
    assert tables[1].summary["per_controller"] == tables[2].summary["per_controller"]


def test_the_folder_holds_the_table_the_summary_the_report_and_the_figures(comparable, reference_tables):
    folder, spec, tables = reference_tables
    out = folder / "w1"
    table = pq.read_table(out / RUNS)  # readable as one table by pyarrow itself
    assert table.num_rows == spec.runs
    for column in ("sample", "controller", "status", "rmse_x_mm", "noise_std", "rear_arm_inertia_error"):
        assert column in table.column_names
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["paired"]["rmse_x_mm"]) == {"FF-RISE"}
    report = (out / "report.md").read_text()
    assert "median ratio to IRC" in report and "| FF-RISE | 6 |" in report
    assert (out / "ecdf_rmse_x.png").stat().st_size > 0 and (out / "rmse_x_vs_factors.png").stat().st_size > 0


def test_a_non_empty_folder_is_refused_and_resume_checks_the_spec(comparable, reference_tables):
    folder, spec, _ = reference_tables
    with pytest.raises(FileExistsError, match="--resume"):
        run_campaign(spec, folder / "w1", workers=1)
    other = load_spec(folder / "tiny.toml").__class__.from_dict(
        {**json.loads((folder / "w1" / "spec.json").read_text()), "seed": 12, "vary": {}, "fixed": {}}
    )
    with pytest.raises(ParameterError, match="--resume: the spec's 'fixed'"):
        run_campaign(other, folder / "w1", resume=True, workers=1)
    # resuming a finished campaign computes nothing and keeps the table
    with dask_client(workers=1) as client:
        again = run_campaign(spec, folder / "w1", resume=True, client=client)
    assert again.computed == 0 and comparable(again.table) == comparable(reference_tables[2][1].table)


def _cli(*args: str) -> list[str]:
    # One task per sample (the single engine's batches): many small tasks to kill the campaign between.
    return [sys.executable, "-m", "t3kr.cli", "campaign", *args, "--engine", "single"]


def test_resume_after_sigkill_keeps_the_rows_and_completes_the_table(comparable, reference_tables, tmp_path):
    folder, spec, tables = reference_tables
    out = tmp_path / "killed"
    process = subprocess.Popen(
        _cli(str(folder / "tiny.toml"), "--out", str(out), "--workers", "1"),
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline and process.poll() is None:
            if len(list((out / RUNS).glob("part-*.parquet"))) >= 2:
                break
            time.sleep(0.02)
        assert process.poll() is None, "the campaign finished before it could be killed"
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the CLI and its local cluster, all of its session
        process.wait(timeout=30)
    before = comparable(read_table(out, controllers=spec.controllers))
    assert 0 < len(before) < spec.runs
    resumed = subprocess.run(
        _cli(str(folder / "tiny.toml"), "--out", str(out), "--workers", "1", "--resume"),
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    assert resumed.returncode == 0, resumed.stderr
    after = comparable(read_table(out, controllers=spec.controllers))
    pairs = [(row["sample"], row["controller"]) for row in after]
    assert len(pairs) == len(set(pairs)) == spec.runs  # no duplicate, nothing missing
    assert all(row in after for row in before)  # the rows from before the kill, unchanged
    # Equal to an uninterrupted run's table (that one ran in lanes: the same to integration round-off,
    # 1e-9 mm on these 80 ms runs).
    uninterrupted = comparable(tables[1].table)
    assert [(row["sample"], row["controller"], row["status"]) for row in after] == [
        (row["sample"], row["controller"], row["status"]) for row in uninterrupted
    ]
    for row, expected in zip(after, uninterrupted, strict=True):
        assert row == {key: pytest.approx(value, rel=1e-8, abs=1e-9) if isinstance(value, float) else value
                       for key, value in expected.items()}  # fmt: skip


def test_a_campaign_on_a_dask_scheduler_and_worker_started_here(comparable, reference_tables, tmp_path):
    folder, spec, tables = reference_tables
    scheduler_file = tmp_path / "scheduler.json"
    processes = []
    try:
        processes.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--idle-timeout",
                    "300s",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        processes.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                    "--death-timeout",
                    "60s",
                ],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        result = run_campaign(spec, tmp_path / "remote", scheduler=address)
        assert comparable(result.table) == comparable(tables[1].table)
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in reversed(processes):
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait(timeout=10)


def test_the_cli_says_which_extra_is_missing(monkeypatch, capsys, tiny_spec_file, tmp_path):
    import importlib.util

    from t3kr.cli import main

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "distributed" else real(name, *a))
    assert main(["campaign", str(tiny_spec_file), "--out", str(tmp_path / "x")]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "distributed" in error and "t3kr[campaign]" in error


def test_the_cli_reports_a_bad_spec_in_one_line(capsys, tmp_path):
    from t3kr.cli import main

    path = tmp_path / "bad.toml"
    path.write_text(
        'scenario = 1\ncontrollers = ["IRC"]\nsamples = 2\nseed = 0\n[vary]\nnoise_std = {uniform = [1, 0]}\n'
    )
    assert main(["campaign", str(path), "--out", str(tmp_path / "x")]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("t3kr campaign: error: vary.noise_std:") and "\n" not in error
    assert not (tmp_path / "x").exists()


def test_a_local_cluster_listens_on_localhost_with_the_quiet_worker_settings():
    import dask

    with dask_client(workers=1) as client:
        settings = client.run(lambda: {key: dask.config.get(key) for key in LOCAL_CLUSTER_CONFIG})
        info = client.scheduler_info()
        dashboard = client.dashboard_link
    assert list(settings.values()) == [LOCAL_CLUSTER_CONFIG]
    assert info["address"].startswith("tcp://127.0.0.1:")
    assert all(address.startswith("tcp://127.0.0.1:") for address in info["workers"])
    assert dashboard.startswith("http://127.0.0.1:")


def test_a_worker_killed_mid_campaign_is_survived_with_the_same_table(comparable, reference_tables, tmp_path):
    import threading

    folder, spec, tables = reference_tables
    out = tmp_path / "worker_lost"
    with dask_client(workers=2) as client:
        pids = sorted(client.run(os.getpid).values())
        assert len(pids) == 2
        outcome: dict = {}

        def run() -> None:
            try:
                outcome["result"] = run_campaign(spec, out, client=client, write_report=False)
            except BaseException as error:  # re-raised below, in the test's thread
                outcome["error"] = error

        campaign = threading.Thread(target=run, daemon=True)
        campaign.start()
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline and not list((out / RUNS).glob("part-*.parquet")):
            time.sleep(0.02)
        assert campaign.is_alive(), "the campaign finished before a worker could be killed"
        os.kill(pids[0], signal.SIGKILL)  # one of the two worker processes; its nanny starts another
        campaign.join(TIMEOUT)
        assert not campaign.is_alive()
        if "error" in outcome:
            raise outcome["error"]
    table = read_table(out, controllers=spec.controllers)
    assert comparable(table) == comparable(tables[2].table)  # complete, and equal to an uninterrupted run's


@pytest.mark.parametrize("verbose", [False, True])
def test_distributed_logs_only_critical_records_unless_verbose(verbose):
    import logging

    before = logging.getLogger("distributed").level
    with dask_client(workers=1, verbose=verbose) as client:
        here = logging.getLogger("distributed").getEffectiveLevel()
        # distributed silences a worker's stream handlers, not its logger
        there = client.run(lambda: [handler.level for handler in logging.getLogger("distributed").handlers])
    assert (here >= logging.CRITICAL) is (not verbose)
    (levels,) = there.values()
    assert levels and all(level >= logging.CRITICAL for level in levels) is (not verbose)
    assert logging.getLogger("distributed").level == before  # restored
