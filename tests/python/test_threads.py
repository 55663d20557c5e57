"""Results do not depend on the thread count (the pair kernel's fixed blocks)."""

import numpy as np
import pytest
import swarmsmc as sw


def test_aggregate_is_bit_identical_on_1_and_2_threads():
    """A 400-agent kinematic swarm (above the threading threshold) gives the same bits."""
    X0 = np.random.default_rng(1).uniform(0, 8000, (400, 2))
    pot = sw.SwarmPotential()
    runs = []
    try:
        for t in (1, 2, 3):
            sw.set_threads(t)
            assert sw.get_threads() == t
            runs.append(sw.aggregate(X0, pot, dt=0.05, steps=40))
    finally:
        sw.set_threads(0)
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])


def test_point_mass_run_is_bit_identical_for_any_thread_count():
    """A 300-UAV closed loop: every recorded array is equal for threads = 1 and 2."""
    sc = sw.Scenario.from_dict(
        {
            "sim": {"duration": 3.0, "record_every": 5},
            "swarm": {"count": 300, "spawn": {"center": [0.0, 0.0], "radius": 3000.0}},
            "mission": {"start": [0.0, 0.0], "goal": [50000.0, 0.0]},
        }
    )
    a = sw.simulate(sc, threads=1)
    b = sw.simulate(sc, threads=2)
    for k in ("positions", "velocities", "controls", "sliding", "sgc"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert np.array_equal(a.min_distances().inter_uav, b.min_distances().inter_uav)


def test_untimed_two_threads_keep_the_bits_of_one_through_failures():
    """Guards the fused pair pass's two blocks on the pool: with SWARMSMC_TUNE=0 every
    call runs on the thread count given, so each step of a 2-thread run at 101 UAVs puts
    the second block on a worker. UAVs fail mid-run (gaps in the active ids, next to
    the middle one) and the arrays must equal a 1-thread run bit for bit."""
    import os
    import subprocess
    import sys

    code = """
import numpy as np, swarmsmc as sw
sc = sw.Scenario.builtin("tracking").replace(**{
    "swarm.count": 101, "swarm.potential": "gazi", "swarm.spawn.radius": 500.0,
    "sim.duration": 3.0})
out = {}
for t in (1, 2):
    s = sw.Simulator(sc)
    s.threads = t
    for i in [0, 49, 50, 51, 100, 7]:
        s.step(40)
        s.fail(i)
    s.step(40)
    r = s.result()
    out[t] = [np.asarray(a).tobytes().hex() for a in
              (s.positions, s.velocities, s.headings, r.positions, r.controls)]
print(out[1] == out[2])
"""
    env = {**os.environ, "SWARMSMC_TUNE": "0"}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip().splitlines()[-1] == "True"


def test_set_threads_rejects_negative_counts():
    """A negative thread count is a ScenarioError, not a crash."""
    with pytest.raises(sw.ScenarioError):
        sw.set_threads(-1)
    sim = sw.Simulator(sw.Scenario.builtin("tracking"))
    with pytest.raises(sw.ScenarioError):
        sim.threads = -2
    sim.threads = 2
    assert sim.threads == 2


BAD_COUNTS = [
    (2.5, r"threads: must be an integer, got 2\.5"),
    (True, r"threads: must be an integer, got True"),
    (np.bool_(True), r"threads: must be an integer, got np\.True_"),
    ("2", r"threads: must be an integer, got '2'"),
    (float("nan"), r"threads: must be an integer, got nan"),
    (-(10**30), r"threads: must be ≥ 0 \(0: the default\), got -1000000000000000000000000000000"),
    (sw.MAX_THREADS + 1, rf"threads: must be ≤ {sw.MAX_THREADS}, got {sw.MAX_THREADS + 1}"),
    (10**30, rf"threads: must be ≤ {sw.MAX_THREADS}, got 1000000000000000000000000000000"),
]


@pytest.mark.parametrize(("n", "match"), BAD_COUNTS)
def test_a_bad_thread_count_is_a_named_error_everywhere(n, match):
    # Guards the thread-count setters: 2.5 once raised Python's unnamed TypeError,
    # True was taken as 1 thread, 10**30 raised OverflowError and 10**9 was kept.
    with pytest.raises(sw.ScenarioError, match=match):
        sw.set_threads(n)
    sim = sw.Simulator(sw.Scenario.builtin("tracking"), threads=2)
    with pytest.raises(sw.ScenarioError, match=match):
        sim.threads = n
    assert sim.threads == 2  # a refused count leaves the old one
    for sc in (sw.Scenario.builtin("tracking"), sw.Scenario.builtin("terrain")):
        with pytest.raises(sw.ScenarioError, match=match) as e:
            sw.Simulator(sc, threads=n)
        assert str(e.value).startswith(sc.source)


def test_integral_counts_of_any_integer_type_are_taken():
    sim = sw.Simulator(sw.Scenario.builtin("tracking"))
    for n in (np.int64(3), np.uint8(1), sw.MAX_THREADS, 0):
        sim.threads = n
        assert sim.threads == (int(n) or sw.get_threads())
