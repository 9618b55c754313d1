"""Statistics of runs: confidence intervals, recovery time, rank tests.

Everything here takes plain numbers (sequences or numpy arrays) and returns plain
numbers; nothing knows where they came from.

Missing values: :func:`mean_ci`, :func:`bootstrap_ci` and :func:`curve_band` treat
NaN as "no value" and drop it (a generation a run never reached, say), but reject
infinities. :func:`mann_whitney` and :func:`wilcoxon_signed_rank` want finite values
only.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy import optimize as _scipy_optimize
from scipy import stats as _scipy_stats

NAN = float("nan")


def _finite_or_missing(values: ArrayLike, what: str) -> np.ndarray:
    """``values`` as a flat float array with NaNs dropped; infinities are an error."""
    arr = np.asarray(values, dtype=np.float64).ravel()
    if np.isinf(arr).any():
        raise ValueError(f"{what}: values must be finite or NaN (missing), got an infinity")
    return arr[~np.isnan(arr)]


def _check_level(level: float) -> None:
    if not 0.0 < level < 1.0:
        raise ValueError(f"confidence level must be in (0, 1), got {level!r}")


def mean_ci(values: ArrayLike, level: float = 0.95) -> tuple[float, float, float]:
    """The mean and its two-sided Student-t confidence interval: ``(mean, low, high)``.

    ``low, high = mean -/+ t_{(1+level)/2, n-1} * s / sqrt(n)`` with ``s`` the sample
    standard deviation (ddof=1). NaNs are dropped first.

    Degenerate cases, by design:

    - n = 0: ``(nan, nan, nan)``;
    - n = 1: ``(v, nan, nan)``, because one value says nothing about the spread;
    - all values equal (n >= 2): ``(v, v, v)``, a zero-width interval.
    """
    _check_level(level)
    arr = _finite_or_missing(values, "mean_ci")
    n = arr.size
    if n == 0:
        return (NAN, NAN, NAN)
    mean = float(arr.mean())
    if n == 1:
        return (mean, NAN, NAN)
    sem = float(arr.std(ddof=1)) / math.sqrt(n)
    half = float(_scipy_stats.t.ppf(0.5 + level / 2.0, n - 1)) * sem
    return (mean, mean - half, mean + half)


def bootstrap_ci(
    values: ArrayLike,
    rng: np.random.Generator,
    level: float = 0.95,
    resamples: int = 2000,
) -> tuple[float, float, float]:
    """The mean and a percentile-bootstrap confidence interval: ``(mean, low, high)``.

    The interval is drawn with ``rng`` (pass a seeded ``numpy.random.default_rng(k)``
    for a reproducible figure). NaNs are dropped first; n = 0 and n = 1 give the same
    degenerate results as :func:`mean_ci`.
    """
    _check_level(level)
    if resamples < 1:
        raise ValueError(f"resamples must be >= 1, got {resamples}")
    arr = _finite_or_missing(values, "bootstrap_ci")
    n = arr.size
    if n == 0:
        return (NAN, NAN, NAN)
    mean = float(arr.mean())
    if n == 1:
        return (mean, NAN, NAN)
    means = arr[rng.integers(0, n, size=(resamples, n))].mean(axis=1)
    low, high = np.quantile(means, [0.5 - level / 2.0, 0.5 + level / 2.0])
    return (mean, float(low), float(high))


def curve_band(
    runs: ArrayLike,
    level: float = 0.95,
    method: Literal["t", "bootstrap"] = "t",
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-generation mean and confidence band of a ``(runs, generations)`` array.

    Returns three arrays of length ``generations``: mean, low, high (see
    :func:`mean_ci`; ``method="bootstrap"`` uses :func:`bootstrap_ci` with ``rng``,
    which defaults to ``numpy.random.default_rng(0)`` so the band is reproducible).
    """
    arr = np.asarray(runs, dtype=np.float64)
    if arr.ndim != 2:
        raise ValueError(f"runs must be a 2-d array (runs x generations), got shape {arr.shape}")
    if method == "t":
        cols = [mean_ci(arr[:, g], level) for g in range(arr.shape[1])]
    elif method == "bootstrap":
        gen = rng if rng is not None else np.random.default_rng(0)
        cols = [bootstrap_ci(arr[:, g], gen, level) for g in range(arr.shape[1])]
    else:
        raise ValueError(f"method must be 't' or 'bootstrap', got {method!r}")
    out = np.array(cols, dtype=np.float64).reshape(-1, 3)
    return out[:, 0], out[:, 1], out[:, 2]


def carry_forward(curves: Iterable[ArrayLike], length: int | None = None) -> np.ndarray:
    """Stack runs of unequal length into a ``(runs, length)`` array.

    A run that stopped early (target reached, or stagnation) keeps its best fitness,
    so its last value is repeated up to ``length`` (default: the longest run). A run
    longer than ``length`` is cut. Every run needs at least one value.
    """
    rows = [np.asarray(c, dtype=np.float64).ravel() for c in curves]
    if not rows:
        raise ValueError("carry_forward needs at least one run")
    for i, row in enumerate(rows):
        if row.size == 0:
            raise ValueError(f"run {i} has no values")
    width = max(r.size for r in rows) if length is None else int(length)
    if width < 1:
        raise ValueError(f"length must be >= 1, got {length}")
    out = np.empty((len(rows), width), dtype=np.float64)
    for i, row in enumerate(rows):
        k = min(row.size, width)
        out[i, :k] = row[:k]
        out[i, k:] = row[k - 1]
    return out


def mann_whitney(a: ArrayLike, b: ArrayLike) -> float:
    """Two-sided p-value of the Mann-Whitney U test of samples ``a`` and ``b``.

    Uses :func:`scipy.stats.mannwhitneyu` (``method="auto"``: exact for small samples
    without ties, otherwise the normal approximation with tie correction). When all
    values of both samples are equal there is no evidence of any difference and the
    p-value is 1.0 (scipy may give NaN there). Both samples must be non-empty and
    finite.
    """
    x = np.asarray(a, dtype=np.float64).ravel()
    y = np.asarray(b, dtype=np.float64).ravel()
    if x.size == 0 or y.size == 0:
        raise ValueError("mann_whitney needs two non-empty samples")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("mann_whitney needs finite values")
    both = np.concatenate([x, y])
    if np.all(both == both[0]):
        return 1.0
    p = float(_scipy_stats.mannwhitneyu(x, y, alternative="two-sided").pvalue)
    return 1.0 if math.isnan(p) else min(p, 1.0)


def vargha_delaney_a12(a: ArrayLike, b: ArrayLike) -> float:
    """Vargha and Delaney's A12: the probability that a value drawn from ``a`` exceeds one
    drawn from ``b``, ties counting half (0.5: no effect; 0.56, 0.64, 0.71: small,
    medium, large effects). Both samples must be non-empty and finite."""
    x = np.asarray(a, dtype=np.float64).ravel()
    y = np.asarray(b, dtype=np.float64).ravel()
    if x.size == 0 or y.size == 0:
        raise ValueError("vargha_delaney_a12 needs two non-empty samples")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("vargha_delaney_a12 needs finite values")
    greater = (x[:, None] > y[None, :]).sum()
    ties = (x[:, None] == y[None, :]).sum()
    return float((greater + 0.5 * ties) / (x.size * y.size))


def first_reaching(curve: ArrayLike, threshold: float) -> int | None:
    """The first index of ``curve`` at or above ``threshold``; None if it never gets there
    (a censored observation: it may get there after the curve ends). Of an Fd/Fh curve
    from generation 0, the generations to recovery. The comparison is exact (0.9999
    does not reach 1.0) and NaN never reaches."""
    hits = np.flatnonzero(np.asarray(curve, dtype=np.float64).ravel() >= threshold)
    return int(hits[0]) if hits.size else None


def censored_median(times: Sequence[int | None]) -> float | None:
    """The median of event times where None means "not by the end" (censored at one
    common horizon, so the Kaplan-Meier median is the plain median with censored runs
    counted as later than every event); None when at least half are censored."""
    if not times:
        return None
    ordered = sorted(times, key=lambda t: (t is None, t if t is not None else 0))
    n = len(ordered)
    middle = ordered[(n - 1) // 2 : n // 2 + 1]
    if any(t is None for t in middle):
        return None
    return float(np.mean([t for t in middle if t is not None]))


def wilcoxon_signed_rank(a: ArrayLike, b: ArrayLike) -> float:
    """Two-sided p-value of the Wilcoxon signed-rank test of the pairs ``(a[i], b[i])``.

    Uses :func:`scipy.stats.wilcoxon` on the differences ``a - b`` with its defaults
    (``zero_method="wilcox"``: pairs with no difference are dropped; ``method="auto"``:
    exact for small samples without ties, else the normal approximation). When
    every pair is equal there is no evidence of any difference and the p-value is
    1.0 (scipy refuses that case). With n pairs that differ the smallest possible
    p-value is 2 / 2**n (0.125 for 4 pairs, 0.0625 for 5): below 6 pairs no
    outcome is significant at 0.05. Both samples must be non-empty, finite and of
    one length.
    """
    x = np.asarray(a, dtype=np.float64).ravel()
    y = np.asarray(b, dtype=np.float64).ravel()
    if x.size == 0 or x.size != y.size:
        raise ValueError("wilcoxon_signed_rank needs two non-empty samples of one length")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("wilcoxon_signed_rank needs finite values")
    d = x - y
    if not np.any(d != 0):
        return 1.0
    p = float(_scipy_stats.wilcoxon(d, alternative="two-sided").pvalue)
    return 1.0 if math.isnan(p) else min(p, 1.0)


def minimal_detectable_difference(
    sd: float, n: int, alpha: float = 0.05, power: float = 0.8
) -> float:
    """The smallest true mean pair difference that a two-sided paired t test at
    ``alpha`` detects with probability ``power`` from ``n`` pairs whose differences
    have standard deviation ``sd``: ``delta = lambda * sd / sqrt(n)``, with
    ``lambda`` the noncentrality at which the noncentral t with n - 1 degrees of
    freedom exceeds the critical value with probability ``power`` (both tails).
    NaN for n < 2 or a NaN ``sd``; 0 when ``sd`` is 0. For normal differences the
    Wilcoxon signed-rank test needs about 5% more pairs (asymptotic relative
    efficiency 3/pi), and it cannot reach ``alpha`` = 0.05 at all below 6 pairs
    (:func:`wilcoxon_signed_rank`)."""
    if not (0 < alpha < 1 and 0 < power < 1):
        raise ValueError("alpha and power must be in (0, 1)")
    if n < 2 or math.isnan(sd):
        return NAN
    if sd == 0:
        return 0.0
    df = n - 1
    critical = float(_scipy_stats.t.ppf(1 - alpha / 2, df))

    def shortfall(ncp: float) -> float:
        nct = _scipy_stats.nct
        # scipy's noncentral t gives NaN for the far lower tail at few degrees of
        # freedom (df 1, ncp 8); that tail is then below 1e-6: count it as 0
        lower = float(nct.cdf(-critical, df, ncp))
        reached = float(nct.sf(critical, df, ncp)) + (0.0 if math.isnan(lower) else lower)
        return reached - power

    low, high = 0.0, 1.0
    while shortfall(high) < 0:
        high *= 2
    ncp = float(_scipy_optimize.brentq(shortfall, low, high, xtol=1e-10))
    return ncp * float(sd) / math.sqrt(n)


def pair_differences_sd(a: ArrayLike, b: ArrayLike) -> float:
    """The sample standard deviation (ddof=1) of the differences ``a - b``; NaN below 2."""
    d = np.asarray(a, dtype=np.float64).ravel() - np.asarray(b, dtype=np.float64).ravel()
    return float(d.std(ddof=1)) if d.size >= 2 else NAN


def paired_comparison(a: ArrayLike, b: ArrayLike) -> dict[str, Any]:
    """``a`` against ``b``, paired by position (run k of one arm against run k of the
    other), as the studies report it: the pairs, both means, the mean difference
    ``a - b`` with its 95% Student-t interval, the two-sided Wilcoxon signed-rank and
    Mann-Whitney p-values, Vargha-Delaney A12 (the chance that an ``a`` value beats a
    ``b`` one), the minimal detectable mean difference of these pairs at alpha 0.05
    and power 0.8, and how many pairs ``a`` wins."""
    x = np.asarray(a, dtype=np.float64).ravel()
    y = np.asarray(b, dtype=np.float64).ravel()
    if x.size == 0 or x.size != y.size:
        raise ValueError("paired_comparison needs two non-empty samples of one length")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("paired_comparison needs finite values (a missing run breaks a pair)")
    mean, low, high = mean_ci(x - y)
    return {
        "pairs": int(x.size),
        "mean_a": float(x.mean()),
        "mean_b": float(y.mean()),
        "mean_difference": mean,
        "difference_ci95": [low, high],
        "wilcoxon_p": wilcoxon_signed_rank(x, y),
        "mann_whitney_p": mann_whitney(x, y),
        "a12": vargha_delaney_a12(x, y),
        "mdd_power_0.8": minimal_detectable_difference(pair_differences_sd(x, y), int(x.size)),
        "a_larger": int((x > y).sum()),
    }


def holm_adjusted(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values of one family of tests, in the order given:
    the i-th smallest p (from 0) is multiplied by ``m - i``, made non-decreasing along
    that order and capped at 1. A test is significant at family-wise level alpha when
    its adjusted p is below alpha; never less powerful than Bonferroni (``m * p``)."""
    p = np.asarray(pvalues, dtype=np.float64).ravel()
    if not (np.isfinite(p).all() and ((p >= 0) & (p <= 1)).all()):
        raise ValueError("holm_adjusted needs p-values in [0, 1]")
    m = p.size
    order = np.argsort(p, kind="stable")
    scaled = np.minimum(1.0, np.maximum.accumulate(p[order] * (m - np.arange(m))))
    out = np.empty(m)
    out[order] = scaled
    return out.tolist()
