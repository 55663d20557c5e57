"""swarmsmc.plot3d on a hand-built 3-D result: three UAVs on helices about a straight
climbing reference, one obstacle of each kind. The oracles are the input arrays and
closed forms (arc length by numpy, circles, rotated rectangles, sphere caps), with
shapely for the polygons."""

import math
import types

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import swarmsmc as sw  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402
from PIL import Image  # noqa: E402
from swarmsmc import plot, plot3d  # noqa: E402

shapely = pytest.importorskip("shapely")
from shapely import affinity  # noqa: E402
from shapely.geometry import Polygon, box  # noqa: E402

T, N = 201, 3
V, CLIMB, RHO, OMEGA = 100.0, 5.0, 200.0, 0.2  # ft/s along x, ft/s up, ft, rad/s

SPHERE = {"kind": "sphere", "center": [12000.0, 300.0, 1500.0], "radius": 800.0, "label": "S1"}
CUBOID = {
    "kind": "cuboid",
    "center": [16000.0, -1500.0, 1000.0],
    "size": [1200.0, 600.0, 2000.0],
    "angle_deg": 30.0,
}
CYLINDER = {
    "kind": "cylinder",
    "center": [3000.0, 2000.0],
    "radius": 500.0,
    "floor": 0.0,
    "ceiling": 3000.0,
}
PRISM = {
    "kind": "prism",
    "shape": {
        "kind": "polygon",
        "vertices": [[6050.0, -1000.0], [7975.0, -1000.0], [7975.0, 1000.0], [6050.0, 1000.0]],
    },
    "floor": 0.0,
    "ceiling": 2200.0,
    "appear_at": 50.0,
}
RADAR = {"kind": "radar", "center": [18500.0, 0.0, 2000.0], "radius": 300.0, "danger_radius": 900.0}
OBSTACLES = [SPHERE, CUBOID, CYLINDER, PRISM, RADAR]
SPH, CUB, CYL, PRI, RAD = range(5)


def helix():
    """(t, positions, velocities) of three UAVs on helices 120° apart."""
    t = np.linspace(0.0, 200.0, T)
    ph = OMEGA * t[:, None] + 2 * np.pi * np.arange(N) / N
    x = np.broadcast_to(V * t[:, None], (T, N))
    pos = np.stack([x, RHO * np.cos(ph), 1000.0 + CLIMB * t[:, None] + RHO * np.sin(ph)], -1)
    vel = np.stack(
        [np.full((T, N), V), -RHO * OMEGA * np.sin(ph), CLIMB + RHO * OMEGA * np.cos(ph)], -1
    )
    return t, pos, vel


def make_result(path=True, obstacles=OBSTACLES, dims=3):
    t, pos, vel = helix()
    pos, vel = pos[..., :dims], vel[..., :dims]
    gamma = np.arctan2(vel[..., -1], np.hypot(vel[..., 0], vel[..., 1]))
    ref = np.c_[V * t, np.zeros(T), 1000.0 + CLIMB * t][:, :dims]
    p = np.array(
        [[0, 0, 1000], [10000, 0, 1500], [np.nan] * 3, [10000, 0, 1500], [20000, 0, 2000]],
        dtype=float,
    )[:, :dims]
    return sw.Result(
        t=t,
        positions=pos,
        velocities=vel,
        speeds=np.linalg.norm(vel, axis=-1),
        headings=np.arctan2(vel[..., 1], vel[..., 0]),
        controls=np.zeros((T, N, dims)),
        sliding=np.zeros((T, N, dims)),
        sgc=pos.mean(axis=1),
        reference=ref,
        active=np.ones((T, N), bool),
        path=p if path else np.zeros((0, dims)),
        events=[],
        minima=sw.MinDistances(np.zeros(N), np.full(N, np.nan), np.full(N, np.nan)),
        scenario={"name": "helix", "description": "hand-built 3-D result"},
        meta={"obstacles": list(obstacles), "goal": [20000.0, 0.0, 2000.0], "flight_path": gamma},
    )


@pytest.fixture
def result():
    return make_result()


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def by_gid(artists, gid):
    return [a for a in artists if a.get_gid() == gid]


def patch_xy(ax, gid):
    (p,) = by_gid(ax.patches, gid)
    return p.get_xy()


def line_xy(line):
    return np.c_[line.get_xdata(), line.get_ydata()]


# -- top view --------------------------------------------------------------------------


def test_top_view_lines_are_the_input_tracks(result):
    ax = plot3d.top_view(result)
    assert len(ax.lines) == N + 2  # the UAVs, the path, the SGC
    for i in range(N):
        (ln,) = by_gid(ax.lines, f"uav:{i}")
        np.testing.assert_array_equal(line_xy(ln), result.positions[:, i, :2])
        assert to_rgba(ln.get_color()) == to_rgba(plt.get_cmap("tab10")(i))  # as in 2-D
    (path,) = by_gid(ax.lines, "path")
    np.testing.assert_array_equal(line_xy(path), result.path[:, :2])  # NaN row kept
    assert np.isnan(line_xy(path)[2]).all()
    (sgc,) = by_gid(ax.lines, "sgc")
    np.testing.assert_allclose(line_xy(sgc), result.positions[..., :2].mean(axis=1))
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x (ft)" and ax.get_ylabel() == "y (ft)"
    assert ax.get_title() == "helix: hand-built 3-D result"


def test_top_view_circles_lie_on_the_analytic_circles(result):
    ax = plot3d.top_view(result)
    assert len(ax.patches) == 6  # five footprints and the radar's danger circle
    for gid, c, r in [
        (f"obstacle:{CYL}", CYLINDER["center"], 500.0),
        (f"obstacle:{SPH}", SPHERE["center"][:2], 800.0),
        (f"obstacle:{RAD}", RADAR["center"][:2], 300.0),
        (f"obstacle:{RAD}:danger", RADAR["center"][:2], 900.0),
    ]:
        xy = patch_xy(ax, gid)
        d = np.hypot(xy[:, 0] - c[0], xy[:, 1] - c[1])
        np.testing.assert_allclose(d, r, rtol=1e-12)
        ang = np.unwrap(np.arctan2(xy[:, 1] - c[1], xy[:, 0] - c[0]))
        assert ang.max() - ang.min() == pytest.approx(2 * np.pi)  # the whole circle
    # the 12 000 ft sphere drawn at 256 points: its polygon's area within 0.1 % of πr²
    assert Polygon(patch_xy(ax, f"obstacle:{SPH}")).area == pytest.approx(np.pi * 800**2, 1e-3)


def test_top_view_cuboid_is_the_rotated_rectangle(result):
    ax = plot3d.top_view(result)
    xy = patch_xy(ax, f"obstacle:{CUB}")
    want = affinity.rotate(box(15400.0, -1800.0, 16600.0, -1200.0), 30.0, origin=(16000, -1500))
    got = Polygon(xy)
    assert got.is_valid
    assert got.symmetric_difference(want).area < 1e-6 * want.area
    assert got.area == pytest.approx(1200 * 600)
    # closed form: the corner (+lx/2, +ly/2) rotated by 30°
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    corner = (16000 + 600 * c - 300 * s, -1500 + 600 * s + 300 * c)
    assert np.min(np.hypot(*(xy - corner).T)) < 1e-9


def test_top_view_prism_dashed_and_shaded_by_top(result):
    ax = plot3d.top_view(result)
    prism = by_gid(ax.patches, f"obstacle:{PRI}")[0]
    assert Polygon(prism.get_xy()).equals(Polygon(PRISM["shape"]["vertices"]))
    assert prism.get_linestyle() in ("--", "dashed")  # a pop-up (appear_at)
    assert by_gid(ax.patches, f"obstacle:{CYL}")[0].get_linestyle() in ("-", "solid")
    # tops: sphere 2300, cuboid 2000, cylinder 3000, prism 2200, radar 2300 ft; the
    # colour runs from the lowest (cuboid) to the tallest (cylinder) of viridis
    cmap = plt.get_cmap("viridis")
    face = {k: by_gid(ax.patches, f"obstacle:{k}")[0].get_facecolor() for k in range(5)}
    np.testing.assert_allclose(face[CYL][:3], cmap(1.0)[:3])
    np.testing.assert_allclose(face[CUB][:3], cmap(0.0)[:3])
    np.testing.assert_allclose(face[PRI][:3], cmap(200 / 1000)[:3])
    assert 0 < face[CYL][3] < 1  # translucent
    bars = [a for a in ax.figure.axes if a is not ax]
    assert len(bars) == 1 and bars[0].get_ylabel() == "obstacle top altitude (ft)"


def test_top_view_goal_and_start_markers(result):
    ax = plot3d.top_view(result)
    offsets = [c.get_offsets() for c in ax.collections]
    assert any(np.allclose(o, result.positions[0, :, :2]) for o in offsets)
    assert any(np.allclose(o, [[20000.0, 0.0]]) for o in offsets)
    assert {t.get_text() for t in ax.texts} >= {"S", "G", "S1"}


def test_duck_typed_result_and_dispatch_from_trajectories(result):
    fields = ("t", "positions", "velocities", "sgc", "reference", "path", "active", "meta")
    ns = types.SimpleNamespace(**{k: getattr(result, k) for k in fields})
    ax = plot3d.top_view(ns, title="")
    assert len(by_gid(ax.lines, "uav:2")) == 1
    ax2 = plot.trajectories(result)
    for i in range(N):
        (ln,) = by_gid(ax2.lines, f"uav:{i}")
        np.testing.assert_array_equal(line_xy(ln), result.positions[:, i, :2])
    assert len(ax2.patches) == 6


# -- altitude profile ------------------------------------------------------------------


def arc_length(ref):
    return np.r_[0.0, np.cumsum(np.sqrt(np.sum(np.diff(ref[:, :2], axis=0) ** 2, axis=1)))]


def test_profile_lines_are_altitude_against_arc_length(result):
    ax = plot3d.altitude_profile(result)
    s = arc_length(result.reference)
    np.testing.assert_allclose(s, V * result.t, rtol=1e-12)  # the oracle is the oracle
    assert len(ax.lines) == N + 2  # the UAVs, the SGC, the reference
    for i in range(N):
        (ln,) = by_gid(ax.lines, f"uav:{i}")
        np.testing.assert_allclose(ln.get_xdata(), s, rtol=1e-12, atol=1e-9)
        np.testing.assert_array_equal(ln.get_ydata(), result.positions[:, i, 2])
    (ref,) = by_gid(ax.lines, "reference")
    np.testing.assert_allclose(line_xy(ref), np.c_[s, 1000 + CLIMB * result.t], atol=1e-9)
    (sgc,) = by_gid(ax.lines, "sgc")
    np.testing.assert_allclose(sgc.get_ydata(), result.positions[..., 2].mean(axis=1))
    assert ax.get_xlabel() == "distance along the reference path (ft)"
    assert ax.get_ylabel() == "altitude z (ft)"


def test_prism_silhouette_is_its_ceiling_over_the_crossing(result):
    ax = plot3d.altitude_profile(result)
    xy = patch_xy(ax, f"obstacle:{PRI}")
    # the track y = 0 crosses the rectangle for 6050 <= x <= 7975, i.e. s in [6050, 7975]
    # (between the frames, 100 ft apart, and the even samples: the crossings are found)
    assert xy[:, 0].min() == pytest.approx(6050.0, abs=1e-6)
    assert xy[:, 0].max() == pytest.approx(7975.0, abs=1e-6)
    assert set(np.unique(xy[:, 1])) == {0.0, 2200.0}
    top = xy[xy[:, 1] == 2200.0, 0]
    assert top.min() == pytest.approx(6050.0, abs=1e-6)
    assert top.max() == pytest.approx(7975.0, abs=1e-6)
    assert Polygon(xy).area == pytest.approx(1925 * 2200, rel=1e-9)
    assert by_gid(ax.patches, f"obstacle:{PRI}")[0].get_linestyle() in ("--", "dashed")


def cap(xy, c, r, dy):
    """|z − cz| of the section of a sphere at the profile's vertices, by the closed form."""
    d2 = (xy[:, 0] - c[0]) ** 2 + dy**2
    return np.sqrt(np.clip(r * r - d2, 0, None))


def test_sphere_silhouette_is_the_cap(result):
    ax = plot3d.altitude_profile(result)
    xy = patch_xy(ax, f"obstacle:{SPH}")
    cx, cy, cz = SPHERE["center"]
    h = cap(xy, SPHERE["center"], 800.0, cy)
    upper, lower = xy[:, 1] >= cz, xy[:, 1] <= cz
    np.testing.assert_allclose(xy[upper, 1], cz + h[upper], rtol=0, atol=1e-9)
    np.testing.assert_allclose(xy[lower, 1], cz - h[lower], rtol=0, atol=1e-9)
    half = math.sqrt(800.0**2 - 300.0**2)  # 741.62 ft: where the track enters and leaves
    assert xy[:, 0].min() == pytest.approx(cx - half, abs=1e-6)
    assert xy[:, 0].max() == pytest.approx(cx + half, abs=1e-6)
    assert xy[:, 1].max() == pytest.approx(cz + half, abs=1.0)  # 2241.6 ft over the centre
    # the section is a circle of radius 741.62 ft: inscribed polygon, area within 0.5 %
    assert Polygon(xy).area == pytest.approx(math.pi * half**2, rel=5e-3)


def test_radar_silhouettes_and_the_obstacles_off_the_track(result):
    ax = plot3d.altitude_profile(result)
    (cx, _, cz), R = RADAR["center"], 900.0
    xy = patch_xy(ax, f"obstacle:{RAD}:danger")
    up = xy[:, 1] >= cz
    np.testing.assert_allclose(xy[up, 1], cz + cap(xy, RADAR["center"], R, 0.0)[up], atol=1e-9)
    assert (xy[:, 0].min(), xy[:, 0].max()) == pytest.approx((cx - R, cx + R), abs=1e-6)
    crit = patch_xy(ax, f"obstacle:{RAD}")
    assert (crit[:, 0].min(), crit[:, 0].max()) == pytest.approx((cx - 300, cx + 300), abs=1e-6)
    # the cylinder (y from 1500 ft) and the cuboid (y up to -940 ft) are off the track
    assert not by_gid(ax.patches, f"obstacle:{CYL}")
    assert not by_gid(ax.patches, f"obstacle:{CUB}")
    assert len(ax.patches) == 4  # the sphere, the prism, the radar's two spheres


@pytest.mark.parametrize(
    ("shape", "interval"),
    [
        ({"kind": "circle", "center": [10000.0, 0.0], "radius": 500.0}, (9500, 10500)),
        (
            {"kind": "ellipse", "center": [10000.0, 0.0], "semi_axes": [1000.0, 400.0]},
            (9000, 11000),
        ),
        (
            {"kind": "ellipse", "center": [10000, 0], "semi_axes": [1000, 400], "angle_deg": 90},
            (9600, 10400),
        ),
        (
            {"kind": "ellipse", "center": [10000, 300], "semi_axes": [500, 500], "angle_deg": 10},
            (9600, 10400),
        ),
    ],
)
def test_round_prism_crossings_are_exact(shape, interval):
    o = {"kind": "prism", "shape": shape, "floor": 100.0, "ceiling": 900.0}
    ground = np.array([[0.0, 0.0], [7000.0, 0.0], [20000.0, 0.0]])
    ((xs, lo, hi),) = plot3d.silhouette(o, ground, ground[:, 0], samples=64)
    assert (xs[0], xs[-1]) == pytest.approx(interval, abs=1e-6)
    assert np.all(lo == 100.0) and np.all(hi == 900.0)


def test_profile_against_time_without_a_path():
    res = make_result(path=False)
    ax = plot3d.altitude_profile(res)
    assert ax.get_xlabel() == "t (s)"
    (ln,) = by_gid(ax.lines, "uav:0")
    np.testing.assert_array_equal(ln.get_xdata(), res.t)
    assert not by_gid(ax.lines, "reference")
    # under the SGC's ground track (x = 100 t, y = 0): the prism from t = 60.5 s to 79.75 s
    xy = patch_xy(ax, f"obstacle:{PRI}")
    assert (xy[:, 0].min(), xy[:, 0].max()) == pytest.approx((60.5, 79.75), abs=1e-6)


# -- 3-D view ----------------------------------------------------------------------------


def test_figure3d_surfaces_lines_and_honest_box(result):
    ax = plot3d.figure3d(result)
    polys = [c for c in ax.collections if isinstance(c, Poly3DCollection)]
    assert sorted(c.get_gid() for c in polys) == [f"obstacle:{k}" for k in range(5)]
    wires = [c for c in ax.collections if isinstance(c, Line3DCollection)]
    assert [w.get_gid() for w in wires] == [f"obstacle:{RAD}:danger"]
    assert len(ax.lines) == N + 2
    for i in range(N):
        (ln,) = by_gid(ax.lines, f"uav:{i}")
        np.testing.assert_array_equal(np.c_[ln.get_data_3d()], result.positions[:, i])
    # what is drawn spans x 0..20 000 (tracks), y from the cuboid's corner at
    # -1500 - 600 sin 30° - 300 cos 30° to the cylinder's 2500, z 0..3000 (floors, the
    # cylinder's ceiling)
    y0 = -1500 - 600 * 0.5 - 300 * math.cos(math.radians(30))
    want = np.array([[0.0, 20000.0], [y0, 2500.0], [0.0, 3000.0]])
    got = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    np.testing.assert_allclose(got, want, atol=1e-6)
    aspect = np.asarray(ax.get_box_aspect(), float)
    np.testing.assert_allclose(aspect / aspect[0], np.diff(want).ravel() / 20000.0, rtol=1e-9)


def test_figure3d_z_exaggeration_and_2d_axes(result):
    ax = plot3d.figure3d(result, z_exaggeration=5)
    a = np.asarray(ax.get_box_aspect(), float)
    assert a[2] / a[0] == pytest.approx(5 * 3000 / 20000)
    assert ax.get_zlabel() == "z (ft, ×5)"
    with pytest.raises(ValueError, match="3-D Axes"):
        plot3d.figure3d(result, ax=plt.subplots()[1])


def test_pngs_are_written(result, tmp_path):
    fig = plot3d.overview(result)
    assert len(fig.axes) == 3  # the top view, its colour bar, the profile
    plot.save(fig, tmp_path / "overview.png")
    ax = plot3d.figure3d(result)
    ax.figure.savefig(tmp_path / "view3d.png")
    for name in ("overview.png", "view3d.png"):
        p = tmp_path / name
        assert p.stat().st_size > 10_000
        with Image.open(p) as im:
            assert im.size[0] > 500 and np.asarray(im.convert("L")).std() > 5


def test_overview_stacks_top_view_over_profile(result):
    fig = plot3d.overview(result)
    top, side = fig.axes[:2]
    assert top.get_xlabel() == "x (ft)" and side.get_ylabel() == "altitude z (ft)"
    assert top.get_position().y0 > side.get_position().y0
    assert fig.get_suptitle() == "helix: hand-built 3-D result"


# -- inputs ------------------------------------------------------------------------------


@pytest.mark.parametrize("fn", ["top_view", "altitude_profile", "figure3d", "overview"])
def test_a_2d_result_is_refused(fn):
    res = make_result(dims=2, obstacles=[])
    with pytest.raises(ValueError, match=r"3-D result.*\(T, N, 3\)"):
        getattr(plot3d, fn)(res)


def test_a_2d_obstacle_kind_is_refused():
    res = make_result(obstacles=[{"kind": "circle", "center": [0, 0], "radius": 1.0}])
    with pytest.raises(ValueError, match="not a 3-D obstacle kind: 'circle'"):
        plot3d.top_view(res)


def test_flight_path_from_meta_or_velocities(result):
    _, _, vel = helix()
    want = np.arctan2(vel[..., 2], np.hypot(vel[..., 0], vel[..., 1]))
    np.testing.assert_allclose(plot3d.flight_path(result), want)
    ns = types.SimpleNamespace(positions=result.positions, velocities=vel, meta={})
    # γ of UAV 0 at t = 0: atan(climb + ρω over the horizontal speed 100 ft/s)
    assert plot3d.flight_path(ns)[0, 0] == pytest.approx(math.atan2(CLIMB + RHO * OMEGA, V))


def test_tilted_ellipse_prism_crossing_is_the_closed_form():
    # the track y = 0 meets the ellipse (centre (10 000, 200), a = 1000 along 30°,
    # b = 400) where A dx² + B dx + C = 0, dx = x − 10 000, dy = −200
    a, b, th, dy = 1000.0, 400.0, math.radians(30.0), -200.0
    c, s = math.cos(th), math.sin(th)
    A = (c / a) ** 2 + (s / b) ** 2
    B = 2 * c * s * dy * (1 / a**2 - 1 / b**2)
    C = dy**2 * ((s / a) ** 2 + (c / b) ** 2) - 1
    root = math.sqrt(B * B - 4 * A * C)
    want = (10000 + (-B - root) / (2 * A), 10000 + (-B + root) / (2 * A))
    shape = {"kind": "ellipse", "center": [10000, 200], "semi_axes": [a, b], "angle_deg": 30}
    o = {"kind": "prism", "shape": shape, "floor": 0.0, "ceiling": 500.0}
    ground = np.array([[0.0, 0.0], [20000.0, 0.0]])
    ((xs, _, _),) = plot3d.silhouette(o, ground, ground[:, 0], samples=64)
    assert (xs[0], xs[-1]) == pytest.approx(want, abs=1e-6)
    assert want[1] - 10000 != pytest.approx(10000 - want[0], abs=1.0)  # not symmetric


def test_tilted_ellipse_footprint_is_on_the_ellipse():
    shape = {"kind": "ellipse", "center": [10000, 200], "semi_axes": [1000, 400], "angle_deg": 30}
    res = make_result(obstacles=[{"kind": "prism", "shape": shape, "floor": 0, "ceiling": 500}])
    xy = patch_xy(plot3d.top_view(res), "obstacle:0")
    c, s = math.cos(math.radians(30)), math.sin(math.radians(30))
    dx, dy = xy[:, 0] - 10000, xy[:, 1] - 200
    q1, q2 = c * dx + s * dy, -s * dx + c * dy  # along the a and the b axis
    np.testing.assert_allclose((q1 / 1000) ** 2 + (q2 / 400) ** 2, 1.0, rtol=1e-12)
    assert q1.max() == pytest.approx(1000.0) and q2.max() == pytest.approx(400.0, rel=1e-4)
