"""Optuna studies: storage, sampler, one study per controller, the exact budget across resumes.

Optuna is imported inside the functions: the toolkit imports without the `tune` extra.

Budget: a trial is evaluated when its user attribute "evaluation" is set; it counts in the
budget when it also completed (scored, finite: `completed_trials`). A diverged trial is
evaluated and told FAIL (`failed_trials`): recorded with its message, not counted, and a study
stops after `max_failed` of them. On `--resume`, trials left RUNNING by a client that was stopped
are told FAIL without that attribute, so they count as neither, and the study continues until
exactly `trials` trials have completed (or `max_failed` have diverged). One client owns a study
at a time (ask-and-tell; workers only compute).

Convergence: `best_so_far` is the best feasible RMSE_x after each completed trial, and
`still_improving` says whether it fell by more than 1 % over the last third of them.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from t3kr.errors import ParameterError
from t3kr.experiments.campaign import MissingExtraError

SAMPLERS = ("tpe", "cmaes", "random", "nsga2")
OBJECTIVES = ("rmse", "pareto")
EVALUATED = "evaluation"
"""User attribute of a trial that counts in the budget: its scores, {"rmse_x_mm": …, "torque_noise_nm": …,
"rmse_x_mm_per_sample": […], "torque_noise_nm_per_sample": […], "seconds": …, "diverged": message or None}."""
BUDGET = "torque_budget"
"""User attribute of a study: its torque budget (`runner.torque_budget`), kept across resumes."""
IMPROVEMENT = 0.01
"""`still_improving`: a relative fall of the best RMSE_x larger than this over the last third."""
BATCH_SIZE = "batch_size"
"""User attribute of a study: the trials it asks at once (`runner.batch_size`), kept across resumes."""


def require_optuna():
    """Import optuna (and check cmaes), or raise `MissingExtraError` naming the `tune` extra."""
    try:
        import optuna
    except ImportError as error:
        raise MissingExtraError("tuning needs Optuna: pip install 't3kr[tune]'") from error
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def storage_url(storage: str | None, out: Path) -> str:
    """The storage to use: `sqlite:///OUT/study.db` by default, else as given."""
    return f"sqlite:///{Path(out).resolve() / 'study.db'}" if storage is None else storage


def open_storage(storage: str):
    """An Optuna storage from a URL (sqlite, postgresql, ...) or a journal file.

    Args:
        storage: a database URL, or `journal:PATH` / a path ending in `.log` or `.journal`
            for a `JournalStorage` on a (shared) file system.
    """
    optuna = require_optuna()
    path = storage.removeprefix("journal:")
    if storage.startswith("journal:") or path.endswith((".log", ".journal")):
        from optuna.storages.journal import JournalFileBackend

        return optuna.storages.JournalStorage(JournalFileBackend(path))
    if "://" not in storage:
        raise ParameterError(
            f"--storage must be a database URL or a journal file (.log, journal:PATH), got {storage!r}"
        )
    return optuna.storages.RDBStorage(storage)


def make_sampler(name: str, objective: str, seed: int, x0: dict[str, float], constrained: bool = False):
    """The Optuna sampler `name`, seeded; the same call for every controller.

    Args:
        name: "tpe", "cmaes", "random" or "nsga2".
        objective: "rmse" (one objective) or "pareto" (RMSE_x and torque noise).
        seed: sampler seed.
        x0: the start (Table 2); unused (it is the first trial of every study, enqueued).
        constrained: trials carry the torque budget as a constraint (`Trial.set_constraint`,
            Optuna >= 5: the samplers read it from the trial), which TPE and NSGA-II use;
            CMA-ES cannot (refused).

    Raises:
        ParameterError: an unknown name, or a sampler that cannot do the objective.
    """
    optuna = require_optuna()
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed, population_size=20)
    if name == "cmaes":
        if objective == "pareto" or constrained:
            raise ParameterError(
                "--sampler cmaes has one objective and no constraints (the torque budget is on by default): "
                "use tpe, nsga2 or random, or --no-torque-budget"
            )
        try:
            import cmaes  # noqa: F401
        except ImportError as error:
            raise MissingExtraError("--sampler cmaes needs the cmaes package: pip install 't3kr[tune]'") from error
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    raise ParameterError(f"unknown sampler {name!r}; valid: {', '.join(SAMPLERS)}")


def open_study(
    storage,
    controller: str,
    sampler_name: str,
    objective: str,
    seed: int,
    start: dict[str, float],
    resume: bool,
    settings: dict[str, Any],
    constrained: bool = False,
):
    """Create (or, with `resume`, load) the study of one controller.

    A new study gets `start` (Table 2, in search coordinates: `space.to_search`) enqueued as its
    first trial. A loaded study must have
    been made with the same `settings` (sampler, objective, training spec, ...).

    Raises:
        ParameterError: the study exists without `resume`, or with other settings.
    """
    optuna = require_optuna()
    names = set(optuna.get_all_study_names(storage))
    exists = controller in names
    if exists and not resume:
        raise ParameterError(f"a study {controller!r} exists in the storage: pass --resume to continue it")
    finished = 0
    if exists:
        finished = len(evaluated_trials(optuna.load_study(study_name=controller, storage=storage)))
    sampler = make_sampler(
        sampler_name, objective, int(np.random.SeedSequence([seed, finished]).generate_state(1)[0]), start, constrained
    )
    directions = ["minimize", "minimize"] if objective == "pareto" else ["minimize"]
    study = optuna.create_study(
        storage=storage, study_name=controller, sampler=sampler, directions=directions, load_if_exists=exists
    )
    if exists:
        stored = study.user_attrs.get("settings")
        if stored != settings:
            changed = sorted(key for key in settings if (stored or {}).get(key) != settings[key])
            raise ParameterError(
                f"study {controller!r} was made with other settings ({', '.join(changed)}); "
                "use another --out or --storage"
            )
        _fail_stale(study)
    else:
        study.set_user_attr("settings", settings)
    states = optuna.trial.TrialState
    has_start = any(
        trial.user_attrs.get("start")
        for trial in study.get_trials(deepcopy=False)
        if trial.user_attrs.get(EVALUATED) or trial.state == states.WAITING
    )
    if not has_start:
        study.enqueue_trial(start, user_attrs={"start": True})
    return study


def evaluated_trials(study) -> list:
    """The evaluated trials (completed, or diverged and failed), in trial order."""
    return [trial for trial in study.get_trials(deepcopy=False) if trial.user_attrs.get(EVALUATED)]


def completed_trials(study) -> list:
    """The trials that count in the budget: evaluated and completed (scored, finite), in trial order."""
    optuna = require_optuna()
    return [trial for trial in evaluated_trials(study) if trial.state == optuna.trial.TrialState.COMPLETE]


def failed_trials(study) -> list:
    """The evaluated trials that diverged (told FAIL with their message), in trial order."""
    optuna = require_optuna()
    return [trial for trial in evaluated_trials(study) if trial.state == optuna.trial.TrialState.FAIL]


def best_so_far(completed: list, max_torque_noise: float | None = None) -> list[float | None]:
    """The best feasible RMSE_x [mm] after each completed trial (None until a feasible one).

    Args:
        completed: completed trials in trial order (`completed_trials`).
        max_torque_noise: the torque budget [N·m]; None: every trial is feasible.
    """
    curve: list[float | None] = []
    best: float | None = None
    for trial in completed:
        record = scores(trial)
        if max_torque_noise is None or record["torque_noise_nm"] <= max_torque_noise:
            best = record["rmse_x_mm"] if best is None else min(best, record["rmse_x_mm"])
        curve.append(best)
    return curve


def still_improving(curve: list[float | None], tolerance: float = IMPROVEMENT) -> bool:
    """Whether a best-so-far curve fell by more than `tolerance` (relative) over its last third.

    The last third is the last ⌈n/3⌉ of the n completed trials; the best before it is compared
    with the best at the end. A first feasible trial within the last third is an improvement;
    no feasible trial at all, or an empty curve, is not.
    """
    if not curve or curve[-1] is None:
        return False
    before_index = len(curve) - math.ceil(len(curve) / 3) - 1
    before = curve[before_index] if before_index >= 0 else None
    if before is None:
        return True
    return (before - curve[-1]) > tolerance * before


def scores(trial) -> dict:
    """The scores an evaluated trial was told with (see `EVALUATED`)."""
    return trial.user_attrs[EVALUATED]


def _fail_stale(study) -> None:
    """Tell FAIL the trials a stopped client left RUNNING (they do not count in the budget)."""
    optuna = require_optuna()
    for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
        study.tell(trial.number, state=optuna.trial.TrialState.FAIL)


def best_trials(study, max_torque_noise: float | None = None) -> list:
    """The best completed trial (one objective) or the Pareto front (two), feasible ones only."""
    complete = [
        trial
        for trial in completed_trials(study)
        if max_torque_noise is None or scores(trial)["torque_noise_nm"] <= max_torque_noise
    ]
    if not complete:
        return []
    if len(study.directions) == 1:
        return [min(complete, key=lambda trial: trial.values[0])]
    return pareto_front(complete)


def pareto_front(items: list, key=lambda trial: trial.values) -> list:
    """The non-dominated items for key(item) = (a, b), both minimised, ordered by a."""
    ordered = sorted(items, key=lambda item: tuple(key(item)))
    front, best_second = [], float("inf")
    for item in ordered:
        if key(item)[1] < best_second:
            front.append(item)
            best_second = key(item)[1]
    return front
