"""How fast an obstacle may move for a run to see every crossing: UAVs and obstacles
are compared at the end of each step, so an obstacle that moves more than its own inner
radius in one step could pass over a UAV between two steps unseen (no collision, and a
Table 1 minimum from before and after). Refused where the obstacle's speed is set: in
the file, and by the API's ``add_obstacle`` and ``set_obstacle_velocity``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import _core, _limits

#: Sample points per axis inside an obstacle's box for its inner radius (a lower bound
#: within one grid spacing, so the check errs on the side of refusing).
_GRID = {2: 64, 3: 20}


def inner_radius(shape: Any) -> float:
    """The radius of the largest ball inside `shape`, a core 2-D or 3-D shape: exact for
    a circle, ellipse, sphere, cuboid or cylinder; for a polygon (or a prism's footprint)
    the deepest of a grid of points in its box, by its signed distance."""
    if isinstance(shape, _core.Circle | _core.Sphere):
        return float(shape.radius)
    if isinstance(shape, _core.Ellipse):
        return float(min(shape.semi_axes))
    if isinstance(shape, _core.Cuboid):
        return 0.5 * float(min(shape.size))
    if isinstance(shape, _core.Cylinder | _core.Prism):
        half = 0.5 * float(shape.ceiling - shape.floor)
        foot = shape.radius if isinstance(shape, _core.Cylinder) else inner_radius(shape.shape)
        return min(float(foot), half)
    return _deepest(shape)


def _deepest(shape: Any) -> float:
    """The deepest of a grid of points in `shape`'s box (a lower bound on its inner
    radius, within one grid spacing)."""
    lo, hi = (np.asarray(c, dtype=float) for c in shape.aabb())
    axes = [np.linspace(a, b, _GRID[len(lo)]) for a, b in zip(lo, hi, strict=True)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lo))
    return max(0.0, -float(np.min(shape.signed_distance(pts))))


def speed_problem(shape: Any, velocity: Any, dt: float, uav_speed: float) -> str | None:
    """Why `velocity` (ft/s) is too fast for `shape` (None if it is not): with a UAV
    coming the other way at `uav_speed`, it would move farther than its inner radius in
    one step of `dt`."""
    v = np.asarray(velocity, dtype=float)
    speed = float(np.linalg.norm(v))
    if speed == 0.0 or (np.abs(v) > _limits.MAX_OBSTACLE_SPEED).any():
        return None  # (a component beyond ±1e6 ft/s has its own error, told first)
    r = inner_radius(shape)
    step = (speed + uav_speed) * dt
    if step <= r:
        return None
    return (
        f"at {speed:g} ft/s the obstacle moves {speed * dt:g} ft per step of sim.dt = "
        f"{dt:g} s ({step:g} ft against a UAV at {uav_speed:g} ft/s), more than its inner "
        f"radius {r:.3g} ft: it could cross a UAV between two steps unseen; lower sim.dt "
        f"to {_down(r / (speed + uav_speed)):.3g} s or less, or the speed"
    )


def _down(x: float) -> float:
    """`x` > 0 rounded down to 3 significant digits (the dt a message suggests must
    pass the check, which rounding to nearest may not)."""
    q = 10.0 ** (math.floor(math.log10(x)) - 2)
    return math.floor(x / q) * q


def check_speed(shape: Any, velocity: Any, dt: float, uav_speed: float, key: str) -> None:
    """:func:`speed_problem` as a ScenarioError naming `key` (the API's check)."""
    why = speed_problem(shape, velocity, dt, uav_speed)
    if why is not None:
        raise _core.ScenarioError(f"{key}: {why}")


def uav_top_speed(d: dict[str, Any]) -> float:
    """The fastest a UAV of the resolved scenario `d` flies, ft/s (0 if unbounded)."""
    v = d.get("vehicle") or {}
    top = (v.get("speed_range") or [0.0, 0.0])[1]
    return float(top) if top is not None and math.isfinite(top) else 0.0
