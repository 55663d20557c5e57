"""Reference-path planning: a Voronoi roadmap, A*, shortcuts and rounded corners.

The planner follows Krozel & Andrisani (docs/paper.md, "Reference trajectory"):

1. Points are sampled on the boundaries of every known obstacle (hard and soft) and on
   the edges of the world's bounds, and their Voronoi diagram is built with
   :class:`scipy.spatial.Voronoi`. Its edges run where the sampled boundaries are
   farthest apart.
2. Finite edges with both ends inside the bounds are kept when the whole segment keeps
   ``clearance`` from every hard obstacle. The start and the goal are joined to the
   nearest (up to 8) graph nodes they can see with the same clearance, and to each
   other when they see each other.
3. A* (heapq, Euclidean heuristic, admissible) finds the cheapest node sequence. Soft
   areas (radar danger areas) are avoided with ``clearance`` when that is possible at
   all; otherwise the search runs again on edges that may cross them, with cost
   ``length + danger_penalty * (length within clearance of a soft area)``.
4. Shortcuts: the A* polyline gets points every ~``clearance`` (at most ~300 of them;
   a chain of more than 150 nodes is first thinned greedily, farthest visible node
   first), and the best subsequence of those points whose straight segments keep the
   clearance (from the hard obstacles, and from the soft areas when they were avoided)
   is found by dynamic programming. Shortcuts are chords of the A* polyline, so the
   result is never longer than it.
5. The corners are rounded into arcs with :func:`swarmsmc.round_path`.

Clearance checks on segments are exact for circles and polygons, conservative for
ellipses (a circumscribed polygon, at most ``1e-2 * clearance`` too strict); near a
relaxed start or goal (below) and for other shapes, segments are bisected and each piece
is certified with the shape's batched ``distance`` and the 1-Lipschitz property of a
distance. The tolerance is ``1e-3 * clearance``.

Rounded corners cut inside the polyline's corners. After rounding, the path is sampled
densely and must keep at least ``0.9 * clearance`` (:data:`ROUNDED_CLEARANCE_FACTOR`;
from the hard obstacles, and from the soft areas when they were avoided). When it does
not, the candidates are: the shortcut redone with 1.1, 1.25 or 1.5 times the clearance
(when that passes), and the original with its offending corners' arcs halved until it
passes (in the limit the polyline, which keeps the full clearance). The one with the
largest smallest arc radius wins, then the shorter; so an arc can end up tighter than
``turn_radius`` where the geometry leaves no room.

Start and goal: a start (goal) that lies outside every hard obstacle but closer than
``clearance`` to some of them is allowed. Within ``2 * clearance`` of it, the clearance
from those obstacles is relaxed to the start's (goal's) own distance, so the route can
leave it.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import QhullError, Voronoi, cKDTree

from ._core import Circle, Ellipse, Polygon, round_path
from .errors import PlanningError  # defined there so that sw.PlanningError needs no scipy

__all__ = ["PlanningError", "Route", "plan_route", "route_graph"]

#: Factor of the clearance the rounded path must keep.
ROUNDED_CLEARANCE_FACTOR = 0.9
_ESCALATION = (1.0, 1.1, 1.25, 1.5)
_K_NEAREST = 8
_MAX_TIGHTEN = 40
_MAX_DP_NODES = 150


@dataclass(frozen=True, eq=False)
class Route:
    """A planned reference path.

    Attributes
    ----------
    waypoints : numpy.ndarray
        (K, 2) polyline corners, start first and goal last;
        ``round_path(waypoints, turn_radius, path_spacing)`` gives :attr:`path`.
    path : numpy.ndarray
        (M, 2) samples of the polyline with corners rounded into arcs.
    length : float
        Arc length of the rounded path, ft.
    danger_length : float
        Length of the rounded path inside soft (danger) areas, ft.
    graph_nodes : numpy.ndarray
        (N, 2) nodes of the graph A* ran on; node 0 is the start, node 1 the goal.
    graph_edges : numpy.ndarray
        (E, 2) int node pairs of the kept, undirected edges (no duplicates).
    graph_costs : numpy.ndarray
        (E,) cost of each edge (its length, plus the danger penalty when the soft areas
        could not be avoided).
    graph_path : numpy.ndarray
        Node indices of the A* result, before shortcuts.
    graph_cost : float
        Cost of :attr:`graph_path`, the A* optimum.
    avoided_soft : bool
        True when the route keeps the clearance from the soft areas too.
    min_hard_distance : float
        Smallest distance of the rounded path to a hard obstacle, ft (inf if none).
    min_soft_distance : float
        Smallest distance of the rounded path to a soft area, ft (inf if none).
    """

    waypoints: np.ndarray
    path: np.ndarray
    length: float
    danger_length: float
    graph_nodes: np.ndarray
    graph_edges: np.ndarray
    graph_costs: np.ndarray
    graph_path: np.ndarray
    graph_cost: float
    avoided_soft: bool
    min_hard_distance: float
    min_soft_distance: float


def route_graph(route: Route) -> Any:
    """The route's search graph as a symmetric sparse matrix of edge costs.

    Parameters
    ----------
    route : Route
        A result of :func:`plan_route`.

    Returns
    -------
    scipy.sparse.csr_matrix
        (N, N) matrix for :mod:`scipy.sparse.csgraph`; ``[i, j]`` is the cost of edge
        ``i-j``.
    """
    e, c, n = route.graph_edges, route.graph_costs, len(route.graph_nodes)
    rows = np.concatenate([e[:, 0], e[:, 1]])
    cols = np.concatenate([e[:, 1], e[:, 0]])
    return coo_matrix((np.concatenate([c, c]), (rows, cols)), shape=(n, n)).tocsr()


# --------------------------------------------------------------------------- helpers


def _fmt(p: np.ndarray) -> str:
    return f"({p[0]:g}, {p[1]:g})"


def _point(p: Any, label: str) -> np.ndarray:
    try:
        a = np.asarray(p, dtype=float)
    except (TypeError, ValueError):
        raise PlanningError(f"{label}: must be a point [x, y], got {p!r}") from None
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise PlanningError(f"{label}: must be a finite point [x, y], got {p!r}")
    return a


def _positive(name: str, v: Any) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise PlanningError(f"{name}: must be a number, got {v!r}") from None
    if not (math.isfinite(x) and x > 0.0):
        raise PlanningError(f"{name}: must be > 0, got {v!r}")
    return x


def _distances(shapes: Sequence[Any], p: np.ndarray) -> np.ndarray:
    """(n, M) distances of the points ``p`` (M, 2) to each shape (one call per shape)."""
    p = np.ascontiguousarray(p, dtype=float)
    if not shapes:
        return np.empty((0, len(p)))
    return np.stack([np.asarray(s.distance(p), dtype=float) for s in shapes])


def _perimeter(shape: Any) -> float:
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
    """Points every ~``spacing`` along the closed polyline ``p`` (dense input)."""
    q = np.vstack([p, p[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(q, axis=0).T))])
    n = max(n_min, math.ceil(s[-1] / spacing))
    t = s[-1] * np.arange(n) / n
    return np.column_stack([np.interp(t, s, q[:, 0]), np.interp(t, s, q[:, 1])])


def _boundary_samples(shape: Any, spacing: float) -> np.ndarray:
    """Points on the boundary of ``shape``, about ``spacing`` apart."""
    if isinstance(shape, Circle):
        (cx, cy), r = shape.center, shape.radius
        n = max(16, math.ceil(2.0 * math.pi * r / spacing))
        t = 2.0 * math.pi * np.arange(n) / n
        return np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])
    if isinstance(shape, Polygon):
        v = np.asarray(shape.vertices, dtype=float)
        out = []
        for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
            n = max(1, math.ceil(math.hypot(*(b - a)) / spacing))
            out.append(a + (np.arange(n) / n)[:, None] * (b - a))
        return np.vstack(out)
    if isinstance(shape, Ellipse):
        (cx, cy), (a, b), phi = shape.center, shape.semi_axes, shape.angle
        n = 8 * max(16, math.ceil(_perimeter(shape) / spacing))
        t = 2.0 * math.pi * np.arange(n) / n
        loc = _resample_closed(np.column_stack([a * np.cos(t), b * np.sin(t)]), spacing)
        c, s = math.cos(phi), math.sin(phi)
        return np.column_stack(
            [cx + c * loc[:, 0] - s * loc[:, 1], cy + s * loc[:, 0] + c * loc[:, 1]]
        )
    # Any other shape: project a ring around it onto its boundary.
    (x0, y0), (x1, y1) = shape.aabb()
    c = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    r = math.hypot(x1 - x0, y1 - y0)
    n = 4 * max(16, math.ceil(_perimeter(shape) / spacing))
    t = 2.0 * math.pi * np.arange(n) / n
    ring = c + r * np.column_stack([np.cos(t), np.sin(t)])
    return _resample_closed(np.asarray(shape.closest_points(ring), dtype=float), spacing)


def _bounds_samples(lo: np.ndarray, hi: np.ndarray, spacing: float) -> np.ndarray:
    corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    out = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        n = max(8, math.ceil(math.hypot(*(b - a)) / spacing))
        out.append(a + (np.arange(n) / n)[:, None] * (b - a))
    return np.vstack(out)


def _pseg(q: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Distance from points ``q`` to segments ``p0-p1`` (broadcast over leading axes)."""
    dx, dy = p1[..., 0] - p0[..., 0], p1[..., 1] - p0[..., 1]
    qx, qy = q[..., 0] - p0[..., 0], q[..., 1] - p0[..., 1]
    l2 = dx * dx + dy * dy
    t = np.clip((qx * dx + qy * dy) / np.where(l2 > 0.0, l2, 1.0), 0.0, 1.0)
    return np.hypot(qx - t * dx, qy - t * dy)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


class _Geometry:
    """Exact (or conservative) segment distances to one shape, plus a bounding disc."""

    def __init__(self, shape: Any, tol: float) -> None:
        self.shape = shape
        self.edges: np.ndarray | None = None
        self.circle: tuple[np.ndarray, float] | None = None
        if isinstance(shape, Circle):
            self.circle = (np.asarray(shape.center, dtype=float), float(shape.radius))
            self.center, self.r_max = self.circle
        elif isinstance(shape, Polygon):
            self.edges = np.asarray(shape.vertices, dtype=float)
        elif isinstance(shape, Ellipse):
            # A circumscribed polygon contains the ellipse, so its distance is a lower
            # bound of the ellipse's, short by at most a * (1 / cos(pi / n) - 1) <= 10 tol
            # (a check slightly stricter than needed, never looser).
            (cx, cy), (a, b), phi = shape.center, shape.semi_axes, shape.angle
            n = int(np.clip(math.ceil(math.pi * math.sqrt(max(a, b) / (20.0 * tol))), 24, 360))
            t = 2.0 * math.pi * np.arange(n) / n
            k = 1.0 / math.cos(math.pi / n)
            x, y = k * a * np.cos(t), k * b * np.sin(t)
            c, s = math.cos(phi), math.sin(phi)
            self.edges = np.column_stack([cx + c * x - s * y, cy + s * x + c * y])
        if self.edges is not None:
            (x0, y0), (x1, y1) = self.edges.min(axis=0), self.edges.max(axis=0)
            self.center = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
            self.r_max = float(np.hypot(*(self.edges - self.center).T).max())
        elif self.circle is None:
            (x0, y0), (x1, y1) = shape.aabb()
            self.center = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
            self.r_max = 0.5 * math.hypot(x1 - x0, y1 - y0)

        (x0, y0), (x1, y1) = shape.aabb()
        self.box = np.array([[x0, y0], [x1, y1]], dtype=float)
        if self.edges is not None:
            self.box = np.array([self.edges.min(axis=0), self.edges.max(axis=0)])

    @property
    def exact(self) -> bool:
        return self.circle is not None or self.edges is not None

    def segment_distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Distance from each segment ``a[k]-b[k]`` to the shape (0 if they meet)."""
        if self.circle is not None:
            q, r = self.circle
            return np.maximum(_pseg(q, a, b) - r, 0.0)
        v0 = self.edges
        v1 = np.roll(v0, -1, axis=0)
        out = np.empty(len(a))
        step = max(1, 1_000_000 // len(v0))
        for i in range(0, len(a), step):
            pa, pb = a[i : i + step, None, :], b[i : i + step, None, :]
            d = np.minimum(
                np.minimum(_pseg(pa, v0, v1), _pseg(pb, v0, v1)),
                np.minimum(_pseg(v0, pa, pb), _pseg(v1, pa, pb)),
            ).min(axis=1)
            ab, e = pb - pa, v1 - v0
            cross = (_cross(ab, v0 - pa) * _cross(ab, v1 - pa) < 0.0) & (
                _cross(e, pa - v0) * _cross(e, pb - v0) < 0.0
            )
            out[i : i + step] = np.where(cross.any(axis=1), 0.0, d)
        inside = np.asarray(self.shape.contains(np.ascontiguousarray(a)), dtype=bool)
        out[inside] = 0.0
        return out


class _Clearance:
    """Required distance from a set of shapes, relaxed near the start and the goal.

    Near an anchor (start or goal) that lies closer than ``base`` to a shape, the
    requirement for that shape is the anchor's own distance minus ``slack``, within
    ``radius`` of the anchor.
    """

    def __init__(
        self,
        geoms: Sequence[_Geometry],
        base: float,
        anchors: Sequence[tuple[np.ndarray, np.ndarray, float]] = (),
        slack: float = 0.0,
    ) -> None:
        self.geoms = list(geoms)
        self.shapes = [g.shape for g in self.geoms]
        self.base = float(base)
        self.zones = []
        for p, d, radius in anchors:
            rel = np.minimum(self.base, np.asarray(d) - slack)
            if self.shapes and np.any(rel < self.base):
                self.zones.append((p, radius, rel))

    def threshold(self, k: int, p: np.ndarray, h: np.ndarray | float) -> np.ndarray:
        """Requirement for shape ``k`` over the pieces of half-length ``h`` around ``p``."""
        t = np.full(len(p), self.base)
        for a, radius, rel in self.zones:
            if rel[k] < self.base:
                inz = np.hypot(*(p - a).T) + h <= radius
                t[inz] = np.minimum(t[inz], rel[k])
        return t

    def margin(self, d: np.ndarray, p: np.ndarray, h: np.ndarray | float) -> np.ndarray:
        """Min over shapes of distance minus requirement, for distances ``d`` (n, M)."""
        if not self.shapes:
            return np.full(len(p), np.inf)
        return np.min([d[k] - self.threshold(k, p, h) for k in range(len(self.shapes))], axis=0)

    def relaxed_near(self, k: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Segments that come within a relaxed zone of shape ``k``."""
        out = np.zeros(len(a), dtype=bool)
        for p, radius, rel in self.zones:
            if rel[k] < self.base:
                out |= _pseg(p, a, b) < radius
        return out


def _bisect_clear(a: np.ndarray, b: np.ndarray, cons: _Clearance, k: int, tol: float) -> np.ndarray:
    """Which segments keep ``cons``'s requirement from shape ``k``, by bisection.

    A piece of half-length ``h`` whose midpoint has margin ``>= h - tol`` is clear
    everywhere (a distance is 1-Lipschitz); a midpoint with margin ``< -tol`` fails the
    segment. Pieces shorter than ``2 * tol`` pass when their midpoint does, so an
    accepted segment keeps the requirement minus ``2 * tol``.
    """
    ok = np.ones(len(a), dtype=bool)
    shape = cons.shapes[k]
    idx = np.arange(len(a))
    while idx.size:
        m = 0.5 * (a + b)
        h = 0.5 * np.hypot(*(b - a).T)
        d = np.asarray(shape.distance(np.ascontiguousarray(m)), dtype=float)
        bad = d - cons.threshold(k, m, 0.0) < -tol
        ok[idx[bad]] = False
        split = ~bad & (d - cons.threshold(k, m, h) - h < -tol) & (h > tol)
        split &= ok[idx]
        idx = np.concatenate([idx[split], idx[split]])
        a, b = np.concatenate([a[split], m[split]]), np.concatenate([m[split], b[split]])
    return ok


def _segments_clear(
    a: np.ndarray, b: np.ndarray, cons: Sequence[_Clearance], tol: float
) -> np.ndarray:
    """Which segments ``a[k]-b[k]`` keep the required clearances (within ``2 * tol``).

    Per shape: segments whose distance to the shape's bounding disc already exceeds the
    requirement pass; circles and polygons get their exact segment distance, ellipses
    that of a circumscribed polygon (a lower bound, within ``10 * tol``); pieces that come
    near a relaxed start or goal zone, and other shapes, are bisected with the shape's
    batched ``distance`` (:func:`_bisect_clear`).
    """
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    ok = np.ones(len(a), dtype=bool)
    for c in cons:
        for k, geo in enumerate(c.geoms):
            live = np.flatnonzero(ok)
            if not live.size:
                return ok
            al, bl = a[live], b[live]
            lo, hi = geo.box[0] - c.base - tol, geo.box[1] + c.base + tol
            box = np.all((np.maximum(al, bl) >= lo) & (np.minimum(al, bl) <= hi), axis=1)
            near = live[box]
            near = near[_pseg(geo.center, a[near], b[near]) - geo.r_max < c.base + tol]
            if not near.size:
                continue
            slow = c.relaxed_near(k, a[near], b[near])
            if not geo.exact:
                slow[:] = True
            fast = near[~slow]
            if fast.size:
                ok[fast[geo.segment_distance(a[fast], b[fast]) < c.base - tol]] = False
            slow_i = near[slow]
            if slow_i.size:
                ok[slow_i] = _bisect_clear(a[slow_i], b[slow_i], c, k, tol)
    return ok


def _zone_lengths(
    a: np.ndarray, b: np.ndarray, geoms: Sequence[_Geometry], within: float, h_min: float
) -> np.ndarray:
    """Length of each segment ``a[k]-b[k]`` closer than ``within`` to any shape.

    Exact (union of chords) when every shape is a circle; otherwise by bisection with
    the shapes' batched distances, to about ``2 * h_min`` per crossing.
    """
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    out = np.zeros(len(a))
    if len(a) == 0 or not geoms:
        return out
    d = b - a
    ln = np.hypot(*d.T)
    if all(g.circle is not None for g in geoms):
        st = np.full((len(a), len(geoms)), 2.0)
        en = np.full((len(a), len(geoms)), 2.0)
        qa = (d * d).sum(axis=1)
        for k, g in enumerate(geoms):
            q, r = g.circle
            rho = r + within
            w = a - q
            qb = 2.0 * (w * d).sum(axis=1)
            qc = (w * w).sum(axis=1) - rho * rho
            disc = qb * qb - 4.0 * qa * qc
            hit = (disc > 0.0) & (qa > 0.0)
            sq = np.sqrt(np.where(hit, disc, 0.0))
            den = np.where(hit, 2.0 * qa, 1.0)
            t0 = np.clip((-qb - sq) / den, 0.0, 1.0)
            t1 = np.clip((-qb + sq) / den, 0.0, 1.0)
            hit &= t1 > t0
            st[hit, k], en[hit, k] = t0[hit], t1[hit]
        order = np.argsort(st, axis=1, kind="stable")
        st = np.take_along_axis(st, order, axis=1)
        en = np.take_along_axis(en, order, axis=1)
        total = np.zeros(len(a))
        cs, ce = st[:, 0].copy(), en[:, 0].copy()
        for k in range(1, len(geoms)):
            new = st[:, k] > ce
            total += np.where(new, ce - cs, 0.0)
            cs = np.where(new, st[:, k], cs)
            ce = np.where(new, en[:, k], np.maximum(ce, en[:, k]))
        total += ce - cs
        return total * ln
    shapes = [g.shape for g in geoms]
    idx = np.arange(len(a))
    while idx.size:
        m = 0.5 * (a + b)
        h = 0.5 * np.hypot(*(b - a).T)
        z = _distances(shapes, m).min(axis=0) - within
        inside = z <= -h
        add = inside | (~inside & (z < h) & (h <= h_min) & (z < 0))
        np.add.at(out, idx[add], 2.0 * h[add])
        split = ~inside & (z < h) & (h > h_min)
        idx = np.concatenate([idx[split], idx[split]])
        a, b = np.concatenate([a[split], m[split]]), np.concatenate([m[split], b[split]])
    return out


def _astar(
    n: int, edges: np.ndarray, costs: np.ndarray, xy: np.ndarray, src: int, dst: int
) -> tuple[list[int], np.ndarray] | None:
    """A* on an undirected graph; returns (node path, g-values) or None."""
    u = np.concatenate([edges[:, 0], edges[:, 1]])
    v = np.concatenate([edges[:, 1], edges[:, 0]])
    w = np.concatenate([costs, costs])
    order = np.lexsort((v, u))
    u, v, w = u[order], v[order], w[order]
    ptr = np.concatenate([[0], np.cumsum(np.bincount(u, minlength=n))]).tolist()
    vl, wl = v.tolist(), w.tolist()
    hv = np.hypot(*(xy - xy[dst]).T).tolist()
    g = [math.inf] * n
    parent = [-1] * n
    closed = [False] * n
    g[src] = 0.0
    heap = [(hv[src], 0.0, src)]
    while heap:
        _, gu, x = heapq.heappop(heap)
        if closed[x]:
            continue
        closed[x] = True
        if x == dst:
            break
        for k in range(ptr[x], ptr[x + 1]):
            y = vl[k]
            ng = gu + wl[k]
            if ng < g[y]:
                g[y] = ng
                parent[y] = x
                heapq.heappush(heap, (ng + hv[y], ng, y))
    if not closed[dst]:
        return None
    path = [dst]
    while path[-1] != src:
        path.append(parent[path[-1]])
    path.reverse()
    return path, np.asarray(g)


def _corners(w: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Tangent length and radius of the arc at each waypoint, as :func:`round_path`
    builds them (0 and inf where there is no arc)."""
    t = np.zeros(len(w))
    rad = np.full(len(w), np.inf)
    if len(w) < 3:
        return t, rad
    d = np.diff(w, axis=0)
    ln = np.hypot(*d.T)
    u = d / ln[:, None]
    cr = u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0]
    dt = np.clip((u[:-1] * u[1:]).sum(axis=1), -1.0, 1.0)
    th = np.abs(np.arctan2(cr, dt))
    half = np.tan(th / 2)
    tl = np.minimum(np.minimum(r * half, 0.5 * ln[:-1]), 0.5 * ln[1:])
    arc = th >= 1e-9
    t[1:-1] = np.where(arc, tl, 0.0)
    rad[1:-1] = np.where(arc, tl / np.where(arc, half, 1.0), np.inf)
    return t, rad


def _simplify(w: np.ndarray, eps: float) -> np.ndarray:
    """Drops interior waypoints within ``eps`` of the straight line through their
    neighbours (and between them)."""
    keep = [0]
    for k in range(1, len(w) - 1):
        a, p, b = w[keep[-1]], w[k], w[k + 1]
        ab = b - a
        l2 = float(ab @ ab)
        t = float((p - a) @ ab) / l2 if l2 > 0 else -1.0
        if not (0.0 < t < 1.0 and abs(_cross(ab, p - a)) / math.sqrt(l2) <= eps):
            keep.append(k)
    keep.append(len(w) - 1)
    return w[keep]


def _dedupe(w: np.ndarray, eps: float) -> np.ndarray:
    keep = [0]
    for k in range(1, len(w)):
        if math.hypot(*(w[k] - w[keep[-1]])) > eps:
            keep.append(k)
    if keep[-1] != len(w) - 1:
        keep[-1] = len(w) - 1
    return w[keep]


# ---------------------------------------------------------------------------- planner


def plan_route(
    start: Any,
    goal: Any,
    hard: Sequence[Any],
    soft: Sequence[Any] = (),
    *,
    bounds: Any,
    clearance: float,
    turn_radius: float,
    sample_spacing: float | None = None,
    danger_penalty: float = 10.0,
    path_spacing: float = 50.0,
    names: Sequence[str] | None = None,
    start_label: str = "mission.start",
    goal_label: str = "mission.goal",
) -> Route:
    """Plans a reference path from ``start`` to ``goal`` around known obstacles.

    Parameters
    ----------
    start, goal : array_like
        (2,) points, ft, inside ``bounds``.
    hard : sequence of shapes
        Obstacles never entered, kept at ``clearance`` (radar critical areas, no-fly
        zones): :class:`Circle`, :class:`Polygon`, :class:`Ellipse`.
    soft : sequence of shapes, optional
        Danger areas: avoided with ``clearance`` when possible, else crossed at a cost.
    bounds : array_like
        ``[[xmin, ymin], [xmax, ymax]]``; the graph stays inside.
    clearance : float
        Distance to keep from obstacles, ft (> 0).
    turn_radius : float
        Radius of the corner arcs, ft (> 0).
    sample_spacing : float, optional
        Spacing of the boundary samples of the Voronoi diagram; default
        ``max(clearance / 2, total obstacle perimeter / 3000)``.
    danger_penalty : float, optional
        Extra cost per ft within ``clearance`` of a soft area, when crossing is needed.
    path_spacing : float, optional
        Spacing of the samples of :attr:`Route.path`, ft.
    names : sequence of str, optional
        Names of the hard obstacles for messages; default ``obstacle[i]``.
    start_label, goal_label : str, optional
        How the start and goal are named in messages.

    Returns
    -------
    Route
        Waypoints, rounded path, lengths and the search graph.

    Raises
    ------
    PlanningError
        Bad input, start or goal outside the bounds or inside a hard obstacle, or no
        route keeps the clearance from the hard obstacles.
    """
    s = _point(start, start_label)
    g = _point(goal, goal_label)
    c = _positive("planner.clearance", clearance)
    r = _positive("planner.turn_radius", turn_radius)
    path_spacing = _positive("path_spacing", path_spacing)
    try:
        pen = float(danger_penalty)
    except (TypeError, ValueError):
        raise PlanningError(f"danger_penalty: must be a number, got {danger_penalty!r}") from None
    if not (math.isfinite(pen) and pen >= 0.0):
        raise PlanningError(f"danger_penalty: must be >= 0, got {danger_penalty!r}")
    try:
        bb = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError):
        raise PlanningError(
            f"world.bounds: must be [[xmin, ymin], [xmax, ymax]], got {bounds!r}"
        ) from None
    if bb.shape != (2, 2) or not np.all(np.isfinite(bb)) or not np.all(bb[1] > bb[0]):
        raise PlanningError(
            f"world.bounds: must be [[xmin, ymin], [xmax, ymax]] with min < max, got {bounds!r}"
        )
    lo, hi = bb
    hard = list(hard)
    soft = list(soft)
    for k, sh in enumerate(hard + soft):
        if not hasattr(sh, "distance"):
            kind = "hard" if k < len(hard) else "soft"
            raise PlanningError(f"{kind} obstacle: expected a shape with .distance, got {sh!r}")
    if names is None:
        names = [f"obstacle[{i}]" for i in range(len(hard))]
    elif len(names) != len(hard):
        raise PlanningError(f"names: need one per hard obstacle ({len(hard)}), got {len(names)}")

    for p, label in ((s, start_label), (g, goal_label)):
        if np.any(p < lo) or np.any(p > hi):
            raise PlanningError(f"{label}: {_fmt(p)} is outside world.bounds {_fmt(lo)}-{_fmt(hi)}")
    ds = _distances(hard, s[None])[:, 0]
    dg = _distances(hard, g[None])[:, 0]
    for p, label, d in ((s, start_label, ds), (g, goal_label, dg)):
        inside = np.flatnonzero(d <= 0.0)
        if inside.size:
            which = ", ".join(names[i] for i in inside)
            raise PlanningError(f"{label}: {_fmt(p)} is inside {which}")
    if math.hypot(*(g - s)) <= 1e-9 * max(1.0, float(np.abs(bb).max())):
        raise PlanningError(f"{goal_label}: {_fmt(g)} coincides with {start_label}")

    tol = 1e-3 * c
    hard_g = [_Geometry(x, tol) for x in hard]
    soft_g = [_Geometry(x, tol) for x in soft]
    zone = 2.0 * c
    ss = _distances(soft, s[None])[:, 0]
    sg = _distances(soft, g[None])[:, 0]

    def clearances(f: float, slack: float = 0.0) -> tuple[_Clearance, _Clearance]:
        hc = _Clearance(hard_g, f * c, [(s, ds, zone), (g, dg, zone)], slack)
        sc = _Clearance(soft_g, f * c, [(s, ss, zone), (g, sg, zone)], slack)
        return hc, sc

    hard_c, soft_c = clearances(1.0)

    # --- Voronoi roadmap
    perim = sum(_perimeter(sh) for sh in hard + soft)
    if sample_spacing is None:
        spacing = max(c / 2.0, perim / 3000.0)
    else:
        spacing = _positive("sample_spacing", sample_spacing)
        if perim / spacing > 200_000:
            raise PlanningError(f"sample_spacing: {spacing:g} ft is too fine for the obstacles")
    bperim = 2.0 * float((hi - lo).sum())
    pts = [_bounds_samples(lo, hi, max(spacing, bperim / 1000.0))]
    pts += [_boundary_samples(sh, spacing) for sh in hard + soft]
    sites = np.unique(np.round(np.vstack(pts), 6), axis=0)
    try:
        vor = Voronoi(sites)
    except QhullError as e:  # pragma: no cover - degenerate input
        raise PlanningError(f"planner: Voronoi diagram failed: {e}") from None
    verts = vor.vertices
    rv = np.asarray(vor.ridge_vertices, dtype=np.int64).reshape(-1, 2)
    eps_b = 1e-9 * float((hi - lo).max())
    inb = np.all((verts >= lo - eps_b) & (verts <= hi + eps_b), axis=1)
    rv = rv[np.all(rv >= 0, axis=1)]
    rv = rv[inb[rv[:, 0]] & inb[rv[:, 1]]]
    # Merge (nearly) coincident vertices, e.g. the centre of a sampled circle.
    used = np.unique(rv)
    merge_eps = 1e-6 * float((hi - lo).max())
    pairs = cKDTree(verts[used]).query_pairs(merge_eps, output_type="ndarray")
    if len(pairs):
        adj = coo_matrix(
            (np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(used), len(used))
        )
        ncomp, lab = connected_components(adj, directed=False)
        first = np.full(ncomp, len(used))
        np.minimum.at(first, lab, np.arange(len(used)))  # smallest member represents
        rep = first[lab]
    else:
        rep = np.arange(len(used))
    remap = np.full(len(verts), -1)
    remap[used] = used[rep]
    rv = remap[rv]
    rv = rv[rv[:, 0] != rv[:, 1]]
    rv = np.unique(np.sort(rv, axis=1), axis=0)
    ea, eb = verts[rv[:, 0]], verts[rv[:, 1]]
    keep = _segments_clear(ea, eb, [hard_c], tol)
    rv, ea, eb = rv[keep], ea[keep], eb[keep]
    soft_ok = _segments_clear(ea, eb, [soft_c], tol)
    elen = np.hypot(*(eb - ea).T)

    # --- search, avoiding the soft areas if at all possible
    result = None
    why = ""
    for avoid in (True, False) if soft else (True,):
        cons = [hard_c, soft_c] if avoid else [hard_c]
        sel = soft_ok if avoid else np.ones(len(rv), dtype=bool)
        er = rv[sel]
        cost = elen[sel].copy()
        if not avoid:
            cost += pen * _zone_lengths(ea[sel], eb[sel], soft_g, c, c / 50.0)
        vid = np.unique(er)
        nodes = np.vstack([s, g, verts[vid]])
        local = np.full(len(verts), -1)
        local[vid] = np.arange(2, 2 + len(vid))
        edges = [local[er]]
        costs = [cost]
        linked = []
        for k, p in ((0, s), (1, g)):
            got = np.zeros(0, dtype=np.int64)
            if len(vid):
                order = np.argsort(np.hypot(*(nodes[2:] - p).T), kind="stable") + 2
                lo_k = 0
                step = 4 * _K_NEAREST
                while lo_k < len(order):
                    cand = order[lo_k : lo_k + step]
                    ok = _segments_clear(np.repeat(p[None], len(cand), 0), nodes[cand], cons, tol)
                    got = np.concatenate([got, cand[ok]])[:_K_NEAREST]
                    if got.size:
                        break
                    lo_k += step
                    step *= 4
            if got.size:
                e = np.column_stack([np.full(got.size, k), got])
                cl = np.hypot(*(nodes[got] - p).T)
                if not avoid:
                    cl = cl + pen * _zone_lengths(
                        np.repeat(p[None], got.size, 0), nodes[got], soft_g, c, c / 50.0
                    )
                edges.append(e)
                costs.append(cl)
            linked.append(got.size > 0)
        direct = _segments_clear(s[None], g[None], cons, tol)[0]
        if direct:
            edges.append(np.array([[0, 1]]))
            dl = np.array([math.hypot(*(g - s))])
            if not avoid:
                dl = dl + pen * _zone_lengths(s[None], g[None], soft_g, c, c / 50.0)
            costs.append(dl)
        edges_a = np.vstack(edges).astype(np.int64)
        costs_a = np.concatenate(costs)
        found = _astar(len(nodes), edges_a, costs_a, nodes, 0, 1)
        if found is not None:
            result = (avoid, nodes, edges_a, costs_a, found, cons)
            break
        if not direct and not linked[0]:
            why = f"{start_label} {_fmt(s)} cannot reach the roadmap"
        elif not direct and not linked[1]:
            why = f"{goal_label} {_fmt(g)} cannot be reached from the roadmap"
        else:
            why = f"{start_label} and {goal_label} are separated by the hard obstacles"
    if result is None:
        raise PlanningError(
            f"planner: no route from {start_label} {_fmt(s)} to {goal_label} {_fmt(g)} keeping "
            f"{c:g} ft from the hard obstacles: {why}"
        )
    avoid, nodes, edges_a, costs_a, (gpath, gval), _ = result
    gpath_a = np.asarray(gpath, dtype=np.int64)
    # The A* polyline, with points every ~clearance along its edges, so shortcuts can
    # leave and join it anywhere, not only at graph nodes.
    nodes_pp = nodes[gpath_a]
    if len(nodes_pp) > _MAX_DP_NODES:
        # A long node chain: thin it greedily first (farthest node reachable by a
        # segment that keeps the clearance and, when crossing soft areas, costs less).
        keep_i = [0]
        i = 0
        gp = gval[gpath_a]
        m = len(nodes_pp)
        while i < m - 1:
            js = np.arange(m - 1, i + 1, -1)
            j = i + 1
            if js.size:
                a = np.repeat(nodes_pp[i][None], js.size, 0)
                ok = _segments_clear(a, nodes_pp[js], result[5], tol)
                if not avoid and ok.any():
                    q = np.flatnonzero(ok)
                    sl = np.hypot(*(nodes_pp[js[q]] - nodes_pp[i]).T)
                    sl = sl + pen * _zone_lengths(a[q], nodes_pp[js[q]], soft_g, c, c / 50.0)
                    ok[q] = sl <= gp[js[q]] - gp[i] + 1e-9 * (1.0 + gp[-1])
                hit = np.flatnonzero(ok)
                if hit.size:
                    j = int(js[hit[0]])
            keep_i.append(j)
            i = j
        nodes_pp = nodes_pp[keep_i]
    step_pp = max(c, float(np.hypot(*np.diff(nodes_pp, axis=0).T).sum()) / 300.0)
    dense_pp = [nodes_pp[:1]]
    for a, b in zip(nodes_pp[:-1], nodes_pp[1:], strict=True):
        k = max(1, math.ceil(math.hypot(*(b - a)) / step_pp))
        dense_pp.append(a + (np.arange(1, k + 1) / k)[:, None] * (b - a))
    pp = np.vstack(dense_pp)
    piece = np.hypot(*np.diff(pp, axis=0).T)
    if not avoid:
        piece = piece + pen * _zone_lengths(pp[:-1], pp[1:], soft_g, c, c / 50.0)
    prefix = np.concatenate([[0.0], np.cumsum(piece)])

    # --- shortcut, round, verify
    h_chk = min(path_spacing, c / 20.0)
    fr = ROUNDED_CLEARANCE_FACTOR
    chk_h = _Clearance(
        hard_g, fr * c + h_chk / 2, [(s, ds - h_chk, zone), (g, dg - h_chk, zone)], tol
    )
    chk_s = _Clearance(
        soft_g, fr * c + h_chk / 2, [(s, ss - h_chk, zone), (g, sg - h_chk, zone)], tol
    )
    checks = [chk_h, chk_s] if avoid else [chk_h]

    def shortcut(f: float) -> np.ndarray:
        # Best subsequence of the dense A* polyline: a shortest path over the segments
        # between its points that keep the clearance (f x clearance; consecutive points
        # are always allowed). One hop costs an extra 1e-6 ft, so that ties prefer
        # fewer waypoints.
        hc, sc = clearances(f)
        cs = [hc, sc] if avoid else [hc]
        n = len(pp)
        ii, jj = np.triu_indices(n, 2)
        ok = _segments_clear(pp[ii], pp[jj], cs, tol)
        ii, jj = ii[ok], jj[ok]
        w = np.hypot(*(pp[jj] - pp[ii]).T)
        if not avoid:
            w = w + pen * _zone_lengths(pp[ii], pp[jj], soft_g, c, c / 50.0)
        ii = np.concatenate([np.arange(n - 1), ii])
        jj = np.concatenate([np.arange(1, n), jj])
        w = np.concatenate([np.diff(prefix), w]) + 1e-6
        order = np.lexsort((ii, jj))
        ii, jj, w = ii[order].tolist(), jj[order].tolist(), w[order].tolist()
        best = [math.inf] * n
        back = [-1] * n
        best[0] = 0.0
        for a, b, x in zip(ii, jj, w, strict=True):
            v = best[a] + x
            if v < best[b]:
                best[b] = v
                back[b] = a
        seq = [n - 1]
        while seq[-1] != 0:
            seq.append(back[seq[-1]])
        return _dedupe(pp[seq[::-1]], 1e-9 * (1.0 + float(np.abs(bb).max())))

    def failing(w: np.ndarray) -> np.ndarray:
        q = round_path(w, r, h_chk)
        out = np.zeros(len(q), dtype=bool)
        for cc in checks:
            if cc.shapes:
                out |= cc.margin(_distances(cc.shapes, q), q, h_chk / 2) < 0.0
        return q[out]

    eps_w = 1e-6 * c

    def tighten(w: np.ndarray, bad: np.ndarray) -> np.ndarray:
        # Halve the arcs of the corners next to failing samples (points inserted on
        # both legs at the current tangent length) until the rounded path passes; in
        # the limit it is the polyline, which keeps the full clearance.
        for _ in range(_MAX_TIGHTEN):
            if not bad.size:
                return w
            t, _ = _corners(w, r)
            corners = np.flatnonzero(t > 0)
            if not corners.size:
                break
            dist = np.hypot(*(w[corners][:, None, :] - bad[None, :, :]).transpose(2, 0, 1))
            hit = corners[(dist <= t[corners][:, None] + 2 * h_chk).any(axis=1)]
            if not hit.size:
                hit = corners[[int(np.argmin(dist.min(axis=1)))]]
            hs = set(hit.tolist())
            new = [w[0]]
            for k in range(1, len(w)):
                if k in hs:
                    u = (w[k - 1] - w[k]) / math.hypot(*(w[k - 1] - w[k]))
                    new.append(w[k] + t[k] * u)
                new.append(w[k])
                if k in hs:
                    u = (w[k + 1] - w[k]) / math.hypot(*(w[k + 1] - w[k]))
                    new.append(w[k] + t[k] * u)
            w = _dedupe(np.asarray(new), eps_w)
            bad = failing(w)
        if bad.size:
            raise PlanningError(  # pragma: no cover - the polyline itself passes
                f"planner: could not round the corners of the route from {start_label} "
                f"{_fmt(s)} to {goal_label} {_fmt(g)} within {fr:g} x clearance"
            )
        return w

    def score(w: np.ndarray) -> tuple[float, float]:
        # Prefer the largest smallest arc radius (capped at turn_radius), then length.
        rmin = min(float(_corners(w, r)[1].min()), r)
        return (-round(rmin / r, 6), float(np.hypot(*np.diff(w, axis=0).T).sum()))

    wp = _simplify(shortcut(1.0), eps_w)
    bad = failing(wp)
    if bad.size:
        cands = [tighten(wp, bad)]
        for f in _ESCALATION[1:]:
            w2 = _simplify(shortcut(f), eps_w)
            if not failing(w2).size:
                cands.append(w2)
        wp = min(cands, key=score)

    # --- outputs
    path = np.asarray(round_path(wp, r, path_spacing), dtype=float)
    dense = np.asarray(round_path(wp, r, h_chk), dtype=float)
    seg = np.hypot(*np.diff(dense, axis=0).T)
    length = float(seg.sum())
    if soft:
        mid = 0.5 * (dense[1:] + dense[:-1])
        inside = _distances(soft, mid).min(axis=0) <= 0.0
        danger = float(seg[inside].sum())
        min_soft = float(_distances(soft, dense).min())
    else:
        danger, min_soft = 0.0, math.inf
    min_hard = float(_distances(hard, dense).min()) if hard else math.inf
    arrays = [wp, path, nodes, edges_a, costs_a, gpath_a]
    for arr in arrays:
        arr.setflags(write=False)
    return Route(
        waypoints=wp,
        path=path,
        length=length,
        danger_length=danger,
        graph_nodes=nodes,
        graph_edges=edges_a,
        graph_costs=costs_a,
        graph_path=gpath_a,
        graph_cost=float(gval[1]),
        avoided_soft=bool(avoid),
        min_hard_distance=min_hard,
        min_soft_distance=min_soft,
    )
