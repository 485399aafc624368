"""Held-out evaluation: Table 2's and the tuned gains on conditions the tuner never saw.

The held-out samples are the training spec drawn with another seed. Every gain set runs on
every sample with the same noise (a paired design), and the report gives, per gain set, the
median, IQR and 90th percentile of RMSE_x, and, paired against a reference, the median of the
per-sample ratio with a 95% interval, the win rate, the Wilcoxon signed-rank p-value of the log
ratios and the sign test's, the statistics of `t3kr.experiments.campaign.statistics` (docs/design.md#paired-statistics),
a gain set in the role of a campaign's controller. A diverged run counts as a loss.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from t3kr.experiments.tuning.objective import evaluate, evaluate_per_sample
from t3kr.experiments.tuning.training import Sample


def heldout_rows(
    executor, gain_sets: dict[str, tuple[str, dict]], samples: Sequence[Sample], engine: str = "lockstep"
) -> list[dict]:
    """Run every gain set on every sample.

    Args:
        executor: where the runs go (`parallel.executor(...)`).
        gain_sets: {label: (controller, gains)}, e.g. {"IRC tuned": ("IRC", {...})}.
        samples: the held-out samples.
        engine: "lockstep" (one submission per gain set, its samples in lanes) or "single"
            (one submission per run).

    Returns:
        One row per (label, sample): label, controller, sample, status ("ok" or "diverged"),
        rmse_x_mm, torque_noise_nm (RMS over the joints [N·m]), time_at_limit (share of the
        samples at the torque limit, NaN if no limit is known; NaN for a diverged run), message.
    """
    keys = {}
    for label, (controller, gains) in gain_sets.items():
        if engine == "lockstep":
            future = executor.submit(evaluate_per_sample, controller, gains, list(samples))
            keys[future] = (label, controller, [sample.index for sample in samples])
            continue
        for sample in samples:
            keys[executor.submit(evaluate, controller, gains, [sample])] = (label, controller, [sample.index])
    rows = []
    for _ in range(len(keys)):
        future = executor.next_done()
        label, controller, indices = keys[future]
        results = future.result()
        for index, result in zip(indices, results if engine == "lockstep" else [results], strict=True):
            ok = result.diverged is None
            rows.append(
                {
                    "label": label,
                    "controller": controller,
                    "sample": index,
                    "status": "ok" if ok else "diverged",
                    "rmse_x_mm": result.rmse_x_mm[0] if ok else math.inf,
                    "torque_noise_nm": result.torque_noise_nm[0] if ok else math.inf,
                    "time_at_limit": result.time_at_limit[0] if ok and result.time_at_limit else math.nan,
                    "message": result.diverged or "",
                }
            )
    return sorted(rows, key=lambda row: (row["label"], row["sample"]))


def _table(rows: list[dict], labels: Sequence[str]) -> dict:
    """The rows of `labels` as the campaign statistics' columns (a label is a "controller")."""
    mine = [row for row in rows if row["label"] in labels]
    return {
        "sample": [row["sample"] for row in mine],
        "controller": [row["label"] for row in mine],
        "status": [row["status"] for row in mine],
        "rmse_x_mm": [row["rmse_x_mm"] for row in mine],
        "torque_noise_nm": [row["torque_noise_nm"] for row in mine],
        "time_at_limit": [row.get("time_at_limit", math.nan) for row in mine],
    }


def describe(rows: list[dict], label: str) -> dict:
    """The campaign's statistics of RMSE_x [mm] for `label` (median, p25, p75, IQR, p90, rates).

    Also the median torque noise [N·m] over its finished runs, as "median_torque_noise_nm", and
    the mean share of samples at the torque limit, as "mean_time_at_limit" (None: no limit known).
    """
    from t3kr.experiments.campaign.statistics import controller_statistics

    table = _table(rows, [label])
    statistics = controller_statistics(table)[label]
    noise = controller_statistics(table, "torque_noise_nm")[label]
    at_limit = controller_statistics(table, "time_at_limit")[label]
    return {**statistics, "median_torque_noise_nm": noise["median"], "mean_time_at_limit": at_limit["mean"]}


def paired(rows: list[dict], candidate: str, reference: str, resamples: int = 2000) -> dict:
    """The campaign's paired statistics of `candidate` against `reference` (ratio < 1: better).

    Returns:
        candidate, reference, and `paired_statistics`' fields: pairs, median_ratio, ratio_ci_low,
        ratio_ci_high (95%), ratio_ci_method, ratio_ci_coverage, win_rate, wilcoxon_p (of the log
        ratios), sign_p, both_unfinished, undefined.
    """
    from t3kr.experiments.campaign.statistics import paired_statistics

    statistics = paired_statistics(_table(rows, [reference, candidate]), reference, resamples=resamples)[candidate]
    return {"candidate": candidate, "reference": reference, **statistics}
