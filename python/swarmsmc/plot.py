"""Figures: trajectories over the field, zooms, time histories, potential fields.

Every function takes an optional matplotlib ``Axes`` and returns the Axes it drew on,
so figures compose.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core
from .result import Result


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        try:
            matplotlib.use("Agg", force=False)
        except Exception:  # noqa: BLE001 - an interactive backend is fine too
            pass
    import matplotlib.pyplot as plt

    return plt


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


def draw_obstacles(ax, scenario, result: Result | None = None, labels: bool = True):
    """Danger and critical areas, no-fly polygons, pop-ups (circle and oval)."""
    for o in _obstacle_shapes(scenario):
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
    if result is not None:
        for e in result.events:
            if e.kind == "popup" and e.detail.get("reshaped"):
                d = e.detail
                ell = _core.Ellipse(d["center"], d["semi_axes"], d["angle"])
                xy = _shape_outline(ell)
                ax.plot(*xy.T, color="#d62728", lw=1.0, ls=":")
    return ax


def trajectories(result: Result, ax=None, scenario=None, every: int = 1, legend: bool = True):
    """The UAVs' tracks, the path and the SGC, with start (S) and end (G) marked."""
    ax = _ax(ax)
    sc = scenario if scenario is not None else (result.scenario or None)
    draw_obstacles(ax, sc, result)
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
            label=f"UAV {i + 1}" if n <= 10 else None,
        )
    ax.plot(*result.sgc.T, color="k", lw=0.6, alpha=0.6, label="SGC")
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
        P[-1].mean(axis=0),
        xytext=(6, 6),
        textcoords="offset points",
        fontsize=10,
        weight="bold",
        color="tab:green",
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (ft)")
    ax.set_ylabel("y (ft)")
    if legend:
        ax.legend(fontsize=7, loc="best")
    return ax


def zoom(
    result: Result, center, half_width: float, ax=None, scenario=None, title: str | None = None
):
    """A close-up of the tracks around `center` (Figs 9 to 12)."""
    ax = trajectories(result, ax=ax, scenario=scenario, legend=False)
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
    """‖s‖, u1, u2 and V against time, with the limits marked. Returns the 4 Axes."""
    plt = _plt()
    if axes is None:
        _, axes = plt.subplots(4, 1, figsize=(9, 9), dpi=110, sharex=True)
    lim = {"u1": 1.5 * g, "u2": 3.0 * g, "v": (100.0, 300.0)}
    sc = result.scenario or {}
    veh = sc.get("vehicle", {}) if isinstance(sc, dict) else {}
    if veh:
        lim["u1"] = veh.get("u1_max_g", 1.5) * g
        lim["u2"] = veh.get("u2_max_g", 3.0) * g
        lim["v"] = tuple(veh.get("speed_range", (100.0, 300.0)))
    lim.update(limits or {})
    t = result.t
    s = np.hypot(result.sliding[..., 0], result.sliding[..., 1])
    axes[0].semilogy(t, np.maximum(s, 1e-6), lw=0.7)
    axes[0].set_ylabel("‖s‖ (ft/s)")
    for k, (name, key) in enumerate((("u1 (ft/s²)", "u1"), ("u2 (ft/s²)", "u2"))):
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
    Z = np.asarray(Z).reshape(X.shape)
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


def save(fig_or_ax, path) -> None:
    """Saves the figure that holds `fig_or_ax` and closes it."""
    plt = _plt()
    fig = getattr(fig_or_ax, "figure", fig_or_ax)
    if isinstance(fig_or_ax, np.ndarray | list | tuple):
        fig = np.ravel(fig_or_ax)[0].figure
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


__all__ = ["draw_obstacles", "potential_field", "save", "time_series", "trajectories", "zoom"]
