"""Where each obstacle is at each recorded frame, for the viewer.

The viewer reads ``result.obstacle_tracks()`` when the Result has it (run-time changes:
moving, added and removed obstacles). :func:`_static_tracks` builds the same list for
a Result without it: every obstacle at its scenario position, visible from its
``appear_at`` on.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .. import _core


def obstacle_tracks(result) -> list[dict[str, Any]]:
    """One dict per obstacle: ``label``, ``kind``, ``shape`` (a ``Circle``, ``Polygon``
    or ``Ellipse`` at its scenario position), ``danger_radius`` (float or None),
    ``popup`` (bool), ``offset`` ((T, 2) translation from the scenario position at each
    frame) and ``visible`` ((T,) bool)."""
    if hasattr(result, "obstacle_tracks"):
        return result.obstacle_tracks()
    return _static_tracks(result)


def _shape(o: dict[str, Any]):
    if o["kind"] in ("radar", "circle"):
        return _core.Circle(o["center"], o["radius"])
    if o["kind"] == "polygon":
        return _core.Polygon(o["vertices"])
    return _core.Ellipse(o["center"], o["semi_axes"], math.radians(o.get("angle_deg") or 0.0))


def _static_tracks(result) -> list[dict[str, Any]]:
    """Fallback for a Result without ``obstacle_tracks()``: zero offsets, visible from
    ``appear_at`` (always, for a known obstacle). Delete once every Result has it."""
    t = np.asarray(result.t, dtype=float)
    out = []
    for i, o in enumerate(result.meta.get("obstacles", [])):
        at = o.get("appear_at")
        out.append(
            {
                "label": o.get("label") or o.get("name") or f"obstacle[{i}]",
                "kind": o["kind"],
                "shape": _shape(o),
                "danger_radius": o.get("danger_radius"),
                "popup": at is not None,
                "offset": np.zeros((len(t), 2)),
                "visible": np.ones(len(t), bool) if at is None else t >= at,
            }
        )
    return out
