"""The learning environments on 3-D scenarios (world.dimension = 3): the ecosystem
checkers, the action and observation spaces, the documented observation layout against
numpy and the core's own state, a climb against ½·a·t², lockstep with a
swarmsmc.Simulator, determinism, registration and the rgb_array frame."""

import copy

import gymnasium as gym
import numpy as np
import pytest
import swarmsmc as sw
from _scenarios3d import HOVER3
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test
from swarmsmc.envs import SwarmEnv, SwarmParallelEnv, SwarmVectorEnv

G = 32.174


def hover(duration=3.0):
    d = copy.deepcopy(HOVER3)
    d["sim"]["duration"] = duration
    return sw.Scenario.from_dict(d)


def terrain(duration=3.0):
    return sw.Scenario.builtin("terrain").replace(**{"sim.duration": duration})


def test_check_env_on_terrain_and_on_a_3d_double_integrator():
    check_env(SwarmEnv(terrain()), skip_render_check=True)
    check_env(SwarmEnv(hover(), spawn_jitter=20.0), skip_render_check=True)
    check_env(SwarmEnv(hover(), control="sgc"), skip_render_check=True)


def test_pettingzoo_parallel_api_test_in_3d():
    parallel_api_test(SwarmParallelEnv(terrain(2.0)), num_cycles=30)


def test_spaces_have_three_components_and_the_documented_size():
    n_obs, k, m = 2, 3, 2
    e = SwarmEnv(terrain(), neighbours=k, obstacles=m)
    n = 6
    assert e.action_space.shape == (n, 3)
    # docs/envs.md, "Three dimensions": 13 + 7·neighbours + 4·obstacles (+ the flag).
    assert e.observation_space.shape == (n, 13 + 7 * k + 4 * m + 1)
    assert SwarmEnv(terrain(), control="sgc").action_space.shape == (3,)
    p = SwarmParallelEnv(hover(), obstacles=n_obs)
    assert p.action_space("uav_0").shape == (3,)
    assert p.observation_space("uav_0").shape == (13 + 7 * 3 + 4 * n_obs,)
    obs, _ = e.reset(seed=0)
    assert e.observation_space.contains(obs)
    rng = np.random.default_rng(1)
    for _ in range(10):
        obs, *_ = e.step(rng.uniform(-1, 1, (n, 3)))
        assert e.observation_space.contains(obs)


def test_an_upward_action_climbs_by_half_a_t_squared():
    """Zero holds the reference velocity (0 for a hovering swarm at rest); (0, 0, 1)
    asks for a_max upwards (× accel_scale = a_max, docs/envs.md)."""
    a_max = 0.5 * G
    t = 2.0
    zs = {}
    for name, act in (("zero", 0.0), ("up", 1.0)):
        e = SwarmEnv(hover())
        assert e.options.accel_scale == pytest.approx(a_max)
        e.reset(seed=0)
        z0 = e.positions[:, 2].copy()
        a = np.zeros((5, 3))
        a[:, 2] = act
        for _ in range(round(t / e.options.decision_dt)):
            e.step(a)
        zs[name] = e.positions[:, 2] - z0
    print(f"\nclimb in {t} s: zero {zs['zero']}, up {zs['up']}, ½at² {0.5 * a_max * t * t}")
    assert np.abs(zs["zero"]).max() < 1.0
    np.testing.assert_allclose(zs["up"], 0.5 * a_max * t * t, rtol=0.15)


def test_own_position_entries_against_numpy():
    e = SwarmEnv(terrain(), spawn_jitter=50.0)
    obs, _ = e.reset(seed=3)
    goal = np.array([62000.0, 0.0, 1500.0])  # terrain.toml's mission.goal
    for _ in range(5):
        p = e.positions
        sgc = p.mean(axis=0)
        np.testing.assert_allclose(obs[:, 7:10], (p - goal) / 1000.0, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(obs[:, 10:13], (p - sgc) / 1000.0, rtol=1e-5, atol=1e-6)
        obs, *_ = e.step(np.full((6, 3), 0.1))


def test_velocity_neighbour_and_obstacle_entries_against_the_core():
    """Velocity and speed against the core's state; neighbour 0 against a brute-force
    nearest; obstacle 0's nearest point at the core's smallest signed distance."""
    e = SwarmEnv(terrain(), neighbours=2, obstacles=1)
    obs, _ = e.reset(seed=0)
    for _ in range(3):
        obs, *_ = e.step(np.zeros((6, 3)))
    core = e._batch._c[0].sim
    p, v = core.positions, core.velocities
    vmax = 300.0
    np.testing.assert_allclose(obs[:, 0:3], v / vmax, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(obs[:, 6], np.linalg.norm(v, axis=1) / vmax, rtol=1e-6)
    for i in range(6):
        d = [np.linalg.norm(p[j] - p[i]) if j != i else np.inf for j in range(6)]
        j = int(np.argmin(d))
        np.testing.assert_allclose(obs[i, 13:16], (p[j] - p[i]) / 1000.0, rtol=1e-5, atol=1e-7)
        assert obs[i, 19] == 1.0
    sd = np.asarray(core.signed_distances(p)).min(axis=1)
    near = np.linalg.norm(obs[:, 27:30].astype(float), axis=1) * 1000.0
    np.testing.assert_allclose(near, sd, rtol=1e-5)
    assert (obs[:, 30] == 1.0).all()


def test_the_env_flies_as_a_simulator_commanded_in_lockstep():
    sc = hover()
    e = SwarmEnv(sc)
    e.reset(seed=0)
    sim = sw.Simulator(sc)
    rng = np.random.default_rng(7)
    for _ in range(15):
        a = rng.uniform(-1, 1, (5, 3))
        e.step(a)
        for i in range(5):
            sim.command(i, a[i] * e.options.accel_scale)
        sim.step(e.options.repeat)
    np.testing.assert_array_equal(e.positions, sim.positions)


def rollout(env, seed, steps=15):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rng = np.random.default_rng(0)
    for _ in range(steps):
        obs, r, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        out += [obs, np.array([r])]
    return out


def test_same_seed_same_rollout_different_seed_different_spawn():
    a = rollout(SwarmEnv(hover(), spawn_jitter=30.0), 5)
    b = rollout(SwarmEnv(hover(), spawn_jitter=30.0), 5)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    e = SwarmEnv(hover(), spawn_jitter=30.0)
    e.reset(seed=5)
    p5 = e.positions.copy()
    e.reset(seed=6)
    assert np.abs(e.positions - p5).max() > 1.0
    e.reset(seed=5)
    np.testing.assert_array_equal(e.positions, p5)


def test_gymnasium_make_and_make_vec_take_a_3d_scenario():
    e = gym.make("swarmsmc/Swarm-v0", scenario=hover())
    obs, _ = e.reset(seed=0)
    assert e.action_space.shape == (5, 3)
    obs, r, term, trunc, info = e.step(e.action_space.sample())
    assert obs.shape == e.observation_space.shape and np.isfinite(r)
    envs = gym.make_vec("swarmsmc/Swarm-v0", num_envs=2, scenario=hover(), spawn_jitter=10.0)
    assert isinstance(envs.unwrapped, SwarmVectorEnv)
    vo, _ = envs.reset(seed=4)
    single = SwarmEnv(hover(), spawn_jitter=10.0)
    so, _ = single.reset(seed=5)
    np.testing.assert_array_equal(vo[1], so)
    acts = np.zeros((2, 5, 3))
    vo, *_ = envs.step(acts)
    so, *_ = single.step(acts[1])
    np.testing.assert_array_equal(vo[1], so)


def test_rewards_carry_over_and_a_reward_fn_replaces_them():
    e = SwarmEnv(terrain(), obstacles=1)
    e.reset(seed=0)
    ahead = e.positions[:, 0] > 10.0  # past the route's start, x = 0 (terrain.toml)
    _, r, _, _, info = e.step(np.zeros((6, 3)))
    t = info["reward_terms"]
    # At 200 ft/s for 0.1 s along the route's first leg (+x) a UAV past its start gains
    # about 20 ft of arc length; one behind it is nearest to the start and gains none.
    assert ahead.any() and not ahead.all()
    np.testing.assert_allclose(t["progress"][ahead], 20.0, rtol=0.05)
    np.testing.assert_array_equal(t["progress"][~ahead], 0.0)
    assert (t["effort"] == 0.0).all() and (t["collision"] == 0.0).all()
    w = e.options.reward
    assert r == pytest.approx(sum(w[k] * t[k].sum() for k in t))
    f = SwarmEnv(terrain(), reward_fn=lambda s: -np.linalg.norm(s["positions"], axis=-1))
    f.reset(seed=0)
    _, r2, *_ = f.step(np.zeros((6, 3)))
    assert r2 == pytest.approx(-np.linalg.norm(f.positions, axis=-1).sum())


def test_rgb_array_frame_and_human_refused():
    e = SwarmEnv(terrain(), render_mode="rgb_array")
    e.reset(seed=0)
    e.step(np.zeros((6, 3)))
    f = e.render()
    assert f.shape == (480, 960, 3) and f.dtype == np.uint8 and f.std() > 0
    assert "human" not in e.metadata["render_modes"]
    with pytest.raises(sw.ScenarioError, match="human"):
        SwarmEnv(terrain(), render_mode="human")


def test_a_2d_action_is_refused_in_3d():
    p = SwarmParallelEnv(hover())
    p.reset(seed=0)
    with pytest.raises(sw.ScenarioError, match=r"shape \(3,\)"):
        p.step({"uav_0": np.zeros(2)})


def test_the_tracking_term_is_the_sgc_error_of_a_lockstep_run():
    """The 3-D tracking term is −‖SGC − p_ref‖·Δt, as in 2-D: p_ref and the SGC read off
    the Result of a Simulator commanded in lockstep (its recorded reference, not the
    env's code), at the end of each decision."""
    sc = hover().replace(**{"sim.record_every": 1})
    e = SwarmEnv(sc)
    e.reset(seed=0)
    sim = sw.Simulator(sc)
    rng = np.random.default_rng(3)
    dt = e.options.repeat * sc["sim.dt"]
    for _ in range(8):
        a = rng.uniform(-1, 1, (5, 3))
        _, _, _, _, info = e.step(a)
        for i in range(5):
            sim.command(i, a[i] * e.options.accel_scale)
        sim.step(e.options.repeat)
        r = sim.result()
        want = -np.linalg.norm(r.sgc[-1] - r.reference[-1]) * dt
        got = np.asarray(info["reward_terms"]["tracking"])
        assert got.ravel() == pytest.approx(np.full(got.size, want), rel=1e-12, abs=1e-12)
        assert want < 0.0


def test_a_refused_vector_step_moves_no_copy():
    # Guards the 3-D batch: it stepped copy 0 before it found copy 1's NaN, so the
    # copies were out of step for good. The oracle is an env that never saw the bad
    # action: after the refusal, a clean step must give the same bits as its step.
    envs = [SwarmVectorEnv(terrain(), 2) for _ in range(2)]
    for v in envs:
        v.reset(seed=4)
    a = np.random.default_rng(1).uniform(-1, 1, (2, 6, 3))
    poisoned = a.copy()
    poisoned[1, 3, 0] = np.nan  # (an infinite action is clipped to the box, as in 2-D)
    with pytest.raises(sw.ScenarioError, match=r"action: must be finite, got NaN at flat index 27"):
        envs[0].step(poisoned)
    assert envs[0]._batch.times() == [0.0, 0.0]
    got, want = envs[0].step(a), envs[1].step(a)
    for x, y in zip(got[:4], want[:4], strict=True):
        np.testing.assert_array_equal(x, y)
