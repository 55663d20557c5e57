"""Environment steps per second against VMAS, side by side in one run (issue 28).

    .venv/bin/python benches/vmas_compare.py [--agents 6 50] [--copies 1 64 1024 16384]
                                             [--rounds 3] [--steps 50] [--threads 1]

Optional: it needs ``vmas`` and ``torch`` (``pip install torch --index-url
https://download.pytorch.org/whl/cpu && pip install vmas``), and says so and exits 0
when either is missing.

Method:

- **swarmsmc:** ``SwarmVectorEnv`` on ``hover`` (double integrators, the holonomic
  vehicle nearest VMAS's), with ``swarm.count = N``, K copies, decision interval 0.1 s
  (10 core steps), `--threads` threads.
- **VMAS:** ``vmas.make_env("navigation", num_envs=K, n_agents=N, device="cpu",
  continuous_actions=True)``, with ``torch.set_num_threads(--threads)``; its spawn square
  grows with √N so that N = 50 agents and goals fit (the default fits N = 6).
- **Actions.** Both sides get seeded uniform actions drawn before the timed region
  (VMAS: one (K, 2) tensor per agent; swarmsmc: one (K, N, 2) array).
- **Rounds.** Each round runs swarmsmc then VMAS for `--steps` steps from fresh, reset
  environments. The process is pinned to the first `--threads` CPUs (Linux), so the two
  sides share the same cores.
- **What is printed.** Env steps/s is K × steps / seconds. Per (N, K) the script prints
  the median over rounds of each side and the median of the per-round ratios
  (swarmsmc / VMAS).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np


def _have() -> str | None:
    """What is missing for the comparison, or None."""
    for mod in ("torch", "vmas"):
        try:
            __import__(mod)
        except ImportError:
            return mod
    return None


def swarmsmc_rate(n: int, k: int, steps: int, threads: int, seed: int) -> float:
    import swarmsmc as sw
    from swarmsmc.envs import SwarmVectorEnv

    # The spawn disc grows with N as the spacing asks (0.5·δ·√N, δ = 100 ft).
    radius = max(150.0, 50.0 * n**0.5 * 1.2)
    sc = sw.Scenario.builtin("hover").replace(
        **{"swarm.count": n, "sim.duration": 1e4, "swarm.spawn.radius": radius}
    )
    env = SwarmVectorEnv(sc, k, threads=threads)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    acts = rng.uniform(-1, 1, (steps, k, n, 2))
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    return k * steps / (time.perf_counter() - t0)


def vmas_rate(n: int, k: int, steps: int, seed: int) -> float:
    import torch
    import vmas

    # VMAS's spawner places N agents and N goals at least 0.25 apart by rejection in a
    # square of half-side `world_spawning_x` (1 by default): at N = 50 it never finds
    # room. The square grows with √N (N = 6 keeps the default).
    half = max(1.0, 0.25 * (2 * n) ** 0.5)
    env = vmas.make_env(
        "navigation",
        num_envs=k,
        n_agents=n,
        device="cpu",
        continuous_actions=True,
        seed=seed,
        world_spawning_x=half,
        world_spawning_y=half,
    )
    env.reset()
    g = torch.Generator().manual_seed(seed)
    acts = [[2 * torch.rand(k, 2, generator=g) - 1 for _ in range(n)] for _ in range(steps)]
    t0 = time.perf_counter()
    with torch.no_grad():
        for a in acts:
            env.step(a)
    return k * steps / (time.perf_counter() - t0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, nargs="+", default=[6, 50])
    ap.add_argument("--copies", type=int, nargs="+", default=[1, 64, 1024, 16384])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    missing = _have()
    if missing:
        print(f"vmas_compare: skipped, {missing!r} is not installed (see the docstring)")
        return 0
    import torch

    torch.set_num_threads(args.threads)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, set(range(args.threads)))
    print(f"threads {args.threads}, {args.rounds} interleaved rounds of {args.steps} steps")
    print(f"{'N':>4} {'K':>6} {'swarmsmc /s':>12} {'VMAS /s':>12} {'ratio':>7}")
    for n in args.agents:
        for k in args.copies:
            ours, theirs, ratio = [], [], []
            for r in range(args.rounds):
                a = swarmsmc_rate(n, k, args.steps, args.threads, r)
                b = vmas_rate(n, k, args.steps, r)
                ours.append(a)
                theirs.append(b)
                ratio.append(a / b)
            print(
                f"{n:>4} {k:>6} {statistics.median(ours):>12.0f} "
                f"{statistics.median(theirs):>12.0f} {statistics.median(ratio):>6.2f}×",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
