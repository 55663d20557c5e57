"""Environment steps per second: the envs against the same episodes through
`swarmsmc.Simulator` in a Python loop, side by side in one run.

    .venv/bin/python benches/envs.py [--scenario tactical] [--copies 64] [--rounds 5]

Method: 6 UAVs (the scenario's), decision interval 0.1 s (10 core steps of dt = 0.01 s);
single episodes of `--seconds` s (default 200), batched ones of `--batched-seconds` s
(default 20, × K copies). The actions are drawn once (seeded, uniform in [-1, 1]) and
replayed by every method, so every method flies the same episodes:

- ``env``: ``SwarmEnv.step`` (one copy);
- ``raw``: ``Simulator.command`` for each UAV still in the swarm, ``Simulator.step(10)``,
  then ``Simulator.fail`` for those that collided (the env's rule; without it the
  episodes part at the first collision);
- ``core``: ``_core.Batch.step`` directly (the Rust call the envs make, no Python layer);
- ``vec``: ``SwarmVectorEnv.step`` over K copies (one call for all K), default threads
  and one thread;
- ``raw×K``: K Simulators in a Python loop, as ``raw``.

Each round runs every method once in that order from fresh objects (built outside the
timed region); the figure quoted is the median over rounds, ratios within a round then
the median. The env layer's overhead per step is (env − core) time per env step. The
final positions of ``env`` and ``raw`` are compared bit for bit (same episodes).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import swarmsmc as sw
from swarmsmc.envs import SwarmEnv, SwarmVectorEnv


def _scenario(name: str, seconds: float) -> sw.Scenario:
    sc = sw.Scenario.resolve(name).replace(**{"sim.duration": seconds})
    # As the envs run it: two frames recorded (the record is not what is measured).
    steps = round(seconds / sc["sim.dt"])
    return sc.replace(**{"sim.record_every": steps})


def run_env(sc, acts):
    env = SwarmEnv(sc)
    env.reset()
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    return time.perf_counter() - t0, env.positions


def _raw_decision(sim: sw.Simulator, a: np.ndarray, scale: float, repeat: int) -> None:
    """One decision as a Python user would write it with the env's rules: command the
    UAVs still in the swarm, step, and take out those that collided (read from the
    core's event list, which stays short: commands are events only when they begin)."""
    seen = len(sim._core.events())
    for i in range(a.shape[0]):
        if sim.active[i]:
            sim.command(i, a[i] * scale)
    sim.step(repeat)
    for _, kind, agent, _ in sim._core.events()[seen:]:
        if kind == "collision" and sim.active[agent]:
            sim.fail(agent)


def run_raw(sc, acts, scale, repeat):
    sim = sw.Simulator(sc)
    t0 = time.perf_counter()
    for a in acts:
        _raw_decision(sim, a, scale, repeat)
    return time.perf_counter() - t0, sim.positions


def run_core(sc, acts, scale):
    env = SwarmEnv(sc)
    env.reset()
    b = env._batch
    accel = [np.ascontiguousarray(a[None] * scale, dtype=np.float64) for a in acts]
    t0 = time.perf_counter()
    for a in accel:
        b.step(a)
    return time.perf_counter() - t0, b.positions()[0]


def run_vec(sc, acts_k, k, threads=None):
    v = SwarmVectorEnv(sc, k, threads=threads)
    v.reset()
    t0 = time.perf_counter()
    for a in acts_k:
        v.step(a)
    return time.perf_counter() - t0, v.threads


def run_raw_k(sc, acts_k, scale, repeat, k):
    sims = [sw.Simulator(sc) for _ in range(k)]
    t0 = time.perf_counter()
    for a in acts_k:
        for c, sim in enumerate(sims):
            _raw_decision(sim, a[c], scale, repeat)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="tactical")
    ap.add_argument("--seconds", type=float, default=200.0)
    ap.add_argument("--batched-seconds", type=float, default=20.0)
    ap.add_argument("--copies", type=int, default=64)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    sc = _scenario(args.scenario, args.seconds)
    sck = _scenario(args.scenario, args.batched_seconds)
    probe = SwarmEnv(sc)
    scale, repeat, n = probe.options.accel_scale, probe.options.repeat, sc.count
    steps = round(args.seconds / probe.options.decision_dt) - 1
    steps_k = round(args.batched_seconds / probe.options.decision_dt) - 1
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    acts_k = rng.uniform(-1, 1, (steps_k, args.copies, n, 2)).astype(np.float32)
    acts64 = acts.astype(np.float64)
    rows: dict[str, list[float]] = {}
    same = True
    threads = 0
    for _ in range(args.rounds):
        te, pe = run_env(sc, acts)
        tr, pr = run_raw(sc, acts64, scale, repeat)
        tc, pc = run_core(sc, acts64, scale)
        tv, threads = run_vec(sck, acts_k, args.copies)
        tv1, _ = run_vec(sck, acts_k, args.copies, threads=1)
        trk = run_raw_k(sck, acts_k.astype(np.float64), scale, repeat, args.copies)
        same &= bool(np.array_equal(pe, pr) and np.array_equal(pe, pc))
        for key, t, count in [
            ("env", te, steps),
            ("raw", tr, steps),
            ("core", tc, steps),
            ("vec", tv, steps_k * args.copies),
            ("vec1", tv1, steps_k * args.copies),
            ("raw×K", trk, steps_k * args.copies),
        ]:
            rows.setdefault(key, []).append(count / t)
        rows.setdefault("env/raw", []).append(tr / te)
        rows.setdefault("vec/raw×K", []).append(trk / tv)
        rows.setdefault("vec1/raw×K", []).append(trk / tv1)
        rows.setdefault("overhead_us", []).append((te - tc) / steps * 1e6)
    med = {k: statistics.median(v) for k, v in rows.items()}
    print(
        f"{args.scenario}: {n} UAVs, decisions of {probe.options.decision_dt:g} s "
        f"({repeat} core steps each); single: {steps} decisions, batched: {steps_k} × "
        f"{args.copies} copies; {args.rounds} rounds, median"
    )
    print(f"  SwarmEnv.step                    {med['env']:10.0f} env steps/s")
    print(f"  Simulator.command+step (Python)  {med['raw']:10.0f} env steps/s")
    print(f"  _core.Batch.step (K = 1)         {med['core']:10.0f} env steps/s")
    print(
        f"  SwarmVectorEnv.step (K = {args.copies})    {med['vec']:10.0f} env steps/s"
        f"  ({threads} threads)"
    )
    print(f"  SwarmVectorEnv.step, 1 thread      {med['vec1']:10.0f} env steps/s")
    print(f"  {args.copies} Simulators in a Python loop   {med['raw×K']:10.0f} env steps/s")
    print(f"  single: env / raw speed          {med['env/raw']:10.2f}×")
    print(f"  batched: vec / raw×K speed       {med['vec/raw×K']:10.2f}×")
    print(f"  batched, 1 thread: vec / raw×K   {med['vec1/raw×K']:10.2f}×")
    print(f"  env layer over the core          {med['overhead_us']:10.1f} µs per env step")
    print(
        "  per round (min … max): "
        + ", ".join(f"{k} {min(v):.4g} … {max(v):.4g}" for k, v in rows.items())
    )
    print(f"  env and raw flew the same episodes (final positions bit for bit): {same}")


if __name__ == "__main__":
    main()
