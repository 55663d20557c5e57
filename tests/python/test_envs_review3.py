"""Regressions from the third hostile review of the learning environments: read-only
reward weights, `SwarmVectorEnv.copy` honoured at every step, the parallel env's
`state_space` (PettingZoo's own `state_test`), 0 copies refused in 3-D, a decision no
longer than the episode, a bounded `accel_scale`, a numpy array of seeds, and numpy
bools refused as weights. Each test names what it guards."""

import copy
import json
import pickle

import gymnasium as gym
import numpy as np
import pytest
import swarmsmc as sw
from gymnasium.vector import SyncVectorEnv
from pettingzoo.test import state_test
from pettingzoo.test.state_test import test_parallel_env as pz_parallel_state_test
from swarmsmc.envs import DEFAULT_REWARD, ENV_ID, SwarmEnv, SwarmParallelEnv, SwarmVectorEnv
from swarmsmc.envs import env as aec_env
from swarmsmc.envs._options import MAX_ACCEL_SCALE, MIN_ACCEL_SCALE


def short(duration=2.0):
    return sw.Scenario.builtin("tracking").replace(**{"sim.duration": duration})


def terrain(duration=2.0):
    return sw.Scenario.builtin("terrain").replace(**{"sim.duration": duration})


def dims():
    """(scenario, action dimension) in 2-D and in 3-D."""
    return [(short(), 2), (terrain(), 3)]


def rollout(env, steps=4, seed=0):
    env.reset(seed=seed)
    out = []
    for _ in range(steps):
        out.append(env.step(np.full(env.action_space.shape, 0.5))[1])
    return out


# -- 1. env.options.reward is read-only ---------------------------------------------------
@pytest.mark.parametrize(("sc", "dim"), dims())
def test_reward_weights_are_read_only_in_both_dimensions(sc, dim):
    """Guards: mutating `options.reward` did nothing in 2-D (the core copied the weights)
    but changed the 3-D env's rewards (Batch3 read the dict each step). Every mutation
    now raises TypeError, in both dimensions, and the rewards stay those of a fresh env."""
    e = SwarmEnv(sc)
    w = e.options.reward
    mutations = [
        lambda: w.__setitem__("tracking", 1000.0),
        lambda: w.update(tracking=1000.0),
        lambda: w.setdefault("tracking", 1000.0),
        lambda: w.pop("tracking"),
        lambda: w.popitem(),
        lambda: w.clear(),
        lambda: w.__delitem__("tracking"),
        lambda: w.__init__({"tracking": 1000.0}),
    ]
    for mutate in mutations:
        with pytest.raises(TypeError, match="read-only"):
            mutate()
    with pytest.raises(TypeError, match="read-only"):
        w |= {"tracking": 1000.0}
    assert dict(e.options.reward) == DEFAULT_REWARD
    assert rollout(e) == rollout(SwarmEnv(sc))


def test_read_only_weights_still_read_copy_pickle_and_serialise_as_a_dict():
    """Guards that the read-only weights (and the options holding them) still repr,
    copy, deepcopy, pickle and json-serialise as the plain dict did, that `dict(...)`
    and `|` give mutable plain dicts, and that they make a new env as `reward=`."""
    e = SwarmEnv(short(), reward={"arrival": 5.0})
    o, w = e.options, e.options.reward
    want = {**DEFAULT_REWARD, "arrival": 5.0}
    assert repr(w) == repr(want) and f"reward={want!r}" in repr(o)
    assert json.loads(json.dumps(w)) == want
    for c in (copy.copy(w), copy.deepcopy(w), pickle.loads(pickle.dumps(w))):
        assert c == want and type(c) is type(w)
        with pytest.raises(TypeError):
            c["arrival"] = 1.0
    assert copy.deepcopy(o) == o and pickle.loads(pickle.dumps(o)) == o
    for plain in (dict(w), w | {}, w.copy()):
        assert type(plain) is dict and plain == want
        plain["arrival"] = 1.0  # a copy is the user's to change
    assert SwarmEnv(short(), reward=w).options.reward == want


def test_reward_fn_gets_a_plain_copy_of_the_weights_and_read_only_options():
    """Guards that a `reward_fn` still reads `s["weights"]` as a plain dict of the
    weights (changing it there leaves the env's weights as they were made), while the
    options it is given, `s["options"]`, hold the read-only weights (they were a dict
    the 3-D env read back at the next step)."""
    seen, refused = [], []

    def fn(s):
        seen.append(dict(s["weights"]))
        s["weights"]["arrival"] = -1.0
        try:
            s["options"].reward["arrival"] = -1.0
        except TypeError:
            refused.append(True)
        return np.zeros(s["active"].shape)

    for sc, _ in dims():
        seen.clear()
        refused.clear()
        e = SwarmEnv(sc, reward_fn=fn)
        rollout(e, steps=2)
        assert seen == [DEFAULT_REWARD, DEFAULT_REWARD] and refused == [True, True]
        assert e.options.reward == DEFAULT_REWARD


# -- 2. SwarmVectorEnv.copy is honoured at every step ------------------------------------
def _sync(sc, k, **kw):
    return SyncVectorEnv([lambda: SwarmEnv(sc, **kw) for _ in range(k)])


def test_copy_set_after_construction_is_honoured_as_sync_vector_env_does():
    """Guards: setting `copy` after construction was silently ignored (only the buffers
    chosen in __init__ counted). Gymnasium's SyncVectorEnv, the oracle, honours it at
    every step and reset: with copy=False reset and step return one and the same
    observation array, with copy=True new ones each time."""
    sc = short()
    ours, sync = SwarmVectorEnv(sc, 2, threads=1), _sync(sc, 2)
    a = np.zeros(ours.action_space.shape)
    for env in (ours, sync):
        env.copy = False
        o0, _ = env.reset(seed=0)
        o1, *_ = env.step(a)
        o2, *_ = env.step(a)
        assert o0 is o1 and o1 is o2, env
        env.copy = True
        o3, *_ = env.step(a)
        o4, *_ = env.step(a)
        assert not (np.shares_memory(o2, o3) or np.shares_memory(o3, o4)), env
        r5, _ = env.reset(seed=1)
        assert not np.shares_memory(r5, o4), env


@pytest.mark.parametrize(
    "kw", [{}, {"action": "raw"}, {"reward_fn": lambda s: -s["positions"][..., 0] / 1e3}]
)
def test_copy_false_returns_the_envs_own_buffers_with_the_same_values(kw):
    """Guards the docstring's promise: with copy=False the observations, rewards and
    flags (and info's agent_rewards, collided and reward_terms) are the env's own
    buffers, reused by every step and by reset, on every path (the core's `step_into`,
    "raw" actions, a reward_fn); rewards, flags and reset's observation were new arrays.
    The values stay those of copy=True, bit for bit."""
    sc = short(1.0)
    kept = SwarmVectorEnv(sc, 3, copy=False, threads=1, spawn_jitter=20.0, **kw)
    fresh = SwarmVectorEnv(sc, 3, threads=1, spawn_jitter=20.0, **kw)
    rng = np.random.default_rng(0)
    first = None

    def pairs(arrays):
        return zip(arrays, first, strict=True)

    o0, _ = kept.reset(seed=4)
    np.testing.assert_array_equal(o0, fresh.reset(seed=4)[0])
    for _ in range(12):  # through the end of the 1 s episodes, and their autoreset
        a = rng.uniform(-1, 1, kept.action_space.shape)
        got, want = kept.step(a), fresh.step(a)
        arrays = [*got[:4], *(got[4][k] for k in ("agent_rewards", "collided"))]
        arrays += list(got[4]["reward_terms"].values())
        if first is None:
            first = arrays
            assert got[0] is o0
        same = [x is y or (x.base is not None and x.base is y.base) for x, y in pairs(arrays)]
        assert all(same), same
        for x, y in zip(got[:4], want[:4], strict=True):
            assert x.dtype == y.dtype and x.shape == y.shape
            np.testing.assert_array_equal(x, y, strict=True)
        for k in ("agent_rewards", "collided"):
            np.testing.assert_array_equal(got[4][k], want[4][k], strict=True)
    assert fresh.step(a)[1] is not fresh.step(a)[1]


def test_copy_is_checked_when_set_and_pickles_as_set():
    """Guards that `copy` set later is checked as the constructor checks it, and that a
    pickled env is made again with the setting in force."""
    env = SwarmVectorEnv(short(), 2, threads=1)
    with pytest.raises(sw.ScenarioError, match="copy: must be True or False, got 'yes'"):
        env.copy = "yes"
    assert env.copy is True
    env.copy = False
    again = pickle.loads(pickle.dumps(env))
    assert again.copy is False
    o, _ = again.reset(seed=0)
    assert again.step(np.zeros(again.action_space.shape))[0] is o


# -- 3. SwarmParallelEnv.state_space -------------------------------------------------------
@pytest.mark.parametrize("make", [short, terrain], ids=["2d", "3d"])
def test_state_space_passes_pettingzoo_state_test(make):
    """Guards: the parallel env had state() but no state_space, and PettingZoo's
    state_test raised AttributeError. Now PettingZoo's own state_test passes on the
    parallel env and on its AEC form (warnings are errors here), and the space matches
    state()'s shape, dtype and the observations' bounds."""
    pz_parallel_state_test(SwarmParallelEnv(make()))
    state_test(aec_env(make()), SwarmParallelEnv(make()), num_cycles=10)
    p = SwarmParallelEnv(make())
    assert p.state_space.contains(p.state())  # before the first reset too
    p.reset(seed=0)
    s, obs = p.state(), p.observation_space("uav_0")
    assert s.shape == p.state_space.shape and s.dtype == p.state_space.dtype == np.float32
    n = len(p.possible_agents)
    np.testing.assert_array_equal(p.state_space.low, np.tile(obs.low, n))
    np.testing.assert_array_equal(p.state_space.high, np.tile(obs.high, n))
    assert aec_env(make()).state_space == p.state_space


# -- 4. copies ≥ 1 at construction ---------------------------------------------------------
@pytest.mark.parametrize("make", [short, terrain], ids=["2d", "3d"])
def test_fewer_than_one_copy_is_refused_at_construction_in_both_dimensions(make):
    """Guards: a 3-D SwarmVectorEnv(sc, 0) was accepted and then crashed at reset with
    IndexError; num_envs=-1 said "must be ≥ 0" though 0 is refused too."""
    for k in (0, -1):
        with pytest.raises(sw.ScenarioError, match=rf"copies: must be ≥ 1, got {k}$"):
            SwarmVectorEnv(make(), k)
    with pytest.raises(sw.ScenarioError, match=r"copies: must be ≥ 1, got 0"):
        gym.make_vec(ENV_ID, num_envs=0, scenario=make())


# -- 5. decision_dt no longer than the episode --------------------------------------------
@pytest.mark.parametrize(("make", "huge"), [(short, 1e20), (terrain, 1e300)], ids=["2d", "3d"])
def test_a_decision_longer_than_the_episode_is_refused_by_name(make, huge):
    """Guards: decision_dt=1e20 raised a raw OverflowError in 2-D, and 1e300 was taken in
    3-D with a 303-digit options.repeat. A decision_dt that rounds to more core steps
    than the episode (2 s of 0.01 s steps) has is refused, naming decision_dt and the
    duration; the episode's own length is taken, and is one decision."""
    msg = r"decision_dt: must be ≤ the scenario's duration, sim.duration = 2 s"
    for bad in (huge, 2.006, 1e308):
        with pytest.raises(sw.ScenarioError, match=msg):
            SwarmEnv(make(), decision_dt=bad)
    assert SwarmEnv(make(), decision_dt=2.004).options.repeat == 200
    e = SwarmEnv(make(), decision_dt=2.0)
    assert (e.options.repeat, e.options.decision_dt) == (200, 2.0)
    e.reset(seed=0)
    *_, term, trunc, _ = e.step(np.zeros(e.action_space.shape))
    assert trunc and not term and e.time == pytest.approx(2.0)


# -- 6. accel_scale bounded, the effort finite and alike in 2-D and 3-D ---------------------
def test_accel_scale_out_of_range_is_refused_alike_in_2d_and_3d():
    """Guards: accel_scale=1e160 gave a 3-D reward of -inf (np.linalg.norm overflowed in
    the effort term) while 2-D stayed finite; a tiny one made a "raw" action's effort
    -inf in both, and 3-D's "accel" effort underflow to 0 where 2-D's did not. Either
    is refused, by the same message in both; at the bounds the effort is as documented."""
    for bad in (1e160, 1e-160, MAX_ACCEL_SCALE * 1.01, MIN_ACCEL_SCALE / 1.01):
        msgs = []
        for sc, _ in dims():
            with pytest.raises(sw.ScenarioError, match=r"^accel_scale: must be within") as e:
                SwarmEnv(sc, accel_scale=bad)
            msgs.append(str(e.value))
        assert msgs[0] == msgs[1]
    for scale in (MIN_ACCEL_SCALE, MAX_ACCEL_SCALE):
        for sc, _ in dims():
            _effort_at(sc, scale)


def _effort_at(sc, scale):
    """At a bound of accel_scale the reward stays finite, and the effort term of a full
    action is the documented −(‖a‖/accel_scale)²·Δt computed here by numpy: −dim·Δt
    (2-D and 3-D agree); a "raw" action's effort stays finite too."""
    e = SwarmEnv(sc, accel_scale=scale)
    e.reset(seed=0)
    a = np.ones(e.action_space.shape)
    _, r, *_, info = e.step(a)
    want = -np.sum(a[0] ** 2) * e.options.decision_dt
    assert np.isfinite(r)
    np.testing.assert_allclose(info["reward_terms"]["effort"], want, rtol=1e-12)
    raw = SwarmEnv(sc, accel_scale=scale, action="raw")
    raw.reset(seed=0)
    _, r, *_, info = raw.step(a)
    assert np.isfinite(r) and np.isfinite(info["reward_terms"]["effort"]).all()


# -- 7. a numpy array of seeds -------------------------------------------------------------
@pytest.mark.parametrize("dtype", [np.int64, np.uint32, np.uint64])
def test_vector_reset_takes_a_numpy_array_of_seeds_as_the_list(dtype):
    """Guards: reset(seed=np.array([3, 9])) was refused as "must be an integer" (an
    ndarray has __index__). It seeds as the list [3, 9] does, bit for bit, and as
    Gymnasium's SyncVectorEnv of SwarmEnv does with the same array (the oracle)."""
    sc = short(1.0)
    seeds = np.array([3, 9], dtype=dtype)
    arr = SwarmVectorEnv(sc, 2, threads=1, spawn_jitter=20.0)
    lst = SwarmVectorEnv(sc, 2, threads=1, spawn_jitter=20.0)
    sync = _sync(sc, 2, spawn_jitter=20.0)
    first = [env.reset(seed=s)[0] for env, s in ((arr, seeds), (lst, [3, 9]), (sync, seeds))]
    a = np.full(arr.action_space.shape, 0.3)
    after = [env.step(a)[0] for env in (arr, lst, sync)]
    for obs in (first, after):
        np.testing.assert_array_equal(obs[0], obs[1], strict=True)
        np.testing.assert_array_equal(obs[0], obs[2], strict=True)
    assert not np.array_equal(first[0][0], first[0][1])  # the seeds differ, and count
    one = SwarmVectorEnv(sc, 2, threads=1, spawn_jitter=20.0)
    np.testing.assert_array_equal(one.reset(seed=np.array(3))[0], lst.reset(seed=3)[0])


def test_a_wrong_array_of_seeds_is_refused_clearly():
    """Guards that an array of seeds of the wrong length, shape or dtype is refused by
    name (not taken as one seed, not cast in silence)."""
    env = SwarmVectorEnv(short(1.0), 2, threads=1)
    cases = [
        (np.array([3, 9, 1]), r"seed: need one seed per copy \(2\), got 3"),
        (np.array([3.0, 9.0]), r"seed: an array of seeds must be 1-D integers.*float64"),
        (np.array([[3, 9]]), r"seed: an array of seeds .* shape \(1, 2\)"),
        (np.array([True, False]), r"seed: an array of seeds .* dtype bool"),
        (np.array([-1, 2]), r"seed\[0\]: must be ≥ 0, got -1"),
    ]
    for bad, msg in cases:
        with pytest.raises(sw.ScenarioError, match=msg):
            env.reset(seed=bad)


# -- 8. numpy bools are not weights --------------------------------------------------------
@pytest.mark.parametrize(("sc", "dim"), dims())
def test_a_numpy_bool_weight_is_refused_as_a_python_bool(sc, dim):
    """Guards: reward={"arrival": np.True_} was taken as 1.0 while True was refused. Both
    are refused, with the same message."""
    for np_bool, py_bool in ((np.True_, True), (np.False_, False)):
        with pytest.raises(sw.ScenarioError) as want:
            SwarmEnv(sc, reward={"arrival": py_bool})
        with pytest.raises(sw.ScenarioError) as got:
            SwarmEnv(sc, reward={"arrival": np_bool})
        assert str(got.value) == str(want.value)
        assert "reward.arrival: must be a finite number" in str(got.value)
