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


def test_paired_ratio_win_rate_and_the_tests_on_log_ratios():
    paired = paired_statistics(SMALL, "A", resamples=500)["B"]
    # ratios 0.5, 0.5, 2, 0.5, inf (B diverged) -> median 0.5
    assert paired["median_ratio"] == 0.5
    # B wins samples 0, 1, 3; loses 2 and 4 (diverged counts as a loss)
    assert paired["win_rate"] == pytest.approx(0.6) and paired["pairs"] == 5
    # log ratios −l, −l, +l, −l, +big (l = ln 2): |·| ranks 2.5, 2.5, 2.5, 2.5, 5 -> W− = W+ = 7.5: p = 1
    assert paired["wilcoxon_p"] == pytest.approx(1.0)
    # sign test: 3 wins of 5 decided pairs -> P = 2·P(Bin(5, ½) >= 3) capped at 1 = 1
    assert paired["sign_p"] == pytest.approx(1.0)
    # n = 5 < 6: no order statistics reach 95%: [min, max] with coverage 1 − 2/32
    assert paired["ratio_ci_method"] == "order statistics"
    assert paired["ratio_ci_low"] == 0.5 and paired["ratio_ci_high"] == float("inf")
    assert paired["ratio_ci_coverage"] == pytest.approx(1 - 2 / 32)


def test_all_wins_give_the_smallest_exact_p_of_both_tests():
    paired = paired_statistics(table([2.0, 4.0, 6.0, 8.0, 10.0], [1.0, 2.4, 4.2, 6.4, 9.0]), "A")["B"]
    assert paired["win_rate"] == 1.0
    # ratios 0.5 … 0.9, every log ratio < 0: W+ = 0, one pattern of 32, two-sided
    assert paired["wilcoxon_p"] == pytest.approx(2 / 32)
    assert paired["sign_p"] == pytest.approx(2 / 32)  # 5 wins of 5
    assert paired["median_ratio"] == pytest.approx(0.7)
    assert (paired["ratio_ci_low"], paired["ratio_ci_high"]) == pytest.approx((0.5, 0.9))


def test_a_ratio_the_differences_miss_the_log_ratios_see():
    # B is 3× better on three small errors and 1.2× worse on two large ones. The differences
    # (−0.2, −0.4, −0.6, +2, +4) rank the two losses highest: W− = 6, p = 2·13/32. The log ratios
    # (−ln 3 ×3, +ln 1.2 ×2) rank the factors: |·| ranks 4, 4, 4, 1.5, 1.5, W+ = 3; of the 32 sign
    # patterns, 4 give W+ <= 3 ({}, either 1.5, both): p = 2·4/32.
    paired = paired_statistics(table([0.3, 0.6, 0.9, 10.0, 20.0], [0.1, 0.2, 0.3, 12.0, 24.0]), "A")["B"]
    assert paired["wilcoxon_p"] == pytest.approx(2 * 4 / 32)
    assert paired["win_rate"] == pytest.approx(0.6)


def test_the_median_interval_is_the_exact_order_statistics_for_small_n():
    # n = 20 ratios 0.1 … 2.0: the 6th and 15th order statistics, coverage 1 − 2 P(Bin(20, ½) <= 5)
    reference = [1.0] * 20
    candidate = [(i + 1) / 10 for i in range(20)]
    paired = paired_statistics(table(reference, candidate[::-1]), "A")["B"]
    assert (paired["ratio_ci_low"], paired["ratio_ci_high"]) == pytest.approx((0.6, 1.5))
    assert paired["ratio_ci_coverage"] == pytest.approx(1 - 2 * 21700 / 2**20)  # sum C(20, k), k <= 5
    assert paired["ratio_ci_method"] == "order statistics"


def test_a_reference_that_finished_nothing_makes_the_comparison_undefined():
    paired = paired_statistics(table([None, None, None], [1.0, 2.0, None]), "A")["B"]
    assert paired["undefined"] == "A finished none of the 3 paired runs"
    for key in ("median_ratio", "ratio_ci_low", "ratio_ci_high", "win_rate", "wilcoxon_p", "sign_p"):
        assert paired[key] is None, key


def test_both_unfinished_is_a_tie_left_out_of_the_ratio():
    paired = paired_statistics(table([1.0, 2.0, None], [2.0, 1.0, None]), "A")["B"]
    assert paired["win_rate"] == pytest.approx(0.5) and paired["both_unfinished"] == 1
    assert paired["median_ratio"] == pytest.approx(np.median([2.0, 0.5]))


def test_the_reference_diverging_is_a_win_and_the_bootstrap_is_repeatable():
    rows = table([1.0, 2.0, None, 3.0, 1.5, 2.5], [1.1, 1.9, 4.0, 3.3, 1.2, 2.6])
    first, second = paired_statistics(rows, "A", seed=3)["B"], paired_statistics(rows, "A", seed=3)["B"]
    assert first == second
    assert first["win_rate"] == pytest.approx(3 / 6)  # samples 1, 2 (A diverged), 4
