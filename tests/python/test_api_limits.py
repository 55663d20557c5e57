"""The loader's and the Simulator API's limits (issue 23, item 16): what was accepted
silently, or failed late under another name, is a clear error naming the key."""

import copy
import threading
import time

import numpy as np
import pytest
import swarmsmc as sw

CIRCLE = {"kind": "circle", "center": [0.0, 0.0], "radius": 10.0}


def tracking(**kw):
    return sw.Scenario.builtin("tracking").replace(**{"sim.duration": 5.0, **kw})


def test_formation_event_spacing_has_the_bounds_and_message_of_swarm_spacing():
    """Guards issue 23 item 16: a formation event with spacing 1200 and c3 = 2000 gave a
    raw OverflowError; it is refused with swarm.spacing's message, at the event's key."""
    with pytest.raises(sw.ScenarioError) as ev:
        tracking(
            **{"swarm.c3": 2000.0, "event": [{"at": 1.0, "kind": "formation", "spacing": 1200.0}]}
        )
    with pytest.raises(sw.ScenarioError) as sp:
        tracking(**{"swarm.c3": 2000.0, "swarm.spacing": 1200.0})
    assert "event[0].spacing: δ = 1200 ft with c3 = 2000 ft² gives c2/c1 = e^720" in str(ev.value)
    tail = "above the 10⁶ the closed loop tolerates"
    assert tail in str(ev.value) and tail in str(sp.value)
    tracking(**{"event": [{"at": 1.0, "kind": "formation", "spacing": 150.0}]})


@pytest.mark.parametrize("v", [[1e11, 0.0], [0.0, -2e6]])
def test_obstacle_velocity_is_bounded_in_the_file(v):
    """Guards issue 23 item 16: 1e11 ft/s was accepted, and later calls blamed the goal."""
    with pytest.raises(
        sw.ScenarioError, match=r"obstacle\[0\]\.velocity\[\d\]: must be within ±1e6"
    ):
        tracking(obstacle=[{**CIRCLE, "velocity": v}])
    # (within ±1e6, a speed is also bounded by the obstacle's inner radius per step:
    # test_an_obstacle_faster_than_its_inner_radius_per_step_is_refused)
    r = CIRCLE["radius"]
    tracking(obstacle=[{**CIRCLE, "velocity": [(r - 3.0) / 0.01, 0.0]}])


def test_obstacle_velocity_is_bounded_in_the_api():
    sim = sw.Simulator(tracking())
    n = len(sim.obstacles())
    with pytest.raises(sw.ScenarioError, match=r"velocity\[0\]: .*within ±1e6 ft/s"):
        sim.add_obstacle(sw.Circle((5e4, 5e4), 10.0), velocity=(1e11, 0.0))
    assert len(sim.obstacles()) == n
    with pytest.raises(sw.ScenarioError, match=r"velocity\[1\]: .*within ±1e6 ft/s"):
        sim.set_obstacle_velocity(0, (0.0, 1e7))
    sim.set_obstacle_velocity(0, (0.0, 4e4))  # 400 ft per step, within T1's 500 ft


@pytest.mark.parametrize("call", ["remove_obstacle", "set_obstacle_velocity", "fail", "release"])
def test_a_bool_is_not_an_index(call):
    """Guards issue 23 item 16: `remove_obstacle(True)` removed obstacle 1."""
    sim = sw.Simulator(tracking())
    args = {"set_obstacle_velocity": ((1.0, 0.0),)}.get(call, ())
    with pytest.raises(sw.ScenarioError, match="must be an index"):
        getattr(sim, call)(True, *args)
    assert not sim.result().events


def test_removing_twice_or_moving_a_removed_obstacle_is_an_error():
    """Guards issue 23 item 16: both were silent (no event, no error)."""
    sim = sw.Simulator(tracking())
    sim.remove_obstacle(0)
    with pytest.raises(sw.ScenarioError, match="remove_obstacle: obstacle 0 has left already"):
        sim.remove_obstacle(0)
    with pytest.raises(sw.ScenarioError, match="set_obstacle_velocity: obstacle 0 has left"):
        sim.set_obstacle_velocity(0, (1.0, 0.0))
    assert len(sim.result().events) == 1


def test_an_obstacle_past_its_disappear_at_cannot_be_removed_again():
    sim = sw.Simulator(tracking(obstacle=[{**CIRCLE, "center": [9e4, 9e4], "disappear_at": 0.5}]))
    sim.advance(1.0)
    with pytest.raises(sw.ScenarioError, match="has left already"):
        sim.remove_obstacle(0)


def test_set_controller_with_no_keys_is_refused_and_records_nothing():
    """Guards issue 23 item 16: `set_controller()` recorded a controller event."""
    sim = sw.Simulator(tracking())
    with pytest.raises(sw.ScenarioError, match="set_controller: give at least one of"):
        sim.set_controller()
    assert not sim.result().events


def test_copy_refuses_as_deepcopy_does():
    """Guards issue 23 item 16: `copy.copy(sim)` shared the core with the original."""
    sim = sw.Simulator(tracking())
    for f in (copy.copy, copy.deepcopy):
        with pytest.raises(TypeError, match="Simulator cannot be copied"):
            f(sim)


def test_a_call_while_another_thread_steps_says_the_simulator_is_busy():
    """Guards issue 23 item 16: the call failed with pyo3's "Already mutably borrowed"."""
    sim = sw.Simulator(tracking(**{"sim.duration": 1e4, "mission.goal": [1e6, 0.0]}))
    t = threading.Thread(target=lambda: sim.step(10**6))
    t.start()
    seen = []
    try:
        while t.is_alive() and len(seen) < 3:
            for f in (lambda: sim.time, lambda: sim.fail(0), lambda: setattr(sim, "threads", 1)):
                try:
                    f()
                except sw.SimulatorBusy as e:
                    seen.append(str(e))
            time.sleep(0.01)
    finally:
        t.join()
    assert seen, "the stepping thread ended before any call met it"
    assert all("busy in another thread" in s and "borrowed" not in s for s in seen), seen
    assert issubclass(sw.SimulatorBusy, RuntimeError)


def test_duplicate_obstacle_names_are_refused_at_load():
    """Guards issue 23 item 16: TOML accepted two obstacles named alike."""
    obs = [{**CIRCLE, "name": "a"}, {**CIRCLE, "center": [0.0, 50.0], "name": "a"}]
    with pytest.raises(
        sw.ScenarioError, match=r"obstacle\[1\]\.name: 'a' is the name of obstacle\[0\]"
    ):
        tracking(obstacle=obs)


def test_a_default_label_cannot_be_taken_by_another_obstacle():
    """Guards issue 23 item 16: a user's `obstacle[k]` collided with unnamed obstacle k."""
    obs = [{**CIRCLE, "name": "obstacle[1]"}, {**CIRCLE, "center": [0.0, 50.0]}]
    with pytest.raises(sw.ScenarioError, match=r"obstacle\[0\]\.name: 'obstacle\[1\]'"):
        tracking(obstacle=obs)
    tracking(obstacle=[{**CIRCLE, "name": "obstacle[0]"}])
    sim = sw.Simulator(tracking())
    n = len(sim.obstacles())
    with pytest.raises(sw.ScenarioError, match="unnamed obstacle"):
        sim.add_obstacle(sw.Circle((5e4, 5e4), 10.0), name=f"obstacle[{n + 1}]")
    sim.add_obstacle(sw.Circle((5e4, 5e4), 10.0))
    assert sim.add_obstacle(sw.Circle((6e4, 5e4), 10.0)) == n + 1
    assert [o["label"] for o in sim.obstacles()][-2:] == [f"obstacle[{n}]", f"obstacle[{n + 1}]"]


def _adds(k):
    sim = sw.Simulator(tracking())
    t0 = time.perf_counter()
    for i in range(k):
        sim.add_obstacle(sw.Circle((1e5 + 50.0 * (i % 100), 1e5 + 50.0 * (i // 100)), 10.0))
    return time.perf_counter() - t0


def test_add_obstacle_is_linear_not_quadratic():
    """Guards issue 23 item 16: 10 000 adds took 13.7 s (a name scan and a broad-phase
    rebuild per add); now about 0.6 s. Four times the adds may take at most ~8 times
    as long (a quadratic cost gives 16)."""
    small, big = min(_adds(1500) for _ in range(2)), _adds(6000)
    assert big < 8 * small + 0.2, (small, big)


def test_obstacles_added_one_by_one_fly_the_bits_of_the_same_obstacles_in_the_file():
    """Adding obstacles without rebuilding the broad phase each time changes no bit: a
    run with the built-in's obstacles added at t = 0 equals the file's run."""
    sc = tracking(**{"sim.duration": 20.0})
    obs = sc["obstacle"]
    sim = sw.Simulator(sc.replace(obstacle=[]))
    od = sc["obstacle_defaults"]
    for o in obs:
        sim.add_obstacle(
            sw.Circle(o["center"], o["radius"]),
            eta=o.get("eta") or od["eta"],
            influence=o.get("influence") or od["influence"],
        )
    a, b = sw.Simulator(sc).run(), sim.run()
    assert np.array_equal(a.positions, b.positions)


def test_step_refuses_a_bool_for_a_step_count():
    """Regression (issue 23, item 16): `step(True)` took one step; a bool is no count."""
    sim = sw.Simulator(sw.Scenario.builtin("tracking"))
    with pytest.raises(sw.ScenarioError, match="n: must be an index"):
        sim.step(True)
    assert sim.steps_taken == 0


def test_a_lone_surrogate_in_a_name_is_refused_at_load():
    """Regression (issue 23, item 14): a scenario name with a lone surrogate (bytes that
    were not UTF-8) loaded, then made matplotlib raise in the PNG title; it is refused
    at load, naming the key."""
    with pytest.raises(sw.ScenarioError, match=r"name: has a character UTF-8 cannot hold"):
        sw.Scenario.builtin("tracking").replace(name="bad\udcff")


def test_obstacle_slots_are_bounded():
    """Regression (issue 23, item 15): `obstacles=` had no upper bound."""
    from swarmsmc.envs import SwarmEnv

    with pytest.raises(sw.ScenarioError, match="obstacles: must be ≤ 10000"):
        SwarmEnv(sw.Scenario.builtin("tracking"), obstacles=10**6)


@pytest.mark.parametrize("key", ["copies", "neighbours", "obstacles"])
@pytest.mark.parametrize("value", [True, np.bool_(False)])
def test_a_bool_is_not_a_count(key, value):
    """Regression: `copies=True` made one copy, `neighbours=True` one slot, without a word."""
    from swarmsmc.envs import SwarmEnv, SwarmVectorEnv

    sc = sw.Scenario.builtin("tracking")
    with pytest.raises(sw.ScenarioError, match=rf"{key}: must be an integer, got "):
        if key == "copies":
            SwarmVectorEnv(sc, value)
        else:
            SwarmEnv(sc, **{key: value})


def test_a_scenario_attribute_cannot_be_set():
    """Regression: ``sc.duration = 5.0`` was taken and ignored (the run kept its 300 s)."""
    sc = sw.Scenario.builtin("tracking")
    for name in ("duration", "name", "junk"):
        with pytest.raises(AttributeError, match=r"replace\(\)"):
            setattr(sc, name, 5.0)
    assert sc["sim.duration"] == sw.Scenario.builtin("tracking")["sim.duration"]


@pytest.mark.parametrize("bad", [{}, None, 3])
def test_something_not_a_scenario_is_named(bad):
    """Regression: ``simulate({})`` raised "expected str, bytes or os.PathLike"."""
    for make in (sw.simulate, sw.Simulator):
        with pytest.raises(sw.ScenarioError, match="scenario: must be a Scenario, a built-in"):
            make(bad)


def test_bools_and_strings_are_not_numbers_in_flight():
    """Regression: ``advance(True)`` ran 100 steps, ``command(2, (True, False))`` flew
    1 ft/s², ``remove_zone(1.5)`` raised an unnamed TypeError, ``run(progress="no")``
    drew a bar."""
    sim = sw.Simulator(sw.Scenario.builtin("tracking").replace(**{"sim.duration": 3.0}))
    for v in (True, np.bool_(True), "1", None):
        with pytest.raises(sw.ScenarioError, match="seconds: "):
            sim.advance(v)
    for v in ((True, False), np.array([True, False]), [1.0, True]):
        with pytest.raises(sw.ScenarioError, match="accel: a bool is not a number"):
            sim.command(2, v)
    with pytest.raises(sw.ScenarioError, match="velocity: a bool is not a number"):
        sim.add_obstacle(sw.Circle([3000.0, 3000.0], 100.0), velocity=(True, False))
    with pytest.raises(sw.ScenarioError, match="zone: must be an integer index, got float 1.5"):
        sim.remove_zone(1.5)
    with pytest.raises(sw.ScenarioError, match="progress: must be True or False"):
        sim.run(progress="no")
    assert sim.time == 0.0 and not sim.result().events  # nothing was taken


def test_a_spawn_inside_an_obstacle_is_refused_at_load():
    """Regression: a spawn inside a fixed circle loaded and opened with 6 collision
    episodes at t = 0. The oracle is the geometry: the spawn disc (radius 150 ft at the
    origin) lies inside a 500-ft circle at the origin, and clear of one whose centre
    is 651 ft away (150 + 500 + 1)."""
    sc = sw.Scenario.builtin("tracking")
    assert sc["swarm.spawn"] == {"center": [0.0, 0.0], "radius": 150.0}
    with pytest.raises(sw.ScenarioError, match=r"swarm.spawn: UAV \d starts inside T1"):
        sc.replace(**{"obstacle[0].center": [0.0, 0.0], "obstacle[0].radius": 500.0})
    sc.replace(**{"obstacle[0].center": [651.0, 0.0], "obstacle[0].radius": 500.0})


def test_a_run_of_too_many_steps_is_refused_at_load_in_a_short_message():
    """Regression: ``sim.dt = 1e-300`` was filed under sim.duration with a number of
    300 digits, and ``sim.duration = 1e300`` loaded and failed only in the Simulator."""
    sc = sw.Scenario.builtin("tracking")
    cases = [
        ({"sim.dt": 1e-300}, r"300 s at sim.dt = 1e-300 s is 3.000e\+302"),
        ({"sim.duration": 1e300}, r"1e\+300 s at sim.dt = 0.01 s is 1.000e\+302"),
    ]
    for kw, what in cases:
        with pytest.raises(sw.ScenarioError, match=f"sim.duration: {what} steps") as e:
            sc.replace(**kw)
        assert len(str(e.value)) < 200


# -- a second review's findings ---------------------------------------------------------
def _mini(**extra):
    d = {"swarm": {"count": 3}, "mission": {"start": [0.0, 0.0], "goal": [5000.0, 0.0]},
         "sim": {"duration": 5.0}}  # fmt: skip
    d.update(extra)
    return d


def test_an_obstacle_faster_than_its_inner_radius_per_step_is_refused():
    """Regression: a 100-ft circle at 2e4 ft/s (200 ft per 0.01-s step) crossed UAVs
    between two steps and the run said "no collision". The bound is geometric: one step,
    with a UAV's 300 ft/s against it, may not exceed the inner radius."""
    circle = {"kind": "circle", "center": [2000.0, 0.0], "radius": 100.0}
    with pytest.raises(
        sw.ScenarioError, match=r"obstacle\[0\].velocity: at 20000 ft/s .* inner radius 100 ft"
    ):
        sw.Scenario.from_dict(_mini(obstacle=[{**circle, "velocity": [-2e4, 0.0]}]))
    # (100 - 3) ft per step is within the radius: taken.
    sw.Scenario.from_dict(_mini(obstacle=[{**circle, "velocity": [-9700.0, 0.0]}]))
    sim = sw.Simulator(sw.Scenario.builtin("tracking"))
    with pytest.raises(sw.ScenarioError, match="velocity: at 1e\\+06 ft/s"):
        sim.set_obstacle_velocity(0, (1e6, 0.0))
    with pytest.raises(sw.ScenarioError, match="velocity: at 20000 ft/s"):
        sim.add_obstacle(sw.Circle([3000.0, 3000.0], 100.0), velocity=(2e4, 0.0))
    s3 = sw.Simulator(sw.Scenario.builtin("terrain"))
    with pytest.raises(sw.ScenarioError, match="velocity: at 30000 ft/s .* inner radius 100 ft"):
        s3.add_obstacle(sw.Sphere([20000.0, 0.0, 1000.0], 100.0), velocity=[3e4, 0.0, 0.0])


def test_inner_radii_against_their_geometry():
    from swarmsmc._motion import inner_radius

    assert inner_radius(sw.Circle([0.0, 0.0], 100.0)) == 100.0
    assert inner_radius(sw.Ellipse([0.0, 0.0], [100.0, 30.0], 0.3)) == 30.0
    assert inner_radius(sw.Cuboid([0.0, 0.0, 0.0], [20.0, 40.0, 60.0])) == 10.0
    rect = sw.Polygon([[0.0, 0.0], [1000.0, 0.0], [1000.0, 50.0], [0.0, 50.0]])
    r = inner_radius(rect)  # 25 ft, from below within one grid step (50/63 ft)
    assert 25.0 - 50.0 / 63 <= r <= 25.0
    assert inner_radius(sw.Prism(rect, 0.0, 10.0)) == 5.0


def test_a_reversal_in_the_given_waypoints_is_refused():
    """Regression: waypoints [[2500, 0], [0, 100]] between (0, 0) and (5000, 0) were
    rounded into a 5096-ft path that went near neither (each corner is cut back by at
    most half of each leg). A right-angle turn with long legs is taken."""
    with pytest.raises(sw.ScenarioError, match=r"mission.waypoints\[0\]: .* 178° turn"):
        back = [[2500.0, 0.0], [0.0, 100.0]]
        sw.Scenario.from_dict(
            _mini(mission={"start": [0.0, 0.0], "goal": [5000.0, 0.0], "waypoints": back})
        )
    sw.Scenario.from_dict(_mini(mission={"start": [0.0, 0.0], "goal": [5000.0, 5000.0],
                                         "waypoints": [[5000.0, 0.0]]}))  # fmt: skip


def test_loads_that_used_to_fail_later():
    """Regression: each loaded and failed only when run (or was silently changed)."""
    circle = {"kind": "circle", "center": [2500.0, 3000.0], "radius": 500.0}
    cases = [
        ({"obstacle": [{**circle, "influence": 1e-160}]},
         r"obstacle\[0\].influence: must be >= 0.001"),
        ({"obstacle": [{**circle, "eta": 1e300}]}, r"obstacle\[0\].eta: must be <= 1e\+15"),
        ({"swarm": {"positions": [[0.0, 0.0], [0.0, 0.0], [0.0, 200.0]]}},
         r"swarm.positions: UAVs 0 and 1 start 0 ft apart"),
        ({"world": {"bounds": [[-1000.0, -4000.0], [4000.0, 4000.0]]}},
         r"mission.goal: \[5000.0, 0.0\] is outside world.bounds"),
        ({"uncertainty": {"f1": {"phase": 1e15}}}, r"uncertainty.f1.phase: must be <= 1e\+12"),
    ]  # fmt: skip
    for extra, match in cases:
        with pytest.raises(sw.ScenarioError, match=match):
            sw.Scenario.from_dict(_mini(**extra))
    with pytest.raises(sw.ScenarioError, match=r"influence: must be within \[0.001, 1e12\]"):
        sw.obstacle_potential([[50.0, 0.0]], [sw.Circle((0.0, 0.0), 100.0)], influence=1e-100)


def test_communication_settings_that_do_nothing_are_warned_of(caplog):
    """Regression: latency and loss under communication.sgc = "exact" were taken, gave
    the same bits as the defaults, and nothing was said (a jamming zone was warned of)."""
    sc = sw.Scenario.builtin("tracking").replace(
        **{"communication.latency": 0.5, "communication.loss": 0.5, "sim.duration": 1.0}
    )
    with caplog.at_level("WARNING", logger="swarmsmc"):
        sw.simulate(sc)
    (m,) = [r.getMessage() for r in caplog.records if "[communication]" in r.getMessage()]
    assert "latency, loss" in m and "changes nothing" in m


def test_plan_path_plans_a_3d_route():
    """Regression: plan_path(terrain) read [x, y, z] points as 2-D ones and refused
    mission.start. The oracle is the mission: the path runs from its start to its goal."""
    sc = sw.Scenario.builtin("terrain")
    wp, path = sw.plan_path(sc)
    assert path.shape[1] == 3 and wp.shape[1] == 2
    # (horizontally; the altitude profile is smoothed over planner.turn_radius)
    np.testing.assert_allclose(path[-1][:2], sc["mission.goal"][:2], atol=1e-6)
    np.testing.assert_allclose(path[0][:2], sc["mission.start"][:2], atol=1e-6)
    lo, hi = np.asarray(sc.bounds(), dtype=float)
    assert ((path >= lo) & (path <= hi)).all()


def test_a_goal_at_the_start_names_mission_goal():
    """Regression: it was "waypoints: need at least two distinct points", naming neither."""
    with pytest.raises(sw.ScenarioError, match=r"mission.goal: \[0.0, 0.0\] is mission.start"):
        sw.Scenario.from_dict(_mini(mission={"start": [0.0, 0.0], "goal": [0.0, 0.0]}))
    one = {"start": [0.0, 0.0], "goal": [0.0, 0.0], "waypoints": [[0.0, 0.0]]}
    with pytest.raises(sw.ScenarioError, match=r"^<dict>: mission.waypoints: .* one point"):
        sw.Scenario.from_dict(_mini(mission=one))


def test_a_byte_order_mark_is_not_a_syntax_error(tmp_path):
    """Regression: a UTF-8 BOM gave "TOML syntax error: Invalid statement (line 1,
    column 1)". The oracle is the same file without it."""
    import importlib.resources as res

    text = res.files("swarmsmc").joinpath("scenarios", "tracking.toml").read_text("utf-8")
    (tmp_path / "bom.toml").write_text("\ufeff" + text, encoding="utf-8")
    (tmp_path / "plain.toml").write_text(text, encoding="utf-8")
    assert sw.Scenario.load(tmp_path / "bom.toml") == sw.Scenario.load(tmp_path / "plain.toml")


@pytest.mark.parametrize("speed", [2e5, 7.77e4, 9.99e5])
def test_the_dt_a_speed_refusal_suggests_is_taken(speed):
    """Regression: the message rounded its dt to nearest ("lower sim.dt to 0.0025 s"),
    and 0.0025 s was refused in turn. The advice must work as given."""
    import re

    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 1.0})
    with pytest.raises(sw.ScenarioError) as e:
        sw.Simulator(sc).set_obstacle_velocity("T1", (speed, 0.0))
    dt = float(re.search(r"lower sim.dt to ([0-9.e+-]+) s", str(e.value)).group(1))
    sw.Simulator(sc.replace(**{"sim.dt": dt})).set_obstacle_velocity("T1", (speed, 0.0))


@pytest.mark.parametrize(
    ("name", "keys", "named"),
    [
        ("foraging", {"controller.boundary_layer": 0.1, "swarm.speed": 250.0,
                      "uncertainty.f1.amplitude": 500.0, "planner.clearance": 50.0},
         ["controller.boundary_layer", "swarm.speed", "uncertainty.f1.amplitude",
          "planner.clearance"]),
        ("tracking", {"swarm.slot_gain": 2.0, "mission.loiter_radius": 2000.0},
         ["swarm.slot_gain", "mission.loiter_radius"]),
    ],
)  # fmt: skip
def test_keys_that_change_nothing_are_named_once(caplog, name, keys, named):
    """Third hostile review: the kinematic swarm loaded [controller], [vehicle],
    [uncertainty] and [planner] keys (and swarm.speed, heading_deg) and flew bit for bit
    as without them, and slot_gain without slots or loiter_radius with arrival = "stop"
    did the same, with no word. One warning names them; the run is the same as without
    them (the oracle: a run without the keys); the built-ins raise none."""
    base = sw.Scenario.builtin(name).replace(**{"sim.duration": 5.0})
    with caplog.at_level("WARNING", logger="swarmsmc"):
        r = sw.simulate(base.replace(**keys))
    msgs = [m for m in caplog.messages if "nothing in this run" in m]
    assert len(msgs) == 1 and all(k in msgs[0] for k in named)
    assert np.array_equal(r.positions, sw.simulate(base).positions)


def test_no_builtin_gives_a_key_that_changes_nothing(caplog):
    """The other side of the warning above: every built-in reads every key it gives."""
    with caplog.at_level("WARNING", logger="swarmsmc"):
        for n in sw.Scenario.builtins():
            sw.simulate(sw.Scenario.builtin(n))
    assert not [m for m in caplog.messages if "nothing in this run" in m]
