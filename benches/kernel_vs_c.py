"""swarmsmc's pair kernel against ../shared/perf/kernel.c, side by side in one run.

    .venv/bin/python benches/kernel_vs_c.py [--rounds R] [--sizes 6 100 1000 4000]
        [--kernel-c PATH] [--target SECONDS] [--quiet-wait SECONDS] [--json PATH]

Optional: needs gcc with OpenMP and cargo. It compiles kernel.c twice, as ANCHORS.md
names them: ``c_fm_symclamp`` (``gcc -O3 -march=native -ffast-math``) and
``c_fm_omp2_symclamp`` (the same with ``-fopenmp``, run with ``OMP_NUM_THREADS=2``),
both running the ``symclamp`` variant; and it builds ``examples/kernel_step.rs``, which
runs swarmsmc's kernel behind the same command line (``cargo build --release``: the
wheel's generic x86-64 build with run-time AVX2/AVX-512 dispatch, not
``-march=native``). Methods:

- ``c1``, ``c2``: the C kernel on 1 thread and on 2 (``c_fm_omp2_symclamp``);
- ``rs1``, ``rs2``: swarmsmc on at most 1 and 2 threads (the workspace measures whether
  the second pays, as a simulator does), every pair evaluated (``SWARMSMC_CELLS=0``);
- ``rs2_cells``: swarmsmc's default, which uses the cell list for spread swarms of
  N >= 512 (the C kernel has none, so this is not a like-for-like ratio).

One timed step is ``out = x + dt (v_cmd - grad J(x))`` from a fixed state (ANCHORS.md:
c1 = 0.01, c2 = 20, c3 = 1e4, dt = 0.01, v_cmd = (200, 0)). States: ``spread`` is the
seeded initial positions (``default_rng(12345)``, uniform in a square of side
50 sqrt(N) 10 ft); ``compact`` is that swarm after 300 steps (computed once with
swarmsmc's kernel and cached in the temp dir). Each process times REPS repetitions of K
steps (K calibrated to about ``--target`` s) and reports the median; every round runs
every (state, N, method) in shuffled order. Quoted: the median over rounds of each
time, and of each ratio to ``c2`` taken within a round. A 5-step check against the C
kernel prints the worst displacement error (it uses libmvec's exp, we our own). On a
shared host, ``--quiet-wait S`` waits up to S s before each round for the host to be
85% idle: OpenMP's and our 2-thread times are meaningless while another process holds
a core.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
KERNEL_C = ROOT.parent / "shared" / "perf" / "kernel.c"
REPS = 5


def idle_fraction(seconds: float = 1.0) -> float:
    """The host's idle CPU fraction over `seconds` (Linux /proc/stat; 1.0 elsewhere)."""

    def snap():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return v[3] + v[4], sum(v)

    try:
        a = snap()
        time.sleep(seconds)
        b = snap()
    except OSError:
        return 1.0
    return (b[0] - a[0]) / max(b[1] - a[1], 1)


def wait_for_quiet(limit: float, need: float = 0.85) -> float:
    """Waits up to `limit` s for the host to be at least `need` idle; returns the last
    idle fraction seen (the host is shared: a busy second core ruins 2-thread rounds)."""
    t0 = time.monotonic()
    idle = idle_fraction()
    while idle < need and time.monotonic() - t0 < limit:
        idle = idle_fraction(2.0)
    return idle


def build(kernel_c: Path, out: Path) -> dict[str, list[str]]:
    """Compiles the C kernels and our example; returns the command prefix per method."""
    out.mkdir(parents=True, exist_ok=True)
    flags = ["-O3", "-march=native", "-ffast-math"]
    c1, c2 = out / "c_fm", out / "c_fm_omp2"
    subprocess.run(["gcc", *flags, str(kernel_c), "-o", str(c1), "-lm"], check=True)
    subprocess.run(["gcc", *flags, "-fopenmp", str(kernel_c), "-o", str(c2), "-lm"], check=True)
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--example", "kernel_step"], cwd=ROOT, check=True
    )
    rs = str(ROOT / "target" / "release" / "examples" / "kernel_step")
    return {"c1": [str(c1), "symclamp"], "c2": [str(c2), "symclamp"], "rs": [rs]}


def env_for(method: str) -> dict[str, str]:
    env = dict(os.environ)
    env["OMP_NUM_THREADS"] = "2" if method == "c2" else "1"
    env["SWARMSMC_CELLS"] = "1" if method == "rs2_cells" else "0"
    return env


def command(bins, method, mode, state, n, k, last) -> list[str]:
    if method.startswith("c"):
        return [*bins[method], mode, str(state), str(n), str(k), str(last)]
    threads = "1" if method == "rs1" else "2"
    return [*bins["rs"], mode, str(state), str(n), str(k), str(last), threads]


def time_once(bins, method, state, n, k) -> float:
    """Median seconds per step over REPS repetitions of k steps, in a fresh process."""
    cmd = command(bins, method, "time", state, n, k, REPS)
    out = subprocess.run(cmd, env=env_for(method), capture_output=True, text=True, check=True)
    return statistics.median(float(v) for v in out.stdout.split())


def calibrate(bins, method, state, n, target) -> int:
    """Steps per repetition; from the slower of two trials, so a busy moment in a
    later round does not make a repetition run for minutes."""
    t = max(time_once(bins, method, state, n, 3) for _ in range(2))
    return max(3, int(target / max(t, 1e-9)))


def states(n: int, cache: Path, bins) -> dict[str, Path]:
    rng = np.random.default_rng(12345)
    spread = cache / f"spread-{n}.bin"
    rng.uniform(0.0, 50.0 * math.sqrt(n) * 10.0, (n, 2)).astype("<f8").tofile(spread)
    compact = cache / f"compact-{n}.bin"
    if not compact.exists():
        cmd = command(bins, "rs1", "verify", spread, n, 300, compact)
        subprocess.run(cmd, env=env_for("rs1"), check=True)
    return {"compact": compact, "spread": spread}


def check(bins, state: Path, n: int, cache: Path) -> float:
    """Worst |dx - dx_c| / max |dx_c| after 5 evolving steps, ours against C's."""
    x0 = np.fromfile(state, "<f8")
    outs = {}
    for m in ("c1", "rs1"):
        path = cache / f"check-{m}-{n}.bin"
        subprocess.run(command(bins, m, "verify", state, n, 5, path), env=env_for(m), check=True)
        outs[m] = np.fromfile(path, "<f8") - x0
    ref = outs["c1"]
    return float(np.abs(outs["rs1"] - ref).max() / np.abs(ref).max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--sizes", type=int, nargs="+", default=[6, 100, 1000, 4000])
    ap.add_argument("--kernel-c", type=Path, default=KERNEL_C)
    ap.add_argument("--target", type=float, default=0.15, help="seconds per repetition")
    ap.add_argument("--json", type=Path)
    ap.add_argument(
        "--quiet-wait", type=float, default=0.0, help="wait up to S s for an idle host per round"
    )
    a = ap.parse_args()
    if not a.kernel_c.exists():
        sys.exit(f"kernel_vs_c: {a.kernel_c} not found (give --kernel-c)")
    cache = Path(tempfile.gettempdir()) / "swarmsmc-kernel-vs-c"
    bins = build(a.kernel_c, cache)
    methods = ["c1", "c2", "rs1", "rs2", "rs2_cells"]
    cases = [(s, n) for n in a.sizes for s in ("compact", "spread")]
    files = {n: states(n, cache, bins) for n in a.sizes}
    for n in a.sizes:
        errs = [check(bins, files[n][s], n, cache) for s in ("compact", "spread")]
        print(f"N = {n}: 5-step displacement error against C {max(errs):.1e}", flush=True)
    ks = {
        (s, n, m): calibrate(bins, m, files[n][s], n, a.target) for s, n in cases for m in methods
    }
    times: dict[tuple, list[float]] = {key: [] for key in ks}
    ratios: dict[tuple, list[float]] = {key: [] for key in ks}
    for r in range(a.rounds):
        idle = wait_for_quiet(a.quiet_wait) if a.quiet_wait > 0 else idle_fraction()
        print(f"round {r + 1}: host {idle:.0%} idle at the start", file=sys.stderr, flush=True)
        order = [(s, n, m) for s, n in cases for m in methods]
        random.shuffle(order)
        got = {
            key: time_once(bins, key[2], files[key[1]][key[0]], key[1], ks[key]) for key in order
        }
        for key, t in got.items():
            times[key].append(t)
            ratios[key].append(t / got[(key[0], key[1], "c2")])
        print(f"round {r + 1}/{a.rounds} done", file=sys.stderr, flush=True)
    report(cases, methods, times, ratios)
    if a.json:
        rows = [
            {"state": s, "n": n, "method": m, "seconds": times[(s, n, m)],
             "ratio_to_c2": ratios[(s, n, m)]}
            for s, n in cases for m in methods
        ]  # fmt: skip
        a.json.write_text(json.dumps(rows, indent=1))


def report(cases, methods, times, ratios) -> None:
    med = statistics.median
    print("\ncell = µs per step / ns per ordered pair / × c_fm_omp2_symclamp (same round)")
    print(f"{'state':>8} {'N':>5} " + " ".join(f"{m:>26}" for m in methods))
    for s, n in cases:
        pairs = max(n * (n - 1), 1)
        cells = []
        for m in methods:
            t = med(times[(s, n, m)])
            cells.append(f"{t * 1e6:.4g} / {t * 1e9 / pairs:.3g} / {med(ratios[(s, n, m)]):.3g}x")
        print(f"{s:>8} {n:>5} " + " ".join(f"{c:>26}" for c in cells))


if __name__ == "__main__":
    main()
