"""sw.sweep (SPEC.md "planning and sweeps"): one row per (grid point, seed), identical on
every executor (serial, a process pool, a Dask LocalCluster) and in any completion order;
failed runs are rows with their error; summary, CSV round-trip, plot, `swarmsmc sweep`."""

import argparse
import importlib
import math
import multiprocessing
import os
import re
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc.sweep import METRICS, SweepTable
from swarmsmc.sweep.cli import add_cli, cmd_sweep, parse_grid, parse_seeds

sweep_mod = importlib.import_module("swarmsmc.sweep._engine")  # (sw.sweep is the function)
task_mod = importlib.import_module("swarmsmc.sweep._task")

KEY = "controller.boundary_layer"
GRID = {KEY: [1.0, 5.0]}
SEEDS = [0, 1, 2]


def short(**overrides):
    """A 20 s tracking run: about 30 ms of simulation."""
    return sw.Scenario.builtin("tracking").replace(**{"sim.duration": 20.0, **overrides})


def ctx():
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def same(a, b):
    """Cell equality, NaN-aware and type-strict (an int stays an int)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def assert_rows_equal(ra, rb):
    assert len(ra) == len(rb)
    for x, y in zip(ra, rb, strict=True):
        assert list(x) == list(y), (list(x), list(y))
        bad = {k: (x[k], y[k]) for k in x if not same(x[k], y[k])}
        assert not bad, bad


@pytest.fixture(scope="module")
def sc():
    return short()


@pytest.fixture(scope="module")
def serial(sc):
    return sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial")


# -- rows ------------------------------------------------------------------------------
def test_serial_rows(serial):
    assert isinstance(serial, SweepTable) and len(serial) == 6
    recs = serial.to_records()
    assert [(r[KEY], r["seed"]) for r in recs] == [(b, s) for b in GRID[KEY] for s in SEEDS]
    assert list(recs[0]) == [KEY, "seed", "error", *METRICS, "reached_goal", "t_end"]
    for r in recs:
        assert r["error"] is None
        assert isinstance(r["collisions"], int) and r["collisions"] == 0
        for m in ("min_inter_uav", "min_known_obstacle", "tracking_rms"):
            assert math.isfinite(r[m]) and r[m] > 0
        assert math.isnan(r["min_popup"])  # no pop-up in this scenario
        assert r["reached_goal"] is False and math.isnan(r["time_to_goal"])
        assert r["t_end"] == pytest.approx(20.0)
        assert r["control_effort"] > 0 and r["chattering"] > 0
    # the seed draws the spawn: different seeds, different runs
    assert len({r["min_inter_uav"] for r in recs[:3]}) == 3
    # to_records hands out copies
    recs[0]["seed"] = 99
    assert serial.rows[0]["seed"] == 0


def test_row_metrics_match_the_result(sc):
    """Control effort and chattering are taken over every step (not the frames): they
    equal the left Riemann sum and total variation of the controls recorded at every
    step (record_every = 1; the last frame is not integrated)."""
    row = task_mod.run_row(sc.to_dict(), {KEY: 1.0}, 2, sc.source)
    res = sw.simulate(sc.replace(**{KEY: 1.0, "sim.seed": 2}))
    every = sw.simulate(sc.replace(**{KEY: 1.0, "sim.seed": 2, "sim.record_every": 1}))
    u = every.controls[:-1]
    n = u.shape[1]
    norms = np.linalg.norm(u, axis=2)
    assert row["control_effort"] == pytest.approx(norms.sum() * sc["sim.dt"] / n, rel=1e-9)
    tv = np.linalg.norm(np.diff(u, axis=0), axis=2).sum() / n
    assert row["chattering"] == pytest.approx(tv, rel=1e-9)
    md = res.min_distances()
    assert row["min_inter_uav"] == np.nanmin(md.inter_uav)
    assert row["min_known_obstacle"] == np.nanmin(md.known_obstacle)
    assert row["tracking_rms"] == res.tracking_rms()
    assert row["collisions"] == len(res.collisions)


def test_process_pool_gives_identical_rows(sc, serial):
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx()) as ex:
        pooled = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor=ex)
    assert_rows_equal(serial.to_records(), pooled.to_records())


def test_default_executor_picks_the_pool_only_where_it_pays(sc, serial, monkeypatch):
    """executor=None: a local pool when the timed first runs say it saves time, else
    serial (no pool at all); the rows are the same either way."""
    made = []

    class Recording(sweep_mod.Pool):
        def start(self, n):
            made.append(n)
            super().start(n)

    monkeypatch.setattr(sweep_mod, "Pool", Recording)
    monkeypatch.setattr(sweep_mod, "_cpu_count", lambda: 2)
    monkeypatch.setattr(sweep_mod, "POOL_START_S", 0.0)  # a free pool always pays
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID)
    assert_rows_equal(serial.to_records(), t.to_records())
    assert made == [2]
    monkeypatch.setattr(sweep_mod, "POOL_START_S", 1e9)  # a pool that never pays
    assert_rows_equal(serial.to_records(), sw.sweep(sc, seeds=SEEDS, grid=GRID).to_records())
    monkeypatch.setattr(sweep_mod, "POOL_START_S", 0.0)
    # one task, one CPU, workers=1 or "serial": in-process, no pool
    sw.sweep(sc, seeds=[0], grid=None)
    sw.sweep(sc, seeds=SEEDS, grid=GRID, workers=1)
    sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="serial")
    monkeypatch.setattr(sweep_mod, "_cpu_count", lambda: 1)
    sw.sweep(sc, seeds=SEEDS, grid=GRID)
    assert made == [2]


def test_pool_pays_break_even():
    """pool_pays: the pool's start-up against the time it saves, S + n(r + o)/w < n r."""
    s, o = sweep_mod.POOL_START_S, sweep_mod.POOL_TASK_S
    r = 0.05
    n_even = s / (r - (r + o) / 2)  # where the two costs meet with 2 workers
    assert not sweep_mod.pool_pays(r, math.floor(n_even * 0.99), 2)
    assert sweep_mod.pool_pays(r, math.ceil(n_even * 1.01), 2)
    assert not sweep_mod.pool_pays(10.0, 100, 1)  # one worker never beats this process


def test_process_executor_is_the_own_pool(sc, serial):
    t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor="process", workers=2)
    assert_rows_equal(serial.to_records(), t.to_records())


def test_dask_local_cluster_gives_identical_rows(sc, serial):
    distributed = pytest.importorskip("distributed")
    # processes=True: the tasks really travel (pickled dict in, row out) to worker
    # processes, as on a real cluster. dashboard_address=None: no HTTP server (and so no
    # "port in use" warning); the test runs clean under filterwarnings = error.
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor=client.get_executor())
    assert_rows_equal(serial.to_records(), t.to_records())


class ReversedCompletion(ThreadPoolExecutor):
    """Finishes the tasks in the reverse of submission order."""

    def __init__(self, n):
        super().__init__(max_workers=n)
        self.n, self.i, self.done = n, 0, []

    def submit(self, fn, *args, **kwargs):
        i, self.i = self.i, self.i + 1
        delay = 0.05 * (self.n - i)

        def late():
            time.sleep(delay)
            row = fn(*args, **kwargs)
            self.done.append(i)
            return row

        return super().submit(late)


def test_rows_do_not_depend_on_completion_order(sc, serial):
    with ReversedCompletion(6) as ex:
        t = sw.sweep(sc, seeds=SEEDS, grid=GRID, executor=ex, progress=False)
    assert ex.done != sorted(ex.done)  # they did finish out of order
    assert_rows_equal(serial.to_records(), t.to_records())


# -- failures --------------------------------------------------------------------------
@pytest.mark.parametrize("executor", ["serial", "pool"])
def test_a_failing_run_is_a_row_with_its_error(sc, serial, executor):
    grid = {KEY: [1.0, -2.0, 5.0]}
    if executor == "pool":
        with ProcessPoolExecutor(max_workers=2, mp_context=ctx()) as ex:
            t = sw.sweep(sc, seeds=SEEDS, grid=grid, executor=ex)
    else:
        t = sw.sweep(sc, seeds=SEEDS, grid=grid, executor="serial")
    assert len(t) == 9
    bad = [r for r in t.to_records() if r[KEY] == -2.0]
    assert len(bad) == 3 and t.failed == bad
    for r in bad:
        assert r["error"].startswith("ScenarioError: ")
        assert "controller.boundary_layer" in r["error"] and "must be > 0" in r["error"]
        assert all(math.isnan(r[m]) for m in METRICS)
    good = [r for r in t.to_records() if r[KEY] != -2.0]
    assert_rows_equal(serial.to_records(), good)  # the rest completed, unchanged


def test_an_unknown_override_key_fails_its_runs_only(sc):
    t = sw.sweep(sc, seeds=[0], grid=[{KEY: 2.0}, {"controller.no_such_key": 1.0}])
    recs = t.to_records()
    assert t.keys == [KEY, "controller.no_such_key"]
    assert recs[0]["error"] is None and recs[0]["controller.no_such_key"] is None
    assert "no_such_key" in recs[1]["error"]


def test_bad_arguments_raise_before_running(sc):
    with pytest.raises(ValueError, match="sim.seed"):
        sw.sweep(sc, seeds=[0], grid={"sim.seed": [1, 2]})
    with pytest.raises(ValueError, match="jitter_popups"):
        sw.sweep(sc, seeds=[0], jitter_popups=-1.0)
    with pytest.raises(ValueError, match="list of values"):
        sw.sweep(sc, seeds=[0], grid={KEY: 2.0})
    with pytest.raises(ValueError, match="executor"):
        sw.sweep(sc, seeds=[0], executor="threads")
    # workers=2.5 once ran on 2 workers and True on 1, without a word.
    for workers in (0, 2.5, True, "2"):
        with pytest.raises(ValueError, match=r"workers: must be an integer >= 1, got "):
            sw.sweep(sc, seeds=[0], workers=workers)
    # An empty grid ran nothing and returned an empty table; a .txt out was CSV; bools
    # and strings were taken as a jitter, resume=1 as True, progress="no" drew a bar.
    for grid in ({KEY: []}, []):
        with pytest.raises(ValueError, match="the sweep would run nothing"):
            sw.sweep(sc, seeds=[0], grid=grid)
    for out in ("sweep.txt", "sweep"):
        with pytest.raises(sw.ScenarioError, match="its suffix says the format, .csv or .parquet"):
            sw.sweep(sc, seeds=[0], out=out)
    for jitter in (True, "1"):
        with pytest.raises(ValueError, match="jitter_popups: must be a finite number"):
            sw.sweep(sc, seeds=[0], jitter_popups=jitter)
    for kw in ({"resume": 1}, {"overwrite": "no"}, {"progress": "no"}):
        with pytest.raises(ValueError, match=f"{next(iter(kw))}: must be True or False"):
            sw.sweep(sc, seeds=[0], out="s.csv", **kw)
    assert len(sw.sweep(sc, seeds=2, executor="serial")) == 2  # an int n means range(n)


@pytest.mark.parametrize(
    "seeds, match",
    [
        ([1.5], "1.5"),  # ran seed 1
        (-3, "n >= 1"),  # an empty sweep, 0 rows
        (0, "n >= 1"),
        ([], "none given"),
        ([0, -1], "-1"),
        ([True], "True"),
        ([5, 2**64], str(2**64)),  # third review: a failed row, after every run
        ([2**53 + 1], str(2**53 + 1)),  # above what sim.seed takes
        (2.0, "an int n or a list"),
        ("3", "an int n or a list"),
    ],
)
def test_seeds_must_be_integers_at_least_one(sc, seeds, match, monkeypatch):
    """Issue 23, item 17: seeds=[1.5] ran seed 1 and seeds=-3 gave a sweep of 0 rows.
    Now each is a ValueError saying what a seed must be, before any run."""

    def no_run(*a):
        raise AssertionError("a run started")

    monkeypatch.setattr(sweep_mod, "run_row", no_run)
    with pytest.raises(ValueError, match=f"seeds: .*{re.escape(match)}"):
        sw.sweep(sc, seeds=seeds, executor="serial")


def test_grid_values_that_are_the_same_run_are_refused(sc):
    """Issue 23, item 17: `--set controller.boundary_layer=1,1.0` ended in a ValueError
    traceback (exit 1): 1 becomes 1.0 for a float key, so both are one run. The API
    says which values clash; the CLI makes it bad input (exit 2, one line)."""
    with pytest.raises(ValueError, match=r"1 and 1\.0 are the same value \(1\.0\)"):
        sw.sweep(sc, seeds=[0], grid={KEY: [1, 1.0]})
    a = parser().parse_args(["sweep", "tracking", "--set", f"{KEY}=1,1.0", "--out", "x.csv"])
    with pytest.raises(sw.ScenarioError, match=r"--set.*1 and 1\.0 are the same value"):
        cmd_sweep(a)


# -- seeds -----------------------------------------------------------------------------
def fixed_spawn(sc):
    """`sc` with the seed-0 spawn written out as positions: the seed no longer moves it."""
    d = sc.to_dict()
    d["swarm"].pop("spawn")
    d["swarm"]["positions"] = sc.initial_positions().tolist()
    return sw.Scenario.from_dict(d, source=sc.source)


def test_seed_draws_the_uncertainty_phase_when_random(sc):
    fx = fixed_spawn(sc)
    fixed = sw.sweep(fx, seeds=[0, 1], executor="serial").to_records()
    assert same(fixed[0]["tracking_rms"], fixed[1]["tracking_rms"])
    rnd = sw.sweep(
        fx, seeds=[0, 1], grid={"uncertainty.f1.phase": ["random"]}, executor="serial"
    ).to_records()
    assert rnd[0]["tracking_rms"] != rnd[1]["tracking_rms"]


def with_popup(sc):
    d = sc.to_dict()
    d["obstacle"].append(
        {"kind": "circle", "center": [3000.0, 0.0], "radius": 200.0, "appear_at": 5.0}
    )
    return fixed_spawn(sw.Scenario.from_dict(d, source=sc.source))


def test_jitter_popups(sc):
    pop = with_popup(sc)
    shifted = [
        task_mod._jitter_popups(pop, s, 3.0).to_dict()["obstacle"][-1]["appear_at"]
        for s in range(20)
    ]
    assert all(2.0 <= a <= 8.0 for a in shifted) and len(set(shifted)) == 20
    again = task_mod._jitter_popups(pop, 7, 3.0).to_dict()["obstacle"][-1]["appear_at"]
    assert again == shifted[7]
    early = task_mod._jitter_popups(pop, 0, 100.0).to_dict()["obstacle"][-1]["appear_at"]
    assert early >= 0.0

    plain = sw.sweep(pop, seeds=[0, 1], executor="serial").to_records()
    assert_rows_equal(plain[:1], [dict(plain[1], seed=0)])  # fixed spawn: seed is moot
    j = sw.sweep(pop, seeds=[0, 1], executor="serial", jitter_popups=4.0).to_records()
    assert math.isfinite(j[0]["min_popup"]) and j[0]["min_popup"] != j[1]["min_popup"]
    j2 = sw.sweep(pop, seeds=[0, 1], executor="serial", jitter_popups=4.0).to_records()
    assert_rows_equal(j, j2)


# -- summary, CSV, plot ----------------------------------------------------------------
def test_summary_matches_numpy(sc):
    t = sw.sweep(sc, seeds=SEEDS, grid={KEY: [1.0, -2.0, 5.0]}, executor="serial")
    recs = t.to_records()
    summ = t.summary()
    assert [s[KEY] for s in summ] == [1.0, -2.0, 5.0]
    for s in summ:
        mine = [r for r in recs if r[KEY] == s[KEY]]
        ok = [r for r in mine if r["error"] is None]
        assert s["runs"] == 3 and s["errors"] == 3 - len(ok)
        assert s["reached_goal"] == sum(r["reached_goal"] for r in ok)
        for m in METRICS:
            v = np.array([r[m] for r in ok], dtype=float)
            v = v[np.isfinite(v)]
            if v.size < 2:
                assert math.isnan(s[f"{m}_std"])
            else:
                assert s[f"{m}_mean"] == pytest.approx(np.mean(v), rel=1e-12, abs=1e-12)
                assert s[f"{m}_std"] == pytest.approx(np.std(v, ddof=1), rel=1e-9, abs=1e-12)
                worst = np.min(v) if m.startswith("min_") else np.max(v)
                assert s[f"{m}_worst"] == worst
            if not v.size and m != "time_to_goal":
                assert math.isnan(s[f"{m}_mean"]) and math.isnan(s[f"{m}_worst"])
        if ok:  # 20 s is too short to reach the goal: its worst case is never reaching it
            assert s["time_to_goal_worst"] == math.inf
    assert summ[1]["errors"] == 3
    text = t.format_summary()
    assert "tracking_rms" in text and len(text.splitlines()) == 5


def test_summary_over_two_keys(sc):
    grid = {KEY: [1.0, 5.0], "controller.switching": ["sat", "tanh"]}
    t = sw.sweep(sc, seeds=[0, 1], grid=grid, executor="serial")
    summ = t.summary()
    assert [(s[KEY], s["controller.switching"]) for s in summ] == [
        (1.0, "sat"),
        (1.0, "tanh"),
        (5.0, "sat"),
        (5.0, "tanh"),
    ]
    assert all(s["runs"] == 2 and s["errors"] == 0 for s in summ)


def test_csv_round_trip(serial, tmp_path):
    t = sw.sweep(short(), seeds=[0, 1], grid={KEY: [1.0, -2.0]}, executor="serial")
    p = t.to_csv(tmp_path / "sub" / "sweep.csv")
    header = p.read_text(encoding="utf-8").splitlines()[0].split(",")
    assert header[:3] == [KEY, "seed", "error"]
    back = SweepTable.read_csv(p)
    assert back.keys == [KEY] and len(back) == 4
    assert_rows_equal(t.to_records(), back.to_records())
    assert_rows_equal(t.summary(), back.summary())


def test_plot_error_bars(sc):
    grid = {KEY: [1.0, 5.0], "controller.switching": ["sat", "tanh"]}
    t = sw.sweep(sc, seeds=[0, 1, 2], grid=grid, executor="serial")
    ax = t.plot("tracking_rms", KEY)
    try:
        assert len(ax.containers) == 2  # one error-bar series per switching law
        assert ax.get_xlabel() == KEY
        line = ax.containers[0].lines[0]
        rows = [r for r in t.to_records() if r["controller.switching"] == "sat"]
        want = [np.mean([r["tracking_rms"] for r in rows if r[KEY] == b]) for b in (1.0, 5.0)]
        # The two series share the x values: set apart symmetrically, within a quarter
        # of the gap, so neither hides the other.
        x0 = np.asarray(line.get_xdata()) - [1.0, 5.0]
        x1 = np.asarray(ax.containers[1].lines[0].get_xdata()) - [1.0, 5.0]
        assert np.all(x0 < 0) and np.all(x0 >= -1.0) and np.allclose(x0, -x1)
        np.testing.assert_allclose(line.get_ydata(), want, rtol=1e-12)
        ax2 = t.plot("collisions", "controller.switching")  # a categorical parameter
        assert [x.get_text() for x in ax2.get_xticklabels()] == ["sat", "tanh"]
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")
    with pytest.raises(ValueError, match="grid key"):
        t.plot("tracking_rms", "sim.dt")
    with pytest.raises(ValueError, match="metric"):
        t.plot("nope", KEY)


# -- command line ----------------------------------------------------------------------
def parser():
    p = argparse.ArgumentParser(prog="swarmsmc")
    add_cli(p.add_subparsers(dest="cmd"))
    return p


def test_cli_parser_and_command(tmp_path, capsys):
    out = tmp_path / "res" / "mc.csv"
    a = parser().parse_args(
        [
            "sweep",
            "tracking",
            "--seeds",
            "2",
            "--set",
            f"{KEY}=1,5",
            "--set",
            "sim.duration=20.0",
            "--out",
            str(out),
            "--workers",
            "1",
            "--plot",
            f"tracking_rms:{KEY}",
        ]
    )
    assert a.cmd == "sweep" and a.scenario == "tracking" and a.workers == 1
    assert a.set == [f"{KEY}=1,5", "sim.duration=20.0"] and a.plot == [f"tracking_rms:{KEY}"]
    assert cmd_sweep(a) == 0
    t = SweepTable.read_csv(out)
    assert len(t) == 4 and t.keys == [KEY, "sim.duration"]
    assert [r[KEY] for r in t.to_records()] == [1, 1, 5, 5]
    assert (tmp_path / "res" / f"mc_tracking_rms_vs_{KEY}.png").stat().st_size > 0
    text = capsys.readouterr().out
    assert f"wrote {out}" in text and "tracking_rms" in text

    d = parser().parse_args(["sweep", "tracking"])
    assert (d.seeds, d.set, d.out, d.workers, d.plot, d.jitter_popups) == (
        "10",
        [],
        "sweep.csv",
        None,
        [],
        0.0,
    )


@pytest.mark.parametrize(
    "args, match",
    [
        ([f"--set={KEY}=1,-2"], "must be > 0"),
        (["--set", "nokey"], "expected key="),
        (["--seeds", "x"], "--seeds"),
        (["--plot", "tracking_rms:sim.dt"], "--plot"),
        (["--set", "sim.seed=1,2"], "--seeds"),
    ],
)
def test_cli_bad_input_raises_scenario_error_before_running(tmp_path, args, match):
    a = parser().parse_args(["sweep", "tracking", "--out", str(tmp_path / "x.csv"), *args])
    with pytest.raises(sw.ScenarioError, match=match):
        cmd_sweep(a)
    assert not (tmp_path / "x.csv").exists()


def test_cli_value_parsing():
    assert parse_grid(["a.b=1,2.5,sat,true", "c=[1, 2],[3, 4]", "d='x,y'"]) == {
        "a.b": [1, 2.5, "sat", True],
        "c": [[1, 2], [3, 4]],
        "d": ["x,y"],
    }
    assert parse_seeds("3") == [0, 1, 2]
    assert parse_seeds("5:8") == [5, 6, 7]
    assert parse_seeds("4,1,9") == [4, 1, 9]
    with pytest.raises(sw.ScenarioError, match="given twice"):
        parse_grid(["a=1", "a=2"])


def test_a_pool_that_cannot_start_is_a_sweep_aborted(sc, monkeypatch, tmp_path):
    """No usable interpreter for the workers: SweepAborted naming the cause and the way
    out, the rows done so far kept (none here), not an OSError from deep inside."""
    monkeypatch.setattr(sys, "executable", str(tmp_path / "no-python"))
    with pytest.raises(sw.SweepAborted, match="executor='serial'") as ei:
        sw.sweep(sc, seeds=SEEDS, executor="process", out=tmp_path / "s.csv")
    assert ei.value.done == 0 and ei.value.missing == 3
    assert len(SweepTable.read_csv(tmp_path / "s.csv")) == 0


def test_workers_that_die_before_ready_stop_the_sweep(sc, monkeypatch):
    """Workers that cannot even start (each exits at once) are not replaced for ever:
    after three in a row the sweep stops with SweepAborted."""
    pool = importlib.import_module("swarmsmc.sweep._pool")
    monkeypatch.setattr(pool, "BOOT", "import sys; sys.exit(3)")
    with pytest.raises(sw.SweepAborted, match="cannot start.*exited with status 3"):
        sw.sweep(sc, seeds=SEEDS, executor="process", workers=2)


def test_a_broken_executor_of_yours_is_a_sweep_aborted(sc, tmp_path):
    """Your ProcessPoolExecutor loses a worker (SIGKILL): no run can finish on it any
    more, so the sweep stops with SweepAborted, its finished rows all in the file, and a
    message that does not blame a missing __main__ guard (issue 19)."""
    slow = sc.replace(**{"sim.duration": 100.0, "sim.dt": 0.002})
    out = tmp_path / "s.csv"
    with ProcessPoolExecutor(max_workers=2, mp_context=ctx()) as ex:
        ex.submit(int).result()  # a worker is up
        pid = next(iter(ex._processes))
        threading.Timer(0.5, os.kill, (pid, signal.SIGKILL)).start()
        with pytest.raises(sw.SweepAborted, match="a worker process died") as ei:
            sw.sweep(slow, seeds=12, executor=ex, out=out)
    e = ei.value
    assert "__main__" not in str(e) and e.missing > 0
    assert_rows_equal(SweepTable.read_csv(out).to_records(), e.table.to_records())
