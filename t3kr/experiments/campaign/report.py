"""A campaign's outputs beside its runs: DIR/summary.json, DIR/report.md and the figures.

The summary says what each varied and fixed quantity shapes ("roles"): the true plant, the
controllers' model, the task, the sensor, the drive or the controller's discretisation.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from t3kr.experiments.campaign.figures import FACTOR_BINS, ecdf_figure, factors_figure, main_factors
from t3kr.experiments.campaign.spec import CampaignSpec
from t3kr.experiments.campaign.statistics import summarize
from t3kr.experiments.provenance import provenance

ECDF_FIGURE = "ecdf_rmse_x.png"
FACTORS_FIGURE = "rmse_x_vs_factors.png"


def _number(value, digits: int = 4) -> str:
    if value is None:
        return "—"
    if value in ("inf", math.inf):
        return "∞"
    return f"{value:.{digits}g}"


def _percent(value) -> str:
    return "—" if value is None else f"{100 * value:.1f} %"


def markdown(summary: dict) -> str:
    """The report's text from a summary (as `write_outputs` builds it)."""
    spec = summary["spec"]
    reference = spec["reference"]
    lines = [
        f"# Campaign: {summary.get('task', 'scenario ' + str(spec.get('scenario')))}, {summary['samples']} samples × "
        f"{len(spec['controllers'])} controllers",
        "",
    ]
    if spec.get("description"):
        lines += [spec["description"], ""]
    lines += [
        f"{summary['rows']} runs ({summary['computed']} computed in this call, {summary['elapsed_s']:.0f} s, "
        f"{summary.get('engine', 'single')} engine); "
        f"seed {spec['seed']}, preset {spec['preset'] or 'paper (defaults)'}.",
        "",
        "Varied: "
        + (", ".join(f"`{key}` {json.dumps(value)}" for key, value in spec["vary"].items()) or "nothing")
        + ".",
        *_by_role(spec["vary"], summary.get("roles", {})),
        "Fixed: " + (", ".join(f"`{key}` = {value!r}" for key, value in spec["fixed"].items()) or "nothing") + ".",
        "Gains: "
        + (f"{json.dumps(spec['gains'])} as given; the others' " if spec["gains"] else "")
        + "defaults (a built-in controller's: Table 2, the paper's; a plug-in's: its class's).",
        "",
    ]
    torque = _torque_cells(summary)
    for metric, unit in (("rmse_x_mm", "RMSE_x [mm]"), ("rmse_j_deg", "RMSE_J [deg]")):
        lines += [
            f"## {unit}",
            "",
            "| controller | runs | median | IQR | 90th pct | "
            + ("median torque noise [N·m] | mean time at limit | " if metric == "rmse_x_mm" else "")
            + f"diverged | failed | median ratio to {reference} [95% CI] | win rate vs {reference} | "
            "Wilcoxon p (log ratios) | sign test p |",
            "|---|---|---|---|---|" + ("---|---|" if metric == "rmse_x_mm" else "") + "---|---|---|---|---|---|",
        ]
        paired = summary["paired"][metric]
        for controller, row in summary["per_controller"][metric].items():
            pair = paired.get(controller)
            if pair and pair.get("undefined"):
                compared = f"undefined ({pair['undefined']}) | — | — | —"
            elif pair:
                compared = (
                    f"{_number(pair['median_ratio'], 3)} [{_number(pair['ratio_ci_low'], 3)}, "
                    f"{_number(pair['ratio_ci_high'], 3)}] | {_percent(pair['win_rate'])} | "
                    f"{_number(pair['wilcoxon_p'], 3)} | {_number(pair.get('sign_p'), 3)}"
                )
            else:
                compared = "(reference) | — | — | —"
            lines.append(
                f"| {controller} | {row['runs']} | {_number(row['median'])} | {_number(row['iqr'])} | "
                f"{_number(row['p90'])} | {torque.get(controller, '') if metric == 'rmse_x_mm' else ''}"
                f"{_percent(row['divergence_rate'])} | {_percent(row['failure_rate'])} | "
                f"{compared} |"
            )
        lines.append("")
    lines += [
        "Median, IQR and 90th percentile over the runs that finished; ratio = controller / reference on the same "
        "sample (below 1: better), median with a 95% interval (exact order statistics below 50 pairs, a "
        "percentile bootstrap above); a run that did not finish counts as a loss; Wilcoxon signed-rank test of "
        "the paired log ratios and the sign test of the wins, two-sided; a reference that finished no run makes "
        "the comparison undefined. Torque noise: RMS of τ above 50 Hz, mean over the joints; time at limit: "
        "share of the control samples at which some joint's |τ| is at or beyond its torque limit (— where the "
        "limit is not known).",
        "",
    ]
    if summary["main_factors"]:
        lines.append(
            "Main factors, by how much they move log RMSE_x (η²: share of a controller's variance of log RMSE_x "
            f"between {FACTOR_BINS} quantile bins of the factor, for the controller it moves most): "
            + ", ".join(f"`{key}` {eta2:.2f} ({moved})" for key, eta2, moved in summary["main_factors"])
            + "."
        )
        lines.append("")
    lines += [f"![ECDF of RMSE_x]({ECDF_FIGURE})", ""]
    if summary["figures"].get("factors"):
        lines += [f"![RMSE_x against the main factors]({FACTORS_FIGURE})", ""]
    return "\n".join(lines)


def _torque_cells(summary: dict) -> dict[str, str]:
    """Per controller, its "median torque noise | mean time at limit | " cells (— where none)."""
    per_controller = summary["per_controller"]
    noise, at_limit = per_controller.get("torque_noise_nm", {}), per_controller.get("time_at_limit", {})
    return {
        controller: f"{_number(noise.get(controller, {}).get('median'), 3)} | "
        f"{_percent(at_limit.get(controller, {}).get('mean'))} | "
        for controller in per_controller["rmse_x_mm"]
    }


ROLE_LABELS = {
    "plant": "the true plant",
    "model": "the controllers' model",
    "task": "the task",
    "sensor": "the sensor",
    "drive": "the drive",
    "controller": "the controllers' rate and discretisation",
}


def _by_role(varied: dict, roles: dict) -> list[str]:
    """One line: the varied quantities grouped by what they shape (plant, model, ...)."""
    groups: dict[str, list[str]] = {}
    for key in varied:
        groups.setdefault(roles.get(key, "conditions"), []).append(f"`{key}`")
    if not groups:
        return []
    parts = [f"{ROLE_LABELS.get(role, role)}: {', '.join(keys)}" for role, keys in groups.items()]
    return ["Varied quantities by what they shape — " + "; ".join(parts) + "."]


def _json_ready(value):
    """`value` with +inf as the string "inf" (strict JSON has no infinity)."""
    if isinstance(value, dict):
        return {key: _json_ready(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(item) for item in value]
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return value


def write_outputs(
    out: Path, spec: CampaignSpec, table, elapsed_s: float, computed: int, engine: str = "lockstep"
) -> dict:
    """Write summary.json, report.md, and the two figures into `out`; return the summary.

    `engine` is the engine that ran this call's runs ("lockstep" or "single").
    """
    out = Path(out)
    varied = list(spec.vary)
    figures = {"ecdf": ecdf_figure(table, out / ECDF_FIGURE).name}
    factors = factors_figure(table, varied, out / FACTORS_FIGURE)
    if factors is not None:
        figures["factors"] = factors.name
    summary = {
        "spec": spec.as_dict(),
        "task": spec.task.label,
        "roles": spec.roles(),
        "plant_varied": [key for key in spec.vary if spec.roles()[key] == "plant"],
        "model_varied": [key for key in spec.vary if spec.roles()[key] == "model"],
        "conditions": spec.base_conditions().as_dict(),
        "samples": spec.samples,
        "rows": table.num_rows,
        "computed": computed,
        "elapsed_s": elapsed_s,
        "engine": engine,
        **summarize(table, spec.reference, spec.bootstrap_resamples),
        "main_factors": main_factors(table, varied),
        "figures": figures,
        "provenance": provenance(["t3kr.experiments.campaign.runner"]),
    }
    summary = json.loads(json.dumps(_json_ready(summary), default=str))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "report.md").write_text(markdown(summary))
    return summary
