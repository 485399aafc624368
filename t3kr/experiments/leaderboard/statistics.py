"""A leaderboard's statistics: intervals that resample the tuning seeds, then the conditions.

An entry (a controller with its tuned gains, or with its default gains) has a matrix of
held-out results V[s, j]: tuning seed s (one row for default gains), held-out condition j,
+inf for a run that did not finish (diverged, or a seed whose tuning found no feasible gains).
What a user gets from "tune this controller once, run it on a condition" is one draw of V, so
the entry's score is the median over all of V, and its interval comes from a hierarchical
bootstrap: each replicate draws the seeds with replacement (each entry its own: seeds of two
studies are not paired), then the conditions with replacement (one draw for every entry, so
comparisons stay paired), and takes the statistic over the drawn cells. The percentile
interval of the replicates then holds the seed-to-seed spread of the tuning as well as the
spread of the conditions.

A comparison of A with B pairs every seed of A with every seed of B on each condition: the
ratio V_A[a, j] / V_B[b, j] (+inf when only A did not finish, 0 when only B did not, 1 when
neither did), its median, and the win rate (A strictly better; a tie counts half).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from t3kr.errors import ParameterError

RESAMPLES = 2000
"""Bootstrap replicates of every interval."""


def _check(values: np.ndarray, name: str) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or 0 in values.shape:
        raise ParameterError(f"{name}: expected a (seeds, conditions) matrix, at least 1 × 1, got {values.shape}")
    if np.isnan(values).any():
        raise ParameterError(f"{name}: NaN in its results (an unfinished run is +inf)")
    return values


def pair_ratios(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """Ratios of every seed pair on every condition, shape (S_ours, S_theirs, N).

    Args:
        ours: (seeds, conditions) matrix of one metric, +inf where a run did not finish.
        theirs: the other entry's, over the same conditions.
    """
    a, b = ours[:, None, :], theirs[None, :, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = a / b
    finished_a, finished_b = np.isfinite(a), np.isfinite(b)
    ratios = np.where(finished_a & ~finished_b, 0.0, ratios)
    ratios = np.where(~finished_a & finished_b, math.inf, ratios)
    return np.where(~finished_a & ~finished_b, 1.0, ratios)


def win_rate(ours: np.ndarray, theirs: np.ndarray) -> float:
    """Share of (seed of ours, seed of theirs, condition) cells where ours is strictly lower; ties count half."""
    a, b = ours[:, None, :], theirs[None, :, :]
    return float(np.mean(np.where(a < b, 1.0, np.where(a > b, 0.0, 0.5))))


def _percentiles(replicates: np.ndarray, confidence: float) -> tuple[float, float]:
    tail = 100 * (1 - confidence) / 2
    low = np.percentile(replicates, tail, method="lower")
    high = np.percentile(replicates, 100 - tail, method="higher")
    return float(low), float(high)


class HierarchicalBootstrap:
    """Replicate draws shared by every statistic of one board (conditions paired across entries).

    Args:
        seeds: {entry: its number of seeds (rows)}.
        conditions: the number of held-out conditions (columns).
        resamples: replicates.
        seed: the generator's seed (the intervals are repeatable).
    """

    def __init__(self, seeds: Mapping[str, int], conditions: int, resamples: int = RESAMPLES, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.columns = rng.integers(0, conditions, size=(resamples, conditions))
        self.rows = {entry: rng.integers(0, count, size=(resamples, count)) for entry, count in seeds.items()}
        self.resamples = resamples

    def median_interval(self, entry: str, values: np.ndarray, confidence: float = 0.95) -> tuple[float, float]:
        """Interval of the median of `values` (entry's (seeds, conditions) matrix) over the replicates."""
        values = _check(values, entry)
        replicates = np.empty(self.resamples)
        for k in range(self.resamples):
            replicates[k] = np.median(values[np.ix_(self.rows[entry][k], self.columns[k])])
        return _percentiles(replicates, confidence)

    def ratio_interval(
        self, entry: str, values: np.ndarray, reference: str, reference_values: np.ndarray, confidence: float = 0.95
    ) -> tuple[float, float]:
        """Interval of the median ratio of `entry` to `reference`, seeds of each and conditions resampled."""
        ratios = pair_ratios(_check(values, entry), _check(reference_values, reference))
        replicates = np.empty(self.resamples)
        for k in range(self.resamples):
            drawn = ratios[np.ix_(self.rows[entry][k], self.rows[reference][k], self.columns[k])]
            replicates[k] = np.median(drawn)
        return _percentiles(replicates, confidence)


def entry_statistics(
    matrices: Mapping[str, Mapping[str, np.ndarray]],
    reference: str,
    resamples: int = RESAMPLES,
    seed: int = 0,
    confidence: float = 0.95,
) -> dict[str, dict]:
    """Every entry's scores, ranked by median RMSE_x, with hierarchical intervals.

    Args:
        matrices: {entry: {"rmse_x_mm": V, "torque_noise_nm": T, "time_at_limit": L}}, each a
            (seeds, conditions) matrix over the same conditions; +inf where a run did not finish
            (RMSE_x and torque noise), NaN allowed in time_at_limit (a run without it).
        reference: the entry the ratios are taken against.
        resamples: bootstrap replicates.
        seed: the bootstrap's seed.
        confidence: level of the intervals.

    Returns:
        {entry: {"rank", "seeds", "runs", "median_rmse_x_mm", "rmse_ci_low", "rmse_ci_high",
        "ratio_to_reference", "ratio_ci_low", "ratio_ci_high", "win_rate_vs_reference",
        "median_torque_noise_nm", "mean_time_at_limit", "divergence_rate"}}, in rank order; a
        median that is +inf (half the runs unfinished) stays +inf. The torque noise and the time
        at the limit are over the entry's finished runs only (an unfinished run has neither):
        read them beside the divergence rate.

    Raises:
        ParameterError: the reference is not an entry, or the matrices disagree in conditions.
    """
    if reference not in matrices:
        raise ParameterError(f"reference {reference!r} is not an entry; entries: {', '.join(matrices)}")
    rmse = {entry: _check(values["rmse_x_mm"], entry) for entry, values in matrices.items()}
    widths = {values.shape[1] for values in rmse.values()}
    if len(widths) != 1:
        raise ParameterError(f"entries are evaluated on different numbers of conditions: {sorted(widths)}")
    bootstrap = HierarchicalBootstrap({e: v.shape[0] for e, v in rmse.items()}, widths.pop(), resamples, seed)
    results = {}
    for entry, values in rmse.items():
        low, high = bootstrap.median_interval(entry, values, confidence)
        ratio_low, ratio_high = bootstrap.ratio_interval(entry, values, reference, rmse[reference], confidence)
        noise = np.asarray(matrices[entry]["torque_noise_nm"], dtype=float)
        limit = np.asarray(matrices[entry].get("time_at_limit", np.full(values.shape, np.nan)), dtype=float)
        finished = np.isfinite(values)
        results[entry] = {
            "seeds": int(values.shape[0]),
            "runs": int(values.size),
            "median_rmse_x_mm": float(np.median(values)),
            "rmse_ci_low": low,
            "rmse_ci_high": high,
            "ratio_to_reference": float(np.median(pair_ratios(values, rmse[reference]))),
            "ratio_ci_low": ratio_low,
            "ratio_ci_high": ratio_high,
            "win_rate_vs_reference": win_rate(values, rmse[reference]),
            "median_torque_noise_nm": float(np.median(noise[finished])) if finished.any() else None,
            "mean_time_at_limit": float(np.nanmean(limit[finished])) if np.isfinite(limit[finished]).any() else None,
            "divergence_rate": float(1.0 - finished.mean()),
        }
    order = sorted(results, key=lambda e: (results[e]["median_rmse_x_mm"], results[e]["divergence_rate"]))
    return {entry: {"rank": rank, **results[entry]} for rank, entry in enumerate(order, start=1)}


def win_matrix(matrices: Mapping[str, np.ndarray]) -> dict[str, dict[str, float]]:
    """{row entry: {column entry: win rate of row over column}} over every seed pair and condition."""
    checked = {entry: _check(values, entry) for entry, values in matrices.items()}
    return {a: {b: win_rate(va, vb) for b, vb in checked.items() if b != a} for a, va in checked.items()}
