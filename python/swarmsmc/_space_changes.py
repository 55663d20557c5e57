"""Changing a 3-D run in flight (issue 27): the methods of
:class:`swarmsmc.space.Simulator3` that add, remove and move obstacles, relocate the goal,
change the controller and command a UAV. Each is an event of the result, in the 2-D forms
(docs/runtime.md); [[event]] entries of kinds failure, relocate, formation and
controller call them at their step (failures first, then the others in file order)."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _core
from ._live import formation_change, merged_controller, triple
from ._space_route import plan3d, planned_guidance
from ._space_shapes import _core_obstacle, shape3_of
from .errors import PlanningError
from .result import Event

#: The [controller] keys set_controller takes.


def _footprint_table(shape: Any) -> dict[str, Any]:
    """A 2-D core shape as the scenario's table."""
    if isinstance(shape, _core.Circle):
        return {"kind": "circle", "center": list(shape.center), "radius": shape.radius}
    if isinstance(shape, _core.Ellipse):
        return {
            "kind": "ellipse",
            "center": list(shape.center),
            "semi_axes": list(shape.semi_axes),
            "angle_deg": math.degrees(shape.angle),
        }
    if isinstance(shape, _core.Polygon):
        return {"kind": "polygon", "vertices": np.asarray(shape.vertices).tolist()}
    raise _core.ScenarioError(
        f"shape: a prism's shape is a Circle, Polygon or Ellipse, got {shape!r}"
    )


def obstacle_table(shape: Any) -> dict[str, Any]:
    """A 3-D shape (:class:`swarmsmc.Sphere`, ``Cuboid``, ``Cylinder``, ``Prism``) as the
    scenario's obstacle table."""
    if isinstance(shape, _core.Sphere):
        return {"kind": "sphere", "center": list(shape.center), "radius": shape.radius}
    if isinstance(shape, _core.Cuboid):
        return {"kind": "cuboid", "center": list(shape.center), "size": list(shape.size),
                "angle_deg": shape.angle_deg}  # fmt: skip
    if isinstance(shape, _core.Cylinder):
        return {"kind": "cylinder", "center": list(shape.center), "radius": shape.radius,
                "floor": shape.floor, "ceiling": shape.ceiling}  # fmt: skip
    if isinstance(shape, _core.Prism):
        return {"kind": "prism", "shape": _footprint_table(shape.shape), "floor": shape.floor,
                "ceiling": shape.ceiling}  # fmt: skip
    raise _core.ScenarioError(
        f"shape: in 3-D, a Sphere, Cuboid, Cylinder or Prism, got {type(shape).__name__}"
    )


class Changes:
    """The in-flight API; mixed into :class:`swarmsmc.space.Simulator3`."""

    _core: Any
    _cfg: dict[str, Any]
    _meta: dict[str, Any]
    _notes: list[tuple[int, Event]]
    _controller: dict[str, Any]

    def _note(self, kind: str, agent: int | None, detail: dict[str, Any]) -> None:
        """An event of this layer, after the core's events so far."""
        self._notes.append((self._core.event_count, Event(self.time, kind, agent, detail)))

    def _live(self, what: str) -> None:
        if self._core.done:
            raise _core.SimulationError(f"{what}: the run is over at t = {self.time:.2f} s")

    def _index(self, obstacle: int | str) -> int:
        obs = self._meta["obstacles"]
        if isinstance(obstacle, str):
            for o in obs:
                if o["label"] == obstacle:
                    return int(o["index"])
            raise _core.ScenarioError(f"obstacle: no obstacle named {obstacle!r}")
        if isinstance(obstacle, bool) or not isinstance(obstacle, int | np.integer):
            raise _core.ScenarioError(f"obstacle: an index or a name, got {obstacle!r}")
        if not 0 <= int(obstacle) < len(obs):
            raise _core.ScenarioError(f"obstacle: must be in [0, {len(obs)}), got {obstacle}")
        return int(obstacle)

    def fail(self, agent: int) -> None:
        """UAV `agent` drops out of the swarm now (a "failure" event)."""
        self._live("fail")
        self._core.fail(_agent(agent))

    def add_obstacle(
        self,
        shape: Any,
        eta: float | None = None,
        influence: float | None = None,
        name: str | None = None,
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> int:
        """A threat enters the potential now (it counts as a pop-up in Table 1): a
        :class:`swarmsmc.Sphere`, ``Cuboid``, ``Cylinder`` or ``Prism``; η and ρ0 default
        to ``obstacle_defaults.popup_eta`` and ``popup_influence``. Returns its index."""
        self._live("add_obstacle")
        od = self._scenario["obstacle_defaults"]
        k = len(self._meta["obstacles"])
        label = name or f"obstacle[{k}]"
        if any(o["label"] == label for o in self._meta["obstacles"]):
            raise _core.ScenarioError(f"name: an obstacle named {label!r} exists already")
        v = self._speed_checked(shape, triple(velocity, "velocity"))
        # "moving": whether it moves now (a relocation leaves a moving one to the
        # potential, and plans around a fixed one, as in 2-D).
        entry = {**obstacle_table(shape), "index": k, "label": label, "name": label,
                 "popup": True, "moving": any(v), "added_at": self.time,
                 "eta": od["popup_eta"] if eta is None else eta,
                 "influence": od["popup_influence"] if influence is None else influence,
                 "velocity": v}  # fmt: skip
        for key in ("eta", "influence"):
            v = entry[key]
            if not (isinstance(v, int | float) and not isinstance(v, bool) and 0 < v <= 1e12):
                raise _core.ScenarioError(f"{key}: must be a number in (0, 1e12], got {v!r}")
        self._core.add_obstacle({**_core_obstacle(entry), "appear_at": None})
        self._meta["obstacles"].append(entry)
        self._note("obstacle", None, {"obstacle": k, "name": label, "action": "added",
                                      "center": _center(entry)})  # fmt: skip
        return k

    def remove_obstacle(self, obstacle: int | str) -> None:
        """Obstacle `obstacle` (index or name) leaves the potential for good."""
        self._live("remove_obstacle")
        k = self._index(obstacle)
        self._core.remove_obstacle(k)
        label = self._meta["obstacles"][k]["label"]
        self._note("obstacle", None, {"obstacle": k, "name": label, "action": "removed"})

    def set_obstacle_velocity(self, obstacle: int | str, velocity: Sequence[float]) -> None:
        """Obstacle `obstacle` moves at `velocity` [vx, vy, vz] (ft/s) from now on."""
        self._live("set_obstacle_velocity")
        k = self._index(obstacle)
        v = self._speed_checked(shape3_of(self._meta["obstacles"][k]), triple(velocity, "velocity"))
        self._core.set_obstacle_velocity(k, v)
        o = self._meta["obstacles"][k]
        o["moving"] = any(v)  # a moving one is left to the potential by a relocation
        label = o["label"]
        self._note("obstacle", None, {"obstacle": k, "name": label, "action": "velocity",
                                      "velocity": v})  # fmt: skip

    def set_formation(
        self, spacing: float | None = None, D: Any = None, blend: float = 10.0
    ) -> None:
        """A new formation: one `spacing` δ for every pair, or an N×N matrix `D` of δ_ij,
        blended over `blend` seconds (δ² interpolates with a smoothstep; the
        feed-forward includes the potential's own rate), as in 2-D."""
        self._live("set_formation")
        self._core.set_formation(formation_change(spacing, D, blend))
        delta = None if spacing is None else float(spacing)
        self._note("formation", None, {"blend": float(blend), "spacing": delta})

    def set_controller(self, **settings: Any) -> None:
        """New ``[controller]`` settings from now on (``gain``, ``switching``,
        ``boundary_layer``, ``epsilon``); the others keep their values."""
        self._live("set_controller")
        merged = merged_controller(self._controller, settings, self._scenario)
        self._core.set_controller(merged)
        self._controller = merged
        self._note("controller", None, dict(merged))

    def command(self, agent: int, accel: Sequence[float]) -> None:
        """UAV `agent` tracks the inertial acceleration `accel` [ax, ay, az] (ft/s²)
        through its own sliding-mode controller, within its limits, until
        :meth:`release` (only the first call is an event)."""
        self._live("command")
        a = triple(accel, "accel")
        if self._core.command(_agent(agent), a):
            self._note("command", int(agent), {"engaged": True, "accel": a})

    def release(self, agent: int) -> None:
        """UAV `agent` goes back under the swarm law."""
        self._live("release")
        if self._core.release(_agent(agent)):
            self._note("command", int(agent), {"engaged": False})

    def set_goal(self, goal: Sequence[float]) -> float:
        """Relocation: the swarm heads for `goal` [x, y, z] along a route replanned now
        from the SGC, around and over the obstacles known now (fixed ones present now).
        Returns the planning time in ms. A route that cannot be planned is a
        PlanningError, recorded as a "replan_failed" event; the swarm flies on."""
        if self._core.done and any(n.kind == "goal" for n in self.result().events):
            raise _core.SimulationError(
                f"set_goal: the run is over at t = {self.time:.2f} s (the SGC reached the "
                "goal); in 3-D a relocation after the arrival does not continue the run yet "
                "(in 2-D it does): set the next goal before the SGC reaches this one"
            )
        self._live("set_goal")
        g = triple(goal, "goal")
        start = self._core.sgc
        if not np.isfinite(start).all():
            raise _core.SimulationError(f"t = {self.time:.4f} s: no UAV left to relocate")
        t0 = time.perf_counter()
        known = [o for o in self._present() if not o["moving"]]
        try:
            plan = plan3d(self._scenario, start=start, goal=g, obstacles=known)
        except PlanningError as err:
            reason = str(err).removeprefix(f"{self._scenario.source}: ")
            self._note("replan_failed", None, {"goal": g, "reason": reason})
            raise PlanningError(
                f"goal: cannot relocate to {g} at t = {self.time:.2f} s: {reason} (the swarm "
                "flies on along its current path; recorded as a replan_failed event)"
            ) from None
        guidance, meta = planned_guidance(self._scenario, plan)
        if "v_start" in guidance:  # a double integrator starts the new path at its speed
            v = np.linalg.norm(self._core.velocities[self._core.active], axis=1)
            guidance["v_start"] = float(min(v.mean() if v.size else 0.0, guidance["speed"]))
        self._core.set_goal(g, guidance)
        self._cfg["goal"] = g
        self._paths.append(meta["path"])
        self._note("relocate", None, {"goal": g})
        return (time.perf_counter() - t0) * 1e3

    def _present(self) -> list[dict[str, Any]]:
        """The obstacles acting now, where they are (moved by their motion so far)."""
        out = []
        for o in self._meta["obstacles"]:
            k = o["index"]
            off = self._core.obstacle_offset(k)
            removed = any(
                n.kind == "obstacle" and n.detail.get("obstacle") == k
                and n.detail.get("action") == "removed" for _, n in self._notes
            )  # fmt: skip
            if removed or (o.get("appear_at") is not None and o["appear_at"] > self.time):
                continue
            out.append({**moved(o, off), "popup": False})
        return out


def _agent(agent: Any) -> int:
    if isinstance(agent, bool) or not isinstance(agent, int | np.integer) or agent < 0:
        raise _core.ScenarioError(f"agent: must be an index ≥ 0, got {agent!r}")
    return int(agent)


def _center(o: dict[str, Any]) -> list[float]:
    if o["kind"] == "prism":
        sh = o["shape"]
        return list(sh["center"]) if "center" in sh else np.mean(sh["vertices"], axis=0).tolist()
    return list(o["center"])


def moved(o: dict[str, Any], off: np.ndarray) -> dict[str, Any]:
    """Obstacle table `o` translated by `off` (3,)."""
    dx, dy, dz = (float(v) for v in off)
    if dx == dy == dz == 0.0:
        return dict(o)
    m = dict(o)
    if o["kind"] in ("sphere", "cuboid", "radar"):
        m["center"] = [o["center"][0] + dx, o["center"][1] + dy, o["center"][2] + dz]
    else:
        m["floor"], m["ceiling"] = o["floor"] + dz, o["ceiling"] + dz
        if o["kind"] == "cylinder":
            m["center"] = [o["center"][0] + dx, o["center"][1] + dy]
        else:
            sh = dict(o["shape"])
            if "vertices" in sh:
                sh["vertices"] = (np.asarray(sh["vertices"]) + (dx, dy)).tolist()
            else:
                sh["center"] = [sh["center"][0] + dx, sh["center"][1] + dy]
            m["shape"] = sh
    return m
