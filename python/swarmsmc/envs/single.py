"""`SwarmEnv`: a Gymnasium ``Env`` in which one policy commands the whole swarm, or its SGC."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from .. import _core
from ..scenario import Scenario
from ._batch import (
    OneCopy,
    Remade,
    check_reset_options,
    make_batch,
    shield_before,
    shield_info,
    spawn,
    step_batch,
    swarm_obs,
)
from ._options import real_actions, seed_of
from ._reward import terms_dict
from .render import (
    RENDER_MODES,
    Renderer,
    check_render_dimension,
    check_render_mode,
    render_metadata,
)

CONTROLS = ("swarm", "sgc")


def swarm_spaces(
    n: int, d: int, bound: float, control: str, dim: int = 2
) -> tuple[spaces.Box, spaces.Box]:
    """The observation space (N, obs_dim + 1: each UAV's observation and whether it is
    still in the swarm) and the action space ((N, dim) per UAV, or (dim,) for the SGC;
    dim the scenario's dimension, 2 or 3)."""
    obs = spaces.Box(-bound, bound, (n, d + 1), np.float32)
    shape = (n, dim) if control == "swarm" else (dim,)
    return obs, spaces.Box(-1.0, 1.0, shape, np.float32)


def per_uav(action: Any, k: int, n: int, control: str, dim: int = 2) -> np.ndarray:
    """A batch of actions (K, N, dim) or (K, dim) as (K, N, dim)."""
    a = real_actions(action)
    want = (k, n, dim) if control == "swarm" else (k, dim)
    if a.shape != want:
        raise _core.ScenarioError(f"action: must have shape {want}, got {a.shape}")
    return a if control == "swarm" else np.repeat(a[:, None, :], n, axis=1)


def check_control(control: str) -> str:
    if control not in CONTROLS:
        raise _core.ScenarioError(
            f"control: must be one of {', '.join(map(repr, CONTROLS))}, got {control!r}"
        )
    return control


class SwarmEnv(Remade, OneCopy, gym.Env):
    """The whole swarm of `scenario` as one Gymnasium environment.

    ``control="swarm"`` (default): the action (N, 2) in [-1, 1] ((N, 3) for a 3-D
    scenario, ``world.dimension = 3``; read 2 as 3 below) commands each UAV's
    inertial acceleration, as in :class:`SwarmParallelEnv`. ``control="sgc"``: the
    action (2,) is the acceleration asked of the SGC; every UAV still in the swarm is
    commanded that same acceleration (so the SGC, their mean, follows it while they
    track it). The observation (N, obs_dim + 1) is each UAV's observation of
    :class:`SwarmParallelEnv` and a last column that is 1 while it is in the swarm. The
    reward is the sum of the UAVs' rewards; the episode terminates when the SGC reaches
    the goal or no UAV is left, and truncates at the duration. Options (``reward``,
    ``reward_fn``, ...) as for :class:`SwarmParallelEnv`. Made by
    ``gymnasium.make("swarmsmc/Swarm-v0", scenario=...)`` too.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    def __init__(
        self,
        scenario: Scenario | str = "tracking",
        control: str = "swarm",
        render_mode: str | None = None,
        **options: Any,
    ):
        self.control = check_control(control)
        self._remember(scenario, control, render_mode=render_mode, **options)
        self.render_mode = check_render_mode(render_mode)
        self._batch, self._cfg, self._meta, self.options = make_batch(scenario, 1, **options)
        dim = self.options.dimension
        check_render_dimension(self.render_mode, dim)
        self.metadata = render_metadata(type(self).metadata, self.options.decision_dt, dim)
        n, d = self._batch.n_agents, self._batch.obs_dim
        self.observation_space, self.action_space = swarm_spaces(
            n, d, self._batch.obs_bound, control, dim
        )
        self._n = n
        self._needs_reset = True
        self._renderer: Renderer | None = None

    def reset(
        self, *, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        check_reset_options(options)
        super().reset(seed=seed_of(seed))
        self._batch.reset(0, spawn(self._cfg, self.np_random, self.options))
        self._needs_reset = False
        if self._renderer is not None:
            self._renderer.reset()
        if self.render_mode == "human":
            self.render()
        return swarm_obs(self._batch.observe(), self._batch.active())[0], {}

    def step(self, action: Any):
        if self._needs_reset:
            # As gymnasium's OrderEnforcing does for its own environments.
            raise ResetNeeded("step: call reset() before the first step")
        a = real_actions(action)
        if a.shape != self.action_space.shape:  # (the batch's own shape has K = 1 first)
            raise _core.ScenarioError(
                f"action: must have shape {self.action_space.shape}, got {a.shape}"
            )
        a = per_uav(a[None], 1, self._n, self.control, self.options.dimension)
        before = shield_before(self._batch, self.options)
        obs, rew, term, hit, ending, terms = step_batch(self._batch, a, self.options)
        end = int(ending[0])
        shield = {k: v[0] for k, v in shield_info(self._batch, before).items()}
        info = {
            **shield,
            "agent_rewards": rew[0],
            "terminated_agents": term[0],
            "collided": hit[0],
            "reward_terms": terms_dict(terms[0]),
        }
        ob = obs[0]
        if self.render_mode == "human":
            self.render()
        return ob, float(rew[0].sum()), end == 1, end == 2, info
