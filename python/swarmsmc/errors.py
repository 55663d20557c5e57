"""Exception types of the Python layer (the core's are ``ScenarioError`` and
``SimulationError`` in ``swarmsmc._core``). A module of its own, so that
``sw.PlanningError`` is importable without loading the planner and scipy."""

from __future__ import annotations

from ._core import ScenarioError


class PlanningError(ScenarioError):
    """No reference path can be planned (bad start or goal, walled-in goal, bad input)."""


__all__ = ["PlanningError"]
