"""Threads, interrupts and long runs.

- Two (and more) Python threads running sw.simulate at once give bit-identical results
  to serial runs; the GIL is released during the Rust loop (the wall time of 2 threads
  vs 2 serial runs is printed, not asserted; run with -s to see it).
- Ctrl-C (SIGINT) stops a long run promptly with KeyboardInterrupt; a KeyboardInterrupt
  between chunks leaves the Simulator consistent (resuming gives the uninterrupted
  result) and the interpreter usable.
- A 10**6-step point-mass run stays within a bounded resident set (peak RSS printed).
"""

import _thread
import json
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest
import swarmsmc as sw

FIELDS = (
    "t",
    "positions",
    "velocities",
    "speeds",
    "headings",
    "controls",
    "sliding",
    "sgc",
    "reference",
    "path",
)


def tracking(duration=120.0, seed=0):
    """The built-in tracking scenario, shortened."""
    return sw.Scenario.builtin("tracking").replace(**{"sim.duration": duration, "sim.seed": seed})


def assert_same_result(a, b):
    """Every recorded array, the events and the Table 1 minima are identical."""
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape and np.array_equal(x, y), f
    assert [(e.t, e.kind, e.agent) for e in a.events] == [(e.t, e.kind, e.agent) for e in b.events]
    ma, mb = a.min_distances(), b.min_distances()
    for k in ("inter_uav", "known_obstacle", "popup"):
        assert np.array_equal(getattr(ma, k), getattr(mb, k), equal_nan=True), k


def run_in_threads(scenarios):
    """Runs sw.simulate on each scenario in its own thread, all started together."""
    out = [None] * len(scenarios)
    errors = []
    barrier = threading.Barrier(len(scenarios))

    def work(i, sc):
        try:
            barrier.wait()
            out[i] = sw.simulate(sc)
        except BaseException as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i, sc)) for i, sc in enumerate(scenarios)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    return out


def test_two_threads_match_serial_runs():
    """Two concurrent sw.simulate calls (same and different seeds) equal serial runs."""
    scs = [tracking(seed=0), tracking(seed=0)]
    serial = [sw.simulate(sc) for sc in scs]
    for _ in range(3):
        for got, ref in zip(run_in_threads(scs), serial, strict=True):
            assert_same_result(got, ref)
    scs = [tracking(seed=1), tracking(seed=2)]
    serial = [sw.simulate(sc) for sc in scs]
    for got, ref in zip(run_in_threads(scs), serial, strict=True):
        assert_same_result(got, ref)
    assert not np.array_equal(serial[0].positions, serial[1].positions)


def test_many_threads_mixed_scenarios_match_serial_runs():
    """Six threads over tracking, aggregation and foraging equal their serial runs."""
    scs = [
        tracking(duration=60.0, seed=3),
        sw.Scenario.builtin("aggregation").replace(**{"sim.duration": 20.0}),
        sw.Scenario.builtin("foraging").replace(**{"sim.duration": 20.0}),
        tracking(duration=60.0, seed=4),
        sw.Scenario.builtin("formation").replace(**{"sim.duration": 20.0}),
        tracking(duration=60.0, seed=3),
    ]
    serial = [sw.simulate(sc) for sc in scs]
    for got, ref in zip(run_in_threads(scs), serial, strict=True):
        assert_same_result(got, ref)


def test_two_threads_wall_time_is_reported():
    """Reports the wall time of 2 threaded vs 2 serial runs (GIL release); not asserted."""
    scs = [tracking(duration=300.0, seed=5), tracking(duration=300.0, seed=6)]
    run_in_threads(scs)  # warm up
    t0 = time.perf_counter()
    for sc in scs:
        sw.simulate(sc)
    serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_in_threads(scs)
    threaded = time.perf_counter() - t0
    print(
        f"\n2 tracking runs (300 s simulated): serial {serial * 1e3:.1f} ms, "
        f"2 threads {threaded * 1e3:.1f} ms, speed-up {serial / threaded:.2f}x"
    )
    assert serial > 0 and threaded > 0


def straight(duration, goal_x=4.0e6):
    """Six UAVs on a straight path toward a far goal (the run does not end early)."""
    d = {
        "name": "straight",
        "sim": {"dt": 0.01, "duration": duration, "record_every": 1000, "seed": 1},
        "swarm": {"count": 6, "spawn": {"center": [0.0, 0.0], "radius": 150.0}, "spacing": 100.0},
        "mission": {"start": [0.0, 0.0], "goal": [goal_x, 0.0]},
    }
    return sw.Scenario.from_dict(d)


def test_main_thread_runs_during_a_long_step():
    """While one thread is inside a long Simulator.step(), the main thread keeps running."""
    sim = sw.Simulator(straight(5000.0))
    done = threading.Event()

    def work():
        sim.step(500_000)
        done.set()

    t = threading.Thread(target=work)
    t0 = time.perf_counter()
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.002)
    t.join()
    wall = time.perf_counter() - t0
    print(f"\nstep(500000) took {wall:.2f} s; the main thread ran {ticks} times meanwhile")
    assert sim._core.steps_taken == 500_000
    if wall > 0.3:  # a GIL held for the whole step would allow ~1 tick
        assert ticks >= 20, (ticks, wall)


# ----------------------------------------------------------------------------------
# interrupts
# ----------------------------------------------------------------------------------
LONG_RUN = """
import swarmsmc as sw
d = {
    "name": "long",
    "sim": {"dt": 0.01, "duration": 1.0e7, "record_every": 10000},
    "swarm": {"count": 6, "spawn": {"center": [0.0, 0.0], "radius": 150.0}, "spacing": 100.0},
    "mission": {"start": [0.0, 0.0], "goal": [2.0e8, 0.0]},
}
sc = sw.Scenario.from_dict(d)      # 10**9 steps: hours of work
print("started", flush=True)
sw.simulate(sc)
print("finished", flush=True)
"""

LONG_AGGREGATE = """
import numpy as np, swarmsmc as sw
x = np.random.default_rng(0).normal(size=(400, 2)) * 300.0
sw.aggregate(x, sw.SwarmPotential(), steps=2)   # warm up
print("started", flush=True)
sw.aggregate(x, sw.SwarmPotential(), steps=30_000)   # about 20 s
print("finished", flush=True)
"""


def interrupt_after_start(code, settle=0.5, limit=30.0):
    """Starts `code` in a subprocess, sends SIGINT `settle` s after it prints "started";
    returns (seconds from SIGINT to exit, return code, stderr)."""
    p = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = p.stdout.readline()
        assert line.strip() == "started", (line, p.stderr.read() if p.poll() is not None else "")
        time.sleep(settle)
        if p.poll() is not None:
            pytest.fail(f"the run ended (rc {p.returncode}) first: {p.stderr.read()[-2000:]}")
        t0 = time.perf_counter()
        p.send_signal(signal.SIGINT)
        try:
            _, err = p.communicate(timeout=limit)
        except subprocess.TimeoutExpired:
            p.kill()
            _, err = p.communicate()
            pytest.fail(f"still running {limit} s after SIGINT")
        return time.perf_counter() - t0, p.returncode, err
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_sigint_stops_a_long_simulate_promptly():
    """SIGINT during a 10**9-step sw.simulate exits within 5 s with KeyboardInterrupt."""
    elapsed, rc, err = interrupt_after_start(LONG_RUN)
    print(f"\nsimulate: exited {elapsed:.2f} s after SIGINT (rc {rc})")
    assert "KeyboardInterrupt" in err, err[-2000:]
    assert "PanicException" not in err and "panicked" not in err, err[-2000:]
    assert rc != 0
    assert elapsed < 5.0, f"took {elapsed:.1f} s to stop"


def test_sigint_stops_a_long_aggregate_promptly():
    """SIGINT during a ~20 s sw.aggregate call exits within 5 s with KeyboardInterrupt."""
    elapsed, rc, err = interrupt_after_start(LONG_AGGREGATE)
    print(f"\naggregate: exited {elapsed:.2f} s after SIGINT (rc {rc})")
    assert "KeyboardInterrupt" in err, err[-2000:]
    assert "panicked" not in err, err[-2000:]
    assert elapsed < 5.0, f"took {elapsed:.1f} s to stop"


def test_keyboard_interrupt_between_chunks_leaves_a_consistent_simulator():
    """A KeyboardInterrupt between chunks: state is intact, resuming equals a clean run."""
    sc = tracking(duration=60.0)
    ref = sw.simulate(sc)

    class Flaky(sw.Simulator):
        """The third step() call of run() is interrupted (Simulator has no __dict__)."""

        __slots__ = ("calls",)

        def step(self, n=1):
            self.calls += 1
            if self.calls == 3:
                raise KeyboardInterrupt
            return super().step(n)

    sim = Flaky(sc)
    sim.calls = -100
    for _ in range(3):
        assert sim.step(1000) == 1000
    sim.calls = 0
    with pytest.raises(KeyboardInterrupt):
        sim.run(chunk=500)
    assert sim._core.steps_taken == 3000 + 2 * 500
    assert not sim.done
    partial = sim.result()
    assert np.array_equal(partial.positions, ref.positions[: len(partial.t)])
    sim.calls = -(10**9)
    assert_same_result(sim.run(chunk=777), ref)
    # The interpreter (and the library) are still fine.
    assert_same_result(sw.simulate(sc), ref)


def test_real_interrupt_during_run_then_resume():
    """A real SIGINT (interrupt_main) during Simulator.run: KeyboardInterrupt, exact resume."""
    sc = tracking(duration=300.0)
    ref = sw.simulate(sc)
    started = threading.Event()

    class Counting(sw.Simulator):
        """Signals once run() has made ten step() calls (Simulator has no __dict__)."""

        __slots__ = ("calls",)

        def step(self, n=1):
            self.calls += 1
            if self.calls == 10:
                started.set()
            return super().step(n)

    sim = Counting(sc)
    sim.calls = 0

    def interrupter():
        if started.wait(timeout=30):
            _thread.interrupt_main()

    t = threading.Thread(target=interrupter)
    t.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sim.run(chunk=100)
            t.join(timeout=30)  # the run beat the signal: it lands here instead
            time.sleep(0.1)
    finally:
        t.join(timeout=30)
    taken = sim._core.steps_taken
    print(f"\ninterrupted at step {taken} of {sim._core.steps_total}")
    assert taken % 100 == 0, taken
    assert_same_result(sim.run(chunk=1000), ref)
    assert_same_result(sw.simulate(sc), ref)


def test_simulator_shared_between_threads_fails_cleanly():
    """Reading a Simulator while another thread is inside step(): a clean error or a value."""
    sim = sw.Simulator(straight(2000.0))
    box = {}

    def work():
        box["taken"] = sim._core.step(150_000)

    t = threading.Thread(target=work)
    t.start()
    outcomes = set()
    while t.is_alive():
        try:
            _ = sim._core.time
            outcomes.add("value")
        except BaseException as e:  # noqa: BLE001 - PanicException derives from BaseException
            assert isinstance(e, Exception) and type(e).__name__ != "PanicException", e
            outcomes.add(type(e).__name__)
        time.sleep(0.001)
    t.join()
    assert box["taken"] == 150_000
    assert sim._core.steps_taken == 150_000
    print(f"\nconcurrent reads during step(): {sorted(outcomes)}")


# ----------------------------------------------------------------------------------
# long-run memory
# ----------------------------------------------------------------------------------
MEMORY_RUN = """
import json, resource, sys, time
import numpy as np
import swarmsmc as sw
if sys.argv[1] == "mpl":
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
d = {
    "name": "long",
    "sim": {"dt": 0.01, "duration": 10000.0, "record_every": 1000, "seed": 1},
    "swarm": {"count": 6, "spawn": {"center": [0.0, 0.0], "radius": 150.0},
              "speed": 200.0, "spacing": 100.0},
    "mission": {"start": [0.0, 0.0], "goal": [4.0e6, 0.0], "speed": 200.0},
}
t0 = time.perf_counter()
res = sw.simulate(sw.Scenario.from_dict(d))
wall = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
with open("/proc/self/status") as f:
    hwm = int(f.read().split("VmHWM:")[1].split()[0])
print(json.dumps({"base_kb": base, "peak_kb": peak, "hwm_kb": hwm, "wall": wall,
                  "steps": res.meta["steps"],
                  "frames": len(res.t), "t_end": float(res.t[-1]),
                  "goal": any(e.kind == "goal" for e in res.events)}))
"""


@pytest.mark.parametrize("imports", ["numpy", "mpl"], ids=["swarmsmc+numpy", "+matplotlib"])
def test_million_step_run_has_bounded_rss(imports):
    """10**6 point-mass steps (record_every=1000) peak below 300 MB RSS; numbers printed."""
    # ru_maxrss survives fork+exec: a child forked straight from pytest would report
    # pytest's own RSS. A shell in between (which forks, not execs) gives a clean count.
    p = subprocess.run(
        ["/bin/sh", "-c", '"$0" -c "$1" "$2"; exit $?', sys.executable, MEMORY_RUN, imports],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    m = json.loads(p.stdout.strip().splitlines()[-1])
    assert m["steps"] == 10**6 and m["frames"] == 1001 and not m["goal"], m
    base, peak = m["base_kb"] / 1024, m["peak_kb"] / 1024
    print(
        f"\n[{imports}] baseline RSS {base:.1f} MB, peak {peak:.1f} MB "
        f"(VmHWM {m['hwm_kb'] / 1024:.1f} MB), simulation +{peak - base:.1f} MB, "
        f"10**6 steps in {m['wall']:.2f} s"
    )
    assert peak < 300.0, f"peak RSS {peak:.0f} MB"
