"""Decentralized in fact (issue 24; SPEC "Sensing and communication"), checked against
oracles that do not come from the code under test: scipy's connected components of
the recorded frames, the exact (centralised) path, the physics of attraction, finite
differences of the recorded states, binomial statistics of independent losses, the
jammed pairs counted by hand from the recorded positions, threads 1 against 2, and the
same change scheduled in the file against made through the API."""

import math

import numpy as np
import pytest
import swarmsmc as sw
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from swarmsmc.result import ARRAYS as _RECORDED
from swarmsmc.result import OPTIONAL_ARRAYS

ARRAYS = (*_RECORDED, *OPTIONAL_ARRAYS)
DT = 0.01
G0 = 32.174  # ft/s²


def _tracking(duration, **keys):
    """The built-in `tracking` scenario (6 point-mass UAVs, δ = 100 ft), short, with
    `keys` (dotted) replaced."""
    return sw.Scenario.builtin("tracking").replace(**{"sim.duration": duration, **keys})


def _at(positions, duration, **keys):
    """`tracking` with the UAVs starting at `positions` (no seeded spawn draw: the seed
    then only drives the noise)."""
    pos = {"swarm.spawn": None, "swarm.count": None, "swarm.positions": positions}
    return _tracking(duration, **pos, **keys)


def _with(sc, **tables):
    """`sc` with lists of tables (``event``, ``zone``) set."""
    d = sc.to_dict()
    d.update(tables)
    return sw.Scenario.from_dict(d)


def _differing(a, b, names=ARRAYS):
    """The arrays of two results that are not bit-identical (shapes included)."""
    return [k for k in names if not np.array_equal(getattr(a, k), getattr(b, k))]


def _groups(frames, radius, active=None):
    """(T,) connected groups, per frame, of the graph linking the (active) points within
    `radius`: scipy's connected components of one block-diagonal graph over all frames,
    counting the labels of the active points of each frame."""
    frames = np.asarray(frames, dtype=float)
    t, n, _ = frames.shape
    active = np.ones((t, n), dtype=bool) if active is None else np.asarray(active)
    d = np.linalg.norm(frames[:, :, None] - frames[:, None], axis=-1)
    link = (d <= radius) & active[:, :, None] & active[:, None, :]
    f, i, j = np.nonzero(link)
    graph = csr_matrix((np.ones(f.size), (f * n + i, f * n + j)), shape=(t * n, t * n))
    _, labels = connected_components(graph, directed=False)
    labels = labels.reshape(t, n)
    return np.array([np.unique(lab[a]).size for lab, a in zip(labels, active, strict=True)])


def _estimate_errors(res):
    """(T, N) ‖ẑ_i − x_SGC‖ per frame and UAV (NaN for a UAV out of the swarm)."""
    return np.linalg.norm(res.sgc_estimates - res.sgc[:, None], axis=-1)


# ---------------------------------------------------------------------------------------
# 1. The sensing graph's connected groups, against scipy on every recorded frame.


def test_components_match_scipy_on_every_frame_and_splits_and_joins_are_events():
    """Guards `res.components` and the "split"/"join" events: with a 140 ft sensing
    range the tracking swarm starts in two groups, joins, and breaks into up to five past
    the obstacles; a UAV that fails at 30 s stays behind. At every step (record_every =
    1) the count equals scipy's connected components of the active UAVs within range at
    the recorded positions (the failed one does not count), and a split (1 → k > 1,
    detail k) and a join (back to 1) are events exactly at the frames where scipy's count
    changes so, and nowhere else."""
    sc = _with(
        _tracking(90.0, **{"sim.record_every": 1, "sensing.range": 140.0}),
        event=[{"at": 30.0, "kind": "failure", "agent": 2}],
    )
    res = sw.simulate(sc)
    assert res.components.shape == res.t.shape
    want = _groups(res.positions, 140.0, res.active)
    np.testing.assert_array_equal(res.components, want)
    # The run is one that exercises it: several counts, the failure, a split and a join.
    assert want.max() >= 4 and (want == 1).any()
    assert not res.active[-1, 2]
    expected = []
    # The first frame's groups are where the graph starts, not a split (a graph that
    # starts in several groups never was one).
    prev = want[0]
    for t, k in zip(res.t, want, strict=True):
        if prev == 1 and k > 1:
            expected.append((t, "split", {"groups": int(k)}))
        elif prev > 1 and k == 1:
            expected.append((t, "join", {"groups": 1}))
        prev = k
    got = [(e.t, e.kind, e.detail) for e in res.events if e.kind in ("split", "join")]
    assert got == expected
    assert {"split", "join"} <= {k for _, k, _ in got}
    assert res.stats["components_max"] == want.max()
    # A UAV out of the swarm has no estimate.
    gone = res.t >= 30.0 + DT
    assert np.isnan(res.sgc_estimates[gone, 2]).all()
    assert np.isfinite(res.sgc_estimates[:, [0, 1, 3, 4, 5]]).all()


@pytest.mark.parametrize(("count", "sensing", "links"), [(50, 120.0, 250.0), (200, 80.0, 300.0)])
def test_large_swarms_groups_and_links_match_brute_force(count, sensing, links):
    """Guards the neighbour search through the cell list (used above 8 UAVs): at every
    step of a 3 s run, the groups equal scipy's connected components within the sensing
    range, and the messages sent equal the ordered pairs within the communication range
    summed over the frames (one round every step), both brute force from the recorded
    positions."""
    keys = {
        "sim.record_every": 1,
        "swarm.count": count,
        "swarm.spawn.radius": 40.0 * math.sqrt(count) + 200.0,
        "sensing.range": sensing,
        "communication.sgc": "consensus",
        "communication.range": links,
    }
    res = sw.simulate(_tracking(3.0, **keys))
    np.testing.assert_array_equal(res.components, _groups(res.positions, sensing))
    assert res.components.max() > 1
    x = res.positions
    d = np.linalg.norm(x[:, :, None] - x[:, None], axis=-1)
    pairs = int(np.sum(d <= links)) - d.shape[0] * count
    # The round sent at the last state is never read: in flight at the end.
    last = int(np.sum(d[-1] <= links)) - count
    assert res.stats["messages_sent"] == pairs
    assert res.stats["messages_delivered"] == pairs - last
    assert res.stats["messages_in_flight"] == last > 0


# ---------------------------------------------------------------------------------------
# 2. The range cut-off.


def test_a_range_beyond_every_pair_flies_the_exact_path():
    """Guards the sensed path against the exact one: a sensing range (1e6 ft) larger
    than any pair's or obstacle's distance, without noise, takes the per-UAV sums of the
    sensed code but must fly the same trajectory as the default, centralised sensing to
    rounding (1e-6 ft, 1e-6 ft/s) over 30 s past T1."""
    sc = _tracking(30.0, **{"sim.record_every": 1})
    exact = sw.simulate(sc)
    sensed = sw.simulate(sc.replace(**{"sensing.range": 1e6}))
    np.testing.assert_allclose(sensed.positions, exact.positions, rtol=0, atol=1e-6)
    np.testing.assert_allclose(sensed.velocities, exact.velocities, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(sensed.components, np.ones_like(sensed.t))


# Two groups of three, 1300 ft apart across the path, each well inside 400 ft.
TWO_GROUPS = [[0.0, -700.0], [100.0, -650.0], [0.0, -600.0]] + [
    [0.0, 700.0],
    [100.0, 650.0],
    [0.0, 600.0],
]


def test_groups_farther_apart_than_the_range_do_not_attract():
    """Guards the range cut-off with physics as the oracle: two groups 1300 ft apart
    attract each other (Gazi's c1 term) under exact sensing, which closes their
    centroids by hundreds of feet in 10 s; with a 400 ft sensing range neither group
    senses the other, the common tracking term moves both alike, and their centroid
    separation stays within 5 ft of 1300. The sensing graph is two groups throughout."""

    def separation(res):
        return np.linalg.norm(res.positions[:, :3].mean(1) - res.positions[:, 3:].mean(1), axis=-1)

    sc = _at(TWO_GROUPS, 10.0, **{"sim.record_every": 1})
    exact = separation(sw.simulate(sc))
    res = sw.simulate(sc.replace(**{"sensing.range": 400.0}))
    cut = separation(res)
    assert exact[0] == pytest.approx(1300.0) and cut[0] == pytest.approx(1300.0)
    assert exact[0] - exact[-1] > 200.0
    assert np.abs(cut - 1300.0).max() < 5.0
    np.testing.assert_array_equal(res.components, np.full(res.t.shape, 2))
    want = _groups(res.positions, 400.0)
    np.testing.assert_array_equal(res.components, want)


def test_obstacles_beyond_the_range_do_not_push():
    """Guards the range cut-off for obstacles (eq. 33 within sensing range of the
    obstacle's edge): past T1 (ρ0 = 400 ft), whose edge stays more than 300 ft from
    every UAV, a 200 ft range flies exactly as if there were no obstacle at all, while
    an unlimited range (and exact sensing) is pushed by it."""

    def without_obstacles(sc):
        d = sc.to_dict()
        d["obstacle"] = []
        return sw.Scenario.from_dict(d)

    start = _tracking(1.0).initial_positions().tolist()
    sc = _at(start, 30.0, **{"sim.record_every": 1})
    t1 = np.array([4000.0, 900.0])
    for r, pushed in [(200.0, False), (1e6, True)]:
        with_t1 = sw.simulate(sc.replace(**{"sensing.range": r}))
        free = sw.simulate(without_obstacles(sc.replace(**{"sensing.range": r})))
        rho = np.linalg.norm(free.positions - t1, axis=-1) - 500.0
        assert 300.0 < rho.min() < 400.0  # within T1's influence, beyond 200 ft
        gap = np.abs(with_t1.positions - free.positions).max()
        assert (gap > 1.0) if pushed else (gap < 1e-9)


def test_a_sensing_rate_of_one_sample_per_step_is_every_step():
    """Guards sample-and-hold's step count: rate = 1/dt (100 Hz) samples at every step,
    so it flies bit-identically to the same sensed run without a rate."""
    sc = _tracking(20.0, **{"sensing.range": 150.0, "sensing.position_noise": 1.0})
    every = sw.simulate(sc)
    assert _differing(every, sw.simulate(sc.replace(**{"sensing.rate": 100.0}))) == []
    held = sw.simulate(sc.replace(**{"sensing.rate": 20.0}))
    assert _differing(every, held, names=("positions",)) == ["positions"]


# ---------------------------------------------------------------------------------------
# 3. Noise is on the measurements only, and seeded.


def test_measurement_noise_changes_the_flight_but_not_the_dynamics():
    """Guards "seeded, on the measurement only, never on the true state": 5 ft of
    position noise changes the trajectory flown, yet the recorded states still obey the
    vehicle's dynamics: each step's displacement is the trapezoid of the recorded
    velocities (to 1e-3 ft/s; noise on the recorded positions would show as hundreds of
    ft/s), the speeds are the velocities' norms within the 100–300 ft/s envelope, and the
    accelerations stay within the u1/u2 limits (1.5 g, 3 g)."""
    sc = _at(_tracking(1.0).initial_positions().tolist(), 20.0, **{"sim.record_every": 1})
    clean = sw.simulate(sc)
    noisy = sw.simulate(sc.replace(**{"sensing.position_noise": 5.0}))
    assert np.abs(noisy.positions - clean.positions).max() > 0.1
    x, v = noisy.positions, noisy.velocities
    fd = np.diff(x, axis=0) / DT
    np.testing.assert_allclose(fd, 0.5 * (v[1:] + v[:-1]), rtol=0, atol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(v, axis=-1), noisy.speeds, rtol=1e-12, atol=1e-9)
    assert noisy.speeds.min() >= 100.0 - 1e-6 and noisy.speeds.max() <= 300.0 + 1e-6
    accel = np.linalg.norm(np.diff(v, axis=0) / DT, axis=-1)
    assert accel.max() <= math.hypot(1.5 * G0, 3.0 * G0) * (1 + 1e-6)


def test_the_same_seed_gives_the_same_bits_and_another_seed_differs():
    """Guards the seeding of the noise: position and velocity noise with the same seed
    give bit-identical results (every array, the estimates and the groups included);
    with the start positions given, another seed changes only the noise, and the flight
    differs."""
    keys = {
        "sim.record_every": 1,
        "sensing.position_noise": 5.0,
        "sensing.velocity_noise": 1.0,
        "sensing.range": 300.0,
    }
    sc = _at(_tracking(1.0).initial_positions().tolist(), 10.0, **keys)
    a, b = sw.simulate(sc), sw.simulate(sc)
    assert _differing(a, b) == []
    assert a == b
    c = sw.simulate(sc.replace(**{"sim.seed": 1}))
    np.testing.assert_array_equal(c.positions[0], a.positions[0])
    assert np.abs(c.positions - a.positions).max() > 0.01


# ---------------------------------------------------------------------------------------
# 4. Consensus over perfect links.


def test_consensus_over_perfect_links_tracks_like_the_exact_sgc():
    """Guards SPEC's consensus target on `tracking` (300 s, unlimited range, no latency
    or loss): every UAV's own SGC estimate stays within 1 ft RMS of the true SGC, the
    RMS computed here from `res.sgc_estimates` and `res.sgc` (frames) agrees with the
    stat (every step) to 0.5 ft, the largest error is at least the frames' largest, and
    the tracking RMS (‖SGC − reference‖, computed here) is within 1% of the exact run's.
    With "exact", each estimate is the true SGC."""
    sc = _tracking(300.0)
    exact = sw.simulate(sc)
    cons = sw.simulate(sc.replace(**{"communication.sgc": "consensus"}))
    err = _estimate_errors(cons)
    rms = float(np.sqrt(np.mean(err**2)))
    assert rms <= 1.0
    assert cons.stats["sgc_estimate_rms"] <= 1.0
    assert abs(rms - cons.stats["sgc_estimate_rms"]) <= 0.5
    assert cons.stats["sgc_estimate_max"] >= err.max() - 1e-9

    def tracking_rms(res):
        return float(np.sqrt(np.mean(np.sum((res.sgc - res.reference) ** 2, axis=-1))))

    assert cons.reached_goal and exact.reached_goal
    assert tracking_rms(cons) == pytest.approx(tracking_rms(exact), rel=0.01)
    np.testing.assert_allclose(
        exact.sgc_estimates,
        np.broadcast_to(exact.sgc[:, None], exact.sgc_estimates.shape),
        rtol=0,
        atol=1e-6,
    )
    assert exact.stats["sgc_estimate_rms"] == 0.0


@pytest.mark.parametrize("leak", [0.2, 0.5])
def test_the_mean_estimate_error_decays_at_the_leak_rate_after_a_failure(leak):
    """Guards the estimator against its theory (Freeman, Yang & Lynch 2006): over
    symmetric, perfect links the consensus terms cancel in the sum, so the mean over the
    swarm of (ẑ_i − x_SGC) obeys e(k) = (1 − γ·dt)·e(k−1). A UAV failing at 5 s leaves
    the others' estimates at the old SGC, (5·SGC_after + x_failed)/6, an error of
    |x_failed − SGC_after|/6; from the next step on it decays by exactly 1 − γ·dt per
    step (to 1e-6 relative), and before the failure it is nil."""
    keys = {"sim.record_every": 1, "communication.sgc": "consensus", "communication.leak": leak}
    sc = _with(_tracking(10.0, **keys), event=[{"at": 5.0, "kind": "failure", "agent": 1}])
    res = sw.simulate(sc)
    a = res.active
    e = np.array(
        [(z[m] - c).mean(axis=0) for z, c, m in zip(res.sgc_estimates, res.sgc, a, strict=True)]
    )
    kf = int(np.argmax(~a[:, 1]))
    assert res.t[kf] == pytest.approx(5.0)
    assert np.linalg.norm(e[:kf], axis=1).max() < 1e-6
    jump = np.linalg.norm(res.positions[kf, 1] - res.sgc[kf]) / 6
    assert np.linalg.norm(e[kf]) == pytest.approx(jump, rel=1e-3)
    ratio = e[kf + 1 :] / e[kf:-1]
    np.testing.assert_allclose(ratio, 1.0 - leak * DT, rtol=1e-6)


def test_the_estimate_stats_are_those_of_every_step():
    """Guards `sgc_estimate_rms` and `sgc_estimate_max` ("over every step and every UAV
    in the swarm"): with every step recorded, a lossy, late, range-limited consensus run
    with a failure gives stats equal (to 1e-9) to the RMS and the max of ‖ẑ_i − x_SGC‖
    computed here over the frames and the UAVs still in the swarm; a failed UAV's
    estimate is NaN."""
    keys = {
        "sim.record_every": 1,
        "sensing.range": 130.0,
        "communication.sgc": "consensus",
        "communication.loss": 0.3,
        "communication.latency": 0.2,
    }
    sc = _with(_tracking(20.0, **keys), event=[{"at": 5.0, "kind": "failure", "agent": 1}])
    res = sw.simulate(sc)
    err, active = _estimate_errors(res), res.active
    assert np.isnan(err[~active]).all() and (~active).any()
    rms = float(np.sqrt(np.mean(err[active] ** 2)))
    assert res.stats["sgc_estimate_rms"] == pytest.approx(rms, rel=1e-9)
    assert res.stats["sgc_estimate_max"] == pytest.approx(float(err[active].max()), rel=1e-9)


# ---------------------------------------------------------------------------------------
# 5. Random loss.


@pytest.mark.parametrize("rate", [None, 20.0])
def test_losses_are_binomial_and_the_counts_add_up(rate):
    """Guards `communication.loss` (independent per message and receiver) and the
    message counts: sent = delivered + lost + jammed; one message per ordered pair and
    round, a round every step or every 1/(rate·dt) steps (including the last frame's);
    lost/sent within 4 binomial standard deviations of loss = 0.4; and, every step,
    with no latency, a UAV hears nobody exactly when all five messages to it were lost
    (probability 0.4⁵), so the isolated UAV-steps are binomial too (plus the first
    step, before any message was sent)."""
    p, n = 0.4, 6
    keys = {"sim.record_every": 1, "communication.sgc": "consensus", "communication.loss": p}
    if rate is not None:
        keys["communication.rate"] = rate
    res = sw.simulate(_tracking(20.0, **keys))
    s = res.stats
    sent = s["messages_sent"]
    unread = s["messages_in_flight"] + s["messages_dropped"]
    assert sent == s["messages_delivered"] + s["messages_lost"] + s["messages_jammed"] + unread
    assert s["messages_jammed"] == 0
    period = 1 if rate is None else round(1 / (rate * DT))
    k = np.round(res.t / DT).astype(int)
    assert sent == n * (n - 1) * int(np.sum(k % period == 0))
    sigma = math.sqrt(p * (1 - p) / sent)
    assert abs(s["messages_lost"] / sent - p) <= 4 * sigma
    if rate is None:
        steps = n * len(res.t)
        isolated = s["sgc_isolated"] * steps
        assert isolated == pytest.approx(round(isolated), abs=1e-6)
        q, trials = p ** (n - 1), n * (len(res.t) - 1)
        assert abs(isolated - n - q * trials) <= 4 * math.sqrt(trials * q * (1 - q))


@pytest.mark.parametrize("latency", [0.0, 0.5, 1.0])
def test_latency_delays_the_first_messages_by_whole_steps(latency):
    """Guards `communication.latency`: a message sent at step k is read at step
    k + 1 + latency/dt, so with perfect links every UAV hears nobody for exactly the
    first 1 + latency/dt steps (no message has arrived yet) and never after; the
    estimator stays stable under the delay (every estimate within 10 ft of the SGC)."""
    n = 6
    keys = {"communication.sgc": "consensus", "communication.latency": latency}
    res = sw.simulate(_tracking(20.0, **{"sim.record_every": 1, **keys}))
    isolated = res.stats["sgc_isolated"] * n * len(res.t)
    assert isolated == pytest.approx(n * (1 + round(latency / DT)))
    assert res.stats["sgc_estimate_max"] < 10.0
    assert np.isfinite(res.sgc_estimates).all()


# ---------------------------------------------------------------------------------------
# 6. Zones.


def _inside_circle(center, radius, velocity=(0.0, 0.0)):
    def inside(x, t):
        c = np.asarray(center) + t[:, None] * np.asarray(velocity)
        return np.linalg.norm(x - c[:, None], axis=-1) <= radius

    return inside


def _inside_box(lo, hi):
    def inside(x, t):
        return ((x >= lo) & (x <= hi)).all(axis=-1)

    return inside


def _inside_ellipse(center, semi_axes, angle_deg):
    def inside(x, t):
        a = math.radians(angle_deg)
        d = x - np.asarray(center)
        u = d[..., 0] * math.cos(a) + d[..., 1] * math.sin(a)
        v = -d[..., 0] * math.sin(a) + d[..., 1] * math.cos(a)
        return (u / semi_axes[0]) ** 2 + (v / semi_axes[1]) ** 2 <= 1.0

    return inside


JAMMING = {
    "start": (
        {"kind": "circle", "center": [0.0, 0.0], "radius": 3000.0},
        _inside_circle([0.0, 0.0], 3000.0),
    ),
    "moving": (
        {"kind": "circle", "center": [-3000.0, 0.0], "radius": 1500.0, "velocity": [250.0, 0.0]},
        _inside_circle([-3000.0, 0.0], 1500.0, [250.0, 0.0]),
    ),
    "timed": (
        {
            "kind": "circle",
            "center": [0.0, 0.0],
            "radius": 1e5,
            "appear_at": 5.0,
            "disappear_at": 12.0,
        },
        lambda x, t: np.broadcast_to(((t >= 5.0 - 1e-9) & (t < 12.0 - 1e-9))[:, None], x.shape[:2]),
    ),
    "timed-moving": (
        {
            "kind": "circle",
            "center": [-1000.0, 0.0],
            "radius": 1000.0,
            "velocity": [200.0, 0.0],
            "appear_at": 8.0,
            "disappear_at": 20.0,
        },
        lambda x, t: (
            _inside_circle([-1000.0, 0.0], 1000.0, [200.0, 0.0])(x, t)
            & ((t >= 8.0 - 1e-9) & (t < 20.0 - 1e-9))[:, None]
        ),
    ),
    "polygon": (
        {
            "kind": "polygon",
            "vertices": [[1000.0, -500.0], [3000.0, -500.0], [3000.0, 500.0], [1000.0, 500.0]],
        },
        _inside_box([1000.0, -500.0], [3000.0, 500.0]),
    ),
    "ellipse": (
        {
            "kind": "ellipse",
            "center": [2000.0, 0.0],
            "semi_axes": [1000.0, 300.0],
            "angle_deg": 30.0,
        },
        _inside_ellipse([2000.0, 0.0], [1000.0, 300.0], 30.0),
    ),
}


@pytest.mark.parametrize("name", list(JAMMING))
def test_a_jamming_zone_drops_exactly_the_messages_into_or_out_of_it(name):
    """Guards `effect = "jamming"` (no message in or out), for each shape, a moving zone
    and one that appears and disappears: every step's messages with a sender or a
    receiver inside are jammed, and the count is the number of such ordered pairs,
    counted here from the recorded positions at every step with the shape written out
    by hand (where the moving zone is at t: centre + velocity·t; the timed one acts on
    [appear_at, disappear_at)); the others are delivered, and UAVs that hear nobody are
    reported (sgc_isolated > 0)."""
    geometry, inside_of = JAMMING[name]
    zone = {"effect": "jamming", **geometry}
    keys = {"sim.record_every": 1, "communication.sgc": "consensus"}
    res = sw.simulate(_with(_tracking(30.0, **keys), zone=[zone]))
    n = res.positions.shape[1]
    inside = inside_of(res.positions, res.t)
    out = (~inside).sum(axis=1)
    jammed = int(np.sum(n * (n - 1) - out * (out - 1)))
    s = res.stats
    assert inside.any() and not inside.all()
    assert s["messages_jammed"] == jammed > 0
    assert s["messages_sent"] == n * (n - 1) * len(res.t)
    # The last state's round (its unjammed part) is never read: in flight at the end.
    assert s["messages_in_flight"] == out[-1] * (out[-1] - 1)
    assert s["messages_delivered"] == s["messages_sent"] - jammed - s["messages_in_flight"]
    assert s["sgc_isolated"] > 0


def test_zones_added_in_flight_jam_from_where_they_are_when_added():
    """Guards `sim.add_zone` geometry and timing: a circle added at 5 s moving at
    150 ft/s is at its given centre at 5 s and at centre + velocity·(t − 5) later, and a
    polygon added at 2 s and removed at 12 s acts on [2 s, 12 s); each jams exactly the
    ordered pairs with an end inside, counted here from the recorded positions."""
    sc = _tracking(30.0, **{"sim.record_every": 1, "communication.sgc": "consensus"})

    def jammed(res, inside):
        out = (~inside).sum(axis=1)
        return int(np.sum(30 - out * (out - 1)))

    sim = sw.Simulator(sc)
    sim.advance(5.0)
    sim.add_zone(sw.Circle((1000.0, 0.0), 800.0), "jamming", velocity=(150.0, 0.0))
    res = sim.run()
    t = res.t
    centre = np.array([1000.0, 0.0]) + (t[:, None] - 5.0) * np.array([150.0, 0.0])
    inside = np.linalg.norm(res.positions - centre[:, None], axis=-1) <= 800.0
    inside &= (t >= 5.0 - 1e-9)[:, None]
    assert inside.any()
    assert res.stats["messages_jammed"] == jammed(res, inside)

    sim = sw.Simulator(sc)
    sim.advance(2.0)
    box = [(1000.0, -500.0), (3000.0, -500.0), (3000.0, 500.0), (1000.0, 500.0)]
    k = sim.add_zone(sw.Polygon(box), "jamming")
    sim.advance(10.0)
    sim.remove_zone(k)
    res = sim.run()
    t = res.t
    inside = _inside_box([1000.0, -500.0], [3000.0, 500.0])(res.positions, t)
    inside &= ((t >= 2.0 - 1e-9) & (t < 12.0 - 1e-9))[:, None]
    assert inside.any()
    assert res.stats["messages_jammed"] == jammed(res, inside)


def test_remove_zone_stops_the_jamming():
    """Guards `sim.add_zone` / `sim.remove_zone`: a jamming zone over the whole field
    jams every message (the count grows, nothing is delivered, every UAV is isolated);
    once removed, the jammed count and the isolated UAV-steps stop growing and messages
    are delivered again. Both are "zone" events."""
    sim = sw.Simulator(_tracking(30.0, **{"communication.sgc": "consensus"}))
    k = sim.add_zone(sw.Circle((0.0, 0.0), 1e5), "jamming", name="everywhere")

    def counts():
        s = sim.result().stats
        # sgc_isolated is a fraction of the UAV-steps so far (the result's frame too).
        return (
            s["messages_jammed"],
            s["messages_delivered"],
            s["sgc_isolated"] * 6 * (sim.steps_taken + 1),
        )

    sim.advance(2.0)
    j1, d1, i1 = counts()
    sim.advance(2.0)
    j2, d2, i2 = counts()
    assert 0 < j1 < j2 and d1 == d2 == 0
    assert i2 == pytest.approx(6 * (sim.steps_taken + 1))
    sim.remove_zone("everywhere")
    sim.advance(2.0)
    j3, d3, i3 = counts()
    sim.advance(2.0)
    j4, d4, i4 = counts()
    assert j3 == j4 <= j2
    assert i3 == pytest.approx(i4) and i4 <= i2 + 6
    assert d4 > d3 > 0
    zones = [(e.t, e.detail) for e in sim.result().events if e.kind == "zone"]
    # Named as an obstacle's events are (third review: the zone's name was missing).
    name = "everywhere"
    assert zones == [
        (0.0, {"zone": k, "name": name, "action": "added"}),
        (4.0, {"zone": k, "name": name, "action": "removed"}),
    ]


def test_gps_denial_raises_the_estimate_error_while_inside():
    """Guards `effect = "gps_denied"` (default 100 ft of noise on a UAV's own position
    fix): a zone over the whole field from 10 s to 20 s raises the consensus estimate
    error from the baseline's (the same run without the zone) to tens of feet while it
    acts, and the error falls back below 1 ft once it has gone; before it appears the
    run is the baseline's, bit for bit."""
    zone = {
        "effect": "gps_denied",
        "kind": "circle",
        "center": [0.0, 0.0],
        "radius": 1e5,
        "appear_at": 10.0,
        "disappear_at": 20.0,
    }
    sc = _tracking(30.0, **{"sim.record_every": 1, "communication.sgc": "consensus"})
    base, denied = sw.simulate(sc), sw.simulate(_with(sc, zone=[zone]))
    t = denied.t
    before, during, after = t < 10.0, (t >= 11.0) & (t < 20.0), t >= 25.0
    e0, e1 = _estimate_errors(base).mean(1), _estimate_errors(denied).mean(1)
    np.testing.assert_array_equal(denied.sgc_estimates[before], base.sgc_estimates[before])
    assert e1[during].mean() > 20.0
    assert e1[during].mean() > 100 * e0[during].mean()
    assert e1[after].max() < 1.0
    assert denied.stats["sgc_estimate_rms"] > 10 * base.stats["sgc_estimate_rms"]


def test_live_estimates_under_exact_are_the_sgc_now():
    """Guards `Simulator.sgc_estimates` ("each UAV's own estimate of the SGC now: the
    true SGC with sgc = 'exact'"): after stepping, every UAV's estimate is sim.sgc, the
    mean of the current positions, and the estimate the result's last frame records."""
    sim = sw.Simulator(_tracking(30.0))
    sim.step(100)
    now = sim.positions.mean(axis=0)
    np.testing.assert_allclose(sim.sgc, now, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sim.result().sgc_estimates[-1], np.tile(now, (6, 1)), atol=1e-9)
    np.testing.assert_allclose(sim.sgc_estimates, np.tile(now, (6, 1)), rtol=0, atol=1e-6)


def test_the_summary_reports_splits_and_the_estimate_error():
    """Guards issue 24's "the summary says when the swarm split and joined again, and
    how far the estimates were off", and that a graph in several groups from the first
    step is not called a split: the summary says it started so, as scipy counts the first
    frame's groups, and the estimate error."""
    keys = {"sensing.range": 130.0, "communication.sgc": "consensus"}
    res = sw.simulate(_tracking(10.0, **keys))
    first = int(_groups(res.positions[:1], 130.0)[0])
    assert first > 1
    assert [e.kind for e in res.events if e.kind in ("split", "join")] == []
    assert res.stats["components_start"] == first
    assert res.stats["sgc_estimate_rms"] > 1.0
    text = res.summary().lower()
    assert f"started in {first} groups" in text and "estimate" in text
    assert "split into" not in text


# ---------------------------------------------------------------------------------------
# 7. Determinism.


def test_threads_do_not_change_a_range_limited_run_of_200():
    """Guards "same seed, same bits: threads 1 against 2" on a run that uses it all:
    200 UAVs with a 300 ft sensing range, position and velocity noise, consensus over
    600 ft links with 0.1 s latency and 20% loss, for 5 s. Every array (the estimates
    and the groups included), the events, the minima and the stats are bit-identical."""
    sc = _tracking(
        5.0,
        **{
            "swarm.count": 200,
            "swarm.spawn.radius": 1500.0,
            "sim.record_every": 5,
            "sensing.range": 300.0,
            "sensing.position_noise": 2.0,
            "sensing.velocity_noise": 0.5,
            "communication.sgc": "consensus",
            "communication.range": 600.0,
            "communication.latency": 0.1,
            "communication.loss": 0.2,
        },
    )
    one = sw.Simulator(sc, threads=1).run()
    two = sw.Simulator(sc, threads=2).run()
    assert _differing(one, two) == []
    assert one == two
    assert one.stats == two.stats
    assert one.stats["messages_lost"] > 0 and np.isfinite(one.sgc_estimates).all()


CHANGES = {
    "sensing": (
        [{"at": 10.0, "kind": "sensing", "range": 130.0, "position_noise": 2.0, "rate": 20.0}],
        lambda s: s.set_sensing(range=130.0, position_noise=2.0, rate=20.0),
    ),
    "communication": (
        [{"at": 10.0, "kind": "communication", "sgc": "consensus", "loss": 0.2, "latency": 0.1}],
        lambda s: s.set_communication(sgc="consensus", loss=0.2, latency=0.1),
    ),
    "both": (
        [
            {"at": 10.0, "kind": "sensing", "range": 130.0, "velocity_noise": 1.0},
            {"at": 10.0, "kind": "communication", "sgc": "consensus", "range": 150.0},
        ],
        lambda s: (
            s.set_sensing(range=130.0, velocity_noise=1.0),
            s.set_communication(sgc="consensus", range=150.0),
        ),
    ),
}


@pytest.mark.parametrize("name", list(CHANGES))
def test_a_file_event_equals_the_same_api_change_at_the_same_time(name):
    """Guards "API and file give the same bits": an [[event]] of kind "sensing" and/or
    "communication" at t = 10 s gives the same arrays (estimates and groups included),
    the same events (times, kinds, details), the same Table 1 and the same stats as
    calling set_sensing / set_communication after `sim.advance(10.0)`; and the change
    acted (the run differs from the one without it)."""
    events, change = CHANGES[name]
    sc = _tracking(20.0)
    filed = sw.simulate(_with(sc, event=events))
    sim = sw.Simulator(sc)
    assert sim.advance(10.0) == 1000
    change(sim)
    api = sim.run()
    assert _differing(filed, api) == []
    assert [(e.t, e.kind, e.agent, e.detail) for e in filed.events] == [
        (e.t, e.kind, e.agent, e.detail) for e in api.events
    ]
    assert sum(e.kind in ("sensing", "communication") for e in api.events) == len(events)
    assert filed.minima == api.minima
    assert filed.stats == api.stats
    assert _differing(filed, sw.simulate(sc), names=("positions",)) == ["positions"]


# ---------------------------------------------------------------------------------------
# 8. Clear errors, naming the key.

SLOTS = [[0.0, 0.0], [100.0, 0.0], [0.0, 100.0], [-100.0, 0.0], [0.0, -100.0], [100.0, 100.0]]

BAD_FILES = {
    "kinematic-sensing": ({"swarm.model": "kinematic", "sensing.range": 400.0}, "sensing"),
    "kinematic-consensus": (
        {"swarm.model": "kinematic", "communication.sgc": "consensus"},
        "communication.sgc",
    ),
    "slots-consensus": (
        {"swarm.formation_slots": SLOTS, "communication.sgc": "consensus"},
        "communication.sgc",
    ),
    "slots-sensing": ({"swarm.formation_slots": SLOTS, "sensing.rate": 10.0}, "sensing"),
    "sensing-rate": ({"sensing.rate": 200.0}, "sensing.rate"),
    "communication-rate": ({"communication.rate": 500.0}, "communication.rate"),
    "loss": ({"communication.loss": 1.5}, "communication.loss"),
    "negative-range": ({"sensing.range": -1.0}, "sensing.range"),
    "unknown-sensing": ({"sensing.foo": 1.0}, "sensing.foo"),
    "unknown-communication": ({"communication.delay": 1.0}, "communication.delay"),
    "unknown-sgc": ({"communication.sgc": "gossip"}, "communication.sgc"),
    "kp-too-fast": (
        {"communication.sgc": "consensus", "communication.kp": 200.0},
        "communication.kp",
    ),
}


@pytest.mark.parametrize("name", list(BAD_FILES))
def test_a_bad_sensing_or_communication_key_is_refused_by_name(name):
    """Guards the schema's and the cross-checks' messages: each invalid combination is a
    ScenarioError whose message names the offending key path."""
    keys, path = BAD_FILES[name]
    with pytest.raises(sw.ScenarioError) as err:
        _tracking(5.0, **keys)
    assert f"{path}:" in str(err.value)


BAD_TABLES = {
    "jamming-noise": (
        {
            "zone": [
                {
                    "effect": "jamming",
                    "kind": "circle",
                    "center": [0.0, 0.0],
                    "radius": 100.0,
                    "position_noise": 5.0,
                }
            ]
        },
        "zone[0].position_noise",
    ),
    "zone-effect": (
        {"zone": [{"effect": "fog", "kind": "circle", "center": [0.0, 0.0], "radius": 100.0}]},
        "zone[0].effect",
    ),
    "event-unknown": (
        {"event": [{"at": 1.0, "kind": "sensing", "foo": 1.0}]},
        "event[0].foo",
    ),
    "event-empty": ({"event": [{"at": 1.0, "kind": "communication"}]}, "event[0]"),
    "event-rate": ({"event": [{"at": 1.0, "kind": "sensing", "rate": 1000.0}]}, "event[0].rate"),
}


@pytest.mark.parametrize("name", list(BAD_TABLES))
def test_a_bad_zone_or_event_is_refused_by_name(name):
    """Guards [[zone]] and [[event]] validation: a position_noise on a jamming zone, an
    unknown effect, an unknown or missing key in a sensing/communication event, and a
    rate faster than the step, each a ScenarioError naming the key path."""
    tables, path = BAD_TABLES[name]
    with pytest.raises(sw.ScenarioError) as err:
        _with(_tracking(5.0), **tables)
    assert f"{path}:" in str(err.value)


BAD_CALLS = {
    "sensing-unknown": (lambda s: s.set_sensing(foo=1.0), ["set_sensing", "'foo'"]),
    "sensing-none": (lambda s: s.set_sensing(), ["set_sensing", "range"]),
    "sensing-rate": (lambda s: s.set_sensing(rate=1000.0), ["sensing.rate"]),
    "communication-unknown": (lambda s: s.set_communication(bar=1), ["set_communication", "'bar'"]),
    "communication-none": (lambda s: s.set_communication(), ["set_communication", "sgc"]),
    "communication-loss": (lambda s: s.set_communication(loss=2.0), ["communication.loss"]),
    "zone-noise": (
        lambda s: s.add_zone(sw.Circle((0.0, 0.0), 100.0), "jamming", position_noise=5.0),
        ["position_noise"],
    ),
    "zone-effect": (lambda s: s.add_zone(sw.Circle((0.0, 0.0), 100.0), "fog"), ["effect"]),
    "zone-unknown": (lambda s: s.remove_zone("nowhere"), ["zone", "'nowhere'"]),
}


@pytest.mark.parametrize("name", list(BAD_CALLS))
def test_a_bad_change_in_flight_is_refused_by_name_and_changes_nothing(name):
    """Guards set_sensing / set_communication / add_zone / remove_zone: an unknown key,
    no key, a bad value or an unknown zone is a ScenarioError naming the key, and the
    settings in force are unchanged."""
    call, words = BAD_CALLS[name]
    sim = sw.Simulator(_tracking(5.0))
    sensing, comm = sim.sensing, sim.communication
    with pytest.raises(sw.ScenarioError) as err:
        call(sim)
    for w in words:
        assert w in str(err.value)
    assert sim.sensing == sensing and sim.communication == comm


def test_kinematic_swarm_refuses_sensing_in_flight():
    """Guards the kinematic swarm (eq. 9 knows every UAV exactly): set_sensing and a
    switch to consensus are refused in flight too, naming the key."""
    sim = sw.Simulator(sw.Scenario.builtin("tracking").replace(**{"swarm.model": "kinematic"}))
    with pytest.raises(sw.ScenarioError, match="sensing"):
        sim.set_sensing(range=400.0)
    with pytest.raises(sw.ScenarioError, match=r"communication\.sgc"):
        sim.set_communication(sgc="consensus")


def test_zone_names_are_unique_and_default_labels_cannot_collide():
    """Regression: zones had none of the obstacles' name rules. Two zones with one name,
    or a name of the form zone[k] for another zone, made remove_zone by name pick one
    silently; both are refused at load, and add_zone refuses the reserved form."""
    z = {"effect": "jamming", "kind": "circle", "center": [0.0, 0.0], "radius": 100.0}
    cases = [
        (["J", "J"], r"zone\[1\]\.name: 'J' is the name of zone\[0\]"),
        (["zone[1]", None], r"zone\[0\]\.name: 'zone\[1\]' is the label"),
    ]
    for names, msg in cases:
        zones = [{**z, "name": n} if n else dict(z) for n in names]
        with pytest.raises(sw.ScenarioError, match=msg):
            _with(_tracking(5.0), zone=zones)
    sim = sw.Simulator(_tracking(5.0))
    with pytest.raises(sw.ScenarioError, match=r"'zone\[3\]' is the form of an unnamed zone"):
        sim.add_zone(sw.Circle((0.0, 0.0), 10.0), effect="jamming", name="zone[3]")


def test_batch_estimates_under_exact_are_the_sgc_now():
    """Regression: the environments' `Batch.sgc_estimates` under "exact" lagged a step
    behind the state (as the Simulator's did); it is the mean of the UAVs' positions."""
    from swarmsmc.envs import SwarmParallelEnv

    env = SwarmParallelEnv(_tracking(5.0), neighbours=0, obstacles=0)
    env.reset(seed=0)
    for _ in range(5):
        env.step({a: np.zeros(2) for a in env.agents})
    est = np.asarray(env._batch.sgc_estimates()[0])
    np.testing.assert_allclose(est, np.tile(env.positions.mean(axis=0), (6, 1)), atol=1e-6)


# ---------------------------------------------------------------------------------------
# Third hostile review: load-time gains, None, and messages never read.


@pytest.mark.parametrize("gain", ["kp", "leak", "ki"])
def test_gains_too_fast_are_refused_at_load_when_a_later_event_turns_consensus_on(gain):
    """Guards docs/decentralized.md's "clear errors at load" for the estimator's gains:
    a gain above 1/dt in [communication] under sgc = "exact" is refused when a later
    event switches consensus on, naming the key and that event (before, the run flew to
    the event and died there, losing what it had flown). kI is held to the same bound."""
    d = _tracking(20.0).to_dict()
    d["communication"] = {**d.get("communication", {}), "sgc": "exact", gain: 500.0}
    d["event"] = [{"at": 10.0, "kind": "communication", "sgc": "consensus"}]
    with pytest.raises(sw.ScenarioError) as e:
        sw.Scenario.from_dict(d)
    msg = str(e.value)
    assert f"communication.{gain}: 500/s is too fast" in msg and "event[0]" in msg
    d["event"] = []
    sw.Scenario.from_dict(d)  # never under consensus: nothing to refuse
    with pytest.raises(sw.ScenarioError, match=r"communication\.ki: 1e\+300/s is too fast"):
        _tracking(1.0, **{"communication.sgc": "consensus", "communication.ki": 1e300})


@pytest.mark.parametrize(
    ("call", "key"),
    [
        ("set_communication", "sgc"),
        ("set_communication", "latency"),
        ("set_communication", "loss"),
        ("set_communication", "kp"),
        ("set_sensing", "position_noise"),
        ("set_sensing", "velocity_noise"),
    ],
)
def test_none_where_it_means_nothing_is_refused(call, key):
    """Guards the docstrings, which give None a meaning only for range and rate: before,
    sgc=None switched consensus off and latency=None set 0 in silence. The settings are
    unchanged after the refusal; range=None still means unlimited."""
    sim = sw.Simulator(sw.Scenario.builtin("decentralized"))
    sim.advance(0.5)
    before = (sim.sensing, sim.communication)
    with pytest.raises(sw.ScenarioError, match=rf"{call}: {key}=None: give a value"):
        getattr(sim, call)(**{key: None})
    assert (sim.sensing, sim.communication) == before
    getattr(sim, call)(range=None)
    assert getattr(sim, call.removeprefix("set_"))["range"] is None


def test_messages_still_in_flight_at_the_end_are_not_counted_delivered():
    """Guards the summary's "delivered": with a latency longer than the run, no message
    is ever read, so none is delivered, every UAV-step heard nobody, and all the sent
    ones are in flight at the end (before, all of them read as delivered)."""
    res = sw.simulate(sw.Scenario.builtin("decentralized").replace(
        **{"sim.duration": 2.0, "communication.latency": 3600.0, "communication.loss": 0.0}
    ))  # fmt: skip
    s = res.stats
    assert s["messages_sent"] > 0 and s["messages_delivered"] == 0
    assert s["messages_in_flight"] == s["messages_sent"] - s["messages_jammed"]
    assert s["sgc_isolated"] == 1.0
    text = res.summary()
    assert "0 delivered" in text and f"{s['messages_in_flight']} in flight at the end" in text


@pytest.mark.parametrize(
    ("kind", "key", "value"),
    [
        ("sensing", "range", 300.0),
        ("sensing", "rate", 20.0),
        ("communication", "range", 110.0),
        ("communication", "rate", 20.0),
        ("safety", "distance", 95.0),
    ],
)
def test_a_file_event_restores_a_default_as_the_api_none_does(kind, key, value):
    """Third hostile review: the API's None (an unlimited range, every step, the
    near-miss distance) had no file form (TOML has no null, and range = inf is refused),
    and the nearest finite value is not the same run. A file writes "default": the
    event at 5 s gives the API's set_*(key=None) at 5 s bit for bit, and "default" in a
    table is the key left out."""
    base = sw.Scenario.builtin("decentralized").replace(
        **{"sim.duration": 10.0, f"{kind}.{key}": value, "safety.filter": "cbf"}
    )
    d = base.to_dict()
    d["event"] = [{"at": 5.0, "kind": kind, key: "default"}]
    filed = sw.simulate(sw.Scenario.from_dict(d))
    sim = sw.Simulator(base)
    sim.advance(5.0)
    getattr(sim, f"set_{kind}")(**{key: None})
    api = sim.run()
    for k in ("positions", "velocities", "controls", "sgc_estimates"):
        assert np.array_equal(getattr(filed, k), getattr(api, k), equal_nan=True), k
    assert [(e.t, e.kind) for e in filed.events] == [(e.t, e.kind) for e in api.events]
    # The event changed the run (it is not a no-op that both sides share).
    assert not np.array_equal(filed.positions, sw.simulate(base).positions)
    plain = base.replace(**{f"{kind}.{key}": None})
    assert base.replace(**{f"{kind}.{key}": "default"}) == plain
    with pytest.raises(sw.ScenarioError, match=rf'{kind}\.{key}: must be a number or "default"'):
        base.replace(**{f"{kind}.{key}": "unlimited"})


def test_a_file_zones_events_are_named_by_its_name():
    """Third hostile review: zone events carried the zone's index only, where obstacle
    events carry the obstacle's name too. A file zone that appears and disappears has
    both events named as the file names it."""
    zone = {"kind": "circle", "center": [0.0, 0.0], "radius": 1e5, "effect": "jamming",
            "name": "Z9", "appear_at": 1.0, "disappear_at": 2.0}  # fmt: skip
    sc = _tracking(3.0, **{"communication.sgc": "consensus"})
    res = sw.simulate(sw.Scenario.from_dict({**sc.to_dict(), "zone": [zone]}))
    got = [(e.t, e.detail) for e in res.events if e.kind == "zone"]
    assert got == [
        (1.0, {"zone": 0, "name": "Z9", "action": "appeared"}),
        (2.0, {"zone": 0, "name": "Z9", "action": "disappeared"}),
    ]
