"""Run a campaign on Dask: batches of samples per task, rows appended as batches finish.

    >>> spec = load_spec("examples/campaign.toml")
    >>> result = run_campaign(spec, "out", workers=2)          # a LocalCluster on 127.0.0.1
    >>> result = run_campaign(spec, "out", client=Client("tcp://10.0.0.5:8786"))

One code path for a local cluster and an existing one: Dask tasks run `run_batch` on
`samples_per_task` samples (every controller of each) of the spec's task (`TaskSource`: the
T3KR's scenarios, a task callable, or joint moves on a robot of files), which each worker
builds from the sample's conditions and task parameters, caching what it can. The client
appends each finished batch to DIR/runs.parquet, so `resume=True` continues an interrupted
campaign without recomputing a row.
"""

from __future__ import annotations

import contextlib
import logging
import math
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from t3kr.errors import ParameterError
from t3kr.experiments.campaign import CampaignError
from t3kr.experiments.campaign.results import (
    append_rows,
    compact,
    done_pairs,
    prepare_folder,
    read_table,
    schema,
)
from t3kr.experiments.campaign.rows import index_values as index_values
from t3kr.experiments.campaign.rows import lockstep_rows as lockstep_rows
from t3kr.experiments.campaign.rows import outcome_row as outcome_row
from t3kr.experiments.campaign.rows import run_batch as run_batch
from t3kr.experiments.campaign.rows import run_sample as run_sample
from t3kr.experiments.campaign.spec import CampaignSpec
from t3kr.experiments.campaign.task_source import MODEL_AND_RUN_FIELDS as MODEL_AND_RUN_FIELDS
from t3kr.experiments.campaign.task_source import scenario_for as scenario_for

ENGINES = ("lockstep", "single")
"""How a campaign or a tuning study runs its runs: in lockstep lanes (the default), or one at a time."""

LOCKSTEP_TASKS_PER_WORKER = 4
"""With the lockstep engine, a campaign's samples are cut into this many Dask tasks per worker
(unless `samples_per_task` asks for more per task): few enough for long lanes, enough to balance."""

LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
}
"""Dask settings of a local cluster, against Dask's defaults: no stack sampling for the
dashboard's profile (every 10 ms), event-loop ticks every second (20 ms) and slower memory
(100 ms) and system (500 ms) monitors. Each wakes the worker's event loop and takes the GIL
from the runs; together they cost a run ~10% more worker CPU (`benchmarks/bench_campaign.py
--config-ab`). The dashboard's other pages, the memory limits and the heartbeats still work."""


def plan_batches(
    spec: CampaignSpec, done: set[tuple[int, str]], engine: str = "single", workers: int = 1
) -> list[list[tuple[int, tuple[str, ...]]]]:
    """The tasks still to run: pending controllers per sample, `samples_per_task` samples per task.

    With the lockstep engine a task takes more samples when that still gives every worker
    `LOCKSTEP_TASKS_PER_WORKER` tasks: its runs share lanes.
    """
    pending = []
    for index in range(spec.samples):
        controllers = tuple(name for name in spec.controllers if (index, name) not in done)
        if controllers:
            pending.append((index, controllers))
    size = spec.samples_per_task
    if engine == "lockstep":
        size = max(size, math.ceil(len(pending) / (LOCKSTEP_TASKS_PER_WORKER * max(1, workers))))
    return [pending[start : start + size] for start in range(0, len(pending), size)]


@dataclass(frozen=True)
class CampaignResult:
    """What `run_campaign` leaves behind.

    Attributes:
        out: the campaign folder.
        table: every row (a `pyarrow.Table`, sorted by sample and controller).
        summary: the statistics written to DIR/summary.json.
        computed: runs computed by this call (the rest were there before `resume`).
        elapsed_s: wall time of this call [s].
        dashboard: the Dask dashboard's link, or "".
    """

    out: Path
    table: object
    summary: dict
    computed: int
    elapsed_s: float
    dashboard: str


@contextlib.contextmanager
def dask_client(
    workers: int | None = None, scheduler: str | None = None, config: Mapping | None = None, verbose: bool = False
) -> Iterator:
    """A Dask client: to `scheduler` if given, else to a new `LocalCluster` of `workers` processes.

    The local cluster binds its scheduler, workers and dashboard to 127.0.0.1, one thread
    per worker (Pinocchio and numpy hold the GIL), with the Dask settings `config`
    (`LOCAL_CLUSTER_CONFIG` if None), and is closed on exit. An existing cluster keeps its own
    configuration. Unless `verbose`, distributed's own log records are silenced but for the
    critical ones, here and in the local workers: a campaign's failure is then our one-line
    error, not the tracebacks distributed logs on its way there.
    """
    from distributed import Client

    refuse_inside_a_worker_import()
    with _distributed_logs(verbose):
        if scheduler:
            with Client(scheduler, timeout="30s") as client:
                yield client
        else:
            with _local_client(workers, config, verbose) as client:
                yield client


@contextlib.contextmanager
def _distributed_logs(verbose: bool) -> Iterator[None]:
    """The loggers of distributed at CRITICAL in this process for the block (unchanged if `verbose`).

    Every `distributed.*` logger: some carry a level of their own and would not follow the parent's.
    """
    known = list(logging.root.manager.loggerDict)  # a snapshot: another thread may add loggers
    names = ["distributed", *(name for name in known if name.startswith("distributed."))]
    loggers = [logging.getLogger(name) for name in names]
    levels = [logger.level for logger in loggers]
    if not verbose:
        for logger in loggers:
            logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)


@contextlib.contextmanager
def _local_client(workers: int | None, config: Mapping | None, verbose: bool) -> Iterator:
    import os

    import dask
    from distributed import Client, LocalCluster

    workers = workers or os.cpu_count() or 1
    with dask.config.set(dict(LOCAL_CLUSTER_CONFIG if config is None else config)):
        try:
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0",
                silence_logs=logging.WARNING if verbose else logging.CRITICAL,
            )
        except RuntimeError as error:
            script = getattr(sys.modules["__main__"], "__file__", None)
            if "Nanny failed to start" in str(error) and script and _calls_at_top_level(script):
                raise CampaignError(f"{UNGUARDED_SCRIPT} ({script})") from error
            raise
        with cluster, Client(cluster) as client:
            yield client


UNGUARDED_SCRIPT = (
    "the local Dask workers did not start: each worker process imports the script that started the "
    "campaign, and a script that calls run_campaign (or tune) at its top level starts it again there; "
    'put the call under `if __name__ == "__main__":`'
)
"""Why a local cluster started from a script without a main guard fails, and what to add."""


def refuse_inside_a_worker_import() -> None:
    """Raise `CampaignError` when called while a spawned worker process imports the user's script."""
    import multiprocessing

    # While a spawned process (Python's multiprocessing, which Dask's nanny uses) runs the parent's
    # script as "__mp_main__", the standard library marks it `_inheriting`, and refuses to start
    # processes for the same reason; later, a task in that process may start what it likes.
    if getattr(multiprocessing.current_process(), "_inheriting", False) and "__mp_main__" in sys.modules:
        raise CampaignError(UNGUARDED_SCRIPT)


def _calls_at_top_level(path: str) -> bool:
    """Whether the script at `path` has no top-level `if __name__ == "__main__":` (unreadable: False)."""
    import ast

    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, ValueError):
        return False
    for node in tree.body:
        if isinstance(node, ast.If) and "__name__" in ast.unparse(node.test) and "__main__" in ast.unparse(node.test):
            return False
    return True


def run_campaign(
    spec: CampaignSpec,
    out: Path,
    *,
    client=None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[..., object] | None = None,
    on_start: Callable[[str], None] | None = None,
    write_report: bool = True,
    verbose: bool = False,
    engine: str = "lockstep",
) -> CampaignResult:
    """Run every (sample, controller) of `spec` not yet in `out`, then write the statistics.

    Args:
        spec: the campaign.
        out: campaign folder; must be new or empty unless `resume`.
        client: a `distributed.Client` to use (else one is made from `workers`/`scheduler`).
        workers: worker processes of the local cluster (default: the machine's cores).
        scheduler: address of an existing Dask scheduler ("tcp://host:port").
        resume: continue the campaign already in `out` (same spec): its rows are kept.
        progress: a tqdm-like factory, called as progress(total=, initial=, desc=, unit=).
        on_start: called with the dashboard link once the client is connected.
        write_report: write summary.json, report.md and the figures at the end.
        verbose: show distributed's own log records (`dask_client`).
        engine: "lockstep" (each task's runs in lanes) or "single" (one run at a time); the
            report says which ran.

    Raises:
        FileExistsError: `out` is not empty and `resume` is False.
        ParameterError: `resume` on a folder of another spec, or an unknown engine.
        CampaignError: called at the top level of a script that a local worker imports
            (the message says what to add), or a lost worker or scheduler.
    """
    from distributed import as_completed

    refuse_inside_a_worker_import()
    if engine not in ENGINES:
        raise ParameterError(name="engine", value=engine, expected=" or ".join(ENGINES))
    start = time.perf_counter()
    out = Path(out)
    prepare_folder(out, spec, resume)
    table_schema = schema(spec)
    computed = 0
    dashboard = ""
    context = contextlib.nullcontext(client) if client is not None else dask_client(workers, scheduler, verbose=verbose)
    with context as active:
        dashboard = getattr(active, "dashboard_link", "") or ""
        if on_start is not None:
            on_start(dashboard)
        workers_now = len(active.scheduler_info().get("workers", {}))
        batches = plan_batches(spec, done_pairs(read_table(out, table_schema)), engine, workers_now)
        bar: Any = (
            progress(
                total=spec.runs,
                initial=spec.runs - sum(len(c) for b in batches for _, c in b),
                desc="campaign",
                unit="run",
            )
            if progress
            else None
        )
        futures = [active.submit(run_batch, spec, batch, engine, pure=False) for batch in batches]
        try:
            for future in as_completed(futures):
                try:
                    rows = future.result()
                except Exception as error:  # a worker lost for good (KilledWorker), a broken connection
                    raise CampaignError(
                        f"a task of the campaign failed ({type(error).__name__}: {error}); the {computed} runs "
                        f"finished in this call are in {out / 'runs.parquet'}: --resume continues"
                    ) from error
                append_rows(out, rows, table_schema)
                computed += len(rows)
                if bar is not None:
                    bar.update(len(rows))
        except KeyboardInterrupt:
            raise CampaignError(
                f"interrupted; the {computed} runs finished in this call are in {out}: --resume continues"
            ) from None
        finally:
            if bar is not None:
                bar.close()
    compact(out, table_schema)
    table = read_table(out, table_schema, spec.controllers)
    summary = {}
    if write_report:
        from t3kr.experiments.campaign.report import write_outputs

        elapsed = time.perf_counter() - start
        summary = write_outputs(out, spec, table, elapsed_s=elapsed, computed=computed, engine=engine)
    return CampaignResult(out, table, summary, computed, time.perf_counter() - start, dashboard)
