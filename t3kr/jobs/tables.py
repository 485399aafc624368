"""The tables of `t3kr reproduce`: `table.md` for people, `table.csv` for programs (a diverged row says so)."""

from __future__ import annotations

import csv
import math

import numpy as np

from t3kr.experiments.presets import describe_plant
from t3kr.experiments.records import ResultFolder


def _torque_noise(row: dict) -> float | None:
    """A row's torque noise, mean over the joints [N·m] (None in a result set written without it)."""
    noise = row.get("torque_noise_nm")
    return None if noise is None else float(np.mean(noise))


def _cell(value: float | None, spec: str, unit: str = "") -> str:
    """`value` formatted by `spec` with `unit`, or — (not known: NaN, or absent)."""
    return "—" if value is None or not math.isfinite(value) else f"{value:{spec}}{unit}"


def table3_lines(results: dict) -> tuple[list[str], list[list]]:
    """Table 3 of `results` (`reproduce`'s): its markdown lines, and its CSV rows."""
    lines = [
        "| scenario | controller | RMSE_x [mm] | RMSE_J [deg] | torque noise [N·m] | time at limit "
        "| peak joint torque [N·m] (joints 1–4) | landing error [mm] (objects 1–3) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    rows = []
    for number, controllers in results["scenarios"].items():
        acceleration = results["tasks"][number]["acceleration_g"]
        for name, row in controllers.items():
            if "diverged" in row:
                lines.append(
                    f"| {number} ({acceleration:g} G) | {name} | diverged: {'; '.join(row['diverged'])} | | | | | |"
                )
                rows.append([number, acceleration, name] + [None] * 13 + ["diverged", "; ".join(row["diverged"])])
                continue
            peak = ", ".join(f"{v:.1f}" for v in row["peak_torque_nm"])
            landing = ", ".join(f"{v:.1f}" for v in row["landing_error_mm"])
            noise, at_limit = _torque_noise(row), row.get("time_at_limit")
            lines.append(
                f"| {number} ({acceleration:g} G) | {name} | {row['rmse_x_mm']:.4f} ± {row['rmse_x_mm_std']:.4f} "
                f"| {row['rmse_j_deg']:.5f} ± {row['rmse_j_deg_std']:.5f} | {_cell(noise, '.3g')} "
                f"| {_cell(None if at_limit is None else 100 * at_limit, '.1f', ' %')} | {peak} | {landing} |"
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
                    noise,
                    at_limit,
                    *row["peak_torque_nm"],
                    *row["landing_error_mm"],
                    "ok",
                    "",
                ]
            )
        for name, gain in results["improvements"].get(number, {}).items():
            lines.append(
                f"| {number} | IMP of IRC w.r.t. {name} | {gain['rmse_x_pct']:.1f} % | {gain['rmse_j_pct']:.1f} % "
                "| | | | |"
            )
    return lines, rows


def write_tables(results: dict, folder: ResultFolder) -> None:
    """Write `table.md` and `table.csv` of `results` into `folder`."""
    conditions = results["conditions"]
    lines, rows = table3_lines(results)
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
        + ". Mean ± std over the noise seeds. Torque noise: RMS of τ above 50 Hz, mean over the joints; time "
        "at limit: share of the control samples at which some joint's |τ| is at or beyond the actuator limit "
        "(— where it is not known).",
        "",
        describe_plant(conditions),
    ]
    folder.write_text("table.md", "\n".join(lines) + "\n")
    with folder.atomic("table.csv") as temporary, temporary.open("w", newline="") as handle:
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
                "torque_noise_nm",
                "time_at_limit",
                "peak_tau1_nm",
                "peak_tau2_nm",
                "peak_tau3_nm",
                "peak_tau4_nm",
                *[f"landing{k}_mm" for k in range(1, 4)],
                "status",
                "divergence",
            ]
        )
        writer.writerows(rows)
