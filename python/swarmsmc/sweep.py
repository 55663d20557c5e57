"""Parameter sweeps and Monte Carlo over seeds, on any ``concurrent.futures.Executor``.

``sweep(scenario, seeds, grid)`` runs every combination of grid point and seed and
returns a :class:`SweepTable` with one row per run. Each task ships the scenario as a
plain dict (:meth:`Scenario.to_dict`) with its overrides and seed, and returns only its
row (no trajectories), so it runs the same on a local process pool or on a Dask cluster
(``distributed.Client(...).get_executor()``). See ``docs/sweeps.md``.
"""

from __future__ import annotations

import argparse
import ast
import csv
import itertools
import json
import math
import multiprocessing
import os
import sys
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import BrokenExecutor, Executor, ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from .overrides import normalize

#: The metrics of each row, in column order (summarised by :meth:`SweepTable.summary`).
METRICS: tuple[str, ...] = (
    "min_inter_uav",
    "min_known_obstacle",
    "min_popup",
    "collisions",
    "time_to_goal",
    "tracking_rms",
    "control_effort",
    "chattering",
)
#: Further per-run columns, not summarised as metrics.
EXTRAS: tuple[str, ...] = ("reached_goal", "t_end")
#: Metrics whose worst case is the smallest value (distances); the others' is the largest.
WORST_IS_MIN = frozenset({"min_inter_uav", "min_known_obstacle", "min_popup"})
_RESERVED = frozenset({"seed", "error", *METRICS, *EXTRAS})

# Entropy tag of the pop-up jitter stream: independent of the spawn draw
# (default_rng(seed)) and of the uncertainty phases (default_rng([seed, 1])).
_JITTER_STREAM = 0x706F70  # "pop"


# -- one run ----------------------------------------------------------------------------
def _plain(v: Any) -> Any:
    """numpy scalars and arrays as plain Python values (they pickle, print and validate
    like TOML values)."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    return v


def _min_or_nan(a: np.ndarray) -> float:
    a = np.asarray(a, dtype=float)
    fin = a[np.isfinite(a)]
    return float(fin.min()) if fin.size else math.nan


def _blank_row(overrides: Mapping[str, Any], seed: Any, error: str | None) -> dict[str, Any]:
    row: dict[str, Any] = {**overrides, "seed": seed, "error": error}
    for m in METRICS:
        row[m] = math.nan
    row["reached_goal"] = None
    row["t_end"] = math.nan
    return row


def _jitter_popups(sc, seed: int, jitter: float):
    """`sc` with each pop-up's ``appear_at`` shifted by a seeded uniform draw in
    ±`jitter` s (clipped at 0). One draw per pop-up, in obstacle order."""
    from .scenario import Scenario

    d = sc.to_dict()
    obstacles = d.get("obstacle") or []
    if not any(o.get("appear_at") is not None for o in obstacles):
        return sc
    rng = np.random.default_rng([seed, _JITTER_STREAM])
    for o in obstacles:
        if o.get("appear_at") is not None:
            o["appear_at"] = max(0.0, float(o["appear_at"]) + rng.uniform(-jitter, jitter))
    return Scenario.from_dict(d, source=sc.source)


def metrics(result, record_interval: float) -> dict[str, Any]:
    """The metrics of one :class:`Result` (the metric columns of a sweep row).

    ``control_effort`` and ``chattering`` are over the *recorded* frames: the effort is
    the left Riemann sum of ‖u_i‖ with the recording interval ``dt·record_every``, the
    chattering index the total variation Σ_k ‖u_i(t_k+1) − u_i(t_k)‖; both are averaged
    over the UAVs (a failed UAV contributes u = 0 from its failure on).
    """
    m = result.min_distances()
    u = np.asarray(result.controls, dtype=float)  # (T, N, 2)
    n = u.shape[1] if u.ndim == 3 else 0
    if u.ndim == 3 and u.shape[0] > 1 and n:
        norms = np.hypot(u[..., 0], u[..., 1])  # (T, N)
        effort = float(norms[:-1].sum() * record_interval / n)
        du = np.diff(u, axis=0)
        chatter = float(np.hypot(du[..., 0], du[..., 1]).sum() / n)
    else:
        effort = chatter = 0.0
    ttg = result.time_to_goal
    return {
        "min_inter_uav": _min_or_nan(m.inter_uav),
        "min_known_obstacle": _min_or_nan(m.known_obstacle),
        "min_popup": _min_or_nan(m.popup),
        "collisions": len(result.collisions),
        "time_to_goal": float(ttg) if ttg is not None else math.nan,
        "tracking_rms": float(result.tracking_rms()),
        "control_effort": effort,
        "chattering": chatter,
        "reached_goal": ttg is not None,
        "t_end": float(result.t[-1]) if len(result.t) else 0.0,
    }


def run_row(
    scenario: dict[str, Any],
    overrides: dict[str, Any],
    seed: int,
    source: str = "<dict>",
    jitter_popups: float = 0.0,
) -> dict[str, Any]:
    """One task of a sweep: the overrides, the seed and the metrics, or the error.

    `scenario` is a plain dict (``Scenario.to_dict()``); the run is
    ``Scenario.from_dict(scenario).replace(**overrides, **{"sim.seed": seed})``, with
    pop-up times jittered when ``jitter_popups > 0``. A failure of any kind (an invalid
    override, a simulation error) comes back as the row's ``error``; it never raises.
    The same arguments give the same row in any process.
    """
    from .scenario import Scenario
    from .simulator import simulate

    row = _blank_row(overrides, seed, None)
    try:
        sc = Scenario.from_dict(scenario, source=source)
        sc = sc.replace(**overrides, **{"sim.seed": seed})
        if jitter_popups > 0:
            sc = _jitter_popups(sc, seed, jitter_popups)
        r = simulate(sc)
        row.update(metrics(r, sc["sim.dt"] * sc["sim.record_every"]))
    except Exception as e:  # a failed run is a row with its error, not a failed sweep
        row["error"] = f"{type(e).__name__}: {e}"
    return row


# -- the table -------------------------------------------------------------------------
def _hashable(v: Any) -> Any:
    """A grouping key for a cell: NaN equals NaN, lists compare by value."""
    if isinstance(v, float) and math.isnan(v):
        return ("nan",)
    try:
        hash(v)
    except TypeError:
        return ("json", json.dumps(_plain(v), sort_keys=True, default=repr))
    return v


def _mean_std(v: np.ndarray) -> tuple[float, float]:
    """Mean and sample std (ddof=1); NaN where there are too few values."""
    if v.size == 0:
        return math.nan, math.nan
    mean = float(v.mean())
    if v.size < 2:
        return mean, math.nan
    return mean, float(np.sqrt(((v - mean) ** 2).sum() / (v.size - 1)))


def _encode(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool | str):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list | tuple | dict):
        return json.dumps(_plain(v))
    return str(v)


def _decode(text: str, column: str) -> Any:
    if text == "":
        return None
    if column == "error":
        return text
    if text in ("True", "False"):
        return text == "True"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    if text[:1] in "[({":
        try:
            return ast.literal_eval(text)
        except (ValueError, SyntaxError):
            pass
    return text


class SweepTable:
    """The rows of a sweep, one per (grid point, seed), in grid-then-seed order.

    Each row is a dict: the grid keys (dotted override names) with this run's values,
    ``seed``, ``error`` (None, or ``"Type: message"`` for a failed run), the metrics of
    :data:`METRICS`, ``reached_goal`` and ``t_end``. A failed run has NaN metrics.
    """

    def __init__(self, rows: list[dict[str, Any]], keys: list[str]):
        self.rows = rows
        self.keys = list(keys)

    # -- access ------------------------------------------------------------------------
    def to_records(self) -> list[dict[str, Any]]:
        """A list of dicts, one per run (copies). ``pandas.DataFrame(table.to_records())``."""
        return [dict(r) for r in self.rows]

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.to_records())

    def __repr__(self) -> str:
        return f"SweepTable({len(self)} runs, grid keys {self.keys}, {len(self.failed)} failed)"

    @property
    def columns(self) -> list[str]:
        cols: dict[str, None] = dict.fromkeys([*self.keys, "seed", "error", *METRICS, *EXTRAS])
        for r in self.rows:
            cols.update(dict.fromkeys(r))
        return list(cols)

    @property
    def failed(self) -> list[dict[str, Any]]:
        """The rows of failed runs."""
        return [dict(r) for r in self.rows if r.get("error") is not None]

    def column(self, name: str) -> np.ndarray:
        """One column over all rows (float for the metrics; NaN for failed runs)."""
        vals = [r.get(name) for r in self.rows]
        if name in METRICS or name == "t_end":
            return np.array([math.nan if v is None else v for v in vals], dtype=float)
        return np.array(vals, dtype=object)

    # -- statistics --------------------------------------------------------------------
    def _groups(self, keys: Sequence[str]) -> list[tuple[dict[str, Any], list[dict]]]:
        groups: dict[tuple, tuple[dict[str, Any], list[dict]]] = {}
        for r in self.rows:
            k = tuple(_hashable(r.get(key)) for key in keys)
            if k not in groups:
                groups[k] = ({key: r.get(key) for key in keys}, [])
            groups[k][1].append(r)
        return list(groups.values())

    def summary(self) -> list[dict[str, Any]]:
        """Per grid point (in grid order): the grid values, ``runs``, ``errors``,
        ``reached_goal`` (successful runs that reached the goal) and, for each metric
        M, ``M_mean``, ``M_std`` (sample std, ddof=1) and ``M_worst``.

        Statistics are over the successful runs with a finite value: ``time_to_goal``
        over the runs that reached the goal (its worst is ``inf`` if any successful run
        did not), ``min_popup`` is NaN for a scenario without pop-ups. The worst case
        is the minimum for the distances and the maximum for the other metrics.
        """
        out = []
        for point, rows in self._groups(self.keys):
            ok = [r for r in rows if r.get("error") is None]
            s: dict[str, Any] = dict(point)
            s["runs"] = len(rows)
            s["errors"] = len(rows) - len(ok)
            s["reached_goal"] = sum(bool(r.get("reached_goal")) for r in ok)
            for m in METRICS:
                v = np.array([r.get(m) for r in ok], dtype=float)
                fin = v[np.isfinite(v)]
                s[f"{m}_mean"], s[f"{m}_std"] = _mean_std(fin)
                if not fin.size:
                    worst = math.nan
                elif m in WORST_IS_MIN:
                    worst = float(fin.min())
                else:
                    worst = float(fin.max())
                if m == "time_to_goal" and any(not r.get("reached_goal") for r in ok):
                    worst = math.inf
                s[f"{m}_worst"] = worst
            out.append(s)
        return out

    def format_summary(self, metrics: Sequence[str] | None = None) -> str:
        """:meth:`summary` as an aligned text table of ``mean ± std`` per grid point."""
        summ = self.summary()
        if metrics is None:
            metrics = [
                m
                for m in METRICS
                if any(math.isfinite(s[f"{m}_mean"]) for s in summ) or m == "collisions"
            ]

        def num(x: float) -> str:
            return "—" if not math.isfinite(x) else f"{x:.4g}"

        head = [*self.keys, "runs", "errors", "goal", *metrics]
        body = []
        for s in summ:
            cells = [_encode(s[k]) for k in self.keys]
            cells += [str(s["runs"]), str(s["errors"]), str(s["reached_goal"])]
            for m in metrics:
                mean, std = s[f"{m}_mean"], s[f"{m}_std"]
                cells.append(num(mean) + ("" if not math.isfinite(std) else f" ± {num(std)}"))
            body.append(cells)
        widths = [max(len(c) for c in col) for col in zip(head, *body, strict=True)]
        lines = ["  ".join(c.rjust(w) for c, w in zip(head, widths, strict=True))]
        lines.append("-" * len(lines[0]))
        lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in body]
        return "\n".join(lines)

    # -- files -------------------------------------------------------------------------
    def to_csv(self, path: str | Path) -> Path:
        """Writes one line per run. Floats are written exactly (``repr``), NaN as
        ``nan``, None as an empty cell, list values as JSON. :meth:`read_csv` reads it
        back; so does ``pandas.read_csv``."""
        p = Path(path)
        if p.parent != Path():
            p.parent.mkdir(parents=True, exist_ok=True)
        cols = self.columns
        with p.open("w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(cols)
            for r in self.rows:
                w.writerow([_encode(r.get(c)) for c in cols])
        return p

    @classmethod
    def read_csv(cls, path: str | Path) -> SweepTable:
        """Reads a file written by :meth:`to_csv`. The columns before ``seed`` are the
        grid keys. Cells are parsed back as numbers, booleans, lists or strings (so a
        string override that looks like a number comes back as a number)."""
        with Path(path).open(newline="", encoding="utf-8") as f:
            rd = csv.reader(f)
            cols = next(rd)
            rows = [
                {c: _decode(v, c) for c, v in zip(cols, line, strict=True)} for line in rd if line
            ]
        if "seed" not in cols:
            raise ValueError(f"{path}: not a sweep table (no 'seed' column)")
        return cls(rows, cols[: cols.index("seed")])

    # -- figures -----------------------------------------------------------------------
    def plot(self, metric: str, param: str, ax=None):
        """`metric` against grid key `param`: mean ± std (sample, over seeds) per value
        of `param`, one error-bar series per combination of the other grid keys.
        Returns the matplotlib Axes."""
        if metric not in self.columns or metric in ("error", *self.keys):
            raise ValueError(f"unknown metric {metric!r}; one of {', '.join(METRICS)}")
        if param not in self.keys:
            raise ValueError(f"{param!r} is not a grid key; the grid keys are {self.keys}")
        from .plot import _ax

        ax = _ax(ax)
        others = [k for k in self.keys if k != param]
        xs_all = [r.get(param) for r in self.rows]
        numeric = all(isinstance(x, int | float) and not isinstance(x, bool) for x in xs_all)
        cats: dict[Any, int] = {}
        if not numeric:
            for x in xs_all:
                cats.setdefault(_hashable(x), len(cats))
        for sub, rows in self._groups(others):
            pts = SweepTable(rows, [param])._groups([param])
            xv, mv, sv = [], [], []
            for point, prow in pts:
                v = np.array([r.get(metric) for r in prow if r.get("error") is None], dtype=float)
                mean, std = _mean_std(v[np.isfinite(v)])
                x = point[param]
                xv.append(float(x) if numeric else cats[_hashable(x)])
                mv.append(mean)
                sv.append(0.0 if not math.isfinite(std) else std)
            order = np.argsort(xv, kind="stable")
            label = ", ".join(f"{k}={_encode(v)}" for k, v in sub.items()) or None
            ax.errorbar(
                np.asarray(xv)[order],
                np.asarray(mv)[order],
                yerr=np.asarray(sv)[order],
                marker="o",
                capsize=3,
                label=label,
            )
        if not numeric:
            ax.set_xticks(range(len(cats)))
            labels = {i: x for x, i in cats.items()}
            ax.set_xticklabels([_encode(labels[i]) for i in range(len(cats))])
        ax.set_xlabel(param)
        ax.set_ylabel(f"{metric} (mean ± std)")
        if others:
            ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        return ax


# -- the sweep -------------------------------------------------------------------------
def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _mp_context():
    """'forkserver' where available (Linux, macOS), else 'spawn': never a plain fork of
    a process that may hold threads (Rust, BLAS, tqdm's monitor)."""
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _points(grid) -> tuple[list[str], list[dict[str, Any]]]:
    if grid is None:
        return [], [{}]
    if isinstance(grid, Mapping):
        keys = list(grid)
        vals = []
        for k in keys:
            v = grid[k]
            if isinstance(v, str) or not isinstance(v, Iterable):
                raise ValueError(
                    f"grid[{k!r}]: give a list of values, e.g. [{v!r}], got {type(v).__name__}"
                )
            vals.append([normalize(k, _plain(x)) for x in v])
        return keys, [dict(zip(keys, c, strict=True)) for c in itertools.product(*vals)]
    # an explicit sequence of grid points
    points = [{str(k): normalize(str(k), _plain(v)) for k, v in dict(p).items()} for p in grid]
    keys = list(dict.fromkeys(k for p in points for k in p))
    return keys, points


def _seeds(seeds) -> list[int]:
    if isinstance(seeds, int | np.integer):
        return list(range(int(seeds)))
    return [int(s) for s in seeds]


def sweep(
    scenario,
    seeds: Iterable[int] | int = range(1),
    grid: Mapping[str, Iterable[Any]] | Sequence[Mapping[str, Any]] | None = None,
    executor: Executor | str | None = None,
    progress: bool = False,
    *,
    jitter_popups: float = 0.0,
    workers: int | None = None,
) -> SweepTable:
    """Runs every combination of grid point and seed; returns a :class:`SweepTable`.

    scenario: a :class:`Scenario`, a built-in name or a TOML path.
    seeds: the seeds (``sim.seed``); an int ``n`` means ``range(n)``. A seed draws the
        spawn positions, the uncertainty phases where ``uncertainty.f*.phase =
        "random"``, and the pop-up jitter.
    grid: ``{dotted key: [values]}`` (their Cartesian product), or a list of explicit
        override dicts. ``sim.seed`` cannot be a grid key.
    executor: any ``concurrent.futures.Executor`` (a process pool, a Dask
        ``Client.get_executor()``, ...); ``"serial"`` runs in this process; ``"process"``
        forces a local process pool. ``None``: a local process pool ('forkserver' or
        'spawn') over the CPUs when there is more than one task and more than one CPU,
        else serial.
    progress: a tqdm bar over the runs, updated as they finish.
    jitter_popups: seconds; each pop-up's ``appear_at`` is shifted by a seeded uniform
        draw in ±jitter_popups (clipped at 0).
    workers: the size of the local pool (``executor=None`` or ``"process"``); 1 is
        serial.

    A failing run comes back as a row with its ``error``; the rest of the sweep
    completes. Rows are in grid-then-seed order whatever order the executor finishes
    them in, and the same (scenario, overrides, seed) gives the same row on any executor.
    """
    from .scenario import Scenario

    sc = scenario if isinstance(scenario, Scenario) else Scenario.resolve(scenario)
    jitter = float(jitter_popups)
    if not (math.isfinite(jitter) and jitter >= 0):
        raise ValueError(f"jitter_popups: must be a finite number >= 0, got {jitter_popups!r}")
    keys, points = _points(grid)
    bad = [k for k in keys if k in _RESERVED or k == "sim.seed"]
    if bad:
        raise ValueError(
            f"grid key {bad[0]!r} is reserved; seeds are given with seeds=, not as sim.seed"
            if bad[0] == "sim.seed"
            else f"grid key {bad[0]!r} clashes with a column of the table"
        )
    base = sc.to_dict()
    tasks = [(base, p, s, sc.source, jitter) for p in points for s in _seeds(seeds)]
    if workers is not None and int(workers) < 1:
        raise ValueError(f"workers: must be >= 1, got {workers!r}")

    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(tasks), unit="run", desc=f"sweep {sc.name}")
    try:
        rows = _execute(tasks, executor, workers, bar)
    finally:
        if bar is not None:
            bar.close()
    # With explicit grid points, a point may leave some keys out: their cells are None.
    rows = [{**{k: r.get(k) for k in keys}, **r} for r in rows]
    return SweepTable(rows, keys)


def _error_row(task: tuple, e: BaseException) -> dict[str, Any]:
    _, overrides, seed, _, _ = task
    return _blank_row(overrides, seed, f"{type(e).__name__}: {e}")


def _execute(tasks: list[tuple], executor, workers: int | None, bar) -> list[dict[str, Any]]:
    n = len(tasks)
    if isinstance(executor, str) and executor not in ("serial", "process"):
        raise ValueError(f"executor: an Executor, 'serial', 'process' or None, got {executor!r}")
    if executor is None:
        nw = min(_cpu_count() if workers is None else int(workers), n)
        executor = "process" if nw > 1 else "serial"
    if executor == "serial":
        rows = []
        for t in tasks:
            rows.append(run_row(*t))
            if bar is not None:
                bar.update()
        return rows

    owned = None
    if executor == "process":
        nw = max(1, min(_cpu_count() if workers is None else int(workers), n))
        owned = executor = ProcessPoolExecutor(max_workers=nw, mp_context=_mp_context())
    out: list[dict[str, Any] | None] = [None] * n
    futs = {}
    try:
        for i, t in enumerate(tasks):
            futs[executor.submit(run_row, *t)] = i
        for f in as_completed(futs):
            i = futs[f]
            try:
                row = f.result()
                if not isinstance(row, dict):
                    raise TypeError(f"the executor returned {type(row).__name__}, not a row")
            except BrokenExecutor as e:  # the pool itself is gone: no run can complete
                raise RuntimeError(
                    f"sweep: the executor broke ({type(e).__name__}: {e}). With a local "
                    "process pool, the main script must be importable and guarded by "
                    "`if __name__ == '__main__':`; or pass executor='serial'."
                ) from e
            except Exception as e:  # e.g. a lost Dask worker: this run failed, the rest go on
                row = _error_row(tasks[i], e)
            out[i] = row
            if bar is not None:
                bar.update()
    except BaseException:
        for f in futs:
            f.cancel()
        raise
    finally:
        if owned is not None:
            owned.shutdown(wait=True, cancel_futures=True)
    return out  # type: ignore[return-value]


# -- command line ----------------------------------------------------------------------
def _parse_value(text: str) -> Any:
    from .cli import _parse_value as parse

    return parse(text)


def _split_top(text: str) -> list[str]:
    """Splits at commas outside brackets and quotes: ``1,[2,3],'a,b'`` -> 3 items."""
    out, cur, depth, quote = [], [], 0, None
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[({":
            depth += 1
        elif ch in "])}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur))
    return [s.strip() for s in out]


def parse_grid(items: Sequence[str]) -> dict[str, list[Any]]:
    """``["controller.boundary_layer=1,2,5", "controller.switching=sat"]`` -> a grid."""
    from ._core import ScenarioError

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
        vals = [_parse_value(x) for x in _split_top(v)]
        if any(x == "" for x in vals):
            raise ScenarioError(f"--set {it!r}: empty value")
        grid[k] = vals
    return grid


def parse_seeds(text: str) -> list[int]:
    """``"10"`` -> 0..9, ``"5:15"`` -> 5..14, ``"1,4,9"`` -> those seeds."""
    from ._core import ScenarioError

    try:
        t = text.strip()
        if "," in t:
            seeds = [int(s) for s in t.split(",")]
        elif ":" in t:
            a, b = t.split(":", 1)
            lo, hi = int(a), int(b)
        else:
            lo, hi = 0, int(t)
        if "," not in t:
            if hi - lo > 1_000_000:
                raise OverflowError(hi - lo)
            seeds = list(range(lo, hi))
    except OverflowError as e:
        raise ScenarioError(f"--seeds {text!r}: at most 1000000 seeds, got {e}") from None
    except ValueError:
        raise ScenarioError(
            f"--seeds {text!r}: expected N (seeds 0..N-1), A:B or a list like 1,4,9"
        ) from None
    if not seeds or min(seeds) < 0:
        raise ScenarioError(f"--seeds {text!r}: need at least one seed, all >= 0")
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
    p.add_argument("--out", default="sweep.csv", help="CSV file (default sweep.csv)")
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


def cmd_sweep(args) -> int:
    """``swarmsmc sweep``: 0 if every run completed, 1 if any failed. Bad input raises
    ScenarioError (the CLI's exit status 2) before anything runs."""
    from ._core import ScenarioError
    from .scenario import Scenario

    sc = Scenario.resolve(args.scenario)
    grid = parse_grid(args.set)
    seeds = parse_seeds(str(args.seeds))
    if "sim.seed" in grid:
        raise ScenarioError("--set sim.seed: give seeds with --seeds")
    if args.workers is not None and args.workers < 1:
        raise ScenarioError(f"--workers: must be >= 1, got {args.workers}")
    jitter = args.jitter_popups
    if not (math.isfinite(jitter) and jitter >= 0):
        raise ScenarioError(f"--jitter-popups: must be >= 0 s, got {jitter}")
    plots = []
    for spec in args.plot:
        metric, sep, param = spec.partition(":")
        if not sep or metric not in METRICS or param not in grid:
            raise ScenarioError(
                f"--plot {spec!r}: expected METRIC:PARAM with METRIC one of "
                f"{', '.join(METRICS)} and PARAM a --set key ({', '.join(grid) or 'none given'})"
            )
        plots.append((metric, param))
    # Bad override values are bad input: check every grid point before running anything.
    keys, points = _points(grid)
    for p in points:
        sc.replace(**p)

    n = len(points) * len(seeds)
    print(
        f"swarmsmc: sweep {sc.name!r}: {len(points)} grid point(s) × {len(seeds)} seed(s) "
        f"= {n} run(s)",
        file=sys.stderr,
    )
    table = sweep(
        sc,
        seeds=seeds,
        grid=grid,
        executor=None,
        workers=args.workers,
        progress=not args.no_progress and sys.stderr.isatty(),
        jitter_popups=jitter,
    )
    out = table.to_csv(args.out)
    print(table.format_summary())
    print(f"wrote {out}")
    for metric, param in plots:
        from . import plot

        ax = table.plot(metric, param)
        ax.set_title(f"{sc.name}: {metric} vs {param} ({len(seeds)} seeds)", fontsize=9)
        png = out.with_name(f"{out.stem}_{metric}_vs_{param}.png")
        plot.save(ax, png)
        print(f"wrote {png}")
    failed = table.failed
    if failed:
        print(f"swarmsmc: {len(failed)} of {n} run(s) failed, e.g.:", file=sys.stderr)
        for r in failed[:3]:
            where = ", ".join(f"{k}={_encode(r.get(k))}" for k in keys)
            print(f"  seed {r['seed']} {where}: {r['error']}", file=sys.stderr)
        return 1
    return 0


__all__ = [
    "EXTRAS",
    "METRICS",
    "SweepTable",
    "add_cli",
    "cmd_sweep",
    "metrics",
    "parse_grid",
    "parse_seeds",
    "run_row",
    "sweep",
]
