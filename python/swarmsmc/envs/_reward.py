"""The reward: its documented terms and weights, and a user's ``reward_fn`` over the
vectorized state (docs/envs.md, "Reward").

The core (``_core.Batch``) computes every term of every UAV of every copy in the same
call that steps them; the built-in reward is their weighted sum, formed there too. A
``reward_fn`` replaces that sum: it is called once per step with the state of all K
copies as numpy arrays and returns the (K, N) rewards.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .. import _core

#: The reward's terms, in the order of the core's rows (``info["reward_terms"]``).
REWARD_TERMS: tuple[str, ...] = tuple(_core.Batch.reward_terms())

#: The default weights (docs/envs.md): the mission is to fly the path *with the
#: reference* (the SGC's tracking error costs more than flying ahead earns), as a
#: swarm (cohesion, separation), clear of obstacles and danger areas, without wasted
#: control, to the goal, losing no UAV.
DEFAULT_REWARD: dict[str, float] = {
    "progress": 0.01,
    "tracking": 0.002,
    "cohesion": 0.1,
    "separation": 1.0,
    "clearance": 1.0,
    "effort": 0.01,
    "danger": 1.0,
    "arrival": 100.0,
    "collision": 100.0,
    "failure": 100.0,
}
assert set(DEFAULT_REWARD) == set(REWARD_TERMS), (DEFAULT_REWARD, REWARD_TERMS)

RewardFn = Callable[[dict[str, Any]], Any]

#: The largest weight of a term: with the lengths bounded below (envs._options), a
#: weighted term stays finite.
MAX_WEIGHT = 1e12


class Weights(dict):
    """The weights an environment was made with (``env.options.reward``): read-only, as
    the frozen options holding them. The weights are fixed when the environment is made
    (the 2-D core keeps its own copy), so a change here would act in 3-D only, or not at
    all: every mutation raises TypeError. Still a dict for reading (``repr``, ``json``,
    ``dict(w)`` and ``w | {...}`` give what a dict does; the last two are mutable plain
    dicts), and it copies and pickles as one."""

    __slots__ = ()

    def __init__(self, *args: Any, **kwargs: Any):
        if self:  # (dict.__init__ on a made one would update it)
            self._refuse()
        super().__init__(*args, **kwargs)

    def _refuse(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError(
            "reward weights are read-only (fixed when the environment is made): make a new "
            "environment with reward={...}"
        )

    __setitem__ = __delitem__ = __ior__ = _refuse
    clear = pop = popitem = setdefault = update = _refuse

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (dict(self),))


def weights(reward: Mapping[str, float] | None) -> Weights:
    """The defaults with `reward`'s weights in their place, read-only; an unknown term or
    a weight that is not a finite number (a bool, Python's or numpy's, is not one) is
    refused, by name."""
    if reward is not None and not isinstance(reward, Mapping):
        raise _core.ScenarioError(
            f"reward: must be a mapping of term to weight, got {type(reward).__name__}"
        )
    out = dict(DEFAULT_REWARD)
    for k, v in (reward or {}).items():
        if k not in out:
            raise _core.ScenarioError(
                f"reward: unknown term {k!r} (terms: {', '.join(REWARD_TERMS)})"
            )
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise _core.ScenarioError(f"reward.{k}: must be a number, got {v!r}") from None
        if isinstance(v, bool | np.bool_):  # (numpy's named as Python's: one message)
            raise _core.ScenarioError(f"reward.{k}: must be a finite number, got {bool(v)!r}")
        if not math.isfinite(x):
            raise _core.ScenarioError(f"reward.{k}: must be a finite number, got {v!r}")
        if abs(x) > MAX_WEIGHT:
            raise _core.ScenarioError(
                f"reward.{k}: must be within ±{MAX_WEIGHT:g} (a larger weight can make the "
                f"reward overflow to infinity), got {v!r}"
            )
        out[k] = x
    return Weights(out)


def check_reward_fn(fn: Any) -> RewardFn | None:
    if fn is not None and not callable(fn):
        raise _core.ScenarioError(
            f"reward_fn: must be a callable taking the state dict, got {type(fn).__name__}"
        )
    return fn


def terms_dict(terms: np.ndarray) -> dict[str, np.ndarray]:
    """(..., T) unweighted terms as {term: (...)} (views)."""
    return {name: terms[..., j] for j, name in enumerate(REWARD_TERMS)}


def state(
    batch: Any,
    *,
    action: np.ndarray,
    accel: np.ndarray,
    was_active: np.ndarray,
    step: tuple[np.ndarray, ...],
    options: Any,
) -> dict[str, Any]:
    """The documented state a ``reward_fn`` is given (all copies, after the step)."""
    _, _, terminated, collided, ending, terms = step
    s = dict(batch.state())
    s.update(
        time=np.asarray(batch.times()),
        dt=options.decision_dt,
        positions=batch.positions(),
        active=batch.active(),
        was_active=was_active,
        action=action,
        accel=accel,
        terminated=terminated,
        collided=collided,
        ending=ending,
        terms=terms_dict(terms),
        weights=dict(options.reward),
        options=options,
    )
    return s


def call_reward_fn(fn: RewardFn, s: dict[str, Any], shape: tuple[int, int]) -> np.ndarray:
    """`fn(s)` as float64 (K, N), or an error naming reward_fn."""
    out = fn(s)
    try:
        r = np.asarray(out, dtype=np.float64)
    except (TypeError, ValueError):
        raise _core.ScenarioError(
            f"reward_fn: must return an array of shape {shape} (copies, UAVs), got "
            f"{type(out).__name__}"
        ) from None
    if r.shape != shape:
        raise _core.ScenarioError(
            f"reward_fn: must return an array of shape {shape} (copies, UAVs), got shape {r.shape}"
        )
    bad = np.argwhere(~np.isfinite(r))
    if len(bad):
        k, i = bad[0]
        raise _core.ScenarioError(
            f"reward_fn: returned {r[k, i]} for copy {k}, UAV {i} "
            f"({len(bad)} non-finite values); rewards must be finite"
        )
    return r
