"""Issue 25, item 3, "how deep": a UAV inside an obstacle is measured by its signed
distance (minus the depth: the distance to the obstacle's boundary), in the collision
episodes, in Table 1, and in what prints them.

The oracles are not the code's: closed forms for circles and ellipses, shapely for
polygons and for the depth along recorded trajectories, and the geometry of a straight
flight or of an obstacle swept over a UAV at rest."""

import dataclasses
import math

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from shapely import affinity
from shapely.geometry import Point
from shapely.geometry import Polygon as SPolygon
from swarmsmc import plot
from swarmsmc.viewer.replay import _events

# A U: its notch x ∈ [2900, 3100], y ∈ [-100, 600] is cut from a 1000 × 1200 ft block.
U = [
    [2500.0, -600.0],
    [3500.0, -600.0],
    [3500.0, 600.0],
    [3100.0, 600.0],
    [3100.0, -100.0],
    [2900.0, -100.0],
    [2900.0, 600.0],
    [2500.0, 600.0],
]
# A five-pointed star, tips at 1000 ft and notches at 400 ft: concave at every notch.
STAR = [
    [r * math.cos(k * math.pi / 5), r * math.sin(k * math.pi / 5)]
    for k, r in enumerate([1000.0, 400.0] * 5)
]


def _shapely_signed(poly: SPolygon, pts: np.ndarray) -> np.ndarray:
    """Distance to the outline, negative on or inside (shapely)."""
    geoms = shapely.points(pts)
    d = shapely.distance(poly.exterior, geoms)
    return np.where(shapely.covers(poly, geoms), -d, d)


def _ellipse_poly(c, a, b, angle_deg, n=1 << 14) -> SPolygon:
    """The ellipse as a shapely polygon of `n` vertices (off by < 2e-5 ft here)."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    e = SPolygon(np.c_[a * np.cos(t), b * np.sin(t)])
    return affinity.translate(affinity.rotate(e, angle_deg, origin=(0, 0)), *c)


def test_signed_distance_of_polygons_is_shapelys_including_beside_internal_edges():
    """Polygons, convex and concave, against shapely's distance to the outline with the
    sign of `covers`, at random points and a hair beside every internal edge of the
    split into convex parts (where a part's own depth would be ~0)."""
    rng = np.random.default_rng(7)
    square = [[0.0, 0.0], [800.0, 0.0], [800.0, 500.0], [0.0, 500.0]]
    for verts in (U, STAR, square):
        p, sp = sw.Polygon(verts), SPolygon(verts)
        (x0, y0), (x1, y1) = p.aabb()
        pts = rng.uniform([x0 - 200, y0 - 200], [x1 + 200, y1 + 200], (400, 2))
        beside = []
        for part in p.parts:
            m = len(part)
            for i in range(m):
                a, b = part[i], part[(i + 1) % m]
                mid = 0.5 * (a + b)
                if sp.exterior.distance(Point(mid)) > 1.0:  # an internal edge
                    inward = part.mean(axis=0) - mid
                    beside.append(mid + 1e-6 * inward / np.hypot(*inward))
        if len(p.parts) > 1:
            assert beside
        pts = np.vstack([pts, *beside]) if beside else pts
        got, want = p.signed_distance(pts), _shapely_signed(sp, pts)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
        assert (got < 0).any() and (got > 0).any()
        outside = want > 0
        assert np.array_equal(got[outside], p.distance(pts)[outside])  # the same bits


def test_signed_distance_of_circles_and_ellipses_is_the_closed_form():
    """Circle: ‖p − c‖ − r. Ellipse (a = 900, b = 300, turned 25°): the co-vertex
    distance b − |y| on the minor axis (a² > 2b²), b·√(1 − x²/(a² − b²)) on the major
    axis within (a² − b²)/a of the centre and a − |x| beyond, and a dense polygon
    (shapely) elsewhere."""
    c = sw.Circle([100.0, -40.0], 250.0)
    pts = np.random.default_rng(1).uniform(-400, 600, (300, 2))
    want = np.hypot(*(pts - [100.0, -40.0]).T) - 250.0
    np.testing.assert_allclose(c.signed_distance(pts), want, rtol=0, atol=1e-9)

    a, b, th = 900.0, 300.0, math.radians(25.0)
    e = sw.Ellipse([500.0, 200.0], [a, b], th)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    world = lambda q: np.asarray(q, float) @ rot.T + [500.0, 200.0]  # noqa: E731
    ys = np.array([-280.0, -100.0, 0.0, 50.0, 299.0])
    np.testing.assert_allclose(
        e.signed_distance(world(np.c_[0 * ys, ys])), -(b - np.abs(ys)), atol=1e-9
    )
    xs = np.array([-700.0, -300.0, 10.0, 600.0, 780.0])  # |x| < (a² − b²)/a = 800
    np.testing.assert_allclose(
        e.signed_distance(world(np.c_[xs, 0 * xs])),
        -b * np.sqrt(1 - xs**2 / (a * a - b * b)),
        atol=1e-9,
    )
    # Beyond (a² − b²)/a the nearest point is the vertex itself: a − |x| deep.
    xs = np.array([-860.0, 820.0, 899.0])
    np.testing.assert_allclose(
        e.signed_distance(world(np.c_[xs, 0 * xs])), -(a - np.abs(xs)), atol=1e-9
    )
    pts = np.random.default_rng(2).uniform([-600, -700], [1600, 1100], (300, 2))
    ref = _shapely_signed(_ellipse_poly([500.0, 200.0], a, b, 25.0), pts)
    np.testing.assert_allclose(e.signed_distance(pts), ref, atol=1e-4)


def _straight(obstacles, duration=30.0):
    """One point-mass UAV from (0, 0) flown east at 200 ft/s under a zero commanded
    acceleration (no obstacle push), every step recorded."""
    d = {
        "sim": {"dt": 0.01, "duration": duration, "record_every": 1},
        "swarm": {"positions": [[0.0, 0.0]], "heading_deg": 0.0},
        "mission": {"start": [0.0, 0.0], "waypoints": [[1000.0, 0.0]], "goal": [9000.0, 0.0]},
        "obstacle": obstacles,
    }
    sim = sw.Simulator(sw.Scenario.from_dict(d))
    sim.command(0, [0.0, 0.0])
    return sim.run()


def _episodes(res, k):
    return [e for e in res.collisions if e.detail.get("obstacle") == k]


def test_a_uav_flown_along_a_diameter_goes_minus_the_radius_deep(tmp_path):
    """Straight through a circle of radius 500 ft along its diameter at 200 ft/s: the
    deepest point is the centre, to within a step's travel (2 ft), so the episode and
    Table 1 read −500 ft (they read 0.00 before). It enters at x = 2500 ft (t = 12.5 s)
    and leaves at x = 3500 ft (t = 17.5 s)."""
    r, v, dt = 500.0, 200.0, 0.01
    res = _straight([{"kind": "circle", "center": [3000.0, 0.0], "radius": r, "name": "T1"}])
    (ep,) = _episodes(res, 0)
    depth = ep.detail["distance"]
    assert -r <= depth <= -r + v * dt, depth
    assert res.minima.known_obstacle[0] == depth
    assert ep.t == pytest.approx(12.5, abs=2 * dt)
    assert ep.detail["until"] == pytest.approx(17.5, abs=2 * dt)
    text = res.summary()
    want = (
        f'UAV 0 was inside obstacle 0 ("T1") from t = {ep.t:.1f} s to '
        f"{ep.detail['until']:.1f} s, {-depth:.1f} ft deep at most"
    )
    assert want in text, text
    assert f"{depth:.2f} (inside)" in str(res.min_distances())
    # The file keeps the depth.
    back = sw.Result.load(res.save(tmp_path / "depth.npz"))
    assert back.collisions[0].detail["distance"] == depth and back == res


def test_a_second_obstacle_after_a_deep_one_is_met_on_its_first_step():
    """Regression (the Lipschitz skip): after 500 ft inside circle A, Table 1's known
    minimum is −500. Counting the skip to circle B from that minimum (d − min) would let
    the UAV fly 500 ft into B's range unqueried and open B's episode 2.5 s late. Both
    episodes begin and end at the first recorded step inside and outside, by brute
    force over every step; B is 300 ft deep along its diameter."""
    a = {"kind": "circle", "center": [3000.0, 0.0], "radius": 500.0}
    b = {"kind": "circle", "center": [5000.0, 0.0], "radius": 300.0}
    res = _straight([a, b])
    x = res.positions[:, 0]
    for k, o in enumerate((a, b)):
        inside = np.hypot(*(x - o["center"]).T) <= o["radius"]
        k0 = int(np.argmax(inside))
        k1 = k0 + int(np.argmin(inside[k0:]))
        assert inside[k0:k1].all() and not inside[k1:].any()
        (ep,) = _episodes(res, k)
        assert (ep.t, ep.detail["until"]) == (res.t[k0], res.t[k1]), k
        sd = np.hypot(*(x[k0:k1] - o["center"]).T) - o["radius"]
        assert ep.detail["distance"] == pytest.approx(sd.min(), abs=1e-9)
        assert -o["radius"] <= ep.detail["distance"] <= -o["radius"] + 2.0


def _crash(obstacle, count=6):
    """The CLI test's crash: six point-mass UAVs flown by the path through an obstacle
    with a negligible η, every step recorded."""
    d = {
        "sim": {"dt": 0.01, "duration": 30.0, "record_every": 1},
        "swarm": {"count": count, "spawn": {"center": [0.0, 0.0], "radius": 150.0}},
        "mission": {"start": [0.0, 0.0], "waypoints": [[2000.0, 0.0]], "goal": [5000.0, 0.0]},
        "obstacle": [{**obstacle, "eta": 1.0, "influence": 10.0}],
    }
    return sw.simulate(sw.Scenario.from_dict(d))


@pytest.mark.parametrize("shape", ["polygon", "ellipse"])
def test_each_episode_depth_is_shapelys_on_the_recorded_positions(shape):
    """Through a concave U (two episodes per UAV, in and out of the notch) and a turned
    ellipse: each episode's deepest signed distance is shapely's, over the UAV's
    positions from its first step inside to its last (every step recorded), and Table
    1's known minimum is the deepest of the UAV's episodes."""
    if shape == "polygon":
        res, poly, tol = _crash({"kind": "polygon", "vertices": U}), SPolygon(U), 1e-9
    else:
        o = {"kind": "ellipse", "center": [3000.0, 0.0], "semi_axes": [600.0, 300.0]}
        res = _crash({**o, "angle_deg": 30.0})
        poly, tol = _ellipse_poly([3000.0, 0.0], 600.0, 300.0, 30.0), 1e-4
    eps = _episodes(res, 0)
    assert len(eps) >= 6
    for ep in eps:
        i = ep.agent
        t1 = ep.detail["until"]
        during = (res.t >= ep.t) & (res.t < (math.inf if t1 is None else t1))
        sd = _shapely_signed(poly, res.positions[during, i])
        assert (sd <= tol).all()
        assert ep.detail["distance"] == pytest.approx(sd.min(), abs=tol)
    for i in range(res.positions.shape[1]):
        mine = [e.detail["distance"] for e in eps if e.agent == i]
        assert res.minima.known_obstacle[i] == min(mine)
        all_steps = _shapely_signed(poly, res.positions[:, i]).min()
        assert res.minima.known_obstacle[i] == pytest.approx(all_steps, abs=tol)
    if shape == "polygon":
        # The arms are 400 ft wide: no point is more than 200 ft inside.
        assert all(-200.0 <= e.detail["distance"] < -150.0 for e in eps)


@pytest.mark.parametrize("offset", [0.0, 120.0, -150.0])
def test_a_circle_swept_over_a_uav_at_rest(offset):
    """A circle of radius 200 ft moving east at 300 ft/s over a kinematic UAV at rest
    `offset` ft off its track: the deepest point is the chord's middle, 200 − |offset|
    ft deep, to within half a step's travel (1.5 ft) and the little the weak field moves
    the UAV; as a moving obstacle it is queried every step."""
    r, v, dt = 200.0, 300.0, 0.01
    d = {
        "sim": {"dt": dt, "duration": 8.0, "record_every": 1},
        "swarm": {"model": "kinematic", "positions": [[0.0, offset]]},
        "obstacle": [
            {
                "kind": "circle",
                "center": [-1000.0, 0.0],
                "radius": r,
                "velocity": [v, 0.0],
                "eta": 1.0e3,
            }
        ],
    }
    res = sw.simulate(sw.Scenario.from_dict(d))
    (ep,) = res.collisions
    x = res.positions[:, 0]
    drift = np.hypot(*(x - [0.0, offset]).T).max()
    want = -(r - abs(offset))
    assert abs(ep.detail["distance"] - want) <= v * dt / 2 + drift + 1e-9
    centre = np.c_[-1000.0 + v * res.t, 0 * res.t]
    brute = (np.hypot(*(x - centre).T) - r).min()
    assert ep.detail["distance"] == pytest.approx(brute, abs=1e-9)
    assert res.minima.known_obstacle[0] == ep.detail["distance"]


def test_what_prints_a_depth_says_inside():
    """Table 1 marks a negative minimum "(inside)" and explains it; the summary lists
    the first episodes and sums up the rest with the deepest of them; the viewer's
    event list says how deep, with the UAV numbered as in the events (from 0); a sweep
    summary and the compare plot flag the negative minima."""
    res = _crash({"kind": "circle", "center": [3000.0, 0.0], "radius": 500.0})
    table = str(res.min_distances())
    rows = table.splitlines()[2:8]
    assert all(ln.endswith("(inside)") or "(inside)" in ln for ln in rows)
    assert "minus the greatest depth" in table.splitlines()[-1]
    eps = res.collisions
    assert len(eps) == 6
    text = res.summary()
    for e in eps[:5]:
        assert f"UAV {e.agent} was inside obstacle 0 from t = {e.t:.1f} s" in text
    last = eps[5]
    assert "and 1 more episode(s) inside an obstacle (the deepest of those: " in text
    assert f"{-last.detail['distance']:.1f} ft, UAV {last.agent} in obstacle 0" in text
    ev, _ = _events(res)
    col = [x["text"] for x in ev if x["kind"] == "collision"]
    for e, line in zip(eps, col, strict=True):
        assert f"collision UAV {e.agent} with obstacle[0]" in line
        assert f"{-e.detail['distance']:.1f} ft deep at most" in line
    ax = plot.compare([res], metric="min_known_obstacle")
    assert any("inside" in t.get_text() for t in ax.texts)
    plot._plt().close(ax.figure)


def test_a_sweep_flags_negative_obstacle_minima(tmp_path):
    """The sweep's `min_known_obstacle` is the signed minimum, and its summary says what
    a negative one means."""
    toml = tmp_path / "crash.toml"
    toml.write_text(
        """
name = "crash"
[sim]
dt = 0.01
duration = 30.0
[swarm]
count = 3
spawn = { center = [0.0, 0.0], radius = 100.0 }
[mission]
start = [0.0, 0.0]
waypoints = [[2000.0, 0.0]]
goal = [5000.0, 0.0]
[[obstacle]]
kind = "circle"
center = [3000.0, 0.0]
radius = 500.0
eta = 1.0
influence = 10.0
""",
        encoding="utf-8",
    )
    table = sw.sweep(str(toml), seeds=2)
    for r in table.to_records():
        assert -500.0 <= r["min_known_obstacle"] < -100.0
    assert "a UAV went inside an obstacle" in table.format_summary()


def test_an_old_file_without_depths_still_reads():
    """A file saved before the depth was recorded has obstacle episodes without a
    `distance`: the summary says the depth was not recorded instead of failing."""
    res = _straight([{"kind": "circle", "center": [3000.0, 0.0], "radius": 500.0}])
    old = [
        dataclasses.replace(e, detail={k: v for k, v in e.detail.items() if k != "distance"})
        for e in res.events
    ]
    text = dataclasses.replace(res, events=old).summary()
    (ep,) = res.collisions
    when = f"from t = {ep.t:.1f} s to {ep.detail['until']:.1f} s"
    assert f"UAV 0 was inside obstacle 0 {when}, its depth was not recorded" in text


def test_an_episode_ends_when_its_obstacle_leaves():
    """Regression: a UAV inside an obstacle that left (its `disappear_at`, or
    `remove_obstacle`) stayed "inside" to the end of the run, and the summary said
    so. The episode now ends at the step the obstacle is gone, with the depth reached
    by then: the UAV enters at x = 2500 ft (t = 12.5 s) and at t = 14 s is 300 ft in."""
    o = {"kind": "circle", "center": [3000.0, 0.0], "radius": 500.0}
    res = _straight([{**o, "disappear_at": 14.0}])
    (ep,) = res.collisions
    assert ep.detail["until"] == pytest.approx(14.0, abs=0.011)
    assert ep.detail["distance"] == pytest.approx(-300.0, abs=3.0)
    assert "still inside" not in res.summary()

    d = {
        "sim": {"dt": 0.01, "duration": 30.0, "record_every": 1},
        "swarm": {"positions": [[0.0, 0.0]], "heading_deg": 0.0},
        "mission": {"start": [0.0, 0.0], "waypoints": [[1000.0, 0.0]], "goal": [9000.0, 0.0]},
        "obstacle": [{**o, "name": "T1"}],
    }
    sim = sw.Simulator(sw.Scenario.from_dict(d))
    sim.command(0, [0.0, 0.0])
    sim.advance(13.0)
    sim.remove_obstacle("T1")
    t_removed = sim.time
    (ep,) = sim.run().collisions
    assert ep.detail["until"] == pytest.approx(t_removed, abs=0.011)
    assert ep.detail["distance"] == pytest.approx(-100.0, abs=3.0)
