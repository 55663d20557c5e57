"""Reference-path planning around known obstacles (Krozel & Andrisani; docs/paper.md).

A package of parts that are each testable alone:

- :mod:`.roadmap`: the Voronoi roadmap of the obstacles' boundaries;
- :mod:`.search`: A* on it;
- :mod:`.clearance`: segment and point distances to the obstacles (Rust, parry);
- :mod:`.smoothing`: shortcuts and rounded corners that keep the clearance;
- :mod:`.route`: :func:`plan_route`, the planner put together;
- :mod:`.mission`: :func:`plan`, a scenario's route (cached), for ``plan_path`` and for
  replanning in flight;
- :mod:`.altitude`: :func:`plan3`, a 3-D route: the 2-D route around what cannot be
  overflown plus a climb-limited altitude profile over the rest.
"""

from typing import Any

from .inputs import PlanningError

_LAZY = {
    "Plan3": "altitude",
    "plan3": "altitude",
    "RoutePlan": "mission",
    "clear_cache": "mission",
    "plan": "mission",
    "swarm_half_width": "mission",
    "Route": "route",
    "plan_route": "route",
    "route_graph": "route",
}


def __getattr__(name: str) -> Any:
    # The planner needs scipy; ``import swarmsmc`` (which exports PlanningError) does not.
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "Plan3",
    "PlanningError",
    "Route",
    "RoutePlan",
    "clear_cache",
    "plan",
    "plan3",
    "plan_route",
    "route_graph",
    "swarm_half_width",
]
