"""The planner's parts alone: roadmap (Voronoi), search (A*), smoothing (corners, arcs,
certification, shortcuts), each against an independent oracle."""

import math

import numpy as np
import pytest
import swarmsmc as sw
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree
from swarmsmc.planning import roadmap
from swarmsmc.planning.clearance import Field
from swarmsmc.planning.search import astar
from swarmsmc.planning.smoothing import arc_chords, certify, corners, shortcut, tighten

LO, HI = np.array([0.0, 0.0]), np.array([20000.0, 20000.0])


def test_voronoi_edges_are_equidistant_from_their_two_sites_owners():
    """Each roadmap edge's midpoint is (about) as far from the samples of one owner as
    from those of the other: it runs between them (checked with a KD-tree of the sites)."""
    shapes = [
        sw.Circle((6000.0, 10000.0), 2000.0),
        sw.Polygon([[12000, 8000], [15000, 8000], [13000, 13000]]),
    ]
    xy, owner = roadmap.sites(shapes, LO, HI, 200.0)
    verts, rv, own = roadmap.voronoi_edges(xy, owner, LO, HI)
    assert np.all((verts[np.unique(rv)] >= LO - 1e-6) & (verts[np.unique(rv)] <= HI + 1e-6))
    assert len(np.unique(rv, axis=0)) == len(rv) and np.all(rv[:, 0] < rv[:, 1])
    mid = 0.5 * (verts[rv[:, 0]] + verts[rv[:, 1]])
    d, i = cKDTree(xy).query(mid, k=2)
    # The two nearest sites of a Voronoi edge's midpoint are the two it separates.
    assert np.allclose(d[:, 0], d[:, 1], rtol=1e-6, atol=1e-6)
    got = np.sort(owner[i], axis=1)
    assert np.mean(np.all(got == np.sort(own, axis=1), axis=1)) > 0.99
    between = (own[:, 0] != own[:, 1]) & (own.min(axis=1) >= 0)
    assert between.any()  # some edges run between the two shapes


def test_boundary_samples_lie_on_the_boundary():
    """Samples of a circle, polygon and ellipse are on the boundary, about `spacing` apart."""
    for s in (
        sw.Circle((0, 0), 1000),
        sw.Polygon([[0, 0], [3000, 0], [0, 2000]]),
        sw.Ellipse((5, 5), (2000, 500), 0.4),
    ):
        p = roadmap.boundary_samples(s, 100.0)
        assert np.abs(np.asarray(s.closest_points(p)) - p).max() < 0.05
        gaps = np.hypot(*np.diff(np.vstack([p, p[:1]]), axis=0).T)
        assert gaps.max() < 130.0 and abs(gaps.sum() - roadmap.perimeter(s)) < 1e-2 * gaps.sum()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_astar_equals_dijkstra(seed):
    """On random geometric graphs (costs = length x factor >= 1) A* finds Dijkstra's cost."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 1000, (300, 2))
    pairs = cKDTree(xy).query_pairs(90.0, output_type="ndarray")
    cost = np.hypot(*(xy[pairs[:, 1]] - xy[pairs[:, 0]]).T) * rng.choice(
        [1.0, 1.0, 11.0], len(pairs)
    )
    m = csr_matrix(
        (np.r_[cost, cost], (np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]])),
        shape=(300, 300),
    )
    ref = dijkstra(m, directed=False, indices=0)
    for dst in rng.integers(1, 300, 10):
        got = astar(300, pairs, cost, xy, 0, int(dst))
        if math.isinf(ref[dst]):
            assert got is None
            continue
        path, g = got
        assert g[dst] == pytest.approx(ref[dst], rel=1e-12)
        lookup = {tuple(sorted(p)): c for p, c in zip(pairs.tolist(), cost, strict=True)}
        assert sum(
            lookup[tuple(sorted(e))] for e in zip(path[:-1], path[1:], strict=True)
        ) == pytest.approx(ref[dst])


def test_arcs_are_the_arcs_round_path_flies():
    """arc_chords' points lie on round_path's samples, and corners() gives its radii."""
    w = np.array([[0.0, 0.0], [5000.0, 0.0], [6000.0, 3000.0], [2000.0, 5000.0], [2500.0, 9000.0]])
    for r in (300.0, 1500.0, 8000.0):
        dense = np.asarray(sw.round_path(w, r, 0.2))
        tree = cKDTree(dense)
        t, rad = corners(w, r)
        for k in range(1, len(w) - 1):
            pts, sag = arc_chords(w, k, float(t[k]), 20.0)
            assert tree.query(pts)[0].max() < 0.15
            mid = 0.5 * (pts[1:] + pts[:-1])  # chord midpoints are inside the arc by the sagitta
            assert tree.query(mid)[0].max() == pytest.approx(sag, abs=0.15)
            assert rad[k] <= r + 1e-9


def test_certify_is_a_lower_bound_of_brute_force():
    """certify's per-shape bound is <= the distance of 0.25 ft samples of the rounded path
    and within 0.5 ft of it; a corner cutting into the requirement is reported."""
    shapes = [
        sw.Circle((2600.0, -900.0), 700.0),
        sw.Polygon([[5300, 300], [6500, 300], [6000, 1800]]),
    ]
    f = Field(shapes, [], ["c", "p"], [], 50.0, 0.0, 1e4)
    w = np.array([[0.0, 0.0], [5000.0, 0.0], [6000.0, 3000.0]])
    lr = np.full((2, 2), 50.0)
    bad, low = certify(w, lr, 1500.0, f, 5.0)
    dense = np.asarray(sw.round_path(w, 1500.0, 0.25))
    brute = np.array([s.distance(dense).min() for s in shapes])
    assert np.all(low <= brute + 1e-9) and np.all(low >= brute - 0.5)
    # A circle inside the turn: the legs keep about 317 ft, the full arc about 67 ft.
    inner = Field([sw.Circle((4700.0, 420.0), 100.0)], [], ["i"], [], 150.0, 0.0, 1e4)
    lr = np.full((2, 1), 150.0)
    bad, low = certify(w, lr, 1500.0, inner, 5.0)
    assert bad == [1] and low[0] < 100.0

    def check(w, lr):
        return certify(w, lr, 1500.0, inner, 5.0)[0]

    w2, lr2, still = tighten(w, lr, bad, 1500.0, inner, 5.0, check)
    assert not still and len(w2) == 5
    dense = np.asarray(sw.round_path(w2, 1500.0, 0.25))
    d = np.hypot(*(dense - [4700.0, 420.0]).T) - 100.0
    assert 150.0 - 1e-5 <= d.min() < 151.0  # kept, and not by much: the largest arc that fits


def test_shortcut_is_never_costlier_and_keeps_what_it_replaces():
    """The shortcut of a zig-zag past a circle costs no more than the zig-zag, and every
    chord keeps the smallest requirement of the pieces it replaces (shapely-free: exact
    circle distances)."""
    c = sw.Circle((5000.0, 0.0), 1000.0)
    f = Field([c], [], ["c"], [], 300.0, 0.0, 1e4)
    x = np.linspace(0, 10000, 21)
    pp = np.column_stack([x, 1500.0 + 200.0 * (np.arange(21) % 2)])
    pd = f.segments(pp[:-1], pp[1:])
    preq = np.minimum(pd, f.need)
    pairs = np.triu_indices(len(pp), 2)
    dp = f.segments(pp[pairs[0]], pp[pairs[1]], 1.5 * f.need)
    idx, lr = shortcut(pp, preq, pd, dp, pairs, f, lambda d, ln: ln)
    w = pp[idx]
    assert np.hypot(*np.diff(w, axis=0).T).sum() <= np.hypot(*np.diff(pp, axis=0).T).sum() + 1e-6
    assert len(w) < len(pp) and idx[0] == 0 and idx[-1] == len(pp) - 1
    for a, b in zip(w[:-1], w[1:], strict=True):
        t = np.linspace(0, 1, 2001)[:, None]
        q = a + t * (b - a)
        assert (np.hypot(*(q - c.center).T) - 1000.0).min() >= 300.0 - 1e-6
