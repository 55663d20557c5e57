"""A scripted policy through the PettingZoo environment, against a random one.

    pip install 'swarmsmc[envs]'
    python examples/envs_scripted.py [scenario] [seconds]

Nothing is trained: each UAV flies toward the SGC reference it observes (a PD law on
the reference offset and velocity) and pushes away from a neighbour closer than
150 ft, using only its observation. It beats uniform random actions on the default
reward (its ten terms: docs/envs.md); the test suite checks the same
(tests/python/test_envs.py).
"""

from __future__ import annotations

import math
import sys

import numpy as np

import swarmsmc as sw
from swarmsmc.envs import SwarmParallelEnv


def scripted(obs: np.ndarray, accel_scale: float, pos_scale: float, vel_scale: float):
    """Acceleration in [-1, 1]² from one UAV's observation (layout: docs/envs.md)."""
    ref, vref, v = obs[5:7] * pos_scale, obs[7:9] * vel_scale, obs[0:2] * vel_scale
    a = 0.05 * ref + 0.5 * (vref - v)
    for dx, dy, _, _, present in obs[9:24].reshape(3, 5):
        d = math.hypot(dx, dy) * pos_scale
        if present and 0 < d < 150.0:
            a -= 30.0 * np.array([dx, dy]) * pos_scale / d
    return np.clip(a / accel_scale, -1.0, 1.0)


def episode(env: SwarmParallelEnv, policy, seed: int) -> tuple[float, int, float]:
    """Total reward, collisions, simulated seconds."""
    obs, _ = env.reset(seed=seed)
    total, hits = 0.0, 0
    while env.agents:
        obs, rewards, _, _, infos = env.step({a: policy(obs[a]) for a in env.agents})
        total += sum(rewards.values())
        hits += sum(i["collided"] for i in infos.values())
    return total, hits, env.time


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "tracking"
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 80.0
    sc = sw.Scenario.resolve(name).replace(**{"sim.duration": seconds})
    env = SwarmParallelEnv(sc)
    o = env.options
    rng = np.random.default_rng(0)
    policies = {
        "scripted": lambda ob: scripted(ob, o.accel_scale, o.pos_scale, o.vel_scale),
        "random": lambda ob: rng.uniform(-1.0, 1.0, 2),
        "zero (hold velocity)": lambda ob: np.zeros(2),
    }
    print(
        f"{name}: {len(env.possible_agents)} UAVs, {seconds:g} s, decisions every "
        f"{o.decision_dt:g} s, default reward {o.reward}"
    )
    for label, policy in policies.items():
        total, hits, t = episode(env, policy, seed=0)
        print(f"  {label:22s} reward {total:9.2f}   collisions {hits}   ended at {t:.1f} s")


if __name__ == "__main__":
    main()
