"""snakebot.analysis.stats against values worked out by hand or by scipy directly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as scipy_stats

from snakebot.analysis.stats import (
    bootstrap_ci,
    carry_forward,
    curve_band,
    first_reaching,
    mann_whitney,
    mean_ci,
)

# Student t, 97.5% quantile, 2 degrees of freedom, in closed form: for df = 2,
# t_p = (2p - 1) sqrt(2 / (4 p (1 - p))); about 4.303.
T_975_2 = 0.95 * math.sqrt(2.0 / (4 * 0.975 * 0.025))


def test_mean_ci_of_one_two_three():
    mean, low, high = mean_ci([1.0, 2.0, 3.0])
    half = T_975_2 * 1.0 / math.sqrt(3)  # sample sd of 1, 2, 3 is 1
    assert mean == pytest.approx(2.0)
    assert low == pytest.approx(2.0 - half, rel=1e-12)
    assert high == pytest.approx(2.0 + half, rel=1e-12)


def test_mean_ci_matches_scipy_interval_at_other_levels():
    values = np.array([0.71, 0.93, 0.88, 1.02, 0.65, 0.97, 0.80])
    for level in (0.5, 0.9, 0.99):
        mean, low, high = mean_ci(values, level)
        expect = scipy_stats.t.interval(
            level, values.size - 1, loc=values.mean(), scale=scipy_stats.sem(values)
        )
        assert mean == pytest.approx(values.mean())
        assert (low, high) == pytest.approx(expect, rel=1e-12)


def test_mean_ci_degenerate_cases():
    assert all(math.isnan(v) for v in mean_ci([]))
    mean, low, high = mean_ci([0.7])
    assert mean == 0.7 and math.isnan(low) and math.isnan(high)
    assert mean_ci([0.5, 0.5, 0.5]) == (0.5, 0.5, 0.5)
    # NaN is a missing value: dropped, so this is the interval of [1, 2, 3]
    assert mean_ci([1.0, float("nan"), 2.0, 3.0]) == pytest.approx(mean_ci([1.0, 2.0, 3.0]))


def test_mean_ci_rejects_bad_input():
    with pytest.raises(ValueError, match="finite"):
        mean_ci([1.0, math.inf])
    with pytest.raises(ValueError, match="level"):
        mean_ci([1.0, 2.0], level=1.0)


def test_bootstrap_ci_is_reproducible_and_close_to_t_for_many_values():
    values = np.random.default_rng(7).normal(1.0, 0.1, size=200)
    a = bootstrap_ci(values, np.random.default_rng(3))
    b = bootstrap_ci(values, np.random.default_rng(3))
    assert a == b
    t = mean_ci(values)
    assert a[0] == pytest.approx(t[0])
    assert a[1] < a[0] < a[2]
    assert a[1] == pytest.approx(t[1], abs=0.005) and a[2] == pytest.approx(t[2], abs=0.005)
    assert math.isnan(bootstrap_ci([2.0], np.random.default_rng(0))[1])


def test_curve_band_per_generation():
    runs = np.array([[1.0, 2.0, 5.0], [2.0, 2.0, np.nan], [3.0, 2.0, np.nan]])
    mean, low, high = curve_band(runs)
    assert mean == pytest.approx([2.0, 2.0, 5.0])
    assert low[0] == pytest.approx(2.0 - T_975_2 / math.sqrt(3))
    assert (low[1], high[1]) == (2.0, 2.0)  # no spread
    assert math.isnan(low[2]) and math.isnan(high[2])  # one run left
    boot = curve_band(runs, method="bootstrap")
    assert boot[0] == pytest.approx(mean)
    assert np.array_equal(boot[1], curve_band(runs, method="bootstrap")[1], equal_nan=True)
    with pytest.raises(ValueError):
        curve_band(np.ones(3))


def test_carry_forward_repeats_the_last_value():
    out = carry_forward([[1.0, 2.0, 3.0], [5.0], [0.1, 0.2]])
    assert out.tolist() == [[1.0, 2.0, 3.0], [5.0, 5.0, 5.0], [0.1, 0.2, 0.2]]
    assert carry_forward([[1.0, 2.0, 3.0]], length=2).tolist() == [[1.0, 2.0]]
    with pytest.raises(ValueError):
        carry_forward([[1.0], []])


def test_first_reaching_is_the_generations_to_recovery():
    assert first_reaching([0.5, 0.9, 1.0, 1.2, 0.99], 1.0) == 2
    assert first_reaching([0.5, 0.9, 0.9999], 1.0) is None
    assert first_reaching([], 1.0) is None
    assert first_reaching([0.5, 0.8, 0.95], 0.9) == 2
    assert first_reaching([float("nan"), 1.0], 1.0) == 1


def test_mann_whitney():
    low = [0.61, 0.65, 0.58, 0.70, 0.63, 0.66, 0.60, 0.64]
    high = [0.81, 0.77, 0.85, 0.79, 0.90, 0.83, 0.78, 0.88]
    p = mann_whitney(low, high)
    assert p < 0.05
    assert p == pytest.approx(2.0 / math.comb(16, 8))  # exact: the most extreme of C(16, 8)
    assert mann_whitney(high, low) == pytest.approx(p)
    assert mann_whitney(low, low) == 1.0
    assert mann_whitney([0.8] * 5, [0.8] * 7) == 1.0
    assert 0.05 < mann_whitney([1, 2, 3, 4], [1.5, 2.5, 3.5, 4.5]) <= 1.0
    with pytest.raises(ValueError):
        mann_whitney([], [1.0])
    with pytest.raises(ValueError):
        mann_whitney([1.0, math.nan], [1.0])
