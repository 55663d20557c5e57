"""The seeded spawn: N points uniform in a disc, no two closer than a minimum spacing.

The scenario promises that spawned UAVs start at least half the swarm spacing apart
(δ/2; the smallest δ_ij/2 for a formation). :func:`spawn_disc` keeps that promise or
raises: all points are drawn at once, the later point of every pair that is too close is
redrawn (up to :data:`BATCH_ROUNDS` times), and any still in conflict are then placed
one at a time, each with up to :data:`SINGLE_TRIES` draws checked against every point
placed so far. A disc too small for that (:func:`room_needed`) is refused before drawing.
"""

from __future__ import annotations

import math

import numpy as np

#: Rounds in which every point too close to an earlier one is redrawn at once.
BATCH_ROUNDS = 50
#: Draws per point in the one-at-a-time phase.
SINGLE_TRIES = 2000
#: Fraction of the disc that discs of diameter `sep` around the points may cover for a
#: random draw to be expected to succeed. Random sequential packing jams at about 0.547;
#: this stays well below it.
MAX_COVER = 0.4


class SpawnError(ValueError):
    """The disc has no room for the points at the minimum spacing."""


def room_needed(n: int, sep: float) -> float:
    """The smallest radius for which :func:`spawn_disc` accepts `n` points `sep` apart:
    the discs of diameter `sep` around them cover at most :data:`MAX_COVER` of it."""
    return 0.5 * sep * math.sqrt(n / MAX_COVER) if n > 1 else 0.0


def _draw(rng: np.random.Generator, center: np.ndarray, r: float, k: int) -> np.ndarray:
    a = rng.uniform(0.0, 2 * math.pi, k)
    rr = r * np.sqrt(rng.uniform(0.0, 1.0, k))
    return center + np.c_[rr * np.cos(a), rr * np.sin(a)]


def _too_close(pts: np.ndarray, sep: float) -> np.ndarray:
    """Indices of the later point of every pair closer than `sep`."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(pts).query_pairs(sep, output_type="ndarray")
    return np.unique(pairs.max(axis=1)) if len(pairs) else np.zeros(0, dtype=int)


def spawn_disc(center, radius: float, n: int, sep: float, seed: int) -> np.ndarray:
    """`n` points uniform in the disc, every pair at least `sep` apart, from `seed`.

    Raises :class:`SpawnError` when the disc is smaller than :func:`room_needed`, or (in
    principle; not seen below that bound) when the draws do not find room.
    """
    c = np.asarray(center, dtype=float)
    rng = np.random.default_rng(seed)
    pts = _draw(rng, c, radius, n)
    if n < 2 or sep <= 0:
        return pts
    need = room_needed(n, sep)
    if radius < need:
        raise SpawnError(
            f"no room for {n} UAVs at least {sep:g} ft apart in a disc of radius {radius:g} ft;"
            f" give a radius of at least {math.ceil(need):d} ft, or swarm.positions"
        )
    for _ in range(BATCH_ROUNDS):
        bad = _too_close(pts, sep)
        if not bad.size:
            return pts
        pts[bad] = _draw(rng, c, radius, len(bad))
    return _place_one_by_one(pts, _too_close(pts, sep), rng, c, radius, sep)


def _place_one_by_one(pts, bad, rng, c, radius, sep) -> np.ndarray:
    keep = np.ones(len(pts), dtype=bool)
    keep[bad] = False
    sep2 = sep * sep
    for i in bad:
        placed = pts[keep]
        for _ in range(SINGLE_TRIES):
            p = _draw(rng, c, radius, 1)[0]
            if not placed.size or ((placed - p) ** 2).sum(axis=1).min() >= sep2:
                pts[i] = p
                keep[i] = True
                break
        else:
            raise SpawnError(
                f"found no room for {len(pts)} UAVs at least {sep:g} ft apart in a disc of "
                f"radius {radius:g} ft; give a larger radius, or swarm.positions"
            )
    return pts


__all__ = ["MAX_COVER", "SpawnError", "room_needed", "spawn_disc"]
