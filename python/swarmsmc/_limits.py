"""Load-time limits that the schema's per-key bounds cannot express (issue 19, items 5
and 6): each one would otherwise surface late, under an internal name (``delta:``,
``spacing:``) or as a non-finite control at t = 0. Every problem names the key the
user wrote.

- ``sim.dt``: at most ``sim.duration`` (else the run would take no step), at most
  ``_core.MAX_STEPS`` steps over it (the core's bound, told at load), and for
  point-mass and double-integrator runs a UAV at top speed may move at most a quarter
  of the spacing δ in one step (``v_max·dt ≤ δ/4``): beyond that the fixed-step
  integration overshoots the potential's wells and the speed limits no longer describe
  the motion.
- (``swarm.spacing`` and ``swarm.formation`` are bounded in :mod:`swarmsmc.derived`:
  c2/c1 = exp(δ²/c3) ≤ 10⁶, far inside a double's range.)
- ``mission.speed``: within ``vehicle.speed_range`` (a target faster than the UAVs
  cannot be tracked; far beyond, the control is not finite).
- ``uncertainty.f*.amplitude``: at most 1e6 ft/s² (31 000 g), so that the feed-forward
  bound ``f̄ + ε`` of eq. (24) stays finite whatever it is multiplied by.
- The route start → waypoints → goal: at most 2.5e8 ft, so that the reference path,
  sampled every 50 ft, fits in 1e7 samples with room for the planner's detours.
"""

from __future__ import annotations

import math
from typing import Any

from . import _core
from ._schema import Invalid
from .physics import SECOND_ORDER

#: A UAV may move at most this fraction of the spacing in one step.
STEP_FRACTION = 0.25
#: Largest disturbance amplitude, ft/s².
MAX_AMPLITUDE = 1e6
#: Longest straight-line route, ft.
MAX_ROUTE = 2.5e8
#: Fastest obstacle, ft/s per component (about 900 × the speed of sound): much faster,
#: it leaves the ±1e12 ft world within a run, and later calls (a relocation's planning)
#: fail on its position and blame the goal. The core checks the same bound
#: (src/obstacles/velocity.rs, MAX_OBSTACLE_SPEED) for ``add_obstacle`` and
#: ``set_obstacle_velocity``.
MAX_OBSTACLE_SPEED = 1e6


def check(d: dict[str, Any]) -> None:
    """Raises :class:`Invalid` at the first limit the resolved scenario `d` breaks."""
    _dt(d)
    _mission(d)
    for f in ("f1", "f2"):
        a = d["uncertainty"][f]["amplitude"]
        if a > MAX_AMPLITUDE:
            raise Invalid(
                f"uncertainty.{f}.amplitude",
                f"must be <= {MAX_AMPLITUDE:g} ft/s² ({MAX_AMPLITUDE / 32.174:.0f} g), got {a!r}",
            )


def _min_spacing(sw: dict[str, Any]) -> float | None:
    if sw["spacing"] is not None:
        return sw["spacing"]
    if sw["formation"] is not None:
        n = len(sw["formation"])
        off = [sw["formation"][i][j] for i in range(n) for j in range(n) if i != j]
        return min(off) if off else None
    c1, c2, c3 = sw["c1"], sw["c2"], sw["c3"]
    return math.sqrt(c3 * math.log(c2 / c1)) if c2 > c1 else None


def _dt(d: dict[str, Any]) -> None:
    dt, duration = d["sim"]["dt"], d["sim"]["duration"]
    if duration > 0 and dt > duration:
        raise Invalid("sim.dt", f"must be <= sim.duration ({duration:g} s), got {dt!r}")
    if not duration / dt <= _core.MAX_STEPS:
        raise Invalid(
            "sim.duration",
            f"{duration:g} s at sim.dt = {dt:g} s is {duration / dt:.3e} steps, more than "
            f"{_core.MAX_STEPS:.0e}",
        )
    sw = d["swarm"]
    if sw["model"] not in SECOND_ORDER:
        return
    delta = _min_spacing(sw)
    v_max = d["vehicle"]["speed_range"][1]
    if delta is not None and v_max * dt > STEP_FRACTION * delta:
        raise Invalid(
            "sim.dt",
            f"a UAV at vehicle.speed_range max ({v_max:g} ft/s) would move {v_max * dt:.4g} ft "
            f"in one step, more than {STEP_FRACTION:g}·spacing ({STEP_FRACTION * delta:.4g} ft); "
            f"need dt <= {STEP_FRACTION * delta / v_max:.4g} s, got {dt!r}",
        )


def _mission(d: dict[str, Any]) -> None:
    m = d["mission"]
    if m is None:
        return
    lo, hi = d["vehicle"]["speed_range"]
    if d["swarm"]["model"] in SECOND_ORDER and not m["speed"] <= hi:
        raise Invalid(
            "mission.speed",
            f"must be <= vehicle.speed_range max ({hi:g} ft/s): the UAVs could not keep up; "
            f"got {m['speed']!r}",
        )
    pts = [p for p in [m["start"], *(m["waypoints"] or []), m["goal"]] if p is not None]
    length = sum(math.dist(a, b) for a, b in zip(pts, pts[1:], strict=False))
    if length > MAX_ROUTE:
        key = "mission.waypoints" if m["waypoints"] else "mission.goal"
        raise Invalid(
            key,
            f"the route start → goal is {length:.4g} ft; at most {MAX_ROUTE:g} ft are supported "
            "(the reference path is sampled every 50 ft)",
        )
