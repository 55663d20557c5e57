"""Property-based checks (hypothesis).

Scenarios: random mutations of every built-in scenario dict (deleted keys, unknown keys,
values replaced by JSON-like values of other types, NaN/inf, negatives, huge numbers,
empty lists) either load or raise ScenarioError, never anything else; whatever loads
round-trips through to_dict/from_dict, and builds a core Simulator or raises
ScenarioError.

Geometry: for random circles, ellipses, convex and star-shaped (concave) polygons in
either winding and random points: distance >= 0; contains <=> distance == 0; the
closest point lies on the boundary (analytically for circles and ellipses, by shapely's
exact boundary distance for polygons) and, outside, is exactly `distance` away and no
farther than any other boundary point."""

import copy
import math

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon as SPolygon

BUILTINS = sw.Scenario.builtins()
BASE = {name: sw.Scenario.builtin(name).to_dict() for name in BUILTINS}

# ----------------------------------------------------------------------------------
# scenario mutations
# ----------------------------------------------------------------------------------
SPECIAL = [
    math.nan,
    math.inf,
    -math.inf,
    -1,
    -1.0,
    0,
    -0.0,
    1e308,
    -1e308,
    5e-324,
    10**30,
    2**63,
    -(2**63) - 1,
    10**400,
    [],
    {},
    "",
    True,
    False,
    None,
    [[]],
    [[math.nan, 0.0]],
    [0.0, 0.0, 0.0],
]

scalars = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=6)
    | st.sampled_from(SPECIAL).map(copy.deepcopy)  # fresh: containers get mutated later
)
json_values = st.recursive(
    scalars,
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children, max_size=3)
    ),
    max_leaves=8,
)


def _paths(node, prefix=()):
    """Every (container path, key) in a nested dict/list document."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix, k
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix, i
            yield from _paths(v, prefix + (i,))


def _containers(node, prefix=()):
    """Paths of every dict in the document (places to insert an unknown key)."""
    if isinstance(node, dict):
        yield prefix
        for k, v in node.items():
            yield from _containers(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _containers(v, prefix + (i,))


def _at(doc, path):
    for p in path:
        doc = doc[p]
    return doc


@st.composite
def mutated_scenarios(draw):
    """A built-in scenario dict with 1 to 3 random mutations."""
    name = draw(st.sampled_from(BUILTINS))
    doc = copy.deepcopy(BASE[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        op = draw(st.sampled_from(["delete", "insert", "replace", "special", "numeric", "list"]))
        if op == "insert" or not paths:
            where = _at(doc, draw(st.sampled_from(list(_containers(doc)))))
            where[draw(st.text(min_size=1, max_size=8))] = draw(json_values)
            continue
        parent_path, key = draw(st.sampled_from(paths))
        parent = _at(doc, parent_path)
        old = parent[key]
        if op == "delete":
            del parent[key]
        elif op == "replace":
            parent[key] = draw(json_values)
        elif op == "special":
            parent[key] = draw(st.sampled_from(SPECIAL).map(copy.deepcopy))
        elif op == "numeric":
            # Same type, hostile value: negated, scaled to extremes, or made non-finite.
            if isinstance(old, int | float) and not isinstance(old, bool):
                f = draw(st.sampled_from([-1, 0, 1e-300, 1e300, math.nan, math.inf, 10**20]))
                try:
                    parent[key] = old * f if f != 0 else 0 * old
                except OverflowError:  # an int already scaled to 10**20, times 1e300
                    parent[key] = math.inf if old > 0 else -math.inf
            else:
                parent[key] = draw(st.floats(allow_nan=True, allow_infinity=True))
        elif op == "list":
            if isinstance(old, list) and old:
                choices = [[], old[:1], old + old[-1:], old[::-1]]
                parent[key] = copy.deepcopy(draw(st.sampled_from(choices)))
            else:
                parent[key] = []
    return name, doc


def _load(doc):
    """from_dict, asserting the only failure is a ScenarioError; None if it failed."""
    try:
        return sw.Scenario.from_dict(doc)
    except sw.ScenarioError as e:
        assert str(e), "ScenarioError without a message"
        return None
    except BaseException as e:  # noqa: BLE001 - PanicException derives from BaseException
        raise AssertionError(f"from_dict raised {type(e).__name__}: {e}") from e


@settings(
    max_examples=600,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(mutated_scenarios())
def test_mutated_scenarios_load_or_raise_scenario_error(case):
    """Any mutation of a built-in loads or raises ScenarioError; loaded ones round-trip."""
    _name, doc = case
    sc = _load(doc)
    if sc is None:
        return
    again = sw.Scenario.from_dict(sc.to_dict())
    assert again == sc
    assert sw.Scenario.from_dict(again.to_dict()) == again


def _small_enough(sc):
    """Cheap to build: few agents, no planner run over many obstacles."""
    try:
        return sc.count <= 40 and len(sc["obstacle"]) <= 12 and sc.name != "tactical"
    except Exception:  # noqa: BLE001 - a loaded scenario must answer these; tested above
        return False


@settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(mutated_scenarios())
def test_loaded_mutations_build_a_simulator_or_raise_scenario_error(case):
    """A mutated scenario that loads builds a core Simulator, or raises ScenarioError."""
    name, doc = case
    assume(name != "tactical")  # its planner takes ~1 s a build
    sc = _load(doc)
    assume(sc is not None and _small_enough(sc))
    try:
        sim = sw.Simulator(sc)
    except sw.ScenarioError:
        return
    except BaseException as e:  # noqa: BLE001
        raise AssertionError(f"Simulator() raised {type(e).__name__}: {e}") from e
    try:
        sim.step(5)
    except sw.SimulationError:
        return
    except BaseException as e:  # noqa: BLE001
        raise AssertionError(f"step() raised {type(e).__name__}: {e}") from e
    assert np.all(np.isfinite(sim.positions))


# ----------------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------------
coord = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
size = st.floats(1.0, 5e3, allow_nan=False, allow_infinity=False)


@st.composite
def star_polygons(draw):
    """A star-shaped polygon: random radii at sorted, well-separated random angles."""
    n = draw(st.integers(3, 14))
    cx, cy, big = draw(coord), draw(coord), draw(size)
    gaps = draw(st.lists(st.floats(0.05, 1.0), min_size=n, max_size=n))
    phase = draw(st.floats(0.0, 2 * math.pi))
    ang = phase + 2 * math.pi * np.cumsum(gaps) / sum(gaps)
    r = np.asarray(draw(st.lists(st.floats(0.15, 1.0), min_size=n, max_size=n))) * big
    v = np.c_[cx + r * np.cos(ang), cy + r * np.sin(ang)]
    if draw(st.booleans()):
        v = v[::-1]
    return v


@st.composite
def convex_polygons(draw):
    """The convex hull of random points, in a random winding."""
    cx, cy, big = draw(coord), draw(coord), draw(size)
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(3, 20))
    pts = np.random.default_rng(seed).uniform(-big, big, (n, 2)) + [cx, cy]
    hull = shapely.MultiPoint(pts).convex_hull
    assume(hull.geom_type == "Polygon" and hull.area > 1e-6 * big**2)
    v = np.asarray(hull.exterior.coords)[:-1]
    return v if draw(st.booleans()) else v[::-1]


@st.composite
def query_points(draw, center, scale):
    """Random points around a shape: near, on the far side, at the centre."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    m = draw(st.integers(1, 40))
    spread = draw(st.sampled_from([0.5, 1.5, 4.0]))
    return np.asarray(center) + rng.uniform(-spread * scale, spread * scale, (m, 2))


def _check_basic(shape, p, scale):
    """distance >= 0, contains <=> distance == 0, |closest - p| == distance outside."""
    d = shape.distance(p)
    inside = shape.contains(p)
    q = shape.closest_points(p)
    assert d.shape == (len(p),) and q.shape == (len(p), 2) and inside.shape == (len(p),)
    assert np.all(np.isfinite(d)) and np.all(np.isfinite(q))
    assert np.all(d >= 0.0)
    assert np.array_equal(inside, d == 0.0)
    out = ~inside
    gap = np.hypot(*(q[out] - p[out]).T)
    assert np.allclose(gap, d[out], rtol=1e-12, atol=1e-9 * scale)
    return d, inside, q


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_circle_queries(data):
    """Circle: closest point on the circle, at `distance`; distance = |p - c| - r outside."""
    c = np.array([data.draw(coord), data.draw(coord)])
    r = data.draw(size)
    shape = sw.Circle(c, r)
    p = data.draw(query_points(c, r))
    d, inside, q = _check_basic(shape, p, r)
    assert np.allclose(np.hypot(*(q - c).T), r, rtol=1e-12, atol=1e-9 * r)
    rho = np.hypot(*(p - c).T)
    clear = np.abs(rho - r) > 1e-9 * r
    assert np.array_equal(inside[clear], (rho <= r)[clear])
    assert np.allclose(d, np.maximum(rho - r, 0.0), rtol=1e-12, atol=1e-9 * r)


def _ellipse_residual(q, c, axes, angle):
    """(x/a)^2 + (y/b)^2 - 1 of q in the ellipse frame."""
    ca, sa = math.cos(angle), math.sin(angle)
    dx, dy = (q - c).T
    x, y = ca * dx + sa * dy, -sa * dx + ca * dy
    return (x / axes[0]) ** 2 + (y / axes[1]) ** 2 - 1.0


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_ellipse_queries(data):
    """Ellipse: closest point on the ellipse, at `distance`, nearer than sampled boundary."""
    c = np.array([data.draw(coord), data.draw(coord)])
    a = data.draw(size)
    b = a * data.draw(st.floats(0.05, 1.0))
    angle = data.draw(st.floats(-math.pi, math.pi))
    shape = sw.Ellipse(c, (a, b), angle)
    p = data.draw(query_points(c, a))
    d, inside, q = _check_basic(shape, p, a)
    assert np.all(np.abs(_ellipse_residual(q, c, (a, b), angle)) < 1e-9), q
    res = _ellipse_residual(p, c, (a, b), angle)
    clear = np.abs(res) > 1e-9
    assert np.array_equal(inside[clear], (res <= 0.0)[clear])
    t = np.linspace(0.0, 2 * math.pi, 4001)
    ca, sa = math.cos(angle), math.sin(angle)
    bx = c[0] + a * np.cos(t) * ca - b * np.sin(t) * sa
    by = c[1] + a * np.cos(t) * sa + b * np.sin(t) * ca
    sampled = np.min(np.hypot(p[:, :1] - bx, p[:, 1:] - by), axis=1)
    # No boundary point is nearer than the reported one (outside points).
    assert np.all(d[~inside] <= sampled[~inside] + 1e-9 * a)


def _check_polygon(verts, p):
    shape = sw.Polygon(verts)
    scale = float(np.ptp(verts, axis=0).max())
    d, inside, q = _check_basic(shape, p, scale)
    poly = SPolygon(verts)
    ring = poly.exterior
    # The nearest point lies on the boundary ...
    on = np.array([ring.distance(SPoint(x, y)) for x, y in q])
    assert np.all(on < 1e-6), (on.max(), q[np.argmax(on)])
    # ... and is as near as shapely's exact boundary distance.
    bd = np.array([ring.distance(SPoint(x, y)) for x, y in p])
    gap = np.hypot(*(q - p).T)
    assert np.allclose(gap, bd, rtol=1e-9, atol=1e-9 * scale)
    # distance and containment agree with shapely away from the boundary.
    sd = np.array([poly.distance(SPoint(x, y)) for x, y in p])
    assert np.allclose(d, sd, rtol=1e-9, atol=1e-9 * scale)
    clear = bd > 1e-9 * scale
    covered = np.array([poly.covers(SPoint(x, y)) for x, y in p])
    assert np.array_equal(inside[clear], covered[clear])
    # The convex parts tile the polygon.
    area = sum(SPolygon(part).area for part in shape.parts)
    assert math.isclose(area, poly.area, rel_tol=1e-9)


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_convex_polygon_queries(data):
    """Convex polygon: distance, containment and nearest boundary point match shapely."""
    v = data.draw(convex_polygons())
    scale = float(np.ptp(v, axis=0).max())
    p = data.draw(query_points(v.mean(axis=0), scale))
    _check_polygon(v, np.vstack([p, v]))


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_star_polygon_queries(data):
    """Star-shaped (concave) polygon: distance, containment, nearest point match shapely."""
    v = data.draw(star_polygons())
    assume(SPolygon(v).is_valid)
    scale = float(np.ptp(v, axis=0).max())
    p = data.draw(query_points(v.mean(axis=0), scale))
    _check_polygon(v, np.vstack([p, v, 0.5 * (v + np.roll(v, -1, axis=0))]))


def test_a_potential_too_stiff_for_any_equilibrium_is_a_scenario_error():
    """Regression (found by the mutation search above): c1 = 1e30 made the planner's
    equilibrium estimate diverge and Simulator() raise SimulationError from inside the
    planner; it is a ScenarioError naming the file and swarm.c1."""
    with pytest.raises(sw.ScenarioError, match=r"relocate\.toml: swarm\.c1: "):
        sw.Simulator(sw.Scenario.builtin("relocate").replace(**{"swarm.c1": 1e30}))
