"""Keys a scenario gives that change nothing in its run, said once when the run is built
(a silent default leaves one guessing; the keys are accepted, as a file shared between
models should load): the kinematic swarm's vehicle, controller, uncertainty and planner,
and keys whose companion is missing."""

from __future__ import annotations

import logging
from typing import Any

#: The tables the kinematic swarm of eq. (9) does not read (its agents have no
#: vehicle limits, sliding surface or disturbance, and fly no planned path).
KINEMATIC_INERT_TABLES = ("vehicle", "controller", "uncertainty", "planner")


def inert_keys(raw: dict[str, Any], d: dict[str, Any]) -> list[str]:
    """The dotted keys given in `raw` (the scenario as written) that the run of `d` (the
    same, resolved) never reads."""
    out: list[str] = []
    sw, m = d["swarm"], d["mission"]
    given_sw = raw.get("swarm") or {}
    given_m = raw.get("mission") or {}
    if sw["model"] == "kinematic":
        for t in KINEMATIC_INERT_TABLES:
            out += [f"{t}.{k}" for k in _leaves(raw.get(t) or {})]
        out += [f"swarm.{k}" for k in ("speed", "heading_deg") if k in given_sw]
        if m is not None and m.get("v_cmd") is not None:
            out += [f"mission.{k}" for k in ("speed", "tracking_gain") if k in given_m]
    if "slot_gain" in given_sw and sw.get("formation_slots") is None:
        out.append("swarm.slot_gain")
    if "loiter_radius" in given_m and m is not None and m["arrival"] != "loiter":
        out.append("mission.loiter_radius")
    for i, o in enumerate(raw.get("obstacle") or []):
        if o.get("reshape") and o.get("appear_at") is None:
            out.append(f"obstacle[{i}].reshape")
    return out


def _leaves(t: dict[str, Any], prefix: str = "") -> list[str]:
    keys: list[str] = []
    for k, v in t.items():
        keys += _leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else [f"{prefix}{k}"]
    return keys


def warn_inert_keys(sc: Any, d: dict[str, Any]) -> None:
    """One warning naming the keys of :func:`inert_keys`, if any."""
    keys = inert_keys(sc.to_dict(), d)
    if keys:
        why = (
            " (the kinematic swarm of eq. 9 has no vehicle, controller, disturbance or "
            "planned path)"
            if d["swarm"]["model"] == "kinematic"
            else ""
        )
        logging.getLogger("swarmsmc").warning(
            "%s: %s %s nothing in this run%s",
            sc.source,
            ", ".join(keys),
            "change" if len(keys) > 1 else "changes",
            why,
        )
