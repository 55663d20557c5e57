"""Scripted policies for :class:`~swarmsmc.envs.SwarmEnv`: baselines to compare a
learned policy with, and the three that docs/envs.md ranks under the default reward.

- :func:`zero_policy`: no command (every UAV holds its velocity).
- :func:`tracking_policy`: each UAV matches the reference velocity ``ẋ_cmd`` of eq. (9)
  that it observes (which already steers the SGC onto ``p_ref``), keeps the spacing
  to its observed neighbours and pushes off the obstacles it observes.
- :func:`tangent_policy`: each UAV flies the path's tangent at the point nearest to it
  at the vehicle's top speed, ignoring the reference (it reaches the end first, far
  ahead of where the mission wants the swarm).

Each ``*_policy(env)`` returns ``policy(obs) -> action`` for that environment's
observation and action spaces (``control="swarm"``: (N, 2); ``control="sgc"``: (2,), the
mean over the UAVs in the swarm). They read only the observation (the tangent policy
also the path, which no UAV observes).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .._core import ScenarioError

Policy = Callable[[np.ndarray], np.ndarray]


def _as_action(env: Any, accel: np.ndarray, active: np.ndarray) -> np.ndarray:
    """Per-UAV accelerations (N, 2) ft/s² as the env's action in [-1, 1]."""
    a = np.clip(accel / env.options.accel_scale, -1.0, 1.0)
    if env.control == "sgc":
        a = a[active].mean(axis=0) if active.any() else np.zeros(2)
    return a.astype(np.float32)


def _check(env: Any) -> None:
    if getattr(env, "options", None) is None or not hasattr(env, "control"):
        raise ScenarioError(f"policy: needs a swarmsmc.envs.SwarmEnv, got {type(env).__name__}")
    if env.options.action != "accel":
        raise ScenarioError('policy: the scripted policies command action="accel"')


def zero_policy(env: Any) -> Policy:
    """No command: every UAV holds the velocity it has (its own SMC keeps it)."""
    _check(env)
    shape = env.action_space.shape

    def policy(obs: np.ndarray) -> np.ndarray:
        return np.zeros(shape, np.float32)

    return policy


def tracking_policy(
    env: Any,
    velocity_gain: float = 1.0,
    spacing_gain: float = 0.05,
    obstacle_gain: float = 0.5,
    obstacle_range: float | None = None,
) -> Policy:
    """Track the reference as a swarm, from the observation alone.

    ``a_i = velocity_gain·(ẋ_cmd − v_i) + spacing_gain·Σ_j (d_ij − δ)·û_ij
    − obstacle_gain·Σ_o (R − d_io)·û_io`` over the observed neighbours j (spring to the
    spacing δ) and the observed obstacles o nearer than R (`obstacle_range`, default
    3δ): ẋ_cmd already holds the correction ``k·(p_ref − x_SGC)``, so matching it
    steers the SGC onto the moving reference.
    """
    _check(env)
    vs = env.options.vel_scale
    keep = _keeping(env, spacing_gain, obstacle_gain, obstacle_range)

    def policy(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, np.float64)
        a = velocity_gain * (obs[:, 7:9] * vs - obs[:, 0:2] * vs) + keep(obs)
        return _as_action(env, a, obs[:, -1] > 0.5)

    return policy


def _keeping(
    env: Any, spacing_gain: float, obstacle_gain: float, obstacle_range: float | None
) -> Callable[[np.ndarray], np.ndarray]:
    """The formation and obstacle terms of :func:`tracking_policy` (N, 2) ft/s²."""
    o = env.options
    ps, k, m, delta = o.pos_scale, o.neighbours, o.obstacles, o.spacing
    reach = 3.0 * delta if obstacle_range is None else float(obstacle_range)

    def keep(obs: np.ndarray) -> np.ndarray:
        nb = obs[:, 9 : 9 + 5 * k].reshape(-1, k, 5)
        rel, on = nb[..., 0:2] * ps, nb[..., 4] > 0.5
        d = np.maximum(np.hypot(rel[..., 0], rel[..., 1]), 1e-6)
        pull = np.where(on, spacing_gain * (d - delta) / d, 0.0)
        a = (pull[..., None] * rel).sum(axis=1)
        ob = obs[:, 9 + 5 * k : 9 + 5 * k + 3 * m].reshape(-1, m, 3)
        q, seen = ob[..., 0:2] * ps, ob[..., 2] > 0.5
        dq = np.maximum(np.hypot(q[..., 0], q[..., 1]), 1e-6)
        push = np.where(seen & (dq < reach), obstacle_gain * (reach - dq) / dq, 0.0)
        return a - (push[..., None] * q).sum(axis=1)

    return keep


def tangent_policy(
    env: Any,
    velocity_gain: float = 1.0,
    spacing_gain: float = 0.05,
    obstacle_gain: float = 0.5,
    obstacle_range: float | None = None,
) -> Policy:
    """Fly the path's tangent at V_max: each UAV's velocity is steered onto
    ``V_max·t̂(s_i)``, `s_i` the path point nearest to it (past the end: the last
    tangent), keeping the spacing and off the obstacles as :func:`tracking_policy`
    does, but looking farther ahead for obstacles (`obstacle_range`, default 15δ: it
    flies faster). It earns progress fast and leaves the reference behind."""
    _check(env)
    reach = 15.0 * env.options.spacing if obstacle_range is None else obstacle_range
    keep = _keeping(env, spacing_gain, obstacle_gain, reach)
    path = np.asarray(env._meta["path"], float).reshape(-1, 2)
    if len(path) < 2:
        raise ScenarioError("tangent_policy: the scenario has no path")
    seg = np.diff(path, axis=0)
    tan = seg / np.maximum(np.hypot(seg[:, 0], seg[:, 1]), 1e-12)[:, None]
    vmax = float(env._cfg["v_max"])
    vs = env.options.vel_scale

    def policy(obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, np.float64)
        active = obs[:, -1] > 0.5
        x = env.positions
        # The nearest point of each segment, then the nearest segment.
        rel = x[:, None, :] - path[None, :-1, :]
        t = np.clip((rel * seg).sum(-1) / (seg * seg).sum(-1), 0.0, 1.0)
        gap = rel - t[..., None] * seg
        j = np.argmin((gap * gap).sum(-1), axis=1)
        a = velocity_gain * (vmax * tan[j] - obs[:, 0:2] * vs) + keep(obs)
        return _as_action(env, a, active)

    return policy


def run_episode(env: Any, policy: Policy, seed: int | None = 0) -> dict[str, Any]:
    """One episode of `policy` in `env`: its return, the per-term sums (weighted by the
    env's weights), the simulated time and the last tracking error (ft)."""
    obs, _ = env.reset(seed=seed)
    total, steps = 0.0, 0
    w = env.options.reward
    terms: dict[str, float] = dict.fromkeys(w, 0.0)
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        total += r
        steps += 1
        for name, v in info["reward_terms"].items():
            terms[name] += w[name] * float(np.sum(v))
        if term or trunc:
            break
    return {"return": total, "terms": terms, "steps": steps, "time": env.time}


__all__ = ["run_episode", "tangent_policy", "tracking_policy", "zero_policy"]
