"""Where things went wrong, for the pictures (the viewer's marks, the PNGs' markers):
where each collision episode began, and where each near miss began in the recorded
frames."""

from __future__ import annotations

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
