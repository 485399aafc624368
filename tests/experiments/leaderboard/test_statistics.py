"""The leaderboard's statistics against hand-computed cases."""

import math

import numpy as np
import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.leaderboard.statistics import (
    HierarchicalBootstrap,
    entry_statistics,
    pair_ratios,
    win_matrix,
    win_rate,
)

INF = math.inf


def board(**rmse):
    return {name: {"rmse_x_mm": np.asarray(v, float), "torque_noise_nm": np.ones_like(np.asarray(v, float)),
                   "time_at_limit": np.zeros_like(np.asarray(v, float))} for name, v in rmse.items()}  # fmt: skip


def test_pair_ratios_of_unfinished_runs():
    ours = np.array([[1.0, INF, INF, 2.0]])
    theirs = np.array([[2.0, 1.0, INF, INF], [4.0, 1.0, INF, INF]])
    ratios = pair_ratios(ours, theirs)
    assert ratios.shape == (1, 2, 4)
    assert ratios[0, 0].tolist() == [0.5, INF, 1.0, 0.0]
    assert ratios[0, 1, 0] == 0.25


def test_win_rate_counts_every_seed_pair_and_ties_half():
    ours = np.array([[1.0, 3.0], [1.0, 1.0]])
    theirs = np.array([[2.0, 1.0]])
    # seed 0: win, loss; seed 1: win, tie  ->  (1 + 0 + 1 + 0.5) / 4
    assert win_rate(ours, theirs) == pytest.approx(0.625)
    assert win_rate(np.array([[INF]]), np.array([[INF]])) == 0.5


def test_the_interval_holds_the_seed_to_seed_spread():
    # Every condition gives the same result within a seed: only the seeds vary (1 … 5 mm).
    seeds = np.repeat(np.arange(1.0, 6.0)[:, None], 40, axis=1)
    bootstrap = HierarchicalBootstrap({"A": 5}, 40, resamples=2000, seed=1)
    low, high = bootstrap.median_interval("A", seeds)
    # The median of 5 seeds drawn with replacement from {1..5} is 1 with probability 5.8 % > 2.5 %.
    assert (low, high) == (1.0, 5.0)
    # The conditions alone (one seed) give no spread at all.
    one = HierarchicalBootstrap({"A": 1}, 40, resamples=500, seed=1)
    assert one.median_interval("A", seeds[2:3]) == (3.0, 3.0)


def test_entries_are_ranked_by_median_with_ratios_to_the_reference():
    rng = np.random.default_rng(0)
    base = rng.uniform(1.0, 2.0, size=(3, 30))
    stats = entry_statistics(board(ref=base, better=0.5 * base, worse=2 * base), "ref", resamples=300)
    assert list(stats) == ["better", "ref", "worse"]
    assert [row["rank"] for row in stats.values()] == [1, 2, 3]
    assert stats["ref"]["ratio_to_reference"] == pytest.approx(1.0, abs=0.2)
    assert stats["better"]["ratio_ci_high"] < 1.0 < stats["worse"]["ratio_ci_low"]
    assert stats["worse"]["win_rate_vs_reference"] < 0.3
    assert stats["better"]["rmse_ci_low"] <= stats["better"]["median_rmse_x_mm"] <= stats["better"]["rmse_ci_high"]


def test_unfinished_runs_rank_worst_and_count_as_divergences():
    values = np.array([[1.0, 1.0, INF, INF]])
    stats = entry_statistics(board(ref=np.ones((1, 4)), half=values), "ref", resamples=100)
    assert stats["half"]["divergence_rate"] == 0.5
    assert stats["half"]["median_rmse_x_mm"] == INF
    assert stats["half"]["rank"] == 2
    assert stats["half"]["median_torque_noise_nm"] == 1.0  # over its finished runs


def test_bad_inputs_are_named():
    with pytest.raises(ParameterError, match="reference 'nope'"):
        entry_statistics(board(a=np.ones((1, 3))), "nope")
    with pytest.raises(ParameterError, match="NaN"):
        entry_statistics(board(a=np.array([[1.0, math.nan]])), "a")
    with pytest.raises(ParameterError, match="different numbers of conditions"):
        entry_statistics(board(a=np.ones((1, 3)), b=np.ones((1, 4))), "a")


def test_the_win_matrix_is_complementary():
    wins = win_matrix({"a": np.array([[1.0, 2.0, 3.0]]), "b": np.array([[2.0, 2.0, 1.0]])})
    assert wins["a"]["b"] == pytest.approx(0.5)  # win, tie, loss
    assert wins["a"]["b"] + wins["b"]["a"] == pytest.approx(1.0)
