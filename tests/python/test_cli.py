"""The `swarmsmc` command line of SPEC.md: list, run (Table 1, summary, npz, png, --set,
exit codes 0/1/2), plan and bench, run as a subprocess through the installed script."""

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import swarmsmc as sw

DATA = Path(__file__).resolve().parents[1] / "data"
SCRIPT = Path(sys.executable).with_name("swarmsmc")


def cli(*args, cwd):
    """Runs the installed `swarmsmc` script (or `python -m swarmsmc.cli`) in `cwd`."""
    cmd = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "swarmsmc.cli"]
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONIOENCODING="utf-8")
    return subprocess.run(
        [*cmd, *map(str, args)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        encoding="utf-8",
        timeout=120,
    )


def one_line_error(proc):
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "panicked" not in proc.stderr
    return lines[0]


def table_rows(stdout):
    """Rows `i  inter  known  popup` of the Table 1 print-out."""
    rows = {}
    for ln in stdout.splitlines():
        m = re.match(r"^\s*(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s*$", ln)
        if m:
            rows[int(m.group(1))] = m.groups()[1:]
    return rows


@pytest.fixture(scope="module")
def tracking_run(tmp_path_factory):
    """One `swarmsmc run tracking --out DIR` shared by the checks on its outputs."""
    cwd = tmp_path_factory.mktemp("run")
    proc = cli("run", "tracking", "--out", "res", cwd=cwd)
    return proc, cwd / "res"


def test_list_names_the_builtins(tmp_path):
    """`swarmsmc list` exits 0 and lists every built-in, one per line."""
    proc = cli("list", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    first = [ln.split()[0] for ln in proc.stdout.splitlines() if ln.strip()]
    for name in ("aggregation", "formation", "foraging", "tracking"):
        assert name in first
    assert set(first) == set(sw.Scenario.builtins())


def test_run_exits_zero_and_prints_table_and_summary(tracking_run):
    """`swarmsmc run tracking` exits 0 and prints Table 1 (one row per UAV) and a summary."""
    proc, out = tracking_run
    assert proc.returncode == 0, proc.stderr
    header = [ln for ln in proc.stdout.splitlines() if "inter-UAV" in ln]
    assert len(header) == 1
    assert "known obstacle" in header[0] and "pop-up" in header[0]
    rows = table_rows(proc.stdout)
    assert sorted(rows) == [0, 1, 2, 3, 4, 5]  # 0-based, like Event.agent
    # The printed table is the saved run's Table 1.
    res = sw.Result.load(out / "trajectory.npz")
    m = res.min_distances()
    for i, (inter, known, _popup) in rows.items():
        assert float(inter) == pytest.approx(m.inter_uav[i], abs=0.006)
        assert float(known) == pytest.approx(m.known_obstacle[i], abs=0.006)
    assert "goal" in proc.stdout and "collision" in proc.stdout
    assert "Traceback" not in proc.stderr


def test_run_writes_the_trajectory_npz(tracking_run):
    """The run writes DIR/trajectory.npz, a Result that reached the tracking goal."""
    proc, out = tracking_run
    assert proc.returncode == 0, proc.stderr
    res = sw.Result.load(out / "trajectory.npz")
    assert res.scenario["name"] == "tracking"
    sc = sw.Scenario.builtin("tracking")
    n = sc.count
    assert res.positions.ndim == 3 and res.positions.shape[1:] == (n, 2)
    assert res.controls.shape == res.positions.shape
    goal = np.asarray(sc["mission.goal"])
    assert np.hypot(*(res.sgc[-1] - goal)) <= sc["mission.goal_tolerance"]
    assert not res.collisions


def test_run_writes_a_real_png(tracking_run):
    """DIR/trajectory.png is an image at least 800 px wide that is not blank."""
    import matplotlib.image as mpimg

    proc, out = tracking_run
    assert proc.returncode == 0, proc.stderr
    img = mpimg.imread(out / "trajectory.png")
    assert img.ndim == 3 and img.shape[1] >= 800 and img.shape[0] >= 400
    rgb = img[..., :3]
    bg = np.median(rgb.reshape(-1, 3), axis=0)
    differs = np.abs(rgb - bg).max(axis=2) > 0.1
    assert differs.mean() > 0.01  # lines, markers, text: not a blank canvas
    assert rgb.std() > 0.01


def test_set_override_is_applied_and_stored(tmp_path):
    """`--set controller.boundary_layer=2.0 --set sim.seed=7` reaches the run (stored scenario)."""
    proc = cli(
        "run", "tracking", "--out", "o", "--no-plot",
        "--set", "controller.boundary_layer=2.0", "--set", "sim.seed=7",
        cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    res = sw.Result.load(tmp_path / "o" / "trajectory.npz")
    assert res.scenario["controller"]["boundary_layer"] == 2.0
    assert res.scenario["sim"]["seed"] == 7
    sc = sw.Scenario.from_dict(res.scenario)
    assert sc == sw.Scenario.builtin("tracking").replace(
        **{"controller.boundary_layer": 2.0, "sim.seed": 7}
    )
    # Seed 7 spawns differently from the default seed.
    assert not np.allclose(res.positions[0], sw.Scenario.builtin("tracking").initial_positions())
    assert np.allclose(res.positions[0], sc.initial_positions())
    assert not (tmp_path / "o" / "trajectory.png").exists()  # --no-plot


def test_run_a_scenario_file(tmp_path):
    """`swarmsmc run FILE.toml` runs the file (a good one from tests/data/good)."""
    src = DATA / "good" / "minimal.toml"
    proc = cli("run", src, "--out", "o", "--no-plot", "--set", "sim.duration=5.0", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    res = sw.Result.load(tmp_path / "o" / "trajectory.npz")
    assert res.t[-1] == pytest.approx(5.0)
    assert res.positions.shape[1] == tomllib.loads(src.read_text("utf-8"))["swarm"]["count"]


@pytest.mark.parametrize(
    "name",
    [
        "negative_radius",
        "zero_dt",
        "misspelt_nested_key",
        "failure_agent_out_of_range",
        "toml_syntax_error",
    ],
)
def test_bad_file_exits_2_with_one_line(tmp_path, name):
    """A malformed file: exit 2, one stderr line naming the file and the key, no traceback."""
    src = DATA / "bad" / f"{name}.toml"
    proc = cli("run", src, "--out", "o", cwd=tmp_path)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    line = one_line_error(proc)
    assert src.name in line
    expect = [
        ln.split(":", 1)[1].strip()
        for ln in src.read_text("utf-8").splitlines()
        if ln.startswith("# expect:")
    ]
    for w in expect:
        assert w in line, line
    assert not (tmp_path / "o" / "trajectory.npz").exists()


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (["--set", "controller.boundary_layer=-2"], "controller.boundary_layer"),
        (["--set", "sim.integrator=rk45"], "sim.integrator"),
        (["--set", "controller.boundary_layer"], "controller.boundary_layer"),
        (["--set", "obstacle[7].radius=5"], "obstacle[7]"),
        # The last of two once won in silence (``sweep --set`` refused it already).
        (["--set", "sim.duration=5", "--set", "sim.duration=6"], "sim.duration: given twice"),
    ],
)
def test_bad_override_exits_2(tmp_path, args, expect):
    """A bad --set gives exit 2 and one stderr line naming the key."""
    proc = cli("run", "tracking", "--out", "o", "--no-plot", *args, cwd=tmp_path)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert expect in one_line_error(proc)


def test_unknown_scenario_exits_2(tmp_path):
    """An unknown built-in name gives exit 2 and one line naming it."""
    proc = cli("run", "no-such-scenario", "--out", "o", cwd=tmp_path)
    assert proc.returncode == 2
    assert "no-such-scenario" in one_line_error(proc)


def test_collision_exits_1(tmp_path):
    """A run with a collision (a known obstacle with a negligible η across the path) exits 1."""
    toml = """
name = "crash"
[sim]
dt = 0.01
duration = 30.0
[swarm]
count = 6
spawn = { center = [0.0, 0.0], radius = 150.0 }
[mission]
start = [0.0, 0.0]
waypoints = [[2000.0, 0.0]]  # flown as given, straight through the obstacle
goal = [5000.0, 0.0]
[[obstacle]]
kind = "circle"
center = [3000.0, 0.0]
radius = 500.0
eta = 1.0
influence = 10.0
"""
    (tmp_path / "crash.toml").write_text(toml, encoding="utf-8")
    proc = cli("run", "crash.toml", "--out", "o", "--no-plot", cwd=tmp_path)
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    res = sw.Result.load(tmp_path / "o" / "trajectory.npz")
    assert res.collisions
    # Table 1 is signed (issue 25): the UAVs went inside, at most 500 ft (the radius).
    assert -500.0 <= np.nanmin(res.min_distances().known_obstacle) < -100.0
    assert "(inside)" in proc.stdout and "ft deep at most" in proc.stdout
    assert "Traceback" not in proc.stderr


def test_plan_tracking(tmp_path):
    """`swarmsmc plan tracking` exits 0 and prints the start, the given waypoints and the goal."""
    proc = cli("plan", "tracking", "--out", "p", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    sc = sw.Scenario.builtin("tracking")
    pts = [sc["mission.start"], *sc["mission.waypoints"], sc["mission.goal"]]
    nums = [
        [float(x) for x in ln.split()[1:3]]
        for ln in proc.stdout.splitlines()
        if re.match(r"^\s*\d+\s+-?[\d.]+\s+-?[\d.]+\s*$", ln)
    ]
    assert np.allclose(nums, pts)
    assert (tmp_path / "p" / "plan.png").exists()


def test_bench_small_sizes(tmp_path):
    """`swarmsmc bench --sizes 6 100` exits 0 with one timing row per size."""
    proc = cli("bench", "--sizes", "6", "100", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    rows = [ln.split() for ln in proc.stdout.splitlines() if re.match(r"^\s*\d+\s", ln)]
    assert [int(r[0]) for r in rows] == [6, 100]
    for r in rows:
        assert r[2] in ("on", "off")
        assert all(float(x) > 0 for x in (r[1], r[3], r[4]))


def test_bench_counts_the_pairs_it_evaluates(monkeypatch):
    """Regression (12.6): `bench` printed "ns/pair" over all N(N-1) ordered pairs even
    when the cell list skipped almost all of them (0.08 ns/pair at N = 1000). Each row
    now names the pairs evaluated: all N(N-1)/2 with the cell list off, and with it on
    the pairs within r_c, counted here by brute force on the same seeded positions."""
    from swarmsmc import cli as cli_mod

    rows = cli_mod._bench_rows([6, 1000])
    rng = np.random.default_rng(12345)
    pot = sw.SwarmPotential()
    rc = np.sqrt(pot.c3 * np.log(pot.c2 / (1e-16 * pot.c1)))
    assert rows[0]["rc"] == pytest.approx(rc) and 660 < rc < 670  # cells.rs: 666 ft
    for r in rows:
        x = rng.uniform(0, 500 * np.sqrt(r["n"]), (r["n"], 2))
        d = np.hypot(*(x[:, None] - x[None]).transpose(2, 0, 1))[np.triu_indices(r["n"], 1)]
        assert r["pairs"] == (int((d < rc).sum()) if r["cells"] else d.size)
    assert rows[0]["cells"] is False and rows[1]["cells"] is True
    monkeypatch.setenv("SWARMSMC_CELLS", "0")
    off = cli_mod._bench_rows([1000])[0]
    assert off["cells"] is False and off["pairs"] == 1000 * 999 // 2


@pytest.mark.parametrize("cmd", ["run", "plan"])
def test_help_describes_every_option(tmp_path, cmd):
    """Regression (12.14): `run --help` and `plan --help` described none of their
    options. Every option and the positional argument now has a line of help."""
    proc = cli(cmd, "--help", cwd=tmp_path)
    assert proc.returncode == 0
    lines = proc.stdout.splitlines()
    opts = [ln for ln in lines if re.match(r"^\s{2}(-|scenario)", ln)]
    assert opts, proc.stdout
    for ln in opts:
        # "  --out DIR   directory for ..." : a flag followed by a description
        assert re.match(r"^\s{2}\S.*\S\s{2,}\S", ln), f"no help text: {ln!r}"
    for flag in ("--out", "--set", "--no-plot"):
        assert flag in proc.stdout


def test_run_over_a_file_size_limit_keeps_the_old_outputs(tmp_path):
    """Issue 23, item 12: `swarmsmc run` again under a 20 kB file size limit. Before,
    trajectory.npz was cut to 20 000 bytes (from ~115 kB) and the run ended in an
    OSError traceback with exit 1; now every output keeps its bytes, stderr holds one
    line naming the file, the exit status is 1 (not 2: the input was fine) and no
    temporary file is left."""
    import resource

    args = ["run", "tracking", "--set", "sim.duration=20", "--no-progress", "--html"]
    first = cli(*args, "--out", "res", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    out = tmp_path / "res"
    good = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(good) >= {"trajectory.npz", "trajectory.png", "trajectory.html"}
    cmd = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "swarmsmc.cli"]

    def limit():
        hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, hard))

    proc = subprocess.run(
        [*cmd, *args, "--out", "res"],
        cwd=tmp_path,
        env=dict(os.environ, MPLBACKEND="Agg"),
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=limit,
    )
    assert proc.returncode == 1
    err = [ln for ln in proc.stderr.splitlines() if not ln.startswith("swarmsmc: running")]
    assert "Traceback" not in proc.stderr and len(err) == 1, proc.stderr
    assert re.fullmatch(
        r"swarmsmc: cannot write \S*trajectory\.npz: File too large; .* unchanged", err[0]
    )
    assert {p.name: p.read_bytes() for p in out.iterdir()} == good


def test_view_takes_a_sweeps_parquet_and_says_what_it_takes(tmp_path, capsys):
    """Issue 23, item 17: `swarmsmc view run.parquet` said the file "contains pickled
    data" (it was read as an .npz). A sweep's .parquet is now its report, as its .csv
    is; a Parquet file that is no sweep (Result.to_parquet's frames) is bad input that
    says what view takes."""
    pytest.importorskip("pyarrow")
    from swarmsmc.cli import main

    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 5.0})
    t = sw.sweep(sc, seeds=2, executor="serial", out=tmp_path / "s.PARQUET")
    assert main(["view", str(tmp_path / "s.PARQUET")]) == 0
    page = (tmp_path / "s.html").read_text(encoding="utf-8")
    assert "<h2>Summary</h2>" in page and f"{len(t)} runs over 1 grid point(s)" in page
    frames = sw.simulate(sc).to_parquet(tmp_path / "run.parquet")
    capsys.readouterr()
    assert main(["view", str(frames)]) == 2
    err = capsys.readouterr().err
    assert "pickled" not in err and "no 'seed' column" in err and "a run's .npz" in err
    assert not (tmp_path / "run.html").exists()


@pytest.mark.parametrize("size", ["0", "-5"])
def test_a_bad_bench_size_exits_2(tmp_path, size):
    """Regression: --sizes 0 ended in numpy's "zero-size array" traceback, -5 in an
    OverflowError, both exit 1."""
    proc = cli("bench", "--sizes", size, cwd=tmp_path)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert f"--sizes: each size must be ≥ 1 UAV, got {size}" in one_line_error(proc)


def test_ctrl_c_while_a_finished_run_is_saved_still_saves_it(tmp_path, monkeypatch, capsys):
    """Third hostile review: a Ctrl-C that lands while `swarmsmc run` writes a finished
    run's .npz threw the run away (the atomic write left no file at all). Now Ctrl-C is
    held until the .npz is written and the summary printed, then interrupts as usual
    (exit 130, no plots): the file is there and loads as the run."""
    import signal

    from swarmsmc import cli as cli_mod
    from swarmsmc.result import Result

    save = Result.save

    def interrupted_save(self, path, *a, **k):
        signal.raise_signal(signal.SIGINT)  # Ctrl-C in the middle of the write
        return save(self, path, *a, **k)

    monkeypatch.setattr(Result, "save", interrupted_save)
    out = tmp_path / "o"
    args = ["run", "tracking", "--set", "sim.duration=3", "--out", str(out), "--no-progress"]
    assert cli_mod.main(args) == 130
    npz = out / "trajectory.npz"
    assert npz.exists() and not (out / "trajectory.png").exists()
    r = sw.Result.load(npz)
    assert r.t[-1] == pytest.approx(3.0) and "wrote" in capsys.readouterr().out
