"""Time per gradient step against swarm size, 1 and 2 threads, against numpy.

Writes a log-log plot (default docs/scaling.png) and prints the table. Two states:
"compact" (uniform in a square of side 20·√N ft: every exp argument in range) and
"spread" (side 50·√N·10 ft, the ANCHORS initial state: most pairs far apart, where the
cell list applies). Run: ``.venv/bin/python benches/scaling.py [--out PNG]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import swarmsmc as sw  # noqa: E402
from reference_numpy import gradient_numpy  # noqa: E402

SIZES = [6, 12, 25, 50, 100, 200, 400, 800, 1600, 3200, 6400, 8000]


def best_time(f, budget: float = 0.25, repeats: int = 5) -> float:
    """Median over `repeats` of the mean time of f() in a loop of about `budget` s."""
    f()
    t0 = time.perf_counter()
    f()
    one = max(time.perf_counter() - t0, 1e-7)
    k = max(1, int(budget / repeats / one))
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(k):
            f()
        out.append((time.perf_counter() - t0) / k)
    return float(np.median(out))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="docs/scaling.png")
    ap.add_argument("--numpy-max", type=int, default=1600)
    a = ap.parse_args()
    rng = np.random.default_rng(12345)
    pot = sw.SwarmPotential(0.01, 20.0, 1e4)
    rows = []
    head = ("N", "state", "1 thr µs", "2 thr µs", "numpy µs", "ns/pair 2thr")
    print("{:>6} {:>8} {:>11} {:>11} {:>11} {:>13}".format(*head))
    for n in SIZES:
        for state, side in (("compact", 20.0 * np.sqrt(n)), ("spread", 50.0 * np.sqrt(n) * 10)):
            X = rng.uniform(0, side, (n, 2))
            sw.set_threads(1)
            t1 = best_time(lambda X=X: pot.gradient(X))
            sw.set_threads(2)
            t2 = best_time(lambda X=X: pot.gradient(X))
            sw.set_threads(0)
            tn = np.nan
            if n <= a.numpy_max:
                ref = lambda X=X: gradient_numpy(X, 0.01, 20.0, 1e4)  # noqa: E731
                tn = best_time(ref, budget=0.3, repeats=3)
            rows.append((n, state, t1, t2, tn))
            pairs = max(n * (n - 1), 1)
            cells = (n, state, t1 * 1e6, t2 * 1e6, tn * 1e6, t2 * 1e9 / pairs)
            print("{:>6} {:>8} {:>11.2f} {:>11.2f} {:>11.1f} {:>13.3f}".format(*cells))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 6), dpi=110)
    for state, ls in (("compact", "-"), ("spread", "--")):
        r = [x for x in rows if x[1] == state]
        ns = [x[0] for x in r]
        ax.loglog(ns, [x[2] for x in r], "o" + ls, label=f"swarmsmc, 1 thread ({state})")
        ax.loglog(ns, [x[3] for x in r], "s" + ls, label=f"swarmsmc, 2 threads ({state})")
        ax.loglog(ns, [x[4] for x in r], "^" + ls, label=f"numpy broadcasting ({state})")
    ax.set_xlabel("swarm size N")
    ax.set_ylabel("time per gradient evaluation (s)")
    ax.set_title("∇J of eq. (6): swarmsmc against numpy on the 2-vCPU CI machine")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(a.out)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
