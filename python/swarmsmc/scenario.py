"""Scenario files: the TOML schema of SPEC.md, strict validation, built-ins, overrides.

A :class:`Scenario` is an immutable, validated dictionary. Every key has a default
(listed in ``docs/scenario.md`` and below) except ``swarm.count`` (or
``swarm.positions``) and ``mission`` for point-mass and double-integrator runs. Unknown
keys are errors.
"""

from __future__ import annotations

import copy
import functools
import logging
import math
import os
import re
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, _limits, derived
from ._core import ScenarioError
from ._schema import (
    DEFAULT_WORD,
    NOT_IN_3D,
    REQUIRED,
    Bool,
    IntChoice,
    Invalid,
    Matrix,
    Nullable,
    Num,
    OneOf,
    Only3D,
    Point,
    Points,
    Refused3D,
    Str,
    Table,
    TableList,
    Tagged,
    raise_in,
    validate_fields,
)
from .physics import (
    LATTICE_FIELDS,
    SECOND_ORDER,
    check_physics,
    fill_vehicle,
    lattice_potential,
)
from .spawn import DEFAULT_COVER, DEFAULT_COVER_3D, SpawnError, room_needed, spawn_ball, spawn_disc

_log = logging.getLogger("swarmsmc.scenario")

#: `[sensing]`: what each UAV measures of the others and of the obstacles (docs/decentralized.md).
SENSING_FIELDS: dict[str, Any] = {
    "range": Nullable(
        Num(default=None, gt=0, le=1e12),
        doc="ft: farther UAVs and obstacles act on nothing; unlimited",
    ),
    "position_noise": Num(default=0.0, ge=0, le=1e9, doc="ft, 1-sigma per axis, seeded"),
    "velocity_noise": Num(default=0.0, ge=0, le=1e9, doc="ft/s, 1-sigma per axis, seeded"),
    "rate": Nullable(Num(default=None, gt=0), doc="Hz: sampled and held in between; every step"),
}

#: `[communication]`: how each UAV learns the SGC.
COMMUNICATION_FIELDS: dict[str, Any] = {
    "sgc": Str(default="exact", choices=("exact", "consensus")),
    "range": Nullable(
        Num(default=None, gt=0, le=1e12), doc="ft: a link exists within it; unlimited"
    ),
    "latency": Num(default=0.0, ge=0, le=3600, doc="s: a message is read this late (whole steps)"),
    "loss": Num(default=0.0, ge=0, le=1, doc="probability that one message is lost, seeded"),
    "rate": Nullable(Num(default=None, gt=0), doc="Hz: rounds of messages; every step"),
    "leak": Num(default=0.2, gt=0, doc="γ of the estimator, 1/s"),
    "kp": Num(default=20.0, gt=0, doc="kP of the estimator, 1/s"),
    "ki": Num(default=10.0, ge=0, doc="kI of the estimator, 1/s"),
}


#: `[safety]`: the control-barrier-function filter over each UAV's command (docs/safety.md).
SAFETY_FIELDS: dict[str, Any] = {
    "filter": Str(
        default="none",
        choices=("none", "cbf"),
        doc="cbf: each UAV's command is the nearest to the swarm law's that keeps every "
        "barrier h >= 0 within its limits",
    ),
    "distance": Nullable(
        Num(default=None, ge=0, le=1e12), doc="ft kept between UAVs; default sim.near_miss_distance"
    ),
    "obstacle_distance": Num(
        default=0.0, ge=0, le=1e12, doc="ft kept from an obstacle's edge, moving ones included"
    ),
    "gain": Num(default=5.0, gt=0, le=1e6, doc="γ of the barrier condition dh/dt >= -γ·h, 1/s"),
    "commanded": Bool(
        default=True,
        doc="filter UAVs under Simulator.command too; false: their command as given",
    ),
}


def _opt(spec: Any) -> Any:
    """`spec` with no default (an event's key that is not given keeps its value); a
    nullable key keeps the word "default" (given: back to the default)."""
    import dataclasses

    if isinstance(spec, Nullable):
        return dataclasses.replace(spec, keep=True)
    return dataclasses.replace(spec, default=None)


G0 = 32.174  # ft/s²
#: swarm.c1 when it is not given (eq. (6)'s attraction, 1/s).
C1_DEFAULT = 0.01

_COMMON_OBSTACLE = {
    "kind": Str(choices=("radar", "circle", "polygon", "ellipse")),
    "name": Str(default=None, doc="label used in plots and messages"),
    "eta": Num(
        default=None,
        gt=0,
        le=_core.MAX_ETA,
        doc="η of eq. (33); default obstacle_defaults.eta (popup_eta)",
    ),
    "influence": Num(
        default=None,
        ge=_core.MIN_INFLUENCE,
        le=1e12,
        doc="ρ0; default obstacle_defaults.influence (popup_influence)",
    ),
    "appear_at": Num(
        default=None,
        ge=0,
        doc="a pop-up: appears at this time, s (later than sim.duration: a warning); a "
        "moving one appears at center + velocity·appear_at",
    ),
    "detect_range": Num(default=None, gt=0, le=1e12, doc="pop-up enters the potential this close"),
    "reshape": Bool(
        default=True,
        doc="pop-up becomes the oval of eqs. (34)-(36), along the swarm's approach "
        "relative to it (a moving one's oval moves with it)",
    ),
    "velocity": Point(
        default=None,
        space=True,
        doc="ft/s: a moving obstacle (not planned around); its center (vertices) is "
        "where it is at t = 0, even when it appears later; each component within ±1e6, and "
        "no faster than its inner radius per step, with a UAV's top speed against it (so "
        "no crossing falls between two steps)",
        limit=_limits.MAX_OBSTACLE_SPEED,
        why=" ft/s (about 900 × the speed of sound; faster, the obstacle leaves the ±1e12 ft "
        "world within a run)",
    ),
    "disappear_at": Num(default=None, ge=0, doc="leaves the potential at this time, s"),
}

_OBSTACLE_KINDS = {
    "radar": {
        "center": Point(space=True),
        "radius": Num(gt=0, le=1e12, doc="critical area, ft"),
        "danger_radius": Num(default=None, gt=0, le=1e12, doc="danger area for the planner, ft"),
    },
    "circle": {"center": Point(), "radius": Num(gt=0, le=1e12)},
    "polygon": {"vertices": Points(min_len=3)},
    "ellipse": {
        "center": Point(),
        "semi_axes": Point(),
        "angle_deg": Num(default=0.0),
    },
}


def _obstacle_fields(item: Mapping, path: str) -> dict[str, Any]:
    kind = item.get("kind", None)
    if kind is None:
        raise Invalid(f"{path}.kind", "is required (radar | circle | polygon | ellipse)")
    if kind in _KINDS_3D:
        raise Invalid(f"{path}.kind", f"{kind!r} only with world.dimension = 3")
    Str(choices=tuple(_OBSTACLE_KINDS)).check(kind, f"{path}.kind")
    return {**_COMMON_OBSTACLE, **_OBSTACLE_KINDS[kind]}


def _failure_fields(item: Mapping, path: str) -> dict[str, Any]:
    return {"agent": Num(integer=True, ge=0), "at": Num(ge=0)}


_EVENT_KINDS = {
    "formation": {
        "spacing": Num(default=None, gt=0, le=1e12, doc="new δ for every pair, ft"),
        "formation": Matrix(default=None, doc="or a new N×N δ_ij"),
        "blend": Num(
            default=10.0, ge=0, le=1e12, doc="seconds over which the change blends (0: at once)"
        ),
    },
    "relocate": {"goal": Point(space=True, doc="the new goal; the path is replanned from the SGC")},
    "controller": {
        "gain": OneOf(default=None, choices=("equivalent", "paper"), number=Num(ge=0)),
        "switching": Str(default=None, choices=("sign", "sat", "tanh")),
        "boundary_layer": Num(default=None, gt=0),
        "epsilon": Num(default=None, gt=0),
    },
    "failure": {"agent": Num(integer=True, ge=0, doc="the UAV, 0-based")},
    # The keys of [sensing] and [communication]; unset ones keep their values.
    "sensing": {k: _opt(v) for k, v in SENSING_FIELDS.items()},
    "communication": {k: _opt(v) for k, v in COMMUNICATION_FIELDS.items()},
    # The keys of [safety]; unset ones keep their values.
    "safety": {k: _opt(v) for k, v in SAFETY_FIELDS.items()},
}


_ZONE_COMMON = {
    "effect": Str(choices=("jamming", "gps_denied")),
    "kind": Str(choices=("circle", "polygon", "ellipse")),
    "name": Str(default=None, doc="label used in plots and messages"),
    "position_noise": Num(
        default=None, ge=0, le=1e9, doc="gps_denied: ft, 1-sigma per axis; default 100"
    ),
    "appear_at": Num(default=None, ge=0, doc="acts from this time, s"),
    "disappear_at": Num(default=None, ge=0, doc="stops acting at this time, s"),
    "velocity": Point(
        default=None,
        doc="ft/s; the shape is where the zone is at t = 0; each component within ±1e6",
        limit=_limits.MAX_OBSTACLE_SPEED,
        why=" ft/s (faster, the zone leaves the ±1e12 ft world within a run)",
    ),
}


def _zone_fields(item: Mapping, path: str) -> dict[str, Any]:
    kind = item.get("kind", None)
    if kind is None:
        raise Invalid(f"{path}.kind", "is required (circle | polygon | ellipse)")
    Str(choices=("circle", "polygon", "ellipse")).check(kind, f"{path}.kind")
    if "effect" not in item:
        raise Invalid(f"{path}.effect", "is required (jamming | gps_denied)")
    return {**_ZONE_COMMON, **_OBSTACLE_KINDS[kind]}


def _event_fields(item: Mapping, path: str) -> dict[str, Any]:
    kind = item.get("kind", None)
    choices = " | ".join(_EVENT_KINDS)
    if kind is None:
        raise Invalid(f"{path}.kind", f"is required ({choices})")
    Str(choices=tuple(_EVENT_KINDS)).check(kind, f"{path}.kind")
    return {
        "at": Num(ge=0, le=1e12, doc="when, s"),
        "kind": Str(choices=tuple(_EVENT_KINDS)),
        **_EVENT_KINDS[kind],
    }


def _zoom_fields(item: Mapping, path: str) -> dict[str, Any]:
    return {
        "name": Str(),
        "center": Point(),
        "half_width": Num(default=3000.0, gt=0),
    }


_F = {
    "amplitude": Num(default=0.1, ge=0, doc="A_k, ft/s²"),
    "omega": Num(default=0.2, doc="ω_k, rad/s"),
    "phase": OneOf(
        default=0.0,
        choices=("random",),
        number=Num(ge=-1e12, le=1e12),
        doc="rad, or 'random' (seeded, per UAV)",
    ),
}

SCHEMA: dict[str, Any] = {
    "name": Str(default="scenario"),
    "description": Str(default=""),
    "world": Table(
        {
            "dimension": IntChoice(default=2, choices=(2, 3)),
            "bounds": Points(
                default=None,
                min_len=2,
                space=True,
                doc="[[xmin, ymin], [xmax, ymax]]; in 3-D [[xmin, ymin, zmin], [xmax, ymax, zmax]]",
            ),
            "g": Num(default=G0, gt=0, doc="ft/s²"),
        }
    ),
    "sim": Table(
        {
            "dt": Num(default=0.01, gt=0),
            "duration": Num(default=900.0, ge=0),
            "integrator": Str(default="rk4", choices=("rk4", "euler")),
            "record_every": Num(default=10, integer=True, ge=1),
            "seed": Num(default=0, integer=True, ge=0),
            "collision_distance": Num(
                default=1.0, gt=0, le=1e12, doc="two UAVs closer than this collide, ft"
            ),
            "near_miss_distance": Num(
                default=None,
                ge=0,
                le=1e12,
                doc="closer than this is a near miss, ft; default a quarter of the "
                "smallest spacing",
            ),
        }
    ),
    "swarm": Table(
        {
            "model": Str(
                default="point-mass", choices=("point-mass", "kinematic", "double-integrator")
            ),
            "potential": Str(default="gazi", choices=("gazi", "lattice")),
            "lattice": Table(dict(LATTICE_FIELDS)),
            "count": Num(default=None, integer=True, ge=1, le=100_000),
            "spawn": Table(
                {
                    "center": Point(default=None, space=True),
                    "radius": Num(default=None, gt=0, le=1e12),
                },
                optional=True,
            ),
            "positions": Points(default=None, max_len=100_000, space=True),
            "speed": Num(
                default=200.0, ge=0, doc="initial speed, ft/s; within vehicle.speed_range"
            ),
            "heading_deg": Num(default=None, doc="default: along the first leg of the path"),
            "c1": Num(
                default=None,
                gt=0,
                le=_core.MAX_C1,
                doc=f"attraction of eq. (6), 1/s; default {0.01:g}",
            ),
            "c3": Num(default=None, gt=0, le=_core.MAX_C3),
            "spacing": Num(default=None, gt=0, le=1e12),
            "c2": Num(default=None, gt=0, le=_core.MAX_C2),
            "formation": Matrix(default=None),
            "formation_slots": Points(default=None),
            "slot_gain": Num(default=0.5, gt=0),
            "flight_path_deg": Only3D(
                Num(default=0.0, ge=-90, le=90, doc="initial flight-path angle γ of every UAV")
            ),
        }
    ),
    "vehicle": Table(
        {
            "speed_range": Point(
                default=None,
                doc="[V_min, V_max], ft/s; default [100, 300] (point-mass), [0, 300] "
                "(double-integrator)",
            ),
            "u1_max_g": Num(
                default=None, gt=0, le=1e4, doc="point-mass: |u1| limit, g; default 1.5"
            ),
            "u2_max_g": Num(default=None, gt=0, le=1e4, doc="point-mass: |u2| limit, g; default 3"),
            "accel_max_g": Num(
                default=None, gt=0, le=1e4, doc="double-integrator: ‖u‖ limit, g; default 1.5"
            ),
            "u3_max_g": Only3D(
                Num(
                    default=None,
                    gt=0,
                    le=1e4,
                    doc="point-mass: |u3| limit (normal acceleration), g; default 2",
                )
            ),
            "flight_path_deg": Only3D(
                Point(
                    default=None,
                    doc="point-mass: [γ_min, γ_max], degrees, γ_min < 0 < γ_max, each "
                    "within ±80; default [-20, 20]",
                )
            ),
        }
    ),
    "controller": Table(
        {
            "gain": OneOf(default="equivalent", choices=("equivalent", "paper"), number=Num(ge=0)),
            "switching": Str(default="sat", choices=("sign", "sat", "tanh")),
            "boundary_layer": Num(default=5.0, gt=0),
            "epsilon": Num(default=20.0, gt=0),
        }
    ),
    "uncertainty": Table(
        {"f1": Table(dict(_F)), "f2": Table(dict(_F)), "f3": Only3D(Table(dict(_F)))}
    ),
    "mission": Table(
        {
            "start": Point(default=None, space=True),
            "goal": Point(default=None, space=True),
            "speed": Num(default=200.0, gt=0),
            "goal_tolerance": Num(default=500.0, gt=0, le=1e12),
            "waypoints": Points(default=None, space=True),
            "tracking_gain": Num(default=0.1, ge=0, doc="k of the SGC law, 1/s"),
            "max_correction": Num(default=50.0, gt=0, doc="cap on ‖k·(p_ref − x_SGC)‖, ft/s"),
            "v_cmd": Point(default=None, space=True, doc="kinematic runs: constant command"),
            "arrival": Str(default="stop", choices=("stop", "loiter")),
            "loiter_radius": Num(
                default=None, gt=0, le=1e12, doc="point-mass orbit radius, ft; default 1500"
            ),
        },
        optional=True,
    ),
    "planner": Table(
        {
            "clearance": Num(default=600.0, ge=0, le=1e12),
            "turn_radius": Num(default=800.0, gt=0, le=1e12),
            "danger_clearance": Num(default=None, ge=0, le=1e12),
            "max_climb_deg": Only3D(
                Num(
                    default=10.0,
                    gt=0,
                    lt=90,
                    doc="steepest climb or descent of the planned path, degrees; below "
                    "the smaller |vehicle.flight_path_deg| bound",
                )
            ),
        }
    ),
    "obstacle_defaults": Table(
        {
            "eta": Num(default=1.0e9, gt=0, le=_core.MAX_ETA),
            "influence": Num(default=400.0, ge=_core.MIN_INFLUENCE, le=1e12),
            "popup_eta": Num(default=3.0e9, gt=0, le=_core.MAX_ETA),
            "popup_influence": Num(default=600.0, ge=_core.MIN_INFLUENCE, le=1e12),
        }
    ),
    "obstacle": TableList(_obstacle_fields),
    "failure": TableList(_failure_fields),
    # Decentralized in fact (docs/decentralized.md): defaults are the paper's exact,
    # centralised information.
    "sensing": Table(dict(SENSING_FIELDS)),
    "communication": Table(dict(COMMUNICATION_FIELDS)),
    "zone": TableList(_zone_fields),
    # Guaranteed separation (docs/safety.md): off by default, the paper's law as it is.
    "safety": Table(dict(SAFETY_FIELDS)),
    # Changes in flight, at their times (see docs/runtime.md).
    "event": TableList(_event_fields),
    # Extension: named close-ups for the plots (Figs 9 to 12), e.g. a narrow passage.
    "zoom": TableList(_zoom_fields),
}


# ----------------------------------------------------------------------------------
# Three dimensions (SPEC "Three dimensions", issue 27): `world.dimension = 3`.
# ----------------------------------------------------------------------------------
#: The obstacle kinds of a 3-D world (a radar there is a sphere).
_KINDS_3D = ("sphere", "cuboid", "cylinder", "prism")
#: The swarm models that fly in 3-D.
MODELS_3D = ("point-mass", "double-integrator", "kinematic")
#: `[vehicle]` keys of a 3-D world per model, with their defaults (the double integrator
#: has one ‖u‖ limit and no flight-path angle: it may hover).
VEHICLE_KEYS_3D = {
    "point-mass": {"u3_max_g": 2.0, "flight_path_deg": [-20.0, 20.0]},
    "kinematic": {"u3_max_g": 2.0, "flight_path_deg": [-20.0, 20.0]},
    "double-integrator": {},
}
#: A flight-path angle limit stays this far from the vertical, degrees.
MAX_FLIGHT_PATH_DEG = 80.0


def _lift(spec: Any) -> Any:
    """`spec` in a 3-D world: points in space take [x, y, z], 3-D-only keys exist."""
    import dataclasses

    if isinstance(spec, Only3D):
        return spec.spec
    if isinstance(spec, Point | Points) and spec.space:
        return dataclasses.replace(spec, dim=3)
    if isinstance(spec, Table):
        return dataclasses.replace(spec, fields={k: _lift(v) for k, v in spec.fields.items()})
    return spec


_ALTITUDE = {"ge": -1e12, "le": 1e12}
_COMMON_OBSTACLE_3D = {
    **{k: _lift(v) for k, v in _COMMON_OBSTACLE.items()},
    "kind": Str(
        choices=(*_KINDS_3D, "radar"),
        doc="sphere | cuboid | cylinder | prism | radar (a sphere of `radius`; the planner "
        "also avoids the sphere of `danger_radius`)",
    ),
}


def _footprint_fields(item: Mapping, path: str) -> dict[str, Any]:
    """A prism's `shape`: a 2-D circle, polygon or ellipse, with that obstacle's keys."""
    kinds = ("circle", "polygon", "ellipse")
    kind = item.get("kind", None)
    if kind is None:
        raise Invalid(f"{path}.kind", "is required (circle | polygon | ellipse)")
    Str(choices=kinds).check(kind, f"{path}.kind")
    return {"kind": Str(choices=kinds), **_OBSTACLE_KINDS[kind]}


_OBSTACLE_KINDS_3D = {
    "sphere": {"center": Point(space=True, dim=3), "radius": Num(gt=0, le=1e12, doc="ft")},
    "cuboid": {
        "center": Point(space=True, dim=3),
        "size": Point(dim=3, doc="[lx, ly, lz], ft, each > 0 (full lengths)"),
        "angle_deg": Num(default=0.0, doc="yaw about the vertical, counter-clockwise"),
    },
    "cylinder": {
        "center": Point(doc="the vertical axis [x, y]: 2 numbers, also in 3-D"),
        "radius": Num(gt=0, le=1e12, doc="ft"),
        "floor": Num(**_ALTITUDE, doc="bottom altitude, ft"),
        "ceiling": Num(**_ALTITUDE, doc="top altitude, ft; > floor"),
    },
    "prism": {
        "shape": Tagged(
            _footprint_fields,
            doc='a 2-D obstacle table (kind = "circle" | "polygon" | "ellipse" and its keys)',
        ),
        "floor": Num(**_ALTITUDE, doc="bottom altitude, ft"),
        "ceiling": Num(**_ALTITUDE, doc="top altitude, ft; > floor"),
    },
    "radar": {k: _lift(v) for k, v in _OBSTACLE_KINDS["radar"].items()},
}


def _obstacle_fields_3d(item: Mapping, path: str) -> dict[str, Any]:
    kind = item.get("kind", None)
    if kind is None:
        raise Invalid(f"{path}.kind", "is required (" + " | ".join(_OBSTACLE_KINDS_3D) + ")")
    if isinstance(kind, str) and kind in _OBSTACLE_KINDS and kind != "radar":
        raise Invalid(
            f"{path}.kind",
            f'{kind!r} is 2-D: in 3-D, give it a floor and ceiling as kind = "prism" '
            f'(shape = {{ kind = "{kind}", ... }})',
        )
    Str(choices=tuple(_OBSTACLE_KINDS_3D)).check(kind, f"{path}.kind")
    return {**_COMMON_OBSTACLE_3D, **_OBSTACLE_KINDS_3D[kind]}


#: The schema of a 3-D world: SCHEMA with points in space as [x, y, z], the 3-D-only
#: keys, the 3-D obstacle kinds, and no events or zones yet.
SCHEMA3: dict[str, Any] = {
    **{k: _lift(v) for k, v in SCHEMA.items()},
    "obstacle": TableList(_obstacle_fields_3d),
    "zone": Refused3D(),
    "event": TableList(lambda item, path: _event_fields_3d(item, path)),
}


#: The [[event]] kinds of a 3-D world (sensing, communication and safety changes are
#: 2-D only).
EVENT_KINDS_3D = ("failure", "relocate", "controller", "formation")


def _event_fields_3d(item: Mapping, path: str) -> dict[str, Any]:
    kind = item.get("kind", None)
    if isinstance(kind, str) and kind in _EVENT_KINDS and kind not in EVENT_KINDS_3D:
        raise Invalid(
            f"{path}.kind",
            f"{NOT_IN_3D}: {kind!r} events are 2-D only (3-D has {' | '.join(EVENT_KINDS_3D)})",
        )
    return {k: _lift(v) for k, v in _event_fields(item, path).items()}


def _dimension(raw: Mapping) -> int:
    """`world.dimension` of a raw scenario (2 when absent; a bad world table is reported
    by the validator)."""
    w = raw.get("world")
    if not isinstance(w, Mapping) or w.get("dimension") is None:
        return 2
    return SCHEMA["world"].fields["dimension"].check(w["dimension"], "world.dimension")


def _refuse_3d(d: dict[str, Any]) -> None:
    """What 3-D worlds do not have yet is refused, naming the key ([[event]] and
    [[zone]] are refused by the schema)."""
    refused = [
        *(f"sensing.{k}" for k, v in SENSING_FIELDS.items() if d["sensing"][k] != v.default),
        *(
            f"communication.{k}"
            for k, v in COMMUNICATION_FIELDS.items()
            if d["communication"][k] != v.default
        ),
    ]
    if d["safety"]["filter"] != "none":
        refused.append("safety.filter")
    if d["swarm"]["formation_slots"] is not None:
        refused.append("swarm.formation_slots")
    if d["swarm"]["model"] not in MODELS_3D:
        refused.append("swarm.model")
    if d["swarm"]["potential"] == "lattice":
        refused.append("swarm.potential")
    m = d["mission"]
    if m is not None and m["arrival"] != "stop" and d["swarm"]["model"] != "double-integrator":
        refused.append("mission.arrival")  # a double integrator hovers; orbits are 2-D
    for i, o in enumerate(d["obstacle"]):
        refused += [
            f"obstacle[{i}].{k}" for k in ("detect_range", "disappear_at") if o.get(k) is not None
        ]
    if refused:
        raise Invalid(refused[0], NOT_IN_3D)


def _fill_vehicle(d: dict[str, Any]) -> None:
    """physics.fill_vehicle, and in 3-D the u3 and flight-path limits of the model."""
    if d["world"]["dimension"] != 3:
        fill_vehicle(d)
        return
    veh, model = d["vehicle"], d["swarm"]["model"]
    given = {k: veh.pop(k) for k in ("u3_max_g", "flight_path_deg")}
    fill_vehicle(d)
    mine = VEHICLE_KEYS_3D[model]
    for k, v in given.items():
        if v is not None and k not in mine:
            raise Invalid(
                f"vehicle.{k}",
                f"does not apply to swarm.model = {model!r} (its ‖u‖ limit is "
                "vehicle.accel_max_g; it may hover)",
            )
        default = mine.get(k)
        veh[k] = v if v is not None else (list(default) if isinstance(default, list) else default)


def _check_3d(d: dict[str, Any]) -> None:
    """The 3-D keys together: f3's amplitude bound, the flight-path angle limits, the
    initial γ within them and the planner's climb below them."""
    a = d["uncertainty"]["f3"]["amplitude"]
    if a > _limits.MAX_AMPLITUDE:
        raise Invalid(
            "uncertainty.f3.amplitude",
            f"must be <= {_limits.MAX_AMPLITUDE:g} ft/s² "
            f"({_limits.MAX_AMPLITUDE / 32.174:.0f} g), got {a!r}",
        )
    fpa = d["vehicle"]["flight_path_deg"]
    if fpa is None:
        return
    lo, hi = fpa
    m = MAX_FLIGHT_PATH_DEG
    if not (-m < lo < 0 < hi < m):
        raise Invalid(
            "vehicle.flight_path_deg",
            f"needs -{m:g} < γ_min < 0 < γ_max < {m:g} (degrees), got {fpa}",
        )
    g0 = d["swarm"]["flight_path_deg"]
    if not lo <= g0 <= hi:
        raise Invalid(
            "swarm.flight_path_deg", f"must be within vehicle.flight_path_deg {fpa}, got {g0!r}"
        )
    climb, steepest = d["planner"]["max_climb_deg"], min(-lo, hi)
    if not climb < steepest:
        raise Invalid(
            "planner.max_climb_deg",
            f"must be < {steepest:g}, the smaller |vehicle.flight_path_deg| bound {fpa}, "
            f"got {climb!r}",
        )


def _check_obstacles_3d(d: dict[str, Any]) -> None:
    """The 3-D obstacles: sizes > 0, ceilings above floors, a prism's footprint checked
    as the 2-D obstacle of its kind (at its own key path), and the core builds each."""
    for i, o in enumerate(d["obstacle"]):
        p = f"obstacle[{i}]"
        _check_danger(o, p)
        if o["kind"] == "cuboid" and min(o["size"]) <= 0:
            raise Invalid(f"{p}.size", f"must all be > 0, got {o['size']}")
        if o["kind"] in ("cylinder", "prism") and not o["ceiling"] > o["floor"]:
            raise Invalid(f"{p}.ceiling", f"must be > floor ({o['floor']!r}), got {o['ceiling']!r}")
        if o["kind"] == "prism":
            f = o["shape"]
            if f["kind"] == "ellipse" and min(f["semi_axes"]) <= 0:
                raise Invalid(f"{p}.shape.semi_axes", f"must both be > 0, got {f['semi_axes']}")
            _check_built(f, f"{p}.shape")
        if o["appear_at"] is None and o["detect_range"] is not None:
            raise Invalid(f"{p}.detect_range", "only applies to pop-ups (set appear_at)")
        _check_built(o, p)


def _shape_3d(o: Mapping):
    """The core 3-D shape of a 3-D obstacle entry (a sphere for a radar)."""
    k = o["kind"]
    if k in ("sphere", "radar"):
        return _built_shape_3d("sphere", tuple(o["center"]), o["radius"])
    if k == "cuboid":
        return _built_shape_3d("cuboid", tuple(o["center"]), tuple(o["size"]), o["angle_deg"])
    if k == "cylinder":
        return _built_shape_3d(
            "cylinder", tuple(o["center"]), o["radius"], o["floor"], o["ceiling"]
        )
    return _core.Prism(_shape(o["shape"]), o["floor"], o["ceiling"])


@functools.lru_cache(maxsize=256)
def _built_shape_3d(kind: str, *args: Any):
    return {"sphere": _core.Sphere, "cuboid": _core.Cuboid, "cylinder": _core.Cylinder}[kind](*args)


def _check_start_3d(sc: Scenario, x0: np.ndarray) -> None:
    """For ``controller.gain = "paper"`` in 3-D: the bound J̄ of eq. (21) at the spawn is
    finite (derived.check_start in 2-D). α = max ‖∇_i J‖ is bounded above here, not
    computed: each other UAV adds at most c1·r + c2·√(c3/(2e)) with r at most the
    spawn's diameter."""
    d = sc._d
    sw = d["swarm"]
    if d["controller"]["gain"] != "paper" or sw["model"] not in SECOND_ORDER or len(x0) < 2:
        return
    pot = sc.potential()
    if pot.c2 is None and pot.c2_matrix is None:
        return  # the lattice: its own finite Hessian bound
    c2m = pot.c2 if pot.c2 is not None else float(np.max(pot.c2_matrix))
    n = len(x0)
    with np.errstate(all="ignore"):
        span = 2.0 * float(np.max(np.linalg.norm(x0 - x0.mean(axis=0), axis=1)))
        alpha = (n - 1) * (sw["c1"] * span + c2m * math.sqrt(sw["c3"] / (2.0 * math.e)))
        m = d["mission"]
        v = d["vehicle"]["speed_range"][1] + m["speed"] + m["max_correction"]
        jbar = n * derived.beta_max(n, sw["c1"], c2m) * (2 * alpha + 2 * v)
    if not jbar < 1e300:
        raise Invalid(
            "swarm.c1",
            f'with controller.gain = "paper", c1 = {sw["c1"]:g} (c2 = {c2m:.3g}) makes the '
            "bound J̄ = N·β·(K + α + ‖ẋ_cmd‖) of eq. (21) overflow at the spawn; use a "
            'smaller c1 or gain = "equivalent"',
        )


def _check_above_floor(sc: Scenario) -> None:
    """A 3-D mission's start and goals are not below the world's floor (the lowest z of
    world.bounds): the planner could only fail on them later, with a message about
    the route instead of the typo."""
    d = sc._d
    floor = float(np.asarray(sc.bounds(), dtype=float)[0][2])
    m = d["mission"] or {}
    points = [(f"mission.{k}", m.get(k)) for k in ("start", "goal")]
    points += [
        (f"event[{i}].goal", e["goal"]) for i, e in enumerate(d["event"]) if e["kind"] == "relocate"
    ]
    for key, p in points:
        if p is not None and len(p) == 3 and p[2] < floor:
            raise Invalid(
                key,
                f"{list(p)}: z = {p[2]:g} ft is below the world's floor, z = {floor:g} ft "
                "(world.bounds)",
            )


def _cross_checks(d: dict[str, Any]) -> None:
    three_d = d["world"]["dimension"] == 3
    if three_d:
        _refuse_3d(d)
    sw = d["swarm"]
    n_pos = None if sw["positions"] is None else len(sw["positions"])
    if sw["count"] is None and n_pos is None:
        raise Invalid("swarm.count", "is required (or give swarm.positions)")
    if sw["count"] is not None and n_pos is not None and sw["count"] != n_pos:
        raise Invalid("swarm.positions", f"has {n_pos} rows but swarm.count = {sw['count']}")
    n = sw["count"] if sw["count"] is not None else n_pos
    if sw["positions"] is not None and sw["spawn"] is not None:
        raise Invalid("swarm.spawn", "give either swarm.spawn or swarm.positions, not both")
    given = [k for k in ("c2", "spacing", "formation") if sw[k] is not None]
    if len(given) > 1:
        raise Invalid(
            f"swarm.{given[1]}", f"give exactly one of c2, spacing, formation; got {given}"
        )
    if not given:
        sw["spacing"] = 100.0
    c3_given = sw["c3"] is not None
    if sw["potential"] == "lattice":
        for k, given_k in (("c1", sw["c1"] is not None), ("c3", c3_given)):
            if given_k:
                raise Invalid(
                    f"swarm.{k}",
                    'does not apply with swarm.potential = "lattice" (it is eq. (6)\'s; '
                    "the lattice's attraction and repulsion are swarm.lattice.a and b)",
                )
    if sw["c1"] is None:
        sw["c1"] = C1_DEFAULT
    _fill_vehicle(d)
    derived.fill_c3(sw)
    check_physics(d)
    if sw["formation"] is not None:
        _check_formation(sw["formation"], n, "swarm.formation")
    lo, hi = d["vehicle"]["speed_range"]
    if sw["model"] in SECOND_ORDER and not lo <= sw["speed"] <= hi:
        raise Invalid(
            "swarm.speed", f"must be within vehicle.speed_range {[lo, hi]}, got {sw['speed']!r}"
        )
    m = d["mission"]
    if sw["model"] in SECOND_ORDER:
        if m is None:
            raise Invalid("mission", f"is required for {sw['model']} runs (start and goal)")
        for k in ("start", "goal"):
            if m[k] is None:
                raise Invalid(f"mission.{k}", f"is required for {sw['model']} runs")
    if m is not None and m["v_cmd"] is not None and m["goal"] is not None:
        raise Invalid("mission.v_cmd", "give either mission.v_cmd or mission.goal, not both")
    _check_bounds(d)
    if three_d:
        _check_obstacles_3d(d)
        _check_3d(d)
    else:
        _check_obstacles(d)
    _check_names(d["obstacle"])
    _check_names(d["zone"], "zone")
    for i, f in enumerate(d["failure"]):
        if f["agent"] >= n:
            raise Invalid(f"failure[{i}].agent", f"must be < swarm.count ({n}), got {f['agent']}")
    for i, o in enumerate(d["obstacle"]):
        a, g = o["appear_at"], o["disappear_at"]
        if g is not None and g < (a or 0.0):
            raise Invalid(f"obstacle[{i}].disappear_at", f"must be >= appear_at ({a}), got {g}")
    if sw["potential"] != "lattice":  # c2/c1 of eq. (7) is Gazi's; the lattice has its own
        derived.check_potential(sw, c3_given)
    derived.check_mission_speed(d)
    _check_events(d, n)
    _check_decentral(d)
    _check_safety(d)
    _check_within_run(d)
    _check_waypoints_clear(d)
    _check_loiter_clear(d)
    _check_distinct_ends(d)


def _check_bounds(d: dict[str, Any]) -> None:
    b = d["world"]["bounds"]
    if b is None:
        return
    if d["world"]["dimension"] == 3:
        if len(b) != 2 or not all(b[0][k] < b[1][k] for k in range(3)):
            raise Invalid(
                "world.bounds",
                f"must be [[xmin, ymin, zmin], [xmax, ymax, zmax]] with min < max, got {b}",
            )
    elif len(b) != 2 or not (b[0][0] < b[1][0] and b[0][1] < b[1][1]):
        raise Invalid(
            "world.bounds", f"must be [[xmin, ymin], [xmax, ymax]] with min < max, got {b}"
        )


def _check_obstacles(d: dict[str, Any]) -> None:
    """The 2-D obstacles: a radar's danger area holds its critical area, an ellipse has
    two axes, detect_range is for pop-ups, and the core builds the shape."""
    for i, o in enumerate(d["obstacle"]):
        p = f"obstacle[{i}]"
        _check_danger(o, p)
        if o["kind"] == "ellipse" and min(o["semi_axes"]) <= 0:
            raise Invalid(f"{p}.semi_axes", f"must both be > 0, got {o['semi_axes']}")
        if o["appear_at"] is None and o["detect_range"] is not None:
            raise Invalid(f"{p}.detect_range", "only applies to pop-ups (set appear_at)")
        _check_built(o, p)


def _check_danger(o: Mapping, p: str) -> None:
    if o["kind"] == "radar" and o["danger_radius"] is not None and o["danger_radius"] < o["radius"]:
        raise Invalid(
            f"{p}.danger_radius",
            f"must be >= radius ({o['radius']!r}), got {o['danger_radius']!r}",
        )


def _check_built(o: Mapping, p: str) -> None:
    """The core builds the shape of entry `o` (at key path `p`), or the error names the key."""
    try:
        _shape(o)
    except ScenarioError as e:
        key, _, msg = str(e).partition(": ")
        # The core names its argument (radius, semi_axes, vertices[3], ...): report
        # it under the user's key when it is one, else under the shape's main key.
        m = re.fullmatch(r"([a-z_]+)(\[\d+\])?", key)
        if not (m and m.group(1) in o):
            key, msg = _shape_key(o), str(e).split(": ", 1)[-1]
        raise Invalid(f"{p}.{key}", msg) from None


def _check_within_run(d: dict[str, Any]) -> None:
    """Whatever its kind, a change scheduled after the run's end never happens: refused
    (an event at exactly sim.duration applies at the last frame). An obstacle or zone
    that would appear after the end is only warned of: it is part of the world, and a
    run shortened with ``--set sim.duration=...`` meets it legitimately."""
    dur = d["sim"]["duration"]
    tol = 1e-9 * d["sim"]["dt"]
    late = [(f"failure[{i}].at", f["at"]) for i, f in enumerate(d["failure"])]
    late += [(f"event[{i}].at", e["at"]) for i, e in enumerate(d["event"])]
    for key, at in late:
        if at > dur + tol:
            raise Invalid(
                key,
                f"{at:g} s is after the run's end (sim.duration = {dur:g} s): it would "
                "never happen; move it earlier or lengthen sim.duration",
            )
    for t in ("obstacle", "zone"):
        for i, o in enumerate(d[t]):
            at = o["appear_at"]
            if at is not None and at > dur + tol:
                name = f" ({o['name']})" if o.get("name") else ""
                _log.warning(
                    "%s[%d].appear_at%s: %g s is after the run's end (sim.duration = %g s): "
                    "it never appears in this run",
                    t, i, name, at, dur,
                )  # fmt: skip


def _check_waypoints_clear(d: dict[str, Any]) -> None:
    """Given waypoints are flown as they are: one inside a fixed obstacle is refused."""
    m = d["mission"]
    if m is None or not m["waypoints"]:
        return
    for j, w in enumerate(m["waypoints"]):
        _check_goal_clear(d, w, f"mission.waypoints[{j}]")
    _check_waypoint_turns(d)


def _check_loiter_clear(d: dict[str, Any]) -> None:
    """A point mass's loiter orbit (mission.loiter_radius around the goal) is flown as
    it is, unplanned: one through a fixed obstacle is refused, one closer to it than
    planner.clearance is warned of (the route there kept the clearance)."""
    m = d["mission"]
    if m is None or m["arrival"] != "loiter" or m["loiter_radius"] is None:
        return
    if d["world"]["dimension"] != 2 or m["goal"] is None:
        return
    r, g = float(m["loiter_radius"]), np.asarray(m["goal"], dtype=float)
    a = np.linspace(0.0, 2.0 * math.pi, 721)
    orbit = g + r * np.column_stack([np.cos(a), np.sin(a)])
    want = d["planner"]["clearance"]
    for i, o in enumerate(d["obstacle"]):
        if o["appear_at"] is not None or (o["velocity"] and any(o["velocity"])):
            continue
        gap = float(np.min(_shape(o).distance(orbit)))
        name = o["name"] or f"obstacle[{i}]"
        if gap <= 0.0:
            raise Invalid(
                "mission.loiter_radius",
                f"the orbit of {r:g} ft around the goal passes through {name} (a fixed "
                "obstacle); change the radius or the goal",
            )
        if gap < want:
            _log.warning(
                "mission.loiter_radius: the orbit of %g ft around the goal passes %.1f ft "
                "from %s, closer than planner.clearance = %g ft (the orbit is not planned)",
                r, gap, name, want,
            )  # fmt: skip


def _check_distinct_ends(d: dict[str, Any]) -> None:
    """A path needs two distinct points: a second-order swarm whose goal is its start
    (and no waypoints between) has none (the planner said only "waypoints: need at
    least two distinct points")."""
    m = d["mission"]
    if m is None or d["swarm"]["model"] not in SECOND_ORDER or m["waypoints"]:
        return
    if m["goal"] is not None and m["start"] is not None and list(m["goal"]) == list(m["start"]):
        raise Invalid(
            "mission.goal",
            f"{list(m['goal'])} is mission.start: the reference path needs two distinct "
            "points (give mission.waypoints for a round trip)",
        )


def _check_waypoint_turns(d: dict[str, Any]) -> None:
    """Each given corner is rounded with planner.turn_radius R, its tangents cut back by
    at most half of each leg (RoundedPath): where the legs are too short for the turn
    (a reversal, say) the arc left is far tighter than R, and the path drawn cuts the
    corner away. Refused below R/2, naming the waypoint, rather than flown unseen."""
    m = d["mission"]
    pts = [m["start"], *m["waypoints"], m["goal"]]
    if any(p is None for p in pts):
        return
    r_turn = d["planner"]["turn_radius"]
    try:
        arcs = _core.corner_arcs([q[:2] for q in pts], r_turn)
    except ScenarioError:
        raise Invalid(
            "mission.waypoints", "start, waypoints and goal are one point: there is no path"
        ) from None
    for j, (th, r) in enumerate(arcs[1:-1]):
        if th > 0 and r < 0.5 * r_turn:
            raise Invalid(
                f"mission.waypoints[{j}]",
                f"{list(pts[j + 1])}: the {math.degrees(th):.0f}° turn there leaves legs "
                f"too short for planner.turn_radius = {r_turn:g} ft (an arc of {r:.3g} ft "
                "would cut the corner away); move the waypoint, or add one to split the turn",
            )


def _check_gains(d: dict[str, Any], dt: float) -> None:
    """The estimator's gains (γ, kP, kI) ≤ 1/dt wherever consensus is on: in
    [communication], and after each communication event in the order they apply (an
    event may switch consensus on with gains set earlier)."""
    state = dict(d["communication"])
    source = {g: "communication" for g in _GAINS}
    events = [(e["at"], i, e) for i, e in enumerate(d["event"]) if e["kind"] == "communication"]
    for at, i, e in [(0.0, None, None), *sorted(events, key=lambda q: q[:2])]:
        if e is not None:
            for k, v in e.items():
                if k not in ("at", "kind") and v is not None:
                    state[k] = v
                    source[k] = f"event[{i}]"
        if state["sgc"] != "consensus":
            continue
        for g in _GAINS:
            v = state[g]
            if v is not None and v * dt > 1:
                on = "" if i is None else f" (consensus is on from event[{i}], at t = {at:g} s)"
                raise Invalid(
                    f"{source[g]}.{g}",
                    f"{v:g}/s is too fast for sim.dt = {dt:g} s (need {g}·dt ≤ 1){on}",
                )


#: The consensus estimator's gains, each at most 1/dt.
_GAINS = ("leak", "kp", "ki")


def _check_decentral(d: dict[str, Any]) -> None:
    """Sensing for oneself and estimating the SGC need a vehicle with a velocity state
    (not the kinematic swarm), do not combine with formation slots yet, and take rates
    of at most one sample per step."""
    sw, dt = d["swarm"], d["sim"]["dt"]
    used = [
        ("sensing", any(d["sensing"][k] != v.default for k, v in SENSING_FIELDS.items())),
        ("communication.sgc", d["communication"]["sgc"] == "consensus"),
    ]
    for i, e in enumerate(d["event"]):
        if e["kind"] in ("sensing", "communication"):
            used.append((f"event[{i}]", True))
    for key, on in used:
        if on and sw["model"] == "kinematic":
            raise Invalid(
                key,
                'needs swarm.model = "point-mass" or "double-integrator" (the kinematic '
                "swarm of eq. 9 knows every UAV exactly)",
            )
        if on and sw["formation_slots"] is not None:
            raise Invalid(
                key,
                "does not combine with swarm.formation_slots yet (the slots are placed "
                "around the true SGC)",
            )
    tables = [("sensing", d["sensing"]), ("communication", d["communication"])]
    tables += [
        (f"event[{i}]", e)
        for i, e in enumerate(d["event"])
        if e["kind"] in ("sensing", "communication")
    ]
    for key, t in tables:
        r = t.get("rate")
        if r is not None and r != DEFAULT_WORD and r * dt > 1 + 1e-9:
            raise Invalid(
                f"{key}.rate",
                f"{r:g} Hz is faster than the step (sim.dt = {dt:g} s allows at most "
                f"{1 / dt:g} Hz)",
            )
    _check_gains(d, dt)
    for i, z in enumerate(d["zone"]):
        p = f"zone[{i}]"
        if z["effect"] != "gps_denied" and z["position_noise"] is not None:
            raise Invalid(f"{p}.position_noise", 'only applies to effect = "gps_denied"')
        if z["kind"] == "ellipse" and min(z["semi_axes"]) <= 0:
            raise Invalid(f"{p}.semi_axes", f"must both be > 0, got {z['semi_axes']}")
        a, g = z["appear_at"], z["disappear_at"]
        if g is not None and g < (a or 0.0):
            raise Invalid(f"{p}.disappear_at", f"must be >= appear_at ({a}), got {g}")
        try:
            _shape(z)
        except ScenarioError as e:
            raise Invalid(f"{p}.{_shape_key(z)}", str(e).split(": ", 1)[-1]) from None


def _check_safety(d: dict[str, Any]) -> None:
    """The filter bounds an acceleration: the kinematic swarm has none; and it counts on
    braking at the vehicle's limit less the uncertainty's bound f̄, so f̄ must leave
    some (the core checks the same: change::check_brake)."""
    tables = [("safety", d["safety"])]
    tables += [(f"event[{i}]", e) for i, e in enumerate(d["event"]) if e["kind"] == "safety"]
    on = [key for key, t in tables if t.get("filter") == "cbf"]
    if not on:
        return
    if d["swarm"]["model"] != "kinematic":
        from .physics import accel_limits

        u = d["uncertainty"]
        f_bar = math.hypot(u["f1"]["amplitude"], u["f2"]["amplitude"])
        limit = min(accel_limits(d))
        if f_bar >= limit:
            raise Invalid(
                f"{on[0]}.filter",
                f'"cbf" counts on braking at the vehicle\'s limit {limit:.2f} ft/s² less the '
                f"uncertainty's bound f̄ = ‖(A1, A2)‖ = {f_bar:.2f} ft/s², which leaves none: "
                "lower uncertainty.f1/f2 amplitude",
            )
        return
    raise Invalid(
        f"{on[0]}.filter",
        '"cbf" needs swarm.model = "point-mass" or "double-integrator" (its '
        "barriers bound an acceleration; the kinematic swarm of eq. 9 has none)",
    )


#: Why a controller change is refused for the kinematic swarm (the core says the same).
KINEMATIC_CONTROLLER = (
    'a kinematic swarm (swarm.model = "kinematic", eq. 9) has no sliding-mode controller to change'
)


def _check_events(d: dict[str, Any], n: int) -> None:
    sw = d["swarm"]
    for i, e in enumerate(d["event"]):
        p = f"event[{i}]"
        kind = e["kind"]
        if kind == "failure" and e["agent"] >= n:
            raise Invalid(f"{p}.agent", f"must be < swarm.count ({n}), got {e['agent']}")
        if kind == "controller" and all(e[k] is None for k in _EVENT_KINDS["controller"]):
            raise Invalid(
                p,
                "a controller event needs at least one of " + ", ".join(_EVENT_KINDS["controller"]),
            )
        if kind == "controller" and sw["model"] == "kinematic":
            raise Invalid(p, KINEMATIC_CONTROLLER)
        if kind in ("sensing", "communication", "safety") and all(
            e[k] is None for k in _EVENT_KINDS[kind]
        ):
            raise Invalid(
                p, f"a {kind} event needs at least one of " + ", ".join(_EVENT_KINDS[kind])
            )
        if kind == "relocate" and d["world"]["dimension"] == 2:
            # (in 3-D the planner refuses a goal inside an obstacle when the event comes)
            _check_goal_clear(d, e["goal"], f"{p}.goal")
        if (
            kind == "relocate"
            and sw["model"] == "kinematic"
            and (d["mission"] is None or d["mission"]["goal"] is None)
        ):
            raise Invalid(f"{p}.goal", "relocation needs a run with mission.goal")
        if kind != "formation":
            continue
        if (e["spacing"] is None) == (e["formation"] is None):
            raise Invalid(p, "give exactly one of spacing and formation")
        if e["formation"] is not None:
            _check_formation(e["formation"], n, f"{p}.formation")
        # The same bounds as swarm.spacing and swarm.formation (c2/c1 = exp(δ²/c3) in
        # (1, MAX_RATIO], c2 finite), with the same message.
        for key, delta in _deltas(e):
            derived.check_spacing(f"{p}.{key}", delta, sw)


def _check_names(items: list, table: str = "obstacle") -> None:
    """Names in `table` (obstacle, zone) are unique, and a name of the form
    ``table[k]`` (an unnamed item's label) is only item k's: else two would share a
    label, and removal or messages by name would pick one silently."""
    default = re.compile(re.escape(table) + r"\[(\d+)\]")
    seen: dict[str, int] = {}
    for i, o in enumerate(items):
        name = o["name"]
        if name is None:
            continue
        m = default.fullmatch(name)
        if m and int(m.group(1)) != i:
            raise Invalid(
                f"{table}[{i}].name",
                f"{name!r} is the label of unnamed {table} {m.group(1)}; choose another name",
            )
        if name in seen:
            raise Invalid(
                f"{table}[{i}].name", f"{name!r} is the name of {table}[{seen[name]}] already"
            )
        seen[name] = i


def _check_goal_clear(d: dict[str, Any], goal: list, path: str) -> None:
    """A relocation's goal may not lie inside a fixed, known obstacle."""
    for i, o in enumerate(d["obstacle"]):
        fixed = o["appear_at"] is None and not (o["velocity"] and any(o["velocity"]))
        if fixed and bool(_shape(o).contains(np.asarray([goal], dtype=float))[0]):
            name = o["name"] or f"obstacle[{i}]"
            raise Invalid(path, f"{goal} is inside {name} (a fixed obstacle)")


def _check_obstacle_speeds(d: dict[str, Any]) -> None:
    """A moving obstacle does not outrun the steps (swarmsmc._motion)."""
    from . import _motion

    dt, top = d["sim"]["dt"], _motion.uav_top_speed(d)
    for i, o in enumerate(d["obstacle"]):
        v = o.get("velocity")
        if v and any(v):
            why = _motion.speed_problem(_shape(o), v, dt, top)
            if why is not None:
                raise Invalid(f"obstacle[{i}].velocity", why)


def _check_in_bounds(d: dict[str, Any]) -> None:
    """Given world.bounds hold the mission's start and goal: the planner would grow the
    box to reach them, and the box used would silently not be the user's."""
    b, m = d["world"]["bounds"], d["mission"]
    if b is None or m is None:
        return
    lo, hi = np.asarray(b, dtype=float)
    for k in ("start", "goal"):
        p = m.get(k)
        if p is None:
            continue
        q = np.asarray(p, dtype=float)[: len(lo)]
        if (q < lo).any() or (q > hi).any():
            raise Invalid(f"mission.{k}", f"{list(p)} is outside world.bounds {b}")


def _check_apart(d: dict[str, Any], x0: np.ndarray) -> None:
    """Given positions keep every pair beyond sim.collision_distance (a drawn spawn is
    checked against δ/2 already): two UAVs at one point would start in collision and
    never part, since eq. (6)'s gradient between them is 0."""
    if d["swarm"]["positions"] is None or len(x0) < 2:
        return
    from scipy.spatial import cKDTree

    cd = d["sim"]["collision_distance"]
    pairs = cKDTree(x0).query_pairs(cd, output_type="ndarray")
    if len(pairs):
        i, j = min(map(tuple, pairs.tolist()))  # (each pair is i < j)
        gap = float(np.linalg.norm(x0[i] - x0[j]))
        raise Invalid(
            "swarm.positions",
            f"UAVs {i} and {j} start {gap:g} ft apart, within sim.collision_distance = "
            f"{cd:g} ft: they would start in collision",
        )


def _check_spawn_clear(d: dict[str, Any], x0: np.ndarray) -> None:
    """No UAV starts inside an obstacle there at t = 0: its run would open with a
    collision episode it could not avoid (a waypoint or goal inside one is refused too)."""
    key = "swarm.positions" if d["swarm"]["positions"] is not None else "swarm.spawn"
    for i, o in enumerate(d["obstacle"]):
        if o["appear_at"] is not None and o["appear_at"] > 0:
            continue
        inside = np.flatnonzero(_shape(o).contains(np.asarray(x0, dtype=float)))
        if inside.size:
            name = o["name"] or f"obstacle[{i}]"
            raise Invalid(
                key,
                f"UAV {int(inside[0])} starts inside {name} at {x0[inside[0]].tolist()} "
                f"({inside.size} of {len(x0)} UAVs do): move the spawn or the obstacle",
            )


def _deltas(e: Mapping) -> list[tuple[str, float]]:
    if e["spacing"] is not None:
        return [("spacing", e["spacing"])]
    f = e["formation"]
    return [
        (f"formation[{i}][{j}]", f[i][j]) for i in range(len(f)) for j in range(len(f)) if i != j
    ]


def _check_formation(f: list, n: int, path: str) -> None:
    if len(f) != n:
        raise Invalid(path, f"must be {n}×{n} for {n} UAVs, got {len(f)}×{len(f)}")
    for i in range(n):
        for j in range(n):
            if i != j and f[i][j] <= 0:
                raise Invalid(f"{path}[{i}][{j}]", f"must be > 0, got {f[i][j]!r}")
            if abs(f[i][j] - f[j][i]) > 1e-9 * max(abs(f[i][j]), 1.0):
                raise Invalid(
                    f"{path}[{i}][{j}]",
                    f"must be symmetric: {f[i][j]!r} vs [{j}][{i}] = {f[j][i]!r}",
                )


def _shape_key(o: Mapping) -> str:
    return {"polygon": "vertices", "prism": "shape"}.get(o["kind"], "center")


def _shape(o: Mapping):
    """The core shape of an obstacle entry (the critical area for a radar). Built once
    per distinct geometry: shapes are immutable, and a concave polygon is expensive."""
    k = o["kind"]
    if k in _KINDS_3D or (k == "radar" and len(o["center"]) == 3):
        return _shape_3d(o)
    if k in ("radar", "circle"):
        return _built_shape("circle", tuple(o["center"]), o["radius"])
    if k == "polygon":
        return _built_shape("polygon", tuple(map(tuple, o["vertices"])))
    return _built_shape("ellipse", tuple(o["center"]), tuple(o["semi_axes"]), o["angle_deg"])


@functools.lru_cache(maxsize=256)
def _built_shape(kind: str, *args: Any):
    if kind == "circle":
        return _core.Circle(*args)
    if kind == "polygon":
        return _core.Polygon(args[0])
    c, axes, angle_deg = args
    return _core.Ellipse(c, axes, math.radians(angle_deg))


def _strip_none(d: Any) -> Any:
    if isinstance(d, dict):
        return {k: _strip_none(v) for k, v in d.items() if v is not None}
    if isinstance(d, list):
        return [_strip_none(v) for v in d]
    return d


def _plain(d: Any) -> Any:
    """`d` with numpy's scalars and arrays as the Python numbers and lists they hold, as
    TOML gives them (so that to_dict, and a saved run's JSON, hold plain values)."""
    if isinstance(d, dict):
        return {k: _plain(v) for k, v in d.items()}
    if isinstance(d, np.ndarray):
        d = d.tolist()
    if isinstance(d, list):
        return [_plain(v) for v in d]
    if isinstance(d, tuple):
        return tuple(_plain(v) for v in d)
    return d.item() if isinstance(d, np.generic) else d


_DOTTED = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?")


def _set_dotted(d: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    cur: Any = d
    for n, part in enumerate(parts):
        m = _DOTTED.fullmatch(part)
        if m is None:
            raise ScenarioError(f"override {key!r}: cannot parse {part!r}")
        name, idx = m.group(1), m.group(2)
        last = n == len(parts) - 1
        if idx is not None:
            seq = cur.get(name)
            if not isinstance(seq, list) or int(idx) >= len(seq):
                raise ScenarioError(f"override {key!r}: {name}[{idx}] does not exist")
            if last:
                seq[int(idx)] = value
            else:
                cur = seq[int(idx)]
            continue
        if last:
            cur[name] = value
        else:
            nxt = cur.get(name)
            if nxt is None:
                nxt = {}
                cur[name] = nxt
            if not isinstance(nxt, dict):
                raise ScenarioError(f"override {key!r}: {name} is not a table")
            cur = nxt


#: Scenario files larger than this are refused (the largest built-in is 5 kB).
MAX_FILE_BYTES = 16 * 2**20


def _read_text(p: Path) -> str:
    """The UTF-8 text of a scenario file: a regular file of at most MAX_FILE_BYTES."""
    try:
        if not p.is_file():
            what = "a directory" if p.is_dir() else "not a regular file"
            raise ScenarioError(f"{p}: cannot read: {what}" if p.exists() else f"{p}: not found")
        with p.open("rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise ScenarioError(f"{p}: cannot read: {e.strerror or e}") from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(f"{p}: larger than {MAX_FILE_BYTES // 2**20} MB; not a scenario")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise ScenarioError(
            f"{p}: not UTF-8 text (byte 0x{data[e.start]:02x} at line {line})"
        ) from None


class Scenario:
    """A validated scenario. Build one with :meth:`load`, :meth:`builtin` or :meth:`from_dict`.

    A scenario is changed with :meth:`replace`, which returns a new, validated one;
    assigning an attribute (``sc.duration = 5``) raises ``AttributeError``."""

    __slots__ = ("_d", "source", "_raw", "_x0")

    def __setattr__(self, name: str, value: Any) -> None:
        if name not in Scenario.__slots__:
            raise AttributeError(
                f"Scenario has no attribute {name!r} to set: change a scenario with "
                f"replace(), which returns a new one, e.g. sc.replace(**{{'sim.duration': 5.0}})"
            )
        object.__setattr__(self, name, value)

    def __init__(self, data: dict[str, Any], source: str = "<dict>", raw: dict | None = None):
        self._d = data
        self.source = source
        self._raw = raw if raw is not None else _strip_none(copy.deepcopy(data))

    # -- construction -------------------------------------------------------------
    @classmethod
    def from_dict(cls, d: Mapping[str, Any], source: str = "<dict>") -> Scenario:
        """Validates a dict with the TOML schema. Errors name `source` and the key path."""
        if not isinstance(d, Mapping):
            raise ScenarioError(f"{source}: a scenario must be a table, got {type(d).__name__}")
        try:
            raw = _plain(copy.deepcopy(dict(d)))
        except RecursionError:
            raise ScenarioError(f"{source}: the scenario is nested too deeply") from None
        try:
            schema = SCHEMA3 if _dimension(raw) == 3 else SCHEMA
            data = validate_fields(schema, raw, "")
            _cross_checks(data)
            _limits.check(data)
            sc = cls(data, source, _strip_none(raw))
            sc._check_start()
        except Invalid as e:
            raise raise_in(source, e) from None
        return sc

    def _check_start(self) -> None:
        """The spawn keeps its spacing and the start state is finite (at load time)."""
        try:
            x0 = self.initial_positions()
        except SpawnError as e:
            raise Invalid("swarm.spawn.radius", str(e)) from None
        _check_apart(self._d, x0)
        if self.dimension == 3:
            _check_above_floor(self)  # (more telling than "outside world.bounds")
        _check_in_bounds(self._d)
        _check_obstacle_speeds(self._d)
        if self.dimension == 3:
            _check_start_3d(self, x0)
        else:
            derived.check_start(self, x0)
            _check_spawn_clear(self._d, x0)
        self._x0 = x0
        self._check_goals_in_world()

    def _check_goals_in_world(self) -> None:
        """A relocation's goal may lie outside the world box (the planner grows its box
        to reach it), but not farther out than the box is wide: such a goal is a typo
        far more often than a mission (60 000 ft meant, 600 000 written)."""
        relocations = [
            (i, e["goal"]) for i, e in enumerate(self._d["event"]) if e["kind"] == "relocate"
        ]
        if not relocations:
            return
        b = self.bounds()
        reach = float((b[1] - b[0]).max())
        for i, g in relocations:
            out = float(np.max(np.maximum(b[0] - g, np.asarray(g) - b[1])))
            if out > reach:
                box = f"[[{b[0][0]:.0f}, {b[0][1]:.0f}], [{b[1][0]:.0f}, {b[1][1]:.0f}]]"
                raise Invalid(
                    f"event[{i}].goal",
                    f"{g} is {out:.0f} ft outside the world {box} (world.bounds, or the "
                    f"box around the mission), farther than the world is wide "
                    f"({reach:.0f} ft); give world.bounds to fly that far",
                )

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Reads a TOML file. A syntax error gives the file and the line."""
        p = Path(path)
        # A byte-order mark (some editors write one) is not TOML; it is dropped rather
        # than reported as "Invalid statement (line 1, column 1)".
        text = _read_text(p).removeprefix("\ufeff")
        try:
            d = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise ScenarioError(f"{p}: TOML syntax error: {e}") from None
        except RecursionError:
            raise ScenarioError(f"{p}: TOML nested too deeply") from None
        return cls.from_dict(d, source=str(p.name if p.parent == Path() else p))

    @staticmethod
    def builtins() -> list[str]:
        """Names of the built-in scenarios."""
        files = resources.files("swarmsmc").joinpath("scenarios")
        return sorted(f.name[:-5] for f in files.iterdir() if f.name.endswith(".toml"))

    @classmethod
    def builtin(cls, name: str) -> Scenario:
        """A scenario shipped with swarmsmc (see :meth:`builtins`)."""
        names = cls.builtins()
        if name not in names:
            raise ScenarioError(
                f"unknown built-in scenario {name!r}; available: {', '.join(names)}"
            )
        f = resources.files("swarmsmc").joinpath("scenarios", f"{name}.toml")
        d = tomllib.loads(f.read_text(encoding="utf-8"))
        return cls.from_dict(d, source=f"{name}.toml")

    @classmethod
    def resolve(cls, name_or_path: str | Path) -> Scenario:
        """A path to a TOML file, or a built-in name."""
        if not isinstance(name_or_path, str | os.PathLike):
            hint = (
                " (Scenario.from_dict makes one from a dict)"
                if isinstance(name_or_path, Mapping)
                else ""
            )
            raise ScenarioError(
                "scenario: must be a Scenario, a built-in name or the path of a TOML file, "
                f"got {type(name_or_path).__name__}{hint}"
            )
        p = Path(name_or_path)
        # A directory that happens to share a built-in's name does not hide it.
        if p.suffix == ".toml" or p.is_file() or (p.exists() and str(p) not in cls.builtins()):
            return cls.load(p)
        return cls.builtin(str(name_or_path))

    def replace(self, **overrides: Any) -> Scenario:
        """A copy with dotted-key overrides, e.g. ``{"controller.boundary_layer": 2.0}``."""
        raw = copy.deepcopy(self._raw)
        for k, v in overrides.items():
            try:
                _set_dotted(raw, k, v)
            except ScenarioError as e:
                raise ScenarioError(f"{self.source}: {e}") from None
        return Scenario.from_dict(raw, source=self.source)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as given (without filled-in defaults); ``from_dict`` round-trips."""
        return copy.deepcopy(self._raw)

    def resolved(self) -> dict[str, Any]:
        """Every key with its default filled in."""
        return copy.deepcopy(self._d)

    def __getitem__(self, key: str) -> Any:
        cur: Any = self._d
        for part in key.split("."):
            cur = cur[part]
        return copy.deepcopy(cur)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Scenario) and self._d == other._d

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, {self.count} UAVs, {len(self._d['obstacle'])} obstacles)"

    # -- derived quantities -------------------------------------------------------
    @property
    def name(self) -> str:
        return self._d["name"]

    @property
    def description(self) -> str:
        return self._d["description"]

    @property
    def count(self) -> int:
        sw = self._d["swarm"]
        return sw["count"] if sw["count"] is not None else len(sw["positions"])

    @property
    def dimension(self) -> int:
        """2 (the paper's plane) or 3 (``world.dimension``): the columns of a position."""
        return self._d["world"]["dimension"]

    @property
    def seed(self) -> int:
        return self._d["sim"]["seed"]

    @property
    def g(self) -> float:
        return self._d["world"]["g"]

    def potential(self) -> _core.SwarmPotential:
        """The swarm potential of eq. (6) this scenario uses."""
        sw = self._d["swarm"]
        if sw["potential"] == "lattice":
            return lattice_potential(sw)
        if sw["formation"] is not None:
            return _core.SwarmPotential.formation(np.asarray(sw["formation"]), sw["c1"], sw["c3"])
        if sw["c2"] is not None:
            return _core.SwarmPotential(sw["c1"], sw["c2"], sw["c3"])
        return _core.SwarmPotential.with_spacing(sw["spacing"], sw["c1"], sw["c3"])

    @property
    def spacing(self) -> float | None:
        """δ of eq. (7), or None for a formation."""
        return self.potential().equilibrium_distance

    def obstacles(self) -> list[dict[str, Any]]:
        """Each obstacle entry with its core shape and resolved η, ρ0."""
        od = self._d["obstacle_defaults"]
        out = []
        for i, o in enumerate(self._d["obstacle"]):
            e = dict(o)
            e["index"] = i
            e["shape"] = _shape(o)
            e["popup"] = o["appear_at"] is not None
            e["moving"] = o["velocity"] is not None and any(v != 0.0 for v in o["velocity"])
            pre = "popup_" if e["popup"] else ""  # pop-ups have stronger defaults (docs)
            e["eta"] = o["eta"] if o["eta"] is not None else od[f"{pre}eta"]
            e["influence"] = o["influence"] if o["influence"] is not None else od[f"{pre}influence"]
            e["label"] = o["name"] or f"obstacle[{i}]"
            if o["kind"] == "radar" and o["danger_radius"] is not None:
                danger = _core.Sphere if self.dimension == 3 else _core.Circle
                e["danger"] = danger(o["center"], o["danger_radius"])
            else:
                e["danger"] = None
            out.append(e)
        return out

    def initial_positions(self) -> np.ndarray:
        """Given positions, or a seeded uniform draw in the spawn disc (a ball in 3-D) in
        which no two UAVs are closer than half the spacing (δ/2; the smallest δ_ij/2 for
        a formation): (N, 2), or (N, 3) in 3-D. A disc without room for that is refused
        when the scenario is loaded."""
        x0 = getattr(self, "_x0", None)
        if x0 is not None:
            return x0.copy()
        sw = self._d["swarm"]
        if sw["positions"] is not None:
            return np.asarray(sw["positions"], dtype=float)
        spawn = sw["spawn"] or {"center": None, "radius": None}
        c = spawn["center"]
        dim = self.dimension
        if c is None:
            m = self._d["mission"]
            c = m["start"] if m is not None and m["start"] is not None else [0.0] * dim
        n = self.count
        sep = 0.5 * derived.min_spacing(sw)
        r = spawn["radius"]
        if dim == 3:
            if r is None:
                r = max(300.0, room_needed(n, sep, DEFAULT_COVER_3D, dim=3))
            return spawn_ball(c, r, n, sep, self.seed)
        if r is None:  # 300 ft, widened for a large swarm to leave room for the spacing
            r = max(300.0, room_needed(n, sep, DEFAULT_COVER))
        return spawn_disc(c, r, n, sep, self.seed)

    def zones(self) -> list[dict[str, Any]]:
        """Each ``[[zone]]`` entry with its core shape and label."""
        out = []
        for i, z in enumerate(self._d["zone"]):
            e = dict(z)
            e["index"] = i
            e["shape"] = _shape(z)
            e["label"] = z["name"] or f"zone[{i}]"
            out.append(e)
        return out

    def bounds(self) -> np.ndarray:
        """World bounds [[xmin, ymin], [xmax, ymax]]; default: the box around start, goal,
        spawn and obstacles (danger areas included), plus 10% (at least 2000 ft). In 3-D
        [[xmin, ymin, zmin], [xmax, ymax, zmax]], with the same margin, except that z
        starts at min(0, the lowest point).

        Events do not count: a relocation's goal grows the planner's box when the path
        is replanned (as ``Simulator.set_goal`` does), so the path planned at t = 0 does
        not depend on what happens later."""
        b = self._d["world"]["bounds"]
        if b is not None:
            return np.asarray(b, dtype=float)
        allp = self._extent_points()
        lo, hi = allp.min(0), allp.max(0)
        margin = max(2000.0, 0.1 * float((hi - lo).max()))
        if self.dimension == 3:  # from the ground (or the lowest point) up
            return np.array([[*(lo[:2] - margin), min(0.0, lo[2])], hi + margin])
        return np.array([lo - margin, hi + margin])

    def _extent_points(self) -> np.ndarray:
        """The spawn, start, goal, waypoints and every obstacle's (danger area's) box."""
        pts = [self.initial_positions()]
        m = self._d["mission"]
        if m is not None:
            pts += [np.asarray([p]) for p in (m["start"], m["goal"]) if p is not None]
            if m["waypoints"]:
                pts.append(np.asarray(m["waypoints"]))
        for o in self.obstacles():
            s = o["danger"] or o["shape"]
            lo, hi = s.aabb()
            pts.append(np.asarray([lo, hi]))
        return np.vstack(pts)


__all__ = ["G0", "SCHEMA", "SCHEMA3", "Scenario", "REQUIRED"]


#: What each key means, for the generated reference.
MEANING = {
    "name": "shown in plots and reports",
    "world.dimension": "2: the paper's plane (as before, bit for bit); 3: flight in [x, y, z] "
    "(see Three dimensions)",
    "description": "one line for `swarmsmc list`",
    "sim.dt": "fixed step, s",
    "sim.duration": "upper bound on simulated time, s; the run ends early at the goal",
    "sim.integrator": "fixed-step scheme; the control is held over each step",
    "sim.record_every": "keep every k-th step (Table 1 minima use every step)",
    "sim.seed": "spawn draw, random phases, sweep jitter",
    "swarm.model": "eq. (10) under SMC, the kinematic eq. (9), or the double integrator "
    "ẍ = u + f under the same SMC (holonomic; may hover)",
    "swarm.count": "number of UAVs",
    "swarm.positions": "initial positions, instead of spawn",
    "swarm.speed": "initial speed, ft/s",
    "swarm.potential": 'eq. (6) ("gazi"), or Olfati-Saber\'s finite-range α-lattice ("lattice")',
    "swarm.lattice.range": "r, ft: no interaction beyond; default 1.2·spacing",
    "swarm.lattice.h": "bump parameter h of ρ_h; default 0.9",
    "swarm.lattice.epsilon": "σ-norm ε, positions in units of spacing/7; default 1",
    "swarm.lattice.a": "attraction a, ft/s; default spacing/100",
    "swarm.lattice.b": "repulsion b ≥ a, ft/s; default spacing/10",
    "mission.arrival": "stop at the goal (the run ends), or loiter: orbit it (point-mass) "
    "or hover there (double-integrator) to the end",
    "mission.loiter_radius": "point-mass orbit, ft (default 1500); at least V²/u2_max (the "
    "tightest turn at mission.speed)",
    "swarm.formation_slots": "per UAV (along, cross) offsets in the path frame around the SGC, ft",
    "swarm.slot_gain": "k of the slot term (k/2)·Σ‖x_i − x̄ − R(θ)·o_i‖², 1/s",
    "swarm.c1": "attraction of eq. (6), 1/s",
    "swarm.c3": (
        "repulsion range of eq. (6), ft²; default δ²/ln 2000, so that c2/c1 is the paper's"
        " 2000 at any spacing (1315.6 for the default δ = 100 ft), max δ_ij²/ln 2000 for a"
        " formation, 2000 when c2 is given"
    ),
    "swarm.spacing": "δ of eq. (7); sets c2 = c1·exp(δ²/c3), with c2/c1 in (1, 10⁶]",
    "swarm.c2": "repulsion magnitude of eq. (6)",
    "swarm.formation": "per-pair δ_ij (Fig. 4b)",
    "swarm.spawn.center": "uniform draw in a disc, seeded",
    "swarm.spawn.radius": (
        "ft; no two UAVs spawn closer than δ/2 (a disc without room is refused); default"
        " 300 ft, or δ/4·sqrt(N/0.2) when larger (room to spare for a large swarm)"
    ),
    "vehicle.speed_range": "[V_min, V_max], ft/s, hard limits; default [100, 300], or "
    "[0, 300] for a double integrator (its V_min must be 0)",
    "vehicle.u1_max_g": "point-mass |u1| limit, in g (default 1.5)",
    "vehicle.u2_max_g": "point-mass |u2| limit, in g (default 3)",
    "vehicle.accel_max_g": "double-integrator ‖u‖ limit, in g (default 1.5)",
    "controller.gain": (
        "u0 of eq. (24): the paper's bound, the exact feed-forward with f̄ + ε, or a constant"
    ),
    "controller.switching": "σ(s) of eq. (22)",
    "controller.boundary_layer": "φ, ft/s (sat, tanh)",
    "controller.epsilon": "ε of eq. (24), ft/s²",
    "mission.start": "start of the reference path",
    "mission.goal": "the run ends when the SGC is within goal_tolerance",
    "mission.speed": "speed of the virtual target along the path, ft/s; within vehicle.speed_range",
    "mission.goal_tolerance": "ft",
    "mission.waypoints": "a given path (start and goal added); else planned",
    "mission.v_cmd": "kinematic runs: a constant ẋ_cmd",
    "planner.clearance": "kept by the swarm's edge from known obstacles (and danger areas), ft",
    "planner.danger_clearance": (
        "kept by the swarm's edge from radars' danger areas, ft (default: clearance)"
    ),
    "planner.turn_radius": "corner arcs of the reference path, ft",
    "obstacle_defaults.eta": "η of eq. (33), ft³/s",
    "obstacle_defaults.influence": "ρ0 of eq. (33), ft",
    "obstacle_defaults.popup_eta": "η of a pop-up (an obstacle with appear_at), ft³/s",
    "obstacle_defaults.popup_influence": "ρ0 of a pop-up, ft",
    "kind": "radar | circle | polygon | ellipse",
    "center": "ft",
    "radius": "ft (a radar's critical area)",
    "vertices": "a simple polygon, either winding; concave ones are split",
    "semi_axes": "[a, b], ft",
    "angle_deg": "rotation of the a axis",
    "agent": "0-based UAV index",
    "at": "time of failure, s",
    "half_width": "half the side of the close-up, ft",
}


#: The pop-up defaults and why, for the generated reference (numbers from
#: ``benches/popup_defaults.py``; 6 UAVs at δ = 100 ft, seeds 0 to 5).
POPUP_NOTE = [
    "Pop-ups (an `[[obstacle]]` with `appear_at`) take `obstacle_defaults.popup_eta` =",
    "3·10⁹ and `popup_influence` = 600 ft, stronger than the 10⁹ and 400 ft of known",
    "obstacles: a pop-up appears close ahead, and UAVs that cannot fly slower than V_min",
    "need an early, strong turn to pass it together. With the known-obstacle values the",
    "swarm splits around the oval and UAVs re-meet behind it: for a 700 ft pop-up on a",
    "straight route, appearing when the swarm is 4000 ft short of it, the closest pair is",
    "3.0–48.1 ft (pop-up values: 36.3–62.0 ft); in the built-in `tactical` field 29.6–34.5",
    "ft (pop-up values: 30.5–39.2 ft). No run had a collision event. Reproduce with",
    "`python benches/popup_defaults.py`.",
]

#: What is derived from the swarm keys and checked at load (swarmsmc.derived).
DERIVED_NOTE = [
    "Derived and checked when a scenario is loaded or replaced: c2 = c1·exp(δ²/c3) of",
    "eq. (7) (each c2_ij for a formation) must give 1 < c2/c1 ≤ 10⁶, and stay finite; with",
    '`controller.gain = "paper"` the bound J̄ of eq. (21) at the spawn must be finite;',
    "`mission.speed` must lie inside `vehicle.speed_range` (point-mass and double-integrator",
    "runs); the spawn",
    "keeps every pair at least δ/2 apart (the smallest δ_ij/2 for a formation) or is",
    "refused. Errors name the key you wrote (`swarm.spacing`, `swarm.formation[i][j]`,",
    "`swarm.c2`, `swarm.spawn.radius`). When `swarm.c3` is left out it is chosen so that",
    "c2/c1 is the paper's 2000 (c3 = δ²/ln 2000): the potential keeps its shape at any",
    "spacing. See docs/paper.md.",
]


def _md_kind(spec: Any) -> str:
    """The type column of the reference."""
    if isinstance(spec, Only3D):
        return _md_kind(spec.spec)
    if isinstance(spec, Num):
        t = "integer" if spec.integer else "number"
        bounds = []
        if spec.gt is not None:
            bounds.append(f"> {spec.gt:g}")
        if spec.ge is not None:
            bounds.append(f"≥ {spec.ge:g}")
        if spec.le is not None:
            bounds.append(f"≤ {spec.le:g}")
        if spec.lt is not None:
            bounds.append(f"< {spec.lt:g}")
        return t + (f" ({', '.join(bounds)})" if bounds else "")
    if isinstance(spec, Str):
        return " \\| ".join(f'"{c}"' for c in spec.choices) if spec.choices else "string"
    if isinstance(spec, OneOf):
        return " \\| ".join(f'"{c}"' for c in spec.choices) + " \\| number"
    if isinstance(spec, Nullable):
        return f'{_md_kind(spec.number)} \\| "{DEFAULT_WORD}"'
    if isinstance(spec, IntChoice):
        return " \\| ".join(str(c) for c in spec.choices)
    if isinstance(spec, Bool):
        return "true \\| false"
    if isinstance(spec, Point):
        if spec.dim == 3:
            return "[x, y, z]" if spec.space else "[a, b, c]"
        return "[x, y] ([x, y, z] in 3-D)" if spec.space else "[x, y]"
    if isinstance(spec, Points):
        rows = "[[x, y], ...]" + (" ([[x, y, z], ...] in 3-D)" if spec.space else "")
        return f"{rows} (≥ {spec.min_len})"
    if isinstance(spec, Matrix):
        return "N×N matrix"
    if isinstance(spec, Tagged):
        return "table"
    return type(spec).__name__


def _md_default(spec: Any) -> str:
    """The default column of the reference."""
    if isinstance(spec, Only3D):
        return _md_default(spec.spec)
    if spec.default is REQUIRED:
        return "**required**"
    if spec.default is None:
        return "—"
    if isinstance(spec.default, str):
        return f'"{spec.default}"'
    if isinstance(spec.default, bool):
        return "true" if spec.default else "false"
    return f"{spec.default!r}"


def _md_table(lines: list[str], fields: dict[str, Any], prefix: str) -> None:
    """The rows of `fields` (keys under `prefix`), then a section per sub-table."""
    rows = []
    subs = []
    for k, spec in fields.items():
        inner = spec.spec if isinstance(spec, Only3D) else spec
        if isinstance(inner, Table):
            subs.append((f"{prefix}{k}", inner.fields, spec is not inner))
            continue
        if isinstance(spec, TableList | Refused3D):
            continue
        doc = spec.doc or MEANING.get(f"{prefix}{k}", MEANING.get(k, ""))
        if isinstance(spec, Only3D):
            doc = f"**3-D only**: {doc}"
        doc = doc.replace("|", "\\|")
        rows.append(f"| `{prefix}{k}` | {_md_kind(spec)} | {_md_default(spec)} | {doc} |")
    if rows:
        lines.extend(["| key | type | default | meaning |", "|---|---|---|---|", *rows, ""])
    for name, f, only3d in subs:
        lines.extend([f"## `[{name}]`" + (" (3-D only)" if only3d else ""), ""])
        _md_table(lines, f, f"{name}.")


#: The 3-D part of the reference, before its tables.
THREE_D_NOTE = [
    "## Three dimensions",
    "",
    "With `world.dimension = 3` every point in space is `[x, y, z]` (ft, z up): "
    "`swarm.spawn.center`,",
    "the rows of `swarm.positions`, `mission.start`, `mission.goal`, `mission.v_cmd`, the rows of",
    "`mission.waypoints`, obstacle centres (sphere, cuboid, radar), an obstacle's `velocity`",
    "and `world.bounds` (`[[xmin, ymin, zmin], [xmax, ymax, zmax]]`; default: the 2-D box and",
    "margin in x and y, and in z from min(0, the lowest point) to the highest top plus the "
    "margin).",
    "A 2-element point in 3-D, or a 3-element one in 2-D, is an error. The spawn is a seeded",
    "uniform draw in a ball of `swarm.spawn.radius`, no two UAVs closer than δ/2. The keys marked",
    "**3-D only** above are errors in a 2-D world. A cylinder's `center` is its vertical axis",
    "`[x, y]`, and a prism's `shape` is a 2-D circle, polygon or ellipse table, checked as that",
    "2-D obstacle is. In 3-D the 2-D kinds are errors (give them a floor and a ceiling as "
    '`kind = "prism"`),',
    "and so are the 3-D kinds in 2-D.",
    "",
    "Not available with `world.dimension = 3` yet (refused when the scenario is loaded, naming the",
    "key): `[[event]]` of kinds `sensing`, `communication` and `safety`, `[[zone]]`, any",
    '`[sensing]` or `[communication]` key other than its default, `[safety] filter = "cbf"`,',
    "`swarm.formation_slots`, and an obstacle's `detect_range` and `disappear_at`. `[[failure]]`",
    "and `[[event]]` of kinds `failure`, `relocate`, `formation` and `controller` work as in 2-D",
    "(failures first at a step, then the others in file order; one at exactly `sim.duration`",
    "applies at the last frame).",
    "",
    "### `[[obstacle]]` in 3-D",
    "",
    "Common keys (as in 2-D; `velocity` is `[vx, vy, vz]`):",
    "",
]


def _markdown_3d(lines: list[str]) -> None:
    lines.extend(THREE_D_NOTE)
    _md_table(lines, _COMMON_OBSTACLE_3D, "")
    for kname, f in _OBSTACLE_KINDS_3D.items():
        lines.extend([f'`kind = "{kname}"` (3-D):', ""])
        _md_table(lines, f, "")


def schema_markdown() -> str:
    """The scenario reference (``docs/scenario.md``), generated from :data:`SCHEMA` and
    :data:`SCHEMA3`."""
    lines = [
        "# Scenario files",
        "",
        "Generated from `swarmsmc.scenario.SCHEMA` by `swarmsmc.scenario.schema_markdown()`",
        "(a test keeps this file in step). Units: ft, s, rad; keys ending in `_deg` are degrees.",
        "An unknown key is an error. `—` means absent by default (see the notes).",
        "",
        "Notes: `swarm.count` (or `swarm.positions`) is required, and `mission.start` and",
        "`mission.goal` for point-mass and double-integrator runs. Give at most one of",
        "`swarm.c2`, `swarm.spacing`, `swarm.formation` (default: spacing 100 ft).",
        "`world.bounds` defaults to the box around start, goal, spawn and obstacles plus 10%",
        "(≥ 2000 ft). `swarm.spawn.center` defaults",
        "to `mission.start`; `swarm.heading_deg` to the direction of the path's first leg. An",
        "obstacle's `eta` and `influence` default to `[obstacle_defaults]`. A radar's",
        "`danger_radius` is seen by the planner only. `world.dimension = 3` flies in",
        "`[x, y, z]` (see [Three dimensions](#three-dimensions)).",
        "",
        *POPUP_NOTE,
        "",
        *DERIVED_NOTE,
        "",
    ]
    _md_table(lines, {k: v for k, v in SCHEMA.items() if not isinstance(v, Table | TableList)}, "")
    for k, v in SCHEMA.items():
        if isinstance(v, Table):
            lines.extend([f"## `[{k}]`", ""])
            _md_table(lines, v.fields, f"{k}.")
    lines.extend(["## `[[obstacle]]`", "", "Common keys:", ""])
    _md_table(lines, _COMMON_OBSTACLE, "")
    for kname, f in _OBSTACLE_KINDS.items():
        lines.extend([f'`kind = "{kname}"`:', ""])
        _md_table(lines, f, "")
    lines.extend(["## `[[failure]]`", ""])
    _md_table(lines, _failure_fields({}, ""), "")
    lines.extend(
        [
            "## `[[event]]`",
            "",
            "A change in flight, applied at the first step at or after `at` (the same change",
            "through `Simulator` at that step gives the same bits). Every event has `at` and",
            "`kind`; a controller event changes only the keys it gives. See",
            "[docs/runtime.md](runtime.md).",
            "",
        ]
    )
    for kname, f in _EVENT_KINDS.items():
        lines.extend([f'`kind = "{kname}"`:', ""])
        _md_table(lines, f, "")
    lines.extend(["## `[[zoom]]` (figures only)", ""])
    _md_table(lines, _zoom_fields({}, ""), "")
    _markdown_3d(lines)
    return "\n".join(lines).rstrip() + "\n"
