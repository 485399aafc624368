"""`t3kr tune`: fair tuning (one Optuna study per controller) and its held-out evaluation.

Writes into the output folder: `study.db` (the default storage), `gains.json` (readable by
`t3kr reproduce --gains`), `tuning.json`, `trials.csv`, `pareto.png`, `best_so_far.png`, and, for the held-out
evaluation, `heldout.csv`, `heldout.json` and `report.md`.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable
from pathlib import Path

from t3kr import checks
from t3kr.errors import ParameterError
from t3kr.experiments.provenance import provenance
from t3kr.experiments.tuning.figures import plot_best_so_far, plot_pareto
from t3kr.experiments.tuning.heldout import describe, heldout_rows, paired
from t3kr.experiments.tuning.parallel import executor
from t3kr.experiments.tuning.runner import TuneSettings, tune
from t3kr.experiments.tuning.study import pareto_front, require_optuna
from t3kr.experiments.tuning.training import draw_samples, load_spec


def run_tuning(
    out: Path,
    train: Path,
    settings: TuneSettings,
    *,
    storage: str | None = None,
    resume: bool = False,
    workers: int = 1,
    scheduler: str | None = None,
    heldout_samples: int = 20,
    heldout_seed: int | None = None,
    progress: Callable | None = None,
    verbose: bool = False,
) -> dict:
    """Tune, then evaluate Table 2's and the tuned gains on held-out conditions.

    Args:
        out: output folder; must be empty (or absent) unless `resume`.
        train: campaign spec (TOML) of the training conditions (its `samples` per trial).
        settings: controllers, trials, sampler, objective.
        storage: Optuna storage (default `sqlite:///out/study.db`).
        resume: continue the studies of `storage` to `settings.trials` each.
        workers: local worker processes (1: in this process).
        scheduler: address of an existing Dask scheduler (instead of local workers).
        heldout_samples: held-out samples (0: no held-out evaluation).
        heldout_seed: their seed (default: the training seed + 1000).
        progress: a tqdm-like factory, or None.
        verbose: show distributed's own log records.

    Returns:
        {"tuning": ..., "heldout": ...}, also written as JSON.
    """
    require_optuna()
    if workers > 1 and scheduler is None:
        from t3kr.experiments.campaign.runner import refuse_inside_a_worker_import

        refuse_inside_a_worker_import()  # before the worker's import of a script touches `out`
    out = Path(out)
    if out.exists() and any(out.iterdir()) and not resume:
        raise FileExistsError(f"output folder {out} is not empty; pass --resume to continue its studies")
    checks.integer("--heldout-samples", heldout_samples, low=0)
    spec = load_spec(train)
    heldout_seed = spec.seed + 1000 if heldout_seed is None else heldout_seed

    if heldout_samples and heldout_seed == spec.seed:
        raise ParameterError(f"--heldout-seed {heldout_seed} is the training seed: held-out conditions must differ")
    with executor(workers, scheduler, verbose) as pool:
        results = tune(
            out, settings, draw_samples(spec), storage=storage, resume=resume, executor=pool, progress=progress,
            spec=spec.as_dict(),
        )  # fmt: skip
        _pareto(out, results)
        _convergence(out, results)
        heldout = None
        if heldout_samples:
            started = time.perf_counter()
            gain_sets = {}
            for name, entry in results["controllers"].items():
                gain_sets[f"{name} Table 2"] = (entry["source"], entry["table2"])
                if entry["tuned"] is not None:
                    gain_sets[f"{name} tuned"] = (entry["source"], entry["tuned"])
            rows = heldout_rows(pool, gain_sets, draw_samples(spec, heldout_seed, heldout_samples), settings.engine)
            heldout = _statistics(rows, list(results["controllers"]), gain_sets)
            heldout.update(seed=heldout_seed, samples=heldout_samples, seconds=time.perf_counter() - started)
            heldout["provenance"] = provenance(["t3kr.jobs.tune"])
            _write_rows(out / "heldout.csv", rows)
            (out / "heldout.json").write_text(json.dumps(heldout, indent=2))
    report = _report(results, heldout)
    (out / "report.md").write_text(report)
    return {"tuning": results, "heldout": heldout, "report": report}


def _pareto(out: Path, results: dict) -> None:
    points = {
        name: {
            "trials": entry["trial_points"],
            "front": [(p["rmse_x_mm"], p["torque_noise_nm"]) for p in entry["pareto_front"] or []],
            "table2": entry["table2_point"],
            "chosen": (entry["train_rmse_x_mm"], entry["train_torque_noise_nm"]) if entry["tuned"] else None,
        }
        for name, entry in results["controllers"].items()
    }
    if results["settings"]["objective"] != "pareto":  # the front of the single-objective trials, for the eye
        for entry in points.values():
            entry["front"] = [tuple(point) for point in pareto_front(entry["trials"], key=tuple)]
    settings = results["settings"]
    title = f"{settings['sampler']}, {settings['trials']} trials per controller, objective {settings['objective']}"
    plot_pareto(points, out / "pareto.png", title)


def _convergence(out: Path, results: dict) -> None:
    settings = results["settings"]
    curves = {name: {settings["seed"]: entry["best_so_far"]} for name, entry in results["controllers"].items()}
    plot_best_so_far(curves, out / "best_so_far.png", f"{settings['sampler']}, seed {settings['seed']}")


def _statistics(rows: list[dict], controllers: list[str], gain_sets: dict) -> dict:
    labels = list(gain_sets)
    comparisons = []
    reference = controllers[0]
    for name in controllers:
        if f"{name} tuned" in labels:
            comparisons.append((f"{name} tuned", f"{name} Table 2"))
    for kind in ("tuned", "Table 2"):
        for name in controllers[1:]:
            if f"{name} {kind}" in labels and f"{reference} {kind}" in labels:
                comparisons.append((f"{name} {kind}", f"{reference} {kind}"))
    return {
        "describe": {label: describe(rows, label) for label in labels},
        "paired": [paired(rows, candidate, base) for candidate, base in comparisons],
    }


def _write_rows(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def _generations(results: dict) -> str:
    sizes = sorted({int(size) for size in results.get("batch_size", {}).values()})
    return "trials asked " + (" or ".join(map(str, sizes)) if sizes else "?") + " at a time"


def _report(results: dict, heldout: dict | None) -> str:
    settings, training = results["settings"], results["training"] or {}
    aggregate = "mean" if settings["quantile"] is None else f"quantile {settings['quantile']}"
    budget = results.get("torque_budget") or {}
    limit = budget.get("max_torque_noise_nm")
    if limit is None:
        budget_text = "no torque budget"
    elif budget.get("factor") is not None:
        budget_text = (
            f"torque budget {limit:.3g} N·m for every controller ({budget['factor']:g} × {budget['reference']}'s "
            f"Table 2 torque noise {budget['reference_torque_noise_nm']:.3g} N·m on the training samples)"
        )
    else:
        budget_text = f"torque budget {limit:.3g} N·m for every controller (given)"
    lines = [
        "# Fair tuning",
        "",
        f"Sampler {settings['sampler']} (seed {settings['seed']}), {settings['trials']} completed trials per "
        f"controller (diverged ones recorded, not counted, at most {settings.get('max_failed') or settings['trials']}; "
        f"the start first: Table 2's gains, or a plug-in's class defaults, in the rows named Table 2), "
        f"objective {settings['objective']} "
        f"({aggregate} of RMSE_x over "
        f"{training.get('samples', '?')} training samples, seed {training.get('seed', '?')}, "
        f"vary {training.get('vary', {})}, fixed {training.get('fixed', {})}), {budget_text}"
        + f". Study time this session: {results['wall_seconds_this_session']:.0f} s "
        f"({results.get('engine', 'single')} engine, {_generations(results)}).",
        "",
        "| controller | completed (diverged, over budget) | train RMSE_x [mm] Table 2 → tuned | tuned gains |",
        "|---|---|---|---|",
    ]
    for name, entry in results["controllers"].items():
        table2 = entry["table2_train_rmse_x_mm"]
        tuned = entry["train_rmse_x_mm"]
        gains = ", ".join(f"{k}={v:.4g}" for k, v in (entry["tuned"] or {}).items()) or "none feasible"
        lines.append(
            f"| {name} | {entry['trials']} ({entry['failed']}, {entry.get('infeasible', 0)}) | "
            f"{'diverged' if table2 is None else f'{table2:.4f}'} → {'—' if tuned is None else f'{tuned:.4f}'} "
            f"| {gains} |"
        )
    lines += ["", "Convergence (best feasible RMSE_x over the completed trials, best_so_far.png):", ""]
    for name, entry in results["controllers"].items():
        lines.append(f"- {_convergence_line(name, entry, settings['trials'])}")
    if heldout:
        lines += [
            "",
            f"Held-out: {heldout['samples']} samples drawn with seed {heldout['seed']} ({heldout['seconds']:.0f} s).",
            "",
            "| gains | median RMSE_x [mm] | IQR [mm] | p90 [mm] | diverged | median torque noise [N·m] "
            "| mean time at limit |",
            "|---|---|---|---|---|---|---|",
        ]
        for label, row in heldout["describe"].items():
            if row["median"] is None:
                lines.append(f"| {label} | diverged | | | 100 % | | |")
                continue
            lines.append(
                f"| {label} | {row['median']:.4f} | {row['p25']:.4f}–{row['p75']:.4f} "
                f"| {row['p90']:.4f} | {100 * row['divergence_rate']:.0f} % | {row['median_torque_noise_nm']:.3f} "
                f"| {_percent(row.get('mean_time_at_limit'))} |"
            )
        lines += [
            "",
            "| candidate | reference | median ratio [95% CI] | win rate | Wilcoxon p (log ratios) | sign test p |",
            "|---|---|---|---|---|---|",
        ]
        for row in heldout["paired"]:
            if row.get("undefined"):
                why = f"undefined ({row['undefined']})"
                lines.append(f"| {row['candidate']} | {row['reference']} | {why} | — | — | — |")
                continue
            lines.append(
                f"| {row['candidate']} | {row['reference']} | {_number(row['median_ratio'])} "
                f"[{_number(row['ratio_ci_low'])}, {_number(row['ratio_ci_high'])}] | "
                f"{_number(None if row['win_rate'] is None else 100 * row['win_rate'], '.0f')} % "
                f"| {_number(row['wilcoxon_p'], '.2g')} | {_number(row.get('sign_p'), '.2g')} |"
            )
    return "\n".join(lines) + "\n"


def _percent(share: float | None) -> str:
    """A share in [0, 1] as a percentage, or — (no torque limit known, or a result set without it)."""
    return "—" if share is None else f"{100 * share:.1f} %"


def _convergence_line(name: str, entry: dict, trials: int) -> str:
    """One controller's convergence, in words: reached the budget or not, still improving or not."""
    curve = entry.get("best_so_far") or []
    done = len(curve)
    reach = "" if entry.get("reached_trials", True) else f" ({entry['stopped']}: did not reach {trials})"
    if not curve or curve[-1] is None:
        return f"{name}: no feasible trial in {done} completed{reach}."
    last_third = math.ceil(done / 3)
    before = curve[done - last_third - 1] if done - last_third - 1 >= 0 else None
    change = "" if before is None else f", {100 * (curve[-1] - before) / before:+.1f} % over the last {last_third}"
    state = "still improving (> 1 % over the last third)" if entry["still_improving"] else "flat over the last third"
    return f"{name}: best {curve[-1]:.4g} mm after {done} completed trials{change}: {state}{reach}."


def _number(value, form: str = ".3f") -> str:
    return "—" if value is None else format(value, form)
