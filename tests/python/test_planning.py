"""Reference-path planner (swarmsmc.planning.plan_route): clearance kept exactly, narrow
passages reported, A* against Dijkstra, bad input."""

import math

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree
from shapely import affinity
from shapely.geometry import Point
from shapely.geometry import Polygon as ShPolygon
from swarmsmc.planning import PlanningError, Route, plan_route, route_graph

BOUNDS = [[0.0, 0.0], [100000.0, 100000.0]]
CLEAR = 600.0
TURN = 800.0
KW = dict(bounds=BOUNDS, clearance=CLEAR, turn_radius=TURN)


def tactical():
    """A 100 000 ft field of the Fig. 8 kind: radars (critical + danger), no-fly zones."""
    radars = [
        ((30000, 40000), 1500, 6000),
        ((60000, 60000), 1200, 5000),
        ((75000, 30000), 1000, 4500),
    ]
    hard = [sw.Circle(c, r) for c, r, _ in radars]
    soft = [sw.Circle(c, d) for c, _, d in radars]
    hard += [
        sw.Polygon([[50000, 10000], [60000, 12000], [58000, 25000]]),
        sw.Polygon([[20000, 60000], [35000, 62000], [33000, 80000], [25000, 70000]]),  # concave
        sw.Ellipse((70000, 70000), (3000, 1000), math.radians(30)),
        sw.Ellipse((15000, 25000), (4000, 1500), -0.3),
        sw.Circle((45000, 45000), 2000),
        sw.Circle((85000, 85000), 1500),
        sw.Polygon([[80000, 50000], [92000, 52000], [90000, 60000]]),
    ]
    return hard, soft


def to_shapely(shape):
    """An independent shapely geometry for a swarmsmc shape."""
    if isinstance(shape, sw.Circle):
        return Point(shape.center).buffer(shape.radius, quad_segs=256)
    if isinstance(shape, sw.Polygon):
        return ShPolygon(np.asarray(shape.vertices))
    a, b = shape.semi_axes
    g = affinity.scale(Point(0, 0).buffer(1.0, quad_segs=256), a, b, origin=(0, 0))
    g = affinity.rotate(g, shape.angle, origin=(0, 0), use_radians=True)
    return affinity.translate(g, *shape.center)


def shapely_min_distance(shapes, pts, reach=2 * CLEAR):
    """Smallest distance (up to ``reach``) of the points to the shapes, measured by shapely."""
    best = reach
    for s in shapes:
        geom = to_shapely(s)
        x0, y0, x1, y1 = geom.bounds
        near = pts[
            (pts[:, 0] > x0 - reach)
            & (pts[:, 0] < x1 + reach)
            & (pts[:, 1] > y0 - reach)
            & (pts[:, 1] < y1 + reach)
        ]
        if len(near):
            best = min(best, float(shapely.distance(geom, shapely.points(near)).min()))
    return best


def polyline_length(w):
    return float(np.hypot(*np.diff(w, axis=0).T).sum())


def random_field(seed, n=12):
    rng = np.random.default_rng(seed)
    hard, soft = [], []
    for _ in range(n):
        c = rng.uniform(8000, 92000, 2)
        kind = rng.integers(0, 3)
        if kind == 0:
            hard.append(sw.Circle(c, rng.uniform(100, 3000)))
        elif kind == 1:
            hard.append(
                sw.Ellipse(c, (rng.uniform(500, 5000), rng.uniform(200, 2000)), rng.uniform(0, 3))
            )
        else:
            r = rng.uniform(300, 2000)
            hard.append(sw.Circle(c, r))
            soft.append(sw.Circle(c, r * rng.uniform(2.0, 3.5)))
    return hard, soft


def clear_endpoints(hard, soft, rng):
    """Start and goal at least 2 clearances away from every shape."""
    out = []
    while len(out) < 2:
        p = rng.uniform(1000, 99000, 2)
        if all(s.distance(p[None])[0] > 2 * CLEAR for s in hard + soft):
            out.append(p)
    return out


def brute_min(shapes, path, reach=math.inf):
    """Smallest distance (capped at ``reach``) of the rounded path sampled every 1 ft:
    exact for circles (hypot - r), shapely for polygons and ellipses."""
    out = []
    tree = cKDTree(path)
    for sh in shapes:
        if isinstance(sh, sw.Circle):  # the nearest sample to the centre
            out.append(min(float(tree.query(sh.center)[0]) - sh.radius, reach))
            continue
        (x0, y0), (x1, y1) = sh.aabb()
        near = path[
            (path[:, 0] > x0 - reach)
            & (path[:, 0] < x1 + reach)
            & (path[:, 1] > y0 - reach)
            & (path[:, 1] < y1 + reach)
        ]
        if not len(near):
            out.append(reach)
        elif isinstance(sh, sw.Circle):
            d = np.hypot(*(near - np.asarray(sh.center)).T) - sh.radius
            out.append(min(float(d.min()), reach))
        else:
            d = shapely.distance(to_shapely(sh), shapely.points(near))
            out.append(min(float(d.min()), reach))
    return np.array(out)


@pytest.mark.parametrize("case", ["tactical", 1, 2, 3, 4, 5])
def test_rounded_path_keeps_the_full_clearance_exactly(case):
    """Every point of the rounded path (1 ft samples) keeps the full clearance, not 0.9 of
    it, from every hard shape and every avoided danger area; the certified distances in
    the metadata are lower bounds within 1 ft of brute force."""
    if case == "tactical":
        hard, soft = tactical()
        s, g = (2000.0, 2000.0), (95000.0, 95000.0)
    else:
        hard, soft = random_field(case)
        s, g = clear_endpoints(hard, soft, np.random.default_rng(100 + case))
    route = plan_route(s, g, hard, soft, **KW)
    assert route.passages == () and route.meta["warnings"] == []
    dense = sw.round_path(route.waypoints, TURN, 1.0)
    keep = hard + (soft if route.avoided_soft else [])
    reach = 3 * CLEAR
    got = brute_min(keep, dense, reach)
    assert got.min() >= CLEAR - 1e-6
    cert = np.minimum(np.array(list(route.meta["distances"].values()))[: len(keep)], reach)
    assert np.all(cert <= got + 1e-6) and np.all(cert >= got - 1.0)
    np.testing.assert_allclose(route.path[0], s)
    np.testing.assert_allclose(route.path[-1], g)
    np.testing.assert_array_equal(route.path, sw.round_path(route.waypoints, TURN, 50.0))


def test_astar_cost_equals_dijkstra_and_shortcuts_never_lengthen():
    """A* finds the graph's shortest path (scipy dijkstra), and the final polyline is no longer."""
    hard, soft = tactical()
    route = plan_route((2000, 98000), (98000, 2000), hard, soft, **KW)
    e, c, n = route.graph_edges, route.graph_costs, len(route.graph_nodes)
    assert e.shape == (len(c), 2) and e.dtype.kind == "i"
    assert len({tuple(sorted(x)) for x in e.tolist()}) == len(e), "duplicate edges"
    m = csr_matrix((np.r_[c, c], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n))
    best = dijkstra(m, directed=False, indices=0)[1]
    assert route.graph_cost == pytest.approx(best, rel=1e-9)
    assert dijkstra(route_graph(route), directed=False, indices=0)[1] == pytest.approx(
        best, rel=1e-9
    )
    lookup = {tuple(sorted(x)): w for x, w in zip(e.tolist(), c, strict=True)}
    p = route.graph_path.tolist()
    assert p[0] == 0 and p[-1] == 1
    assert sum(lookup[tuple(sorted(x))] for x in zip(p[:-1], p[1:], strict=True)) == pytest.approx(
        best
    )
    assert route.avoided_soft  # so costs are lengths
    np.testing.assert_allclose(
        c, np.hypot(*(route.graph_nodes[e[:, 1]] - route.graph_nodes[e[:, 0]]).T)
    )
    assert polyline_length(route.waypoints) <= best + 1e-6
    assert route.length <= polyline_length(route.waypoints) + 1e-6


def test_graph_edges_cost_their_length_only_when_they_keep_the_clearance():
    """No kept roadmap edge touches a hard shape; an edge costs its length exactly when
    it keeps the clearance (41 samples per edge, exact point distances), else more."""
    hard, soft = tactical()
    route = plan_route((2000, 2000), (95000, 95000), hard, soft, **dict(KW, clearance=6000.0))
    nodes, e, c = route.graph_nodes, route.graph_edges, route.graph_costs
    t = np.linspace(0.0, 1.0, 41)[:, None, None]
    pts = nodes[e[:, 0]][None] * (1 - t) + nodes[e[:, 1]][None] * t  # (41, E, 2)
    lo, hi = np.asarray(BOUNDS)
    assert np.all((nodes >= lo) & (nodes <= hi))
    flat = pts.reshape(-1, 2)
    dh = np.min([x.distance(flat) for x in hard], axis=0).reshape(41, -1).min(axis=0)
    ds = np.min([x.distance(flat) for x in soft], axis=0).reshape(41, -1).min(axis=0)
    assert dh.min() > 0.0
    length = np.hypot(*(nodes[e[:, 1]] - nodes[e[:, 0]]).T)
    far = (dh >= 6000.0 + 1.0) & (ds >= 6000.0 + 1.0)
    near = (dh < 6000.0 - 1.0) | (ds < 6000.0 - 1.0)
    assert far.any() and near.any()
    np.testing.assert_allclose(c[far], length[far], rtol=1e-12)
    assert np.all(c[near] >= 10.9 * length[near])


def test_straight_line_without_obstacles():
    """With nothing in the way the route is the straight segment start-goal."""
    route = plan_route((1000.0, 2000.0), (90000.0, 70000.0), [], **KW)
    np.testing.assert_array_equal(route.waypoints, [[1000.0, 2000.0], [90000.0, 70000.0]])
    assert route.length == pytest.approx(math.hypot(89000.0, 68000.0), rel=1e-9)
    assert route.danger_length == 0.0
    far = [sw.Circle((90000.0, 10000.0), 3000.0)]
    route = plan_route((1000.0, 2000.0), (90000.0, 70000.0), far, far, **KW)
    np.testing.assert_array_equal(route.waypoints, [[1000.0, 2000.0], [90000.0, 70000.0]])


def test_wall_with_gap_route_goes_through_the_gap():
    """A wall of circles with one gap: the route crosses the wall inside the gap."""
    wall = [
        sw.Circle((50000.0, y), 1500.0)
        for y in np.arange(0.0, 100001.0, 2500.0)
        if not 55000 <= y <= 60000
    ]
    route = plan_route((10000.0, 20000.0), (90000.0, 30000.0), wall, **KW)
    for curve in (route.waypoints, route.path):
        x = curve[:, 0]
        k = int(np.flatnonzero((x[:-1] < 50000) & (x[1:] >= 50000))[0])
        y = np.interp(50000.0, x[k : k + 2], curve[k : k + 2, 1])
        assert 52500 + 1500 + CLEAR <= y <= 62500 - 1500 - CLEAR
    assert brute_min(wall, sw.round_path(route.waypoints, TURN, 1.0)).min() >= CLEAR - 1e-6


def test_start_inside_obstacle_raises():
    """A start inside a hard obstacle is a PlanningError (a ValueError) naming it."""
    hard = [sw.Circle((50000.0, 50000.0), 3000.0), sw.Circle((10000.0, 10000.0), 2000.0)]
    with pytest.raises(
        PlanningError, match=r"mission\.start: \(10500, 10000\) is inside radar B"
    ) as ei:
        plan_route((10500.0, 10000.0), (90000.0, 90000.0), hard, names=["radar A", "radar B"], **KW)
    assert isinstance(ei.value, ValueError) and isinstance(ei.value, sw.ScenarioError)


def test_goal_inside_obstacle_raises():
    """A goal inside a hard obstacle is a PlanningError naming obstacle[i] by default."""
    hard = [
        sw.Circle((50000.0, 50000.0), 3000.0),
        sw.Polygon([[80000, 80000], [95000, 80000], [90000, 95000]]),
    ]
    with pytest.raises(
        PlanningError, match=r"mission\.goal: \(90000, 85000\) is inside obstacle\[1\]"
    ):
        plan_route((1000.0, 1000.0), (90000.0, 85000.0), hard, **KW)


def test_walled_in_goal_raises():
    """A goal inside a ring of overlapping circles cannot be reached: PlanningError."""
    ang = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = [
        sw.Circle((70000 + 8000 * math.cos(a), 70000 + 8000 * math.sin(a)), 1500.0) for a in ang
    ]
    assert ring[0].distance(np.array([ring[1].center]))[0] < 1500.0  # they overlap
    with pytest.raises(PlanningError, match="no route") as ei:
        plan_route((5000.0, 5000.0), (70000.0, 70000.0), ring, **KW)
    assert isinstance(ei.value, ValueError)


def test_start_outside_bounds_and_bad_parameters_raise():
    """Start/goal outside the bounds and bad parameters are PlanningErrors."""
    with pytest.raises(PlanningError, match=r"mission\.start: \(-5, 10\) is outside world\.bounds"):
        plan_route((-5.0, 10.0), (5000.0, 5000.0), [], **KW)
    with pytest.raises(PlanningError, match=r"mission\.goal"):
        plan_route((5.0, 10.0), (5000.0, 1e6), [], **KW)
    with pytest.raises(PlanningError, match="clearance"):
        plan_route(
            (5.0, 10.0), (5000.0, 5000.0), [], bounds=BOUNDS, clearance=-1.0, turn_radius=TURN
        )
    with pytest.raises(PlanningError, match="bounds"):
        plan_route(
            (5.0, 10.0),
            (5000.0, 5000.0),
            [],
            bounds=[[0, 0], [0, 1]],
            clearance=CLEAR,
            turn_radius=TURN,
        )
    with pytest.raises(PlanningError, match="start"):
        plan_route((math.nan, 10.0), (5000.0, 5000.0), [], **KW)


def test_soft_blockade_is_crossed_only_when_it_must_be():
    """A danger area blocking the only corridor is crossed; in the open it is avoided."""
    walls = [
        sw.Polygon([[30000, 0], [70000, 0], [70000, 45000], [30000, 45000]]),
        sw.Polygon([[30000, 55000], [70000, 55000], [70000, 100000], [30000, 100000]]),
    ]
    danger = [sw.Circle((50000.0, 50000.0), 8000.0)]
    s, g = (10000.0, 50000.0), (90000.0, 50000.0)
    route = plan_route(s, g, walls, danger, **KW)
    assert not route.avoided_soft
    assert 15000.0 < route.danger_length < 17000.0  # about the 16 000 ft diameter
    inside = danger[0].distance(route.path) == 0.0
    assert inside.any()
    assert brute_min(walls, sw.round_path(route.waypoints, TURN, 1.0)).min() >= CLEAR - 1e-6
    assert [p["danger"] for p in route.passages] == [True]
    assert "danger area[0]" in route.meta["warnings"][0]
    # Without the walls there is a detour, and the route keeps clear of the area.
    route = plan_route(s, g, [], danger, **KW)
    assert route.avoided_soft and route.danger_length == 0.0
    assert brute_min(danger, sw.round_path(route.waypoints, TURN, 1.0)).min() >= CLEAR - 1e-6
    assert route.length < 1.3 * 80000.0


def test_start_close_to_an_obstacle_is_allowed():
    """A start within the clearance of (but outside) an obstacle can still leave it: the
    path never comes closer than the start, and keeps the full clearance 2 ft on."""
    hard = [sw.Circle((10000.0, 10000.0), 2000.0)]
    s = (10000.0, 12300.0)  # 300 ft from the circle, less than the 600 ft clearance
    route = plan_route(s, (90000.0, 90000.0), hard, **KW)
    np.testing.assert_allclose(route.path[0], s)
    dense = sw.round_path(route.waypoints, TURN, 1.0)
    d = np.hypot(*(dense - 10000.0).T) - 2000.0
    assert d.min() >= 300.0 - 1e-6
    assert "next to mission.start" in route.meta["warnings"][0]


@pytest.mark.parametrize("gap", [0.5, 1e-3])
def test_start_a_hair_from_an_obstacle_never_enters_it(gap):
    """Issue 19 item 4: a start 0.5 ft (or less) from an obstacle used to give a rounded
    path 11 ft inside it. Now no 0.1 ft sample of the rounded path is inside."""
    c = sw.Circle((50000.0, 50000.0), 3000.0)
    for goal in ((90000.0, 90000.0), (50000.0, 10000.0), (46000.0, 56000.0)):
        route = plan_route((50000.0, 53000.0 + gap), goal, [c], **KW)
        dense = sw.round_path(route.waypoints, TURN, 0.1)
        d = np.hypot(*(dense - 50000.0).T) - 3000.0
        assert d.min() >= gap * (1 - 1e-6) - 1e-9, goal


@pytest.mark.parametrize("clearance", [1e7, 1e12])
def test_huge_clearance_never_goes_through_the_obstacle(clearance):
    """Issue 19 item 4: clearance >= 1e7 gave a straight line through a circle's centre.
    Now the route goes round it (keeping what it can, with a warning) or raises."""
    c = sw.Circle((50000.0, 50000.0), 3000.0)
    kw = dict(KW, clearance=clearance)
    route = plan_route((10000.0, 10000.0), (90000.0, 90000.0), [c], **kw)
    dense = sw.round_path(route.waypoints, TURN, 1.0)
    assert (np.hypot(*(dense - 50000.0).T) - 3000.0).min() > 1000.0
    assert route.meta["warnings"] and route.passages[0]["kept"] > 1000.0


def test_narrow_passage_is_taken_with_a_warning_and_the_clearance_it_keeps():
    """A 250 ft gap in a wall (the tactical N1 kind): the route takes it, names both
    walls, and the kept clearance in the metadata is what brute force measures."""
    walls = [
        sw.Polygon([[0, 30000], [37875, 30000], [37875, 32000], [0, 32000]]),
        sw.Polygon([[38125, 30000], [100000, 30000], [100000, 32000], [38125, 32000]]),
    ]
    route = plan_route(
        (10000.0, 5000.0),
        (60000.0, 60000.0),
        walls,
        names=["W", "E"],
        half_width=50.0,
        **dict(KW, clearance=100.0),
    )
    dense = sw.round_path(route.waypoints, TURN, 1.0)
    got = brute_min(walls, dense)
    assert 124.0 < got.min() <= 125.0 + 1e-6  # the middle of the gap
    [p] = route.passages
    assert p["names"] == ["W", "E"] and not p["danger"]
    assert abs(p["at"][0] - 38000.0) < 1.0 and 30000.0 <= p["at"][1] <= 32000.0  # in the gap
    assert p["kept"] == pytest.approx(got.min() - 50.0, abs=0.5)
    assert route.meta["clearance"] == pytest.approx(got.min() - 50.0, abs=0.5)
    assert (
        "W and E" in route.meta["warnings"][0] and "instead of 100 ft" in route.meta["warnings"][0]
    )


def test_danger_clearance_apart_from_the_hard_one_counted_from_the_swarm_edge():
    """A narrow hard gap does not make the route hug the danger areas: they keep
    danger_clearance + half_width exactly while the gap keeps what it can."""
    walls = [
        sw.Polygon([[0, 30000], [37875, 30000], [37875, 32000], [0, 32000]]),
        sw.Polygon([[38125, 30000], [100000, 30000], [100000, 32000], [38125, 32000]]),
    ]
    danger = [sw.Circle((30000.0, 45000.0), 6000.0), sw.Circle((47000.0, 20000.0), 5000.0)]
    hard = walls + [sw.Circle(d.center, 1500.0) for d in danger]
    route = plan_route(
        (38000.0, 5000.0),
        (38000.0, 60000.0),
        hard,
        danger,
        **dict(KW, clearance=100.0, danger_clearance=900.0, half_width=150.0),
    )
    dense = sw.round_path(route.waypoints, TURN, 1.0)
    got = brute_min(danger, dense)
    assert got.min() >= 1050.0 - 1e-6
    assert route.meta["danger_clearance"] >= 900.0 - 1e-6
    assert [p["danger"] for p in route.passages] == [False]


def test_deterministic():
    """The same input gives the same route, bit for bit."""
    hard, soft = tactical()
    a = plan_route((2000, 2000), (95000, 95000), hard, soft, **KW)
    b = plan_route((2000, 2000), (95000, 95000), *tactical(), **KW)
    for f in ("waypoints", "path", "graph_nodes", "graph_edges", "graph_costs", "graph_path"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    assert (a.length, a.danger_length, a.graph_cost) == (b.length, b.danger_length, b.graph_cost)


def test_route_is_immutable():
    """Route is a frozen dataclass with read-only arrays."""
    route = plan_route((1000.0, 2000.0), (90000.0, 70000.0), [], **KW)
    assert isinstance(route, Route)
    with pytest.raises(AttributeError):
        route.length = 0.0
    with pytest.raises(ValueError):
        route.waypoints[0, 0] = 1.0


@pytest.mark.parametrize("seed", [13, 16])
def test_crowded_fields_keep_what_they_promise(seed):
    """A band of 160 circles across the field (gaps narrower than the clearance), some
    with danger areas, between start and goal: no 1 ft sample of the rounded path is
    inside a hard circle; shapes no passage names keep the full clearance from the
    swarm's edge; the metadata's distances are brute force's, from below."""
    rng = np.random.default_rng(seed)
    hard, soft = [], []
    for _ in range(160):
        c = np.array([rng.uniform(0, 100000), rng.uniform(45000, 55000)])
        hard.append(sw.Circle(c, rng.uniform(800, 2000)))
        if rng.uniform() < 0.2:
            soft.append(sw.Circle(c, hard[-1].radius * 1.6))
    hw, cl, dcl = 120.0, 400.0, 900.0
    s, g = (50000.0, 5000.0), (50000.0, 95000.0)
    try:
        route = plan_route(
            s, g, hard, soft, **dict(KW, clearance=cl, danger_clearance=dcl, half_width=hw)
        )
    except PlanningError as e:
        assert "no route" in str(e)
        return
    dense = sw.round_path(route.waypoints, TURN, 1.0)
    got = brute_min(hard + soft, dense)
    assert got[: len(hard)].min() > 0.0
    names = [f"obstacle[{i}]" for i in range(len(hard))] + [
        f"danger area[{i}]" for i in range(len(soft))
    ]
    named = {n for p in route.passages for n in p["names"]}
    need = np.r_[np.full(len(hard), cl + hw), np.full(len(soft), dcl + hw)]
    cert = np.array([route.meta["distances"][n] for n in names])
    assert np.all(cert <= got + 1e-6) and np.all(cert >= got - 1.0)
    for k, n in enumerate(names):
        if n not in named and (k < len(hard) or route.avoided_soft):
            assert got[k] >= need[k] - 1e-6, n
    for p in route.passages:
        k = [names.index(n) for n in p["names"]]
        assert p["kept"] == pytest.approx(got[k].min() - hw, abs=1.0)
    assert route.passages  # these seeds all have one


@pytest.mark.parametrize("scale", [1e6, 1e11])
def test_the_planner_is_scale_free(scale):
    """The same field at 1e6 and 1e11 ft plans the same shape (round_path's sample cap
    and the certification's chords scale with the route), keeping the clearance."""
    s = scale
    hard = [
        sw.Circle((s / 2, s / 2), s / 30),
        sw.Polygon([[s * 0.2, s * 0.6], [s * 0.4, s * 0.6], [s * 0.3, s * 0.8]]),
        sw.Ellipse((s * 0.7, s * 0.3), (s / 20, s / 60), 0.5),
    ]
    route = plan_route(
        (s * 0.05, s * 0.05),
        (s * 0.95, s * 0.95),
        hard,
        bounds=[[0, 0], [s, s]],
        clearance=s / 100,
        turn_radius=s / 50,
    )
    d = sw.round_path(route.waypoints, s / 50, s / 1e5)
    assert min(float(h.distance(d).min()) for h in hard) >= s / 100 * (1 - 1e-6)
    ref = plan_route(
        (0.05, 0.05),
        (0.95, 0.95),
        [
            sw.Circle((0.5, 0.5), 1 / 30),
            sw.Polygon([[0.2, 0.6], [0.4, 0.6], [0.3, 0.8]]),
            sw.Ellipse((0.7, 0.3), (1 / 20, 1 / 60), 0.5),
        ],
        bounds=[[0, 0], [1, 1]],
        clearance=0.01,
        turn_radius=0.02,
        path_spacing=50 / s,
    )
    np.testing.assert_allclose(route.waypoints / s, ref.waypoints, atol=1e-6)


@pytest.mark.parametrize(
    ("name", "kw"),
    [
        ("tracking", {"goal": (1.0, 2.0, 3.0)}),
        ("tracking", {"start": "here"}),
        ("tracking", {"goal": (float("nan"), 0.0)}),
        ("terrain", {"goal": (1.0, 2.0)}),
    ],
)
def test_plan_path_names_a_point_of_the_wrong_size(name, kw):
    """Third hostile review: plan_path(sc, goal=(1, 2, 3)) on a 2-D scenario raised
    numpy's message about concatenation. A start or goal that is not D finite numbers
    is a ScenarioError naming the key, in 2-D and 3-D (the API's own point checks)."""
    key = next(iter(kw))
    with pytest.raises(sw.ScenarioError, match=rf"^{key}: must be (a pair of|3) "):
        sw.plan_path(sw.Scenario.builtin(name), **kw)
