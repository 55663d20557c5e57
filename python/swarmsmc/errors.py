"""Exception types of the Python layer (the core's are ``ScenarioError`` and
``SimulationError`` in ``swarmsmc._core``). A module of its own, so that
``sw.PlanningError`` is importable without loading the planner and scipy."""

from __future__ import annotations

from ._core import ScenarioError


class PlanningError(ScenarioError):
    """No reference path can be planned (bad start or goal, walled-in goal, bad input)."""


class WriteError(OSError):
    """An output file could not be written (a full disk, a file size limit, no
    permission, a FIFO or a device in its place). The message names the file and says
    that what was there before is unchanged: every file is written to a temporary file
    beside it and renamed over it only when complete (``swarmsmc._io``). ``swarmsmc``
    prints it on one line and exits with status 1."""

    def __str__(self) -> str:
        return str(self.strerror if self.strerror is not None else super().__str__())


class SimulatorBusy(RuntimeError):
    """A :class:`~swarmsmc.Simulator` was used from one thread while another thread was
    stepping it (its loop runs with the GIL released). Wait for that call to return, or
    give each thread its own Simulator."""


__all__ = ["PlanningError", "SimulatorBusy", "WriteError"]
