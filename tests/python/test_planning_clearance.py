"""Segment distances for the planner (``_core.SegmentField``, ``planning.clearance``)
against shapely, and the broad phase's cap."""

import math

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from shapely import affinity
from shapely.geometry import LineString, Point
from shapely.geometry import Polygon as ShPolygon
from swarmsmc._core import SegmentField
from swarmsmc.planning.clearance import Field

QUAD = 512  # shapely circles: 2048-gons, inscribed (distance high by <= r * 1.2e-6)


def to_shapely(shape):
    if isinstance(shape, sw.Circle):
        return Point(shape.center).buffer(shape.radius, quad_segs=QUAD)
    if isinstance(shape, sw.Polygon):
        return ShPolygon(np.asarray(shape.vertices))
    a, b = shape.semi_axes
    g = affinity.scale(Point(0, 0).buffer(1.0, quad_segs=QUAD), a, b, origin=(0, 0))
    g = affinity.rotate(g, shape.angle, origin=(0, 0), use_radians=True)
    return affinity.translate(g, *shape.center)


SHAPES = [
    sw.Circle((0.0, 0.0), 1000.0),
    sw.Polygon([[3000, 0], [6000, 0], [6000, 3000], [4500, 800], [3000, 3000]]),  # concave
    sw.Ellipse((-4000.0, 2000.0), (2500.0, 600.0), 0.6),
    sw.Polygon([[-2000, -5000], [2000, -5000], [0, -3000]]),
]


def random_segments(rng, m):
    a = rng.uniform(-8000, 8000, (m, 2))
    b = a + rng.normal(0, 3000, (m, 2))
    return a, b


def test_segment_distances_match_shapely():
    """Every segment-shape distance is within round-off below shapely's, and close to it
    (0 when the segment crosses the shape)."""
    rng = np.random.default_rng(7)
    a, b = random_segments(rng, 400)
    d = SegmentField(SHAPES).distances(a, b, np.full(len(SHAPES), 1e300))
    assert d.shape == (400, len(SHAPES))
    for k, s in enumerate(SHAPES):
        g = to_shapely(s)
        ref = shapely.distance(g, shapely.linestrings(np.stack([a, b], axis=1)))
        slack = 2e-6 * max(s.aabb()[1][0] - s.aabb()[0][0], 1.0)
        assert np.all(d[:, k] <= ref + 1e-6 * (1 + ref)), s  # a lower bound of the truth
        assert np.all(d[:, k] >= ref - slack - 1e-6 * ref), s
        crossing = ref == 0.0
        assert np.all(d[crossing, k] == 0.0)
    assert (d == 0.0).any() and (d > 0.0).any()


def test_broad_phase_reads_the_cutoff_beyond_it():
    """Pairs whose boxes are at least the cutoff apart read the cutoff; nearer pairs are
    measured (capped at the cutoff)."""
    rng = np.random.default_rng(8)
    a, b = random_segments(rng, 300)
    cut = np.array([200.0, 500.0, 50.0, 1000.0])
    capped = SegmentField(SHAPES).distances(a, b, cut)
    full = SegmentField(SHAPES).distances(a, b, np.full(4, 1e300))
    np.testing.assert_array_equal(capped, np.minimum(full, cut))


def test_point_segments_and_bad_input():
    """A zero-length segment is a point (its distance is the point distance); a ragged
    batch or a negative cutoff is a ScenarioError."""
    p = np.array([[2500.0, 100.0], [-4000.0, 2000.0]])
    d = SegmentField(SHAPES).distances(p, p, np.full(4, 1e300))
    for k, s in enumerate(SHAPES):
        np.testing.assert_allclose(d[:, k], s.distance(p), rtol=2e-7, atol=1e-9)
    with pytest.raises(sw.ScenarioError, match="B: must have as many rows"):
        SegmentField(SHAPES).distances(p, p[:1], np.ones(4))
    with pytest.raises(sw.ScenarioError, match="cutoff"):
        SegmentField(SHAPES).distances(p, p, -np.ones(4))
    with pytest.raises(sw.ScenarioError, match="cutoff"):
        SegmentField(SHAPES).distances(p, p, np.ones(3))
    with pytest.raises(sw.ScenarioError, match="obstacles"):
        SegmentField([1, 2])


def test_field_requirements_and_checks():
    """Field: hard shapes first, the need per family, keeps/blocked/penalty_class."""
    f = Field(SHAPES[:2], SHAPES[2:], ["c", "p"], ["e", "t"], 300.0, 700.0, 1e5)
    np.testing.assert_array_equal(f.need, [300, 300, 700, 700])
    assert f.names == ["c", "p", "e", "t"]
    d = np.array([[300.0, 5000, 700, 900], [299.0, 5000, 700, 900], [0.0, 1, 0, 900]])
    np.testing.assert_array_equal(f.keeps(d, f.need), [True, False, False])
    np.testing.assert_array_equal(f.blocked(d), [False, False, True])
    nh, ns, ins = f.penalty_class(d)
    np.testing.assert_array_equal(nh, [False, True, True])
    np.testing.assert_array_equal(ns, [False, False, True])
    np.testing.assert_array_equal(ins, [False, False, True])
    seg = f.segments([[0.0, 1500.0]], [[0.0, 2000.0]])
    assert seg[0, 0] == pytest.approx(300.0)  # capped at its need (true 500)
    assert math.isclose(f.points([[0.0, 1500.0]])[0, 0], 500.0)
    assert LineString([(0, 1500), (0, 2000)]).distance(to_shapely(SHAPES[0])) > 300
