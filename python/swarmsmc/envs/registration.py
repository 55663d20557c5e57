"""Gymnasium registration and PettingZoo's module-level constructors.

Importing :mod:`swarmsmc.envs` registers ``"swarmsmc/Swarm-v0"`` (nothing heavier than
Gymnasium and PettingZoo is imported), so that::

    import swarmsmc.envs  # noqa: F401
    env = gymnasium.make("swarmsmc/Swarm-v0", scenario="tracking")
    envs = gymnasium.make_vec("swarmsmc/Swarm-v0", num_envs=8, scenario="tracking")

``gymnasium.make("swarmsmc.envs:swarmsmc/Swarm-v0", ...)`` imports it on the way.
``make`` builds :class:`~swarmsmc.envs.SwarmEnv`; ``make_vec`` builds
:class:`~swarmsmc.envs.SwarmVectorEnv` (one Rust batch) by default, or Gymnasium's own
``SyncVectorEnv``/``AsyncVectorEnv`` of ``SwarmEnv`` with ``vectorization_mode="sync"``
or ``"async"``. Every keyword is the environment's own (``scenario``, ``control``,
``render_mode``, ``reward``, ``reward_fn``, ...).
"""

from __future__ import annotations

from typing import Any

import gymnasium

from ..scenario import Scenario

ENV_ID = "swarmsmc/Swarm-v0"


def register_envs() -> None:
    """Registers :data:`ENV_ID` with Gymnasium (once)."""
    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(
        id=ENV_ID,
        entry_point="swarmsmc.envs.single:SwarmEnv",
        vector_entry_point="swarmsmc.envs.vector:SwarmVectorEnv",
        kwargs={"scenario": "tracking"},
    )


def parallel_env(scenario: Scenario | str = "tracking", **options: Any):
    """PettingZoo's ``parallel_env()``: a :class:`~swarmsmc.envs.SwarmParallelEnv`."""
    from .parallel import SwarmParallelEnv

    return SwarmParallelEnv(scenario, **options)


def env(scenario: Scenario | str = "tracking", **options: Any):
    """PettingZoo's ``env()``: the same environment as an AEC env (agents act in turn;
    the swarm steps once every agent has acted), through PettingZoo's own
    ``parallel_to_aec`` conversion."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(scenario, **options))
