"""The default local pool: worker processes of swarmsmc's own.

Each worker is ``python -c BOOT``: a fresh interpreter with the parent's ``sys.path``
that imports :mod:`swarmsmc.sweep._worker` and never the user's main module, so a script
without an ``if __name__ == "__main__":`` guard, code fed on standard input, a notebook
and ``python -m`` all work alike. A worker runs one task at a time, so when one dies
(killed, out of memory) the parent knows which run it took with it: that run becomes an
error row, a new worker takes its place, and the sweep goes on. POSIX only (pipes in
``select``); elsewhere the default executor is a ``ProcessPoolExecutor``.
"""

from __future__ import annotations

import contextlib
import json
import os
import pickle
import selectors
import signal
import subprocess
import sys
from collections import deque
from collections.abc import Callable

from ._task import _blank_row
from ._worker import _LEN, send

BOOT = (
    "import json,os,sys;sys.path[:]=json.loads(os.environ.pop('SWARMSMC_SWEEP_PATH'));"
    "from swarmsmc.sweep._worker import main;main()"
)
#: Consecutive workers that die before they are ready, after which the pool gives up.
MAX_FAILED_STARTS = 3


class PoolError(RuntimeError):
    """The workers cannot start (each died before it was ready)."""


def _how(rc: int) -> str:
    if rc < 0:
        try:
            name = signal.Signals(-rc).name
        except ValueError:
            name = f"signal {-rc}"
        extra = " (out of memory, or killed)" if -rc == getattr(signal, "SIGKILL", 9) else ""
        return f"was killed by {name}{extra}"
    return f"exited with status {rc}"


class _Worker:
    def __init__(self):
        env = dict(os.environ)
        env["SWARMSMC_SWEEP_PATH"] = json.dumps(sys.path)
        env.setdefault("SWARMSMC_THREADS", "1")  # the pool is the parallelism
        self.proc = subprocess.Popen(
            [sys.executable, "-c", BOOT],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            env=env,
            start_new_session=True,  # Ctrl-C in a terminal is the parent's to handle
        )
        self.fd = self.proc.stdout.fileno()
        os.set_blocking(self.fd, False)
        self.buf = bytearray()
        self.task: int | None = None
        self.ready = False

    def messages(self) -> list | None:
        """What the worker sent since last time; None once it is gone (end of file)."""
        try:
            data = os.read(self.fd, 1 << 20)
        except BlockingIOError:
            return []
        except OSError:
            data = b""
        if not data:
            return None
        self.buf += data
        out = []
        while len(self.buf) >= _LEN.size:
            n = _LEN.unpack_from(self.buf)[0]
            if len(self.buf) < _LEN.size + n:
                break
            out.append(pickle.loads(bytes(self.buf[_LEN.size : _LEN.size + n])))
            del self.buf[: _LEN.size + n]
        return out

    def give(self, i: int, args: tuple) -> bool:
        try:
            send(self.proc.stdin, (i, args))
        except OSError:  # it died meanwhile; its end of file is on the way
            return False
        self.task = i
        return True

    def stop(self, kill: bool) -> None:
        with contextlib.suppress(OSError):
            self.proc.stdin.close()  # the worker exits at end of input
        if kill:
            with contextlib.suppress(OSError):
                self.proc.kill()

    def wait(self, timeout: float) -> None:
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout):
            with contextlib.suppress(OSError):
                f.close()


class Pool:
    """:meth:`start` `n` workers; :meth:`run` hands them tasks one at a time;
    :meth:`close` ends them (those started so far, if interrupted while starting).

    The parent waits in ``select`` on the workers' pipes, in its own thread: a signal
    interrupts the wait cleanly (no lock or reader thread is left in a half state)."""

    def __init__(self):
        self.n = 0
        self.sel = selectors.DefaultSelector()
        self.workers: list[_Worker] = []
        self._failed_starts = 0

    def _spawn(self) -> None:
        try:
            w = _Worker()
        except OSError as e:  # no usable sys.executable (an embedded interpreter), ...
            raise PoolError(
                f"sweep: cannot start a worker process ({sys.executable!r}: {e}); "
                "executor='serial' runs in this process"
            ) from e
        self.workers.append(w)
        self.sel.register(w.fd, selectors.EVENT_READ, w)

    def start(self, n: int) -> None:
        self.n = n
        for _ in range(n):
            self._spawn()

    def run(self, todo: list[tuple[int, tuple]], on_row: Callable[[int, dict], None]) -> None:
        """Runs every ``(index, run_row args)``; calls ``on_row(index, row)`` in this
        thread as each finishes (a dead worker's task gets an error row)."""
        args = dict(todo)
        pending = deque(i for i, _ in todo)
        while pending or any(w.task is not None for w in self.workers):
            for key, _ in self.sel.select(timeout=1.0):
                w = key.data
                msgs = w.messages()
                if msgs is None:
                    self._died(w, args, pending, on_row)
                    continue
                for msg in msgs:
                    if msg[0] == "ready":
                        w.ready, self._failed_starts = True, 0
                    elif msg[0] == "row":
                        w.task = None
                        on_row(msg[1], msg[2])
                while w.ready and w.task is None and pending and w in self.workers:
                    i = pending.popleft()
                    if not w.give(i, args[i]):
                        pending.appendleft(i)
                        break

    def _died(self, w: _Worker, args, pending, on_row) -> None:
        self.sel.unregister(w.fd)
        self.workers.remove(w)
        w.wait(5.0)
        rc = w.proc.returncode
        if w.task is not None:
            _, overrides, seed, _, _ = args[w.task]
            msg = f"the worker process (pid {w.proc.pid}) running this run {_how(rc)}"
            on_row(w.task, _blank_row(overrides, seed, f"WorkerDied: {msg}"))
        elif not w.ready:
            self._failed_starts += 1
            if self._failed_starts >= MAX_FAILED_STARTS:
                raise PoolError(
                    f"sweep: the worker processes cannot start ({sys.executable} -c ... "
                    f"{_how(rc)}; its error is above); executor='serial' runs in this process"
                )
        if pending and len(self.workers) < self.n:
            self._spawn()

    def close(self, kill: bool = False) -> None:
        """Stops every worker (at once with `kill`) and waits for them to exit."""
        for w in self.workers:
            w.stop(kill)
        for w in self.workers:
            w.wait(0.5 if kill else 10.0)
        self.workers = []
        self.sel.close()
