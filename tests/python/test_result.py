"""Result: equality that works on numpy fields, a short repr, and one UAV numbering
(0-based) shared by Table 1, the events, `[[failure]] agent`, `Simulator.fail` and the
plot legends (issue 12, items 9, 10 and 13)."""

import math
import re

import matplotlib.pyplot as plt
import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc import plot


def short(**over):
    """The tracking field for 20 s, recorded every 10 steps; agent 3 fails at 5 s."""
    sc = sw.Scenario.builtin("tracking").replace(
        **{"sim.duration": 20.0, "failure": [{"agent": 3, "at": 5.0}], **over}
    )
    return sc


@pytest.fixture(scope="module")
def run():
    return sw.simulate(short())


def test_equal_runs_compare_equal(run):
    """Regression (12.9): `simulate(sc) == simulate(sc)` raised ValueError on the numpy
    fields; two runs of one scenario are now equal (wall time aside)."""
    again = sw.simulate(short())
    assert (run == again) is True
    assert (run != again) is False


def test_a_changed_array_or_event_makes_results_differ(run):
    """One changed array element, event or minimum is enough for `!=` (array_equal)."""
    import dataclasses

    pos = run.positions.copy()
    pos[-1, 0, 0] += 1e-9
    assert run != dataclasses.replace(run, positions=pos)
    assert run != dataclasses.replace(run, events=run.events[:-1])
    inter = run.minima.inter_uav.copy()
    inter[0] += 1.0
    mins = sw.MinDistances(inter, run.minima.known_obstacle, run.minima.popup)
    assert run != dataclasses.replace(run, minima=mins)
    assert run != sw.simulate(short(**{"sim.seed": 1}))
    assert run != "not a result"


def test_save_load_round_trip_is_equal(run, tmp_path):
    """A saved and reloaded result equals the original (NaN minima compare equal)."""
    assert np.isnan(run.minima.popup).all()  # the tracking field has no pop-up
    assert sw.Result.load(run.save(tmp_path / "r.npz")) == run


def test_repr_is_short(run):
    """Regression (12.9): `repr(Result)` was 16 739 characters of arrays."""
    text = repr(run)
    assert len(text) < 200, text
    assert "tracking" in text and f"{run.positions.shape[1]} UAVs" in text
    assert f"{run.t.size} frames" in text


def test_failure_numbering_is_the_same_in_table_events_and_file(run, capsys):
    """Regression (12.10): the table said "UAV 1..N" while events and `[[failure]]
    agent` are 0-based. Failing agent 3 now gives the event "failure UAV 3", row 3 of
    Table 1 is that UAV (it stops, so its distances freeze), and the legend says UAV 3."""
    ev = [e for e in run.events if e.kind == "failure"]
    assert [e.agent for e in ev] == [3]
    assert "failure UAV 3" in str(ev[0])
    rows = run.min_distances().rows()
    assert [r["uav"] for r in rows] == list(range(6))
    printed = str(run.min_distances()).splitlines()[2:]
    assert [int(ln.split()[0]) for ln in printed] == list(range(6))
    # The failed UAV is the one whose recorded speed drops to 0: row 3, not row 4.
    stopped = np.flatnonzero(run.speeds[-1] == 0.0)
    assert stopped.tolist() == [3]
    assert not run.active[-1, 3] and run.active[-1, [0, 1, 2, 4, 5]].all()
    ax = plot.trajectories(run)
    labels = [ln.get_label() for ln in ax.lines if ln.get_label().startswith("UAV")]
    assert labels == [f"UAV {i}" for i in range(6)]
    plt.close(ax.figure)


def test_simulator_fail_uses_the_same_index():
    """`Simulator.fail(k)` takes out the UAV the table and the events call k."""
    sim = sw.Simulator(sw.Scenario.builtin("tracking").replace(**{"sim.duration": 3.0}))
    sim.step(100)
    sim.fail(4)
    sim.run()
    res = sim.result()
    assert [e.agent for e in res.events if e.kind == "failure"] == [4]
    assert res.speeds[-1, 4] == 0.0 and not res.active[-1, 4]


def test_goal_label_sits_at_the_surviving_uavs(run):
    """Regression (12.13): after failures, "G" was at the mean of all final positions,
    the failed UAV's included. It is now the mean of the active UAVs' final positions."""
    ax = plot.trajectories(run)
    g = [t for t in ax.texts if t.get_text() == "G"]
    assert len(g) == 1
    fin = run.positions[-1]
    alive = np.array([i for i in range(6) if i != 3])
    assert np.allclose(g[0].xy, fin[alive].mean(axis=0), atol=1e-9)
    assert not np.allclose(g[0].xy, fin.mean(axis=0), atol=1.0)
    plt.close(ax.figure)


@pytest.mark.parametrize(
    ("description", "expect"),
    [("", "tracking"), ("a test field", "tracking: a test field")],
)
def test_trajectories_has_a_title_without_a_dangling_colon(description, expect):
    """Regression (12.13): `plot.trajectories` drew no title from the API, and the CLI's
    ended in a colon for an empty description. Both now use "name: description" or the
    name alone."""
    sc = short(description=description).replace(**{"sim.duration": 2.0, "failure": []})
    res = sw.simulate(sc)
    for kw in ({}, {"scenario": sc}):
        ax = plot.trajectories(res, **kw)
        assert ax.get_title() == expect
        assert not re.search(r":\s*$", ax.get_title())
        plt.close(ax.figure)
    ax = plot.trajectories(res, title="")
    assert ax.get_title() == ""
    plt.close(ax.figure)


def test_planning_error_is_exported():
    """Regression (12.15): `PlanningError`, raised by `plan_path`, is `sw.PlanningError`."""
    assert "PlanningError" in sw.__all__
    assert issubclass(sw.PlanningError, sw.ScenarioError)
    sc = sw.Scenario.from_dict(
        {
            "swarm": {"count": 3},
            "mission": {"start": [0.0, 0.0], "goal": [10000.0, 0.0]},
            "obstacle": [{"kind": "circle", "center": [10000.0, 0.0], "radius": 500.0}],
        }
    )
    with pytest.raises(sw.PlanningError, match="mission.goal"):
        sw.plan_path(sc)


def test_near_miss_threshold_says_where_it_came_from_after_a_formation_change():
    """Guards the summary after a formation change: the default near-miss distance is
    a quarter of the spacing at the start and is not rescaled, so the text says so;
    a threshold the user set is theirs and needs no note."""
    sc = sw.Scenario.builtin("reconfigure")
    sc = sc.replace(**{"sim.duration": 80.0, "event": [e for e in sc["event"] if e["at"] <= 80.0]})
    text = sw.simulate(sc).summary()
    assert "(closer than 37.5 ft, a quarter of the smallest spacing at the start)" in text
    mine = sw.simulate(sc.replace(**{"sim.near_miss_distance": 20.0})).summary()
    assert "(closer than 20.0 ft)" in mine
    plain = sw.simulate(sw.Scenario.builtin("tracking")).summary()
    assert "spacing at the start" not in plain


def test_save_on_a_full_disk_leaves_the_old_file(run, tmp_path, monkeypatch):
    """Issue 23, item 12: numpy's writer fails with ENOSPC after writing a third of the
    archive. Before, the good .npz was replaced by the cut one; now a WriteError names
    it, the file loads as before and no temporary file is left."""
    import errno

    p = run.save(tmp_path / "run.npz")
    good = p.read_bytes()
    real = np.savez_compressed

    def full_disk(file, **arrays):
        real(file, **arrays)
        with open(file, "r+b") as f:
            f.truncate(len(good) // 3)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", full_disk)
    with pytest.raises(sw.WriteError, match=f"cannot write {re.escape(str(p))}: No space"):
        run.save(p)
    assert p.read_bytes() == good and sorted(tmp_path.iterdir()) == [p]
    assert sw.Result.load(p) == run


def test_two_runs_of_a_replanning_scenario_compare_equal():
    """Guards `Result ==`: a relocation plans a path and records how long planning
    took (plan_ms); that timing must not make two identical runs unequal."""
    a, b = sw.simulate("relocate"), sw.simulate("relocate")
    assert any("plan_ms" in p for p in a.meta["paths"] if isinstance(p, dict))
    assert a == b


def test_a_run_with_nan_stats_equals_itself_read_back(tmp_path):
    """Regression: a double integrator has no |u2| limit, so its stats hold NaN; the copy
    read back from a file has new NaN objects, and == called the two results different
    (2-D `hover` and every 3-D kinematic run)."""
    r = sw.simulate(sw.Scenario.builtin("hover").replace(**{"sim.duration": 5.0}))
    assert math.isnan(r.stats["at_u2_limit"])
    back = sw.Result.load(r.save(tmp_path / "h.npz"))
    assert back == r
    changed = sw.Result.load(r.save(tmp_path / "h2.npz"))
    changed.meta["stats"]["at_u1_limit"] = 0.5
    assert changed != r


@pytest.mark.parametrize("name", ["tracking", "terrain"])
def test_a_single_uav_has_no_closest_approach_and_no_inf(name):
    """Third hostile review: with one UAV the summary said "Closest approach between
    UAVs: nan ft" and "1 UAVs", and the 3-D Table 1 printed inf where 2-D prints "—".
    A minimum over no pair is NaN in both dimensions, and the summary says why."""
    sc = sw.Scenario.builtin(name)
    pos = [[0.0, 0.0, 1000.0]] if name == "terrain" else [[0.0, 0.0]]
    keys = {"sim.duration": 2.0, "swarm.spawn": None, "swarm.count": None}
    r = sw.simulate(sc.replace(**keys, **{"swarm.positions": pos}))
    assert np.isnan(r.minima.inter_uav).all() and not np.isinf(r.minima.popup).any()
    text = r.summary()
    assert "none (a single UAV)" in text and "nan" not in text and text.startswith("1 UAV ")
    assert "inf" not in str(r.minima)


def test_the_summary_does_not_claim_what_a_failed_uav_contradicts():
    """Third hostile review: UAVs flew through a failed UAV's recorded position (0.69 ft
    from it) while the summary said "no UAV closer than 1 ft to another". A failed UAV
    is out of the flight (docs/runtime.md: taken to have come down), so the claim is
    about the UAVs in the swarm, and says so."""
    sc = sw.Scenario.builtin("tracking").replace(
        **{"sim.duration": 4.0, "swarm.count": None, "swarm.spawn": None,
           "swarm.positions": [[400.0, 0.0], [200.0, 0.0], [0.0, 0.0]],
           "swarm.heading_deg": 0.0, "mission.waypoints": None,
           "mission.start": [0.0, 0.0], "mission.goal": [20000.0, 0.0]}
    )  # fmt: skip
    r = sw.simulate(sw.Scenario.from_dict({**sc.to_dict(), "failure": [{"agent": 0, "at": 0.5}]}))
    x = r.positions
    closest = np.linalg.norm(x[:, 1:] - x[:, :1], axis=-1).min()
    assert closest < 25.0 and not r.collisions  # flown through, as the docs say
    assert "no collision (no UAV in the swarm closer than" in r.summary()
