"""``swarmsmc reproduce``: every figure and table of the paper's §5, side by side with
the paper's numbers, written to ``DIR/report.md``."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from . import _core, plot
from ._io import write_text
from ._reproduce3d import three_d
from .result import Result, obstacle_ft
from .scenario import Scenario
from .simulator import simulate

# Table 1 of the paper (ft), at δ = 100 ft.
PAPER_TABLE1 = {
    "inter_uav": [51.23, 32.97, 51.23, 44.74, 55.13, 32.97],
    "known_obstacle": [74.28, 80.48, 66.91, 49.39, 39.47, 45.25],
    "popup": [79.49, 65.20, 28.42, 96.71, 38.39, 58.39],
}


def _pairs(P: np.ndarray) -> np.ndarray:
    d = np.hypot(*(P[:, None] - P[None]).transpose(2, 0, 1))
    return d[np.triu_indices(len(P), 1)]


def _fig(name: str, out: Path) -> Path:
    return out / f"{name}.png"


def _trajectory_figure(res: Result, sc: Scenario, path: Path, title: str) -> None:
    plt = plot._plt()
    fig, ax = plt.subplots(figsize=(9, 8), dpi=110)
    plot.trajectories(res, ax=ax, scenario=sc)
    ax.set_title(title, fontsize=10)
    plot.save(fig, path)


def _beyond_the_paper(out: Path) -> list[str]:
    """The open world the paper's conclusion names: reconfiguration, relocation and a
    moving threat, each with its closest pair, closest approaches and time to goal."""
    lines = [
        "## Beyond the paper: a world that changes in flight",
        "",
        "The paper's conclusion says the method handles varying environments \"by simply "
        'adding a potential function" and serves formation reconfiguration and relocation. '
        "These runs change the world while the swarm flies (see docs/runtime.md).",
        "",
        "| scenario | what changes | closest pair (ft) | closest to an obstacle (ft) | goal (s) |",
        "|---|---|---|---|---|",
    ]
    what = {
        "reconfigure": "line abreast → V at 60 s → line at 150 s (20 s blends)",
        "relocate": "the goal moves at 200 s; the path is replanned from the SGC",
        "crossing": "a threat crosses the route at 150 ft/s",
    }
    figs = []
    for name, text in what.items():
        sc = Scenario.builtin(name)
        res = simulate(sc)
        _trajectory_figure(res, sc, _fig(f"beyond_{name}", out), f"{name}: {text}")
        figs.append(f"![{name}](beyond_{name}.png)")
        m = res.min_distances()
        obst = np.concatenate([m.known_obstacle, m.popup])
        near = obstacle_ft(float(np.nanmin(obst)), 1) if np.isfinite(obst).any() else "—"
        ttg = f"{res.time_to_goal:.1f}" if res.reached_goal else "not reached"
        lines.append(f"| `{name}` | {text} | {np.nanmin(m.inter_uav):.1f} | {near} | {ttg} |")
    return [*lines, "", " ".join(figs), ""]


def _hover(out: Path) -> list[str]:
    """The double integrator (docs/physics.md): the built-in `hover`, its arrival, its
    hold at the goal and the limits it kept."""
    sc = Scenario.builtin("hover")
    res = simulate(sc)
    _trajectory_figure(res, sc, _fig("beyond_hover", out), "hover: a double integrator")
    plot.save(plot.time_series(res, g=sc.g), _fig("beyond_hover_time_series", out))
    ttg = res.time_to_goal
    late = res.t > (ttg if ttg is not None else np.inf) + 150.0
    goal = np.asarray(sc["mission.goal"], float)
    hold = float(np.hypot(*(res.sgc[late] - goal).T).max()) if late.any() else math.nan
    a_max = sc["vehicle.accel_max_g"] * sc.g
    v_max = sc["vehicle.speed_range"][1]
    u = float(np.hypot(res.controls[..., 0], res.controls[..., 1]).max())
    still = float(res.speeds[late].max()) if late.any() else math.nan
    return [
        "## Beyond the paper: vehicles that hover",
        "",
        '`swarm.model = "double-integrator"`: ẍ = u + f, ‖u‖ ≤ a_max, ‖ẋ‖ ≤ v_max, under '
        'the same sliding surface (eq. 15); `mission.arrival = "loiter"` holds it at the '
        "goal (docs/physics.md).",
        "",
        "| scenario | goal (s) | SGC to the goal, from 150 s after (ft) | top speed then (ft/s) "
        "| max ‖u‖ / a_max (ft/s²) | top speed / v_max (ft/s) | closest pair (ft) |",
        "|---|---|---|---|---|---|---|",
        f"| `hover` | {'not reached' if ttg is None else f'{ttg:.1f}'} | ≤ {hold:.3f} | {still:.3f} "
        f"| {u:.1f} / {a_max:.1f} | {res.speeds.max():.1f} / {v_max:.0f} "
        f"| {np.nanmin(res.min_distances().inter_uav):.1f} |",
        "",
        "![hover](beyond_hover.png) ![hover: ‖s‖, u_x, u_y, V](beyond_hover_time_series.png)",
        "",
    ]


#: The decentralized section (issue 24): `tracking` with ``communication.sgc =
#: "consensus"``, one key varied at a time and every other one exact (unlimited range,
#: no delay, no loss), each point over these seeds (``sim.seed``: the spawn draw and
#: the lost messages). The sensing ranges are in units of the spacing δ.
DECENTRAL_SEEDS = (0, 1, 2)
DECENTRAL_SWEEPS = (
    ("latency", "communication.latency", (0.0, 0.1, 0.2, 0.5, 1.0), "s"),
    ("loss", "communication.loss", (0.0, 0.1, 0.2, 0.3, 0.5), ""),
    ("sensing range", "sensing.range", (2.0, 4.0, 6.0, 10.0), "δ"),
)
DECENTRAL_METRICS = {
    "tracking_rms": "SGC tracking RMS",
    "sgc_estimate_rms": "SGC estimate RMS",
    "min_inter_uav": "closest pair (Table 1)",
}


def decentral_metrics(res: Result) -> dict[str, float]:
    """The section's three numbers of one run (ft): ``res.tracking_rms()``, the
    estimate RMS over every step and UAV, and Table 1's closest inter-UAV distance."""
    return {
        "tracking_rms": float(res.tracking_rms()),
        "sgc_estimate_rms": float(res.stats["sgc_estimate_rms"]),
        "min_inter_uav": float(np.nanmin(res.min_distances().inter_uav)),
    }


def decentral_point(sc: Scenario, overrides: dict) -> dict:
    """One point of the section: `sc` with `overrides`, over DECENTRAL_SEEDS; each
    metric (and the closest approach to a known obstacle) as an array over the seeds,
    and the runs' arrivals, collisions and largest number of sensing groups."""
    runs = [simulate(sc.replace(**overrides, **{"sim.seed": s})) for s in DECENTRAL_SEEDS]
    ms = [decentral_metrics(r) for r in runs]
    point: dict = {k: np.array([m[k] for m in ms]) for k in DECENTRAL_METRICS}
    point["min_known_obstacle"] = np.array(
        [float(np.nanmin(r.min_distances().known_obstacle)) for r in runs]
    )
    point["reached"] = sum(r.reached_goal for r in runs)
    point["collisions"] = sum(len(r.collisions) for r in runs)
    point["groups"] = max(int(r.stats["components_max"]) for r in runs)
    return point


def _decentral_runs(sc: Scenario) -> tuple[dict, list[tuple[str, float, dict]]]:
    """The exact reference and every (sweep label, value, point) of the section."""
    exact = decentral_point(sc, {})
    rows = []
    for label, key, values, _ in DECENTRAL_SWEEPS:
        for v in values:
            x = v * sc.spacing if key == "sensing.range" else v
            rows.append((label, v, decentral_point(sc, {"communication.sgc": "consensus", key: x})))
    return exact, rows


def _decentral_figure(exact: dict, rows: list, path: Path) -> None:
    """Three panels (latency, loss, sensing range): each metric's mean over the seeds
    with min–max bars, and the exact run's mean as a dashed line."""
    plt = plot._plt()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), dpi=110, sharey=True)
    colors = dict(zip(DECENTRAL_METRICS, ("C0", "C3", "C2"), strict=True))
    for ax, (label, _, _, unit) in zip(axes, DECENTRAL_SWEEPS, strict=True):
        pts = [(v, p) for lab, v, p in rows if lab == label]
        x = np.array([v for v, _ in pts])
        for k, name in DECENTRAL_METRICS.items():
            y = np.array([p[k] for _, p in pts])
            mean = y.mean(axis=1)
            err = np.vstack([mean - y.min(axis=1), y.max(axis=1) - mean])
            ax.errorbar(x, mean, yerr=err, color=colors[k], marker="o", capsize=3, label=name)
            if k != "sgc_estimate_rms":  # the exact run's estimate is the SGC itself
                ref = float(exact[k].mean())
                ax.axhline(ref, color=colors[k], ls="--", lw=1, label=f"{name}, exact")
        ax.set_yscale("log")
        ax.set_xlabel(f"{label} ({unit})" if unit else f"{label} (probability)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("ft (mean over seeds, min–max bars)")
    axes[0].legend(fontsize=8, loc="best")
    fig.suptitle(
        'tracking with communication.sgc = "consensus": one setting varied, the others '
        f"exact; seeds {', '.join(map(str, DECENTRAL_SEEDS))}",
        fontsize=10,
    )
    plot.save(fig, path)


def _cell(a: np.ndarray, signed: bool = False) -> str:
    """mean [min–max]; for a signed obstacle distance, "(inside)" if any run went in."""
    inside = " (inside)" if signed and a.min() < 0 else ""
    return f"{a.mean():.2f} [{a.min():.2f}–{a.max():.2f}]{inside}"


def _decentralized(out: Path) -> list[str]:
    """Issue 24: the paper's method when each UAV knows the SGC only by its own
    consensus estimate, against latency, loss and sensing range, with seeds."""
    t0 = time.perf_counter()
    sc = Scenario.builtin("tracking")
    exact, rows = _decentral_runs(sc)
    _decentral_figure(exact, rows, _fig("beyond_decentralized", out))
    n = len(DECENTRAL_SEEDS) * (len(rows) + 1)
    rho0 = sc["obstacle_defaults.influence"]
    lines = [
        "## Decentralized: the paper's method without exact information",
        "",
        "The paper gives every UAV the exact SGC. Here each UAV forms its reference "
        "(eqs. 8–9) from its own estimate of the SGC, by dynamic average consensus over "
        'its links (`communication.sgc = "consensus"`, docs/decentralized.md), on the '
        "`tracking` scenario with one setting varied at a time and the others exact. The "
        "sensing range is in units of δ = "
        f"{sc.spacing:g} ft. Each cell is the mean [min–max] over seeds "
        f"{', '.join(map(str, DECENTRAL_SEEDS))} (`sim.seed`: the spawn and the lost "
        "messages); the closest pair is Table 1's inter-UAV minimum over the swarm, at "
        "every integration step. The built-in `decentralized` combines 4 δ, 10 δ links, "
        "0.2 s, 20 % and a jamming zone.",
        "",
        "| varied | value | SGC tracking RMS (ft) | SGC estimate RMS (ft) "
        "| closest pair (ft) | closest to an obstacle (ft) | goal reached | collisions "
        "| sensing groups (max) |",
        "|---|---|---|---|---|---|---|---|---|",
        _decentral_row("exact SGC (the paper)", "—", exact),
    ]
    units = {label: unit for label, _, _, unit in DECENTRAL_SWEEPS}
    for label, v, p in rows:
        unit = units[label]
        lines.append(_decentral_row(label, f"{v:g}{' ' + unit if unit else ''}", p))
    lines += [
        "",
        "Latency is what costs. A late message is carried forward at the velocity its "
        "sender had when it sent it, so the estimate's error grows at each turn of the "
        "path and decays only slowly on the straight legs after; each UAV's reference "
        "(eqs. 8–9) comes from its own estimate, so the tracking error grows with it. "
        "Loss costs little: with unlimited links every UAV still hears most of the "
        "others at every step. The sensing range "
        f"bounds what pushes and pulls: an obstacle acts within ρ0 = {rho0:g} ft of its "
        "edge, and the swarm spans less than 3 δ, so from 4 δ on everything that acts is "
        "in range and those rows are the unlimited run's (to rounding). At 2 δ an "
        "obstacle pushes only from within 2 δ, so the swarm passes closer to T1–T3 and "
        "strays less from the path: the tracking error drops, the obstacle margin too.",
        "",
        f"{n} runs in {time.perf_counter() - t0:.1f} s.",
        "",
        "![decentralized](beyond_decentralized.png)",
        "",
    ]
    return lines


def _decentral_row(label: str, value: str, p: dict) -> str:
    cells = " | ".join(
        [*(_cell(p[k]) for k in DECENTRAL_METRICS), _cell(p["min_known_obstacle"], signed=True)]
    )
    k = len(DECENTRAL_SEEDS)
    return (
        f"| {label} | {value} | {cells} | {p['reached']}/{k} | {p['collisions']} | {p['groups']} |"
    )


def _fig4a(out: Path) -> list[str]:
    """Fig. 4a: the aggregation run, its figure, δ against the paper's and the drift."""
    sc = Scenario.builtin("aggregation")
    res = simulate(sc)
    _trajectory_figure(res, sc, _fig("fig4a_aggregation", out), "Fig. 4a: swarm aggregation")
    pot = sc.potential()
    d = pot.equilibrium_distance
    pair_min = min(float(np.nanmin(res.min_distances().inter_uav)), math.inf)
    drift = float(np.hypot(*(res.sgc[-1] - res.sgc[0])))
    return [
        "## Fig. 4a: aggregation",
        "",
        "| quantity | swarmsmc | paper |",
        "|---|---|---|",
        f"| δ = sqrt(c3·ln(c2/c1)), c1 = 0.01, c2 = 20, c3 = 10⁴ | {d:.1f} ft | 273 ft (a rounding slip; eq. 7 gives 275.7) |",
        f"| agents, collisions | {sc.count}, {len(res.collisions)} | 'without any collision' |",
        f"| closest approach during the run | {pair_min:.1f} ft | — |",
        f"| SGC drift (Theorem 1: stationary) | {drift:.2e} ft | 0 |",
        "",
        "![Fig. 4a](fig4a_aggregation.png)",
        "",
    ]


def _fig4b(out: Path) -> list[str]:
    """Fig. 4b: the formation run, its figure and its largest pair-distance error."""
    sc = Scenario.builtin("formation")
    res = simulate(sc)
    _trajectory_figure(res, sc, _fig("fig4b_formation", out), "Fig. 4b: triangular formation")
    D = np.asarray(sc["swarm.formation"])
    err = np.abs(_pairs(res.positions[-1]) - D[np.triu_indices(len(D), 1)])
    return [
        "## Fig. 4b: formation",
        "",
        f"Six agents, δ_ij ∈ {{100, 100√3, 200}} ft. After {res.t[-1]:.0f} s the largest pair-distance "
        f"error is {err.max():.2e} ft (mean {err.mean():.2e} ft); collisions: {len(res.collisions)}.",
        "",
        "![Fig. 4b](fig4b_formation.png)",
        "",
    ]


def _figs5_6(out: Path) -> list[str]:
    """Figs 5 and 6: the foraging field's potential, the foraging run and its minima."""
    sc = Scenario.builtin("foraging")
    plt = plot._plt()
    fig, ax = plt.subplots(figsize=(9, 7), dpi=110)
    plot.potential_field(sc, ax=ax)
    plot.save(fig, _fig("fig5_potential", out))
    res = simulate(sc)
    _trajectory_figure(res, sc, _fig("fig6_foraging", out), "Fig. 6: foraging swarm")
    m = res.min_distances()
    return [
        "## Figs 5 and 6: potential field, foraging swarm",
        "",
        f"The swarm {'reaches' if res.reached_goal else 'does not reach'} the goal"
        f"{f' at t = {res.time_to_goal:.1f} s' if res.reached_goal else ''}; the closest approach to a threat "
        f"is {obstacle_ft(float(np.nanmin(m.known_obstacle)), 1)} ft, between UAVs "
        f"{np.nanmin(m.inter_uav):.1f} ft; "
        f"collisions: {len(res.collisions)}.",
        "",
        "![Fig. 5](fig5_potential.png) ![Fig. 6](fig6_foraging.png)",
        "",
    ]


def _fig7(out: Path) -> list[str]:
    """Fig. 7: the tracking run, its time series, tracking error and control limits."""
    sc = Scenario.builtin("tracking")
    res = simulate(sc)
    _trajectory_figure(
        res, sc, _fig("fig7_tracking", out), "Fig. 7: reference tracking with SGC control"
    )
    plot.save(plot.time_series(res, g=sc.g), _fig("fig7_time_series", out))
    e = res.tracking_error()
    return [
        "## Fig. 7: reference tracking",
        "",
        f"Six UAVs at δ = 100 ft, f = 0.1·sin(0.2t), |u1| ≤ 1.5 G, |u2| ≤ 3 G, 100 ≤ V ≤ 300 ft/s. "
        f"Goal at t = {float('nan') if res.time_to_goal is None else res.time_to_goal:.1f} s; SGC tracking error RMS {res.tracking_rms():.1f} ft, "
        f"max {e.max():.1f} ft; collisions: {len(res.collisions)}; "
        f"max |u1| = {np.abs(res.controls[..., 0]).max() / sc.g:.2f} G, max |u2| = "
        f"{np.abs(res.controls[..., 1]).max() / sc.g:.2f} G, V in [{res.speeds.min():.1f}, {res.speeds.max():.1f}] ft/s.",
        "",
        "![Fig. 7](fig7_tracking.png) ![time series](fig7_time_series.png)",
        "",
    ]


def _zoom_figures(res: Result, sc: Scenario, out: Path) -> list[str]:
    """Figs 9 to 12: one figure per ``[[zoom]]`` of the tactical scenario; their names."""
    plt = plot._plt()
    figs = []
    for k, z in enumerate(sc["zoom"]):
        name = f"fig{9 + k}_{z['name']}"
        fig, ax = plt.subplots(figsize=(8, 8), dpi=110)
        plot.zoom(
            res,
            z["center"],
            z["half_width"],
            ax=ax,
            scenario=sc,
            title=f"Fig. {9 + k}: {z['name']}",
        )
        plot.save(fig, _fig(name, out))
        figs.append(name)
    return figs


def _paper_cell(k: str, i: int) -> str:
    """The paper's Table 1 entry `k` of its row i + 1, or "—" past its rows."""
    v = PAPER_TABLE1[k]
    return f"{v[i]:.2f}" if i < len(v) else "—"


def _ft_cell(v: float) -> str:
    """A distance (ft) to two decimals, "—" for NaN."""
    return "—" if np.isnan(v) else f"{v:.2f}"


def _table1_rows(m) -> list[str]:
    """Table 1's rows: each UAV's minima beside the paper's."""
    return [
        f"| {i} | {_ft_cell(m.inter_uav[i])} | {_paper_cell('inter_uav', i)} | "
        f"{obstacle_ft(m.known_obstacle[i])} | {_paper_cell('known_obstacle', i)} | "
        f"{obstacle_ft(m.popup[i])} | {_paper_cell('popup', i)} |"
        for i in range(len(m))
    ]


def _table1_notes(res: Result, m, figs: list[str]) -> list[str]:
    """After Table 1: the ranges against the paper's, where they differ and why, and
    the tactical figures."""
    rng = {k: (min(v), max(v)) for k, v in PAPER_TABLE1.items()}
    return [
        "",
        f"Ranges: inter-UAV {np.nanmin(m.inter_uav):.2f}–{np.nanmax(m.inter_uav):.2f} ft "
        f"(paper {rng['inter_uav'][0]}–{rng['inter_uav'][1]}), known obstacles "
        f"{obstacle_ft(float(np.nanmin(m.known_obstacle)))}–"
        f"{np.nanmax(m.known_obstacle):.2f} ft "
        f"(paper {rng['known_obstacle'][0]}–{rng['known_obstacle'][1]}), pop-ups "
        f"{obstacle_ft(float(np.nanmin(m.popup)))}–{np.nanmax(m.popup):.2f} ft "
        f"(paper {rng['popup'][0]}–{rng['popup'][1]}). Minima are over every integration step.",
        "",
        "Where the numbers differ: the pop-up distances are larger than the paper's because "
        "the tactical pop-ups push harder and from further out (η = 3·10⁹, ρ0 = 600 ft, the "
        "pop-up defaults, against 10⁹ and 400 ft for the radars; docs/scenario.md gives the "
        "measured effect), and the route keeps `planner.danger_clearance` from the radars' "
        "danger areas, counted from the swarm's edge. The known-obstacle minima come from "
        "the 250 ft passages N1 and N2 (walls with η = 5·10⁷), narrower than the planner's "
        "clearance: the planner takes them and says so. "
        f"Time with a UAV inside a danger area: {res.stats.get('danger_time', 0.0):.1f} s.",
        "",
        "![Fig. 8](fig8_tactical.png)",
        "",
        " ".join(f"![{n}]({n}.png)" for n in figs),
        "",
        "![time series](tactical_time_series.png)",
        "",
    ]


def _tactical(out: Path, progress: bool) -> list[str]:
    """Figs 8 to 12 and Table 1: the tactical run (saved), its figures and minima."""
    sc = Scenario.builtin("tactical")
    res = simulate(sc, progress=progress)
    res.save(out / "tactical.npz")
    _trajectory_figure(
        res,
        sc,
        _fig("fig8_tactical", out),
        "Fig. 8: tactical field, narrow districts N1, N2, pop-ups P1, P2",
    )
    figs = _zoom_figures(res, sc, out)
    plot.save(plot.time_series(res, g=sc.g), _fig("tactical_time_series", out))
    m = res.min_distances()
    return [
        "## Figs 8 to 12 and Table 1: the tactical field",
        "",
        "The paper's field (its ref. 17) is not published in numbers; swarmsmc's `tactical` "
        "scenario is one of the same kind (see its description): a 100 000 ft square, radars with "
        "danger and critical areas, a concave no-fly polygon, two narrow passages N1 and N2 "
        "narrower than the swarm, and two pop-up threats P1 and P2 on the route. The numbers "
        "below therefore match the paper in kind and magnitude, not digit for digit.",
        "",
        res.summary(),
        "",
        "### Table 1: minimum distances (ft), swarmsmc vs the paper",
        "",
        "UAVs are numbered from 0, as in `[[failure]] agent` and the events; the paper's "
        "rows are numbered from 1, so its row k + 1 stands beside our UAV k.",
        "",
        "| UAV | inter-UAV | paper | known obstacle | paper | pop-up | paper |",
        "|---|---|---|---|---|---|---|",
        *_table1_rows(m),
        *_table1_notes(res, m, figs),
    ]


def reproduce(out: str | Path = "reproduce", progress: bool = False) -> Path:
    """Runs the built-in scenarios, writes the figures and ``report.md``; returns its path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lines: list[str] = ["# swarmsmc: reproduction of §5", ""]
    t_all = time.perf_counter()
    lines += _fig4a(out)
    lines += _fig4b(out)
    lines += _figs5_6(out)
    lines += _fig7(out)
    if "tactical" in Scenario.builtins():
        lines += _tactical(out, progress)
    lines += _beyond_the_paper(out)
    lines += _hover(out)
    lines += three_d(out, simulate)
    lines += _decentralized(out)
    lines += [
        f"_Generated by swarmsmc {_core.__version__} in {time.perf_counter() - t_all:.1f} s._",
        "",
    ]
    report = out / "report.md"
    write_text(report, "\n".join(lines))
    return report
