"""The ``out=`` file of a sweep: checked before any run starts, one line appended and
flushed per finished run, completed in grid-then-seed order.

A CSV is written in place. A Parquet file cannot be appended to, so its rows go to a
journal, ``FILE.partial.csv``, and the Parquet file is written from it when the sweep
ends, however it ends (completed, interrupted, or stopped by a write error); a
journal left by a killed process is picked up by ``resume``. If that last write fails
too (the disk is still full), the rows stay in the journal, and the error says so.

One sweep at a time writes a file: it holds a lock (``filelock``, on ``.FILE.lock``
beside it) from the check before any run until the file is complete, and a second
sweep on the same file is refused before it runs anything.
"""

from __future__ import annotations

import contextlib
import errno
import os
from pathlib import Path

from filelock import FileLock, Timeout

from .._core import ScenarioError
from .._io import check_target
from .._signals import deferred_signals
from ..errors import WriteError
from . import _codec
from ._codec import Cells, csv_line
from ._task import PROVENANCE


def _first_file(p: Path) -> Path | None:
    for a in [p, *p.parents]:
        if a.exists() and not a.is_dir():
            return a
    return None


def _bad(path: Path, what: str) -> ScenarioError:
    return ScenarioError(f"{path}: cannot write the sweep file: {what}")


class SweepFile:
    """The sweep's rows on disk. `idents` are the (grid key cells, seed cell) of every
    run of the sweep in grid-then-seed order; :attr:`done` maps those already in the
    file (``resume=True``) to their cells."""

    def __init__(self, path, keys, prov, idents, resume=False, overwrite=False):
        self.path = Path(path)
        self.parquet = _codec.is_parquet(self.path)
        self.journal = (
            self.path.with_name(self.path.name + ".partial.csv") if self.parquet else self.path
        )
        self.columns = _codec.header(list(keys))
        self.nkey = len(keys) + 1  # the key cells and the seed
        self.prov = _codec.row_cells({}, list(keys), prov)[len(self.columns) - len(PROVENANCE) :]
        self.idents = list(idents)
        self.done: dict[tuple, list[str]] = {}
        self.new: dict[tuple, list[str]] = {}
        self._appended: list[tuple] = []
        self._fd: int | None = None
        self._lock: FileLock | None = None
        #: the file that holds every finished row: `path`, or the journal of a Parquet
        #: file that could not be written at the end
        self.rows_at = self.path
        self._check_path()
        self._take_lock()
        try:
            self.journal_ok = False
            old = None if overwrite else self._existing()
            if old is not None and old.lines and not resume:
                raise _bad(
                    self.path,
                    f"it already holds {len(old.lines)} row(s); resume=True (--resume) "
                    "completes it, overwrite=True (--overwrite) starts again",
                )
            if resume and old is not None:
                self._take(old)
            self._open(fresh=not (resume and self.journal_ok))
        except BaseException:
            self.release()
            raise

    # -- before anything runs -------------------------------------------------------
    def _check_path(self) -> None:
        p = self.path
        if p.is_dir():
            raise _bad(p, f"it is a directory; give a file name such as {p / 'sweep.csv'}")
        f = _first_file(p.parent)
        if f is not None:
            raise _bad(p, f"{f} is a file, not a folder")
        for q in dict.fromkeys([p, self.journal]):
            try:
                check_target(q)  # a FIFO would block the first write for ever
            except WriteError as e:
                if e.errno not in (errno.EINVAL, errno.EISDIR):  # it could not be looked at
                    raise _bad(p, f"{q}: {os.strerror(e.errno) if e.errno else e}") from None
                raise _bad(
                    p, f"{q} is not a regular file (a FIFO or a device); give a file name"
                ) from None
        if p.suffix.lower() not in (".csv", ".parquet"):  # (else written as CSV in silence)
            raise _bad(p, f"its suffix says the format, .csv or .parquet, got {p.suffix or 'none'}")
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise _bad(p, f"cannot create its folder: {e.strerror or e}") from None
        if self.parquet and _codec.pyarrow_or_none() is None:
            raise _bad(p, "Parquet needs pyarrow: pip install 'swarmsmc[parquet]', or use .csv")

    def _take_lock(self) -> None:
        # Beside the file the writes reach: a symlink to it must not get a lock of its own.
        real = Path(os.path.realpath(self.path))
        lock = real.with_name(f".{real.name}.lock")
        self._lock = FileLock(lock, timeout=0)
        try:
            self._lock.acquire()
        except Timeout:
            self._lock = None
            raise _bad(
                self.path,
                f"another sweep is writing it now (that sweep holds the lock {lock}); wait "
                "for it to end, or give another file",
            ) from None
        except OSError as e:
            self._lock = None
            raise _bad(self.path, f"cannot lock it ({lock}: {e.strerror or e})") from None

    def release(self) -> None:
        """Closes the file and lets another sweep have it."""
        self.close()
        if self._lock is not None:
            with contextlib.suppress(OSError):
                self._lock.release()
            self._lock = None

    def _existing(self) -> Cells | None:
        """The rows already there (the Parquet file plus its journal), or None."""
        parts = []
        for f in dict.fromkeys([self.path, self.journal]):
            if not f.is_file() or f.stat().st_size == 0:
                continue
            try:
                c = _codec.read_cells(f)
            except ValueError as e:
                if f == self.journal and b"\n" not in f.read_bytes():
                    continue  # a cut header: nothing was written
                raise ScenarioError(f"{e}; overwrite=True (--overwrite) replaces it") from None
            if f == self.journal:
                self.journal_ok, self._good = True, c.good_size
            parts.append(c)
        if not parts:
            return None
        if any(c.columns != parts[0].columns for c in parts):
            raise _bad(self.path, f"{self.journal} has other columns than the file")
        return Cells(parts[0].columns, [line for c in parts for line in c.lines])

    def _take(self, old: Cells) -> None:
        if old.columns != self.columns:
            raise _bad(
                self.path,
                f"its columns {old.columns} are not this sweep's {self.columns} "
                "(another grid): resume with the same --set keys, or use another file",
            )
        wanted = set(self.idents)
        pn = len(self.prov)
        for line in old.lines:
            if line[-pn:] != self.prov:
                got = dict(zip(self.columns[-pn:], line[-pn:], strict=True))
                want = dict(zip(self.columns[-pn:], self.prov, strict=True))
                diff = {k: (got[k], want[k]) for k in got if got[k] != want[k]}
                raise _bad(
                    self.path,
                    f"its rows come from another sweep ({diff}, file vs now); "
                    "resume with the same scenario, jitter and swarmsmc version",
                )
            ident = tuple(line[: self.nkey])
            if ident not in wanted:
                cells = dict(zip(self.columns[: self.nkey], ident, strict=True))
                raise _bad(
                    self.path,
                    f"it has a row that is not in this sweep ({cells}); resume with the "
                    "same grid and seeds (more seeds are fine)",
                )
            self.done.setdefault(ident, line)

    def _open(self, fresh: bool) -> None:
        j = self.journal
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | (os.O_TRUNC if fresh else 0)
            self._fd = os.open(j, flags, 0o644)
            if not fresh and os.fstat(self._fd).st_size > self._good:
                os.ftruncate(self._fd, self._good)  # a line cut by a crash: run it again
            self._size = os.fstat(self._fd).st_size
            if fresh:
                self._append(csv_line(self.columns))
        except (OSError, WriteError) as e:
            self.close()
            raise _bad(j, e.strerror or str(e)) from None

    # -- while it runs --------------------------------------------------------------
    def _append(self, data: bytes) -> None:
        assert self._fd is not None
        with deferred_signals():
            pos = self._size
            try:
                view = memoryview(data)
                while view:
                    view = view[os.write(self._fd, view) :]
            except OSError as e:
                with contextlib.suppress(OSError):
                    os.ftruncate(self._fd, pos)  # never leave half a line
                raise WriteError(e.errno, f"cannot write {self.journal}: {e.strerror}") from None
            self._size = pos + len(data)

    def write(self, cells: list[str]) -> None:
        ident = tuple(cells[: self.nkey])
        self._append(csv_line(cells))
        self.new[ident] = cells
        self._appended.append(ident)

    # -- at the end -----------------------------------------------------------------
    def close(self) -> None:
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.fsync(self._fd)
            os.close(self._fd)
            self._fd = None

    def finish(self, complete: bool) -> None:
        """Closes the file. A complete sweep's file is rewritten in grid-then-seed order
        (unless it already is); a Parquet file is written from its journal (if that
        fails, :attr:`rows_at` is the journal, which keeps the rows). Then releases the
        lock."""
        try:
            self.close()
            have = {**self.done, **self.new}
            order = [i for i in self.idents if i in have]
            cells = Cells(self.columns, [have[i] for i in order])
            if not self.parquet:
                in_order = not self.done and self._appended == order
                if complete and not in_order and self.path.is_file():
                    _codec.write_cells(self.path, cells, False)
                return
            try:
                _codec.write_cells(self.path, cells, True)
            except BaseException:
                self.rows_at = self.journal
                raise
            self.journal.unlink(missing_ok=True)
        finally:
            self.release()
