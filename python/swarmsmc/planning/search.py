"""A* on an undirected graph (heapq, Euclidean heuristic)."""

from __future__ import annotations

import heapq
import math

import numpy as np


def astar(
    n: int, edges: np.ndarray, costs: np.ndarray, xy: np.ndarray, src: int, dst: int
) -> tuple[list[int], np.ndarray] | None:
    """Cheapest node path from ``src`` to ``dst``; returns (node path, g-values) or None.

    The heuristic, the straight-line distance to ``dst``, is admissible and consistent as
    long as every edge costs at least its length (the planner's costs are lengths times
    factors >= 1), so the first time ``dst`` is closed its cost is optimal.
    """
    u = np.concatenate([edges[:, 0], edges[:, 1]])
    v = np.concatenate([edges[:, 1], edges[:, 0]])
    w = np.concatenate([costs, costs])
    order = np.lexsort((v, u))
    u, v, w = u[order], v[order], w[order]
    ptr = np.concatenate([[0], np.cumsum(np.bincount(u, minlength=n))]).tolist()
    vl, wl = v.tolist(), w.tolist()
    hv = np.hypot(*(xy - xy[dst]).T).tolist()
    g = [math.inf] * n
    parent = [-1] * n
    closed = [False] * n
    g[src] = 0.0
    heap = [(hv[src], 0.0, src)]
    while heap:
        _, gu, x = heapq.heappop(heap)
        if closed[x]:
            continue
        closed[x] = True
        if x == dst:
            break
        for k in range(ptr[x], ptr[x + 1]):
            y = vl[k]
            ng = gu + wl[k]
            if ng < g[y]:
                g[y] = ng
                parent[y] = x
                heapq.heappush(heap, (ng + hv[y], ng, y))
    if not closed[dst]:
        return None
    path = [dst]
    while path[-1] != src:
        path.append(parent[path[-1]])
    path.reverse()
    return path, np.asarray(g)
