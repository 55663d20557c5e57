"""Frames of an environment: the field (path, goal, obstacles where they are now, the
swarm) beside a close-up around the SGC, drawn with matplotlib's Agg canvas.

One figure is made per environment and kept: the static parts (the path, the fixed
obstacles, the goal, the axes) are drawn once into a cached background, and each frame
only moves the artists that change (``set_offsets``, ``set_xy``, ``set_data``) and
blits them over that background. The field view widens (and its background is drawn
again) only when a UAV flies out of it.
"""

from __future__ import annotations

import math
import os
import sys
from typing import Any

import numpy as np

from .. import _core
from ..plot import _shape_outline

RENDER_MODES = ("human", "rgb_array")
#: Frame size in pixels (width, height): the field and the close-up side by side.
FRAME_SIZE = (960, 480)
_DPI = 80
_NON_INTERACTIVE = ("agg", "pdf", "ps", "svg", "cairo", "pgf", "template")


def has_display() -> bool:
    """Whether a window can be opened ("human" mode): on Linux, DISPLAY or
    WAYLAND_DISPLAY is set; elsewhere assumed."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def render_metadata(
    cls_metadata: dict[str, Any], decision_dt: float, dimension: int = 2
) -> dict[str, Any]:
    """An environment's metadata: its frame rate (one frame per decision), and the
    render modes that can work here ("human" only where there is a display, and only
    in 2-D)."""
    modes = [m for m in RENDER_MODES if m != "human" or (has_display() and dimension == 2)]
    return {**cls_metadata, "render_modes": modes, "render_fps": 1.0 / decision_dt}


def check_render_mode(mode: Any) -> str | None:
    """`mode` if it is None or one of :data:`RENDER_MODES`; ``"human"`` also needs a
    display. Anything else is refused, naming the key."""
    if mode is None:
        return None
    if mode not in RENDER_MODES:
        raise _core.ScenarioError(
            f"render_mode: must be None or one of {', '.join(map(repr, RENDER_MODES))}, "
            f"got {mode!r}"
        )
    if mode == "human" and not has_display():
        raise _core.ScenarioError(
            "render_mode: 'human' needs a display (neither DISPLAY nor WAYLAND_DISPLAY "
            "is set); use render_mode='rgb_array' and write the frames to a video"
        )
    return mode


def check_render_dimension(mode: str | None, dimension: int) -> None:
    """A 3-D environment draws ``"rgb_array"`` frames only."""
    if mode == "human" and dimension == 3:
        raise _core.ScenarioError(
            "render_mode: 'human' is not available for a 3-D scenario (world.dimension = 3); "
            "use render_mode='rgb_array' (a top view and a side view) and show or save "
            "the frames"
        )


def make_renderer(cfg: dict[str, Any], meta: dict[str, Any], options: Any, mode: str) -> Any:
    """The renderer of an environment: :class:`Renderer` in 2-D, :class:`TopRenderer`
    in 3-D."""
    if options.dimension == 3:
        return TopRenderer(cfg, meta)
    return Renderer(cfg, meta, options.spacing, mode)


def _dynamic(o: dict[str, Any]) -> bool:
    return bool(o["popup"] or o["moving"] or o.get("disappear_at") is not None)


def _bbox(*arrays: np.ndarray) -> np.ndarray:
    pts = np.vstack([np.asarray(a, float).reshape(-1, 2) for a in arrays if len(a)])
    pts = pts[np.isfinite(pts).all(axis=1)]
    return np.array([pts.min(axis=0), pts.max(axis=0)])


class Renderer:
    """Draws copy `copy` of a core batch; see the module docstring."""

    def __init__(self, cfg: dict[str, Any], meta: dict[str, Any], spacing: float, mode: str):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.mode = mode
        self._path = np.asarray(meta["path"], float).reshape(-1, 2)
        self._obstacles = meta["obstacles"]
        self._outlines = [_shape_outline(o["shape"]) for o in self._obstacles]
        self._danger = [
            _shape_outline(o["danger"]) if o["danger"] is not None else None
            for o in self._obstacles
        ]
        self._goal = None if cfg.get("goal") is None else np.asarray(cfg["goal"], float)
        self._tol = float(cfg.get("goal_tolerance") or 0.0)
        self._x0 = np.asarray(cfg["positions"], float)
        self._spacing = spacing
        w, h = FRAME_SIZE
        self.fig = Figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
        self.canvas = FigureCanvasAgg(self.fig)
        self.field = self.fig.add_axes((0.07, 0.08, 0.42, 0.84))
        self.near = self.fig.add_axes((0.55, 0.08, 0.42, 0.84))
        self._half = None
        self._window = None
        self._build()
        static = self._outlines + [d for d in self._danger if d is not None]
        self._lims = self._fit(_bbox(self._path, self._x0, *static, *self._goal_pts()))
        self._bg = None

    def _goal_pts(self) -> list[np.ndarray]:
        return [] if self._goal is None else [self._goal[None]]

    def _fit(self, box: np.ndarray) -> np.ndarray:
        """Limits that hold `box` with a margin, square (the axes are square)."""
        c = box.mean(axis=0)
        half = max(0.55 * float((box[1] - box[0]).max()), 5.0 * self._spacing)
        return np.array([c - half, c + half])

    def _build(self) -> None:
        from matplotlib.collections import LineCollection
        from matplotlib.patches import Circle, Polygon

        # Both axes are square in pixels, and their limits are kept square: equal aspect.
        f, z = self.field, self.near
        f.tick_params(labelsize=7)
        f.set_title("field (ft)", fontsize=9)
        z.set_title("around the SGC (+); p_ref (orange +), e = |SGC − p_ref|", fontsize=9)
        z.set_xticks([])
        z.set_yticks([])
        if len(self._path) >= 2:
            f.plot(*self._path.T, color="#1f77b4", lw=1.0, alpha=0.8)
        if self._goal is not None:
            f.plot(*self._goal, marker="*", ms=12, color="#2ca02c", zorder=4)
            if self._tol > 0:
                f.add_patch(Circle(self._goal, self._tol, fill=False, color="#2ca02c", lw=0.8))
        self._dyn_field = []
        self._dyn_near = []
        for o, xy, dz in zip(self._obstacles, self._outlines, self._danger, strict=True):
            color = "#7f7f7f" if o["kind"] == "polygon" else "#b22222"
            if o["popup"]:
                color = "#d62728"
            kw = {"closed": True, "color": color, "alpha": 0.5, "lw": 0.8}
            dkw = {"closed": True, "color": "#f4c542", "alpha": 0.2, "lw": 0.0}
            if _dynamic(o):
                p = f.add_patch(Polygon(xy, animated=True, **kw))
                d = f.add_patch(Polygon(dz, animated=True, **dkw)) if dz is not None else None
                self._dyn_field.append((len(self._dyn_near), p, d, xy, dz))
            else:
                f.add_patch(Polygon(xy, **kw))
                if dz is not None:
                    f.add_patch(Polygon(dz, **dkw))
            p = z.add_patch(Polygon(xy, animated=True, **kw))
            d = z.add_patch(Polygon(dz, animated=True, **dkw)) if dz is not None else None
            self._dyn_near.append((p, d, xy, dz))
        anim = {"animated": True}
        self._uav = f.scatter([], [], s=9, c="#111111", zorder=5, **anim)
        self._lost = f.scatter([], [], s=16, marker="x", c="#999999", zorder=5, **anim)
        (self._ref,) = f.plot([], [], "+", ms=10, mew=1.5, color="#ff7f0e", zorder=6, **anim)
        (self._zpath,) = z.plot([], [], color="#1f77b4", lw=1.0, alpha=0.8, **anim)
        (self._zgoal,) = z.plot([], [], "*", ms=14, color="#2ca02c", **anim)
        self._zuav = z.scatter([], [], s=22, c="#111111", zorder=5, **anim)
        self._zlost = z.scatter([], [], s=30, marker="x", c="#999999", zorder=5, **anim)
        self._zvel = z.add_collection(LineCollection([], colors="#444444", lw=1.0, **anim))
        (self._zref,) = z.plot([], [], "+", ms=14, mew=2, color="#ff7f0e", zorder=6, **anim)
        (self._zsgc,) = z.plot([], [], "+", ms=10, mew=1.5, color="#000000", zorder=6, **anim)
        self._title = z.text(0.02, 0.97, "", transform=z.transAxes, va="top", fontsize=8, **anim)
        # The scale changes only with the close-up's width: drawn in the background.
        self._scale = z.text(0.02, 0.02, "", transform=z.transAxes, fontsize=8)

    def _background(self) -> None:
        self.field.set_xlim(*self._lims[:, 0])
        self.field.set_ylim(*self._lims[:, 1])
        self.canvas.draw()
        self._bg = self.canvas.copy_from_bbox(self.fig.bbox)

    def reset(self) -> None:
        """A new episode: the close-up's scale is chosen again."""
        self._half = None

    def frame(self, batch: Any, copy: int) -> np.ndarray:
        """The frame (H, W, 3) uint8 of copy `copy` of `batch` now."""
        x = batch.positions()[copy]
        on = batch.active()[copy]
        st = batch.state()
        sgc, ref = st["sgc"][copy], st["reference"][copy]
        vel = st["velocities"][copy]
        present, offsets = batch.obstacles_now(copy)
        t = batch.times()[copy]
        c = sgc if np.isfinite(sgc).all() else x.mean(axis=0)
        self._view(x[on], c)
        self.canvas.restore_region(self._bg)
        self._draw_field(x, on, ref, present, offsets)
        self._draw_near(x, on, vel, c, ref, present, offsets, t)
        rgba = np.asarray(self.canvas.buffer_rgba())
        # Three planes stacked: 6× faster than copying the strided RGB of RGBA.
        frame = np.dstack((rgba[..., 0], rgba[..., 1], rgba[..., 2]))
        if self.mode == "human":
            self._show(frame)
        return frame

    def _view(self, live: np.ndarray, c: np.ndarray) -> None:
        spread = float(np.hypot(*(live - c).T).max()) if len(live) else 0.0
        if self._half is None or spread > 0.95 * self._half:
            self._half = max(4.0 * self._spacing, 1.6 * spread)
            self.near.set_xlim(-self._half, self._half)
            self.near.set_ylim(-self._half, self._half)
            self._scale.set_text(f"±{self._half:,.0f} ft")
            self._bg = None
        lo, hi = self._lims
        if self._bg is None or (len(live) and ((live < lo).any() or (live > hi).any())):
            box = np.vstack([self._lims, live]) if len(live) else self._lims
            self._lims = self._fit(_bbox(box))
            self._background()

    def _draw_field(self, x, on, ref, present, offsets) -> None:
        f = self.field
        for k, p, d, xy, dz in self._dyn_field:
            p.set_xy(xy + offsets[k])
            p.set_visible(bool(present[k]))
            f.draw_artist(p)
            if d is not None:
                d.set_xy(dz + offsets[k])
                d.set_visible(bool(present[k]))
                f.draw_artist(d)
        self._uav.set_offsets(x[on])
        self._lost.set_offsets(x[~on])
        self._ref.set_data([ref[0]], [ref[1]])
        for a in (self._uav, self._lost, self._ref):
            f.draw_artist(a)

    def _draw_near(self, x, on, vel, c, ref, present, offsets, t) -> None:
        z, h = self.near, self._half
        for k, (p, d, xy, dz) in enumerate(self._dyn_near):
            p.set_xy(xy + offsets[k] - c)
            p.set_visible(bool(present[k]))
            z.draw_artist(p)
            if d is not None:
                d.set_xy(dz + offsets[k] - c)
                d.set_visible(bool(present[k]))
                z.draw_artist(d)
        rel = self._path - c
        near = (np.abs(rel) < 2 * h).all(axis=1)
        # The segments that touch the close-up (and a point either side of each).
        keep = near | np.roll(near, 1) | np.roll(near, -1)
        shown = np.where(keep[:, None], rel, np.nan)
        self._zpath.set_data(shown[:, 0], shown[:, 1])
        g = [] if self._goal is None else [self._goal - c]
        self._zgoal.set_data([p[0] for p in g], [p[1] for p in g])
        xr = x - c
        self._zuav.set_offsets(xr[on])
        self._zlost.set_offsets(xr[~on])
        tip = xr[on] + vel[on] * (0.12 * h / max(1.0, float(np.hypot(*vel[on].T).max(initial=1))))
        self._zvel.set_segments(np.stack([xr[on], tip], axis=1))
        err = ref - c
        self._zref.set_data([err[0]], [err[1]])
        self._zsgc.set_data([0.0], [0.0])
        e = math.hypot(*err) if np.isfinite(err).all() else float("nan")
        # Short: every glyph is rendered again each frame.
        self._title.set_text(f"{t:.1f} s  {int(on.sum())}/{len(on)}  e {e:.0f} ft")
        for a in (self._zpath, self._zgoal, self._zvel, self._zuav, self._zlost, self._zref,
                  self._zsgc, self._title):  # fmt: skip
            z.draw_artist(a)

    def _show(self, frame: np.ndarray) -> None:
        import matplotlib
        import matplotlib.pyplot as plt

        if self._window is None:
            backend = matplotlib.get_backend().lower()
            if backend in _NON_INTERACTIVE:
                raise _core.ScenarioError(
                    f"render_mode: 'human' needs an interactive matplotlib backend, and "
                    f"this process uses {backend!r} (swarmsmc.plot selects Agg when it "
                    "draws); use render_mode='rgb_array', or set MPLBACKEND=TkAgg"
                )
            fig = plt.figure(figsize=(FRAME_SIZE[0] / _DPI, FRAME_SIZE[1] / _DPI), dpi=_DPI)
            ax = fig.add_axes((0, 0, 1, 1))
            ax.set_axis_off()
            self._window = (fig, ax.imshow(frame))
            plt.show(block=False)
        fig, im = self._window
        im.set_data(frame)
        fig.canvas.draw_idle()
        fig.canvas.flush_events()

    def close(self) -> None:
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None


class TopRenderer:
    """A 3-D environment's frame (480, 960, 3): left, the top view (x–y: the route, the
    obstacles' footprints, the goal, every UAV coloured by altitude, failed ones as grey
    crosses); right, the side view (x–z: the route's altitude profile and the UAVs).
    Each frame is drawn afresh (3-D frames are not blitted)."""

    def __init__(self, cfg: dict[str, Any], meta: dict[str, Any]):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from ..plot3d import footprint

        self._path = np.asarray(meta["path"], float).reshape(-1, 3)
        self._outlines = [footprint(o) for o in meta["obstacles"]]
        self._goal = None if cfg.get("goal") is None else np.asarray(cfg["goal"], float)
        w, h = FRAME_SIZE
        self.fig = Figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
        self.canvas = FigureCanvasAgg(self.fig)
        self.top = self.fig.add_axes((0.07, 0.1, 0.42, 0.8))
        self.side = self.fig.add_axes((0.57, 0.1, 0.4, 0.8))

    def reset(self) -> None:
        pass

    def frame(self, batch: Any, copy: int) -> np.ndarray:
        x = batch.positions()[copy]
        on = batch.active()[copy]
        t = batch.times()[copy]
        top, side = self.top, self.side
        top.clear()
        side.clear()
        for o in self._outlines:
            top.fill(o[:, 0], o[:, 1], color="0.8", ec="0.4", lw=0.8)
        if len(self._path):
            top.plot(self._path[:, 0], self._path[:, 1], "--", color="tab:blue", lw=0.8)
            side.plot(self._path[:, 0], self._path[:, 2], "--", color="tab:blue", lw=0.8)
        if self._goal is not None:
            top.plot(*self._goal[:2], "*", color="tab:green", ms=12)
            side.plot(self._goal[0], self._goal[2], "*", color="tab:green", ms=12)
        top.scatter(x[on, 0], x[on, 1], c=x[on, 2], s=12, cmap="viridis")
        top.scatter(x[~on, 0], x[~on, 1], marker="x", color="0.5", s=16)
        side.scatter(x[on, 0], x[on, 2], color="k", s=8)
        side.scatter(x[~on, 0], x[~on, 2], marker="x", color="0.5", s=16)
        top.set_aspect("equal", adjustable="datalim")
        top.set_title(f"top view (ft), t = {t:.1f} s", fontsize=9)
        side.set_title("side view: x (ft) against altitude z (ft)", fontsize=9)
        for a in (top, side):
            a.tick_params(labelsize=7)
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()

    def close(self) -> None:
        pass
