"""Independent checks of the obstacle shapes and the Khatib potential (eq. 33) against
oracles that do not come from swarmsmc: shapely, closed-form circle geometry, dense
sampling of ellipse boundaries and central finite differences."""

import math
import zlib

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from shapely.geometry import Polygon as SPolygon

ETA, RHO0 = 1e9, 400.0


# ----------------------------------------------------------------------------------
# polygon generators and shapely oracles
# ----------------------------------------------------------------------------------
def star_polygon(rng, n, center=(0.0, 0.0), R=1000.0, rmin=0.3):
    """Random star-shaped polygon (random radii at sorted distinct angles): simple, concave."""
    while True:
        ang = np.sort(rng.uniform(0.0, 2 * np.pi, n))
        if np.min(np.diff(np.r_[ang, ang[0] + 2 * np.pi])) > 1e-3:
            break
    r = rng.uniform(rmin * R, R, n)
    return np.c_[center[0] + r * np.cos(ang), center[1] + r * np.sin(ang)]


def convex_polygon(rng, n, center=(0.0, 0.0), R=800.0):
    """Convex hull of random points, as a CCW vertex array."""
    pts = rng.uniform(-R, R, size=(n, 2)) + np.asarray(center)
    hull = shapely.MultiPoint(pts).convex_hull
    return np.asarray(hull.exterior.coords)[:-1]


HAND_MADE = {
    "L": [[0, 0], [300, 0], [300, 100], [100, 100], [100, 400], [0, 400]],
    "U": [[0, 0], [500, 0], [500, 400], [400, 400], [400, 100], [100, 100], [100, 400], [0, 400]],
    "comb": [
        [0, 0],
        [700, 0],
        [700, 300],
        [600, 300],
        [600, 80],
        [500, 80],
        [500, 300],
        [400, 300],
        [400, 80],
        [300, 80],
        [300, 300],
        [200, 300],
        [200, 80],
        [100, 80],
        [100, 300],
        [0, 300],
    ],
    "arrow": [[0, 0], [400, 200], [0, 400], [120, 200]],
}


def polygon_cases():
    """(name, vertices) for hand-made, random star and random convex polygons."""
    rng = np.random.default_rng(1234)
    cases = [(k, np.asarray(v, float)) for k, v in HAND_MADE.items()]
    for i in range(6):
        n = int(rng.integers(5, 40))
        cases.append((f"star{i}", star_polygon(rng, n, center=rng.uniform(-500, 500, 2))))
    for i in range(3):
        cases.append((f"convex{i}", convex_polygon(rng, 12, center=rng.uniform(-500, 500, 2))))
    return cases


CASES = polygon_cases()
CASE_IDS = [c[0] for c in CASES]


def query_points(verts, rng, m=3000):
    """Random points around a polygon: a box with margin, plus points near its edges."""
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    span = hi - lo
    box = rng.uniform(lo - 0.5 * span, hi + 0.5 * span, size=(m, 2))
    k = rng.integers(0, len(verts), size=m // 3)
    t = rng.uniform(0, 1, size=m // 3)[:, None]
    on_edge = verts[k] + t * (verts[(k + 1) % len(verts)] - verts[k])
    near = on_edge + rng.normal(scale=5.0, size=on_edge.shape)
    return np.vstack([box, near])


def both_windings(verts):
    """The vertex list and its reverse (opposite winding)."""
    return [("fwd", verts), ("rev", verts[::-1].copy())]


def boundary_distance_oracle(sp, P):
    """Distance from every point to the polygon's boundary (shapely)."""
    return shapely.distance(sp.exterior, shapely.points(P))


# ----------------------------------------------------------------------------------
# polygons
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize("name,verts", CASES, ids=CASE_IDS)
def test_polygon_distance_matches_shapely(name, verts):
    """Polygon.distance equals shapely's (exterior distance outside, 0 inside), both windings."""
    sp = SPolygon(verts)
    assert sp.is_valid
    rng = np.random.default_rng(zlib.crc32(name.encode()))
    P = query_points(verts, rng)
    inside = shapely.contains_xy(sp, P[:, 0], P[:, 1])
    d_ref = np.where(inside, 0.0, boundary_distance_oracle(sp, P))
    assert inside.any() and (~inside).any()
    for _, v in both_windings(verts):
        d = sw.Polygon(v).distance(P)
        assert d.shape == (len(P),)
        assert np.abs(d - d_ref).max() < 1e-6


@pytest.mark.parametrize("name,verts", CASES, ids=CASE_IDS)
def test_polygon_contains_matches_shapely(name, verts):
    """Polygon.contains equals shapely.contains_xy away from the boundary, both windings."""
    sp = SPolygon(verts)
    rng = np.random.default_rng(7 + len(verts))
    P = query_points(verts, rng)
    P = P[boundary_distance_oracle(sp, P) > 1e-9]
    ref = shapely.contains_xy(sp, P[:, 0], P[:, 1])
    for _, v in both_windings(verts):
        c = np.asarray(sw.Polygon(v).contains(P))
        assert c.dtype == bool and c.shape == (len(P),)
        assert np.array_equal(c, ref)


@pytest.mark.parametrize("name,verts", CASES, ids=CASE_IDS)
def test_polygon_closest_points_outside(name, verts):
    """For outside points the closest point is on the boundary, at exactly distance() away."""
    sp = SPolygon(verts)
    rng = np.random.default_rng(99 + len(verts))
    P = query_points(verts, rng)
    P = P[~shapely.contains_xy(sp, P[:, 0], P[:, 1])]
    d_ref = boundary_distance_oracle(sp, P)
    for _, v in both_windings(verts):
        poly = sw.Polygon(v)
        Q = poly.closest_points(P)
        assert Q.shape == P.shape
        assert boundary_distance_oracle(sp, Q).max() < 1e-6
        dq = np.linalg.norm(Q - P, axis=1)
        assert np.abs(dq - poly.distance(P)).max() < 1e-6
        assert np.abs(dq - d_ref).max() < 1e-6


@pytest.mark.parametrize("name,verts", CASES, ids=CASE_IDS)
def test_polygon_closest_points_inside_are_on_true_boundary(name, verts):
    """Inside a concave polygon the nearest point is on the outer boundary, not a part seam."""
    sp = SPolygon(verts)
    rng = np.random.default_rng(5 + len(verts))
    P = query_points(verts, rng)
    P = P[shapely.contains_xy(sp, P[:, 0], P[:, 1])]
    d_ref = boundary_distance_oracle(sp, P)
    keep = d_ref > 1e-6
    P, d_ref = P[keep], d_ref[keep]
    for _, v in both_windings(verts):
        Q = sw.Polygon(v).closest_points(P)
        assert boundary_distance_oracle(sp, Q).max() < 1e-6
        assert np.abs(np.linalg.norm(Q - P, axis=1) - d_ref).max() < 1e-6


@pytest.mark.parametrize("name,verts", CASES, ids=CASE_IDS)
def test_polygon_normals_point_to_nearest_boundary(name, verts):
    """normals() are unit vectors: away from the nearest point outside, toward it inside."""
    sp = SPolygon(verts)
    rng = np.random.default_rng(17 + len(verts))
    P = query_points(verts, rng, m=1500)
    d = boundary_distance_oracle(sp, P)
    P, d = P[d > 1e-3], d[d > 1e-3]
    inside = shapely.contains_xy(sp, P[:, 0], P[:, 1])
    Nrm = sw.Polygon(verts).normals(P)
    assert np.allclose(np.linalg.norm(Nrm, axis=1), 1.0, atol=1e-12)
    # u = unit direction from P to a nearest boundary point; then d(P + s u) = d - s, s < d
    u = np.where(inside[:, None], Nrm, -Nrm)
    s = 0.5 * d
    d_moved = boundary_distance_oracle(sp, P + s[:, None] * u)
    assert np.abs(d_moved - (d - s)).max() < 1e-6


@pytest.mark.parametrize("name,verts", CASES, ids=CASE_IDS)
def test_polygon_parts_are_convex_and_tile_the_polygon(name, verts):
    """The convex parts are convex, lie in the polygon, and their union is the polygon."""
    sp = SPolygon(verts)
    for _, v in both_windings(verts):
        poly = sw.Polygon(v)
        parts = [SPolygon(np.asarray(p, float)) for p in poly.parts]
        assert len(parts) >= 1
        for p in parts:
            assert p.is_valid and p.area > 0
            assert abs(p.convex_hull.area - p.area) <= 1e-9 * p.area
            assert p.difference(sp).area <= 1e-9 * sp.area
        union = shapely.unary_union(parts)
        assert abs(union.area - sp.area) <= 1e-9 * sp.area
        assert union.symmetric_difference(sp).area <= 1e-9 * sp.area
        if name.startswith("convex"):
            assert len(parts) == 1


def reflex_count(verts):
    """Number of reflex (interior angle > pi) vertices of a simple polygon."""
    v = np.asarray(verts, float)
    e1 = v - np.roll(v, 1, axis=0)
    e2 = np.roll(v, -1, axis=0) - v
    cross = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    orient = np.sign(SPolygon(v).exterior.is_ccw - 0.5)
    return int(np.sum(orient * cross < -1e-9 * np.abs(cross).max()))


@pytest.mark.parametrize("name,verts", CASES, ids=CASE_IDS)
def test_convex_partition_size_lower_bound(name, verts):
    """A convex split of a polygon with r reflex vertices has at least ceil(r/2)+1 parts."""
    r = reflex_count(verts)
    if name in ("L", "U", "comb", "arrow"):
        assert r == {"L": 1, "U": 2, "comb": 6, "arrow": 1}[name]
    for _, v in both_windings(verts):
        n = len(sw.Polygon(v).parts)
        assert n >= (math.ceil(r / 2) + 1 if r else 1)


def test_polygon_with_redundant_vertices_is_the_same_shape():
    """A repeated closing vertex or a collinear edge point does not change the distance."""
    sq = [[0, 0], [100, 0], [100, 100], [0, 100]]
    P = np.random.default_rng(3).uniform(-100, 200, size=(500, 2))
    ref = np.where(
        (P >= 0).all(1) & (P <= 100).all(1),
        0.0,
        np.hypot(np.clip(P[:, 0], 0, 100) - P[:, 0], np.clip(P[:, 1], 0, 100) - P[:, 1]),
    )
    for v in (sq, sq + [[0, 0]], [[0, 0], [50, 0], [100, 0], [100, 100], [0, 100]]):
        assert np.abs(sw.Polygon(v).distance(P) - ref).max() < 1e-9


def test_square_vertex_region_distance_is_euclidean():
    """Outside a square corner the distance is to the vertex (analytic check)."""
    poly = sw.Polygon([[0, 0], [10, 0], [10, 10], [0, 10]])
    P = np.array([[13.0, 14.0], [-3.0, -4.0], [10.0, 25.0], [5.0, 5.0], [10.0, 5.0]])
    assert np.allclose(poly.distance(P), [5.0, 5.0, 15.0, 0.0, 0.0], atol=1e-12)
    assert np.allclose(poly.closest_points(P[:3]), [[10, 10], [0, 0], [10, 10]], atol=1e-12)
    assert list(poly.contains(P[:4])) == [False, False, False, True]


# ----------------------------------------------------------------------------------
# circles
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "center,radius", [((0.0, 0.0), 1.0), ((1234.5, -678.0), 500.0), ((-3e4, 4e4), 1500.0)]
)
def test_circle_analytic(center, radius):
    """Circle distance is max(|p-c|-r, 0); closest point c + r(p-c)/|p-c|; contains |p-c|<r."""
    rng = np.random.default_rng(int(radius))
    c = np.asarray(center)
    P = c + rng.uniform(-3 * radius, 3 * radius, size=(4000, 2))
    q = np.linalg.norm(P - c, axis=1)
    P, q = P[np.abs(q - radius) > 1e-9 * radius], q[np.abs(q - radius) > 1e-9 * radius]
    circ = sw.Circle(center, radius)
    assert np.allclose(circ.distance(P), np.maximum(q - radius, 0.0), rtol=0, atol=1e-9 * radius)
    assert np.array_equal(np.asarray(circ.contains(P)), q < radius)
    far = q > 1e-6 * radius
    expect = c + radius * (P[far] - c) / q[far, None]
    assert np.allclose(circ.closest_points(P)[far], expect, rtol=0, atol=1e-9 * radius)
    Nrm = circ.normals(P)
    assert np.allclose(Nrm[far], (P[far] - c) / q[far, None], atol=1e-12)


def test_circle_centre_is_well_defined():
    """At a circle's centre distance is 0, contains is True, closest point and normal finite."""
    circ = sw.Circle((5.0, 7.0), 20.0)
    P = np.array([[5.0, 7.0]])
    assert circ.distance(P)[0] == 0.0 and bool(circ.contains(P)[0])
    cp = circ.closest_points(P)[0]
    assert np.all(np.isfinite(cp)) and abs(np.linalg.norm(cp - P[0]) - 20.0) < 1e-9
    n = circ.normals(P)[0]
    assert np.all(np.isfinite(n)) and abs(np.linalg.norm(n) - 1.0) < 1e-12


# ----------------------------------------------------------------------------------
# ellipses: dense-sampling oracle
# ----------------------------------------------------------------------------------
def ellipse_xy(center, a, b, ang, th):
    """Boundary points of an ellipse at parameters th."""
    x, y = a * np.cos(th), b * np.sin(th)
    ca, sa = math.cos(ang), math.sin(ang)
    return np.c_[center[0] + ca * x - sa * y, center[1] + sa * x + ca * y]


def ellipse_local(center, ang, P):
    """Coordinates of P in the ellipse's own frame."""
    d = np.asarray(P, float) - np.asarray(center)
    ca, sa = math.cos(ang), math.sin(ang)
    return np.c_[ca * d[:, 0] + sa * d[:, 1], -sa * d[:, 0] + ca * d[:, 1]]


def ellipse_nearest(center, a, b, ang, p, n=200_000):
    """Nearest boundary point and distance: 200k samples, then dense local refinement."""
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    d = np.linalg.norm(ellipse_xy(center, a, b, ang, th) - p, axis=1)
    best, best_t = math.inf, 0.0
    # refine around the few best coarse samples (covers nearly-tied minima)
    for k in np.argsort(d)[:5]:
        t = th[k]
        w = 2 * np.pi / n
        for _ in range(2):
            tt = np.linspace(t - 2 * w, t + 2 * w, 4001)
            dd = np.linalg.norm(ellipse_xy(center, a, b, ang, tt) - p, axis=1)
            j = int(np.argmin(dd))
            t, w = tt[j], 4 * w / 4000
        if dd[j] < best:
            best, best_t = float(dd[j]), t
    return best, ellipse_xy(center, a, b, ang, np.array([best_t]))[0]


def ellipse_boundary_distance(center, a, b, ang, p):
    """Distance from p to the ellipse boundary (dense-sampling oracle)."""
    return ellipse_nearest(center, a, b, ang, p)[0]


ELLIPSES = [
    ((0.0, 0.0), (3000.0, 1000.0), 0.0),
    ((100.0, -50.0), (3000.0, 1000.0), 0.5),
    ((7e4, 7e4), (3000.0, 1000.0), math.radians(30.0)),
    ((-200.0, 300.0), (800.0, 800.0), 1.1),
    ((0.0, 0.0), (5000.0, 60.0), -2.0),
    ((10.0, 20.0), (400.0, 900.0), 0.3),
]


def ellipse_queries(center, a, b, ang):
    """Near the centre, on both axes (inside and outside), far away and random points."""
    rng = np.random.default_rng(int(a + b))
    loc = [
        (0.0, 0.0),
        (1e-3 * a, -2e-3 * b),
        (0.4 * a, 0.0),
        (0.8 * a, 0.0),
        (-0.97 * a, 0.0),
        (1.3 * a, 0.0),
        (0.0, 0.5 * b),
        (0.0, -1.7 * b),
        (0.0, 0.9 * b),
        (20 * a, -15 * a),
        (0.6 * a, 0.7 * b),
        (-1.1 * a, 0.9 * b),
    ]
    loc += list(rng.uniform(-2.5 * max(a, b), 2.5 * max(a, b), size=(16, 2)))
    L = np.array(loc, float)
    ca, sa = math.cos(ang), math.sin(ang)
    return np.c_[center[0] + ca * L[:, 0] - sa * L[:, 1], center[1] + sa * L[:, 0] + ca * L[:, 1]]


def implicit(center, a, b, ang, P):
    """The ellipse's implicit function (x/a)^2 + (y/b)^2 in its own frame."""
    L = ellipse_local(center, ang, P)
    return (L[:, 0] / a) ** 2 + (L[:, 1] / b) ** 2


@pytest.mark.parametrize("center,axes,ang", ELLIPSES)
def test_ellipse_distance_matches_dense_sampling(center, axes, ang):
    """Ellipse distance agrees with a 200k-sample boundary search to 1e-3 ft (0 inside)."""
    a, b = axes
    ell = sw.Ellipse(center, axes, angle=ang)
    P = ellipse_queries(center, a, b, ang)
    F = implicit(center, a, b, ang, P)
    d = ell.distance(P)
    assert np.all(np.isfinite(d))
    assert np.all(d[F < 1.0] == 0.0)
    for p, dist in zip(P[F > 1.0], d[F > 1.0], strict=True):
        ref = ellipse_boundary_distance(center, a, b, ang, p)
        assert abs(dist - ref) < 1e-3, (p, dist, ref)


@pytest.mark.parametrize("center,axes,ang", ELLIPSES)
def test_ellipse_closest_points_outside_match_dense_sampling(center, axes, ang):
    """Outside, the closest point is on the ellipse and as near as the sampled optimum."""
    a, b = axes
    ell = sw.Ellipse(center, axes, angle=ang)
    P = ellipse_queries(center, a, b, ang)
    P = P[implicit(center, a, b, ang, P) > 1.0]
    Q = ell.closest_points(P)
    assert np.all(np.isfinite(Q))
    assert np.abs(implicit(center, a, b, ang, Q) - 1.0).max() < 1e-9
    for p, q in zip(P, Q, strict=True):
        ref = ellipse_boundary_distance(center, a, b, ang, p)
        assert abs(np.linalg.norm(q - p) - ref) < 1e-3, (p, q, ref)


@pytest.mark.parametrize("center,axes,ang", ELLIPSES)
def test_ellipse_closest_points_inside_match_dense_sampling(center, axes, ang):
    """Inside (centre, axes, random) the nearest boundary point is on the ellipse, optimal."""
    a, b = axes
    ell = sw.Ellipse(center, axes, angle=ang)
    P = ellipse_queries(center, a, b, ang)
    P = P[implicit(center, a, b, ang, P) < 1.0]
    Q = ell.closest_points(P)
    bad = []
    for p, q in zip(P, Q, strict=True):
        ref = ellipse_boundary_distance(center, a, b, ang, p)
        on = np.all(np.isfinite(q)) and abs(implicit(center, a, b, ang, q[None])[0] - 1) < 1e-9
        if not on or abs(np.linalg.norm(q - p) - ref) >= 1e-3:
            bad.append((ellipse_local(center, ang, p[None])[0].round(6).tolist(), q.tolist(), ref))
    assert not bad, bad


@pytest.mark.parametrize("center,axes,ang", ELLIPSES)
def test_ellipse_contains_matches_implicit_inequality(center, axes, ang):
    """Ellipse.contains agrees with (x/a)^2 + (y/b)^2 < 1 away from the boundary."""
    a, b = axes
    rng = np.random.default_rng(3)
    r = 1.6 * max(a, b)
    P = np.asarray(center) + rng.uniform(-r, r, size=(5000, 2))
    F = implicit(center, a, b, ang, P)
    keep = np.abs(F - 1.0) > 1e-7
    c = np.asarray(sw.Ellipse(center, axes, angle=ang).contains(P[keep]))
    assert np.array_equal(c, F[keep] < 1.0)
    assert c.any() and (~c).any()


@pytest.mark.parametrize("center,axes,ang", ELLIPSES)
def test_ellipse_normals_are_outward_at_nearest_point(center, axes, ang):
    """Ellipse normals equal the implicit-gradient direction at the sampled nearest point."""
    a, b = axes
    ell = sw.Ellipse(center, axes, angle=ang)
    P = ellipse_queries(center, a, b, ang)
    L = ellipse_local(center, ang, P)
    P = P[np.hypot(L[:, 0], L[:, 1]) > 1e-6 * a]  # the exact centre has two nearest points
    Nrm = ell.normals(P)
    assert np.all(np.isfinite(Nrm))
    ca, sa = math.cos(ang), math.sin(ang)

    def world_normal(lq):
        g = np.array([lq[0] / a**2, lq[1] / b**2])
        g /= np.linalg.norm(g)
        return np.array([ca * g[0] - sa * g[1], sa * g[0] + ca * g[1]])

    for p, nv in zip(P, Nrm, strict=True):
        _, q = ellipse_nearest(center, a, b, ang, p)
        lq = ellipse_local(center, ang, q[None])[0]
        lp = ellipse_local(center, ang, p[None])[0]
        candidates = [world_normal(lq)]
        # an inside point on the major axis has two mirror-image nearest points
        if a >= b and abs(lp[1]) < 1e-9 * a:
            candidates.append(world_normal([lq[0], -lq[1]]))
        if b >= a and abs(lp[0]) < 1e-9 * b:
            candidates.append(world_normal([-lq[0], lq[1]]))
        err = min(np.linalg.norm(nv - c) for c in candidates)
        assert err < 1e-4, (lp, nv, candidates)


def test_round_ellipse_equals_circle():
    """An ellipse with equal axes has the analytic circle distance at any angle."""
    rng = np.random.default_rng(4)
    P = rng.uniform(-900, 900, size=(2000, 2))
    ref = np.maximum(np.linalg.norm(P - [10.0, -20.0], axis=1) - 300.0, 0.0)
    assert np.abs(sw.Ellipse((10.0, -20.0), (300.0, 300.0), 0.7).distance(P) - ref).max() < 1e-6


# ----------------------------------------------------------------------------------
# Khatib potential, eq. (33)
# ----------------------------------------------------------------------------------
def khatib_energy(rho, eta=ETA, rho0=RHO0):
    """0.5 eta (1/rho - 1/rho0)^2 for rho <= rho0, else 0."""
    rho = np.asarray(rho, float)
    return np.where(rho <= rho0, 0.5 * eta * (1 / rho - 1 / rho0) ** 2, 0.0)


def khatib_push(rho, eta=ETA, rho0=RHO0):
    """|grad| = eta (1/rho - 1/rho0) / rho^2 for rho <= rho0, else 0."""
    rho = np.asarray(rho, float)
    return np.where(rho <= rho0, eta * (1 / rho - 1 / rho0) / rho**2, 0.0)


CAP = float(khatib_push(0.01 * RHO0))


def shell_points(rng, center, r_in, r_out, m):
    """Random points in an annulus around a centre."""
    ang = rng.uniform(0, 2 * np.pi, m)
    rad = rng.uniform(r_in, r_out, m)
    return np.asarray(center) + np.c_[rad * np.cos(ang), rad * np.sin(ang)]


def fd_obstacle_gradient(P, obstacles, h, eta=ETA, rho0=RHO0):
    """Central finite differences of the returned energy, point by point."""
    G = np.zeros_like(P)
    for k in range(2):
        e = np.zeros(2)
        e[k] = 1.0
        Ep, _ = sw.obstacle_potential(P + h[:, None] * e, obstacles, eta=eta, influence=rho0)
        Em, _ = sw.obstacle_potential(P - h[:, None] * e, obstacles, eta=eta, influence=rho0)
        G[:, k] = (Ep - Em) / (2 * h)
    return G


def test_khatib_circle_energy_and_gradient_are_analytic():
    """Around a circle energy and gradient equal eq. 33 with rho = |p-c| - r, pushing outward."""
    rng = np.random.default_rng(0)
    c, r = np.array([500.0, -300.0]), 250.0
    P = shell_points(rng, c, r + 0.011 * RHO0, r + 0.999 * RHO0, 3000)
    q = np.linalg.norm(P - c, axis=1)
    rho = q - r
    E, G = sw.obstacle_potential(P, [sw.Circle(c, r)], eta=ETA, influence=RHO0)
    assert E.shape == (3000,) and G.shape == (3000, 2)
    assert np.allclose(E, khatib_energy(rho), rtol=1e-9, atol=0)
    expect = -khatib_push(rho)[:, None] * (P - c) / q[:, None]
    assert np.allclose(G, expect, rtol=1e-9, atol=1e-12 * CAP)


@pytest.mark.parametrize("kind", ["circle", "ellipse", "triangle", "two_circles"])
def test_khatib_gradient_matches_finite_differences(kind):
    """The gradient is the central difference of the energy for 0.02 < rho/rho0 < 0.95."""
    rng = np.random.default_rng(1)
    if kind == "circle":
        obs = [sw.Circle((0.0, 0.0), 300.0)]
        P = shell_points(rng, (0, 0), 300 + 0.02 * RHO0, 300 + 0.95 * RHO0, 400)
        rho = np.linalg.norm(P, axis=1) - 300.0
    elif kind == "two_circles":
        obs = [sw.Circle((0.0, 0.0), 200.0), sw.Circle((700.0, 100.0), 150.0)]
        P = rng.uniform([-700, -700], [1300, 800], size=(3000, 2))
        r1 = np.linalg.norm(P, axis=1) - 200.0
        r2 = np.linalg.norm(P - [700.0, 100.0], axis=1) - 150.0
        ok = lambda x: (x > 0.02 * RHO0) & (x < 0.95 * RHO0) | (x > 1.05 * RHO0)  # noqa: E731
        keep = ok(r1) & ok(r2) & ((r1 < 0.95 * RHO0) | (r2 < 0.95 * RHO0))
        P = P[keep][:400]
        rho = np.minimum(r1[keep], r2[keep])[:400]
        # energies add: oracle from the two analytic distances
        E, _ = sw.obstacle_potential(P, obs, eta=ETA, influence=RHO0)
        expect = khatib_energy(r1[keep][:400]) + khatib_energy(r2[keep][:400])
        assert np.allclose(E, expect, rtol=1e-9, atol=0)
    elif kind == "ellipse":
        ctr, ax, ang = (100.0, 200.0), (900.0, 300.0), 0.6
        obs = [sw.Ellipse(ctr, ax, angle=ang)]
        P = shell_points(rng, ctr, 0.0, 1400.0, 4000)
        P = P[implicit(ctr, ax[0], ax[1], ang, P) > 1.0]
        rho_lib = obs[0].distance(P)  # only to pick candidates; checked by the oracle below
        P = P[(rho_lib > 0.03 * RHO0) & (rho_lib < 0.94 * RHO0)][:60]
        rho = np.array([ellipse_boundary_distance(ctr, ax[0], ax[1], ang, p) for p in P])
        assert np.all((rho > 0.02 * RHO0) & (rho < 0.95 * RHO0))
    else:
        tri = np.array([[0.0, 0.0], [600.0, 50.0], [250.0, 500.0]])
        obs = [sw.Polygon(tri)]
        sp = SPolygon(tri)
        P = rng.uniform(-500, 1100, size=(4000, 2))
        d = shapely.distance(sp, shapely.points(P))
        keep = (d > 0.02 * RHO0) & (d < 0.95 * RHO0)
        # stay 1 ft away from the lines where the nearest feature switches edge <-> vertex
        for a, b in zip(tri, np.roll(tri, -1, axis=0), strict=True):
            t = (b - a) / np.linalg.norm(b - a)
            s = (P - a) @ t
            keep &= (np.abs(s) > 1.0) & (np.abs(s - np.linalg.norm(b - a)) > 1.0)
        P, rho = P[keep][:400], d[keep][:400]
    assert len(P) >= 50
    E, G = sw.obstacle_potential(P, obs, eta=ETA, influence=RHO0)
    if kind != "two_circles":
        assert np.allclose(E, khatib_energy(rho), rtol=1e-6, atol=0)
    h = 1e-4 * rho
    fd = fd_obstacle_gradient(P, obs, h)
    err = np.linalg.norm(G - fd, axis=1) / np.linalg.norm(fd, axis=1)
    assert err.max() < 1e-5


ELL_FAR = ((0.0, 0.0), (300.0, 100.0), 0.4)


@pytest.mark.parametrize(
    "shape,far",
    [
        (sw.Circle((0.0, 0.0), 100.0), lambda P: np.linalg.norm(P, axis=1) - 100.0),
        (
            sw.Polygon(HAND_MADE["U"]),
            lambda P: shapely.distance(SPolygon(HAND_MADE["U"]), shapely.points(P)),
        ),
        # lower bound: distance to the circumscribed circle of radius a
        (sw.Ellipse(*ELL_FAR), lambda P: np.linalg.norm(P, axis=1) - 300.0),
    ],
)
def test_khatib_exactly_zero_beyond_influence(shape, far):
    """Energy and gradient are exactly 0 for rho > rho0."""
    rng = np.random.default_rng(2)
    P = rng.uniform(-2500, 2500, size=(5000, 2))
    P = P[far(P) > RHO0 * (1 + 1e-9)]
    assert len(P) > 1000
    E, G = sw.obstacle_potential(P, [shape], eta=ETA, influence=RHO0)
    assert np.all(E == 0.0) and np.all(G == 0.0)


def test_khatib_zero_just_beyond_influence_of_ellipse():
    """Just past rho0 from an ellipse (dense-sampling rho) energy and gradient are exactly 0."""
    ctr, (a, b), ang = ELL_FAR
    rng = np.random.default_rng(12)
    th = rng.uniform(0, 2 * np.pi, 30)
    # boundary point + (rho0 * 1.001..1.05) along the outward normal: its rho is that offset
    L = np.c_[a * np.cos(th), b * np.sin(th)]
    n = np.c_[L[:, 0] / a**2, L[:, 1] / b**2]
    n /= np.linalg.norm(n, axis=1)[:, None]
    L = L + RHO0 * rng.uniform(1.001, 1.05, 30)[:, None] * n
    ca, sa = math.cos(ang), math.sin(ang)
    P = np.asarray(ctr) + np.c_[ca * L[:, 0] - sa * L[:, 1], sa * L[:, 0] + ca * L[:, 1]]
    rho = np.array([ellipse_boundary_distance(ctr, a, b, ang, p) for p in P])
    assert np.all(rho > RHO0)
    E, G = sw.obstacle_potential(P, [sw.Ellipse(*ELL_FAR)], eta=ETA, influence=RHO0)
    assert np.all(E == 0.0) and np.all(G == 0.0)
    # and 0.9 rho0 out along the same normals it is not zero (convex: same nearest point)
    B = ellipse_xy(ctr, a, b, ang, th)
    u = (P - B) / np.linalg.norm(P - B, axis=1)[:, None]
    E2, _ = sw.obstacle_potential(
        B + 0.9 * RHO0 * u, [sw.Ellipse(*ELL_FAR)], eta=ETA, influence=RHO0
    )
    assert np.allclose(E2, khatib_energy(0.9 * RHO0), rtol=1e-6)


def test_khatib_influence_and_eta_parameters_are_used():
    """A different eta and rho0 give eq. 33 with those values (and zero beyond the new rho0)."""
    circ = sw.Circle((0.0, 0.0), 50.0)
    rho = np.array([10.0, 80.0, 149.0, 151.0, 500.0])
    P = np.c_[50.0 + rho, np.zeros_like(rho)]
    E, G = sw.obstacle_potential(P, [circ], eta=3e8, influence=150.0)
    assert np.allclose(E, khatib_energy(rho, 3e8, 150.0), rtol=1e-12, atol=0)
    assert np.allclose(G[:, 0], -khatib_push(rho, 3e8, 150.0), rtol=1e-12, atol=0)
    assert np.all(G[:, 1] == 0.0)


def _check_capped_outward(G, outward):
    """Finite, of the capped magnitude, and with -G along the outward direction."""
    assert np.all(np.isfinite(G))
    mag = np.linalg.norm(G, axis=1)
    assert np.allclose(mag, CAP, rtol=1e-9)
    push = -G / mag[:, None]
    assert np.all(np.einsum("ij,ij->i", push, outward) > 1 - 1e-9)


def test_khatib_inside_and_on_circle_is_finite_and_outward():
    """Inside, on the boundary and very near a circle the push is finite, capped and outward."""
    c, r = np.array([100.0, 100.0]), 200.0
    rng = np.random.default_rng(5)
    ang = rng.uniform(0, 2 * np.pi, 500)
    rad = np.r_[rng.uniform(1.0, r, 300), np.full(100, r), rng.uniform(r, r + 0.01 * RHO0, 100)]
    P = c + np.c_[rad * np.cos(ang), rad * np.sin(ang)]
    E, G = sw.obstacle_potential(P, [sw.Circle(c, r)], eta=ETA, influence=RHO0)
    assert np.all(np.isfinite(E)) and np.all(E > 0)
    out = (P - c) / np.linalg.norm(P - c, axis=1)[:, None]
    _check_capped_outward(G, out)
    # the centre itself: finite and non-zero (any direction is outward there)
    E0, G0 = sw.obstacle_potential(c[None, :], [sw.Circle(c, r)], eta=ETA, influence=RHO0)
    assert np.isfinite(E0[0]) and np.all(np.isfinite(G0))
    assert abs(np.linalg.norm(G0[0]) - CAP) <= 1e-9 * CAP


def test_khatib_inside_polygon_pushes_toward_nearest_edge():
    """Inside a concave polygon the push is capped and points toward the nearest boundary."""
    verts = np.asarray(HAND_MADE["comb"], float)
    sp = SPolygon(verts)
    rng = np.random.default_rng(6)
    P = rng.uniform(0, 700, size=(3000, 2))
    P = P[shapely.contains_xy(sp, P[:, 0], P[:, 1])]
    d = boundary_distance_oracle(sp, P)
    P, d = P[d > 1e-3], d[d > 1e-3]
    E, G = sw.obstacle_potential(P, [sw.Polygon(verts)], eta=ETA, influence=RHO0)
    assert np.all(np.isfinite(E)) and np.all(np.isfinite(G))
    mag = np.linalg.norm(G, axis=1)
    assert np.allclose(mag, CAP, rtol=1e-9)
    u = -G / mag[:, None]
    s = 0.5 * d
    assert np.abs(boundary_distance_oracle(sp, P + s[:, None] * u) - (d - s)).max() < 1e-6


def test_khatib_on_polygon_boundary_and_vertices_is_finite():
    """Exactly on polygon edges and vertices the push is finite, capped and leaves the polygon."""
    verts = np.asarray(HAND_MADE["U"], float)
    sp = SPolygon(verts)
    mids = 0.5 * (verts + np.roll(verts, -1, axis=0))
    P = np.vstack([verts, mids])
    E, G = sw.obstacle_potential(P, [sw.Polygon(verts)], eta=ETA, influence=RHO0)
    assert np.all(np.isfinite(E)) and np.all(np.isfinite(G))
    mag = np.linalg.norm(G, axis=1)
    assert np.allclose(mag, CAP, rtol=1e-9)
    # a small step along the push never goes into the interior, and from an edge's
    # midpoint (unique normal) it leaves the closed polygon
    Q = P - 1e-3 * G / mag[:, None]
    assert not np.any(shapely.contains_xy(sp, Q[:, 0], Q[:, 1]))
    Qm = Q[len(verts) :]
    assert not np.any(shapely.intersects_xy(sp, Qm[:, 0], Qm[:, 1]))


def test_khatib_inside_ellipse_is_finite_and_outward():
    """Inside an ellipse (incl. its centre) the push is finite, capped and leaves it."""
    ctr, ax, ang = (0.0, 0.0), (600.0, 200.0), 0.8
    rng = np.random.default_rng(7)
    P = rng.uniform(-600, 600, size=(3000, 2))
    P = P[implicit(ctr, ax[0], ax[1], ang, P) < 0.98][:300]
    P = np.vstack([P, [ctr]])
    E, G = sw.obstacle_potential(P, [sw.Ellipse(ctr, ax, angle=ang)], eta=ETA, influence=RHO0)
    assert np.all(np.isfinite(E)) and np.all(np.isfinite(G))
    mag = np.linalg.norm(G, axis=1)
    assert np.allclose(mag, CAP, rtol=1e-9)
    u = -G / mag[:, None]
    # moving along u by the oracle boundary distance reaches the boundary (u points at a
    # nearest boundary point)
    for p, ui in zip(P[::15], u[::15], strict=True):
        dref = ellipse_boundary_distance(ctr, ax[0], ax[1], ang, p)
        assert abs(implicit(ctr, ax[0], ax[1], ang, (p + dref * ui)[None])[0] - 1.0) < 1e-5


@pytest.mark.parametrize(
    "axes,ang",
    [
        ((3000.0, 1000.0), 0.5),
        ((400.0, 900.0), 0.3),
        ((900.0, 400.0), -2.0),
        ((3000.0, 1000.0), 0.0),
    ],
)
def test_khatib_inside_ellipse_on_its_axes_is_finite_and_outward(axes, ang):
    """Inside a (rotated) ellipse, on its major and minor axes, the push is finite and outward."""
    a, b = axes
    ctr = (10.0, 20.0)
    ca, sa = math.cos(ang), math.sin(ang)
    t = np.linspace(-0.9, 0.9, 19)
    L = np.vstack([np.c_[t * a, 0 * t], np.c_[0 * t, t * b]])
    P = np.asarray(ctr) + np.c_[ca * L[:, 0] - sa * L[:, 1], sa * L[:, 0] + ca * L[:, 1]]
    E, G = sw.obstacle_potential(P, [sw.Ellipse(ctr, axes, angle=ang)], eta=ETA, influence=RHO0)
    finite = np.isfinite(G).all(axis=1) & np.isfinite(E)
    assert finite.all(), L[~finite].tolist()
    mag = np.linalg.norm(G, axis=1)
    assert np.allclose(mag, CAP, rtol=1e-9)
    u = -G / mag[:, None]
    for p, ui in zip(P, u, strict=True):
        dref = ellipse_boundary_distance(ctr, a, b, ang, p)
        assert abs(implicit(ctr, a, b, ang, (p + dref * ui)[None])[0] - 1.0) < 1e-5


# ----------------------------------------------------------------------------------
# degenerate input
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "make,pattern",
    [
        (lambda: sw.Circle((0.0, 0.0), 0.0), r"radius"),
        (lambda: sw.Circle((0.0, 0.0), -5.0), r"radius"),
        (lambda: sw.Circle((0.0, 0.0), np.nan), r"radius|finite|nan"),
        (lambda: sw.Circle((np.nan, 0.0), 5.0), r"finite|nan"),
        (lambda: sw.Circle((0.0, np.inf), 5.0), r"finite|inf"),
        (lambda: sw.Polygon([[0, 0], [1, 0]]), r"3|three|vert"),
        (lambda: sw.Polygon([[0, 0], [1, 1], [1, 0], [0, 1]]), r"simple|intersect|cross"),
        (lambda: sw.Polygon([[0, 0], [4, 4], [4, 0], [2, 3], [0, 4]]), r"simple|intersect|cross"),
        (
            lambda: sw.Polygon([[0, 0], [1, 1], [2, 2]]),
            r"collinear|degenerate|area|overlap|fold|simple",
        ),
        (
            lambda: sw.Polygon([[0, 0], [1, 0], [2, 0], [3, 0]]),
            r"collinear|degenerate|area|overlap|fold|simple",
        ),
        (lambda: sw.Polygon([[0, 0], [1, np.nan], [1, 1]]), r"finite|nan"),
        (lambda: sw.Ellipse((0.0, 0.0), (0.0, 1.0)), r"axis|axes"),
        (lambda: sw.Ellipse((0.0, 0.0), (10.0, 0.0)), r"axis|axes"),
        (lambda: sw.Ellipse((0.0, 0.0), (10.0, -3.0)), r"axis|axes"),
        (lambda: sw.Ellipse((np.nan, 0.0), (10.0, 3.0)), r"finite|nan"),
        (lambda: sw.Ellipse((0.0, 0.0), (10.0, 3.0), angle=np.nan), r"angle|finite|nan"),
    ],
)
def test_degenerate_shapes_rejected_with_message(make, pattern):
    """Degenerate shapes raise ScenarioError (a ValueError) whose message names the problem."""
    with pytest.raises(sw.ScenarioError, match="(?i)" + pattern) as ei:
        make()
    assert isinstance(ei.value, ValueError)


def test_bad_query_points_rejected():
    """Queries of the wrong shape or with NaN raise ValueError, never return NaN."""
    shapes = [sw.Circle((0, 0), 1.0), sw.Polygon(HAND_MADE["L"]), sw.Ellipse((0, 0), (2, 1))]
    for s in shapes:
        for bad in (np.zeros((3, 3)), np.zeros(4), np.array([[0.0, np.nan]])):
            for call in (s.distance, s.closest_points, s.contains, s.normals):
                with pytest.raises(ValueError):
                    call(bad)
            with pytest.raises(ValueError):
                sw.obstacle_potential(bad, [s])
    with pytest.raises(ValueError):
        sw.obstacle_potential(np.zeros((2, 2)), [shapes[0]], eta=-1.0)
    with pytest.raises(ValueError):
        sw.obstacle_potential(np.zeros((2, 2)), [shapes[0]], influence=0.0)


def test_query_layouts_accepted():
    """Lists, Fortran, strided and int query arrays give the C-contiguous answer."""
    poly = sw.Polygon(HAND_MADE["comb"])
    Pi = np.random.default_rng(8).integers(-100, 800, size=(50, 2))
    P = Pi.astype(float)
    ref = poly.distance(P)
    big = np.zeros((100, 4))
    big[::2, 1::2] = P
    for Q in (P.tolist(), np.asfortranarray(P), big[::2, 1::2], Pi):
        assert np.array_equal(poly.distance(Q), ref)
        assert np.array_equal(poly.closest_points(Q), poly.closest_points(P))


# ----------------------------------------------------------------------------------
# the kinematic swarm with obstacles
# ----------------------------------------------------------------------------------
def _swarm_start(n=6, spacing=100.0, center=(0.0, 0.0)):
    """A small hexagonal-ish starting cluster."""
    ang = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.asarray(center) + spacing * np.c_[np.cos(ang), np.sin(ang)]


@pytest.mark.parametrize("offset", [0.0, 60.0])
def test_swarm_commanded_into_circle_never_enters(offset):
    """A swarm driven straight at a circle (eta=3e8, rho0=400) never gets inside it."""
    c, r = np.array([2500.0, offset]), 500.0
    X0 = _swarm_start()
    pot = sw.SwarmPotential.with_spacing(150.0, c1=0.01, c3=2000.0)
    traj = sw.aggregate(
        X0,
        pot,
        v_cmd=(60.0, 0.0),
        dt=0.02,
        steps=5000,
        obstacles=[sw.Circle(c, r)],
        eta=3e8,
        influence=400.0,
    )
    traj = np.asarray(getattr(traj, "positions", traj))
    assert traj.shape == (5001, 6, 2)
    assert np.all(np.isfinite(traj))
    rho = np.linalg.norm(traj - c, axis=-1) - r
    assert rho.min() > 0.0
    # not vacuous: the swarm did reach the influence zone
    assert rho.min() < RHO0


@pytest.mark.parametrize("which", ["ellipse", "U"])
def test_swarm_commanded_into_other_obstacles_never_enters(which):
    """The same holds for an ellipse and for a concave U facing the swarm."""
    X0 = _swarm_start(center=(0.0, 200.0))
    pot = sw.SwarmPotential.with_spacing(120.0, c1=0.01, c3=2000.0)
    if which == "ellipse":
        ctr, ax, ang = (2500.0, 200.0), (300.0, 900.0), 0.2
        obs = sw.Ellipse(ctr, ax, angle=ang)
        inside = lambda X: implicit(ctr, ax[0], ax[1], ang, X) <= 1.0  # noqa: E731
    else:
        U = np.asarray(HAND_MADE["U"], float) * 2.0
        U = np.c_[2000.0 + (800.0 - U[:, 1]), U[:, 0] - 300.0]  # pocket opens toward -x
        sp = SPolygon(U)
        obs = sw.Polygon(U)
        inside = lambda X: shapely.intersects_xy(sp, X[:, 0], X[:, 1])  # noqa: E731
    traj = sw.aggregate(
        X0, pot, v_cmd=(60.0, 0.0), dt=0.02, steps=5000, obstacles=[obs], eta=3e8, influence=400.0
    )
    traj = np.asarray(getattr(traj, "positions", traj))
    assert np.all(np.isfinite(traj))
    flat = traj.reshape(-1, 2)
    assert not np.any(inside(flat))
    assert obs.distance(flat).min() < RHO0


def test_a_point_beyond_the_world_is_named_in_short_form():
    """Third hostile review: a point out of range was printed as its full 301-digit
    decimal expansion (Circle.distance([[1e300, 0]])). The message shows 1e300."""
    with pytest.raises(sw.ScenarioError) as e:
        sw.Circle((0.0, 0.0), 1.0).distance([[1e300, 0.0]])
    assert "1e300" in str(e.value) and len(str(e.value)) < 100
