"""The 3-D section of ``swarmsmc reproduce`` (issue 27): Fig. 7's reference tracking in
three dimensions, on the built-in ``terrain`` (docs/3d.md)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import plot
from .result import Result
from .scenario import Scenario


def _row(res: Result, sc: Scenario) -> dict[str, float]:
    """The numbers of the section, each measured on the run."""
    err = res.tracking_error()
    ok = np.isfinite(err)
    dz = np.abs(res.sgc[:, 2] - res.reference[:, 2])
    m = res.min_distances()
    st = res.stats
    lim = sc["vehicle"]
    return {
        "ttg": res.time_to_goal if res.reached_goal else math.nan,
        "rms": float(np.sqrt(np.mean(err[ok] ** 2))),
        "max": float(err[ok].max()),
        "dz_max": float(np.nanmax(dz)),
        "climb": float(res.positions[..., 2].max() - res.positions[0, :, 2].mean()),
        "pair": float(np.nanmin(m.inter_uav)),
        "obstacle": float(np.nanmin(m.known_obstacle)),
        "u3": float(np.abs(res.controls[..., 2]).max()),
        "u3_max": lim["u3_max_g"] * sc.g,
        "gamma": float(np.degrees(np.abs(res.flight_path).max())),
        "gamma_max": float(min(abs(v) for v in lim["flight_path_deg"])),
        "outside": st["sliding_layer"]["steps_outside_after_entry"],
        "collisions": len(res.collisions),
    }


def three_d(out: Path, simulate) -> list[str]:
    """Runs ``terrain``, writes its figures into ``out``, returns the report's lines."""
    from . import plot3d

    sc = Scenario.builtin("terrain")
    res = simulate(sc)
    title = "Fig. 7 in 3-D: tracking a route that climbs over two ridges"
    plot.save(plot3d.overview(res, title=title), out / "fig7_3d_terrain.png")
    plot.save(plot3d.figure3d(res, title=title, z_exaggeration=5.0), out / "fig7_3d_view.png")
    r = _row(res, sc)
    route = res.meta.get("route", {})
    return [
        "## Fig. 7 in three dimensions: `terrain`",
        "",
        "The 3-D point mass (x, y, z, V, ψ, γ) under the same law, u = T(ψ, γ)ᵀ(ẍ_cmd − ff − "
        "u0·σ(s)), tracks the planar Voronoi route plus the lowest altitude profile at "
        f"{sc['planner.max_climb_deg']:g}° (docs/3d.md): two ridges (prisms) overflown "
        f"(obstacles {route.get('overflown')}), a peak too high to overfly routed around "
        f"(obstacles {route.get('around')}).",
        "",
        "| goal (s) | SGC tracking RMS / max (ft) | vertical error max (ft) | climb (ft) "
        "| closest pair (ft) | closest to an obstacle (ft) | max |u3| / limit (ft/s²) "
        "| max |γ| / limit (°) | steps with ‖s‖∞ > φ after entry | collisions |",
        "|---|---|---|---|---|---|---|---|---|---|",
        f"| {r['ttg']:.1f} | {r['rms']:.1f} / {r['max']:.1f} | {r['dz_max']:.1f} "
        f"| {r['climb']:.0f} | {r['pair']:.1f} | {r['obstacle']:.1f} "
        f"| {r['u3']:.1f} / {r['u3_max']:.1f} | {r['gamma']:.1f} / {r['gamma_max']:g} "
        f"| {r['outside']} | {r['collisions']} |",
        "",
        "![terrain: top view and altitude profile](fig7_3d_terrain.png) "
        "![terrain in 3-D](fig7_3d_view.png)",
        "",
    ]
