"""Figures of a 3-D run (``[world] dimension = 3``, issue 27): a top view, an altitude
profile, an mplot3d view, and the two first stacked (:func:`overview`).

A 3-D result is the same :class:`swarmsmc.Result` as a 2-D one with three columns:
``positions``, ``velocities`` (T, N, 3), ``sgc``, ``reference`` (T, 3), ``path`` (M, 3)
(NaN rows separate several paths, as in 2-D). The obstacles come from
``result.meta["obstacles"]``, each a dict with a ``kind``:

- ``{"kind": "sphere", "center": [x, y, z], "radius": r}``
- ``{"kind": "cuboid", "center": [x, y, z], "size": [lx, ly, lz], "angle_deg": yaw}``
- ``{"kind": "cylinder", "center": [x, y], "radius": r, "floor": z0, "ceiling": z1}``
- ``{"kind": "prism", "shape": {2-D circle, polygon or ellipse}, "floor": z0,
  "ceiling": z1}``
- ``{"kind": "radar", "center": [x, y, z], "radius": r, "danger_radius": R}``: a
  critical sphere of radius r inside a danger sphere of radius R

and optionally ``label`` and ``appear_at`` (a pop-up: drawn dashed, as in 2-D).
``meta["goal"]``, where present, is the goal [x, y, z].

The flight-path angle γ (T, N) is read by :func:`flight_path`: the result's
``flight_path`` attribute where it has one, else ``meta["flight_path"]``, else from the
velocities. Anything with the attributes of a Result will do. Each drawing function
takes an optional Axes, draws on it and returns it; the artists of the data carry a gid
(``"uav:i"``, ``"sgc"``, ``"path"``, ``"reference"``, ``"obstacle:k"``,
``"obstacle:k:danger"``) so that they can be found again.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._mpl import _plt, run_title

#: The obstacle kinds of a 3-D world.
KINDS = ("sphere", "cuboid", "cylinder", "prism", "radar")

_DANGER = "#f4c542"


# -- the obstacles' geometry -----------------------------------------------------------


def _arr(o: dict[str, Any], key: str) -> np.ndarray:
    return np.asarray(o[key], dtype=float)


def _circle(c, r: float, n: int) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, n)
    return np.asarray(c, float)[:2] + r * np.c_[np.cos(a), np.sin(a)]


def _rotation(theta: float) -> np.ndarray:
    return np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])


def _shape2d_outline(s: dict[str, Any], n: int) -> np.ndarray:
    """The closed outline (first point repeated) of a 2-D circle, polygon or ellipse."""
    kind = s.get("kind") or ("circle" if "radius" in s else "polygon")
    if kind == "circle":
        return _circle(s["center"], float(s["radius"]), n)
    if kind == "ellipse":
        a, b = (float(v) for v in s["semi_axes"])
        th = math.radians(s["angle_deg"]) if "angle_deg" in s else float(s.get("angle", 0.0))
        u = np.linspace(0.0, 2.0 * math.pi, n)
        return _arr(s, "center") + np.c_[a * np.cos(u), b * np.sin(u)] @ _rotation(th).T
    if kind == "polygon":
        v = _arr(s, "vertices")
        return np.vstack([v, v[:1]])
    raise ValueError(f"a prism's shape must be a circle, polygon or ellipse, not {kind!r}")


def _kind(o: dict[str, Any]) -> str:
    kind = o.get("kind")
    if kind not in KINDS:
        raise ValueError(f"not a 3-D obstacle kind: {kind!r} (one of {', '.join(KINDS)})")
    return kind


def footprint(o: dict[str, Any], n: int = 256) -> np.ndarray:
    """The closed outline (K, 2) of the obstacle's ground footprint, first point repeated.

    Parameters
    ----------
    o : dict
        A 3-D obstacle (see the module's docstring).
    n : int
        Points on a round outline (a cuboid has its 4 corners, a polygon its vertices).

    Returns
    -------
    numpy.ndarray
        A sphere's or a radar's critical circle, a cylinder's circle, a cuboid's rotated
        rectangle, a prism's 2-D shape.
    """
    kind = _kind(o)
    if kind in ("sphere", "cylinder", "radar"):
        return _circle(o["center"], float(o["radius"]), n)
    if kind == "cuboid":
        lx, ly = (float(v) for v in o["size"][:2])
        loc = 0.5 * np.array([[-lx, -ly], [lx, -ly], [lx, ly], [-lx, ly], [-lx, -ly]])
        rot = _rotation(math.radians(float(o.get("angle_deg", 0.0))))
        return _arr(o, "center")[:2] + loc @ rot.T
    return _shape2d_outline(o["shape"], n)


def vertical_extent(o: dict[str, Any]) -> tuple[float, float]:
    """(bottom, top) altitude of the obstacle, ft (a radar: of its critical sphere)."""
    kind = _kind(o)
    if kind in ("sphere", "radar"):
        z, r = float(o["center"][2]), float(o["radius"])
        return z - r, z + r
    if kind == "cuboid":
        z, h = float(o["center"][2]), float(o["size"][2])
        return z - h / 2, z + h / 2
    return float(o["floor"]), float(o["ceiling"])


def _ball(c: np.ndarray, r: float, p: np.ndarray, tol: float):
    d2 = np.sum((p - c[:2]) ** 2, axis=1)
    inside = d2 <= (r + tol) ** 2
    h = np.sqrt(np.clip(r * r - d2, 0.0, None))
    return inside, c[2] - h, c[2] + h


def _in_polygon(v: np.ndarray, p: np.ndarray, tol: float) -> np.ndarray:
    """Crossing number, or within `tol` of an edge (v closed: first vertex repeated)."""
    a, b = v[:-1], v[1:]
    x, y = p[:, :1], p[:, 1:]
    up = (a[:, 1] <= y) != (b[:, 1] <= y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xc = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    odd = np.sum(up & (x < xc), axis=1) % 2 == 1
    d = b - a
    t = np.clip(np.einsum("kej,ej->ke", p[:, None] - a, d) / np.sum(d * d, axis=1), 0.0, 1.0)
    near = np.linalg.norm(a + t[..., None] * d - p[:, None], axis=2).min(axis=1) <= tol
    return odd | near


def _inside2d(s: dict[str, Any], p: np.ndarray, tol: float) -> np.ndarray:
    kind = s.get("kind") or ("circle" if "radius" in s else "polygon")
    if kind == "circle":
        return np.hypot(*(p - _arr(s, "center")).T) <= float(s["radius"]) + tol
    if kind == "ellipse":
        a, b = (float(v) for v in s["semi_axes"])
        th = math.radians(s["angle_deg"]) if "angle_deg" in s else float(s.get("angle", 0.0))
        q = (p - _arr(s, "center")) @ _rotation(th)
        return (q[:, 0] / (a + tol)) ** 2 + (q[:, 1] / (b + tol)) ** 2 <= 1.0
    return _in_polygon(_shape2d_outline(s, 0), p, tol)


def column(o: dict[str, Any], p, tol: float = 1e-6):
    """What the obstacle occupies above ground points `p` (K, 2).

    Parameters
    ----------
    o : dict
        A 3-D obstacle.
    p : array_like
        Ground points (K, 2), ft.
    tol : float
        A point this close (ft) to the footprint's edge counts as inside.

    Returns
    -------
    inside : numpy.ndarray
        (K,) bool: the point is under the obstacle.
    bottom, top : numpy.ndarray
        (K,) altitudes, ft, meaningful where `inside`: a sphere's lower and upper cap
        ``cz ∓ sqrt(r² − d²)``; a cuboid's, cylinder's or prism's floor and ceiling.
    """
    p = np.asarray(p, dtype=float).reshape(-1, 2)
    kind = _kind(o)
    if kind in ("sphere", "radar"):
        return _ball(_arr(o, "center"), float(o["radius"]), p, tol)
    if kind == "cylinder":
        inside = np.hypot(*(p - _arr(o, "center")[:2]).T) <= float(o["radius"]) + tol
    elif kind == "cuboid":
        inside = _in_polygon(footprint(o), p, tol)
    else:
        inside = _inside2d(o["shape"], p, tol)
    lo, hi = vertical_extent(o)
    return inside, np.full(len(p), lo), np.full(len(p), hi)


def _crossings(outline: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Parameters in [0, 1] along each segment a→b (S, 2) where it crosses the closed
    `outline`, as (segment, t) rows."""
    c, e = outline[:-1], outline[1:] - outline[:-1]
    d = b - a
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    w = c[None] - a[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den
        u = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / den
    ok = (den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)
    seg, _ = np.nonzero(ok)
    return np.c_[seg, t[ok]]


def _crossings_circle(c, r: float, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(segment, t) rows where segments a→b cross the circle |p − c| = r."""
    d, w = b - a, a - np.asarray(c, float)[:2]
    qa, qb, qc = np.sum(d * d, axis=1), 2 * np.sum(d * w, axis=1), np.sum(w * w, axis=1) - r * r
    disc = qb * qb - 4 * qa * qc
    rows = []
    for sgn in (-1.0, 1.0):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (-qb + sgn * np.sqrt(disc)) / (2 * qa)
        ok = (qa > 0) & (disc >= 0) & (t >= 0) & (t <= 1)
        rows.append(np.c_[np.flatnonzero(ok), t[ok]])
    return np.vstack(rows)


def _boundary_crossings(o: dict[str, Any], a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(segment, t) rows where segments a→b cross the footprint's edge: exact for
    circles, ellipses (mapped onto the unit circle), rectangles and polygons."""
    kind = _kind(o)
    if kind in ("sphere", "cylinder", "radar"):
        return _crossings_circle(o["center"], float(o["radius"]), a, b)
    s = o.get("shape", {}) if kind == "prism" else {}
    sk = s.get("kind") or ("circle" if "radius" in s else "polygon")
    if kind == "prism" and sk == "circle":
        return _crossings_circle(s["center"], float(s["radius"]), a, b)
    if kind == "prism" and sk == "ellipse":
        ax_, bx_ = (float(v) for v in s["semi_axes"])
        th = math.radians(s["angle_deg"]) if "angle_deg" in s else float(s.get("angle", 0.0))
        m = _rotation(th) / np.array([ax_, bx_])  # p ↦ ((p − c) R) / (a, b)
        c = _arr(s, "center")
        return _crossings_circle((0.0, 0.0), 1.0, (a - c) @ m, (b - c) @ m)
    return _crossings(footprint(o), a, b)


# -- inputs ------------------------------------------------------------------------------


def _check3d(result, fn: str) -> np.ndarray:
    P = np.asarray(getattr(result, "positions", None), dtype=float)
    if P.ndim != 3 or P.shape[-1] != 3:
        raise ValueError(
            f"{fn}: needs a 3-D result, with positions of shape (T, N, 3); got "
            f"{P.shape} (plot a 2-D result with swarmsmc.plot.trajectories)"
        )
    return P


def _meta(result) -> dict[str, Any]:
    return getattr(result, "meta", None) or {}


def _obstacles(result) -> list[dict[str, Any]]:
    obs = list(_meta(result).get("obstacles", []))
    for o in obs:
        _kind(o)
    return obs


def _goal(result) -> np.ndarray | None:
    g = _meta(result).get("goal")
    return None if g is None else np.asarray(g, dtype=float)


def _points(result, name: str) -> np.ndarray:
    a = getattr(result, name, None)
    return np.zeros((0, 3)) if a is None else np.asarray(a, dtype=float).reshape(-1, 3)


def flight_path(result) -> np.ndarray:
    """The flight-path angle γ (T, N), rad: ``result.flight_path`` where the result has
    one, else ``result.meta["flight_path"]``, else ``atan2(v_z, ‖v_xy‖)`` of the
    velocities."""
    _check3d(result, "flight_path")
    g = getattr(result, "flight_path", None)
    if g is None:
        g = _meta(result).get("flight_path")
    if g is not None:
        return np.asarray(g, dtype=float)
    v = np.asarray(result.velocities, dtype=float)
    return np.arctan2(v[..., 2], np.hypot(v[..., 0], v[..., 1]))


def _title(result, title: str | None) -> str:
    if title is not None:
        return title
    sc = getattr(result, "scenario", None)
    sc = sc if isinstance(sc, dict) else {}
    return run_title(sc.get("name", ""), sc.get("description", ""))


def _tops(obs: list[dict[str, Any]]):
    """The colour map's normalisation over the obstacles' top altitudes."""
    from matplotlib.colors import Normalize

    tops = [vertical_extent(o)[1] for o in obs] or [0.0, 1.0]
    lo, hi = min(tops), max(tops)
    return Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)


def _popup(o: dict[str, Any]) -> bool:
    return o.get("appear_at") is not None


# -- the top view ------------------------------------------------------------------------


def _draw_footprints(ax, obs: list[dict[str, Any]], norm, cmap, labels: bool) -> None:
    """Each footprint filled in the colour of its top altitude; a radar's danger circle
    light and dashed; a pop-up's edge dashed."""
    from matplotlib.patches import Polygon

    for k, o in enumerate(obs):
        if o["kind"] == "radar" and o.get("danger_radius"):
            xy = _circle(o["center"], float(o["danger_radius"]), 256)
            ax.add_patch(
                Polygon(
                    xy,
                    closed=True,
                    facecolor=(*_rgb(_DANGER), 0.18),
                    edgecolor="#c9971a",
                    lw=0.8,
                    ls="--",
                    gid=f"obstacle:{k}:danger",
                )
            )
        xy = footprint(o)
        face = cmap(norm(vertical_extent(o)[1]))
        ax.add_patch(
            Polygon(
                xy,
                closed=True,
                facecolor=(*face[:3], 0.5),
                edgecolor=face[:3],
                lw=1.0,
                ls="--" if _popup(o) else "-",
                gid=f"obstacle:{k}",
            )
        )
        if labels and o.get("label"):
            ax.annotate(o["label"], xy[:-1].mean(axis=0), ha="center", va="center", fontsize=7)


def _rgb(color: str) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    return to_rgb(color)


def _uav_lines(ax, P: np.ndarray, x: np.ndarray | None, comp: tuple[int, ...]) -> None:
    """One line per UAV, coloured as :func:`swarmsmc.plot.trajectories` does: the
    components `comp` of the positions, or altitude against `x`."""
    n = P.shape[1]
    cmap = _plt().get_cmap("tab10")
    for i in range(n):
        data = [P[:, i, c] for c in comp] if x is None else [x, P[:, i, 2]]
        ax.plot(
            *data, lw=0.9, color=cmap(i % 10), label=f"UAV {i}" if n <= 10 else None, gid=f"uav:{i}"
        )


def top_view(
    result,
    ax=None,
    every: int = 1,
    legend: bool = True,
    title: str | None = None,
    colorbar: bool = True,
    cmap: str = "viridis",
    labels: bool = True,
):
    """The x–y view of a 3-D run: tracks, SGC, reference path and obstacle footprints.

    Parameters
    ----------
    result : Result
        A 3-D run (positions (T, N, 3)), or anything with its attributes.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure if None.
    every : int
        Plot every `every`-th recorded frame of the tracks.
    legend, colorbar, labels : bool
        Draw the legend, the colour bar of the obstacles' top altitudes, their labels.
    title : str, optional
        Defaults to the scenario's ``"name: description"``; ``""`` draws none.
    cmap : str
        The colour map of the obstacles' top altitudes (ft).

    Returns
    -------
    matplotlib.axes.Axes
        `ax`. Each footprint is a ``Polygon`` patch (a sphere's and a cylinder's a circle,
        a cuboid's its rotated rectangle, a prism's its 2-D shape, a radar's its critical
        circle and its danger circle), filled in the colour of its top altitude; the
        tracks start at the open black circles (S) and the goal is a star.

    Raises
    ------
    ValueError
        For a 2-D result or an obstacle kind not of a 3-D world.
    """
    P = _check3d(result, "top_view")[::every]
    obs = _obstacles(result)
    ax = _axes(ax)
    norm, cm = _tops(obs), _plt().get_cmap(cmap)
    _draw_footprints(ax, obs, norm, cm, labels)
    path = _points(result, "path")
    if path.size:
        ax.plot(
            path[:, 0], path[:, 1], color="k", lw=0.8, ls="--", label="reference path", gid="path"
        )
    _uav_lines(ax, P, None, (0, 1))
    sgc = _points(result, "sgc")
    ax.plot(sgc[:, 0], sgc[:, 1], color="k", lw=0.6, alpha=0.6, label="SGC", gid="sgc")
    _ends(ax, result, P, (0, 1))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (ft)")
    ax.set_ylabel("y (ft)")
    if colorbar and obs:
        _colorbar(ax, norm, cm)
    _finish(ax, result, title, legend)
    return ax


def _axes(ax):
    if ax is not None:
        return ax
    _, ax = _plt().subplots(figsize=(9, 8), dpi=110)
    return ax


def _colorbar(ax, norm, cmap) -> None:
    from matplotlib.cm import ScalarMappable

    sm = ScalarMappable(norm=norm, cmap=cmap)
    ax.figure.colorbar(sm, ax=ax, label="obstacle top altitude (ft)", shrink=0.8)


def _finish(ax, result, title: str | None, legend: bool) -> None:
    text = _title(result, title)
    if text:
        ax.set_title(text[:110], fontsize=9)
    if legend:
        ax.legend(fontsize=7, loc="best")


def _ends(ax, result, P: np.ndarray, comp: tuple[int, ...]) -> None:
    """Start markers (open black circles, S) and the goal (a green star, G): the goal of
    ``meta["goal"]``, else the mean final position of the UAVs still in the swarm."""
    if not len(P):
        return
    ax.scatter(*(P[0][:, c] for c in comp), s=25, facecolors="none", edgecolors="k", zorder=3)
    kw = {"xytext": (6, 6), "textcoords": "offset points", "fontsize": 10, "weight": "bold"}
    if len(comp) == 2:
        ax.annotate("S", P[0][:, comp].mean(axis=0), **kw)
    goal = _goal(result)
    if goal is None:
        act = np.asarray(getattr(result, "active", np.ones(P.shape[:2], bool)), dtype=bool)
        last = P[-1][act[-1]] if act.ndim == 2 and act.shape[1] == P.shape[1] else P[-1]
        goal = (last if len(last) else P[-1]).mean(axis=0)
    g = [goal[c] for c in comp]
    ax.scatter(*([v] for v in g), marker="*", s=120, color="tab:green", zorder=4, label="goal")
    if len(comp) == 2:
        ax.annotate("G", tuple(g), color="tab:green", **kw)


# -- the altitude profile -----------------------------------------------------------------


def along_track(result) -> tuple[np.ndarray | None, np.ndarray]:
    """The abscissa of the altitude profile at each recorded frame.

    Parameters
    ----------
    result : Result
        A 3-D run.

    Returns
    -------
    s : numpy.ndarray or None
        (T,) the horizontal distance (ft) the reference point has flown along the
        reference path by each frame: the cumulative ``‖Δ reference_xy‖`` (a frame with a
        NaN reference adds nothing). None where the result has no path: the profile is
        then against time.
    ground : numpy.ndarray
        (T, 2) the ground track under that abscissa: the reference's x–y, or the SGC's
        where there is no path.
    """
    _check3d(result, "along_track")
    path = _points(result, "path")
    ref = _points(result, "reference")
    if not np.isfinite(path).all(axis=1).any() or not np.isfinite(ref).all(axis=1).any():
        return None, _points(result, "sgc")[:, :2]
    step = np.hypot(*np.diff(ref[:, :2], axis=0).T)
    return np.r_[0.0, np.cumsum(np.nan_to_num(step))], ref[:, :2]


def _profile_samples(o, ground: np.ndarray, x: np.ndarray, samples: int):
    """Abscissae and ground points along the track: `samples` even steps, the track's
    own vertices, and every crossing of the footprint's edge (exact)."""
    ok = np.isfinite(ground).all(axis=1) & np.isfinite(x)
    g, x = ground[ok], x[ok]
    if len(g) < 2:
        return x, g
    a, b = g[:-1], g[1:]
    cr = _boundary_crossings(o, a, b)
    seg, t = cr[:, 0].astype(int), cr[:, 1]
    xs = np.r_[np.linspace(x[0], x[-1], samples), x, x[seg] + t * (x[seg + 1] - x[seg])]
    xs = np.unique(xs)
    k = np.clip(np.searchsorted(x, xs, side="right") - 1, 0, len(x) - 2)
    span = x[k + 1] - x[k]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(span > 0, (xs - x[k]) / span, 0.0)
    pts = g[k] + u[:, None] * (g[k + 1] - g[k])
    # a crossing's own ground point (not the interpolated one, which may differ by a
    # rounding where the track stood still): the edge exactly
    xc = x[seg] + t * (x[seg + 1] - x[seg])
    pts[np.searchsorted(xs, xc)] = a[seg] + t[:, None] * (b[seg] - a[seg])
    return xs, pts


def silhouette(o: dict[str, Any], ground, x, samples: int = 1024, tol: float = 1e-6):
    """The obstacle's vertical section along a ground track.

    Parameters
    ----------
    o : dict
        A 3-D obstacle.
    ground : array_like
        (K, 2) the ground track's vertices, ft.
    x : array_like
        (K,) their abscissae (increasing: distance along the track, or time).
    samples : int
        Even samples along the track, besides its vertices and the crossings of the
        footprint's edge (which are found exactly).
    tol : float
        A point this close (ft) to the edge is under the obstacle.

    Returns
    -------
    list of (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        One ``(x, bottom, top)`` per stretch of the track under the obstacle: a sphere's
        caps ``cz ∓ sqrt(r² − d²)`` (d the horizontal distance to its centre), else the
        floor and the ceiling (a cuboid's ``cz ∓ lz/2``).
    """
    xs, pts = _profile_samples(o, np.asarray(ground, float), np.asarray(x, float), samples)
    inside, lo, hi = column(o, pts, tol)
    runs, edges = [], np.flatnonzero(np.diff(np.r_[0, inside.astype(int), 0]))
    for j0, j1 in zip(edges[::2], edges[1::2], strict=True):
        if j1 - j0 > 1:
            runs.append((xs[j0:j1], lo[j0:j1], hi[j0:j1]))
    return runs


def _draw_silhouettes(ax, obs, ground, x, norm, cmap, samples: int) -> None:
    from matplotlib.patches import Polygon

    for k, o in enumerate(obs):
        face = cmap(norm(vertical_extent(o)[1]))
        parts = [(o, f"obstacle:{k}", (*face[:3], 0.5), face[:3])]
        if o["kind"] == "radar" and o.get("danger_radius"):
            danger = {**o, "radius": o["danger_radius"]}
            parts.insert(0, (danger, f"obstacle:{k}:danger", (*_rgb(_DANGER), 0.18), "#c9971a"))
        for shape, gid, fc, ec in parts:
            dashed = _popup(o) or gid.endswith("danger")
            for xs, lo, hi in silhouette(shape, ground, x, samples):
                xy = np.r_[np.c_[xs, hi], np.c_[xs, lo][::-1]]
                ax.add_patch(
                    Polygon(
                        xy,
                        closed=True,
                        facecolor=fc,
                        edgecolor=ec,
                        lw=0.8,
                        ls="--" if dashed else "-",
                        gid=gid,
                    )
                )
                ax.update_datalim(xy)
    ax.autoscale_view()


def altitude_profile(
    result,
    ax=None,
    every: int = 1,
    legend: bool = True,
    title: str | None = None,
    samples: int = 1024,
    cmap: str = "viridis",
):
    """Altitude against the distance flown along the reference path, with the obstacles
    under the path as filled silhouettes.

    Parameters
    ----------
    result : Result
        A 3-D run, or anything with its attributes.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure if None.
    every : int
        Plot every `every`-th recorded frame.
    legend : bool
        Draw the legend.
    title : str, optional
        Defaults to the scenario's ``"name: description"``; ``""`` draws none.
    samples : int
        Even samples of the ground track for the silhouettes (the edges of the
        footprints are found exactly besides).
    cmap : str
        The colour map of the obstacles' top altitudes, as in :func:`top_view`.

    Returns
    -------
    matplotlib.axes.Axes
        `ax`, with the altitude z (ft) of each UAV, the SGC and the reference against the
        abscissa of :func:`along_track` (each frame at the distance the reference had
        flown by then; against t (s) where the result has no path), and per obstacle the
        section ``[bottom, top]`` of :func:`silhouette` under the same ground track as a
        ``Polygon`` patch (a radar's danger sphere lighter, dashed).

    Raises
    ------
    ValueError
        For a 2-D result or an obstacle kind not of a 3-D world.
    """
    P = _check3d(result, "altitude_profile")
    obs = _obstacles(result)
    s, ground = along_track(result)
    x = np.asarray(result.t, dtype=float) if s is None else s
    ax = _axes(ax)
    norm = _tops(obs)
    _draw_silhouettes(ax, obs, ground, x, norm, _plt().get_cmap(cmap), samples)
    _uav_lines(ax, P[::every], x[::every], ())
    ax.plot(x, _points(result, "sgc")[:, 2], color="k", lw=0.6, alpha=0.6, label="SGC", gid="sgc")
    if s is not None:
        ref = _points(result, "reference")
        ax.plot(x, ref[:, 2], color="k", lw=0.8, ls="--", label="reference", gid="reference")
    ax.set_xlabel("t (s)" if s is None else "distance along the reference path (ft)")
    ax.set_ylabel("altitude z (ft)")
    _finish(ax, result, title, legend)
    return ax


# -- the 3-D view --------------------------------------------------------------------------


def _sphere_faces(c: np.ndarray, r: float, n: int) -> np.ndarray:
    """Quads (F, 4, 3) of a latitude–longitude mesh of a sphere."""
    u = np.linspace(0.0, 2.0 * math.pi, 2 * n + 1)
    v = np.linspace(0.0, math.pi, n + 1)
    U, V = np.meshgrid(u, v)
    X = np.stack([np.cos(U) * np.sin(V), np.sin(U) * np.sin(V), np.cos(V)], axis=-1)
    X = c + r * X
    q = np.stack([X[:-1, :-1], X[:-1, 1:], X[1:, 1:], X[1:, :-1]], axis=2)
    return q.reshape(-1, 4, 3)


def _extruded_faces(outline: np.ndarray, z0: float, z1: float) -> list[np.ndarray]:
    """A closed 2-D outline between floor z0 and ceiling z1: its side walls (quads),
    then its bottom and top."""
    a, b = outline[:-1], outline[1:]
    walls = [np.array([[*p, z0], [*q, z0], [*q, z1], [*p, z1]]) for p, q in zip(a, b, strict=True)]
    cap = outline[:-1]
    return [*walls, np.c_[cap, np.full(len(cap), z0)], np.c_[cap, np.full(len(cap), z1)]]


def obstacle_faces(o: dict[str, Any], resolution: int = 24) -> list[np.ndarray]:
    """The polygons (each (K, 3)) of the obstacle's surface: a sphere's (a radar's
    critical sphere's) mesh; a cylinder's, cuboid's or prism's side walls, floor and
    ceiling from its footprint."""
    kind = _kind(o)
    if kind in ("sphere", "radar"):
        return list(_sphere_faces(_arr(o, "center"), float(o["radius"]), resolution))
    lo, hi = vertical_extent(o)
    return _extruded_faces(footprint(o, 4 * resolution + 1), lo, hi)


def _draw_solids(ax, obs, norm, cmap, resolution: int) -> list[np.ndarray]:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    pts = []
    for k, o in enumerate(obs):
        faces = obstacle_faces(o, resolution)
        face = cmap(norm(vertical_extent(o)[1]))
        col = Poly3DCollection(
            faces,
            facecolor=(*face[:3], 0.35),
            edgecolor=(*face[:3], 0.5),
            linewidths=0.3,
            linestyles="--" if _popup(o) else "-",
        )
        col.set_gid(f"obstacle:{k}")
        ax.add_collection3d(col)
        pts.append(np.vstack(faces))
        if o["kind"] == "radar" and o.get("danger_radius"):
            c, r = _arr(o, "center"), float(o["danger_radius"])
            u, v = np.meshgrid(np.linspace(0, 2 * math.pi, 25), np.linspace(0, math.pi, 13))
            X, Y = c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v)
            w = ax.plot_wireframe(X, Y, c[2] + r * np.cos(v), color="#c9971a", lw=0.4, alpha=0.6)
            w.set_gid(f"obstacle:{k}:danger")
            pts.append(c + r * np.array([[-1, -1, -1], [1, 1, 1]]))
    return pts


def _honest_box(ax, pts: list[np.ndarray], z_exaggeration: float) -> None:
    """Limits around every drawn point and a box with the data's proportions (the z
    side times `z_exaggeration`)."""
    allp = np.vstack([p.reshape(-1, 3) for p in pts if p.size])
    allp = allp[np.isfinite(allp).all(axis=1)]
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    span = hi - lo
    floor = max(float(span.max()) * 1e-3, 1.0)
    pad = np.maximum(span, floor) - span
    lo, hi = lo - pad / 2, hi + pad / 2
    ax.set_xlim3d(lo[0], hi[0])
    ax.set_ylim3d(lo[1], hi[1])
    ax.set_zlim3d(lo[2], hi[2])
    ax.set_box_aspect((hi[0] - lo[0], hi[1] - lo[1], (hi[2] - lo[2]) * z_exaggeration))


def figure3d(
    result,
    ax=None,
    every: int = 1,
    legend: bool = True,
    title: str | None = None,
    resolution: int = 24,
    z_exaggeration: float = 1.0,
    cmap: str = "viridis",
):
    """An mplot3d view of a 3-D run: tracks, SGC, reference path and obstacle surfaces.

    Parameters
    ----------
    result : Result
        A 3-D run, or anything with its attributes.
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        A 3-D Axes to draw on (``projection="3d"``); a new figure if None.
    every : int
        Plot every `every`-th recorded frame of the tracks.
    legend : bool
        Draw the legend.
    title : str, optional
        Defaults to the scenario's ``"name: description"``; ``""`` draws none.
    resolution : int
        Mesh resolution of the round surfaces.
    z_exaggeration : float
        The box's z side is the altitude range times this (1: the true proportions,
        which flatten a long flight); the z label says so when it is not 1.
    cmap : str
        The colour map of the obstacles' top altitudes, as in :func:`top_view`.

    Returns
    -------
    Axes3D
        The Axes, with one ``Poly3DCollection`` per obstacle (a sphere's mesh, a
        cylinder's, cuboid's or prism's walls, floor and ceiling; a radar's critical
        sphere) and a radar's danger sphere as a wireframe; the limits just hold what is
        drawn, and the box has the proportions of those limits.

    Raises
    ------
    ValueError
        For a 2-D result, an obstacle kind not of a 3-D world, or an Axes that is not 3-D.
    """
    P = _check3d(result, "figure3d")[::every]
    obs = _obstacles(result)
    if ax is None:
        fig = _plt().figure(figsize=(10, 8), dpi=110)
        ax = fig.add_subplot(projection="3d")
    elif getattr(ax, "name", "") != "3d":
        raise ValueError('figure3d: needs a 3-D Axes (add_subplot(projection="3d"))')
    # The limits are set once, from everything drawn: mplot3d's autoscaling after each
    # artist now and then warned of an overflow here (matplotlib 3.11, cause not found).
    ax.set_autoscale_on(False)
    pts = _draw_solids(ax, obs, _tops(obs), _plt().get_cmap(cmap), resolution)
    path, sgc = _points(result, "path"), _points(result, "sgc")
    if path.size:
        ax.plot(*path.T, color="k", lw=0.8, ls="--", label="reference path", gid="path")
    _uav_lines(ax, P, None, (0, 1, 2))
    ax.plot(*sgc.T, color="k", lw=0.6, alpha=0.6, label="SGC", gid="sgc")
    _ends(ax, result, P, (0, 1, 2))
    goal = _goal(result)
    _honest_box(
        ax, [*pts, P, path, sgc, *([goal[None]] if goal is not None else [])], z_exaggeration
    )
    ax.set_xlabel("x (ft)")
    ax.set_ylabel("y (ft)")
    ax.set_zlabel("z (ft)" if z_exaggeration == 1 else f"z (ft, ×{z_exaggeration:g})")
    _finish(ax, result, title, legend)
    return ax


def overview(result, every: int = 1, title: str | None = None, cmap: str = "viridis"):
    """The top view over the altitude profile, one figure (issue 27).

    Parameters
    ----------
    result : Result
        A 3-D run, or anything with its attributes.
    every : int
        Plot every `every`-th recorded frame.
    title : str, optional
        The figure's title; defaults to the scenario's ``"name: description"``.
    cmap : str
        The colour map of the obstacles' top altitudes (one colour bar, by the top view).

    Returns
    -------
    matplotlib.figure.Figure
        Its two Axes: :func:`top_view` above, :func:`altitude_profile` below.

    Raises
    ------
    ValueError
        For a 2-D result.
    """
    _check3d(result, "overview")
    fig, (top, side) = _plt().subplots(
        2, 1, figsize=(9, 11), dpi=110, gridspec_kw={"height_ratios": [2, 1]}
    )
    top_view(result, ax=top, every=every, title="", cmap=cmap)
    altitude_profile(result, ax=side, every=every, title="", legend=False, cmap=cmap)
    text = _title(result, title)
    if text:
        fig.suptitle(text[:110], fontsize=10)
    return fig


__all__ = [
    "KINDS",
    "along_track",
    "altitude_profile",
    "column",
    "figure3d",
    "flight_path",
    "footprint",
    "obstacle_faces",
    "overview",
    "silhouette",
    "top_view",
    "vertical_extent",
]
