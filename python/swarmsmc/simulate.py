"""Running scenarios: reference path, the core configuration, the Rust loop in chunks."""

from __future__ import annotations

import math
import operator
import time
from typing import Any

import numpy as np

from . import _core
from .result import ARRAYS, Event, MinDistances, Result, _event_detail
from .scenario import Scenario


def _known_shapes(sc: Scenario) -> tuple[list, list, list[str]]:
    hard, soft, names = [], [], []
    for o in sc.obstacles():
        if o["popup"]:
            continue
        hard.append(o["shape"])
        names.append(o["label"])
        if o["danger"] is not None:
            soft.append(o["danger"])
    return hard, soft, names


def plan_path(
    sc: Scenario, start: Any = None, goal: Any = None, obstacles: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """The SGC's reference path: ``(waypoints (K,2), smoothed path (M,2))``.

    From ``start`` to ``goal`` (default: ``mission.start`` and ``mission.goal``) around
    ``obstacles`` (default: the scenario's; dicts as :meth:`Scenario.obstacles` returns,
    pop-ups skipped), so that a run can replan from where the swarm is. Given
    ``mission.waypoints`` are used as they are (start and goal added at the ends) when
    all three are defaults; otherwise the path is planned with a Voronoi roadmap and A*
    (:func:`swarmsmc.planning.plan`, cached). Corners are rounded to
    ``planner.turn_radius``.
    """
    wp, path, _ = _plan(sc, start, goal, obstacles)
    return wp, path


def _plan(
    sc: Scenario, start: Any = None, goal: Any = None, obstacles: Any = None
) -> tuple[np.ndarray, np.ndarray, Any]:
    from .planning import plan

    rp = plan(sc, start, goal, obstacles)
    return rp.waypoints, rp.path, rp.route


def build(sc: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    """The core configuration dict and the run's metadata (path, obstacles)."""
    d = sc.resolved()
    sw, m, veh, ctl, unc = d["swarm"], d["mission"], d["vehicle"], d["controller"], d["uncertainty"]
    n = sc.count
    x0 = sc.initial_positions()
    g = sc.g
    model = sw["model"]
    path = np.zeros((0, 2))
    waypoints = np.zeros((0, 2))
    if model == "point-mass":
        waypoints, path, _ = _plan(sc)
        guidance = {
            "kind": "path",
            "waypoints": waypoints,
            "turn_radius": d["planner"]["turn_radius"],
            "speed": m["speed"],
            "gain": m["tracking_gain"],
            "max_correction": m["max_correction"],
        }
        goal = m["goal"]
    elif m is not None and m["goal"] is not None:
        guidance = {
            "kind": "goal",
            "goal": m["goal"],
            "speed": m["speed"],
            "gain": m["tracking_gain"],
        }
        goal = m["goal"]
    else:
        v = (m["v_cmd"] if m is not None else None) or [0.0, 0.0]
        guidance = {"kind": "constant", "v": v, "origin": x0.mean(axis=0)}
        goal = None
    if sw["heading_deg"] is not None:
        heading = math.radians(sw["heading_deg"])
    elif len(path) >= 2:
        dx, dy = path[1] - path[0]
        heading = math.atan2(dy, dx)
    else:
        heading = 0.0
    phases = np.zeros((n, 2))
    rng = np.random.default_rng([sc.seed, 1])
    for k, f in enumerate(("f1", "f2")):
        ph = unc[f]["phase"]
        phases[:, k] = rng.uniform(0, 2 * math.pi, n) if ph == "random" else float(ph)
    pot = sc.potential()
    obstacles = sc.obstacles()
    cfg = {
        "model": model,
        "integrator": d["sim"]["integrator"],
        "dt": d["sim"]["dt"],
        "duration": d["sim"]["duration"],
        "record_every": d["sim"]["record_every"],
        "positions": x0,
        "speeds": np.full(n, sw["speed"]),
        "headings": np.full(n, heading),
        "c1": sw["c1"],
        "c3": sw["c3"],
        "c2": pot.c2,
        "formation": np.asarray(sw["formation"]) if sw["formation"] is not None else None,
        "v_min": veh["speed_range"][0],
        "v_max": veh["speed_range"][1],
        "u1_max": veh["u1_max_g"] * g,
        "u2_max": veh["u2_max_g"] * g,
        "f_amplitude": [unc["f1"]["amplitude"], unc["f2"]["amplitude"]],
        "f_omega": [unc["f1"]["omega"], unc["f2"]["omega"]],
        "phases": phases,
        "gain": ctl["gain"],
        "switching": ctl["switching"],
        "boundary_layer": ctl["boundary_layer"],
        "epsilon": ctl["epsilon"],
        "guidance": guidance,
        "goal": goal,
        "goal_tolerance": m["goal_tolerance"] if m is not None else 500.0,
        "obstacles": [
            {
                "shape": o["shape"],
                "eta": o["eta"],
                "influence": o["influence"],
                "appear_at": o["appear_at"],
                "detect_range": o["detect_range"],
                "reshape": o["reshape"],
            }
            for o in obstacles
        ],
        "failures": [(f["agent"], f["at"]) for f in d["failure"]],
        "collision_distance": 1.0,
    }
    meta = {"waypoints": waypoints, "path": path, "obstacles": obstacles}
    return cfg, meta


class Simulator:
    """Step-wise access to a run: ``sim.step(100); sim.time; sim.positions``."""

    def __init__(self, scenario: Scenario, threads: int | None = None):
        self.scenario = scenario
        cfg, self._meta = build(scenario)
        self._has_goal = cfg["goal"] is not None
        self._guidance = cfg["guidance"]["kind"]
        try:
            self._core = _core.Simulator(cfg)
        except _core.ScenarioError as e:
            raise _core.ScenarioError(f"{scenario.source}: {e}") from None
        if threads is not None:
            self._core.threads = threads
        self._wall = 0.0

    @property
    def threads(self) -> int:
        """Threads of the pair kernel for large swarms (results do not depend on it)."""
        return self._core.threads

    @threads.setter
    def threads(self, n: int) -> None:
        self._core.threads = n

    def step(self, n: int = 1) -> int:
        """Advances up to `n` steps; returns the steps taken (fewer once the run ends)."""
        t0 = time.perf_counter()
        k = self._core.step(operator.index(n))
        self._wall += time.perf_counter() - t0
        return k

    def run(self, progress: bool = False, chunk: int | None = None) -> Result:
        """Runs to the end (goal or duration) and returns the :class:`Result`.

        The loop runs in Rust with the GIL released, in chunks; between chunks Python
        handles Ctrl-C and updates the progress bar (simulated seconds).
        """
        total = self._core.steps_total
        adaptive = chunk is None
        chunk = chunk or 1000
        bar = None
        if progress:
            from tqdm.auto import tqdm

            dt = self.scenario["sim.dt"]
            bar = tqdm(total=round(total * dt, 2), unit="s", desc=self.scenario.name, leave=False)
        try:
            while not self._core.done:
                before = self._core.time
                t0 = time.perf_counter()
                self.step(chunk)
                if adaptive:
                    # About 0.1 s of simulation between progress updates.
                    el = time.perf_counter() - t0
                    chunk = int(min(max(chunk * 0.1 / el, 100), 10**8)) if el > 0 else chunk * 2
                if bar is not None:
                    bar.update(round(self._core.time - before, 2))
        finally:
            if bar is not None:
                bar.close()
        return self.result()

    def fail(self, agent: int) -> None:
        """Takes UAV `agent` out of the swarm now."""
        self._core.fail(agent)

    @property
    def time(self) -> float:
        return self._core.time

    @property
    def done(self) -> bool:
        return self._core.done

    @property
    def positions(self) -> np.ndarray:
        return self._core.positions

    @property
    def speeds(self) -> np.ndarray:
        return self._core.speeds

    @property
    def headings(self) -> np.ndarray:
        return self._core.headings

    @property
    def active(self) -> np.ndarray:
        return np.asarray(self._core.active)

    def field_shapes(self) -> list:
        """The obstacles as they act in the potential now (reshaped pop-ups as ellipses)."""
        return self._core.field_shapes()

    def result(self) -> Result:
        """The run so far, as a :class:`Result`."""
        r = self._core.recorded()
        labels = [o["label"] for o in self._meta["obstacles"]]
        events = [
            Event(t, kind, agent, _event_detail(kind, data, labels))
            for (t, kind, agent, data) in self._core.events()
        ]
        mins = self._core.min_distances()
        meta = {
            "wall_time": self._wall,
            "has_goal": self._has_goal,
            "guidance": self._guidance,
            "steps": self._core.steps_taken,
            "waypoints": np.asarray(self._meta["waypoints"]).tolist(),
            "obstacles": [
                {k: v for k, v in o.items() if k not in ("shape", "danger")}
                for o in self._meta["obstacles"]
            ],
        }
        return Result(
            **{k: r[k] for k in ARRAYS if k != "path"},
            path=np.asarray(self._meta["path"], dtype=float).reshape(-1, 2),
            events=events,
            minima=MinDistances(mins["inter_uav"], mins["known_obstacle"], mins["popup"]),
            scenario=self.scenario.to_dict(),
            meta=meta,
        )


def simulate(
    scenario: Scenario | str, progress: bool = False, threads: int | None = None
) -> Result:
    """Runs a scenario (or a built-in name / TOML path) to the end, in Rust.

    `threads` sets the pair kernel's threads for large swarms (default: the
    ``SWARMSMC_THREADS`` environment variable, else the machine's cores). Results are
    bit-identical whatever the thread count.
    """
    sc = scenario if isinstance(scenario, Scenario) else Scenario.resolve(scenario)
    return Simulator(sc, threads=threads).run(progress=progress)
