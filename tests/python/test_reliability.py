"""Issue 19 items 5 to 8: load-time bounds (dt, spacing, speeds, amplitudes, route
length), one-line errors for hostile files and CLI values, the polygon vertex cap, and
the minor holes (positions cap, a directory named like a built-in, Result.save's path,
np.bool_, garbage environment variables). Each check compares against the rule stated
in the message (an independent arithmetic oracle), not against our own output."""

import math
import subprocess
import sys

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc import _env
from swarmsmc.cli import main as cli_main
from swarmsmc.sweep.cli import parse_seeds

TRACK = sw.Scenario.builtin("tracking")


def load_error(**ov):
    with pytest.raises(sw.ScenarioError) as e:
        TRACK.replace(**ov)
    return str(e.value)


# -- item 5: dt ---------------------------------------------------------------------
def test_dt_is_bounded_by_a_quarter_spacing_at_top_speed():
    """Guards item 5: v_max·dt <= δ/4 is the limit; just inside loads, just outside is
    refused under sim.dt with the bound in the message."""
    delta = TRACK["swarm.spacing"]
    v_max = TRACK["vehicle.speed_range"][1]
    limit = 0.25 * delta / v_max
    TRACK.replace(**{"sim.dt": limit * 0.999})
    msg = load_error(**{"sim.dt": limit * 1.01})
    assert msg.startswith("tracking.toml: sim.dt:") and f"{limit:.4g}" in msg, msg
    assert "tracking.toml: sim.dt:" in load_error(**{"sim.dt": 200.0})


def test_dt_longer_than_the_run_is_refused():
    """Guards item 5: dt > duration would take no step."""
    msg = load_error(**{"sim.duration": 0.005, "sim.dt": 0.008})
    assert "sim.dt: must be <= sim.duration" in msg, msg


# -- item 6: late errors now at load, under the user's key ---------------------------
@pytest.mark.parametrize(
    ("ov", "key"),
    [
        ({"swarm.spacing": 1e6}, "swarm.spacing"),
        ({"swarm.c3": 1e-300}, "swarm.spacing"),
        ({"mission.goal": [1e9, 0.0], "mission.waypoints": None}, "mission.goal"),
        ({"mission.speed": 1e300}, "mission.speed"),
        ({"uncertainty.f1.amplitude": 1e300}, "uncertainty.f1.amplitude"),
        ({"uncertainty.f2.amplitude": 2e6}, "uncertainty.f2.amplitude"),
    ],
)
def test_late_errors_are_load_errors_under_the_users_key(ov, key):
    """Guards item 6: these used to pass validation and fail at run time as `delta:`,
    `spacing:` or a non-finite control."""
    msg = load_error(**ov)
    assert msg.startswith(f"tracking.toml: {key}:"), msg


def test_spacing_limit_names_the_users_key():
    """A spacing whose c2/c1 = exp(δ²/c3) (eq. 7) passes 10⁶ (ln 10⁶ = 13.8) is refused
    at load under swarm.spacing, long before exp overflows; just inside it loads."""
    c3 = TRACK["swarm.c3"]
    TRACK.replace(**{"swarm.spacing": math.sqrt(13.8 * c3), "swarm.spawn.radius": 400.0})
    assert "swarm.spacing" in load_error(**{"swarm.spacing": math.sqrt(710 * c3)})
    assert "swarm.spacing" in load_error(**{"swarm.spacing": math.sqrt(14.0 * c3)})


def test_formation_entry_overflow_is_named_by_its_indices():
    sc = sw.Scenario.builtin("formation")
    d = sc.to_dict()
    f = d["swarm"]["formation"]
    f[1][2] = f[2][1] = 1e6
    with pytest.raises(sw.ScenarioError, match=r"f\.toml: swarm\.formation\[1\]\[2\]: "):
        sw.Scenario.from_dict(d, source="f.toml")


@pytest.mark.parametrize(
    ("kind", "fields", "key"),
    [
        ("circle", {"center": [0, 0], "radius": 1e-9}, "radius"),
        ("radar", {"center": [0, 0], "radius": 1e-9}, "radius"),
        ("ellipse", {"center": [0, 0], "semi_axes": [1e-9, 5.0]}, "semi_axes[0]"),
        ("polygon", {"vertices": [[0, 0], [1, 1], [2, 2]]}, "vertices"),
    ],
)
def test_bad_shape_parameter_is_reported_under_its_own_key(kind, fields, key):
    """Guards item 6: a bad radius was reported under `center`."""
    d = TRACK.to_dict()
    d["obstacle"] = [{"kind": kind, **fields}]
    with pytest.raises(sw.ScenarioError) as e:
        sw.Scenario.from_dict(d, source="s.toml")
    assert str(e.value).startswith(f"s.toml: obstacle[0].{key}:"), str(e.value)


def test_hostile_files_are_one_line_errors(tmp_path):
    """Guards item 6: non-UTF-8, deep nesting, /dev/zero, a directory: ScenarioError
    naming the file (no UnicodeDecodeError, RecursionError, or reading forever)."""
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b'name = "caf\xe9"\n')
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 50_000 + "]" * 50_000 + "\n")
    for p, needle in [
        (bad, "not UTF-8 text (byte 0xe9 at line 1)"),
        (deep, "nested too deeply"),
        ("/dev/zero", "not a regular file"),
        (tmp_path, "a directory"),
    ]:
        with pytest.raises(sw.ScenarioError) as e:
            sw.Scenario.load(p)
        assert str(e.value).startswith(f"{p}: ") and needle in str(e.value), str(e.value)


def test_cli_values_that_exhaust_the_parser_are_one_line_errors(capsys):
    """Guards item 6: --set with a deeply nested value and --seeds with a huge range."""
    rc = cli_main(["plan", "tracking", "--no-plot", "--set", "swarm.c1=" + "[" * 100_000])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and err.startswith("swarmsmc: error:"), err
    for t in ("0:1000000000000", "99999999999999999999"):
        with pytest.raises(sw.ScenarioError, match="at most 10000000"):
            parse_seeds(t)
    assert parse_seeds("3:6") == [3, 4, 5]


# -- item 7: polygons -----------------------------------------------------------------
def star(n):
    t = np.arange(n) * 2 * math.pi / n
    r = np.where(np.arange(n) % 2 == 0, 1000.0, 700.0)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def test_polygon_vertex_cap_is_a_clear_error_and_the_cap_itself_is_exact():
    """Guards item 7: 2000 vertices build (parts tile the analytic star area), 2002 are
    refused with the limit in the message, in Python and under the scenario key."""
    n = 2000
    p = sw.Polygon(star(n))
    area = n * 0.5 * 1000.0 * 700.0 * math.sin(2 * math.pi / n)

    def shoelace(v):
        x, y = v[:, 0], v[:, 1]
        return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))

    assert abs(sum(shoelace(q) for q in p.parts) - area) < 1e-9 * area
    with pytest.raises(sw.ScenarioError, match="at most 2000 vertices"):
        sw.Polygon(star(n + 2))
    d = TRACK.to_dict()
    d["obstacle"] = [{"kind": "polygon", "vertices": star(n + 2).tolist()}]
    with pytest.raises(sw.ScenarioError, match=r"obstacle\[0\]\.vertices: at most 2000"):
        sw.Scenario.from_dict(d, source="s.toml")


def test_each_shape_is_built_once():
    """Guards item 7: loading and using a scenario reuses one core shape per obstacle."""
    d = TRACK.to_dict()
    # (clear of the spawn at the origin: no UAV may start inside an obstacle)
    d["obstacle"] = [{"kind": "polygon", "vertices": (star(400) + [0.0, 5000.0]).tolist()}]
    sc = sw.Scenario.from_dict(d)
    a, b = sc.obstacles()[0]["shape"], sc.obstacles()[0]["shape"]
    assert a is b


# -- item 8: minor ----------------------------------------------------------------------
def test_positions_cap():
    d = sw.Scenario.builtin("aggregation").to_dict()
    d["swarm"].pop("count", None)
    d["swarm"].pop("spawn", None)
    d["swarm"]["positions"] = [[float(i), 0.0] for i in range(100_001)]
    with pytest.raises(sw.ScenarioError, match=r"swarm\.positions: has at most 100000"):
        sw.Scenario.from_dict(d)


def test_a_directory_named_like_a_builtin_does_not_hide_it(tmp_path, monkeypatch):
    (tmp_path / "tracking").mkdir()
    monkeypatch.chdir(tmp_path)
    assert sw.Scenario.resolve("tracking") == TRACK


def test_result_save_returns_the_path_it_wrote(tmp_path):
    res = sw.simulate(TRACK.replace(**{"sim.duration": 0.05}))
    p = res.save(tmp_path / "x")
    assert p.exists() and p.name == "x.npz"
    assert sw.Result.load(p).t.shape == res.t.shape


def test_numpy_bool_is_not_a_number():
    for b in (np.bool_(True), np.True_):
        with pytest.raises(TypeError, match="bool"):
            sw.Circle((0.0, 0.0), b)
        with pytest.raises(TypeError, match="bool"):
            sw.SwarmPotential(c1=b)


@pytest.mark.parametrize(
    ("var", "value", "bad"),
    [
        ("SWARMSMC_THREADS", "lots", True),
        ("SWARMSMC_THREADS", "0", True),
        ("SWARMSMC_THREADS", " 2", True),
        ("SWARMSMC_THREADS", "2", False),
        ("SWARMSMC_CELLS", "yes", True),
        ("SWARMSMC_CELLS", "0", False),
        ("SWARMSMC_SIMD", "sse9", True),
    ],
)
def test_garbage_environment_values_warn(var, value, bad):
    """Guards item 8: a value the core cannot use is a RuntimeWarning at import."""
    assert bool(_env.problems({var: value})) == bad
    if bad:
        p = subprocess.run(
            [sys.executable, "-c", "import swarmsmc"],
            env={"PATH": "/usr/bin:/bin", var: value},
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert p.returncode == 0 and "RuntimeWarning" in p.stderr and var in p.stderr, p.stderr
