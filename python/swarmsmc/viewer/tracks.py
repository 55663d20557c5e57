"""Where each obstacle is at each recorded frame, for the viewer: moving, added and
removed obstacles included (:meth:`swarmsmc.Result.obstacle_tracks`)."""

from __future__ import annotations

from typing import Any


def obstacle_tracks(result) -> list[dict[str, Any]]:
    """One dict per obstacle: ``label``, ``kind``, ``shape`` (a ``Circle``, ``Polygon``
    or ``Ellipse`` at its own position), ``danger_radius`` (float or None), ``popup``
    (bool), ``offset`` ((T, 2) translation at each frame) and ``visible`` ((T,) bool)."""
    return result.obstacle_tracks()
