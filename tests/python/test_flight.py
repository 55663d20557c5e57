"""Issue 23, items 1 to 11: one route for every change in flight (the file and the API
give the same bits), and summaries that stay true after the run. Oracles: the same run
driven through the API, the recorded positions themselves, arithmetic on the file's own
numbers, and runs without the change."""

import math
import re
import subprocess
import sys

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc.result import ARRAYS


def _straight(count=6, duration=40.0, **extra):
    """`count` point-mass UAVs flying east along a straight path (no obstacle)."""
    d = {
        "sim": {"dt": 0.01, "duration": duration, "record_every": 10},
        "swarm": {"count": count, "spawn": {"center": [0.0, 0.0], "radius": 150.0}},
        "mission": {"start": [0.0, 0.0], "goal": [100000.0, 0.0]},
    }
    d.update(extra)
    return d


def _sc(d):
    return sw.Scenario.from_dict(d)


def _toml(d, prefix=""):
    """A scenario dict as TOML text (tables, arrays of tables, numbers, strings, lists)."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(float(v)) if isinstance(v, float) else str(v)

    lines, subs = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            subs.append(f"\n[{prefix}{k}]\n" + _toml(v, f"{prefix}{k}."))
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            subs += [f"\n[[{prefix}{k}]]\n" + _toml(x, f"{prefix}{k}.") for x in v]
        else:
            lines.append(f"{k} = {value(v)}")
    return "\n".join(lines) + "".join(subs) + "\n"


def _same_arrays(a, b):
    for k in ARRAYS:
        x, y = np.asarray(getattr(a, k)), np.asarray(getattr(b, k))
        assert x.shape == y.shape and np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), k


# -- 1. Default bounds do not depend on events ----------------------------------------


def test_relocate_builtin_file_event_equals_set_goal_at_its_step():
    """Guards item 1: the `relocate` built-in gave 4017 frames from its file event and
    4005 from the same set_goal through the API (its goal widened the default world
    box, and so the roadmap of the path planned at t = 0). Now every array and event
    is the same."""
    sc = sw.Scenario.builtin("relocate")
    (ev,) = sc["event"]
    by_file = sw.simulate(sc)
    sim = sw.Simulator(sc.replace(event=[]))
    sim.advance(ev["at"])
    sim.set_goal(ev["goal"])
    by_api = sim.run()
    _same_arrays(by_file, by_api)
    assert by_file.events == by_api.events
    assert any(e.kind == "relocate" for e in by_file.events)


def test_a_relocation_that_never_fires_changes_nothing():
    """Guards item 1: a relocation due after the swarm has already arrived (at exactly
    sim.duration; the run ends at the goal long before) never fires, so the run is
    bit-identical to the run without it, initial path included; and the default world
    box is the same with or without it."""
    sc = sw.Scenario.builtin("relocate").replace(event=[])
    far = [{"at": sc["sim.duration"], "kind": "relocate", "goal": [90000.0, 60000.0]}]
    with_event = sc.replace(event=far)
    assert np.array_equal(with_event.bounds(), sc.bounds())
    a, b = sw.simulate(sc), sw.simulate(with_event)
    assert a.t[-1] < sc["sim.duration"]  # the event's time is never reached
    _same_arrays(a, b)
    assert a.events == b.events


# -- 2. Failures first ----------------------------------------------------------------


@pytest.mark.parametrize("relocation_first", [True, False])
def test_a_relocation_at_the_time_of_a_failure_replans_from_the_survivors(relocation_first):
    """Guards item 2: a [[failure]] and a relocation at the same time, in either file
    order: the new path starts at the SGC of the five UAVs left (oracle: the mean of
    their positions at that step, from a run driven through the API), not of all six."""
    goal = [30000.0, 20000.0]
    d = _straight(duration=30.0)
    sim = sw.Simulator(_sc(d))
    sim.advance(10.0)
    x = sim.positions
    survivors = np.delete(x, 2, axis=0).mean(axis=0)
    assert np.hypot(*(survivors - x.mean(axis=0))) > 1.0  # the two differ
    d["failure"] = [{"agent": 2, "at": 10.0}]
    reloc = {"at": 10.0, "kind": "relocate", "goal": goal}
    fail_ev = {"at": 10.0, "kind": "failure", "agent": 3}
    d["event"] = [reloc, fail_ev] if relocation_first else [fail_ev, reloc]
    res = sw.simulate(_sc(d))
    start = np.asarray(res.meta["paths"][1]["points"][0])
    survivors = np.delete(x, [2, 3], axis=0).mean(axis=0)
    assert np.allclose(start, survivors, rtol=0, atol=1e-9)
    kinds = [e.kind for e in res.events if e.t == 10.0]
    assert kinds[:3] == ["failure", "failure", "relocate"]


# -- 3. The half-width of a replan is the swarm's now ---------------------------------


def test_a_replan_after_a_formation_change_counts_the_clearance_from_the_wider_swarm():
    """Guards item 3: after the spacing went from 100 to 300 ft, a replan used the old
    spacing's half-width (89 ft) while the UAVs were 343 ft from their SGC. The replan's
    half-width is now at least the measured distance of the farthest UAV from the SGC
    at that step (oracle: the positions themselves) and the old one."""
    d = _straight(duration=120.0)
    d["obstacle"] = [{"kind": "circle", "center": [30000.0, 6000.0], "radius": 2000.0}]
    sim = sw.Simulator(_sc(d))
    old = sw.planning.swarm_half_width(sim.scenario)
    sim.advance(20.0)
    sim.set_formation(spacing=300.0, blend=10.0)
    sim.advance(40.0)
    x = sim.positions[sim.active]
    spread = float(np.hypot(*(x - x.mean(axis=0)).T).max())
    sim.set_goal((40000.0, 12000.0))
    used = sim.result().meta["paths"][1]["half_width"]
    assert spread > 2 * old
    assert used >= spread


# -- 4. A failed replan in flight -----------------------------------------------------


def _trapped(tmp_path=None):
    """A run whose relocation at t = 10 s cannot be planned: a fixed pop-up appears
    around the swarm just before it, so the SGC (the replan's start) is inside it."""
    d = _straight(duration=40.0)
    sim = sw.Simulator(_sc(d))
    sim.advance(10.0)
    c = sim.sgc.tolist()
    d["obstacle"] = [
        {
            "kind": "circle",
            "name": "T",
            "center": c,
            "radius": 1500.0,
            "appear_at": 9.5,
            "reshape": False,
        }
    ]
    d["event"] = [{"at": 10.0, "kind": "relocate", "goal": [20000.0, 20000.0]}]
    return d


def test_a_replan_that_fails_in_flight_is_recorded_and_the_swarm_flies_on():
    """Guards item 4: a relocation whose replan fails raised PlanningError and lost the
    run. Now the run goes on along the path it had: its arrays are bit-identical to the
    run without the relocation, one "replan_failed" event says why, and the summary
    says so (the goal stays the old one)."""
    d = _trapped()
    res = sw.simulate(_sc(d))
    without = sw.simulate(_sc({**d, "event": []}))
    _same_arrays(res, without)
    (failed,) = [e for e in res.events if e.kind == "replan_failed"]
    assert failed.t == 10.0 and "inside T" in failed.detail["reason"]
    assert [e for e in res.events if e.kind != "replan_failed"] == without.events
    assert not any(e.kind == "relocate" for e in res.events)
    assert "could not be planned" in res.summary() and "1 replan_failed" in res.summary()


def test_a_failed_set_goal_raises_records_it_and_equals_the_file_event():
    """Guards item 4 through the API: set_goal raises a PlanningError that says the
    swarm flies on, records the same "replan_failed" event, and run() then gives the
    file's bits."""
    d = _trapped()
    by_file = sw.simulate(_sc(d))
    sim = sw.Simulator(_sc({**d, "event": []}))
    sim.advance(10.0)
    with pytest.raises(sw.PlanningError, match="flies on along its current path"):
        sim.set_goal((20000.0, 20000.0))
    by_api = sim.run()
    _same_arrays(by_file, by_api)
    assert by_file.events == by_api.events


def test_the_cli_saves_a_run_whose_replan_failed_and_does_not_call_it_bad_input(tmp_path):
    """Guards item 4 in the CLI: it exited with 2 (bad input) and saved nothing. Now it
    writes the whole run (to the duration) and prints why the relocation failed."""
    f = tmp_path / "trapped.toml"
    f.write_text(_toml(_trapped()), encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, "-m", "swarmsmc.cli", "run", str(f), "--out", str(tmp_path), "--no-plot"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode in (0, 1), proc.stderr  # 1: the trapped UAVs collide
    assert "Traceback" not in proc.stderr
    assert "could not be planned" in proc.stdout
    saved = sw.Result.load(tmp_path / "trajectory.npz")
    assert saved.t[-1] == pytest.approx(40.0)
    assert any(e.kind == "replan_failed" for e in saved.events)


# -- 5. Calls after the run has ended -------------------------------------------------


def test_changes_after_the_duration_has_run_out_are_refused_and_not_recorded():
    """Guards item 5: after the run ended, `fail` recorded a failure that the frames
    never showed, and set_goal a relocation nobody flew. Each change now raises a
    SimulationError saying the run has ended, and the events stay as they were."""
    sim = sw.Simulator(_sc(_straight(duration=5.0)))
    before = sim.run()
    assert sim.done and sim.time == pytest.approx(5.0)
    calls = [
        lambda: sim.fail(0),
        lambda: sim.set_goal((5000.0, 5000.0)),
        lambda: sim.set_controller(boundary_layer=2.0),
        lambda: sim.set_formation(spacing=150.0),
        lambda: sim.add_obstacle(sw.Circle((3000.0, 0.0), 100.0)),
        lambda: sim.command(0, (0.0, 1.0)),
        lambda: sim.set_sensing(range=1000.0),
    ]
    for call in calls:
        with pytest.raises(sw.SimulationError, match="the run has ended"):
            call()
    after = sim.result()
    assert after.events == before.events and after.active[-1].all()


def test_a_goal_set_at_the_step_of_arrival_is_not_reported_as_reached():
    """Guards item 5: set_goal right after the swarm arrived made the summary say the
    UAVs "reached the new goal" (the arrival and the relocation share a time). In the
    order things happened, the new goal is not reached until the swarm flies there."""
    d = _straight(count=3, duration=80.0)
    d["mission"].update(goal=[4000.0, 0.0], goal_tolerance=300.0)
    sim = sw.Simulator(_sc(d))
    sim.run()
    sim.set_goal((4000.0, 40000.0))  # too far to reach in the time left
    res = sim.result()
    assert not res.reached_goal and res.time_to_goal is None
    assert "reached" not in res.summary().split(",")[0]
    res = sim.run()
    assert not res.reached_goal and "did not reach the new goal" in res.summary()


# -- 6. advance: the first step at or after -------------------------------------------


@pytest.mark.parametrize(("seconds", "steps"), [(0.0, 0), (0.005, 1), (0.01, 1), (0.025, 3)])
def test_advance_takes_the_first_step_at_or_after_like_a_file_event(seconds, steps):
    """Guards item 6: advance(0.005) at dt = 0.01 took 0 steps and advance(0.025) 2,
    while a file event at 0.025 s applies at step 3. advance now follows the file's
    rule (oracle: the step at which an event at that time is recorded)."""
    d = _straight(duration=1.0)
    assert sw.Simulator(_sc(d)).advance(seconds) == steps
    if seconds > 0:
        d["event"] = [{"at": seconds, "kind": "controller", "boundary_layer": 2.0}]
        res = sw.simulate(_sc(d))
        (ev,) = [e for e in res.events if e.kind == "controller"]
        assert ev.t == pytest.approx(steps * 0.01, abs=1e-12)


# -- 7. What the arrival measured -----------------------------------------------------


def test_the_arrival_says_the_sgc_arrived_and_how_many_uavs_were_within_the_tolerance():
    """Guards item 7: "6 UAVs reached the goal" when 2 of 6 were within the tolerance
    (the test is the SGC's). The summary now says the SGC came within the tolerance and
    counts the UAVs within it then (oracle: the last recorded frame, where the run
    stops at the goal)."""
    res = sw.simulate("crossing")
    tol = sw.Scenario.builtin("crossing")["mission.goal_tolerance"]
    goal = np.asarray(sw.Scenario.builtin("crossing")["mission.goal"])
    (arrival,) = [e for e in res.events if e.kind == "goal"]
    assert res.t[-1] == arrival.t
    x = res.positions[-1][res.active[-1]]
    k = int(np.sum(np.hypot(*(x - goal).T) <= tol))
    assert 0 < k < len(x)  # the case the issue met: not every UAV within it
    pattern = r"the SGC came within (\S+) ft of the goal at t = (\S+) s, and (\d+) of (\d+)"
    m = re.search(pattern, res.summary())
    assert m, res.summary()
    assert float(m.group(1)) == tol and float(m.group(2)) == round(arrival.t, 1)
    assert (int(m.group(3)), int(m.group(4))) == (k, len(x))
    assert f"never all {len(x)} at once" in res.summary()


def test_the_time_every_uav_was_within_the_tolerance_is_the_first_such_frame():
    """Guards item 7's "and when all were": a loitering swarm stays on after the SGC's
    arrival; the reported time is no later than the first recorded frame with every UAV
    within the tolerance, and no earlier than the last frame without (oracle: the
    frames)."""
    d = _straight(count=4, duration=120.0)
    d["mission"].update(goal=[6000.0, 0.0], goal_tolerance=800.0, arrival="loiter")
    res = sw.simulate(_sc(d))
    t_all = res.stats["all_within_goal_at"]
    inside = np.all(np.hypot(*(res.positions - [6000.0, 0.0]).transpose(2, 0, 1)) <= 800.0, axis=1)
    assert inside.any()
    first = res.t[np.argmax(inside)]
    assert t_all <= first and (np.argmax(inside) == 0 or t_all > res.t[np.argmax(inside) - 1])


# -- 8. A moving pop-up's oval --------------------------------------------------------


def _crossing_popup(reshape=True):
    """A 300 ft pop-up crossing the route northwards at 120 ft/s, appearing 5700 ft
    ahead of the swarm (which flies east at 200 ft/s)."""
    d = _straight(duration=60.0)
    d["obstacle"] = [
        {
            "kind": "circle",
            "name": "X",
            "center": [8000.0, -2400.0],
            "radius": 150.0,
            "appear_at": 10.0,
            "velocity": [0.0, 120.0],
            "reshape": reshape,
        }
    ]
    return d


def test_a_moving_popups_oval_lies_along_the_swarms_approach_relative_to_it():
    """Guards item 8: a crossing threat's oval lay along the route and was carried
    sideways across it, sweeping the swarm ~3300 ft off. In the threat's own frame the
    swarm closes on it along V·t̂ − v_obs: the oval's axis is that direction (oracle:
    the mission speed and the threat's velocity from the file)."""
    res = sw.simulate(_sc(_crossing_popup()))
    (pop,) = [e for e in res.events if e.kind == "popup"]
    want = math.atan2(0.0 - 120.0, 200.0 - 0.0)
    assert pop.detail["angle"] == pytest.approx(want, abs=0.02)  # the path's tangent ≈ east


def test_a_moving_popups_oval_is_drawn_where_the_physics_has_it():
    """Guards item 8's pictures: the oval was drawn frozen where it was detected. Its
    translation at each frame is now the threat's own (oracle: the threat's velocity
    times the time since detection)."""
    res = sw.simulate(_sc(_crossing_popup()))
    (oval,) = res.popup_ovals()
    k = len(res.t) - 1
    assert np.allclose(oval["offset"][k], [0.0, 120.0 * (res.t[k] - oval["t"])], atol=1e-6)
    from swarmsmc.viewer.replay import page_data

    assert page_data(res)["ovals"][0]["offset"] is not None


def test_an_oval_far_larger_than_its_threat_is_warned_of():
    """Guards item 8's warning: a pop-up detected far ahead becomes an oval many times
    its size (eq. 36 reaches back to the swarm); the summary says so with the oval's
    size from the event."""
    d = _straight(duration=40.0)
    d["obstacle"] = [
        {"kind": "circle", "name": "F", "center": [9000.0, 0.0], "radius": 150.0, "appear_at": 5.0}
    ]
    res = sw.simulate(_sc(d))
    (pop,) = [e for e in res.events if e.kind == "popup"]
    a, b = pop.detail["semi_axes"]
    assert a / b >= 10
    assert f"became a {2 * a:.0f} × {2 * b:.0f} ft oval" in res.summary()
    assert "became a" not in sw.simulate("tactical").summary()  # 5.6×: the paper's own


# -- 9. Where a moving pop-up appears -------------------------------------------------


def test_the_summary_says_where_a_moving_popup_appeared():
    """Guards item 9: a moving pop-up's `center` is its place at t = 0, so it appears
    at center + v·appear_at; one user's threat appeared 8400 ft from where they put
    it. The summary gives the place (oracle: the core's own obstacle state just after
    it appeared)."""
    d = _crossing_popup(reshape=False)
    sim = sw.Simulator(_sc(d))
    sim.advance(10.0)
    sim.step(1)
    c = np.asarray(sim.obstacles()[0]["shape"].center) - [0.0, 120.0 * 0.01]
    res = sim.run()
    assert f"centred at ({c[0]:.0f}, {c[1]:.0f})" in res.summary()
    assert "1200 ft from where the file places it" in res.summary()


# -- 10. An interrupted run -----------------------------------------------------------


def test_an_unfinished_run_is_not_said_to_have_missed_the_goal():
    """Guards item 10: a run stopped early said it "did not reach the goal within
    389.6 s". A result taken mid-run says the run is under way, an interrupted one
    says it was interrupted, each with the time."""
    sim = sw.Simulator(_sc(_straight(duration=40.0)))
    sim.advance(12.0)
    res = sim.result()
    assert "did not reach" not in res.summary()
    assert "under way at t = 12.0 s" in res.summary()
    res.meta["interrupted"] = True
    assert "interrupted at t = 12.0 s" in res.summary()


# -- 11. Accepted silently before -----------------------------------------------------


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        ({"event": [{"at": 41.0, "kind": "controller", "gain": "paper"}]}, "event[0].at"),
        ({"event": [{"at": 50.0, "kind": "sensing", "range": 900.0}]}, "event[0].at"),
        ({"event": [{"at": 41.0, "kind": "failure", "agent": 1}]}, "event[0].at"),
        ({"failure": [{"agent": 1, "at": 45.0}]}, "failure[0].at"),
        (
            {"event": [{"at": 5.0, "kind": "relocate", "goal": [6.0e6, 0.0]}]},
            "event[0].goal",
        ),
        (
            {
                "obstacle": [{"kind": "circle", "center": [5000.0, 0.0], "radius": 500.0}],
                "mission": {
                    "start": [0.0, 0.0],
                    "goal": [100000.0, 0.0],
                    "waypoints": [[5100.0, 100.0]],
                },
            },
            "mission.waypoints[0]",
        ),
        ({"swarm": {"count": 6, "potential": "lattice", "c1": 0.02}}, "swarm.c1"),
        ({"swarm": {"count": 6, "potential": "lattice", "c3": 5000.0}}, "swarm.c3"),
        ({"swarm": {"count": 6, "potential": "lattice", "lattice": {"h": 1.0}}}, "swarm.lattice.h"),
    ],
)
def test_what_could_never_apply_is_refused_at_load_naming_the_key(extra, key):
    """Guards item 11: each of these loaded silently (an event or failure after the
    run's end, whatever its kind; a relocation 6 million ft
    out; a waypoint inside an obstacle; the lattice's ignored c1 and c3; lattice.h = 1,
    which the core refuses). Each is now a ScenarioError naming the key."""
    d = _straight(duration=40.0)
    d.update(extra)
    with pytest.raises(sw.ScenarioError) as err:
        _sc(d)
    assert key in str(err.value), str(err.value)


def test_a_lattice_swarm_is_not_held_to_the_c2_over_c1_check_of_eq_7():
    """Guards item 11: the lattice has no c2/c1; a lattice at a spacing whose eq. (7)
    ratio would be out of range for the default c1 and c3 still loads and flies."""
    d = _straight(duration=2.0)
    d["swarm"].update(potential="lattice", spacing=100.0)
    sc = _sc(d)
    assert sc["swarm.potential"] == "lattice"
    assert sw.simulate(sc).t[-1] == pytest.approx(2.0)


def test_an_event_at_exactly_the_end_is_accepted_and_applies_at_the_last_frame():
    """Guards the edge of item 11: an event at exactly sim.duration is not after the
    run's end; it applies at the last step."""
    d = _straight(duration=3.0)
    d["event"] = [{"at": 3.0, "kind": "controller", "boundary_layer": 2.0}]
    res = sw.simulate(_sc(d))
    assert [e.t for e in res.events if e.kind == "controller"] == [pytest.approx(3.0)]


def test_an_obstacle_appearing_after_the_end_is_warned_of_at_load(caplog):
    """Guards item 11's `appear_at` beyond the duration: it loaded silently. It is part
    of the world (a built-in shortened with --set sim.duration meets it), so it is a
    warning at load naming the key and both times, not an error."""
    d = _straight(duration=40.0)
    d["obstacle"] = [
        {"kind": "circle", "name": "P", "center": [9e3, 0.0], "radius": 99.0, "appear_at": 41.0}
    ]
    with caplog.at_level("WARNING", logger="swarmsmc.scenario"):
        _sc(d)
    (rec,) = caplog.records
    assert "obstacle[0].appear_at (P): 41 s is after the run's end (sim.duration = 40 s)" in (
        rec.getMessage()
    )
    caplog.clear()
    with caplog.at_level("WARNING", logger="swarmsmc.scenario"):
        _sc({**d, "sim": {**d["sim"], "duration": 41.0}})
    assert not caplog.records
