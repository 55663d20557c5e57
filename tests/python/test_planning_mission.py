"""swarmsmc.planning.plan and sw.plan_path on scenarios: replanning from anywhere, the
plan cache, the swarm's half-width, tactical's narrow passages and danger clearance."""

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from shapely.geometry import Point
from swarmsmc.planning import clear_cache, plan, swarm_half_width


@pytest.fixture(scope="module")
def tactical():
    return sw.Scenario.builtin("tactical")


def test_half_width_is_the_equilibrium_radius(tactical):
    """The half-width is the largest UAV distance from the centre at equilibrium: the
    same (to 1 ft) from the scenario's own seeded spawn, run four times longer."""
    x = np.asarray(sw.aggregate(tactical.initial_positions(), tactical.potential(), steps=16000))[
        -1
    ]
    ref = np.hypot(*(x - x.mean(axis=0)).T).max()
    assert abs(swarm_half_width(tactical) - ref) <= 1.5


def test_tactical_takes_both_gaps_with_warnings_and_keeps_the_danger_clearance(tactical):
    """N1 and N2 are taken with a warning naming both ridges, their kept clearance is
    what brute force measures, and every danger area is kept at danger_clearance from the
    swarm's edge (1 ft samples, shapely-free exact circles)."""
    rp = plan(tactical)
    m = rp.meta
    assert m["source"] == "planned"
    assert len(m["warnings"]) == 2
    assert "ridge 1 west and ridge 1 east" in m["warnings"][0]
    assert "ridge 2 west and ridge 2 east" in m["warnings"][1]
    dense = sw.round_path(rp.waypoints, tactical["planner.turn_radius"], 1.0)
    hw = m["half_width"]
    obs = [o for o in tactical.obstacles() if not o["popup"]]
    for o in obs:
        if o["danger"] is not None:
            c, r = np.asarray(o["danger"].center), o["danger"].radius
            d = (np.hypot(*(dense - c).T) - r).min()
            assert d - hw >= m["wanted_danger_clearance"] - 1e-6, o["label"]
    ridges = [o for o in obs if o["label"].startswith("ridge")]
    d = min(
        float(
            shapely.distance(
                shapely.Polygon(np.asarray(o["shape"].vertices)), shapely.points(dense)
            ).min()
        )
        for o in ridges
    )
    assert m["clearance"] == pytest.approx(d - hw, abs=0.5)
    for p in rp.route.passages:
        assert p["kept"] == pytest.approx(d - hw, abs=0.5)


def test_cache_shares_one_plan_across_seeds_and_is_bit_identical(tactical):
    """A second plan, or another seed, is a cache hit with the same arrays; a cleared
    cache plans again and gets the same bits."""
    clear_cache()
    a = plan(tactical)
    b = plan(tactical.replace(**{"sim.seed": 7}))
    assert not a.meta["cached"] and b.meta["cached"]
    assert b.waypoints is a.waypoints
    clear_cache()
    c = plan(tactical)
    assert not c.meta["cached"]
    np.testing.assert_array_equal(c.waypoints, a.waypoints)
    np.testing.assert_array_equal(c.path, a.path)
    d = plan(tactical.replace(**{"planner.danger_clearance": 500.0}))
    assert not d.meta["cached"]


def test_replanning_from_anywhere_with_replaced_obstacles(tactical):
    """plan_path(start, goal, obstacles): the new ends are the path's ends; the given
    obstacle list replaces the scenario's (pop-ups skipped, as from Scenario.obstacles)."""
    start, goal = (40000.0, 40000.0), (90000.0, 45000.0)
    wp, path = sw.plan_path(tactical, start=start, goal=goal)
    np.testing.assert_allclose(path[0], start)
    np.testing.assert_allclose(path[-1], goal)
    rp = plan(tactical, start=start, goal=goal)
    np.testing.assert_array_equal(rp.waypoints, wp)
    # Only the pop-up P1 on the straight line: skipped, so the route is the straight line.
    popups = [o for o in tactical.obstacles() if o["popup"]]
    wp, path = sw.plan_path(
        tactical, start=(40000.0, 30000.0), goal=(52000.0, 37000.0), obstacles=popups
    )
    np.testing.assert_array_equal(wp, [[40000.0, 30000.0], [52000.0, 37000.0]])
    # A single circle in the way is gone round with the clearance from the swarm's edge.
    circle = [
        {
            "shape": sw.Circle((50000.0, 50000.0), 2000.0),
            "danger": None,
            "popup": False,
            "label": "X",
        }
    ]
    rp = plan(tactical, start=(30000.0, 50000.0), goal=(70000.0, 50000.0), obstacles=circle)
    dense = sw.round_path(rp.waypoints, tactical["planner.turn_radius"], 1.0)
    d = (np.hypot(*(dense - 50000.0).T) - 2000.0).min()
    assert d >= tactical["planner.clearance"] + rp.meta["half_width"] - 1e-6
    assert (
        shapely.distance(
            Point(50000, 50000).buffer(2000, quad_segs=256), shapely.points(dense)
        ).min()
        >= d - 0.05
    )


def test_planning_errors_name_the_file_and_are_exported(tactical):
    """A goal inside an obstacle is sw.PlanningError (a ScenarioError) naming the file."""
    assert issubclass(sw.PlanningError, sw.ScenarioError)
    with pytest.raises(
        sw.PlanningError, match=r"tactical\.toml: goal: \(80000, 50000\) is inside R5"
    ):
        plan(tactical, goal=(80000.0, 50000.0))
    bad = tactical.replace(**{"mission.goal": [80000.0, 50000.0]})
    with pytest.raises(sw.PlanningError, match=r"tactical\.toml: mission\.goal: .* is inside R5"):
        sw.plan_path(bad)
    with pytest.raises(sw.PlanningError, match=r"obstacles\[0\]: must be a dict with a 'shape'"):
        plan(tactical, obstacles=[sw.Circle((0.0, 0.0), 1.0)])
    with pytest.raises(sw.ScenarioError, match=r"planner\.danger_clearance: must be >= 0"):
        tactical.replace(**{"planner.danger_clearance": -1.0})


def test_given_waypoints_are_flown_as_they_are():
    """tracking (Fig. 7) gives its waypoints: used as they are, start and goal added."""
    sc = sw.Scenario.builtin("tracking")
    rp = plan(sc)
    assert rp.meta["source"] == "given" and rp.route is None
    np.testing.assert_array_equal(rp.waypoints[1:-1], sc["mission.waypoints"])


def test_a_route_stays_inside_given_bounds_when_the_start_is_near_them():
    """Third hostile review: with the start 1000 ft inside tactical's world.bounds the
    planner widened the box by 2000 ft around start and goal anyway, and went round the
    outer ends of the ridge walls at x < 0 (outside the world, past walls meant to close
    it off), with no warning. The box grows only for a point outside it now: every
    waypoint and the flown path lie within the given bounds (the oracle)."""
    sc = sw.Scenario.builtin("tactical").replace(**{"mission.start": [1000.0, 1000.0]})
    lo, hi = np.asarray(sc["world.bounds"], dtype=float)
    r = plan(sc)
    for pts in (np.asarray(r.waypoints), np.asarray(r.path)):
        assert (pts >= lo - 1e-6).all() and (pts <= hi + 1e-6).all()


def test_zero_clearances_still_keep_out():
    """Third hostile review: clearance = 0 (with no half-width) made every roadmap link
    read as touching every obstacle ("cannot reach the roadmap" with the straight line
    7000 ft clear), and danger_clearance = 0 let the route cut through a radar's danger
    area with no warning (3761 ft inside). Zero means no margin, not no check: the line
    is flown, and the danger area is gone round (shapely's distance is the oracle)."""
    from shapely.geometry import LineString
    from swarmsmc.planning import plan_route

    r = plan_route(
        (1000, 1000), (19000, 1000), [sw.Circle((10000, 10000), 2000)],
        bounds=[[0, 0], [20000, 20000]], clearance=0, turn_radius=500,
    )  # fmt: skip
    assert LineString(np.asarray(r.path)).distance(Point(10000, 10000).buffer(2000)) > 6000
    d = {
        "name": "zero", "sim": {"duration": 10.0},
        "swarm": {"count": 1, "spawn": {"center": [1000.0, 10000.0], "radius": 10.0}},
        "mission": {"start": [1000.0, 10000.0], "goal": [19000.0, 10000.0]},
        "planner": {"clearance": 500.0, "danger_clearance": 0.0},
        "obstacle": [{"kind": "radar", "center": [10000.0, 10000.0], "radius": 300.0,
                      "danger_radius": 2000.0}],
    }  # fmt: skip
    rp = plan(sw.Scenario.from_dict(d))
    area = Point(10000, 10000).buffer(2000, quad_segs=256)
    assert LineString(np.asarray(rp.path)).distance(area) > 0


def test_formation_slots_widen_the_swarm_the_planner_keeps_clear():
    """Third hostile review: with swarm.formation_slots the planner counted the swarm's
    half-width from its equilibrium (135 ft) and not from the slots (618 ft), and a UAV
    came within 202 ft of an obstacle against 600 ft of clearance. The half-width is the
    slots' farthest distance from their centre when that is wider (numpy's, here)."""
    slots = [[0, 0], [-300, 300], [-300, -300], [-600, 600], [-600, -600], [-900, 0]]
    sc = sw.Scenario.builtin("tracking").replace(
        **{"mission.waypoints": None, "swarm.potential": "lattice", "swarm.c1": None,
           "swarm.c3": None, "swarm.formation_slots": slots}
    )  # fmt: skip
    s = np.asarray(slots, dtype=float)
    want = float(np.linalg.norm(s - s.mean(axis=0), axis=1).max())
    assert swarm_half_width(sc) == pytest.approx(want) and want > 600
    assert plan(sc).meta["half_width"] == pytest.approx(want)
    # Flown: every UAV at every recorded frame keeps most of the clearance from every
    # obstacle, by shapely's distance (202 ft of 600 before).
    from shapely.geometry import MultiPoint

    res = sw.simulate(sc)
    discs = [Point(o["center"]).buffer(o["radius"], quad_segs=256) for o in sc["obstacle"]]
    pts = MultiPoint(res.positions.reshape(-1, 2))
    assert min(pts.distance(d) for d in discs) > 0.9 * sc["planner.clearance"]
