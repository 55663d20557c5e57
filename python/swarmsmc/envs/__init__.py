"""Learning environments over the closed loop (``pip install swarmsmc[envs]``).

- :class:`SwarmParallelEnv`: a PettingZoo ``ParallelEnv``, one agent per UAV.
- :class:`SwarmEnv`: a Gymnasium ``Env``; one policy commands the whole swarm or its SGC.
- :class:`SwarmVectorEnv`: K copies of :class:`SwarmEnv` as a Gymnasium ``VectorEnv``,
  stepped in one call into Rust with the GIL released and threads across copies.

Built from any point-mass scenario: ``SwarmParallelEnv(sc)``, ``SwarmEnv(sc)``. See
docs/envs.md for the observation layout, the actions and the default reward.
"""

from ._batch import DEFAULT_REWARD
from .parallel import SwarmParallelEnv
from .single import SwarmEnv
from .vector import SwarmVectorEnv

__all__ = ["DEFAULT_REWARD", "SwarmEnv", "SwarmParallelEnv", "SwarmVectorEnv"]
