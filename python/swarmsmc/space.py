"""Three dimensions (issue 27, docs/3d.md): from a ``world.dimension = 3`` scenario to a
run of the 3-D core (``_core.Simulator3``) and its :class:`~swarmsmc.Result`.

The method is the paper's, written over ``[f64; D]`` in Rust (``src/space``): Gazi's
potential (eq. 6), Khatib's (eq. 33) on the exact 3-D distances, the SGC (eqs. 8, 9)
and the sliding surface (eq. 15). The route is the planar Voronoi route around what is
too high to overfly plus the lowest climb-limited altitude profile over the rest
(:func:`swarmsmc.planning.plan3`); its vertical kinks are blended by parabolas over
``planner.turn_radius``.

:func:`swarmsmc.simulate` and :class:`swarmsmc.Simulator` hand a 3-D scenario here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import _core
from ._inert import warn_inert_keys
from ._live import CONTROLLER_KEYS, Stepping, schedule
from ._safety import warn_idle_safety
from ._space_changes import Changes
from ._space_route import _limits, _route, plan3d, smooth_profile
from ._space_shapes import _core_obstacle, obstacles3
from .errors import PlanningError
from .result import ARRAYS, Event, MinDistances, Result
from .scenario import Scenario

__all__ = ["Simulator3", "build3", "obstacles3", "plan3d", "smooth_profile"]


def _guidance(sc: Scenario, x0: np.ndarray) -> tuple[dict[str, Any], dict[str, Any], Any]:
    d = sc.resolved()
    m, model = d["mission"], d["swarm"]["model"]
    if model != "kinematic":
        guidance, meta = _route(sc)
        return guidance, meta, m["goal"]
    empty = {"waypoints": np.zeros((0, 2)), "path": np.zeros((0, 3)), "source": None}
    if m is not None and m["goal"] is not None:
        g = {"kind": "goal", "goal": m["goal"], "speed": m["speed"], "gain": m["tracking_gain"]}
        return g, empty, m["goal"]
    v = (m["v_cmd"] if m is not None else None) or [0.0, 0.0, 0.0]
    return {"kind": "constant", "v": v, "origin": x0.mean(axis=0)}, empty, None


def build3(sc: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    """The 3-D core's configuration dict and the run's metadata (route, obstacles)."""
    from .simulate import _near_miss_distance

    d = sc.resolved()
    warn_idle_safety(sc, d)
    warn_inert_keys(sc, d)
    sw, ctl, unc = d["swarm"], d["controller"], d["uncertainty"]
    n = sc.count
    x0 = np.asarray(sc.initial_positions(), dtype=float)
    guidance, meta, goal = _guidance(sc, x0)
    path = meta["path"]
    if sw["heading_deg"] is not None:
        heading = math.radians(sw["heading_deg"])
    elif len(path) >= 2:
        heading = math.atan2(path[1, 1] - path[0, 1], path[1, 0] - path[0, 0])
    else:
        heading = 0.0
    phases = np.zeros((n, 3))
    rng = np.random.default_rng([sc.seed, 1])
    for k, f in enumerate(("f1", "f2", "f3")):
        ph = unc[f]["phase"]
        phases[:, k] = rng.uniform(0, 2 * math.pi, n) if ph == "random" else float(ph)
    pot = sc.potential()
    obstacles = obstacles3(sc)
    cfg = {
        "model": sw["model"],
        "integrator": d["sim"]["integrator"],
        "dt": d["sim"]["dt"],
        "duration": d["sim"]["duration"],
        "record_every": d["sim"]["record_every"],
        "positions": x0,
        "speeds": np.full(n, float(sw["speed"])),
        "headings": np.full(n, heading),
        "gammas": np.full(n, math.radians(sw["flight_path_deg"])),
        "c1": sw["c1"],
        "c3": sw["c3"],
        "c2": pot.c2,
        "formation": np.asarray(sw["formation"]) if sw["formation"] is not None else None,
        **_limits(d),
        "f_amplitude": [unc[f]["amplitude"] for f in ("f1", "f2", "f3")],
        "f_omega": [unc[f]["omega"] for f in ("f1", "f2", "f3")],
        "phases": phases,
        "gain": ctl["gain"],
        "switching": ctl["switching"],
        "boundary_layer": ctl["boundary_layer"],
        "epsilon": ctl["epsilon"],
        "guidance": guidance,
        "goal": goal,
        "goal_tolerance": d["mission"]["goal_tolerance"] if d["mission"] else 500.0,
        # A double integrator with mission.arrival = "loiter" hovers at the goal.
        "hover": bool(d["mission"] and d["mission"]["arrival"] == "loiter"),
        "obstacles": [_core_obstacle(o) for o in obstacles],
        "failures": [(f["agent"], f["at"]) for f in d["failure"]],
        "collision_distance": d["sim"]["collision_distance"],
        "near_miss_distance": _near_miss_distance(sc),
    }
    meta["obstacles"] = obstacles
    meta["guidance"] = guidance["kind"]
    return cfg, meta


def _events(tr: dict[str, Any], labels: list[str]) -> list[Event]:
    """The core's events as :class:`Event`, in the 2-D forms (a UAV inside an obstacle is
    a "collision" with it)."""
    out = []
    for t, kind, agent, other, value, until in tr["events"]:
        a = None if agent < 0 or kind == "goal" else int(agent)
        end = None if math.isnan(until) else float(until)
        if kind == "collision":
            det = {"with": "uav", "other": int(other), "distance": value, "until": end}
        elif kind == "obstacle":
            det = {"with": "obstacle", "obstacle": int(other), "name": labels[other],
                   "distance": value, "until": end}  # fmt: skip
            kind = "collision"
        elif kind == "goal":
            # The core's goal event counts the UAVs within the tolerance, of those left.
            det = {"distance": value, "within": int(agent), "of": int(other)}
        elif kind == "popup":
            det = {"obstacle": int(other), "name": labels[other], "reshaped": bool(value)}
        else:
            det = {}
        out.append(Event(float(t), kind, a, det))
    return out


def _stats(tr: dict[str, Any], cfg: dict[str, Any], model: str) -> dict[str, Any]:
    """The per-step measurements in the 2-D names (a double integrator has one ‖u‖
    limit, counted as u1's, and no u2, u3, V_min or γ limits: those are NaN)."""
    steps = int(tr["steps"])

    def frac(k: str) -> float:
        return tr[k] / steps if steps else math.nan

    di = model == "double-integrator"
    nan_di = (lambda k: math.nan) if di else frac
    return {
        "uav_steps": steps,
        "at_u1_limit": frac("at_u1_limit"),
        "at_u2_limit": nan_di("at_u2_limit"),
        "at_u3_limit": nan_di("at_u3_limit"),
        "at_v_min": nan_di("at_v_min"),
        "at_v_max": frac("at_v_max"),
        "at_gamma_limit": nan_di("at_gamma_limit"),
        "effort": tr["effort"].tolist(),
        "chattering": tr["chattering"].tolist(),
        "danger_time": float(tr["danger_time"]),
        "near_miss_episodes": list(tr["near_miss_episodes"]),
        "near_miss_time": tr["near_miss_time"].tolist(),
        "near_miss_distance": float(cfg["near_miss_distance"]),
        "collision_distance": float(cfg["collision_distance"]),
        "sliding_layer": {
            "entered": int(tr["entered_layer"]),
            "steps_after_entry": int(tr["in_layer_steps"]),
            "steps_outside_after_entry": int(tr["left_layer"]),
            "max_after_entry": float(tr["s_max_after_entry"]),
        },
        "unlisted_collisions": 0,
        "all_within_goal_at": tr["all_within_goal_at"],
    }


class Simulator3(Changes, Stepping):
    """Step-wise access to a 3-D run (``world.dimension = 3``): ``sim.step(100)``,
    ``sim.time``, ``sim.positions`` (N, 3), :meth:`run`, :meth:`result`.
    :class:`swarmsmc.Simulator` returns one for a 3-D scenario. Changes in flight, each
    an event of the result: :meth:`fail`, :meth:`add_obstacle`, :meth:`remove_obstacle`,
    :meth:`set_obstacle_velocity`, :meth:`set_goal`, :meth:`set_controller`,
    :meth:`command`, :meth:`release`, :meth:`set_formation`. The pair kernel
    runs on one thread in 3-D: ``threads`` is accepted and has no effect."""

    __slots__ = ("_scenario", "_core", "_cfg", "_meta", "_wall", "_notes", "_controller",
                 "_paths", "_pending", "_dt")  # fmt: skip

    def __init__(self, scenario: Scenario | str, threads: int | None = None):
        if not isinstance(scenario, Scenario):
            scenario = Scenario.resolve(scenario)
        self._scenario = scenario
        if threads is not None:  # no effect in 3-D, but a wrong count is still wrong
            try:
                _core.check_threads(threads)
            except _core.ScenarioError as e:
                raise _core.ScenarioError(f"{scenario.source}: {e}") from None
        self._cfg, self._meta = build3(scenario)
        # The [[failure]] tables are applied here with the events, first at their step
        # (as in 2-D), so that a relocation at the same step plans without the UAV.
        self._cfg["failures"] = []
        try:
            self._core = _core.Simulator3(self._cfg)
        except _core.ScenarioError as e:
            raise _core.ScenarioError(f"{scenario.source}: {e}") from None
        self._wall = 0.0
        self._notes = []
        self._controller = {k: scenario[f"controller.{k}"] for k in CONTROLLER_KEYS}
        self._paths = [np.asarray(self._meta["path"], dtype=float).reshape(-1, 3)]
        self._dt = float(self._cfg["dt"])
        self._pending = schedule(scenario, self._dt)

    def __setattr__(self, name: str, value: Any) -> None:
        if name in Simulator3.__slots__ and (not hasattr(self, name) or name == "_controller"):
            object.__setattr__(self, name, value)
            return
        raise AttributeError(f"Simulator3.{name} is read-only")

    @property
    def scenario(self) -> Scenario:
        return self._scenario

    @property
    def dimension(self) -> int:
        return 3

    @property
    def time(self) -> float:
        return float(self._core.time)

    @property
    def steps_taken(self) -> int:
        return int(self._core.steps_taken)

    @property
    def done(self) -> bool:
        return bool(self._core.done)

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) ft."""
        return self._core.positions

    @property
    def velocities(self) -> np.ndarray:
        """(N, 3) ft/s."""
        return self._core.velocities

    @property
    def speeds(self) -> np.ndarray:
        return self._core.attitudes()[:, 0]

    @property
    def headings(self) -> np.ndarray:
        return self._core.attitudes()[:, 1]

    @property
    def flight_path(self) -> np.ndarray:
        """(N,) γ, rad."""
        return self._core.attitudes()[:, 2]

    @property
    def active(self) -> np.ndarray:
        return self._core.active

    @property
    def sgc(self) -> np.ndarray:
        return self._core.sgc

    @property
    def goal(self) -> np.ndarray | None:
        g = self._cfg["goal"]
        return None if g is None else np.asarray(g, dtype=float)

    @property
    def obstacles(self) -> list[dict[str, Any]]:
        return [dict(o) for o in self._meta["obstacles"]]

    def _apply_due(self) -> None:
        """The scheduled changes due at this step: failures first, then the [[event]]
        entries in file order (:func:`swarmsmc._live.schedule`)."""
        k = self._core.steps_taken
        while self._pending and self._pending[0][0] <= k:
            _, _, _, where, e = self._pending.pop(0)
            keys = {c: v for c, v in e.items() if c not in ("at", "kind") and v is not None}
            try:
                if e["kind"] == "failure":
                    self.fail(e["agent"])
                elif e["kind"] == "formation":
                    D = keys.pop("formation", None)
                    self.set_formation(D=D, **keys)
                elif e["kind"] == "relocate":
                    try:
                        self.set_goal(e["goal"])
                    except PlanningError:
                        pass  # a "replan_failed" event; the swarm flies on
                else:
                    self.set_controller(**keys)
            except _core.ScenarioError as err:
                raise type(err)(f"{self._scenario.source}: {where}.{err}") from None

    def result(self) -> Result:
        """The run so far as a :class:`Result` with (T, N, 3) arrays, ending with a frame
        at the current state (the frame the next step records, with the changes due at
        this step applied), as in 2-D."""
        if not self._core.done:
            self._apply_due()
        f, tr = self._core.frames(), self._core.trackers()
        labels = [o["label"] for o in self._meta["obstacles"]]
        goal = self.goal
        model = self._scenario["swarm.model"]
        meta = {
            "wall_time": self._wall,
            "done": self.done,
            "has_goal": goal is not None,
            "guidance": self._meta["guidance"],
            "model": model,
            "dimension": 3,
            "steps": self.steps_taken,
            "waypoints": np.asarray(self._meta["waypoints"]).tolist(),
            "route": {
                k: v
                for k, v in self._meta.items()
                if k in ("source", "overflown", "around", "min_clearance")
            },  # fmt: skip
            "stats": _stats(tr, self._cfg, model),
            "obstacles": [_plain(o) for o in self._meta["obstacles"]],
            "goal": None if goal is None else goal.tolist(),
            "paths": [p.tolist() for p in self._paths],
        }
        return Result(
            **{k: f[k] for k in ARRAYS if k != "path"},
            flight_path=f["flight_path"],
            path=_joined(self._paths),
            events=_merged(_events(tr, labels), self._notes),
            # A minimum over nothing (no other UAV, no pop-up yet) is NaN, as in 2-D.
            minima=MinDistances(
                *(_none_inf(tr[k]) for k in ("inter_uav", "known_obstacle", "popup"))
            ),
            scenario=self._scenario.to_dict(),
            meta=meta,
        )


def _none_inf(a: Any) -> np.ndarray:
    """Per-UAV minima with +inf (nothing was measured) as NaN."""
    a = np.array(a, dtype=float)
    a[np.isposinf(a)] = np.nan
    return a


def _joined(paths: list[np.ndarray]) -> np.ndarray:
    """Every path flown, in order, separated by a row of NaN."""
    rows: list[np.ndarray] = []
    for p in paths:
        if len(p):
            if rows:
                rows.append(np.full((1, 3), np.nan))
            rows.append(p)
    return np.vstack(rows) if rows else np.zeros((0, 3))


def _merged(core: list[Event], notes: list[tuple[int, Event]]) -> list[Event]:
    """The core's events with this layer's, each note after the core events it followed."""
    out: list[Event] = []
    it = iter(notes)
    note = next(it, None)
    for j, e in enumerate([*core, None]):
        while note is not None and note[0] <= j:
            out.append(note[1])
            note = next(it, None)
        if e is not None:
            out.append(e)
    return out


def _plain(o: dict[str, Any]) -> dict[str, Any]:
    """An obstacle entry as JSON takes it."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in o.items()}
