"""The 3-D closed loop (issue 27) against oracles that do not come from the code under
test: eq. (7) and the regular tetrahedron solved from eq. (6) with scipy's brentq, the
limits of section 5.2 and the sliding layer on every recorded frame, the inverse
rotation ẍ = T(ψ, γ)·(u − f) with T built in numpy from the documented columns, and
Table 1 of `terrain` against closed-form / shapely distances over the frames. Then
determinism, persistence, the CLI, the 3-D double integrator, and a hostile review of
3-D features (the review's defects, fixed since, each guarded by a test that names it)."""

import copy
import math
import subprocess
import sys

import numpy as np
import pytest
import shapely
import swarmsmc as sw
from _scenarios3d import HOVER3
from scipy.optimize import brentq
from shapely.geometry import Point as SPoint
from shapely.geometry import Polygon as SPolygon
from swarmsmc import _core
from swarmsmc.space import Simulator3, build3

G = 32.174
C1, C2, C3 = 0.01, 20.0, 1e4
DELTA = math.sqrt(C3 * math.log(C2 / C1))  # eq. (7): 275.7 ft


# ----------------------------------------------------------------------------------
# scenarios
# ----------------------------------------------------------------------------------
def merge(d, over):
    d = copy.deepcopy(d)
    for k, v in over.items():
        d[k] = {**d[k], **v} if isinstance(v, dict) and isinstance(d.get(k), dict) else v
    return d


def aggregation3(n=None, positions=None, seed=4, duration=150.0):
    sw_ = {"model": "kinematic", "c1": C1, "c2": C2, "c3": C3}
    if positions is None:
        sw_.update(count=n, spawn={"center": [0.0, 0.0, 1000.0], "radius": 800.0})
    else:
        sw_["positions"] = positions
    d = {
        "name": "agg3",
        "world": {"dimension": 3},
        "sim": {"dt": 0.05, "duration": duration, "record_every": 20, "seed": seed},
        "swarm": sw_,
    }
    return sw.Scenario.from_dict(d)


CLIMB = {
    "name": "climb3",
    "world": {"dimension": 3},
    "sim": {"dt": 0.01, "duration": 200.0, "record_every": 1, "seed": 2},
    "swarm": {
        "model": "point-mass",
        "count": 4,
        "spawn": {"center": [0.0, 0.0, 1000.0], "radius": 200.0},
        "speed": 150.0,
        "heading_deg": 80.0,  # a hard start: every limit binds for a while
        "flight_path_deg": -12.0,
        "c1": 0.01,
        "c3": 2000.0,
        "spacing": 100.0,
    },
    "vehicle": {
        "speed_range": [100.0, 300.0],
        "u1_max_g": 1.5,
        "u2_max_g": 3.0,
        "u3_max_g": 0.5,
        "flight_path_deg": [-15.0, 15.0],
    },
    "controller": {"epsilon": 60.0},
    "mission": {
        "start": [0.0, 0.0, 1000.0],
        "goal": [30000.0, 6000.0, 4000.0],
        "waypoints": [[8000.0, 0.0, 1000.0], [20000.0, 3000.0, 3800.0]],  # a 12.7° climb
        "speed": 200.0,
        "goal_tolerance": 300.0,
    },
    "planner": {"turn_radius": 2000.0},
}
NO_F = {"f1": {"amplitude": 0.0}, "f2": {"amplitude": 0.0}, "f3": {"amplitude": 0.0}}


@pytest.fixture(scope="module")
def climb():
    return sw.simulate(sw.Scenario.from_dict(CLIMB))


@pytest.fixture(scope="module")
def terrain():
    return sw.simulate("terrain")


# ----------------------------------------------------------------------------------
# eq. (7) in 3-D aggregation, and the tetrahedron
# ----------------------------------------------------------------------------------
def test_two_uavs_settle_at_eq7_spacing():
    """N = 2 from a 3-D offset (not in a coordinate plane) settles at δ of eq. (7)."""
    r = sw.simulate(aggregation3(positions=[[0.0, 0.0, 1000.0], [600.0, 300.0, 1400.0]]))
    p = r.positions[-1]
    d = float(np.linalg.norm(p[0] - p[1]))
    print(f"\nN=2: spacing {d:.10f} ft, eq. 7 {DELTA:.10f}, error {abs(d - DELTA):.2e} ft")
    assert abs(d - DELTA) < 1e-6
    # Theorem 1: the centroid is stationary.
    np.testing.assert_allclose(r.sgc[-1], r.sgc[0], atol=1e-9)
    # the pair stays on the line it started on (the forces are central)
    u0 = np.subtract([600.0, 300.0, 400.0], 0.0)
    u = p[1] - p[0]
    assert np.linalg.norm(np.cross(u / np.linalg.norm(u), u0 / np.linalg.norm(u0))) < 1e-9


def tetra(e):
    return np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) * e / math.sqrt(8)


def tetra_edge_from_eq6():
    """The edge e where eq. (6)'s gradient on a vertex of the regular tetrahedron
    vanishes: c1·N·(x_i − x_G) = Σ_j c2·exp(−e²/c3)(x_i − x_j), solved by brentq on the
    radial component of the numpy gradient."""

    def radial(e):
        X = tetra(e)
        d = X[0] - X[1:]
        r2 = np.sum(d * d, axis=1)
        g = np.sum(d * (C1 - C2 * np.exp(-r2 / C3))[:, None], axis=0)
        return float(g @ (X[0] - X.mean(axis=0)) / np.linalg.norm(X[0]))

    return brentq(radial, 10.0, 2000.0, xtol=1e-13, rtol=1e-15)


@pytest.mark.parametrize("seed", [4, 11, 23])
def test_four_uavs_form_the_regular_tetrahedron(seed):
    e_star = tetra_edge_from_eq6()
    r = sw.simulate(aggregation3(n=4, seed=seed, duration=600.0))
    p = r.positions[-1]
    D = np.linalg.norm(p[:, None] - p[None], axis=-1)[np.triu_indices(4, 1)]
    err = np.abs(D - e_star).max()
    vol = abs(np.linalg.det(p[1:] - p[0])) / 6
    vol_ref = e_star**3 / (6 * math.sqrt(2))
    print(f"\nN=4 seed {seed}: edges {D.round(6)}, brentq edge {e_star:.9f}, max error {err:.2e}")
    assert err < 1e-4
    assert vol > 0.99 * vol_ref  # not coplanar: the regular tetrahedron's volume
    np.testing.assert_allclose(r.sgc[-1], r.sgc[0], atol=1e-9)


# ----------------------------------------------------------------------------------
# the point mass on a climbing path: limits and the sliding layer on every frame
# ----------------------------------------------------------------------------------
def test_climb_reaches_the_goal_and_climbs(climb):
    assert climb.reached_goal and not climb.collisions
    assert climb.positions.shape[-1] == 3 and climb.flight_path.shape == climb.speeds.shape
    assert climb.positions[-1, :, 2].mean() > 3500.0
    assert np.degrees(climb.flight_path).max() > 12.0  # it did climb at the path's slope


def test_climb_limits_hold_on_every_frame(climb):
    sc = sw.Scenario.from_dict(CLIMB)
    veh = sc["vehicle"]
    lim = np.array([veh["u1_max_g"], veh["u2_max_g"], veh["u3_max_g"]]) * G
    u = np.abs(climb.controls)
    peak = u.max(axis=(0, 1))
    print(f"\nclimb: max |u|/limit = {(peak / lim).round(12)}")
    assert np.all(u <= lim * (1 + 1e-12))
    # each limit was reached (so the check above was exercised)
    np.testing.assert_allclose(peak, lim, rtol=1e-9)
    lo, hi = veh["speed_range"]
    assert climb.speeds.min() >= lo - 1e-9 and climb.speeds.max() <= hi + 1e-9
    gl, gh = np.radians(veh["flight_path_deg"])
    assert climb.flight_path.min() >= gl - 1e-12 and climb.flight_path.max() <= gh + 1e-12
    # the recorded velocity is V·t(ψ, γ)
    t = body_frame(climb.headings, climb.flight_path)[..., 0]
    np.testing.assert_allclose(climb.velocities, climb.speeds[..., None] * t, atol=1e-9)


def test_climb_sliding_variable_stays_in_its_layer(climb):
    phi = sw.Scenario.from_dict(CLIMB)["controller.boundary_layer"]
    lay = climb.stats["sliding_layer"]
    assert lay["entered"] == 4 and lay["steps_outside_after_entry"] == 0
    assert lay["max_after_entry"] <= phi
    s = np.abs(climb.sliding).max(axis=2)  # ‖s‖∞ per frame and UAV
    assert s[0].max() > 10 * phi  # it started far outside
    for i in range(s.shape[1]):
        inside = np.flatnonzero(s[:, i] <= phi)
        assert inside.size, i
        after = s[inside[0] :, i]
        print(f"\nUAV {i}: entered at t = {climb.t[inside[0]]:.2f} s, then max {after.max():.4f}")
        assert after.max() <= phi


# ----------------------------------------------------------------------------------
# the inverse rotation: ẍ = T(ψ, γ)·(u − f)
# ----------------------------------------------------------------------------------
def body_frame(psi, gam):
    """T(ψ, γ) with columns t, h, n as documented (src/dynamics/point_mass3.rs)."""
    cp, sp, cg, sg = np.cos(psi), np.sin(psi), np.cos(gam), np.sin(gam)
    t = np.stack([cg * cp, cg * sp, sg], -1)
    h = np.stack([-sp, cp, np.zeros_like(sp)], -1)
    n = np.stack([-sg * cp, -sg * sp, cg], -1)
    return np.stack([t, h, n], -1)


def test_inertial_acceleration_is_T_times_u():
    """With f = 0 and record_every = 1, (v[k+1] − v[k])/dt equals T(ψ, γ)·u[k], T at
    the step's midpoint attitude (second-order accurate); T at the step's start is off
    by O(dt) and a wrong column by O(|u|)."""
    r = sw.simulate(sw.Scenario.from_dict(merge(CLIMB, {"uncertainty": NO_F})))
    dt = np.diff(r.t)[:, None, None]
    a = np.diff(r.velocities, axis=0) / dt
    psi = np.unwrap(r.headings, axis=0)
    T = body_frame(0.5 * (psi[1:] + psi[:-1]), 0.5 * (r.flight_path[1:] + r.flight_path[:-1]))
    pred = np.einsum("tnij,tnj->tni", T, r.controls[:-1])
    err = np.linalg.norm(a - pred, axis=-1)
    print(f"\n‖FD − T·u‖ max {err.max():.2e} ft/s² (‖u‖ up to {np.abs(pred).max():.1f})")
    assert err.max() < 2e-3
    # and the inverse: Tᵀ·ẍ recovers u
    back = np.einsum("tnji,tnj->tni", T, a)
    assert np.abs(back - r.controls[:-1]).max() < 2e-3
    # T is orthonormal and right-handed
    TtT = np.einsum("...ji,...jk->...ik", T, T)
    np.testing.assert_allclose(TtT, np.broadcast_to(np.eye(3), TtT.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(T), 1.0, atol=1e-12)


# ----------------------------------------------------------------------------------
# terrain: goal, no collision, Table 1 against an independent distance
# ----------------------------------------------------------------------------------
def ellipse_distance(P, c, axes, ang, iters=200):
    """Exact distance from each row of P (M, 2) to a filled ellipse (0 inside): the
    Lagrange condition (e0·y0/(t + e0²))² + (e1·y1/(t + e1²))² = 1 bisected in t."""
    d = np.asarray(P, float) - c
    ca, sa = math.cos(ang), math.sin(ang)
    y0 = np.abs(ca * d[:, 0] + sa * d[:, 1])
    y1 = np.abs(-sa * d[:, 0] + ca * d[:, 1])
    e0, e1 = axes
    inside = (y0 / e0) ** 2 + (y1 / e1) ** 2 <= 1
    lo = np.zeros(len(d))
    hi = np.sqrt((e0 * y0) ** 2 + (e1 * y1) ** 2) + 1e-300
    for _ in range(iters):
        t = 0.5 * (lo + hi)
        F = (e0 * y0 / (t + e0**2)) ** 2 + (e1 * y1 / (t + e1**2)) ** 2 - 1
        lo, hi = np.where(F > 0, t, lo), np.where(F > 0, hi, t)
    t = 0.5 * (lo + hi)
    x0, x1 = e0**2 * y0 / (t + e0**2), e1**2 * y1 / (t + e1**2)
    return np.where(inside, 0.0, np.hypot(y0 - x0, y1 - x1))


def footprint_distance(o, P):
    """Horizontal distance to a terrain obstacle's footprint (0 over it)."""
    if o["kind"] == "cylinder":
        return np.maximum(np.hypot(*(P - o["center"][:2]).T) - o["radius"], 0.0)
    s = o["shape"]
    if s["kind"] == "polygon":
        poly = SPolygon(s["vertices"])
        return shapely.distance(poly, shapely.points(P))
    if s["kind"] == "circle":
        return np.asarray([SPoint(s["center"]).buffer(0).distance(SPoint(p)) for p in P]) - 0.0
    return ellipse_distance(
        P, np.asarray(s["center"]), s["semi_axes"], math.radians(s["angle_deg"])
    )


def prism_distance(o, X):
    """Distance from 3-D points X (M, 3) to a vertical prism outside it."""
    dh = footprint_distance(o, X[:, :2])
    dz = np.maximum.reduce([X[:, 2] - o["ceiling"], o["floor"] - X[:, 2], np.zeros(len(X))])
    return np.hypot(dh, dz)


def test_ellipse_oracle_against_shapely():
    """The exact ellipse distance agrees with shapely's finely polygonised ellipse to
    its chord error."""
    c, ax, ang = np.array([40000.0, 0.0]), (2500.0, 17000.0), math.radians(10.0)
    ell = shapely.affinity.rotate(
        shapely.affinity.scale(SPoint(0.0, 0.0).buffer(1.0, quad_segs=2048), *ax),
        ang,
        use_radians=True,
        origin=(0.0, 0.0),
    )
    ell = shapely.affinity.translate(ell, *c)
    P = np.random.default_rng(1).uniform([30000, -25000], [50000, 25000], size=(300, 2))
    ref = shapely.distance(ell, shapely.points(P))
    sag = max(ax) * (1 - math.cos(math.pi / 4096)) * 2
    np.testing.assert_allclose(ellipse_distance(P, c, ax, ang), ref, atol=sag + 1e-6)


def test_terrain_goal_no_collision(terrain):
    assert terrain.reached_goal
    assert terrain.collisions == []
    assert terrain.positions.shape[1:] == (6, 3)
    g = np.asarray(sw.Scenario.builtin("terrain")["mission.goal"])
    tol = sw.Scenario.builtin("terrain")["mission.goal_tolerance"]
    assert np.linalg.norm(terrain.sgc[-1] - g) <= tol


def test_terrain_table1_matches_independent_distances(terrain):
    """Table 1's known-obstacle column is ≥ 0 and, per UAV, between my minimum over the
    recorded frames minus what a UAV can fly between two frames, and that minimum."""
    sc = sw.Scenario.builtin("terrain")
    obs = sc.resolved()["obstacle"]
    X = terrain.positions[:-1]  # the last frame is recorded after the last tracked step
    T, N, _ = X.shape
    flat = X.reshape(-1, 3)
    mine = np.min([prism_distance(o, flat).reshape(T, N) for o in obs], axis=0).min(axis=0)
    tracker = np.asarray(terrain.min_distances().known_obstacle)
    slack = sc["vehicle.speed_range"][1] * sc["sim.dt"] * sc["sim.record_every"]
    print(f"\nterrain known-obstacle minima: Table 1 {tracker.round(3)}, frames {mine.round(3)}")
    assert (tracker >= 0).all()
    assert np.all(tracker <= mine + 1e-9)
    assert np.all(tracker >= mine - slack)


def test_terrain_closest_pair_matches_frames(terrain):
    X = terrain.positions[:-1]
    D = np.linalg.norm(X[:, :, None] - X[:, None], axis=-1)
    D[:, np.arange(6), np.arange(6)] = np.inf
    mine = D.min(axis=(0, 2))
    V = terrain.velocities[:-1]
    rel = np.linalg.norm(V[:, :, None] - V[:, None], axis=-1).max()
    sc = sw.Scenario.builtin("terrain")
    dtf = sc["sim.dt"] * sc["sim.record_every"]
    slack = (rel + 2 * 3.0 * G * dtf) * dtf
    tracker = np.asarray(terrain.min_distances().inter_uav)
    print(f"\nterrain inter-UAV: Table 1 {tracker.round(3)}, frames {mine.round(3)}")
    assert np.all(tracker <= mine + 1e-9)
    assert np.all(tracker >= mine - slack)
    assert tracker.min() > 50.0


def test_table1_includes_the_final_state():
    """Two UAVs approaching for the whole run: the closest recorded distance is the last
    frame's, and Table 1 must not exceed it."""
    sc = aggregation3(positions=[[0.0, 0.0, 1000.0], [1500.0, 500.0, 1800.0]], duration=20.0)
    r = sw.simulate(sc.replace(**{"sim.record_every": 1}))
    d = np.linalg.norm(r.positions[:, 0] - r.positions[:, 1], axis=1)
    assert d.argmin() == len(d) - 1
    assert r.min_distances().inter_uav.min() <= d.min() + 1e-9


# ----------------------------------------------------------------------------------
# determinism, chunked stepping, persistence
# ----------------------------------------------------------------------------------
def test_terrain_is_deterministic(terrain):
    again = sw.simulate("terrain")
    assert again == terrain


def test_a_different_seed_draws_a_different_spawn():
    sc = sw.Scenario.builtin("terrain")
    a = sw.Simulator(sc).positions
    b = sw.Simulator(sc.replace(**{"sim.seed": sc["sim.seed"] + 1})).positions
    assert a.shape == (6, 3) and not np.array_equal(a, b)
    assert np.array_equal(a, sw.Simulator(sc).positions)


def test_chunked_stepping_is_bit_identical(terrain):
    sim = sw.Simulator(sw.Scenario.builtin("terrain"))
    assert isinstance(sim, Simulator3)
    while not sim.done:
        sim.step(777)
    r = sim.result()
    assert r == terrain
    for k in ("positions", "velocities", "controls", "sliding", "flight_path", "t"):
        assert np.array_equal(getattr(r, k), getattr(terrain, k)), k


def test_save_load_round_trip(climb, tmp_path):
    p = climb.save(tmp_path / "climb")
    back = sw.Result.load(p)
    assert back == climb
    assert back.positions.shape[-1] == 3 and back.dimension == 3
    assert np.array_equal(back.flight_path, climb.flight_path)


def test_load_refuses_four_columns(climb, tmp_path):
    p = climb.save(tmp_path / "climb.npz")
    with np.load(p, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    pos = arrays["positions"]
    arrays["positions"] = np.concatenate([pos, pos[..., :1]], axis=-1)
    bad = tmp_path / "bad.npz"
    np.savez_compressed(bad, **arrays)
    with pytest.raises(sw.ScenarioError) as info:
        sw.Result.load(bad)
    assert "bad.npz" in str(info.value)


# ----------------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------------
def cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "swarmsmc", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_cli_run_terrain_writes_the_3d_figures(tmp_path):
    out = tmp_path / "out"
    p = cli("run", "terrain", "--out", str(out), "--no-progress", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    for f in ("trajectory.png", "trajectory3d.png", "trajectory.npz"):
        assert (out / f).stat().st_size > 1000, f
    assert sw.Result.load(out / "trajectory.npz").dimension == 3


def test_cli_animate_is_refused_before_running(tmp_path):
    out = tmp_path / "out"
    p = cli("run", "terrain", "--out", str(out), "--animate", "--no-progress", cwd=tmp_path)
    assert p.returncode != 0
    assert "--animate" in p.stderr and "world.dimension = 3" in p.stderr
    assert "running" not in p.stderr and not out.exists()


def test_cli_html_replays_a_3d_run(tmp_path):
    """The viewer takes 3-D runs (a top and a side view; test_viewer3d.py drives it in
    chromium): `run --html` writes the page."""
    out = tmp_path / "out"
    p = cli("run", "terrain", "--out", str(out), "--html", "--no-plot", "--no-progress",
            cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr
    page = (out / "trajectory.html").read_text(encoding="utf-8")
    assert "side view" in page


# ----------------------------------------------------------------------------------
# the 3-D double integrator hovers at its goal
# ----------------------------------------------------------------------------------


def test_double_integrator_in_3d_reaches_its_goal_within_limits():
    sc = sw.Scenario.from_dict(HOVER3)
    r = sw.simulate(sc)
    a_max = 0.5 * G
    u = np.linalg.norm(r.controls, axis=-1)
    v = np.linalg.norm(r.velocities, axis=-1)
    print(f"\nhover3: goal {r.reached_goal} at {r.time_to_goal}, max ‖u‖ {u.max():.4f}"
          f" (a_max {a_max:.4f}), max ‖v‖ {v.max():.4f}")  # fmt: skip
    assert r.reached_goal and not r.collisions
    assert u.max() <= a_max * (1 + 1e-12)
    assert v.max() <= 50.0 * (1 + 1e-12)
    assert r.positions[-1, :, 2].mean() > 700.0  # it climbed


def test_a_3d_double_integrator_hovers_at_the_goal():
    """mission.arrival = "loiter" holds a 3-D double integrator at the goal until the run
    ends: from 150 s after the arrival the SGC stays within the tolerance of the goal and
    the UAVs barely move (an oracle: the goal point itself); the summary's "all within"
    time is a time at which every recorded UAV is within the tolerance."""
    d = {**HOVER3, "sim": {**HOVER3["sim"], "duration": 700.0}}
    d["mission"] = {**HOVER3["mission"], "arrival": "loiter"}
    r = sw.simulate(sw.Scenario.from_dict(d))
    assert r.reached_goal and r.t[-1] == pytest.approx(700.0)
    goal = np.asarray(d["mission"]["goal"])
    late = r.t > r.time_to_goal + 150.0
    assert late.sum() > 100
    hold = np.linalg.norm(r.sgc[late] - goal, axis=1).max()
    still = np.linalg.norm(r.velocities[late], axis=2).max()
    print(f"\nhover3 loiter: arrival {r.time_to_goal:.1f} s, SGC within {hold:.2f} ft, "
          f"top speed {still:.3f} ft/s after 150 s")  # fmt: skip
    assert hold < d["mission"]["goal_tolerance"] and still < 1.0
    at = r.stats["all_within_goal_at"]
    assert at is not None
    k = np.searchsorted(r.t, at)
    if k < len(r.t) and r.t[k] == at:
        dist = np.linalg.norm(r.positions[k] - goal, axis=1)
        assert dist.max() <= d["mission"]["goal_tolerance"]


def test_double_integrator_core_in_3d_with_a_valid_gamma_range():
    """The same hover scenario on the core directly, its γ range set just inside ±80°
    (working around the defect above): goal reached, ‖u‖ ≤ a_max and ‖v‖ ≤ v_max on
    every frame."""
    cfg, _ = build3(sw.Scenario.from_dict(HOVER3))
    cfg["gamma_min"], cfg["gamma_max"] = -math.radians(79.9), math.radians(79.9)
    core = _core.Simulator3(cfg)
    while not core.done:
        core.step(10000)
    f, tr = core.frames(), core.trackers()
    assert [e[1] for e in tr["events"]] == ["goal"]
    u = np.linalg.norm(f["controls"], axis=-1)
    v = np.linalg.norm(f["velocities"], axis=-1)
    print(f"\nhover3 (core): goal at t = {core.time:.2f} s, max ‖u‖ {u.max():.3f} of"
          f" {0.5 * G:.3f}, max ‖v‖ {v.max():.3f} of 50")  # fmt: skip
    assert u.max() <= 0.5 * G * (1 + 1e-12) and v.max() <= 50.0 * (1 + 1e-12)
    goal = np.asarray(HOVER3["mission"]["goal"])
    assert np.linalg.norm(f["sgc"][-1] - goal) <= HOVER3["mission"]["goal_tolerance"]
    assert min(tr["inter_uav"]) > 50.0


# ----------------------------------------------------------------------------------
# hostile review: what works in 3-D
# ----------------------------------------------------------------------------------
SMALL = {
    "name": "h3",
    "world": {"dimension": 3},
    "sim": {"dt": 0.01, "duration": 150.0, "record_every": 10, "seed": 2},
    "swarm": {
        "model": "point-mass",
        "count": 4,
        "spawn": {"center": [0.0, 0.0, 1000.0], "radius": 200.0},
        "speed": 200.0,
        "c1": 0.01,
        "c3": 2000.0,
        "spacing": 100.0,
    },
    "mission": {"start": [0.0, 0.0, 1000.0], "goal": [20000.0, 0.0, 1000.0], "speed": 200.0},
    "planner": {"turn_radius": 2000.0},
}
POPUP = {"kind": "sphere", "center": [10000.0, 0.0, 1000.0], "radius": 500.0, "appear_at": 0.0}


def run_small(**over):
    return sw.simulate(sw.Scenario.from_dict(merge(SMALL, over)))


def test_radar_danger_volume_is_timed():
    """A route given through a radar's danger sphere: danger_time matches the frames
    inside it (to a frame), and the summary says so."""
    r = run_small(
        obstacle=[
            {
                "kind": "radar",
                "center": [10000.0, 1500.0, 0.0],
                "radius": 300.0,
                "danger_radius": 2000.0,
            }
        ],  # fmt: skip
        mission={"waypoints": [[5000.0, 0.0, 1000.0], [15000.0, 0.0, 1000.0]]},
    )
    inside = (np.linalg.norm(r.positions - [10000.0, 1500.0, 0.0], axis=-1) <= 2000.0).any(1)
    mine = inside.sum() * 0.1
    assert mine > 5.0 and abs(r.stats["danger_time"] - mine) <= 0.2
    assert "inside a danger area" in r.summary()


def test_failure_acts_and_the_summary_says_so():
    r = run_small(failure=[{"agent": 1, "at": 10.0}])
    assert not r.active[-1, 1] and r.active[-1, [0, 2, 3]].all()
    k = int(np.searchsorted(r.t, 10.0))
    assert np.all(r.positions[k + 1 :, 1] == r.positions[k + 1, 1])  # it stopped flying
    assert "1 failed" in r.summary()


def test_bad_3d_values_are_refused_clearly():
    for over, key in [
        ({"mission": {"goal": [20000.0, math.nan, 1000.0]}}, "mission.goal[1]"),
        ({"mission": {"goal": [20000.0, math.inf, 1000.0]}}, "mission.goal[1]"),
        ({"obstacle": [{**POPUP, "radius": math.inf}]}, "obstacle[0].radius"),
        ({"swarm": {"count": 10**7}}, "swarm.count"),
        ({"mission": {"waypoints": [[5000.0, 0.0]]}}, "mission.waypoints[0]"),
        ({"vehicle": {"accel_max_g": 0.5}}, "vehicle.accel_max_g"),
    ]:
        with pytest.raises(sw.ScenarioError) as info:
            sw.Scenario.from_dict(merge(SMALL, over))
        assert key in str(info.value), (key, str(info.value))


def test_sweep_over_a_3d_scenario():
    from swarmsmc.sweep import sweep

    sc = sw.Scenario.from_dict(merge(SMALL, {"sim": {"duration": 20.0}}))
    rows = sweep(sc, seeds=2, executor="serial").rows
    assert [r["error"] for r in rows] == [None, None]
    direct = sw.simulate(sc.replace(**{"sim.seed": 1}))
    assert rows[1]["min_inter_uav"] == pytest.approx(direct.min_distances().inter_uav.min())


# ----------------------------------------------------------------------------------
# hostile review: the defects found, each guarded now
# ----------------------------------------------------------------------------------
def test_to_frame_keeps_the_third_axis(climb):
    pytest.importorskip("pandas")
    cols = set(climb.to_frame().columns)
    assert {"z", "u3", "s3"} <= cols


def test_to_html_writes_a_3d_page(climb, tmp_path):
    """Guards defect 8 of the review (a raw ValueError): the page is written."""
    assert climb.to_html(tmp_path / "x.html").stat().st_size > 10_000


def test_animate_refuses_a_3d_result_clearly(terrain, tmp_path):
    from swarmsmc import plot

    with pytest.raises(sw.ScenarioError, match="dimension"):
        plot.animate(terrain, tmp_path / "x.gif")


def test_envs_take_3d_scenarios():
    """Guards defect 9 of the review (a misleading "[x, y]" error): the registered env
    makes a 3-D scenario's env, with actions of 3 per UAV (test_envs3d.py checks it)."""
    gymnasium = pytest.importorskip("gymnasium")
    import swarmsmc.envs  # noqa: F401

    env = gymnasium.make("swarmsmc/Swarm-v0", scenario=sw.Scenario.builtin("terrain"))
    assert env.action_space.shape[-1] % 3 == 0 and env.action_space.shape[-1] >= 3
    env.close()


def test_cli_plan_on_a_3d_scenario(tmp_path):
    p = cli("plan", "terrain", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "overflown: west ridge, east ridge" in p.stdout and "around:    peak" in p.stdout
    assert (tmp_path / "o" / "plan.png").stat().st_size > 0


def test_moving_obstacle_run_saves_and_loads(tmp_path):
    r = run_small(
        sim={"duration": 20.0},
        obstacle=[{**POPUP, "appear_at": None, "velocity": [0.0, 0.0, 10.0]}],
    )
    assert sw.Result.load(r.save(tmp_path / "m.npz")) == r


def test_disappear_at_is_refused_in_3d():
    """Guards defect 3 of the review: disappear_at was accepted and ignored."""
    with pytest.raises(sw.ScenarioError, match=r"obstacle\[0\]\.disappear_at: not available"):
        run_small(obstacle=[{**POPUP, "appear_at": 30.0, "disappear_at": 35.0}])


def test_detect_range_is_refused_in_3d():
    """Guards defect 4 of the review: detect_range was accepted and ignored."""
    with pytest.raises(sw.ScenarioError, match=r"obstacle\[0\]\.detect_range: not available"):
        run_small(obstacle=[{**POPUP, "detect_range": 600.0}])


def test_reshape_acts_in_3d():
    a = run_small(obstacle=[{**POPUP, "reshape": False}])
    b = run_small(obstacle=[POPUP])
    assert not np.array_equal(a.positions, b.positions)


def test_loiter_is_refused_in_3d():
    """Guards defect 6 of the review: arrival = "loiter" was accepted and ignored."""
    with pytest.raises(sw.ScenarioError, match=r"mission\.arrival: not available"):
        run_small(mission={"arrival": "loiter"})


def test_the_3d_doc_exists():
    from pathlib import Path

    assert (Path(__file__).resolve().parents[2] / "docs" / "3d.md").is_file()
