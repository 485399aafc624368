"""`tune`: one Optuna study per controller, the same sampler and the same number of trials.

The client owns the studies (ask-and-tell): it asks each study for a batch of trials, submits
their evaluations to the executor (this process or Dask workers), and tells the results back
once the whole batch is in, in trial order; a diverged evaluation is told `TrialState.FAIL`.
A study asks its next batch only after telling the last, so what its sampler sees does not
depend on which evaluation finished first: the trials are the same on any machine, under any
load, and for any number of workers that gives the same batch size. The studies run side by
side so that the workers stay busy; each stops at exactly `trials` evaluated trials, across
resumes.
"""

from __future__ import annotations

import json
import math
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path

from t3kr.errors import ParameterError
from t3kr.experiments.provenance import provenance
from t3kr.experiments.tuning.objective import Evaluation, evaluate, evaluate_generation
from t3kr.experiments.tuning.parallel import InProcess
from t3kr.experiments.tuning.settings import (
    BUDGET_REFERENCE,
    ENGINES,
    GENERATION,
    TORQUE_BUDGET,
    TuneSettings,
    torque_budget,
)
from t3kr.experiments.tuning.space import from_search, search_space, start_gains, suggest, to_search
from t3kr.experiments.tuning.study import (
    BATCH_SIZE,
    BUDGET,
    EVALUATED,
    best_so_far,
    best_trials,
    completed_trials,
    evaluated_trials,
    failed_trials,
    open_storage,
    open_study,
    require_optuna,
    scores,
    still_improving,
    storage_url,
)
from t3kr.experiments.tuning.training import Sample

__all__ = ["BUDGET_REFERENCE", "ENGINES", "GENERATION", "TORQUE_BUDGET", "TuneSettings", "torque_budget", "tune"]


def tune(
    out: Path,
    settings: TuneSettings,
    samples: Sequence[Sample],
    *,
    storage: str | None = None,
    resume: bool = False,
    executor=None,
    progress: Callable | None = None,
    evaluate_fn: Callable[..., Evaluation] = evaluate,
    spec: dict | None = None,
) -> dict:
    """Tune every controller of `settings` on the training `samples`; write the results to `out`.

    Writes `out/gains.json` (per controller "tuned" and "table2" gain sets, readable by
    `t3kr reproduce --gains`), `out/tuning.json` (settings, the torque budget, budgets, scores,
    convergence, timing) and `out/trials.csv` (every trial).

    Args:
        out: output folder (created).
        settings: controllers, trials, sampler, objective, torque budget.
        samples: the training conditions, all run by every trial.
        storage: Optuna storage URL or journal file; `sqlite:///out/study.db` if None.
        resume: continue the studies in the storage up to `settings.trials` completed trials each.
        executor: where trials run (`parallel.executor(...)`); this process if None.
        progress: a tqdm-like factory, or None.
        evaluate_fn: (controller, gains, samples) → `Evaluation`; the simulator by default.
        spec: description of the training spec, stored with the study and the results.

    Returns:
        The content of `tuning.json`.
    """
    optuna = require_optuna()
    out = Path(out)
    starts = {name: start_gains(settings.source(name)) for name in settings.controllers}  # before any file
    found = sorted(path.name for path in out.iterdir()) if out.is_dir() else None
    out.mkdir(parents=True, exist_ok=True)
    url = storage_url(storage, out)
    executor = executor or InProcess()
    # Not compared on resume; the study records its generation itself.
    how = ("controllers", "trials", "max_failed", "plugins", "engine", "generation")
    keyed = {key: value for key, value in asdict(settings).items() if key not in how}
    study_settings = {**keyed, "samples": [sample.description() for sample in samples]}
    study_settings = json.loads(json.dumps(study_settings))  # as the storage gives it back (tuples as lists)
    try:
        backend = open_storage(url)
        studies = {
            name: open_study(
                backend,
                name,
                settings.sampler,
                settings.objective,
                settings.seed,
                to_search(settings.source(name), starts[name]),  # enqueued in search coordinates
                resume,
                study_settings,
                constrained=settings.constrained,
            )
            for name in settings.controllers
        }
        budget = _study_budget(studies, settings, samples, evaluate_fn)
    except BaseException:  # a failed start leaves `out` as it was found, so the retry is not refused
        _restore(out, found)
        raise
    limit = budget["max_torque_noise_nm"]
    counts = {name: [len(completed_trials(study)), len(failed_trials(study))] for name, study in studies.items()}

    def remaining(name: str) -> int:
        """Trials the study may still ask: neither its completed nor its failed count is overshot."""
        completed, failed = counts[name]
        return max(0, min(settings.trials - completed, settings.failures_allowed - failed))

    lockstep = settings.engine == "lockstep" and evaluate_fn is evaluate
    size = settings.generation or (GENERATION if lockstep else batch_size(executor.workers, len(studies)))
    sizes = {name: _study_batch_size(study, size) for name, study in studies.items()}
    # A generation is cut into as many submissions as keep the workers busy beside the other studies.
    parts = batch_size(executor.workers, len(studies)) if lockstep else None
    to_complete = sum(max(0, settings.trials - completed) for completed, _ in counts.values())
    bar = progress(total=to_complete, desc="completed trials") if progress else None
    started = time.perf_counter()
    batches: dict[str, list] = {name: [] for name in studies}  # (trials, future), in trial order
    finished: dict[str, int] = dict.fromkeys(studies, 0)
    owner: dict = {}  # future -> study name

    def launch(name: str) -> None:
        asked = []
        for _ in range(min(sizes[name], remaining(name))):
            trial = studies[name].ask()
            gains = suggest(trial, settings.source(name))
            _check_point(settings.source(name), trial.params)
            if trial.user_attrs.get("start"):  # Table 2 itself, not its image through the coordinates
                gains = dict(starts[name])
            asked.append((trial, gains))
        if parts is None:  # one submission per trial
            chunks = [asked[i : i + 1] for i in range(len(asked))]
        else:  # the generation's runs in lanes, in `parts` submissions
            step = math.ceil(len(asked) / parts)
            chunks = [asked[i : i + step] for i in range(0, len(asked), step)]
        for chunk in chunks:
            trials = [(trial, gains) for trial, gains in chunk]
            if parts is None:
                future = executor.submit(evaluate_fn, settings.source(name), chunk[0][1], list(samples))
            else:
                gain_sets = [gains for _, gains in chunk]
                future = executor.submit(evaluate_generation, settings.source(name), gain_sets, list(samples))
            owner[future] = name
            batches[name].append((trials, future))

    def tell_batch(name: str) -> None:
        """Tell the batch of `name` in trial order.

        An evaluation that raised is told FAIL (not evaluated: neither completed nor failed);
        its error is raised once the whole batch is told.
        """
        error: BaseException | None = None
        for trials, future in batches[name]:
            try:
                result = future.result()
            except BaseException as raised:
                for trial, _ in trials:
                    studies[name].tell(trial, state=optuna.trial.TrialState.FAIL)
                error = error or raised
                continue
            for (trial, gains), evaluation in zip(trials, result if parts is not None else [result], strict=True):
                completed = _tell(studies[name], trial, gains, evaluation, settings, limit, optuna)
                counts[name][0 if completed else 1] += 1
                if bar is not None and completed:
                    bar.update(1)
        batches[name], finished[name] = [], 0
        if error is not None:
            raise error

    try:
        while True:
            for name in studies:
                if not batches[name] and remaining(name) > 0:
                    launch(name)
            if not owner:
                break
            name = owner.pop(executor.next_done())
            finished[name] += 1
            if finished[name] == len(batches[name]):
                tell_batch(name)
    finally:
        if bar is not None:
            bar.close()
    results = _results(studies, settings, url, spec, time.perf_counter() - started, sizes, budget)
    results["engine"] = "lockstep" if lockstep else "single"
    _write(out, results, studies)
    return results


def _study_budget(studies: dict, settings: TuneSettings, samples, evaluate_fn) -> dict:
    """The torque budget stored with the studies (a resumed one keeps its own), else computed and stored."""
    stored = [study.user_attrs[BUDGET] for study in studies.values() if BUDGET in study.user_attrs]
    if stored and any(entry != stored[0] for entry in stored):
        raise ParameterError("the studies in the storage have different torque budgets; use another --out or --storage")
    budget = stored[0] if stored else json.loads(json.dumps(torque_budget(settings, samples, evaluate_fn)))
    for study in studies.values():
        if BUDGET not in study.user_attrs:
            study.set_user_attr(BUDGET, budget)
    return budget


def _check_point(controller: str, params: dict[str, float]) -> None:
    """Raise `ParameterError` if a trial's coordinate is outside its bounds (a sampler's bug)."""
    for name, bounds in search_space(controller).items():
        if params[name] not in bounds:
            raise ParameterError(f"{controller}: {name} = {params[name]!r} outside [{bounds.low:g}, {bounds.high:g}]")


def _restore(out: Path, found: list[str] | None) -> None:
    """Remove what a failed start wrote in `out`: the folder if it was absent, else the new entries."""
    try:
        if found is None:
            shutil.rmtree(out, ignore_errors=True)
            return
        for path in out.iterdir():
            if path.name not in found:
                shutil.rmtree(path) if path.is_dir() else path.unlink()
    except OSError:  # the start's own error is the one to report
        pass


def batch_size(workers: int, studies: int) -> int:
    """Trials a study asks at once: enough for `studies` side by side to fill `workers`.

    A study's trials depend on this number (its sampler sees the results batch by batch), not
    on the number of workers as such: 1 or 2 workers with three studies both give batches of 1.
    """
    return max(1, math.ceil(workers / max(1, studies)))


def _study_batch_size(study, size: int) -> int:
    """The batch size a study was made with (stored with it), or `size` for a new study.

    A resumed study keeps its batches whatever the number of workers now.
    """
    stored = study.user_attrs.get(BATCH_SIZE)
    if stored is None:
        study.set_user_attr(BATCH_SIZE, size)
        return size
    return int(stored)


def _tell(study, trial, gains: dict, evaluation: Evaluation, settings: TuneSettings, limit, optuna) -> bool:
    """Tell one trial its evaluation; True if it completed (counts in the budget), False if it diverged."""
    record = {
        "gains": {key: float(value) for key, value in gains.items()},
        "rmse_x_mm_per_sample": list(evaluation.rmse_x_mm),
        "torque_noise_nm_per_sample": list(evaluation.torque_noise_nm),
        "seconds": evaluation.seconds,
        "diverged": evaluation.diverged,
    }
    if evaluation.diverged is not None:
        trial.set_user_attr(EVALUATED, record)
        study.tell(trial, state=optuna.trial.TrialState.FAIL)
        return False
    rmse, noise = evaluation.aggregate(settings.quantile)
    trial.set_user_attr(EVALUATED, {**record, "rmse_x_mm": rmse, "torque_noise_nm": noise})
    if limit is not None:  # read by TPE and NSGA-II from the trial (Optuna >= 5): > 0 is infeasible
        trial.set_constraint("torque_noise_nm", noise - limit)
    study.tell(trial, [rmse, noise] if settings.objective == "pareto" else rmse)
    return True


def _results(
    studies: dict,
    settings: TuneSettings,
    url: str,
    spec: dict | None,
    seconds: float,
    sizes: dict[str, int],
    budget: dict,
) -> dict:
    limit = budget["max_torque_noise_nm"]
    controllers = {}
    for name, study in studies.items():
        source = settings.source(name)
        trials = evaluated_trials(study)
        completed = completed_trials(study)
        failed = failed_trials(study)
        start = next((t for t in trials if t.user_attrs.get("start")), None)
        best = best_trials(study, limit)
        chosen = min(best, key=lambda t: t.values[0]) if best else None
        curve = best_so_far(completed, limit)
        reached = len(completed) >= settings.trials
        start_noise = scores(start).get("torque_noise_nm") if start else None
        controllers[name] = {
            "source": source,
            "table2": start_gains(source),
            "tuned": _gains(source, chosen) if chosen else None,
            "train_rmse_x_mm": scores(chosen)["rmse_x_mm"] if chosen else None,
            "train_torque_noise_nm": scores(chosen)["torque_noise_nm"] if chosen else None,
            "table2_train_rmse_x_mm": scores(start).get("rmse_x_mm") if start else None,
            "table2_train_torque_noise_nm": start_noise,
            "table2_feasible": None if start_noise is None else limit is None or start_noise <= limit,
            "table2_diverged": scores(start)["diverged"] if start else None,
            "best_trial": chosen.number if chosen else None,
            "trials": len(completed),
            "failed": len(failed),
            "evaluated": len(trials),
            "infeasible": sum(limit is not None and scores(t)["torque_noise_nm"] > limit for t in completed),
            "reached_trials": reached,
            "stopped": None
            if reached
            else f"stopped after {len(failed)} diverged trials with {len(completed)} of {settings.trials} completed",
            "best_so_far": curve,
            "still_improving": still_improving(curve),
            "evaluation_seconds": sum(scores(t)["seconds"] for t in trials),
            "trial_points": [[scores(t)["rmse_x_mm"], scores(t)["torque_noise_nm"]] for t in completed],
            "table2_point": [scores(start)["rmse_x_mm"], scores(start)["torque_noise_nm"]]
            if start and "rmse_x_mm" in scores(start)
            else None,
            "pareto_front": [
                {"rmse_x_mm": t.values[0], "torque_noise_nm": t.values[1], "gains": _gains(source, t)} for t in best
            ]
            if settings.objective == "pareto"
            else None,
        }
    return {
        "settings": asdict(settings),
        "torque_budget": budget,
        "batch_size": sizes,
        "storage": url,
        "training": spec,
        "controllers": controllers,
        "wall_seconds_this_session": seconds,
        "provenance": provenance(["t3kr.experiments.tuning.runner"]),
    }


def _gains(controller: str, trial) -> dict[str, float]:
    """The gains a trial ran with (its record), not its search coordinates."""
    recorded = scores(trial).get("gains")
    return dict(recorded) if recorded is not None else from_search(controller, dict(trial.params))


def _write(out: Path, results: dict, studies: dict) -> None:
    gains = {  # by source: a plug-in's path, so that `--gains` files read it back
        entry["source"]: {key: entry[key] for key in ("tuned", "table2", "train_rmse_x_mm", "trials", "failed")}
        for name, entry in results["controllers"].items()
        if entry["tuned"] is not None
    }
    (out / "gains.json").write_text(json.dumps(gains, indent=2))
    (out / "tuning.json").write_text(json.dumps(results, indent=2))
    limit = results["torque_budget"]["max_torque_noise_nm"]
    lines = ["controller,trial,state,rmse_x_mm,torque_noise_nm,feasible,diverged,params,gains"]
    for name, study in studies.items():
        for trial in evaluated_trials(study):
            rmse = scores(trial).get("rmse_x_mm", math.nan)
            noise = scores(trial).get("torque_noise_nm", math.nan)
            feasible = "" if math.isnan(noise) else str(limit is None or noise <= limit).lower()
            diverged = (scores(trial)["diverged"] or "").replace(",", ";")
            params = " ".join(f"{key}={value:.6g}" for key, value in trial.params.items())
            ran_with = _gains(results["controllers"][name]["source"], trial)
            ran = " ".join(f"{key}={value:.6g}" for key, value in ran_with.items())
            lines.append(
                f"{name},{trial.number},{trial.state.name},{rmse:.6g},{noise:.6g},{feasible},{diverged},{params},{ran}"
            )
    (out / "trials.csv").write_text("\n".join(lines) + "\n")
