"""Changing a 3-D run in flight (issue 27): each call acts from its step on, is an event
of the result, and a file's [[event]] is exactly the API call at its step. Oracles: the
commanded acceleration's integral, the obstacle's straight-line motion, the new goal's
position, and a second run of the same changes (bit for bit)."""

from __future__ import annotations

import numpy as np
import pytest
import swarmsmc as sw

G = 32.174
BASE = {
    "name": "rt3",
    "world": {"dimension": 3, "bounds": [[-5000, -15000, 0], [45000, 15000, 6000]]},
    "sim": {"dt": 0.01, "duration": 260.0, "record_every": 10},
    "swarm": {"count": 4, "spawn": {"center": [0.0, 0.0, 1000.0], "radius": 200.0}},
    "mission": {"start": [0.0, 0.0, 1000.0], "goal": [30000.0, 0.0, 1500.0]},
    "planner": {"clearance": 400.0, "turn_radius": 1500.0},
}


def scenario(**extra):
    return sw.Scenario.from_dict({**BASE, **extra})


def test_a_relocation_flies_to_the_new_goal():
    sim = sw.Simulator(scenario())
    sim.advance(40.0)
    goal = [25000.0, 9000.0, 2500.0]
    sim.set_goal(goal)
    r = sim.run()
    assert [e.kind for e in r.events].count("relocate") == 1
    assert r.reached_goal and r.time_to_goal > 40.0
    k = np.searchsorted(r.t, r.time_to_goal)
    assert np.linalg.norm(r.sgc[k] - goal) <= BASE["mission"].get("goal_tolerance", 500.0)
    assert len(r.paths) == 2 and np.allclose(r.paths[1][-1, :2], goal[:2], atol=1.0)


def test_a_relocation_from_the_file_is_the_call_at_its_step():
    ev = [{"kind": "relocate", "at": 40.0, "goal": [25000.0, 9000.0, 2500.0]}]
    a = sw.simulate(scenario(event=ev))
    sim = sw.Simulator(scenario())
    sim.step(4000)
    sim.set_goal([25000.0, 9000.0, 2500.0])
    b = sim.run()
    for k in ("positions", "velocities", "controls", "sliding", "sgc", "reference"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert [e.kind for e in a.events] == [e.kind for e in b.events]


def test_an_outside_command_is_flown_and_released():
    """UAV 0 under a climb command of 4 ft/s² for 5 s gains 20 ft/s of climb rate (the
    command's integral; the law tracks the reference velocity within its layer)."""
    sim = sw.Simulator(scenario(sim={"dt": 0.01, "duration": 120.0, "record_every": 1}))
    sim.advance(20.0)
    vz0 = sim.velocities[0, 2]
    sim.command(0, [0.0, 0.0, 4.0])
    sim.advance(5.0)
    vz1 = sim.velocities[0, 2]
    sim.release(0)
    r = sim.run()
    assert vz1 - vz0 == pytest.approx(20.0, abs=6.0)  # the layer φ = 5 ft/s, plus f
    kinds = [(e.kind, e.agent, e.detail.get("engaged")) for e in r.events if e.kind == "command"]
    assert kinds == [("command", 0, True), ("command", 0, False)]
    assert np.abs(r.controls[..., 2]).max() <= 2.0 * G * (1 + 1e-12)


def test_an_added_obstacle_moves_as_told_and_counts_as_a_popup():
    sim = sw.Simulator(scenario())
    sim.advance(10.0)
    k = sim.add_obstacle(sw.Sphere([15000.0, 3000.0, 1200.0], 500.0), name="balloon")
    sim.set_obstacle_velocity("balloon", [0.0, -20.0, 5.0])
    t_set = sim.time
    sim.advance(30.0)
    r = sim.run()
    tr = r.obstacle_tracks()[k]
    i = np.searchsorted(r.t, t_set + 30.0)
    assert tr["offset"][i] == pytest.approx([0.0, -20.0 * (r.t[i] - t_set), 5.0 * (r.t[i] - t_set)])
    assert np.isfinite(r.min_distances().popup).all()
    assert (r.min_distances().popup > 0).all() and not r.collisions
    assert [e.detail["action"] for e in r.events if e.kind == "obstacle"] == ["added", "velocity"]


def test_a_controller_change_acts_and_is_recorded():
    a = sw.simulate(scenario())
    sim = sw.Simulator(scenario())
    sim.advance(30.0)
    sim.set_controller(epsilon=30.0, boundary_layer=3.0)
    b = sim.run()
    assert not np.array_equal(a.controls, b.controls)
    ctl = [e for e in b.events if e.kind == "controller"]
    assert len(ctl) == 1 and ctl[0].detail["epsilon"] == 30.0


def test_a_formation_change_settles_at_the_new_spacing_of_eq_7():
    """Two kinematic UAVs in 3-D, re-spaced from δ = 100 to 160 ft over a 20 s blend:
    they settle at 160 ft (eq. 7: c1 = c2·exp(−δ²/c3)) along the line they started on;
    the file's formation event is the call at its step, bit for bit."""
    d = {
        "name": "pair3",
        "world": {"dimension": 3},
        "sim": {"dt": 0.01, "duration": 240.0, "record_every": 100},
        "swarm": {"model": "kinematic", "positions": [[0.0, 0.0, 500.0], [60.0, 30.0, 540.0]],
                  "c1": 0.01, "c3": 2000.0, "spacing": 100.0},
    }  # fmt: skip
    sim = sw.Simulator(sw.Scenario.from_dict(d))
    sim.advance(100.0)
    sim.set_formation(spacing=160.0, blend=20.0)
    r = sim.run()
    p = r.positions[-1]
    gap = np.linalg.norm(p[1] - p[0])
    assert gap == pytest.approx(160.0, abs=1e-6)
    axis = np.array([60.0, 30.0, 40.0]) / np.linalg.norm([60.0, 30.0, 40.0])
    assert np.allclose((p[1] - p[0]) / gap, axis, atol=1e-9)
    ev = [{"kind": "formation", "at": 100.0, "spacing": 160.0, "blend": 20.0}]
    f = sw.simulate(sw.Scenario.from_dict({**d, "event": ev}))
    assert np.array_equal(f.positions, r.positions)
    assert [e.kind for e in f.events] == [e.kind for e in r.events] == ["formation"]


def test_a_point_mass_swarm_reforms_in_flight():
    """Four 3-D point masses widen their spacing to 180 ft in flight (blend 30 s) and keep
    flying: at the goal their closest pair is far above the old 100 ft equilibrium and
    no collision happens."""
    sim = sw.Simulator(scenario())
    sim.advance(30.0)
    sim.set_formation(spacing=180.0, blend=30.0)
    r = sim.run()
    assert r.reached_goal and not r.collisions
    p = r.positions[-1]
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)[np.triu_indices(4, 1)]
    assert d.min() > 140.0, d


def test_bad_changes_are_clear_errors():
    sim = sw.Simulator(scenario())
    with pytest.raises(sw.ScenarioError, match="Sphere, Cuboid, Cylinder or Prism"):
        sim.add_obstacle(sw.Circle([0.0, 0.0], 100.0))
    with pytest.raises(sw.ScenarioError, match="agent"):
        sim.command(99, [0.0, 0.0, 1.0])
    with pytest.raises(sw.ScenarioError, match="accel"):
        sim.command(0, [0.0, 1.0])
    with pytest.raises(sw.ScenarioError, match="no obstacle named"):
        sim.remove_obstacle("nothing")
    with pytest.raises(sw.ScenarioError, match="'sensing' events are 2-D only"):
        sw.Scenario.from_dict({**BASE, "event": [{"kind": "sensing", "at": 1.0, "range": 5e3}]})
    with pytest.raises(sw.ScenarioError, match="exactly one of spacing and D"):
        sim.set_formation()
    sim.run()
    with pytest.raises(sw.SimulationError, match="over"):
        sim.fail(0)


@pytest.mark.parametrize(("seconds", "steps"), [(0.0, 0), (0.005, 1), (0.014, 2), (0.025, 3)])
def test_advance_takes_the_first_step_at_or_after_like_a_file_event_in_3d(seconds, steps):
    """Regression: the 3-D simulator rounded (advance(0.005) took 0 steps, 0.014 took 1)
    where the planar one and a file's event take the first step at or after; it now
    shares that loop. Oracle: the step at which an event at that time is recorded."""
    assert sw.Simulator(scenario()).advance(seconds) == steps
    if seconds > 0:
        sc = scenario(event=[{"at": seconds, "kind": "controller", "boundary_layer": 2.0}])
        sim = sw.Simulator(sc)
        sim.advance(0.1)
        (ev,) = [e for e in sim.result().events if e.kind == "controller"]
        assert ev.t == pytest.approx(steps * 0.01, abs=1e-12)
    with pytest.raises(sw.ScenarioError, match="seconds: must be finite"):
        sw.Simulator(scenario()).advance(float("nan"))


BAD_FORMATIONS = [
    {"D": np.full((3, 3), 100.0)},  # once a Rust panic (index out of bounds)
    {"D": np.full((5, 5), 100.0)},
    {"spacing": 0.0},
    {"spacing": -150.0},
    {"spacing": 150.0, "blend": -1.0},
    {"D": np.arange(16.0).reshape(4, 4)},  # not symmetric
    {"D": -np.ones((4, 4))},
    {"D": np.zeros((4, 4))},
]


@pytest.mark.parametrize("kw", BAD_FORMATIONS)
def test_a_bad_formation_is_refused_in_3d_as_in_2d_and_in_the_file(kw):
    # Guards Simulator3.set_formation: it passed anything to the core, which took a
    # negative spacing or an asymmetric D as a formation and panicked on a D of the
    # wrong size. The oracles are the 2-D API's error on the same change and the
    # 3-D file's refusal of the same [[event]].
    two = sw.Simulator(
        sw.Scenario.builtin("tracking").replace(**{"swarm.count": 4, "sim.duration": 5.0})
    )
    with pytest.raises(sw.ScenarioError) as e2:
        two.set_formation(**kw)
    sim = sw.Simulator(scenario())
    sim.advance(1.0)
    with pytest.raises(sw.ScenarioError) as e3:
        sim.set_formation(**kw)
    assert str(e3.value) == str(e2.value)
    assert not [e for e in sim.result().events if e.kind == "formation"]
    event = {"kind": "formation", "at": 1.0, "blend": kw.get("blend", 10.0)}
    event.update({"spacing": kw["spacing"]} if "spacing" in kw else {"formation": kw["D"].tolist()})
    with pytest.raises(sw.ScenarioError):
        sw.Scenario.from_dict({**BASE, "event": [event]})


def test_an_obstacle_removed_twice_is_refused_as_in_2d():
    # Guards Simulator3.remove_obstacle: the second removal did nothing and still
    # recorded a second "removed" event. The oracle is the 2-D API's refusal.
    two = sw.Simulator(sw.Scenario.builtin("tracking"))
    two.remove_obstacle(0)
    with pytest.raises(sw.ScenarioError, match="obstacle 0 has left already") as e2:
        two.remove_obstacle(0)
    sim = sw.Simulator(sw.Scenario.builtin("terrain").replace(**{"sim.duration": 4.0}))
    sim.advance(1.0)
    sim.remove_obstacle("west ridge")
    with pytest.raises(sw.ScenarioError, match="obstacle 0 has left already") as e3:
        sim.remove_obstacle(0)
    assert str(e3.value).split(" (")[0] == str(e2.value).split(" (")[0]
    removed = [e for e in sim.run().events if e.detail.get("action") == "removed"]
    assert len(removed) == 1


@pytest.mark.parametrize("dim", [2, 3])
def test_a_controller_change_of_a_kinematic_swarm_is_refused(dim):
    # Guards set_controller and the controller [[event]]: the kinematic swarm of eq. 9
    # has no sliding-mode law, yet the change was taken and recorded as an event that
    # changed nothing (the trajectory stayed bit-identical).
    if dim == 2:
        sc = sw.Scenario.builtin("aggregation").replace(**{"sim.duration": 3.0})
        d = sc.to_dict()
    else:
        d = {**BASE, "swarm": {**BASE["swarm"], "model": "kinematic"}}
        sc = sw.Scenario.from_dict(d)
    with pytest.raises(sw.ScenarioError, match="kinematic swarm .* no sliding-mode"):
        sw.Simulator(sc).set_controller(boundary_layer=0.5)
    event = {"kind": "controller", "at": 1.0, "boundary_layer": 0.5}
    with pytest.raises(sw.ScenarioError, match=r"event\[0\]: a kinematic swarm"):
        sw.Scenario.from_dict({**d, "event": [event]})


def test_a_goal_below_the_floor_is_refused_at_load():
    # Guards the 3-D mission: a goal at z = -100 loaded and failed only when the
    # Simulator was made, with a planner message about a ridge's descent.
    with pytest.raises(
        sw.ScenarioError, match=r"mission.goal: .*z = -100 ft is below the world's floor, z = 0 ft"
    ):
        sw.Scenario.builtin("terrain").replace(**{"mission.goal": [62000.0, 0.0, -100.0]})
    ev = {"kind": "relocate", "at": 1.0, "goal": [20000.0, 0.0, -5.0]}
    with pytest.raises(sw.ScenarioError, match=r"event\[0\].goal: .*below the world's floor"):
        sw.Scenario.from_dict({**BASE, "event": [ev]})


def test_a_failed_3d_relocation_is_told_with_its_altitude():
    # Guards the summary: it printed (x, y) only, so goals that differ only in z read
    # the same.
    sim = sw.Simulator(scenario())
    sim.advance(1.0)
    with pytest.raises(sw.PlanningError):
        sim.set_goal([20000.0, 0.0, 50000.0])
    assert "The relocation to (20000, 0, 50000) at t = 1.0 s could not be planned" in (
        sim.run().summary()
    )


ARRAYS3 = ("positions", "velocities", "sgc", "reference", "active", "path")


def test_a_failure_at_a_relocations_step_applies_first_as_in_2d():
    """Guards docs/runtime.md's order ("failures apply first ([[failure]] tables, then
    failure events), then the other events in file order") in 3-D: a [[failure]] table
    and a relocation at one step give the API's fail-then-set_goal bit for bit (the new
    route starts from the SGC without the failed UAV), whichever order the file lists
    them in. Before, the relocation planned from the SGC with the UAV still in it."""
    goal = [25000.0, 9000.0, 2500.0]
    sim = sw.Simulator(scenario())
    sim.advance(40.0)
    sim.fail(0)
    sim.set_goal(goal)
    api = sim.run()
    reloc = {"kind": "relocate", "at": 40.0, "goal": goal}
    fail = {"kind": "failure", "at": 40.0, "agent": 0}
    runs = [
        sw.simulate(scenario(failure=[{"agent": 0, "at": 40.0}], event=[reloc])),
        sw.simulate(scenario(event=[reloc, fail])),
    ]
    for r in runs:
        assert [e.kind for e in r.events][:2] == ["failure", "relocate"]
        for k in ARRAYS3:
            assert np.array_equal(getattr(r, k), getattr(api, k), equal_nan=True), k
    # The new route starts (in plan) at the SGC of the three UAVs left, not of all four.
    k = np.searchsorted(api.t, 40.0)
    start, left, all4 = api.paths[1][0, :2], api.positions[k, 1:, :2], api.positions[k, :, :2]
    np.testing.assert_allclose(start, left.mean(axis=0), atol=1e-6)
    assert np.linalg.norm(start - all4.mean(axis=0)) > 1.0


@pytest.mark.parametrize("table", ["failure", "event"])
def test_a_failure_at_exactly_the_duration_shows_in_the_last_frame_as_in_2d(table):
    """Guards "one at exactly sim.duration applies at the last frame" (docs/runtime.md)
    in 3-D: the failure is an event at t = duration and the last frame has the UAV out,
    as the 2-D run of the same file has; every state before it is the plain run's. Before,
    3-D dropped it in silence."""
    dur = 10.0
    base = {**BASE, "sim": {**BASE["sim"], "duration": dur}}
    entry = (
        {"agent": 2, "at": dur}
        if table == "failure"
        else {"kind": "failure", "agent": 2, "at": dur}
    )
    r = sw.simulate(sw.Scenario.from_dict({**base, table: [entry]}))
    plain = sw.simulate(sw.Scenario.from_dict(base))
    assert [(e.t, e.kind, e.agent) for e in r.events if e.kind == "failure"] == [
        (dur, "failure", 2)
    ]
    assert not r.active[-1, 2] and r.active[-2].all()
    assert np.array_equal(r.positions, plain.positions) and r.t[-1] == dur
    two = sw.Scenario.builtin("tracking").replace(**{"sim.duration": dur})
    r2 = sw.simulate(sw.Scenario.from_dict({**two.to_dict(), table: [entry]}))
    assert not r2.active[-1, 2] and r2.active[-2].all()


def test_result_applies_the_changes_due_now_as_in_2d():
    """Guards `result()`'s "a frame at the current state ... with the changes due at this
    step applied" in 3-D: advanced to a file failure's step, the result lists it, as the
    2-D result does."""
    ev = [{"kind": "failure", "at": 5.0, "agent": 1}]
    sim = sw.Simulator(scenario(event=ev))
    sim.advance(5.0)
    assert [(e.t, e.kind, e.agent) for e in sim.result().events] == [(5.0, "failure", 1)]
    assert not sim.active[1]


def _clearance(path, center, radius):
    """The least horizontal distance from the path's points to a cylinder's side."""
    p = np.asarray(path)[:, :2]
    return float(np.min(np.linalg.norm(p - center, axis=1)) - radius)


def test_a_relocation_plans_around_what_is_fixed_now_and_leaves_moving_ones_as_in_2d():
    """Guards docs/runtime.md's "moving ones are left to the potential" in 3-D: a
    cylinder added moving is not planned around (the route crosses it), and once it is
    stopped it is (the route clears it). Before, an added obstacle was always planned
    around and a stopped file obstacle never."""
    center, radius, goal = np.array([20000.0, 4000.0]), 1500.0, [30000.0, 8000.0, 1500.0]
    straight = sw.Simulator(scenario())
    straight.advance(20.0)
    straight.set_goal(goal)
    assert _clearance(straight.result().paths[1], center, radius) < 0  # through it if fixed
    runs = {}
    for moving in (True, False):
        sim = sw.Simulator(scenario())
        sim.advance(10.0)
        k = sim.add_obstacle(sw.Cylinder(tuple(center), radius, 0.0, 9000.0), velocity=[1.0, 0, 0])
        sim.advance(10.0)
        if not moving:
            sim.set_obstacle_velocity(k, [0.0, 0.0, 0.0])
        sim.set_goal(goal)
        runs[moving] = _clearance(sim.result().paths[1], center + [20.0, 0.0], radius)
    assert runs[True] < 0 < runs[False]


def test_set_goal_after_the_arrival_says_3d_does_not_continue_yet():
    """Third hostile review: docs/runtime.md's one exception (set_goal after an arrival
    continues a 2-D run) does not hold in 3-D; the error said only "the run is over".
    It now says why and what to do, as docs/3d.md lists the gap; nothing is recorded."""
    sim = sw.Simulator(scenario(mission={**BASE["mission"], "goal": [6000.0, 0.0, 1000.0]}))
    r = sim.run()
    assert r.reached_goal
    with pytest.raises(sw.SimulationError, match="does not continue the run yet"):
        sim.set_goal([12000.0, 0.0, 1000.0])
    assert [e.kind for e in sim.result().events] == [e.kind for e in r.events]
