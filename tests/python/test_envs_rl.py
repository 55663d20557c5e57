"""Issue 26 item 4: a real learning library end to end. Skipped without the optional
``[rl]`` extra (stable-baselines3 and torch); ``make rl-check`` trains for minutes.

Oracles: Stable-Baselines3's own environment checker, and its PPO/VecNormalize running
on the registered environment through Gymnasium's FlattenObservation."""

import numpy as np
import pytest

sb3 = pytest.importorskip("stable_baselines3", exc_type=ImportError)
pytest.importorskip("torch", exc_type=ImportError)

import gymnasium as gym  # noqa: E402
import swarmsmc as sw  # noqa: E402
from gymnasium.wrappers import FlattenObservation  # noqa: E402
from stable_baselines3.common.env_checker import check_env as sb3_check_env  # noqa: E402
from swarmsmc.envs import ENV_ID  # noqa: E402


def make(**kw):
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 5.0})
    return FlattenObservation(gym.make(ENV_ID, scenario=sc, control="sgc", decision_dt=0.5, **kw))


def test_sb3_check_env_accepts_the_registered_env():
    sb3_check_env(make(), warn=True)


def test_ppo_trains_a_tiny_budget_and_predicts():
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    venv = VecNormalize(make_vec_env(make, n_envs=2, seed=0))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=2, device="cpu", seed=0)
    model.learn(total_timesteps=256)
    assert model.num_timesteps >= 256
    env = make()
    obs, _ = env.reset(seed=0)
    a, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    assert a.shape == (2,) and np.all(np.abs(a) <= 1.0)
    assert env.step(a)[0].shape == env.observation_space.shape
