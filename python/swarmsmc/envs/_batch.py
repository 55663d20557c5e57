"""What the three environments share: the scenario turned into a core `Batch`, the
options checked, the action mapped onto inertial accelerations, and the seeded spawn.

Not public: use :class:`~swarmsmc.envs.SwarmParallelEnv`, :class:`~swarmsmc.envs.SwarmEnv`
or :class:`~swarmsmc.envs.SwarmVectorEnv`.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import _core
from ..derived import min_spacing
from ..scenario import Scenario
from ..simulate import build
from ._options import (
    _SLOT_SIZE,
    ACTIONS,
    MAX_OBSTACLE_SLOTS,
    Options,
    _at_most,
    _count,
    _err,
    _jitter,
    _length,
    _neighbours,
    _positive,
    _threads,
    accel_scale_of,
    decision_steps,
    real_actions,
)
from ._reward import (
    REWARD_TERMS,
    RewardFn,
    call_reward_fn,
    check_reward_fn,
    state,
    weights,
)


def check_reset_options(options: Any, tolerated: tuple[str, ...] = ()) -> None:
    """The environments take no reset options: any key is refused, by name (one that is
    ignored would look as if it had acted). `tolerated`: keys a conformance test sends
    as a probe (PettingZoo's ``parallel_api_test`` resets with ``{"options": 1}``)."""
    if options is None:
        return
    if not isinstance(options, Mapping):
        raise _err("options", f"must be a mapping or None, got {type(options).__name__}")
    for k in options:
        if k in tolerated:
            continue
        raise _err(
            "options",
            f"unknown reset option {k!r} (these environments take none; "
            "set spawn_jitter and the rest when the environment is made)",
        )


def per_agent_action(agent: str, act: Any, dim: int = 2) -> np.ndarray:
    """One agent's action as `dim` float64 numbers: exactly the action space's shape
    (dim,), never a scalar broadcast to every component."""
    a = real_actions(act, f"actions[{agent!r}]")
    if a.shape != (dim,):
        raise _err(f"actions[{agent!r}]", f"must have shape ({dim},), got {a.shape}")
    if np.isnan(a).any():  # (named here: the batch would name a flat index)
        raise _err(f"actions[{agent!r}]", f"must not be NaN, got {a.tolist()}")
    return a


class Remade:
    """Pickling an environment pickles how it was made (its arguments; a ``reward_fn``
    must pickle too), and unpickling makes it again: the copy starts unreset (step
    raises ResetNeeded until ``reset``). The core batch holds no picklable state, and
    what copies environments (SuperSuit's vector constructors, process pools) copies
    fresh ones."""

    _made: tuple[tuple[Any, ...], dict[str, Any]]

    def _remember(self, *args: Any, **kwargs: Any) -> None:
        self._made = (args, kwargs)

    def __reduce__(self) -> tuple[Any, ...]:
        args, kwargs = self._made
        return (_remake, (type(self), args, kwargs))


def _remake(cls: type, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Any:
    return cls(*args, **kwargs)


class OneCopy:
    """State of an environment over copy 0 of its ``_batch`` (the single-copy envs)."""

    _batch: Any

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self._batch.times()[0]

    @property
    def positions(self) -> np.ndarray:
        """Every UAV's position (N, 2), (N, 3) in 3-D, ft (failed ones frozen)."""
        return self._batch.positions()[0]

    def render(self) -> np.ndarray | None:
        """The frame (H, W, 3) uint8 now (``render_mode="rgb_array"``; with ``"human"``
        it is shown, and None returned); None, with a warning, without a render mode."""
        if self.render_mode is None:
            from gymnasium import logger

            logger.warn("render: the environment was made without a render_mode")
            return None
        if self._renderer is None:
            from .render import make_renderer

            self._renderer = make_renderer(self._cfg, self._meta, self.options, self.render_mode)
        frame = self._renderer.frame(self._batch, 0)
        return frame if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def _config(sc: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    if sc["swarm.model"] == "kinematic":
        raise _core.ScenarioError(
            f"{sc.source}: swarm.model: an environment needs point-mass or double-integrator "
            "UAVs (a kinematic agent has no acceleration to command), got 'kinematic'"
        )
    cfg, meta = build(sc)
    if meta["events"]:
        kinds = sorted({e["kind"] for e in meta["events"]})
        raise _core.ScenarioError(
            f"{sc.source}: event: an environment does not run {' or '.join(kinds)} events "
            "(they go through the Python Simulator: a relocation replans, and controller, "
            "sensing, communication and safety changes merge with the settings in force); "
            "set those in the scenario's own tables, or step a swarmsmc.Simulator"
        )
    # Two frames suffice (the environment reads the state, not the record): memory stays
    # flat over K copies of a long episode.
    steps = max(1, round(cfg["duration"] / cfg["dt"]))
    cfg["record_every"] = steps
    return cfg, meta


def make_batch(
    scenario: Scenario | str,
    copies: int,
    *,
    decision_dt: float = 0.1,
    neighbours: int | None = None,
    obstacles: int = 2,
    action: str = "accel",
    accel_scale: float | None = None,
    reward: Mapping[str, float] | None = None,
    spawn_jitter: float = 0.0,
    pos_scale: float = 1000.0,
    vel_scale: float | None = None,
    spacing: float | None = None,
    clearance: float | None = None,
    reward_fn: RewardFn | None = None,
    threads: int | None = None,
    **unknown: Any,
) -> tuple[Any, dict[str, Any], dict[str, Any], Options]:
    """The core batch of `copies` episodes of `scenario`, its configuration, what
    :func:`swarmsmc.simulate.build` says besides (the path, the obstacles), and the
    options.

    `neighbours`: slots for the nearest other UAVs, at most N − 1 (default
    ``min(3, N − 1)``). `spacing` (cohesion) defaults to the swarm's δ (the smallest
    δ_ij of a formation), `clearance` to that spacing. A 3-D scenario gets a
    :class:`~swarmsmc.envs._batch3.Batch3` (K ``Simulator3`` copies stepped in Python).
    """
    if unknown:  # (else Python's "make_batch() got an unexpected keyword argument")
        known = [n for n, p in inspect.signature(make_batch).parameters.items()
                 if p.kind is p.KEYWORD_ONLY]  # fmt: skip
        raise _err(next(iter(unknown)), f"not an environment option (options: {', '.join(known)})")
    sc = scenario if isinstance(scenario, Scenario) else Scenario.resolve(scenario)
    try:
        # Checked here for both dimensions, the same way (a 3-D batch has no threads to
        # give them, and would take 0 copies until its first reset).
        copies = _count(copies, "copies", least=1)
        if threads is not None:
            threads = _threads(threads)
    except _core.ScenarioError as e:
        raise _core.ScenarioError(f"{sc.source}: {e}") from None
    kw = dict(decision_dt=decision_dt, neighbours=neighbours, obstacles=obstacles,
              action=action, accel_scale=accel_scale, reward=reward,
              spawn_jitter=spawn_jitter, pos_scale=pos_scale, vel_scale=vel_scale,
              spacing=spacing, clearance=clearance, reward_fn=reward_fn)  # fmt: skip
    if sc.dimension == 3:
        from ._batch3 import make_batch3

        return make_batch3(sc, copies, threads=threads, **kw)
    cfg, meta = _config(sc)
    opts = _options(sc, cfg, **kw)
    try:
        batch = _core.Batch(
            cfg,
            copies,
            opts.repeat,
            opts.neighbours,
            opts.obstacles,
            opts.pos_scale,
            opts.vel_scale,
            [opts.reward[t] for t in REWARD_TERMS],
            opts.spacing,
            opts.clearance,
            opts.accel_scale,
            threads=threads,
        )
    except _core.ScenarioError as e:
        raise _core.ScenarioError(f"{sc.source}: {e}") from None
    return batch, cfg, meta, opts


def _options(
    sc: Scenario,
    cfg: dict[str, Any],
    *,
    decision_dt: float,
    neighbours: int | None,
    obstacles: int,
    action: str,
    accel_scale: float | None,
    reward: Mapping[str, float] | None,
    spawn_jitter: float,
    pos_scale: float,
    vel_scale: float | None,
    spacing: float | None,
    clearance: float | None,
    reward_fn: RewardFn | None,
) -> Options:
    """:func:`make_batch`'s options checked, in order, and their defaults filled in
    from the scenario and its core configuration."""
    delta = min_spacing({k: sc[f"swarm.{k}"] for k in ("formation", "c1", "c2", "c3", "spacing")})
    delta = delta if math.isfinite(delta) and delta > 0 else 100.0
    spacing = delta if spacing is None else _length(spacing, "spacing")
    others = max(len(cfg["positions"]) - 1, 0)
    if action not in ACTIONS:
        raise _err("action", f"must be one of {', '.join(map(repr, ACTIONS))}, got {action!r}")
    dt = float(cfg["dt"])
    repeat = decision_steps(decision_dt, dt, float(cfg["duration"]))
    u_max = (float(cfg["u1_max"]), float(cfg["u2_max"]))
    return Options(
        decision_dt=repeat * dt,
        repeat=repeat,
        neighbours=_neighbours(neighbours, others),
        obstacles=_at_most(
            _count(obstacles, "obstacles"), MAX_OBSTACLE_SLOTS, "obstacles", _SLOT_SIZE
        ),
        action=action,
        accel_scale=accel_scale_of(accel_scale, max(u_max)),
        u_max=u_max,
        reward=weights(reward),
        spawn_jitter=_jitter(spawn_jitter),
        pos_scale=_positive(pos_scale, "pos_scale"),
        vel_scale=float(cfg["v_max"]) if vel_scale is None else _positive(vel_scale, "vel_scale"),
        holonomic=cfg["model"] == "double-integrator",
        spacing=spacing,
        clearance=spacing if clearance is None else _length(clearance, "clearance"),
        reward_fn=check_reward_fn(reward_fn),
        shielded=cfg["safety"].get("filter") == "cbf",
    )


def to_accel(a: np.ndarray, headings: np.ndarray, opts: Options) -> np.ndarray:
    """Actions in [-1, 1] (clipped) as inertial accelerations, ft/s² (float64, C order).

    ``accel``: ``a · accel_scale``. ``raw``: ``u = a · (u1_max, u2_max)`` mapped through
    ``T(ψ)`` (eq. 10: ``u1`` along the velocity, ``u2`` across it), the inertial
    acceleration that control would give; the UAV's SMC then tracks it. For a double
    integrator ``raw`` is already inertial, the box onto the disc:
    ``u = a · a_max / max(1, ‖a‖)``.
    """
    a = np.clip(np.asarray(a, dtype=np.float64), -1.0, 1.0)
    if opts.action == "accel":
        return np.ascontiguousarray(a * opts.accel_scale)
    if opts.holonomic:
        # The box [-1, 1]² onto the disc ‖u‖ ≤ a_max: its corners would ask for √2·a_max.
        scale = opts.u_max[0] / np.maximum(1.0, np.hypot(a[..., 0], a[..., 1]))
        return np.ascontiguousarray(a * scale[..., None])
    u1 = a[..., 0] * opts.u_max[0]
    u2 = a[..., 1] * opts.u_max[1]
    c, s = np.cos(headings), np.sin(headings)
    return np.ascontiguousarray(np.stack([u1 * c - u2 * s, u1 * s + u2 * c], axis=-1))


def spawn(cfg: dict[str, Any], rng: np.random.Generator, opts: Options) -> np.ndarray | None:
    """Initial positions jittered uniformly by ±`spawn_jitter` ft (None: as the scenario
    has them)."""
    if opts.spawn_jitter == 0.0:
        return None
    x0 = np.asarray(cfg["positions"], dtype=float)
    return x0 + rng.uniform(-opts.spawn_jitter, opts.spawn_jitter, x0.shape)


def swarm_obs(obs: np.ndarray, active: np.ndarray) -> np.ndarray:
    """(K, N, D) observations and (K, N) active flags as (K, N, D + 1)."""
    return np.concatenate([obs, active[..., None].astype(np.float32)], axis=-1)


def step_buffers(batch: Any) -> tuple[np.ndarray, ...]:
    """Unwritten arrays for one step of `batch` (:meth:`_core.Batch.step_into`): obs
    with the in-swarm flag (K, N, D + 1), reward, terminated, collided, ending, terms."""
    k, n, d = batch.copies, batch.n_agents, batch.obs_dim
    return (
        np.empty((k, n, d + 1), np.float32),
        np.empty((k, n)),
        np.empty((k, n), bool),
        np.empty((k, n), bool),
        np.empty(k, np.int8),
        np.empty((k, n, len(REWARD_TERMS))),
    )


def step_batch(
    batch: Any,
    a: np.ndarray,
    opts: Options,
    skip: np.ndarray | None = None,
    out: tuple[np.ndarray, ...] | None = None,
):
    """Every copy's actions (K, N, 2) in [-1, 1] (clipped) held for one decision.

    Returns (obs (K, N, D + 1): each observation and the in-swarm flag, rewards (K, N),
    terminated (K, N), collided (K, N), ending (K,), terms (K, N, T)); the rewards are
    the weighted terms, or ``opts.reward_fn`` of the state, 0 for UAVs that were not in
    the swarm and for the copies in `skip`. With "accel" actions and no reward_fn the
    core maps the actions and writes into `out` (:func:`step_buffers`; new ones if
    None), and that tuple is returned.
    """
    flags = None if skip is None or not skip.any() else skip.tolist()
    if opts.action == "accel" and opts.reward_fn is None:
        out = step_buffers(batch) if out is None else out
        batch.step_into(a, out, skip=flags, scale=opts.accel_scale)
        return out
    if opts.dimension == 3:
        accel = batch.to_accel(a, opts)  # clips
    else:
        accel = to_accel(a, batch.headings(), opts)  # clips
    fn = opts.reward_fn
    was = batch.active() if fn is not None else None
    obs, rew, term, hit, ending, terms = batch.step(accel, skip=flags)
    obs = swarm_obs(obs, batch.active())
    if fn is None:
        return obs, rew, term, hit, ending, terms
    a = np.clip(np.asarray(a, dtype=np.float64), -1.0, 1.0)
    step = (obs[..., :-1], rew, term, hit, ending, terms)
    s = state(batch, action=a, accel=accel, was_active=was, step=step, options=opts)
    rew = call_reward_fn(fn, s, was.shape)
    keep = was if skip is None else was & ~skip[:, None]
    return obs, np.where(keep, rew, 0.0), term, hit, ending, terms


def shield_before(batch: Any, opts: Options) -> np.ndarray | None:
    """The filter's per-UAV counts before a decision (None when not shielded)."""
    return batch.shield_counts() if opts.shielded else None


def shield_info(batch: Any, before: np.ndarray | None) -> dict[str, np.ndarray]:
    """In how many core steps of the decision the safety filter changed each agent's
    command (``shield_changed``, (K, N)) and, of those, found no safe one
    (``shield_infeasible``); empty when not shielded (docs/safety.md)."""
    if before is None:
        return {}
    d = (batch.shield_counts() - before).astype(np.int64)
    return {"shield_changed": d[..., 0], "shield_infeasible": d[..., 1]}
