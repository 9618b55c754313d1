"""Fig. 8 at small n: an arm with fewer than MIN_BAND_RUNS runs shows its runs, not a
t band many standard errors wide that would set the axis."""

from __future__ import annotations

import numpy as np
from matplotlib.collections import PolyCollection

from snakebot.analysis.figures import MIN_BAND_RUNS, Panel, plot_adaptation
from snakebot.analysis.stats import curve_band


def test_two_runs_are_drawn_as_runs_and_the_axis_keeps_to_the_data():
    g = np.arange(6)
    two = np.array([0.4 + 0.05 * g, 0.9 + 0.02 * g])
    many = 0.6 + 0.03 * g + np.random.default_rng(1).normal(0, 0.02, (MIN_BAND_RUNS, g.size))
    _mean, low, high = curve_band(two)
    assert np.min(low) < -1 and np.max(high) > 2  # what a band at n = 2 would have spanned
    fig = plot_adaptation([Panel("1 segment", g, {"G": two, "G*": many})])
    (ax,) = fig.axes
    bands = [c for c in ax.collections if isinstance(c, PolyCollection)]
    assert len(bands) == 1  # G* (n = 5) has its band, G (n = 2) none
    # G's two runs and the two means (the dotted healthy line is an axhline)
    assert len([line for line in ax.get_lines() if line.get_linestyle() != ":"]) == 2 + 2
    bottom, top = ax.get_ylim()
    assert bottom > -0.5 and top < 2.0  # set by the runs, not by a band 13 SE wide
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts[0] == "G: mean and each run (n=2: too few for a CI)"
    assert texts[1] == "G*: mean, 95% CI (n=5)"
