"""The 3-D route (docs/3d.md): the planar Voronoi route around what is too high to
overfly, the lowest climb-limited altitude profile over the rest
(:func:`swarmsmc.planning.plan3`), its vertical kinks blended over
``planner.turn_radius``, and the core's guidance dict that follows it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import _core
from ._space_shapes import _shape2, obstacles3
from .scenario import Scenario

#: A double integrator's virtual target speeds up and slows down at this fraction of
#: a_max (as in 2-D).
RAMP_FRACTION = 0.25


def _plan2d(sc: Scenario, half_width: float):
    """The 2-D planner with the scenario's settings, as :func:`plan3` calls it."""
    from .planning.route import plan_route

    pl = sc["planner"]
    dc = pl.get("danger_clearance")
    b = np.asarray(sc.bounds(), dtype=float)[:, :2]

    def plan2d(s: np.ndarray, g: np.ndarray, obs: list[dict]) -> tuple[Any, Any]:
        if not obs:
            wp = np.vstack([s, g])
            return wp, np.asarray(_core.round_path(wp, pl["turn_radius"]), dtype=float)
        hard = [_shape2(o) for o in obs]
        soft = [_core.Circle(o["center"][:2], o["danger_radius"]) for o in obs if _soft(o)]
        route = plan_route(
            s,
            g,
            hard,
            soft,
            bounds=b,
            clearance=pl["clearance"],
            danger_clearance=pl["clearance"] if dc is None else dc,
            turn_radius=pl["turn_radius"],
            half_width=half_width,
            names=[o["name"] for o in obs],
            soft_names=[f"{o['name']} danger area" for o in obs if _soft(o)],
            start_label="mission.start",
            goal_label="mission.goal",
        )
        return route.waypoints, route.path

    return plan2d


def _soft(o: dict[str, Any]) -> bool:
    return o["kind"] == "radar" and o.get("danger_radius") is not None


def plan3d(sc: Scenario, start: Any = None, goal: Any = None, obstacles: Any = None) -> Any:
    """The 3-D reference route of a 3-D scenario (:class:`swarmsmc.planning.Plan3`) from
    `start` to `goal` (default: the mission's) around `obstacles` (default: the
    scenario's, as :func:`obstacles3` gives them), its clearances counted from the
    swarm's edge (the planar equilibrium's half-width, an upper bound on the 3-D one)."""
    from .errors import PlanningError
    from .planning import plan3, swarm_half_width

    d = sc.resolved()
    m, pl = d["mission"], d["planner"]
    hw = swarm_half_width(sc)
    obs = [{**o, "name": o["label"]} for o in (obstacles3(sc) if obstacles is None else obstacles)]
    z_max = float(np.asarray(sc.bounds(), dtype=float)[1, 2])
    try:
        return plan3(
            m["start"] if start is None else start,
            m["goal"] if goal is None else goal,
            obs,
            pl["clearance"] + hw,
            pl["turn_radius"],
            pl["max_climb_deg"],
            z_max,
            _plan2d(sc, hw),
        )
    except PlanningError as e:
        raise PlanningError(f"{sc.source}: {e}") from None


def _given_route(sc: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``mission.waypoints`` as given: horizontal corners, and the altitude at each
    corner against the horizontal distance along the corners."""
    m = sc["mission"]
    p = np.vstack([m["start"], np.asarray(m["waypoints"], float), m["goal"]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p[:, :2], axis=0).T))])
    return p[:, :2], s, p[:, 2]


def smooth_profile(s: Any, z: Any, half_width: float) -> tuple[np.ndarray, np.ndarray]:
    """The planned altitude profile made flyable: C¹ with ``|z″| ≤ max|z′|/b`` for the
    half-width ``b``, and never below the plan (so no clearance is lost).

    A running maximum over ±b, then a running mean over ±b, on a uniform grid of at most
    b/8 (the ends held level beyond the path). The maximum lifts every point to the
    highest plan within b, so the mean of it over ±b is ≥ the plan at the centre; the
    mean of a function whose slope is at most m has a slope at most m and a slope that
    changes by at most m/b per ft. The price: a cap is flown up to m·b higher, and the
    first and last b of a climb that starts or ends at once start up to m·b high.
    """
    from scipy.ndimage import maximum_filter1d, uniform_filter1d

    s, z = np.asarray(s, dtype=float), np.asarray(z, dtype=float)
    if len(s) < 2 or s[-1] <= 0 or half_width <= 0:
        return s, z
    m = max(2, math.ceil(8 * s[-1] / half_width))
    grid = np.linspace(0.0, s[-1], m + 1)
    zg = np.interp(grid, s, z)
    # Between two grid points the plan rises at most slope·h/2 above the higher one: add
    # that, so the grid misses nothing of it.
    h = grid[1]
    slope = np.abs(np.diff(z) / np.maximum(np.diff(s), 1e-12)).max(initial=0.0)
    w = 2 * math.ceil(half_width / h) + 1
    lifted = maximum_filter1d(zg, size=w, mode="nearest") + 0.5 * slope * h
    return grid, uniform_filter1d(lifted, size=w, mode="nearest")


def _route(sc: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    """The path guidance and the route's metadata."""
    if sc["mission.waypoints"]:
        wp, s, z = _given_route(sc)
        return path_guidance(sc, wp, s, z, {"source": "given"})
    return planned_guidance(sc, plan3d(sc))


def planned_guidance(sc: Scenario, plan: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """The path guidance dict of a :class:`~swarmsmc.planning.Plan3`, and its metadata."""
    meta = {
        "source": "planned",
        "overflown": plan.overflown,
        "around": plan.around,
        "min_clearance": plan.min_clearance,
    }
    return path_guidance(sc, plan.waypoints, plan.s, plan.z, meta)


def path_guidance(
    sc: Scenario, wp: np.ndarray, s: np.ndarray, z: np.ndarray, meta: dict[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The core's path guidance for horizontal corners `wp` and the altitude `z` along
    the horizontal arc length `s` (smoothed: :func:`smooth_profile`)."""
    d = sc.resolved()
    m, pl = d["mission"], d["planner"]
    s, z = smooth_profile(s, z, 0.5 * pl["turn_radius"])
    rounded = np.asarray(_core.round_path(wp, pl["turn_radius"]), dtype=float)
    # The profile is over the planner's horizontal arc length; the core's rounded path
    # has its own (a few ft shorter at the corners): stretch to match.
    length = float(np.hypot(*np.diff(rounded, axis=0).T).sum())
    s = np.asarray(s, float) * (length / s[-1] if s[-1] > 0 else 1.0)
    guidance = {
        "kind": "path",
        "waypoints": wp,
        "turn_radius": pl["turn_radius"],
        "altitude_s": s,
        "altitude_z": np.asarray(z, float),
        # The profile is smooth on its grid: each vertex blends over its own cell.
        "blend": float(s[1] - s[0]) if len(s) > 1 else 0.0,
        "speed": m["speed"],
        "gain": m["tracking_gain"],
        "max_correction": m["max_correction"],
    }
    if d["swarm"]["model"] == "double-integrator":
        guidance["ramp"] = RAMP_FRACTION * _limits(d)["u1_max"]
        guidance["v_start"] = min(d["swarm"]["speed"], m["speed"])
    zz = np.interp(np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(rounded, axis=0).T))]), s, z)
    return guidance, {**meta, "waypoints": wp, "path": np.column_stack([rounded, zz])}


def _limits(d: dict[str, Any]) -> dict[str, float]:
    veh, g, model = d["vehicle"], d["world"]["g"], d["swarm"]["model"]
    lo, hi = veh["speed_range"]
    if model == "double-integrator":
        a = veh["accel_max_g"] * g
        # One ‖u‖ limit, no flight-path limits (the core reads neither γ bound for it).
        return {"v_min": lo, "v_max": hi, "u1_max": a, "u2_max": a, "u3_max": a,
                "gamma_min": -math.pi / 2, "gamma_max": math.pi / 2}  # fmt: skip
    gl, gh = veh["flight_path_deg"]
    return {
        "v_min": lo,
        "v_max": hi,
        "u1_max": veh["u1_max_g"] * g,
        "u2_max": veh["u2_max_g"] * g,
        "u3_max": veh["u3_max_g"] * g,
        "gamma_min": math.radians(gl),
        "gamma_max": math.radians(gh),
    }
