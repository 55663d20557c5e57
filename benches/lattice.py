"""Issue 14, item 1: the α-lattice against Gazi's eq. (6), side by side in one run.

Prints (1) kinematic aggregation at N = 50, 200, 1000: median and minimum nearest-
neighbour distance over δ at the end (spawn disc of radius 0.5·δ·√N, and the dense
default disc of 300 ft); (2) a point-mass swarm of N = 200 flying the `tracking` field:
closest pair and collision events; (3) the closed-loop step (point mass, tracking
field) in µs per UAV per step at N = 100, 1000, 10 000 with the lattice, and the step at
N = 200 with both potentials. Run: ``.venv/bin/python benches/lattice.py [--quick]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import swarmsmc as sw
from scipy.spatial import cKDTree

DELTA = 100.0


def nn(X: np.ndarray) -> np.ndarray:
    return cKDTree(X).query(X, k=2)[0][:, 1]


def aggregation(sizes: list[int]) -> None:
    base = sw.Scenario.builtin("aggregation")
    print("kinematic aggregation, δ = 100 ft, c3 = 2000 (gazi), 150 s")
    print(f"{'N':>6} {'spawn r':>8} {'potential':>9} {'median/δ':>9} {'min/δ':>7}")
    for n in sizes:
        for r0 in (0.5 * DELTA * math.sqrt(n), 300.0):
            for pot in ("gazi", "lattice"):
                over = {
                    "swarm.count": n,
                    "swarm.potential": pot,
                    "swarm.c2": None,
                    "swarm.spacing": DELTA,
                    "swarm.c3": 2000.0,
                    "swarm.spawn.radius": r0,
                }
                try:
                    sc = base.replace(**over)
                except sw.ScenarioError as e:  # the spawn keeps δ/2 or refuses
                    print(f"{n:>6} {r0:>8.0f} {pot:>9}  refused: {e}", flush=True)
                    continue
                d = nn(sw.simulate(sc).positions[-1]) / DELTA
                print(
                    f"{n:>6} {r0:>8.0f} {pot:>9} {np.median(d):>9.3f} {d.min():>7.3f}", flush=True
                )


def tracking(n: int, seeds: int = 5) -> None:
    base = sw.Scenario.builtin("tracking")
    print(f"\npoint-mass swarm, N = {n}, tracking field, spawn r = 0.5·δ·√N, seeds 0-{seeds - 1}")
    for route, way in (("hand-set path", {}), ("planned route", {"mission.waypoints": None})):
        for pot in ("gazi", "lattice"):
            rows = []
            for seed in range(seeds):
                over = {
                    "swarm.count": n,
                    "swarm.potential": pot,
                    "swarm.spawn.radius": 0.5 * DELTA * math.sqrt(n),
                    "sim.seed": seed,
                    **way,
                }
                res = sw.simulate(base.replace(**over))
                closest = float(np.nanmin(res.min_distances().inter_uav))
                rows.append((closest, len(res.collisions), res.reached_goal))
            pairs = ", ".join(f"{c:.1f}" for c, _, _ in rows)
            print(
                f"  {route}, {pot:>8}: closest pair {pairs} ft; collision episodes "
                f"{[k for _, k, _ in rows]}; goal reached {sum(g for _, _, g in rows)}/{seeds}",
                flush=True,
            )


def step_cost(pot: str, n: int, steps: int) -> float:
    """µs per step of the closed loop (point mass), after a few warm-up steps."""
    base = sw.Scenario.builtin("tracking")
    over = {
        "swarm.count": n,
        "swarm.potential": pot,
        "swarm.spawn.radius": 0.5 * DELTA * math.sqrt(n),
    }
    s = sw.Simulator(base.replace(**over))
    s.step(5)
    t0 = time.perf_counter()
    s.step(steps)
    return (time.perf_counter() - t0) / steps * 1e6


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="skip N = 1000 aggregation")
    a = ap.parse_args()
    aggregation([50, 200] if a.quick else [50, 200, 1000])
    tracking(200)
    print("\nclosed-loop step, point mass, tracking field (1 process, side by side)")
    for n, steps in ((100, 400), (1000, 100), (10_000, 50)):
        us = step_cost("lattice", n, steps)
        print(
            f"  lattice N = {n:>6}: {us:9.1f} µs/step = {us / n:.3f} µs per UAV per step",
            flush=True,
        )
    for pot in ("gazi", "lattice"):
        print(f"  {pot:>8} N = 200: {step_cost(pot, 200, 400):.1f} µs/step", flush=True)


if __name__ == "__main__":
    main()
