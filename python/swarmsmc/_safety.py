"""The summary's sentence on the safety filter (docs/safety.md): what it kept, how
often it changed a command, and each run of steps in which the limits allowed no safe
command: who, when, and by how much."""

from __future__ import annotations

import logging
import math
from typing import Any

#: Runs of infeasible steps the summary names one by one; the rest are counted.
LISTED = 4


def warn_idle_safety(sc: Any, d: dict[str, Any]) -> None:
    """[safety] keys given where no filter will ever run (no ``filter = "cbf"``, in the
    table or an event; or a 3-D run, which has none yet): say so, as for the idle
    [communication] keys (accepted keys that do nothing would leave one guessing)."""
    given = sorted(k for k in (sc.to_dict().get("safety") or {}) if k != "filter")
    turns_on = d["safety"]["filter"] == "cbf" or any(
        e["kind"] == "safety" and e.get("filter") == "cbf" for e in d["event"]
    )
    if not given or (turns_on and d["world"]["dimension"] == 2):
        return
    why = (
        "3-D runs have no safety filter yet"
        if d["world"]["dimension"] == 3
        else 'the filter is off (safety.filter = "none", and no event turns it on)'
    )
    logging.getLogger("swarmsmc").warning(
        "%s: [safety] %s: %s, so this changes nothing",
        sc.source,
        ", ".join(given),
        why,
    )


def filter_was_on(res: Any) -> bool:
    """Whether the run had the filter on at any step."""
    return res.safety is not None or any(
        e.kind == "safety" and e.detail.get("filter") == "cbf" for e in res.events
    )


def _runs(res: Any) -> str:
    runs = [e for e in res.events if e.kind == "safety_infeasible"]
    parts = []
    for e in runs[:LISTED]:
        until = e.detail.get("until")
        span = f"{e.t:.1f}–{until:.1f} s" if until is not None else f"{e.t:.1f} s to the end"
        parts.append(
            f"UAV {e.agent} at t = {span} ({e.detail['steps']} steps, up to "
            f"{e.detail['violation']:.2f} ft/s² short)"
        )
    if len(runs) > LISTED:
        worst = max(e.detail["violation"] for e in runs[LISTED:])
        parts.append(f"{len(runs) - LISTED} more (up to {worst:.2f} ft/s² short)")
    return "; ".join(parts)


def _kept(res: Any, s: dict[str, Any]) -> str:
    """What the closest pair kept while the filter was on (the core's measure at every
    filtered step, against the distance in force then); for a file saved before it
    had that measure, the run's closest pair against the distance at the end."""
    st = res.stats
    closest, short = st.get("safety_closest_pair"), st.get("safety_shortfall")
    if "safety_closest_pair" in st:
        if closest is None or short is None:
            return ""
        if short <= 0:
            return (
                f"while it was on, the closest pair kept {closest:.1f} ft, never inside the "
                "distance in force"
            )
        return (
            f"while it was on, a pair came {short:.2f} ft inside the distance in force "
            f"(closest {closest:.1f} ft)"
        )
    d = float(s.get("distance", math.nan))
    finite = [float(v) for v in res.minima.inter_uav if math.isfinite(v)]
    if not finite or not math.isfinite(d):
        return ""
    c = min(finite)
    if c >= d:
        return f"the closest pair kept {c:.1f} ft ≥ {d:g} ft"
    return f"the closest pair came to {c:.1f} ft, {d - c:.2f} ft inside the {d:g} ft kept"


def safety_summary(res: Any) -> str:
    """One or two sentences; empty for a run without the filter."""
    if not filter_was_on(res):
        return ""
    st, s = res.stats, res.meta.get("safety") or {}
    head = (
        f"Safety filter (cbf: {s.get('distance', math.nan):g} ft between UAVs, "
        f"{s.get('obstacle_distance', 0.0):g} ft from obstacles, γ = {s.get('gain', math.nan):g}/s"
        + ("" if s.get("filter") == "cbf" else "; off at the end")
        + f"): it changed {100 * st.get('safety_active', 0.0):.2f}% of the "
        f"{int(st.get('safety_filtered_steps', 0))} UAV-steps it filtered"
    )
    if int(st.get("safety_filtered_steps", 0)) == 0:
        why = (
            " (every UAV was under Simulator.command, with commanded = false)"
            if s.get("commanded") is False
            else ""
        )
        return head.split("): it changed")[0] + f"): it filtered no UAV-step{why}."
    kept = _kept(res, s)
    n_inf = int(st.get("safety_infeasible_steps", 0))
    if n_inf == 0:
        tail = "; the limits always allowed a safe command"
    else:
        tail = (
            f"; in {n_inf} UAV-steps the limits allowed none and the least violating "
            f"command was taken: {_runs(res)}"
        )
    return head + (f"; {kept}" if kept else "") + tail + "."
