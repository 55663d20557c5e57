"""SIGINT-to-exit latency of the long kernels (issue 19, item 3).

Each case runs in a fresh interpreter that prints READY and enters one long call; the
parent sends SIGINT 0.5 s later and measures the wall time from the signal until the
child has exited (with KeyboardInterrupt). Run: .venv/bin/python benches/sigint_latency.py
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import textwrap
import time

PRELUDE = """
import sys, numpy as np, swarmsmc as sw
rng = np.random.default_rng(0)
def cloud(n, side):
    return rng.uniform(-side, side, (n, 2))
"""

CASES = {
    "gradient": "sw.SwarmPotential(c3=1e4).gradient(np.vstack([cloud({n}, 50.0)] * 1))",
    "energy": "sw.SwarmPotential(c3=1e4).energy(cloud({n}, 50.0))",
    "gradient_rate": "sw.SwarmPotential(c3=1e4).gradient_rate(cloud({n}, 50.0), cloud({n}, 1.0))",
    "aggregate": (
        "sw.aggregate(cloud({n}, 30.0 * {n} ** 0.5), sw.SwarmPotential(c3=1e4),"
        " steps=10**6 // {n} + 400, dt=0.05)"
    ),
    "obstacle_potential": (
        "sw.obstacle_potential(cloud({n} * 200, 5e3), [sw.Circle((0, 0), 100.0)] * 200)"
    ),
}
# The one-shot kernels finish before the signal at small N: repeat them.
LOOP = "for _ in range(10**9):\n    {call}"


def latency(case: str, n: int, delay: float = 0.5) -> tuple[float, str]:
    call = CASES[case].format(n=n)
    body = call if case == "aggregate" else LOOP.format(call=call)
    code = PRELUDE + "print('READY', flush=True)\n" + textwrap.dedent(body) + "\n"
    p = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert p.stdout is not None
    line = p.stdout.readline()
    if "READY" not in line:
        raise RuntimeError(p.stderr.read() if p.stderr else "no READY")
    time.sleep(delay)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        p.kill()
        return float("inf"), "timeout"
    dt = time.perf_counter() - t0
    last = err.strip().splitlines()[-1] if err.strip() else f"exit {p.returncode}"
    return dt, last


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", nargs="+", default=list(CASES))
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 5000, 20000])
    a = ap.parse_args()
    for case in a.cases:
        for n in a.sizes:
            dt, last = latency(case, n)
            print(f"{case:20s} N={n:6d}  SIGINT→exit {dt:7.3f} s  ({last})", flush=True)


if __name__ == "__main__":
    main()
