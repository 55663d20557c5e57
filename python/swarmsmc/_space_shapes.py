"""A 3-D scenario's obstacle tables (``[[obstacle]]``, resolved) as the core's shapes:
the 2-D footprints the planner reads, the 3-D shapes the core's dict carries, and the
inverse, a table back to a shape (for a result's obstacles)."""

from __future__ import annotations

import math
from typing import Any

from . import _core
from .scenario import Scenario


def obstacles3(sc: Scenario) -> list[dict[str, Any]]:
    """Each ``[[obstacle]]`` of a 3-D scenario with its index, label, resolved η and ρ0,
    and the ``popup`` and ``moving`` flags the planner reads."""
    d = sc.resolved()
    od = d["obstacle_defaults"]
    out = []
    for i, o in enumerate(d["obstacle"]):
        e = dict(o)
        e["index"] = i
        e["popup"] = o.get("appear_at") is not None
        v = o.get("velocity")
        e["moving"] = v is not None and any(x != 0.0 for x in v)
        pre = "popup_" if e["popup"] else ""
        e["eta"] = o["eta"] if o.get("eta") is not None else od[f"{pre}eta"]
        inf = o.get("influence")
        e["influence"] = inf if inf is not None else od[f"{pre}influence"]
        e["label"] = o.get("name") or f"obstacle[{i}]"
        out.append(e)
    return out


def _shape2(d: dict[str, Any]) -> Any:
    """A 2-D footprint table as the core's shape."""
    k = d["kind"]
    if k in ("circle", "radar"):
        return _core.Circle(d["center"][:2], d["radius"])
    if k == "polygon":
        return _core.Polygon(d["vertices"])
    return _core.Ellipse(d["center"], d["semi_axes"], math.radians(d.get("angle_deg", 0.0)))


def _shape3(o: dict[str, Any], radius_key: str = "radius") -> dict[str, Any]:
    """A 3-D obstacle table as the core's shape dict (a radar is its sphere)."""
    k = o["kind"]
    if k in ("sphere", "radar"):
        return {"kind": "sphere", "center": o["center"], "radius": o[radius_key]}
    if k == "cuboid":
        return {
            "kind": "cuboid",
            "center": o["center"],
            "half_extents": [0.5 * s for s in o["size"]],
            "yaw": math.radians(o.get("angle_deg", 0.0)),
        }
    if k == "cylinder":
        return {
            "kind": "cylinder",
            "axis": o["center"][:2],
            "radius": o["radius"],
            "floor": o["floor"],
            "ceiling": o["ceiling"],
        }
    return {
        "kind": "prism",
        "footprint": _shape2(o["shape"]),
        "floor": o["floor"],
        "ceiling": o["ceiling"],
    }


def _core_obstacle(o: dict[str, Any]) -> dict[str, Any]:
    danger = None
    if o["kind"] == "radar" and o.get("danger_radius") is not None:
        danger = _shape3(o, "danger_radius")
    return {
        "shape": _shape3(o),
        "eta": o["eta"],
        "influence": o["influence"],
        "appear_at": o.get("appear_at"),
        "velocity": o.get("velocity"),
        "reshape": bool(o.get("reshape")) and o.get("appear_at") is not None,
        "danger": danger,
    }


def shape3_of(o: dict[str, Any]) -> Any:
    """The 3-D shape of an obstacle table (the inverse of :func:`obstacle_table`)."""
    k = o["kind"]
    if k in ("sphere", "radar"):
        return _core.Sphere(o["center"], o["radius"])
    if k == "cuboid":
        return _core.Cuboid(o["center"], o["size"], o.get("angle_deg", 0.0))
    if k == "cylinder":
        return _core.Cylinder(o["center"], o["radius"], o["floor"], o["ceiling"])
    return _core.Prism(_shape2(o["shape"]), o["floor"], o["ceiling"])
