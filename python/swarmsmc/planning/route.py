"""The planner: roadmap, search, shortcuts and rounded corners, put together.

1. :mod:`.roadmap`: a Voronoi diagram of points on the obstacles' boundaries (hard
   obstacles and danger areas) and on the world's bounds; its finite edges inside the
   bounds that do not touch a hard obstacle are the graph.
2. :mod:`.clearance`: every edge's distance to every shape (Rust, parry). The SGC's path
   must keep ``clearance + half_width`` from hard obstacles and ``danger_clearance +
   half_width`` from danger areas, so that the swarm's edge keeps the clearances. An edge
   that keeps less (a narrow passage) is allowed at a cost (``narrow_penalty`` per ft
   near a hard obstacle, ``danger_penalty`` per ft near a danger area); danger areas are
   entered only when no route avoids them.
3. :mod:`.search`: A* from the start to the goal, joined to the nearest graph nodes.
4. :mod:`.smoothing`: shortcuts that never come closer than the part of the route they
   replace, and rounded corners certified to keep the same requirement.

A start (goal) closer than the clearance to a shape relaxes the requirement of the legs
leaving it to its own distance; inside a hard obstacle it is a :class:`PlanningError`.
Every point of the rounded path keeps the full clearance from every shape except where
the route itself could not (narrow passages, such a start or goal): those are listed in
:attr:`Route.passages`, with the clearance actually kept, and in ``meta["warnings"]``.
"""

from __future__ import annotations

import functools
import math
import time
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.sparse import coo_matrix

from .._core import Circle, Ellipse, Polygon, round_path
from . import roadmap
from .clearance import Field
from .inputs import PlanningError, fmt, number, point
from .inputs import bounds as check_bounds
from .search import astar
from .smoothing import certify, corners, shortcut, simplify, tighten

__all__ = ["Route", "plan_route", "route_graph"]

_K_NEAREST = 8
_MAX_DP_POINTS = 90
_ESCALATION = (1.0, 1.25)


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
        Length of the rounded path inside danger areas, ft (sampled).
    graph_nodes, graph_edges, graph_costs : numpy.ndarray
        The graph A* ran on: (N, 2) nodes (0 the start, 1 the goal), (E, 2) undirected
        edges, (E,) costs (length times the narrow/danger factors).
    graph_path : numpy.ndarray
        Node indices of the A* result, before shortcuts.
    graph_cost : float
        Cost of :attr:`graph_path`, the A* optimum.
    avoided_soft : bool
        True when the route stays out of every danger area.
    min_hard_distance, min_soft_distance : float
        Certified lower bounds of the rounded path's distance (the SGC's) to the hard
        obstacles and to the danger areas, ft (inf if none).
    passages : tuple of dict
        Where the route keeps less than asked: ``names`` (the shapes), ``at`` (a point),
        ``kept`` (the swarm's edge's clearance, ft), ``wanted``, ``danger`` (bool).
    meta : dict
        ``clearance`` and ``danger_clearance`` actually kept from the swarm's edge, the
        per-shape ``distances`` (SGC), ``half_width``, ``warnings``, ``plan_ms``.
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
    passages: tuple = ()
    meta: dict = field(default_factory=dict)


def route_graph(route: Route) -> Any:
    """The route's search graph as a symmetric sparse matrix of edge costs (CSR, N×N)."""
    e, c, n = route.graph_edges, route.graph_costs, len(route.graph_nodes)
    rows = np.concatenate([e[:, 0], e[:, 1]])
    cols = np.concatenate([e[:, 1], e[:, 0]])
    return coo_matrix((np.concatenate([c, c]), (rows, cols)), shape=(n, n)).tocsr()


@dataclass
class _Problem:
    """The checked inputs of one planning call."""

    s: np.ndarray
    g: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    field: Field
    ds: np.ndarray
    dg: np.ndarray
    r: float
    half_width: float
    penalties: tuple[float, float]
    path_spacing: float
    sample_spacing: float | None
    labels: tuple[str, str]

    @property
    def need_eff(self) -> np.ndarray:
        """Below this nothing is penalised: the full requirement, or less next to a
        start or goal that is closer."""
        return np.minimum(self.field.need, np.minimum(self.ds, self.dg))

    def cost(self, d: np.ndarray, length: np.ndarray) -> np.ndarray:
        """Length times ``1 + narrow_penalty`` (closer than required to a hard obstacle)
        ``+ danger_penalty`` (closer than required to a danger area)."""
        nh, ns, _ = self.field.penalty_class(d, self.need_eff)
        return length * (1.0 + self.penalties[0] * nh + self.penalties[1] * ns)


def _check(start, goal, hard, soft, kw) -> _Problem:
    s = point(start, kw["start_label"])
    g = point(goal, kw["goal_label"])
    c = number("planner.clearance", kw["clearance"], positive=False)
    dc = c if kw["danger_clearance"] is None else kw["danger_clearance"]
    dc = number("planner.danger_clearance", dc, positive=False)
    hw = number("half_width", kw["half_width"], positive=False)
    r = number("planner.turn_radius", kw["turn_radius"])
    ps = number("path_spacing", kw["path_spacing"])
    pen = tuple(number(k, kw[k], positive=False) for k in ("narrow_penalty", "danger_penalty"))
    ss = kw["sample_spacing"]
    ss = None if ss is None else number("sample_spacing", ss)
    bb = check_bounds(kw["bounds"])
    lo, hi = bb
    hard, soft = list(hard), list(soft)
    for k, sh in enumerate(hard + soft):
        if not hasattr(sh, "distance"):
            kind = "hard" if k < len(hard) else "soft"
            raise PlanningError(f"{kind} obstacle: expected a shape with .distance, got {sh!r}")
    names = kw["names"] or [f"obstacle[{i}]" for i in range(len(hard))]
    soft_names = kw["soft_names"] or [f"danger area[{i}]" for i in range(len(soft))]
    if len(names) != len(hard) or len(soft_names) != len(soft):
        raise PlanningError(
            f"names: need one per hard obstacle ({len(hard)}) and soft_names one per danger "
            f"area ({len(soft)}), got {len(names)} and {len(soft_names)}"
        )
    scale = max(1.0, float(np.abs(bb).max()))
    f = Field(hard, soft, names, soft_names, c + hw, dc + hw, scale)
    return _Problem(
        s,
        g,
        lo,
        hi,
        f,
        f.points(s[None])[0],
        f.points(g[None])[0],
        r,
        hw,
        pen,
        ps,
        ss,
        (kw["start_label"], kw["goal_label"]),
    )


def _check_ends(pb: _Problem) -> None:
    f = pb.field
    for p, label, d in ((pb.s, pb.labels[0], pb.ds), (pb.g, pb.labels[1], pb.dg)):
        if np.any(p < pb.lo) or np.any(p > pb.hi):
            raise PlanningError(
                f"{label}: {fmt(p)} is outside world.bounds {fmt(pb.lo)}-{fmt(pb.hi)}"
            )
        inside = np.flatnonzero((d <= f.abs_tol) & f.hard)
        if inside.size:
            which = ", ".join(f.names[i] for i in inside)
            raise PlanningError(f"{label}: {fmt(p)} is inside {which}")
    if math.hypot(*(pb.g - pb.s)) <= f.abs_tol:
        raise PlanningError(f"{pb.labels[1]}: {fmt(pb.g)} coincides with {pb.labels[0]}")


#: Roadmaps by obstacle geometry, bounds and requirement: a replan in flight (new start
#: or goal, same obstacles) reuses the Voronoi diagram and its edges' distances.
_ROADMAPS: OrderedDict[tuple, tuple] = OrderedDict()
_ROADMAPS_SIZE = 8


def shape_key(s: Any) -> tuple:
    """What decides a shape's geometry, hashable."""
    if isinstance(s, Circle):
        return ("circle", s.center, s.radius)
    if isinstance(s, Polygon):
        return ("polygon", np.asarray(s.vertices, dtype=float).tobytes())
    if isinstance(s, Ellipse):
        return ("ellipse", s.center, s.semi_axes, s.angle)
    return ("other", id(s))


def _roadmap(pb: _Problem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Graph vertices, the kept edges, their owners and their (E, n) distances (cached)."""
    f = pb.field
    key = (
        tuple(shape_key(x) for x in f.shapes),
        f.n_hard,
        pb.lo.tobytes(),
        pb.hi.tobytes(),
        f.need.tobytes(),
        pb.sample_spacing,
    )
    if key in _ROADMAPS:
        _ROADMAPS.move_to_end(key)
        return _ROADMAPS[key]
    perim = sum(roadmap.perimeter(sh) for sh in f.shapes)
    need = float(f.need.min()) if len(f) else 1.0
    spacing = pb.sample_spacing or max(need / 2.0, perim / 700.0, 1e-6 * float(pb.hi[0] - pb.lo[0]))
    if perim / spacing > 200_000:
        raise PlanningError(f"sample_spacing: {spacing:g} ft is too fine for the obstacles")
    xy, owner = roadmap.sites(f.shapes, pb.lo, pb.hi, spacing)
    verts, rv, own = roadmap.voronoi_edges(xy, owner, pb.lo, pb.hi)
    d = f.segments(verts[rv[:, 0]], verts[rv[:, 1]])
    keep = ~f.blocked(d)
    out = (verts, rv[keep], own[keep], d[keep])
    for a in out:
        a.setflags(write=False)
    _ROADMAPS[key] = out
    while len(_ROADMAPS) > _ROADMAPS_SIZE:
        _ROADMAPS.popitem(last=False)
    return out


def clear_roadmaps() -> None:
    """Forgets the cached roadmaps."""
    _ROADMAPS.clear()


def _links(pb: _Problem, nodes: np.ndarray, k: int, ok_soft: bool) -> tuple[np.ndarray, np.ndarray]:
    """Edges from end ``k`` (0 start, 1 goal) to its nearest reachable nodes, and their
    distances; a node is reachable when the segment touches no hard obstacle (and, unless
    ``ok_soft``, enters no danger area the end is not in)."""
    f, p = pb.field, nodes[k]
    d_end = pb.ds if k == 0 else pb.dg
    order = np.argsort(np.hypot(*(nodes[2:] - p).T), kind="stable") + 2
    got, dd = np.zeros(0, dtype=np.int64), np.zeros((0, len(f)))
    lo_k, step = 0, 4 * _K_NEAREST
    while lo_k < len(order) and got.size < _K_NEAREST:
        cand = order[lo_k : lo_k + step]
        d = f.segments(np.repeat(p[None], len(cand), 0), nodes[cand])
        ok = ~f.blocked(d)
        if not ok_soft:
            ok &= ~np.any((d <= 0.0) & ~f.hard & (d_end > 0.0), axis=1)
        got, dd = np.concatenate([got, cand[ok]]), np.vstack([dd, d[ok]])
        lo_k += step
        step *= 4
    got, dd = got[:_K_NEAREST], dd[:_K_NEAREST]
    return np.column_stack([np.full(got.size, k), got]), dd


def _search(pb: _Problem, verts, rv, d_edges) -> dict[str, Any]:
    """A* over the roadmap; danger areas are entered only if no route avoids them."""
    f = pb.field
    enters = np.any((d_edges <= 0.0) & ~f.hard, axis=1)
    why = ""
    for avoid in (True, False) if (~f.hard).any() else (True,):
        sel = ~enters if avoid else np.ones(len(rv), dtype=bool)
        vid = np.unique(rv[sel])
        nodes = np.vstack([pb.s, pb.g, verts[vid]])
        local = np.full(len(verts), -1)
        local[vid] = np.arange(2, 2 + len(vid))
        edges, dist = [local[rv[sel]]], [d_edges[sel]]
        linked = []
        for k in (0, 1):
            e, d = _links(pb, nodes, k, not avoid) if len(vid) else (np.zeros((0, 2), int), None)
            if len(e):
                edges.append(e)
                dist.append(d)
            linked.append(len(e) > 0)
        d_sg = f.segments(pb.s[None], pb.g[None])
        direct = not f.blocked(d_sg)[0]
        if direct and avoid:
            direct = not np.any((d_sg[0] <= 0.0) & ~f.hard & (pb.ds > 0.0) & (pb.dg > 0.0))
        if direct:
            edges.append(np.array([[0, 1]]))
            dist.append(d_sg)
        ea = np.vstack(edges).astype(np.int64)
        da = np.vstack(dist)
        costs = pb.cost(da, np.hypot(*(nodes[ea[:, 1]] - nodes[ea[:, 0]]).T))
        found = astar(len(nodes), ea, costs, nodes, 0, 1)
        if found is not None:
            return dict(avoid=avoid, nodes=nodes, edges=ea, costs=costs, dist=da, found=found)
        s_l, g_l = pb.labels
        if not direct and not linked[0]:
            why = f"{s_l} {fmt(pb.s)} cannot reach the roadmap"
        elif not direct and not linked[1]:
            why = f"{g_l} {fmt(pb.g)} cannot be reached from the roadmap"
        else:
            why = f"{s_l} and {g_l} are separated by the hard obstacles"
    raise PlanningError(
        f"planner: no route from {pb.labels[0]} {fmt(pb.s)} to {pb.labels[1]} {fmt(pb.g)} "
        f"that stays outside the hard obstacles: {why}"
    )


def _path_edges(res: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The A* node chain and the (K-1, n) distances of its edges."""
    gp = res["found"][0]
    lookup = {}
    for m, (a, b) in enumerate(res["edges"].tolist()):
        lookup[(a, b)] = lookup[(b, a)] = m
    idx = [lookup[(a, b)] for a, b in zip(gp[:-1], gp[1:], strict=True)]
    return res["nodes"][gp], res["dist"][idx]


def _thin(pb: _Problem, nodes: np.ndarray, req: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A long chain thinned greedily: from each kept node, the farthest node (within 256)
    whose chord keeps the smallest requirement of the edges it replaces."""
    f = pb.field
    keep, out_req = [0], []
    i, m = 0, len(nodes)
    while i < m - 1:
        js = np.arange(i + 2, min(m, i + 257))
        j = i + 1
        if js.size:
            need = np.minimum.accumulate(req[i:], axis=0)[js - i - 1]
            d = f.segments(np.repeat(nodes[i][None], js.size, 0), nodes[js])
            ok = np.flatnonzero(f.keeps(d, need) & ~f.blocked(d))
            if ok.size:
                j = int(js[ok[-1]])
        out_req.append(req[i:j].min(axis=0))
        keep.append(j)
        i = j
    return nodes[keep], np.asarray(out_req)


def _densify(chain: np.ndarray, req: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    pts, preq = [chain[:1]], []
    for a, b, q in zip(chain[:-1], chain[1:], req, strict=True):
        k = max(1, math.ceil(math.hypot(*(b - a)) / step))
        pts.append(a + (np.arange(1, k + 1) / k)[:, None] * (b - a))
        preq += [q] * k
    return np.vstack(pts), np.asarray(preq)


def _smooth(pb: _Problem, nodes: np.ndarray, d_path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shortcuts and certified round corners: the waypoints and their legs' requirements."""
    f = pb.field
    need = f.need
    req = np.minimum(d_path, need)
    if len(nodes) > _MAX_DP_POINTS:
        nodes, req = _thin(pb, nodes, req)
    total = float(np.hypot(*np.diff(nodes, axis=0).T).sum())
    step = max(float(need.min()) if len(f) else 0.0, total / _MAX_DP_POINTS, 1e-9)
    pp, preq = _densify(nodes, req, step)
    pd = f.segments(pp[:-1], pp[1:])
    pairs = np.triu_indices(len(pp), 2)
    dpairs = f.segments(pp[pairs[0]], pp[pairs[1]], 1.5 * need)
    h = _chord(pb, total)
    eps = f.abs_tol  # collinear to round-off: dropping such a point moves the path by that

    check = functools.partial(_bad_corners, r=pb.r, field=f, h=h, cutoff=need)
    cands = []
    for fac in _ESCALATION:
        full = preq >= need * (1.0 - 2e-7)
        idx, lr = shortcut(pp, np.where(full, fac * need, preq), pd, dpairs, pairs, f, pb.cost)
        w, lr = simplify(pp[idx], np.minimum(lr, need), eps)
        bad = check(w, lr)
        if not bad:
            return w, lr
        # Escalating helps only corners between two legs that keep the full requirement.
        full_legs = np.all(lr >= need * (1.0 - 2e-7), axis=1)
        helps = any(full_legs[k - 1] and full_legs[k] for k in bad)
        w, lr, bad = tighten(w, lr, bad, pb.r, f, h, check)
        if not bad:
            cands.append((w, lr))
        if not helps:
            break
    if not cands:  # pragma: no cover - the polyline itself passes
        raise PlanningError(
            f"planner: could not round the corners of the route from {pb.labels[0]} "
            f"{fmt(pb.s)} to {pb.labels[1]} {fmt(pb.g)} within the clearance"
        )
    return min(cands, key=functools.partial(_score, r=pb.r))


def _chord(pb: _Problem, total: float) -> float:
    """Chord length of the arcs' certification: 10 ft (or path_spacing), at least 1e-5 of
    the route's length so that a huge route stays a bounded amount of work."""
    return max(min(pb.path_spacing, 10.0), total / 1e5)


def _bad_corners(w: np.ndarray, lr: np.ndarray, *, r, field, h, cutoff) -> list[int]:
    return certify(w, lr, r, field, h, cutoff)[0]


def _score(c: tuple[np.ndarray, np.ndarray], r: float) -> tuple[float, float]:
    """Prefer the largest smallest arc radius (capped at ``r``), then the shorter."""
    rmin = min(float(corners(c[0], r)[1].min()), r)
    return (-round(rmin / r, 6), float(np.hypot(*np.diff(c[0], axis=0).T).sum()))


def _passages(pb: _Problem, w: np.ndarray, lr: np.ndarray, low: np.ndarray) -> list[dict]:
    """Runs of legs that keep less than the full requirement, with the shapes involved."""
    f = pb.field
    short = lr < f.need * (1.0 - 2e-7) - f.abs_tol
    out: list[dict] = []
    leg = 0
    while leg < len(lr):
        if not short[leg].any():
            leg += 1
            continue
        end = leg
        while end + 1 < len(lr) and short[end + 1].any():
            end += 1
        ks = np.flatnonzero(short[leg : end + 1].any(axis=0))
        for danger in (False, True):
            kk = ks[~f.hard[ks]] if danger else ks[f.hard[ks]]
            if not kk.size:
                continue
            worst = kk[np.argmin(low[kk])]
            near = [pb.labels[0]] if leg == 0 and pb.ds[kk].min() < f.need[kk].max() else []
            if end == len(lr) - 1 and pb.dg[kk].min() < f.need[kk].max():
                near.append(pb.labels[1])
            mid = _narrowest(f, w[leg : end + 2], kk)
            out.append(
                {
                    "names": [f.names[k] for k in kk],
                    "ends": near,
                    "at": [float(mid[0]), float(mid[1])],
                    "kept": float(low[kk].min() - pb.half_width),
                    "path_distance": float(low[kk].min()),
                    "wanted": float(f.need[worst] - pb.half_width),
                    "danger": danger,
                }
            )
        leg = end + 1
    return out


def _narrowest(f: Field, w: np.ndarray, kk: np.ndarray) -> np.ndarray:
    """The point of the polyline ``w`` where the shapes ``kk`` are closest together (the
    smallest sum of distances to them), from 64 samples per leg."""
    t = np.arange(64)[:, None, None] / 64.0
    q = np.vstack([(w[:-1] + t * (w[1:] - w[:-1])).reshape(-1, 2), w[-1:]])
    d = f.points(q)[:, kk].sum(axis=1)
    return q[int(np.argmin(d))]


def passage_key(p: dict) -> str:
    """What names a narrow passage whatever the run: its kind, shapes and ends."""
    kind = "danger area" if p["danger"] else "passage"
    by = f" (next to {' and '.join(p['ends'])})" if p["ends"] else ""
    return f"narrow {kind} by {' and '.join(p['names'])}{by}"


def _warning(p: dict) -> str:
    kind = "danger area" if p["danger"] else "passage"
    what = " and ".join(p["names"])
    by = f" (next to {' and '.join(p['ends'])})" if p["ends"] else ""
    head = f"planner: narrow {kind} at {fmt(np.asarray(p['at']))} by {what}{by}: "
    if p["kept"] >= 0:
        return (
            head + f"the swarm's edge keeps {p['kept']:.1f} ft (its centre's path "
            f"{p['path_distance']:.1f} ft) instead of {p['wanted']:g} ft"
        )
    # A negative clearance: the swarm is wider than the room its centre's path has.
    half = p["path_distance"] - p["kept"]
    why = (
        f" ({' and '.join(p['ends'])} lies that close to it: the swarm starts or ends "
        "inside the clearance)"
        if p["ends"]
        else ""
    )
    return (
        head + f"the swarm's edge would overlap it by {-p['kept']:.1f} ft: its centre's "
        f"path passes {p['path_distance']:.1f} ft from it, less than the swarm's half-width "
        f"{half:.1f} ft{why}; it wants {p['wanted']:g} ft from the edge"
    )


def _outputs(pb: _Problem, res: dict, w: np.ndarray, lr: np.ndarray, t0: float) -> Route:
    f = pb.field
    total = float(np.hypot(*np.diff(w, axis=0).T).sum())
    h = _chord(pb, total)
    # At most ~1e6 samples in the path, whatever its length.
    path = np.asarray(round_path(w, pb.r, max(pb.path_spacing, total / 1e6)), dtype=float)
    dense = np.asarray(round_path(w, pb.r, max(h, total / 1e6)), dtype=float)
    seg = np.hypot(*np.diff(dense, axis=0).T)
    _, low = certify(w, lr, pb.r, f, h)
    soft = ~f.hard
    danger = 0.0
    if soft.any():
        mid = 0.5 * (path[1:] + path[:-1])
        inside = f.points(mid)[:, soft].min(axis=1) <= 0.0
        danger = float(np.hypot(*np.diff(path, axis=0).T)[inside].sum())
    if f.hard.any() and low[f.hard].min() <= 0.0:  # pragma: no cover - every leg is checked
        k = int(np.flatnonzero(f.hard)[np.argmin(low[f.hard])])
        raise PlanningError(
            f"planner: the route from {pb.labels[0]} {fmt(pb.s)} to {pb.labels[1]} "
            f"{fmt(pb.g)} would touch {f.names[k]}"
        )
    passages = _passages(pb, w, lr, low)
    lo_h = float(low[f.hard].min()) if f.hard.any() else math.inf
    lo_s = float(low[soft].min()) if soft.any() else math.inf
    meta = {
        "clearance": lo_h - pb.half_width,
        "danger_clearance": lo_s - pb.half_width,
        "wanted_clearance": float(f.need[f.hard][0] - pb.half_width) if f.hard.any() else None,
        "wanted_danger_clearance": float(f.need[soft][0] - pb.half_width) if soft.any() else None,
        "half_width": pb.half_width,
        "distances": {nm: float(x) for nm, x in zip(f.names, low, strict=True)},
        "warnings": [_warning(p) for p in passages],
        "plan_ms": 1e3 * (time.perf_counter() - t0),
    }
    gpath = np.asarray(res["found"][0], dtype=np.int64)
    for arr in (w, path, res["nodes"], res["edges"], res["costs"], gpath):
        arr.setflags(write=False)
    return Route(
        waypoints=w,
        path=path,
        length=float(seg.sum()),
        danger_length=danger,
        graph_nodes=res["nodes"],
        graph_edges=res["edges"],
        graph_costs=res["costs"],
        graph_path=gpath,
        graph_cost=float(res["found"][1][1]),
        avoided_soft=bool(res["avoid"]) and danger == 0.0,
        min_hard_distance=lo_h,
        min_soft_distance=lo_s,
        passages=tuple(passages),
        meta=meta,
    )


def plan_route(
    start: Any,
    goal: Any,
    hard: Sequence[Any],
    soft: Sequence[Any] = (),
    *,
    bounds: Any,
    clearance: float,
    turn_radius: float,
    danger_clearance: float | None = None,
    half_width: float = 0.0,
    sample_spacing: float | None = None,
    danger_penalty: float = 10.0,
    narrow_penalty: float = 10.0,
    path_spacing: float = 50.0,
    names: Sequence[str] | None = None,
    soft_names: Sequence[str] | None = None,
    start_label: str = "mission.start",
    goal_label: str = "mission.goal",
) -> Route:
    """Plans a reference path from ``start`` to ``goal`` around known obstacles.

    ``hard`` shapes are never entered (a route through one is a :class:`PlanningError`);
    ``soft`` ones (danger areas) are entered only when no route avoids them. The SGC's
    path keeps ``clearance + half_width`` from the hard shapes and ``danger_clearance +
    half_width`` (default ``clearance``) from the soft ones wherever the geometry allows;
    narrower passages are taken at ``narrow_penalty`` (``danger_penalty``) extra cost per
    ft and reported in :attr:`Route.passages` and ``meta["warnings"]``. Corners are
    rounded with ``turn_radius`` (tighter where the clearance needs it);
    :attr:`Route.path` samples them every ``path_spacing`` ft. ``names``/``soft_names``
    name the shapes in messages; ``start_label``/``goal_label`` the ends.
    """
    t0 = time.perf_counter()
    kw = dict(locals())
    pb = _check(start, goal, hard, soft, kw)
    _check_ends(pb)
    verts, rv, _, d_edges = _roadmap(pb)
    res = _search(pb, verts, rv, d_edges)
    nodes, d_path = _path_edges(res)
    w, lr = _smooth(pb, nodes, d_path)
    return _outputs(pb, res, w, lr, t0)
