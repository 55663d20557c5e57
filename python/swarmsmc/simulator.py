"""Step-wise runs, and runs that change in flight.

:class:`Simulator` steps the Rust closed loop (GIL released) and changes it between
steps: obstacles added, removed or set moving, the goal relocated (the path replanned
from the SGC's position now), the formation reblended, the controller retuned, single
UAVs put under an outside acceleration command. A change scheduled in the scenario file
(``[[event]]``) goes through the same code at the same step, so the two give
bit-identical arrays.
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core
from ._live import CONTROLLER_KEYS as _CONTROLLER_KEYS
from ._live import Stepping, formation_change, merged_controller, schedule
from ._live import pair as _pair
from ._live import plain_index as _plain_index
from ._schema import DEFAULT_WORD, Nullable
from .errors import PlanningError, SimulatorBusy
from .result import ARRAYS, Event, MinDistances, Result, _event_detail
from .scenario import COMMUNICATION_FIELDS, SAFETY_FIELDS, SENSING_FIELDS, Scenario
from .simulate import build, resolved_safety

#: pyo3's messages when a call finds the core borrowed by a call in another thread.
_BORROWED = ("Already borrowed", "Already mutably borrowed")
#: Unnamed obstacles are called ``obstacle[k]``: a user's name may not take that form
#: for another k (it would collide with an unnamed obstacle's label, now or later).


def _busy() -> SimulatorBusy:
    return SimulatorBusy(
        "Simulator: busy in another thread (a step, advance or run there holds it); "
        "wait for that call to return, or give each thread its own Simulator"
    )


def _borrowed(err: BaseException) -> bool:
    return type(err) is RuntimeError and str(err) in _BORROWED


class _Guarded:
    """The core simulator, with pyo3's "Already mutably borrowed" (a call while another
    thread steps it, the GIL released) turned into :class:`SimulatorBusy`."""

    __slots__ = ("_c",)

    def __init__(self, core: Any):
        object.__setattr__(self, "_c", core)

    def __getattr__(self, name: str) -> Any:
        try:
            v = getattr(self._c, name)
        except RuntimeError as e:
            if _borrowed(e):
                raise _busy() from None
            raise
        if not callable(v):
            return v

        def call(*args: Any, **kwargs: Any) -> Any:
            try:
                return v(*args, **kwargs)
            except RuntimeError as e:
                if _borrowed(e):
                    raise _busy() from None
                raise

        return call

    def __setattr__(self, name: str, value: Any) -> None:
        try:
            setattr(self._c, name, value)
        except RuntimeError as e:
            if _borrowed(e):
                raise _busy() from None
            raise


def _label(name: Any, k: int, table: str = "obstacle") -> str:
    """The label of item `k` of `table` (obstacle, zone): `name`, or ``table[k]`` when
    it is None (a name of that form is only item k's)."""
    if name is None:
        return f"{table}[{k}]"
    if not isinstance(name, str):
        raise _core.ScenarioError(f"name: must be a string, got {name!r}")
    m = re.fullmatch(re.escape(table) + r"\[(\d+)\]", name)
    if m and int(m.group(1)) != k:
        raise _core.ScenarioError(
            f"name: {name!r} is the form of an unnamed {table}'s label ({table}[k] is "
            f"{table} k's); this one will be {table} {k}: choose another name"
        )
    return name


def _shape_kind(shape: Any) -> str:
    for cls, kind in (
        (_core.Circle, "circle"),
        (_core.Polygon, "polygon"),
        (_core.Ellipse, "ellipse"),
    ):
        if isinstance(shape, cls):
            return kind
    raise _core.ScenarioError(
        f"shape: must be a swarmsmc Circle, Polygon or Ellipse, got {type(shape).__name__}"
    )


class Simulator(Stepping):
    """Step-wise access to a run: ``sim.step(100); sim.time; sim.positions``.

    Changes in flight (each becomes an event of the result): :meth:`add_obstacle`,
    :meth:`remove_obstacle`, :meth:`set_obstacle_velocity`, :meth:`set_goal`,
    :meth:`set_formation`, :meth:`set_controller`, :meth:`command`, :meth:`release`,
    :meth:`fail`. Attributes are read-only: assigning one raises ``AttributeError``.
    """

    __slots__ = (
        "_scenario",
        "_core",
        "_meta",
        "_wall",
        "_obstacles",
        "_paths",
        "_controller",
        "_pending",
        "_dt",
        "_sensing",
        "_communication",
        "_safety",
        "_zones",
        "_notes",
        "_formation",
        "_labels",
    )

    def __new__(cls, scenario: Scenario | str, threads: int | None = None) -> Any:
        # A 3-D scenario (world.dimension = 3) runs on the 3-D core: its own class.
        sc = scenario if isinstance(scenario, Scenario) else Scenario.resolve(scenario)
        if sc.dimension == 3:
            from .space import Simulator3

            return Simulator3(sc, threads=threads)
        return super().__new__(cls)

    def __init__(self, scenario: Scenario, threads: int | None = None):
        if not isinstance(scenario, Scenario):
            scenario = Scenario.resolve(scenario)
        self._scenario = scenario
        cfg, self._meta = build(scenario)
        self._meta["guidance"] = cfg["guidance"]["kind"]
        self._dt = float(cfg["dt"])
        # Every scheduled change goes through this class's own calls, from one queue:
        # at one step, failures first ([[failure]], then failure events), then the other
        # events in file order. So a relocation at the time of a failure replans from the
        # SGC of the UAVs that remain, and an event is exactly the API call at its step.
        cfg["failures"], cfg["events"] = [], []
        try:
            self._core = _Guarded(_core.Simulator(cfg))
            if threads is not None:
                self._core.threads = threads
        except _core.ScenarioError as e:
            raise _core.ScenarioError(f"{scenario.source}: {e}") from None
        self._wall = 0.0
        self._obstacles = list(self._meta["obstacles"])
        self._labels = {o["label"]: o["index"] for o in self._obstacles}
        self._paths = [(0.0, np.asarray(self._meta["path"], dtype=float).reshape(-1, 2), {})]
        self._controller = {k: scenario[f"controller.{k}"] for k in _CONTROLLER_KEYS}
        self._sensing = dict(scenario["sensing"])
        self._communication = dict(scenario["communication"])
        self._safety = resolved_safety(scenario, scenario["safety"])
        self._zones = list(self._meta["zones"])
        self._notes: list[tuple[int, Event]] = []
        self._formation = _initial_formation(scenario)
        self._pending = schedule(scenario, self._dt)

    def __copy__(self) -> Simulator:
        raise TypeError(
            "Simulator cannot be copied (a copy would share its running core); "
            "make a new one: Simulator(sim.scenario)"
        )

    def __deepcopy__(self, memo: dict) -> Simulator:
        raise TypeError(
            "Simulator cannot be copied (its running core cannot be); "
            "make a new one: Simulator(sim.scenario)"
        )

    def __reduce_ex__(self, protocol: Any) -> Any:
        raise TypeError("Simulator cannot be pickled or copied; pickle sim.scenario instead")

    # -- state ----------------------------------------------------------------------
    @property
    def scenario(self) -> Scenario:
        """The scenario the run started from (changes in flight are in the events)."""
        return self._scenario

    @property
    def threads(self) -> int:
        """The most threads the pair kernel may use (from 64 UAVs; whether a second one
        pays is measured as the simulator runs). Results do not depend on it."""
        return self._core.threads

    @threads.setter
    def threads(self, n: int) -> None:
        self._core.threads = n

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self._core.time

    @property
    def steps_taken(self) -> int:
        return self._core.steps_taken

    @property
    def done(self) -> bool:
        """Whether the run is over (goal reached, duration used up, or no UAV left)."""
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
    def velocities(self) -> np.ndarray:
        """Inertial velocities (N, 2), ft/s, from speed and heading (0 for failed UAVs,
        whose speed is 0)."""
        return self.speeds[:, None] * np.stack([np.cos(self.headings), np.sin(self.headings)], 1)

    @property
    def active(self) -> np.ndarray:
        return np.asarray(self._core.active)

    @property
    def sgc(self) -> np.ndarray:
        """The SGC (eq. 8) of the UAVs still in the swarm (NaN if none is left)."""
        return np.asarray(self._core.sgc)

    @property
    def goal(self) -> np.ndarray | None:
        """The goal now (after any relocation)."""
        g = self._core.goal
        return None if g is None else np.asarray(g)

    @property
    def controller(self) -> dict[str, Any]:
        """The controller settings now."""
        return dict(self._controller)

    def obstacles(self) -> list[dict[str, Any]]:
        """Each obstacle now: its label, kind, shape where it is now, velocity, and
        whether it is present (appeared and not gone) and acting in the potential."""
        out = []
        for o, st in zip(self._obstacles, self._core.obstacle_states(), strict=True):
            out.append(
                {
                    "index": o["index"],
                    "label": o["label"],
                    "kind": o["kind"],
                    "shape": _translated(o["shape"], st["offset"]),
                    "velocity": st["velocity"],
                    "present": st["present"],
                    "acting": st["acting"],
                    "popup": st["popup"],
                }
            )
        return out

    def field_shapes(self) -> list:
        """The obstacles as they act in the potential now (reshaped pop-ups as
        ellipses), each at its shape's own position (see :meth:`obstacles` for motion)."""
        return self._core.field_shapes()

    # -- stepping -------------------------------------------------------------------
    def _apply_due(self) -> None:
        k = self._core.steps_taken
        while self._pending and self._pending[0][0] <= k:
            _, _, _, where, e = self._pending.pop(0)
            kind = e["kind"]
            # Not given: None; "default" (a file's None): the API's None.
            keys = {
                c: None if v == DEFAULT_WORD else v
                for c, v in e.items()
                if c not in ("at", "kind") and v is not None
            }
            try:
                if kind == "failure":
                    self.fail(e["agent"])
                elif kind == "formation":
                    D = keys.pop("formation", None)
                    self.set_formation(D=D, **keys)
                elif kind == "relocate":
                    try:
                        self.set_goal(e["goal"])
                    except PlanningError:
                        pass  # recorded as a "replan_failed" event; the swarm flies on
                elif kind == "controller":
                    self.set_controller(**keys)
                elif kind == "sensing":
                    self.set_sensing(**keys)
                elif kind == "safety":
                    self.set_safety(**keys)
                else:
                    self.set_communication(**keys)
            except _core.ScenarioError as err:
                raise type(err)(f"{self._scenario.source}: {where}.{err}") from None

    # -- changes in flight ----------------------------------------------------------
    def _ended(self) -> str | None:
        """Why the run is over (None while it runs)."""
        if not self._core.done:
            return None
        t = f"t = {self.time:.2f} s"
        if not self.active.any():
            return f"no UAV is left (at {t})"
        if self._core.steps_taken >= self._core.steps_total:
            return f"its duration is used up (at {t})"
        return f"the SGC reached the goal at {t}"

    def _live(self, what: str) -> None:
        """Refuses a change once the run is over: nothing would fly it, and an event
        that did not happen must not be recorded."""
        why = self._ended()
        if why is not None:
            raise _core.SimulationError(
                f"{what}: the run has ended ({why}); a change now would not be flown"
                + (" (set_goal can send an arrived swarm on while time remains)"
                   if why.startswith("the SGC") else "")
            )  # fmt: skip

    def fail(self, agent: int) -> None:
        """Takes UAV `agent` (0-based) out of the swarm now."""
        self._live("fail")
        self._core.fail(_plain_index(agent, "agent"))

    def _index(self, obstacle: int | str) -> int:
        if isinstance(obstacle, str):
            k = self._labels.get(obstacle)
            if k is not None:
                return k
            shown = [repr(o["label"]) for o in self._obstacles[:20]]
            more = len(self._obstacles) - len(shown)
            names = ", ".join(shown) + (f" and {more} more" if more > 0 else "") or "none"
            raise _core.ScenarioError(f"obstacle: no obstacle named {obstacle!r} (known: {names})")
        k = _plain_index(obstacle, "obstacle")
        if not 0 <= k < len(self._obstacles):
            raise _core.ScenarioError(
                f"obstacle: no obstacle {k} (there are {len(self._obstacles)})"
            )
        return k

    def add_obstacle(
        self,
        shape: Any,
        eta: float | None = None,
        influence: float | None = None,
        name: str | None = None,
        velocity: Sequence[float] = (0.0, 0.0),
    ) -> int:
        """A threat enters the potential now (eq. 33; it counts as a pop-up in Table 1).
        `shape` is a :class:`Circle`, :class:`Polygon` or :class:`Ellipse`; η and ρ0
        default to ``obstacle_defaults.popup_eta`` and ``popup_influence``. Returns its
        index (its name works too)."""
        self._live("add_obstacle")
        kind = _shape_kind(shape)
        od = self._scenario["obstacle_defaults"]
        label = _label(name, len(self._obstacles))
        if label in self._labels:
            raise _core.ScenarioError(f"name: an obstacle named {label!r} exists already")
        spec = {
            "shape": shape,
            "eta": od["popup_eta"] if eta is None else eta,
            "influence": od["popup_influence"] if influence is None else influence,
            "velocity": self._speed_checked(shape, _pair(velocity, "velocity")),
        }
        for key in ("eta", "influence"):
            v = spec[key]
            if not (isinstance(v, int | float) and not isinstance(v, bool) and 0 < v <= 1e12):
                raise _core.ScenarioError(f"{key}: must be a number in (0, 1e12], got {v!r}")
        k = self._core.add_obstacle(spec)
        self._labels[label] = k
        self._obstacles.append(
            {
                "index": k,
                "label": label,
                "kind": kind,
                "shape": shape,
                "popup": True,
                "added_at": self.time,
                "eta": spec["eta"],
                "influence": spec["influence"],
                "velocity": list(spec["velocity"]),
                "danger": None,
                "geometry": _geometry(shape),
            }
        )
        return k

    def remove_obstacle(self, obstacle: int | str) -> None:
        """Obstacle `obstacle` (index or name) leaves the potential for good."""
        self._live("remove_obstacle")
        self._core.remove_obstacle(self._index(obstacle))

    def set_obstacle_velocity(self, obstacle: int | str, velocity: Sequence[float]) -> None:
        """Obstacle `obstacle` (index or name) moves at `velocity` (ft/s) from now on.
        The Khatib push and the feed-forward follow it where it is."""
        self._live("set_obstacle_velocity")
        k = self._index(obstacle)
        v = self._speed_checked(self._obstacles[k]["shape"], _pair(velocity, "velocity"))
        self._core.set_obstacle_velocity(k, v)

    def set_formation(
        self, spacing: float | None = None, D: Any = None, blend: float = 10.0
    ) -> None:
        """A new formation: one `spacing` δ for every pair, or an N×N matrix `D` of
        δ_ij, blended over `blend` seconds (the potential moves as δ² interpolates with
        a smoothstep; the feed-forward includes the potential's own rate)."""
        self._live("set_formation")
        d = formation_change(spacing, D, blend)
        self._core.set_formation(d)
        self._formation = ("spacing", float(spacing)) if D is None else ("matrix", d["formation"])

    def set_controller(self, **settings: Any) -> None:
        """New ``[controller]`` settings from now on (``gain``, ``switching``,
        ``boundary_layer``, ``epsilon``); the others keep their values."""
        self._live("set_controller")
        merged = merged_controller(self._controller, settings, self._scenario)
        self._core.set_controller(merged)
        self._controller = merged

    @property
    def sensing(self) -> dict[str, Any]:
        """The ``[sensing]`` settings now (``range`` and ``rate`` None: unlimited, every
        step)."""
        return dict(self._sensing)

    @property
    def communication(self) -> dict[str, Any]:
        """The ``[communication]`` settings now."""
        return dict(self._communication)

    @property
    def sgc_estimates(self) -> np.ndarray:
        """Each UAV's own estimate of the SGC (N, 2); NaN for a UAV out of the swarm.
        With ``communication.sgc = "exact"`` it is the true SGC now (:attr:`sgc`).
        Under "consensus" it is the estimate each UAV formed in the last step, the one
        its control used (the next step updates it first: an estimator learns only
        when it steps); before the first step, NaN."""
        return np.asarray(self._core.sgc_estimates)

    def _decentral(self, table: str, current: dict[str, Any], settings: dict[str, Any]) -> dict:
        """`settings` merged into `current` and checked as the schema checks
        ``[table]``, naming the key; ``range`` and ``rate`` may be None (unlimited,
        every step)."""
        known = tuple(current)
        bad = [k for k in settings if k not in known]
        if bad:
            raise _core.ScenarioError(
                f"set_{table}: unknown key {bad[0]!r} (keys: {', '.join(known)})"
            )
        if not settings:
            raise _core.ScenarioError(f"set_{table}: give at least one of {', '.join(known)}")
        merged = {**current, **settings}  # (from_dict makes numpy's values plain)
        try:
            sc = self._scenario.replace(**{f"{table}.{k}": v for k, v in merged.items()})
        except _core.ScenarioError as e:
            # The caller's keys are at fault, not the file's: name the call.
            msg = str(e).removeprefix(f"{self._scenario.source}: ")
            raise _core.ScenarioError(f"set_{table}: {msg}") from None
        return dict(sc[table])

    def set_sensing(self, **settings: Any) -> None:
        """New ``[sensing]`` settings from now on (``range``, ``position_noise``,
        ``velocity_noise``, ``rate``; None restores an unlimited range or every-step
        sampling); the others keep their values. The next step takes a fresh sample."""
        self._live("set_sensing")
        _no_nulls("sensing", settings, "an unlimited range or every step")
        merged = self._decentral("sensing", self._sensing, settings)
        self._core.set_sensing(merged)
        self._sensing = merged

    def set_communication(self, **settings: Any) -> None:
        """New ``[communication]`` settings from now on (``sgc``, ``range``, ``latency``,
        ``loss``, ``rate``, and the estimator's ``leak``, ``kp``, ``ki``); the others keep
        their values. Switching ``sgc`` to "consensus" starts every UAV's estimator
        afresh from what it senses; messages in flight are kept."""
        self._live("set_communication")
        _no_nulls("communication", settings, "unlimited links or every step")
        merged = self._decentral("communication", self._communication, settings)
        self._core.set_communication(merged)
        self._communication = merged

    @property
    def safety(self) -> dict[str, Any]:
        """The ``[safety]`` settings now (``distance`` resolved)."""
        return dict(self._safety)

    def set_safety(self, **settings: Any) -> None:
        """New ``[safety]`` settings from now on (``filter`` "none" or "cbf",
        ``distance``, ``obstacle_distance``, ``gain``, ``commanded``); the others keep
        their values. ``distance=None`` restores sim.near_miss_distance. A UAV under
        :meth:`command` is filtered too unless ``commanded=False``. Turning the filter
        off ends any run of infeasible steps going on."""
        self._live("set_safety")
        _no_nulls("safety", settings, "sim.near_miss_distance")
        current = {k: v for k, v in self._safety.items()}
        merged = self._decentral("safety", current, settings)
        merged = resolved_safety(self._scenario, merged)
        if merged["filter"] == "cbf" and self._scenario["swarm.model"] == "kinematic":
            raise _core.ScenarioError(
                'set_safety: filter="cbf" needs swarm.model = "point-mass" or '
                '"double-integrator" (the kinematic swarm of eq. 9 has no acceleration)'
            )
        self._core.set_safety(merged)
        self._safety = merged

    def add_zone(
        self,
        shape: Any,
        effect: str,
        position_noise: float | None = None,
        velocity: Sequence[float] = (0.0, 0.0),
        name: str | None = None,
    ) -> int:
        """An area that jams links (``effect="jamming"``) or denies GPS
        (``"gps_denied"``, with ``position_noise`` ft, default 100) acts from now on; it
        pushes nothing. `shape` is where it is now; it moves at `velocity`. Returns its
        index (its name works too)."""
        self._live("add_zone")
        kind = _shape_kind(shape)
        if effect not in ("jamming", "gps_denied"):
            raise _core.ScenarioError(f'effect: must be "jamming" or "gps_denied", got {effect!r}')
        if position_noise is not None and effect != "gps_denied":
            raise _core.ScenarioError('position_noise: only applies to effect="gps_denied"')
        label = _label(name, len(self._zones), "zone")
        if any(z["label"] == label for z in self._zones):
            raise _core.ScenarioError(f"name: a zone named {label!r} exists already")
        if position_noise is not None:
            v = position_noise
            if not (isinstance(v, int | float) and not isinstance(v, bool) and 0 <= v <= 1e9):
                raise _core.ScenarioError(
                    f"position_noise: must be a number in [0, 1e9], got {v!r}"
                )
        spec = {
            "shape": shape,
            "effect": effect,
            "position_noise": position_noise,
            "velocity": _pair(velocity, "velocity"),
        }
        k = self._core.add_zone(spec)
        self._zones.append(
            {
                "index": k,
                "label": label,
                "kind": kind,
                "effect": effect,
                "shape": shape,
                "added_at": self.time,
                "velocity": list(spec["velocity"]),
                "position_noise": position_noise,
                "geometry": _geometry(shape),
            }
        )
        return k

    def remove_zone(self, zone: int | str) -> None:
        """Zone `zone` (index or name) stops acting for good."""
        self._live("remove_zone")
        if isinstance(zone, str):
            k = next((z["index"] for z in self._zones if z["label"] == zone), None)
            if k is None:
                names = ", ".join(repr(z["label"]) for z in self._zones) or "none"
                raise _core.ScenarioError(f"zone: no zone named {zone!r} (known: {names})")
        else:
            k = _plain_index(zone, "zone")
        self._core.remove_zone(k)

    def command(self, agent: int, accel: Sequence[float]) -> None:
        """UAV `agent` tracks the inertial acceleration `accel` (ft/s²) through its own
        sliding-mode controller, within the vehicle's limits, until :meth:`release`.
        Call it again to change the acceleration (only the first call is an event)."""
        self._live("command")
        self._core.command(_plain_index(agent, "agent"), _pair(accel, "accel"))

    def release(self, agent: int) -> None:
        """UAV `agent` goes back under the swarm law."""
        self._live("release")
        self._core.release(_plain_index(agent, "agent"))

    def set_goal(self, goal: Sequence[float]) -> float:
        """Relocation: the swarm heads for `goal` along a path replanned now from the
        SGC's position, around the obstacles known now (known ones, and threats that
        have appeared and not left; moving ones are left to the potential). Returns the
        planning time in ms."""
        why = self._ended()
        if why is not None and not why.startswith("the SGC"):
            self._live("set_goal")
        g = _pair(goal, "goal")
        if max(abs(g[0]), abs(g[1])) > 1e12:
            raise _core.ScenarioError(f"goal: coordinates are limited to ±1e12 ft, got {g}")
        start = self.sgc
        if not np.isfinite(start).all():
            raise _core.SimulationError(f"t = {self.time:.4f} s: no UAV left to relocate")
        t0 = time.perf_counter()
        try:
            wp, path, info = self._replan(start, np.asarray(g))
        except PlanningError as err:
            # The swarm flies on along the path it has; the run records why.
            reason = str(err).removeprefix(f"{self._scenario.source}: ")
            self._note("replan_failed", {"goal": list(g), "reason": reason})
            raise PlanningError(
                f"goal: cannot relocate to {g} at t = {self.time:.2f} s: {reason} (the "
                "swarm flies on along its current path; recorded as a replan_failed event)"
            ) from None
        except _core.ScenarioError as err:
            raise type(err)(f"goal: cannot relocate to {g}: {err}") from None
        ms = (time.perf_counter() - t0) * 1e3
        self._core.relocate(g, wp, self._scenario["planner.turn_radius"])
        self._paths.append((self.time, path, {**info, "plan_ms": ms}))
        return ms

    def _note(self, kind: str, detail: dict[str, Any]) -> None:
        """An event of the Python layer, placed after the core's events so far."""
        self._notes.append((self._core.event_count, Event(self.time, kind, None, detail)))

    def half_width(self) -> float:
        """Half the swarm's width now, ft, as a replan counts its clearances from: the
        larger of the active UAVs' farthest distance from their SGC now and the
        equilibrium half-width of the formation in force (the target of a blend) for
        the UAVs still in the swarm."""
        from .planning.mission import equilibrium_half_width

        act = self.active
        x = self.positions[act]
        now = float(np.hypot(*(x - x.mean(axis=0)).T).max()) if len(x) > 1 else 0.0
        sw = self._scenario["swarm"]
        kind, value = self._formation
        if kind == "matrix":
            d = np.asarray(value, dtype=float)[np.ix_(act, act)]
            pot = _core.SwarmPotential.formation(d, sw["c1"], sw["c3"]) if len(d) > 1 else None
        elif kind == "spacing":
            pot = _core.SwarmPotential.with_spacing(value, sw["c1"], sw["c3"])
        else:
            pot = self._scenario.potential()
        eq = equilibrium_half_width(pot, int(act.sum())) if pot is not None else 0.0
        return max(now, eq)

    def _replan(self, start: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        sc = self._scenario
        if sc["swarm.model"] == "kinematic":
            return np.vstack([start, goal]), np.vstack([start, goal]), {}
        known = []
        for o, st in zip(self._obstacles, self._core.obstacle_states(), strict=True):
            if st["present"] and st["velocity"] == (0.0, 0.0):
                shape = _translated(o["shape"], st["offset"])
                known.append({**o, "popup": False, "moving": False, "shape": shape})
        from .planning import plan  # scipy: only when a relocation plans

        rp = plan(sc, start=start, goal=goal, obstacles=known, half_width=self.half_width())
        keep = ("clearance", "danger_clearance", "half_width", "warnings", "cached")
        return rp.waypoints, rp.path, {k: rp.meta[k] for k in keep if k in rp.meta}

    # -- results --------------------------------------------------------------------
    def result(self) -> Result:
        """The run so far, as a :class:`Result`, ending with a frame at the current state
        (the frame the next step records, with the changes due at this step applied)."""
        if not self._core.done:
            self._apply_due()
        snap = self._core.snapshot()
        r = snap.recorded()
        labels = [o["label"] for o in self._obstacles]
        zones = [z["label"] for z in self._zones]
        core_events = [
            Event(t, kind, agent, _event_detail(kind, data, labels, zones))
            for (t, kind, agent, data) in snap.events()
        ]
        events = []
        notes = iter(self._notes)
        note = next(notes, None)
        for j, e in enumerate([*core_events, None]):
            while note is not None and note[0] <= j:
                events.append(note[1])
                note = next(notes, None)
            if e is not None:
                events.append(e)
        mins = snap.min_distances()
        stats = {
            k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in snap.stats().items()
        }
        meta = {
            "wall_time": self._wall,
            "done": bool(self._core.done),
            "has_goal": self.goal is not None,
            "guidance": self._meta["guidance"],
            "model": self._scenario["swarm.model"],
            "steps": self._core.steps_taken,
            "waypoints": np.asarray(self._meta["waypoints"]).tolist(),
            "paths": [{"t": t, "points": p.tolist(), **info} for t, p, info in self._paths],
            "stats": stats,
            "obstacles": [
                {k: v for k, v in o.items() if k not in ("shape", "danger")}
                for o in self._obstacles
            ],
            "zones": [
                {**{k: v for k, v in z.items() if k != "shape"}, "geometry": _geometry(z["shape"])}
                for z in self._zones
            ],
            "sensing": dict(self._sensing),
            "communication": dict(self._communication),
            "safety": dict(self._safety),
        }
        return Result(
            **{k: r[k] for k in ARRAYS if k != "path"},
            sgc_estimates=r["sgc_estimates"],
            components=r["components"],
            nominal_controls=r.get("nominal_controls"),
            safety=r.get("safety"),
            path=_joined(p for _, p, _ in self._paths),
            events=events,
            minima=MinDistances(mins["inter_uav"], mins["known_obstacle"], mins["popup"]),
            scenario=self._scenario.to_dict(),
            meta=meta,
        )


def _no_nulls(table: str, settings: dict[str, Any], means: str) -> None:
    """A ScenarioError for a None given to a key of `table` where None has no meaning (it
    would silently restore the default): the keys that take None are the schema's
    nullable ones (a file writes them "default")."""
    allowed = [k for k, spec in FIELDS[table].items() if isinstance(spec, Nullable)]
    nulls = [k for k, v in settings.items() if v is None and k not in allowed]
    if nulls:
        only = " or ".join(f"{k}=None" for k in allowed)
        raise _core.ScenarioError(
            f"set_{table}: {nulls[0]}=None: give a value (only {only} has a meaning: {means})"
        )


#: The tables that set_sensing, set_communication and set_safety change.
FIELDS = {"sensing": SENSING_FIELDS, "communication": COMMUNICATION_FIELDS, "safety": SAFETY_FIELDS}


def _initial_formation(sc: Scenario) -> tuple[str, Any]:
    """The formation at the start: ("scenario", None) for the scenario's own potential
    (its c2, spacing, δ_ij matrix or lattice), until a formation change."""
    sw = sc["swarm"]
    if sw["potential"] != "lattice" and sw["formation"] is not None:
        return ("matrix", np.asarray(sw["formation"], dtype=float))
    return ("scenario", None)


def _joined(paths) -> np.ndarray:
    """Every path flown, in order, separated by a row of NaN (matplotlib breaks lines there)."""
    rows: list[np.ndarray] = []
    for p in paths:
        if not len(p):
            continue
        if rows:
            rows.append(np.full((1, 2), np.nan))
        rows.append(np.asarray(p, dtype=float).reshape(-1, 2))
    return np.vstack(rows) if rows else np.zeros((0, 2))


def _geometry(shape: Any) -> dict[str, Any]:
    """A shape as plain numbers (for the result's metadata)."""
    if isinstance(shape, _core.Circle):
        return {"center": list(shape.center), "radius": shape.radius}
    if isinstance(shape, _core.Ellipse):
        return {
            "center": list(shape.center),
            "semi_axes": list(shape.semi_axes),
            "angle": shape.angle,
        }
    return {"vertices": np.asarray(shape.vertices).tolist()}


def _translated(shape: Any, offset: Sequence[float]) -> Any:
    """`shape` moved by `offset` (the same object when the offset is zero)."""
    dx, dy = float(offset[0]), float(offset[1])
    if dx == 0.0 and dy == 0.0:
        return shape
    if isinstance(shape, _core.Circle):
        c = shape.center
        return _core.Circle((c[0] + dx, c[1] + dy), shape.radius)
    if isinstance(shape, _core.Ellipse):
        c = shape.center
        return _core.Ellipse((c[0] + dx, c[1] + dy), shape.semi_axes, shape.angle)
    return _core.Polygon(np.asarray(shape.vertices) + (dx, dy))


def simulate(
    scenario: Scenario | str, progress: bool = False, threads: int | None = None
) -> Result:
    """Runs a scenario (or a built-in name / TOML path) to the end, in Rust.

    `threads` is the most threads the pair kernel may use (default: the
    ``SWARMSMC_THREADS`` environment variable, else the machine's cores); from 64 UAVs
    the simulator times whether a second one pays. Results are bit-identical whatever
    the thread count.
    """
    sc = scenario if isinstance(scenario, Scenario) else Scenario.resolve(scenario)
    return Simulator(sc, threads=threads).run(progress=progress)
