"""A scenario's reference route: :func:`plan` (cached), for ``sw.plan_path`` and for
replanning in flight from the swarm's current position.

The clearances of ``[planner]`` count from the swarm's edge: the SGC's path keeps them
plus the swarm's half-width, :func:`swarm_half_width`, the largest distance of a UAV from
the centre in the swarm's equilibrium (found by :func:`swarmsmc.aggregate` from a fixed,
seed-independent layout, so that seeds share one route).

Plans are cached on everything that decides the route (start, goal, bounds, the
planner's keys, the half-width and each known obstacle's geometry and name), so a sweep
over seeds plans once per distinct route. Routes are immutable, so sharing one is safe.
"""

from __future__ import annotations

import logging
import math
import time
from collections import OrderedDict
from contextvars import ContextVar
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._core import ScenarioError, SimulationError, aggregate, round_path
from .inputs import PlanningError
from .route import Route, clear_roadmaps, plan_route, shape_key

__all__ = ["RoutePlan", "clear_cache", "equilibrium_half_width", "plan", "swarm_half_width"]

log = logging.getLogger("swarmsmc.planning")

_CACHE: OrderedDict[tuple, Route] = OrderedDict()
_CACHE_SIZE = 64
_WIDTH: dict[tuple, float] = {}
#: Swarms larger than this get the hexagonal-packing estimate of their half-width.
_AGGREGATE_MAX = 64


@dataclass(frozen=True, eq=False)
class RoutePlan:
    """A scenario's reference route.

    Attributes
    ----------
    waypoints : numpy.ndarray
        (K, 2) corners, start first, goal last.
    path : numpy.ndarray
        (M, 2) samples of the rounded path (``planner.turn_radius``).
    meta : dict
        ``source`` ("planned", "given" or "straight"), ``cached``, ``plan_ms`` (this
        call), and for planned routes the :attr:`Route.meta` entries: ``clearance`` and
        ``danger_clearance`` kept from the swarm's edge, ``half_width``, ``distances``
        per shape, ``warnings``.
    route : Route or None
        The planner's result (graph, passages), when it planned.
    """

    waypoints: np.ndarray
    path: np.ndarray
    meta: dict = field(default_factory=dict)
    route: Route | None = None


def clear_cache() -> None:
    """Forgets every cached plan (and roadmap, and half-width)."""
    _CACHE.clear()
    clear_roadmaps()
    _WIDTH.clear()


def swarm_half_width(sc: Any) -> float:
    """Half the swarm's width, ft: the largest UAV distance from the centre at
    equilibrium, or from the slots' centre (the SGC they settle round) when
    swarm.formation_slots place the UAVs wider than that."""
    try:
        hw = equilibrium_half_width(sc.potential(), sc.count)
    except ScenarioError as e:
        raise ScenarioError(f"{sc.source}: {e}") from None
    slots = sc["swarm.formation_slots"]
    if slots is not None and len(slots) > 1:
        s = np.asarray(slots, dtype=float)
        hw = max(hw, float(np.hypot(*(s - s.mean(axis=0)).T).max()))
    return hw


def equilibrium_half_width(pot: Any, n: int) -> float:
    """Half the width of `n` UAVs at equilibrium under potential `pot`, ft (rounded up)."""
    m = pot.c2_matrix
    key = (n, repr(pot), None if m is None else np.asarray(m).tobytes())
    if key in _WIDTH:
        return _WIDTH[key]
    delta = pot.equilibrium_distance or 100.0
    if n <= 1:
        hw = 0.0
    elif n > _AGGREGATE_MAX:
        # Hexagonal packing of n discs of diameter δ: area n·(√3/2)·δ² = π·R².
        hw = delta * math.sqrt(n * math.sqrt(3.0) / (2.0 * math.pi))
    else:
        k = np.arange(n)
        ang = k * math.pi * (3.0 - math.sqrt(5.0))
        rad = 0.6 * delta * np.sqrt(k + 0.5)
        x0 = np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])
        try:
            x = np.asarray(aggregate(x0, pot, dt=0.05, steps=4000), dtype=float)[-1]
        except SimulationError:
            # A potential this stiff (c1·N beyond what any step resolves) has no
            # equilibrium that a run could fly: the scenario's constants are the problem.
            raise ScenarioError(
                f"swarm.c1: the swarm's equilibrium cannot be found with c1 = {pot.c1:g} "
                f"(c1·N = {pot.c1 * n:g} 1/s attracts each UAV faster than any step "
                "resolves); use a value of the order of 0.01"
            ) from None
        hw = float(np.hypot(*(x - x.mean(axis=0)).T).max())
    _WIDTH[key] = math.ceil(hw)
    return _WIDTH[key]


def _known(obstacles: list[dict]) -> tuple[list, list, list[str], list[str]]:
    hard, soft, names, soft_names = [], [], [], []
    for i, o in enumerate(obstacles):
        if not isinstance(o, dict) or "shape" not in o:
            raise PlanningError(f"obstacles[{i}]: must be a dict with a 'shape', got {o!r}")
        # Pop-ups are unknown to the planner; a moving obstacle's place now says nothing
        # about where it will be (the potential handles both).
        if o.get("popup") or o.get("moving"):
            continue
        label = o.get("label") or f"obstacle[{i}]"
        hard.append(o["shape"])
        names.append(label)
        if o.get("danger") is not None:
            soft.append(o["danger"])
            soft_names.append(f"{label} danger area")
    return hard, soft, names, soft_names


def _ends(sc: Any, start: Any, goal: Any) -> tuple[np.ndarray, np.ndarray]:
    m = sc["mission"]
    if (start is None or goal is None) and (m is None or m["start"] is None or m["goal"] is None):
        raise ScenarioError(f"{sc.source}: mission: planning needs mission.start and mission.goal")
    s = m["start"] if start is None else start
    g = m["goal"] if goal is None else goal
    return np.asarray(s, dtype=float), np.asarray(g, dtype=float)


def plan(
    sc: Any,
    start: Any = None,
    goal: Any = None,
    obstacles: Any = None,
    half_width: float | None = None,
) -> RoutePlan:
    """The reference route of scenario ``sc``, from ``start`` to ``goal`` (default: the
    mission's) around ``obstacles`` (default: ``sc.obstacles()``; same dicts; pop-ups are
    skipped). Given ``mission.waypoints`` are flown as they are when start, goal and
    obstacles are all defaults. The clearances count from the swarm's edge,
    ``half_width`` from the path (default: :func:`swarm_half_width`, the equilibrium of
    the scenario's swarm; a replan in flight passes the swarm's as it is then). Errors
    are :class:`PlanningError` naming the file."""
    t0 = time.perf_counter()
    s, g = _ends(sc, start, goal)
    pl = sc["planner"]
    r = pl["turn_radius"]
    m = sc["mission"]
    defaults = start is None and goal is None and obstacles is None
    if defaults and m["waypoints"]:
        wp = np.vstack([s, np.asarray(m["waypoints"], float), g])
        meta = {"source": "given", "cached": False}
        return RoutePlan(wp, np.asarray(round_path(wp, r), dtype=float), _timed(meta, t0))
    hard, soft, names, soft_names = _known(sc.obstacles() if obstacles is None else obstacles)
    if not hard and not soft:
        wp = np.vstack([s, g])
        meta = {"source": "straight", "cached": False}
        return RoutePlan(wp, np.asarray(round_path(wp, r), dtype=float), _timed(meta, t0))
    labels = (
        "mission.start" if start is None else "start",
        "mission.goal" if goal is None else "goal",
    )
    route, cached = _planned(sc, s, g, hard, soft, names, soft_names, labels, half_width)
    meta = dict(route.meta, source="planned", cached=cached, compute_ms=route.meta["plan_ms"])
    return RoutePlan(route.waypoints, route.path, _timed(meta, t0), route)


def _bounds_with(b: np.ndarray, *pts: np.ndarray) -> np.ndarray:
    """The world bounds, grown only where a point of `pts` lies outside them (a goal
    relocated in flight may): that side then reaches 2000 ft beyond the point. A start
    and goal inside the box leave it as it is, so a route never leaves a given world."""
    p = np.vstack(pts)
    lo, hi = p.min(0), p.max(0)
    return np.array(
        [np.where(lo < b[0], lo - 2000.0, b[0]), np.where(hi > b[1], hi + 2000.0, b[1])]
    )


def _timed(meta: dict, t0: float) -> dict:
    meta["plan_ms"] = 1e3 * (time.perf_counter() - t0)
    return meta


def _planned(sc, s, g, hard, soft, names, soft_names, labels, hw) -> tuple[Route, bool]:
    pl = sc["planner"]
    hw = swarm_half_width(sc) if hw is None else float(hw)
    dc = pl.get("danger_clearance")
    kw = dict(
        bounds=_bounds_with(sc.bounds(), s, g),
        clearance=pl["clearance"],
        danger_clearance=pl["clearance"] if dc is None else dc,
        turn_radius=pl["turn_radius"],
        half_width=hw,
        names=names,
        soft_names=soft_names,
        start_label=labels[0],
        goal_label=labels[1],
    )
    key = (
        s.tobytes(), g.tobytes(), np.asarray(kw["bounds"]).tobytes(), kw["clearance"],
        kw["danger_clearance"], kw["turn_radius"], hw, tuple(names), tuple(soft_names), labels,
        tuple(shape_key(x) for x in hard), tuple(shape_key(x) for x in soft),
    )  # fmt: skip
    if key in _CACHE:
        _CACHE.move_to_end(key)
        route = _CACHE[key]
        # Said once already; a sweep still counts this run as meeting it.
        _tell(sc, route, fresh=False)
        return route, True
    try:
        route = plan_route(s, g, hard, soft, **kw)
    except PlanningError as e:
        raise PlanningError(f"{sc.source}: {e}") from None
    _tell(sc, route, fresh=True)
    _CACHE[key] = route
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return route, False


#: While a sweep runs a task, the list its narrow passages go to, as (passage, clearance
#: kept, message), instead of the log: the sweep warns of each passage once
#: (sweep/_task.py); None otherwise.
PASSAGES: ContextVar[list | None] = ContextVar("swarmsmc_passages", default=None)


def _tell(sc, route, fresh: bool) -> None:
    """The route's narrow-passage warnings: into a sweep's list when one collects them
    (cached routes too, so that it counts every run), else logged for a fresh route."""
    from .route import passage_key

    sink = PASSAGES.get()
    for w, p in zip(route.meta["warnings"], route.passages, strict=True):
        if sink is not None:
            sink.append((passage_key(p), p["kept"], f"{sc.source}: {w}"))
        elif fresh:
            log.warning("%s: %s", sc.source, w)
