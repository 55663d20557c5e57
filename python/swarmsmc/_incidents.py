"""Where things went wrong, for the pictures (the viewer's marks, the PNGs' markers):
where each collision episode began, and where each near miss began in the recorded
frames; and an obstacle collision episode (an :class:`~swarmsmc.Event`) in numbers and
words, for a result's summary and the viewer's incident list."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: Near-miss episodes marked at most (the earliest ones).
MAX_NEAR_MARKS = 300


def collision_marks(result) -> list[dict[str, Any]]:
    """Each collision episode's start: its time, the UAV's position at the first frame
    at or after it, and whether it was with another UAV (else an obstacle)."""
    out = []
    for e in result.events:
        if e.kind != "collision" or e.agent is None:
            continue
        k = min(int(np.searchsorted(result.t, e.t)), len(result.t) - 1)
        x, y = result.positions[k, e.agent]
        out.append(
            {"t": float(e.t), "x": float(x), "y": float(y), "uav": e.detail.get("with") == "uav"}
        )
    return out


def near_miss_marks(result, limit: int = MAX_NEAR_MARKS) -> tuple[list[dict[str, float]], int]:
    """Where near misses began in the recorded frames: the midpoint of the pair at the
    first frame of each run of frames in which two active UAVs were closer than the
    run's near-miss distance; at most `limit` of them, and how many there were."""
    from scipy.spatial import cKDTree

    d = float(result.stats.get("near_miss_distance") or 0.0)
    out: list[dict[str, float]] = []
    total = 0
    if d <= 0 or result.positions.shape[1] < 2:
        return out, total
    prev: set[tuple[int, int]] = set()
    for k in range(len(result.t)):
        idx = np.flatnonzero(result.active[k])
        pairs: set[tuple[int, int]] = set()
        if len(idx) > 1:
            tree = cKDTree(result.positions[k, idx])
            pairs = {(int(idx[a]), int(idx[b])) for a, b in tree.query_pairs(d)}
        for i, j in sorted(pairs - prev):
            total += 1
            if len(out) < limit:
                m = 0.5 * (result.positions[k, i] + result.positions[k, j])
                out.append({"t": float(result.t[k]), "x": float(m[0]), "y": float(m[1])})
        prev = pairs
    return out, total


def _depth(e: Any) -> float | None:
    """How deep (ft, ≥ 0) a UAV went in an obstacle collision episode; None where the
    event does not say (a file saved before the depth was recorded)."""
    d = e.detail.get("distance")
    return None if d is None or not math.isfinite(d) else max(-d, 0.0)


def _obstacle_name(d: dict[str, Any]) -> str:
    """``obstacle 2 ("ridge")``; the name left out where it is only ``obstacle[2]``."""
    k, name = d.get("obstacle"), d.get("name")
    return f'obstacle {k} ("{name}")' if name and name != f"obstacle[{k}]" else f"obstacle {k}"


def _inside_episode(e: Any, t: np.ndarray) -> str:
    """One obstacle collision episode in words: who, which obstacle, when, how deep."""
    d = e.detail
    until = d.get("until")
    if until is not None:
        when = f"from t = {e.t:.1f} s to {until:.1f} s"
    else:
        end = f", t = {float(t[-1]):.1f} s" if t.size else ""
        when = f"from t = {e.t:.1f} s on (still inside at the end{end})"
    depth = _depth(e)
    how = "its depth was not recorded" if depth is None else f"{depth:.1f} ft deep at most"
    return f"UAV {e.agent} was inside {_obstacle_name(d)} {when}, {how}"
