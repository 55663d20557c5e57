"""`SwarmVectorEnv`: K copies of :class:`SwarmEnv` in one Gymnasium ``VectorEnv``, stepped
in one call into Rust (GIL released, copies spread over threads)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from gymnasium import logger
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import _core
from ..scenario import Scenario
from ._batch import (
    Remade,
    check_reset_options,
    make_batch,
    shield_before,
    shield_info,
    spawn,
    step_batch,
    step_buffers,
    swarm_obs,
)
from ._options import seed_of
from ._reward import terms_dict
from .render import (
    RENDER_MODES,
    Renderer,
    check_render_dimension,
    check_render_mode,
    make_renderer,
    render_metadata,
)
from .single import check_control, per_uav, swarm_spaces


class SwarmVectorEnv(Remade, VectorEnv):
    """`num_envs` independent copies of ``SwarmEnv(scenario, control, **options)``
    (a 3-D scenario's copies are stepped one after the other in Python, `threads`
    then has no effect).

    Gymnasium's vector API with next-step autoreset (the default of Gymnasium 1.x): the
    step after a copy's episode ended resets that copy (its action is ignored, its reward
    0, its flags False). ``reset(seed=s)`` seeds copy k with ``s + k`` (or give one seed
    per copy), so copy k replays ``SwarmEnv.reset(seed=s + k)`` bit for bit. `threads`:
    threads the copies are spread over (default: the machine's cores); results do not
    depend on it. Made by ``gymnasium.make_vec("swarmsmc/Swarm-v0", num_envs=K, ...)``.

    `copy` (default True, as Gymnasium's ``SyncVectorEnv``): each step and reset returns
    new arrays. With ``copy=False`` the observations, rewards, terminated and truncated
    flags that step and reset return, and the step info's ``agent_rewards``,
    ``collided`` and ``reward_terms``, are the env's own buffers (or views of them),
    written in place by the next step or reset (no new arrays for them per step; copy
    what you keep; the safety filter's counts are new arrays either way). It can be set
    at any time, and the next step or reset honours it, as in ``SyncVectorEnv``. With
    ``"accel"`` actions and no ``reward_fn`` the core writes straight into those
    buffers, the in-swarm flag included.
    """

    metadata = {
        "render_modes": list(RENDER_MODES),
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        scenario: Scenario | str = "tracking",
        num_envs: int = 1,
        control: str = "swarm",
        threads: int | None = None,
        render_mode: str | None = None,
        copy: bool = True,
        **options: Any,
    ):
        self.control = check_control(control)
        self._remember(
            scenario, num_envs, control, threads, render_mode=render_mode, copy=copy, **options
        )
        self.copy = copy
        self.render_mode = check_render_mode(render_mode)
        self._batch, self._cfg, self._meta, self.options = make_batch(
            scenario, num_envs, threads=threads, **options
        )
        dim = self.options.dimension
        check_render_dimension(self.render_mode, dim)
        self.metadata = render_metadata(type(self).metadata, self.options.decision_dt, dim)
        self.num_envs = self._batch.copies
        self._n = self._batch.n_agents
        b = self._batch
        obs, act = swarm_spaces(self._n, b.obs_dim, b.obs_bound, control, dim)
        self.single_observation_space, self.single_action_space = obs, act
        self.observation_space = batch_space(obs, self.num_envs)
        self.action_space = batch_space(act, self.num_envs)
        self._rngs = [np.random.default_rng() for _ in range(self.num_envs)]
        # With copy=False, the arrays every step writes into (and returns): the core's
        # step buffers, then the rewards, terminated and truncated (made when first used).
        self._out: tuple[np.ndarray, ...] | None = None
        self._flags: tuple[np.ndarray, ...] | None = None
        self._ended = np.zeros(self.num_envs, bool)
        self._needs_reset = True
        self._renderer: Renderer | None = None

    @property
    def threads(self) -> int:
        return self._batch.threads

    @property
    def copy(self) -> bool:
        """Whether step and reset return new arrays (True) or the env's own buffers."""
        return self._copy

    @copy.setter
    def copy(self, value: bool) -> None:
        if not isinstance(value, bool):
            raise _core.ScenarioError(f"copy: must be True or False, got {value!r}")
        self._copy = value
        self._made[1]["copy"] = value  # (a pickled env is made with the setting in force)

    def _buffers(self) -> tuple[np.ndarray, ...]:
        """The env's own step buffers (``copy=False``), made when first needed."""
        if self._out is None:
            k = self.num_envs
            self._out = step_buffers(self._batch)
            self._flags = (np.empty(k), np.empty(k, bool), np.empty(k, bool))
        return self._out

    def _seeds(self, seed: int | Sequence[int] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, np.ndarray) and seed.ndim > 0:
            # One seed per copy, as a list of them (an ndarray has __index__ too: only a
            # 0-d one is one seed); ints, so as to seed as the list's Python ints do.
            if seed.ndim != 1 or seed.dtype.kind not in "iuO":
                raise _core.ScenarioError(
                    f"seed: an array of seeds must be 1-D integers, one per copy "
                    f"({self.num_envs}), got shape {seed.shape} of dtype {seed.dtype}"
                )
            seed = seed.tolist()
        elif (
            hasattr(type(seed), "__index__")
            or not isinstance(seed, Iterable)
            or isinstance(seed, str)
        ):
            first = seed_of(seed)
            return [first + k for k in range(self.num_envs)]
        seeds = [seed_of(s, f"seed[{k}]") for k, s in enumerate(seed)]
        if len(seeds) != self.num_envs:
            raise _core.ScenarioError(
                f"seed: need one seed per copy ({self.num_envs}), got {len(seeds)}"
            )
        return seeds

    def _reset_copies(self, copies: Sequence[int]) -> None:
        """The copies start over, in one call into the core (each from its own rng)."""
        spawns = [spawn(self._cfg, self._rngs[k], self.options) for k in copies]
        pos = None if spawns[0] is None else np.stack(spawns)
        self._batch.reset_copies(list(copies), pos)

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict | None = None):
        check_reset_options(options)
        for k, s in enumerate(self._seeds(seed)):
            if s is not None:
                self._rngs[k] = np.random.default_rng(s)
        self._reset_copies(range(self.num_envs))
        self._ended[:] = False
        self._needs_reset = False
        if self._renderer is not None:
            self._renderer.reset()
        obs, active = self._batch.observe(), self._batch.active()
        if self._copy:
            return swarm_obs(obs, active), {}
        out = self._buffers()[0]
        out[..., :-1] = obs
        out[..., -1] = active
        return out, {}

    def step(self, actions: Any):
        if self._needs_reset:
            raise ResetNeeded("step: call reset() before the first step")
        a = per_uav(actions, self.num_envs, self._n, self.control, self.options.dimension)
        if self._ended.any():
            self._reset_copies(np.flatnonzero(self._ended).tolist())
        before = shield_before(self._batch, self.options)
        out = None if self._copy else self._buffers()
        step = step_batch(self._batch, a, self.options, self._ended, out)
        if out is not None and step is not out:  # (a path that made its own arrays)
            for dst, src in zip(out, step, strict=True):
                dst[...] = src
            step = out
        obs, rew, term, hit, ending, terms = step
        self._ended = ending != 0
        if out is None:
            rewards, terminated, truncated = rew.sum(axis=1), ending == 1, ending == 2
        else:
            r, t, u = self._flags
            rewards = np.sum(rew, axis=1, out=r)
            terminated, truncated = np.equal(ending, 1, out=t), np.equal(ending, 2, out=u)
        info = {"agent_rewards": rew, "collided": hit, "reward_terms": terms_dict(terms)}
        info.update(shield_info(self._batch, before))
        return obs, rewards, terminated, truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One frame (H, W, 3) uint8 per copy (``render_mode="rgb_array"``), as
        Gymnasium's own vector environments return them; with ``"human"``, copy 0 is
        shown and None returned; None, with a warning, without a render mode."""
        if self.render_mode is None:
            logger.warn("render: the environment was made without a render_mode")
            return None
        if self._renderer is None:
            self._renderer = make_renderer(self._cfg, self._meta, self.options, self.render_mode)
        if self.render_mode == "human":
            self._renderer.frame(self._batch, 0)
            return None
        return tuple(self._renderer.frame(self._batch, k).copy() for k in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
