"""Run results: arrays, events, the Table 1 minimum distances, npz save/load."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._incidents import _depth, _inside_episode, _obstacle_name

ARRAYS = (
    "t",
    "positions",
    "velocities",
    "speeds",
    "headings",
    "controls",
    "sliding",
    "sgc",
    "reference",
    "active",
    "path",
)

#: Arrays added after the first file format: loaded when present.
OPTIONAL_ARRAYS = ("sgc_estimates", "components", "nominal_controls", "safety", "flight_path")


#: Event kinds that the summary counts.
_CHANGE_KINDS = (
    "popup",
    "failure",
    "obstacle",
    "relocate",
    "formation",
    "controller",
    "command",
    "sensing",
    "communication",
    "zone",
    "safety",
    "replan_failed",
)

#: The summary warns of a pop-up oval at least this many times longer than its threat.
OVAL_WARN_RATIO = 10.0

#: The summary tells this many episodes inside an obstacle one by one (the rest in sum).
LISTED_INSIDE = 5

#: Result.to_frame's columns after t and agent: (name, array, component or None).
_FRAME_COLUMNS = (
    ("x", "positions", 0),
    ("y", "positions", 1),
    ("V", "speeds", None),
    ("psi", "headings", None),
    ("u1", "controls", 0),
    ("u2", "controls", 1),
    ("s1", "sliding", 0),
    ("s2", "sliding", 1),
    ("active", "active", None),
)
#: The columns a 3-D run adds (after "active").
_FRAME_COLUMNS_3D = (
    ("z", "positions", 2),
    ("gamma", "flight_path", None),
    ("u3", "controls", 2),
    ("s3", "sliding", 2),
)


@dataclass(frozen=True)
class Event:
    """Something that happened: kind is "popup", "collision", "goal" or "failure"."""

    t: float
    kind: str
    agent: int | None
    detail: dict[str, Any]

    def __str__(self) -> str:
        who = f" UAV {self.agent}" if self.agent is not None else ""
        return f"t={self.t:8.2f} s  {self.kind}{who}  {self.detail}"


def _event_detail(
    kind: str, data: list[float], labels: list[str], zones: Sequence[str] = ()
) -> dict[str, Any]:
    if kind == "popup":
        k = int(data[0])
        return {
            "obstacle": k,
            "name": labels[k] if k < len(labels) else f"obstacle[{k}]",
            "center": [data[1], data[2]],
            "semi_axes": [data[3], data[4]],
            "angle": data[5],
            "reshaped": bool(data[6]),
        }
    if kind == "collision":
        # An episode, and when it ended (None: it lasted to the end of the run). With a
        # UAV, the closest distance while it lasted; inside an obstacle, the deepest
        # signed distance (minus the greatest depth, ft; 0 on the boundary).
        until = data[2] if len(data) > 2 and not math.isnan(data[2]) else None
        if data[0] < 0:
            return {"with": "uav", "distance": data[1], "until": until}
        k = int(data[0])
        name = labels[k] if k < len(labels) else ""
        return {
            "with": "obstacle",
            "obstacle": k,
            "name": name,
            "distance": data[1],
            "until": until,
        }
    if kind == "goal":
        # The SGC's arrival; since issue 23 also how many UAVs were within the
        # tolerance then, of those in the swarm.
        if len(data) >= 3:
            return {"distance": data[0], "within": int(data[1]), "of": int(data[2])}
        return {"distance": data[0]}
    if kind == "obstacle":
        k = int(data[0])
        d: dict[str, Any] = {"obstacle": k, "name": labels[k] if k < len(labels) else ""}
        action = int(data[1])
        if action == 0:
            return {**d, "action": "added", "center": [data[2], data[3]]}
        if action == 1:
            return {**d, "action": "removed"}
        return {**d, "action": "velocity", "velocity": [data[2], data[3]]}
    if kind == "relocate":
        return {"goal": [data[0], data[1]]}
    if kind == "formation":
        return {"blend": data[0], "spacing": None if math.isnan(data[1]) else data[1]}
    if kind == "controller":
        gain: Any = ("equivalent", "paper", data[1])[int(data[0])]
        sw = ("sign", "sat", "tanh")[int(data[2])]
        out = {"gain": gain, "switching": sw, "epsilon": data[4]}
        if sw != "sign":
            out["boundary_layer"] = data[3]
        return out
    if kind == "command":
        if data[0] > 0:
            return {"engaged": True, "accel": [data[1], data[2]]}
        return {"engaged": False}
    return _decentral_detail(kind, data, zones)


def _finite_or_none(v: float) -> float | None:
    return v if math.isfinite(v) else None


def _decentral_detail(kind: str, data: list[float], zones: Sequence[str]) -> dict[str, Any]:
    """Details of the sensing, communication, zone, split and join events."""
    if kind == "sensing":
        return {
            "range": _finite_or_none(data[0]),
            "position_noise": data[1],
            "velocity_noise": data[2],
            "rate": _finite_or_none(data[3]),
        }
    if kind == "communication":
        return {
            "sgc": "consensus" if data[0] > 0 else "exact",
            "range": _finite_or_none(data[1]),
            "latency": data[2],
            "loss": data[3],
            "rate": _finite_or_none(data[4]),
        }
    if kind == "zone":
        action = ("added", "removed", "appeared", "disappeared")[int(data[1])]
        k = int(data[0])
        # Named as an obstacle's event is (`zones`: the zones' labels by index).
        return {"zone": k, "name": zones[k] if k < len(zones) else "", "action": action}
    if kind in ("split", "join"):
        return {"groups": int(data[0])}
    return _safety_detail(kind, data)


def _safety_detail(kind: str, data: list[float]) -> dict[str, Any]:
    """Details of the safety and safety_infeasible events."""
    if kind == "safety":
        return {
            "filter": "cbf" if data[0] > 0 else "none",
            "distance": data[1],
            "obstacle_distance": data[2],
            "gain": data[3],
            "commanded": bool(data[4]),
        }
    if kind == "safety_infeasible":
        # A run of steps in which the UAV's limits allowed no safe command: until when
        # (None: to the end of the run), by how much at worst (ft/s²), and how many steps.
        until = data[0] if not math.isnan(data[0]) else None
        return {"until": until, "violation": data[1], "steps": int(data[2])}
    return {}


def obstacle_ft(v: float, digits: int = 2) -> str:
    """A signed obstacle distance for a table or a sentence: ``—`` for NaN, ``"12.34"``
    outside, ``"-70.00 (inside)"`` for a UAV that went inside (minus its depth)."""
    if math.isnan(v):
        return "—"
    return f"{v:.{digits}f} (inside)" if v < 0 else f"{v:.{digits}f}"


def _shape_of(core: Any, g: dict[str, Any]) -> Any:
    if "radius" in g:
        return core.Circle(g["center"], g["radius"])
    if "semi_axes" in g:
        return core.Ellipse(g["center"], g["semi_axes"], g["angle"])
    return core.Polygon(g["vertices"])


def _track(
    t: np.ndarray, moves: list, v0: Any, born: float, t0: float
) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (T, D) and visibility (T,) of one obstacle, moving with `v0` (D = 2, or 3
    in a 3-D run) from `t0`
    (0 for a scenario's obstacle, however late it appears), then as its velocity
    changes: the same piecewise-linear motion as the core's."""
    v = np.asarray(v0, float)
    base, tc = np.zeros(len(v)), t0
    off = np.zeros((len(t), len(v)))
    vis = t >= born
    seg_start = -np.inf
    for e in [*moves, None]:
        te = np.inf if e is None else e.t
        m = (t >= seg_start) & (t < te)
        off[m] = base + np.outer(t[m] - tc, v)
        if e is None:
            break
        if e.detail["action"] == "removed":
            vis &= t < te
            m2 = t >= te
            off[m2] = base + (te - tc) * v
            break
        base, tc, seg_start = base + (te - tc) * v, te, te
        if e.detail["action"] == "velocity":
            v = np.asarray(e.detail["velocity"], float)
    off[t < t0] = 0.0
    return off, vis


class MinDistances:
    """Table 1: per UAV, the smallest distance (ft) seen at any integration step to
    another UAV, to a known obstacle, and to a pop-up threat. NaN: no such obstacle.

    The obstacle distances are signed: negative where the UAV went inside an obstacle,
    and then minus the greatest depth it reached (a UAV 70 ft inside reads −70 ft).
    The table prints those with "(inside)".

    Rows are numbered from 0, like ``Event.agent``, ``[[failure]] agent`` and
    ``Simulator.fail``: row k is the UAV those call k.
    """

    FIELDS = ("inter_uav", "known_obstacle", "popup")

    def __init__(self, inter_uav, known_obstacle, popup):
        self.inter_uav = np.asarray(inter_uav, dtype=float)
        self.known_obstacle = np.asarray(known_obstacle, dtype=float)
        self.popup = np.asarray(popup, dtype=float)

    def to_dict(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k).copy() for k in self.FIELDS}

    def __getitem__(self, k: str) -> np.ndarray:
        if k not in self.FIELDS:
            raise KeyError(k)
        return getattr(self, k)

    def __len__(self) -> int:
        return len(self.inter_uav)

    def rows(self) -> list[dict[str, float]]:
        return [
            {"uav": i, **{k: float(getattr(self, k)[i]) for k in self.FIELDS}}
            for i in range(len(self))
        ]

    def __str__(self) -> str:
        def f(v: float, obstacle: bool) -> str:
            return obstacle_ft(v) if obstacle else "—" if np.isnan(v) else f"{v:.2f}"

        names = ("UAV", "inter-UAV (ft)", "known obstacle (ft)", "pop-up (ft)")
        rows = [
            [str(i), f(self.inter_uav[i], False), f(self.known_obstacle[i], True)]
            + [f(self.popup[i], True)]
            for i in range(len(self))
        ]
        widths = [max([len(h) + 1, *(len(r[c]) for r in rows)]) for c, h in enumerate(names)]
        widths[0] = 5
        head = "  ".join(h.rjust(w) for h, w in zip(names, widths, strict=True))
        lines = [head, "-" * len(head)]
        lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
        if any(np.any(getattr(self, k) < 0) for k in ("known_obstacle", "popup")):
            lines.append(
                "(inside): the UAV went inside an obstacle; the value is minus the "
                "greatest depth it reached."
            )
        return "\n".join(lines)

    __repr__ = __str__

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MinDistances):
            return NotImplemented
        return all(_same(getattr(self, k), getattr(other, k)) for k in self.FIELDS)

    __hash__ = None  # type: ignore[assignment]


def _norm(d: np.ndarray) -> np.ndarray:
    """‖d‖ over the last axis: ``hypot`` of the two columns in 2-D (the bits every
    earlier version printed), the root of the sum of squares in 3-D."""
    d = np.asarray(d, dtype=float)
    if d.shape[-1] == 2:
        return np.hypot(d[..., 0], d[..., 1])
    return np.sqrt(np.sum(d * d, axis=-1))


def _same(a: Any, b: Any) -> bool:
    """Equal arrays (same shape and values; NaN equals NaN in float arrays)."""
    a, b = np.asarray(a), np.asarray(b)
    nan_ok = a.dtype.kind in "fc" and b.dtype.kind in "fc"
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=nan_ok))


def _same_doc(a: Any, b: Any) -> bool:
    """Equal JSON-like documents, with NaN equal to NaN (a stat that has no value for a
    model, as a double integrator's |u2| fraction, is NaN; one read back from a file is
    a new NaN object, which == alone calls different)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same_doc(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_same_doc(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


#: Metadata that describes how a run went on this machine, or where a file came from,
#: not what it computed.
_TIMING = ("wall_time", "provenance")


def _untimed(path: Any) -> Any:
    """A planned path's record without how its planning went in this process: its
    times (``plan_ms``, ``compute_ms``) and whether the planner's cache answered."""
    timed = ("plan_ms", "compute_ms", "cached")
    return {k: v for k, v in path.items() if k not in timed} if isinstance(path, dict) else path


@dataclass(eq=False, repr=False)
class Result:
    """The outcome of :func:`swarmsmc.simulate`. Arrays have a leading time axis T.

    ``==`` compares every array (``np.array_equal``; NaN equals NaN), the events, the
    Table 1 minima, the scenario and the metadata except the wall time, so two runs of
    the same scenario and seed compare equal. UAVs are numbered from 0 everywhere
    (``Event.agent``, the rows of :meth:`min_distances`, the plot legends).
    """

    t: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    speeds: np.ndarray
    headings: np.ndarray
    controls: np.ndarray
    sliding: np.ndarray
    sgc: np.ndarray
    reference: np.ndarray
    active: np.ndarray
    path: np.ndarray
    events: list[Event]
    minima: MinDistances
    scenario: dict[str, Any] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)
    #: (T, N, 2): each UAV's own SGC estimate (the true SGC under "exact"; NaN out of
    #: the swarm). None for a file saved before it existed.
    sgc_estimates: np.ndarray | None = None
    #: (T,): connected groups of the sensing graph (1 with an unlimited range).
    components: np.ndarray | None = None
    #: (T, N, 2): the swarm law's command before the safety filter (docs/safety.md);
    #: None for a run that never had the filter on.
    nominal_controls: np.ndarray | None = None
    #: (T, N) uint8: what the filter did to each command: 0 kept, 1 changed, 2 the
    #: limits allowed no safe one (the least violating was taken). None without a filter.
    safety: np.ndarray | None = None
    #: (T, N): each UAV's flight-path angle γ, rad, in a 3-D run (``world.dimension =
    #: 3``, where positions are (T, N, 3)); None in 2-D.
    flight_path: np.ndarray | None = None

    @property
    def dimension(self) -> int:
        """2, or 3 for a 3-D run (the positions' last axis)."""
        return int(self.positions.shape[-1]) if self.positions.ndim == 3 else 2

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Result):
            return NotImplemented
        if not all(_same(getattr(self, k), getattr(other, k)) for k in ARRAYS + OPTIONAL_ARRAYS):
            return False

        def meta(r: Result) -> dict[str, Any]:
            m = {k: v for k, v in r.meta.items() if k not in _TIMING}
            if isinstance(m.get("paths"), list):
                # Each planned path says how long its planning took: a timing too.
                m["paths"] = [_untimed(p) for p in m["paths"]]
            return m

        return (
            self.events == other.events
            and self.minima == other.minima
            and self.scenario == other.scenario
            and _same_doc(meta(self), meta(other))
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        name = self.scenario.get("name", "scenario") if isinstance(self.scenario, dict) else "?"
        n = self.positions.shape[1] if self.positions.ndim == 3 else 0
        span = f", t = {self.t[0]:g}..{self.t[-1]:g} s" if self.t.size else ""
        ne = len(self.events)
        events = f"{ne} event" + ("" if ne == 1 else "s")
        return f"<Result {name!r}: {n} UAVs, {self.t.size} frames{span}, {events}>"

    def min_distances(self) -> MinDistances:
        """Table 1 for this run (minima over every integration step)."""
        return self.minima

    @property
    def collisions(self) -> list[Event]:
        return [e for e in self.events if e.kind == "collision"]

    @property
    def reached_goal(self) -> bool:
        """Whether the swarm reached its goal: after a relocation, the new one."""
        return self.time_to_goal is not None

    @property
    def time_to_goal(self) -> float | None:
        """When the SGC first came within the goal tolerance of the goal it was last
        given (after a relocation, the new goal; an earlier arrival does not count)."""
        e = self._arrival_event()
        return None if e is None else e.t

    def _arrival_event(self) -> Event | None:
        """The first "goal" event after the last relocation, in the order things
        happened: a goal set at the very step of an arrival (after it) is not reached by
        that arrival."""
        last = max((j for j, e in enumerate(self.events) if e.kind == "relocate"), default=-1)
        return next((e for e in self.events[last + 1 :] if e.kind == "goal"), None)

    def tracking_error(self) -> np.ndarray:
        """‖SGC − reference‖ at each recorded frame, ft (NaN once no UAV is left)."""
        d = self.sgc - self.reference
        return np.hypot(*d.T) if d.shape[-1] == 2 else _norm(d)

    def tracking_rms(self) -> float:
        e = self.tracking_error()
        e = e[np.isfinite(e)]
        return float(np.sqrt(np.mean(e**2))) if e.size else float("nan")

    @property
    def stats(self) -> dict[str, Any]:
        """The measurements taken at every integration step (not only at the recorded
        frames): fractions of UAV-steps at each hard limit (``at_u1_limit``,
        ``at_u2_limit``, ``at_v_min``, ``at_v_max``; for a double integrator
        ``at_u1_limit`` is ``‖u‖ = a_max``, and ``at_u2_limit`` and ``at_v_min`` are NaN:
        it has no such limits), per-UAV ``effort`` (Σ‖u‖·dt) and
        ``chattering`` (Σ‖Δu‖), ``danger_time`` (s with any UAV inside a danger area),
        near misses, and the collision and near-miss distances used."""
        return self.meta.get("stats", {})

    @property
    def paths(self) -> list[np.ndarray]:
        """Every path flown, one per relocation (``path`` holds them joined by NaN rows)."""
        p = np.asarray(self.path, dtype=float).reshape(-1, self.dimension)
        cut = np.flatnonzero(np.isnan(p[:, 0]))
        parts = (q[~np.isnan(q[:, 0])] for q in np.split(p, cut))
        return [q for q in parts if len(q)]

    def _resolved_scenario(self):
        """The run's scenario, resolved (defaults filled in), or None for a Result built
        without one (or with one this version no longer accepts)."""
        from . import _core
        from .scenario import Scenario

        if not self.scenario:
            return None
        try:
            return Scenario.from_dict(self.scenario)
        except _core.ScenarioError:
            return None

    def popup_ovals(self) -> list[dict[str, Any]]:
        """Each reshaped pop-up's oval (eqs. 34 to 36), as the physics carries it: the
        ``obstacle`` index, the detection time ``t``, the ``shape`` (an Ellipse where it
        was built), ``offset`` (T, 2), its translation at each recorded frame from
        there (zero for a fixed threat; a moving one's oval moves with it), and
        ``visible`` (T,), whether it acts then (detected and not gone)."""
        from . import _core

        tracks = self.obstacle_tracks()
        out: list[dict[str, Any]] = []
        for e in self.events:
            d = e.detail
            if e.kind != "popup" or not d.get("reshaped"):
                continue
            k = d.get("obstacle")
            off = np.zeros((len(self.t), 2))
            vis = self.t >= e.t
            if k is not None and k < len(tracks):
                at = self._tracks_at(np.asarray([e.t], float))[k]["offset"][0]
                off = tracks[k]["offset"] - at
                vis = vis & tracks[k]["visible"]
            out.append(
                {
                    "obstacle": k,
                    "t": e.t,
                    "shape": _core.Ellipse(d["center"], d["semi_axes"], d["angle"]),
                    "offset": off,
                    "visible": vis,
                }
            )
        return out

    def obstacle_tracks(self) -> list[dict[str, Any]]:
        """Every obstacle over the recorded frames: ``label``, ``kind``, ``shape`` (at its
        own position), ``danger_radius``, ``popup``, ``offset`` (T, 2), its translation
        at each frame, and ``visible`` (T,), whether it had appeared and not left."""
        return self._tracks_at(self.t)

    def _tracks_at(self, times: np.ndarray) -> list[dict[str, Any]]:
        """:meth:`obstacle_tracks` at any `times` (the same piecewise-linear motion)."""
        from . import _core
        from .scenario import Scenario

        given = Scenario.from_dict(self.scenario).obstacles() if self.scenario else []
        moves = [e for e in self.events if e.kind == "obstacle"]
        out = []
        for k, o in enumerate(self.meta.get("obstacles", [])):
            if k < len(given):
                shape, born, t0 = given[k]["shape"], o.get("appear_at") or 0.0, 0.0
                v0 = o.get("velocity") or [0.0] * self.dimension
            elif self.dimension == 3:  # added in flight: its table is the entry itself
                from ._space_shapes import shape3_of

                shape, v0 = shape3_of(o), o["velocity"]
                born = t0 = o["added_at"]
            else:
                shape, v0 = _shape_of(_core, o["geometry"]), o["velocity"]
                born = t0 = o["added_at"]
            mine = [e for e in moves if e.detail["obstacle"] == k]
            off, vis = _track(times, mine, v0, born, t0)
            if o.get("disappear_at") is not None:
                vis &= times < o["disappear_at"]
            out.append(
                {
                    "label": o["label"],
                    "kind": o["kind"],
                    "shape": shape,
                    "danger_radius": o.get("danger_radius"),
                    "popup": bool(o.get("popup")),
                    "offset": off,
                    "visible": vis,
                }
            )
        return out

    def _arrival(self) -> str:
        n = self.positions.shape[1]
        ttg = self.time_to_goal
        act = self.active[-1] if self.t.size else np.ones(n, bool)
        failed = int(n - act.sum())
        if self.t.size and failed == n:
            t_last = max((e.t for e in self.events if e.kind == "failure"), default=self.t[-1])
            return f"All {n} UAVs failed (the last at t = {t_last:.1f} s); no UAV reached the goal"
        uavs = "UAV" if n == 1 else "UAVs"
        who = f"{n} {uavs}" if not failed else f"{n - failed} of {n} UAVs ({failed} failed)"
        moved = max((e.t for e in self.events if e.kind == "relocate"), default=None)
        goal = "the goal" if moved is None else f"the new goal (set at t = {moved:.1f} s)"
        if not self.t.size:
            return f"{who}: the run did not start"
        t_end = float(self.t[-1])
        if self.meta.get("interrupted"):
            stop = f"The run was interrupted at t = {t_end:.1f} s"
        elif self.meta.get("done") is False:  # Simulator.result() of a run under way
            stop = f"The run is under way at t = {t_end:.1f} s (it has not ended)"
        else:
            stop = None
        if ttg is not None:
            text = self._reached(goal, ttg, who)
            return text if stop is None else f"{stop}; {text[0].lower()}{text[1:]}"
        if stop is not None:
            return f"{stop}, before {who} reached {goal}" if self.meta.get("has_goal") else stop
        if self.meta.get("has_goal"):
            return f"{who} did not reach {goal} within {t_end:.1f} s"
        return f"{who} flew for {t_end:.1f} s"

    def _reached(self, goal: str, ttg: float, who: str) -> str:
        """What was measured at the arrival: the SGC's test, then how many UAVs were
        within the tolerance, and when every one was."""
        arrival = self._arrival_event()
        detail = arrival.detail if arrival is not None else {}
        within, of = detail.get("within"), detail.get("of")
        if within is None:  # a file from before the UAVs were counted
            return f"{who} reached {goal} at t = {ttg:.1f} s"
        tol = ((self.scenario or {}).get("mission") or {}).get("goal_tolerance", 500.0)
        text = (
            f"{who}: the SGC came within {tol:g} ft of {goal} at t = {ttg:.1f} s, "
            f"and {within} of {of} UAVs {'was' if within == 1 else 'were'} within {tol:g} ft "
            "of it then"
        )
        all_at = self.stats.get("all_within_goal_at")
        if within == of:
            return text
        if all_at is not None and math.isfinite(all_at):
            return f"{text} (all {of} from t = {all_at:.1f} s)"
        return f"{text} (never all {of} at once)"

    def _separation(self) -> str:
        d = self.minima
        inter = np.nanmin(d.inter_uav) if np.isfinite(d.inter_uav).any() else float("nan")
        st = self.stats
        if math.isfinite(inter):
            text = f"Closest approach between UAVs: {inter:.1f} ft"
        elif self.positions.ndim == 3 and self.positions.shape[1] == 1:
            text = "Closest approach between UAVs: none (a single UAV)"
        else:
            text = "Closest approach between UAVs: none (never two UAVs in the swarm at once)"
        near = st.get("near_miss_distance")
        if near:
            ep = int(sum(st.get("near_miss_episodes", [])))
            secs = float(np.sum(st.get("near_miss_time", [])))
            given = ((self.scenario or {}).get("sim") or {}).get("near_miss_distance")
            reformed = any(e.kind == "formation" for e in self.events)
            # The default threshold comes from the spacing at the start; say so where
            # the formation changed since (it is not rescaled).
            why = (
                ", a quarter of the smallest spacing at the start"
                if reformed and given is None
                else ""
            )
            text += f"; near misses (closer than {near:.1f} ft{why}): " + (
                f"{ep} episode(s), {secs:.1f} UAV-s in all" if ep else "none"
            )
        return text + "."

    def _limits(self) -> str:
        st = self.stats
        if not st.get("uav_steps") or self.meta.get("guidance") != "path":
            return ""
        f = [st[k] * 100 for k in ("at_u1_limit", "at_u2_limit", "at_v_min", "at_v_max")]
        if self.meta.get("model") == "double-integrator":
            # One limit on ‖u‖ (counted as u1's); V_min = 0 is hovering, not a limit.
            text = f"Time at the limits: ‖u‖ {f[0]:.1f}%, V_max {f[3]:.1f}% of UAV-steps."
        else:
            text = (
                f"Time at the limits: |u1| {f[0]:.1f}%, |u2| {f[1]:.1f}%, V_min {f[2]:.1f}%, "
                f"V_max {f[3]:.1f}% of UAV-steps."
            )
        u3, gam = st.get("at_u3_limit"), st.get("at_gamma_limit")
        if u3 is not None and math.isfinite(u3):
            text = text[: -len(" of UAV-steps.")] + (
                f", |u3| {100 * u3:.1f}%, γ at a bound {100 * gam:.1f}% of UAV-steps."
            )
        if any(o.get("danger") or o.get("danger_radius") for o in self.meta.get("obstacles", [])):
            text += f" Time with a UAV inside a danger area: {st.get('danger_time', 0.0):.1f} s."
        return text

    def _tracking(self) -> str:
        """RMS and max of ‖SGC − reference‖; for a swarm that loiters or hovers at the
        goal, until the arrival and after it apart (the orbit starts ahead of the SGC)."""
        err = self.tracking_error()
        ok = np.isfinite(err)
        if not ok.any():
            return ""

        def stat(m: np.ndarray) -> str:
            e = err[m & ok]
            return f"RMS {float(np.sqrt(np.mean(e**2))):.1f} ft, max {e.max():.1f} ft"

        at_goal = self._at_goal()
        if not (at_goal & ok).any() or not (~at_goal & ok).any():
            return f"SGC tracking error: {stat(ok)}."
        how = "hovering" if self.meta.get("model") == "double-integrator" else "loitering"
        held = sum(min(t1, float(self.t[-1])) - t0 for t0, t1 in self._goal_spans())
        return (
            f"SGC tracking error: {stat(~at_goal)} on the way; {stat(at_goal)} while {how} "
            f"at the goal ({held:.1f} s)."
        )

    def _goal_spans(self) -> list[tuple[float, float]]:
        """(arrival, next relocation or +∞) for each arrival: the spans at a goal."""
        marks = sorted((e.t, e.kind) for e in self.events if e.kind in ("goal", "relocate"))
        return [
            (t0, next((t for t, w in marks[k + 1 :] if w == "relocate"), math.inf))
            for k, (t0, kind) in enumerate(marks)
            if kind == "goal"
        ]

    def _at_goal(self) -> np.ndarray:
        """Frames after an arrival and before the next relocation (loiter or hover)."""
        mask = np.zeros(self.t.shape, bool)
        for t0, t1 in self._goal_spans():
            mask |= (self.t > t0) & (self.t <= t1)
        return mask

    def summary(self) -> str:
        """One paragraph: arrival, collisions and near misses, tracking error, time at the
        limits (all taken over every integration step where it says so)."""
        ncol = len(self.collisions) + int(self.stats.get("unlisted_collisions", 0))
        cd = self.stats.get("collision_distance", 1.0)
        col = (
            f"no collision (no UAV in the swarm closer than {cd:g} ft to another or inside "
            "an obstacle)"
            if ncol == 0
            else f"{ncol} collision episode(s)"
        )
        from ._information import information_summary
        from ._safety import safety_summary

        first, inside = f"{self._arrival()}, with {col}.", self._inside()
        parts = [
            f"{first} {inside}" if inside else first,
            self._tracking(),
            self._separation(),
            self._limits(),
            information_summary(self),
            safety_summary(self),
        ]
        if self.meta.get("guidance") == "goal":
            parts[1] = ""
        if not self.meta.get("has_goal") and self.t.size:
            sgc_drift = float(_norm(self.sgc[-1] - self.sgc[0]))
            parts[1] = f"SGC drift from its start: {sgc_drift:.3g} ft."
            fin = self.positions[-1][self.active[-1]]
            if len(fin) > 1:
                dd = _norm(fin[:, None] - fin[None])
                np.fill_diagonal(dd, np.inf)
                nn = dd.min(axis=1)
                parts.append(
                    f"Final nearest-neighbour spacing: mean {nn.mean():.1f} ft, "
                    f"min {nn.min():.1f}, max {nn.max():.1f}."
                )
        parts += self._replans() + self._popups()
        counts = {k: sum(e.kind == k for e in self.events) for k in _CHANGE_KINDS}
        told = [f"{v} {k}" for k, v in counts.items() if v]
        if told:
            parts.append("Events: " + ", ".join(told) + ".")
        wall = self.meta.get("wall_time")
        if wall is not None:
            parts.append(f"Simulated {self.meta.get('steps', 0)} steps in {wall:.2f} s wall time.")
        return " ".join(p for p in parts if p)

    def _inside(self) -> str:
        """Who was inside which obstacle, when, and how deep at most, for the first
        :data:`LISTED_INSIDE` episodes; then how many more, and the deepest of them."""
        eps = [e for e in self.collisions if e.detail.get("with") == "obstacle"]
        if not eps:
            return ""
        told = [_inside_episode(e, self.t) for e in eps[:LISTED_INSIDE]]
        text = "; ".join(told)
        rest = eps[LISTED_INSIDE:]
        if rest:
            deep = [e for e in rest if _depth(e) is not None]
            text += f"; and {len(rest)} more episode(s) inside an obstacle"
            if deep:
                e = max(deep, key=_depth)
                text += (
                    f" (the deepest of those: {_depth(e):.1f} ft, UAV {e.agent} in "
                    f"{_obstacle_name(e.detail)} from t = {e.t:.1f} s)"
                )
        return text + "."

    def _replans(self) -> list[str]:
        """A relocation that could not be planned: where to, why, and what was flown."""
        out = []
        for e in self.events:
            if e.kind == "replan_failed":
                g = e.detail.get("goal", [math.nan, math.nan])
                where = ", ".join(f"{c:.0f}" for c in g)  # (x, y), or (x, y, z) in 3-D
                out.append(
                    f"The relocation to ({where}) at t = {e.t:.1f} s could "
                    f"not be planned ({e.detail.get('reason', '')}); the swarm flew on "
                    "along the path it had."
                )
        return out

    def _popups(self) -> list[str]:
        """Where each moving pop-up appeared (its `center` is its place at t = 0), and
        each oval far larger than its threat (eq. 36 stretches it back to the swarm)."""
        out = []
        obstacles = self.meta.get("obstacles", [])
        for o in obstacles:
            v, at = o.get("velocity"), o.get("appear_at")
            if at and v and any(v):
                dx, dy = v[0] * at, v[1] * at
                c = o.get("center")
                where = (
                    f"centred at ({c[0] + dx:.0f}, {c[1] + dy:.0f})"
                    if c is not None
                    else f"its vertices moved by ({dx:.0f}, {dy:.0f}) ft"
                )
                out.append(
                    f"Pop-up {o['label']} moves: it appeared at t = {at:g} s {where}, "
                    f"{math.hypot(dx, dy):.0f} ft from where the file places it (its place "
                    "at t = 0)."
                )
        for e in self.events:
            if e.kind != "popup" or not e.detail.get("reshaped"):
                continue
            a, b = e.detail["semi_axes"]
            if a >= OVAL_WARN_RATIO * b:
                out.append(
                    f"Warning: pop-up {e.detail.get('name', '')} became a {2 * a:.0f} × "
                    f"{2 * b:.0f} ft oval at t = {e.t:.1f} s, {a / b:.1f}× its size "
                    "(eq. 36 reaches back to the swarm): the swarm may turn far from its "
                    "route; a detect_range or reshape = false keeps it smaller."
                )
        return out

    def to_html(self, path: str | Path, title: str | None = None) -> Path:
        """Writes one self-contained HTML file that replays this run offline in a
        browser (see :func:`swarmsmc.viewer.to_html`). Returns the path."""
        from .viewer import to_html

        return to_html(self, path, title=title)

    # -- persistence ------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Writes every field to a compressed .npz file; returns its path (numpy adds
        ``.npz`` to a name without it, and so does the returned path). The file is
        written whole or not at all: on a full disk the file there before is unchanged
        and the error is a :class:`swarmsmc.WriteError` (an OSError) naming it."""
        from ._io import replacing

        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_name(p.name + ".npz")
        arrays = {k: getattr(self, k) for k in ARRAYS}
        arrays.update(
            {k: getattr(self, k) for k in OPTIONAL_ARRAYS if getattr(self, k) is not None}
        )
        for k in MinDistances.FIELDS:
            arrays[f"min_{k}"] = getattr(self.minima, k)
        doc = {
            "events": [[e.t, e.kind, e.agent, e.detail] for e in self.events],
            "scenario": self.scenario,
            "meta": self.meta,
            "provenance": self.provenance,
        }
        arrays["json"] = np.array(json.dumps(doc))
        with replacing(p) as tmp:
            np.savez_compressed(tmp, **arrays)
        return p

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Reads a file written by :meth:`save`. A damaged, inconsistent or hostile file
        (missing or extra-dimensional arrays, wrong dtypes, arrays that disagree on the
        number of frames or UAVs, pickled objects, JSON nested too deeply, a zip member
        that declares more bytes than its array should take) is a ``ScenarioError``
        naming the file and the problem; nothing is unpickled, and no member is
        decompressed beyond the size its array should have (``swarmsmc._npz``)."""
        from . import _npz
        from ._core import ScenarioError

        arrays, doc = _npz.read(path)
        minima = MinDistances(*(arrays.pop(f"min_{k}") for k in MinDistances.FIELDS))
        events = [Event(float(t), k, a, d) for t, k, a, d in doc["events"]]
        meta = doc["meta"]
        if "provenance" in doc:  # files from before swarmsmc 0.1.0's provenance have none
            meta = {**meta, "provenance": doc["provenance"]}
        res = cls(**arrays, events=events, minima=minima, scenario=doc["scenario"], meta=meta)
        try:  # what the summary and the viewer read from the metadata must make sense
            res.summary()
            if not res.scenario or res._resolved_scenario() is not None:
                res.obstacle_tracks()
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
            raise ScenarioError(
                f"{path}: not a usable swarmsmc result file: its metadata is inconsistent "
                f"({type(e).__name__}: {e})"
            ) from None
        return res

    # -- provenance and tables --------------------------------------------------------
    @property
    def provenance(self) -> dict[str, Any]:
        """Where this run came from: ``swarmsmc_version``, ``scenario`` (name),
        ``scenario_sha256`` (of :attr:`scenario`), ``seed`` and ``overrides`` (the
        ``--set`` values of ``swarmsmc run``, where known). For a loaded file, the
        provenance it was saved with."""
        if "provenance" in self.meta:
            return dict(self.meta["provenance"])
        from ._provenance import provenance

        return provenance(self.scenario, self.meta.get("overrides"))

    def to_frame(self):
        """The trajectories as a long-format ``pandas.DataFrame``, one row per recorded
        frame and UAV: ``t``, ``agent``, ``x``, ``y``, ``V`` (speed), ``psi`` (heading),
        ``u1``, ``u2`` (controls as applied), ``s1``, ``s2`` (sliding variables) and
        ``active``; a 3-D run adds ``z``, ``gamma`` (flight-path angle), ``u3`` and
        ``s3``. ``df.attrs["provenance"]`` holds :attr:`provenance`. Needs pandas
        (``pip install 'swarmsmc[pandas]'``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "Result.to_frame needs pandas: pip install 'swarmsmc[pandas]'"
            ) from None
        t_n, n = self.speeds.shape if self.speeds.ndim == 2 else (len(self.t), 0)
        cols = {
            "t": np.repeat(np.asarray(self.t, dtype=float), n),
            "agent": np.tile(np.arange(n), t_n),
        }
        extra = _FRAME_COLUMNS_3D if self.dimension == 3 else ()
        for name, arr, k in (*_FRAME_COLUMNS, *extra):
            a = np.asarray(getattr(self, arr))
            cols[name] = (a if k is None else a[..., k]).reshape(t_n * n)
        cols["active"] = cols["active"].astype(bool)
        df = pd.DataFrame(cols)
        df.attrs["provenance"] = self.provenance
        return df

    def to_parquet(self, path: str | Path) -> Path:
        """:meth:`to_frame` as a Parquet file, with the provenance and the scenario as JSON
        in its key-value metadata (needs pyarrow: ``pip install 'swarmsmc[parquet]'``)."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ImportError(
                "Result.to_parquet needs pyarrow: pip install 'swarmsmc[parquet]'"
            ) from None
        from ._io import replacing

        p = Path(path)
        df = self.to_frame()
        df.attrs = {}
        tbl = pa.Table.from_pandas(df, preserve_index=False)
        meta = dict(tbl.schema.metadata or {})
        meta[b"swarmsmc.provenance"] = json.dumps(self.provenance).encode()
        meta[b"swarmsmc.scenario"] = json.dumps(self.scenario, default=repr).encode()
        with replacing(p) as tmp:
            pq.write_table(tbl.replace_schema_metadata(meta), tmp)
        return p
