"""Memory exhaustion (issue 19, item 1): every allocation whose size the input decides
fails as MemoryError, never as an abort ("memory allocation of N bytes failed", exit
134) or a PanicException.

Each case runs in a fresh interpreter that builds its input, then calls the binding
under a ladder of address-space limits (RLIMIT_AS, soft limit only, so that it can be
raised again) from just above what the process uses up to plenty: at every rung the
call must either succeed or raise MemoryError. An abort kills the child and fails the
test. The oracle is the operating system's limit, not our own accounting."""

import subprocess
import sys
import textwrap

import pytest

PRELUDE = """
import gc, resource, sys
import numpy as np
import swarmsmc as sw

def vm():
    for line in open("/proc/self/status"):
        if line.startswith("VmSize"):
            return int(line.split()[1]) * 1024

rng = np.random.default_rng(0)
hard = resource.getrlimit(resource.RLIMIT_AS)[1]

def ladder(fn, top_mb, rungs=12):
    # Free heap the imports left behind would serve a small call even at the lowest
    # rung (no new address space needed), where it must not fit: take it up first with
    # blocks below the mmap threshold, and keep the collector from freeing any.
    gc.collect()
    gc.disable()
    ballast = [bytearray(32 * 1024) for _ in range(256)]  # 8 MB
    base = vm()
    seen = set()
    for k in range(rungs + 1):
        lim = base + int(top_mb * 2**20 * k / rungs)
        resource.setrlimit(resource.RLIMIT_AS, (lim, hard))
        try:
            fn()
            seen.add("ok")
        except MemoryError as e:
            assert "cannot allocate" in str(e) or not str(e) or "Unable" in str(e), str(e)
            seen.add("MemoryError")
        finally:
            resource.setrlimit(resource.RLIMIT_AS, (hard, hard))
    del ballast
    print(" ".join(sorted(seen)))
"""

# name: (setup, call, top of the ladder in MB). The inputs are built before the limit.
CASES = {
    # A spread swarm: the cell list keeps the gradient O(N), so the call can succeed.
    "gradient-cells": (
        "X = rng.uniform(0, 3.5e5, (250_000, 2)); pot = sw.SwarmPotential(c3=1e4)",
        "pot.gradient(X)",
        100,
    ),
    # A dense swarm of 20 000: 16 row blocks of 5·N doubles per thread. The ladder's top
    # leaves room for a pool thread's malloc arena (64 MB of address space on glibc):
    # at 24 MB the rungs above what the call needs (about 18 MB) did not always fit.
    "gradient-dense": (
        "X = rng.uniform(0, 50, (20_000, 2)); pot = sw.SwarmPotential(c3=1e4)",
        "pot.gradient(X)",
        192,
        16,
    ),
    "gradient_rate": (
        "X = rng.uniform(0, 50, (20_000, 2)); pot = sw.SwarmPotential(c3=1e4)",
        "pot.gradient_rate(X, X)",
        6,
        8,
    ),
    "circle-distance": (
        "X = rng.uniform(-1e3, 1e3, (1_000_000, 2)); c = sw.Circle((0, 0), 10.0)",
        "c.distance(X)",
        60,
    ),
    "circle-closest": (
        "X = rng.uniform(-1e3, 1e3, (1_000_000, 2)); c = sw.Circle((0, 0), 10.0)",
        "c.closest_points(X)",
        75,
    ),
    "polygon-normals": (
        "X = rng.uniform(-5, 5, (500_000, 2));"
        " p = sw.Polygon([[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]])",
        "p.normals(X)",
        50,
    ),
    "ellipse-contains": (
        "X = rng.uniform(-5, 5, (1_000_000, 2)); e = sw.Ellipse((0, 0), (3, 1))",
        "e.contains(X)",
        50,
    ),
    # Issue 23 item 15: the episodes of a vector environment were cloned infallibly.
    "vector-env": (
        "from swarmsmc.envs import SwarmVectorEnv; sc = sw.Scenario.builtin('tracking');"
        " SwarmVectorEnv(sc, 2).reset(seed=0)",
        "SwarmVectorEnv(sc, 5000)",
        600,
    ),
    "obstacle_potential": (
        "X = rng.uniform(-1e3, 1e3, (1_000_000, 2)); c = sw.Circle((0, 0), 10.0)",
        "sw.obstacle_potential(X, [c])",
        100,
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_exhaustion_is_a_memory_error_at_every_limit(name):
    """Guards issue 19 item 1: under any address-space limit the binding succeeds or
    raises MemoryError; it never aborts the interpreter."""
    setup, call, top, *rungs = CASES[name]
    code = PRELUDE + f"{setup}\nladder(lambda: {call}, {top}, {(rungs or [12])[0]})\n"
    p = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, f"exit {p.returncode}: {p.stderr[-1500:]}"
    seen = p.stdout.split()
    # The ladder must reach both outcomes, or it tested nothing.
    assert seen == ["MemoryError", "ok"], (seen, p.stderr[-500:])


def test_cli_bench_out_of_memory_is_one_line():
    """Guards issue 19 item 1 for `swarmsmc bench --sizes 100000000` (it aborted with
    exit 134): under a limit it exits 1 with one line on stderr."""
    code = PRELUDE + textwrap.dedent(
        """
        from swarmsmc.cli import main
        lim = vm() + 200 * 2**20
        resource.setrlimit(resource.RLIMIT_AS, (lim, hard))
        sys.exit(main(["bench", "--sizes", "100000000"]))
        """
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 1, (p.returncode, p.stderr[-1500:])
    assert p.stderr.startswith("swarmsmc: out of memory") and p.stderr.count("\n") == 1, p.stderr
