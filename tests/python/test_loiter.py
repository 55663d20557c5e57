"""mission.arrival = "loiter" (issue 14, item 4): the swarm orbits the goal.

Oracles: the circle asked for (radius R about the goal) and its angular speed V/R.
"""

from __future__ import annotations

import numpy as np
import pytest
import swarmsmc as sw


@pytest.fixture(scope="module")
def loiter_run():
    sc = sw.Scenario.builtin("tracking").replace(
        **{"mission.arrival": "loiter", "mission.loiter_radius": 1500.0, "sim.duration": 280.0}
    )
    return sc, sw.simulate(sc)


def test_arrival_is_marked_once_and_the_run_goes_on(loiter_run):
    """Guards the "goal" event (arrival) and that the run no longer ends there."""
    _, res = loiter_run
    goals = [e for e in res.events if e.kind == "goal"]
    assert len(goals) == 1
    assert res.t[-1] == pytest.approx(280.0)
    assert goals[0].t < 200.0


def test_the_swarm_circles_the_goal_at_the_radius_and_speed(loiter_run):
    """Guards the orbit: distance R from the goal, angular speed V/R, after settling."""
    sc, res = loiter_run
    g = np.asarray(sc["mission.goal"], float)
    late = res.t > 220.0
    rel = res.sgc[late] - g
    r = np.hypot(rel[:, 0], rel[:, 1])
    assert np.abs(r - 1500.0).max() < 0.03 * 1500.0
    theta = np.unwrap(np.arctan2(rel[:, 1], rel[:, 0]))
    w = np.polyfit(res.t[late], theta, 1)[0]
    assert abs(w) == pytest.approx(sc["mission.speed"] / 1500.0, rel=0.03)
    assert not [e for e in res.events if e.kind == "collision"]


def test_stop_still_ends_the_run_at_the_goal():
    """Guards the default: "stop" ends the run at arrival, as the paper's runs do."""
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 280.0})
    res = sw.simulate(sc)
    goal = [e for e in res.events if e.kind == "goal"]
    assert len(goal) == 1 and res.t[-1] == pytest.approx(goal[0].t)


@pytest.mark.parametrize(
    ("over", "key"),
    [
        ({"mission.arrival": "loiter", "mission.loiter_radius": 300.0}, "mission.loiter_radius"),
        ({"mission.arrival": "orbit"}, "mission.arrival"),
    ],
)
def test_bad_loiter_input_names_the_key(over, key):
    """Guards load-time errors: a radius tighter than the vehicles can turn, a bad name."""
    with pytest.raises(sw.ScenarioError, match=key):
        sw.Scenario.builtin("tracking").replace(**over)


def test_kinematic_swarms_cannot_loiter():
    """Guards the kinematic case: refused with the key, not silently ignored."""
    sc = sw.Scenario.builtin("aggregation")
    with pytest.raises(sw.ScenarioError, match="mission.arrival"):
        sc.replace(**{"mission": {"arrival": "loiter", "v_cmd": [10.0, 0.0]}})


@pytest.mark.parametrize("bad", [None, "x", {"a": 1}, -5.0, float("nan")])
def test_core_config_with_a_bad_loiter_radius_is_refused_by_name(bad):
    """Guards the core config: "loiter" with a missing or bad radius names the key."""
    from swarmsmc import _core
    from swarmsmc.simulate import build

    cfg, _ = build(sw.Scenario.builtin("tracking").replace(**{"mission.arrival": "loiter"}))
    assert cfg["arrival"] == "loiter"
    if bad is None:
        del cfg["loiter_radius"]
    else:
        cfg["loiter_radius"] = bad
    with pytest.raises(sw.ScenarioError, match="loiter_radius"):
        _core.Simulator(cfg)


def test_summary_reports_tracking_before_and_after_arrival_apart(loiter_run):
    """Guards the summary of a loitering run: the orbit starts ahead of the SGC, so one
    RMS over the whole run would mix the jump into the path's tracking; each phase's
    numbers must be those of the recorded error over that phase."""
    _, res = loiter_run
    err, ttg = res.tracking_error(), res.time_to_goal
    before, after = err[res.t <= ttg], err[res.t > ttg]
    text = res.summary()
    for e, what in ((before, "on the way"), (after, "while loitering at the goal")):
        rms = float(np.sqrt(np.mean(e**2)))
        assert f"RMS {rms:.1f} ft, max {e.max():.1f} ft {what}" in text, text


def test_an_orbit_through_a_fixed_obstacle_is_refused_and_a_close_one_warned_of(caplog):
    """Third hostile review: the loiter orbit is flown unplanned, and one through an
    obstacle loaded in silence (UAVs came within 33 ft of it while the route there kept
    600 ft). An orbit crossing a fixed obstacle is refused at load, naming the key and
    the obstacle; one closer than planner.clearance is warned of; the default radius
    (1500 ft) is checked as a given one. The gaps are the circles' own geometry."""
    import logging

    b = sw.Scenario.builtin("tracking").to_dict()
    m = {**b["mission"], "goal": [20000.0, 0.0], "arrival": "loiter"}
    m.pop("waypoints", None)

    def with_circle(cy, **mission):
        ob = [{"kind": "circle", "name": "C", "center": [20000.0, cy], "radius": 400.0}]
        return {**b, "mission": {**m, **mission}, "obstacle": ob}

    for mission in ({}, {"loiter_radius": 1500.0}):
        with pytest.raises(sw.ScenarioError, match=r"mission\.loiter_radius: .* passes through C"):
            sw.Scenario.from_dict(with_circle(1500.0 + 300.0, **mission))  # 100 ft inside
    with caplog.at_level(logging.WARNING, logger="swarmsmc"):
        sw.Scenario.from_dict(with_circle(2200.0))  # its edge 300 ft beyond the orbit
    assert any("passes 300.0 ft from C" in r.getMessage() for r in caplog.records)
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="swarmsmc"):
        sw.Scenario.from_dict(with_circle(2600.0))  # 700 ft: beyond the clearance
    assert not [r for r in caplog.records if "loiter_radius" in r.getMessage()]
