"""Issue 24, item 6: what sensing and communication cost, side by side in one process.

Prints µs per closed-loop step (point mass, tracking field, spawn r = 0.5·δ·√N) for
N = 6, 200 and 1000: the paper's exact information (the default), a sensing range of
4 δ, and a sensing range of 4 δ with the SGC estimated by consensus over links of 10 δ
(latency 0.2 s, loss 20 %). Each cell is the best of `--rounds` interleaved rounds.
Run: ``.venv/bin/python benches/decentralized.py [--rounds 3]``. With ``--json FILE``
the numbers are also written as JSON (for a side-by-side run against another build:
run the first variant there and compare).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import swarmsmc as sw

DELTA = 100.0
VARIANTS = {
    "exact": {},
    "sensing 4δ": {"sensing.range": 4 * DELTA},
    "sensing 4δ + consensus": {
        "sensing.range": 4 * DELTA,
        "communication.sgc": "consensus",
        "communication.range": 10 * DELTA,
        "communication.latency": 0.2,
        "communication.loss": 0.2,
    },
}


def step_us(n: int, over: dict, steps: int) -> float:
    """µs per step after a few warm-up steps."""
    base = sw.Scenario.builtin("tracking")
    spawn = {"swarm.count": n, "swarm.spawn.radius": max(300.0, 0.5 * DELTA * math.sqrt(n))}
    s = sw.Simulator(base.replace(**spawn, **over), threads=1)
    s.step(5)
    t0 = time.perf_counter()
    s.step(steps)
    return (time.perf_counter() - t0) / steps * 1e6


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--only", choices=list(VARIANTS), default=None)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    sizes = {6: 4000, 200: 400, 1000: 40}
    names = [a.only] if a.only else list(VARIANTS)
    best: dict[str, dict[int, float]] = {v: {} for v in names}
    for _ in range(a.rounds):
        for n, steps in sizes.items():
            for v in names:
                t = step_us(n, VARIANTS[v], steps)
                best[v][n] = min(best[v].get(n, math.inf), t)
    print(f"{'µs per step (1 thread)':<26}" + "".join(f"{f'N = {n}':>12}" for n in sizes))
    for v in names:
        print(f"{v:<26}" + "".join(f"{best[v][n]:12.1f}" for n in sizes))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(best, f)


if __name__ == "__main__":
    main()
