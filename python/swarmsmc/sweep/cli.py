"""``swarmsmc sweep``: the command line of :func:`swarmsmc.sweep`. It imports the sweep
engine; nothing in the engine imports it."""

from __future__ import annotations

import argparse
import math
import signal
import sys
from collections.abc import Sequence
from typing import Any

from .._core import ScenarioError
from .._schema import MAX_INTEGER
from .._values import parse_value, split_top
from ._codec import encode as _encode
from ._engine import SweepAborted, SweepInterrupted, _idents, _main_thread, _points, sweep
from ._task import METRICS

#: The most runs one command may ask for (a typo such as --seeds 10000000000 is an error).
MAX_RUNS = 10_000_000


def parse_grid(items: Sequence[str]) -> dict[str, list[Any]]:
    """``["controller.boundary_layer=1,2,5", "controller.switching=sat"]`` -> a grid."""
    grid: dict[str, list[Any]] = {}
    for it in items or []:
        if "=" not in it:
            raise ScenarioError(
                f"--set {it!r}: expected key=v1,v2,..., e.g. controller.boundary_layer=1,2,5"
            )
        k, v = (s.strip() for s in it.split("=", 1))
        if not k:
            raise ScenarioError(f"--set {it!r}: missing key before '='")
        if k in grid:
            raise ScenarioError(f"--set {k}: given twice; list its values once, comma-separated")
        vals = [parse_value(x) for x in split_top(v)]
        if any(x == "" for x in vals):
            raise ScenarioError(f"--set {it!r}: empty value")
        grid[k] = vals
    return grid


def parse_seeds(text: str) -> list[int]:
    """``"10"`` -> 0..9, ``"5:15"`` -> 5..14, ``"1,4,9"`` -> those seeds."""
    t = text.strip()
    try:
        if "," in t:
            seeds = [int(s) for s in t.split(",")]
        else:
            a, _, b = t.rpartition(":") if ":" in t else ("0", "", t)
            lo, hi = int(a), int(b)
            seeds = range(lo, hi)
    except ValueError:
        raise ScenarioError(
            f"--seeds {text!r}: expected N (seeds 0..N-1), A:B or a list like 1,4,9"
        ) from None
    count = len(seeds) if isinstance(seeds, list) else max(0, seeds.stop - seeds.start)
    if count > MAX_RUNS:
        raise ScenarioError(f"--seeds {text!r}: {count} seeds, at most {MAX_RUNS}")
    seeds = list(seeds)
    if not seeds or min(seeds) < 0 or max(seeds) > MAX_INTEGER:
        raise ScenarioError(
            f"--seeds {text!r}: need at least one seed, each in [0, 2**53] (as sim.seed)"
        )
    if len(set(seeds)) != len(seeds):
        raise ScenarioError(f"--seeds {text!r}: a seed is given twice")
    return seeds


def add_cli(subparsers) -> argparse.ArgumentParser:
    """Registers ``swarmsmc sweep`` on an argparse subparsers object; returns its parser."""
    p = subparsers.add_parser(
        "sweep",
        help="Monte Carlo over seeds and a parameter grid, one CSV row per run",
        description=(
            "Runs every combination of grid point and seed and writes one CSV row per run "
            "(overrides, seed, minimum distances, collisions, time to goal, RMS tracking "
            "error, control effort, chattering). Prints mean ± std per grid point. Exit "
            "status 0 if every run completed, 1 if some failed, 2 for bad input."
        ),
    )
    p.add_argument("scenario", metavar="SCENARIO", help="a TOML file or a built-in name")
    p.add_argument(
        "--seeds", default="10", metavar="N", help="N (seeds 0..N-1), A:B or 1,4,9 (default 10)"
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=V1,V2",
        help="a grid axis (repeatable); one value is a fixed override",
    )
    p.add_argument(
        "--out",
        default="sweep.csv",
        help="CSV (or .parquet) file, one row appended as each run finishes (default sweep.csv)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="run only the runs not yet in --out (after Ctrl-C, SIGTERM, a crash)",
    )
    p.add_argument("--overwrite", action="store_true", help="start again even if --out holds rows")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="K",
        help="processes (default: CPUs; 1 = serial)",
    )
    p.add_argument(
        "--plot",
        action="append",
        default=[],
        metavar="METRIC:PARAM",
        help="also write OUT_METRIC_vs_PARAM.png, mean ± std against a grid key (repeatable)",
    )
    p.add_argument(
        "--jitter-popups",
        type=float,
        default=0.0,
        metavar="S",
        help="shift each pop-up's appear_at by a seeded uniform draw in ±S seconds",
    )
    p.add_argument("--no-progress", action="store_true")
    return p


def _check(args, sc, grid: dict, seeds: list[int]) -> list[tuple[str, str]]:
    """Bad input is a ScenarioError (exit status 2) before anything runs; returns the
    --plot pairs."""
    if "sim.seed" in grid:
        raise ScenarioError("--set sim.seed: give seeds with --seeds")
    if args.resume and args.overwrite:
        raise ScenarioError(
            "--resume completes --out, --overwrite starts it again: give one of them"
        )
    if args.workers is not None and args.workers < 1:
        raise ScenarioError(f"--workers: must be >= 1, got {args.workers}")
    jitter = args.jitter_popups
    if not (math.isfinite(jitter) and jitter >= 0):
        raise ScenarioError(f"--jitter-popups: must be >= 0 s, got {jitter}")
    n = len(seeds) * math.prod(len(v) for v in grid.values())
    if n > MAX_RUNS:
        raise ScenarioError(f"--set/--seeds: {n} runs, at most {MAX_RUNS}")
    plots = []
    for spec in args.plot:
        metric, sep, param = spec.partition(":")
        if not sep or metric not in METRICS or param not in grid:
            raise ScenarioError(
                f"--plot {spec!r}: expected METRIC:PARAM with METRIC one of "
                f"{', '.join(METRICS)} and PARAM a --set key ({', '.join(grid) or 'none given'})"
            )
        plots.append((metric, param))
    try:  # e.g. --set controller.boundary_layer=1,1.0: the same run twice
        keys, points = _points(grid)
        _idents(keys, points, seeds)
    except ValueError as e:
        raise ScenarioError(f"--set/--seeds: {e}") from None
    # Bad override values are bad input: check every grid point before running anything.
    for p in points:
        sc.replace(**p)
    return plots


def _stopped(e: SweepInterrupted | SweepAborted) -> int:
    """Says what a stopped sweep kept; the exit status."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a further Ctrl-C changes nothing now
    if not e.reason:  # not a stop with rows to count (e.g. the final reordering failed)
        print(f"swarmsmc: {e}", file=sys.stderr)
        return 1
    where = f", in {e.out}" if e.out is not None else ""
    print(
        f"swarmsmc: sweep {e.reason}: {e.done} of {e.total} run(s) finished{where}; "
        f"{e.missing} missing",
        file=sys.stderr,
    )
    if e.out is not None and e.missing:
        print(
            "swarmsmc: the same command with --resume runs only the missing ones", file=sys.stderr
        )
    if isinstance(e, SweepInterrupted):
        return 143 if e.signal == "SIGTERM" else 130
    return 1


def _first_ctrl_c_only(signum, frame):
    """The command's SIGINT handler: the first Ctrl-C stops the sweep (a
    KeyboardInterrupt, as Python's own handler raises); every later one is ignored from
    that instant, so a second Ctrl-C landing between the engine's clean-up and the report
    of what was kept cannot cut that report short."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def cmd_sweep(args) -> int:
    """``swarmsmc sweep``: 0 if every run completed, 1 if any failed or the sweep could
    not go on, 130 after Ctrl-C and 143 after SIGTERM (the finished rows are in --out).
    Bad input raises ScenarioError (the CLI's exit status 2) before anything runs."""
    from ..scenario import Scenario

    sc = Scenario.resolve(args.scenario)
    grid = parse_grid(args.set)
    seeds = parse_seeds(str(args.seeds))
    plots = _check(args, sc, grid, seeds)
    npoints = math.prod(len(v) for v in grid.values())
    n = npoints * len(seeds)
    print(
        f"swarmsmc: sweep {sc.name!r}: {npoints} grid point(s) × {len(seeds)} seed(s) = {n} run(s)",
        file=sys.stderr,
    )
    ours = _main_thread() and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if ours:
        signal.signal(signal.SIGINT, _first_ctrl_c_only)
    try:
        table = sweep(
            sc,
            seeds=seeds,
            grid=grid,
            executor=None,
            workers=args.workers,
            progress=not args.no_progress and sys.stderr.isatty(),
            jitter_popups=args.jitter_popups,
            out=args.out,
            resume=args.resume,
            overwrite=args.overwrite,
        )
    except (SweepInterrupted, SweepAborted) as e:
        return _stopped(e)
    finally:
        if ours and signal.getsignal(signal.SIGINT) is _first_ctrl_c_only:
            signal.signal(signal.SIGINT, signal.default_int_handler)
    _report(table, args.out, plots, sc, len(seeds))
    failed = table.failed
    if failed:
        print(f"swarmsmc: {len(failed)} of {n} run(s) failed, e.g.:", file=sys.stderr)
        for r in failed[:3]:
            where = ", ".join(f"{k}={_encode(r.get(k))}" for k in table.keys)
            print(f"  seed {r['seed']} {where}: {r['error']}", file=sys.stderr)
        return 1
    return 0


def _report(table, out, plots, sc, nseeds: int) -> None:
    from pathlib import Path

    from .. import plot

    out = Path(out)
    print(table.format_summary())
    print(f"wrote {out}")
    for metric, param in plots:
        ax = table.plot(metric, param)
        ax.set_title(f"{sc.name}: {metric} vs {param} ({nseeds} seeds)", fontsize=9)
        png = out.with_name(f"{out.stem}_{metric}_vs_{param}.png")
        plot.save(ax, png)
        print(f"wrote {png}")
