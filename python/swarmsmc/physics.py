"""Physics options (SPEC "Physics options", issue 14): the α-lattice potential, the
double-integrator vehicle, and loitering at the goal (`mission.arrival = "loiter"`,
`mission.loiter_radius`).

`swarm.potential = "lattice"` replaces Gazi's eq. (6) by Olfati-Saber's α-lattice
(R. Olfati-Saber, "Flocking for multi-agent dynamic systems: algorithms and theory",
IEEE TAC 51(3), 2006): a finite-range attraction/repulsion whose equilibrium spacing
`swarm.spacing` = d does not depend on the swarm size. `[swarm.lattice]` sets its
constants; each defaults to a value proportional to the spacing, so that the shape is
the same at every spacing (see `src/potential/lattice.rs`).
"""

from __future__ import annotations

from typing import Any

from . import _core
from ._core import ScenarioError
from ._schema import Invalid, Num

#: The models that fly under the sliding-mode law: a velocity state, bounded controls.
SECOND_ORDER = ("point-mass", "double-integrator")

#: `[vehicle]` keys per model, with their defaults: eq. (10)'s fixed-wing limits of
#: §5.2, and one acceleration limit and a speed range from 0 for the double integrator.
_FIXED_WING = {"speed_range": [100.0, 300.0], "u1_max_g": 1.5, "u2_max_g": 3.0}
VEHICLE_KEYS = {
    "point-mass": _FIXED_WING,
    "kinematic": _FIXED_WING,
    "double-integrator": {"speed_range": [0.0, 300.0], "accel_max_g": 1.5},
}

#: `[swarm.lattice]`: every key defaults to the documented value at the spacing d.
LATTICE_FIELDS = {
    "range": Num(default=None, gt=0, le=1e12, doc="r, ft: no interaction beyond; default 1.2·d"),
    "h": Num(default=None, gt=0, lt=1, doc="bump parameter h of ρ_h; default 0.9"),
    "epsilon": Num(
        default=None, gt=0, doc="σ-norm parameter ε (positions in units of d/7); default 1"
    ),
    "a": Num(default=None, gt=0, doc="attraction a, ft/s; default d/100"),
    "b": Num(default=None, gt=0, doc="repulsion b ≥ a, ft/s; default d/10"),
}


def lattice_potential(sw: dict[str, Any]) -> _core.SwarmPotential:
    """The α-lattice of a validated `[swarm]` table."""
    lt = sw["lattice"] or {}
    return _core.SwarmPotential.lattice(
        sw["spacing"],
        r=lt.get("range"),
        h=lt.get("h"),
        epsilon=lt.get("epsilon"),
        a=lt.get("a"),
        b=lt.get("b"),
    )


def fill_vehicle(d: dict[str, Any]) -> None:
    """Fills the `[vehicle]` defaults of the swarm's model; a key of another model is an
    error (it would do nothing), and so is a speed range a model cannot fly."""
    model = d["swarm"]["model"]
    veh, mine = d["vehicle"], VEHICLE_KEYS[model]
    for k in veh:
        if veh[k] is None:
            veh[k] = mine.get(k)
        elif k not in mine:
            keys = ", ".join(f"vehicle.{m}" for m in mine)
            raise Invalid(f"vehicle.{k}", f"does not apply to swarm.model = {model!r} ({keys} do)")
    lo, hi = veh["speed_range"]
    if model == "double-integrator":
        if not 0 == lo < hi:
            raise Invalid(
                "vehicle.speed_range",
                f"a double integrator may hover: needs [0, v_max] with v_max > 0, got {[lo, hi]}",
            )
    elif not 0 < lo < hi:
        raise Invalid("vehicle.speed_range", f"needs 0 < min < max, got {[lo, hi]}")
    m = d["mission"]
    if m is None:
        return
    if model != "double-integrator" and m["loiter_radius"] is None:
        m["loiter_radius"] = 1500.0
    elif model == "double-integrator" and m["loiter_radius"] is not None:
        raise Invalid(
            "mission.loiter_radius",
            'does not apply to a double integrator (with arrival = "loiter" it hovers at the goal)',
        )


def control_names(model: str | None) -> tuple[str, str]:
    """The two components of `controls`: along and across the velocity for eq. (10),
    the inertial (u_x, u_y) for a double integrator."""
    return ("u_x", "u_y") if model == "double-integrator" else ("u1", "u2")


def accel_limits(d: dict[str, Any]) -> tuple[float, float]:
    """(u1_max, u2_max) in ft/s²: a double integrator's ‖u‖ limit is both."""
    veh, g = d["vehicle"], d["world"]["g"]
    if d["swarm"]["model"] == "double-integrator":
        return veh["accel_max_g"] * g, veh["accel_max_g"] * g
    return veh["u1_max_g"] * g, veh["u2_max_g"] * g


def _check_arrival(d: dict[str, Any]) -> None:
    m = d["mission"]
    if m is None or m["arrival"] != "loiter":
        return
    model = d["swarm"]["model"]
    if model not in SECOND_ORDER:
        raise Invalid(
            "mission.arrival",
            '"loiter" needs swarm.model = "point-mass" (orbit) or "double-integrator" (hover)',
        )
    if m["goal"] is None:
        raise Invalid("mission.arrival", '"loiter" needs mission.goal')
    if model == "double-integrator":
        return  # it hovers at the goal
    u2 = d["vehicle"]["u2_max_g"] * d["world"]["g"]
    r_min = m["speed"] ** 2 / u2
    if m["loiter_radius"] < r_min:
        raise Invalid(
            "mission.loiter_radius",
            f"must be ≥ V²/u2_max = {r_min:.1f} ft (the tightest turn at mission.speed "
            f"{m['speed']} ft/s), got {m['loiter_radius']}",
        )


def _check_slots(d: dict[str, Any]) -> None:
    sw = d["swarm"]
    slots = sw["formation_slots"]
    if slots is None:
        return
    n = sw["count"] if sw["count"] is not None else len(sw["positions"])
    if len(slots) != n:
        raise Invalid(
            "swarm.formation_slots", f"needs one [along, cross] per UAV ({n}), got {len(slots)}"
        )
    if sw["model"] not in SECOND_ORDER:
        raise Invalid(
            "swarm.formation_slots", 'needs swarm.model = "point-mass" or "double-integrator"'
        )


def check_physics(d: dict[str, Any]) -> None:
    """Cross-checks of the physics options, at load time (after the spacing default)."""
    _check_arrival(d)
    _check_slots(d)
    sw = d["swarm"]
    lt = sw["lattice"] or {}
    if sw["potential"] != "lattice":
        for k, v in lt.items():
            if v is not None:
                raise Invalid(f"swarm.lattice.{k}", 'only applies with swarm.potential = "lattice"')
        return
    for k in ("c2", "formation"):
        if sw[k] is not None:
            raise Invalid(
                f"swarm.{k}", 'does not apply with swarm.potential = "lattice" (give swarm.spacing)'
            )
    for i, e in enumerate(d["event"]):
        if e["kind"] == "formation":
            raise Invalid(
                f"event[{i}].kind",
                'a formation change needs swarm.potential = "gazi" (the lattice keeps its spacing)',
            )
    try:
        lattice_potential(sw)
    except ScenarioError as e:
        key, _, msg = str(e).partition(": ")
        raise Invalid(key, msg) from None
