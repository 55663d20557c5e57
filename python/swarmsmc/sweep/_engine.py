"""``sweep()``: every (grid point, seed) run on an executor, each row saved as it
finishes, stopped cleanly by Ctrl-C or SIGTERM, resumable. See ``docs/sweeps.md``."""

from __future__ import annotations

import contextlib
import itertools
import logging
import math
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import BrokenExecutor, Executor, as_completed
from pathlib import Path
from typing import Any

import numpy as np

from .._provenance import scenario_sha256, version
from .._schema import MAX_INTEGER
from .._signals import STOP_SIGNALS as _STOP_SIGNALS
from .._signals import deferred_signals
from ..errors import WriteError
from ..overrides import normalize
from ._codec import ROW_TAIL, decode, encode, row_cells
from ._pool import Pool, PoolError
from ._store import SweepFile
from ._task import _RESERVED, NOTES, _blank_row, _plain, error_text, run_row
from .table import SweepTable

#: Seconds a local pool of 2 needs before its workers run (interpreter start, imports,
#: the first run's warm-up: 1.5 s measured by ``benches/sweep_executors.py`` on the
#: 2-CPU development machine under load); the default executor starts a pool only when
#: the runs left would take longer than it saves (docs/sweeps.md).
POOL_START_S = 1.5
#: Seconds a pool adds to each run (sending the task, pickling the row).
POOL_TASK_S = 0.002


class _Partial:
    """What a stopped sweep leaves: its finished rows and where they are."""

    def _fill(self, table: SweepTable, total: int, out: Path | None) -> None:
        self.table = table  #: the finished rows, in grid-then-seed order
        self.done = len(table)
        self.total = total
        self.missing = total - len(table)
        self.out = out  #: the ``out`` file holding every finished row (or None)
        self.reason = ""  #: "interrupted by SIGINT", "stopped (WriteError: ...)", ...


class SweepInterrupted(_Partial, KeyboardInterrupt):
    """Ctrl-C (SIGINT) or SIGTERM stopped the sweep. ``.table`` holds the finished rows,
    ``.missing`` counts the others; with ``out=`` they are all in the file, and
    ``resume=True`` runs only the missing ones. ``.signal`` is "SIGINT" or "SIGTERM"."""

    def __init__(self, message: str, signal_name: str):
        super().__init__(message)
        self.signal = signal_name


class SweepAborted(_Partial, RuntimeError):
    """The sweep could not go on (the out file cannot be written, the executor broke);
    ``.table`` holds the finished rows, as for :class:`SweepInterrupted`."""


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be (the Rust loop looks for both)."""


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


def _raise_terminated(signum, frame):
    raise _Terminated("SIGTERM")


@contextlib.contextmanager
def _sigterm_stops():
    """SIGTERM stops the sweep like Ctrl-C, unless the program has a handler of its own."""
    term = getattr(signal, "SIGTERM", None)
    if term is None or not _main_thread() or signal.getsignal(term) is not signal.SIG_DFL:
        yield
        return
    signal.signal(term, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(term, signal.SIG_DFL)


def _once_shielded(fn: Callable[[], Any]) -> Any:
    """`fn()` once, under :func:`_shielded`. A second Ctrl-C that lands before the shield
    is up (while the first one's exception is still unwinding into it) is dropped too:
    the shield is raised again, and `fn` still runs exactly once."""
    done, out = False, None
    while not done:
        try:
            with _shielded():
                if not done:
                    out, done = fn(), True
        except KeyboardInterrupt:
            continue
    return out


@contextlib.contextmanager
def _shielded():
    """A second Ctrl-C or SIGTERM while a stopped sweep cleans up is ignored: the
    clean-up (kill the workers, close the file) is short and must finish."""
    if not _main_thread():
        yield
        return
    saved = {s: signal.getsignal(s) for s in _STOP_SIGNALS}
    for s in saved:
        signal.signal(s, signal.SIG_IGN)
    try:
        yield
    finally:
        for s, h in saved.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


# -- the plan --------------------------------------------------------------------------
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
            vals.append(_distinct(k, [normalize(k, _plain(x)) for x in v], list(v)))
            if not vals[-1]:  # (as seeds=[] is refused: a sweep of no runs is a slip)
                raise ValueError(f"grid[{k!r}]: no values given (the sweep would run nothing)")
        return keys, [dict(zip(keys, c, strict=True)) for c in itertools.product(*vals)]
    # an explicit sequence of grid points
    points = [{str(k): normalize(str(k), _plain(v)) for k, v in dict(p).items()} for p in grid]
    if not points:
        raise ValueError("grid: no points given (the sweep would run nothing)")
    keys = list(dict.fromkeys(k for p in points for k in p))
    return keys, points


def _distinct(key: str, values: list[Any], given: list[Any]) -> list[Any]:
    """`values` (normalised), unless two of them are the same run (``1`` and ``1.0``
    for a float key are both 1.0)."""
    seen: dict[str, int] = {}
    for j, v in enumerate(values):
        i = seen.setdefault(encode(v), j)
        if i != j:
            raise ValueError(
                f"grid key {key!r}: {given[i]!r} and {given[j]!r} are the same value "
                f"({encode(v)}) for this key; give it once"
            )
    return values


def _is_int(s: Any) -> bool:
    return isinstance(s, int | np.integer) and not isinstance(s, bool | np.bool_)


def _seeds(seeds) -> list[int]:
    """The seeds as ints: at least one, each an integer >= 0 (a float such as 1.5 would
    run seed 1, a negative count no run at all)."""
    if _is_int(seeds):
        if seeds < 1:
            raise ValueError(f"seeds: an int n means range(n) and needs n >= 1, got {seeds}")
        return list(range(int(seeds)))
    if isinstance(seeds, str | bytes) or not isinstance(seeds, Iterable):
        raise ValueError(f"seeds: an int n or a list of ints, got {type(seeds).__name__}")
    out = list(seeds)
    bad = next((s for s in out if not _is_int(s) or not 0 <= s <= MAX_INTEGER), None)
    if bad is not None or not out:
        what = "none given" if not out else f"got {bad!r} ({type(bad).__name__})"
        raise ValueError(
            f"seeds: need at least one seed, each an integer in [0, 2**53] (as sim.seed); {what}"
        )
    return [int(s) for s in out]


def _check_keys(keys: list[str]) -> None:
    bad = [k for k in keys if k in _RESERVED or k == "sim.seed"]
    if bad:
        raise ValueError(
            f"grid key {bad[0]!r} is reserved; seeds are given with seeds=, not as sim.seed"
            if bad[0] == "sim.seed"
            else f"grid key {bad[0]!r} clashes with a column of the table"
        )


def _idents(keys, points, seeds) -> list[tuple[str, ...]]:
    """Each run's identity as the text of its cells (grid values, seed)."""
    ids = [tuple(encode(p.get(k)) for k in keys) + (encode(s),) for p in points for s in seeds]
    seen: set[tuple[str, ...]] = set()
    for i in ids:
        if i in seen:
            run = dict(zip([*keys, "seed"], i, strict=True))
            raise ValueError(f"the sweep has the run {run} twice (a grid value or seed repeated)")
        seen.add(i)
    return ids


def _row_from_cells(cells, columns, keys, point, seed) -> dict[str, Any]:
    row: dict[str, Any] = {k: point.get(k) for k in keys}
    row["seed"] = seed
    for c, v in zip(columns, cells, strict=True):
        if c in ROW_TAIL and c != "seed":
            row[c] = decode(v, c)
    return row


def _check_run_options(executor, workers, out, resume, overwrite, progress) -> None:
    """:func:`sweep`'s executor, pool size and out-file options, checked in order."""
    for name, flag in (("resume", resume), ("overwrite", overwrite), ("progress", progress)):
        if not isinstance(flag, bool):  # resume=1 or "no" would read as a choice made
            raise ValueError(f"{name}: must be True or False, got {flag!r}")
    if isinstance(executor, str) and executor not in ("serial", "process"):
        raise ValueError(f"executor: an Executor, 'serial', 'process' or None, got {executor!r}")
    if workers is not None and (
        isinstance(workers, bool) or not hasattr(type(workers), "__index__") or workers < 1
    ):
        raise ValueError(f"workers: must be an integer >= 1, got {workers!r}")
    if resume and out is None:
        raise ValueError("resume=True needs out=, the file to complete")
    if resume and overwrite:
        raise ValueError(
            "resume=True completes the file, overwrite=True starts it again: give one of them"
        )


def _done_rows(store: SweepFile | None, idents, keys, grid_of) -> list[dict[str, Any] | None]:
    """One slot per run: the row already in the out file (resumed), else None."""
    rows: list[dict[str, Any] | None] = [None] * len(idents)
    if store is not None:
        for i, ident in enumerate(idents):
            if ident in store.done:
                rows[i] = _row_from_cells(store.done[ident], store.columns, keys, *grid_of[i])
    return rows


# -- the sweep -------------------------------------------------------------------------
def sweep(
    scenario,
    seeds: Iterable[int] | int = range(1),
    grid: Mapping[str, Iterable[Any]] | Sequence[Mapping[str, Any]] | None = None,
    executor: Executor | str | None = None,
    progress: bool = False,
    *,
    jitter_popups: float = 0.0,
    workers: int | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    overwrite: bool = False,
) -> SweepTable:
    """Runs every combination of grid point and seed; returns a :class:`SweepTable`.

    scenario: a :class:`Scenario`, a built-in name or a TOML path.
    seeds: the seeds (``sim.seed``); an int ``n`` means ``range(n)``. A seed draws the
        spawn positions, the uncertainty phases where ``uncertainty.f*.phase =
        "random"``, and the pop-up jitter.
    grid: ``{dotted key: [values]}`` (their Cartesian product), or a list of explicit
        override dicts. ``sim.seed`` cannot be a grid key.
    executor: ``None`` (default): serial where a pool would cost more than it saves,
        else a local pool of swarmsmc worker processes (no ``__main__`` guard needed);
        ``"serial"``: this process; ``"process"``: always the local pool; or any
        ``concurrent.futures.Executor`` (a process pool, a Dask ``Client.get_executor()``).
    progress: a tqdm bar over the runs, updated as they finish.
    jitter_popups: seconds; each pop-up's ``appear_at`` is shifted by a seeded uniform
        draw in ±jitter_popups (clipped at 0).
    workers: the size of the local pool (``executor=None`` or ``"process"``); 1 is
        serial.
    out: a ``.csv`` (or, with pyarrow, ``.parquet``) file; each row is appended and
        flushed as its run finishes. Checked before anything runs (``ScenarioError``).
    resume: with `out`, run only the (grid point, seed) pairs not yet in the file;
        the completed file has the same rows as an uninterrupted sweep's.
    overwrite: with `out`, start again even if the file holds rows (else an error).

    A failing run, or one whose worker process dies, comes back as a row with its
    ``error``; the rest of the sweep completes. Rows are in grid-then-seed order
    whatever order the executor finishes them in, and the same (scenario, overrides,
    seed) gives the same row on any executor. Ctrl-C or SIGTERM raises
    :class:`SweepInterrupted` carrying the finished rows (all of them already in `out`).
    """
    from ..scenario import Scenario

    sc = scenario if isinstance(scenario, Scenario) else Scenario.resolve(scenario)
    try:
        if isinstance(jitter_popups, bool | str):
            raise TypeError
        jitter = float(jitter_popups)
    except (TypeError, ValueError):
        jitter = math.nan
    if not (math.isfinite(jitter) and jitter >= 0):
        raise ValueError(f"jitter_popups: must be a finite number >= 0, got {jitter_popups!r}")
    keys, points = _points(grid)
    _check_keys(keys)
    seed_list = _seeds(seeds)
    _check_run_options(executor, workers, out, resume, overwrite, progress)
    base = sc.to_dict()
    prov = {
        "swarmsmc_version": version(),
        "scenario": sc.name,
        "scenario_sha256": scenario_sha256(base),
        "jitter_popups": jitter,
    }
    grid_of = [(p, s) for p in points for s in seed_list]
    tasks = [(base, p, s, sc.source, jitter) for p, s in grid_of]
    idents = _idents(keys, points, seed_list)
    store = None if out is None else SweepFile(out, keys, prov, idents, resume, overwrite)
    rows = _done_rows(store, idents, keys, grid_of)
    todo = [i for i, r in enumerate(rows) if r is None]
    return _run(sc, tasks, todo, rows, keys, prov, store, executor, workers, progress)


class _Rows:
    """The sweep's rows as they come in: into the table and the out file together."""

    def __init__(self, rows, keys, prov, store: SweepFile | None, bar):
        self.rows, self.keys, self.prov, self.store, self.bar = rows, keys, prov, store, bar
        #: passage -> (runs that met it, least and most clearance kept, first warning)
        self.passages: dict[str, tuple[int, float, float, str]] = {}

    def warn(self) -> None:
        """Each distinct warning of the sweep's runs once (a narrow passage once however
        its clearance varied), with how many runs gave it."""
        log = logging.getLogger("swarmsmc.sweep")
        done = sum(r is not None for r in self.rows)
        for n, lo, hi, first in self.passages.values():
            tail = f"in {n} of {done} runs"
            if math.isfinite(lo):
                tail += (
                    f"; the edge kept {lo:.1f} ft"
                    if lo == hi
                    else f"; the edge kept {lo:.1f} to {hi:.1f} ft"
                )
            log.warning("%s [%s]", first, tail)
        self.passages.clear()

    def add(self, i: int, row: dict[str, Any]) -> None:
        said: dict[str, tuple[float, str]] = {}
        for key, kept, text in row.pop(NOTES, ()):  # each once per run
            said.setdefault(key, (kept, text))
        for key, (kept, text) in said.items():
            n, lo, hi, first = self.passages.get(key, (0, math.inf, -math.inf, text))
            self.passages[key] = (n + 1, min(lo, kept), max(hi, kept), first)
        # With explicit grid points, a point may leave some keys out: their cells are None.
        row = {**{k: row.get(k) for k in self.keys}, **row}
        with deferred_signals():  # a row is in both the file and the table, or in neither
            if self.store is not None:
                self.store.write(row_cells(row, self.keys, self.prov))
            self.rows[i] = row
        if self.bar is not None:
            self.bar.update()

    def stopped(self, exc_type, message: str, *args):
        """The exception for a stopped sweep, with the finished rows (file closed)."""
        self.warn()
        store, total = self.store, len(self.rows)
        table = SweepTable([r for r in self.rows if r is not None], self.keys, self.prov)
        where = ""
        if store is not None:
            try:
                store.finish(complete=False)
                where = f" and are in {store.path}"
            except Exception as e:  # e.g. the disk that stopped the sweep is still full
                where = f"; writing {store.path} failed too ({error_text(e)})"
                if store.rows_at != store.path:
                    where += f", so they are in {store.rows_at}"
        left = total - len(table)
        again = "; resume=True (--resume) runs only those" if store is not None and left else ""
        text = f"{message}: {len(table)} of {total} run(s) finished{where}; {left} missing"
        exc = exc_type(text + again, *args)
        exc._fill(table, total, None if store is None else store.rows_at)
        exc.reason = message.removeprefix("sweep ")
        return exc

    def finish(self) -> SweepTable:
        """The complete table; the out file put in grid-then-seed order."""
        self.warn()
        table = SweepTable(self.rows, self.keys, self.prov)
        if self.store is not None:
            try:
                self.store.finish(complete=True)
            except OSError as e:  # every row is in the file, only not yet in grid order
                what = "writing" if self.store.parquet else "putting them in grid order in"
                exc = SweepAborted(
                    f"all {len(table)} run(s) finished and are in {self.store.rows_at}, but "
                    f"{what} {self.store.path} failed ({error_text(e)}); resume=True does it"
                )
                exc._fill(table, len(table), self.store.rows_at)
                raise exc from e
        return table


def _run(sc, tasks, todo, rows, keys, prov, store, executor, workers, progress) -> SweepTable:
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(tasks), initial=len(tasks) - len(todo), unit="run")
        bar.set_description(f"sweep {sc.name}")
    got = _Rows(rows, keys, prov, store, bar)
    try:
        with _sigterm_stops():
            _execute(tasks, todo, executor, workers, got.add)
    except KeyboardInterrupt as e:
        name = "SIGTERM" if isinstance(e, _Terminated) else "SIGINT"
        exc = _once_shielded(
            lambda: got.stopped(SweepInterrupted, f"sweep interrupted by {name}", name)
        )
        raise exc from None
    except (WriteError, PoolError, BrokenExecutor) as e:
        why = f"sweep stopped ({error_text(e)})"
        exc = _once_shielded(lambda: got.stopped(SweepAborted, why))
        raise exc from e
    except BaseException:
        if store is not None:  # a bug or an executor's own error: let the file go
            store.release()
        raise
    finally:
        if bar is not None:
            bar.close()
    return got.finish()


# -- executors -------------------------------------------------------------------------
def _execute(tasks, todo, executor, workers, on_row: Callable[[int, dict], None]) -> None:
    if not todo:
        return
    n_pool = min(_cpu_count() if workers is None else int(workers), len(todo))
    if executor == "serial" or (executor is None and n_pool <= 1):
        for i in todo:
            on_row(i, run_row(*tasks[i]))
    elif executor is None:
        _auto(tasks, todo, n_pool, on_row)
    elif executor == "process":
        _pooled(tasks, todo, max(1, n_pool), on_row)
    else:
        _on_executor(tasks, todo, executor, on_row)


def pool_pays(run_s: float, runs: int, n_pool: int) -> bool:
    """Whether `runs` runs of `run_s` seconds finish sooner on a pool of `n_pool`
    workers, started now, than one after the other here."""
    pooled = POOL_START_S + runs * (run_s + POOL_TASK_S) / n_pool
    return pooled < runs * run_s


def _auto(tasks, todo, n_pool: int, on_row) -> None:
    """Runs the first one or two runs here and times them; then the rest either here or
    on a pool, whichever :func:`pool_pays` says is sooner."""
    times: list[float] = []
    k = 0
    pool = False
    while k < len(todo):
        t0 = time.perf_counter()
        on_row(todo[k], run_row(*tasks[todo[k]]))
        times.append(time.perf_counter() - t0)
        k += 1
        left = len(todo) - k
        # The first run also pays for imports and warm-up: trust it only if even half
        # of it makes a pool pay; otherwise time a second one.
        if pool_pays(min(times) / (2 if k == 1 else 1), left, min(n_pool, left)):
            pool = True
            break
        if k == 2 or not pool_pays(times[0], left, min(n_pool, left)):
            break
    rest = todo[k:]
    if pool and rest:
        _pooled(tasks, rest, min(n_pool, len(rest)), on_row)
    else:
        for i in rest:
            on_row(i, run_row(*tasks[i]))


def _pooled(tasks, todo, n: int, on_row) -> None:
    if os.name != "posix":  # no pipes in select(): the standard pool (needs a main guard)
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(n) as ex:
            _on_executor(tasks, todo, ex, on_row)
        return
    pool = Pool()
    try:
        pool.start(n)
        pool.run([(i, tasks[i]) for i in todo], on_row)
    except BaseException:
        with _shielded():
            pool.close(kill=True)
        raise
    pool.close()


def _on_executor(tasks, todo, executor: Executor, on_row) -> None:
    futs = {}
    try:
        for i in todo:
            futs[executor.submit(run_row, *tasks[i])] = i
        for f in as_completed(futs):
            i = futs[f]
            try:
                row = f.result()
                if not isinstance(row, dict):
                    raise TypeError(f"the executor returned {type(row).__name__}, not a row")
            except BrokenExecutor as e:  # the pool itself is gone: no run can complete
                raise BrokenExecutor(
                    f"the executor broke ({type(e).__name__}: {e}): a worker process died "
                    "(killed, out of memory) or could not start"
                ) from e
            except Exception as e:  # e.g. a lost Dask worker: this run failed, the rest go on
                _, overrides, seed, _, _ = tasks[i]
                row = _blank_row(overrides, seed, error_text(e))
            on_row(i, row)
    except BaseException:
        for f in futs:
            f.cancel()
        raise
