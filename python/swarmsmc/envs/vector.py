"""`SwarmVectorEnv`: K copies of :class:`SwarmEnv` in one Gymnasium ``VectorEnv``, stepped
in one call into Rust (GIL released, copies spread over threads)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import _core
from ..scenario import Scenario
from ._batch import check_reset_options, make_batch, spawn, to_accel
from .single import check_control, per_uav, swarm_obs, swarm_spaces


class SwarmVectorEnv(VectorEnv):
    """`num_envs` independent copies of ``SwarmEnv(scenario, control, **options)``.

    Gymnasium's vector API with next-step autoreset (the default of Gymnasium 1.x): the
    step after a copy's episode ended resets that copy (its action is ignored, its reward
    0, its flags False). ``reset(seed=s)`` seeds copy k with ``s + k`` (or give one seed
    per copy), so copy k replays ``SwarmEnv.reset(seed=s + k)`` bit for bit. `threads`:
    threads the copies are spread over (default: the machine's cores); results do not
    depend on it.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        scenario: Scenario | str,
        num_envs: int,
        control: str = "swarm",
        threads: int | None = None,
        **options: Any,
    ):
        self.control = check_control(control)
        self._batch, self._cfg, self.options = make_batch(
            scenario, num_envs, threads=threads, **options
        )
        self.num_envs = self._batch.copies
        self._n = self._batch.n_agents
        obs, act = swarm_spaces(self._n, self._batch.obs_dim, self._batch.obs_bound, control)
        self.single_observation_space, self.single_action_space = obs, act
        self.observation_space = batch_space(obs, self.num_envs)
        self.action_space = batch_space(act, self.num_envs)
        self._rngs = [np.random.default_rng() for _ in range(self.num_envs)]
        self._ended = np.zeros(self.num_envs, bool)
        self._needs_reset = True

    @property
    def threads(self) -> int:
        return self._batch.threads

    def _seeds(self, seed: int | Sequence[int] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, int):
            return [seed + k for k in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise _core.ScenarioError(
                f"seed: need one seed per copy ({self.num_envs}), got {len(seeds)}"
            )
        return seeds

    def _reset_copy(self, k: int) -> None:
        self._batch.reset(k, spawn(self._cfg, self._rngs[k], self.options))

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        check_reset_options(options)
        for k, s in enumerate(self._seeds(seed)):
            if s is not None:
                self._rngs[k] = np.random.default_rng(s)
            self._reset_copy(k)
        self._ended[:] = False
        self._needs_reset = False
        return swarm_obs(self._batch.observe(), self._batch.active()), {}

    def step(self, actions: Any):
        if self._needs_reset:
            raise ResetNeeded("step: call reset() before the first step")
        a = per_uav(actions, self.num_envs, self._n, self.control)
        ended = np.flatnonzero(self._ended)
        for k in ended:
            self._reset_copy(int(k))
        accel = to_accel(a, self._batch.headings(), self.options)
        obs, rew, term, hit, ending = self._batch.step(accel, skip=self._ended.tolist())
        rewards = rew.sum(axis=1)
        self._ended = ending != 0
        info = {"agent_rewards": rew, "collided": hit}
        return (
            swarm_obs(obs, self._batch.active()),
            rewards,
            ending == 1,
            ending == 2,
            info,
        )
