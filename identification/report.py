"""The short Markdown report of `identify`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from t3kr.model.codourey import THETA_NAMES, THETA_UNITS

from .result import IdentificationResult


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(r) + " |" for r in rows]


def _friction_lines(friction: object) -> list[str]:
    """The identified friction against the plant's, if the plant has friction."""
    if not isinstance(friction, dict):
        return []
    rows = [
        [
            name,
            "N·m" if name.startswith("F_c") else "N·m·s/rad",
            f"{value:.4f}",
            f"{std:.2g}",
            f"{true:g}",
            f"{100 * (value - true) / true:+.1f}" if true else "",
        ]
        for name, value, std, true in zip(
            friction["names"], friction["estimate"], friction["std"], friction["true"], strict=True
        )
    ]
    missing = friction["not_in_regressor"]
    return [
        "## Friction",
        "",
        *_table(["parameter", "unit", "estimate", "std", "plant", "error [%]"], rows),
        "",
        f"Columns tanh(q̇_j/{friction['smoothing_velocity']:g} rad/s) and q̇_j per actuator, from the motion. "
        f"Not in the regressor: the plant's Stribeck excess ({missing['stribeck_nm']:g} N·m), its gearbox "
        f"mesh loss (efficiency {missing['gear_efficiency']:g}: (1 − η)|τ|) and the passive joints' viscous "
        f"friction ({missing['passive_viscous']:g} N·m·s/rad): the Coulomb and viscous estimates absorb them.",
        "",
    ]


def report_text(result: IdentificationResult) -> str:
    """The report as Markdown text."""
    c = result.conditions
    design = result.design
    check = design.check
    lines = [
        "# Identification of the simulated T3KR",
        "",
        f"Seed {c['seed']}, encoder noise {c['noise_std_rad']:.2g} rad, control rate "
        f"{c['settings']['control_rate']:g} Hz, {c['controller']}. Model: Codourey, linear in "
        "θ = (I_b, m_t, I_ψ, k_arm, m_g)"
        + (
            ", plus Coulomb and viscous friction per actuator (the plant has joint friction)"
            if isinstance(c.get("friction"), dict)
            else "; the plant (Pinocchio, bar forearms) has no friction, so no friction terms are identified"
        )
        + f". Gear ratio {c.get('gear_ratio', 1.0):g}. Wall time {result.timing_s:.1f} s.",
        "",
        "## Excitation",
        "",
        f"Fourier series in X = (x, y, z, ψ), period {design.trajectory.period:g} s, "
        f"{design.trajectory.harmonics} harmonics, {c['excitation_duration_s']:g} s recorded, plus "
        f"{c['static_postures']} static postures. Peaks: excursion "
        f"{', '.join(f'{v:.3g}' for v in check.excursion)} (m, m, m, rad), speed {check.speed:.2f} m/s, "
        f"acceleration {check.acceleration:.1f} m/s², |ψ̇| {check.psi_rate:.2f} rad/s, "
        f"|ψ̈| {check.psi_acceleration:.0f} rad/s², torque {check.torque:.0f} N·m (nominal model).",
        "",
        "Condition number of the observation matrix (columns scaled by the nominal θ / to unit norm): "
        f"design {result.condition['design_relative']:.3g} / {result.condition['design_equilibrated']:.3g}, "
        f"processed data {result.condition['data_relative']:.3g} / {result.condition['data_equilibrated']:.3g}.",
        "",
        "## Parameters",
        "",
    ]
    rows = []
    for i, (name, unit) in enumerate(zip(THETA_NAMES, THETA_UNITS, strict=True)):
        rows.append(
            [
                name,
                unit,
                f"{result.theta[i]:.6g}",
                f"{result.std[i]:.2g}",
                f"{100 * result.std[i] / abs(result.theta[i]):.3f}",
                f"{result.true_theta[i]:.6g}",
                f"{100 * result.relative_error[i]:+.2f}",
                f"{result.nominal_theta[i]:.6g}",
            ]
        )
    lines += _table(["θ", "unit", "estimate", "std", "std [%]", "physical", "error [%]", "nominal (25% off)"], rows)
    lines += [
        "",
        "k_arm and m_g come from the static postures (where the Codourey model is exact), I_b, m_t, I_ψ "
        'from the motion with gravity fixed. "Physical" is θ computed from the robot\'s masses and '
        "inertias (`codourey_theta`); the inertial ones are not the plant's best Codourey values, since the "
        "Codourey model approximates the bar forearms (about 2%): the estimates differ from them by more "
        "than their standard deviations, which describe the noise, not this model error.",
        "",
    ]
    lines += _friction_lines(c.get("friction"))
    lines += [
        f"## Validation ({c['validation']})",
        "",
    ]
    validation = result.validation
    rms_torque = np.sqrt(np.mean(validation.measured**2, axis=0))
    rows = [["RMS measured torque", *(f"{v:.2f}" for v in rms_torque), ""]]
    for name, error in validation.errors.items():
        rows.append(
            [
                name,
                *(f"{e:.3f} ({100 * r:.2f}%)" for e, r in zip(error.rms, error.relative, strict=True)),
                f"{error.rms_total:.3f}",
            ]
        )
    lines += _table(["model", "joint 1 [N·m]", "joint 2", "joint 3", "joint 4", "all joints"], rows)
    lines += [
        "",
        "RMS torque prediction error per joint (relative to the RMS measured torque). "
        "The plant's own model shows the floor set by the data chain.",
        "",
        f"## Payload ({c['payload_task']})",
        "",
        f"RLS with forgetting on τ − Y θ̂ (memory {1e3 * result.payload.memory:.0f} ms; "
        f"{1e3 * result.payload_repeated.memory:.0f} ms with the empty-run residual subtracted), data chain latency "
        f"{1e3 * result.payload.latency:.0f} ms; RMS error over the run "
        f"{1e3 * float(np.sqrt(np.mean(result.payload.error() ** 2))):.0f} g with the identified model, "
        f"{1e3 * float(np.sqrt(np.mean(result.payload_repeated.error() ** 2))):.0f} g once the residual of "
        "an empty-plate run of the same task is subtracted.",
        "",
    ]
    repeated = result.payload_repeated.settled_errors(settle=0.05)
    rows = [
        [
            f"{p['start_s']:.2f}–{p['end_s']:.2f}",
            f"{1e3 * p['true_kg']:.0f}",
            f"{1e3 * p['mean_estimate_kg']:.0f}",
            f"{1e3 * p['rms_error_kg']:.0f}",
            f"{1e3 * r['mean_estimate_kg']:.0f}",
            f"{1e3 * r['rms_error_kg']:.0f}",
        ]
        for p, r in zip(result.payload.settled_errors(settle=0.05), repeated, strict=True)
    ]
    lines += _table(
        [
            "phase [s]",
            "true [g]",
            "mean estimate [g]",
            "RMS error [g]",
            "mean, empty-run residual subtracted [g]",
            "RMS error [g]",
        ],
        rows,
    )
    lines += [
        "",
        "Per phase of constant payload, from 50 ms after each pick or release. At rest the estimate "
        "is accurate (gravity is exact); during the 4.2 G motions the identified model's remaining "
        "inertial error, a few tenths of a N·m, is as large as the torque of a 50 g object and biases it: "
        "with that error removed (second estimate), the same RLS follows every pick and release closely.",
        "",
    ]
    return "\n".join(lines)


def write_report(result: IdentificationResult, path: Path) -> Path:
    """Write `report_text(result)` to `path`."""
    path = Path(path)
    path.write_text(report_text(result))
    return path
