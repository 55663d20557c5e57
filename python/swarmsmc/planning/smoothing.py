"""Smoothing: shortcuts across the A* polyline, then corners rounded into arcs that keep
the clearance, certified exactly.

Every piece of the A* polyline carries a requirement per shape: the full clearance, or,
on a narrow passage or next to a start (goal) that is closer than that, what the piece
itself keeps. A shortcut from point ``i`` to point ``j`` must keep, from each shape, the
smallest requirement of the pieces it replaces; so it never comes closer to a shape than
the part of the route it replaces was allowed to.

Rounded corners (:func:`swarmsmc.round_path`) cut inside the polyline's corners. Each arc
is certified with its chords: an arc point lies within the sagitta of its chord, and a
distance is 1-Lipschitz, so ``distance(chord) - sagitta`` bounds the arc's distance from
below. An arc that falls short of the smaller requirement of its two legs is tightened
(points inserted on both legs at its tangent length, which halves it) until it passes; in
the limit it is the polyline's corner, which keeps the requirement.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .clearance import Field

_MAX_TIGHTEN = 8


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the cross product of 2-vectors (broadcast)."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def simplify(w: np.ndarray, req: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Drops interior waypoints within ``eps`` of the straight line through their
    neighbours (the merged leg keeps the smaller requirement)."""
    keep = [0]
    out_req = [req[0]]
    for k in range(1, len(w) - 1):
        a, p, b = w[keep[-1]], w[k], w[k + 1]
        ab = b - a
        l2 = float(ab @ ab)
        t = float((p - a) @ ab) / l2 if l2 > 0 else -1.0
        if 0.0 < t < 1.0 and abs(float(cross(ab, p - a))) / math.sqrt(l2) <= eps:
            out_req[-1] = np.minimum(out_req[-1], req[k])
        else:
            keep.append(k)
            out_req.append(req[k])
    keep.append(len(w) - 1)
    return w[keep], np.asarray(out_req)


def corners(w: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Tangent length and radius of the arc at each waypoint, as :func:`round_path`
    builds them (0 and inf where there is no arc)."""
    t = np.zeros(len(w))
    rad = np.full(len(w), np.inf)
    if len(w) < 3:
        return t, rad
    d = np.diff(w, axis=0)
    ln = np.hypot(*d.T)
    u = d / ln[:, None]
    cr = cross(u[:-1], u[1:])
    dt = np.clip((u[:-1] * u[1:]).sum(axis=1), -1.0, 1.0)
    th = np.abs(np.arctan2(cr, dt))
    half = np.tan(th / 2)
    tl = np.minimum(np.minimum(r * half, 0.5 * ln[:-1]), 0.5 * ln[1:])
    arc = th >= 1e-9
    t[1:-1] = np.where(arc, tl, 0.0)
    rad[1:-1] = np.where(arc, tl / np.where(arc, half, 1.0), np.inf)
    return t, rad


def arc_chords(w: np.ndarray, k: int, t: float, h: float) -> tuple[np.ndarray, float]:
    """Points along the arc at corner ``k`` (tangent length ``t``), chords at most ``h``
    long, and the sagitta of those chords."""
    u1 = (w[k] - w[k - 1]) / math.hypot(*(w[k] - w[k - 1]))
    u2 = (w[k + 1] - w[k]) / math.hypot(*(w[k + 1] - w[k]))
    sgn = 1.0 if float(cross(u1, u2)) > 0 else -1.0
    th = math.atan2(abs(float(cross(u1, u2))), float(np.clip(u1 @ u2, -1.0, 1.0)))
    rho = t / math.tan(th / 2)
    t1 = w[k] - t * u1
    c = t1 + rho * sgn * np.array([-u1[1], u1[0]])
    m = max(1, math.ceil(rho * th / h))
    a0 = math.atan2(*(t1 - c)[::-1])
    ang = a0 + sgn * th * np.arange(m + 1) / m
    pts = c + rho * np.column_stack([np.cos(ang), np.sin(ang)])
    pts[0], pts[-1] = t1, w[k] + t * u2
    chord = 2.0 * rho * math.sin(th / (2 * m))
    sag = rho - math.sqrt(max(rho * rho - chord * chord / 4.0, 0.0))
    return pts, sag * (1.0 + 1e-9) + 1e-12 * rho


def certify(
    w: np.ndarray,
    leg_req: np.ndarray,
    r: float,
    field: Field,
    h: float,
    cutoff: np.ndarray | None = None,
) -> tuple[list[int], np.ndarray]:
    """Checks the rounded path of ``w``: the corners whose arcs fall short of their legs'
    requirement, and a lower bound (n,) of the path's distance to each shape (capped at
    ``cutoff``, default none)."""
    n = len(field)
    low = np.full(n, np.inf)
    if not n:
        return [], low
    t, _ = corners(w, r)
    u = np.diff(w, axis=0)
    u = u / np.hypot(*u.T)[:, None]
    a = w[:-1] + t[:-1, None] * u
    b = w[1:] - t[1:, None] * u
    cut = np.full(n, np.inf) if cutoff is None else cutoff + h + 1.0
    low = field.segments(a, b, cut).min(axis=0)
    bad = []
    for k in np.flatnonzero(t > 0).tolist():
        pts, sag = arc_chords(w, k, float(t[k]), h)
        d = field.segments(pts[:-1], pts[1:], cut).min(axis=0) - sag
        low = np.minimum(low, d)
        if not field.keeps(d[None], np.minimum(leg_req[k - 1], leg_req[k])[None])[0]:
            bad.append(k)
    return bad, low


def _arc_passes(w, k, t, req, field, h) -> bool:
    pts, sag = arc_chords(w, k, t, h)
    d = field.segments(pts[:-1], pts[1:], req + h + 1.0) - sag
    return bool(field.keeps(d.min(axis=0)[None], req[None])[0])


def fit_corner(w: np.ndarray, k: int, t: float, req: np.ndarray, field: Field, h: float) -> float:
    """The largest tangent length in ``[0, t]`` whose arc at corner ``k`` keeps ``req``
    (bisection to ``1e-3`` of ``t``; 0 when only the sharp corner does)."""
    lo, hi = 0.0, t
    while hi - lo > 1e-3 * t:
        mid = 0.5 * (lo + hi)
        if _arc_passes(w, k, mid, req, field, h):
            lo = mid
        else:
            hi = mid
    return lo


def tighten(
    w: np.ndarray, leg_req: np.ndarray, bad: list[int], r: float, field: Field, h: float, check
) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Shrinks the arcs of the ``bad`` corners to the largest that keeps their legs'
    requirement: points inserted on both legs at twice that tangent length (an arc uses
    at most half of a leg). Repeats until ``check(w, leg_req)`` finds no bad corner;
    returns the waypoints, their legs' requirements and the corners still bad."""
    for _ in range(_MAX_TIGHTEN):
        if not bad:
            break
        t, _ = corners(w, r)
        fit = {k: fit_corner(w, k, float(t[k]), np.minimum(leg_req[k - 1], leg_req[k]), field, h)
               for k in bad}  # fmt: skip
        new, req = [w[0]], []
        for k in range(1, len(w)):
            # A tangent length 0 would need a sharp corner: 1e-6 of the arc's instead.
            tk = max(fit.get(k, 0.0), 1e-6 * float(t[k]))
            if k in fit:
                u = (w[k - 1] - w[k]) / math.hypot(*(w[k - 1] - w[k]))
                new.append(w[k] + 2.0 * tk * u)
                req.append(leg_req[k - 1])
            new.append(w[k])
            req.append(leg_req[k - 1])
            if k in fit:
                u = (w[k + 1] - w[k]) / math.hypot(*(w[k + 1] - w[k]))
                new.append(w[k] + 2.0 * tk * u)
                req.append(leg_req[k])
        w, leg_req = np.asarray(new), np.asarray(req)
        bad = check(w, leg_req)
    return w, leg_req, bad


def shortcut(
    pp: np.ndarray,
    piece_req: np.ndarray,
    piece_d: np.ndarray,
    d_pairs: np.ndarray,
    pairs: tuple[np.ndarray, np.ndarray],
    field: Field,
    cost: Callable,
) -> tuple[np.ndarray, np.ndarray]:
    """Best subsequence of the points ``pp``: a shortest path over the chords ``pairs``
    (distances ``d_pairs``; ``cost(d, length)`` prices a leg) that keep the smallest
    requirement of the pieces they replace, plus the pieces themselves. Returns the
    chosen indices and each chosen leg's requirement. A hop costs an extra 1e-6 ft, so
    ties prefer fewer waypoints."""
    n = len(pp)
    ii, jj = pairs
    big = np.full((n, n), np.inf)
    need = np.full((n, n, piece_req.shape[1]), np.inf)
    for i in range(n - 1):
        need[i, i + 1 :] = np.minimum.accumulate(piece_req[i:], axis=0)
    ok = field.keeps(d_pairs, need[ii, jj]) & ~field.blocked(d_pairs)
    lens = np.hypot(*(pp[jj] - pp[ii]).T)
    big[ii[ok], jj[ok]] = cost(d_pairs[ok], lens[ok]) + 1e-6
    k = np.arange(n - 1)
    pl = np.hypot(*(pp[1:] - pp[:-1]).T)
    big[k, k + 1] = np.minimum(big[k, k + 1], cost(piece_d, pl) + 1e-6)
    best = np.full(n, np.inf)
    back = np.full(n, -1)
    best[0] = 0.0
    for j in range(1, n):
        v = best[:j] + big[:j, j]
        back[j] = int(np.argmin(v))
        best[j] = v[back[j]]
    seq = [n - 1]
    while seq[-1] != 0:
        seq.append(int(back[seq[-1]]))
    seq = np.asarray(seq[::-1])
    return seq, need[seq[:-1], seq[1:]]
