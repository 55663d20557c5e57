"""The scenario schema of SPEC.md: built-ins, round trips, strict validation of malformed
files (tests/data/bad/*.toml, each naming the expected key path in `# expect:` lines),
well-formed files (tests/data/good/*.toml, checked against tomllib's own reading) and
dotted/indexed overrides with replace()."""

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import swarmsmc as sw

DATA = Path(__file__).resolve().parents[1] / "data"
BAD = sorted((DATA / "bad").glob("*.toml"))
GOOD = sorted((DATA / "good").glob("*.toml"))
BUILTINS = ["aggregation", "formation", "foraging", "tracking"]


def _parses(path):
    try:
        tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError:
        return False
    return True


BAD_DICT = [p for p in BAD if _parses(p)]  # the same problems, as dicts


def expectations(path):
    """The substrings a file's error message must contain (its `# expect:` lines)."""
    out = [
        line.split(":", 1)[1].strip()
        for line in path.read_text(encoding="utf-8").splitlines()
        if line.startswith("# expect:")
    ]
    assert out, f"{path.name} has no '# expect:' line"
    return out


def leaves(d, prefix=""):
    """(dotted key, value) for every non-table value of a parsed TOML document."""
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            yield from leaves(v, key + ".")
        else:
            yield key, v


def same(a, b):
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return all(k in b and same(v, b[k]) for k, v in a.items())
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, int | float) and isinstance(b, int | float):
        return float(a) == float(b)
    return a == b


# ----------------------------------------------------------------------------------
# built-ins
# ----------------------------------------------------------------------------------
def test_builtins_are_listed():
    """Scenario.builtins() lists at least the four built-ins of the spec shipped so far."""
    names = sw.Scenario.builtins()
    assert names == sorted(names)
    assert set(BUILTINS) <= set(names)


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_loads_validates_and_round_trips(name):
    """Each built-in loads, and from_dict(to_dict()) and from_dict(resolved()) give it back."""
    sc = sw.Scenario.builtin(name)
    assert isinstance(sc, sw.Scenario)
    assert sc.count >= 1 and sc.name == name
    assert sw.Scenario.from_dict(sc.to_dict()) == sc
    assert sw.Scenario.from_dict(sc.resolved()) == sc
    # to_dict is a copy: editing it does not touch the scenario.
    d = sc.to_dict()
    d["sim"] = {"dt": 123.0}
    assert sc["sim.dt"] != 123.0


def test_unknown_builtin_is_a_scenario_error():
    """An unknown built-in name raises ScenarioError listing the available ones."""
    with pytest.raises(sw.ScenarioError, match="tracking"):
        sw.Scenario.builtin("no-such-scenario")


def test_scenario_error_is_a_value_error():
    """ScenarioError is a ValueError (SPEC)."""
    assert issubclass(sw.ScenarioError, ValueError)


def test_builtin_files_match_their_toml():
    """Every value written in a built-in's TOML is what the Scenario reports for that key."""
    from importlib import resources

    for name in BUILTINS:
        text = resources.files("swarmsmc").joinpath("scenarios", f"{name}.toml").read_text("utf-8")
        raw = tomllib.loads(text)
        sc = sw.Scenario.builtin(name)
        for key, value in leaves(raw):
            assert same(value, sc[key]), (name, key)


# ----------------------------------------------------------------------------------
# well-formed files
# ----------------------------------------------------------------------------------
def test_there_are_good_files():
    """The well-formed corpus is present."""
    assert len(GOOD) >= 4


@pytest.mark.parametrize("path", GOOD, ids=[p.stem for p in GOOD])
def test_good_file_loads_as_written(path):
    """A well-formed file loads, reports every key as tomllib read it, and round-trips."""
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    sc = sw.Scenario.load(path)
    for key, value in leaves(raw):
        assert same(value, sc[key]), key
    assert sw.Scenario.from_dict(sc.to_dict()) == sc
    assert sw.Scenario.from_dict(raw) == sc


def test_minimal_file_gets_defaults():
    """Only count and the mission are required; the rest has defaults (dt > 0, rk4 | euler, ...)."""
    sc = sw.Scenario.load(DATA / "good" / "minimal.toml")
    assert sc.count == 6
    assert sc["sim.dt"] > 0 and sc["sim.duration"] > 0
    assert sc["sim.integrator"] in ("rk4", "euler")
    assert sc["swarm.model"] == "point-mass"
    assert sc["world.g"] == pytest.approx(32.174)
    assert sc["vehicle.speed_range"] == [100.0, 300.0]
    assert sc["vehicle.u1_max_g"] == 1.5 and sc["vehicle.u2_max_g"] == 3.0
    assert sc["controller.gain"] == "equivalent" and sc["controller.switching"] == "sat"
    assert sc["obstacle"] == [] and sc["failure"] == []
    # Spawned in a seeded disc about the mission start.
    x0 = sc.initial_positions()
    assert x0.shape == (6, 2) and np.all(np.isfinite(x0))
    assert np.array_equal(x0, sc.initial_positions())


def test_spec_example_keeps_every_obstacle_kind():
    """The SPEC.md example file loads with its radar, polygon, ellipse and pop-up circle."""
    sc = sw.Scenario.load(DATA / "good" / "spec_example.toml")
    kinds = [o["kind"] for o in sc["obstacle"]]
    assert kinds == ["radar", "polygon", "ellipse", "circle"]
    obs = sc.obstacles()
    assert [o["popup"] for o in obs] == [False, False, False, True]
    # The shapes built from the file: exact distances from simple geometry.
    assert obs[0]["shape"].distance(np.array([[30000.0, 43000.0]]))[0] == pytest.approx(1500.0)
    e = obs[2]["shape"]  # semi-axes 3000 × 1000 rotated by 30°
    ux = np.array([math.cos(math.radians(30.0)), math.sin(math.radians(30.0))])
    p = np.array([70000.0, 70000.0]) + 4000.0 * ux
    assert e.distance(p[None])[0] == pytest.approx(1000.0, abs=1e-6)
    assert sc["failure"][0]["agent"] == 2


# ----------------------------------------------------------------------------------
# malformed files
# ----------------------------------------------------------------------------------
def test_there_are_enough_bad_files():
    """At least 25 malformed scenarios, each with an expectation."""
    assert len(BAD) >= 25
    for p in BAD:
        expectations(p)


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_file_names_the_file_and_the_key(path):
    """A malformed file raises ScenarioError, one line, naming the file and the key path."""
    want = expectations(path)
    with pytest.raises(sw.ScenarioError) as info:
        sw.Scenario.load(path)
    msg = str(info.value)
    assert path.name in msg, msg
    for w in want:
        assert w in msg, f"expected {w!r} in: {msg}"
    assert "\n" not in msg, msg
    assert "Traceback" not in msg and "panicked" not in msg


@pytest.mark.parametrize("path", BAD_DICT, ids=[p.stem for p in BAD_DICT])
def test_bad_dict_names_the_key(path):
    """The same problem given as a dict to from_dict names the key path too."""
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    with pytest.raises(sw.ScenarioError) as info:
        sw.Scenario.from_dict(raw, source="given.toml")
    msg = str(info.value)
    assert msg.startswith("given.toml: "), msg
    for w in expectations(path):
        assert w in msg, f"expected {w!r} in: {msg}"


def test_missing_file_is_a_scenario_error(tmp_path):
    """A path that does not exist raises ScenarioError naming it."""
    p = tmp_path / "nope.toml"
    with pytest.raises(sw.ScenarioError, match="nope.toml"):
        sw.Scenario.load(p)


def test_non_table_is_a_scenario_error():
    """from_dict of something that is not a table raises ScenarioError."""
    with pytest.raises(sw.ScenarioError):
        sw.Scenario.from_dict([1, 2, 3])


# ----------------------------------------------------------------------------------
# replace() with dotted and indexed keys
# ----------------------------------------------------------------------------------
def test_replace_dotted_key():
    """replace() with a dotted key changes that value only, and leaves the original alone."""
    sc = sw.Scenario.builtin("tracking")
    sc2 = sc.replace(**{"controller.boundary_layer": 2.0, "sim.seed": 7})
    assert sc2["controller.boundary_layer"] == 2.0 and sc2["sim.seed"] == 7
    assert sc["controller.boundary_layer"] != 2.0 or sc["sim.seed"] != 7
    assert sc2 != sc
    a, b = sc.resolved(), sc2.resolved()
    a["controller"]["boundary_layer"] = 2.0
    a["sim"]["seed"] = 7
    assert a == b


def test_replace_indexed_key():
    """replace() with obstacle[1].radius changes that obstacle's shape (distance oracle)."""
    sc = sw.Scenario.builtin("tracking")
    sc2 = sc.replace(**{"obstacle[1].radius": 900.0})
    assert sc2["obstacle"][1]["radius"] == 900.0
    assert sc2["obstacle"][0] == sc["obstacle"][0]
    c = np.asarray(sc["obstacle"][1]["center"])
    p = (c + [0.0, 2000.0])[None]
    assert sc2.obstacles()[1]["shape"].distance(p)[0] == pytest.approx(1100.0)


def test_replace_a_whole_table_and_a_new_key():
    """replace() can set a table value and add a key the scenario did not give."""
    sc = sw.Scenario.load(DATA / "good" / "minimal.toml")
    f1 = {"amplitude": 2.0, "omega": 0.5}
    sc2 = sc.replace(**{"uncertainty.f1": f1, "planner.turn_radius": 400.0})
    assert sc2["uncertainty.f1.amplitude"] == 2.0 and sc2["uncertainty.f1.omega"] == 0.5
    assert sc2["planner.turn_radius"] == 400.0


@pytest.mark.parametrize(
    ("key", "value", "expect"),
    [
        ("controller.boundary_layer", -1.0, "controller.boundary_layer"),
        ("obstacle[0].radius", -5.0, "obstacle[0].radius"),
        ("obstacle[2].kind", "hexagon", "obstacle[2].kind"),
        ("controller.boundry_layer", 2.0, "controller.boundry_layer"),
        ("sim.integrator", "rk45", "sim.integrator"),
        ("swarm.speed", 400.0, "swarm.speed"),
        ("sim.dt", "fast", "sim.dt"),
        ("failure", [{"agent": 6, "at": 1.0}], "failure[0].agent"),
    ],
)
def test_replace_revalidates(key, value, expect):
    """A bad override raises ScenarioError naming the source file and the key."""
    sc = sw.Scenario.builtin("tracking")
    with pytest.raises(sw.ScenarioError) as info:
        sc.replace(**{key: value})
    msg = str(info.value)
    assert expect in msg and "tracking" in msg, msg


@pytest.mark.parametrize("key", ["obstacle[9].radius", "sim[0].dt", "sim..dt", "sim.dt.x"])
def test_replace_bad_key_syntax(key):
    """An override key that does not exist or does not parse raises ScenarioError naming it."""
    sc = sw.Scenario.builtin("tracking")
    with pytest.raises(sw.ScenarioError) as info:
        sc.replace(**{key: 1.0})
    assert key.split(".")[0].split("[")[0] in str(info.value)


def test_getitem_reads_resolved_values():
    """sc['sim.dt'] reads a dotted key, defaults included, and returns a copy."""
    sc = sw.Scenario.builtin("tracking")
    assert sc["sim.dt"] == 0.01
    assert sc["mission.goal"] == [24000.0, 12000.0]
    g = sc["mission.goal"]
    g[0] = 0.0
    assert sc["mission.goal"] == [24000.0, 12000.0]
    with pytest.raises(KeyError):
        sc["sim.nothing"]


def test_numpy_numbers_and_arrays_are_the_values_they_hold(tmp_path):
    """Third hostile review: `sc.replace(**{"sim.seed": s})` over `np.arange(10)` was
    refused ("must be an integer, got np.int64(3)") while np.float64 passed; and a
    numpy value kept in the scenario made the saved run's JSON fail. Numpy's integer
    scalars count as integers, arrays as lists: the same scenario as the Python values,
    to_dict holds plain values, and the run saves and loads; numpy bools and
    fractional floats are still refused."""
    sc = sw.Scenario.builtin("tracking")
    keys = {"sim.duration": 1.0, "swarm.count": None, "swarm.spawn": None}
    a = sc.replace(**keys, **{"sim.seed": np.int64(3), "sim.record_every": np.int32(10),
                              "swarm.positions": np.array([[0.0, 0.0], [200.0, 0.0]])})  # fmt: skip
    b = sc.replace(**keys, **{"sim.seed": 3, "sim.record_every": 10,
                              "swarm.positions": [[0.0, 0.0], [200.0, 0.0]]})  # fmt: skip
    assert a == b and a.to_dict() == b.to_dict()
    assert type(a.to_dict()["sim"]["seed"]) is int
    assert type(a.to_dict()["swarm"]["positions"]) is list
    path = sw.simulate(a).save(tmp_path / "a.npz")
    assert sw.Result.load(path).scenario["sim"]["seed"] == 3
    for bad in (np.bool_(True), np.float64(2.5)):
        with pytest.raises(sw.ScenarioError, match="sim.seed: must be an integer"):
            sc.replace(**{"sim.seed": bad})
