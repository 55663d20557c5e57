"""Changing a run in flight (issue 13; SPEC "Changing a run in flight"), checked against
oracles that do not come from the code under test: the same run scheduled in the file,
one uninterrupted run, Khatib's eq. (33) written out by hand, finite differences of
recorded velocities, brute force over recorded frames, and the eq. (7) equilibria."""

import itertools
import math
from importlib import resources

import numpy as np
import pytest
import swarmsmc as sw

ARRAYS = (
    "t",
    "positions",
    "velocities",
    "speeds",
    "headings",
    "controls",
    "sliding",
    "sgc",
    "reference",
    "active",
)
FRAME = ARRAYS[1:]


def _tracking(duration=30.0, **sim):
    """The built-in `tracking` scenario (6 UAVs, a given path past three circles), short."""
    d = sw.Scenario.builtin("tracking").to_dict()
    d["sim"].update(duration=duration, **sim)
    return d


def _straight(count, duration, record_every=1, **swarm):
    """`count` point-mass UAVs flying east along a straight, obstacle-free path."""
    s = {"count": count, "spawn": {"center": [0.0, 0.0], "radius": 150.0}, "heading_deg": 0.0}
    s.update(swarm)
    return {
        "sim": {"dt": 0.01, "duration": duration, "record_every": record_every},
        "swarm": s,
        "mission": {"start": [0.0, 0.0], "goal": [100000.0, 0.0]},
    }


def _tracking_toml():
    """The text of the built-in `tracking` scenario file."""
    f = resources.files("swarmsmc").joinpath("scenarios", "tracking.toml")
    return f.read_text(encoding="utf-8")


def _sim(d):
    return sw.Simulator(sw.Scenario.from_dict(d))


def _run(d):
    return sw.simulate(sw.Scenario.from_dict(d))


def _differing(a, b, names=ARRAYS):
    """The arrays of two results that are not bit-identical (shapes included)."""
    return [k for k in names if not np.array_equal(getattr(a, k), getattr(b, k))]


def _kinds(res, skip=()):
    return [(e.t, e.kind, e.agent) for e in res.events if e.kind not in skip]


def _pair_distances(X):
    """(T, N(N-1)/2) distances of every pair, brute force."""
    n = X.shape[1]
    cols = [
        np.linalg.norm(X[:, i] - X[:, j], axis=-1) for i, j in itertools.combinations(range(n), 2)
    ]
    return np.stack(cols, axis=-1)


def _slot_distances(slots):
    s = np.asarray(slots, dtype=float)
    return np.linalg.norm(s[:, None] - s[None], axis=-1)


def _khatib_circle(P, center, r, eta, rho0):
    """Eq. (33) for a circle, by hand: ρ and the velocity −∇J_obs = push(ρ)·n̂ at points P."""
    dv = P - center
    norm = np.linalg.norm(dv, axis=-1)
    rho = norm - r
    push = np.where(rho <= rho0, eta * (1.0 / rho - 1.0 / rho0) / rho**2, 0.0)
    return rho, push[..., None] * dv / norm[..., None]


# ---------------------------------------------------------------------------------------
# 1. A change scheduled in the file equals the same change through the API at that step.

D6 = [[0.0 if i == j else 100.0 + 10.0 * abs(i - j) for j in range(6)] for i in range(6)]

EQUIVALENT = {
    "formation": (
        {"at": 5.0, "kind": "formation", "spacing": 150.0, "blend": 5.0},
        500,
        lambda s: s.set_formation(spacing=150.0, blend=5.0),
    ),
    "formation-matrix": (
        {"at": 4.0, "kind": "formation", "formation": D6, "blend": 3.0},
        400,
        lambda s: s.set_formation(D=np.array(D6), blend=3.0),
    ),
    "formation-off-grid": (
        # 5.004 s is not a whole step: the change is due at the first step at or after
        # it, step 501 (t = 5.01 s).
        {"at": 5.004, "kind": "formation", "spacing": 80.0, "blend": 2.0},
        501,
        lambda s: s.set_formation(spacing=80.0, blend=2.0),
    ),
    "failure": (
        {"at": 7.0, "kind": "failure", "agent": 2},
        700,
        lambda s: s.fail(2),
    ),
    "controller": (
        {"at": 6.0, "kind": "controller", "boundary_layer": 2.0, "epsilon": 30.0},
        600,
        lambda s: s.set_controller(boundary_layer=2.0, epsilon=30.0),
    ),
    "controller-off-grid": (
        {"at": 6.004, "kind": "controller", "switching": "tanh"},
        601,
        lambda s: s.set_controller(switching="tanh"),
    ),
    "relocate": (
        {"at": 8.0, "kind": "relocate", "goal": [3000.0, 3000.0]},
        800,
        lambda s: s.set_goal((3000.0, 3000.0)),
    ),
}


@pytest.mark.parametrize("name", list(EQUIVALENT))
def test_a_file_event_equals_the_same_api_change_at_the_same_step(name):
    """Guards SPEC "bit-identical arrays": an [[event]] of each kind and the API call
    made after stepping to the same step give the same bits in every array, the same
    events (kinds, times, agents) and the same Table 1."""
    event, steps, change = EQUIVALENT[name]
    d = _tracking()
    d["event"] = [event]
    filed = _run(d)
    sim = _sim(_tracking())
    assert sim.step(steps) == steps
    change(sim)
    api = sim.run()
    assert _differing(filed, api) == []
    assert _kinds(filed) == _kinds(api)
    assert any(e.kind == event["kind"] for e in api.events)
    for k in ("inter_uav", "known_obstacle", "popup"):
        assert np.array_equal(getattr(filed.minima, k), getattr(api.minima, k), equal_nan=True)
    if name == "relocate":
        assert np.array_equal(filed.path, api.path, equal_nan=True)


def test_a_pop_up_that_leaves_equals_add_then_remove_obstacle():
    """Guards the equivalence for obstacles: a fixed pop-up (appear_at, disappear_at, not
    reshaped) equals add_obstacle at its appearance and remove_obstacle at its departure,
    bit for bit; the appearance is a "popup" event in one and an "obstacle" event in the
    other, at the same time, and every other event is the same."""
    popup = {
        "kind": "circle",
        "name": "P",
        "center": [3000.0, 250.0],
        "radius": 150.0,
        "appear_at": 5.0,
        "disappear_at": 20.0,
        "reshape": False,
    }
    d = _tracking()
    d["obstacle"].append(popup)
    filed = _run(d)
    sim = _sim(_tracking())
    sim.advance(5.0)
    k = sim.add_obstacle(sw.Circle((3000.0, 250.0), 150.0), name="P")
    assert k == 3
    sim.advance(15.0)
    sim.remove_obstacle("P")
    api = sim.run()
    assert _differing(filed, api) == []
    appear_f = [e for e in filed.events if e.kind == "popup"]
    appear_a = [e for e in api.events if e.kind == "obstacle" and e.detail["action"] == "added"]
    assert [e.t for e in appear_f] == [e.t for e in appear_a] == [5.0]
    rest_f = [e for e in filed.events if e.kind != "popup"]
    rest_a = [e for e in api.events if e not in appear_a]
    assert [(e.t, e.kind, e.agent) for e in rest_f] == [(e.t, e.kind, e.agent) for e in rest_a]
    assert [e.t for e in rest_a if e.kind == "obstacle"] == [20.0]
    # The pop-up came within its range of influence: the test exercises the potential.
    assert np.nanmin(api.minima.popup) < 400.0
    assert np.array_equal(filed.minima.popup, api.minima.popup)


def test_a_moving_obstacle_from_the_start_equals_add_obstacle_with_velocity():
    """Guards the equivalence for moving obstacles: one that moves from t = 0 and leaves
    at `disappear_at` equals add_obstacle(velocity=...) before the first step and
    remove_obstacle at that time; and a pop-up moving from t = 0 equals add_obstacle
    then set_obstacle_velocity, bit for bit."""
    moving = {
        "kind": "circle",
        "name": "M",
        "center": [3000.0, 1500.0],
        "radius": 150.0,
        "velocity": [0.0, -60.0],
        "disappear_at": 25.0,
    }
    d = _tracking()
    d["obstacle"].append(moving)
    filed = _run(d)
    sim = _sim(_tracking())
    # A known obstacle has the known defaults; an added one the pop-up defaults: same here.
    known = {"eta": d["obstacle_defaults"]["eta"], "influence": d["obstacle_defaults"]["influence"]}
    sim.add_obstacle(sw.Circle((3000.0, 1500.0), 150.0), name="M", velocity=(0.0, -60.0), **known)
    sim.advance(25.0)
    sim.remove_obstacle("M")
    api = sim.run()
    assert _differing(filed, api) == []
    assert _kinds(filed, skip=("obstacle",)) == _kinds(api, skip=("obstacle",))
    assert [e.t for e in filed.events if e.kind == "obstacle"] == [25.0]
    assert [e.t for e in api.events if e.kind == "obstacle"] == [0.0, 25.0]
    assert np.nanmin(api.minima.popup) < 400.0

    d = _tracking()
    d["obstacle"].append({**moving, "appear_at": 0.0, "reshape": False})
    del d["obstacle"][-1]["disappear_at"]
    filed = _run(d)
    sim = _sim(_tracking())
    sim.add_obstacle(sw.Circle((3000.0, 1500.0), 150.0), name="M")
    sim.set_obstacle_velocity("M", (0.0, -60.0))
    api = sim.run()
    assert _differing(filed, api) == []


def test_a_moving_pop_up_appearing_mid_run_equals_add_obstacle_where_it_is_now():
    """Guards SPEC "bit-identical arrays" for a moving pop-up that appears during the run
    (velocity + appear_at + disappear_at): the same change through the API is
    add_obstacle(its shape where it is now, velocity) at the appearance step and
    remove_obstacle at the departure step. The physics must agree to rounding; the
    contract asks for the same bits."""
    c, v, t_in, t_out = (3000.0, 1500.0), (0.0, -60.0), 5.0, 25.0
    d = _tracking()
    d["obstacle"].append(
        {
            "kind": "circle",
            "name": "M",
            "center": list(c),
            "radius": 150.0,
            "velocity": list(v),
            "appear_at": t_in,
            "disappear_at": t_out,
            "reshape": False,
        }
    )
    filed = _run(d)
    sim = _sim(_tracking())
    sim.advance(t_in)
    now = (c[0] + v[0] * sim.time, c[1] + v[1] * sim.time)
    sim.add_obstacle(sw.Circle(now, 150.0), name="M", velocity=v)
    sim.advance(t_out - t_in)
    sim.remove_obstacle("M")
    api = sim.run()
    assert np.nanmin(api.minima.popup) < 400.0  # it acted on the swarm
    for k in FRAME:
        np.testing.assert_allclose(getattr(api, k), getattr(filed, k), rtol=1e-9, atol=1e-9)
    assert [e.t for e in filed.events] == [e.t for e in api.events]
    assert _differing(filed, api) == []


# ---------------------------------------------------------------------------------------
# 2. A run in pieces equals one run.


def _busy_tracking():
    """Tracking with a formation change, a failure and a moving obstacle: state that
    must carry over between pieces (blend, failed UAV, obstacle motion, trackers)."""
    d = _tracking()
    d["event"] = [
        {"at": 4.0, "kind": "formation", "spacing": 140.0, "blend": 6.0},
        {"at": 9.0, "kind": "failure", "agent": 4},
        {"at": 12.0, "kind": "controller", "boundary_layer": 3.0},
    ]
    d["obstacle"].append(
        {
            "kind": "circle",
            "name": "M",
            "center": [3500.0, -3000.0],
            "radius": 150.0,
            "velocity": [0.0, 200.0],
        }
    )
    return d


def test_a_run_split_with_advance_equals_one_uninterrupted_run():
    """Guards "state can be carried over": a run advanced in odd pieces (1, 398, 1,
    799 steps, 0.01 s, 7, 433 steps, 3.337 s, ...) with result() taken between them,
    some ending on a scheduled change's step, ends bit-identical to one
    simulate(); each mid-run result ends with a frame at the current time, and its
    frames before that are the uninterrupted run's."""
    whole = _run(_busy_tracking())
    sim = _sim(_busy_tracking())
    # Piece ends at 399, 400 (the formation event's step), 1200 (the controller
    # event's step, applied in Python before the next piece), then odd counts.
    pieces = [("step", 1), ("step", 398), ("step", 1), ("step", 799), ("advance", 0.01)]
    pieces += [("step", 7), ("step", 433), ("advance", 3.337), ("advance", 5.55), ("step", 1)]
    for how, n in pieces:
        before = sim.steps_taken
        got = sim.step(n) if how == "step" else sim.advance(n)
        assert got == (n if how == "step" else round(n / 0.01))
        assert sim.steps_taken == before + got
        mid = sim.result()
        assert mid.t[-1] == sim.time
        assert np.all(np.diff(mid.t) > 0)
        # The recorded frames so far are the uninterrupted run's.
        m = len(mid.t) - 1
        assert np.array_equal(mid.t[:m], whole.t[:m])
        for k in FRAME:
            assert np.array_equal(getattr(mid, k)[:m], getattr(whole, k)[:m]), k
        assert np.array_equal(mid.positions[-1], sim.positions)
    rest = sim.run()
    assert _differing(whole, rest) == []
    assert _kinds(whole) == _kinds(rest)
    for k in ("inter_uav", "known_obstacle", "popup"):
        assert np.array_equal(getattr(whole.minima, k), getattr(rest.minima, k), equal_nan=True)


SNAPSHOT_CASES = {
    "nothing-due": {},
    "moving-obstacle": {
        "obstacle": {
            "kind": "circle",
            "name": "M",
            "center": [3000.0, -1500.0],
            "radius": 150.0,
            "velocity": [0.0, 150.0],
        }
    },
    "pop-up-appears-now": {
        "obstacle": {
            "kind": "circle",
            "name": "P",
            "center": [2900.0, 250.0],
            "radius": 150.0,
            "appear_at": 13.77,
            "reshape": False,
        }
    },
    "blend-in-progress": {
        "event": {"at": 10.0, "kind": "formation", "spacing": 150.0, "blend": 10.0}
    },
    "controller-event-due-now": {
        "event": {"at": 13.77, "kind": "controller", "boundary_layer": 1.0}
    },
}


@pytest.mark.parametrize("name", list(SNAPSHOT_CASES))
def test_the_last_frame_of_a_mid_run_result_is_the_frame_the_run_records_then(name):
    """Guards Simulator.result()'s promise "ending with a frame at the current state"
    (core: "its controls as the next step would apply them"): stopped at step 1377
    (t = 13.77 s, not a recorded step), the last frame of result() equals the frame an
    uninterrupted run with record_every = 1 records at 13.77 s, in every array. The
    oracle is the run itself; what is due at that step (an obstacle's motion, a pop-up
    appearing, a blend's weight, a scheduled controller change) must be in the frame."""
    case = SNAPSHOT_CASES[name]

    def scenario(record_every):
        d = _tracking(record_every=record_every)
        if "obstacle" in case:
            d["obstacle"].append(case["obstacle"])
        if "event" in case:
            d["event"] = [case["event"]]
        return d

    whole = _run(scenario(1))
    sim = _sim(scenario(10))
    sim.step(1377)
    last = sim.result()
    j = int(np.searchsorted(whole.t, last.t[-1]))
    assert whole.t[j] == last.t[-1] == sim.time
    assert np.array_equal(last.positions[-1], whole.positions[j])  # the state is right
    bad = {
        k: float(np.abs(getattr(last, k)[-1] - getattr(whole, k)[j]).max())
        for k in FRAME
        if not np.array_equal(getattr(last, k)[-1], getattr(whole, k)[j])
    }
    assert bad == {}


# ---------------------------------------------------------------------------------------
# 3. No silent no-ops.


@pytest.mark.parametrize(
    "attr, value",
    [
        ("goal", (30000.0, 20000.0)),
        ("formation", np.full((6, 6), 150.0)),
        ("scenario", None),
        ("nonexistent", 1),
        ("time", 5.0),
        ("positions", np.zeros((6, 2))),
    ],
)
def test_assigning_an_unknown_or_read_only_attribute_raises(attr, value):
    """Guards issue 13's "sim.goal = ... is accepted and does nothing": every assignment
    that is not a real setting raises AttributeError and changes nothing."""
    sim = _sim(_tracking())
    sim.advance(1.0)
    goal, pos = sim.goal.copy(), sim.positions.copy()
    if attr == "scenario":
        value = sw.Scenario.builtin("tactical")
    with pytest.raises(AttributeError):
        setattr(sim, attr, value)
    assert np.array_equal(sim.goal, goal)
    assert np.array_equal(sim.positions, pos)
    assert sim.scenario.name == "tracking"


# ---------------------------------------------------------------------------------------
# 4. Moving obstacles are physics.

ETA, RHO0 = 1.0e9, 400.0


def test_a_moving_obstacle_pushes_from_where_it_is_now_and_table_1_follows_it():
    """Guards "the Khatib push uses the distance to where the obstacle is now": one
    kinematic UAV (ẋ = −∇J_obs + v_cmd, eq. 9) meets a circle moving at 100 ft/s (from
    the file) and a circle added, set moving, then stopped through the API. Its recorded
    velocity equals eq. (33) evaluated by hand at the circles' positions c + v·t (and
    not at their starting places); Table 1's known/pop-up minima equal the brute-force
    minimum over every step of |x − c(t)| − r."""
    cA, wA, rA = np.array([2000.0, -1500.0]), np.array([0.0, 100.0]), 200.0
    cB, rB = np.array([3000.0, 700.0]), 150.0
    vcmd = np.array([100.0, 0.0])

    def run(record_every):
        d = {
            "sim": {"dt": 0.01, "duration": 40.0, "record_every": record_every},
            "swarm": {"model": "kinematic", "positions": [[0.0, 0.0]]},
            "mission": {"v_cmd": vcmd.tolist()},
            "obstacle_defaults": {"eta": ETA, "influence": RHO0},
            "obstacle": [
                {"kind": "circle", "center": cA.tolist(), "radius": rA, "velocity": wA.tolist()}
            ],
        }
        sim = _sim(d)
        sim.advance(20.0)
        sim.add_obstacle(sw.Circle(tuple(cB), rB), name="B", eta=ETA, influence=RHO0)
        sim.advance(2.0)
        sim.set_obstacle_velocity("B", (0.0, -120.0))
        sim.advance(4.0)
        sim.set_obstacle_velocity(1, (0.0, 0.0))
        return sim.run()

    res = run(1)
    t, X = res.t, res.positions[:, 0]
    A = cA + np.outer(t, wA)
    B = cB + np.outer(np.clip(t - 22.0, 0.0, 4.0), [0.0, -120.0])
    rhoA, pushA = _khatib_circle(X, A, rA, ETA, RHO0)
    rhoB, pushB = _khatib_circle(X, B, rB, ETA, RHO0)
    present_b = t >= 20.0
    want = vcmd + pushA + np.where(present_b[:, None], pushB, 0.0)
    assert rhoA.min() < 0.6 * RHO0 and rhoB[present_b].min() < 0.8 * RHO0  # both acted
    np.testing.assert_allclose(res.velocities[:, 0], want, rtol=0, atol=1e-8)
    # Had the push come from where the circles started, the velocities would differ.
    _, stale = _khatib_circle(X, cA, rA, ETA, RHO0)
    assert np.abs(res.velocities[:, 0] - (vcmd + stale)).max() > 10.0
    # Table 1 over every step (here every step is a frame).
    assert res.minima.known_obstacle[0] == pytest.approx(rhoA.min(), abs=1e-9)
    assert res.minima.popup[0] == pytest.approx(rhoB[present_b].min(), abs=1e-9)
    assert np.linalg.norm(X - cA, axis=1).min() - rA > rhoA.min() + 100.0

    coarse = run(25)
    assert np.array_equal(coarse.minima.known_obstacle, res.minima.known_obstacle)
    assert np.array_equal(coarse.minima.popup, res.minima.popup)
    # Per-step minima ≤ the minima over the recorded frames, within one frame of travel.
    tc, Xc = coarse.t, coarse.positions[:, 0]
    frame_a = (np.linalg.norm(Xc - (cA + np.outer(tc, wA)), axis=1) - rA).min()
    assert coarse.minima.known_obstacle[0] <= frame_a
    assert frame_a - coarse.minima.known_obstacle[0] < (100.0 + 150.0) * 25 * 0.01


def test_collision_episodes_follow_a_moving_obstacle():
    """Guards "the collision events follow the obstacle as it moves": a circle at
    300 ft/s with a weak η overruns a kinematic UAV at rest. The one collision event
    starts at the first step where the UAV is inside c + v·t and ends at the first step
    after, as brute force over every step finds."""
    c, w, r = np.array([-1000.0, 0.0]), np.array([300.0, 0.0]), 200.0
    d = {
        "sim": {"dt": 0.01, "duration": 8.0, "record_every": 1},
        "swarm": {"model": "kinematic", "positions": [[0.0, 0.0]]},
        "obstacle": [
            {
                "kind": "circle",
                "center": c.tolist(),
                "radius": r,
                "velocity": w.tolist(),
                "eta": 1.0e3,
            }
        ],
    }
    res = _run(d)
    inside = np.linalg.norm(res.positions[:, 0] - (c + np.outer(res.t, w)), axis=1) <= r
    assert inside.any() and not inside[-1]
    k0 = int(np.argmax(inside))
    k1 = k0 + int(np.argmin(inside[k0:]))
    assert inside[k0:k1].all() and not inside[k1:].any()
    hits = [e for e in res.events if e.kind == "collision"]
    assert len(hits) == 1
    assert hits[0].detail["with"] == "obstacle"
    assert hits[0].t == res.t[k0] and hits[0].detail["until"] == res.t[k1]


def test_the_feed_forward_follows_a_moving_obstacle():
    """Guards "the equivalent feed-forward d/dt ∇J includes the obstacle's own motion":
    a threat crossing at 200 ft/s passes within 0.6 ρ0 of a point-mass UAV. Without
    saturation, ‖s‖ stays far inside the boundary layer φ after reaching. The oracle that
    this needs the obstacle's velocity: a central difference of ∇J_obs (sw.obstacle_potential)
    along the run, with the obstacle moving, differs from the same difference with the
    obstacle frozen by more than 2·u0 (u0 = f̄ + ε of the law) for over 0.5 s: a law
    ignoring the obstacle's velocity would leave the layer by φ·error/u0 > 2φ."""
    c, w, r, phi, eps = (3500.0, -3000.0), (0.0, 200.0), 150.0, 5.0, 20.0
    d = {
        "sim": {"dt": 0.01, "duration": 30.0, "record_every": 1},
        "swarm": {"count": 1, "positions": [[0.0, 0.0]], "heading_deg": 0.0},
        "mission": {"start": [0.0, 0.0], "goal": [40000.0, 0.0]},
        "controller": {"boundary_layer": phi, "epsilon": eps},
        "obstacle_defaults": {"eta": ETA, "influence": RHO0},
        "obstacle": [{"kind": "circle", "center": list(c), "radius": r, "velocity": list(w)}],
    }
    res = _run(d)
    t, X, dt = res.t, res.positions[:, 0], 0.01
    C = np.asarray(c) + np.outer(t, w)
    rho = np.linalg.norm(X - C, axis=1) - r
    assert rho.min() < 0.6 * RHO0
    assert res.meta["stats"]["at_u1_limit"] == 0.0 and res.meta["stats"]["at_u2_limit"] == 0.0
    s = np.linalg.norm(res.sliding[:, 0], axis=1)
    near = rho < RHO0
    assert s[t > 3.0].max() < 0.1 * phi
    assert s[near].max() < 0.1 * phi
    assert res.minima.known_obstacle[0] == pytest.approx(rho.min(), abs=1e-9)

    circle = [sw.Circle(c, r)]

    def grad(P):  # ∇J_obs of the circle at its starting place, at points P
        return sw.obstacle_potential(P, circle, eta=ETA, influence=RHO0)[1]

    k = np.arange(1, len(t) - 1)
    rel = X - C + np.asarray(c)  # the UAV in the obstacle's own frame
    moving = (grad(rel[k + 1]) - grad(rel[k - 1])) / (2 * dt)
    frozen = (grad(X[k + 1] - C[k] + c) - grad(X[k - 1] - C[k] + c)) / (2 * dt)
    miss = np.linalg.norm(moving - frozen, axis=1)
    u0 = eps + 0.2  # ε plus f̄ (two sinusoids of amplitude 0.1 ft/s²)
    assert (miss > 2 * u0).sum() * dt > 0.5


# ---------------------------------------------------------------------------------------
# 5. Outside commands.


def test_a_commanded_uav_tracks_the_commanded_acceleration_and_returns_on_release():
    """Guards command/release: after ~0.5 s of reaching, the inertial acceleration of a
    commanded UAV (central difference of its recorded velocity, record_every = 1) is
    the command within 0.02 ft/s²; a command past V_max stops at V_max; after release
    the UAV's swarm-surface ‖s‖ comes back inside φ; one "command" event per engage and
    per release (a repeated command or release is not an event)."""
    d = _straight(4, 40.0)
    sim = _sim(d)
    sim.advance(5.0)
    sim.command(1, (0.0, 5.0))
    sim.command(2, (15.0, 0.0))
    sim.advance(3.0)
    sim.command(1, (0.0, 5.0))  # an update, not a new engagement
    sim.advance(7.0)
    for i in (1, 2, 1, 3):  # releasing twice, or an uncommanded UAV, is not an event
        sim.release(i)
    sim.advance(25.0)
    res = sim.result()
    t, dt = res.t, 0.01
    acc = (res.velocities[2:] - res.velocities[:-2]) / (2 * dt)
    tm = t[1:-1]
    track = (tm >= 5.5) & (tm < 15.0)
    assert np.abs(acc[track, 1] - [0.0, 5.0]).max() < 0.02
    # UAV 2 from 200 ft/s at 15 ft/s² meets V_max = 300 ft/s at 11.67 s.
    assert np.abs(acc[(tm >= 5.5) & (tm < 11.5), 2] - [15.0, 0.0]).max() < 0.02
    assert res.speeds[:, 2].max() <= 300.0 + 1e-9
    assert res.speeds[t >= 12.5, 2][: int(2 / dt)].min() > 300.0 - 0.1
    # Before the command and after the release, the swarm surface: back within φ.
    s = np.linalg.norm(res.sliding, axis=2)
    k = int(np.searchsorted(t, 15.0))
    assert s[k, 1] > 5.0 and s[k, 2] > 5.0
    assert s[t >= 30.0, :].max() < 5.0
    commands = [(e.t, e.agent, e.detail["engaged"]) for e in res.events if e.kind == "command"]
    assert commands == [(5.0, 1, True), (5.0, 2, True), (15.0, 1, False), (15.0, 2, False)]
    assert [
        e.detail["accel"] for e in res.events if e.kind == "command" and e.detail["engaged"]
    ] == [
        [0.0, 5.0],
        [15.0, 0.0],
    ]


def test_commanding_a_failed_uav_or_a_kinematic_swarm_raises():
    """Guards command's preconditions: a failed UAV and a kinematic agent (no
    acceleration to command) raise sw.ScenarioError, and nothing is recorded."""
    sim = _sim(_straight(3, 5.0))
    sim.advance(1.0)
    sim.fail(1)
    with pytest.raises(sw.ScenarioError, match="failed"):
        sim.command(1, (0.0, 1.0))
    kin = _sim({"sim": {"duration": 5.0}, "swarm": {"model": "kinematic", "count": 3}})
    with pytest.raises(sw.ScenarioError, match="point-mass"):
        kin.command(0, (1.0, 0.0))
    assert not any(e.kind == "command" for e in sim.result().events + kin.result().events)


# ---------------------------------------------------------------------------------------
# 6. Formation changes.


@pytest.mark.parametrize(
    "count, before, after", [(2, 100.0, 200.0), (2, 150.0, 80.0), (3, 100.0, 200.0)]
)
def test_a_small_swarm_blends_to_the_new_spacing_without_closing_in(count, before, after):
    """Guards set_formation(spacing=...) with a blend: for two UAVs, and for three (an
    equilateral triangle puts every pair at its own minimum), the eq. (7) equilibrium
    is every pair at exactly δ. During a 12 s blend no pair comes under
    0.25·min(δ_old, δ_new) at any step; 58 s after, every pair is at the new δ within 1 ft."""
    sim = _sim(_straight(count, 100.0, spacing=before))
    sim.advance(30.0)
    assert np.abs(_pair_distances(sim.positions[None]) - before).max() < 0.05 * before
    sim.set_formation(spacing=after, blend=12.0)
    sim.advance(70.0)
    res = sim.result()
    d = _pair_distances(res.positions)
    during = (res.t >= 30.0) & (res.t <= 42.0)
    assert d[during].min() >= 0.25 * min(before, after)
    assert np.nanmin(res.minima.inter_uav) >= 0.25 * min(before, after)
    assert np.abs(d[-1] - after).max() < 1.0
    ev = [e for e in res.events if e.kind == "formation"]
    assert [(e.t, e.detail["blend"], e.detail["spacing"]) for e in ev] == [(30.0, 12.0, after)]


def test_a_blend_taken_over_mid_way_moves_on_from_where_it_was():
    """Guards set_formation during a blend ("an ongoing one is taken over from where
    it is"): the potential, hence ∇J and the sliding variable s = v + ∇J − v_cmd, stays
    continuous at the takeover. The step-to-step change of s there is of the size of
    the other steps of the blend, and over a thousand times smaller than the jump an
    instant change to the same spacing makes at that moment."""

    def jump(blend):
        sim = _sim(_straight(3, 40.0, spacing=100.0))
        sim.advance(20.0)
        sim.set_formation(spacing=200.0, blend=10.0)
        sim.advance(5.0)
        sim.set_formation(spacing=120.0, blend=blend)
        sim.advance(5.0)
        r = sim.result()
        ds = np.linalg.norm(np.diff(r.sliding, axis=0), axis=2).max(axis=1)
        k = int(np.searchsorted(r.t, 25.0))  # the first frame after the change
        return ds[k - 1], ds[(r.t[1:] > 21.0) & (r.t[1:] < 30.0)].max()

    taken_over, blend_max = jump(10.0)
    instant, _ = jump(0.0)
    assert taken_over <= blend_max
    assert taken_over < 1e-3 * instant


def test_three_uavs_blend_to_a_delta_matrix_triangle():
    """Guards set_formation(D=...): three pair potentials whose minima δ_ij = 100, 150,
    200 ft form a triangle have that triangle as their global minimum, so the swarm
    settles there (within 1 ft) after a 10 s blend from δ = 100."""
    D = np.array([[0.0, 100.0, 150.0], [100.0, 0.0, 200.0], [150.0, 200.0, 0.0]])
    sim = _sim(_straight(3, 120.0, record_every=10, spacing=100.0))
    sim.advance(20.0)
    sim.set_formation(D=D, blend=10.0)
    sim.advance(100.0)
    res = sim.result()
    got = _pair_distances(res.positions[-1:])[0]
    np.testing.assert_allclose(got, D[np.triu_indices(3, 1)], atol=1.0)
    assert [e.detail["spacing"] for e in res.events if e.kind == "formation"] == [None]


def test_line_abreast_to_v_blend_keeps_every_pair_apart():
    """Guards the reconfiguration of issue 13 (restarting dropped the closest pair to
    26.7 ft): five UAVs in line abreast (δ = 150 ft) reblend over 15 s to a V whose
    δ_ij are its slots' distances. No pair comes under 0.25 × 150 ft at any step, no
    collision is reported, and 75 s after the blend ends every pair distance is the
    V's within 2 % of the spacing (the V is realisable, hence the potential's global
    minimum; c3 = 27 000 ft² keeps c2/c1 ≤ 10⁶ for the 600 ft pair, a soft well)."""
    line = [(0, 0), (0, 150), (0, -150), (0, 300), (0, -300)]
    vee = [(0, 0), (-150, 150), (-150, -150), (-300, 300), (-300, -300)]
    DL, DV = _slot_distances(line), _slot_distances(vee)
    # Not exactly collinear: a perfect line cannot bend (every force is along it).
    start = [[float(x) + dx, float(y)] for (x, y), dx in zip(line, (3, -7, 5, -4, 8), strict=True)]
    d = _straight(5, 110.0, formation=DL.tolist(), c1=0.03, c3=27000.0)
    d["swarm"]["positions"] = start
    del d["swarm"]["spawn"]
    sim = _sim(d)
    sim.advance(20.0)
    iu = np.triu_indices(5, 1)
    assert np.abs(_pair_distances(sim.positions[None])[0] - DL[iu]).max() < 1.0
    sim.set_formation(D=DV, blend=15.0)
    sim.advance(90.0)
    res = sim.result()
    P = _pair_distances(res.positions)
    assert P[res.t >= 20.0].min() >= 0.25 * 150.0
    assert np.nanmin(res.minima.inter_uav) >= 0.25 * 150.0
    assert not any(e.kind == "collision" for e in res.events)
    np.testing.assert_allclose(P[-1], DV[iu], atol=0.02 * 150.0)


# ---------------------------------------------------------------------------------------
# 7. Relocation.


def test_set_goal_replans_from_the_sgc_and_the_swarm_reaches_the_new_goal():
    """Guards set_goal: the path is replanned from the SGC at that time (res.path holds
    both paths, NaN-separated, the second starting at the SGC and ending at the new
    goal, clear of the known circle T1 by the planner's clearance), a "relocate" event
    carries the goal, and the run ends with a "goal" event within goal_tolerance of the
    NEW goal (distance checked against the recorded SGC)."""
    sc = sw.Scenario.from_dict(_tracking(duration=80.0))
    sim = sw.Simulator(sc)
    sim.advance(10.0)
    sgc = sim.sgc.copy()
    goal = (6000.0, 4000.0)
    ms = sim.set_goal(goal)
    assert math.isfinite(ms) and ms > 0
    assert np.array_equal(sim.goal, goal)
    res = sim.run()
    gaps = np.flatnonzero(np.isnan(res.path[:, 0]))
    assert len(gaps) == 1 and np.isnan(res.path[gaps[0]]).all()
    first, second = res.path[: gaps[0]], res.path[gaps[0] + 1 :]
    assert np.linalg.norm(first[-1] - sc["mission.goal"]) < 1e-6
    assert np.linalg.norm(second[0] - sgc) < 1e-6
    assert np.linalg.norm(second[-1] - goal) < 1e-6
    k = int(np.searchsorted(res.t, 10.0))
    assert res.t[k] == 10.0 and np.array_equal(res.sgc[k], sgc)
    t1 = np.linalg.norm(second - [4000.0, 900.0], axis=1) - 500.0
    assert t1.min() >= sc["planner.clearance"] - 1.0
    reloc = [e for e in res.events if e.kind == "relocate"]
    assert [(e.t, e.detail["goal"]) for e in reloc] == [(10.0, [6000.0, 4000.0])]
    arrived = [e for e in res.events if e.kind == "goal"]
    assert len(arrived) == 1 and arrived[0].t == res.t[-1] < 80.0
    dist = np.linalg.norm(res.sgc[-1] - goal)
    assert dist <= sc["mission.goal_tolerance"]
    assert arrived[0].detail["distance"] == pytest.approx(dist, rel=1e-12)


REPLAN_CASES = {
    # case: (T1's appear_at, what is done at t = 10 s before set_goal, avoided?)
    "known": (None, (), True),
    "known-removed": (None, ("remove",), False),
    "removed-then-added": (None, ("remove", "add"), True),
    "removed-then-added-moving": (None, ("remove", "add-moving"), False),
    "pop-up-not-yet-appeared": (20.0, (), False),
    "pop-up-appeared": (5.0, (), True),
}


@pytest.mark.parametrize("name", list(REPLAN_CASES))
def test_a_relocation_plans_around_exactly_the_obstacles_known_now(name):
    """Guards set_goal's "around the obstacles known now": the new goal lies so that the
    straight line from the SGC runs through T1 (centre (4000, 900), r = 500). The
    replanned path keeps the planner's clearance from T1's disc when T1 is there now (a
    known obstacle, an appeared pop-up, a threat added through the API) and goes
    straight through it when it is not (removed, not yet appeared, or moving: left to
    the potential). Distances are |p − c| − r at the path's samples."""
    appear_at, actions, avoided = REPLAN_CASES[name]
    d = _tracking()
    if appear_at is not None:
        d["obstacle"][0]["appear_at"] = appear_at
    sim = _sim(d)
    sim.advance(10.0)
    for a in actions:
        if a == "remove":
            sim.remove_obstacle("T1")
        elif a == "add":
            sim.add_obstacle(sw.Circle((4000.0, 900.0), 500.0), name="P")
        else:
            sim.add_obstacle(sw.Circle((4000.0, 900.0), 500.0), name="P", velocity=(0.0, 1.0))
    sim.set_goal((6000.0, 1800.0))
    path = sim.result().path
    second = path[np.flatnonzero(np.isnan(path[:, 0]))[-1] + 1 :]
    clearance = (np.linalg.norm(second - [4000.0, 900.0], axis=1) - 500.0).min()
    if avoided:
        assert clearance >= sim.scenario["planner.clearance"] - 1.0
    else:
        assert clearance < 0.0


def test_a_swarm_that_has_arrived_flies_on_to_a_relocated_goal():
    """Guards relocation after arrival: the run was over at the first goal; set_goal
    reopens it, the frames go on without a repeated time, and a second "goal" event
    comes within goal_tolerance of the new goal."""
    d = _straight(3, 80.0, record_every=10)
    d["mission"].update(goal=[4000.0, 0.0], goal_tolerance=300.0)
    sim = _sim(d)
    first = sim.run()
    assert sim.done and [e.kind for e in first.events] == ["goal"]
    sim.set_goal((4000.0, 4000.0))
    assert not sim.done
    res = sim.run()
    assert np.all(np.diff(res.t) > 0)
    goals = [e for e in res.events if e.kind == "goal"]
    assert len(goals) == 2 and goals[1].t == res.t[-1]
    assert np.linalg.norm(res.sgc[-1] - [4000.0, 4000.0]) <= 300.0


def test_set_goal_without_a_goal_to_move_raises():
    """Guards set_goal on a run with a constant command (no mission.goal): a
    ScenarioError naming the goal, and no relocation recorded."""
    sim = _sim({"sim": {"duration": 5.0}, "swarm": {"model": "kinematic", "count": 3}})
    with pytest.raises(sw.ScenarioError, match="goal"):
        sim.set_goal((1000.0, 0.0))
    res = sim.result()
    assert not any(e.kind == "relocate" for e in res.events)
    assert not np.isnan(res.path).any()


# ---------------------------------------------------------------------------------------
# 8. Bad input.

C0 = sw.Circle((3000.0, 0.0), 100.0)
BAD_CALLS = {
    "shape-str": (lambda s: s.add_obstacle("circle"), "shape"),
    "shape-tuple": (lambda s: s.add_obstacle(((0.0, 0.0), 5.0)), "shape"),
    "eta-negative": (lambda s: s.add_obstacle(C0, eta=-1.0), "eta"),
    "eta-nan": (lambda s: s.add_obstacle(C0, eta=float("nan")), "eta"),
    "influence-negative": (lambda s: s.add_obstacle(C0, influence=-5.0), "influence"),
    "velocity-nan": (lambda s: s.add_obstacle(C0, velocity=(float("nan"), 0.0)), "velocity"),
    "velocity-inf": (lambda s: s.add_obstacle(C0, velocity=(0.0, math.inf)), "velocity"),
    "velocity-3": (lambda s: s.add_obstacle(C0, velocity=(0.0, 1.0, 2.0)), "velocity"),
    "name-taken": (lambda s: s.add_obstacle(C0, name="T1"), "name"),
    "remove-unknown-name": (lambda s: s.remove_obstacle("nope"), "obstacle"),
    "remove-unknown-index": (lambda s: s.remove_obstacle(99), "obstacle"),
    "remove-negative-index": (lambda s: s.remove_obstacle(-1), "obstacle"),
    "velocity-unknown": (lambda s: s.set_obstacle_velocity("nope", (1.0, 1.0)), "obstacle"),
    "velocity-bad": (lambda s: s.set_obstacle_velocity("T1", (math.nan, 1.0)), "velocity"),
    "formation-both": (
        lambda s: s.set_formation(spacing=100.0, D=np.full((6, 6), 100.0)),
        "spacing",
    ),
    "formation-neither": (lambda s: s.set_formation(), "spacing"),
    "formation-shape": (lambda s: s.set_formation(D=np.full((5, 5), 100.0)), "formation"),
    "formation-asymmetric": (
        lambda s: s.set_formation(D=np.array(D6) + np.triu(np.ones((6, 6)), 1)),
        "formation[",
    ),
    "formation-negative": (lambda s: s.set_formation(spacing=-5.0), "spacing"),
    "formation-overflow": (lambda s: s.set_formation(spacing=1e6), "spacing"),
    "blend-negative": (lambda s: s.set_formation(spacing=100.0, blend=-1.0), "blend"),
    "controller-key": (lambda s: s.set_controller(foo=1), "foo"),
    "controller-layer": (lambda s: s.set_controller(boundary_layer=-1.0), "boundary_layer"),
    "controller-gain": (lambda s: s.set_controller(gain="bogus"), "gain"),
    "controller-switching": (lambda s: s.set_controller(switching="relu"), "switching"),
    "goal-nan": (lambda s: s.set_goal((math.nan, 0.0)), "goal"),
    "command-agent": (lambda s: s.command(6, (0.0, 1.0)), "agent"),
    "command-accel": (lambda s: s.command(0, (math.nan, 0.0)), "accel"),
    "release-agent": (lambda s: s.release(17), "agent"),
    "advance-negative": (lambda s: s.advance(-1.0), "seconds"),
}


@pytest.mark.parametrize("name", list(BAD_CALLS))
def test_a_bad_change_raises_a_scenario_error_naming_the_argument(name):
    """Guards "bad input gets a clear sw.ScenarioError naming the key": every bad
    argument of a change raises ScenarioError with the argument's name, and the run
    goes on unchanged (no event, same next step as a clean run)."""
    call, key = BAD_CALLS[name]
    sim, clean = _sim(_tracking(duration=3.0)), _sim(_tracking(duration=3.0))
    sim.advance(1.0)
    clean.advance(1.0)
    with pytest.raises(sw.ScenarioError) as err:
        call(sim)
    assert key in str(err.value)
    a, b = sim.run(), clean.run()
    assert _differing(a, b) == [] and _kinds(a) == _kinds(b)


def test_a_failure_out_of_range_names_the_argument_once():
    """Guards the message of sim.fail(i) for a UAV that does not exist: it names the
    argument as the user wrote it ("agent"), not an internal "agent.agent"."""
    sim = _sim(_tracking(duration=3.0))
    with pytest.raises(sw.ScenarioError) as err:
        sim.fail(6)
    assert "agent" in str(err.value) and "agent.agent" not in str(err.value)


BAD_FILES = {
    "unknown-kind": ('at = 5.0\nkind = "teleport"', "event[0].kind"),
    "missing-kind": ("at = 5.0", "event[0].kind"),
    "missing-at": ('kind = "formation"\nspacing = 150.0', "event[0].at"),
    "negative-at": ('at = -1.0\nkind = "formation"\nspacing = 150.0', "event[0].at"),
    "formation-without-spacing": ('at = 5.0\nkind = "formation"\nblend = 3.0', "event[0]"),
    "formation-wrong-size": (
        'at = 5.0\nkind = "formation"\nformation = [[0.0, 1.0], [1.0, 0.0]]',
        "event[0].formation",
    ),
    "agent-out-of-range": ('at = 5.0\nkind = "failure"\nagent = 6', "event[0].agent"),
    "agent-missing": ('at = 5.0\nkind = "failure"', "event[0].agent"),
    "relocate-without-goal": ('at = 5.0\nkind = "relocate"', "event[0].goal"),
    "controller-empty": ('at = 5.0\nkind = "controller"', "event[0]"),
    "controller-bad": (
        'at = 5.0\nkind = "controller"\nboundary_layer = -3.0',
        "event[0].boundary_layer",
    ),
    "key-of-another-kind": (
        'at = 5.0\nkind = "failure"\nagent = 1\nspacing = 3.0',
        "event[0].spacing",
    ),
}


@pytest.mark.parametrize("name", list(BAD_FILES))
def test_a_bad_event_in_a_scenario_file_is_rejected_at_load(name, tmp_path):
    """Guards the strict validation of [[event]]: each bad entry raises ScenarioError at
    load time naming the file and the key path."""
    body, key = BAD_FILES[name]
    p = tmp_path / "bad_event.toml"
    p.write_text(_tracking_toml() + "\n\n[[event]]\n" + body + "\n")
    with pytest.raises(sw.ScenarioError) as err:
        sw.Simulator(sw.Scenario.load(p))
    assert "bad_event.toml" in str(err.value)
    assert key in str(err.value)


@pytest.mark.parametrize(
    "extra, key",
    [
        ("velocity = [nan, 0.0]", "obstacle[3].velocity"),
        ("velocity = [1.0]", "obstacle[3].velocity"),
        ("appear_at = 5.0\ndisappear_at = 2.0", "obstacle[3].disappear_at"),
    ],
)
def test_a_bad_moving_obstacle_in_a_scenario_file_is_rejected_at_load(extra, key, tmp_path):
    """Guards the validation of an obstacle's velocity and disappear_at."""
    p = tmp_path / "bad_obstacle.toml"
    obstacle = '[[obstacle]]\nkind = "circle"\ncenter = [1.0, 2.0]\nradius = 3.0\n'
    p.write_text(_tracking_toml() + "\n\n" + obstacle + extra + "\n")
    with pytest.raises(sw.ScenarioError) as err:
        sw.Scenario.load(p)
    assert "bad_obstacle.toml" in str(err.value) and key in str(err.value)


def test_a_relocation_into_a_known_obstacle_in_the_file_is_rejected_at_load(tmp_path):
    """Guards "bad input ... at load time" for [[event]] kind = "relocate": a goal inside
    the known, fixed circle T1 (centre (4000, 900), r = 500) can be seen before the run.
    It must raise ScenarioError when the scenario is loaded and the Simulator built,
    naming the file and event[0].goal, not mid-run under the internal "mission.goal"."""
    p = tmp_path / "into_t1.toml"
    p.write_text(
        _tracking_toml() + '\n\n[[event]]\nat = 8.0\nkind = "relocate"\ngoal = [4000.0, 900.0]\n'
    )
    with pytest.raises(sw.ScenarioError) as err:
        sw.Simulator(sw.Scenario.load(p))  # before any step
    assert "into_t1.toml" in str(err.value) and "event[0].goal" in str(err.value)


def test_a_relocation_the_planner_cannot_do_names_the_users_key():
    """Guards the error of a relocation that cannot be planned (a goal 1e12 ft away,
    within the documented coordinate range): a ScenarioError naming the goal, not an
    internal key the user never wrote ("spacing: 30 ft is too fine ...")."""
    d = _tracking()
    d["event"] = [{"at": 8.0, "kind": "relocate", "goal": [1.0e12, 0.0]}]
    with pytest.raises(sw.ScenarioError) as err:
        _run(d)
    assert "goal" in str(err.value) and not str(err.value).startswith("spacing")


# ---------------------------------------------------------------------------------------
# 9. Memory stays bounded.


def test_collision_events_are_bounded_and_the_rest_counted():
    """Guards issue 19 item 2 (the hopping pair): two kinematic agents hopping across
    the collision distance every other step (Euler, dt = 50 s) for 60 000 steps make
    30 000 episodes for each UAV (brute force over every step). At most 10 000
    (trackers.rs MAX_COLLISION_EVENTS) are listed; listed + unlisted = all of them; the
    first ones listed carry the start, end and closest distance brute force finds."""
    d = {
        "sim": {"dt": 50.0, "duration": 50.0 * 60000, "integrator": "euler", "record_every": 1},
        "swarm": {
            "model": "kinematic",
            "positions": [[0.0, 0.0], [1.3, 0.0]],
            "spacing": 1.0,
            "c3": 1.0,
        },
    }
    res = _run(d)
    assert res.t[-1] == 50.0 * 60000
    dist = np.linalg.norm(res.positions[:, 0] - res.positions[:, 1], axis=1)
    close = dist < 1.0
    starts = np.flatnonzero(close & ~np.concatenate([[False], close[:-1]]))
    episodes = 2 * len(starts)  # one per UAV
    assert episodes > 10_000
    listed = [e for e in res.events if e.kind == "collision"]
    assert len(listed) == 10_000
    assert len(listed) + res.meta["stats"]["unlisted_collisions"] == episodes
    for e, k in zip(listed[0:20:2], starts[:10], strict=True):
        end = k + int(np.argmin(close[k:]))
        assert e.t == res.t[k] and e.detail["until"] == res.t[end]
        assert e.detail["distance"] == pytest.approx(dist[k:end].min(), rel=1e-12)


def test_a_failed_uavs_live_speed_is_zero_like_its_velocity():
    """Guards Simulator.speeds after a failure: the UAV has stopped, so its speed is 0,
    as its velocity and the recorded frames say (it once kept its last V)."""
    sc = sw.Scenario.builtin("tracking").replace(**{"failure": [{"agent": 2, "at": 1.0}]})
    sim = sw.Simulator(sc)
    sim.advance(2.0)
    assert sim.speeds[2] == 0.0 and np.all(sim.velocities[2] == 0.0)
    assert np.all(sim.speeds[[0, 1, 3, 4, 5]] > 0.0)
    res = sim.result()
    assert res.speeds[-1, 2] == 0.0


def test_a_kinematic_agents_live_speed_and_heading_are_those_of_its_velocity():
    """Guards Simulator.speeds/headings for kinematic agents: they are those of ẋ over
    the last step taken, as that step's frame records them (they once stayed at the
    scenario's initial swarm.speed and heading)."""
    sc = sw.Scenario.builtin("aggregation").replace(**{"sim.record_every": 1})
    sim = sw.Simulator(sc)
    sim.step(50)
    res = sim.result()
    k = int(np.flatnonzero(np.isclose(res.t, 49 * sc["sim.dt"]))[0])
    np.testing.assert_array_equal(sim.speeds, res.speeds[k])
    np.testing.assert_array_equal(sim.headings, res.headings[k])
    assert np.ptp(sim.speeds) > 0.0  # they differ from agent to agent
