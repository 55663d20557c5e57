"""Learning environments over the closed loop (``pip install swarmsmc[envs]``).

- :class:`SwarmParallelEnv`: a PettingZoo ``ParallelEnv``, one agent per UAV.
- :class:`SwarmEnv`: a Gymnasium ``Env``; one policy commands the whole swarm or its SGC.
- :class:`SwarmVectorEnv`: K copies of :class:`SwarmEnv` as a Gymnasium ``VectorEnv``,
  stepped in one call into Rust with the GIL released and threads across copies.

Built from any point-mass scenario: ``SwarmParallelEnv(sc)``, ``SwarmEnv(sc)``. See
docs/envs.md for the observation layout, the actions and the default reward.
"""

try:
    import gymnasium  # noqa: F401
    import pettingzoo  # noqa: F401
except ImportError as e:
    raise ImportError(
        f"swarmsmc.envs needs gymnasium and pettingzoo ({e.name} is missing): "
        "pip install 'swarmsmc[envs]'"
    ) from e

from ._batch import DEFAULT_REWARD  # noqa: E402
from .parallel import SwarmParallelEnv  # noqa: E402
from .single import SwarmEnv  # noqa: E402
from .vector import SwarmVectorEnv  # noqa: E402

__all__ = ["DEFAULT_REWARD", "SwarmEnv", "SwarmParallelEnv", "SwarmVectorEnv"]
