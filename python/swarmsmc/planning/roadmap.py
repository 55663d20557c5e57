"""The Voronoi roadmap: the edges of the Voronoi diagram of points sampled on the
boundaries of the obstacles (hard and danger areas) and of the world's bounds.

Its edges run where the sampled boundaries are farthest apart (Krozel & Andrisani,
docs/paper.md, "Reference trajectory"); each edge remembers the two shapes whose samples it
separates, which names a narrow passage.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import QhullError, Voronoi, cKDTree

from .._core import Circle, Ellipse, Polygon
from .inputs import PlanningError


def perimeter(shape: Any) -> float:
    """The perimeter of a shape, ft (Ramanujan's for an ellipse)."""
    if isinstance(shape, Circle):
        return 2.0 * math.pi * shape.radius
    if isinstance(shape, Polygon):
        v = np.asarray(shape.vertices, dtype=float)
        return float(np.hypot(*(np.roll(v, -1, axis=0) - v).T).sum())
    if isinstance(shape, Ellipse):
        a, b = shape.semi_axes
        h = ((a - b) / (a + b)) ** 2
        return math.pi * (a + b) * (1.0 + 3.0 * h / (10.0 + math.sqrt(4.0 - 3.0 * h)))
    (x0, y0), (x1, y1) = shape.aabb()
    return 2.0 * ((x1 - x0) + (y1 - y0))


def _resample_closed(p: np.ndarray, spacing: float, n_min: int = 16) -> np.ndarray:
    q = np.vstack([p, p[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(q, axis=0).T))])
    n = max(n_min, math.ceil(s[-1] / spacing))
    t = s[-1] * np.arange(n) / n
    return np.column_stack([np.interp(t, s, q[:, 0]), np.interp(t, s, q[:, 1])])


def _closed_polyline(v: np.ndarray, spacing: float, n_min: int = 1) -> np.ndarray:
    out = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        n = max(n_min, math.ceil(math.hypot(*(b - a)) / spacing))
        out.append(a + (np.arange(n) / n)[:, None] * (b - a))
    return np.vstack(out)


def boundary_samples(shape: Any, spacing: float) -> np.ndarray:
    """Points on the boundary of ``shape``, about ``spacing`` apart."""
    if isinstance(shape, Circle):
        (cx, cy), r = shape.center, shape.radius
        n = max(16, math.ceil(2.0 * math.pi * r / spacing))
        t = 2.0 * math.pi * np.arange(n) / n
        return np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])
    if isinstance(shape, Polygon):
        return _closed_polyline(np.asarray(shape.vertices, dtype=float), spacing)
    (cx, cy), (a, b), phi = shape.center, shape.semi_axes, shape.angle
    n = 8 * max(16, math.ceil(perimeter(shape) / spacing))
    t = 2.0 * math.pi * np.arange(n) / n
    loc = _resample_closed(np.column_stack([a * np.cos(t), b * np.sin(t)]), spacing)
    c, s = math.cos(phi), math.sin(phi)
    return np.column_stack([cx + c * loc[:, 0] - s * loc[:, 1], cy + s * loc[:, 0] + c * loc[:, 1]])


def sites(
    shapes: Sequence[Any], lo: np.ndarray, hi: np.ndarray, spacing: float
) -> tuple[np.ndarray, np.ndarray]:
    """Voronoi sites and the shape each comes from (-1: the world's bounds)."""
    corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    bperim = 2.0 * float((hi - lo).sum())
    pts = [_closed_polyline(corners, max(spacing, bperim / 250.0), n_min=8)]
    owner = [np.full(len(pts[0]), -1)]
    for k, sh in enumerate(shapes):
        p = boundary_samples(sh, spacing)
        pts.append(p)
        owner.append(np.full(len(p), k))
    xy = np.round(np.vstack(pts), 6)
    xy, first = np.unique(xy, axis=0, return_index=True)
    return xy, np.concatenate(owner)[first]


def _merge_close(verts: np.ndarray, rv: np.ndarray, eps: float) -> np.ndarray:
    """Edges with (nearly) coincident vertices merged, e.g. at a sampled circle's centre."""
    used = np.unique(rv)
    pairs = cKDTree(verts[used]).query_pairs(eps, output_type="ndarray")
    rep = np.arange(len(used))
    if len(pairs):
        adj = coo_matrix(
            (np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(used), len(used))
        )
        ncomp, lab = connected_components(adj, directed=False)
        first = np.full(ncomp, len(used))
        np.minimum.at(first, lab, np.arange(len(used)))  # smallest member represents
        rep = first[lab]
    remap = np.full(len(verts), -1)
    remap[used] = used[rep]
    return remap[rv]


def voronoi_edges(
    xy: np.ndarray, owner: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The finite Voronoi edges inside the bounds.

    Returns the vertices (V, 2), the edges (E, 2) as sorted vertex pairs without
    duplicates, and the two owners (E, 2) of the sites each edge separates.
    """
    try:
        vor = Voronoi(xy)
    except QhullError as e:  # pragma: no cover - degenerate input
        raise PlanningError(f"planner: Voronoi diagram failed: {e}") from None
    verts = vor.vertices
    rv = np.asarray(vor.ridge_vertices, dtype=np.int64).reshape(-1, 2)
    own = owner[np.asarray(vor.ridge_points, dtype=np.int64).reshape(-1, 2)]
    eps_b = 1e-9 * float((hi - lo).max())
    inb = np.all((verts >= lo - eps_b) & (verts <= hi + eps_b), axis=1)
    keep = np.all(rv >= 0, axis=1)
    keep[keep] = inb[rv[keep, 0]] & inb[rv[keep, 1]]
    rv, own = rv[keep], own[keep]
    rv = _merge_close(verts, rv, 1e-6 * float((hi - lo).max()))
    keep = rv[:, 0] != rv[:, 1]
    rv, own = np.sort(rv[keep], axis=1), own[keep]
    rv, first = np.unique(rv, axis=0, return_index=True)
    return verts, rv, own[first]
