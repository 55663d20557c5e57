"""Sweeps under real signals, in subprocesses (issue 16, and the sweep faults of issue 19):
Ctrl-C (SIGINT) and SIGTERM keep every finished row and say how many are missing, a
second Ctrl-C does not hang, nothing is left running, a SIGKILLed worker costs its own
run only, a full disk leaves whole lines, the default executor works from a script with
no main guard, from stdin and under ``python -m``; ``swarmsmc run`` interrupted writes the
partial result. Every wait is bounded."""

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
import swarmsmc as sw
from swarmsmc.sweep import SweepTable

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="signals and /proc: Linux")

KEY = "controller.boundary_layer"
# runs of about 0.1-0.3 s each: long enough to stop a sweep in the middle
SLOW = {"sim.duration": 100.0, "sim.dt": 0.002}
SCRIPT = """
import json, sys
import swarmsmc as sw

print("top level ran", flush=True)  # no __main__ guard on purpose
executor, out, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
executor = None if executor == "default" else executor
sc = sw.Scenario.builtin("tracking").replace(**SLOW)
try:
    t = sw.sweep(sc, seeds=n, grid={KEY: [2.0]}, executor=executor, workers=2, out=out,
                 resume="--resume" in sys.argv)
    print(json.dumps({"rows": len(t), "errors": [r["error"] for r in t.failed]}), flush=True)
except sw.SweepInterrupted as e:
    print(json.dumps({"signal": e.signal, "done": e.done, "missing": e.missing}), flush=True)
    sys.exit(143 if e.signal == "SIGTERM" else 130)
""".replace("SLOW", repr(SLOW)).replace("KEY", repr(KEY))


def tagged_env(tag):
    return {**os.environ, "SWARMSMC_TEST_TAG": tag}


def tagged_pids(tag):
    """Processes (the sweep, its workers, anything they started) carrying `tag`."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                env = (d / "environ").read_bytes()
            except OSError:
                continue
            if f"SWARMSMC_TEST_TAG={tag}".encode() in env.split(b"\0"):
                out.append(int(d.name))
    return out


def assert_none_left(tag, within=5.0):
    end = time.monotonic() + within
    while (left := tagged_pids(tag)) and time.monotonic() < end:
        time.sleep(0.05)
    assert not left, f"still running: {left}"


def rows_in(path):
    try:
        return max(0, path.read_bytes().count(b"\n") - 1)
    except OSError:
        return 0


def wait_rows(path, k, proc, timeout=60.0):
    end = time.monotonic() + timeout
    while rows_in(path) < k:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < end, "no rows came"
        time.sleep(0.02)


def script(tmp_path):
    p = tmp_path / "unguarded.py"
    p.write_text(SCRIPT, encoding="utf-8")
    return p


def start(argv, tag, **kw):
    return subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=tagged_env(tag),
        **kw,
    )


def finish(proc, timeout=60.0):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"hung; stderr: {err[-2000:]}")
    return proc.returncode, out, err


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted sweep's file for 8 seeds (serial, in this process)."""
    p = tmp_path_factory.mktemp("ref") / "ref.csv"
    sc = sw.Scenario.builtin("tracking").replace(**SLOW)
    sw.sweep(sc, seeds=8, grid={KEY: [2.0]}, executor="serial", out=p)
    return p.read_bytes()


def worker_pids(parent):
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text().rsplit(")", 1)[1].split()
                cmd = (d / "cmdline").read_bytes()
            except OSError:
                continue
            if int(stat[1]) == parent and b"swarmsmc.sweep._worker" in cmd:
                pids.append(int(d.name))
    return pids


def busy(pid):
    """The process is running (state R), i.e. inside a run, not waiting for a task."""
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] == "R"
    except OSError:
        return False


# -- Ctrl-C, resume ---------------------------------------------------------------------
@pytest.mark.parametrize("executor", ["process", "serial"])
def test_sigint_keeps_the_rows_and_resume_gives_the_uninterrupted_file(
    tmp_path, reference, executor
):
    """SIGINT mid-sweep: exit 130, the exception counts what is in the file and what is
    missing, no process is left; --resume completes it to the reference's bytes."""
    out, tag = tmp_path / "s.csv", uuid.uuid4().hex
    p = start([sys.executable, str(script(tmp_path)), executor, str(out), "8"], tag)
    wait_rows(out, 2, p)
    p.send_signal(signal.SIGINT)
    rc, so, err = finish(p)
    assert rc == 130, err
    info = json.loads(so.splitlines()[-1])
    kept = SweepTable.read_csv(out)
    assert info["signal"] == "SIGINT" and info["done"] == len(kept) >= 2
    assert info["done"] + info["missing"] == 8 and info["missing"] > 0
    assert "Traceback" not in err
    assert_none_left(tag)
    p = start([sys.executable, str(script(tmp_path)), executor, str(out), "8", "--resume"], tag)
    rc, so, err = finish(p)
    assert rc == 0, err
    assert out.read_bytes() == reference
    assert_none_left(tag)


def cli(out, *extra):
    sets = [f"--set={k}={v}" for k, v in SLOW.items()]
    return [sys.executable, "-m", "swarmsmc", "sweep", "tracking", "--seeds", "8", *sets,
            "--out", str(out), "--no-progress", *extra]  # fmt: skip


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_second_ctrl_c_does_not_hang(tmp_path, workers):
    """Issue 19: a second Ctrl-C 0.2-1 s after the first hung `swarmsmc sweep`."""
    for delay in (0.0, 0.2, 0.5):
        out, tag = tmp_path / f"s{delay}.csv", uuid.uuid4().hex
        p = start(cli(out, "--workers", workers), tag)
        wait_rows(out, 1, p)
        p.send_signal(signal.SIGINT)
        time.sleep(delay)
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
        rc, _, err = finish(p, timeout=20)
        assert rc == 130, err
        assert "interrupted by SIGINT" in err and "--resume" in err, err
        assert "Traceback" not in err, err
        kept = SweepTable.read_csv(out)  # whole lines only (a cut line would warn: error)
        assert f"{len(kept)} of 8 run(s) finished, in {out}; {8 - len(kept)} missing" in err
        assert_none_left(tag)


LATE_CTRL_C = """
import os, signal, sys
from swarmsmc import cli
from swarmsmc.sweep import _engine

shielded = _engine._once_shielded

def then_ctrl_c(fn):  # the clean-up ran shielded; a Ctrl-C lands as the shield lifts
    out = shielded(fn)
    os.kill(os.getpid(), signal.SIGINT)
    return out

_engine._once_shielded = then_ctrl_c
sys.exit(cli.main(sys.argv[1:]))
"""


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_ctrl_c_after_the_clean_up_still_reports_what_was_kept(tmp_path, workers):
    """Regression (CI, stop 32): a second Ctrl-C landing after the engine's clean-up
    lifted its shield, but before the command printed what was kept, cut the report
    down to "swarmsmc: interrupted". The script sends itself that Ctrl-C at that instant;
    the command ignores every Ctrl-C after the first."""
    out, tag = tmp_path / "late.csv", uuid.uuid4().hex
    hook = tmp_path / "late.py"
    hook.write_text(LATE_CTRL_C, encoding="utf-8")
    p = start([sys.executable, str(hook), *cli(out, "--workers", workers)[3:]], tag)
    wait_rows(out, 1, p)
    p.send_signal(signal.SIGINT)
    rc, _, err = finish(p, timeout=20)
    assert rc == 130, err
    assert "interrupted by SIGINT" in err and "Traceback" not in err, err
    kept = SweepTable.read_csv(out)
    assert f"{len(kept)} of 8 run(s) finished, in {out}; {8 - len(kept)} missing" in err
    assert_none_left(tag)


# -- SIGTERM, SIGKILL ------------------------------------------------------------------
@pytest.mark.parametrize("executor", ["process", "serial"])
def test_sigterm_stops_keeps_rows_and_leaves_nothing_running(tmp_path, executor):
    """Issue 19: SIGTERM left the forkserver, the workers and the resource tracker."""
    out, tag = tmp_path / "s.csv", uuid.uuid4().hex
    p = start([sys.executable, str(script(tmp_path)), executor, str(out), "8"], tag)
    wait_rows(out, 1, p)
    p.send_signal(signal.SIGTERM)
    rc, so, err = finish(p)
    assert rc == 143, err
    info = json.loads(so.splitlines()[-1])
    assert info["signal"] == "SIGTERM" and info["done"] == len(SweepTable.read_csv(out))
    assert_none_left(tag)


def test_cli_sigterm_exit_status_and_message(tmp_path):
    out, tag = tmp_path / "s.csv", uuid.uuid4().hex
    p = start(cli(out, "--workers", "2"), tag)
    wait_rows(out, 1, p)
    p.send_signal(signal.SIGTERM)
    rc, _, err = finish(p)
    assert rc == 143 and "interrupted by SIGTERM" in err, err
    assert_none_left(tag)


def test_a_killed_worker_costs_its_own_run_only(tmp_path, reference):
    """SIGKILL of a worker mid-sweep: its run is an error row naming the signal, the
    other 7 rows are the reference's, the sweep completes (issue 19: it threw away every
    row and blamed a missing __main__ guard)."""
    out, tag = tmp_path / "s.csv", uuid.uuid4().hex
    p = start([sys.executable, str(script(tmp_path)), "process", str(out), "8"], tag)
    end = time.monotonic() + 60
    while not (pids := [w for w in worker_pids(p.pid) if busy(w)]) or rows_in(out) < 1:
        assert p.poll() is None and time.monotonic() < end, p.communicate()
        time.sleep(0.01)
    os.kill(pids[0], signal.SIGKILL)
    rc, so, err = finish(p)
    assert rc == 0, err
    info = json.loads(so.splitlines()[-1])
    assert info["rows"] == 8 and len(info["errors"]) == 1
    assert info["errors"][0].startswith("WorkerDied:") and "SIGKILL" in info["errors"][0]
    assert "__main__" not in info["errors"][0]
    got = out.read_bytes().decode().splitlines()
    want = reference.decode().splitlines()
    assert len(got) == len(want) == 9
    differ = [k for k in range(9) if got[k] != want[k]]
    assert len(differ) == 1 and "WorkerDied" in got[differ[0]]
    assert_none_left(tag)


def test_sigkill_of_the_sweep_leaves_no_worker(tmp_path):
    """Nothing can clean up after SIGKILL of the sweep itself: its workers notice their
    parent is gone and exit."""
    out, tag = tmp_path / "s.csv", uuid.uuid4().hex
    p = start([sys.executable, str(script(tmp_path)), "process", str(out), "8"], tag)
    end = time.monotonic() + 60
    while not worker_pids(p.pid):
        assert p.poll() is None and time.monotonic() < end
        time.sleep(0.02)
    p.kill()
    finish(p)
    assert_none_left(tag)
    SweepTable.read_csv(out)  # whatever was written is whole lines


# -- full disk ---------------------------------------------------------------------------
def test_a_full_disk_leaves_whole_lines(tmp_path):
    """Issue 19: a full disk left a CSV cut mid-number. With the file size limited to
    2.5 rows (EFBIG in the middle of a number), the sweep stops with exit 1, says so and
    keeps 2 whole rows; --resume later gives the uninterrupted sweep's bytes."""
    ref, tag = tmp_path / "ref.csv", uuid.uuid4().hex
    rc, _, err = finish(start(cli(ref, "--workers", "1"), tag))
    assert rc == 0, err
    lines = ref.read_bytes().splitlines(keepends=True)
    limit = len(lines[0]) + len(lines[1]) + len(lines[2]) + len(lines[3]) // 2
    out = tmp_path / "s.csv"

    # the limit is set by a launcher that then execs the sweep (no preexec_fn: this
    # process may have threads)
    launch = (
        "import os, resource, sys; resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[1]),"
        " int(sys.argv[1]))); os.execv(sys.argv[2], sys.argv[2:])"
    )
    p = start([sys.executable, "-c", launch, str(limit), *cli(out, "--workers", "1")], tag)
    rc, _, err = finish(p)
    assert rc == 1, err
    assert "File too large" in err and "2 of 8 run(s) finished" in err, err
    assert out.read_bytes() == b"".join(lines[:3])
    assert len(SweepTable.read_csv(out)) == 2
    rc, _, err = finish(start(cli(out, "--workers", "1", "--resume"), tag))
    assert rc == 0, err
    assert out.read_bytes() == ref.read_bytes()


# -- the default executor anywhere ------------------------------------------------------
FORCE_POOL = """
from swarmsmc.sweep import _engine as _e
_e.POOL_START_S = 0.0  # make the default executor take its pool, whatever the timing
class _Counting(_e.Pool):
    def start(self, n):
        print("pool started", flush=True)
        super().start(n)
_e.Pool = _Counting
"""


@pytest.mark.parametrize("how", ["file", "stdin", "-m"])
def test_default_pool_without_main_guard(tmp_path, reference, how):
    """executor=None taking its pool from a script with no `if __name__ == "__main__":`,
    from standard input and under `python -m`: the top level runs once, every row is the
    reference's (issue 16: BrokenProcessPool and the script run twice)."""
    code = FORCE_POOL + SCRIPT
    out, tag = tmp_path / "s.csv", uuid.uuid4().hex
    args = ["default", str(out), "8"]
    if how == "file":
        (tmp_path / "plain.py").write_text(code, encoding="utf-8")
        p = start([sys.executable, str(tmp_path / "plain.py"), *args], tag)
    elif how == "-m":
        (tmp_path / "plainmod.py").write_text(code, encoding="utf-8")
        p = start([sys.executable, "-m", "plainmod", *args], tag, cwd=tmp_path)
    else:
        (tmp_path / "stdin.py").write_text(code, encoding="utf-8")
        with (tmp_path / "stdin.py").open() as f:
            p = start([sys.executable, "-", *args], tag, stdin=f)
    rc, so, err = finish(p)
    assert rc == 0, err
    assert so.count("top level ran") == 1 and so.count("pool started") == 1, so
    assert json.loads(so.splitlines()[-1]) == {"rows": 8, "errors": []}
    assert out.read_bytes() == reference
    assert "Traceback" not in err, err


# -- swarmsmc run -----------------------------------------------------------------------
def test_run_interrupted_writes_the_partial_result(tmp_path):
    """Ctrl-C during `swarmsmc run`: exit 130, says so, and DIR/trajectory.npz holds the
    run up to the interruption."""
    tag = uuid.uuid4().hex
    argv = [sys.executable, "-m", "swarmsmc", "run", "aggregation", "--out", str(tmp_path),
            "--no-plot", "--no-progress", "--set", "sim.duration=100000"]  # fmt: skip
    p = start(argv, tag)
    end = time.monotonic() + 60
    while "running" not in (p.stderr.readline() if p.poll() is None else "running"):
        assert time.monotonic() < end
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    rc, so, err = finish(p)
    assert rc == 130, err
    assert "interrupted at t =" in err and "partial" in so, (so, err)
    res = sw.Result.load(tmp_path / "trajectory.npz")
    assert 0 < res.t[-1] < 100000 and res.meta["interrupted"] is True
    assert res.provenance["overrides"] == {"sim.duration": 100000}
    assert_none_left(tag)
