"""What the sweep plots draw around a mean: a percentile bootstrap interval of the mean
over the seeds (seeded, so a plot is reproducible), which lies within the values' own
range (never below zero for a count or a distance, as mean ± std does); and the small
sideways offsets that keep series sharing an x apart."""

from __future__ import annotations

import math

import numpy as np

#: Resamples of the bootstrap.
RESAMPLES = 2000
#: The interval's level.
LEVEL = 0.95


def interval(v: np.ndarray) -> tuple[float, float, float]:
    """`(mean, lo, hi)` of the finite values of `v`: lo and hi the 2.5 and 97.5
    percentiles of the mean over bootstrap resamples (equal to the mean for one value
    or equal values; NaN for none)."""
    v = np.asarray(v, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return (math.nan, math.nan, math.nan)
    m = float(v.mean())
    if v.size == 1 or np.all(v == v[0]):
        return (m, m, m)
    rng = np.random.default_rng(0)
    means = rng.choice(v, size=(RESAMPLES, v.size), replace=True).mean(axis=1)
    a = (1.0 - LEVEL) / 2.0
    lo, hi = np.quantile(means, [a, 1.0 - a])
    # The quantiles of means of the values never leave [min, max]; keep it exact.
    return (m, max(float(lo), float(v.min())), min(float(hi), float(v.max())))


def dodge(k: int, count: int, xs: np.ndarray) -> float:
    """The offset of series `k` of `count` sharing the x values `xs`: a fifth of the
    smallest gap between distinct x values, spread symmetrically (0 for one series)."""
    if count <= 1:
        return 0.0
    u = np.unique(np.asarray(xs, dtype=float)[np.isfinite(xs)])
    gap = float(np.diff(u).min()) if u.size > 1 else 1.0
    width = 0.4 * gap
    return (k - (count - 1) / 2.0) * width / max(count - 1, 1)
