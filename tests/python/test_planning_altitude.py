"""3-D route planner (swarmsmc.planning.altitude): the altitude profile against a brute-force
max-plus convolution and its defining properties, tops and footprints against closed forms
and shapely, and plan3 over and around a ridge against shapely distances."""

import math

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from shapely import affinity
from shapely.geometry import LineString, Point, box
from shapely.geometry import Polygon as ShPolygon
from swarmsmc.planning import PlanningError, plan_route
from swarmsmc.planning.altitude import Plan3, altitude_profile, footprint, highest, plan3, top

BOUNDS = [[-5000.0, -30000.0], [65000.0, 30000.0]]
CLEAR = 500.0
TURN = 800.0
CLIMB = 10.0


# --- oracles ---------------------------------------------------------------------------


def brute_profile(s, req, z0, z1, k):
    """max(line, max_j req_j - k|s - s_j|), O(M²)."""
    line = z0 + (z1 - z0) * (s - s[0]) / (s[-1] - s[0])
    cone = (req[None, :] - k * np.abs(s[:, None] - s[None, :])).max(axis=1)
    return np.maximum(line, cone)


def random_instance(rng, m):
    s = np.cumsum(rng.uniform(1.0, 100.0, m))
    req = rng.uniform(0.0, 3000.0, m)
    req[rng.random(m) < 0.4] = -np.inf
    k = math.tan(math.radians(rng.uniform(2.0, 30.0)))
    env = brute_profile(s, req, -1e9, -1e9, k)  # the cones alone (a line far below)
    z0 = max(env[0], 0.0) + rng.uniform(0.0, 200.0)
    z1 = max(env[-1], 0.0) + rng.uniform(0.0, 200.0)
    z1 = float(np.clip(z1, z0 - 0.9 * k * (s[-1] - s[0]), z0 + 0.9 * k * (s[-1] - s[0])))
    if z1 < env[-1]:
        z0, z1 = z0 + (env[-1] - z1), env[-1]
    return s, req, z0, z1, k


def shapely_shape(fp):
    """An independent shapely geometry of a 2-D obstacle dict."""
    if fp["kind"] == "circle":
        return Point(fp["center"]).buffer(fp["radius"], quad_segs=512)
    if fp["kind"] == "polygon":
        return ShPolygon(fp["vertices"])
    a, b = fp["semi_axes"]
    g = affinity.scale(Point(0, 0).buffer(1.0, quad_segs=512), a, b, origin=(0, 0))
    g = affinity.rotate(g, fp.get("angle_deg", 0.0), origin=(0, 0))
    return affinity.translate(g, *fp["center"])


def cuboid_shapely(c, size, yaw):
    g = box(c[0] - size[0] / 2, c[1] - size[1] / 2, c[0] + size[0] / 2, c[1] + size[1] / 2)
    return affinity.rotate(g, yaw, origin=(c[0], c[1]))


def make_plan2d(bounds=BOUNDS, clearance=CLEAR, turn=TURN):
    """The runner's kind of plan2d: the existing 2-D planner on the footprints."""

    def plan2d(s, g, obs):
        hard, soft, names, soft_names = [], [], [], []
        for o in obs:
            k = o["kind"]
            if k in ("circle", "radar"):
                hard.append(sw.Circle(o["center"], o["radius"]))
            elif k == "polygon":
                hard.append(sw.Polygon(o["vertices"]))
            else:
                ang = math.radians(o.get("angle_deg", 0.0))
                hard.append(sw.Ellipse(o["center"], o["semi_axes"], ang))
            names.append(o["name"])
            if k == "radar":
                soft.append(sw.Circle(o["center"], o["danger_radius"]))
                soft_names.append(o["name"] + " danger area")
        r = plan_route(
            s,
            g,
            hard,
            soft,
            bounds=bounds,
            clearance=clearance,
            turn_radius=turn,
            names=names,
            soft_names=soft_names,
        )
        return r.waypoints, r.path

    return plan2d


def densify(path, n=8):
    """Points on the 3-D polyline, ``n`` per segment."""
    t = np.arange(n)[:, None, None] / n
    q = path[:-1][None] + t * (path[1:] - path[:-1])[None]
    return np.vstack([q.transpose(1, 0, 2).reshape(-1, 3), path[-1:]])


def ridge(x0, x1, y0, y1, ceiling, name="ridge"):
    v = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    shape = {"kind": "polygon", "vertices": v}
    return {"kind": "prism", "shape": shape, "floor": 0.0, "ceiling": ceiling, "name": name}


def run(obstacles, start=(0.0, 0.0, 1000.0), goal=(50000.0, 0.0, 1000.0), z_max=10000.0):
    return plan3(start, goal, obstacles, CLEAR, TURN, CLIMB, z_max, make_plan2d())


# --- altitude_profile ------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(12))
def test_profile_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    s, req, z0, z1, k = random_instance(rng, int(rng.integers(2, 400)))
    z = altitude_profile(s, req, z0, z1, k, 1e9)
    np.testing.assert_allclose(z, brute_profile(s, req, z0, z1, k), rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", range(12))
def test_profile_is_feasible_and_minimal(seed):
    rng = np.random.default_rng(100 + seed)
    s, req, z0, z1, k = random_instance(rng, int(rng.integers(2, 300)))
    z = altitude_profile(s, req, z0, z1, k, 1e9)
    line = z0 + (z1 - z0) * (s - s[0]) / (s[-1] - s[0])
    ds = np.diff(s)
    assert np.all(z >= req) and np.all(z >= line - 1e-9)
    assert np.all(np.abs(np.diff(z)) / ds <= k + 1e-9)
    assert abs(z[0] - z0) < 1e-9 and abs(z[-1] - z1) < 1e-9
    for i in range(len(z)):  # lowering any sample by 1 ft breaks a constraint
        w = z.copy()
        w[i] -= 1.0
        slope_ok = np.all(np.abs(np.diff(w)) <= k * ds + 1e-9)
        assert not (w[i] >= req[i] and w[i] >= line[i] - 1e-9 and slope_ok), i


def test_profile_errors_name_the_place_and_altitudes():
    s = np.linspace(0.0, 10000.0, 101)
    k = math.tan(math.radians(10.0))
    with pytest.raises(PlanningError, match=r"climb of 11\.31° beyond the limit 10\.00°"):
        altitude_profile(s, np.full(101, -np.inf), 0.0, 2000.0, k, 1e9)
    req = np.full(101, -np.inf)
    req[5] = 3000.0  # at s = 500 ft: 88 ft of climb there from 0 ft
    with pytest.raises(PlanningError, match=r"3000 ft at s = 500 ft cannot start in time"):
        altitude_profile(s, req, 0.0, 0.0, k, 1e9)
    req = np.full(101, -np.inf)
    req[95] = 3000.0
    with pytest.raises(PlanningError, match=r"descent from 3000 ft at s = 9500 ft cannot end"):
        altitude_profile(s, req, 3000.0, 2000.0, k, 1e9)
    req = np.full(101, -np.inf)
    req[50] = 1500.0
    with pytest.raises(PlanningError, match=r"needs 1500 ft at s = 5000 ft, above z_max 1200"):
        altitude_profile(s, req, 1000.0, 1000.0, k, 1200.0)
    z = altitude_profile(s, req, 1000.0, 1000.0, k, 1500.0)  # at the ceiling: allowed
    assert z.max() == pytest.approx(1500.0, abs=1e-9)


# --- top and footprint -----------------------------------------------------------------


def test_sphere_and_radar_tops_are_the_analytic_caps():
    rng = np.random.default_rng(7)
    c, r = np.array([1000.0, -2000.0, 3000.0]), 800.0
    p = c[:2] + rng.uniform(-1200.0, 1200.0, (4000, 2))
    d = np.hypot(*(p - c[:2]).T)
    cap = np.where(d <= r, c[2] + np.sqrt(np.clip(r * r - d * d, 0, None)), -np.inf)
    got = top({"kind": "sphere", "center": c.tolist(), "radius": r}, p)
    np.testing.assert_allclose(got, cap, rtol=0, atol=1e-9)
    rad = {"kind": "radar", "center": c.tolist(), "radius": 300.0, "danger_radius": r}
    np.testing.assert_allclose(top(rad, p), cap, rtol=0, atol=1e-9)
    assert highest(rad) == c[2] + r
    assert top({"kind": "sphere", "center": c.tolist(), "radius": r}, c[:2]) == c[2] + r


def test_sphere_top_within_is_the_highest_point_over_the_disc():
    """Against a brute-force maximum of the cap over a polar grid of the disc."""
    rng = np.random.default_rng(8)
    ob = {"kind": "sphere", "center": [0.0, 0.0, 500.0], "radius": 1000.0}
    w = 300.0
    rho, phi = np.meshgrid(np.linspace(0, w, 121), np.linspace(0, 2 * np.pi, 721))
    disc = np.column_stack([(rho * np.cos(phi)).ravel(), (rho * np.sin(phi)).ravel()])
    for p in rng.uniform(-1400.0, 1400.0, (60, 2)):
        q = p + disc
        d = np.hypot(*q.T)
        cap = np.where(d <= 1000.0, 500.0 + np.sqrt(np.clip(1e6 - d * d, 0, None)), -np.inf)
        want = cap.max()
        got = top(ob, p, within=w)
        if np.isfinite(want):
            assert want - 1e-6 <= got <= want + 2.0  # the grid is 2.5 ft coarse
        else:
            assert got == -np.inf or np.hypot(*p) - w <= 1000.0 + 2.5


@pytest.mark.parametrize("within", [0.0, 250.0])
def test_flat_tops_agree_with_shapely(within):
    rng = np.random.default_rng(9)
    tri = {"kind": "polygon", "vertices": [[0, 0], [900, 100], [200, 800]]}
    ell = {"kind": "ellipse", "center": [100.0, 50.0], "semi_axes": [900.0, 300.0]}
    ell["angle_deg"] = 35.0
    obs = [
        (ridge(-500.0, 700.0, -900.0, 300.0, 2200.0), 2200.0),
        ({"kind": "prism", "shape": tri, "floor": 100.0, "ceiling": 1500.0}, 1500.0),
        ({"kind": "prism", "shape": ell, "floor": 0.0, "ceiling": 900.0}, 900.0),
        ({"kind": "cylinder", "center": [200, -100], "radius": 600.0, "ceiling": 1800.0}, 1800.0),
        (
            {"kind": "cuboid", "center": [50, 80, 400], "size": [1400, 500, 600], "angle_deg": 25},
            700,
        ),
    ]
    p = rng.uniform(-1500.0, 1500.0, (5000, 2))
    for ob, ceiling in obs:
        if ob["kind"] == "cuboid":
            g = cuboid_shapely(ob["center"], ob["size"], ob["angle_deg"])
        else:
            g = shapely_shape(footprint(ob))
        d = shapely.distance(g, shapely.points(p))
        clear = np.abs(d - within) > 1e-2  # the 512-segment circles are 1e-3 ft off
        want = np.where(d <= within, ceiling, -np.inf)
        got = top(ob, p, within=within)
        np.testing.assert_array_equal(got[clear], want[clear])
        assert highest(ob) == ceiling


def test_footprints_agree_with_shapely():
    rng = np.random.default_rng(10)
    p = rng.uniform(-2000.0, 2000.0, (3000, 2))
    cub = {
        "kind": "cuboid",
        "center": [100.0, -50.0, 10.0],
        "size": [1800, 600, 50],
        "angle_deg": 40,
    }
    fp = footprint(cub)
    assert fp["kind"] == "polygon"
    mine, ref = ShPolygon(fp["vertices"]), cuboid_shapely(cub["center"], cub["size"], 40)
    assert mine.exterior.is_ccw
    assert mine.area == pytest.approx(1800 * 600, rel=1e-12)
    assert mine.symmetric_difference(ref).area < 1e-6
    inside = sw.Polygon(fp["vertices"]).contains(p)
    assert np.array_equal(inside, shapely.contains(ref, shapely.points(p)))

    sph = footprint({"kind": "sphere", "center": [1.0, 2.0, 3.0], "radius": 700.0})
    cyl = footprint({"kind": "cylinder", "center": [1.0, 2.0], "radius": 700.0, "ceiling": 9})
    for fp in (sph, cyl):
        assert fp == {"kind": "circle", "center": [1.0, 2.0], "radius": 700.0}
        assert shapely_shape(fp).area == pytest.approx(math.pi * 700.0**2, rel=1e-5)
    rad = {"kind": "radar", "center": [5.0, 6.0, 7.0], "radius": 100.0, "danger_radius": 900.0}
    assert footprint(rad) == {
        "kind": "radar",
        "center": [5.0, 6.0],
        "radius": 100.0,
        "danger_radius": 900.0,
    }
    shape = {"kind": "ellipse", "center": [0.0, 0.0], "semi_axes": [900.0, 300.0]}
    assert footprint({"kind": "prism", "shape": shape, "floor": 0, "ceiling": 1}) == shape
    with pytest.raises(PlanningError, match="unknown kind 'torus'"):
        footprint({"kind": "torus"})


# --- plan3 -----------------------------------------------------------------------------


def check_over(p: Plan3, geom, ceiling, clearance=CLEAR):
    """Every point of the 3-D polyline within ``clearance`` horizontally of ``geom`` is
    ``clearance`` above ``ceiling``; returns the smallest such height, and the climb rate
    from the path's own coordinates."""
    q = densify(p.path)
    d = shapely.distance(geom, shapely.points(q[:, :2]))
    near = d <= clearance
    assert near.any()
    height = float((q[near, 2] - ceiling).min())
    rate = np.abs(np.diff(p.path[:, 2])) / np.hypot(*np.diff(p.path[:, :2], axis=0).T)
    return height, float(rate.max())


def test_plan3_climbs_over_a_ridge():
    wall = ridge(24000.0, 26000.0, -8000.0, 8000.0, 3000.0)
    p = run([wall])
    assert p.overflown == [0] and p.around == []
    height, rate = check_over(p, shapely_shape(wall["shape"]), 3000.0)
    print(
        f"ridge over: kept {height:.6f} ft (min_clearance {p.min_clearance:.6f}), rate {rate:.6f}"
    )
    assert height >= CLEAR - 1e-6
    assert p.min_clearance >= CLEAR - 1e-6
    assert p.min_clearance == pytest.approx(CLEAR, abs=1e-6)  # minimal: no higher than needed
    assert rate <= math.tan(math.radians(CLIMB)) + 1e-9
    assert p.z.max() == pytest.approx(3500.0, abs=1e-6)
    np.testing.assert_allclose(p.path[[0, -1]], [[0, 0, 1000], [50000, 0, 1000]], atol=1e-6)
    assert np.hypot(*np.diff(p.path[:, :2], axis=0).T).max() <= CLEAR / 4 + 1e-9
    assert np.array_equal(p.z, p.path[:, 2]) and p.s[0] == 0.0


def test_plan3_goes_around_when_the_ceiling_is_too_low():
    wall = ridge(24000.0, 26000.0, -8000.0, 8000.0, 3000.0)
    at_rule = run([wall], z_max=3000.0 + 2 * CLEAR)  # the rule's boundary: still over
    assert at_rule.overflown == [0]
    p = run([wall], z_max=3000.0 + 2 * CLEAR - 1.0)
    assert p.overflown == [] and p.around == [0]
    d = LineString(p.path[:, :2]).distance(shapely_shape(wall["shape"]))
    print(f"ridge around: 2-D distance {d:.3f} ft")
    assert d >= CLEAR - 1e-6
    assert p.min_clearance == math.inf
    np.testing.assert_allclose(p.z, 1000.0, atol=1e-9)  # nothing to climb over


def test_plan3_wall_too_high_and_too_wide_is_shut():
    wall = ridge(24000.0, 26000.0, -60000.0, 60000.0, 20000.0, name="the Wall")
    with pytest.raises(PlanningError, match=r"separated.*too high to overfly.*the Wall"):
        run([wall])


def test_plan3_climb_cannot_start_or_end_in_time():
    with pytest.raises(PlanningError, match=r"^near ridge: .*cannot start in time"):
        run([ridge(1500.0, 3000.0, -8000.0, 8000.0, 3000.0, name="near ridge")])
    with pytest.raises(PlanningError, match=r"^far ridge: .*cannot end in time"):
        run([ridge(47000.0, 48500.0, -8000.0, 8000.0, 3000.0, name="far ridge")])


def test_plan3_over_a_sphere_and_a_radar_keeps_the_3d_distance():
    sph = {"kind": "sphere", "center": [15000.0, 300.0, 1500.0], "radius": 1200.0}
    rad = {"kind": "radar", "center": [32000.0, -400.0, 0.0], "radius": 500.0}
    rad["danger_radius"] = 2500.0
    p = run([sph, rad])
    assert p.overflown == [0, 1]
    q = densify(p.path)
    for c, r in ((sph["center"], 1200.0), (rad["center"], 2500.0)):
        d = float((np.linalg.norm(q - np.asarray(c), axis=1) - r).min())
        print(f"3-D distance to the sphere of radius {r:g}: {d:.3f} ft")
        assert d >= CLEAR - 1e-6
    assert p.min_clearance >= CLEAR - 1e-6
    assert np.abs(np.diff(p.z) / np.diff(p.s)).max() <= math.tan(math.radians(CLIMB)) + 1e-9


def test_plan3_routes_around_a_radar_too_high_and_skips_popups():
    rad = {"kind": "radar", "center": [25000.0, 500.0, 6000.0], "radius": 800.0}
    rad["danger_radius"] = 3000.0  # its top, 9000 ft, is too high under 9500 ft
    pop = ridge(10000.0, 12000.0, -8000.0, 8000.0, 5000.0)
    pop["appear_at"] = 30.0
    p = run([pop, rad], z_max=9500.0)
    assert p.around == [1] and p.overflown == []
    d = LineString(p.path[:, :2]).distance(Point(25000.0, 500.0))
    assert d - 3000.0 >= CLEAR - 1e-6
    np.testing.assert_allclose(p.z, 1000.0, atol=1e-9)


def test_plan3_bad_input():
    with pytest.raises(PlanningError, match=r"start: altitude 12000 ft is above z_max"):
        run([], start=(0.0, 0.0, 12000.0))
    with pytest.raises(PlanningError, match="start: must be 3 finite numbers"):
        run([], start=(0.0, 0.0))
    with pytest.raises(PlanningError, match="max_climb_deg: must be < 90"):
        plan3((0, 0, 0), (1e4, 0, 0), [], CLEAR, TURN, 90.0, 1e4, make_plan2d())
    with pytest.raises(PlanningError, match=r"obstacles\[0\]: must be a dict with a 'kind'"):
        run([{"center": [0, 0]}])


def test_plan3_samples_a_long_leg_finely_enough():
    """A plan2d that returns one straight leg: plan3's own samples (at most clearance/4
    apart, off the ridge's grid) must keep the clearance between them too."""

    def straight(s, g, obs):
        assert obs == []
        return np.array([s, g]), np.array([s, g])

    wall = ridge(24000.0, 26000.0, -8000.0, 8000.0, 3000.0)
    start, goal = (37.0, 11.0, 1000.0), (50000.0, -13.0, 1000.0)
    p = plan3(start, goal, [wall], CLEAR, TURN, CLIMB, 10000.0, straight)
    assert np.hypot(*np.diff(p.path[:, :2], axis=0).T).max() <= CLEAR / 4 + 1e-9
    height, rate = check_over(p, shapely_shape(wall["shape"]), 3000.0)
    print(f"straight leg: kept {height:.6f} ft, rate {rate:.6f}, M = {len(p.s)}")
    assert height >= CLEAR - 1e-6
    assert rate <= math.tan(math.radians(CLIMB)) + 1e-9
