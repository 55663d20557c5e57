"""Output files written whole or not at all.

Every file swarmsmc writes (``Result.save``, ``to_html``, the PNGs, GIFs and reports,
``SweepTable.to_csv``, the sweep file's final form) goes through :func:`replacing`: the
writer fills a temporary file in the same folder, which is flushed to disk and then
renamed over the target (``os.replace``, atomic on POSIX). On a full disk, a file size
limit or any other failure the temporary file is removed, the file that was there before
is left as it was, and the error is a :class:`WriteError` naming the file.
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import stat
from collections.abc import Iterator
from pathlib import Path

from .errors import WriteError


def write_error(path: Path | str, e: OSError, existed: bool | None = None) -> WriteError:
    """A :class:`WriteError` for `path` from the OSError `e`."""
    why = e.strerror or str(e) or type(e).__name__
    after = ""
    if existed is not None:
        after = f"; {path} is unchanged" if existed else f"; {path} was not written"
    return WriteError(e.errno, f"cannot write {path}: {why}{after}")


def check_target(path: Path | str) -> Path:
    """`path` as the file to replace (a symlink is followed to its target). Raises a
    :class:`WriteError` if it exists and is not a regular file: a directory, a FIFO
    (writing to one waits for a reader for ever) or a device."""
    p = Path(path)
    real = Path(os.path.realpath(p))
    try:
        st = os.stat(real)
    except FileNotFoundError:
        return real
    except OSError as e:
        raise write_error(p, e) from None
    if not stat.S_ISREG(st.st_mode):
        what = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
        raise WriteError(
            errno.EISDIR if stat.S_ISDIR(st.st_mode) else errno.EINVAL,
            f"cannot write {p}: it is {what} (a FIFO, a device or a folder); "
            "give the name of a regular file",
        )
    return real


def _fsync_dir(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def replacing(path: Path | str) -> Iterator[Path]:
    """Yields a new empty temporary file in `path`'s folder, with the same suffix (so
    that writers which go by the suffix, such as ``savefig``, pick the same format), for
    the caller to write. When the block ends normally the file is flushed to disk and
    renamed over `path`; when it raises, the temporary file is removed and `path` is
    untouched. An OSError (on entry, in the block, or at the rename) comes out as a
    :class:`WriteError` naming `path`; other exceptions pass through."""
    p = Path(path)
    real = check_target(p)
    existed = real.exists()
    try:
        real.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise write_error(p, e, existed) from None
    tmp = real.with_name(f".{real.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp{real.suffix}")
    try:
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))  # umask applies
    except OSError as e:
        raise write_error(p, e, existed) from None
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        if existed:  # the new file keeps the old one's permissions
            with contextlib.suppress(OSError):
                os.chmod(tmp, stat.S_IMODE(os.stat(real).st_mode))
        os.replace(tmp, real)
    except OSError as e:
        raise write_error(p, e, existed) from None
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
    _fsync_dir(real.parent)


def write_bytes(path: Path | str, data: bytes) -> Path:
    """Writes `data` to `path` through :func:`replacing`; returns `path`."""
    with replacing(path) as tmp, open(tmp, "wb") as f:
        f.write(data)
    return Path(path)


def write_text(path: Path | str, text: str) -> Path:
    """Writes `text` as UTF-8 through :func:`replacing`. A string that cannot be
    encoded (a lone surrogate) is a ValueError before anything is written."""
    try:
        data = text.encode("utf-8")
    except UnicodeEncodeError as e:
        bad = text[max(0, e.start - 20) : e.end + 20]
        raise ValueError(
            f"{path}: the text cannot be written as UTF-8 ({e.reason} near {bad!r})"
        ) from None
    return write_bytes(path, data)
