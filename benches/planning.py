"""Planner: before (the single-module planner of commit 97b5622, loaded from git) and
after (the ``swarmsmc.planning`` package), side by side in one run.

Prints, for ``tactical``: planning time (best and median of warm runs, cache cleared for
the new one), the Rust loop's wall time for the same flight, the swarm's smallest
clearance (every UAV, recorded frames) from each radar's danger area and each known
obstacle, and a serial 20-seed sweep in runs/s.

    .venv/bin/python benches/planning.py [--seeds 20] [--repeat 7]
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import swarmsmc as sw
from swarmsmc.planning import clear_cache, plan, swarm_half_width

simmod = importlib.import_module("swarmsmc.simulate")

ROOT = Path(__file__).resolve().parents[1]
BEFORE = "97b5622"


def old_planner():
    """The planner module as it was at BEFORE, imported as swarmsmc._planning_before."""
    src = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{BEFORE}:python/swarmsmc/planning.py"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    path = Path(tempfile.mkdtemp()) / "_planning_before.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("swarmsmc._planning_before", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def old_plan(mod, sc):
    """The route as BEFORE's simulate._plan built it (one clearance, from the SGC)."""
    hard, soft, names = [], [], []
    for o in sc.obstacles():
        if o["popup"]:
            continue
        hard.append(o["shape"])
        names.append(o["label"])
        if o["danger"] is not None:
            soft.append(o["danger"])
    pl, m = sc["planner"], sc["mission"]
    r = mod.plan_route(
        np.asarray(m["start"], float),
        np.asarray(m["goal"], float),
        hard,
        soft,
        bounds=sc.bounds(),
        clearance=pl["clearance"],
        turn_radius=pl["turn_radius"],
        names=names,
    )
    return r.waypoints, r.path, r


def timed(f, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts), statistics.median(ts)


def clearances(sc, res):
    """Smallest distance of any UAV (recorded frames) to each known shape, ft."""
    p = res.positions.reshape(-1, 2)
    out = {}
    for o in sc.obstacles():
        if o["popup"]:
            continue
        out[o["label"]] = float(o["shape"].distance(p).min())
        if o["danger"] is not None:
            out[o["label"] + " danger area"] = float(o["danger"].distance(p).min())
    return out


def danger_seconds(sc, res):
    """Recorded seconds with some UAV inside some danger area (frames x frame interval)."""
    dangers = [o["danger"] for o in sc.obstacles() if o["danger"] is not None and not o["popup"]]
    if not dangers:
        return 0.0
    n_t, n = res.positions.shape[:2]
    inside = np.zeros(n_t, dtype=bool)
    for d in dangers:
        inside |= d.contains(res.positions.reshape(-1, 2)).reshape(n_t, n).any(axis=1)
    return float(inside.sum() * sc["sim.dt"] * sc["sim.record_every"])


def fly(sc, planner):
    saved = simmod._plan
    simmod._plan = planner
    try:
        return sw.simulate(sc)
    finally:
        simmod._plan = saved


COLD = """
import sys, time
sys.path.insert(0, {bench!r})
t0 = time.perf_counter()
import swarmsmc as sw
import planning as bench
sc = sw.Scenario.builtin("tactical")
t1 = time.perf_counter()
if {old}:
    bench.old_plan(bench.old_planner(), sc)
else:
    sw.plan_path(sc)
print(time.perf_counter() - t1)
"""


def cold(old: bool) -> float:
    """Planning time in a fresh interpreter (imports of the planner included), s."""
    code = COLD.format(bench=str(Path(__file__).parent), old=old)
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return float(out.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args()
    sc = sw.Scenario.builtin("tactical")
    mod = old_planner()
    old = lambda s: old_plan(mod, s)  # noqa: E731
    swarm_half_width(sc)

    def new_uncached():
        clear_cache()
        swarm_half_width(sc)
        plan(sc)

    old_plan(mod, sc), plan(sc)  # warm up both
    rows = []
    for _ in range(a.repeat):  # interleaved, so that both see the same machine load
        rows.append((timed(lambda: old(sc), 1)[0], timed(new_uncached, 1)[0]))
    ob, nb = min(r[0] for r in rows), min(r[1] for r in rows)
    om, nm = statistics.median(r[0] for r in rows), statistics.median(r[1] for r in rows)
    print(f"planning tactical, warm, {a.repeat} interleaved runs (best / median):")
    print(f"  before {1e3 * ob:8.1f} / {1e3 * om:8.1f} ms")
    print(
        f"  after  {1e3 * nb:8.1f} / {1e3 * nm:8.1f} ms   (uncached; ratio {ob / nb:.1f}x best,"
        f" {om / nm:.1f}x median)"
    )
    t0 = time.perf_counter()
    plan(sc)
    print(f"  after, cached: {1e6 * (time.perf_counter() - t0):.0f} us")
    co = [(cold(True), cold(False)) for _ in range(3)]
    print(
        f"  cold (fresh interpreter, best of 3): before {1e3 * min(c[0] for c in co):.0f} ms, "
        f"after {1e3 * min(c[1] for c in co):.0f} ms"
    )

    r_old = fly(sc, old)
    r_new = sw.simulate(sc)
    for tag, r in (("before", r_old), ("after", r_new)):
        print(
            f"flight {tag}: goal {r.reached_goal} at {r.t[-1]:.1f} s, Rust loop "
            f"{1e3 * r.meta['wall_time']:.0f} ms, collisions {len(r.collisions)}, danger time "
            f"(recorded frames) {danger_seconds(sc, r):.2f} s, Table 1 "
            f"inter-UAV {r.min_distances().inter_uav.min():.1f} known "
            f"{r.min_distances().known_obstacle.min():.1f} popup "
            f"{r.min_distances().popup.min():.1f} ft"
        )
    print(f"  after: planning (best) / Rust loop = {nb / r_new.meta['wall_time']:.3f}")
    # Replanning in flight: from the SGC every 100 s to the goal (new start: the route
    # cache misses; the roadmap of the same obstacles is reused).
    ts = []
    for t in range(100, int(r_new.t[-1]), 100):
        k = int(np.searchsorted(r_new.t, t))
        t0 = time.perf_counter()
        plan(sc, start=r_new.sgc[k])
        ts.append(1e3 * (time.perf_counter() - t0))
    print(
        "replan from the SGC at t = 100, 200, ... s: " + ", ".join(f"{x:.1f}" for x in ts) + " ms"
    )
    c_old, c_new = clearances(sc, r_old), clearances(sc, r_new)
    print("smallest swarm clearance (every UAV, recorded frames), ft:   before     after")
    for k in c_old:
        print(f"  {k:28s} {c_old[k]:9.1f} {c_new[k]:9.1f}")

    for tag, planner in (("before", old), ("after", simmod._plan)):
        clear_cache()
        saved = simmod._plan
        simmod._plan = planner
        try:
            t0 = time.perf_counter()
            sw.sweep(sc, seeds=a.seeds, executor="serial")
            el = time.perf_counter() - t0
        finally:
            simmod._plan = saved
        print(f"sweep {a.seeds} seeds serial {tag}: {a.seeds / el:.2f} runs/s ({el:.1f} s)")


if __name__ == "__main__":
    main()
