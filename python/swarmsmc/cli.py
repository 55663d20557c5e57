"""The ``swarmsmc`` command: run, plan, list, bench, reproduce (see ``swarmsmc --help``).
``swarmsmc run ... --animate`` also writes ``DIR/trajectory.gif``, ``--html`` an offline
replay ``DIR/trajectory.html``; ``swarmsmc view run.npz`` writes one for a saved run.

Exit status: 0 on success, 1 if a run had a collision or could not be completed (the
simulation failed, out of memory, an output file could not be written), 2 for bad input,
130 after Ctrl-C. Every output file is written whole or not at all: on a full disk the
file there before is left as it was, and the error is one line on stderr.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from ._core import ScenarioError, SimulationError
from ._signals import deferred_signals
from ._values import parse_value as _parse_value
from .errors import WriteError


def _overrides(items: list[str]) -> dict:
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ScenarioError(
                f"--set {it!r}: expected key=value, e.g. controller.boundary_layer=2.0"
            )
        k, v = it.split("=", 1)
        if k.strip() in out:  # (the last would win in silence; `sweep --set` refuses it too)
            raise ScenarioError(f"--set {k.strip()}: given twice; give it once")
        out[k.strip()] = _parse_value(v.strip())
    return out


def _load(name: str | None, sets: list[str]):
    from .scenario import Scenario

    sc = Scenario.resolve(name or "tactical")
    ov = _overrides(sets)
    return sc.replace(**ov) if ov else sc


def _run_partial(sim, progress: bool):
    """``sim.run()``; after Ctrl-C, the run so far (and True)."""
    try:
        return sim.run(progress=progress), False
    except KeyboardInterrupt:
        import signal

        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the partial result is written now
        print(f"swarmsmc: interrupted at t = {sim.time:.2f} s", file=sys.stderr)
        return sim.result(), True


def _out_dir(d: str) -> Path:
    """The --out folder, made now (bad input before anything runs)."""
    out = Path(d)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ScenarioError(f"--out {d}: cannot make the folder: {e.strerror or e}") from None
    return out


def cmd_run(a) -> int:
    from . import plot
    from .simulator import Simulator

    sc = _load(a.scenario, a.set)
    if sc.dimension == 3 and a.animate:
        raise ScenarioError(
            f"{sc.source}: --animate: not available with world.dimension = 3 yet (the "
            "plots are a top view, an altitude profile and a 3-D view, and --html replays "
            "the run in a top and a side view; see docs/3d.md)"
        )
    out = _out_dir(a.out)
    print(f"swarmsmc: running {sc.name!r} ({sc.count} UAVs) from {sc.source}", file=sys.stderr)
    t0 = time.perf_counter()
    res, interrupted = _run_partial(
        Simulator(sc), progress=not a.no_progress and sys.stderr.isatty()
    )
    res.meta["overrides"] = _overrides(a.set)
    wall = time.perf_counter() - t0
    if interrupted:
        res.meta["interrupted"] = True
        npz = res.save(out / "trajectory.npz")
        print(res.summary())
        print(f"wrote {npz} (the partial run, to t = {res.t[-1] if res.t.size else 0:.2f} s)")
        return 130
    with deferred_signals():  # the run is finished: Ctrl-C now must not lose it
        npz = res.save(out / "trajectory.npz")
        print(res.min_distances())
        print()
        print(res.summary())
        print(f"(wall time {wall:.2f} s)")
        print(f"wrote {npz}")
    if not a.no_plot and sc.dimension == 3:
        _plots3d(res, sc, out)
    elif not a.no_plot:
        ax = plot.trajectories(res, scenario=sc)  # titled "name: description" (or name)
        plot.save(ax, out / "trajectory.png")
        print(f"wrote {out / 'trajectory.png'}")
        if sc["swarm.model"] != "kinematic":
            axes = plot.time_series(res, g=sc.g)
            plot.save(axes, out / "time_series.png")
            print(f"wrote {out / 'time_series.png'}")
    if a.animate:
        gif = plot.animate(res, out / "trajectory.gif", scenario=sc)
        print(f"wrote {gif}")
    if a.html:
        print(f"wrote {res.to_html(out / 'trajectory.html')}")
    return 1 if res.collisions else 0


def _plan3d(sc, a) -> int:
    """``swarmsmc plan`` for a 3-D scenario: the planar route, what it climbs over and
    what it passes around, the altitude profile's range, and a picture of the plan."""
    from . import plot
    from .space import plan3d

    p = plan3d(sc)
    names = [o.get("name") or f"obstacle[{i}]" for i, o in enumerate(sc["obstacle"])]
    print(
        f"{sc.name}: {len(p.waypoints)} waypoints, ground track {p.s[-1]:.0f} ft, altitude "
        f"{p.z.min():.0f}–{p.z.max():.0f} ft at most {sc['planner.max_climb_deg']:g}°"
    )
    print(f"  overflown: {', '.join(names[k] for k in p.overflown) or 'none'}")
    print(f"  around:    {', '.join(names[k] for k in p.around) or 'none'}")
    for i, w in enumerate(p.waypoints):
        print(f"  {i:3d}  {w[0]:10.1f}  {w[1]:10.1f}")
    if not a.no_plot:
        out = _out_dir(a.out)
        plt = plot._plt()
        fig, (top, side) = plt.subplots(2, 1, figsize=(9, 8), dpi=110)
        top.plot(p.path[:, 0], p.path[:, 1], "k-", lw=1.2)
        top.set(xlabel="x (ft)", ylabel="y (ft)", title=f"{sc.name}: planned route")
        top.set_aspect("equal", adjustable="datalim")
        side.plot(p.s, p.z, "k-", lw=1.2)
        side.set(xlabel="distance along the route (ft)", ylabel="altitude (ft)")
        plot.save(fig, out / "plan.png")
        print(f"wrote {out / 'plan.png'}")
    return 0


def _plots3d(res, sc, out: Path) -> None:
    """A 3-D run's pictures: the top view over the altitude profile, and a 3-D view."""
    from . import plot, plot3d

    title = plot.run_title(sc.name, sc.description)
    plot.save(plot3d.overview(res, title=title), out / "trajectory.png")
    print(f"wrote {out / 'trajectory.png'}")
    # Ridges of a few thousand feet over tens of miles: height drawn five times over.
    plot.save(plot3d.figure3d(res, title=title, z_exaggeration=5.0), out / "trajectory3d.png")
    print(f"wrote {out / 'trajectory3d.png'}")
    if sc["swarm.model"] != "kinematic":
        plot.save(plot.time_series(res, g=sc.g), out / "time_series.png")
        print(f"wrote {out / 'time_series.png'}")


def _length(path: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T)))


def cmd_plan(a) -> int:
    from . import plot
    from .simulate import _plan

    sc = _load(a.scenario, a.set)
    if sc.dimension == 3:
        return _plan3d(sc, a)
    wp, path, route = _plan(sc)
    print(f"{sc.name}: {len(wp)} waypoints, path length {_length(path):.0f} ft")
    for i, p in enumerate(wp):
        print(f"  {i:3d}  {p[0]:10.1f}  {p[1]:10.1f}")
    if not a.no_plot:
        out = _out_dir(a.out)
        plt = plot._plt()
        fig, ax = plt.subplots(figsize=(9, 8), dpi=110)
        plot.draw_obstacles(ax, sc)
        if (
            route is not None
            and getattr(route, "graph_edges", None) is not None
            and len(route.graph_edges)
        ):
            nodes = route.graph_nodes
            for e in route.graph_edges:
                ax.plot(*nodes[e].T, color="#9ecae1", lw=0.4)
        ax.plot(*path.T, color="k", lw=1.2, label="smoothed path")
        ax.plot(*wp.T, "o", color="tab:blue", ms=3, label="A* waypoints")
        ax.set_aspect("equal")
        ax.legend(fontsize=8)
        ax.set_title(f"{sc.name}: planned reference path")
        plot.save(ax, out / "plan.png")
        print(f"wrote {out / 'plan.png'}")
    return 0


def cmd_list(a) -> int:
    from .scenario import Scenario

    names = Scenario.builtins()
    width = max(map(len, names), default=0) + 1
    for name in names:
        sc = Scenario.builtin(name)
        print(f"{name:{width}s} {sc.description}")
    return 0


#: The core's cell-list rule (``src/potential/cells.rs``): pairs whose repulsion is below
#: ``_CUTOFF_RATIO`` of their attraction are skipped, and the list is used when the
#: swarm's bounding box spans between ``_MIN_CELLS`` and ``4·N + 1024`` cells of side r_c.
_CUTOFF_RATIO = 1e-16
_MIN_CELLS = 64


def _uses_cells(x: np.ndarray, rc: float) -> bool:
    import os

    if os.environ.get("SWARMSMC_CELLS", "1") == "0" or not (rc > 0 and np.isfinite(rc)):
        return False
    span = x.max(axis=0) - x.min(axis=0)
    nx, ny = (int(s // rc) + 1 for s in span)
    return _MIN_CELLS <= nx * ny <= 4 * len(x) + 1024


def _bench_rows(sizes: list[int]) -> list[dict]:
    """Times ``SwarmPotential().gradient`` on a seeded spread-out swarm of each size, and
    counts the pairs whose repulsion it evaluates: all ``N(N-1)/2`` without the cell
    list, those within the cutoff r_c with it."""
    from scipy.spatial import cKDTree

    from . import _core

    rng = np.random.default_rng(12345)
    pot = _core.SwarmPotential()
    rc = float(np.sqrt(pot.c3 * np.log(pot.c2 / (_CUTOFF_RATIO * pot.c1))))
    rows = []
    for n in sizes:
        x = rng.uniform(0, 500 * np.sqrt(n), (n, 2))
        reps = min(max(3, int(2e7 / max(n * n, 1))), 200000)
        pot.gradient(x)
        t0 = time.perf_counter()
        for _ in range(reps):
            pot.gradient(x)
        dt = (time.perf_counter() - t0) / reps
        cells = _uses_cells(x, rc)
        pairs = (
            len(cKDTree(x).query_pairs(rc, output_type="ndarray")) if cells else n * (n - 1) // 2
        )
        rows.append({"n": n, "us": dt * 1e6, "cells": cells, "pairs": pairs, "rc": rc})
    return rows


def cmd_bench(a) -> int:
    bad = [n for n in a.sizes if n < 1]
    if bad:  # (0 raised numpy's "zero-size array", -5 an OverflowError)
        raise ScenarioError(f"--sizes: each size must be ≥ 1 UAV, got {bad[0]}")
    rows = _bench_rows(a.sizes)
    rc = rows[0]["rc"] if rows else 0.0
    print(
        "SwarmPotential().gradient, a spread-out swarm (uniform in a square of side 500·sqrt(N)"
        " ft).\npairs evaluated: all N(N-1)/2 unordered pairs without the cell list; with it"
        f" (cells = on), only the pairs\nwithin its cutoff r_c = {rc:.0f} ft. ns/pair = time /"
        " pairs evaluated. SWARMSMC_CELLS=0 turns the cell list off."
    )
    print(f"{'N':>6}  {'gradient µs':>12}  {'cells':>5}  {'pairs evaluated':>15}  {'ns/pair':>8}")
    for r in rows:
        per = f"{r['us'] * 1e3 / r['pairs']:>8.2f}" if r["pairs"] else f"{'—':>8}"
        cells = "on" if r["cells"] else "off"
        print(f"{r['n']:>6}  {r['us']:>12.2f}  {cells:>5}  {r['pairs']:>15}  {per}")
    return 0


def _cmd_sweep(a) -> int:
    from .sweep.cli import cmd_sweep

    return cmd_sweep(a)


def cmd_view(a) -> int:
    """A saved run (.npz) as a replay page, or a sweep's CSV or Parquet file as its
    report."""
    src = Path(a.file)
    if src.suffix.lower() in (".csv", ".parquet"):
        from .sweep import SweepTable
        from .viewer import sweep_report

        if not src.is_file():
            raise ScenarioError(f"{src}: no such file")
        try:
            table = SweepTable.read(src)
        except (ValueError, ImportError) as e:
            raise ScenarioError(
                f"{e} (swarmsmc view takes a run's .npz, written by swarmsmc run or "
                "Result.save, or a sweep's .csv or .parquet)"
            ) from None
        out = sweep_report(table, a.out or src.with_suffix(".html"))
    else:
        from .result import Result

        out = Result.load(src).to_html(a.out or src.with_suffix(".html"))
    print(f"wrote {out}")
    return 0


def cmd_reproduce(a) -> int:
    from .reproduce import reproduce

    report = reproduce(a.out, progress=sys.stderr.isatty())
    print(f"wrote {report}")
    return 0


_HELP = {
    "scenario": "a TOML file or a built-in name (see `swarmsmc list`)",
    "out": "directory for the output files (default: out)",
    "set": (
        "override a scenario key, e.g. controller.boundary_layer=2.0 or "
        "swarm.spawn.center=[0,0] (repeatable)"
    ),
}


def _add_run_parser(sub) -> None:
    """The ``run`` subcommand and its options."""
    r = sub.add_parser(
        "run",
        help="run a scenario file or built-in (default: tactical)",
        description=(
            "Runs a scenario, prints the Table 1 minimum distances and a summary, and writes "
            "DIR/trajectory.npz and DIR/trajectory.png (and DIR/time_series.png for point-mass "
            "and double-integrator runs). Exit status 0 on success, 1 if a collision "
            "happened or an output could not be written, 2 for bad input."
        ),
    )
    r.add_argument(
        "scenario", nargs="?", default=None, help=_HELP["scenario"] + " (default tactical)"
    )
    r.add_argument("--out", default="out", metavar="DIR", help=_HELP["out"])
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=_HELP["set"])
    r.add_argument("--no-plot", action="store_true", help="write no PNG (the .npz only)")
    r.add_argument(
        "--animate", action="store_true", help="also write DIR/trajectory.gif (see plot.animate)"
    )
    r.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    r.add_argument(
        "--html", action="store_true", help="also write DIR/trajectory.html (an offline replay)"
    )


def _parser() -> argparse.ArgumentParser:
    """The ``swarmsmc`` argument parser, with every subcommand."""
    p = argparse.ArgumentParser(
        prog="swarmsmc", description="UAV swarm control with potential functions and sliding modes"
    )
    sub = p.add_subparsers(dest="cmd")
    _add_run_parser(sub)
    v = sub.add_parser(
        "view", help="write a saved run (.npz) or sweep (.csv, .parquet) as an HTML page"
    )
    v.add_argument("file", help="a run's trajectory.npz, or a sweep's .csv or .parquet")
    v.add_argument("--out", default=None, help="the HTML file (default: FILE with .html)")
    pl = sub.add_parser(
        "plan",
        help="print and plot the planned reference path",
        description=(
            "Plans the reference path (Voronoi roadmap and A*, corners rounded), prints its "
            "waypoints and length, and writes DIR/plan.png with the roadmap."
        ),
    )
    pl.add_argument("scenario", help=_HELP["scenario"])
    pl.add_argument("--out", default="out", metavar="DIR", help=_HELP["out"])
    pl.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=_HELP["set"])
    pl.add_argument("--no-plot", action="store_true", help="print the waypoints only, no PNG")
    rp = sub.add_parser("reproduce", help="regenerate the figures and tables of the paper's §5")
    rp.add_argument(
        "--out", default="reproduce", metavar="DIR", help="output directory (default: reproduce)"
    )
    sub.add_parser("list", help="list the built-in scenarios")
    from .sweep.cli import add_cli as add_sweep_cli

    add_sweep_cli(sub)
    b = sub.add_parser("bench", help="time the core gradient for a range of swarm sizes")
    b.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        default=[6, 100, 1000, 4000],
        metavar="N",
        help="swarm sizes (default: 6 100 1000 4000)",
    )
    return p


def _dispatch(a) -> int:
    """Runs the subcommand; an error it raises becomes a line on stderr and the exit
    status (2 bad input, 1 failed, 130 interrupted)."""
    try:
        return {
            "run": cmd_run,
            "plan": cmd_plan,
            "list": cmd_list,
            "bench": cmd_bench,
            "reproduce": cmd_reproduce,
            "sweep": _cmd_sweep,
            "view": cmd_view,
        }[a.cmd](a)
    except ScenarioError as e:
        print(f"swarmsmc: error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"swarmsmc: simulation failed: {e}", file=sys.stderr)
        return 1
    except WriteError as e:  # a full disk, a file size limit: the old file is unchanged
        print(f"swarmsmc: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("swarmsmc: interrupted", file=sys.stderr)
        return 130
    except MemoryError as e:
        print(f"swarmsmc: out of memory{': ' + str(e) if str(e) else ''}", file=sys.stderr)
        return 1


def main(argv: list[str] | None = None) -> int:
    p = _parser()
    a = p.parse_args(argv)
    if a.cmd is None:
        p.print_help()
        return 2
    return _dispatch(a)


if __name__ == "__main__":
    sys.exit(main())
