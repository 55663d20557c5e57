"""Ctrl-C inside long kernels (issue 19, item 3): a SIGINT stops a call that would run
for minutes, as the exception the signal handler raised. No timing is asserted beyond
"long before the call could have finished" (benches/sigint_latency.py measures)."""

import signal
import subprocess
import sys
import textwrap
import time

import pytest

PRELUDE = """
import signal, sys
import numpy as np
import swarmsmc as sw
rng = np.random.default_rng(0)
"""

# Each runs for far longer than the test waits (energy of 200 000 agents: ~2 min).
CALLS = {
    "energy": "sw.SwarmPotential(c3=1e4).energy(rng.uniform(0, 50, (200_000, 2)))",
    "gradient": "sw.SwarmPotential(c3=1e4).gradient(rng.uniform(0, 50, (200_000, 2)))",
    "gradient_rate": (
        "sw.SwarmPotential(c3=1e4).gradient_rate(*[rng.uniform(0, 50, (200_000, 2))] * 2)"
    ),
    "obstacle_potential": (
        "sw.obstacle_potential(rng.uniform(-1e4, 1e4, (200_000, 2)),"
        " [sw.Circle((0, 0), 10.0)] * 5000, influence=1e6)"
    ),
}


def interrupt(code, wait=0.5, timeout=30.0):
    """Starts `code` in a fresh interpreter, SIGINTs it `wait` s after READY, and returns
    (exit code, stderr, seconds from the signal to exit)."""
    p = subprocess.Popen(
        [sys.executable, "-c", PRELUDE + textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert "READY" in p.stdout.readline()
    time.sleep(wait)
    p.send_signal(signal.SIGINT)
    t0 = time.perf_counter()
    try:
        _, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        pytest.fail("SIGINT did not stop the call")
    return p.returncode, err, time.perf_counter() - t0


@pytest.mark.parametrize("name", sorted(CALLS))
def test_sigint_stops_a_long_kernel(name):
    """Guards issue 19 item 3: the kernel polls by wall time and the binding raises
    KeyboardInterrupt (exit by the default handler: a KeyboardInterrupt traceback)."""
    code = f"print('READY', flush=True)\n{CALLS[name]}\nprint('FINISHED')\n"
    rc, err, _ = interrupt(code)
    assert rc != 0 and "KeyboardInterrupt" in err, err[-1000:]


def test_the_handlers_own_exception_comes_through():
    """A SIGINT handler that raises something else: that exception, not a bare
    KeyboardInterrupt, comes out of the kernel; and the next call runs in full."""
    code = """
    class Stop(Exception):
        pass
    def handler(signum, frame):
        raise Stop("from the handler")
    signal.signal(signal.SIGINT, handler)
    pot = sw.SwarmPotential(c3=1e4)
    X = rng.uniform(0, 50, (200_000, 2))
    print('READY', flush=True)
    try:
        pot.energy(X)
    except Stop as e:
        print("caught", e, file=sys.stderr)
    small = X[:300]
    a = pot.energy(small)
    b = sum(  # the same sum in plain Python order is not bit-identical; compare loosely
        0.5 * 0.01 * ((small[i] - small[j]) ** 2).sum()
        + 0.5 * 1e4 * pot.c2 * np.exp(-((small[i] - small[j]) ** 2).sum() / 1e4)
        for i in range(300)
        for j in range(i + 1, 300)
    )
    assert abs(a - b) <= 1e-9 * abs(b), (a, b)
    print("after ok", file=sys.stderr)
    """
    rc, err, _ = interrupt(code)
    assert rc == 0, err[-1000:]
    assert "caught from the handler" in err and "after ok" in err, err
