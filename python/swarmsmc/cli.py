"""The ``swarmsmc`` command: run, plan, list, bench, reproduce (see ``swarmsmc --help``).
``swarmsmc run ... --animate`` also writes ``DIR/trajectory.gif``, ``--html`` an offline
replay ``DIR/trajectory.html``; ``swarmsmc view run.npz`` writes one for a saved run.

Exit status: 0 on success, 1 if a run had a collision, 2 for bad input.
"""

from __future__ import annotations

import argparse
import ast
import sys
import time
from pathlib import Path

import numpy as np

from ._core import ScenarioError, SimulationError


def _parse_value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        low = text.lower()
        if low in ("true", "false"):
            return low == "true"
        return text


def _overrides(items: list[str]) -> dict:
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ScenarioError(
                f"--set {it!r}: expected key=value, e.g. controller.boundary_layer=2.0"
            )
        k, v = it.split("=", 1)
        out[k.strip()] = _parse_value(v.strip())
    return out


def _load(name: str | None, sets: list[str]):
    from .scenario import Scenario

    sc = Scenario.resolve(name or "tactical")
    ov = _overrides(sets)
    return sc.replace(**ov) if ov else sc


def cmd_run(a) -> int:
    from . import plot
    from .simulate import simulate

    sc = _load(a.scenario, a.set)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"swarmsmc: running {sc.name!r} ({sc.count} UAVs) from {sc.source}", file=sys.stderr)
    t0 = time.perf_counter()
    res = simulate(sc, progress=not a.no_progress and sys.stderr.isatty())
    wall = time.perf_counter() - t0
    print(res.min_distances())
    print()
    print(res.summary())
    print(f"(wall time {wall:.2f} s)")
    npz = res.save(out / "trajectory.npz")
    print(f"wrote {npz}")
    if not a.no_plot:
        ax = plot.trajectories(res, scenario=sc)
        ax.set_title(f"{sc.name}: {sc.description}"[:110], fontsize=9)
        plot.save(ax, out / "trajectory.png")
        print(f"wrote {out / 'trajectory.png'}")
        if sc["swarm.model"] == "point-mass":
            axes = plot.time_series(res, g=sc.g)
            plot.save(axes, out / "time_series.png")
            print(f"wrote {out / 'time_series.png'}")
    if a.animate:
        gif = plot.animate(res, out / "trajectory.gif", scenario=sc)
        print(f"wrote {gif}")
    if a.html:
        print(f"wrote {res.to_html(out / 'trajectory.html')}")
    return 1 if res.collisions else 0


def _length(path: np.ndarray) -> float:
    return float(np.sum(np.hypot(*np.diff(path, axis=0).T)))


def cmd_plan(a) -> int:
    from . import plot
    from .simulate import _plan

    sc = _load(a.scenario, a.set)
    wp, path, route = _plan(sc)
    print(f"{sc.name}: {len(wp)} waypoints, path length {_length(path):.0f} ft")
    for i, p in enumerate(wp):
        print(f"  {i:3d}  {p[0]:10.1f}  {p[1]:10.1f}")
    if not a.no_plot:
        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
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

    for name in Scenario.builtins():
        sc = Scenario.builtin(name)
        print(f"{name:12s} {sc.description}")
    return 0


def cmd_bench(a) -> int:
    from . import _core

    rng = np.random.default_rng(12345)
    print(f"{'N':>6}  {'gradient µs':>12}  {'ns/pair':>8}")
    for n in a.sizes:
        pot = _core.SwarmPotential()
        x = rng.uniform(0, 50 * np.sqrt(n) * 10, (n, 2))
        reps = max(3, int(2e7 / max(n * n, 1)))
        reps = min(reps, 200000)
        pot.gradient(x)
        t0 = time.perf_counter()
        for _ in range(reps):
            pot.gradient(x)
        dt = (time.perf_counter() - t0) / reps
        pairs = max(n * (n - 1), 1)
        print(f"{n:>6}  {dt * 1e6:>12.2f}  {dt * 1e9 / pairs:>8.2f}")
    return 0


def _cmd_sweep(a) -> int:
    from .sweep import cmd_sweep

    return cmd_sweep(a)


def cmd_view(a) -> int:
    """A saved run (.npz) as a replay page, or a sweep's CSV as its report."""
    src = Path(a.file)
    if src.suffix == ".csv":
        from .sweep import SweepTable
        from .viewer import sweep_report

        if not src.is_file():
            raise ScenarioError(f"{src}: no such file")
        out = sweep_report(SweepTable.read_csv(src), a.out or src.with_suffix(".html"))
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


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="swarmsmc", description="UAV swarm control with potential functions and sliding modes"
    )
    sub = p.add_subparsers(dest="cmd")
    r = sub.add_parser("run", help="run a scenario file or built-in (default: tactical)")
    r.add_argument("scenario", nargs="?", default=None)
    r.add_argument("--out", default="out")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    r.add_argument("--no-plot", action="store_true")
    r.add_argument(
        "--animate", action="store_true", help="also write DIR/trajectory.gif (see plot.animate)"
    )
    r.add_argument("--no-progress", action="store_true")
    r.add_argument(
        "--html", action="store_true", help="also write DIR/trajectory.html (an offline replay)"
    )
    v = sub.add_parser("view", help="write a saved run (.npz) or sweep (.csv) as an HTML page")
    v.add_argument("file", help="a run's trajectory.npz, or a sweep's CSV")
    v.add_argument("--out", default=None, help="the HTML file (default: FILE with .html)")
    pl = sub.add_parser("plan", help="print and plot the planned reference path")
    pl.add_argument("scenario")
    pl.add_argument("--out", default="out")
    pl.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    pl.add_argument("--no-plot", action="store_true")
    rp = sub.add_parser("reproduce", help="regenerate the figures and tables of the paper's §5")
    rp.add_argument("--out", default="reproduce")
    sub.add_parser("list", help="list the built-in scenarios")
    from .sweep import add_cli as add_sweep_cli

    add_sweep_cli(sub)
    b = sub.add_parser("bench", help="time the core gradient for a range of swarm sizes")
    b.add_argument("--sizes", type=int, nargs="+", default=[6, 100, 1000, 4000])
    a = p.parse_args(argv)
    if a.cmd is None:
        p.print_help()
        return 2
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
    except KeyboardInterrupt:
        print("swarmsmc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
