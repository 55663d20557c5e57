"""swarmsmc: decentralized UAV swarm control with potential functions and sliding modes.

Implements "Unmanned aerial vehicle swarm control using potential functions and sliding
mode control": Gazi's swarm potential (eq. 6), SGC guidance (eqs. 8-9), point-mass UAVs
(eq. 10) under sliding-mode control (eqs. 15-24), Khatib obstacle potentials (eq. 33)
and pop-up ovals (eqs. 34-36). The core is Rust (``swarmsmc._core``).
"""

from . import _env
from ._core import (
    MAX_THREADS,
    Circle,
    Cuboid,
    Cylinder,
    Ellipse,
    Polygon,
    Prism,
    ScenarioError,
    SimulationError,
    Sphere,
    SwarmPotential,
    __version__,
    aggregate,
    get_threads,
    obstacle_potential,
    round_path,
    set_threads,
)
from .errors import PlanningError, SimulatorBusy, WriteError
from .result import Event, MinDistances, Result
from .scenario import Scenario
from .simulate import plan_path
from .simulator import Simulator, simulate
from .sweep import SweepAborted, SweepInterrupted, SweepTable, sweep

_env.check()

__all__ = [
    "Circle",
    "Cuboid",
    "Cylinder",
    "Ellipse",
    "Event",
    "MAX_THREADS",
    "MinDistances",
    "PlanningError",
    "Polygon",
    "Prism",
    "Result",
    "Scenario",
    "ScenarioError",
    "SimulationError",
    "Simulator",
    "SimulatorBusy",
    "Sphere",
    "SwarmPotential",
    "SweepAborted",
    "SweepInterrupted",
    "SweepTable",
    "WriteError",
    "__version__",
    "aggregate",
    "get_threads",
    "obstacle_potential",
    "plan_path",
    "round_path",
    "set_threads",
    "simulate",
    "sweep",
]
