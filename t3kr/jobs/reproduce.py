"""`t3kr reproduce`: both scenarios, the paper's controllers, several noise seeds.

Writes into the output folder: `runs/s{scenario}_{controller}_seed{seed}.npz`,
`replays/` (an HTML replay of each run and `compare_s{scenario}.html`), `table.md`,
`table.csv`, `results.json` and the figures `fig2_path_s*.png`, `fig_errors_s*.png`,
`fig_torques_s*.png`.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from t3kr.errors import DivergenceError
from t3kr.experiments import figures as plots
from t3kr.experiments.run import Run, improvement
from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Conditions, Scenario
from t3kr.viewer.replay import write_replay

SUMMARY_KEYS = (
    "rmse_x_mm",
    "rmse_j_deg",
    "peak_torque_nm",
    "landing_error_mm",
    "rms_torque_nm",
    "torque_noise_nm",
    "energy_tau2",
    "energy_work",
)


def prepare_output(out: Path, overwrite: bool) -> Path:
    """Create `out`, refusing to write into a non-empty folder unless `overwrite`."""
    out = Path(out)
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise FileExistsError(f"output folder {out} is not empty; pass --overwrite to replace its results")
    out.mkdir(parents=True, exist_ok=True)
    return out


def load_gains(path: Path) -> dict[str, dict]:
    """Gains per controller display name from a JSON file.

    Accepts {"IRC": {"lam": 300, ...}, ...} or the `gains.json` of `t3kr tune`
    ({"IRC": {"tuned": {...}, "table2": {...}, ...}}), whose "tuned" set is taken.

    Raises:
        ParameterError: unreadable file, or a controller or gain it does not know.
    """
    from t3kr.errors import ParameterError
    from t3kr.experiments.scenarios import display_name

    try:
        document = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise ParameterError(f"cannot read gains from {path}: {error}") from error
    if not isinstance(document, dict):
        raise ParameterError(f"gains file {path} must hold a mapping of controller names to gains")
    gains = {}
    for name, entry in document.items():
        values = entry.get("tuned", entry) if isinstance(entry, dict) else None
        if not isinstance(values, dict):
            raise ParameterError(f"gains file {path}: the entry of {name!r} is not a mapping of gains")
        gains[display_name(name)] = {key: float(value) for key, value in values.items()}
    return gains


def summarize(indices: list[dict], divergences: list[str] = ()) -> dict:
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
) -> dict:
    """Run every scenario × controller × seed, write the results, return them.

    Args:
        out: output folder (created; must be empty unless `overwrite`).
        seeds: number of noise seeds (0 … seeds − 1) per scenario and controller.
        conditions: run conditions (defaults if None).
        scenarios: scenario numbers.
        controllers: display names (see `CONTROLLER_KEYS`).
        overwrite: allow replacing the results of an earlier call in `out`.
        progress: a tqdm-like factory `progress(total=..., desc=...)`, or None.
        figures: write the figures.
        gains: per display name, gain fields overriding the defaults (Table 2), as
            read by `load_gains`.
        replays: write an HTML replay of every run (`replays/`) and a comparison of the
            controllers per scenario (`replays/compare_s{scenario}.html`, seed 0).
        identified_theta: Codourey θ from `t3kr.identification`; if given, FF-RISE and
            FF-ST-SMC are also run with this identified model as their feedforward, in rows
            "FF-RISE (identified)" and "FF-ST-SMC (identified)".
        identify_model: identify θ first (`t3kr.identification.identify` into
            `out/identification`) when `identified_theta` is not given.

    Returns:
        {"scenarios": {"1": {"IRC": {...means and stds...}, ...}, ...},
         "conditions": {...}, "improvements": {...}, "timing_s": float}
    """
    conditions = conditions or Conditions()
    out = prepare_output(out, overwrite)
    if identify_model and identified_theta is None:
        from t3kr.identification import identify

        identified_theta = identify(out / "identification", noise_std=conditions.noise_std, overwrite=overwrite).theta
    runs_dir = out / "runs"
    started = time.perf_counter()
    results: dict = {"scenarios": {}, "conditions": conditions.as_dict(), "gain_overrides": gains or {}}
    if identified_theta is not None:
        results["identified_theta"] = np.asarray(identified_theta, dtype=float).tolist()
    identified = [] if identified_theta is None else [name for name in ("FF-RISE", "FF-ST-SMC") if name in controllers]
    total = len(scenarios) * (len(controllers) + len(identified)) * seeds
    bar = progress(total=total, desc="runs") if progress else None
    for number in scenarios:
        scenario = Scenario(number, conditions)
        per_controller: dict[str, dict] = {}
        shown: dict[str, Run] = {}  # the first run of each controller that did not diverge
        gains_used: dict[str, dict] = {}
        rows = [(name, name, scenario) for name in controllers]
        if identified:
            with_identified = Scenario(
                number,
                dataclasses.replace(conditions, ff_model="identified", identified_theta=tuple(identified_theta)),
            )
            rows += [(f"{name} (identified)", name, with_identified) for name in identified]
        for label, name, runner in rows:
            indices, divergences = [], []
            stem = label.lower().replace(" (identified)", "-identified")
            for seed in range(seeds):
                try:
                    run = runner.run(name, seed=seed, **(gains or {}).get(name, {}))
                except DivergenceError as error:
                    divergences.append(f"seed {seed}: {str(error).split(': q =')[0]}")
                    if bar is not None:
                        bar.update(1)
                    continue
                path = run.save(runs_dir / f"s{number}_{stem}_seed{seed}.npz", overwrite=overwrite)
                if replays:
                    write_replay(
                        [run], out / "replays" / f"{path.stem}.html", overwrite=overwrite, robot=scenario.robot
                    )
                indices.append(run.indices().as_dict())
                if label not in shown:
                    shown[label] = run
                    gains_used[label] = run.metadata["gains"]
                if bar is not None:
                    bar.update(1)
            per_controller[label] = summarize(indices, divergences)
        results["scenarios"][str(number)] = per_controller
        if replays and len(shown) > 1:
            write_replay(
                list(shown.values()),
                out / "replays" / f"compare_s{number}.html",
                overwrite=overwrite,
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
            plots.plot_reference_path(scenario.reference, out / f"fig2_path_s{number}.png")
            title = f"Scenario {number} ({scenario.plan.task.acceleration_g:g} G)"
            plots.plot_cartesian_errors(shown, out / f"fig_errors_s{number}.png", f"{title}: Cartesian errors, seed 0")
            plots.plot_torques(shown, out / f"fig_torques_s{number}.png", f"{title}: torques", scenario.torque_limit)
    if bar is not None:
        bar.close()
    results["improvements"] = _improvements(results["scenarios"])
    results["timing_s"] = time.perf_counter() - started
    (out / "results.json").write_text(json.dumps(results, indent=2))
    _write_tables(results, out)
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


def _write_tables(results: dict, out: Path) -> None:
    conditions = results["conditions"]
    lines = [
        "| scenario | controller | RMSE_x [mm] | RMSE_J [deg] | peak joint torque [N·m] (joints 1–4) "
        "| landing error [mm] (objects 1–3) |",
        "|---|---|---|---|---|---|",
    ]
    rows = []
    for number, controllers in results["scenarios"].items():
        acceleration = results["tasks"][number]["acceleration_g"]
        for name, row in controllers.items():
            if "diverged" in row:
                lines.append(
                    f"| {number} ({acceleration:g} G) | {name} | diverged: {'; '.join(row['diverged'])} | | | |"
                )
                rows.append([number, acceleration, name] + [None] * 11)
                continue
            peak = ", ".join(f"{v:.1f}" for v in row["peak_torque_nm"])
            landing = ", ".join(f"{v:.1f}" for v in row["landing_error_mm"])
            lines.append(
                f"| {number} ({acceleration:g} G) | {name} | {row['rmse_x_mm']:.4f} ± {row['rmse_x_mm_std']:.4f} "
                f"| {row['rmse_j_deg']:.5f} ± {row['rmse_j_deg_std']:.5f} | {peak} | {landing} |"
            )
            rows.append(
                [
                    number,
                    acceleration,
                    name,
                    row["rmse_x_mm"],
                    row["rmse_x_mm_std"],
                    row["rmse_j_deg"],
                    row["rmse_j_deg_std"],
                    *row["peak_torque_nm"],
                    *row["landing_error_mm"],
                ]
            )
        for name, gain in results["improvements"].get(number, {}).items():
            lines.append(
                f"| {number} | IMP of IRC w.r.t. {name} | {gain['rmse_x_pct']:.1f} % | {gain['rmse_j_pct']:.1f} % | | |"
            )
    lines += [
        "",
        f"Conditions: control rate {conditions['control_rate']:g} Hz, joint noise σ = {conditions['noise_std']:g} rad, "
        f"controllers' inertia error ×{conditions['inertia_error']:g}, payload unknown to the models, "
        f"feedforward model: {conditions['ff_model']}"
        + (
            " (rows '(identified)': the Codourey model with identified parameters)"
            if results.get("identified_theta")
            else ""
        )
        + f", gear ratio {conditions['gear_ratio']:g}, plant engine: {conditions.get('plant', 'pinocchio')}, "
        f"torque saturation {'ON' if conditions['saturation'] else 'OFF'} "
        f"(actuator limit {conditions['torque_limit_nm']:g} N·m). Gains: "
        + (
            "Table 2, except "
            + "; ".join(
                f"{name}: " + ", ".join(f"{key}={value:.4g}" for key, value in values.items())
                for name, values in results["gain_overrides"].items()
            )
            if results["gain_overrides"]
            else "Table 2 (IRC-alg: Table 2 with its own α = 0.6, see studies/alpha_scan.py)"
        )
        + ". Mean ± std over the noise seeds.",
    ]
    (out / "table.md").write_text("\n".join(lines) + "\n")
    with (out / "table.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(
            [
                "scenario",
                "acceleration_g",
                "controller",
                "rmse_x_mm",
                "rmse_x_mm_std",
                "rmse_j_deg",
                "rmse_j_deg_std",
                "peak_tau1_nm",
                "peak_tau2_nm",
                "peak_tau3_nm",
                "peak_tau4_nm",
                *[f"landing{k}_mm" for k in range(1, 4)],
            ]
        )
        writer.writerows(rows)
