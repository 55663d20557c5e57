"""The seeded spawn: N points uniform in a disc (a ball in 3-D, :func:`spawn_ball`), no
two closer than a minimum spacing.

The scenario promises that spawned UAVs start at least half the swarm spacing apart
(δ/2; the smallest δ_ij/2 for a formation). :func:`spawn_disc` keeps that promise or
raises: all points are drawn at once, and for a small swarm (:data:`SMALL`) the later
point of every pair that is too close is redrawn, up to :data:`BATCH_ROUNDS` times.
Any still in conflict (for a larger swarm, any after the first draw) are then placed
in rounds: each round draws :data:`CANDIDATES` candidates for every unplaced point and
keeps, per point, one far enough from every placed point and from the others kept (up
to :data:`PLACE_ROUNDS` rounds). A disc too small for that (:func:`room_needed`) is
refused before drawing.
"""

from __future__ import annotations

import math

import numpy as np

#: Rounds in which every point too close to an earlier one is redrawn at once, for a
#: swarm of at most SMALL UAVs (each round checks every pair again).
BATCH_ROUNDS = 50
SMALL = 256
#: Rounds of the second phase, which places the remaining points against the others,
#: and the candidates drawn per unplaced point in each.
PLACE_ROUNDS = 1000
CANDIDATES = 16
#: Fraction of the disc that discs of diameter `sep` around the points may cover for a
#: random draw to be expected to succeed. Random sequential packing jams at about 0.547;
#: this stays well below it.
MAX_COVER = 0.4
#: The cover of the default spawn disc of a large swarm (half the largest accepted).
DEFAULT_COVER = 0.2
#: The same for a ball (the volume fraction of balls of diameter `sep`): random
#: sequential packing jams at about 0.384 in 3-D.
MAX_COVER_3D = 0.2
DEFAULT_COVER_3D = 0.1


class SpawnError(ValueError):
    """The disc has no room for the points at the minimum spacing."""


def room_needed(n: int, sep: float, cover: float | None = None, dim: int = 2) -> float:
    """The radius at which discs (balls for `dim` = 3) of diameter `sep` around `n`
    points cover the fraction `cover` of the disc (ball); with the default cover
    (:data:`MAX_COVER`, :data:`MAX_COVER_3D`), the smallest radius :func:`spawn_disc`
    (:func:`spawn_ball`) accepts."""
    if cover is None:
        cover = MAX_COVER_3D if dim == 3 else MAX_COVER
    if n <= 1:
        return 0.0
    return 0.5 * sep * (n / cover) ** (1.0 / 3.0) if dim == 3 else 0.5 * sep * math.sqrt(n / cover)


def _draw(rng: np.random.Generator, center: np.ndarray, r: float, k: int) -> np.ndarray:
    if len(center) == 3:  # uniform in the ball: a uniform direction, radius r·u^(1/3)
        g = rng.standard_normal((k, 3))
        norm = np.linalg.norm(g, axis=1)
        norm[norm == 0.0] = 1.0
        rr = r * np.cbrt(rng.uniform(0.0, 1.0, k))
        return center + g * (rr / norm)[:, None]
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
    need = room_needed(n, sep, dim=len(c))
    if radius < need:
        raise SpawnError(
            f"no room for {n} UAVs at least {sep:g} ft apart in a {_region(c)} of radius "
            f"{radius:g} ft; give a radius of at least {math.ceil(need):d} ft, or swarm.positions"
        )
    bad = _too_close(pts, sep)
    if n <= SMALL:
        for _ in range(BATCH_ROUNDS):
            if not bad.size:
                return pts
            pts[bad] = _draw(rng, c, radius, len(bad))
            bad = _too_close(pts, sep)
    return _place_rest(pts, bad, rng, c, radius, sep)


def spawn_ball(center, radius: float, n: int, sep: float, seed: int) -> np.ndarray:
    """`n` points uniform in the ball about `center` [x, y, z], every pair at least
    `sep` apart, from `seed`: :func:`spawn_disc` in 3-D (the same rounds and errors)."""
    c = np.asarray(center, dtype=float)
    if c.shape != (3,):
        raise ValueError(f"center must be [x, y, z], got {center!r}")
    return spawn_disc(c, radius, n, sep, seed)


def _region(c: np.ndarray) -> str:
    return "ball" if len(c) == 3 else "disc"


def _place_rest(pts, bad, rng, c, radius, sep) -> np.ndarray:
    """Places the points `bad` in rounds: each round draws :data:`CANDIDATES` candidates
    for every point still unplaced, takes each point's first candidate that is at least
    `sep` from every placed point, and keeps those at least `sep` from the
    lower-numbered points kept in the same round."""
    from scipy.spatial import cKDTree

    placed = np.ones(len(pts), dtype=bool)
    placed[bad] = False
    todo = np.sort(bad)
    for _ in range(PLACE_ROUNDS):
        if not todo.size:
            return pts
        dim = len(c)
        cand = _draw(rng, c, radius, len(todo) * CANDIDATES).reshape(len(todo), CANDIDATES, dim)
        if placed.any():
            d, _ = cKDTree(pts[placed]).query(cand.reshape(-1, dim), distance_upper_bound=sep)
            free = (d >= sep).reshape(len(todo), CANDIDATES)
        else:
            free = np.ones((len(todo), CANDIDATES), dtype=bool)
        ok = np.flatnonzero(free.any(axis=1))
        pick = cand[ok, free[ok].argmax(axis=1)]
        if ok.size > 1:
            clash = cKDTree(pick).query_pairs(sep, output_type="ndarray")
            if len(clash):
                drop = np.unique(clash.max(axis=1))
                ok, pick = np.delete(ok, drop), np.delete(pick, drop, axis=0)
        pts[todo[ok]] = pick
        placed[todo[ok]] = True
        todo = np.delete(todo, ok)
    if todo.size:
        raise SpawnError(
            f"found no room for {len(pts)} UAVs at least {sep:g} ft apart in a {_region(c)} of "
            f"radius {radius:g} ft; give a larger radius, or swarm.positions"
        )
    return pts


__all__ = [
    "DEFAULT_COVER",
    "DEFAULT_COVER_3D",
    "MAX_COVER",
    "MAX_COVER_3D",
    "SpawnError",
    "room_needed",
    "spawn_ball",
    "spawn_disc",
]
