"""The paired test (Wilcoxon signed-rank) against scipy, and the minimal detectable difference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from snakebot.analysis.stats import (
    holm_adjusted,
    minimal_detectable_difference,
    pair_differences_sd,
    paired_comparison,
    wilcoxon_signed_rank,
)


def test_exact_known_cases():
    # every one of 5 pairs favours a: the exact two-sided p is 2 / 2^5
    assert wilcoxon_signed_rank([1, 2, 3, 4, 5], [0, 0, 0, 0, 0]) == pytest.approx(2 / 32)
    # 4 pairs can never reach 0.05: the smallest p is 2 / 2^4
    assert wilcoxon_signed_rank([5, 6, 7, 8], [1, 1, 1, 1]) == pytest.approx(0.125)
    # no difference at all: no evidence, p = 1
    assert wilcoxon_signed_rank([0.5, 0.7, 0.9], [0.5, 0.7, 0.9]) == 1.0
    # symmetric differences: W+ = W-, p = 1
    assert wilcoxon_signed_rank([1, -1, 2, -2], [0, 0, 0, 0]) == pytest.approx(1.0)


@pytest.mark.parametrize("seed", range(6))
def test_agrees_with_scipy(seed):
    rng = np.random.default_rng(seed)
    n = [4, 7, 10, 20, 40, 60][seed]
    a = rng.normal(0.8, 0.1, n)
    b = a + rng.normal(0.03, 0.05, n)
    b[: n // 4] = a[: n // 4]  # zero differences (identical end tables), dropped
    b[n // 4 : n // 2] = np.round(b[n // 4 : n // 2], 1)  # ties
    expected = stats.wilcoxon(a - b, alternative="two-sided").pvalue
    assert wilcoxon_signed_rank(a, b) == pytest.approx(expected, rel=1e-12)
    assert wilcoxon_signed_rank(b, a) == pytest.approx(expected, rel=1e-12)


def test_rejects_bad_input():
    with pytest.raises(ValueError):
        wilcoxon_signed_rank([1, 2], [1])
    with pytest.raises(ValueError):
        wilcoxon_signed_rank([], [])
    with pytest.raises(ValueError):
        wilcoxon_signed_rank([1, math.inf], [0, 0])


def test_minimal_detectable_difference_has_the_power_it_claims():
    # simulate paired t tests at the MDD: about 80% of them reject at 0.05
    rng = np.random.default_rng(np.random.SeedSequence(21))
    for n in (2, 4, 10, 20):  # 2 pairs: one degree of freedom, where scipy's tail is NaN
        delta = minimal_detectable_difference(1.0, n)
        d = rng.normal(delta, 1.0, size=(20000, n))
        t = d.mean(axis=1) / (d.std(axis=1, ddof=1) / math.sqrt(n))
        rejected = np.mean(np.abs(t) > stats.t.ppf(0.975, n - 1))
        assert abs(rejected - 0.8) < 0.015, (n, rejected)


def test_minimal_detectable_difference_scales_and_degenerates():
    values = [minimal_detectable_difference(0.2, n) for n in (4, 10, 20, 40)]
    assert values == sorted(values, reverse=True)
    # large n: the normal approximation (z_0.975 + z_0.8) sd / sqrt(n)
    normal = (stats.norm.ppf(0.975) + stats.norm.ppf(0.8)) * 0.2 / math.sqrt(10000)
    assert minimal_detectable_difference(0.2, 10000) == pytest.approx(normal, rel=1e-3)
    assert minimal_detectable_difference(0.2, 20) == pytest.approx(
        2 * minimal_detectable_difference(0.1, 20), rel=1e-9
    )
    assert minimal_detectable_difference(0.0, 10) == 0.0
    assert math.isnan(minimal_detectable_difference(0.3, 1))
    assert math.isnan(pair_differences_sd([1.0], [0.0]))
    assert pair_differences_sd([1, 2, 3], [0, 0, 0]) == pytest.approx(1.0)


def test_the_report_pairs_runs_by_their_index():
    from snakebot.report.adapt import paired_stats

    g = {0: (0.50, 0.40), 1: (0.70, 0.60), 2: (0.90, 0.80)}
    gstar = {0: (0.60, 0.45), 2: (0.95, 0.70), 3: (1.0, 1.0)}  # run 1 unfinished, 3 unpaired
    paired = paired_stats(g, gstar)
    assert paired.pairs == 2
    assert paired.mean_diff_final == pytest.approx((0.10 + 0.05) / 2)
    assert paired.mean_diff_auc == pytest.approx((0.05 - 0.10) / 2)
    assert paired.p_final == pytest.approx(wilcoxon_signed_rank([0.60, 0.95], [0.50, 0.90]))
    assert paired.sd_diff_final == pytest.approx(pair_differences_sd([0.60, 0.95], [0.50, 0.90]))
    assert paired.mdd_final[20] == pytest.approx(
        minimal_detectable_difference(paired.sd_diff_final, 20)
    )


def test_paired_comparison_reports_a_against_b_pair_by_pair():
    a = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    b = [0.5, 1.0, 3.5, 3.0, 4.0, 5.5]
    out = paired_comparison(a, b)
    d = np.subtract(a, b)
    assert out["pairs"] == 6 and out["a_larger"] == 5
    assert out["mean_difference"] == pytest.approx(d.mean())
    low, high = out["difference_ci95"]
    half = stats.t.ppf(0.975, 5) * d.std(ddof=1) / math.sqrt(6)
    assert (low, high) == pytest.approx((d.mean() - half, d.mean() + half))
    assert out["wilcoxon_p"] == pytest.approx(stats.wilcoxon(d).pvalue)
    assert out["mann_whitney_p"] == pytest.approx(
        stats.mannwhitneyu(a, b, alternative="two-sided").pvalue
    )
    assert out["a12"] > 0.5 and out["mdd_power_0.8"] > 0
    swapped = paired_comparison(b, a)  # the other way round: signs and shares flip
    assert swapped["mean_difference"] == pytest.approx(-out["mean_difference"])
    assert swapped["a12"] == pytest.approx(1 - out["a12"]) and swapped["a_larger"] == 1
    with pytest.raises(ValueError, match="one length"):
        paired_comparison(a, b[:-1])
    with pytest.raises(ValueError, match="finite"):
        paired_comparison([*a[:-1], math.nan], b)


def test_holm_steps_down_and_keeps_the_order_given():
    # m = 4: sorted 0.01, 0.02, 0.03, 0.5 times 4, 3, 2, 1 -> 0.04, 0.06, 0.06 (made
    # non-decreasing), 0.5
    assert holm_adjusted([0.5, 0.01, 0.03, 0.02]) == pytest.approx([0.5, 0.04, 0.06, 0.06])
    assert holm_adjusted([0.7, 0.6]) == [1.0, 1.0]  # 2 x 0.6 capped, then carried up
    assert holm_adjusted([0.04]) == [0.04]  # a family of one is not corrected
    p = np.random.default_rng(3).uniform(size=12)
    adjusted = np.array(holm_adjusted(p))
    assert (adjusted >= p).all() and (adjusted <= np.minimum(1, 12 * p) + 1e-15).all()
    with pytest.raises(ValueError, match="in \\[0, 1\\]"):
        holm_adjusted([0.2, 1.5])
