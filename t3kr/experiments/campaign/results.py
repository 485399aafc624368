"""The campaign folder: `spec.json`, and `runs.parquet`, a Parquet dataset appended batch by batch.

`DIR/runs.parquet` is a folder of Parquet parts (the layout Arrow, Dask and Spark read as one
table: `pyarrow.parquet.read_table("DIR/runs.parquet")`). Each finished batch of runs is
written to a hidden temporary file and renamed into a new part, so a crash or a killed worker
loses at most the runs in flight, never a row already written; `--resume` reads the parts and
runs only the (sample, controller) pairs they lack. A campaign that ends merges its parts
into one (`compact`).

Columns, one row per (sample, controller): see `BASE_COLUMNS`, then one column per varied field.
A folder written by an older version without a column of `BASE_COLUMNS` (`time_at_limit`)
still resumes: its rows read that column as null (NaN, left out of the statistics).
"""

from __future__ import annotations

import json
import os
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from t3kr.errors import OutputExistsError, ParameterError
from t3kr.experiments.campaign.spec import CampaignSpec

RUNS = "runs.parquet"
SPEC = "spec.json"

BASE_COLUMNS = (
    ("sample", pa.int64()),  # sample index
    ("controller", pa.string()),  # label ("IRC", a plug-in's name)
    ("status", pa.string()),  # "ok", "diverged" or "failed"
    ("diverged_at_s", pa.float64()),  # time of a divergence [s], NaN otherwise
    ("error", pa.string()),  # the error message of a diverged or failed run, "" if ok
    ("rmse_x_mm", pa.float64()),  # Cartesian RMSE (eq. 14) [mm]
    ("rmse_j_deg", pa.float64()),  # joint RMSE (eq. 15) [deg]
    ("peak_torque_nm", pa.float64()),  # max |τ| over joints and time [N·m]
    ("rms_torque_nm", pa.float64()),  # RMS torque, mean over joints [N·m]
    ("torque_noise_nm", pa.float64()),  # RMS of τ above 50 Hz, mean over joints [N·m]
    ("time_at_limit", pa.float64()),  # share of samples with some |τ| at its limit, NaN if no limit known
    ("max_landing_error_mm", pa.float64()),  # largest miss of the thrown objects [mm], NaN if none thrown
    ("landing_error_mm", pa.list_(pa.float64())),  # miss of each thrown object [mm]
    ("noise_seed", pa.int64()),  # the sample's noise seed (same for every controller)
)
"""(name, Arrow type) of the columns every campaign has; NaN where a run gives no value."""

ARROW_TYPES = {"float": pa.float64(), "int": pa.int64(), "bool": pa.bool_(), "str": pa.string()}


def schema(spec: CampaignSpec) -> pa.Schema:
    """The table's schema: `BASE_COLUMNS`, then one column per varied field."""
    varied = [(key, ARROW_TYPES.get(spec.field_kind(key), pa.string())) for key in spec.vary]
    return pa.schema([*BASE_COLUMNS, *varied])


def prepare_folder(out: Path, spec: CampaignSpec, resume: bool) -> None:
    """Create the campaign folder, or check it for `--resume`.

    Raises:
        OutputExistsError: (a FileExistsError) `out` is not empty and `resume` is False.
        ParameterError: `resume` on a folder of another campaign (its spec.json differs,
            naming the first differing key) or of none.
    """
    out = Path(out)
    if out.exists() and any(out.iterdir()):
        if not resume:
            raise OutputExistsError(
                f"{out} is not empty: pass --resume to continue the campaign in it, or choose a new folder"
            )
        try:
            stored = json.loads((out / SPEC).read_text())
        except (OSError, json.JSONDecodeError):
            raise ParameterError(f"--resume: {out} holds no campaign ({out / SPEC} is missing or unreadable)") from None
        current = spec.as_dict()
        for key in sorted(set(stored) | set(current)):
            if stored.get(key) != current.get(key):
                raise ParameterError(
                    f"--resume: the spec's {key!r} is {current.get(key)!r}, the campaign in {out} ran with "
                    f"{stored.get(key)!r}; resume with the same spec or start a new folder"
                )
        for stale in (out / RUNS).glob(".part-*.tmp"):  # a part being written when the campaign stopped
            stale.unlink()
        return
    (out / RUNS).mkdir(parents=True, exist_ok=True)
    (out / SPEC).write_text(json.dumps(spec.as_dict(), indent=2) + "\n")


def append_rows(out: Path, rows: list[dict], table_schema: pa.Schema) -> Path:
    """Write `rows` as a new part of DIR/runs.parquet, atomically (temporary file, then rename)."""
    folder = Path(out) / RUNS
    folder.mkdir(parents=True, exist_ok=True)
    name = f"part-{uuid.uuid4().hex}.parquet"
    temporary = folder / f".{name}.tmp"
    pq.write_table(pa.Table.from_pylist(rows, schema=table_schema), temporary)
    os.replace(temporary, folder / name)
    return folder / name


def read_table(out: Path, table_schema: pa.Schema | None = None, controllers: tuple[str, ...] = ()) -> pa.Table:
    """Every row written so far; an empty table if none.

    Rows are sorted by sample, then by controller in the order of `controllers` (else by name).
    """
    folder = Path(out) / RUNS
    parts = sorted(path for path in folder.glob("part-*.parquet")) if folder.is_dir() else []
    tables = [pq.read_table(path, schema=table_schema) for path in parts]
    if not tables:
        return (table_schema or pa.schema(BASE_COLUMNS)).empty_table()
    table = pa.concat_tables(tables)
    rank = {name: position for position, name in enumerate(controllers)}
    keys = list(zip(table.column("sample").to_pylist(), table.column("controller").to_pylist(), strict=True))
    first = {key: i for i, key in reversed(list(enumerate(keys)))}  # a pair twice: only after a stopped compaction
    order = sorted(first.values(), key=lambda i: (keys[i][0], rank.get(keys[i][1], len(rank)), keys[i][1]))
    return table.take(order)


def compact(out: Path, table_schema: pa.Schema | None = None) -> None:
    """Merge the parts of DIR/runs.parquet into one (written before the others are removed).

    A crash between the two steps leaves rows twice, in identical copies (runs are
    deterministic); `read_table` keeps one of each pair.
    """
    folder = Path(out) / RUNS
    parts = sorted(folder.glob("part-*.parquet"))
    if len(parts) <= 1:
        return
    merged = append_rows(out, read_table(out, table_schema).to_pylist(), table_schema or pa.schema(BASE_COLUMNS))
    for part in parts:
        if part != merged:
            part.unlink()


def done_pairs(table: pa.Table) -> set[tuple[int, str]]:
    """The (sample, controller) pairs a table holds."""
    return set(zip(table.column("sample").to_pylist(), table.column("controller").to_pylist(), strict=True))
