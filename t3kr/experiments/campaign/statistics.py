"""Campaign statistics (docs/design.md#campaign-statistics): per controller, and paired against a reference.

Per controller, over its runs that finished ("ok") and have the metric (not NaN: a run whose
torque limit is not known has no `time_at_limit`): median, mean, IQR (75th − 25th percentile)
and 90th percentile of a metric, plus the divergence and failure rates over all its runs.

Paired against a reference, over the samples where both have a row: the per-sample ratio
candidate/reference of the metric and its median, with a 95% interval that is exact and
distribution-free below `ORDER_STATISTICS_BELOW` pairs (the order statistics [X_(j), X_(n−j+1)],
j the largest with P(Binomial(n, ½) < j) <= 2.5%; its actual coverage is reported) and a
percentile bootstrap above (`scipy.stats.bootstrap`); the win rate (the candidate strictly
better; a tie counts half); the Wilcoxon signed-rank p-value of the log ratios (the effect is a
ratio of errors that spans decades, `scipy.stats.wilcoxon`, two-sided) and, beside it, the sign
test's (`scipy.stats.binomtest` of the wins among the pairs that are not ties). A run that did
not finish (diverged or failed) counts as a loss: its metric is taken as worse than any finished
run's (ratio +inf, or 0 when only the reference did not finish; its log ratio ranks beyond every
finished pair's); samples where neither finished are ties for the win rate and are left out of
the ratio and the tests. A reference that finished no run makes the comparison undefined: no
number at all, and the reason.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

NOT_FINISHED = 1e300
"""Stand-in for the metric of a run that did not finish, worse than any real value."""

ORDER_STATISTICS_BELOW = 50
"""Pairs below which the median ratio's interval comes from order statistics, not the bootstrap
(a percentile bootstrap is too narrow for small n)."""

RATIO_NOT_FINISHED = 1e12
"""Stand-in for the ratio of a candidate that did not finish (shown as inf): large enough to
sort above any real ratio, small enough for the bootstrap's arithmetic."""


def columns(table) -> dict[str, np.ndarray]:
    """The table's columns as numpy arrays (a `pyarrow.Table` or a mapping of sequences)."""
    if hasattr(table, "to_pydict"):
        table = table.to_pydict()
    return {key: np.asarray(value, dtype=object if key == "landing_error_mm" else None) for key, value in table.items()}


def _json_number(value: float) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


def _ratio(value: float) -> float | None:
    """A ratio for the result: +inf for a candidate that did not finish, None if undefined."""
    if value is None or math.isnan(value):
        return None
    return math.inf if value >= RATIO_NOT_FINISHED / 10 else float(value)


def controller_statistics(table, metric: str = "rmse_x_mm") -> dict[str, dict]:
    """Median, mean, IQR, 90th percentile of `metric` over each controller's finished runs, and its rates.

    Args:
        table: the campaign's rows (columns `controller`, `status` and `metric`).
        metric: the column to describe (e.g. "rmse_x_mm" [mm]).

    Returns:
        {controller: {"runs", "ok", "diverged", "failed", "divergence_rate", "failure_rate",
        "valued", "median", "mean", "p25", "p75", "iqr", "p90"}}, rates in [0, 1]; "valued" the
        finished runs with a value of `metric` (not NaN), which the statistics are over; None
        where there is none.
    """
    data = columns(table)
    result = {}
    for controller in dict.fromkeys(data["controller"].tolist()):
        mine = data["controller"] == controller
        status = data["status"][mine]
        values = data[metric][mine][status == "ok"].astype(float)
        values = values[~np.isnan(values)]  # a run without the value (no torque limit known)
        p25, median, p75, p90 = np.percentile(values, [25, 50, 75, 90]) if values.size else (math.nan,) * 4
        result[controller] = {
            "runs": int(mine.sum()),
            "ok": int((status == "ok").sum()),
            "diverged": int((status == "diverged").sum()),
            "failed": int((status == "failed").sum()),
            "divergence_rate": float((status == "diverged").mean()),
            "failure_rate": float((status == "failed").mean()),
            "valued": int(values.size),
            "median": _json_number(median),
            "mean": _json_number(float(values.mean())) if values.size else None,
            "p25": _json_number(p25),
            "p75": _json_number(p75),
            "iqr": _json_number(p75 - p25),
            "p90": _json_number(p90),
        }
    return result


def paired_values(table, reference: str, candidate: str, metric: str = "rmse_x_mm") -> tuple[np.ndarray, np.ndarray]:
    """The metric of `candidate` and `reference` on their common samples, sorted by sample.

    Returns:
        (candidate, reference), shape (n,) each; a run that did not finish is `NOT_FINISHED`.
    """
    data = columns(table)
    values = np.where(data["status"] == "ok", data[metric].astype(float), NOT_FINISHED)

    def by_sample(name: str) -> dict[int, float]:
        mine = data["controller"] == name
        return dict(zip(data["sample"][mine].tolist(), values[mine].tolist(), strict=True))

    ours, theirs = by_sample(candidate), by_sample(reference)
    common = sorted(set(ours) & set(theirs))
    return np.array([ours[i] for i in common]), np.array([theirs[i] for i in common])


def _bootstrap_median(ratios: np.ndarray, resamples: int, seed: int, confidence: float) -> tuple[float, float]:
    from scipy import stats

    if ratios.size < 2 or np.all(ratios == ratios[0]):
        value = float(ratios[0]) if ratios.size else math.nan
        return value, value
    keyword = "rng" if "rng" in stats.bootstrap.__code__.co_varnames else "random_state"
    interval = stats.bootstrap(
        (ratios,),
        np.median,
        confidence_level=confidence,
        n_resamples=resamples,
        method="percentile",
        vectorized=True,
        **{keyword: np.random.default_rng(seed)},
    ).confidence_interval
    return float(interval.low), float(interval.high)


def median_interval(ratios: np.ndarray, confidence: float = 0.95) -> tuple[float, float, float]:
    """The exact distribution-free interval of the median: order statistics X_(j) and X_(n−j+1).

    j is the largest with P(Binomial(n, ½) < j) <= (1 − confidence)/2 (n = 20: the 6th and the
    15th, coverage 95.9%); below 6 pairs no j reaches 95% and the interval is [min, max].

    Returns:
        (low, high, coverage), the coverage 1 − 2 P(Binomial(n, ½) < j).
    """
    from scipy import stats

    ordered = np.sort(np.asarray(ratios, dtype=float))
    n = ordered.size
    tail = (1.0 - confidence) / 2.0
    j = max([1, *(k for k in range(1, n // 2 + 1) if stats.binom.cdf(k - 1, n, 0.5) <= tail)])
    return float(ordered[j - 1]), float(ordered[n - j]), float(1.0 - 2.0 * stats.binom.cdf(j - 1, n, 0.5))


def _log_ratios(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """log(candidate/reference) per pair; a run that did not finish ranks beyond every finished pair."""
    finished = (ours < NOT_FINISHED) & (theirs < NOT_FINISHED)
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.where(finished, np.log(ours / np.where(finished, theirs, 1.0)), 0.0)
    real = np.abs(logs[finished & np.isfinite(logs)])
    big = 10.0 * (real.max() if real.size else 1.0) + 1.0
    logs = np.where(ours >= NOT_FINISHED, big, np.where(theirs >= NOT_FINISHED, -big, logs))
    return np.clip(np.nan_to_num(logs, nan=0.0, posinf=big, neginf=-big), -big, big)


def paired_statistics(
    table,
    reference: str,
    metric: str = "rmse_x_mm",
    resamples: int = 2000,
    seed: int = 0,
    confidence: float = 0.95,
) -> dict[str, dict]:
    """Every other controller against `reference`, sample by sample (module docstring).

    Args:
        table: the campaign's rows (columns `sample`, `controller`, `status`, `metric`).
        reference: the controller the others are compared with.
        metric: the column compared (lower is better).
        resamples: bootstrap resamples (from `ORDER_STATISTICS_BELOW` pairs on).
        seed: seed of the bootstrap's generator (the interval is repeatable).
        confidence: level of the interval.

    Returns:
        {candidate: {"pairs", "median_ratio", "ratio_ci_low", "ratio_ci_high", "ratio_ci_method"
        ("order statistics" or "bootstrap"), "ratio_ci_coverage", "win_rate", "wilcoxon_p" (of
        the log ratios), "sign_p", "both_unfinished", "undefined"}}; a ratio below 1 means the
        candidate is better; +inf for a ratio set by a candidate that did not finish; None where
        undefined (no pair, a test with no non-zero difference); "undefined" is None, or why the
        comparison has no number (the reference finished no run), every statistic then None.
    """
    from scipy import stats

    data = columns(table)
    result = {}
    for candidate in dict.fromkeys(data["controller"].tolist()):
        if candidate == reference:
            continue
        ours, theirs = paired_values(table, reference, candidate, metric)
        unfinished = (ours >= NOT_FINISHED) & (theirs >= NOT_FINISHED)
        row: dict = {"pairs": int(ours.size), "both_unfinished": int(unfinished.sum()), "undefined": None}
        if not np.any(theirs < NOT_FINISHED):
            why = f"{reference} finished none of the {ours.size} paired runs" if ours.size else "no paired run"
            keys = ("median_ratio", "ratio_ci_low", "ratio_ci_high", "ratio_ci_method", "ratio_ci_coverage",
                    "win_rate", "wilcoxon_p", "sign_p")  # fmt: skip
            result[candidate] = {**row, **dict.fromkeys(keys), "undefined": why}
            continue
        wins = np.where(ours < theirs, 1.0, np.where(ours > theirs, 0.0, 0.5))
        ours, theirs = ours[~unfinished], theirs[~unfinished]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            ratios = np.where(
                ours >= NOT_FINISHED, RATIO_NOT_FINISHED, np.where(theirs >= NOT_FINISHED, 0.0, ours / theirs)
            )
        if ratios.size < ORDER_STATISTICS_BELOW:
            low, high, coverage = median_interval(ratios, confidence)
            method = "order statistics"
        else:
            (low, high), coverage, method = _bootstrap_median(ratios, resamples, seed, confidence), None, "bootstrap"
        logs = _log_ratios(ours, theirs)
        p_value = None
        if np.any(logs != 0):
            p_value = float(stats.wilcoxon(logs, zero_method="wilcox", alternative="two-sided").pvalue)
        decided = int(np.sum(wins != 0.5))
        sign_p = float(stats.binomtest(int(np.sum(wins == 1.0)), decided, 0.5).pvalue) if decided else None
        result[candidate] = {
            **row,
            "median_ratio": _ratio(float(np.median(ratios))) if ratios.size else None,
            "ratio_ci_low": _ratio(low),
            "ratio_ci_high": _ratio(high),
            "ratio_ci_method": method,
            "ratio_ci_coverage": coverage,
            "win_rate": float(wins.mean()) if wins.size else None,
            "wilcoxon_p": p_value,
            "sign_p": sign_p,
        }
    return result


DESCRIBED = ("rmse_x_mm", "rmse_j_deg", "torque_noise_nm", "time_at_limit")
"""The metrics each controller's statistics describe (the paired comparison: the first two)."""


def summarize(table, reference: str, resamples: int = 2000) -> Mapping[str, dict]:
    """{"per_controller": {metric: ...} for `DESCRIBED`, "paired": {...} for RMSE_x and RMSE_J}."""
    return {
        "per_controller": {metric: controller_statistics(table, metric) for metric in DESCRIBED},
        "paired": {
            metric: paired_statistics(table, reference, metric, resamples) for metric in ("rmse_x_mm", "rmse_j_deg")
        },
    }
