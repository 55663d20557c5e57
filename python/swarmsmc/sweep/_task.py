"""One task of a sweep: a run's row (overrides, seed, metrics or the error)."""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

#: The metrics of each row, in column order (summarised by :meth:`SweepTable.summary`).
METRICS: tuple[str, ...] = (
    "min_inter_uav",
    "min_known_obstacle",
    "min_popup",
    "collisions",
    "time_to_goal",
    "tracking_rms",
    "control_effort",
    "chattering",
    "danger_time",
    "at_u1_limit",
    "at_u2_limit",
    "at_v_min",
    "at_v_max",
    # What the UAVs knew (docs/decentralized.md): 0 and 1 with exact information.
    "sgc_estimate_rms",
    "sgc_estimate_max",
    "sgc_isolated",
    "messages_lost_fraction",
    "messages_jammed",
    "components_max",
    "splits",
    # The safety filter (docs/safety.md): 0 without it.
    "safety_active",
    "safety_infeasible",
    "safety_max_violation",
)
#: Further per-run columns, not summarised as metrics.
EXTRAS: tuple[str, ...] = ("reached_goal", "t_end")
#: Metrics whose worst case is the smallest value (distances); the others' is the largest.
WORST_IS_MIN = frozenset({"min_inter_uav", "min_known_obstacle", "min_popup"})
#: Signed distances: negative where a UAV went inside an obstacle (minus its depth).
SIGNED_METRICS = ("min_known_obstacle", "min_popup")
#: Columns of every sweep file after the rows' own: where the rows came from.
PROVENANCE: tuple[str, ...] = ("swarmsmc_version", "scenario", "scenario_sha256", "jitter_popups")
_RESERVED = frozenset({"seed", "error", *METRICS, *EXTRAS, *PROVENANCE})

# Entropy tag of the pop-up jitter stream: independent of the spawn draw
# (default_rng(seed)) and of the uncertainty phases (default_rng([seed, 1])).
_JITTER_STREAM = 0x706F70  # "pop"


# -- one run ----------------------------------------------------------------------------
def _plain(v: Any) -> Any:
    """numpy scalars and arrays as plain Python values (they pickle, print and validate
    like TOML values)."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return v


def _min_or_nan(a: np.ndarray) -> float:
    a = np.asarray(a, dtype=float)
    fin = a[np.isfinite(a)]
    return float(fin.min()) if fin.size else math.nan


def _blank_row(overrides: Mapping[str, Any], seed: Any, error: str | None) -> dict[str, Any]:
    row: dict[str, Any] = {**overrides, "seed": seed, "error": error}
    for m in METRICS:
        row[m] = math.nan
    row["reached_goal"] = None
    row["t_end"] = math.nan
    return row


def _jitter_popups(sc, seed: int, jitter: float):
    """`sc` with each pop-up's ``appear_at`` shifted by a seeded uniform draw in
    ±`jitter` s (clipped at 0). One draw per pop-up, in obstacle order."""
    from ..scenario import Scenario

    d = sc.to_dict()
    obstacles = d.get("obstacle") or []
    if not any(o.get("appear_at") is not None for o in obstacles):
        return sc
    rng = np.random.default_rng([seed, _JITTER_STREAM])
    for o in obstacles:
        if o.get("appear_at") is not None:
            o["appear_at"] = max(0.0, float(o["appear_at"]) + rng.uniform(-jitter, jitter))
    return Scenario.from_dict(d, source=sc.source)


def metrics(result, record_interval: float) -> dict[str, Any]:
    """The metrics of one :class:`Result` (the metric columns of a sweep row), all taken
    over every integration step in Rust (:attr:`Result.stats`): ``control_effort``
    (Σ‖u_i‖·dt) and ``chattering`` (Σ_k ‖u_i(k+1) − u_i(k)‖) averaged over the UAVs (a
    failed UAV counts until it fails), ``danger_time`` (s with any UAV inside a danger
    area), and the fraction of UAV-steps at each hard limit. `record_interval` is kept for
    results without per-step statistics (files written before them), where the effort
    and chattering come from the recorded frames."""
    m = result.min_distances()
    st = result.stats
    u = np.asarray(result.controls, dtype=float)  # (T, N, 2)
    n = u.shape[1] if u.ndim == 3 else 0
    if st:
        effort = float(np.sum(st["effort"]) / n) if n else 0.0
        chatter = float(np.sum(st["chattering"]) / n) if n else 0.0
    elif u.ndim == 3 and u.shape[0] > 1 and n:
        norms = np.hypot(u[..., 0], u[..., 1])  # (T, N)
        effort = float(norms[:-1].sum() * record_interval / n)
        du = np.diff(u, axis=0)
        chatter = float(np.hypot(du[..., 0], du[..., 1]).sum() / n)
    else:
        effort = chatter = 0.0
    ttg = result.time_to_goal
    limits = {k: float(st.get(k, math.nan)) for k in METRICS if k.startswith("at_")}
    return {
        "min_inter_uav": _min_or_nan(m.inter_uav),
        "min_known_obstacle": _min_or_nan(m.known_obstacle),
        "min_popup": _min_or_nan(m.popup),
        "collisions": len(result.collisions) + int(st.get("unlisted_collisions", 0)),
        "time_to_goal": float(ttg) if ttg is not None else math.nan,
        "tracking_rms": float(result.tracking_rms()),
        "control_effort": effort,
        "chattering": chatter,
        "danger_time": float(st.get("danger_time", math.nan)),
        **limits,
        **_information(result),
        # Fractions of the filtered UAV-steps it changed, and that had no safe command;
        # the largest shortfall then, ft/s².
        "safety_active": float(st.get("safety_active", 0.0)),
        "safety_infeasible": float(st.get("safety_infeasible", 0.0)),
        "safety_max_violation": float(st.get("safety_max_violation", 0.0)),
        "reached_goal": ttg is not None,
        "t_end": float(result.t[-1]) if len(result.t) else 0.0,
    }


def _information(result) -> dict[str, Any]:
    """The decentralized metrics: SGC estimate error (ft), the fraction of UAV-steps
    that heard nobody, the fraction of messages lost at random, those lost to jamming,
    the most groups the sensing graph split into, and how often it split."""
    st = result.stats
    sent = int(st.get("messages_sent", 0))
    return {
        "sgc_estimate_rms": float(st.get("sgc_estimate_rms", math.nan)),
        "sgc_estimate_max": float(st.get("sgc_estimate_max", math.nan)),
        "sgc_isolated": float(st.get("sgc_isolated", math.nan)),
        "messages_lost_fraction": st.get("messages_lost", 0) / sent if sent else 0.0,
        "messages_jammed": int(st.get("messages_jammed", 0)),
        "components_max": int(st.get("components_max", 1)),
        "splits": sum(e.kind == "split" for e in result.events),
    }


def run_row(
    scenario: dict[str, Any],
    overrides: dict[str, Any],
    seed: int,
    source: str = "<dict>",
    jitter_popups: float = 0.0,
) -> dict[str, Any]:
    """One task of a sweep: the overrides, the seed and the metrics, or the error.

    `scenario` is a plain dict (``Scenario.to_dict()``); the run is
    ``Scenario.from_dict(scenario).replace(**overrides, **{"sim.seed": seed})``, with
    pop-up times jittered when ``jitter_popups > 0``. A failure of any kind (an invalid
    override, a simulation error) comes back as the row's ``error``; it never raises.
    The same arguments give the same row in any process.
    """
    from ..scenario import Scenario
    from ..simulator import simulate

    row = _blank_row(overrides, seed, None)
    with _PlannerNotes() as notes:
        try:
            sc = Scenario.from_dict(scenario, source=source)
            sc = sc.replace(**overrides, **{"sim.seed": seed})
            if jitter_popups > 0:
                sc = _jitter_popups(sc, seed, jitter_popups)
            r = simulate(sc)
            row.update(metrics(r, sc["sim.dt"] * sc["sim.record_every"]))
        except Exception as e:  # a failed run is a row with its error, not a failed sweep
            row["error"] = error_text(e)
    if notes.seen:
        row[NOTES] = notes.seen
    return row


#: The row key under which a run's warnings travel to the sweep, which gives each one
#: once (sweep/_engine.py); it never reaches the table or the file.
NOTES = "_warnings"


class _PlannerNotes(logging.Handler):
    """Holds one run's warnings instead of printing them: `seen` is a list of (what it
    is about, clearance kept or NaN, message). A narrow passage is about its passage
    (the planner says where its clearance was short, which moves with the spawn; it
    puts them in `PASSAGES`); any other warning is about its own text."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.seen: list[tuple[str, float, str]] = []
        self._log = logging.getLogger("swarmsmc")

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        self.seen.append((text, math.nan, text))

    def __enter__(self):
        from ..planning.mission import PASSAGES

        self._token = PASSAGES.set(self.seen)
        self._was = self._log.propagate
        self._log.addHandler(self)
        self._log.propagate = False
        return self

    def __exit__(self, *exc):
        from ..planning.mission import PASSAGES

        self._log.removeHandler(self)
        self._log.propagate = self._was
        PASSAGES.reset(self._token)
        return False


def error_text(e: BaseException) -> str:
    """``"Type: message"`` on one line (a sweep file holds one row per line)."""
    return " ".join(f"{type(e).__name__}: {e}".splitlines())
