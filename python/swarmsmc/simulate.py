"""From a scenario to a run: the reference path (planned or given) and the core's
configuration. :mod:`swarmsmc.simulator` steps it."""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from ._inert import warn_inert_keys
from ._live import pair, triple
from ._safety import warn_idle_safety
from .physics import accel_limits
from .scenario import Scenario


def plan_path(
    sc: Scenario, start: Any = None, goal: Any = None, obstacles: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """The SGC's reference path: ``(waypoints (K,2), smoothed path (M,2))``.

    From ``start`` to ``goal`` (default: ``mission.start`` and ``mission.goal``) around
    ``obstacles`` (default: the scenario's; dicts as :meth:`Scenario.obstacles` returns,
    pop-ups skipped), so that a run can replan from where the swarm is. Given
    ``mission.waypoints`` are used as they are (start and goal added at the ends) when
    all three are defaults; otherwise the path is planned with a Voronoi roadmap and A*
    (:func:`swarmsmc.planning.plan`, cached). Corners are rounded to
    ``planner.turn_radius``. A 3-D scenario's route (docs/3d.md) is ``(waypoints (K, 2)
    of its horizontal route, path (M, 3))``, planned by :func:`swarmsmc.space.plan3d`.
    """
    for key, p in (("start", start), ("goal", goal)):
        if p is not None:  # (numpy's message about concatenating was all one got)
            (pair if sc.dimension == 2 else triple)(p, key)
    if sc.dimension == 3:  # (it read [x, y, z] points as 2-D ones and refused them)
        from ._space_route import _route, plan3d, planned_guidance

        if start is None and goal is None and obstacles is None:
            _, meta = _route(sc)
        else:
            _, meta = planned_guidance(sc, plan3d(sc, start, goal, obstacles))
        return np.asarray(meta["waypoints"], dtype=float), np.asarray(meta["path"], dtype=float)
    wp, path, _ = _plan(sc, start, goal, obstacles)
    return wp, path


#: A double integrator's virtual target speeds up and slows down at this fraction of
#: a_max (the rest is left for the swarm and obstacle terms and the disturbance).
RAMP_FRACTION = 0.25


def _plan(
    sc: Scenario, start: Any = None, goal: Any = None, obstacles: Any = None
) -> tuple[np.ndarray, np.ndarray, Any]:
    from .planning import plan

    rp = plan(sc, start, goal, obstacles)
    return rp.waypoints, rp.path, rp.route


def _guidance(
    sc: Scenario, d: dict[str, Any], x0: np.ndarray, u_max: Any
) -> tuple[dict[str, Any], Any, np.ndarray, np.ndarray]:
    """The SGC's guidance and the goal, with the planned waypoints and path (empty for
    a kinematic swarm): the path, a goal, or a constant velocity."""
    sw, m = d["swarm"], d["mission"]
    model = sw["model"]
    path = np.zeros((0, 2))
    waypoints = np.zeros((0, 2))
    if model != "kinematic":
        waypoints, path, _ = _plan(sc)
        guidance = {
            "kind": "path",
            "waypoints": waypoints,
            "turn_radius": d["planner"]["turn_radius"],
            "speed": m["speed"],
            "gain": m["tracking_gain"],
            "max_correction": m["max_correction"],
        }
        if model == "double-integrator":
            # A vehicle that can hover: the virtual target speeds up from the swarm's
            # start speed and slows to a stop at the path's end (ẋ_cmd stays
            # continuous), at a quarter of a_max.
            guidance["ramp"] = RAMP_FRACTION * u_max[0]
            guidance["v_start"] = min(sw["speed"], m["speed"])
        goal = m["goal"]
    elif m is not None and m["goal"] is not None:
        guidance = {
            "kind": "goal",
            "goal": m["goal"],
            "speed": m["speed"],
            "gain": m["tracking_gain"],
        }
        goal = m["goal"]
    else:
        v = (m["v_cmd"] if m is not None else None) or [0.0, 0.0]
        guidance = {"kind": "constant", "v": v, "origin": x0.mean(axis=0)}
        goal = None
    return guidance, goal, waypoints, path


def _heading(heading_deg: float | None, path: np.ndarray) -> float:
    """The swarm's initial heading (rad): `swarm.heading_deg`, else along the path's
    first segment, else 0."""
    if heading_deg is not None:
        return math.radians(heading_deg)
    if len(path) >= 2:
        dx, dy = path[1] - path[0]
        return math.atan2(dy, dx)
    return 0.0


def _phases(sc: Scenario, unc: dict[str, Any], n: int) -> np.ndarray:
    """The (n, 2) phases of the disturbances f1, f2: seeded draws where "random"."""
    phases = np.zeros((n, 2))
    rng = np.random.default_rng([sc.seed, 1])
    for k, f in enumerate(("f1", "f2")):
        ph = unc[f]["phase"]
        phases[:, k] = rng.uniform(0, 2 * math.pi, n) if ph == "random" else float(ph)
    return phases


def _physics_options(cfg: dict[str, Any], pot: Any, sw: dict[str, Any], m: Any) -> None:
    """Adds the physics options (issue 14) to `cfg`, only when used: a config without
    them is the paper's."""
    if pot.lattice_parameters is not None:
        cfg["lattice"] = pot.lattice_parameters  # [d, r, h, ε, a, b]
    if sw["formation_slots"] is not None:
        cfg["formation_slots"] = np.asarray(sw["formation_slots"], dtype=float)
        cfg["slot_gain"] = sw["slot_gain"]
    if m is not None and m["arrival"] == "loiter":
        cfg["arrival"] = "loiter"
        if m["loiter_radius"] is not None:  # a double integrator hovers: no radius
            cfg["loiter_radius"] = m["loiter_radius"]


def build(sc: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    """The core configuration dict and the run's metadata (path, obstacles)."""
    d = sc.resolved()
    sw, m, veh, ctl, unc = d["swarm"], d["mission"], d["vehicle"], d["controller"], d["uncertainty"]
    n = sc.count
    x0 = sc.initial_positions()
    model = sw["model"]
    u_max = accel_limits(d)
    guidance, goal, waypoints, path = _guidance(sc, d, x0, u_max)
    heading = _heading(sw["heading_deg"], path)
    phases = _phases(sc, unc, n)
    pot = sc.potential()
    obstacles = sc.obstacles()
    cfg = {
        "model": model,
        "integrator": d["sim"]["integrator"],
        "dt": d["sim"]["dt"],
        "duration": d["sim"]["duration"],
        "record_every": d["sim"]["record_every"],
        "positions": x0,
        "speeds": np.full(n, sw["speed"]),
        "headings": np.full(n, heading),
        "c1": sw["c1"],
        "c3": sw["c3"],
        "c2": pot.c2,
        "formation": np.asarray(sw["formation"]) if sw["formation"] is not None else None,
        "v_min": veh["speed_range"][0],
        "v_max": veh["speed_range"][1],
        "u1_max": u_max[0],
        "u2_max": u_max[1],
        "f_amplitude": [unc["f1"]["amplitude"], unc["f2"]["amplitude"]],
        "f_omega": [unc["f1"]["omega"], unc["f2"]["omega"]],
        "phases": phases,
        "gain": ctl["gain"],
        "switching": ctl["switching"],
        "boundary_layer": ctl["boundary_layer"],
        "epsilon": ctl["epsilon"],
        "guidance": guidance,
        "goal": goal,
        "goal_tolerance": m["goal_tolerance"] if m is not None else 500.0,
        "obstacles": [_core_obstacle(o) for o in obstacles],
        "failures": [(f["agent"], f["at"]) for f in d["failure"]],
        "collision_distance": d["sim"]["collision_distance"],
        "near_miss_distance": _near_miss_distance(sc),
        # Formation changes and failures run on the Rust timeline; relocations and
        # controller changes go through the Python Simulator (they plan, or merge).
        "events": [e for e in d["event"] if e["kind"] in ("formation", "failure")],
        # Decentralized in fact (docs/decentralized.md); the defaults are exact.
        "seed": sc.seed,
        "sensing": dict(d["sensing"]),
        "communication": dict(d["communication"]),
        "zones": [_core_zone(z) for z in sc.zones()],
        "safety": resolved_safety(sc, d["safety"]),
    }
    _physics_options(cfg, pot, sw, m)
    _warn_idle_zones(sc, d)
    warn_idle_safety(sc, d)
    warn_inert_keys(sc, d)
    meta = {
        "waypoints": waypoints,
        "path": path,
        "obstacles": obstacles,
        "events": [e for e in d["event"] if e["kind"] in PYTHON_EVENTS],
        "zones": sc.zones(),
    }
    return cfg, meta


#: File events that the Python Simulator applies through its own API (they plan, or
#: merge with the settings in force); the others run on the core's timeline.
PYTHON_EVENTS = ("relocate", "controller", "sensing", "communication", "safety")


def resolved_safety(sc: Scenario, t: dict[str, Any]) -> dict[str, Any]:
    """`[safety]` with its distance resolved (default: sim.near_miss_distance)."""
    out = dict(t)
    if out.get("distance") is None:
        out["distance"] = _near_miss_distance(sc)
    return out


def _warn_idle_zones(sc: Scenario, d: dict[str, Any]) -> None:
    """A jamming zone acts on messages only: say so when no UAV will send any."""
    talks = d["communication"]["sgc"] == "consensus" or any(
        e["kind"] == "communication" for e in d["event"]
    )
    given = [k for k in (sc.to_dict().get("communication") or {}) if k != "sgc"]
    if given and not talks:  # (accepted keys that do nothing would leave one guessing)
        logging.getLogger("swarmsmc").warning(
            "%s: [communication] %s %s on messages only, and with communication.sgc = "
            '"exact" no UAV sends any: this changes nothing',
            sc.source,
            ", ".join(given),
            "act" if len(given) > 1 else "acts",
        )
    for i, z in enumerate(d["zone"]):
        if z["effect"] == "jamming" and not talks:
            logging.getLogger("swarmsmc").warning(
                "%s: zone[%d] (jamming) acts on messages only, and with "
                'communication.sgc = "exact" no UAV sends any: it changes nothing',
                sc.source,
                i,
            )


def _core_zone(z: dict[str, Any]) -> dict[str, Any]:
    """A zone entry of :meth:`Scenario.zones` as the core takes it."""
    return {
        "shape": z["shape"],
        "effect": z["effect"],
        "position_noise": z.get("position_noise"),
        "appear_at": z.get("appear_at"),
        "disappear_at": z.get("disappear_at"),
        "velocity": z.get("velocity"),
    }


def _core_obstacle(o: dict[str, Any]) -> dict[str, Any]:
    """An obstacle entry of :meth:`Scenario.obstacles` as the core takes it."""
    return {
        "shape": o["shape"],
        "eta": o["eta"],
        "influence": o["influence"],
        "appear_at": o.get("appear_at"),
        "detect_range": o.get("detect_range"),
        "reshape": bool(o.get("reshape", False)),
        "velocity": o.get("velocity"),
        "disappear_at": o.get("disappear_at"),
        "danger": o.get("danger"),
    }


def _near_miss_distance(sc: Scenario) -> float:
    """`sim.near_miss_distance`, or a quarter of the smallest spacing."""
    given = sc["sim.near_miss_distance"]
    if given is not None:
        return float(given)
    f = sc["swarm.formation"]
    if f is not None:
        d = np.asarray(f, dtype=float)
        return 0.25 * float(d[~np.eye(len(d), dtype=bool)].min()) if len(d) > 1 else 0.0
    return 0.25 * (sc.spacing or 0.0)
