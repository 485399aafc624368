"""`run_leaderboard`: tune every entry with every seed, evaluate on held-out conditions, rank.

For each board (a training spec), and each tuning group (the plain controllers together, an
entry with its own conditions alone), one `t3kr tune` study set per sampler seed runs in
`BOARD/tuning/GROUP/seed_S/`. Then each entry's default gains and each seed's tuned gains run
on the board's held-out samples; the rows of one gain set are written at once, so an
interrupted leaderboard resumes where it stopped: finished studies are not rerun, unfinished
ones continue to their budget, and written gain sets are read back.

The result folder is a `t3kr.experiments.records.ResultFolder`: written aside in
`OUT.partial/` and moved into `OUT` only when complete.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.leaderboard.spec import Entry, LeaderboardSpec, load_leaderboard, slug
from t3kr.experiments.leaderboard.statistics import entry_statistics, win_matrix
from t3kr.experiments.provenance import provenance
from t3kr.experiments.records import ResultFolder

TUNED, DEFAULTS = "tuned", "defaults"
"""The two gain sets of an entry: each seed's tuned gains, and its class defaults (Table 2)."""

ROW_KEYS = ("entry", "gains", "seed", "sample", "status", "rmse_x_mm", "torque_noise_nm", "time_at_limit", "message")


def entry_name(entry: Entry, kind: str) -> str:
    """The name of an entry's gain set in the tables: "IRC · tuned", "IRC · defaults"."""
    return f"{entry.label} · {kind}"


def entry_conditions(entry: Entry, board: str) -> dict:
    """The `Conditions` fields an entry sets on `board`: its `fixed`, and its identified model."""
    if not entry.identified:
        return dict(entry.fixed)
    from t3kr.identification import load_friction, load_theta

    folder = Path(entry.identified[board])
    friction = load_friction(folder)
    return {
        **entry.fixed,
        "ff_model": "identified",
        "identified_theta": tuple(load_theta(folder).tolist()),
        "identified_friction": None if friction is None else tuple(friction.tolist()),
    }


def _with_fixed(samples: list, fixed: dict) -> list:
    if not fixed:
        return samples
    return [dataclasses.replace(s, conditions=dataclasses.replace(s.conditions, **fixed)) for s in samples]


def board_budget(folder: ResultFolder, spec: LeaderboardSpec, board: str, samples: list) -> dict:
    """The board's torque budget: one number for every entry, group and seed (`tuning.settings.torque_budget`).

    Measured once on the plain training samples (an entry with its own model does not move it)
    and written with the board, so a resumed leaderboard keeps it.
    """
    from t3kr.experiments.tuning.settings import TuneSettings, torque_budget

    name = f"{board}/torque_budget.json"
    if not folder.done(name):
        settings = TuneSettings(controllers=(spec.entries[0].controller,), trials=spec.trials, **spec.tuning)
        folder.write_text(name, json.dumps(torque_budget(settings, samples)))
    return json.loads(folder.path(name).read_text())


def _tune_board(folder: ResultFolder, spec: LeaderboardSpec, board: str, samples: list, pool, progress) -> dict:
    """Every group's studies for every seed; {(entry label, seed): its `tune` entry}."""
    from t3kr.experiments.tuning.runner import TuneSettings, tune

    training = spec.training_spec(board)
    groups: dict[str, list[Entry]] = {}
    for entry in spec.entries:
        groups.setdefault(entry.group, []).append(entry)
    budget = board_budget(folder, spec, board, samples)["max_torque_noise_nm"]
    options = {**spec.tuning, "max_torque_noise": budget, "torque_budget": None}
    found: dict[tuple[str, int], dict] = {}
    for seed in range(spec.seeds):
        for group, entries in groups.items():
            settings = TuneSettings(
                controllers=tuple(entry.controller for entry in entries), trials=spec.trials, seed=seed, **options
            )
            where = folder.path(f"{board}/tuning/{group}/seed_{seed}/results")
            results = tune(
                where,
                settings,
                _with_fixed(samples, entry_conditions(entries[0], board)),
                resume=(where / "study.db").exists(),
                executor=pool,
                progress=progress,
                spec=training.as_dict(),
            )
            for entry in entries:
                found[(entry.label, seed)] = results["controllers"][resolve_controller(entry.controller).label]
    return found


def _gain_sets(spec: LeaderboardSpec, tuned: dict) -> dict[tuple[str, str, int | None], dict | None]:
    """{(entry label, kind, seed): gains}; None for a seed whose tuning found no feasible gains."""
    sets: dict[tuple[str, str, int | None], dict | None] = {}
    for entry in spec.entries:
        sets[(entry.label, DEFAULTS, None)] = tuned[(entry.label, 0)]["table2"]
        for seed in range(spec.seeds):
            sets[(entry.label, TUNED, seed)] = tuned[(entry.label, seed)]["tuned"]
    return sets


def _file(board: str, label: str, kind: str, seed: int | None) -> str:
    return f"{board}/heldout/{slug(label)}__{kind}" + ("" if seed is None else f"__seed_{seed}") + ".json"


def _unfinished_rows(label: str, kind: str, seed: int | None, samples: list, why: str) -> list[dict]:
    return [
        {"entry": label, "gains": kind, "seed": seed, "sample": s.index, "status": "untuned", "rmse_x_mm": math.inf,
         "torque_noise_nm": math.inf, "time_at_limit": math.nan, "message": why}
        for s in samples
    ]  # fmt: skip


def _evaluate_board(folder: ResultFolder, spec: LeaderboardSpec, board: str, sets: dict, heldout: list, pool) -> list:
    """Every gain set on the held-out samples; each set's rows written as it finishes."""
    from t3kr.experiments.tuning.heldout import heldout_rows

    entries = {entry.label: entry for entry in spec.entries}
    engine = spec.tuning.get("engine", "lockstep")
    pending: dict[str, tuple] = {}
    for (label, kind, seed), gains in sets.items():
        name = _file(board, label, kind, seed)
        if folder.done(name):
            continue
        if gains is None:
            rows = _unfinished_rows(label, kind, seed, heldout, "tuning found no feasible gains")
            folder.write_text(name, json.dumps(rows, default=str))
            continue
        pending[name] = (label, kind, seed, gains)
    by_group: dict[str, list[str]] = {}
    for name, (label, *_rest) in pending.items():
        by_group.setdefault(entries[label].group, []).append(name)
    for names in by_group.values():
        fixed = entry_conditions(entries[pending[names[0]][0]], board)
        gain_sets = {name: (entries[pending[name][0]].controller, pending[name][3]) for name in names}
        results = heldout_rows(pool, gain_sets, _with_fixed(heldout, fixed), engine)
        for name in names:
            label, kind, seed, _ = pending[name]
            rows = [
                {"entry": label, "gains": kind, "seed": seed, "sample": row["sample"], "status": row["status"],
                 "rmse_x_mm": row["rmse_x_mm"], "torque_noise_nm": row["torque_noise_nm"],
                 "time_at_limit": row.get("time_at_limit", math.nan), "message": row["message"]}
                for row in results if row["label"] == name
            ]  # fmt: skip
            folder.write_text(name, json.dumps(rows, default=str))
    rows = []
    for label, kind, seed in sets:
        rows.extend(json.loads(folder.path(_file(board, label, kind, seed)).read_text(), parse_constant=float))
    return rows


def matrices(spec: LeaderboardSpec, rows: list[dict]) -> dict[str, dict[str, np.ndarray]]:
    """{entry name: {metric: (seeds, conditions) matrix}} from the held-out rows."""
    samples = sorted({row["sample"] for row in rows})
    column = {sample: j for j, sample in enumerate(samples)}
    result = {}
    for entry in spec.entries:
        for kind, seeds in ((TUNED, list(range(spec.seeds))), (DEFAULTS, [None])):
            mine = [row for row in rows if row["entry"] == entry.label and row["gains"] == kind]
            metrics = {}
            for metric in ("rmse_x_mm", "torque_noise_nm", "time_at_limit"):
                values = np.full((len(seeds), len(samples)), np.nan)
                for row in mine:
                    values[seeds.index(row["seed"]), column[row["sample"]]] = float(row[metric])
                metrics[metric] = values
            result[entry_name(entry, kind)] = metrics
    return result


def _tuning_summary(spec: LeaderboardSpec, tuned: dict) -> dict:
    """Per entry and seed: completed and failed trials, the best-so-far curve, whether it still moved."""
    summary = {}
    for entry in spec.entries:
        seeds = {}
        for seed in range(spec.seeds):
            result = tuned[(entry.label, seed)]
            curve = result.get("best_so_far")
            if curve is None:  # the completed trials' running best
                curve = np.minimum.accumulate([point[0] for point in result["trial_points"]]).tolist()
            seeds[seed] = {
                "completed": result["trials"],
                "failed": result["failed"],
                "reached_trials": result.get("reached_trials"),
                "best_so_far": curve,
                "still_improving": result.get("still_improving"),
                "tuned": result["tuned"],
                "train_rmse_x_mm": result["train_rmse_x_mm"],
            }
        summary[entry.label] = seeds
    return summary


def run_leaderboard(
    spec_path: Path,
    out: Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    overwrite: bool = False,
    progress: Callable | None = None,
    verbose: bool = False,
) -> dict:
    """Run the leaderboard of `spec_path` into `out` (see the module docstring).

    Args:
        spec_path: the leaderboard TOML (`t3kr.experiments.leaderboard.spec`).
        out: the result folder (new or empty, unless `resume` or `overwrite`).
        workers: local worker processes (1: this process).
        scheduler: address of an existing Dask scheduler, instead of local workers.
        resume: finish an interrupted leaderboard in `out.partial/` (same spec).
        overwrite: replace a previous leaderboard in `out`.
        progress: a tqdm-like factory for the trials, or None.
        verbose: show distributed's own log records.

    Returns:
        The content of `leaderboard.json`.
    """
    from t3kr.experiments.leaderboard.report import write_board, write_summary
    from t3kr.experiments.tuning.parallel import executor
    from t3kr.experiments.tuning.study import require_optuna
    from t3kr.experiments.tuning.training import draw_samples

    require_optuna()
    spec = load_leaderboard(Path(spec_path))
    if workers > 1 and scheduler is None:
        from t3kr.experiments.campaign.runner import refuse_inside_a_worker_import

        refuse_inside_a_worker_import()
    folder = ResultFolder(
        out, tool="t3kr leaderboard", config={"spec": spec.as_dict()}, overwrite=overwrite, resume=resume
    )
    made_by = provenance(["t3kr.jobs.leaderboard"])  # the code at the start: the code that runs
    started = time.perf_counter()
    boards = {}
    with executor(workers, scheduler, verbose) as pool:
        for board in spec.boards:
            board_started = time.perf_counter()
            training = spec.training_spec(board)
            samples = draw_samples(training)
            heldout = draw_samples(training, spec.heldout_seed_of(board), spec.heldout_samples)
            tuned = _tune_board(folder, spec, board, samples, pool, progress)
            rows = _evaluate_board(folder, spec, board, _gain_sets(spec, tuned), heldout, pool)
            values = matrices(spec, rows)
            reference = entry_name(next(e for e in spec.entries if e.label == spec.reference), TUNED)
            boards[board] = {
                "training": training.as_dict(),
                "heldout_seed": spec.heldout_seed_of(board),
                "heldout_samples": len(heldout),
                "reference": reference,
                "entries": entry_statistics(values, reference),
                "wins": win_matrix({name: metrics["rmse_x_mm"] for name, metrics in values.items()}),
                "tuning": _tuning_summary(spec, tuned),
                "torque_budget": board_budget(folder, spec, board, samples),
                "seconds": time.perf_counter() - board_started,
            }
            write_board(folder, board, boards[board], rows, values)
    record = {
        "spec": spec.as_dict(),
        "boards": boards,
        "provenance": made_by,
        "wall_seconds_this_session": time.perf_counter() - started,
        "workers": workers if scheduler is None else scheduler,
    }
    write_summary(folder, record)
    folder.commit()
    return record
