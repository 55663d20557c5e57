"""The control-barrier-function safety filter (issue 25, "guaranteed separation").

Oracles, none of them read from the library's code:

- the barrier of Wang, Ames & Egerstedt (2017) as documented (``src/safety/barrier.rs``'s
  module doc: ``h = σ(r − d) + ṙ`` with ``σ(g) = sign(g)(√(k(|g| + g₀)) − √(k·g₀))``,
  ``k = 4ā`` for a pair, ``2ā`` for an obstacle, ``g₀ = 1`` ft, condition
  ``ḣ ≥ −γh``, share ½), written out again here in NumPy, and the closed-form
  projection of a command on one half-plane;
- distances computed here from the recorded positions (pairs by brute force, a wall's
  and a moving circle's signed distance by hand);
- the paper's law itself (the filter off must change nothing, bit for bit);
- runs that must agree with one another (threads, an event vs a call, a file round trip).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc.result import ARRAYS, OPTIONAL_ARRAYS

SOFT = 1.0  # g₀ of the documented rounding-off, ft


# -- the documented barrier, in NumPy ---------------------------------------------------
def _sigma(g: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray]:
    """σ(g) and dσ/dg for the rounded-off braking curve √(k·g)."""
    root = np.sqrt(k * (np.abs(g) + SOFT))
    return np.sign(g) * (root - math.sqrt(k * SOFT)), 0.5 * k / root


def _pair_rows(p, v, i, j, d, gain, brake, share, f_bar=0.0):
    """UAV i's row (a, b), a·uᵢ ≤ b, for its pair with j at every frame, from ḣ ≥ −γh
    with h = σ(r − d) + ṙ, ḣ = σ'·ṙ + (‖Δv‖² − ṙ²)/r + n·(aᵢ − aⱼ); also h and r.
    Both brake (share ½): σ's curve is √(4ā·g); i alone (share 1): √(2ā·g)."""
    dp, dv = p[:, i] - p[:, j], v[:, i] - v[:, j]
    r = np.hypot(dp[:, 0], dp[:, 1])
    n = dp / r[:, None]
    c = (n * dv).sum(1)
    sig, rate = _sigma(r - d, (2.0 if share >= 1.0 else 4.0) * brake)
    h = sig + c
    turn = np.maximum(((dv**2).sum(1) - c**2) / r, 0.0)
    return -n, share * (gain * h + rate * c + turn) - f_bar, h, r


def _check_rows(u, u0, a, b, r_max):
    """The filter's answer against one row: the command untouched (bit for bit) where
    it meets the row, else the nearest point of the row's half-plane (closed form), or
    where that leaves the disc ‖u‖ ≤ r_max, the nearest point of the line inside it.
    Returns how many steps were kept, projected, and cut by the disc."""
    ex = (a * u0).sum(1) - b
    ok = ex <= 0
    np.testing.assert_array_equal(u[ok], u0[ok])
    proj = u0 - ex[:, None] * a
    free = ~ok & (np.hypot(proj[:, 0], proj[:, 1]) <= r_max)
    np.testing.assert_allclose(u[free], proj[free], rtol=0, atol=1e-9 * r_max)
    disc = ~ok & ~free & (np.abs(b) <= r_max)
    if disc.any():
        d = np.c_[-a[:, 1], a[:, 0]]
        half = np.sqrt(np.maximum(r_max**2 - b**2, 0.0))
        t = np.clip((d * u0).sum(1), -half, half)
        want = b[:, None] * a + t[:, None] * d
        np.testing.assert_allclose(u[disc], want[disc], rtol=0, atol=1e-9 * r_max)
    return int(ok.sum()), int(free.sum()), int(disc.sum())


def _nearest_in_box(u0, a, b, lo, hi):
    """The nearest point to u0 (per step) of {a·u ≤ b} ∩ box [lo, hi], where the box's
    nearest point to u0 breaks the row: then the row binds, and the answer is u0's
    projection on the line a·u = b clamped to the segment the box leaves. NaN rows
    where the line misses the box (no safe command)."""
    p0 = b[:, None] * a
    d = np.c_[-a[:, 1], a[:, 0]]
    t_lo = np.full(len(b), -np.inf)
    t_hi = np.full(len(b), np.inf)
    for k in range(2):
        dk, pk = d[:, k], p0[:, k]
        flat = np.abs(dk) < 1e-12
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (lo[:, k] - pk) / dk, (hi[:, k] - pk) / dk
        t_lo = np.where(flat, np.where((pk < lo[:, k]) | (pk > hi[:, k]), np.inf, t_lo), t_lo)
        t_lo = np.where(flat, t_lo, np.maximum(t_lo, np.minimum(t1, t2)))
        t_hi = np.where(flat, t_hi, np.minimum(t_hi, np.maximum(t1, t2)))
    t = np.clip((d * u0).sum(1), t_lo, t_hi)
    out = p0 + t[:, None] * d
    out[~(t_lo <= t_hi)] = np.nan
    return out


def _head_on(gain, y1=0.0, *, duration=12.0, safety=None, goal=(0.0, 50000.0)):
    """Two double integrators at rest at (−600, 0) and (600, y1), ‖u‖ ≤ 1 g,
    0 ≤ V ≤ 100 ft/s, no uncertainty (f̄ = 0, so ā = a_max), every step recorded."""
    d = {
        "sim": {"dt": 0.01, "duration": duration, "record_every": 1},
        "swarm": {
            "model": "double-integrator",
            "positions": [[-600.0, 0.0], [600.0, y1]],
            "speed": 0.0,
            "heading_deg": 0.0,
        },
        "vehicle": {"speed_range": [0.0, 100.0], "accel_max_g": 1.0},
        "uncertainty": {"f1": {"amplitude": 0.0}, "f2": {"amplitude": 0.0}},
        "mission": {"start": [0.0, 0.0], "goal": list(goal), "speed": 50.0},
        "safety": {"filter": "cbf", "distance": 30.0, "gain": gain, **(safety or {})},
    }
    return sw.Scenario.from_dict(d)


def _runs_of(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) of each run of True."""
    f = np.r_[False, flags, False].astype(np.int8)
    edges = np.flatnonzero(np.diff(f))
    return list(zip(edges[::2], edges[1::2], strict=True))


def _check_infeasible_events(res):
    """Each "safety_infeasible" event is a run of frames with res.safety == 2 (every
    step recorded): same UAV, start time, end time (None to the end) and length, and
    the stats count the same steps."""
    events = [e for e in res.events if e.kind == "safety_infeasible"]
    want = []
    for i in range(res.safety.shape[1]):
        for k0, k1 in _runs_of(res.safety[:, i] == 2):
            until = res.t[k1] if k1 < len(res.t) else None
            want.append((i, res.t[k0], until, k1 - k0))
    got = [(e.agent, e.t, e.detail["until"], e.detail["steps"]) for e in events]
    assert sorted(got, key=lambda w: (w[1], w[0])) == sorted(want, key=lambda w: (w[1], w[0]))
    assert res.stats["safety_infeasible_steps"] == int((res.safety == 2).sum())
    worst = max((e.detail["violation"] for e in events), default=0.0)
    assert res.stats["safety_max_violation"] == worst
    return events


# -- 1. head-on: the documented barrier and the closed-form projection ------------------
@pytest.mark.parametrize("gain", [1.0, 5.0, 20.0])
@pytest.mark.parametrize("accel", [20.0, "a_max"])
@pytest.mark.parametrize("y1", [0.0, 12.0])
def test_head_on_commands_are_the_documented_barriers_projection(gain, accel, y1):
    """Two double integrators commanded at each other (both filtered, share ½): at every
    step each UAV's control is its nominal bit for bit where the nominal meets the
    documented pair row, else the row's closed-form projection; the barrier h ≥ 0 and
    the distance ≥ 30 ft at every step (the issue's promise, sampled dynamics
    included). Guards the rows (σ, its rate, the turn term, the share), the exact QP,
    and that a kept command is not perturbed."""
    sc = _head_on(gain, y1)
    a_max = sc["vehicle.accel_max_g"] * sc.g
    acc = a_max if accel == "a_max" else accel
    sim = sw.Simulator(sc)
    sim.command(0, [acc, 0.0])
    sim.command(1, [-acc, 0.0])
    res = sim.run()
    p, v, u, u0 = res.positions, res.velocities, res.controls, res.nominal_controls
    assert u0 is not None and res.safety.dtype == np.uint8
    np.testing.assert_array_equal(u0[0], [[acc, 0.0], [-acc, 0.0]])
    projected = 0
    v_max, dt = sc["vehicle.speed_range"][1], sc["sim.dt"]
    for i, j in ((0, 1), (1, 0)):
        a, b, h, r = _pair_rows(p, v, i, j, 30.0, gain, a_max, 0.5)
        # Near its top speed a double integrator gets along its velocity only what the
        # speed left allows ((v_max − ‖v‖)/dt): there the limits are the disc less that
        # half-plane, and the closed form below is for the disc alone.
        speed = np.hypot(v[:, i, 0], v[:, i, 1])
        room = (v_max - speed) / dt
        capped = (speed > 0) & (room < a_max)
        free_steps = ~capped
        _, free, _ = _check_rows(
            u[free_steps, i], u0[free_steps, i], a[free_steps], b[free_steps], a_max
        )
        projected += free
        # Where capped and changed: the command meets the row and the speed's half-plane.
        ch = capped & np.any(u[:, i] != u0[:, i], axis=1)
        vhat = v[ch, i] / speed[ch, None]
        assert np.all((u[ch, i] * vhat).sum(1) <= room[ch] + 1e-9 * a_max)
        assert np.all((a[ch] * u[ch, i]).sum(1) <= b[ch] + 1e-9 * a_max)
        # What res.safety says: 0 where the command was kept, 1 where it was changed.
        changed = np.any(u[:, i] != u0[:, i], axis=1)
        np.testing.assert_array_equal(res.safety[:, i], changed.astype(np.uint8))
    assert projected > 50  # the filter did act
    assert h.min() >= -1e-9, h.min()
    assert r.min() >= 30.0 - 1e-9, r.min()
    assert res.stats["safety_infeasible_steps"] == 0
    assert not [e for e in res.events if e.kind in ("safety_infeasible", "collision")]


# -- 2. a point mass ordered straight at a wall -----------------------------------------
def _at_the_wall(gain, heading):
    """A point mass at 200 ft/s from (0, 0) at `heading`, commanded to hold its velocity
    (only the filter can turn it), towards a wall 20 ft thick across x = 3000 ft and
    40000 ft long; every step recorded."""
    x0 = 3000.0
    d = {
        "sim": {"dt": 0.01, "duration": 30.0, "record_every": 1},
        "swarm": {"positions": [[0.0, 0.0]], "heading_deg": heading},
        "mission": {"start": [0.0, 0.0], "waypoints": [[1000.0, 0.0]], "goal": [9000.0, 0.0]},
        "obstacle": [
            {
                "kind": "polygon",
                "name": "W",
                "vertices": [
                    [x0, -20000.0],
                    [x0 + 20, -20000.0],
                    [x0 + 20, 20000.0],
                    [x0, 20000.0],
                ],
            }
        ],
        "safety": {"filter": "cbf", "gain": gain},
    }
    sc = sw.Scenario.from_dict(d)
    sim = sw.Simulator(sc)
    sim.command(0, [0.0, 0.0])
    return sc, sim.run(), x0


@pytest.mark.parametrize("gain", [1.0, 5.0, 20.0])
@pytest.mark.parametrize("heading", [0.0, 30.0])
def test_a_point_mass_ordered_at_a_wall_stops_short_or_says_it_could_not(gain, heading):
    """The promise for obstacles: either the UAV never goes in (signed minimum ≥ −1e-6
    ft, from the recorded positions by hand: the wall's west face is x = 3000), or the
    filter reported steps with no safe command (stats and "safety_infeasible" events,
    which are exactly the runs of res.safety == 2) and the depth is the collision
    episode's. At every step the control is the documented obstacle row's answer (k =
    2ā, ā = min(u1_max, u2_max) − f̄, normal (−1, 0), κ = 0) turned into the body frame
    and solved by hand against the box: the nominal bit for bit where the box's nearest
    point meets the row, else the row's line clamped to the box, and state 2 exactly
    where that line misses the box; the barrier is ≥ 0 until then. Guards the obstacle
    rows, the point mass's frame and box, and the infeasible accounting. (Measured:
    the filter brakes straight ahead to V_min, then has no safe command for ~1 s;
    with γ = 1 the UAV goes 0.11 ft in after that run.)"""
    sc, res, x0 = _at_the_wall(gain, heading)
    x, vel = res.positions[:, 0], res.velocities[:, 0]
    s = x0 - x[:, 0]  # signed distance to the west face (|y| ≪ 20000 throughout)
    assert np.abs(x[:, 1]).max() < 15000.0 and x[:, 0].max() < x0 + 20.0
    table1 = res.minima.known_obstacle[0]
    assert table1 == pytest.approx(s.min(), abs=1e-9)
    events = _check_infeasible_events(res)
    if table1 < -1e-6:
        assert res.stats["safety_infeasible_steps"] > 0 and events
        eps = [e for e in res.collisions if e.detail["obstacle"] == 0]
        assert min(e.detail["distance"] for e in eps) == table1
    # The documented obstacle row, in the body frame (u1 along the velocity), against
    # the box |u2| ≤ u2_max, u1 within the limit and the speed range over the step.
    g, dt = sc.g, sc["sim.dt"]
    f_bar = math.hypot(sc["uncertainty.f1.amplitude"], sc["uncertainty.f2.amplitude"])
    u1_max, u2_max = sc["vehicle.u1_max_g"] * g, sc["vehicle.u2_max_g"] * g
    v_min, v_max = sc["vehicle.speed_range"]
    a_lim = min(u1_max, u2_max)
    brake = max(a_lim - f_bar, 0.1 * a_lim)
    sig, rate = _sigma(s, 2.0 * brake)
    c = -vel[:, 0]  # n·v, n = (−1, 0) the face's outward normal; κ = 0 on a flat side
    h = sig + c
    b = gain * h + rate * c - f_bar
    psi, speed = res.headings[:, 0], res.speeds[:, 0]
    a = np.c_[np.cos(psi), -np.sin(psi)]  # the inertial normal −n = (1, 0) in body axes
    side = np.full_like(speed, u2_max)
    lo = np.c_[np.minimum(np.maximum(-u1_max, (v_min - speed) / dt), 0.0), -side]
    hi = np.c_[np.maximum(np.minimum(u1_max, (v_max - speed) / dt), 0.0), side]
    u0, u = res.nominal_controls[:, 0], res.controls[:, 0]
    kept = (a * np.clip(u0, lo, hi)).sum(1) <= b
    np.testing.assert_array_equal(u[kept], u0[kept])
    want = _nearest_in_box(u0, a, b, lo, hi)
    none = ~kept & np.isnan(want[:, 0])
    np.testing.assert_array_equal(res.safety[:, 0], np.where(kept, 0, np.where(none, 2, 1)))
    # Round-off: skimming the face (s < 1 ft) the library's normal comes from the nearest
    # point (coordinates ~2e4 ft) over s, and the tangential speed (~100 ft/s) carries
    # that into c; away from it, to round-off.
    for near, tol in ((s < 1.0, 2e-4), (s >= 1.0, 1e-7)):
        m = ~kept & ~none & near
        np.testing.assert_allclose(u[m], want[m], rtol=0, atol=tol)
    assert (~kept & ~none).sum() > 300
    # The barrier held until the limits allowed no safe command.
    first = int(np.argmax(none)) if none.any() else len(h)
    assert h[:first].min() >= -1e-6, h[:first].min()


# -- 3. the crossing built-in, seeds 0-9 ------------------------------------------------
def _crossing(seed, filt, **over):
    sc = sw.Scenario.builtin("crossing").replace(
        **{"sim.seed": seed, "safety.filter": filt, **over}
    )
    return sw.simulate(sc)


def test_crossing_keeps_the_distance_on_ten_seeds():
    """The spec's promise on `crossing` (six UAVs, a threat crossing their route): with
    the filter, the closest pair is ≥ the distance kept (25 ft, sim.near_miss_distance)
    on seeds 0-9 unless infeasible steps are reported, there is no collision, and the
    goal is reached no more than 2 s later than without the filter (the default γ's
    claim, src/safety/settings.rs). The table (closest pair, signed closest approach to
    the threat, goal time) is printed with and without the filter."""
    lines = ["seed filter closest_pair threat_min goal_s infeasible_steps"]
    for seed in range(10):
        got = {}
        for filt in ("none", "cbf"):
            res = _crossing(seed, filt)
            closest = float(np.nanmin(res.minima.inter_uav))
            threat = float(np.nanmin(res.minima.known_obstacle))
            got[filt] = res
            lines.append(
                f"{seed} {filt} {closest:.2f} {threat:.2f} {res.time_to_goal} "
                f"{res.stats['safety_infeasible_steps']}"
            )
        res = got["cbf"]
        d = res.meta["safety"]["distance"]
        assert d == 25.0 == res.stats["near_miss_distance"]
        if res.stats["safety_infeasible_steps"] == 0:
            assert np.nanmin(res.minima.inter_uav) >= d, seed
        assert not res.collisions
        assert res.reached_goal and got["none"].reached_goal
        assert res.time_to_goal - got["none"].time_to_goal < 2.0
    print("\n".join(lines))  # the table, for the record (pytest -s or -rP shows it)


def test_crossing_table_one_is_the_brute_force_minimum():
    """Table 1 does not lie about the filtered run: at record_every = 1 its closest pair
    is the minimum over every step and pair of the recorded positions, and each UAV's
    closest approach to the threat is its signed distance to the moving circle
    (centre (15000, −11250) + (0, 150)·t, radius 400) over every step."""
    res = _crossing(4, "cbf", **{"sim.record_every": 1})
    p, t = res.positions, res.t
    assert np.allclose(np.diff(t), 0.01)
    n = p.shape[1]
    per_uav = np.full(n, np.inf)
    for i in range(n):
        for j in range(n):
            if i != j:
                per_uav[i] = min(per_uav[i], np.hypot(*(p[:, i] - p[:, j]).T).min())
    np.testing.assert_allclose(res.minima.inter_uav, per_uav, rtol=1e-12)
    centre = np.c_[np.full_like(t, 15000.0), -11250.0 + 150.0 * t]
    threat = np.hypot(*(p - centre[:, None, :]).transpose(2, 0, 1)).min(0) - 400.0
    np.testing.assert_allclose(res.minima.known_obstacle, threat, rtol=0, atol=1e-6)
    assert per_uav.min() >= res.meta["safety"]["distance"]


# -- 5. determinism ---------------------------------------------------------------------
def _busy(**over):
    """60 UAVs on the tracking field with a sensing range and noise: many pair rows."""
    return sw.Scenario.builtin("tracking").replace(
        **{
            "swarm.count": 60,
            "swarm.spawn.radius": 0.5 * 100.0 * math.sqrt(60),
            "sensing.range": 400.0,
            "sensing.position_noise": 2.0,
            "sensing.velocity_noise": 1.0,
            "safety.filter": "cbf",
            "safety.distance": 60.0,
            "sim.duration": 12.0,
            "sim.record_every": 5,
            **over,
        }
    )


def _same_run(a, b):
    for k in ARRAYS + OPTIONAL_ARRAYS:
        x, y = getattr(a, k), getattr(b, k)
        assert (x is None) == (y is None), k
        if x is not None:
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), k
    assert a.events == b.events
    assert a.minima == b.minima
    sa, sb = a.stats, b.stats
    assert sa.keys() == sb.keys()
    for k in sa:
        x, y = np.asarray(sa[k]), np.asarray(sb[k])
        nan = x.dtype.kind == "f" and y.dtype.kind == "f"
        assert np.array_equal(x, y, equal_nan=nan) if nan else sa[k] == sb[k], k


def test_the_filter_is_the_same_on_one_and_two_threads():
    """Guards the decentralized program's independence of order and threads: 60 UAVs
    with noisy sensing, bit-identical arrays, events and stats on 1 and 2 threads."""
    sc = _busy()
    one = sw.Simulator(sc, threads=1).run()
    two = sw.Simulator(sc, threads=2).run()
    assert one.stats["safety_active_steps"] > 100
    _same_run(one, two)
    assert one == two


def test_a_safety_event_is_set_safety_at_that_time():
    """Guards the timeline: `[[event]] kind = "safety"` at t = 10 s and set_safety after
    advancing to 10 s give identical arrays, events and stats (the event included)."""
    sc = _busy(**{"safety.filter": "none", "safety.distance": None})
    keys = {"filter": "cbf", "distance": 60.0, "gain": 3.0}
    by_file = sw.simulate(sc.replace(event=[{"kind": "safety", "at": 10.0, **keys}]))
    sim = sw.Simulator(sc)
    sim.advance(10.0)
    sim.set_safety(**keys)
    by_call = sim.run()
    (ev,) = [e for e in by_call.events if e.kind == "safety"]
    assert ev.t == pytest.approx(10.0) and ev.detail["gain"] == 3.0
    assert by_call.stats["safety_active_steps"] > 0
    _same_run(by_file, by_call)


# -- 6. the filter off is the paper's law -----------------------------------------------
BUILTINS = sorted(p.stem for p in (Path(sw.__file__).parent / "scenarios").glob("*.toml"))


def test_the_builtin_list_is_the_scenario_files():
    assert BUILTINS == sw.Scenario.builtins() and len(BUILTINS) >= 10


@pytest.mark.parametrize("name", BUILTINS)
def test_the_filter_off_changes_nothing(name):
    """Guards the paper's law: `safety.filter = "none"`, and a [safety] table with only
    distance and gain, give arrays, events, Table 1 and stats identical to no [safety]
    on every built-in, with no nominal controls or filter states recorded and no
    sentence on the filter in the summary."""
    base = sw.Scenario.builtin(name)
    assert "safety" not in base.to_dict()
    # Short, but long enough for the file's events to happen (a relocation, a change).
    last = max((e["at"] for e in base["event"]), default=0.0)
    base = base.replace(**{"sim.duration": min(base["sim.duration"], max(15.0, last + 5.0))})
    plain = sw.simulate(base)
    for over in (
        {"safety.filter": "none"},
        {"safety.distance": 80.0, "safety.gain": 0.5},
    ):
        res = sw.simulate(base.replace(**over))
        _same_run(plain, res)
        assert res.nominal_controls is None and res.safety is None
        assert "Safety filter" not in res.summary()
    assert plain.nominal_controls is None and plain.safety is None


# -- 7. bad input -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("over", "key"),
    [
        ({"safety.gain": 0}, "safety.gain"),
        ({"safety.gain": -1}, "safety.gain"),
        ({"safety.gain": "x"}, "safety.gain"),
        ({"safety.gain": math.nan}, "safety.gain"),
        ({"safety.filter": "cbf2"}, "safety.filter"),
        ({"safety.distance": -1}, "safety.distance"),
        ({"safety.obstacle_distance": -1}, "safety.obstacle_distance"),
        ({"safety.commanded": 1}, "safety.commanded"),
        ({"safety.gainn": 5}, "safety.gainn"),
        ({"event": [{"kind": "safety", "at": 5.0}]}, "event[0]"),
        ({"event": [{"kind": "safety", "at": 5.0, "gain": 0}]}, "event[0].gain"),
        ({"event": [{"kind": "safety", "at": 5.0, "filter": "x"}]}, "event[0].filter"),
    ],
)
def test_bad_safety_input_names_the_key_at_load(over, key):
    """Guards load-time errors: the key written, before any step."""
    with pytest.raises(sw.ScenarioError, match=r"tracking\.toml: " + _re(key)):
        sw.Scenario.builtin("tracking").replace(**over)


def _re(key: str) -> str:
    return key.replace(".", r"\.").replace("[", r"\[").replace("]", r"\]")


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('[safety]\nfilter = "cbf"\n', "safety.filter"),
        ('[[event]]\nkind = "safety"\nat = 5.0\nfilter = "cbf"\n', "event[0].filter"),
    ],
)
def test_a_kinematic_file_asking_for_the_filter_is_refused(tmp_path, text, key):
    """Guards the kinematic swarm (no acceleration to bound): refused at load, the file
    and the key named, also for an event due mid-run."""
    path = tmp_path / "mine.toml"
    path.write_text('[swarm]\ncount = 3\nmodel = "kinematic"\n' + text)
    with pytest.raises(sw.ScenarioError, match=_re(str(path)) + ": " + _re(key)) as err:
        sw.Scenario.load(path)
    assert "kinematic" in str(err.value)


MISSION = "[mission]\nstart = [0.0, 0.0]\ngoal = [9000.0, 0.0]\n"


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[safety]\ngain = 0\n", "safety.gain"),
        ('[safety]\ngain = "x"\n', "safety.gain"),
        ('[safety]\nfilter = "cbf2"\n', "safety.filter"),
        ("[safety]\ndistance = -1\n", "safety.distance"),
        ("[safety]\ncommanded = 1\n", "safety.commanded"),
        ('[[event]]\nkind = "safety"\nat = 5.0\n', "event[0]"),
        ('[[event]]\nkind = "safety"\nat = 5.0\ngain = -1\n', "event[0].gain"),
    ],
)
def test_a_bad_value_in_a_file_names_the_file_and_the_key(tmp_path, text, key):
    """Guards load-time errors from a file: its path, then the key."""
    path = tmp_path / "mine.toml"
    path.write_text("[swarm]\ncount = 3\n" + MISSION + text)
    with pytest.raises(sw.ScenarioError, match=_re(str(path)) + ": " + _re(key)):
        sw.Scenario.load(path)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"unknown": 1}, r"set_safety: unknown key 'unknown'"),
        ({}, r"set_safety: give at least one of filter"),
        ({"gain": 0}, r"safety\.gain"),
        ({"gain": "x"}, r"safety\.gain"),
        ({"filter": "cbf2"}, r"safety\.filter"),
        ({"commanded": 1}, r"safety\.commanded"),
        ({"distance": -1}, r"safety\.distance"),
    ],
)
def test_bad_set_safety_names_the_key_and_changes_nothing(kw, match):
    """Guards set_safety's checks: refused before the core sees it, settings kept."""
    sim = sw.Simulator(sw.Scenario.builtin("tracking"))
    before = sim.safety
    with pytest.raises(sw.ScenarioError, match=match):
        sim.set_safety(**kw)
    assert sim.safety == before


def test_set_safety_cbf_on_a_kinematic_swarm_is_refused():
    sim = sw.Simulator(sw.Scenario.builtin("aggregation"))
    assert sim.scenario["swarm.model"] == "kinematic"
    with pytest.raises(sw.ScenarioError, match=r"safety\.filter.*kinematic"):
        sim.set_safety(filter="cbf")
    assert sim.safety["filter"] == "none"
    sim.set_safety(gain=2.0)  # the filter stays off: allowed
    assert sim.safety["gain"] == 2.0


# -- 8. commanded = false ---------------------------------------------------------------
def _one_unfiltered(gain, filt="cbf"):
    """UAV 0 commanded east at 20 ft/s² for 2.5 s, then to hold its 50 ft/s (what the
    filter assumes of an unfiltered UAV); UAV 1 under the swarm law, its mission west,
    flies at it. Only UAV 1 is filtered (commanded = false)."""
    sc = _head_on(
        gain, 10.0, duration=25.0, goal=(-50000.0, 0.0), safety={"commanded": False}
    ).replace(**{"safety.filter": filt})
    sim = sw.Simulator(sc)
    sim.command(0, [20.0, 0.0])
    sim.advance(2.5)
    sim.command(0, [0.0, 0.0])
    return sc, sim.run()


@pytest.mark.parametrize("gain", [2.0, 5.0])
def test_commanded_false_leaves_the_command_and_gives_the_neighbour_the_whole_row(gain):
    """Guards commanded = false: UAV 0's control is its command (controls ==
    nominal_controls, state 0, and the same as with the filter off) at every step, and
    UAV 1's control is the documented row's projection with share 1 (not ½)."""
    sc, res = _one_unfiltered(gain)
    _, off = _one_unfiltered(gain, "none")
    a_max = sc["vehicle.accel_max_g"] * sc.g
    u, u0 = res.controls, res.nominal_controls
    np.testing.assert_array_equal(u[:, 0], u0[:, 0])
    np.testing.assert_array_equal(res.safety[:, 0], 0)
    np.testing.assert_array_equal(u[:, 0], off.controls[:, 0])
    np.testing.assert_array_equal(res.positions[:, 0], off.positions[:, 0])
    np.testing.assert_allclose(
        res.velocities[300:, 0], np.broadcast_to([50.0, 0.0], (len(res.t) - 300, 2)), atol=1e-9
    )
    a, b, h, _ = _pair_rows(res.positions, res.velocities, 1, 0, 30.0, gain, a_max, 1.0)
    kept, projected, _ = _check_rows(u[:, 1], u0[:, 1], a, b, a_max)
    assert projected > 5 and kept > 1000
    # With share ½ the projections would not match: the test can tell the shares apart.
    _, b_half, _, _ = _pair_rows(res.positions, res.velocities, 1, 0, 30.0, gain, a_max, 0.5)
    changed = res.safety[:, 1] == 1
    half = u0[:, 1] - (((a * u0[:, 1]).sum(1) - b_half)[:, None] * a)
    assert np.abs(u[changed, 1] - half[changed]).max() > 1.0
    # The barrier held up to the first step the limits allowed no safe command.
    first = int(np.argmax(res.safety[:, 1] == 2)) if (res.safety == 2).any() else len(h)
    assert h[:first].min() >= -1e-9


@pytest.mark.parametrize("gain", [2.0, 5.0])
def test_the_neighbour_of_an_unfiltered_uav_holding_its_velocity_keeps_the_distance(gain):
    """An unfiltered UAV that does what the filter assumes (holds its velocity, 50 ft/s),
    met by a filtered one that starts 1200 ft away at rest with ‖u‖ ≤ 1 g and room to
    spare (V_max = 100 ft/s): the filtered one alone can keep 30 ft, so the filter
    should never run out of safe commands."""
    _, res = _one_unfiltered(gain)
    assert res.stats["safety_infeasible_steps"] == 0
    assert np.nanmin(res.minima.inter_uav) >= 30.0


# -- 9. the file round trip and the summary ---------------------------------------------
def test_a_filtered_run_survives_save_and_load(tmp_path):
    """Guards the .npz: nominal_controls (float) and safety (uint8) come back equal, the
    whole Result compares equal, and the summary names the filter and each infeasible
    run's UAV and time."""
    _, res, _ = _at_the_wall(5.0, 0.0)
    back = sw.Result.load(res.save(tmp_path / "wall.npz"))
    assert back == res
    assert back.safety.dtype == np.uint8 and back.safety.shape == res.safety.shape
    np.testing.assert_array_equal(back.safety, res.safety)
    np.testing.assert_array_equal(back.nominal_controls, res.nominal_controls)
    assert back.stats["safety_infeasible_steps"] == res.stats["safety_infeasible_steps"] > 0
    text = back.summary()
    assert text == res.summary()
    assert "Safety filter (cbf: 25 ft between UAVs, 0 ft from obstacles, γ = 5/s)" in text
    (e,) = [e for e in back.events if e.kind == "safety_infeasible"]
    assert f"UAV 0 at t = {e.t:.1f}–{e.detail['until']:.1f} s ({e.detail['steps']} steps" in text


def test_a_run_without_the_filter_saves_no_filter_arrays(tmp_path):
    res = _crossing(0, "none", **{"sim.duration": 5.0})
    back = sw.Result.load(res.save(tmp_path / "plain.npz"))
    assert back == res and back.nominal_controls is None and back.safety is None


# -- 10. regressions found while writing these ------------------------------------------
def test_the_filter_counts_the_uav_steps_taken():
    """With every UAV filtered at every step, the filtered UAV-steps are the UAV-steps
    the run took (stats["uav_steps"], the other fractions' denominator)."""
    _, res, _ = _at_the_wall(5.0, 0.0)
    assert res.stats["safety_filtered_steps"] == res.stats["uav_steps"]


# -- the shielded environment -------------------------------------------------------------
def _collapse(env, steps: int) -> float:
    """Every agent ordered at the swarm's centre at full acceleration for `steps`
    decisions; the closest pair seen after each decision (the batch's own positions)."""
    obs, _ = env.reset(seed=0)
    closest = np.inf
    for _ in range(steps):
        x = env._batch.positions()[0]
        c = x.mean(axis=0)
        actions = {}
        for a, i in env._index.items():
            d = c - x[i]
            actions[a] = d / max(np.hypot(*d), 1e-9)
        env.step({a: actions[a] for a in env.agents})
        x = env._batch.positions()[0]
        dd = np.hypot(*(x[:, None] - x[None]).transpose(2, 0, 1))
        np.fill_diagonal(dd, np.inf)
        closest = min(closest, float(dd.min()))
        if not env.agents:
            break
    return closest


def test_a_shielded_environment_keeps_its_agents_apart():
    """Guards the shielded env of docs/envs.md: two agents (hover's double integrators)
    ordered at each other at full acceleration come within a few feet without the
    filter, and keep the 30 ft asked with it: the filter acts on each agent's action, at
    every core step. (With six agents all ordered at their centre, each is pressed from
    several sides at once and the limits allow no safe command for some steps: the
    filter reports those, see docs/safety.md.)"""
    pytest.importorskip("pettingzoo")
    from swarmsmc.envs import SwarmParallelEnv

    base = sw.Scenario.builtin("hover").replace(**{"sim.duration": 40.0, "swarm.count": 2})
    free_env = SwarmParallelEnv(base)
    free = _collapse(free_env, 150)
    shielded = SwarmParallelEnv(base.replace(**{"safety.filter": "cbf", "safety.distance": 30.0}))
    kept = _collapse(shielded, 150)
    assert free < 15.0, free
    assert kept >= 30.0 - 1e-6, kept
    # The infos say how often the shield acted, in core steps of each decision.
    _, _, _, _, infos = shielded.step({a: np.zeros(2) for a in shielded.agents})
    assert all({"shield_changed", "shield_infeasible"} <= set(i) for i in infos.values())
    assert all(0 <= i["shield_infeasible"] <= i["shield_changed"] <= 10 for i in infos.values())
    _, _, _, _, infos = free_env.step({a: np.zeros(2) for a in free_env.agents})
    assert not any("shield_changed" in i for i in infos.values())


def test_the_shields_counts_add_up_over_an_episode():
    """The per-decision counts of a shielded vector env are the steps in which the filter
    changed each agent's command: over an episode, per agent, they sum to what a
    Simulator flown with the same commands in lockstep records (its frames with
    res.safety > 0, each flown step once)."""
    pytest.importorskip("gymnasium")
    from swarmsmc.envs import SwarmVectorEnv
    from swarmsmc.envs._batch import to_accel

    sc = sw.Scenario.builtin("hover").replace(
        **{"sim.duration": 15.0, "swarm.count": 2, "safety.filter": "cbf", "safety.distance": 30.0}
    )
    env = SwarmVectorEnv(sc, 1)
    env.reset(seed=0)
    sim = sw.Simulator(sc.replace(**{"sim.record_every": 1}))
    total = np.zeros(2, np.int64)
    for _ in range(60):
        x = env._batch.positions()
        d = x.mean(axis=1, keepdims=True) - x
        act = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
        accel = to_accel(act, env._batch.headings(), env.options)[0]
        for i in range(2):
            sim.command(i, accel[i])
        sim.step(env.options.repeat)
        _, _, term, trunc, info = env.step(act)
        total += info["shield_changed"][0]
        assert not (term.any() or trunc.any())
    res = sim.result()
    np.testing.assert_array_equal(res.positions[-1], env._batch.positions()[0])
    want = (res.safety[:-1] > 0).sum(axis=0)
    assert want.sum() > 0
    np.testing.assert_array_equal(total, want)


def test_a_sweep_has_the_filters_columns():
    """Guards the sweep columns of issue 25: each row carries safety_active,
    safety_infeasible and safety_max_violation, equal to that run's own stats (an
    independent simulate of the same scenario and seed), and 0 without the filter."""
    sc = sw.Scenario.builtin("crossing").replace(**{"sim.duration": 90.0})
    grid = {"safety.filter": ["none", "cbf"]}
    t = sw.sweep(sc, seeds=[0, 1], grid=grid, executor="serial")
    for r in t.to_records():
        alone = sw.simulate(
            sc.replace(**{"safety.filter": r["safety.filter"], "sim.seed": r["seed"]})
        )
        for k in ("safety_active", "safety_infeasible", "safety_max_violation"):
            assert r[k] == alone.stats[k], (k, r)
        if r["safety.filter"] == "none":
            assert r["safety_active"] == 0.0
        else:
            assert r["safety_active"] > 0.0


def test_a_double_integrator_at_its_top_speed_keeps_the_distance():
    """Guards a bug the review found: at v_max a double integrator's dynamics drop the
    outward part of its command, so a filter that planned with the disc alone flew
    something else (the pair came to 29.45 ft of 30, with nothing reported). The limits
    now include the speed's half-plane: the distance is kept (or the step reported)."""
    sc = sw.Scenario.from_dict(
        {
            "sim": {"dt": 0.01, "duration": 6.0, "record_every": 1},
            "swarm": {
                "model": "double-integrator",
                "positions": [[43.0, 170.0], [113.0, -67.0]],
                "speed": 100.0,
                "heading_deg": 0.0,
            },
            "vehicle": {"speed_range": [0.0, 100.0], "accel_max_g": 1.0},
            "uncertainty": {"f1": {"amplitude": 0.0}, "f2": {"amplitude": 0.0}},
            "mission": {"start": [0.0, 0.0], "goal": [0.0, 50000.0], "speed": 50.0},
            "safety": {"filter": "cbf", "distance": 30.0},
        }
    )
    sim = sw.Simulator(sc)
    for i, deg in enumerate((344.0, 75.0)):
        a = np.radians(deg)
        sim.command(i, accel=(32 * np.cos(a), 32 * np.sin(a)))
    res = sim.run()
    p = res.positions
    closest = float(np.hypot(*(p[:, 0] - p[:, 1]).T).min())
    assert closest >= 30.0 - 1e-9 or res.stats["safety_infeasible_steps"] > 0, closest
    assert res.stats["safety_shortfall"] <= 1e-9 or res.stats["safety_infeasible_steps"] > 0


def test_a_failed_uav_leaves_no_filter_state_behind():
    """Guards a bug the review found: a UAV that failed kept its last filter state (1
    or 2) and nominal command in every later frame, so res.safety disagreed with the
    stats."""
    sc = sw.Scenario.from_dict(
        {
            "sim": {"dt": 0.01, "duration": 20.0, "record_every": 1},
            "swarm": {
                "model": "double-integrator",
                "positions": [[-600.0, 0.0], [600.0, 0.0]],
                "speed": 0.0,
            },
            "vehicle": {"speed_range": [0.0, 100.0], "accel_max_g": 1.0},
            "mission": {"start": [0.0, 0.0], "goal": [0.0, 50000.0], "speed": 10.0},
            "safety": {"filter": "cbf", "distance": 30.0},
            "failure": [{"agent": 0, "at": 12.0}],
        }
    )
    sim = sw.Simulator(sc)
    sim.command(0, [20.0, 0.0])
    sim.command(1, [-20.0, 0.0])
    res = sim.run()
    after = res.t > 12.0 + 1e-9
    assert (res.safety[:-1] > 0).sum() == res.stats["safety_active_steps"]
    assert not res.safety[after, 0].any()
    assert not res.nominal_controls[after, 0].any()


@pytest.mark.parametrize(
    ("name", "keys", "why"),
    [
        ("tracking", {"safety.distance": 30.0, "safety.gain": 2.0}, "the filter is off"),
        ("terrain", {"safety.distance": 30.0}, "3-D runs have no safety filter yet"),
    ],
)
def test_safety_keys_that_change_nothing_are_warned_of(caplog, name, keys, why):
    """Guards "a silent default is a bug": [safety] settings with no filter to use
    them (2-D without filter = "cbf", or any 3-D run) are said to change nothing, as the
    idle [communication] keys are; with the filter on, or an event turning it on, no
    warning. The run itself is the same as without them, bit for bit."""
    sc = sw.Scenario.builtin(name).replace(**{"sim.duration": 1.0, **keys})
    with caplog.at_level(logging.WARNING, logger="swarmsmc"):
        r = sw.simulate(sc)
    msgs = [m for m in caplog.messages if "[safety]" in m]
    assert len(msgs) == 1 and why in msgs[0] and "changes nothing" in msgs[0]
    plain = sw.simulate(sw.Scenario.builtin(name).replace(**{"sim.duration": 1.0}))
    assert np.array_equal(r.positions, plain.positions)
    if name == "tracking":
        caplog.clear()
        on = {**keys, "safety.filter": "cbf"}
        with caplog.at_level(logging.WARNING, logger="swarmsmc"):
            sw.simulate(sw.Scenario.builtin(name).replace(**{"sim.duration": 1.0, **on}))
            ev = [{"at": 0.5, "kind": "safety", "filter": "cbf"}]
            d = {**sc.to_dict(), "event": ev}
            sw.simulate(sw.Scenario.from_dict(d))
        assert not [m for m in caplog.messages if "[safety]" in m]
