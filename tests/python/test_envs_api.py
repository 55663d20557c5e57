"""Issue 26: registration, wrappers, rendering, the reward's terms and reward_fn, and
every documented observation index.

Oracles: the checkers Gymnasium, PettingZoo and SuperSuit ship; Gymnasium's own
SyncVectorEnv for make_vec; a `swarmsmc.Simulator` stepped in lockstep with the same
commands (its positions, velocities, speeds and headings), the rounded path sampled
at 1 ft and the scenario's guidance gains (the reference), shapely (obstacle distances),
brute-force numpy (neighbours) and the Simulator's own Result statistics (near-miss
time) -- never the environment's own code.
"""

import math
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import swarmsmc as sw
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import FlattenObservation, NormalizeObservation, RecordEpisodeStatistics
from pettingzoo.test import api_test, parallel_api_test
from shapely.geometry import Point
from swarmsmc.envs import (
    DEFAULT_REWARD,
    ENV_ID,
    REWARD_TERMS,
    SwarmEnv,
    SwarmParallelEnv,
    SwarmVectorEnv,
    env,
    parallel_env,
)
from swarmsmc.envs.policies import run_episode, tangent_policy, tracking_policy, zero_policy
from swarmsmc.simulate import build

DOCS = Path(__file__).resolve().parents[2] / "docs" / "envs.md"
#: check_env's advice when given a wrapped env: the wrappers are what is under test.
WRAPPED = "ignore:.*different from the unwrapped version:UserWarning"


def short(name="tracking", duration=5.0, **kw):
    return sw.Scenario.builtin(name).replace(**{"sim.duration": duration, **kw})


def only(**weights):
    return {t: weights.get(t, 0.0) for t in REWARD_TERMS}


# -- registration and wrappers ----------------------------------------------------------
@pytest.mark.filterwarnings(WRAPPED)
@pytest.mark.parametrize("kw", [{}, {"control": "sgc"}, {"render_mode": "rgb_array"}])
def test_gymnasium_make_passes_check_env(kw):
    e = gym.make(ENV_ID, scenario=short(), **kw)
    assert isinstance(e.unwrapped, SwarmEnv)
    check_env(e)
    check_env(e.unwrapped)


@pytest.mark.filterwarnings(WRAPPED)
def test_standard_wrappers_pass_check_env():
    e = FlattenObservation(RecordEpisodeStatistics(gym.make(ENV_ID, scenario=short(duration=1.0))))
    check_env(e)
    obs, _ = e.reset(seed=0)
    assert obs.shape == (6 * 31,)
    total, done, info = 0.0, False, {}
    while not done:
        obs, r, term, trunc, info = e.step(e.action_space.sample())
        total += r
        done = term or trunc
    assert info["episode"]["l"] == 10 and info["episode"]["r"] == pytest.approx(total)


def test_normalize_observation_wraps_and_normalizes():
    """NormalizeObservation's own space is unbounded, which check_env flags for any env:
    the wrapper is checked by running it (its statistics move, its output is finite)."""
    e = NormalizeObservation(gym.make(ENV_ID, scenario=short(duration=1.0)))
    e.reset(seed=0)
    for _ in range(5):
        obs, *_ = e.step(e.action_space.sample())
    assert np.isfinite(obs).all() and e.get_wrapper_attr("obs_rms").count > 1


def test_make_vec_is_the_batch_and_matches_gymnasiums_sync_vector_env():
    """make_vec's default is one Rust batch; Gymnasium's SyncVectorEnv of make() is the
    oracle: the same seeds and actions give the same steps, through an autoreset."""
    sc = short(duration=1.0)
    ours = gym.make_vec(ENV_ID, num_envs=3, scenario=sc, spawn_jitter=20.0)
    sync = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="sync", scenario=sc,
                        spawn_jitter=20.0)  # fmt: skip
    assert isinstance(ours, SwarmVectorEnv) and isinstance(sync, gym.vector.SyncVectorEnv)
    assert ours.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"]
    oa, _ = ours.reset(seed=[4, 5, 6])
    ob, _ = sync.reset(seed=[4, 5, 6])
    np.testing.assert_array_equal(oa, ob)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(25):
        a = rng.uniform(-1, 1, ours.action_space.shape).astype(np.float32)
        x, y = ours.step(a), sync.step(a)
        for p, q in zip(x[:4], y[:4], strict=True):
            np.testing.assert_array_equal(p, q)
        ended += int(x[3].sum())
    assert ended == 6  # each copy truncated twice (10 decisions each)


def test_vector_wrappers():
    from gymnasium.wrappers import vector as vw

    v = gym.make_vec(ENV_ID, num_envs=2, scenario=short(duration=1.0))
    v = vw.FlattenObservation(vw.NormalizeObservation(vw.RecordEpisodeStatistics(v)))
    obs, _ = v.reset(seed=0)
    assert obs.shape == (2, 6 * 31)
    returns = np.zeros(2)
    for _ in range(10):
        obs, r, term, trunc, info = v.step(v.action_space.sample())
        returns += r
    assert trunc.all() and np.isfinite(obs).all()
    np.testing.assert_allclose(info["episode"]["r"], returns)


def test_pettingzoo_constructors_pass_the_api_tests():
    p = parallel_env(short("tactical", 3.0))
    assert isinstance(p, SwarmParallelEnv)
    parallel_api_test(p, num_cycles=100)
    api_test(env(short("tactical", 3.0)), num_cycles=100)


def test_supersuit_wrappers_and_vector_constructors():
    ss = pytest.importorskip("supersuit")
    p = ss.clip_actions_v0(ss.normalize_obs_v0(parallel_env(short(duration=2.0))))
    parallel_api_test(p, num_cycles=50)
    v = ss.concat_vec_envs_v1(
        ss.pettingzoo_env_to_vec_env_v1(parallel_env(short(duration=1.0))),
        2,
        num_cpus=0,
        base_class="gymnasium",
    )
    obs, _ = v.reset(seed=0)
    assert obs.shape == (12, 30)  # 2 copies × 6 agents
    obs, r, term, trunc, _ = v.step(np.zeros((12, 2), np.float32))
    assert r.shape == (12,) and np.isfinite(r).all()


def test_a_pickled_env_is_made_again_unreset():
    """What copies environments (SuperSuit above, process pools) pickles them."""
    import pickle

    from gymnasium.error import ResetNeeded

    a = SwarmEnv(short(), control="sgc", spawn_jitter=5.0, reward={"tracking": 1.0})
    a.reset(seed=3)
    b = pickle.loads(pickle.dumps(a))
    assert b.options == a.options and b.control == "sgc"
    with pytest.raises(ResetNeeded):
        b.step(np.zeros(2, np.float32))
    np.testing.assert_array_equal(b.reset(seed=3)[0], a.reset(seed=3)[0])


def test_registration_does_not_import_torch():
    code = (
        "import sys, gymnasium, swarmsmc.envs\n"
        "print(gymnasium.spec('swarmsmc/Swarm-v0').id, 'torch' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.split() == ["swarmsmc/Swarm-v0", "False"], out.stderr[-800:]


# -- rendering ----------------------------------------------------------------------------
def _pixel(r, ax, xy):
    """The frame pixel (row, col) of data point `xy` of the renderer's axes `ax`
    (matplotlib's own transform)."""
    x, y = ax.transData.transform(xy)
    return int(round(r.fig.bbox.height - y)), int(round(x))


def test_rgb_array_frames_show_the_swarm_where_the_simulator_has_it():
    sc = short(duration=20.0)
    e = SwarmEnv(sc, render_mode="rgb_array", spawn_jitter=40.0)
    e.reset(seed=1)
    sim = sw.Simulator(sc.replace(**{"swarm.positions": e.positions.tolist(), "swarm.spawn": None}))
    for _ in range(30):
        e.step(np.full((6, 2), 0.2, np.float32))
        for i in range(6):
            sim.command(i, [0.2 * e.options.accel_scale] * 2)
        sim.step(e.options.repeat)
    frame = e.render()
    assert frame.shape == (480, 960, 3) and frame.dtype == np.uint8
    r = e._renderer
    c = sim.sgc
    for x in sim.positions:  # each UAV a dark marker in the close-up
        row, col = _pixel(r, r.near, x - c)
        assert frame[row - 1 : row + 2, col - 1 : col + 2].max(axis=-1).min() < 80, (row, col)
    fig = r.fig
    e.step(np.zeros((6, 2), np.float32))
    second = e.render()
    assert e._renderer.fig is fig and not np.array_equal(frame, second)


def test_a_moving_obstacle_is_drawn_where_it_is_now():
    d = short(duration=30.0).to_dict()
    d["obstacle"] = [{"kind": "circle", "name": "M", "center": [5000.0, 3000.0],
                      "radius": 900.0, "velocity": [-150.0, 0.0]}]  # fmt: skip
    sc = sw.Scenario.from_dict(d)
    e = SwarmEnv(sc, render_mode="rgb_array")
    e.reset(seed=0)
    for _ in range(150):
        e.step(np.zeros((6, 2), np.float32))
    frame = e.render()
    r = e._renderer
    now = np.array([5000.0 - 150.0 * e.time, 3000.0])
    row, col = _pixel(r, r.field, now)
    red = frame[row, col].astype(int)
    assert red[0] > red[1] + 40 and red[0] > red[2] + 40, red  # the obstacle's colour
    row, col = _pixel(r, r.field, [5000.0, 3000.0])  # where it started: empty now
    assert frame[row, col].min() > 200


@pytest.mark.parametrize("make", [SwarmParallelEnv, lambda sc, **k: SwarmVectorEnv(sc, 2, **k)])
def test_every_env_renders(make):
    e = make(short(), render_mode="rgb_array")
    e.reset(seed=0)
    frames = e.render()
    frames = frames if isinstance(frames, tuple) else (frames,)
    assert all(f.shape == (480, 960, 3) and f.dtype == np.uint8 for f in frames)
    e.close()


def test_bad_render_mode_and_human_without_a_display(monkeypatch):
    with pytest.raises(sw.ScenarioError, match="render_mode: must be None or one of"):
        SwarmEnv(short(), render_mode="video")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(sw.ScenarioError, match="render_mode: 'human' needs a display"):
        SwarmParallelEnv(short(), render_mode="human")
    assert SwarmEnv(short()).metadata["render_modes"] == ["rgb_array"]


# -- observations: every documented index -----------------------------------------------
def _documented_rows():
    """(first, last, text) of the observation table in docs/envs.md."""
    text = DOCS.read_text()
    table = text[text.index("| index | value |") :].split("\n\n")[0]
    rows = []
    for line in table.splitlines()[2:]:
        m = re.match(r"\|\s*([0-9+·a-z ]+?)(?:–([0-9+·a-z ]+?))?\s*(?:…\s*)?\|(.*)\|", line)
        assert m, line
        rows.append((m.group(1).strip(), (m.group(2) or m.group(1)).strip(), m.group(3)))
    return rows, text


def _reference(sc, t, sgc, sgc_v):
    """p_ref and ẋ_cmd of eq. (9) from the path sampled at 1 ft (independent of the core)."""
    wp = build(sc)[1]["waypoints"]
    path = sw.round_path(wp, sc["planner.turn_radius"], spacing=1.0)
    seg = np.hypot(*np.diff(path, axis=0).T)
    arc = np.r_[0.0, np.cumsum(seg)]
    s = min(sc["mission.speed"] * t, arc[-1])
    p = np.array([np.interp(s, arc, path[:, 0]), np.interp(s, arc, path[:, 1])])
    k = min(np.searchsorted(arc, s), len(seg)) - 1
    tangent = (path[k + 1] - path[k]) / seg[k]
    corr = sc["mission.tracking_gain"] * (p - sgc)
    cap = sc["mission.max_correction"]
    n = np.hypot(*corr)
    corr = corr if n <= cap else corr * cap / n
    return p, sc["mission.speed"] * tangent + corr


def test_every_documented_observation_index_against_the_simulator():
    """docs/envs.md's table, index by index, against a Simulator flown in lockstep."""
    rows, text = _documented_rows()
    assert [(a, b) for a, b, _ in rows[:5]] == [("0", "1"), ("2", "3"), ("4", "4"), ("5", "6"),
                                                 ("7", "8")]  # fmt: skip
    assert rows[5][0].startswith("9 + 5j") and rows[6][0].startswith("9 + 5k + 3j")
    assert "obs_dim = 9 + 5·neighbours + 3·obstacles" in text
    sc = short(duration=30.0)
    k, m = 3, 2
    e = SwarmParallelEnv(sc, neighbours=k, obstacles=m)
    assert e._batch.obs_dim == 9 + 5 * k + 3 * m == 30
    assert (
        re.search(r"`obstacles = 2`: 30\)", text)
        and "31" not in text.split("## Observations")[1].split("##")[0]
    )
    e.reset(seed=0)
    sim = sw.Simulator(sc)
    scale = e.options.accel_scale
    for _ in range(120):
        obs, *_ = e.step({a: np.array([0.15, -0.1]) for a in e.agents})
        for i in range(6):
            sim.command(i, [0.15 * scale, -0.1 * scale])
        sim.step(e.options.repeat)
    ps, vs = 1000.0, sc["vehicle.speed_range"][1]
    x, v, V, psi = sim.positions, sim.velocities, sim.speeds, sim.headings
    p_ref, v_cmd = _reference(sc, sim.time, sim.sgc, v.mean(axis=0))
    discs = [Point(o["center"]).buffer(o["radius"], quad_segs=1024) for o in sc["obstacle"]]
    for i, a in enumerate(e.possible_agents):
        o = obs[a].astype(float)
        np.testing.assert_allclose(o[0:2], v[i] / vs, atol=1e-6)
        np.testing.assert_allclose(o[2:4], [math.cos(psi[i]), math.sin(psi[i])], atol=1e-6)
        np.testing.assert_allclose(o[4], V[i] / vs, atol=1e-6)
        np.testing.assert_allclose(o[5:7], (p_ref - x[i]) / ps, atol=2e-3)  # 1-ft samples
        np.testing.assert_allclose(o[7:9], v_cmd / vs, atol=2e-3)
        d2 = ((x - x[i]) ** 2).sum(axis=1)
        d2[i] = np.inf
        for j, nb in enumerate(np.argsort(d2, kind="stable")[:k]):
            slot = o[9 + 5 * j : 9 + 5 * j + 5]
            np.testing.assert_allclose(slot[0:2], (x[nb] - x[i]) / ps, atol=1e-5)
            np.testing.assert_allclose(slot[2:4], (v[nb] - v[i]) / vs, atol=1e-5)
            assert slot[4] == 1.0
        dist = [dk.exterior.distance(Point(x[i])) for dk in discs]
        for j, ob in enumerate(np.argsort(dist)[:m]):
            slot = o[9 + 5 * k + 3 * j : 9 + 5 * k + 3 * j + 3]
            assert abs(np.hypot(*slot[:2]) * ps - dist[ob]) < 0.05
            assert slot[2] == 1.0


# -- the reward's terms -------------------------------------------------------------------
def _fly(e, steps, act):
    """Steps `e` (a SwarmEnv) with a constant action; the summed terms per UAV."""
    e.reset(seed=0)
    sums = {t: np.zeros(6) for t in REWARD_TERMS}
    for _ in range(steps):
        _, _, term, trunc, info = e.step(np.full((6, 2), act, np.float32))
        for t in REWARD_TERMS:
            sums[t] += info["reward_terms"][t]
        if term or trunc:
            break
    return sums


def test_the_terms_against_independent_measurements():
    """tracking against the sampled path, cohesion against brute-force distances,
    clearance against shapely, effort against the action, separation against the
    Simulator's near-miss time, one decision at a time."""
    # Below T1 (centre (4000, 900), radius 500), flying east; UAVs 0 and 1 20 ft apart.
    pos = [[0.0, 0.0], [20.0, 0.0], [0.0, 150.0], [150.0, 60.0], [-150.0, 60.0], [60.0, -150.0]]
    pos = (np.array(pos) + [3000.0, 200.0]).tolist()
    sc = short(duration=40.0, **{"swarm.positions": pos, "swarm.spawn": None})
    e = SwarmEnv(sc)
    e.reset(seed=0)
    sim = sw.Simulator(sc)
    dt = e.options.decision_dt
    discs = [Point(o["center"]).buffer(o["radius"], quad_segs=1024) for o in sc["obstacle"]]

    def signed(q):
        return min(dk.exterior.distance(q) * (-1 if dk.contains(q) else 1) for dk in discs)

    a = np.array([0.05, -0.02], np.float32)
    near_total, close = np.zeros(6), 0
    for _ in range(60):
        _, _, _, _, info = e.step(np.tile(a, (6, 1)))
        for i in range(6):
            sim.command(i, a.astype(float) * e.options.accel_scale)
        sim.step(e.options.repeat)
        t = info["reward_terms"]
        x = sim.positions
        p_ref, _ = _reference(sc, sim.time, sim.sgc, None)
        np.testing.assert_allclose(t["tracking"], -np.hypot(*(sim.sgc - p_ref)) * dt, rtol=1e-3)
        d = np.hypot(*(x[:, None] - x[None]).T).T + np.diag(np.full(6, np.inf))
        np.testing.assert_allclose(t["cohesion"], -np.abs(d.min(1) / 100.0 - 1) * dt, atol=1e-9)
        cl = np.array([signed(Point(q)) for q in x])
        np.testing.assert_allclose(t["clearance"], -np.maximum(0, 1 - cl / 100.0) * dt, atol=1e-4)
        close += int((t["clearance"] < 0).sum())
        np.testing.assert_allclose(t["effort"], -np.full(6, (a.astype(float) ** 2).sum()) * dt)
        near_total += t["separation"]
    res = sim.result()
    np.testing.assert_allclose(-near_total, res.stats["near_miss_time"], atol=1e-9)
    assert near_total.min() < -0.5, "no near miss: the separation term was not exercised"
    assert close > 10, "no UAV came within the clearance: that term was not exercised"


def test_arrival_and_failure_once():
    d = sw.Scenario.builtin("hover").to_dict()
    d["failure"] = [{"agent": 2, "at": 1.0}]
    sc = sw.Scenario.from_dict(d)
    e = SwarmEnv(sc, reward=only(arrival=1.0, failure=1.0))
    sums = _fly(e, 100_000, 0.0)
    # Holding still at the start: no arrival; the failure once, for UAV 2 alone.
    assert sums["failure"].tolist() == [0, 0, -1, 0, 0, 0] and sums["arrival"].sum() == 0
    env2 = SwarmEnv(short(duration=300.0))
    result = run_episode(env2, tracking_policy(env2))
    assert result["terms"]["arrival"] == DEFAULT_REWARD["arrival"] * 6


def test_weights_scale_their_terms_and_the_reward_is_their_sum():
    e = SwarmEnv(short(duration=3.0), spawn_jitter=30.0)
    e.reset(seed=2)
    for _ in range(20):
        _, r, _, _, info = e.step(e.action_space.sample())
        terms = np.stack([info["reward_terms"][t] for t in REWARD_TERMS], axis=-1)
        w = np.array([DEFAULT_REWARD[t] for t in REWARD_TERMS])
        np.testing.assert_allclose(info["agent_rewards"], terms @ w, rtol=1e-12, atol=1e-12)
        assert r == pytest.approx(float((terms @ w).sum()), rel=1e-12)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"reward": {"speed": 1.0}}, r"reward: unknown term 'speed' \(terms: progress"),
        ({"reward": {"tracking": float("nan")}}, r"reward\.tracking: must be a finite number"),
        ({"reward": {"tracking": "a lot"}}, r"reward\.tracking: must be a number"),
        ({"reward": [("tracking", 1.0)]}, "reward: must be a mapping"),
        ({"reward_fn": 3}, "reward_fn: must be a callable"),
        ({"spacing": -1.0}, "spacing"),
        ({"clearance": 0.0}, "clearance"),
    ],
)
def test_bad_reward_options_name_the_key(kw, match):
    with pytest.raises(sw.ScenarioError, match=match):
        SwarmEnv(short(), **kw)


@pytest.mark.parametrize(
    ("threads", "match"),
    [
        (2.5, r"threads: must be an integer, got 2\.5"),
        ("2", r"threads: must be an integer, got '2'"),
        (True, r"threads: must be an integer, got True"),
        (0, r"threads: must be ≥ 1, got 0"),
    ],
)
@pytest.mark.parametrize("dim", [2, 3])
def test_a_bad_thread_count_names_threads_and_the_file(threads, match, dim):
    # Guards issue 28's vector env: a float or a string once surfaced as Python's
    # unnamed "cannot be interpreted as an integer", True was taken as 1 thread, and a
    # 3-D batch (which runs its copies in Python) took any value at all.
    sc = short() if dim == 2 else sw.Scenario.builtin("terrain")
    with pytest.raises(sw.ScenarioError, match=match) as e:
        SwarmVectorEnv(sc, 2, threads=threads)
    assert str(e.value).startswith(sc.source)


# -- reward_fn ----------------------------------------------------------------------------
def test_reward_fn_sees_the_documented_state():
    """A reward_fn of positions alone, against numpy on the Simulator flown alongside;
    and one that reweights state['terms'] reproduces the built-in reward."""
    sc = short(duration=3.0)
    goal = np.asarray(sc["mission.goal"], float)
    seen = {}

    def closer(s):
        seen.update(s)
        return -np.hypot(*(s["positions"] - goal).T).T * s["dt"]

    e = SwarmEnv(sc, reward_fn=closer)
    sim = sw.Simulator(sc)
    e.reset(seed=0)
    for _ in range(5):
        _, r, _, _, info = e.step(np.full((6, 2), 0.5, np.float32))
        for i in range(6):
            sim.command(i, [0.5 * e.options.accel_scale] * 2)
        sim.step(e.options.repeat)
    np.testing.assert_allclose(info["agent_rewards"], -np.hypot(*(sim.positions - goal).T) * 0.1)
    for key, shape in [("positions", (1, 6, 2)), ("velocities", (1, 6, 2)), ("active", (1, 6)),
                       ("was_active", (1, 6)), ("action", (1, 6, 2)), ("accel", (1, 6, 2)),
                       ("sgc", (1, 2)), ("reference", (1, 2)), ("progress", (1, 6)),
                       ("nearest_uav", (1, 6)), ("clearance", (1, 6)), ("collided", (1, 6)),
                       ("ending", (1,)), ("time", (1,))]:  # fmt: skip
        assert np.shape(seen[key]) == shape, key
    np.testing.assert_allclose(seen["velocities"][0], sim.velocities)
    np.testing.assert_allclose(seen["sgc"][0], sim.sgc)
    assert set(seen["terms"]) == set(REWARD_TERMS) and seen["weights"] == DEFAULT_REWARD

    def builtin(s):
        return sum(s["weights"][t] * s["terms"][t] for t in REWARD_TERMS)

    a, b = SwarmEnv(sc, spawn_jitter=20.0), SwarmEnv(sc, spawn_jitter=20.0, reward_fn=builtin)
    for env_ in (a, b):
        env_.reset(seed=5)
    for _ in range(20):
        act = np.random.default_rng(_).uniform(-1, 1, (6, 2)).astype(np.float32)
        ra, rb = a.step(act)[1], b.step(act)[1]
        assert ra == pytest.approx(rb, rel=1e-12, abs=1e-12)


def test_reward_fn_in_the_batched_env_per_copy_and_deterministic():
    """K copies in one call; an autoreset copy's reward is 0; threads change nothing."""
    sc = short(duration=1.0)
    calls = []

    def fn(s):
        calls.append(s["positions"].shape)
        return s["positions"][..., 0] * 1e-3 + s["action"][..., 1]

    runs = []
    for threads in (1, 2):
        v = SwarmVectorEnv(sc, 3, threads=threads, spawn_jitter=10.0, reward_fn=fn)
        v.reset(seed=0)
        rng = np.random.default_rng(1)
        out = []
        for _ in range(12):
            a = rng.uniform(-1, 1, v.action_space.shape).astype(np.float32)
            _, r, term, trunc, info = v.step(a)
            out.append((r, info["agent_rewards"]))
        runs.append(out)
    assert set(calls) == {(3, 6, 2)}
    for (r1, a1), (r2, a2) in zip(*runs, strict=True):
        assert r1.tobytes() == r2.tobytes() and a1.tobytes() == a2.tobytes()
    assert (runs[0][10][0] == 0).all()  # step 11: every copy autoresets


@pytest.mark.parametrize(
    ("fn", "match"),
    [
        (
            lambda s: np.zeros(6),
            r"reward_fn: must return an array of shape \(1, 6\).*got shape \(6,\)",
        ),
        (lambda s: np.full((1, 6), np.nan), r"reward_fn: returned nan for copy 0, UAV 0"),
        (lambda s: {"a": 1}, r"reward_fn: must return an array of shape"),
    ],
)
def test_a_bad_reward_fn_result_is_an_error_naming_it(fn, match):
    e = SwarmEnv(short(), reward_fn=fn)
    e.reset(seed=0)
    with pytest.raises(sw.ScenarioError, match=match):
        e.step(np.zeros((6, 2), np.float32))


# -- the default reward teaches the task ---------------------------------------------------
def _max_tracking_error(sc, env, policy):
    """The largest ‖SGC − p_ref‖ of an episode, the SGC from the env's positions and
    p_ref from the sampled path."""
    obs, _ = env.reset(seed=0)
    worst, done = 0.0, False
    while not done:
        obs, _, term, trunc, _ = env.step(policy(obs))
        done = term or trunc
        sgc = env.positions[env._batch.active()[0]].mean(axis=0)
        p_ref, _ = _reference(sc, env.time, sgc, None)
        worst = max(worst, float(np.hypot(*(sgc - p_ref))))
    return worst


def test_the_default_reward_ranks_tracking_above_drifting():
    """On `tracking`: holding still (zero), tracking the reference and flying the tangent
    at V_max. The issue's ranking under the former weights (progress, collision, danger)
    put the zero and tangent policies level with or above tracking; the defaults put
    good tracking first. The tracking errors are measured against the sampled path."""
    sc = sw.Scenario.builtin("tracking")
    returns, errors = {}, {}
    former = only(progress=0.01, collision=10.0, danger=1.0)
    for label, weights in (("default", None), ("former", former)):
        e = SwarmEnv(sc, reward=weights)
        for name, make in (("zero", zero_policy), ("tracking", tracking_policy),
                           ("tangent", tangent_policy)):  # fmt: skip
            returns[label, name] = run_episode(e, make(e))["return"]
            if label == "default":
                errors[name] = _max_tracking_error(sc, e, make(e))
    assert errors["tracking"] < 500 and errors["zero"] > 5000 and errors["tangent"] > 5000
    assert returns["former", "zero"] >= returns["former", "tracking"]  # the complaint
    d = {n: returns["default", n] for n in ("zero", "tracking", "tangent")}
    assert d["tracking"] > 0 > max(d["zero"], d["tangent"]), d


def test_human_mode_opens_a_window_under_xvfb():
    """Where Xvfb and Tk exist (not in CI): frames go to a matplotlib window, render()
    returns None, close() closes it; gymnasium's check_env tries the human mode too."""
    import shutil

    if shutil.which("xvfb-run") is None:
        pytest.skip("no xvfb-run")
    pytest.importorskip("tkinter")
    code = """
import warnings; warnings.simplefilter("error")
import gymnasium as gym, numpy as np, swarmsmc as sw, matplotlib.pyplot as plt
from gymnasium.utils.env_checker import check_env
from swarmsmc.envs import SwarmEnv
sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 2.0})
e = SwarmEnv(sc, render_mode="human")
e.reset(seed=0)
e.step(np.zeros((6, 2), np.float32))
print(e.metadata["render_modes"], e.render(), len(plt.get_fignums()))
e.close()
print(len(plt.get_fignums()))
check_env(gym.make("swarmsmc/Swarm-v0", scenario=sc).unwrapped)
print("checked")
"""
    env = {**__import__("os").environ, "MPLBACKEND": "TkAgg"}
    p = subprocess.run(["xvfb-run", "-a", sys.executable, "-c", code], capture_output=True,
                       text=True, timeout=120, env=env)  # fmt: skip
    assert p.stdout.split("\n")[:3] == ["['human', 'rgb_array'] None 1", "0", "checked"], (
        p.stdout,
        p.stderr[-1500:],
    )


def test_the_obstacle_slots_do_not_depend_on_the_neighbour_count():
    """Guards a slip of the partial selection (issue 28): the obstacle list was cut to
    `neighbours` entries, so with neighbours = 0 a UAV observed no obstacle at all. On
    tactical (14 obstacles) both obstacle slots are present whatever `neighbours` is,
    and hold the same values as with the default 3 neighbours."""
    from swarmsmc.envs import SwarmParallelEnv

    full = SwarmParallelEnv("tactical", obstacles=2)
    none = SwarmParallelEnv("tactical", neighbours=0, obstacles=2)
    a, _ = full.reset(seed=0)
    b, _ = none.reset(seed=0)
    k = 9 + 5 * full.options.neighbours
    for agent in a:
        np.testing.assert_array_equal(b[agent][9:], a[agent][k:])
        assert b[agent][11] == 1.0 and b[agent][14] == 1.0


# -- hostile input (a reviewer's list) ------------------------------------------------
def test_numpy_seeds_are_seeds_and_bools_are_not():
    # Guards reset(seed=): np.int64(3) raised "'numpy.int64' object is not iterable",
    # True was seed 1, -1 and 1.5 gave messages that did not name the seed.
    sc = short()
    a, b = SwarmVectorEnv(sc, 2), SwarmVectorEnv(sc, 2)
    np.testing.assert_array_equal(a.reset(seed=np.int64(3))[0], b.reset(seed=3)[0])
    np.testing.assert_array_equal(
        SwarmEnv(sc).reset(seed=np.uint8(3))[0], SwarmEnv(sc).reset(seed=3)[0]
    )
    for made in (SwarmVectorEnv(sc, 2), SwarmEnv(sc), SwarmParallelEnv(sc)):
        for bad, match in (
            (True, "must be an integer"),
            (-1, "must be ≥ 0"),
            (1.5, "must be an integer"),
        ):
            with pytest.raises(sw.ScenarioError, match=f"seed: {match}"):
                made.reset(seed=bad)
    with pytest.raises(sw.ScenarioError, match=r"seed\[1\]: must be an integer, got True"):
        SwarmVectorEnv(sc, 2).reset(seed=[1, True])


@pytest.mark.parametrize("dtype", [bool, complex])
def test_an_action_must_be_real_numbers(dtype):
    # Guards the actions: a bool array flew as 0/1, a complex one lost its imaginary
    # part with only a ComplexWarning.
    sc = short()
    env = SwarmEnv(sc)
    env.reset(seed=0)
    with pytest.raises(sw.ScenarioError, match="action: must be real numbers"):
        env.step(np.ones(env.action_space.shape, dtype))
    vec = SwarmVectorEnv(sc, 2)
    vec.reset(seed=0)
    with pytest.raises(sw.ScenarioError, match="action: must be real numbers"):
        vec.step(np.ones(vec.action_space.shape, dtype))
    par = SwarmParallelEnv(sc)
    par.reset(seed=0)
    with pytest.raises(sw.ScenarioError, match=r"actions\['uav_0'\]: must be real numbers"):
        par.step({a: np.ones(2, dtype) for a in par.agents})


def test_errors_name_what_the_user_gave():
    # Guards three messages: SwarmEnv's shape error quoted the batch's (1, N, 2), an
    # unknown option was Python's "make_batch() got an unexpected keyword argument",
    # and a NaN in the parallel env was a flat index, not the agent.
    env = SwarmEnv(short())
    env.reset(seed=0)
    with pytest.raises(sw.ScenarioError, match=r"must have shape \(6, 2\), got \(12,\)"):
        env.step(np.zeros(12))
    for make in (lambda: SwarmEnv(short(), foo=1), lambda: SwarmVectorEnv(short(), 2, foo=1)):
        with pytest.raises(sw.ScenarioError, match="foo: not an environment option"):
            make()
    par = SwarmParallelEnv(short())
    par.reset(seed=0)
    acts = {a: np.zeros(2) for a in par.agents}
    acts["uav_3"] = np.array([np.nan, 0.0])
    with pytest.raises(sw.ScenarioError, match=r"actions\['uav_3'\]: must not be NaN"):
        par.step(acts)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"spacing": 5e-324}, r"spacing: must be ≥ 0.001 ft"),
        ({"clearance": 1e-10}, r"clearance: must be ≥ 0.001 ft"),
        ({"reward": {"cohesion": 1e300}}, r"reward.cohesion: must be within ±1e\+12"),
        ({"spawn_jitter": False}, r"spawn_jitter: must be finite and > 0, got False"),
    ],
)
def test_options_that_overflowed_the_reward_are_refused(kw, match):
    # Guards the reward: spacing = 5e-324 passed "finite and > 0" and the first step's
    # reward was -inf; spawn_jitter=False was read as 0.
    with pytest.raises(sw.ScenarioError, match=match):
        SwarmEnv(short(), **kw)


def test_the_largest_options_keep_the_reward_finite():
    # The bounds' promise: at the smallest lengths and the largest weights, with
    # random actions, every reward and term is finite.
    big = {t: 1e12 for t in ("progress", "tracking", "cohesion", "separation", "clearance")}
    env = SwarmEnv(short(), spacing=1e-3, clearance=1e-3, reward=big)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(20):
        _, r, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert np.isfinite(r)
        assert all(np.isfinite(v).all() for v in info["reward_terms"].values())
        if term or trunc:
            break
