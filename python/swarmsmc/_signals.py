"""Holding Ctrl-C (and SIGTERM) back while something must be written whole: a sweep's
line, a finished run's file. A signal that comes meanwhile is handled right after."""

from __future__ import annotations

import contextlib
import signal
import threading

#: The signals that stop a run or a sweep.
STOP_SIGNALS = tuple(s for s in (signal.SIGINT, getattr(signal, "SIGTERM", None)) if s)


@contextlib.contextmanager
def deferred_signals():
    """Holds SIGINT and SIGTERM back while the block runs (the main thread only: the
    others cannot receive them), so that an interrupt never leaves half a write: a
    signal that comes meanwhile is handled right after."""
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not (
        threading.main_thread()
    ):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
