"""Serial against the default executor and the forced local pool for short sweeps, and the
pool's start-up cost behind the default executor's break-even (docs/sweeps.md).

    .venv/bin/python benches/sweep_executors.py [--sizes 4 40 400] [--durations 20 300]
                                               [--rounds 3] [--json PATH]

For each simulated duration of the built-in ``tracking`` scenario and each number of
runs n (seeds 0..n-1), one round times ``executor="serial"``, ``executor=None`` (the
default: it times its first runs and picks serial or its pool) and
``executor="process"`` (always the pool, 2 workers here), in shuffled order, after one
warm-up sweep; the figure quoted is the median over rounds, and each ratio is taken
within a round. The pool start-up S is timed as ``process`` minus serial for 2 runs
of 0 s simulated, and the per-run times give the break-even n* = S / (r (1 - 1/w)).
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import time

import swarmsmc as sw
from swarmsmc.sweep import _engine


def timed(sc, n: int, executor) -> float:
    t0 = time.perf_counter()
    t = sw.sweep(sc, seeds=n, executor=executor, workers=2)
    dt = time.perf_counter() - t0
    assert len(t) == n and not t.failed
    return dt


def start_cost(rounds: int) -> float:
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 0.05})
    d = []
    for _ in range(rounds):
        d.append(timed(sc, 2, "process") - timed(sc, 2, "serial"))
    return statistics.median(d)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[4, 40, 400])
    ap.add_argument("--durations", type=float, nargs="+", default=[20.0, 300.0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json")
    a = ap.parse_args()
    rng = random.Random(0)
    s = start_cost(a.rounds)
    print(f"pool start-up S (2 workers, process - serial for 2 empty runs): {s:.3f} s")
    e = _engine
    print(f"engine constants: POOL_START_S = {e.POOL_START_S}, POOL_TASK_S = {e.POOL_TASK_S}")
    out = {"start_s": s, "cases": []}
    for dur in a.durations:
        sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": dur})
        timed(sc, 4, "serial")  # warm-up
        r = statistics.median(timed(sc, 20, "serial") / 20 for _ in range(a.rounds))
        even = s / (r * 0.5) if r > 0 else float("inf")
        print(f"\ntracking, sim.duration = {dur:g} s: {r * 1e3:.1f} ms per run serial; "
              f"break-even with 2 workers n* = S / (r/2) = {even:.0f} runs")  # fmt: skip
        print(f"{'runs':>5}  {'serial s':>9}  {'default s':>9}  {'pool s':>9}  "
              f"{'default/serial':>14}  {'pool/serial':>11}")  # fmt: skip
        for n in a.sizes:
            rows = {"serial": [], "default": [], "pool": []}
            ratios_d, ratios_p = [], []
            for _ in range(a.rounds):
                order = [("serial", "serial"), ("default", None), ("pool", "process")]
                rng.shuffle(order)
                got = {name: timed(sc, n, ex) for name, ex in order}
                for k, v in got.items():
                    rows[k].append(v)
                ratios_d.append(got["default"] / got["serial"])
                ratios_p.append(got["pool"] / got["serial"])
            med = {k: statistics.median(v) for k, v in rows.items()}
            rd, rp = statistics.median(ratios_d), statistics.median(ratios_p)
            print(f"{n:>5}  {med['serial']:>9.3f}  {med['default']:>9.3f}  {med['pool']:>9.3f}  "
                  f"{rd:>14.2f}  {rp:>11.2f}")  # fmt: skip
            out["cases"].append(
                {
                    "duration": dur,
                    "runs": n,
                    "run_s": r,
                    **med,
                    "default_over_serial": rd,
                    "pool_over_serial": rp,
                }  # fmt: skip
            )
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
