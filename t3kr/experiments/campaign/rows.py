"""The rows of a campaign: each (sample, controller) run, by either engine, as a results row.

`run_batch` is what a Dask task runs: the rows of its samples, every controller of each,
one run at a time (`run_sample`) or all in lockstep lanes (`lockstep_rows`); both give the
same rows to integration round-off. A run that diverges or fails is a row too (`outcome_row`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from t3kr.errors import DivergenceError
from t3kr.experiments.campaign.sampling import Sample, sample_conditions
from t3kr.experiments.campaign.spec import CampaignSpec
from t3kr.experiments.lockstep import run_lanes
from t3kr.experiments.run import Run
from t3kr.experiments.task import PreparedRun, Task


def _nan_row(sample: Sample, controller: str, status: str, error: str, diverged_at_s: float | None = None) -> dict:
    return {
        "sample": sample.index,
        "controller": controller,
        "status": status,
        "diverged_at_s": math.nan if diverged_at_s is None else float(diverged_at_s),
        "error": error,
        "rmse_x_mm": math.nan,
        "rmse_j_deg": math.nan,
        "peak_torque_nm": math.nan,
        "rms_torque_nm": math.nan,
        "torque_noise_nm": math.nan,
        "time_at_limit": math.nan,
        "max_landing_error_mm": math.nan,
        "landing_error_mm": [],
        "noise_seed": sample.noise_seed,
    }


def run_sample(spec: CampaignSpec, sample: Sample, controllers: tuple[str, ...]) -> list[dict]:
    """Rows of `controllers` on one sample, run one by one: same conditions, same noise seed for each."""
    rows = []
    task = None
    for controller in controllers:
        if sample.conditions is None:
            rows.append(_unbuilt_row(sample, controller))
            continue
        try:
            task = task or spec.task.build(sample.conditions, sample.parameters)
            rows.append(outcome_row(sample, controller, _prepare(spec, task, sample, controller).simulate(), task))
        except Exception as error:  # noqa: BLE001 - a divergence or any other failure is a row
            rows.append(outcome_row(sample, controller, error, task))
    return rows


def _unbuilt_row(sample: Sample, controller: str) -> dict:
    """The row of a run whose sample's conditions could not be built (`Sample.error` says why)."""
    row = _nan_row(sample, controller, "failed", sample.error)
    row.update(sample.values)
    return row


def _prepare(spec: CampaignSpec, task: Task, sample: Sample, controller: str) -> PreparedRun:
    gains: dict[str, Any] = dict(spec.gains.get(controller, {}))
    return task.prepare(spec.plugins.get(controller, controller), seed=sample.noise_seed, **gains)


def outcome_row(sample: Sample, controller: str, outcome: Run | Exception, task: Task | None) -> dict:
    """The row of one run: its indices, or why it diverged or failed (with the sample's values)."""
    if isinstance(outcome, Run) and task is not None:
        row = _nan_row(sample, controller, "ok", "")
        row.update(index_values(outcome.indices(), task.indices))
    elif isinstance(outcome, DivergenceError):
        reason = outcome.headline + (f" ({outcome.detail})" if outcome.detail else "")
        row = _nan_row(sample, controller, "diverged", " ".join(reason.split()), outcome.time)  # one line
    else:
        row = _nan_row(sample, controller, "failed", f"{type(outcome).__name__}: {outcome}".splitlines()[0])
    row.update(sample.values)
    return row


def lockstep_rows(spec: CampaignSpec, batch: list[tuple[int, tuple[str, ...]]]) -> list[dict]:
    """The rows of a batch run in lockstep lanes (`run_lanes`), in the order `run_sample` gives them.

    A run that cannot be built is a failed row at once; if the lanes themselves fail (a
    controller that raises in a step, say), the batch is run again one run at a time, so
    that the failure is the row of the run that caused it.
    """
    rows: list[dict | None] = []
    pending: list[tuple[int, Sample, str, Task, PreparedRun]] = []
    samples = [sample_conditions(spec, index) for index, _ in batch]
    for sample, (_, controllers) in zip(samples, batch, strict=True):
        task = None
        for controller in controllers:
            if sample.conditions is None:
                rows.append(_unbuilt_row(sample, controller))
                continue
            try:
                task = task or spec.task.build(sample.conditions, sample.parameters)
                pending.append((len(rows), sample, controller, task, _prepare(spec, task, sample, controller)))
                rows.append(None)
            except Exception as error:  # noqa: BLE001 - a failure to build is this run's row
                rows.append(outcome_row(sample, controller, error, task))
    try:
        outcomes = run_lanes([prepared for *_, prepared in pending])
    except Exception:  # noqa: BLE001 - find the run that failed, one by one
        return [row for sample, (_, controllers) in zip(samples, batch, strict=True)
                for row in run_sample(spec, sample, controllers)]  # fmt: skip
    for (position, sample, controller, task, _), outcome in zip(pending, outcomes, strict=True):
        try:
            rows[position] = outcome_row(sample, controller, outcome, task)
        except Exception as error:  # noqa: BLE001 - indices that cannot be computed: this run's row, as run_sample
            rows[position] = outcome_row(sample, controller, error, task)
    return [row for row in rows if row is not None]


def index_values(indices, reported: tuple[str, ...]) -> dict[str, Any]:
    """A row's index columns from a run's `Indices`: those the task reports (NaN or [] for the others)."""
    landing = [float(value) for value in indices.landing_error_mm] if "landing_error_mm" in reported else []
    values = {
        "rmse_x_mm": indices.rmse_x_mm,
        "rmse_j_deg": indices.rmse_j_deg,
        "peak_torque_nm": float(np.max(indices.peak_torque_nm)),
        "rms_torque_nm": float(np.mean(indices.rms_torque_nm)),
        "torque_noise_nm": float(np.mean(indices.torque_noise_nm)),
        "time_at_limit": indices.time_at_limit,
    }
    row: dict[str, Any] = {key: value if key in reported else math.nan for key, value in values.items()}
    row.update(max_landing_error_mm=max(landing) if landing else math.nan, landing_error_mm=landing)
    return row


def run_batch(spec: CampaignSpec, batch: list[tuple[int, tuple[str, ...]]], engine: str = "lockstep") -> list[dict]:
    """One task: rows of every (sample index, controllers) of `batch` (runs on a worker).

    Args:
        spec: the campaign.
        batch: (sample index, its pending controllers) pairs.
        engine: "lockstep" (every run of the batch in lanes) or "single" (one run at a time);
            the rows agree to integration round-off.
    """
    if engine == "lockstep":
        return lockstep_rows(spec, batch)
    rows = []
    for index, controllers in batch:
        rows.extend(run_sample(spec, sample_conditions(spec, index), controllers))
    return rows
