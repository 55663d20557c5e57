"""sweep(out=...) and the sweep files (SPEC.md "Sweeps and runs that lose nothing"): rows
saved as they finish, an interrupted sweep's exception carries its rows, resume completes
the file to the bytes of an uninterrupted one, paths checked before any run, files cut
by a crash, Parquet, pandas, provenance; Result.to_frame and the npz provenance.

The real signals (SIGINT, SIGTERM, SIGKILL of a worker) are in test_sweep_signals.py."""

import hashlib
import importlib
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc.sweep import METRICS, SweepTable
from swarmsmc.sweep.cli import add_cli, cmd_sweep

engine = importlib.import_module("swarmsmc.sweep._engine")
task = importlib.import_module("swarmsmc.sweep._task")

KEY = "controller.boundary_layer"
GRID = {KEY: [1.0, 5.0]}
SEEDS = [0, 1, 2]


def short(**overrides):
    return sw.Scenario.builtin("tracking").replace(**{"sim.duration": 10.0, **overrides})


def same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def assert_rows_equal(ra, rb):
    assert len(ra) == len(rb)
    for x, y in zip(ra, rb, strict=True):
        assert list(x) == list(y)
        bad = {k: (x[k], y[k]) for k in x if not same(x[k], y[k])}
        assert not bad, bad


@pytest.fixture(scope="module")
def sc():
    return short()


@pytest.fixture(scope="module")
def reference(sc, tmp_path_factory):
    """An uninterrupted serial sweep and its file."""
    p = tmp_path_factory.mktemp("ref") / "ref.csv"
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=p)
    return t, p.read_bytes()


def stop_after(monkeypatch, k, exc=KeyboardInterrupt):
    """run_row raises `exc` (as Ctrl-C would, from inside the run) on its call k+1."""
    calls = []
    real = task.run_row

    def run_row(*a):
        if len(calls) == k:
            raise exc()
        calls.append(a)
        return real(*a)

    monkeypatch.setattr(engine, "run_row", run_row)


# -- out=, interruption, resume ---------------------------------------------------------
def test_out_file_holds_the_rows_and_reads_back(sc, reference, tmp_path):
    """The file is the table: read_csv gives the same rows and provenance."""
    t, data = reference
    back = SweepTable.read_csv(_write(tmp_path / "r.csv", data))
    assert_rows_equal(t.to_records(), back.to_records())
    assert back.keys == [KEY] and back.provenance == t.provenance
    want = hashlib.sha256(
        json.dumps(sc.to_dict(), sort_keys=True, separators=(",", ":")).encode()
    ).hexdigest()
    assert t.provenance == {
        "swarmsmc_version": sw.__version__,
        "scenario": "tracking",
        "scenario_sha256": want,
        "jitter_popups": 0.0,
    }
    lines = data.decode().splitlines()
    assert len(lines) == 1 + len(t)  # one line per row, no blank line
    assert lines[0].split(",")[-4:] == [
        "swarmsmc_version",
        "scenario",
        "scenario_sha256",
        "jitter_popups",
    ]


def _write(p: Path, data: bytes) -> Path:
    p.write_bytes(data)
    return p


def test_interrupted_sweep_carries_its_rows_and_resume_completes_the_file(
    sc, reference, tmp_path, monkeypatch
):
    """KeyboardInterrupt in the 4th run: SweepInterrupted with the 3 finished rows, all
    of them in the file; resume=True runs the other 3 only and the file then has the
    bytes of the uninterrupted sweep's."""
    out = tmp_path / "s.csv"
    stop_after(monkeypatch, 3)
    with pytest.raises(sw.SweepInterrupted) as ei:
        sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out)
    e = ei.value
    assert isinstance(e, KeyboardInterrupt) and e.signal == "SIGINT"
    assert (e.done, e.missing, e.total, e.out) == (3, 3, 6, out)
    assert_rows_equal(e.table.to_records(), reference[0].to_records()[:3])
    assert_rows_equal(SweepTable.read_csv(out).to_records(), e.table.to_records())
    assert "3 of 6 run(s) finished" in str(e) and "resume=True" in str(e)

    ran = []
    real = task.run_row
    monkeypatch.setattr(engine, "run_row", lambda *a: ran.append(a[1:3]) or real(*a))
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out, resume=True)
    assert ran == [({KEY: 5.0}, s) for s in SEEDS]  # only the missing ones
    assert_rows_equal(t.to_records(), reference[0].to_records())
    assert out.read_bytes() == reference[1]


def test_resume_after_rows_out_of_order_sorts_the_file(sc, reference, tmp_path):
    """Rows are appended in the order runs finish; the completed file is in grid-then-seed
    order, byte for byte the reference."""
    lines = reference[1].decode().splitlines(keepends=True)
    out = _write(tmp_path / "s.csv", "".join([lines[0], lines[5], lines[2]]).encode())
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out, resume=True)
    assert out.read_bytes() == reference[1]
    assert_rows_equal(t.to_records(), reference[0].to_records())


def test_resume_drops_a_line_cut_by_a_crash(sc, reference, tmp_path):
    """A last line cut mid-number (the writer was killed) is run again, not kept."""
    data = reference[1]
    cut = data[: data.index(b"\n", data.index(b"\n", data.index(b"\n") + 1) + 1) + 17]
    out = _write(tmp_path / "s.csv", cut)
    with pytest.warns(RuntimeWarning, match="cut last line"):
        assert len(SweepTable.read_csv(out)) == 2
    sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out, resume=True)
    assert out.read_bytes() == data


def test_resume_with_more_seeds_extends_the_file(sc, reference, tmp_path):
    out = _write(tmp_path / "s.csv", reference[1])
    t = sw.sweep(sc, seeds=[0, 1, 2, 3], grid=GRID, executor="serial", out=out, resume=True)
    assert len(t) == 8 and [r["seed"] for r in t.to_records()] == [0, 1, 2, 3] * 2
    assert_rows_equal([r for r in t.to_records() if r["seed"] < 3], reference[0].to_records())


def test_resume_refuses_another_sweeps_file(sc, reference, tmp_path):
    out = _write(tmp_path / "s.csv", reference[1])
    with pytest.raises(sw.ScenarioError, match="scenario_sha256"):
        sw.sweep(short(**{"sim.duration": 11.0}), seeds=SEEDS, grid=GRID, out=out, resume=True)
    with pytest.raises(sw.ScenarioError, match="not in this sweep"):
        sw.sweep(sc, seeds=[0, 1], grid=GRID, out=out, resume=True)
    with pytest.raises(sw.ScenarioError, match="columns"):
        sw.sweep(sc, seeds=SEEDS, grid={"controller.epsilon": [20.0]}, out=out, resume=True)
    with pytest.raises(sw.ScenarioError, match="jitter_popups"):
        sw.sweep(sc, seeds=SEEDS, grid=GRID, out=out, resume=True, jitter_popups=1.0)
    assert out.read_bytes() == reference[1]  # untouched


def test_existing_rows_are_kept_unless_asked(sc, reference, tmp_path):
    out = _write(tmp_path / "s.csv", reference[1])
    with pytest.raises(sw.ScenarioError, match="already holds 6 row"):
        sw.sweep(sc, seeds=[0], out=out)
    assert out.read_bytes() == reference[1]
    t = sw.sweep(sc, seeds=[0], out=out, overwrite=True, executor="serial")
    assert len(SweepTable.read_csv(out)) == len(t) == 1


def test_resume_and_overwrite_together_are_refused(sc, reference, tmp_path):
    out = _write(tmp_path / "s.csv", reference[1])
    with pytest.raises(ValueError, match="give one of them"):
        sw.sweep(sc, seeds=SEEDS, grid=GRID, out=out, resume=True, overwrite=True)
    with pytest.raises(sw.ScenarioError, match="--resume .* --overwrite"):
        cmd_sweep(_cli(["tracking", "--out", str(out), "--resume", "--overwrite"]))
    assert out.read_bytes() == reference[1]


# -- one writer at a time ----------------------------------------------------------------
HOLD = """
import sys, time
from swarmsmc.sweep._store import SweepFile
f = SweepFile(sys.argv[1], [], {}, [("0",)])
print("locked", flush=True)
time.sleep(120)
"""


def test_a_second_sweep_on_a_file_in_use_is_refused(sc, reference, tmp_path):
    """Issue 23, item 13: two `swarmsmc sweep --out s.csv` at once both exited 0 and
    left 15 rows of two grids under one header (1.0/2.0/5.0 in the column of
    `controller.switching`). Now the file is locked while a sweep writes it: a second
    sweep, here while another process holds it, is refused with exit status 2 before
    it runs anything, and the file is left alone. Killing the holder frees the file
    (the lock is the kernel's, it does not go stale)."""
    import subprocess
    import sys

    out = tmp_path / "s.csv"
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        held = out.read_bytes()
        with pytest.raises(sw.ScenarioError, match="another sweep is writing it now") as ei:
            sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out, overwrite=True)
        assert str(out) in str(ei.value)
        cli_mod = importlib.import_module("swarmsmc.cli")
        args = ["sweep", "tracking", "--seeds", "2", "--out", str(out), "--no-progress"]
        assert cli_mod.main(args) == 2
        assert out.read_bytes() == held
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out, overwrite=True)
    assert out.read_bytes() == reference[1] and len(t) == 6


def test_a_symlink_to_a_file_in_use_is_refused_too(sc, tmp_path):
    """Third hostile review: a sweep writing `s.csv` and a second one given `l.csv`, a
    symlink to it, took two locks (one per name) and wrote the same file, both exiting
    0, leaving it unreadable. The lock now sits beside the file the writes reach."""
    import subprocess
    import sys

    out = tmp_path / "s.csv"
    out.touch()
    link = tmp_path / "l.csv"
    link.symlink_to(out.name)
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        held = out.read_bytes()
        with pytest.raises(sw.ScenarioError, match="another sweep is writing it now"):
            sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=link, overwrite=True)
        assert out.read_bytes() == held
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()


def test_the_lock_is_released_however_the_sweep_ends(sc, tmp_path, monkeypatch):
    """After a completed, a refused and an interrupted sweep, the next one can write."""
    out = tmp_path / "s.csv"
    sw.sweep(sc, seeds=[0], executor="serial", out=out)
    with pytest.raises(sw.ScenarioError, match="already holds 1 row"):
        sw.sweep(sc, seeds=[0], executor="serial", out=out)
    stop_after(monkeypatch, 0)
    with pytest.raises(sw.SweepInterrupted):
        sw.sweep(sc, seeds=[0, 1], executor="serial", out=out, overwrite=True)
    monkeypatch.setattr(engine, "run_row", task.run_row)
    assert len(sw.sweep(sc, seeds=[0, 1], executor="serial", out=out, resume=True)) == 2


# -- output paths, before anything runs -------------------------------------------------
def _cli(args):
    import argparse

    p = argparse.ArgumentParser(prog="swarmsmc")
    add_cli(p.add_subparsers(dest="cmd"))
    return p.parse_args(["sweep", *args])


def bad_outs(tmp_path):
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_text("x")
    outs = [(tmp_path / "adir", "is a directory"), (tmp_path / "afile" / "s.csv", "is a file")]
    if Path("/dev/full").exists():
        outs.append((Path("/dev/full"), "not a regular file"))  # a device: refused, not written
    return outs


def test_bad_out_paths_fail_before_any_run(tmp_path, monkeypatch):
    """A directory, a path under a file, /dev/full: a ScenarioError (exit status 2)
    naming the path, and not one run started (run_row would raise)."""

    def no_run(*a):
        raise AssertionError("a run started")

    monkeypatch.setattr(engine, "run_row", no_run)
    for out, why in bad_outs(tmp_path):
        with pytest.raises(sw.ScenarioError, match=why) as ei:
            sw.sweep("tracking", seeds=1000, out=out)
        assert str(out) in str(ei.value)
        with pytest.raises(sw.ScenarioError, match=why):
            cmd_sweep(_cli(["tracking", "--seeds", "1000", "--out", str(out)]))
    assert (
        importlib.import_module("swarmsmc.cli").main(
            ["sweep", "tracking", "--out", str(tmp_path / "adir")]
        )
        == 2
    )


def test_a_fifo_as_out_is_refused_without_hanging(tmp_path):
    """Issue 23, item 17: `--out FIFO` blocked for ever opening it (no reader). It is
    refused as bad input (exit 2) at once; run in a child so a hang fails the test."""
    import subprocess
    import sys

    fifo = tmp_path / "f.csv"
    os.mkfifo(fifo)
    code = "import sys; from swarmsmc.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.run(
        [sys.executable, "-c", code, "sweep", "tracking", "--seeds", "1", "--out", str(fifo)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2, proc.stderr
    assert "not a regular file" in proc.stderr and "Traceback" not in proc.stderr


def test_parquet_suffix_in_any_case_writes_parquet(sc, reference, tmp_path):
    """Issue 23, item 17: out="x.PARQUET" wrote a CSV under that name."""
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "x.PARQUET"
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out)
    assert out.read_bytes()[:4] == b"PAR1"  # the Parquet magic, not a CSV header
    assert pq.read_table(out).num_rows == 6
    assert_rows_equal(SweepTable.read(out).to_records(), t.to_records())
    assert_rows_equal(t.to_records(), reference[0].to_records())


def test_parquet_after_a_full_disk_says_where_the_rows_are(sc, reference, tmp_path, monkeypatch):
    """Issue 23, item 17: the disk fills after 2 rows, and writing the Parquet file at
    the end fails too. Before, the message (and `.out`) said the rows were in
    s.parquet, which did not exist; now they name the journal, which holds the 2 rows,
    and resume completes the Parquet file from it."""
    pytest.importorskip("pyarrow")
    import errno

    store = importlib.import_module("swarmsmc.sweep._store")
    codec = importlib.import_module("swarmsmc.sweep._codec")
    out = tmp_path / "s.parquet"
    journal = tmp_path / "s.parquet.partial.csv"
    real_write, calls = os.write, []

    def full_after_3(fd, data):  # the header and 2 rows, then a full disk
        calls.append(1)
        if len(calls) > 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(fd, data)

    def parquet_fails(path, cells):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(store.os, "write", full_after_3)
    monkeypatch.setattr(codec, "_write_parquet", parquet_fails)
    with pytest.raises(sw.SweepAborted) as ei:
        sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out)
    e = ei.value
    assert e.done == 2 and e.out == journal and e.out.exists() and not out.exists()
    assert f"so they are in {journal}" in str(e)
    assert_rows_equal(SweepTable.read_csv(journal).to_records(), e.table.to_records())
    assert_rows_equal(e.table.to_records(), reference[0].to_records()[:2])
    monkeypatch.undo()
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out, resume=True)
    assert_rows_equal(SweepTable.read(out).to_records(), reference[0].to_records())
    assert len(t) == 6 and not journal.exists()


def test_parquet_columns_have_the_documented_types(sc, tmp_path):
    """Issue 23, item 17: with a failed run, pandas read `collisions` as float64 and
    `reached_goal` as object, where docs/sweeps.md says int and bool. They are now
    pandas' nullable Int64 and boolean (<NA> for the failed run), the same values as
    the CSV; without a failed run, plain int64 and bool."""
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    t = sw.sweep(sc, seeds=[0], grid=[{KEY: 1.0}, {KEY: -1.0}], executor="serial")
    assert t.failed
    df = pd.read_parquet(t.to_parquet(tmp_path / "m.parquet"))
    assert str(df["collisions"].dtype) == "Int64" and str(df["reached_goal"].dtype) == "boolean"
    assert str(df["seed"].dtype) == "int64"
    ref = pd.read_csv(t.to_csv(tmp_path / "m.csv"))
    assert df["collisions"].tolist() == [int(ref["collisions"][0]), pd.NA]
    assert df["reached_goal"].tolist() == [bool(ref["reached_goal"][0]), pd.NA]
    ok = pd.read_parquet(
        sw.sweep(sc, seeds=[0, 1], executor="serial").to_parquet(tmp_path / "o.parquet")
    )
    assert str(ok["collisions"].dtype) == "int64" and str(ok["reached_goal"].dtype) == "bool"


def test_parquet_needs_pyarrow_said_before_running(tmp_path, monkeypatch):
    codec = importlib.import_module("swarmsmc.sweep._codec")
    monkeypatch.setattr(codec, "pyarrow_or_none", lambda: None)
    with pytest.raises(sw.ScenarioError, match="pyarrow"):
        sw.sweep("tracking", seeds=2, out=tmp_path / "s.parquet")


def test_read_csv_of_empty_and_foreign_files(tmp_path):
    """Issue 19: read_csv on an empty file raised StopIteration."""
    with pytest.raises(ValueError, match="empty file"):
        SweepTable.read_csv(_write(tmp_path / "e.csv", b""))
    with pytest.raises(ValueError, match="no 'seed' column"):
        SweepTable.read_csv(_write(tmp_path / "f.csv", b"a,b\n1,2\n"))
    with pytest.raises(ValueError, match="line 2"):
        SweepTable.read_csv(_write(tmp_path / "g.csv", b"seed,error\n1,,x\n"))
    assert len(SweepTable.read_csv(_write(tmp_path / "h.csv", b"seed,error\n"))) == 0
    with pytest.raises(ValueError, match="not a regular file"):
        SweepTable.read_csv(tmp_path)
    if Path("/dev/zero").exists():
        with pytest.raises(ValueError, match="not a regular file"):
            SweepTable.read_csv("/dev/zero")  # would read for ever


def test_seeds_and_runs_are_bounded(tmp_path):
    """Issue 19: --seeds 10**12 ran out of memory instead of saying no."""
    with pytest.raises(sw.ScenarioError, match="at most"):
        cmd_sweep(_cli(["tracking", "--seeds", "1000000000000", "--out", str(tmp_path / "x")]))
    big = ",".join(str(i) for i in range(4000))
    with pytest.raises(sw.ScenarioError, match="at most"):
        cmd_sweep(_cli(["tracking", "--seeds", "3000", "--set", f"{KEY}={big}"]))
    with pytest.raises(sw.ScenarioError, match="twice"):
        cmd_sweep(_cli(["tracking", "--seeds", "1,1"]))
    # Third review: a seed sim.seed refuses ran every other run first, then exited 1.
    with pytest.raises(sw.ScenarioError, match=r"each in \[0, 2\*\*53\]"):
        cmd_sweep(_cli(["tracking", "--seeds", f"{2**64},5", "--out", str(tmp_path / "y.csv")]))
    assert not (tmp_path / "y.csv").exists()
    with pytest.raises(ValueError, match="twice"):
        sw.sweep("tracking", seeds=[1, 1])


# -- Parquet and pandas ------------------------------------------------------------------
def test_parquet_out_equals_the_csv(sc, reference, tmp_path, monkeypatch):
    """--out x.parquet: interrupted, it is still a Parquet file with the finished rows;
    resumed, pandas (through pyarrow) reads the same frame as pandas.read_csv of the
    reference CSV."""
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    out = tmp_path / "s.parquet"
    stop_after(monkeypatch, 2)
    with pytest.raises(sw.SweepInterrupted):
        sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out)
    assert len(pd.read_parquet(out)) == 2 and not (tmp_path / "s.parquet.partial.csv").exists()
    monkeypatch.setattr(engine, "run_row", task.run_row)
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial", out=out, resume=True)
    assert_rows_equal(t.to_records(), reference[0].to_records())
    assert_rows_equal(SweepTable.read(out).to_records(), reference[0].to_records())
    ref = pd.read_csv(_write(tmp_path / "r.csv", reference[1]))
    got = pd.read_parquet(out)
    assert list(got.columns) == list(ref.columns)
    pd.testing.assert_frame_equal(got, ref, check_dtype=False)


def test_parquet_mixed_and_error_columns_round_trip(sc, tmp_path):
    """A grid of an int, a float and a string, and failed runs (NaN collisions)."""
    pytest.importorskip("pyarrow")
    grid = [{KEY: 1}, {KEY: 2.5}, {KEY: -1.0}, {"controller.switching": "tanh"}]
    t = sw.sweep(sc, seeds=[0], grid=grid, executor="serial")
    back = SweepTable.read(t.to_parquet(tmp_path / "m.parquet"))
    assert back.provenance == t.provenance
    assert_rows_equal(
        back.to_records(), SweepTable.read_csv(t.to_csv(tmp_path / "m.csv")).to_records()
    )
    assert back.failed and back.failed[0]["error"].startswith("ScenarioError")


def test_to_pandas_matches_pandas_reading_the_file(reference, tmp_path):
    pd = pytest.importorskip("pandas")
    t, data = reference
    df = t.to_pandas()
    assert list(df.columns) == t.columns and len(df) == len(t)
    assert df.attrs["provenance"] == t.provenance
    ref = pd.read_csv(_write(tmp_path / "r.csv", data))
    for c in [KEY, "seed", *METRICS, "t_end"]:
        np.testing.assert_array_equal(df[c].to_numpy(float), ref[c].to_numpy(float))
    # pandas does the group-by that summary() does
    g = df.groupby(KEY)["tracking_rms"]
    for s in t.summary():
        assert g.mean()[s[KEY]] == pytest.approx(s["tracking_rms_mean"], rel=1e-12)
        assert g.std()[s[KEY]] == pytest.approx(s["tracking_rms_std"], rel=1e-9)


# -- Result: to_frame, provenance -------------------------------------------------------
@pytest.fixture(scope="module")
def res():
    return sw.simulate(short(**{"sim.seed": 3}))


def test_result_to_frame_is_the_arrays_in_long_format(res):
    pytest.importorskip("pandas")
    df = res.to_frame()
    t_n, n = res.speeds.shape
    assert list(df.columns) == [
        "t",
        "agent",
        "x",
        "y",
        "V",
        "psi",
        "u1",
        "u2",
        "s1",
        "s2",
        "active",
    ]
    assert len(df) == t_n * n
    rng = np.random.default_rng(0)
    for k, i in zip(rng.integers(0, t_n, 20), rng.integers(0, n, 20), strict=True):
        row = df[(df.t == res.t[k]) & (df.agent == i)]
        assert len(row) == 1
        r = row.iloc[0]
        assert (r.x, r.y) == tuple(res.positions[k, i])
        assert (r.V, r.psi) == (res.speeds[k, i], res.headings[k, i])
        assert (r.u1, r.u2) == tuple(res.controls[k, i])
        assert (r.s1, r.s2) == tuple(res.sliding[k, i])
    assert df.attrs["provenance"]["seed"] == 3


def test_npz_carries_provenance_and_old_files_still_load(res, tmp_path):
    p = res.save(tmp_path / "r.npz")
    back = sw.Result.load(p)
    prov = back.provenance
    assert prov["swarmsmc_version"] == sw.__version__ and prov["seed"] == 3
    want = hashlib.sha256(
        json.dumps(res.scenario, sort_keys=True, separators=(",", ":")).encode()
    ).hexdigest()
    assert prov["scenario_sha256"] == want and prov["scenario"] == "tracking"
    # a file as written before provenance existed: no "provenance" in its JSON
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    doc = json.loads(str(arrays["json"]))
    doc.pop("provenance")
    arrays["json"] = np.array(json.dumps(doc))
    np.savez_compressed(tmp_path / "old.npz", **arrays)
    old = sw.Result.load(tmp_path / "old.npz")
    np.testing.assert_array_equal(old.positions, res.positions)
    assert "provenance" not in old.meta


def test_result_to_parquet_metadata(res, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    p = res.to_parquet(tmp_path / "r.parquet")
    tbl = pq.read_table(p)
    meta = tbl.schema.metadata
    assert json.loads(meta[b"swarmsmc.provenance"]) == res.provenance
    assert json.loads(meta[b"swarmsmc.scenario"]) == res.scenario
    assert tbl.num_rows == res.positions.shape[0] * res.positions.shape[1]
    np.testing.assert_array_equal(tbl.column("x").to_numpy(), res.positions[..., 0].ravel())


def test_run_rows_are_one_line(sc):
    """An error message with a newline stays on one line of the file."""
    assert task.error_text(ValueError("a\nb")) == "ValueError: a b"


def test_no_sweep_module_imports_the_cli():
    """cli imports the engine, never the reverse (no import circle)."""
    root = Path(sw.__file__).parent
    for f in (root / "sweep").glob("*.py"):
        if f.name != "cli.py":
            text = f.read_text(encoding="utf-8")
            assert "from .cli" not in text and "from ..cli" not in text, f
    assert "from .sweep" not in (root / "_values.py").read_text(encoding="utf-8")
    assert os.path.exists(root / "_values.py")
