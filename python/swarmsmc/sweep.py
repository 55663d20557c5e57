"""Parameter sweeps and Monte Carlo over seeds, on any concurrent.futures.Executor.

Each task ships the scenario as a plain dict and returns one row (no trajectories), so
it runs the same on a process pool or a Dask cluster
(``distributed.Client(...).get_executor()``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping
from concurrent.futures import Executor
from typing import Any

import numpy as np


def run_row(scenario: dict[str, Any], overrides: dict[str, Any], seed: int) -> dict[str, Any]:
    """One run of the sweep: the overrides, the seed and the metrics (or the error)."""
    from .scenario import Scenario
    from .simulate import simulate

    row: dict[str, Any] = {**overrides, "seed": seed}
    try:
        sc = Scenario.from_dict(scenario).replace(**overrides, **{"sim.seed": seed})
        r = simulate(sc)
    except Exception as e:  # a failed run is a row with its error, not a failed sweep
        row["error"] = f"{type(e).__name__}: {e}"
        return row
    m = r.min_distances()
    dt = float(np.diff(r.t).mean()) if r.t.size > 1 else 0.0
    u = r.controls
    row.update(
        error=None,
        min_inter_uav=float(np.nanmin(m.inter_uav)) if np.isfinite(m.inter_uav).any() else math.nan,
        min_known_obstacle=float(np.nanmin(m.known_obstacle))
        if np.isfinite(m.known_obstacle).any()
        else math.nan,
        min_popup=float(np.nanmin(m.popup)) if np.isfinite(m.popup).any() else math.nan,
        collisions=len(r.collisions),
        time_to_goal=r.time_to_goal if r.time_to_goal is not None else math.nan,
        tracking_rms=r.tracking_rms(),
        control_effort=float(np.hypot(u[..., 0], u[..., 1]).sum() * dt),
        chattering=float(np.abs(np.diff(u, axis=0)).sum()) if len(u) > 1 else 0.0,
    )
    return row


class SweepTable:
    """The rows of a sweep, one per (grid point, seed)."""

    def __init__(self, rows: list[dict[str, Any]], keys: list[str]):
        self.rows = rows
        self.keys = keys

    def to_records(self) -> list[dict[str, Any]]:
        return [dict(r) for r in self.rows]

    def __len__(self) -> int:
        return len(self.rows)

    def summary(self) -> list[dict[str, Any]]:
        """Per grid point: mean, std and worst case of each metric."""
        metrics = [
            "min_inter_uav",
            "min_known_obstacle",
            "min_popup",
            "collisions",
            "time_to_goal",
            "tracking_rms",
            "control_effort",
            "chattering",
        ]
        worst_is_min = {"min_inter_uav", "min_known_obstacle", "min_popup"}
        groups: dict[tuple, list[dict]] = {}
        for r in self.rows:
            groups.setdefault(tuple(r.get(k) for k in self.keys), []).append(r)
        out = []
        for key, rows in groups.items():
            ok = [r for r in rows if r.get("error") is None]
            s: dict[str, Any] = dict(zip(self.keys, key, strict=True))
            s["runs"] = len(rows)
            s["errors"] = len(rows) - len(ok)
            for mname in metrics:
                v = np.array([r[mname] for r in ok], dtype=float)
                fin = v[np.isfinite(v)]
                s[f"{mname}_mean"] = float(fin.mean()) if fin.size else math.nan
                s[f"{mname}_std"] = float(fin.std()) if fin.size else math.nan
                s[f"{mname}_worst"] = (
                    (float(fin.min()) if mname in worst_is_min else float(fin.max()))
                    if fin.size
                    else math.nan
                )
            out.append(s)
        return out


def sweep(
    scenario,
    seeds: Iterable[int] = range(1),
    grid: Mapping[str, Iterable[Any]] | None = None,
    executor: Executor | None = None,
    progress: bool = False,
) -> SweepTable:
    """Runs every combination of grid point and seed; returns a :class:`SweepTable`."""
    from .scenario import Scenario

    sc = scenario if isinstance(scenario, Scenario) else Scenario.resolve(scenario)
    base = sc.to_dict()
    grid = dict(grid or {})
    keys = list(grid)
    points = [
        dict(zip(keys, vals, strict=True))
        for vals in itertools.product(*(list(grid[k]) for k in keys))
    ]
    tasks = [(base, p, int(s)) for p in points for s in seeds]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(tasks), unit="run", desc="sweep")
    rows: list[dict[str, Any]] = []
    try:
        if executor is None:
            for t in tasks:
                rows.append(run_row(*t))
                if bar is not None:
                    bar.update()
        else:
            futs = [executor.submit(run_row, *t) for t in tasks]
            for f in futs:  # in task order: the table does not depend on the executor
                rows.append(f.result())
                if bar is not None:
                    bar.update()
    finally:
        if bar is not None:
            bar.close()
    return SweepTable(rows, keys)
