"""Sweep plots (issue 26): bands that respect the metric's range, and series that share
an x set apart, in SweepTable.plot and the HTML report."""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from swarmsmc.sweep import SweepTable  # noqa: E402
from swarmsmc.sweep._bands import dodge, interval  # noqa: E402
from swarmsmc.viewer.report import _plot  # noqa: E402


def _table() -> SweepTable:
    """Two grid keys, 4 seeds each; collisions mostly 0 with one run of 3, so that
    mean − std would go below zero."""
    rows = []
    for a in (1.0, 2.0):
        for b in ("x", "y"):
            for seed, c in enumerate((0, 0, 0, 3)):
                rows.append({"p.a": a, "p.b": b, "seed": seed, "error": None, "collisions": c})
    return SweepTable(rows, ["p.a", "p.b"])


def test_the_band_of_a_count_never_goes_below_zero():
    """Guards issue 26: SweepTable.plot drew mean ± std, below zero for a count (here
    0.75 − 1.5). The interval's ends lie within the values' range."""
    t = _table()
    ax = t.plot("collisions", "p.a")
    try:
        for c in ax.containers:
            for seg in c.lines[2][0].get_segments():
                lo, hi = seg[:, 1].min(), seg[:, 1].max()
                assert lo >= 0.0 and hi <= 3.0
                assert lo < 0.75 < hi  # a real interval around the mean 0.75
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")


def test_the_interval_is_scipys_percentile_bootstrap():
    """The bootstrap interval against scipy's own (an independent implementation),
    on a skewed sample: the ends agree to a few per cent of the spread."""
    from scipy import stats

    v = np.array([0.0, 0.0, 1.0, 0.0, 4.0, 2.0, 0.0, 9.0, 1.0, 0.0])
    m, lo, hi = interval(v)
    ref = stats.bootstrap((v,), np.mean, method="percentile", n_resamples=20000, rng=1)
    spread = v.max() - v.min()
    assert m == pytest.approx(v.mean())
    assert lo == pytest.approx(ref.confidence_interval.low, abs=0.05 * spread)
    assert hi == pytest.approx(ref.confidence_interval.high, abs=0.05 * spread)
    assert interval(np.array([2.0, 2.0])) == (2.0, 2.0, 2.0)
    assert all(math.isnan(x) for x in interval(np.array([math.nan])))


def test_series_sharing_an_x_are_set_apart():
    """Two series over x = 1, 2: offsets of opposite sign, within a quarter of the gap;
    one series has none."""
    xs = np.array([1.0, 2.0, 1.0, 2.0])
    a, b = dodge(0, 2, xs), dodge(1, 2, xs)
    assert a == -b and 0 < b <= 0.25
    assert dodge(0, 1, xs) == 0.0


def test_the_report_draws_one_series_per_other_key():
    """The report's plot of a metric against p.a has one error-bar series per value of
    p.b (2), not the summary's rows stacked at the same x."""
    t = _table()
    svg = _plot(t.to_records(), ["p.a", "p.b"], "p.a", "collisions")
    assert svg is not None and svg.count("p.b=x") == 1 and svg.count("p.b=y") == 1
