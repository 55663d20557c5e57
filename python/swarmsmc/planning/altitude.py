"""3-D routes: the planar route plus an altitude profile with a climb-rate limit.

The airspace volumes (spheres, cuboids, vertical cylinders, prisms between a floor and a
ceiling, radars' danger spheres) are, seen from above, footprints with a height. Each
known obstacle is either

- **overflown**: its highest point plus ``clearance`` leaves ``clearance`` below the
  ceiling ``z_max`` (``highest(ob) + 2·clearance <= z_max``): the route climbs over it,
  keeping ``clearance`` above it and ``clearance`` below ``z_max``, as it keeps
  ``clearance`` from anything else; or
- **around**: the others. Their footprints go to the 2-D planner (``plan2d``), which
  routes around them in the plane with its own clearances.

Pop-ups (``appear_at`` set) and moving obstacles are unknown to the planner and skipped,
as in 2-D. Along the 2-D path, sampled at most ``clearance / 4`` apart, the lowest
allowed altitude ``req(s)`` is the top of every overflown obstacle within
``clearance + h`` horizontally of the sample (``h`` the sample spacing, so that the
straight 3-D segment between two samples is covered too) plus ``clearance``; the
altitude profile is the lowest one above ``req`` and above the straight line between the
ends whose slope stays within ``tan(max_climb_deg)``: :func:`altitude_profile`, a
max-plus convolution of ``req`` with a cone, in two sweeps.

Lengths are in ft; the clearance counts from the path (a caller that wants it from the
swarm's edge adds the swarm's half-width). The vertical kinks of the profile (the start
and the end of a climb) are not rounded.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._core import Circle, Ellipse, Polygon
from .inputs import PlanningError, number

__all__ = ["Plan3", "altitude_profile", "footprint", "highest", "plan3", "top"]

#: 2-D kinds accepted as obstacles of unbounded height (columns: always routed around).
_COLUMNS = ("circle", "polygon", "ellipse")


class _ProfileError(PlanningError):
    """A profile that cannot be flown, with the sample ``index`` that decides it."""

    def __init__(self, msg: str, index: int) -> None:
        super().__init__(msg)
        self.index = index


def _vec(v: Any, n: int, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise PlanningError(f"{what}: must be {n} finite numbers, got {v!r}")
    return a


def _radar_radii(ob: dict) -> tuple[float, float]:
    """A radar's critical and danger radii (the danger radius defaults to the critical)."""
    r = float(ob["radius"])
    dr = ob.get("danger_radius")
    return r, r if dr is None else float(dr)


def _rectangle(center: np.ndarray, lx: float, ly: float, yaw_deg: float) -> np.ndarray:
    """The counter-clockwise corners of a ``lx`` by ``ly`` rectangle turned by ``yaw_deg``."""
    loc = 0.5 * np.array([[-lx, -ly], [lx, -ly], [lx, ly], [-lx, ly]])
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    return center[:2] + loc @ np.array([[c, s], [-s, c]])


def footprint(ob: dict) -> dict:
    """The horizontal projection of a 3-D obstacle, as a 2-D obstacle dict.

    Parameters
    ----------
    ob : dict
        A 3-D obstacle: ``sphere``, ``cuboid``, ``cylinder``, ``prism`` or ``radar`` (see
        the module); 2-D ``circle``/``polygon``/``ellipse`` dicts are their own footprint.

    Returns
    -------
    dict
        ``{"kind": "circle", "center", "radius"}`` for a sphere or a cylinder,
        ``{"kind": "polygon", "vertices"}`` (the turned rectangle, counter-clockwise) for
        a cuboid, the ``shape`` of a prism, and for a radar ``{"kind": "radar", "center",
        "radius", "danger_radius"}``: the circles its critical and danger spheres project
        to, as in the 2-D schema.

    Raises
    ------
    PlanningError
        An unknown kind.
    """
    k = ob.get("kind")
    if k in ("sphere", "cylinder"):
        c = np.asarray(ob["center"], dtype=float)[:2]
        return {"kind": "circle", "center": c.tolist(), "radius": float(ob["radius"])}
    if k == "cuboid":
        c = np.asarray(ob["center"], dtype=float)
        lx, ly, _ = (float(x) for x in ob["size"])
        v = _rectangle(c, lx, ly, float(ob.get("angle_deg") or 0.0))
        return {"kind": "polygon", "vertices": v.tolist()}
    if k == "prism":
        return dict(ob["shape"])
    if k == "radar":
        r, dr = _radar_radii(ob)
        c = np.asarray(ob["center"], dtype=float)[:2]
        return {"kind": "radar", "center": c.tolist(), "radius": r, "danger_radius": dr}
    if k in _COLUMNS:
        return dict(ob)
    raise PlanningError(
        f"obstacle: unknown kind {k!r} (sphere | cuboid | cylinder | prism | radar)"
    )


def _shape2d(fp: dict) -> Any:
    """The core shape of a footprint (a radar's: its danger circle)."""
    k = fp["kind"]
    if k == "circle":
        return Circle(fp["center"], float(fp["radius"]))
    if k == "radar":
        return Circle(fp["center"], _radar_radii(fp)[1])
    if k == "polygon":
        return Polygon(np.asarray(fp["vertices"], dtype=float))
    if k == "ellipse":
        ang = math.radians(float(fp.get("angle_deg") or 0.0))
        return Ellipse(fp["center"], fp["semi_axes"], ang)
    raise PlanningError(f"obstacle: unknown 2-D shape kind {k!r} (circle | polygon | ellipse)")


def _dome(ob: dict) -> tuple[np.ndarray, float] | None:
    """The sphere that bounds a sphere or a 3-D radar from above (a radar's danger one)."""
    if ob["kind"] == "sphere":
        return _vec(ob["center"], 3, "sphere.center"), float(ob["radius"])
    if ob["kind"] == "radar" and len(ob["center"]) == 3:
        return _vec(ob["center"], 3, "radar.center"), _radar_radii(ob)[1]
    return None


def _flat_top(ob: dict) -> float:
    """The altitude of a flat-topped obstacle's top (+inf for a 2-D column)."""
    k = ob["kind"]
    if k in ("cylinder", "prism"):
        return float(ob["ceiling"])
    if k == "cuboid":
        return float(ob["center"][2]) + 0.5 * float(ob["size"][2])
    return math.inf


def highest(ob: dict) -> float:
    """The obstacle's highest point, ft (a radar's danger sphere's; +inf for a column)."""
    dome = _dome(ob)
    return float(dome[0][2] + dome[1]) if dome is not None else _flat_top(ob)


def top(ob: dict, xy: Any, within: float = 0.0) -> Any:
    """The obstacle's highest point above the horizontal point(s) ``xy``.

    Parameters
    ----------
    ob : dict
        A 3-D obstacle (a radar counts with its danger sphere).
    xy : array_like
        (2,) or (N, 2) horizontal points.
    within : float
        With ``within > 0``: the highest point above the disc of that radius around each
        point (the footprint grown by ``within``).

    Returns
    -------
    float or numpy.ndarray
        The altitude, ft: ``cz + sqrt(r² - e²)`` for a sphere (``e`` the horizontal
        distance from its centre less ``within``), the ceiling (``cz + lz/2`` for a
        cuboid) of a flat-topped one; ``-inf`` where the (grown) footprint is not below.
    """
    p = np.asarray(xy, dtype=float)
    pts = np.ascontiguousarray(p.reshape(-1, 2))
    dome = _dome(ob)
    if dome is not None:
        c, r = dome
        e = np.maximum(np.hypot(*(pts - c[:2]).T) - within, 0.0)
        out = np.where(e <= r, c[2] + np.sqrt(np.maximum(r * r - e * e, 0.0)), -np.inf)
    else:
        d = np.asarray(_shape2d(footprint(ob)).distance(pts), dtype=float)
        out = np.where(d <= within, _flat_top(ob), -np.inf)
    return float(out[0]) if p.ndim == 1 else out


def altitude_profile(
    s: Any, req: Any, z_start: float, z_goal: float, max_slope: float, z_max: float
) -> np.ndarray:
    """The lowest climb-limited altitude profile above a requirement.

    ``z(s) = max(line(s), max_s' (req(s') - max_slope·|s - s'|))`` with ``line`` linear
    from ``z_start`` at ``s[0]`` to ``z_goal`` at ``s[-1]``: the lowest profile that is
    at least ``req`` and ``line`` with ``|dz/ds| <= max_slope``. The max-plus convolution
    with the cone is a forward and a backward running maximum, O(M).

    Parameters
    ----------
    s : array_like
        (M,) increasing arc length along the horizontal path, ft.
    req : array_like
        (M,) lowest allowed altitude at each ``s`` (``-inf`` where nothing is below).
    z_start, z_goal : float
        The altitudes of the ends, ft.
    max_slope : float
        The largest ``|dz/ds|``, > 0.
    z_max : float
        The highest altitude allowed, ft.

    Returns
    -------
    numpy.ndarray
        (M,) altitudes, ft.

    Raises
    ------
    PlanningError
        The ends are too far apart in altitude for the slope; the climb over something
        cannot start after ``z_start`` (end before ``z_goal``) in time; or the profile
        rises above ``z_max``. The message names the place ``s`` and the altitudes.
    """
    s = np.asarray(s, dtype=float)
    q = np.asarray(req, dtype=float)
    k = number("max_slope", max_slope)
    if s.ndim != 1 or q.shape != s.shape or len(s) < 2 or np.any(np.diff(s) <= 0.0):
        raise PlanningError("altitude_profile: s must be increasing and req the same shape")
    length = float(s[-1] - s[0])
    climb = abs(z_goal - z_start) / length
    if climb > k:
        raise PlanningError(
            f"planner: the ends differ by {z_goal - z_start:g} ft over {length:g} ft, a "
            f"climb of {math.degrees(math.atan(climb)):.2f}° beyond the limit "
            f"{math.degrees(math.atan(k)):.2f}°"
        )
    u = s - s[0]
    line = z_start + (z_goal - z_start) * u / length
    fwd = np.maximum.accumulate(q + k * u) - k * u
    bwd = (np.maximum.accumulate((q - k * u)[::-1]) + k * u[::-1])[::-1]
    z = np.maximum(np.maximum(line, q), np.maximum(fwd, bwd))
    _check_profile(u, q, z, k, z_start, z_goal, z_max)
    return z


def _check_profile(u, q, z, k, z_start, z_goal, z_max) -> None:
    """The three ways a minimal profile cannot be flown, naming the sample that decides."""
    tol = 1e-9 * max(1.0, abs(z_start), abs(z_goal), float(u[-1]))
    fin = np.isfinite(q)
    if z[0] > z_start + tol:
        j = int(np.argmax(np.where(fin, q - k * u, -np.inf)))
        raise _ProfileError(
            f"planner: the climb to {q[j]:g} ft at s = {u[j]:g} ft cannot start in time: "
            f"from {z_start:g} ft at the start it needs {z[0]:g} ft there",
            j,
        )
    if z[-1] > z_goal + tol:
        j = int(np.argmax(np.where(fin, q + k * u, -np.inf)))
        raise _ProfileError(
            f"planner: the descent from {q[j]:g} ft at s = {u[j]:g} ft cannot end in "
            f"time: it reaches the goal at {z[-1]:g} ft instead of {z_goal:g} ft",
            j,
        )
    if z.max() > z_max + tol:
        j = int(np.argmax(z))
        raise _ProfileError(
            f"planner: the way is shut above: the route needs {z[j]:g} ft at s = "
            f"{u[j]:g} ft, above z_max {z_max:g} ft",
            j,
        )


@dataclass(frozen=True, eq=False)
class Plan3:
    """A planned 3-D route.

    Attributes
    ----------
    waypoints : numpy.ndarray
        (K, 2) the 2-D route's corners, start first, goal last.
    path : numpy.ndarray
        (M, 3) samples of the route, ``(x, y, z)``, at most ``clearance / 4`` apart
        horizontally (the 2-D path's points among them).
    s : numpy.ndarray
        (M,) horizontal arc length at each sample, ft.
    z : numpy.ndarray
        (M,) the altitude profile (``path[:, 2]``), ft.
    overflown, around : list of int
        Indices (into ``obstacles``) of the obstacles climbed over and of those routed
        around in the plane; pop-ups and moving obstacles are in neither.
    min_clearance : float
        The smallest height of the path above an overflown obstacle's top, measured at
        the samples that lie above its footprint, ft (inf if none does).
    """

    waypoints: np.ndarray
    path: np.ndarray
    s: np.ndarray
    z: np.ndarray
    overflown: list[int]
    around: list[int]
    min_clearance: float


def _name(ob: dict, i: int) -> str:
    return str(ob.get("name") or ob.get("label") or f"obstacle[{i}]")


def _classify(obstacles: Sequence[dict], clearance: float, z_max: float):
    """The known obstacles' indices: (overflown, around), by the module's rule."""
    over, around = [], []
    for i, ob in enumerate(obstacles):
        if not isinstance(ob, dict) or "kind" not in ob:
            raise PlanningError(f"obstacles[{i}]: must be a dict with a 'kind', got {ob!r}")
        if ob.get("appear_at") is not None or ob.get("popup") or ob.get("moving"):
            continue
        footprint(ob)  # the kind is known
        (over if highest(ob) + 2.0 * clearance <= z_max else around).append(i)
    return over, around


def _samples(path2d: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray, float]:
    """The 2-D path with its legs cut into pieces at most ``spacing`` long: the points,
    their arc length and the longest piece."""
    p = np.asarray(path2d, dtype=float).reshape(-1, 2)
    seg = np.hypot(*np.diff(p, axis=0).T)
    keep = np.concatenate([[True], seg > 0.0])
    p = p[keep]
    seg = seg[seg > 0.0]
    if len(p) < 2:
        raise PlanningError("planner: the 2-D path has no length")
    n = np.maximum(1, np.ceil(seg / spacing).astype(np.int64))
    leg = np.repeat(np.arange(len(seg)), n)
    t = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    pts = np.vstack([p[leg] + t[:, None] * (p[leg + 1] - p[leg]), p[-1:]])
    s = np.concatenate([[0.0], np.cumsum(np.repeat(seg / n, n))])
    return pts, s, float((seg / n).max())


def _blocked(e: PlanningError, obstacles: Sequence[dict], around: list[int], z_max, c):
    names = ", ".join(_name(obstacles[i], i) for i in around) or "none"
    return PlanningError(
        f"{e} (routed around in the plane, too high to overfly under z_max = {z_max:g} ft "
        f"with clearance {c:g} ft: {names})"
    )


def plan3(
    start: Any,
    goal: Any,
    obstacles: Sequence[dict],
    clearance: float,
    turn_radius: float,
    max_climb_deg: float,
    z_max: float,
    plan2d: Callable[[np.ndarray, np.ndarray, list[dict]], tuple[Any, Any]],
) -> Plan3:
    """Plans a 3-D route: a 2-D route around the obstacles too high to overfly, and the
    lowest climb-limited altitude profile over the others.

    Parameters
    ----------
    start, goal : array_like
        ``[x, y, z]``, ft.
    obstacles : sequence of dict
        3-D obstacle dicts (see the module); pop-ups and moving ones are skipped.
    clearance : float
        Kept above (and within ``clearance`` horizontally of) every overflown obstacle
        and below ``z_max``, ft; ``plan2d`` keeps its own from the others.
    turn_radius : float
        The horizontal corners' radius, > 0 (``plan2d`` rounds them; checked here).
    max_climb_deg : float
        The largest flight-path angle, up or down, degrees in (0, 90).
    z_max : float
        The airspace's ceiling, ft.
    plan2d : callable
        ``plan2d(start_xy, goal_xy, obstacles2d) -> (waypoints (K, 2), path (M, 2))``;
        ``obstacles2d`` are the :func:`footprint` of each obstacle routed around, with
        its ``name`` and ``index``.

    Returns
    -------
    Plan3

    Raises
    ------
    PlanningError
        Bad input; no 2-D route around the obstacles too high to overfly (named); a
        climb or descent that cannot be made in time (the obstacle named), or a route
        above ``z_max``.
    """
    s3 = _vec(start, 3, "start")
    g3 = _vec(goal, 3, "goal")
    c = number("planner.clearance", clearance, positive=False)
    number("planner.turn_radius", turn_radius)
    gam = number("max_climb_deg", max_climb_deg)
    zm = float(_vec([z_max], 1, "z_max")[0])
    if gam >= 90.0:
        raise PlanningError(f"max_climb_deg: must be < 90, got {max_climb_deg!r}")
    for p, label in ((s3, "start"), (g3, "goal")):
        if p[2] > zm:
            raise PlanningError(f"{label}: altitude {p[2]:g} ft is above z_max {zm:g} ft")
    over, around = _classify(obstacles, c, zm)
    fps = [dict(footprint(obstacles[i]), name=_name(obstacles[i], i), index=i) for i in around]
    try:
        wp, path2d = plan2d(s3[:2], g3[:2], fps)
    except PlanningError as e:
        raise _blocked(e, obstacles, around, zm, c) from None
    length = float(np.hypot(*np.diff(np.asarray(path2d, float), axis=0).T).sum())
    spacing = max(c / 4.0 if c > 0.0 else length / 1000.0, length / 1e6)
    pts, s, h = _samples(path2d, spacing)
    z = _climb(obstacles, over, pts, s, (s3[2], g3[2]), c, h, math.tan(math.radians(gam)), zm)
    return Plan3(
        waypoints=np.asarray(wp, dtype=float),
        path=np.column_stack([pts, z]),
        s=s,
        z=z,
        overflown=over,
        around=around,
        min_clearance=_min_clearance(obstacles, over, pts, z),
    )


def _climb(obstacles, over, pts, s, ends, c, h, slope, z_max) -> np.ndarray:
    """The altitude profile over the overflown obstacles: ``clearance`` above each one's
    top within ``c + h`` horizontally; an error names the obstacle that decides it."""
    req = np.full((len(pts), len(over)), -np.inf)
    for m, i in enumerate(over):
        req[:, m] = top(obstacles[i], pts, within=c + h) + c
    need = req.max(axis=1) if over else np.full(len(pts), -np.inf)
    try:
        return altitude_profile(s, need, ends[0], ends[1], slope, z_max)
    except _ProfileError as e:
        row = req[e.index]
        i = over[int(np.argmax(row))] if np.isfinite(row).any() else -1
        who = _name(obstacles[i], i) if i >= 0 else "the route"
        raise PlanningError(f"{who}: {e}") from None


def _min_clearance(obstacles: Sequence[dict], over: list[int], pts, z) -> float:
    """The smallest ``z - top`` over the samples above an overflown obstacle."""
    best = math.inf
    for i in over:
        t = top(obstacles[i], pts)
        above = np.isfinite(t)
        if above.any():
            best = min(best, float((z[above] - t[above]).min()))
    return best
