"""The Python 3-D shapes (sw.Sphere, sw.Cuboid, sw.Cylinder, sw.Prism) against oracles
that are not swarmsmc's: closed forms for the sphere and the cylinder, shapely for prism
footprints (outside: the hypot of shapely's 2-D distance and the vertical gap; inside:
the least of shapely's boundary distance and the distances to floor and ceiling), and
dense sampling of the faces of a yawed cuboid. Then the API: one point or (M, 3) rows,
read-only attributes, repr, and bad arguments."""

import math

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon as SPolygon

RNG_SEED = 20270


def cloud(rng, lo, hi, m=400):
    """`m` points uniform in the box [lo, hi] (3-vectors)."""
    return rng.uniform(lo, hi, size=(m, 3))


# ----------------------------------------------------------------------------------
# sphere: closed form
# ----------------------------------------------------------------------------------
def test_sphere_matches_the_closed_form():
    """ρ = max(‖p − c‖ − r, 0), sd = ‖p − c‖ − r, the nearest point c + r·u, contains."""
    rng = np.random.default_rng(RNG_SEED)
    c, r = np.array([100.0, -200.0, 3000.0]), 750.0
    s = sw.Sphere(c, r)
    P = cloud(rng, c - 2 * r, c + 2 * r)
    q = np.linalg.norm(P - c, axis=1)
    np.testing.assert_allclose(s.distance(P), np.maximum(q - r, 0.0), atol=1e-9)
    np.testing.assert_allclose(s.signed_distance(P), q - r, atol=1e-9)
    np.testing.assert_array_equal(s.contains(P), q <= r)
    u = (P - c) / q[:, None]
    np.testing.assert_allclose(s.closest_points(P), c + r * u, atol=1e-9)
    # Outward at the nearest boundary point, from outside and from inside alike.
    np.testing.assert_allclose(s.normals(P), u, atol=1e-12)
    assert (q > r).any() and (q < r).any()


def test_sphere_project_one_point():
    """project(p): the nearest boundary point as a (3,) array and the inside flag."""
    s = sw.Sphere([0.0, 0.0, 0.0], 10.0)
    closest, inside = s.project([30.0, 0.0, 40.0])
    assert isinstance(closest, np.ndarray) and closest.shape == (3,)
    np.testing.assert_allclose(closest, [6.0, 0.0, 8.0], atol=1e-12)
    assert inside is False
    closest, inside = s.project([0.0, 0.0, 1.0])
    np.testing.assert_allclose(closest, [0.0, 0.0, 10.0], atol=1e-12)
    assert inside is True


# ----------------------------------------------------------------------------------
# cylinder: closed form in the (radial, z) half-plane
# ----------------------------------------------------------------------------------
def cylinder_oracle(P, axis, r, z0, z1):
    q = np.hypot(P[:, 0] - axis[0], P[:, 1] - axis[1])
    z = P[:, 2]
    dr = np.maximum(q - r, 0.0)
    dz = np.maximum(np.maximum(z0 - z, z - z1), 0.0)
    inside = (q <= r) & (z0 <= z) & (z <= z1)
    depth = np.minimum(np.minimum(r - q, z - z0), z1 - z)
    return np.hypot(dr, dz), np.where(inside, -depth, np.hypot(dr, dz)), inside


def test_cylinder_matches_the_closed_form():
    """Distance, signed distance and containment of a vertical cylinder."""
    rng = np.random.default_rng(RNG_SEED + 1)
    axis, r, z0, z1 = (5000.0, -3000.0), 400.0, 200.0, 2500.0
    cyl = sw.Cylinder(axis, r, z0, z1)
    P = cloud(rng, [4000.0, -4000.0, -1000.0], [6000.0, -2000.0, 4000.0])
    d, sd, inside = cylinder_oracle(P, axis, r, z0, z1)
    np.testing.assert_allclose(cyl.distance(P), d, atol=1e-7)
    np.testing.assert_allclose(cyl.signed_distance(P), sd, atol=1e-7)
    np.testing.assert_array_equal(cyl.contains(P), inside)
    assert inside.any() and (~inside).any()


# ----------------------------------------------------------------------------------
# prism: shapely footprints
# ----------------------------------------------------------------------------------
def prism_oracle(poly, z0, z1, P):
    """(ρ, signed distance) of the prism poly × [z0, z1] from shapely."""
    d, sd = [], []
    for x, y, z in P:
        pt = SPoint(x, y)
        h = poly.distance(pt)
        v = max(z0 - z, z - z1, 0.0)
        if poly.covers(pt) and v == 0.0:
            d.append(0.0)
            sd.append(-min(poly.exterior.distance(pt), z - z0, z1 - z))
        else:
            d.append(math.hypot(h, v))
            sd.append(math.hypot(h, v))
    return np.array(d), np.array(sd)


FOOTPRINTS = {
    "triangle": [[0.0, 0.0], [1000.0, 0.0], [300.0, 800.0]],
    "L": [[0, 0], [300, 0], [300, 100], [100, 100], [100, 400], [0, 400]],
    "U": [[0, 0], [500, 0], [500, 400], [400, 400], [400, 100], [100, 100], [100, 400], [0, 400]],
}


@pytest.mark.parametrize("name", sorted(FOOTPRINTS))
def test_polygon_prism_matches_shapely(name):
    """A convex or concave polygon prism: distance and signed distance from shapely."""
    v = np.asarray(FOOTPRINTS[name], dtype=float)
    z0, z1 = -50.0, 300.0
    pr = sw.Prism(sw.Polygon(v), z0, z1)
    rng = np.random.default_rng(RNG_SEED + len(v))
    lo, hi = v.min(0) - 200.0, v.max(0) + 200.0
    P = cloud(rng, [lo[0], lo[1], z0 - 300.0], [hi[0], hi[1], z1 + 300.0], m=600)
    d, sd = prism_oracle(SPolygon(v), z0, z1, P)
    np.testing.assert_allclose(pr.distance(P), d, atol=1e-7)
    np.testing.assert_allclose(pr.signed_distance(P), sd, atol=1e-7)
    np.testing.assert_array_equal(pr.contains(P), sd <= 0)
    assert (sd < 0).any() and (sd > 0).any()


def test_ellipse_prism_matches_shapely_within_its_resolution():
    """An ellipse footprint against shapely's polygonised ellipse (to its chord error)."""
    a, b, ang = 600.0, 250.0, 0.6
    ell = shapely.affinity.rotate(
        shapely.affinity.scale(SPoint(0.0, 0.0).buffer(1.0, quad_segs=512), a, b),
        ang,
        use_radians=True,
    )
    ell = shapely.affinity.translate(ell, 1000.0, 2000.0)
    tol = a * (1.0 - math.cos(math.pi / 2048)) * 4 + 1e-6  # chord sag, with room
    pr = sw.Prism(sw.Ellipse([1000.0, 2000.0], [a, b], ang), 0.0, 900.0)
    rng = np.random.default_rng(RNG_SEED + 7)
    P = cloud(rng, [200.0, 1200.0, -400.0], [1800.0, 2800.0, 1300.0], m=500)
    d, sd = prism_oracle(ell, 0.0, 900.0, P)
    np.testing.assert_allclose(pr.distance(P), d, atol=tol)
    np.testing.assert_allclose(pr.signed_distance(P), sd, atol=tol)


def test_circle_prism_is_the_cylinder():
    """A circle prism and the cylinder of the same axis, radius, floor and ceiling agree."""
    rng = np.random.default_rng(RNG_SEED + 3)
    P = cloud(rng, [-900.0, -900.0, -500.0], [900.0, 900.0, 1500.0])
    pr = sw.Prism(sw.Circle([10.0, 20.0], 500.0), 0.0, 1000.0)
    d, sd, _ = cylinder_oracle(P, (10.0, 20.0), 500.0, 0.0, 1000.0)
    np.testing.assert_allclose(pr.distance(P), d, atol=1e-7)
    np.testing.assert_allclose(pr.signed_distance(P), sd, atol=1e-7)


# ----------------------------------------------------------------------------------
# cuboid: dense samples of its faces
# ----------------------------------------------------------------------------------
def cuboid_surface(center, size, angle_deg, k=61):
    """Points on the six faces of the yawed box, on a k×k grid per face, and the grid
    spacing."""
    h = np.asarray(size) / 2.0
    t = np.linspace(-1.0, 1.0, k)
    u, w = np.meshgrid(t, t)
    u, w = u.ravel(), w.ravel()
    faces = []
    for axis in range(3):
        others = [i for i in range(3) if i != axis]
        for sign in (-1.0, 1.0):
            f = np.zeros((len(u), 3))
            f[:, axis] = sign
            f[:, others[0]], f[:, others[1]] = u, w
            faces.append(f * h)
    local = np.vstack(faces)
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return local @ R.T + np.asarray(center), float(2 * h.max() / (k - 1))


def test_yawed_cuboid_matches_dense_face_samples():
    """|distance to the boundary| equals the distance to the nearest face sample, to
    the sampling resolution; inside ⇔ the point is within the box in its own frame."""
    center, size, angle = (2000.0, -1000.0, 500.0), (800.0, 300.0, 400.0), 35.0
    box = sw.Cuboid(center, size, angle)
    surf, step = cuboid_surface(center, size, angle)
    rng = np.random.default_rng(RNG_SEED + 4)
    P = cloud(rng, np.subtract(center, 700.0), np.add(center, 700.0), m=300)
    near = np.array([np.min(np.linalg.norm(surf - p, axis=1)) for p in P])
    sd = box.signed_distance(P)
    assert np.all(np.abs(np.abs(sd) - near) <= step * math.sqrt(2) / 2 + 1e-9)
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    d = P - center
    local = np.c_[c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]]
    inside = np.all(np.abs(local) <= np.asarray(size) / 2, axis=1)
    np.testing.assert_array_equal(box.contains(P), inside)
    np.testing.assert_array_equal(box.distance(P) == 0.0, inside)
    assert inside.any() and (~inside).any()


def test_cuboid_angle_is_degrees():
    """angle_deg = 90 swaps the box's x and y extents."""
    a = sw.Cuboid([0.0, 0.0, 0.0], [1000.0, 100.0, 50.0], 90.0).aabb()
    np.testing.assert_allclose(a, ((-50.0, -500.0, -25.0), (50.0, 500.0, 25.0)), atol=1e-9)


# ----------------------------------------------------------------------------------
# the API
# ----------------------------------------------------------------------------------
SHAPES = {
    "sphere": lambda: sw.Sphere([0.0, 0.0, 100.0], 50.0),
    "cuboid": lambda: sw.Cuboid([0.0, 0.0, 100.0], [100.0, 60.0, 40.0], 20.0),
    "cylinder": lambda: sw.Cylinder([0.0, 0.0], 50.0, 0.0, 200.0),
    "prism": lambda: sw.Prism(sw.Polygon([[0, 0], [100, 0], [0, 100]]), 0.0, 200.0),
}


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_one_point_and_rows_agree(name):
    """A single [x, y, z] gives scalars (a (3,) array); (M, 3) rows give arrays."""
    s = SHAPES[name]()
    P = np.array([[10.0, 5.0, 90.0], [400.0, -300.0, 50.0], [0.0, 0.0, 500.0]])
    d, sd, inside = s.distance(P), s.signed_distance(P), s.contains(P)
    assert d.shape == (3,) and inside.dtype == bool
    assert s.closest_points(P).shape == (3, 3) and s.normals(P).shape == (3, 3)
    for k, p in enumerate(P):
        assert isinstance(s.distance(p), float) and s.distance(p) == d[k]
        assert s.signed_distance(list(p)) == sd[k]
        assert s.contains(p) is bool(inside[k])
        np.testing.assert_array_equal(s.closest_points(p), s.closest_points(P)[k])
        np.testing.assert_array_equal(s.normals(p), s.normals(P)[k])
        closest, ins = s.project(p)
        np.testing.assert_array_equal(closest, s.closest_points(P)[k])
        assert ins is bool(inside[k])
    assert s.distance(np.zeros((0, 3))).shape == (0,)


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_aabb_holds_every_inside_point(name):
    """aabb() is ((xmin, ymin, zmin), (xmax, ymax, zmax)) and holds the solid."""
    s = SHAPES[name]()
    lo, hi = map(np.asarray, s.aabb())
    assert lo.shape == (3,) and np.all(lo < hi)
    rng = np.random.default_rng(RNG_SEED + 9)
    P = cloud(rng, lo - 100.0, hi + 100.0, m=2000)
    inside = P[s.contains(P)]
    assert len(inside) > 0
    assert np.all(inside >= lo - 1e-9) and np.all(inside <= hi + 1e-9)


def test_attributes_read_only_and_repr():
    """center, radius, size, angle_deg, floor, ceiling, shape read back; none is writable."""
    s = sw.Sphere([1.0, 2.0, 3.0], 4.0)
    assert s.center == (1.0, 2.0, 3.0) and s.radius == 4.0
    assert repr(s) == "Sphere(center=(1, 2, 3), radius=4)"
    b = sw.Cuboid([0.0, 0.0, 0.0], [2.0, 4.0, 6.0], angle_deg=30.0)
    assert b.size == (2.0, 4.0, 6.0) and b.angle_deg == 30.0
    assert "size=(2, 4, 6)" in repr(b)
    c = sw.Cylinder([5.0, 6.0], 2.0, -1.0, 7.0)
    assert (c.center, c.radius, c.floor, c.ceiling) == ((5.0, 6.0), 2.0, -1.0, 7.0)
    p = sw.Prism(sw.Circle([0.0, 0.0], 3.0), 1.0, 2.0)
    assert isinstance(p.shape, sw.Circle) and p.shape.radius == 3.0
    assert (p.floor, p.ceiling) == (1.0, 2.0)
    assert repr(p).startswith("Prism(Circle(") and "ceiling=2" in repr(p)
    for obj, attr in [(s, "radius"), (s, "center"), (b, "size"), (c, "floor"), (p, "shape")]:
        with pytest.raises(AttributeError):
            setattr(obj, attr, 1.0)


@pytest.mark.parametrize(
    ("make", "key"),
    [
        (lambda: sw.Sphere([0.0, 0.0], 1.0), "center"),
        (lambda: sw.Sphere([0.0, 0.0, 0.0, 0.0], 1.0), "center"),
        (lambda: sw.Sphere([0.0, 0.0, 0.0], -1.0), "radius"),
        (lambda: sw.Sphere([0.0, 0.0, 0.0], float("nan")), "radius"),
        (lambda: sw.Sphere([0.0, float("nan"), 0.0], 1.0), "center"),
        (lambda: sw.Sphere(["a", "b", "c"], 1.0), "center"),
        (lambda: sw.Cuboid([0.0, 0.0, 0.0], [1.0, 0.0, 1.0]), "size[1]"),
        (lambda: sw.Cuboid([0.0, 0.0, 0.0], [1.0, 1.0]), "size"),
        (lambda: sw.Cuboid([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], float("inf")), "angle_deg"),
        (lambda: sw.Cylinder([0.0, 0.0, 0.0], 1.0, 0.0, 1.0), "center"),
        (lambda: sw.Cylinder([0.0, 0.0], 0.0, 0.0, 1.0), "radius"),
        (lambda: sw.Cylinder([0.0, 0.0], 1.0, 5.0, 5.0), "ceiling"),
        (lambda: sw.Cylinder([0.0, 0.0], 1.0, 5.0, 2.0), "ceiling"),
        (lambda: sw.Prism(sw.Circle([0.0, 0.0], 1.0), 3.0, 1.0), "ceiling"),
        (lambda: sw.Prism(sw.Circle([0.0, 0.0], 1.0), float("nan"), 1.0), "floor"),
        (lambda: sw.Prism(sw.Sphere([0.0, 0.0, 0.0], 1.0), 0.0, 1.0), "shape"),
    ],
)
def test_bad_arguments_name_the_argument(make, key):
    """Invalid arguments raise ScenarioError (a ValueError) naming the argument."""
    with pytest.raises(sw.ScenarioError) as info:
        make()
    assert str(info.value).startswith(f"{key}: "), str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "P",
    [[1.0, 2.0], np.zeros((4, 2)), np.zeros((2, 3, 3)), [[0.0, 0.0, np.nan]], [0.0, 0.0, 1e13]],
)
def test_bad_query_points(P):
    """A query that is not [x, y, z] or (M, 3) finite rows is refused, naming P."""
    s = sw.Sphere([0.0, 0.0, 0.0], 1.0)
    with pytest.raises(sw.ScenarioError, match=r"^P: "):
        s.distance(P)


def test_bool_radius_is_a_type_error():
    """A bool is not a length (as for the 2-D shapes)."""
    with pytest.raises(TypeError):
        sw.Sphere([0.0, 0.0, 0.0], True)


def test_exported():
    """The four classes are in swarmsmc's public API."""
    for name in ("Sphere", "Cuboid", "Cylinder", "Prism"):
        assert name in sw.__all__ and getattr(sw, name) is getattr(sw._core, name)
