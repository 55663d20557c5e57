"""The planner's error type and the checks of its inputs."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import PlanningError


def fmt(p: np.ndarray) -> str:
    """A point as ``(x, y)`` for messages."""
    return f"({p[0]:g}, {p[1]:g})"


def point(p: Any, label: str) -> np.ndarray:
    """A finite (2,) point, or a PlanningError naming ``label``."""
    try:
        a = np.asarray(p, dtype=float)
    except (TypeError, ValueError):
        raise PlanningError(f"{label}: must be a point [x, y], got {p!r}") from None
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise PlanningError(f"{label}: must be a finite point [x, y], got {p!r}")
    return a


def number(name: str, v: Any, *, positive: bool = True) -> float:
    """A finite number, > 0 (``positive``) or >= 0."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise PlanningError(f"{name}: must be a number, got {v!r}") from None
    ok = x > 0.0 if positive else x >= 0.0
    if not (math.isfinite(x) and ok):
        raise PlanningError(f"{name}: must be {'>' if positive else '>='} 0, got {v!r}")
    return x


def bounds(b: Any) -> np.ndarray:
    """``[[xmin, ymin], [xmax, ymax]]`` with min < max."""
    try:
        bb = np.asarray(b, dtype=float)
    except (TypeError, ValueError):
        raise PlanningError(
            f"world.bounds: must be [[xmin, ymin], [xmax, ymax]], got {b!r}"
        ) from None
    if bb.shape != (2, 2) or not np.all(np.isfinite(bb)) or not np.all(bb[1] > bb[0]):
        raise PlanningError(
            f"world.bounds: must be [[xmin, ymin], [xmax, ymax]] with min < max, got {b!r}"
        )
    return bb
