"""Quantities derived from a scenario, and the load-time checks on them.

The swarm keys the user writes (``swarm.spacing``, ``swarm.c1``, ``swarm.c2``,
``swarm.c3``, ``swarm.formation``) set the constants of eq. (6) only indirectly: c2 is
``c1·exp(δ²/c3)`` (eq. 7) and a formation's ``c2_ij = c1·exp(δ_ij²/c3)``. Those can be
absurd (``spacing = 1000`` with ``c3 = 2000`` gives c2/c1 = 1.4·10²¹⁷) or overflow, and
the closed loop then fails in ways no error names. So they are checked when a scenario
is loaded or replaced, and an error names the key the user wrote.

Defaults (documented in ``docs/scenario.md`` and ``docs/paper.md``):

- ``swarm.c3`` when not given: ``δ²/ln 2000`` for a swarm set by its spacing (the default
  spacing of 100 ft included), so that c2/c1 is the paper's 20/0.01 = 2000 at any spacing
  and the potential keeps its shape (:data:`PAPER_RATIO`); ``max δ_ij²/ln 2000`` for a
  formation; 2000 ft² when c2 is given.

Checks (raising :class:`~swarmsmc._schema.Invalid` at the key path):

- the repulsion-to-attraction ratio c2/c1 (for each pair of a formation) lies in
  ``(1, MAX_RATIO]``: at 1 or below there is no spacing (eq. 7 has no root) and the swarm
  collapses; above :data:`MAX_RATIO` the close-range repulsion is so steep that the
  inputs saturate and the tracking error and collisions grow (see :data:`MAX_RATIO`);
- c2 is finite (below 1e300), and, for ``controller.gain = "paper"``, so is the bound
  ``J̄ = N·β·(K + α + ‖ẋ_cmd‖)`` of eq. (21) at the spawn, with β the worst case of
  eq. (19) over all pair distances (:func:`beta_max`; an infinite J̄ would make
  ``u0·σ(s)`` NaN where s = 0). This is the swarm part of the bound; the obstacle term
  of eq. (19) is the simulator's;
- ``mission.speed`` lies inside ``vehicle.speed_range`` for point-mass and
  double-integrator runs (the virtual
  target must move at a speed the UAVs can fly);
- the spawn keeps its promised minimum spacing (:mod:`swarmsmc.spawn`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._schema import Invalid
from .physics import SECOND_ORDER

#: The paper's c2/c1 = 20/0.01 (§5.1). With c3 left out, c3 = δ²/ln(PAPER_RATIO).
PAPER_RATIO = 2000.0
#: Old and fallback default for c3 (ft²) when c2 is given directly.
C3_WITH_C2 = 2000.0
#: The largest c2/c1 accepted. Measured on the built-in `tracking` field (6 UAVs, δ = 100
#: and 300 ft, c3 chosen for each ratio): up to 10⁴ the closed loop flies as at the
#: paper's 2000; at 10⁶ |u1| is at its limit 6-8% of the time and the RMS tracking error
#: grows by half; from 10⁸ on the tracking error is 4-50 times larger and collision
#: events appear.
MAX_RATIO = 1.0e6
_MAX_SHOWN = "10⁶"  # MAX_RATIO as printed in messages
#: Largest finite magnitude accepted for derived constants and bounds.
_HUGE = 1.0e300


def default_c3(sw: dict[str, Any]) -> float:
    """c3 for a swarm table that does not give it (see the module docstring)."""
    if sw["formation"] is not None:
        f = np.asarray(sw["formation"], dtype=float)
        off = f[~np.eye(len(f), dtype=bool)]
        return _c3_for(float(off.max()), "swarm.formation") if off.size else C3_WITH_C2
    if sw["c2"] is not None:
        return C3_WITH_C2
    return _c3_for(float(sw["spacing"]), "swarm.spacing")


def _c3_for(delta: float, key: str) -> float:
    """δ²/ln 2000, refused where δ² overflows (a spacing beyond ~1e150 ft)."""
    if not abs(delta) < 1e150:
        raise Invalid(key, f"δ = {delta:g} ft is too large to derive c3 = δ²/ln 2000 from")
    return delta * delta / math.log(PAPER_RATIO)


def fill_c3(sw: dict[str, Any]) -> None:
    """Fills ``sw["c3"]`` in place when the user left it out (spacing already filled)."""
    if sw["c3"] is None:
        sw["c3"] = default_c3(sw)


def _fix(sw: dict[str, Any], c3_given: bool) -> str:
    if c3_given:
        return "; raise swarm.c3 or leave it out (then c3 = δ²/ln 2000, so c2/c1 = 2000)"
    return ""


def _check_ratio(path: str, what: str, log_ratio: float, c3_hint: str) -> None:
    if log_ratio <= 0:
        raise Invalid(
            path,
            f"{what} gives c2/c1 = {math.exp(log_ratio):.4g}; it must be > 1 "
            "for eq. (7) to have a spacing (else the swarm collapses)",
        )
    if log_ratio > math.log(MAX_RATIO):
        shown = f"{math.exp(log_ratio):.3g}" if log_ratio < 700 else f"e^{log_ratio:.4g}"
        raise Invalid(
            path,
            f"{what} gives c2/c1 = {shown}, above the {_MAX_SHOWN} the closed loop "
            f"tolerates (the paper's is 2000){c3_hint}",
        )


def check_potential(sw: dict[str, Any], c3_given: bool) -> None:
    """c2/c1 of eq. (7) (per pair for a formation) is in (1, MAX_RATIO] and c2 is finite."""
    c1, c3 = sw["c1"], sw["c3"]
    hint = _fix(sw, c3_given)
    if sw["formation"] is not None:
        f = sw["formation"]
        for i in range(len(f)):
            for j in range(i + 1, len(f)):
                d = f[i][j]
                _check_ratio(
                    f"swarm.formation[{i}][{j}]",
                    f"δ_ij = {d:g} ft with c3 = {c3:g} ft²",
                    d * d / c3,
                    hint,
                )
        n = len(f)
        lr = max((f[i][j] * f[i][j] / c3 for i in range(n) for j in range(n) if i != j), default=0)
    elif sw["c2"] is not None:
        lr = math.log(sw["c2"] / c1)
        _check_ratio("swarm.c2", f"c2 = {sw['c2']:g} with c1 = {c1:g}", lr, "")
    else:
        d = sw["spacing"]
        lr = d * d / c3
        _check_ratio("swarm.spacing", f"δ = {d:g} ft with c3 = {c3:g} ft²", lr, hint)
    if not (lr < 709.0 and c1 * math.exp(lr) < _HUGE):
        raise Invalid("swarm.c1", f"c1 = {c1:g} makes c2 = c1·exp(δ²/c3) overflow")


def check_spacing(path: str, delta: float, sw: dict[str, Any]) -> None:
    """A spacing δ (a formation event's, or one pair's) under the swarm's c1 and c3: the
    same bounds as ``swarm.spacing``, named at `path`."""
    c1, c3 = sw["c1"], sw["c3"]
    lr = delta * delta / c3
    _check_ratio(path, f"δ = {delta:g} ft with c3 = {c3:g} ft²", lr, "; raise swarm.c3")
    if not (lr < 709.0 and c1 * math.exp(lr) < _HUGE):
        raise Invalid(path, f"with swarm.c1 = {c1:g}, c2 = c1·exp(δ²/c3) overflows")


def beta_max(n: int, c1: float, c2_max: float) -> float:
    """The worst case over all pair distances of β in eq. (19): each off-diagonal block
    is at most ``max(c1, c2) + 2·c2/e`` (the maximum of ``|c1 − w| + 2·w·r²/c3`` with
    ``w = c2·e^{−r²/c3}``), and the diagonal block the sum of its row."""
    return max(n - 1, 1) * (max(c1, c2_max) + 2.0 * c2_max / math.e)


def check_start(sc: Any, x0: np.ndarray) -> None:
    """For ``controller.gain = "paper"``: the bound J̄ of eq. (21) at the spawn is finite."""
    d = sc._d
    sw = d["swarm"]
    if d["controller"]["gain"] != "paper" or sw["model"] not in SECOND_ORDER or len(x0) < 2:
        return
    pot = sc.potential()
    if pot.c2 is None and pot.c2_matrix is None:
        return  # the lattice: its own finite Hessian bound (src/potential/lattice.rs)
    with np.errstate(all="ignore"):
        alpha = float(np.hypot(*pot.gradient(x0).T).max())
    c2m = pot.c2 if pot.c2 is not None else float(np.max(pot.c2_matrix))
    m = d["mission"]
    v = d["vehicle"]["speed_range"][1] + m["speed"] + m["max_correction"]
    jbar = len(x0) * beta_max(len(x0), sw["c1"], c2m) * (2 * alpha + 2 * v)
    if not jbar < _HUGE:
        raise Invalid(
            "swarm.c1",
            f'with controller.gain = "paper", c1 = {sw["c1"]:g} (c2 = {c2m:.3g}) makes the '
            "bound J̄ = N·β·(K + α + ‖ẋ_cmd‖) of eq. (21) overflow at the spawn; use a "
            'smaller c1 or gain = "equivalent"',
        )


def check_mission_speed(d: dict[str, Any]) -> None:
    """A point-mass (or double-integrator) swarm's virtual target moves at a speed inside
    the vehicle's range."""
    m = d["mission"]
    if d["swarm"]["model"] not in SECOND_ORDER or m is None:
        return
    lo, hi = d["vehicle"]["speed_range"]
    if not lo <= m["speed"] <= hi:
        raise Invalid(
            "mission.speed",
            f"must be within vehicle.speed_range {[lo, hi]} (the UAVs cannot follow a target "
            f"{'faster than V_max' if m['speed'] > hi else 'slower than V_min'}), "
            f"got {m['speed']!r}",
        )


def min_spacing(sw: dict[str, Any]) -> float:
    """δ, or the smallest δ_ij of a formation, or eq. (7)'s δ for a given c2."""
    if sw["formation"] is not None:
        f = np.asarray(sw["formation"], dtype=float)
        off = f[~np.eye(len(f), dtype=bool)]
        return float(off.min()) if off.size else 0.0
    if sw["c2"] is not None:
        return math.sqrt(sw["c3"] * math.log(sw["c2"] / sw["c1"]))
    return float(sw["spacing"])


__all__ = [
    "MAX_RATIO",
    "PAPER_RATIO",
    "beta_max",
    "check_mission_speed",
    "check_potential",
    "check_spacing",
    "check_start",
    "default_c3",
    "fill_c3",
    "min_spacing",
]
