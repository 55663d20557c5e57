"""Run results: arrays, events, the Table 1 minimum distances, npz save/load."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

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


def _event_detail(kind: str, data: list[float], labels: list[str]) -> dict[str, Any]:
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
        if data[0] < 0:
            return {"with": "uav", "distance": data[1]}
        k = int(data[0])
        return {"with": "obstacle", "obstacle": k, "name": labels[k] if k < len(labels) else ""}
    if kind == "goal":
        return {"distance": data[0]}
    return {}


class MinDistances:
    """Table 1: per UAV, the smallest distance (ft) seen at any integration step to
    another UAV, to a known obstacle, and to a pop-up threat. NaN: no such obstacle."""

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
            {"uav": i + 1, **{k: float(getattr(self, k)[i]) for k in self.FIELDS}}
            for i in range(len(self))
        ]

    def __str__(self) -> str:
        head = (
            f"{'UAV':>5}  {'inter-UAV (ft)':>15}  {'known obstacle (ft)':>20}  {'pop-up (ft)':>12}"
        )
        lines = [head, "-" * len(head)]

        def f(v: float, w: int) -> str:
            return f"{'—':>{w}}" if np.isnan(v) else f"{v:>{w}.2f}"

        for i in range(len(self)):
            lines.append(
                f"{i + 1:>5}  {f(self.inter_uav[i], 15)}  {f(self.known_obstacle[i], 20)}"
                f"  {f(self.popup[i], 12)}"
            )
        return "\n".join(lines)

    __repr__ = __str__


@dataclass
class Result:
    """The outcome of :func:`swarmsmc.simulate`. Arrays have a leading time axis T."""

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

    def min_distances(self) -> MinDistances:
        """Table 1 for this run (minima over every integration step)."""
        return self.minima

    @property
    def collisions(self) -> list[Event]:
        return [e for e in self.events if e.kind == "collision"]

    @property
    def reached_goal(self) -> bool:
        return any(e.kind == "goal" for e in self.events)

    @property
    def time_to_goal(self) -> float | None:
        for e in self.events:
            if e.kind == "goal":
                return e.t
        return None

    def tracking_error(self) -> np.ndarray:
        """‖SGC − reference‖ at each recorded frame, ft."""
        return np.hypot(*(self.sgc - self.reference).T)

    def tracking_rms(self) -> float:
        e = self.tracking_error()
        return float(np.sqrt(np.mean(e**2))) if e.size else float("nan")

    def summary(self) -> str:
        """One paragraph: time to goal, collisions, tracking error."""
        n = self.positions.shape[1]
        ttg = self.time_to_goal
        if ttg is not None:
            goal = f"reached the goal at t = {ttg:.1f} s"
        elif not self.t.size:
            goal = "did not run"
        elif self.meta.get("has_goal"):
            goal = f"did not reach the goal within {self.t[-1]:.1f} s"
        else:
            goal = f"flew for {self.t[-1]:.1f} s"
        sgc_drift = float(np.hypot(*(self.sgc[-1] - self.sgc[0]))) if self.t.size else 0.0
        ncol = len(self.collisions)
        col = "no collision" if ncol == 0 else f"{ncol} collision event(s)"
        pops = sum(e.kind == "popup" for e in self.events)
        fails = sum(e.kind == "failure" for e in self.events)
        d = self.minima
        inter = np.nanmin(d.inter_uav) if np.isfinite(d.inter_uav).any() else float("nan")
        parts = [
            f"{n} UAVs {goal}, with {col}.",
            f"SGC tracking error: RMS {self.tracking_rms():.1f} ft, "
            f"max {self.tracking_error().max():.1f} ft."
            if self.t.size
            else "",
            f"Closest approach between UAVs: {inter:.1f} ft.",
        ]
        if self.meta.get("guidance") == "goal":
            parts[1] = ""
        if not self.meta.get("has_goal") and self.t.size:
            parts[1] = f"SGC drift from its start: {sgc_drift:.3g} ft."
            fin = self.positions[-1][self.active[-1]]
            if len(fin) > 1:
                dd = np.hypot(*(fin[:, None] - fin[None]).transpose(2, 0, 1))
                np.fill_diagonal(dd, np.inf)
                nn = dd.min(axis=1)
                parts.append(
                    f"Final nearest-neighbour spacing: mean {nn.mean():.1f} ft, "
                    f"min {nn.min():.1f}, max {nn.max():.1f}."
                )
        if pops:
            parts.append(f"{pops} pop-up threat(s) detected.")
        if fails:
            parts.append(f"{fails} UAV failure(s).")
        wall = self.meta.get("wall_time")
        if wall is not None:
            parts.append(f"Simulated {self.meta.get('steps', 0)} steps in {wall:.2f} s wall time.")
        return " ".join(p for p in parts if p)

    def to_html(self, path: str | Path, title: str | None = None) -> Path:
        """Writes one self-contained HTML file that replays this run offline in a
        browser (see :func:`swarmsmc.viewer.to_html`). Returns the path."""
        from .viewer import to_html

        return to_html(self, path, title=title)

    # -- persistence ------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Writes every field to a compressed .npz file."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: getattr(self, k) for k in ARRAYS}
        for k in MinDistances.FIELDS:
            arrays[f"min_{k}"] = getattr(self.minima, k)
        doc = {
            "events": [[e.t, e.kind, e.agent, e.detail] for e in self.events],
            "scenario": self.scenario,
            "meta": self.meta,
        }
        arrays["json"] = np.array(json.dumps(doc))
        np.savez_compressed(p, **arrays)
        return p

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Reads a file written by :meth:`save`."""
        from ._core import ScenarioError

        try:
            with np.load(Path(path), allow_pickle=False) as z:
                arrays = {k: z[k] for k in ARRAYS}
                minima = MinDistances(*(z[f"min_{k}"] for k in MinDistances.FIELDS))
                doc = json.loads(str(z["json"]))
        except (OSError, EOFError, KeyError, ValueError) as e:
            raise ScenarioError(
                f"{path}: not a swarmsmc result file ({type(e).__name__}: {e})"
            ) from None
        events = [Event(float(t), k, a, d) for t, k, a, d in doc["events"]]
        return cls(
            **arrays, events=events, minima=minima, scenario=doc["scenario"], meta=doc["meta"]
        )
