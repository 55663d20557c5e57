"""Figures: trajectories over the field, zooms, time histories, potential fields,
comparisons of several runs, and animations of a run.

Every drawing function takes an optional matplotlib ``Axes`` (``axes=`` for the four
panels of :func:`time_series`), draws on it rather than on a new figure, and returns
what it drew on, so figures compose. :func:`animate` writes a file instead.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._mpl import _plt, run_title
from .result import Result


def _ax(ax):
    if ax is not None:
        return ax
    plt = _plt()
    _, ax = plt.subplots(figsize=(9, 8), dpi=110)
    return ax


def _shape_outline(shape, n: int = 256) -> np.ndarray:
    if isinstance(shape, _core.Circle):
        c, r = np.asarray(shape.center), shape.radius
        a = np.linspace(0, 2 * math.pi, n)
        return c + r * np.c_[np.cos(a), np.sin(a)]
    if isinstance(shape, _core.Ellipse):
        c, (a_, b_), th = np.asarray(shape.center), shape.semi_axes, shape.angle
        a = np.linspace(0, 2 * math.pi, n)
        loc = np.c_[a_ * np.cos(a), b_ * np.sin(a)]
        rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
        return c + loc @ rot.T
    v = np.asarray(shape.vertices)
    return np.vstack([v, v[:1]])


def _obstacle_shapes(scenario) -> list[dict[str, Any]]:
    from .scenario import Scenario

    if scenario is None:
        return []
    sc = scenario if isinstance(scenario, Scenario) else Scenario.from_dict(scenario)
    return sc.obstacles()


def draw_obstacles(
    ax,
    scenario,
    result: Result | None = None,
    labels: bool = True,
    popups: bool = True,
    moving: bool = True,
):
    """Danger and critical areas, no-fly polygons, pop-ups (circle and oval).

    The ovals come from the "popup" events of `result`; ``popups=False`` leaves the
    pop-up threats out (:func:`animate` draws them when they appear), ``moving=False``
    the moving obstacles (:func:`draw_changes` draws them where they were). Returns `ax`.
    """
    for o in _obstacle_shapes(scenario):
        if (o["popup"] and not popups) or (o.get("moving") and not moving):
            continue
        if o["danger"] is not None:
            xy = _shape_outline(o["danger"])
            ax.fill(*xy.T, color="#f4c542", alpha=0.18, lw=0)
            ax.plot(*xy.T, color="#c9971a", lw=0.8, ls="--")
        xy = _shape_outline(o["shape"])
        if o["popup"]:
            ax.fill(*xy.T, color="#d62728", alpha=0.35, lw=0)
            ax.plot(*xy.T, color="#d62728", lw=1.0)
        else:
            color = "#7f7f7f" if o["kind"] == "polygon" else "#b22222"
            ax.fill(*xy.T, color=color, alpha=0.45, lw=0)
            ax.plot(*xy.T, color=color, lw=0.8)
        if labels and o["name"]:
            c = np.mean(xy, axis=0)
            ax.annotate(o["name"], c, ha="center", va="center", fontsize=7)
    if result is not None and popups:
        for v in result.popup_ovals():
            xy = _shape_outline(v["shape"])
            ax.plot(*xy.T, color="#d62728", lw=1.0, ls=":")
            off, seen = v["offset"], np.flatnonzero(v["visible"])
            if np.any(off) and len(seen):
                # A moving threat's oval moves with it: drawn where it was detected and
                # where it was at the last frame it acted, each marked with its time.
                end = xy + off[seen[-1]]
                ax.plot(*end.T, color="#d62728", lw=1.0, ls=":")
                for where, t in ((xy, v["t"]), (end, float(result.t[seen[-1]]))):
                    ax.annotate(f"oval, t = {t:.0f} s", where.mean(axis=0), fontsize=6,
                                color="#d62728", ha="center")  # fmt: skip
    return ax


def draw_changes(ax, result: Result, ghosts: int = 6):
    """What changed in flight: each moving or added obstacle drawn where it was at a
    few frames (fainter the earlier), its centre's track dotted, and the SGC marked
    where a relocation (R) or a formation change (F) began. Returns `ax`."""
    for tr in result.obstacle_tracks():
        off, vis = tr["offset"], tr["visible"]
        added = tr["popup"] and not np.any(off) and tr["label"] not in _scenario_labels(result)
        if not (np.any(off) or added) or not vis.any():
            continue
        base = _shape_outline(tr["shape"])
        idx = np.flatnonzero(vis)
        picks = idx[np.linspace(0, len(idx) - 1, min(ghosts, len(idx))).astype(int)]
        for j, f in enumerate(picks):
            xy = base + off[f]
            a = 0.15 + 0.6 * (j + 1) / len(picks)
            ax.fill(*xy.T, color="#9467bd", alpha=0.25 * a, lw=0)
            ax.plot(*xy.T, color="#9467bd", lw=0.8, alpha=a)
        c = base.mean(axis=0) + off[idx]
        ax.plot(*c.T, color="#9467bd", lw=0.6, ls=":")
        ax.annotate(tr["label"], c[-1], fontsize=7, color="#9467bd")
    for e in result.events:
        if e.kind in ("relocate", "formation"):
            i = min(int(np.searchsorted(result.t, e.t)), len(result.t) - 1)
            ax.scatter(*result.sgc[i], marker="*", s=90, color="#ff7f0e", zorder=4)
            ax.annotate(
                "R" if e.kind == "relocate" else "F",
                result.sgc[i],
                xytext=(5, -10),
                textcoords="offset points",
                color="#ff7f0e",
            )
    return ax


def draw_zones(ax, result: Result):
    """The `[[zone]]`s (docs/decentralized.md): jamming dotted red, GPS denied dashed
    purple, each where it was when it began to act and, if it moved, where it was when
    it stopped, labelled with those times unless it acted for the whole run. Returns
    `ax`."""
    from ._information import zone_spans

    full = (float(result.t[0]), float(result.t[-1])) if result.t.size else None
    for z in zone_spans(result):
        if z["span"] is None:
            continue
        jam = z["effect"] == "jamming"
        color, ls = ("#d62728", ":") if jam else ("#9467bd", "--")
        base = _shape_outline(z["shape"])
        v = np.asarray(z["velocity"], dtype=float)
        moving = bool(np.any(v))
        times = z["span"] if moving else z["span"][:1]
        for k, t in enumerate(times):
            xy = base + v * (t - z["t_ref"])
            ax.fill(*xy.T, color=color, alpha=0.06, lw=0)
            ax.plot(*xy.T, color=color, lw=1.0, ls=ls)
            what = "jamming" if jam else "GPS denied"
            when = "" if z["span"] == full and not moving else f", t = {t:.0f} s"
            if k == 0 or moving:
                ax.annotate(f"{z['label']} ({what}{when})", xy.mean(axis=0), fontsize=7,
                            color=color, ha="center")  # fmt: skip
    return ax


def _scenario_labels(result: Result) -> set[str]:
    n = len((result.scenario or {}).get("obstacle", []))
    return {o["label"] for o in result.meta.get("obstacles", [])[:n]}


def _scenario_title(result: Result, scenario) -> str:
    from .scenario import Scenario

    if isinstance(scenario, Scenario):
        return run_title(scenario.name, scenario.description)
    d = scenario if isinstance(scenario, Mapping) else result.scenario or {}
    return run_title(d.get("name", "scenario"), d.get("description", ""))


def draw_incidents(ax, result: Result) -> None:
    """Where each collision episode began (red ×) and each near miss began in the
    recorded frames (orange ○, at the pair's midpoint), with their counts in the legend."""
    from ._incidents import collision_marks, near_miss_marks

    hits = collision_marks(result)
    near, total = near_miss_marks(result)
    if near:
        shown = "" if total == len(near) else f", first {len(near)} shown"
        ax.scatter(
            [m["x"] for m in near],
            [m["y"] for m in near],
            s=40,
            facecolors="none",
            edgecolors="#ff8c00",
            linewidths=1.2,
            zorder=4,
            label=f"near miss ({total} in the frames{shown})",
        )
    if hits:
        ax.scatter(
            [m["x"] for m in hits],
            [m["y"] for m in hits],
            s=60,
            marker="x",
            color="#d62728",
            linewidths=2,
            zorder=5,
            label=f"collision ({len(hits)} episode(s))",
        )


def _final_active(result: Result, P: np.ndarray) -> np.ndarray:
    """The last frame's positions of the UAVs still in the swarm (all, if none is)."""
    act = np.asarray(result.active)
    if act.ndim == 2 and act.shape[0] and act.shape[1] == P.shape[1] and act[-1].any():
        return P[-1][act[-1]]
    return P[-1]


def trajectories(
    result: Result,
    ax=None,
    scenario=None,
    every: int = 1,
    legend: bool = True,
    title: str | None = None,
):
    """The UAVs' tracks, the path(s) and the SGC, with start (S) and end (G) marked;
    moving and added obstacles, relocations and formation changes drawn too.

    G sits at the mean final position of the UAVs still in the swarm (failed UAVs stop
    where they fail). `title` defaults to ``"name: description"`` of the run's scenario
    (the name alone when the description is empty); ``title=""`` draws none.

    A 3-D result (positions (T, N, 3)) is drawn by :func:`swarmsmc.plot3d.top_view`
    (its obstacles from ``result.meta["obstacles"]``; `scenario` is not used).
    """
    if np.shape(result.positions)[-1:] == (3,):
        from . import plot3d

        return plot3d.top_view(result, ax=ax, every=every, legend=legend, title=title)
    ax = _ax(ax)
    sc = scenario if scenario is not None else (result.scenario or None)
    draw_obstacles(ax, sc, result, moving=False)
    draw_changes(ax, result)
    draw_zones(ax, result)
    if result.path.size:
        ax.plot(*result.path.T, color="k", lw=0.8, ls="--", label="reference path")
    P = result.positions[::every]
    n = P.shape[1]
    cmap = _plt().get_cmap("tab10")
    for i in range(n):
        ax.plot(
            P[:, i, 0],
            P[:, i, 1],
            lw=0.9,
            color=cmap(i % 10),
            label=f"UAV {i}" if n <= 10 else None,
        )
    ax.plot(*result.sgc.T, color="k", lw=0.6, alpha=0.6, label="SGC")
    draw_incidents(ax, result)
    ax.scatter(*P[0].T, s=25, facecolors="none", edgecolors="k", zorder=3)
    ax.scatter(*P[-1].T, s=25, facecolors="none", edgecolors="tab:green", zorder=3)
    ax.annotate(
        "S",
        P[0].mean(axis=0),
        xytext=(6, 6),
        textcoords="offset points",
        fontsize=10,
        weight="bold",
    )
    ax.annotate(
        "G",
        _final_active(result, P).mean(axis=0),
        xytext=(6, 6),
        textcoords="offset points",
        fontsize=10,
        weight="bold",
        color="tab:green",
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (ft)")
    ax.set_ylabel("y (ft)")
    text = _scenario_title(result, sc) if title is None else title
    if text:
        ax.set_title(text[:110], fontsize=9)
    if legend:
        ax.legend(fontsize=7, loc="best")
    return ax


def zoom(
    result: Result, center, half_width: float, ax=None, scenario=None, title: str | None = None
):
    """A close-up of the tracks around `center` (Figs 9 to 12)."""
    ax = trajectories(result, ax=ax, scenario=scenario, legend=False, title="")
    ax.set_aspect("equal", adjustable="box")
    cx, cy = center
    ax.set_xlim(cx - half_width, cx + half_width)
    ax.set_ylim(cy - half_width, cy + half_width)
    if title:
        ax.set_title(title)
    return ax


def time_series(
    result: Result, axes: Sequence | None = None, g: float = 32.174, limits: dict | None = None
):
    """‖s‖, u1, u2 and V against time, with the limits marked. Returns the 4 Axes.
    For a double integrator the controls are the inertial (u_x, u_y), and the limit
    drawn is a_max (‖u‖ ≤ a_max)."""
    from .physics import accel_limits, control_names

    plt = _plt()
    if axes is None:
        _, axes = plt.subplots(4, 1, figsize=(9, 9), dpi=110, sharex=True)
    sc = result._resolved_scenario()
    if sc is not None:
        u1, u2 = accel_limits(sc._d)
        lim = {"u1": u1, "u2": u2, "v": tuple(sc["vehicle.speed_range"])}
        names = tuple(f"{c} (ft/s²)" for c in control_names(sc["swarm.model"]))
    else:  # the paper's limits (§5.2)
        lim = {"u1": 1.5 * g, "u2": 3.0 * g, "v": (100.0, 300.0)}
        names = ("u1 (ft/s²)", "u2 (ft/s²)")
    lim.update(limits or {})
    t = result.t
    s = np.hypot(result.sliding[..., 0], result.sliding[..., 1])
    axes[0].semilogy(t, np.maximum(s, 1e-6), lw=0.7)
    axes[0].set_ylabel("‖s‖ (ft/s)")
    for k, (name, key) in enumerate(zip(names, ("u1", "u2"), strict=True)):
        a = axes[1 + k]
        a.plot(t, result.controls[..., k], lw=0.7)
        for sgn in (-1, 1):
            a.axhline(sgn * lim[key], color="r", ls="--", lw=0.8)
        a.set_ylabel(name)
    axes[3].plot(t, result.speeds, lw=0.7)
    for v in lim["v"]:
        axes[3].axhline(v, color="r", ls="--", lw=0.8)
    axes[3].set_ylabel("V (ft/s)")
    axes[3].set_xlabel("t (s)")
    return axes


def potential_field(scenario, ax=None, goal=None, resolution: int = 220, clip: float | None = None):
    """Filled contours of the goal (attractive) plus obstacle (eq. 33) potential (Fig. 5)."""
    from .scenario import Scenario

    ax = _ax(ax)
    sc = scenario if isinstance(scenario, Scenario) else Scenario.resolve(scenario)
    (x0, y0), (x1, y1) = sc.bounds()
    xs = np.linspace(x0, x1, resolution)
    ys = np.linspace(y0, y1, resolution)
    X, Y = np.meshgrid(xs, ys)
    P = np.c_[X.ravel(), Y.ravel()]
    obs = [o for o in sc.obstacles() if not o["popup"]]
    if obs:
        e, _ = _core.obstacle_potential(
            P,
            [o["shape"] for o in obs],
            eta=np.array([o["eta"] for o in obs]),
            influence=np.array([o["influence"] for o in obs]),
        )
    else:
        e = np.zeros(len(P))
    m = sc["mission"]
    goal = goal if goal is not None else (m["goal"] if m else None)
    k = (m or {}).get("tracking_gain", 0.1) if m else 0.1
    att = 0.5 * k * np.hypot(P[:, 0] - goal[0], P[:, 1] - goal[1]) ** 2 if goal is not None else 0.0
    # Scale the attraction so both parts show on one colour scale.
    att_n = att / max(np.max(att), 1e-12) if goal is not None else 0.0
    obs_n = np.log1p(e / max(np.percentile(e[e > 0], 50), 1e-12)) if np.any(e > 0) else 0.0
    Z = (att_n + 0.5 * obs_n) if goal is not None else obs_n
    # Neither a goal nor an obstacle: a flat field of zeros (a scalar until broadcast).
    Z = np.broadcast_to(np.asarray(Z, dtype=float), (P.shape[0],)).reshape(X.shape)
    if clip is not None:
        Z = np.minimum(Z, clip)
    cs = ax.contourf(X, Y, Z, levels=40, cmap="viridis")
    _plt().colorbar(cs, ax=ax, label="goal + obstacle potential (normalised)")
    draw_obstacles(ax, sc, labels=False)
    if goal is not None:
        ax.plot(*goal, marker="*", color="w", ms=14, mec="k")
    ax.set_aspect("equal")
    ax.set_xlabel("x (ft)")
    ax.set_ylabel("y (ft)")
    ax.set_title("Potential field (Fig. 5)")
    return ax


# -- comparisons ----------------------------------------------------------------------


def _nearest_neighbour(res: Result, chunk: int = 4096) -> np.ndarray:
    """The smallest distance between two active UAVs at each recorded frame (NaN: < 2)."""
    P, act = res.positions, np.asarray(res.active, dtype=bool)
    T, n = P.shape[:2]
    out = np.full(T, np.nan)
    if n < 2:
        return out
    step = max(1, chunk // max(n * n // 64, 1))
    iu = np.triu_indices(n, 1)
    for a in range(0, T, step):
        p, m = P[a : a + step], act[a : a + step]
        d = np.hypot(*(p[:, :, None] - p[:, None]).transpose(3, 0, 1, 2))[:, iu[0], iu[1]]
        ok = m[:, iu[0]] & m[:, iu[1]]
        d = np.where(ok, d, np.inf)
        mn = d.min(axis=1) if d.shape[1] else np.full(len(d), np.inf)
        out[a : a + step] = np.where(np.isfinite(mn), mn, np.nan)
    return out


def _sliding_max(res: Result) -> np.ndarray:
    s = np.hypot(res.sliding[..., 0], res.sliding[..., 1])
    s = np.where(np.asarray(res.active, dtype=bool), s, 0.0)
    return np.maximum(s.max(axis=1) if s.size else s, 1e-6)


def _mean_speed(res: Result) -> np.ndarray:
    act = np.asarray(res.active, dtype=bool)
    v = np.where(act, res.speeds, 0.0).sum(axis=1)
    return v / np.maximum(act.sum(axis=1), 1)


# metric -> (function of a Result, y label, log scale)
_SERIES = {
    "tracking_error": (lambda r: r.tracking_error(), "‖SGC − reference‖ (ft)", False),
    "sliding": (_sliding_max, "max_i ‖s_i‖ (ft/s)", True),
    "speed": (_mean_speed, "mean V (ft/s)", False),
    "nearest": (_nearest_neighbour, "closest pair of UAVs (ft)", False),
}
# metric -> (MinDistances field, y label)
_BARS = {
    "min_inter_uav": ("inter_uav", "min distance to another UAV (ft)"),
    "min_known_obstacle": ("known_obstacle", "min distance to a known obstacle (ft; < 0: inside)"),
    "min_popup": ("popup", "min distance to a pop-up threat (ft; < 0: inside)"),
}
COMPARE_METRICS = (*_SERIES, *_BARS)


def _run_name(r: Result) -> str:
    sc = r.scenario
    return str(sc.get("name") or "") if isinstance(sc, dict) else ""


def compare(
    results: Sequence[Result],
    labels: Sequence[str] | None = None,
    ax=None,
    metric: str = "tracking_error",
    reference: Mapping[str, Sequence[float]] | None = None,
):
    """Several runs side by side on one Axes; returns the Axes.

    Time histories, one line per run: ``"tracking_error"`` (‖SGC − reference‖),
    ``"sliding"`` (the largest ‖s_i‖, log scale), ``"speed"`` (mean V of the active
    UAVs), ``"nearest"`` (the closest pair of active UAVs at each recorded frame).

    Table 1 minima, a group of bars per UAV and a bar per run: ``"min_inter_uav"``,
    ``"min_known_obstacle"``, ``"min_popup"`` (the field names ``"inter_uav"`` etc. work
    too). `reference` adds hatched bars for other numbers, e.g. the paper's::

        from swarmsmc.reproduce import PAPER_TABLE1
        compare([res], ["swarmsmc"], metric="min_popup",
                reference={"paper": PAPER_TABLE1["popup"]})

    A NaN minimum (no such obstacle) leaves its bar out. The obstacle minima are signed:
    a bar below 0 is a UAV that went inside, as deep as the bar is long; the axis then
    has a line at 0 marked "inside".
    """
    results = list(results)
    if not results and not reference:
        raise ValueError("compare: give at least one Result")
    if labels is None:
        labels = [_run_name(r) or f"run {i + 1}" for i, r in enumerate(results)]
    labels = [str(x) for x in labels]
    if len(labels) != len(results):
        raise ValueError(f"compare: {len(results)} result(s) but {len(labels)} label(s)")
    key = {f: f"min_{f}" for f in ("inter_uav", "known_obstacle", "popup")}.get(metric, metric)
    if key not in COMPARE_METRICS:
        raise ValueError(
            f"compare: unknown metric {metric!r}; choose one of {', '.join(COMPARE_METRICS)}"
        )
    if reference and key in _SERIES:  # (before a figure is opened, which would be left)
        raise ValueError("compare: reference= only applies to the Table 1 metrics")
    ax = _ax(ax)
    if key in _SERIES:
        _compare_series(ax, results, labels, key)
    else:
        _compare_bars(ax, results, labels, key, reference)
    ax.legend(fontsize=8, loc="best")
    return ax


def _compare_series(ax, results: list[Result], labels: list[str], key: str) -> None:
    """:func:`compare`'s time histories: one line per run of the metric `key`."""
    fn, ylabel, log = _SERIES[key]
    for r, lab in zip(results, labels, strict=True):
        y = np.asarray(fn(r), dtype=float)
        ax.plot(r.t, y, lw=0.9, label=lab)
    if log:
        ax.set_yscale("log")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(ylabel)


def _compare_bars(ax, results: list[Result], labels: list[str], key: str, reference) -> None:
    """:func:`compare`'s Table 1 minima: a group of bars per UAV, a bar per run, then
    a hatched bar per `reference`; a line at 0 marked "inside" if a bar goes below."""
    field_, ylabel = _BARS[key]
    groups = [
        (lab, np.asarray(r.min_distances()[field_], float))
        for r, lab in zip(results, labels, strict=True)
    ]
    for lab, v in (reference or {}).items():
        groups.append((f"{lab}", np.asarray(v, float)))
    n = max(len(v) for _, v in groups)
    width = 0.8 / len(groups)
    x = np.arange(n)
    for k, (lab, v) in enumerate(groups):
        h = np.full(n, np.nan)
        h[: len(v)] = v
        keep = np.isfinite(h)
        is_ref = k >= len(results)
        ax.bar(
            x[keep] - 0.4 + (k + 0.5) * width,
            h[keep],
            width=width,
            label=lab,
            color=None if is_ref else f"C{k % 10}",
            hatch="//" if is_ref else None,
            fill=not is_ref,
            edgecolor="0.3" if is_ref else None,
        )
    ax.set_xticks(x, [str(i) for i in x])
    ax.set_xlabel("UAV")
    ax.set_ylabel(ylabel)
    if any(np.nanmin(v, initial=np.inf) < 0 for _, v in groups):
        ax.axhline(0.0, color="k", lw=0.8)
        ax.annotate(
            "inside (minus the depth)",
            (0.01, 0.0),
            xycoords=("axes fraction", "data"),
            va="top",
            fontsize=8,
        )


# -- animation ------------------------------------------------------------------------


def _popup_schedule(result: Result, scenario) -> list[dict[str, Any]]:
    """Per detected pop-up: detection time, the circle's and the oval's outlines where
    they are at detection, and their translations from there at each recorded frame
    (``circle_offset``, ``oval_offset``, (T, 2); zero unless the threat moves: its oval
    moves with it, as in the physics)."""
    obs = _obstacle_shapes(scenario)
    tracks = result.obstacle_tracks() if result.meta.get("obstacles") else []
    ovals = {v["t"]: v for v in result.popup_ovals()} if tracks else {}
    zero = np.zeros((len(result.t), 2))
    out = []
    for e in result.events:
        if e.kind != "popup":
            continue
        d = e.detail
        k = d.get("obstacle")
        c_off = zero
        if k is not None and k < len(obs):
            circle = _shape_outline(obs[k]["shape"])
            if k < len(tracks):
                at = result._tracks_at(np.asarray([e.t]))[k]["offset"][0]
                circle = circle + at
                c_off = tracks[k]["offset"] - at
        else:
            circle = _shape_outline(_core.Circle(d["center"], float(min(d["semi_axes"]))))
        oval, o_off = None, zero
        if d.get("reshaped"):
            oval = _shape_outline(_core.Ellipse(d["center"], d["semi_axes"], d["angle"]))
            if e.t in ovals:
                o_off = ovals[e.t]["offset"]
        out.append(
            {
                "t": e.t,
                "name": d.get("name", ""),
                "circle": circle,
                "oval": oval,
                "circle_offset": c_off,
                "oval_offset": o_off,
            }
        )
    return out


def _frame_indices(T: int, max_frames: int) -> np.ndarray:
    return np.unique(np.linspace(0, T - 1, min(T, max_frames)).round().astype(int))


def _rgba(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba()).copy()


def _backdrop(rgba: np.ndarray):
    """An artist that paints a rendered RGBA picture over the whole figure, pixel for
    pixel (much cheaper per frame than ``figimage``, which resamples)."""
    from matplotlib.artist import Artist

    im = np.ascontiguousarray(rgba[::-1])

    class _Backdrop(Artist):
        def draw(self, renderer):
            gc = renderer.new_gc()
            renderer.draw_image(gc, 0, 0, im)
            gc.restore()

    art = _Backdrop()
    art.set_zorder(-10)
    return art


def _gif_writer(fps: int, palette_rgb: np.ndarray):
    """A PillowWriter that maps every frame onto one palette, made from a frame that
    shows everything. Adaptive quantisation of each frame costs more than drawing it."""
    from matplotlib import animation
    from PIL import Image

    pal = Image.fromarray(palette_rgb).quantize(256, method=Image.Quantize.MEDIANCUT)

    class _Writer(animation.PillowWriter):
        def grab_frame(self, **savefig_kwargs):
            super().grab_frame(**savefig_kwargs)
            frames = getattr(self, "_frames", None)
            if frames:
                im = frames[-1].convert("RGB")
                frames[-1] = im.quantize(palette=pal, dither=Image.Dither.NONE)

    return _Writer(fps=fps)


def _animate_checks(result: Result, path, fps: int, max_frames: int, trail: int):
    """:func:`animate`'s refusals, all before any work: a 3-D run, a suffix other than
    .gif or .mp4, an .mp4 without ffmpeg, bad counts, no frames. Returns the path and
    its lower-case suffix."""
    if getattr(result, "dimension", 2) == 3:
        from ._core import ScenarioError

        raise ScenarioError(
            "animate: world.dimension = 3: the animation draws 2-D runs only; "
            "swarmsmc.plot3d has the top view, altitude profile and 3-D view"
        )
    from matplotlib import animation

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"animate: {path.name}: write a .gif or an .mp4")
    if suffix == ".mp4" and not animation.FFMpegWriter.isAvailable():
        raise RuntimeError("ffmpeg not found: install ffmpeg or write a .gif")
    if fps <= 0 or max_frames < 1 or trail < 0:
        raise ValueError("animate: fps and max_frames must be positive, trail >= 0")
    if len(result.t) == 0:
        raise ValueError("animate: the result has no recorded frames")
    return path, suffix


def _anim_axes(px: int, dpi: int):
    """A new Agg figure `px` pixels square and its Axes, at the animation's place."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(px / dpi, px / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig, fig.add_axes((0.12, 0.08, 0.84, 0.86))


def _set_view(ax, c, h) -> None:
    """A square view of half-width `h` (ft) centred on `c`."""
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlim(c[0] - h, c[0] + h)
    ax.set_ylim(c[1] - h, c[1] + h)


def _anim_view(result: Result, P: np.ndarray, act: np.ndarray, sc, pops) -> tuple:
    """The centre and half-width of a square view around the whole flight, the path
    and every obstacle outline (the pop-ups' circles and ovals too)."""
    pts = [P[act].reshape(-1, 2) if act.any() else P.reshape(-1, 2)]
    if result.path.size:
        pts.append(result.path)
    for o in _obstacle_shapes(sc):
        pts.append(_shape_outline(o["danger"] or o["shape"], 32))
    pts += [p["circle"] for p in pops] + [p["oval"] for p in pops if p["oval"] is not None]
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    return (lo + hi) / 2, max(float((hi - lo).max()) / 2 * 1.05, 100.0)


def _anim_static(result: Result, sc, px: int, dpi: int, mid, half: float, follow):
    """The static layer: obstacles, path, axes and title. Without `follow` it is
    rendered once, and the frames draw on a bare Axes laid over that picture. Returns
    the figure and the Axes to animate."""
    fig, ax = _anim_axes(px, dpi)
    draw_obstacles(ax, sc, labels=False, popups=False)
    if result.path.size:
        ax.plot(*result.path.T, color="k", lw=0.6, ls="--", alpha=0.7)
    name = sc.get("name", "") if isinstance(sc, dict) else getattr(sc, "name", "")
    if name:
        ax.set_title(str(name), fontsize=10)
    ax.set_xlabel("x (ft)", fontsize=8)
    ax.set_ylabel("y (ft)", fontsize=8)
    ax.tick_params(labelsize=7)
    _set_view(ax, mid, half)
    if follow is None:
        # Render it once, then animate on a bare Axes laid over that picture.
        background = _rgba(fig)
        fig, ax = _anim_axes(px, dpi)
        fig.add_artist(_backdrop(background))
        ax.set_axis_off()
        _set_view(ax, mid, half)
    return fig, ax


def _popup_artists(ax, pops) -> tuple[list, list]:
    """Each pop-up's filled circle and dotted oval: ``(t, circle artists, oval
    artists)`` per pop-up, and ``(artist, outline at detection, (T, 2) translation)``
    for each artist of a moving threat."""
    pop_art = []
    moved = []  # (artist, outline at detection, (T, 2) translation): moving threats
    for p in pops:
        (c_fill,) = ax.fill(*p["circle"].T, color="#d62728", alpha=0.45, lw=0)
        if np.any(p["circle_offset"]):
            moved.append((c_fill, p["circle"], p["circle_offset"]))
        o_art = []
        if p["oval"] is not None:
            (o_fill,) = ax.fill(*p["oval"].T, color="#d62728", alpha=0.12, lw=0)
            (o_line,) = ax.plot(*p["oval"].T, color="#d62728", lw=0.8, ls=":")
            o_art = [o_fill, o_line]
            if np.any(p["oval_offset"]):
                moved += [(a, p["oval"], p["oval_offset"]) for a in o_art]
        pop_art.append((p["t"], [c_fill], o_art))
    return pop_art, moved


def _frame_painter(ax, result: Result, P, act, idx, pops, follow):
    """The frame's artists (pop-ups, trails, UAVs, failed UAVs, SGC, clock) and
    ``show(k, t, sel, all_popups=False)``, which sets them to frame ``idx[k]``."""
    from matplotlib.collections import LineCollection

    pop_art, moved = _popup_artists(ax, pops)
    cmap = _plt().get_cmap("tab10")
    colors = [cmap(i % 10) for i in range(P.shape[1])]
    trails = LineCollection([], colors=colors, linewidths=0.8, alpha=0.8)
    ax.add_collection(trails, autolim=False)
    heads = ax.scatter(P[0, :, 0], P[0, :, 1], s=12, c=colors, zorder=4)
    (dead,) = ax.plot([], [], "x", color="0.4", ms=5, zorder=4)
    (sgc,) = ax.plot([], [], "+", color="k", ms=8, mew=1.2, zorder=5)
    clock = ax.text(
        0.02,
        0.97,
        "",
        transform=ax.transAxes,
        va="top",
        fontsize=9,
        bbox={"facecolor": "w", "alpha": 0.7, "lw": 0},
    )

    def show(k: int, t: float, sel: np.ndarray, all_popups: bool = False) -> None:
        i = idx[k]
        trails.set_segments(list(P[sel].transpose(1, 0, 2)) if len(sel) > 1 else [])
        a = act[i]
        heads.set_offsets(P[i][a] if a.any() else np.zeros((0, 2)))
        heads.set_facecolors([c for c, on in zip(colors, a, strict=True) if on])
        dead.set_data(P[i][~a, 0], P[i][~a, 1])
        sgc.set_data([result.sgc[i, 0]], [result.sgc[i, 1]])
        earlier = float(result.t[idx[k - 1]]) if k > 0 else -math.inf
        for t0, circ, oval in pop_art:
            for art in circ:
                art.set_visible(all_popups or t >= t0)
            for art in oval:
                art.set_visible(all_popups or earlier >= t0)
        for art, base, off in moved:
            xy = base + off[i]
            if hasattr(art, "set_xy"):
                art.set_xy(xy)
            else:
                art.set_data(xy[:, 0], xy[:, 1])
        clock.set_text(f"t = {t:7.1f} s")
        if follow is not None:
            _set_view(ax, result.sgc[i], float(follow))

    return show


def _write_frames(fig, path: Path, suffix: str, fps: int, dpi: int, result, idx, trail, show):
    """Grabs every frame of `idx` (each with its trail) into `path`, written whole or
    not at all: a .gif on one palette, from a frame that shows every colour; an .mp4
    through ffmpeg."""
    from matplotlib import animation

    from ._io import replacing

    if suffix == ".gif":
        # One palette for every frame, from a frame that shows every colour.
        show(len(idx) - 1, float(result.t[-1]), idx, all_popups=True)
        writer = _gif_writer(fps, _rgba(fig)[..., :3])
    else:
        writer = animation.FFMpegWriter(fps=fps)
    with replacing(path) as tmp, writer.saving(fig, str(tmp), dpi=dpi):
        for k, i in enumerate(idx):
            sel = idx[max(0, k - trail) : k + 1] if trail else idx[k : k + 1]
            show(k, float(result.t[i]), sel)
            writer.grab_frame()


def animate(
    result: Result,
    path,
    scenario=None,
    fps: int = 20,
    max_frames: int = 300,
    trail: int = 60,
    follow: float | None = None,
    size: float = 6.0,
    dpi: int = 80,
) -> Path:
    """Writes an animation of the swarm flying the field to `path`; returns the path.

    The known obstacles are drawn throughout; each pop-up threat appears at the time of
    its "popup" event, first as its circle, then (from the next frame on) with the oval
    that replaced it (eq. 36, from the event detail). Each UAV leaves a trail of its
    last `trail` frames; failed UAVs turn into grey crosses; the SGC is a black plus.

    The recorded frames are subsampled evenly to at most `max_frames`. `follow`, a
    half-width in ft, keeps the view on the SGC instead of the whole field (slower: the
    axes are redrawn every frame). The frame is ``size * dpi`` pixels square.

    A ``.gif`` is written with matplotlib's Pillow writer (Pillow comes with
    matplotlib). An ``.mp4`` needs ffmpeg, through ``FFMpegWriter``: without it
    (``matplotlib.animation.FFMpegWriter.isAvailable()`` is False) this raises
    ``RuntimeError("ffmpeg not found: install ffmpeg or write a .gif")`` before any work
    is done. Other suffixes raise ``ValueError``. A 3-D run is refused
    (``ScenarioError``): :mod:`swarmsmc.plot3d` draws it.
    """
    path, suffix = _animate_checks(result, path, fps, max_frames, trail)
    sc = scenario if scenario is not None else (result.scenario or None)
    idx = _frame_indices(len(result.t), max_frames)
    P = np.asarray(result.positions)
    act = np.asarray(result.active, dtype=bool)
    pops = _popup_schedule(result, sc)
    # Even pixel sizes keep video encoders happy.
    px = 2 * round(size * dpi / 2)
    mid, half = _anim_view(result, P, act, sc, pops)
    fig, ax = _anim_static(result, sc, px, dpi, mid, half, follow)
    show = _frame_painter(ax, result, P, act, idx, pops, follow)
    _write_frames(fig, path, suffix, fps, dpi, result, idx, trail, show)
    return path


def save(fig_or_ax, path) -> None:
    """Saves the figure that holds `fig_or_ax` and closes it. The file is written whole
    or not at all (a :class:`swarmsmc.WriteError` leaves the old one unchanged); its
    format comes from the suffix of `path`."""
    from ._io import replacing

    plt = _plt()
    fig = getattr(fig_or_ax, "figure", fig_or_ax)
    if isinstance(fig_or_ax, np.ndarray | list | tuple):
        fig = np.ravel(fig_or_ax)[0].figure
    try:
        fig.tight_layout()
        # the temporary file has the same suffix; without one, matplotlib's default format
        fmt = Path(path).suffix[1:].lower() or plt.rcParams["savefig.format"]
        with replacing(path) as tmp:
            fig.savefig(tmp, format=fmt)
    finally:
        plt.close(fig)


__all__ = [
    "COMPARE_METRICS",
    "animate",
    "compare",
    "draw_obstacles",
    "potential_field",
    "save",
    "time_series",
    "run_title",
    "trajectories",
    "zoom",
]
