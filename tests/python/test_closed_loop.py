"""Closed-loop checks of the point-mass swarm under sliding-mode control (eqs. 8-25 and
§5.2 of the paper, NOTES.md), against oracles that do not come from swarmsmc's own
output: the hard limits of §5.2, eq. (10) integrated by hand, eq. (15) recomputed from
the recorded states, the first-order boundary-layer dynamics ṡ = -(u0/φ)·s - T·f, the
centripetal acceleration v²/R on an arc, the geometry of eq. (36), plain numpy minima,
and the analytic length of a path with rounded corners.

Measured on the reference build (see the report): RMS SGC error 0.55 ft on a straight
leg, 0.47 ft (max 1.7 ft) through a 90° corner of radius 1500 ft; total variation of u2
for gain="paper"+sign is ~5.8·10⁴ times that of "equivalent"+sat; a pop-up square on
the path is cleared by 49-77 ft with reshape=true and by 0-21 ft with reshape=false."""

import math

import numpy as np
import pytest
import swarmsmc as sw

G = 32.174
U1_MAX, U2_MAX = 1.5 * G, 3.0 * G
V_MIN, V_MAX = 100.0, 300.0
TOL = 1e-9  # round-off allowance on the hard limits
C1, C3, DELTA = 0.01, 2000.0, 100.0
C2 = C1 * math.exp(DELTA**2 / C3)  # eq. (7) solved for c2


# ----------------------------------------------------------------------------------
# scenarios
# ----------------------------------------------------------------------------------
def straight(duration=60.0, goal=(20000.0, 0.0), **overrides):
    """Six UAVs on a straight path from the origin, recorded at every step."""
    d = {
        "name": "straight",
        "sim": {"dt": 0.01, "duration": duration, "record_every": 1, "seed": 1},
        "swarm": {
            "count": 6,
            "spawn": {"center": [0.0, 0.0], "radius": 150.0},
            "speed": 200.0,
            "spacing": DELTA,
            "c1": C1,
            "c3": C3,
        },
        "mission": {"start": [0.0, 0.0], "goal": list(goal), "speed": 200.0},
    }
    sc = sw.Scenario.from_dict(d)
    return sc.replace(**overrides) if overrides else sc


def corner(turn_radius, speed=200.0, leg=8000.0, duration=150.0, **overrides):
    """A path with one 90° corner at (leg, 0), rounded to `turn_radius`."""
    d = {
        "name": "corner",
        "sim": {"dt": 0.01, "duration": duration, "record_every": 1, "seed": 1},
        "swarm": {
            "count": 6,
            "spawn": {"center": [0.0, 0.0], "radius": 150.0},
            "speed": speed,
            "spacing": DELTA,
            "c1": C1,
            "c3": C3,
        },
        "mission": {
            "start": [0.0, 0.0],
            "waypoints": [[leg, 0.0]],
            "goal": [leg, leg],
            "speed": speed,
        },
        "planner": {"turn_radius": turn_radius},
    }
    sc = sw.Scenario.from_dict(d)
    return sc.replace(**overrides) if overrides else sc


def popup_on_path(reshape, seed=1, **overrides):
    """A straight path with a circular pop-up threat centred on it, 8000 ft ahead."""
    sc = straight(duration=200.0, **{"sim.seed": seed})
    d = sc.to_dict()
    d["obstacle"] = [
        {
            "kind": "circle",
            "center": [8000.0, 0.0],
            "radius": 400.0,
            "appear_at": 10.0,
            "reshape": reshape,
            "eta": 1.0e9,
            "influence": 400.0,
        }
    ]
    sc = sw.Scenario.from_dict(d)
    return sc.replace(**overrides) if overrides else sc


def assert_limits(res):
    u = res.controls
    assert np.all(np.isfinite(u))
    assert np.abs(u[..., 0]).max() <= U1_MAX + TOL
    assert np.abs(u[..., 1]).max() <= U2_MAX + TOL
    v = res.speeds[res.active]
    assert v.min() >= V_MIN - TOL and v.max() <= V_MAX + TOL


def total_variation(x):
    return float(np.abs(np.diff(x, axis=0)).sum())


def rounded_length(points, radius):
    """Length of a polyline whose corners are replaced by tangent arcs of `radius`."""
    p = np.asarray(points, float)
    seg = np.diff(p, axis=0)
    length = float(np.hypot(*seg.T).sum())
    for a, b in zip(seg[:-1], seg[1:], strict=True):
        th = math.acos(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1, 1))
        length -= 2 * radius * math.tan(th / 2) - radius * th
    return length


# ----------------------------------------------------------------------------------
# hard limits of §5.2
# ----------------------------------------------------------------------------------
def test_limits_hold_at_every_step_on_tracking():
    """|u1| ≤ 1.5 G, |u2| ≤ 3 G and 100 ≤ V ≤ 300 at every step of the tracking built-in."""
    res = sw.simulate(sw.Scenario.builtin("tracking").replace(**{"sim.record_every": 1}))
    assert len(res.t) > 10000
    assert_limits(res)


@pytest.mark.parametrize("speed", [105.0, 200.0, 295.0])
def test_limits_hold_through_a_sharp_corner(speed):
    """A 90° corner with a 1 ft turn radius saturates both inputs, and the limits still hold."""
    res = sw.simulate(corner(turn_radius=1.0, speed=speed, leg=6000.0))
    assert_limits(res)
    # The case really is aggressive: the turn-rate input sits on its limit.
    assert np.abs(res.controls[..., 1]).max() >= 0.999 * U2_MAX
    if speed > 290.0:
        assert res.speeds.max() >= V_MAX - 1e-6  # the speed cap is what stops it
    if speed < 110.0:
        assert res.speeds.min() <= V_MIN + 1e-6
    assert res.reached_goal and not res.collisions


def test_recorded_controls_drive_the_point_mass_model():
    """Recorded V, ψ advance by ∫(u1 − f1)dt and ∫(u2 − f2)/V dt (eq. 10), f = A·sin(ωt+φ)."""
    A1, w1, p1, A2, w2, p2 = 3.0, 0.5, 0.3, 2.0, 0.7, 1.1
    sc = corner(
        600.0,
        leg=3000.0,
        duration=40.0,
        **{
            "uncertainty.f1": {"amplitude": A1, "omega": w1, "phase": p1},
            "uncertainty.f2": {"amplitude": A2, "omega": w2, "phase": p2},
        },
    )
    res = sw.simulate(sc)
    dt, t = 0.01, res.t
    assert np.allclose(np.diff(t), dt)
    V, psi, u = res.speeds, res.headings, res.controls
    free = (V < V_MAX - 1e-3) & (V > V_MIN + 1e-3)  # not pinned at a speed limit
    inner = free[1:] & free[:-1]
    assert inner.mean() > 0.9
    int_f1 = -A1 / w1 * (np.cos(w1 * t[1:] + p1) - np.cos(w1 * t[:-1] + p1))
    dv_pred = u[:-1, :, 0] * dt - int_f1[:, None]
    assert np.abs(np.diff(V, axis=0) - dv_pred)[inner].max() < 1e-9
    # ψ̇ = (u2 − f2)/V(t) with V(t) from the same zero-order-hold u1: fine quadrature.
    s = np.linspace(0.0, 1.0, 201)
    tt = t[:-1, None] + dt * s[None, :]
    f1_int = A1 / w1 * (np.cos(w1 * tt + p1) - np.cos(w1 * t[:-1, None] + p1))
    Vt = V[:-1, :, None] + u[:-1, :, 0, None] * dt * s + f1_int[:, None, :]
    rate = (u[:-1, :, 1, None] - (A2 * np.sin(w2 * tt + p2))[:, None, :]) / Vt
    dpsi_pred = np.trapezoid(rate, dx=dt / 200, axis=2)
    dpsi = np.angle(np.exp(1j * np.diff(psi, axis=0)))
    assert np.abs(dpsi).max() > 1e-3  # it does turn
    assert np.abs(dpsi - dpsi_pred)[inner].max() < 1e-9
    # Positions move with V·(cos ψ, sin ψ): a trapezoid step is good to O(dt³).
    vel = V[..., None] * np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    step = 0.5 * dt * (vel[1:] + vel[:-1])
    assert np.abs(np.diff(res.positions, axis=0) - step).max() < 1e-3


# ----------------------------------------------------------------------------------
# the sliding surface, eq. (15)
# ----------------------------------------------------------------------------------
def test_sliding_surface_is_eq15_on_a_straight_path():
    """Recorded s_i is V_i(cos ψ, sin ψ) + ∇_i J − (v·t̂ + k·(p_ref − x_SGC)), p_ref = v·t·t̂."""
    goal = np.array([20000.0, 6000.0])
    v, k = 180.0, 0.2
    sc = straight(
        goal=tuple(goal),
        **{
            "mission.speed": v,
            "mission.tracking_gain": k,
            "uncertainty.f1.amplitude": 0.0,
            "uncertainty.f2.amplitude": 0.0,
        },
    )
    res = sw.simulate(sc)
    that = goal / np.linalg.norm(goal)
    # The SGC of eq. (8) and the reference, a point moving along the line at v.
    assert np.allclose(res.sgc, res.positions.mean(axis=1), rtol=0, atol=1e-9)
    ref = res.t[:, None] * v * that
    assert np.allclose(res.reference, ref, rtol=0, atol=1e-6)
    vel = res.speeds[..., None] * np.stack([np.cos(res.headings), np.sin(res.headings)], -1)
    assert np.allclose(res.velocities, vel, rtol=0, atol=1e-9)
    pot = sw.SwarmPotential(C1, C2, C3)
    grad = np.stack([pot.gradient(P) for P in res.positions])
    xdot_cmd = v * that + k * (ref - res.positions.mean(axis=1))
    s = vel + grad - xdot_cmd[:, None, :]
    assert np.abs(res.sliding).max() > 1.0  # not trivially zero
    assert np.allclose(res.sliding, s, rtol=0, atol=1e-6)


def test_default_heading_is_along_the_first_leg():
    """Without heading_deg, every UAV starts along the first leg of the path."""
    res = sw.simulate(straight(duration=1.0, goal=(20000.0, 6000.0)))
    assert np.allclose(res.headings[0], math.atan2(6000.0, 20000.0), atol=1e-12)


@pytest.mark.parametrize("amplitude", [0.1, 5.0])
@pytest.mark.parametrize("phi", [2.0, 5.0])
def test_sliding_stays_in_the_boundary_layer(amplitude, phi):
    """With the equivalent gain and sat, once ‖s_i‖ < φ it stays below 2φ (u0 = f̄ + ε > f̄)."""
    sc = straight(
        **{
            "controller.boundary_layer": phi,
            "uncertainty.f1": {"amplitude": amplitude, "omega": 0.5},
            "uncertainty.f2": {"amplitude": amplitude, "omega": 0.3, "phase": "random"},
        }
    )
    res = sw.simulate(sc)
    s = np.linalg.norm(res.sliding, axis=2)
    for i in range(s.shape[1]):
        inside = np.flatnonzero(s[:, i] < phi)
        assert inside.size, f"UAV {i} never entered the layer"
        k = inside[0]
        assert res.t[k] < 5.0  # reaching time ≲ ‖s(0)‖/ε
        assert s[k:, i].max() < 2 * phi, f"UAV {i}: ‖s‖ = {s[k:, i].max():.3f} after entering"


def test_boundary_layer_steady_state_matches_first_order_theory():
    """In the layer ṡ = −(u0/φ)s − f, so |s_k| settles at A_k/√((u0/φ)² + ω_k²), u0 = ‖A‖ + ε."""
    A1, w1, A2, w2, eps = 4.0, 0.5, 2.0, 0.3, 20.0
    for phi in (2.0, 5.0):
        sc = straight(
            **{
                "controller.boundary_layer": phi,
                "controller.epsilon": eps,
                "uncertainty.f1": {"amplitude": A1, "omega": w1},
                "uncertainty.f2": {"amplitude": A2, "omega": w2},
            }
        )
        res = sw.simulate(sc)
        u0 = math.hypot(A1, A2) + eps
        late = res.t > 20.0
        for comp, (A, w) in enumerate(((A1, w1), (A2, w2))):
            pred = A / math.hypot(u0 / phi, w)
            meas = np.abs(res.sliding[late, :, comp]).max(axis=0)
            assert np.allclose(meas, pred, rtol=0.03), (phi, comp, meas, pred)


def test_no_uncertainty_keeps_the_sliding_variable_at_zero():
    """With f ≡ 0 the equivalent law drives s to 0 and holds it there (only discretisation left)."""
    sc = straight(**{"uncertainty.f1.amplitude": 0.0, "uncertainty.f2.amplitude": 0.0})
    res = sw.simulate(sc)
    s = np.linalg.norm(res.sliding, axis=2)
    assert s[0].max() > 1.0  # the spawn starts off the surface
    assert s[res.t > 10.0].max() < 1e-3
    assert s[res.t > 40.0].max() < 1e-4


# ----------------------------------------------------------------------------------
# SGC tracking
# ----------------------------------------------------------------------------------
def test_tracking_rms_on_a_straight_leg():
    """After the initial transient (t > 20 s), the SGC tracks a straight leg to RMS < 20 ft."""
    res = sw.simulate(straight())
    e = np.hypot(*(res.sgc - res.reference).T)
    late = res.t > 20.0
    assert np.sqrt(np.mean(e[late] ** 2)) < 20.0
    assert e[late].max() < 20.0


def test_tracking_through_a_rounded_corner():
    """Through a 90° corner of radius 1500 ft the SGC stays within 15 ft (RMS < 5 ft) of p_ref."""
    R = 1500.0
    res = sw.simulate(corner(R, duration=80.0))
    e = np.hypot(*(res.sgc - res.reference).T)
    t0 = (8000.0 - R) / 200.0  # the reference enters the arc
    t1 = t0 + 0.5 * math.pi * R / 200.0
    arc = (res.t > t0) & (res.t < t1 + 10.0)
    assert arc.sum() > 1000
    assert e[arc].max() < 15.0
    assert np.sqrt(np.mean(e[res.t > 20.0] ** 2)) < 5.0
    # The swarm did turn: the SGC ends up heading along +y.
    assert res.sgc[-1, 1] > 6000.0 and abs(res.sgc[-1, 0] - 8000.0) < 20.0


@pytest.mark.parametrize("R", [1500.0, 800.0])
def test_turn_input_on_the_arc_is_the_centripetal_acceleration(R):
    """Mid-arc, every UAV's u2 is v²/R (ẍ_cmd = v²κn̂ fed forward), within 3 %."""
    res = sw.simulate(corner(R, duration=80.0))
    t0 = (8000.0 - R) / 200.0
    t1 = t0 + 0.5 * math.pi * R / 200.0
    mid = (res.t > t0 + 0.25 * (t1 - t0)) & (res.t < t0 + 0.75 * (t1 - t0))
    u2 = res.controls[mid, :, 1]
    assert np.allclose(np.median(u2, axis=0), 200.0**2 / R, rtol=0.03)


def test_tracking_reaches_its_goal_without_collision():
    """The tracking built-in reaches its goal, with no collision, when the reference gets there."""
    sc = sw.Scenario.builtin("tracking")
    res = sw.simulate(sc)
    assert not res.collisions
    assert res.reached_goal
    goal = np.asarray(sc["mission.goal"])
    tol = sc["mission.goal_tolerance"]
    d = np.hypot(*(res.sgc - goal).T)
    assert d[-1] <= tol
    assert np.all(d[:-1] > tol)  # it stops at the first arrival
    ev = [e for e in res.events if e.kind == "goal"]
    assert len(ev) == 1 and ev[0].t == pytest.approx(res.t[-1])
    # The reference runs along the rounded path at the mission speed, so arrival comes
    # when it is `tol` short of the end of the path.
    pts = [sc["mission.start"], *sc["mission.waypoints"], sc["mission.goal"]]
    length = rounded_length(pts, sc["planner.turn_radius"])
    assert res.time_to_goal == pytest.approx((length - tol) / sc["mission.speed"], abs=1.5)
    # Every UAV stays well clear of the known obstacles.
    assert np.nanmin(res.min_distances().known_obstacle) > 50.0


# ----------------------------------------------------------------------------------
# chattering: the paper's gain with sign() against the equivalent law with sat
# ----------------------------------------------------------------------------------
def test_paper_gain_with_sign_chatters_and_equivalent_sat_does_not():
    """Total variation of u2 for gain='paper'+sign exceeds that of 'equivalent'+sat by ≥ 1000×."""
    smooth = sw.simulate(
        straight(**{"controller.gain": "equivalent", "controller.switching": "sat"})
    )
    chatter = sw.simulate(straight(**{"controller.gain": "paper", "controller.switching": "sign"}))
    tv_smooth = total_variation(smooth.controls[..., 1])
    tv_chatter = total_variation(chatter.controls[..., 1])
    assert tv_chatter > 1000.0 * tv_smooth, (tv_chatter, tv_smooth)
    # The paper's bound J̄ is so large that it pins the inputs to their limits, bang-bang.
    u2 = chatter.controls[chatter.t > 5.0, :, 1]
    assert np.mean(np.isclose(np.abs(u2), U2_MAX)) > 0.5
    assert np.abs(smooth.controls[smooth.t > 5.0]).max() < 0.5 * U1_MAX


# ----------------------------------------------------------------------------------
# determinism, persistence, Table 1
# ----------------------------------------------------------------------------------
ARRAY_FIELDS = (
    "t", "positions", "velocities", "speeds", "headings", "controls",
    "sliding", "sgc", "reference", "active", "path",
)  # fmt: skip


def test_same_seed_is_bit_identical_and_seeds_differ():
    """A scenario and seed give bit-identical arrays; another seed gives another spawn."""
    sc = straight(duration=30.0, **{"uncertainty.f1.phase": "random"})
    a, b = sw.simulate(sc), sw.simulate(sc)
    for k in ARRAY_FIELDS:
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert a.events == b.events
    for k in sw.MinDistances.FIELDS:
        assert np.array_equal(a.min_distances()[k], b.min_distances()[k], equal_nan=True)
    c = sw.simulate(sc.replace(**{"sim.seed": 2}))
    assert not np.allclose(a.positions[0], c.positions[0])
    for r in (a, c):  # both spawns are in the disc of radius 150 ft about the start
        assert np.hypot(*r.positions[0].T).max() <= 150.0 + 1e-9


def _eventful():
    """A short run with a failure, a reshaped pop-up and a goal."""
    sc = straight(duration=120.0, goal=(12000.0, 0.0))
    d = sc.to_dict()
    d["obstacle"] = [
        {"kind": "circle", "center": [6000.0, 300.0], "radius": 300.0, "appear_at": 5.0}
    ]
    d["failure"] = [{"agent": 1, "at": 8.0}]
    return sw.Scenario.from_dict(d)


def test_result_save_load_round_trips(tmp_path):
    """Result.save/load keep every array field, the events, Table 1 and the scenario."""
    res = sw.simulate(_eventful())
    kinds = {e.kind for e in res.events}
    assert {"failure", "popup", "goal"} <= kinds
    p = res.save(tmp_path / "run.npz")
    back = sw.Result.load(p)
    for k in ARRAY_FIELDS:
        x, y = getattr(res, k), getattr(back, k)
        assert x.shape == y.shape and x.dtype == y.dtype, k
        assert np.array_equal(x, y), k
    assert back.events == res.events
    for k in sw.MinDistances.FIELDS:
        assert np.array_equal(back.min_distances()[k], res.min_distances()[k], equal_nan=True), k
    assert back.min_distances().to_dict().keys() == res.min_distances().to_dict().keys()
    assert str(back.min_distances()) == str(res.min_distances())
    assert sw.Scenario.from_dict(back.scenario) == _eventful()


def _with_popup_off_the_first_leg():
    sc = sw.Scenario.builtin("tracking")
    d = sc.to_dict()
    d["obstacle"].append(
        {"kind": "circle", "center": [9000.0, 0.0], "radius": 300.0, "appear_at": 20.0}
    )
    return sw.Scenario.from_dict(d)


def _frame_minima(res, sc):
    """Table 1 recomputed with numpy from the recorded frames (active UAVs only)."""
    P, act, t = res.positions, res.active, res.t
    n = P.shape[1]
    D = np.linalg.norm(P[:, :, None, :] - P[:, None, :, :], axis=3)
    D[:, np.arange(n), np.arange(n)] = np.inf
    both = act[:, :, None] & act[:, None, :]
    inter = np.where(both, D, np.inf).min(axis=(0, 2))
    known = np.full(n, np.inf)
    popup = np.full(n, np.inf)
    for o in sc.obstacles():
        for i in range(n):
            mask = act[:, i] & (t >= o["appear_at"] - 1e-9 if o["popup"] else True)
            dist = o["shape"].distance(P[mask, i]).min()
            if o["popup"]:
                popup[i] = min(popup[i], dist)
            else:
                known[i] = min(known[i], dist)
    return {"inter_uav": inter, "known_obstacle": known, "popup": popup}


def test_min_distances_are_minima_over_every_step():
    """Table 1 is the same for record_every = 1 and 50, and is the minimum over all steps."""
    sc = _with_popup_off_the_first_leg()
    r1 = sw.simulate(sc.replace(**{"sim.record_every": 1}))
    r50 = sw.simulate(sc.replace(**{"sim.record_every": 50}))
    assert len(r50.t) * 40 < len(r1.t)
    m1, m50 = r1.min_distances(), r50.min_distances()
    assert len(m1) == sc.count
    for k in sw.MinDistances.FIELDS:
        assert np.all(np.isfinite(m1[k])), k
        assert np.array_equal(m1[k], m50[k]), k
    every = _frame_minima(r1, sc)
    sparse = _frame_minima(r50, sc)
    for k in sw.MinDistances.FIELDS:
        assert np.allclose(m1[k], every[k], rtol=1e-12, atol=1e-9), k
        assert np.all(m50[k] <= sparse[k] + 1e-9), k
    # The sparse frames miss the closest approach somewhere: the minima are not theirs.
    assert any(np.any(m50[k] < sparse[k] - 1e-3) for k in sw.MinDistances.FIELDS)
    d = m1.to_dict()
    assert set(d) == set(sw.MinDistances.FIELDS)
    assert all(isinstance(v, np.ndarray) for v in d.values())
    assert len(str(m1).splitlines()) >= sc.count + 1


def test_min_distances_are_nan_without_such_obstacle():
    """With no pop-up the pop-up column is NaN; with no obstacle both obstacle columns are."""
    m = sw.simulate(sw.Scenario.builtin("tracking")).min_distances()
    assert np.all(np.isnan(m.popup)) and np.all(np.isfinite(m.known_obstacle))
    m = sw.simulate(straight(duration=5.0)).min_distances()
    assert np.all(np.isnan(m.popup)) and np.all(np.isnan(m.known_obstacle))
    assert np.all(np.isfinite(m.inter_uav))


# ----------------------------------------------------------------------------------
# failures
# ----------------------------------------------------------------------------------
def test_scheduled_failure_freezes_the_agent():
    """[[failure]] agent=2 at=20: one 'failure' event, then UAV 2 is frozen and out of the SGC."""
    res = sw.simulate(straight(**{"failure": [{"agent": 2, "at": 20.0}]}))
    ev = [e for e in res.events if e.kind == "failure"]
    assert len(ev) == 1 and ev[0].agent == 2 and ev[0].t == pytest.approx(20.0, abs=0.011)
    after = res.t >= 20.0 - 1e-9
    assert np.all(res.active[~after]) and not np.any(res.active[after, 2])
    assert np.all(res.active[:, [0, 1, 3, 4, 5]])
    frozen = res.positions[after, 2]
    assert np.array_equal(frozen, np.broadcast_to(frozen[0], frozen.shape))
    assert res.positions[-1, 2, 0] < res.positions[-1, [0, 1, 3, 4, 5], 0].min() - 5000.0
    # The SGC of eq. (8) is over the UAVs still in the swarm.
    live = [0, 1, 3, 4, 5]
    assert np.allclose(res.sgc[after], res.positions[after][:, live].mean(axis=1), atol=1e-9)
    # and the five keep tracking.
    e = np.hypot(*(res.sgc - res.reference).T)
    assert e[res.t > 40.0].max() < 20.0


def test_recorded_speed_is_the_norm_of_the_recorded_velocity():
    """speeds and velocities agree for every frame and UAV, a failed (stopped) one included."""
    res = sw.simulate(straight(duration=30.0, **{"failure": [{"agent": 2, "at": 20.0}]}))
    norm = np.hypot(res.velocities[..., 0], res.velocities[..., 1])
    err = np.abs(norm - res.speeds)
    assert err[res.active].max() < 1e-9
    bad = ~res.active & (err > 1e-9)
    assert not bad.any(), (
        f"{bad.sum()} frames of failed UAVs have |velocity| != speed, "
        f"e.g. |v| = {norm[bad][0]:.3f} but speed = {res.speeds[bad][0]:.3f}"
    )


def test_simulator_fail_takes_an_agent_out_now():
    """Simulator.fail(3) at t = 10 s freezes UAV 3, logs a failure event, rejects bad indices."""
    sim = sw.Simulator(straight())
    assert sim.step(1000) == 1000
    assert sim.time == pytest.approx(10.0)
    sim.fail(3)
    before = np.array(sim.positions, copy=True)
    assert not sim.active[3] and sim.active.sum() == 5
    sim.step(500)
    assert sim.time == pytest.approx(15.0)
    after = np.asarray(sim.positions)
    assert np.array_equal(after[3], before[3])
    moved = np.hypot(*(after - before).T)
    assert np.all(np.delete(moved, 3) > 900.0)  # 5 s at about 200 ft/s
    res = sim.result()
    ev = [e for e in res.events if e.kind == "failure"]
    assert len(ev) == 1 and ev[0].agent == 3 and ev[0].t == pytest.approx(10.0)
    assert not res.active[-1, 3]
    sim.fail(3)  # failing it again changes nothing
    assert len([e for e in sim.result().events if e.kind == "failure"]) == 1
    with pytest.raises(ValueError):
        sim.fail(6)


# ----------------------------------------------------------------------------------
# pop-up threats, eqs. (34)-(36)
# ----------------------------------------------------------------------------------
def test_popup_oval_follows_eq36():
    """At detection the oval is along the path, b = r, a = max(r, −max x_ort − ρ0) (eq. 36)."""
    res = sw.simulate(popup_on_path(True))
    ev = [e for e in res.events if e.kind == "popup"]
    assert len(ev) == 1 and ev[0].t == pytest.approx(10.0)
    k = int(np.argmin(np.abs(res.t - ev[0].t)))
    x_ort = res.positions[k, :, 0] - 8000.0  # the path is along +x through the centre
    a = max(400.0, -x_ort.max() - 400.0)
    assert a > 4000.0  # detected far ahead: a long oval
    det = ev[0].detail
    assert det["reshaped"] is True
    assert np.allclose(det["center"], [8000.0, 0.0])
    assert np.allclose(det["semi_axes"], [a, 400.0], rtol=1e-9)
    assert abs(math.remainder(det["angle"], math.pi)) < 1e-9
    # reshape = false keeps the circle.
    ev = [e for e in sw.simulate(popup_on_path(False)).events if e.kind == "popup"]
    assert len(ev) == 1 and ev[0].detail["reshaped"] is False
    assert np.allclose(ev[0].detail["semi_axes"], [400.0, 400.0])


def test_popup_detect_range_triggers_when_the_leader_is_that_close():
    """With detect_range = 2000 ft, detection is at the first step a UAV is within 2000 ft."""
    res = sw.simulate(popup_on_path(True, **{"obstacle[0].detect_range": 2000.0}))
    ev = [e for e in res.events if e.kind == "popup"]
    assert len(ev) == 1
    circle = sw.Circle([8000.0, 0.0], 400.0)
    near = np.array([circle.distance(P).min() for P in res.positions])
    first = np.flatnonzero((near <= 2000.0) & (res.t >= 10.0 - 1e-9))[0]
    assert ev[0].t == pytest.approx(res.t[first])
    lead = (res.positions[first, :, 0] - 8000.0).max()
    assert ev[0].detail["semi_axes"][0] == pytest.approx(max(400.0, -lead - 400.0))


def test_popup_reshape_gives_more_clearance_than_the_circle():
    """A pop-up on the path: reshape=true clears it by > 40 ft for every seed; false by less."""
    clear = {True: [], False: []}
    for seed in range(6):
        for reshape in (True, False):
            res = sw.simulate(popup_on_path(reshape, seed=seed))
            assert res.reached_goal, (seed, reshape)
            if reshape:
                assert not res.collisions, seed
            clear[reshape].append(float(np.nanmin(res.min_distances().popup)))
    t, f = np.array(clear[True]), np.array(clear[False])
    assert t.min() > 40.0, t
    assert np.all(t > f + 20.0), (t, f)
    assert f.max() < t.min(), (t, f)
