"""`SwarmParallelEnv`: a PettingZoo ``ParallelEnv`` with one agent per UAV."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from pettingzoo import ParallelEnv

from ..scenario import Scenario
from ._batch import (
    OneCopy,
    Remade,
    _err,
    check_reset_options,
    make_batch,
    per_agent_action,
    shield_before,
    shield_info,
    spawn,
    step_batch,
)
from ._options import seed_of
from ._reward import REWARD_TERMS
from .render import (
    RENDER_MODES,
    Renderer,
    check_render_dimension,
    check_render_mode,
    render_metadata,
)


class SwarmParallelEnv(Remade, OneCopy, ParallelEnv):
    """Every UAV of `scenario` is an agent (``"uav_0"`` …), stepped together.

    Each agent observes (float32, see docs/envs.md) its own velocity, heading and speed,
    the SGC reference of eq. (9) relative to it and its velocity, its `neighbours`
    nearest neighbours (relative position and velocity, present flag) and the nearest
    points of its `obstacles` nearest obstacles (relative, present flag). Its action in
    [-1, 1]² is a commanded inertial acceleration (× `accel_scale`, ft/s²) that the UAV
    tracks through its own sliding-mode controller within the vehicle's limits, held
    for `decision_dt` seconds; ``action="raw"`` takes (u1, u2) / (u1_max, u2_max)
    instead (mapped as ``T(ψ)·u``). An agent terminates when it fails or collides (it
    leaves ``agents``); all terminate when the SGC reaches the goal and are truncated
    when the duration is used up. Rewards: the weighted terms of ``DEFAULT_REWARD``
    (``reward={...}`` changes weights), or ``reward_fn(state)``; see docs/envs.md.
    ``render_mode="rgb_array"`` makes :meth:`render` return a frame. A 3-D scenario
    (``world.dimension = 3``) takes actions in [-1, 1]³ and observes the 3-D layout of
    docs/envs.md ("Three dimensions").
    """

    metadata = {
        "name": "swarmsmc_parallel_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": 10,
    }

    def __init__(self, scenario: Scenario | str, render_mode: str | None = None, **options: Any):
        self._remember(scenario, render_mode=render_mode, **options)
        self.render_mode = check_render_mode(render_mode)
        self._batch, self._cfg, self._meta, self.options = make_batch(scenario, 1, **options)
        dim = self.options.dimension
        check_render_dimension(self.render_mode, dim)
        self.metadata = render_metadata(type(self).metadata, self.options.decision_dt, dim)
        n, d = self._batch.n_agents, self._batch.obs_dim
        self.possible_agents = [f"uav_{i}" for i in range(n)]
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        b = self._batch.obs_bound
        obs = spaces.Box(-b, b, (d,), np.float32)
        act = spaces.Box(-1.0, 1.0, (dim,), np.float32)
        self.observation_spaces = {a: obs for a in self.possible_agents}
        self.action_spaces = {a: act for a in self.possible_agents}
        #: What :meth:`state` returns: every agent's observation, flattened (N · obs_dim),
        #: within the observations' own bounds.
        self.state_space = spaces.Box(-b, b, (n * d,), np.float32)
        self.agents: list[str] = []
        self._rng = np.random.default_rng()
        self._obs = np.zeros((n, d), np.float32)
        self._needs_reset = True
        self._renderer: Renderer | None = None

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        # PettingZoo's parallel_api_test checks that reset takes options by passing
        # {"options": 1}; that key alone is ignored, any other refused.
        check_reset_options(options, tolerated=("options",))
        if seed is not None:
            self._rng = np.random.default_rng(seed_of(seed))
        self._batch.reset(0, spawn(self._cfg, self._rng, self.options))
        self.agents = list(self.possible_agents)
        self._needs_reset = False
        self._obs = self._batch.observe()[0]
        if self._renderer is not None:
            self._renderer.reset()
        if self.render_mode == "human":
            self.render()
        return {a: self._obs[i] for a, i in self._index.items()}, {a: {} for a in self.agents}

    def step(self, actions: Mapping[str, Any]):
        if self._needs_reset:
            raise ResetNeeded("step: call reset() before the first step")
        n = len(self.possible_agents)
        dim = self.options.dimension
        a = np.zeros((1, n, dim))
        for agent, act in actions.items():
            if agent not in self._index:
                raise _err("actions", f"no agent {agent!r} (agents: uav_0 … uav_{n - 1})")
            a[0, self._index[agent]] = per_agent_action(agent, act, dim)
        before = shield_before(self._batch, self.options)
        obs, rew, term, hit, ending, terms = step_batch(self._batch, a, self.options)
        shield = shield_info(self._batch, before)
        self._obs = obs[0, :, :-1]  # without the in-swarm flag
        end = int(ending[0])
        live = self.agents
        idx = self._index
        observations = {x: self._obs[idx[x]] for x in live}
        rewards = {x: float(rew[0, idx[x]]) for x in live}
        terminations = {x: bool(term[0, idx[x]]) or end == 1 for x in live}
        truncations = {x: end == 2 and not terminations[x] for x in live}
        infos = {
            x: {
                "collided": bool(hit[0, idx[x]]),
                "reward_terms": dict(zip(REWARD_TERMS, terms[0, idx[x]].tolist(), strict=True)),
                **{k: int(v[0, idx[x]]) for k, v in shield.items()},
            }
            for x in live
        }
        self.agents = [x for x in live if not (terminations[x] or truncations[x])]
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """Every UAV's observation, stacked (N × obs_dim, float32; zeros for failed UAVs
        and before the first reset), in :attr:`state_space`."""
        return self._obs.reshape(-1).copy()
