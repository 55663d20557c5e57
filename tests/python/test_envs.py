"""swarmsmc.envs: the ecosystem's API checkers, observations against brute force and
shapely, actions against the Simulator's own `command`, the reward against independent
measurements, seeded determinism (single and batched), and a scripted policy that
beats a random one."""

import math
import subprocess
import sys

import numpy as np
import pytest
import swarmsmc as sw
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test
from shapely.geometry import Point
from swarmsmc.envs import DEFAULT_REWARD, REWARD_TERMS, SwarmEnv, SwarmParallelEnv, SwarmVectorEnv
from swarmsmc.simulate import build


def only(**weights):
    """Reward weights with every term but these at 0."""
    return {t: weights.get(t, 0.0) for t in REWARD_TERMS}


def short(name="tracking", duration=5.0, **kw):
    return sw.Scenario.builtin(name).replace(**{"sim.duration": duration, **kw})


def with_radar_and_failure(duration=4.0):
    """Tracking, with a radar whose danger area covers the spawn, and UAV 5 failing at 1 s."""
    d = sw.Scenario.builtin("tracking").to_dict()
    d["sim"]["duration"] = duration
    d["obstacle"].append(
        {
            "kind": "radar",
            "name": "R",
            "center": [1500.0, -1500.0],
            "radius": 300.0,
            "danger_radius": 3000.0,
        }
    )
    d["failure"] = [{"agent": 5, "at": 1.0}]
    return sw.Scenario.from_dict(d)


# -- the ecosystem's checkers ----------------------------------------------------------
@pytest.mark.parametrize(
    "kw",
    [{}, {"control": "sgc"}, {"action": "raw"}, {"spawn_jitter": 20.0, "neighbours": 0}],
)
def test_gymnasium_check_env(kw):
    check_env(SwarmEnv(short(), **kw), skip_render_check=True)


def test_pettingzoo_parallel_api_test():
    parallel_api_test(SwarmParallelEnv(short("tactical", 3.0)), num_cycles=200)


# -- observations ---------------------------------------------------------------------
def test_observation_matches_brute_force_and_shapely():
    """k nearest neighbours by brute force, nearest obstacle points by shapely."""
    sc = short("tracking", 20.0)
    k, m, ps = 3, 2, 1000.0
    env = SwarmParallelEnv(sc, neighbours=k, obstacles=m, spawn_jitter=30.0)
    env.reset(seed=3)
    for _ in range(40):
        obs, *_ = env.step({a: np.array([0.3, -0.2]) for a in env.agents})
    x = env.positions
    sp, hd = env._batch.speeds()[0], env._batch.headings()[0]
    v = sp[:, None] * np.stack([np.cos(hd), np.sin(hd)], 1)
    discs = [Point(o["center"]).buffer(o["radius"], quad_segs=512) for o in sc["obstacle"]]
    for i, a in enumerate(env.agents):
        o = obs[a]
        np.testing.assert_allclose(o[0:2], v[i] / 300.0, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(o[2:4], [math.cos(hd[i]), math.sin(hd[i])], atol=1e-6)
        d2 = ((x - x[i]) ** 2).sum(1)
        d2[i] = np.inf
        near = np.argsort(d2, kind="stable")[:k]
        nb = o[9 : 9 + 5 * k].reshape(k, 5)
        np.testing.assert_allclose(nb[:, :2], (x[near] - x[i]) / ps, atol=1e-5)
        np.testing.assert_allclose(nb[:, 2:4], (v[near] - v[i]) / 300.0, atol=1e-5)
        assert (nb[:, 4] == 1).all()
        # The nearest point of a circle, exactly; the order by shapely's distances.
        cs = [np.asarray(o["center"], float) for o in sc["obstacle"]]
        pts = [
            c + o["radius"] * (x[i] - c) / np.hypot(*(x[i] - c))
            for c, o in zip(cs, sc["obstacle"], strict=True)
        ]
        order = np.argsort([dsk.exterior.distance(Point(x[i])) for dsk in discs])[:m]
        assert all(
            abs(np.hypot(*(pts[j] - x[i])) - discs[j].exterior.distance(Point(x[i]))) < 0.01
            for j in order
        )
        ob = o[9 + 5 * k :].reshape(m, 3)
        for slot, j in zip(ob, order, strict=True):
            np.testing.assert_allclose(slot[:2] * ps, pts[j] - x[i], atol=0.05)
            assert slot[2] == 1


def test_failed_uav_leaves_and_neighbour_slots_pad():
    """A [[failure]] terminates its agent, removes it from `agents`, and the others list
    one neighbour fewer (present flag 0 in the last slot)."""
    env = SwarmParallelEnv(with_radar_and_failure(), neighbours=5)
    env.reset()
    ended = {}
    for _ in range(15):
        obs, _, term, trunc, _ = env.step({a: np.zeros(2) for a in env.agents})
        ended.update({a: t for a, t in term.items() if t})
    assert ended == {"uav_5": True}
    assert env.agents == [f"uav_{i}" for i in range(5)]
    nb = obs["uav_0"][9 : 9 + 25].reshape(5, 5)
    assert nb[:4, 4].tolist() == [1, 1, 1, 1] and nb[4].tolist() == [0, 0, 0, 0, 0]


# -- actions --------------------------------------------------------------------------
@pytest.mark.parametrize(("name", "scale"), [("tracking", 20.0), ("hover", 5.0)])
def test_accel_action_is_the_simulators_command(name, scale):
    """The env's action × accel_scale is exactly `Simulator.command` held for the
    decision interval: positions bit for bit (a point mass, and a double integrator)."""
    sc = short(name, 3.0)
    env = SwarmEnv(sc, accel_scale=scale, decision_dt=0.05)
    env.reset()
    sim = sw.Simulator(sc)
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(-1, 1, (6, 2)).astype(np.float32)
        env.step(a)
        for i in range(6):
            sim.command(i, np.float64(a[i]) * scale)
        sim.step(env.options.repeat)
    assert env.time == sim.time
    np.testing.assert_array_equal(env.positions, sim.positions)
    assert np.hypot(*sim.velocities.T).max() > 1.0  # it did move


def test_raw_action_maps_u1_along_the_heading():
    """action="raw", (1, 0): full u1 along the velocity, no turn: every UAV speeds up
    to V_max on a straight line (T(ψ)·u with u2 = 0)."""
    env = SwarmEnv(short("tracking", 6.0), action="raw", control="sgc")
    env.reset()
    h0 = env._batch.headings()[0].copy()
    for _ in range(50):
        env.step(np.array([1.0, 0.0], np.float32))
    sp = env._batch.speeds()[0]
    vmax = sw.Scenario.builtin("tracking")["vehicle.speed_range"][1]
    assert np.all(sp > 200.0 + 0.5 * (vmax - 200.0))
    assert np.all(np.abs(env._batch.headings()[0] - h0) < 0.05)


# -- reward ---------------------------------------------------------------------------
def _arc_length(path: np.ndarray, q: np.ndarray) -> float:
    """Arc length of the point of the polyline `path` nearest to `q` (numpy, brute force)."""
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.clip(((q - a) * ab).sum(1) / (ab * ab).sum(1), 0, 1)
    p = a + t[:, None] * ab
    k = np.argmin(((p - q) ** 2).sum(1))
    seg = np.hypot(*ab.T)
    return float(seg[:k].sum() + t[k] * seg[k])


def test_progress_reward_is_arc_length_along_the_path():
    sc = short("tracking", 30.0)
    env = SwarmParallelEnv(sc, reward=only(progress=1.0))
    env.reset()
    wp = build(sc)[1]["waypoints"]
    path = sw.round_path(wp, sc["planner.turn_radius"], spacing=1.0)
    s0 = np.array([_arc_length(path, p) for p in env.positions])
    total = dict.fromkeys(env.agents, 0.0)
    for _ in range(100):
        _, r, *_ = env.step({a: np.array([0.2, 0.1]) for a in env.agents})
        for a in r:
            total[a] += r[a]
    s1 = np.array([_arc_length(path, p) for p in env.positions])
    np.testing.assert_allclose([total[a] for a in env.possible_agents], s1 - s0, atol=0.5)
    assert (s1 - s0 > 1000).all()


def test_danger_reward_is_the_time_inside_danger_areas():
    """−w·Σ danger reward equals the Result's per-UAV danger_time of the same run."""
    sc = with_radar_and_failure()
    env = SwarmParallelEnv(sc, reward=only(danger=2.0))
    env.reset()
    sim = sw.Simulator(sc)
    total = np.zeros(6)
    while env.agents:
        acts = {a: np.array([0.0, 0.5]) for a in env.agents}
        _, r, *_ = env.step(acts)
        for a in r:
            total[int(a[4:])] += r[a]
        for a in acts:
            sim.command(int(a[4:]), [0.0, 0.5 * env.options.accel_scale])
        sim.step(env.options.repeat)
    dt = np.asarray(sim.result().stats["danger_time_per_uav"])
    assert (dt > 0.5).all()
    np.testing.assert_allclose(total, -2.0 * dt, rtol=1e-12, atol=1e-12)


def test_collision_terminates_with_the_penalty():
    """Two UAVs sent at each other collide: both terminate, leave `agents`, and take
    the collision penalty once."""
    sc = short(
        "tracking",
        10.0,
        **{
            "swarm.positions": [[0.0, 0.0], [600.0, 0.0], [0.0, 900.0]],
            "swarm.heading_deg": 0.0,
            "swarm.count": 3,
            "swarm.spawn": None,
        },
    )
    env = SwarmParallelEnv(sc, accel_scale=100.0)
    env.reset()
    hits, pen = set(), {}
    for _ in range(60):
        dx = env.positions[1] - env.positions[0]
        u = dx / np.hypot(*dx)
        acts = {"uav_0": u, "uav_1": -u, "uav_2": np.zeros(2)}
        _, r, term, _, info = env.step({a: acts[a] for a in env.agents})
        for a, t in term.items():
            if t:
                hits.add(a)
                pen[a] = r[a]
                assert info[a]["collided"]
        if hits:
            break
    assert hits == {"uav_0", "uav_1"}
    assert env.agents == ["uav_2"]
    assert all(p < -DEFAULT_REWARD["collision"] + 1.0 for p in pen.values())


# -- determinism ----------------------------------------------------------------------
def _episode(env, seed, steps):
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(steps):
        o, r, t, tr, _ = env.step(env.action_space.sample())
        out += [o, np.float64(r), t, tr]
        if t or tr:
            break
    return out


def _same(a, b):
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_same_seed_same_episode_bit_for_bit():
    sc = short("tactical", 2.0)
    a = _episode(SwarmEnv(sc, spawn_jitter=40.0), 7, 30)
    b = _episode(SwarmEnv(sc, spawn_jitter=40.0), 7, 30)
    c = _episode(SwarmEnv(sc, spawn_jitter=40.0), 8, 30)
    assert _same(a, b)
    assert not np.array_equal(a[0], c[0])


def test_batched_copies_replay_single_envs_bit_for_bit():
    """Copy k of SwarmVectorEnv(seed=s) is SwarmEnv(seed=s + k), through an autoreset,
    whatever the thread count."""
    sc = short("tracking", 1.0)
    K, steps = 3, 14  # 10 decisions per episode: one autoreset inside
    rng = np.random.default_rng(5)
    acts = rng.uniform(-1, 1, (steps, K, 6, 2)).astype(np.float32)
    runs = []
    for threads in (1, 3):
        v = SwarmVectorEnv(sc, K, threads=threads, spawn_jitter=25.0)
        assert v.threads == threads
        obs, _ = v.reset(seed=11)
        rec = [(obs, np.zeros(K), np.zeros(K, bool), np.zeros(K, bool))]
        rec += [v.step(acts[s])[:4] for s in range(steps)]
        runs.append(rec)
    for x, y in zip(*runs, strict=True):
        assert _same(x, y)
    rec = runs[0]
    assert any(rec[s][3][0] for s in range(steps + 1)), "no episode ended: no autoreset tested"
    for k in range(K):
        env = SwarmEnv(sc, spawn_jitter=25.0)
        o, _ = env.reset(seed=11 + k)
        assert np.array_equal(rec[0][0][k], o)
        ended = False
        for s in range(steps):
            if ended:  # next-step autoreset: a fresh episode from the copy's generator
                (o, _), r, t, tr = env.reset(), 0.0, False, False
            else:
                o, r, t, tr, _ = env.step(acts[s, k])
            ended = t or tr
            vo, vr, vt, vtr = rec[s + 1]
            assert np.array_equal(vo[k], o)
            assert (vr[k], vt[k], vtr[k]) == (r, t, tr)


# -- the loop -------------------------------------------------------------------------
def _scripted(obs: np.ndarray, scale: float) -> np.ndarray:
    """Fly to the reference: PD on the reference offset, match its velocity, and push
    away from a neighbour closer than 150 ft (observations only)."""
    ref, vref, v = obs[5:7] * 1000.0, obs[7:9] * 300.0, obs[0:2] * 300.0
    a = 0.05 * ref + 0.5 * (vref - v)
    nb = obs[9:24].reshape(3, 5)
    for dx, dy, _, _, on in nb:
        d = math.hypot(dx, dy) * 1000.0
        if on and 0 < d < 150.0:
            a -= 30.0 * np.array([dx, dy]) * 1000.0 / d
    return np.clip(a / scale, -1, 1)


def _total(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while env.agents:
        acts = {a: policy(obs[a], a) for a in env.agents}
        obs, r, *_ = env.step(acts)
        total += sum(r.values())
    return total


def test_scripted_policy_beats_random_on_the_default_reward():
    sc = short("tracking", 80.0)  # through the first turn of the path
    env = SwarmParallelEnv(sc)
    scale = env.options.accel_scale
    scripted = _total(env, lambda o, a: _scripted(o, scale), 0)
    rng = np.random.default_rng(0)
    rand = _total(env, lambda o, a: rng.uniform(-1, 1, 2), 0)
    assert scripted > 1.2 * rand, (scripted, rand)


# -- bad input ------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: SwarmEnv("foraging"), "swarm.model"),
        (lambda: SwarmEnv("relocate"), "event"),
        (lambda: SwarmEnv(short(), action="turn"), "action"),
        (lambda: SwarmEnv(short(), control="leader"), "control"),
        (lambda: SwarmEnv(short(), decision_dt=0.0), "decision_dt"),
        (lambda: SwarmEnv(short(), reward={"speed": 1.0}), "reward"),
        (lambda: SwarmEnv(short(), neighbours=-1), "neighbours"),
        (lambda: SwarmVectorEnv(short(), 0), "copies"),
    ],
)
def test_bad_options_name_the_key(make, match):
    with pytest.raises(sw.ScenarioError, match=match):
        make()


def test_bad_action_shape_is_a_scenario_error():
    env = SwarmEnv(short())
    env.reset()
    with pytest.raises(sw.ScenarioError, match="action"):
        env.step(np.zeros(3))
    with pytest.raises(sw.ScenarioError, match="action"):
        env.step(np.full((6, 2), np.nan))


def test_without_the_extra_the_import_names_it():
    """Guards the first thing a user without `swarmsmc[envs]` sees: one ImportError that
    names the missing package and the extra, not a bare ModuleNotFoundError."""
    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "try:\n    import swarmsmc.envs\n"
        "except ImportError as e:\n    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout
    assert "gymnasium is missing" in out and "swarmsmc[envs]" in out, out


# -- limits (issue 23, item 15) -------------------------------------------------------
def test_a_million_copies_under_a_memory_limit_is_a_memory_error():
    """Guards issue 23 item 15: `SwarmVectorEnv('tracking', 10**6)` under a 2 GB address
    space limit aborted the interpreter (SIGABRT, exit -6) while cloning the episodes;
    it raises MemoryError naming the copies."""
    code = """
import resource
from swarmsmc.envs import SwarmVectorEnv
vm = next(int(l.split()[1]) * 1024 for l in open("/proc/self/status") if l.startswith("VmSize"))
hard = resource.getrlimit(resource.RLIMIT_AS)[1]
resource.setrlimit(resource.RLIMIT_AS, (vm + 2 * 2**30, hard))
try:
    SwarmVectorEnv("tracking", 10**6)
    print("made")
except MemoryError as e:
    print("MemoryError", e)
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, (p.returncode, p.stderr[-1500:])
    assert p.stdout.startswith("MemoryError copies"), p.stdout


def test_neighbours_beyond_the_other_uavs_are_refused():
    """Guards issue 23 item 15: `neighbours=10**6` was accepted (a million always-empty
    slots per observation); at most N − 1, the default min(3, N − 1)."""
    with pytest.raises(sw.ScenarioError, match=r"neighbours: must be ≤ 5 .*got 1000000"):
        SwarmEnv(short(), neighbours=10**6)
    with pytest.raises(sw.ScenarioError, match="neighbours"):
        SwarmVectorEnv(short(), 2, neighbours=6)
    assert SwarmEnv(short(), neighbours=5).options.neighbours == 5
    three = short(
        **{
            "swarm.positions": [[0.0, 0.0], [600.0, 0.0], [0.0, 900.0]],
            "swarm.count": 3,
            "swarm.spawn": None,
        }
    )
    assert SwarmParallelEnv(three).options.neighbours == 2


@pytest.mark.parametrize("act", [0.5, np.float32(1.0), [0.1, 0.2, 0.3], [[0.1, 0.2]]])
def test_a_per_agent_action_must_have_the_action_space_shape(act):
    """Guards issue 23 item 15: a scalar action for one agent was broadcast to both
    components; any shape but (2,) is refused, naming the agent."""
    env = SwarmParallelEnv(short())
    env.reset(seed=0)
    acts = {a: np.zeros(2) for a in env.agents}
    acts["uav_1"] = act
    with pytest.raises(sw.ScenarioError, match=r"actions\['uav_1'\]: must have shape \(2,\)"):
        env.step(acts)
    with pytest.raises(sw.ScenarioError, match="no agent 'uav_99'"):
        env.step({"uav_99": np.zeros(2)})


@pytest.mark.parametrize("make", [SwarmEnv, SwarmParallelEnv, lambda sc: SwarmVectorEnv(sc, 2)])
def test_step_before_reset_is_refused(make):
    """Guards issue 23 item 15: `step` ran before `reset`; it raises gymnasium's
    ResetNeeded, as gymnasium's own environments do through OrderEnforcing."""
    from gymnasium.error import ResetNeeded

    env = make(short())
    action = {} if isinstance(env, SwarmParallelEnv) else env.action_space.sample()
    with pytest.raises(ResetNeeded, match="reset"):
        env.step(action)
    env.reset(seed=0)
    if isinstance(env, SwarmParallelEnv):
        action = {a: np.zeros(2) for a in env.agents}
    env.step(action)


@pytest.mark.parametrize("make", [SwarmEnv, SwarmParallelEnv, lambda sc: SwarmVectorEnv(sc, 2)])
def test_unknown_reset_options_are_refused_by_name(make):
    """Guards issue 23 item 15: `reset(options={...})` ignored every key."""
    env = make(short())
    with pytest.raises(sw.ScenarioError, match="unknown reset option 'spawn_jitter'"):
        env.reset(seed=0, options={"spawn_jitter": 50.0})
    with pytest.raises(sw.ScenarioError, match="options: must be a mapping"):
        env.reset(seed=0, options=[("a", 1)])
    env.reset(seed=0, options={})
