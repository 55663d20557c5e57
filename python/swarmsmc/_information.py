"""The summary's sentence on what the UAVs knew: the sensing range and the splits of
the sensing graph, and, under ``communication.sgc = "consensus"``, how far the SGC
estimates were off and what became of the messages (docs/decentralized.md)."""

from __future__ import annotations

import math
from typing import Any


def _ft(v: Any) -> str:
    return "unlimited" if v is None or not math.isfinite(v) else f"{v:g} ft"


def _episodes(events: list, t_end: float, start: int = 1) -> str:
    """'split into 2 groups at t = 519.5 s, one again at t = 530.2 s; ...', after
    'started in 3 groups' when the graph was not one group at the first step."""
    marks = sorted((e.t, e.kind, e.detail.get("groups", 0)) for e in events)
    parts, t_split, again = [], None, " again"
    if start > 1:  # never one group yet: it becomes one, not one again
        parts, t_split, again = [f"started in {start} groups"], 0.0, ""
    for t, kind, groups in marks:
        if kind == "split":
            t_split, again = t, " again"
            parts.append(f"split into {groups} groups at t = {t:.1f} s")
        elif kind == "join" and t_split is not None:
            parts[-1] += f", one{again} at t = {t:.1f} s"
            t_split = None
    if t_split is not None:
        parts[-1] += f", still split at the end (t = {t_end:.1f} s)"
    shown = parts[:4]
    more = f" and {len(parts) - 4} more" if len(parts) > 4 else ""
    return "; ".join(shown) + more


def _unread(st: dict[str, Any]) -> str:
    """', 12 dropped unread, 30 in flight at the end' (the parts that are not 0)."""
    parts = [
        f", {n} {what}"
        for n, what in (
            (int(st.get("messages_dropped", 0)), "dropped unread"),
            (int(st.get("messages_in_flight", 0)), "in flight at the end"),
        )
        if n
    ]
    return "".join(parts)


def zone_shape(g: dict[str, Any]):
    """A zone's core shape from its plain geometry (the result's metadata)."""
    from . import _core

    if "radius" in g:
        return _core.Circle(g["center"], g["radius"])
    if "semi_axes" in g:
        return _core.Ellipse(g["center"], g["semi_axes"], g["angle"])
    return _core.Polygon(g["vertices"])


def zone_spans(res: Any) -> list[dict[str, Any]]:
    """Each zone of the run: its shape (where it is at its reference time), effect,
    label, velocity, reference time, and the times it acted from and until within the
    run (None: it never acted)."""
    t0, t1 = (float(res.t[0]), float(res.t[-1])) if res.t.size else (0.0, 0.0)
    out = []
    for z in res.meta.get("zones") or []:
        ref = float(z.get("added_at") or 0.0)
        start = max(ref, z.get("appear_at") or ref, t0)
        stop = min(z.get("disappear_at") or math.inf, t1)
        gone = [
            e.t
            for e in res.events
            if e.kind == "zone" and e.detail == {"zone": z["index"], "action": "removed"}
        ]
        stop = min([stop, *gone])
        out.append(
            {
                "shape": zone_shape(z["geometry"]),
                "effect": z.get("effect", ""),
                "label": str(z.get("label", "")),
                "velocity": list(z.get("velocity") or [0.0, 0.0]),
                "t_ref": ref,
                "span": (start, stop) if start <= stop else None,
            }
        )
    return out


def information_summary(res: Any) -> str:
    """The sentence, or "" for a run with the paper's exact information throughout."""
    st = res.stats
    meta = res.meta
    sensing = meta.get("sensing") or {}
    comm = meta.get("communication") or {}
    kinds = {e.kind for e in res.events}
    consensus = comm.get("sgc") == "consensus" or st.get("messages_sent", 0) > 0
    split = "split" in kinds or st.get("components_start", 1) > 1
    limited = sensing.get("range") is not None or split
    noisy = bool(sensing.get("position_noise") or sensing.get("velocity_noise"))
    changed = bool(kinds & {"sensing", "communication", "zone"}) or bool(meta.get("zones"))
    if not (consensus or limited or noisy or changed):
        return ""
    t_end = float(res.t[-1]) if res.t.size else 0.0
    now = "" if not (kinds & {"sensing", "communication"}) else " (settings at the end)"
    text = f"Sensing{now}: range {_ft(sensing.get('range'))}"
    if noisy:
        text += (
            f", noise {sensing.get('position_noise', 0):g} ft and "
            f"{sensing.get('velocity_noise', 0):g} ft/s (1-σ)"
        )
    if sensing.get("rate"):
        text += f", sampled at {sensing['rate']:g} Hz"
    splits = [e for e in res.events if e.kind in ("split", "join")]
    start = int(st.get("components_start", 1))
    if splits or start > 1:
        text += f"; the sensing graph {_episodes(splits, t_end, start)}"
    elif limited:
        text += "; the sensing graph stayed connected"
    text += "."
    if consensus:
        rms, mx = st.get("sgc_estimate_rms", math.nan), st.get("sgc_estimate_max", math.nan)
        sent = int(st.get("messages_sent", 0))
        lost, jam = int(st.get("messages_lost", 0)), int(st.get("messages_jammed", 0))
        text += (
            f" SGC estimated by consensus (links {_ft(comm.get('range'))}, latency "
            f"{comm.get('latency', 0):g} s, loss {100 * comm.get('loss', 0):g}%): error RMS "
            f"{rms:.2f} ft, max {mx:.2f} ft over every UAV-step; "
            f"{100 * st.get('sgc_isolated', 0.0):.2f}% of UAV-steps heard nobody; "
            f"messages: {sent} sent, {int(st.get('messages_delivered', 0))} delivered, "
            f"{lost} lost, {jam} jammed{_unread(st)}."
        )
    return text
