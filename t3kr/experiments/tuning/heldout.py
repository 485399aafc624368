"""Held-out evaluation: Table 2's and the tuned gains on conditions the tuner never saw.

The held-out samples are the training spec drawn with another seed. Every gain set runs on
every sample with the same noise (a paired design), and the report gives, per gain set, the
median, IQR and 90th percentile of RMSE_x, and, paired against a reference, the median of the
per-sample ratio with a bootstrap 95% interval, the win rate and the Wilcoxon signed-rank
p-value (DESIGN §6.2). A diverged run counts as a loss (ratio +∞).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from t3kr.experiments.tuning.objective import evaluate
from t3kr.experiments.tuning.training import Sample


def heldout_rows(executor, gain_sets: dict[str, tuple[str, dict]], samples: Sequence[Sample]) -> list[dict]:
    """Run every gain set on every sample.

    Args:
        executor: where the runs go (`parallel.executor(...)`).
        gain_sets: {label: (controller, gains)}, e.g. {"IRC tuned": ("IRC", {...})}.
        samples: the held-out samples.

    Returns:
        One row per (label, sample): label, controller, sample, status ("ok" or "diverged"),
        rmse_x_mm, torque_noise_nm, message.
    """
    keys = {}
    for label, (controller, gains) in gain_sets.items():
        for sample in samples:
            keys[executor.submit(evaluate, controller, gains, [sample])] = (label, controller, sample.index)
    rows = []
    for _ in range(len(keys)):
        future = executor.next_done()
        label, controller, index = keys[future]
        result = future.result()
        ok = result.diverged is None
        rows.append(
            {
                "label": label,
                "controller": controller,
                "sample": index,
                "status": "ok" if ok else "diverged",
                "rmse_x_mm": result.rmse_x_mm[0] if ok else math.inf,
                "torque_noise_nm": result.torque_noise_nm[0] if ok else math.inf,
                "message": result.diverged or "",
            }
        )
    return sorted(rows, key=lambda row: (row["label"], row["sample"]))


def _values(rows: list[dict], label: str, key: str = "rmse_x_mm") -> np.ndarray:
    return np.array([row[key] for row in sorted(rows, key=lambda row: row["sample"]) if row["label"] == label])


def describe(rows: list[dict], label: str) -> dict:
    """Median, IQR, 90th percentile of RMSE_x [mm] (diverged runs as +∞), divergence rate, median torque noise."""
    values = _values(rows, label)
    with np.errstate(invalid="ignore"):  # +inf (divergences) between two order statistics
        quantiles = np.quantile(values, [0.25, 0.5, 0.75, 0.9])
    q25, median, q75, p90 = np.where(np.isnan(quantiles), np.inf, quantiles)
    return {
        "median_mm": float(median),
        "iqr_mm": [float(q25), float(q75)],
        "p90_mm": float(p90),
        "divergence_rate": float(np.mean(~np.isfinite(values))),
        "median_torque_noise_nm": float(np.median(_values(rows, label, "torque_noise_nm"))),
        "samples": int(values.size),
    }


def paired(rows: list[dict], candidate: str, reference: str, resamples: int = 2000, seed: int = 0) -> dict:
    """Candidate against reference, sample by sample (ratio < 1: the candidate is better).

    Returns:
        median_ratio, its bootstrap 95% interval (percentile, `scipy.stats.bootstrap`),
        win_rate (share of samples where the candidate's RMSE_x is lower; a divergence of the
        candidate is a loss) and the Wilcoxon signed-rank p-value of the differences.
    """
    from scipy import stats

    a, b = _values(rows, candidate), _values(rows, reference)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(np.isfinite(a), a / b, np.inf)
    ratio = np.where(np.isnan(ratio), 1.0, ratio)  # both diverged: a tie
    median = float(np.median(ratio))
    if ratio.size > 1 and np.ptp(ratio[np.isfinite(ratio)] if np.isfinite(ratio).any() else [0.0]) > 0:
        with np.errstate(invalid="ignore"):  # +inf ratios (divergences) are valid medians
            interval = stats.bootstrap(
                (ratio,), np.median, n_resamples=resamples, method="percentile", rng=np.random.default_rng(seed)
            ).confidence_interval
        low, high = float(interval.low), float(interval.high)
    else:
        low = high = median
    finite = np.isfinite(a) & np.isfinite(b)
    differences = (a - b)[finite]
    p_value = float(stats.wilcoxon(differences).pvalue) if np.count_nonzero(differences) >= 2 else math.nan
    return {
        "candidate": candidate,
        "reference": reference,
        "median_ratio": median,
        "ci95": [low, high],
        "win_rate": float(np.mean(np.isfinite(a) & (a < b))),
        "wilcoxon_p": p_value,
        "samples": int(ratio.size),
    }
