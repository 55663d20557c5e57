"""Learning environments over the closed loop (``pip install swarmsmc[envs]``).

- :class:`SwarmParallelEnv`: a PettingZoo ``ParallelEnv``, one agent per UAV
  (:func:`parallel_env`; :func:`env` is its AEC form).
- :class:`SwarmEnv`: a Gymnasium ``Env``; one policy commands the whole swarm or its SGC
  (``gymnasium.make("swarmsmc/Swarm-v0", scenario=...)``).
- :class:`SwarmVectorEnv`: K copies of :class:`SwarmEnv` as a Gymnasium ``VectorEnv``,
  stepped in one call into Rust with the GIL released and threads across copies
  (``gymnasium.make_vec("swarmsmc/Swarm-v0", num_envs=K, scenario=...)``).

Built from any point-mass scenario: ``SwarmParallelEnv(sc)``, ``SwarmEnv(sc)``. Importing
this module registers ``"swarmsmc/Swarm-v0"``. See docs/envs.md for the observation
layout, the actions, the reward terms and ``reward_fn``, and rendering.
"""

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as e:
    raise ImportError(
        f"swarmsmc.envs needs gymnasium and pettingzoo ({e.name} is missing): "
        "pip install 'swarmsmc[envs]'"
    ) from e

from ._reward import DEFAULT_REWARD, REWARD_TERMS  # noqa: E402
from .parallel import SwarmParallelEnv  # noqa: E402
from .registration import ENV_ID, env, parallel_env, register_envs  # noqa: E402
from .single import SwarmEnv  # noqa: E402
from .vector import SwarmVectorEnv  # noqa: E402

register_envs()

__all__ = [
    "DEFAULT_REWARD",
    "ENV_ID",
    "REWARD_TERMS",
    "SwarmEnv",
    "SwarmParallelEnv",
    "SwarmVectorEnv",
    "env",
    "parallel_env",
    "register_envs",
]
