"""A sweep worker process: ``python -c BOOT`` (see :mod:`._pool`), never the user's
main module. It reads ``(index, args)`` tasks from stdin and answers ``(index, row)``.

Protocol: each message is an 8-byte big-endian length and a pickle. The worker ignores
SIGINT (Ctrl-C in a terminal reaches the whole process group; the parent decides what
stops), and exits within a moment when its parent dies.
"""

from __future__ import annotations

import os
import pickle
import signal
import struct
import sys
import threading
import time

_LEN = struct.Struct("!Q")


def send(f, obj) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    f.write(_LEN.pack(len(data)) + data)
    f.flush()


def recv(f):
    """The next message, or None at end of file."""
    head = f.read(_LEN.size)
    if len(head) < _LEN.size:
        return None
    n = _LEN.unpack(head)[0]
    data = f.read(n)
    if len(data) < n:
        return None
    return pickle.loads(data)


def _watch_parent(ppid: int) -> None:
    """Exits when the parent is gone (killed with SIGKILL, say): no orphan runs on."""
    while True:
        time.sleep(0.2)
        if os.getppid() != ppid:
            os._exit(3)


def main() -> None:
    ppid = os.getppid()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(ppid,), daemon=True).start()
    tasks = sys.stdin.buffer
    out = os.fdopen(os.dup(1), "wb")  # the protocol's own copy of stdout ...
    os.dup2(2, 1)  # ... so that anything printed goes to stderr, not into the protocol
    from ._task import run_row

    try:
        send(out, ("ready", os.getpid()))
        while (msg := recv(tasks)) is not None:
            i, args = msg
            send(out, ("row", i, run_row(*args)))
    except OSError:  # the parent closed the pipes (it stopped the sweep): nothing to say
        os._exit(0)
