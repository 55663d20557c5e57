"""Stable-Baselines3 PPO learns to steer the swarm's SGC along the path, against the
scripted baselines, under the default reward; writes the learning curve (PNG, JSON).

    pip install 'swarmsmc[rl]'        # stable-baselines3 and torch (CPU is enough)
    python examples/ppo_swarm.py [--minutes 4] [--out target/ppo_swarm.png] [--seed 0]

The task: the first 60 s of the built-in ``tracking`` scenario (the first leg and the
turn onto the second), ``control="sgc"`` (one action, the SGC's acceleration, given to
every UAV), decisions of 0.5 s, the spawn jittered by ±20 ft. The environment comes
from ``gymnasium.make("swarmsmc/Swarm-v0", ...)`` with ``FlattenObservation``; SB3's
``make_vec_env`` runs 8 copies and ``VecNormalize`` scales observations and rewards.
Every ``--eval-every`` steps the deterministic policy flies 4 fixed-seed episodes
(unnormalized returns, the same seeds for every point) beside the scripted
``tracking_policy``, ``zero_policy`` and ``tangent_policy`` of
:mod:`swarmsmc.envs.policies`. Training
stops after ``--minutes`` of wall time, or ``--steps`` environment steps.
``make rl-check`` runs this for 4 minutes; the measured curve is in docs/envs.md.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import swarmsmc as sw
from swarmsmc.envs import SwarmEnv  # registers "swarmsmc/Swarm-v0"
from swarmsmc.envs.policies import tangent_policy, tracking_policy, zero_policy

EVAL_SEEDS = (1000, 1001, 1002, 1003)


def task_kwargs() -> dict:
    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 60.0})
    return {"scenario": sc, "control": "sgc", "decision_dt": 0.5, "spawn_jitter": 20.0}


def make_env():
    import gymnasium as gym
    from gymnasium.wrappers import FlattenObservation

    return FlattenObservation(gym.make("swarmsmc/Swarm-v0", **task_kwargs()))


def scripted_returns(make_policy) -> float:
    env = SwarmEnv(**task_kwargs())
    policy = make_policy(env)
    out = []
    for s in EVAL_SEEDS:
        obs, _ = env.reset(seed=s)
        total, done = 0.0, False
        while not done:
            obs, r, term, trunc, _ = env.step(policy(obs))
            total += r
            done = term or trunc
        out.append(total)
    return float(np.mean(out))


def evaluate(model, venv) -> float:
    """Mean unnormalized return of the deterministic policy over EVAL_SEEDS (the
    observations normalized with the training statistics, frozen)."""
    env = make_env()
    out = []
    for s in EVAL_SEEDS:
        obs, _ = env.reset(seed=s)
        total, done = 0.0, False
        while not done:
            a, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
            obs, r, term, trunc, _ = env.step(a)
            total += r
            done = term or trunc
        out.append(total)
    return float(np.mean(out))


def train(minutes: float, steps: int, seed: int, eval_every: int, out: Path) -> dict:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)  # a small MLP: one thread is fastest on a shared machine
    venv = VecNormalize(make_vec_env(make_env, n_envs=8, seed=seed), gamma=0.99)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=256,
        batch_size=256,
        n_epochs=5,
        learning_rate=3e-4,
        gamma=0.99,
        ent_coef=0.0,
        policy_kwargs={"net_arch": [64, 64]},
        device="cpu",
        seed=seed,
        verbose=0,
    )
    curve: list[dict] = []
    t0 = time.perf_counter()

    class Curve(BaseCallback):
        def _point(self) -> None:
            curve.append(
                {
                    "steps": int(self.num_timesteps),
                    "wall_s": time.perf_counter() - t0,
                    "return": evaluate(self.model, venv),
                }
            )
            print(f"  {curve[-1]['steps']:7d} steps  {curve[-1]['wall_s']:6.1f} s  "
                  f"return {curve[-1]['return']:9.1f}", flush=True)  # fmt: skip

        def _on_training_start(self) -> None:
            self._point()

        def _on_step(self) -> bool:
            if self.num_timesteps % eval_every < self.training_env.num_envs:
                self._point()
            return time.perf_counter() - t0 < 60.0 * minutes

    model.learn(total_timesteps=steps, callback=Curve())
    train_s = time.perf_counter() - t0
    if curve[-1]["steps"] != model.num_timesteps:
        curve.append(
            {"steps": int(model.num_timesteps), "wall_s": train_s, "return": evaluate(model, venv)}
        )
    result = {
        "curve": curve,
        "wall_s": train_s,
        "steps": int(model.num_timesteps),
        "start_return": curve[0]["return"],
        "end_return": curve[-1]["return"],
        "best_return": max(p["return"] for p in curve),
        "tracking_policy": scripted_returns(tracking_policy),
        "zero_policy": scripted_returns(zero_policy),
        "tangent_policy": scripted_returns(tangent_policy),
        "eval_seeds": list(EVAL_SEEDS),
    }
    plot(result, out)
    out.with_suffix(".json").write_text(json.dumps(result, indent=1))
    return result


def plot(result: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    steps = [p["steps"] for p in result["curve"]]
    ax.plot(steps, [p["return"] for p in result["curve"]], "o-", ms=3, label="PPO (deterministic)")
    ax.axhline(result["tracking_policy"], color="#2ca02c", ls="--", label="tracking_policy")
    ax.axhline(result["zero_policy"], color="#d62728", ls=":", label="zero_policy")
    ax.axhline(result["tangent_policy"], color="#9467bd", ls="-.", label="tangent_policy (V_max)")
    ax.set_xlabel("environment steps (decisions of 0.5 s)")
    ax.set_ylabel(f"return (mean of {len(result['eval_seeds'])} seeds)")
    ax.set_title(
        f"PPO on tracking (first 60 s, control='sgc'): {result['wall_s'] / 60:.1f} min, "
        f"{result['steps']:,} steps",
        fontsize=9,
    )
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=4.0, help="wall-time budget (default 4)")
    p.add_argument("--steps", type=int, default=10_000_000, help="step budget")
    p.add_argument("--eval-every", type=int, default=8192, help="steps between curve points")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=Path("target/ppo_swarm.png"))
    a = p.parse_args()
    r = train(a.minutes, a.steps, a.seed, a.eval_every, a.out)
    print(
        f"PPO: return {r['start_return']:.1f} at the start, {r['end_return']:.1f} after "
        f"{r['steps']:,} steps ({r['wall_s']:.0f} s); best {r['best_return']:.1f}; "
        f"tracking_policy {r['tracking_policy']:.1f}, zero_policy {r['zero_policy']:.1f}, "
        f"tangent_policy {r['tangent_policy']:.1f}\n"
        f"wrote {a.out} and {a.out.with_suffix('.json')}"
    )


if __name__ == "__main__":
    main()
