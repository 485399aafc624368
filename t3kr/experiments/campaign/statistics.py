"""Campaign statistics (DESIGN §6.2): per controller, and paired against a reference.

Per controller, over its runs that finished ("ok"): median, IQR (75th − 25th percentile) and
90th percentile of a metric, plus the divergence and failure rates over all its runs.

Paired against a reference, over the samples where both have a row: the per-sample ratio
candidate/reference of the metric, its median with a percentile-bootstrap 95% interval
(`scipy.stats.bootstrap`), the win rate (the candidate strictly better; a tie counts half) and
the Wilcoxon signed-rank p-value of the differences (`scipy.stats.wilcoxon`, two-sided). A run
that did not finish (diverged or failed) counts as a loss: its metric is taken as worse than
any finished run's (ratio +inf, or 0 when only the reference did not finish); samples where
neither finished are ties for the win rate and are left out of the ratio and the test.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

NOT_FINISHED = 1e300
"""Stand-in for the metric of a run that did not finish, worse than any real value."""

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
    """Median, IQR, 90th percentile of `metric` over each controller's finished runs, and its rates.

    Args:
        table: the campaign's rows (columns `controller`, `status` and `metric`).
        metric: the column to describe (e.g. "rmse_x_mm" [mm]).

    Returns:
        {controller: {"runs", "ok", "diverged", "failed", "divergence_rate", "failure_rate",
        "median", "p25", "p75", "iqr", "p90"}}, rates in [0, 1], None where no run finished.
    """
    data = columns(table)
    result = {}
    for controller in dict.fromkeys(data["controller"].tolist()):
        mine = data["controller"] == controller
        status = data["status"][mine]
        values = data[metric][mine][status == "ok"].astype(float)
        p25, median, p75, p90 = np.percentile(values, [25, 50, 75, 90]) if values.size else (math.nan,) * 4
        result[controller] = {
            "runs": int(mine.sum()),
            "ok": int((status == "ok").sum()),
            "diverged": int((status == "diverged").sum()),
            "failed": int((status == "failed").sum()),
            "divergence_rate": float((status == "diverged").mean()),
            "failure_rate": float((status == "failed").mean()),
            "median": _json_number(median),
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
        resamples: bootstrap resamples.
        seed: seed of the bootstrap's generator (the interval is repeatable).
        confidence: level of the interval.

    Returns:
        {candidate: {"pairs", "median_ratio", "ratio_ci_low", "ratio_ci_high", "win_rate",
        "wilcoxon_p", "both_unfinished"}}; a ratio below 1 means the candidate is better;
        +inf for a ratio set by a candidate that did not finish; None where undefined (no
        pair, or a test with no non-zero difference).
    """
    from scipy import stats

    data = columns(table)
    result = {}
    for candidate in dict.fromkeys(data["controller"].tolist()):
        if candidate == reference:
            continue
        ours, theirs = paired_values(table, reference, candidate, metric)
        unfinished = (ours >= NOT_FINISHED) & (theirs >= NOT_FINISHED)
        wins = np.where(ours < theirs, 1.0, np.where(ours > theirs, 0.0, 0.5))
        ours, theirs = ours[~unfinished], theirs[~unfinished]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            ratios = np.where(
                ours >= NOT_FINISHED, RATIO_NOT_FINISHED, np.where(theirs >= NOT_FINISHED, 0.0, ours / theirs)
            )
        low, high = _bootstrap_median(ratios, resamples, seed, confidence)
        differences = ours - theirs
        p_value = None
        if np.any(differences != 0):
            finite = np.abs(np.where(np.abs(differences) < NOT_FINISHED / 10, differences, 0.0)).max()
            big = 10.0 * finite + 1.0  # an unfinished run: a difference larger than any real one
            differences = np.where(differences >= NOT_FINISHED / 10, big, differences)
            differences = np.where(differences <= -NOT_FINISHED / 10, -big, differences)
            p_value = float(stats.wilcoxon(differences, zero_method="wilcox", alternative="two-sided").pvalue)
        result[candidate] = {
            "pairs": int(wins.size),
            "median_ratio": _ratio(float(np.median(ratios))) if ratios.size else None,
            "ratio_ci_low": _ratio(low),
            "ratio_ci_high": _ratio(high),
            "win_rate": float(wins.mean()) if wins.size else None,
            "wilcoxon_p": p_value,
            "both_unfinished": int(unfinished.sum()),
        }
    return result


def summarize(table, reference: str, resamples: int = 2000) -> Mapping[str, dict]:
    """Both statistics for RMSE_x and RMSE_J: {"per_controller": {...}, "paired": {...}}."""
    return {
        "per_controller": {metric: controller_statistics(table, metric) for metric in ("rmse_x_mm", "rmse_j_deg")},
        "paired": {
            metric: paired_statistics(table, reference, metric, resamples) for metric in ("rmse_x_mm", "rmse_j_deg")
        },
    }
