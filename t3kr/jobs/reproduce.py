"""`t3kr reproduce`: both scenarios, the paper's controllers, several noise seeds.

Writes into the output folder: `runs/s{scenario}_{controller}_seed{seed}.npz`,
`replays/` (an HTML replay of each run and `compare_s{scenario}.html`), `table.md`,
`table.csv` (RMSE_x, RMSE_J, torque noise, time at the torque limit, peak torques, landing
errors per scenario and controller), `results.json` and the figures `fig2_path_s*.png`, `fig_errors_s*.png`,
`fig_torques_s*.png`, and last `manifest.json` (every file with its SHA-256, `"complete": true`).
It writes them into `out.partial/` first and moves the set into place when it is complete
(`ResultFolder`); a diverged run is saved up to its divergence and marked in the tables.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from t3kr import checks
from t3kr.errors import DivergenceError
from t3kr.experiments import figures as plots
from t3kr.experiments.gains_file import load_gains
from t3kr.experiments.provenance import provenance
from t3kr.experiments.records import ResultFolder
from t3kr.experiments.run import Run, improvement
from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Conditions, Scenario
from t3kr.jobs.tables import write_tables
from t3kr.viewer.replay import write_replay

__all__ = ["load_gains", "reproduce", "summarize"]

SUMMARY_KEYS = (
    "rmse_x_mm",
    "rmse_j_deg",
    "peak_torque_nm",
    "landing_error_mm",
    "rms_torque_nm",
    "torque_noise_nm",
    "time_at_limit",
    "energy_tau2",
    "energy_work",
)


def identify_on(conditions: Conditions, out: Path, seed: int = 0, overwrite: bool = False, progress=None):
    """`t3kr.identification.identify` on the plant of `conditions` (reducer, friction, encoders).

    Returns:
        The `IdentificationResult` (its friction estimate, if any, in `conditions["friction"]`).
    """
    from t3kr.identification import identify
    from t3kr.model.parameters import Drive, RobotParameters

    params = RobotParameters(drive=Drive(gear_ratio=conditions.gear_ratio))
    return identify(
        out,
        seed=seed,
        noise_std=conditions.noise_std,
        overwrite=overwrite,
        progress=progress,
        params=params,
        friction=conditions.friction(),
        quantum=conditions.sensor().quantum,
    )


def summarize(indices: list[dict], divergences: Sequence[str] = ()) -> dict:
    """Mean (and `<key>_std` over seeds) of each index; lists are averaged per element.

    A controller that diverged on any seed gets None for every index and, under
    "diverged", the message of each diverged seed: its indices would not compare.
    """
    if divergences:
        summary: dict = {key: None for name in SUMMARY_KEYS for key in (name, f"{name}_std")}
        summary["diverged"] = list(divergences)
        return summary
    summary = {}
    for key in SUMMARY_KEYS:
        values = np.array([entry[key] for entry in indices], dtype=float)
        summary[key] = values.mean(axis=0).tolist()
        summary[f"{key}_std"] = values.std(axis=0).tolist()
    return summary


def job_config(
    seeds: int,
    conditions: Conditions,
    scenarios: Sequence[int],
    controllers: Sequence[str],
    gains: dict | None,
    figures: bool,
    replays: bool,
    identified_theta,
    identify_model: bool,
) -> dict:
    """The options that determine a reproduce result set (a resume must give the same)."""
    return {
        "seeds": int(seeds),
        "conditions": conditions.as_dict(),
        "scenarios": [int(n) for n in scenarios],
        "controllers": list(controllers),
        "gains": gains or {},
        "figures": bool(figures),
        "replays": bool(replays),
        "identified_theta": None if identified_theta is None else np.asarray(identified_theta, float).tolist(),
        "identify_model": bool(identify_model),
    }


def _one_run(folder: ResultFolder, name: str, runner: Scenario, label: str, seed: int, options: dict) -> Run | None:
    """The run of one row and seed: read back if finished before, else simulated and saved.

    A diverged run is saved up to its divergence (its metadata says when and why); None
    if it diverged before a second sample.
    """
    if folder.done(name):
        return Run.load(folder.staging / name)
    try:
        run: Run = runner.run(label, seed=seed, **options)
    except DivergenceError as error:
        if error.run is None:
            return None
        run = error.run
    with folder.atomic(name) as temporary:
        run.save(temporary, overwrite=True)
    return run


def _divergence_headline(name: str, diverged: dict | None) -> str:
    """The headline of a divergence ("irc diverged at t = 0.3510 s") from a run's metadata["diverged"]."""
    if not diverged:
        return f"{name} diverged at t = 0"
    if "reason" not in diverged:  # a run saved before the record named its reason
        return str(diverged["message"])
    return DivergenceError(diverged["reason"], time=diverged["time_s"]).headline


def reproduce(
    out: Path,
    seeds: int = 3,
    conditions: Conditions | None = None,
    scenarios: Sequence[int] = (1, 2),
    controllers: Sequence[str] = PAPER_CONTROLLERS,
    overwrite: bool = False,
    progress: Callable | None = None,
    figures: bool = True,
    gains: dict[str, dict] | None = None,
    replays: bool = True,
    identified_theta: np.ndarray | None = None,
    identify_model: bool = False,
    resume: bool = False,
    identified_friction: np.ndarray | None = None,
) -> dict:
    """Run every scenario × controller × seed, write the results, return them.

    The results are written into `out.partial/` and moved into `out` when complete
    (`t3kr.experiments.records.ResultFolder`); an interrupted call leaves `out` as it was.

    Args:
        out: output folder (created; must be empty unless `overwrite`).
        seeds: number of noise seeds (0 … seeds − 1) per scenario and controller, >= 1.
        conditions: run conditions (defaults if None).
        scenarios: scenario numbers.
        controllers: labels (`t3kr.experiments.controllers.BUILTIN_CONTROLLERS`) or short
            names, or plug-ins' "package.module:Class" (their rows are labelled by their `name`).
        overwrite: replace the result set of an earlier call in `out` as a whole (and
            discard an interrupted one).
        progress: a tqdm-like factory `progress(total=..., desc=...)`, or None.
        figures: write the figures.
        gains: per label, gain fields overriding the defaults (Table 2), as
            read by `load_gains`.
        replays: write an HTML replay of every run (`replays/`) and a comparison of the
            controllers per scenario (`replays/compare_s{scenario}.html`, seed 0).
        identified_theta: Codourey θ from `t3kr.identification`; if given, FF-RISE and
            FF-ST-SMC are also run with this identified model as their feedforward, in rows
            "FF-RISE (identified)" and "FF-ST-SMC (identified)".
        identify_model: identify θ first (`t3kr.identification.identify` into
            `out/identification`, on the plant of `conditions`: its reducer, friction and
            encoders) when `identified_theta` is not given; with friction in the plant, the
            identified friction is compensated in the "(identified)" rows.
        identified_friction: identified Coulomb and viscous friction (8 values, see
            `Conditions.identified_friction`) for the "(identified)" rows, or None.
        resume: finish the interrupted call with the same options in `out.partial/`:
            the runs it finished are read back, not run again.

    Returns:
        {"scenarios": {"1": {"IRC": {...means and stds...}, ...}, ...},
         "conditions": {...}, "improvements": {...}, "timing_s": float}

    Raises:
        ParameterError: seeds < 1, or an unknown scenario or controller.
        OutputExistsError, OutputError: see `ResultFolder`.
    """
    from t3kr.errors import ParameterError
    from t3kr.experiments.controllers import resolve_controller

    conditions = conditions or Conditions()
    seeds = checks.integer("seeds", seeds, low=1)
    bad = [n for n in scenarios if n not in (1, 2)]
    if bad or not scenarios:
        raise ParameterError(f"scenarios = {list(scenarios)!r}: expected a non-empty list of 1 and 2")
    choices = [resolve_controller(name) for name in controllers]
    controllers = [choice.label for choice in choices]
    sources = {choice.label: choice.source for choice in choices}
    if len(set(controllers)) != len(controllers):
        raise ParameterError(f"controllers = {controllers!r}: each controller once")
    folder = ResultFolder(
        out,
        tool="t3kr reproduce",
        config=job_config(
            seeds,
            conditions,
            scenarios,
            list(sources.values()),
            gains,
            figures,
            replays,
            identified_theta,
            identify_model,
        )
        | {"identified_friction": None if identified_friction is None else np.asarray(identified_friction).tolist()},
        overwrite=overwrite,
        resume=resume,
    )
    staging = folder.staging
    if identify_model and identified_theta is None:
        from t3kr.identification import load_friction, load_theta

        if folder.done("identification/manifest.json") and not (staging / "identification.partial").exists():
            identified_theta = load_theta(staging / "identification")  # identified before an interruption
            identified_friction = load_friction(staging / "identification")
        else:
            result = identify_on(conditions, staging / "identification", overwrite=True)
            identified_theta = result.theta
            friction = result.conditions["friction"]
            identified_friction = np.asarray(friction["estimate"]) if isinstance(friction, dict) else None
    started = time.perf_counter()
    results: dict = {"scenarios": {}, "conditions": conditions.as_dict(), "gain_overrides": gains or {}}
    if identified_theta is not None:
        results["identified_theta"] = np.asarray(identified_theta, dtype=float).tolist()
    if identified_friction is not None:
        results["identified_friction"] = np.asarray(identified_friction, dtype=float).tolist()
    identified = [] if identified_theta is None else [name for name in ("FF-RISE", "FF-ST-SMC") if name in controllers]
    total = len(scenarios) * (len(controllers) + len(identified)) * seeds
    bar = progress(total=total, desc="runs") if progress else None
    for number in scenarios:
        scenario = Scenario(number, conditions)
        per_controller: dict[str, dict] = {}
        shown: dict[str, Run] = {}  # the first run of each controller that did not diverge
        gains_used: dict[str, dict] = {}
        rows = [(name, name, sources[name], scenario) for name in controllers]  # (row, gains key, source, runner)
        if identified and identified_theta is not None:  # identified is empty without a θ
            with_identified = Scenario(
                number,
                dataclasses.replace(
                    conditions,
                    ff_model="identified",
                    identified_theta=tuple(identified_theta),
                    identified_friction=None if identified_friction is None else tuple(identified_friction),
                ),
            )
            rows += [(f"{name} (identified)", name, name, with_identified) for name in identified]
        for label, key, name, runner in rows:
            indices, divergences = [], []
            stem = label.lower().replace(" (identified)", "-identified")
            for seed in range(seeds):
                run_name = f"runs/s{number}_{stem}_seed{seed}.npz"
                run = _one_run(folder, run_name, runner, name, seed, (gains or {}).get(key, {}))
                if bar is not None:
                    bar.update(1)
                diverged = None if run is None else run.metadata.get("diverged")
                if run is None or diverged:
                    divergences.append(f"seed {seed}: {_divergence_headline(label, diverged)}")
                    continue
                replay_name = f"replays/{Path(run_name).stem}.html"
                if replays and not folder.done(replay_name):
                    write_replay([run], folder.path(replay_name), overwrite=True, robot=scenario.robot)
                indices.append(run.indices().as_dict())
                if label not in shown:
                    shown[label] = run
                    gains_used[label] = run.metadata["gains"]
            per_controller[label] = summarize(indices, divergences)
        results["scenarios"][str(number)] = per_controller
        if replays and len(shown) > 1:
            write_replay(
                list(shown.values()),
                folder.path(f"replays/compare_s{number}.html"),
                overwrite=True,
                robot=scenario.robot,
            )
        results["conditions"].setdefault("gains", {}).update(gains_used)
        results.setdefault("tasks", {})[str(number)] = {
            "acceleration_g": scenario.plan.task.acceleration_g,
            "duration_s": scenario.plan.path.duration,
            "target_m": list(scenario.plan.task.target),
            "release_speeds_m_s": [throw.speed for throw in scenario.plan.throws],
            "masses_kg": list(scenario.plan.task.masses),
        }
        if figures and shown:
            title = f"Scenario {number} ({scenario.plan.task.acceleration_g:g} G)"
            with folder.atomic(f"fig2_path_s{number}.png") as temporary:
                plots.plot_reference_path(scenario.reference, temporary)
            with folder.atomic(f"fig_errors_s{number}.png") as temporary:
                plots.plot_cartesian_errors(shown, temporary, f"{title}: Cartesian errors, seed 0")
            with folder.atomic(f"fig_torques_s{number}.png") as temporary:
                plots.plot_torques(shown, temporary, f"{title}: torques", scenario.torque_limit)
    if bar is not None:
        bar.close()
    results["improvements"] = _improvements(results["scenarios"])
    results["timing_s"] = time.perf_counter() - started
    results["provenance"] = provenance(["t3kr.jobs.reproduce"])
    folder.write_text("results.json", json.dumps(results, indent=2))
    write_tables(results, folder)
    folder.commit()
    return results


def _improvements(scenarios: dict) -> dict:
    """IRC's improvement [%] over each other controller, Cartesian and joint RMSE."""
    table: dict = {}
    for number, rows in scenarios.items():
        if "IRC" not in rows:
            continue
        table[number] = {
            name: {
                "rmse_x_pct": improvement(row["rmse_x_mm"], rows["IRC"]["rmse_x_mm"]),
                "rmse_j_pct": improvement(row["rmse_j_deg"], rows["IRC"]["rmse_j_deg"]),
            }
            for name, row in rows.items()
            if name != "IRC" and "diverged" not in row and "diverged" not in rows["IRC"]
        }
    return table
