"""Time swarmsmc against numpy (and numba) on this machine: the swarm gradient and the closed loop.

    .venv/bin/python benches/compare.py [--quick] [--json PATH] [--rounds R]

Method (shared/perf/ANCHORS.md):

- Gradient: one timed "step" is a full kinematic step ``out = X + dt (v_cmd - g(X))``
  into a separate buffer, always from the same fixed state (c1 = 0.01, c2 = 20,
  c3 = 1e4, dt = 0.01, v_cmd = (200, 0)). States: ``spread`` is the seeded initial
  positions (uniform in a square of side 50 sqrt(N) 10 ft, ``default_rng(12345)``);
  ``compact`` is the swarm after 300 such steps (computed once with the Rust gradient
  for speed and cached in the temp dir; numpy gives the same state to round-off).
  Methods: ``rust`` (``sw.SwarmPotential.gradient`` from Python, update in numpy),
  ``numpy`` (the researcher's broadcasting version), ``numpy_tuned`` (planes, in-place,
  einsum), ``numba_par`` (``@njit(parallel=True)``, prange over i, step fused in the loop).
- Closed loop: one step of the point-mass SMC loop, ``_core.Simulator.step`` against
  ``ClosedLoopNumpy.step``, over the same K steps from the same initial state (fresh
  simulators built outside the timed region), for N = 6 with 20 circles, N = 50 and 200.
- Each repetition runs K calls, K calibrated so one repetition takes about
  ``--target`` s. Every round runs every (case, method) in shuffled order, ``--reps``
  repetitions each, and keeps the median; the figure quoted is the median over rounds,
  and every ratio is the median over rounds of the ratio taken within a round.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reference_numpy as rn  # noqa: E402
import swarmsmc as sw  # noqa: E402
from swarmsmc import _core  # noqa: E402

C1, C2, C3 = 0.01, 20.0, 1e4
DT = 0.01
V_CMD = np.array([200.0, 0.0])


# --------------------------------------------------------------------------------------
# states


def spread_state(n):
    """The seeded initial positions of ANCHORS.md."""
    rng = np.random.default_rng(12345)
    return rng.uniform(0.0, 50.0 * math.sqrt(n) * 10.0, (n, 2))


def compact_state(n, cache_dir):
    """The spread state after 300 kinematic steps (cached)."""
    path = Path(cache_dir) / f"compact-{n}-c1{C1}-c2{C2}-c3{C3}-dt{DT}.npy"
    if path.exists():
        return np.load(path)
    pot = sw.SwarmPotential(C1, C2, C3)
    x = spread_state(n)
    for _ in range(300):
        x = x + DT * (V_CMD - pot.gradient(x))
    path.parent.mkdir(parents=True, exist_ok=True)
    np.save(path, x)
    return x


# --------------------------------------------------------------------------------------
# gradient methods: f(X, out) performs one kinematic step into out


def gradient_methods():
    pot = sw.SwarmPotential(C1, C2, C3)

    def update(X, g, out):
        np.subtract(V_CMD, g, out=out)
        out *= DT
        out += X
        return out

    methods = {
        "rust": lambda X, out: update(X, pot.gradient(X), out),
        "numpy": lambda X, out: update(X, rn.gradient_numpy(X, C1, C2, C3), out),
        "numpy_tuned": lambda X, out: update(X, rn.gradient_numpy_tuned(X, C1, C2, C3), out),
    }
    if rn.numba_available():
        methods["numba_par"] = lambda X, out: rn.step_numba(X, C1, C2, C3, DT, V_CMD, out)
    return methods


def check_gradients(methods, states):
    """max |dx - dx_ref| / max |dx_ref| for one step against numpy, per method."""
    worst = {m: 0.0 for m in methods}
    for X in states.values():
        ref = methods["numpy"](X, np.empty_like(X)) - X
        scale = np.abs(ref).max()
        for name, f in methods.items():
            got = f(X, np.empty_like(X)) - X
            worst[name] = max(worst[name], float(np.abs(got - ref).max() / scale))
    return worst


# --------------------------------------------------------------------------------------
# timing


def calibrate(fn, target):
    """Calls per repetition so that one repetition takes about ``target`` s."""
    fn()  # warm-up (numba compiles here, buffers get allocated)
    t0 = time.perf_counter()
    fn()
    t1 = time.perf_counter() - t0
    k = 1
    if t1 < target / 4:
        # a few more calls for a better estimate of a fast function
        k = max(1, int(0.01 / max(t1, 1e-7)))
        t0 = time.perf_counter()
        for _ in range(k):
            fn()
        t1 = (time.perf_counter() - t0) / k
    return max(1, round(target / max(t1, 1e-9)))


def time_per_call(fn, k, reps):
    """Median over ``reps`` repetitions of the time per call, s."""
    vals = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for _ in range(k):
            fn()
        vals.append((time.perf_counter() - t0) / k)
    return statistics.median(vals)


def run_rounds(cases, rounds, reps, seed, label):
    """cases: {(case, method): (fn, k)} -> {(case, method): [per-round s/call]}."""
    rng = random.Random(seed)
    out = {key: [] for key in cases}
    groups = {}
    for case, method in cases:
        groups.setdefault(case, []).append(method)
    for r in range(rounds):
        t0 = time.perf_counter()
        for case, ms in groups.items():
            ms = ms[:]
            rng.shuffle(ms)
            for m in ms:
                fn, k = cases[(case, m)]
                out[(case, m)].append(time_per_call(fn, k, reps))
        print(
            f"  {label} round {r + 1}/{rounds}: {time.perf_counter() - t0:.1f} s", file=sys.stderr
        )
    return out


def ratio_median(times, case, num, den):
    return statistics.median(
        a / b for a, b in zip(times[(case, num)], times[(case, den)], strict=True)
    )


# --------------------------------------------------------------------------------------
# closed loop


def closed_loop_cases():
    """(label, config) for the closed-loop timings."""
    circles = []
    for k in range(10):
        x = 300.0 + 150.0 * k
        circles.append((x, 380.0 + 20.0 * (k % 3), 60.0, 1e8, 400.0))
        circles.append((x + 75.0, -380.0 - 20.0 * (k % 2), 60.0, 1e8, 400.0))
    return [
        ("N=6, 20 circles", rn.straight_line_config(6, circles, duration=1e4, record_every=10**9)),
        ("N=50", rn.straight_line_config(50, (), duration=1e4, record_every=10**9)),
        ("N=200", rn.straight_line_config(200, (), duration=1e4, record_every=10**9)),
    ]


def closed_loop_methods(cfg, target):
    """{method: (fn, steps)}: each call runs K steps from the initial state."""
    probe = rn.ClosedLoopNumpy.from_config(cfg, record=False)
    probe.step(5)
    t0 = time.perf_counter()
    probe.step(20)
    t_np = (time.perf_counter() - t0) / 20
    steps = int(min(2000, max(50, round(target / t_np))))
    probe_rust = _core.Simulator(cfg)
    t0 = time.perf_counter()
    probe_rust.step(steps)
    t_rs = (time.perf_counter() - t0) / steps
    m_rust = max(1, math.ceil(target / (steps * t_rs)))

    def numpy_run():
        sim = rn.ClosedLoopNumpy.from_config(cfg, record=False)
        t0 = time.perf_counter()
        sim.step(steps)
        return time.perf_counter() - t0

    def rust_run():
        sims = [_core.Simulator(cfg) for _ in range(m_rust)]
        t0 = time.perf_counter()
        for s in sims:
            s.step(steps)
        return time.perf_counter() - t0

    return {"rust": (rust_run, steps * m_rust), "numpy": (numpy_run, steps)}, steps


def run_closed_loop(rounds, reps, target, seed):
    rng = random.Random(seed)
    cases = closed_loop_cases()
    prepared = {}
    for label, cfg in cases:
        prepared[label] = closed_loop_methods(cfg, target)
    times = {(label, m): [] for label, _ in cases for m in ("rust", "numpy")}
    for r in range(rounds):
        t0 = time.perf_counter()
        for label, _ in cases:
            methods, _ = prepared[label]
            order = list(methods)
            rng.shuffle(order)
            for m in order:
                fn, count = methods[m]
                vals = [fn() / count for _ in range(reps)]
                times[(label, m)].append(statistics.median(vals))
        print(
            f"  closed loop round {r + 1}/{rounds}: {time.perf_counter() - t0:.1f} s",
            file=sys.stderr,
        )
    steps = {label: prepared[label][1] for label, _ in cases}
    return [label for label, _ in cases], times, steps


# --------------------------------------------------------------------------------------


def machine():
    info = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
    }
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        root = Path(__file__).resolve().parents[1]
        head = subprocess.run(
            ["git", "-C", str(root), "describe", "--always", "--dirty"],
            capture_output=True,
            text=True,
            timeout=10,
        )
        info["git"] = head.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    if rn.numba_available():
        import numba

        info["numba"] = numba.__version__
        info["numba_threads"] = numba.config.NUMBA_NUM_THREADS
    return info


def fmt(x, digits=3):
    if x == 0 or not math.isfinite(x):
        return str(x)
    mag = math.floor(math.log10(abs(x)))
    return f"{x:.{max(0, digits - 1 - mag)}f}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="3 rounds, short repetitions")
    ap.add_argument(
        "--rounds", type=int, default=None, help="interleaved rounds (default 6, quick 3)"
    )
    ap.add_argument(
        "--reps", type=int, default=None, help="repetitions per round (default 3, quick 2)"
    )
    ap.add_argument(
        "--target", type=float, default=None, help="s per repetition (default 0.15, quick 0.04)"
    )
    ap.add_argument("--sizes", type=int, nargs="+", default=[6, 100, 1000, 4000])
    ap.add_argument("--no-closed-loop", action="store_true")
    ap.add_argument("--json", type=Path, default=None, help="save the results here")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "swarmsmc-bench")
    a = ap.parse_args(argv)
    rounds = a.rounds or (3 if a.quick else 6)
    reps = a.reps or (2 if a.quick else 3)
    target = a.target or (0.04 if a.quick else 0.15)

    methods = gradient_methods()
    names = list(methods)
    if "numba_par" not in methods:
        print(
            "numba is not installed: skipping numba_par (pip install '.[bench]')", file=sys.stderr
        )

    print("preparing states ...", file=sys.stderr)
    states = {}
    for n in a.sizes:
        states[(n, "compact")] = compact_state(n, a.cache)
        states[(n, "spread")] = spread_state(n)

    check = check_gradients(methods, states)

    cases = {}
    for (n, st), X in states.items():
        out = np.empty_like(X)
        for m, f in methods.items():

            def call(f=f, X=X, out=out):
                f(X, out)

            cases[((n, st), m)] = (call, calibrate(call, target))
    print(f"gradient: {rounds} rounds x {reps} reps", file=sys.stderr)
    gt = run_rounds(cases, rounds, reps, a.seed, "gradient")

    lines = []
    lines.append(
        "## Swarm gradient: one kinematic step, ns per ordered pair (median over rounds)\n"
    )
    lines.append(f"rounds: {rounds}, repetitions per round: {reps}, ~{target} s per repetition\n")
    others = [m for m in names if m != "numpy"]
    hdr = ["N", "state"] + [f"{m} ns/pair" for m in names] + [f"{m} ms/step" for m in names]
    hdr += [f"numpy / {m}" for m in others] + ["numpy_tuned / rust"]
    lines.append("| " + " | ".join(hdr) + " |")
    lines.append("|" + "---|" * len(hdr))
    results = {
        "machine": machine(),
        "settings": vars(a) | {"rounds": rounds, "reps": reps, "target": target},
    }
    results["settings"] = {k: str(v) for k, v in results["settings"].items()}
    results["gradient_check_rel"] = check
    results["gradient"] = []
    for n, st in states:
        pairs = n * (n - 1)
        med = {m: statistics.median(gt[((n, st), m)]) for m in names}
        ratios = {m: ratio_median(gt, (n, st), "numpy", m) for m in others}
        tr = ratio_median(gt, (n, st), "numpy_tuned", "rust")
        row = [str(n), st]
        row += [fmt(med[m] / pairs * 1e9) for m in names]
        row += [fmt(med[m] * 1e3) for m in names]
        row += [fmt(ratios[m]) + "x" for m in others] + [fmt(tr) + "x"]
        lines.append("| " + " | ".join(row) + " |")
        results["gradient"].append(
            {
                "n": n,
                "state": st,
                "s_per_step_median": med,
                "s_per_step_rounds": {m: gt[((n, st), m)] for m in names},
                "ns_per_pair": {m: med[m] / pairs * 1e9 for m in names},
                "numpy_over": ratios,
                "numpy_tuned_over_rust": tr,
                "calls_per_rep": {m: cases[((n, st), m)][1] for m in names},
            }
        )
    lines.append("")
    lines.append(
        "one-step check against numpy (max |dx - dx_numpy| / max |dx_numpy|): "
        + ", ".join(f"{m} {v:.1e}" for m, v in check.items())
    )

    if not a.no_closed_loop:
        print("closed loop ...", file=sys.stderr)
        labels, ct, steps = run_closed_loop(rounds, reps, target, a.seed)
        lines.append("")
        lines.append("## Closed loop: one point-mass SMC step (median over rounds)\n")
        lines.append("| case | steps timed | rust us/step | numpy us/step | numpy / rust |")
        lines.append("|---|---|---|---|---|")
        results["closed_loop"] = []
        for label in labels:
            r = statistics.median(ct[(label, "rust")])
            p = statistics.median(ct[(label, "numpy")])
            ratio = ratio_median(ct, label, "numpy", "rust")
            lines.append(
                f"| {label} | {steps[label]} | {fmt(r * 1e6)} | {fmt(p * 1e6)} | {fmt(ratio)}x |"
            )
            results["closed_loop"].append(
                {
                    "case": label,
                    "steps": steps[label],
                    "rust_s_per_step": r,
                    "numpy_s_per_step": p,
                    "numpy_over_rust": ratio,
                    "rounds": {"rust": ct[(label, "rust")], "numpy": ct[(label, "numpy")]},
                }
            )

    text = "\n".join(lines)
    print(text)
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(results, indent=2))
        print(f"\nsaved {a.json}", file=sys.stderr)


if __name__ == "__main__":
    main()
