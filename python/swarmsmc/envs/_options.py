"""The environments' options and their checks, shared by the 2-D batch (Rust) and the
3-D one (Python): each refused by name when the environment is made."""

from __future__ import annotations

import math
import operator
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _core
from ._reward import RewardFn

ACTIONS = ("accel", "raw")
#: Neighbour slots when not given (fewer in a swarm of at most 3).
DEFAULT_NEIGHBOURS = 3


def _err(what: str, msg: str) -> _core.ScenarioError:
    return _core.ScenarioError(f"{what}: {msg}")


def _positive(v: Any, what: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise _err(what, f"must be a number, got {v!r}") from None
    if isinstance(v, bool | np.bool_) or not (math.isfinite(x) and x > 0):
        raise _err(what, f"must be finite and > 0, got {v!r}")
    return x


def _count(v: Any, what: str, least: int = 0) -> int:
    """An integer ≥ `least`; not a bool (``copies=True`` is not a count)."""
    try:
        if isinstance(v, bool | np.bool_):
            raise TypeError
        k = operator.index(v)
    except TypeError:
        raise _err(what, f"must be an integer, got {v!r}") from None
    if k < least:
        raise _err(what, f"must be ≥ {least}, got {k}")
    return k


def _threads(v: Any) -> int:
    """A thread count: an integer from 1 to `_core.MAX_THREADS`."""
    return _core.check_threads(v, 1)


#: Obstacle slots per observation: more only pads every observation with zeros.
MAX_OBSTACLE_SLOTS = 10_000
_SLOT_SIZE = " (each slot is 3 floats in every observation)"


def _at_most(k: int, limit: int, what: str, why: str) -> int:
    if k > limit:
        raise _err(what, f"must be ≤ {limit}{why}, got {k}")
    return k


def _neighbours(v: Any, others: int) -> int:
    """At most the `others` UAVs there are: a slot beyond them would always be empty,
    and a huge count only inflates every observation."""
    if v is None:
        return min(DEFAULT_NEIGHBOURS, others)
    k = _count(v, "neighbours")
    if k > others:
        raise _err(
            "neighbours",
            f"must be ≤ {others} (the other UAVs of a swarm of {others + 1}), got {k}",
        )
    return k


@dataclass(frozen=True)
class Options:
    """The environment options, checked (see :func:`make_batch`)."""

    decision_dt: float
    repeat: int
    neighbours: int
    obstacles: int
    action: str
    accel_scale: float
    #: (u1_max, u2_max), and u3_max in 3-D.
    u_max: tuple[float, ...]
    #: Read-only (`_reward.Weights`): the weights are fixed when the environment is made.
    reward: Mapping[str, float]
    spawn_jitter: float
    pos_scale: float
    vel_scale: float
    #: A double integrator: (u1, u2) are inertial, not along/across the velocity.
    holonomic: bool = False
    #: Cohesion's spacing and clearance's distance, ft.
    spacing: float = 100.0
    clearance: float = 100.0
    #: The user's reward over the state (None: the weighted terms).
    reward_fn: RewardFn | None = None
    #: The scenario's safety filter is on: every agent's action is shielded, and the
    #: infos say in how many core steps of the decision it changed the command.
    shielded: bool = False
    #: The scenario's world.dimension: actions and the vectors observed have this many
    #: components.
    dimension: int = 2


def seed_of(v: Any, what: str = "seed") -> int | None:
    """A reset's seed: None, or an integer ≥ 0 of any integer type (numpy's included),
    as a Python int; not a bool (``seed=True`` is not seed 1) and not a float."""
    return None if v is None else _count(v, what)


def _jitter(v: Any) -> float:
    """``spawn_jitter``: 0 (none) or a finite length > 0, ft (a bool goes to
    :func:`_positive`, which refuses it)."""
    return 0.0 if v == 0 and not isinstance(v, bool | np.bool_) else _positive(v, "spawn_jitter")


def real_actions(action: Any, what: str = "action") -> np.ndarray:
    """Actions as float64: real numbers only (a bool array is not a set of
    accelerations, and a complex one would lose its imaginary part in silence)."""
    try:
        raw = np.asarray(action)
        kind = raw.dtype.kind
        a = None if kind in "bc" else np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError):
        raise _err(what, f"must be an array of numbers, got {action!r}"[:300]) from None
    if a is None:
        raise _err(what, f"must be real numbers, got an array of dtype {raw.dtype}")
    return a


#: The shortest `spacing` or `clearance`, ft: a term divides by it, and below this a
#: reward over a world of ±1e12 ft could overflow to -inf.
MIN_LENGTH = 1e-3


def _length(v: Any, what: str) -> float:
    """A reward term's length scale, ft: finite and ≥ :data:`MIN_LENGTH`."""
    x = _positive(v, what)
    if x < MIN_LENGTH:
        raise _err(what, f"must be ≥ {MIN_LENGTH} ft (a term divides by it), got {v!r}")
    return x


def decision_steps(v: Any, dt: float, duration: float) -> int:
    """``decision_dt`` as whole core steps of `dt` (at least one): finite, > 0 and no
    longer than the episode, `duration` (what rounds to more core steps than the
    episode has is refused: a decision cannot outlast the episode, and the time it
    would report, ``options.decision_dt``, would be one the episode never ran)."""
    ddt = _positive(v, "decision_dt")
    steps = max(1, round(duration / dt))
    if not ddt / dt < steps + 0.5:  # (compared unrounded: round(inf) would overflow)
        raise _err(
            "decision_dt",
            f"must be ≤ the scenario's duration, sim.duration = {duration:g} s (a decision "
            f"cannot outlast the episode), got {v!r}",
        )
    return max(1, round(ddt / dt))


#: The range of `accel_scale`, ft/s², well inside where the effort term (‖a‖ over the
#: scale, squared) would stop being finite or exact: the norm of an ``"accel"`` action
#: overflows to inf beyond about 1e150 (in 3-D; and underflows to 0 below about 1e-150),
#: and a ``"raw"`` action's ‖u‖ over a scale below about 1e-140 overflows.
MIN_ACCEL_SCALE, MAX_ACCEL_SCALE = 1e-3, 1e12


def accel_scale_of(v: Any, default: float) -> float:
    """``accel_scale``, ft/s²: `default` if None, else finite and within
    [:data:`MIN_ACCEL_SCALE`, :data:`MAX_ACCEL_SCALE`] (so that the effort term and the
    reward stay finite, the same in 2-D and 3-D)."""
    if v is None:
        return default
    x = _positive(v, "accel_scale")
    if not MIN_ACCEL_SCALE <= x <= MAX_ACCEL_SCALE:
        raise _err(
            "accel_scale",
            f"must be within [{MIN_ACCEL_SCALE:g}, {MAX_ACCEL_SCALE:g}] ft/s² (beyond it the "
            f"effort term can overflow to infinity), got {v!r}",
        )
    return x
