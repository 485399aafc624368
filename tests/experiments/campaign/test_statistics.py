"""Statistics against values computed by hand on a small table."""

import numpy as np
import pytest

from t3kr.experiments.campaign.statistics import controller_statistics, paired_statistics

NAN = float("nan")


def table(reference, candidate):
    """Rows of controllers A (reference) and B per sample; None is a diverged run."""
    rows = {"sample": [], "controller": [], "status": [], "rmse_x_mm": []}
    for sample, values in enumerate(zip(reference, candidate, strict=True)):
        for controller, value in zip("AB", values, strict=True):
            rows["sample"].append(sample)
            rows["controller"].append(controller)
            rows["status"].append("ok" if value is not None else "diverged")
            rows["rmse_x_mm"].append(NAN if value is None else value)
    return rows


SMALL = table([1.0, 2.0, 3.0, 4.0, 5.0], [0.5, 1.0, 6.0, 2.0, None])


def test_per_controller_median_iqr_p90_and_divergence_rate():
    stats = controller_statistics(SMALL)
    # A: 1..5 -> median 3, p25 2, p75 4, p90 = 4 + 0.6·(5 − 4)
    assert stats["A"]["median"] == 3.0 and stats["A"]["iqr"] == 2.0 and stats["A"]["p90"] == pytest.approx(4.6)
    assert stats["A"]["divergence_rate"] == 0.0
    # B finished: 0.5, 1, 2, 6 -> median 1.5, p25 = 0.5 + 0.75·0.5, p75 = 2 + 0.25·4, p90 = 2 + 0.7·4
    assert stats["B"]["median"] == 1.5
    assert stats["B"]["p25"] == pytest.approx(0.875) and stats["B"]["p75"] == pytest.approx(3.0)
    assert stats["B"]["iqr"] == pytest.approx(2.125) and stats["B"]["p90"] == pytest.approx(4.8)
    assert stats["B"]["divergence_rate"] == pytest.approx(0.2) and stats["B"]["diverged"] == 1


def test_paired_ratio_win_rate_and_wilcoxon():
    paired = paired_statistics(SMALL, "A", resamples=500)["B"]
    # ratios 0.5, 0.5, 2, 0.5, inf (B diverged) -> median 0.5
    assert paired["median_ratio"] == 0.5
    # B wins samples 0, 1, 3; loses 2 and 4 (diverged counts as a loss)
    assert paired["win_rate"] == pytest.approx(0.6) and paired["pairs"] == 5
    # differences −0.5, −1, 3, −2, +big: ranks 1, 2, 4, 3, 5 -> W− = 6, W+ = 9;
    # exact null: 13 of the 32 sign patterns give W− <= 6 -> p = 2·13/32
    assert paired["wilcoxon_p"] == pytest.approx(2 * 13 / 32)
    assert paired["ratio_ci_low"] <= paired["median_ratio"] <= paired["ratio_ci_high"]


def test_all_wins_give_the_smallest_exact_p_and_a_constant_ratio_its_own_interval():
    paired = paired_statistics(table([2.0, 4.0, 6.0, 8.0, 10.0], [1.0, 2.0, 3.0, 4.0, 5.0]), "A")["B"]
    assert paired["win_rate"] == 1.0
    assert paired["wilcoxon_p"] == pytest.approx(2 / 32)  # W− = 0: one pattern of 32, two-sided
    assert paired["median_ratio"] == paired["ratio_ci_low"] == paired["ratio_ci_high"] == 0.5


def test_both_unfinished_is_a_tie_left_out_of_the_ratio():
    paired = paired_statistics(table([1.0, 2.0, None], [2.0, 1.0, None]), "A")["B"]
    assert paired["win_rate"] == pytest.approx(0.5) and paired["both_unfinished"] == 1
    assert paired["median_ratio"] == pytest.approx(np.median([2.0, 0.5]))


def test_the_reference_diverging_is_a_win_and_the_bootstrap_is_repeatable():
    rows = table([1.0, 2.0, None, 3.0, 1.5, 2.5], [1.1, 1.9, 4.0, 3.3, 1.2, 2.6])
    first, second = paired_statistics(rows, "A", seed=3)["B"], paired_statistics(rows, "A", seed=3)["B"]
    assert first == second
    assert first["win_rate"] == pytest.approx(3 / 6)  # samples 1, 2 (A diverged), 4
