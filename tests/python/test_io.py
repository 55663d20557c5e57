"""swarmsmc._io: every output file is written whole or not at all (issue 23, item 12).

The oracle is the bytes of the file that was there before, and the folder's listing:
on a full disk (a writer that raises ENOSPC half-way) or over a file size limit (a real
RLIMIT_FSIZE, so the kernel refuses the write), the old file is byte for byte what it
was and no temporary file is left. Before the fix, `Result.save` under a 20 kB limit
left a 20 000-byte truncated .npz in place of a 115 kB one."""

from __future__ import annotations

import contextlib
import errno
import os
import resource
import stat

import matplotlib.pyplot as plt
import pytest
import swarmsmc as sw
from swarmsmc import _io, plot


@contextlib.contextmanager
def file_size_limit(nbytes: int):
    """RLIMIT_FSIZE (soft) of `nbytes` in this process: a write past it fails with
    EFBIG (Python ignores SIGXFSZ). The old limit comes back afterwards."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))


def listing(d):
    return sorted(p.name for p in d.iterdir())


@pytest.fixture(scope="module")
def res():
    return sw.simulate(sw.Scenario.builtin("tracking").replace(**{"sim.duration": 20.0}))


def test_a_writer_that_fails_half_way_leaves_the_old_file(tmp_path):
    """ENOSPC after half the bytes: a WriteError naming the file, the old bytes intact,
    no temporary file; the same write without the failure replaces the file."""
    p = tmp_path / "out.bin"
    p.write_bytes(b"old good file")
    with pytest.raises(sw.WriteError) as ei, _io.replacing(p) as tmp:
        with open(tmp, "wb") as f:
            f.write(b"new, cut")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert ei.value.errno == errno.ENOSPC
    assert str(ei.value) == (f"cannot write {p}: No space left on device; {p} is unchanged"), (
        "one line that names the file"
    )
    assert p.read_bytes() == b"old good file"
    assert listing(tmp_path) == ["out.bin"]
    _io.write_bytes(p, b"new")
    assert p.read_bytes() == b"new" and listing(tmp_path) == ["out.bin"]


def test_other_exceptions_pass_through_and_leave_nothing(tmp_path):
    p = tmp_path / "a.txt"
    with pytest.raises(KeyError), _io.replacing(p):
        raise KeyError("x")
    assert listing(tmp_path) == []


def test_a_new_file_keeps_the_umask_and_a_replaced_one_its_mode(tmp_path):
    old = os.umask(0o027)
    try:
        _io.write_bytes(tmp_path / "new", b"x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "new").stat().st_mode) == 0o640
    p = tmp_path / "ro"
    p.write_bytes(b"x")
    p.chmod(0o604)
    _io.write_bytes(p, b"y")
    assert stat.S_IMODE(p.stat().st_mode) == 0o604


def test_a_symlink_is_written_through(tmp_path):
    target = tmp_path / "real.txt"
    target.write_bytes(b"old")
    (tmp_path / "link.txt").symlink_to(target)
    _io.write_bytes(tmp_path / "link.txt", b"new")
    assert (tmp_path / "link.txt").is_symlink() and target.read_bytes() == b"new"


def test_a_fifo_or_a_folder_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for p in (fifo, tmp_path):
        with pytest.raises(sw.WriteError, match="not a regular file|a directory"):
            _io.write_bytes(p, b"x")
    assert listing(tmp_path) == ["fifo"]


def test_a_lone_surrogate_is_refused_before_writing(tmp_path):
    p = tmp_path / "t.html"
    p.write_text("old")
    with pytest.raises(ValueError, match="cannot be written as UTF-8"):
        _io.write_text(p, "name \ud800 here")
    assert p.read_text() == "old"


# -- every writer of the package, over a real file size limit -------------------------
def _writers(res, tmp_path):
    table = sw.sweep("tracking", seeds=2, grid={"sim.duration": [5.0]}, executor="serial")
    return {
        "Result.save": (tmp_path / "run.npz", lambda p: res.save(p)),
        "Result.to_html": (tmp_path / "run.html", lambda p: res.to_html(p)),
        "plot.save": (tmp_path / "run.png", lambda p: plot.save(plot.trajectories(res), p)),
        "plot.animate": (tmp_path / "run.gif", lambda p: plot.animate(res, p, max_frames=5)),
        "SweepTable.to_csv": (tmp_path / "s.csv", lambda p: table.to_csv(p)),
        "SweepTable.to_parquet": (tmp_path / "s.parquet", lambda p: table.to_parquet(p)),
        "sweep_report": (tmp_path / "s.html", lambda p: sw.viewer.sweep_report(table, p)),
        "Result.to_parquet": (tmp_path / "run.parquet", lambda p: res.to_parquet(p)),
    }


@pytest.mark.parametrize(
    "name",
    [
        "Result.save",
        "Result.to_html",
        "plot.save",
        "plot.animate",
        "SweepTable.to_csv",
        "SweepTable.to_parquet",
        "sweep_report",
        "Result.to_parquet",
    ],
)
def test_over_a_file_size_limit_the_old_file_is_intact(res, tmp_path, name):
    """Each writer once without a limit (the good file), then again under a limit of
    half its size: a WriteError, the good file unchanged, nothing else in the folder."""
    pytest.importorskip("pyarrow")
    import swarmsmc.viewer  # noqa: F401

    path, write = _writers(res, tmp_path)[name]
    write(path)
    good = path.read_bytes()
    assert len(good) > 200
    before = listing(tmp_path)
    with pytest.raises(sw.WriteError, match="is unchanged") as ei:
        with file_size_limit(len(good) // 2):
            write(path)
    plt.close("all")
    assert str(path) in str(ei.value)
    assert path.read_bytes() == good
    assert listing(tmp_path) == before
