"""The scenario schema of `world.dimension = 3` (SPEC "Three dimensions", issue 27):
[x, y, z] points, the 3-D-only keys and their defaults and bounds, the 3-D obstacle
kinds, the features refused in 3-D, the seeded spawn in a ball, the default 3-D world
box, and that a 2-D scenario resolves as it did (no 3-D key in it). The malformed 3-D
files are in tests/data/bad (dim*.toml, checked by test_scenario.py)."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc.scenario import SCHEMA, SCHEMA3, schema_markdown

DATA = Path(__file__).resolve().parents[1] / "data"
REFUSED = "not available with world.dimension = 3 (yet); see docs/3d.md"


def base3(**extra):
    """A small 3-D scenario dict, with `extra` top-level tables merged in."""
    d = {
        "name": "small3d",
        "world": {"dimension": 3},
        "swarm": {"count": 4, "spawn": {"center": [0.0, 0.0, 1000.0], "radius": 300.0}},
        "mission": {"start": [0.0, 0.0, 1000.0], "goal": [20000.0, 0.0, 1500.0]},
        "obstacle": [
            {"kind": "sphere", "center": [8000.0, 0.0, 1200.0], "radius": 800.0},
            {
                "kind": "prism",
                "shape": {
                    "kind": "polygon",
                    "vertices": [[12000.0, -2000.0], [14000.0, -2000.0], [14000.0, 2000.0]],
                },
                "floor": 0.0,
                "ceiling": 2200.0,
            },
            {
                "kind": "cylinder",
                "center": [16000.0, 3000.0],
                "radius": 500.0,
                "floor": 0.0,
                "ceiling": 3000.0,
            },
            {
                "kind": "cuboid",
                "center": [5000.0, -3000.0, 500.0],
                "size": [1000.0, 400.0, 1000.0],
                "angle_deg": 30.0,
            },
            {
                "kind": "radar",
                "center": [10000.0, 5000.0, 0.0],
                "radius": 1000.0,
                "danger_radius": 3000.0,
            },
        ],
    }
    for k, v in extra.items():
        if isinstance(v, dict) and isinstance(d.get(k), dict):
            d[k] = {**d[k], **v}
        else:
            d[k] = v
    return d


def load3(**extra):
    return sw.Scenario.from_dict(base3(**extra), source="s3.toml")


def error(d):
    with pytest.raises(sw.ScenarioError) as info:
        sw.Scenario.from_dict(d, source="s3.toml")
    return str(info.value)


# ----------------------------------------------------------------------------------
# the resolved form
# ----------------------------------------------------------------------------------
def test_three_d_defaults_are_filled():
    """A 3-D scenario resolves with dimension 3 and every 3-D key at its default."""
    sc = load3()
    r = sc.resolved()
    assert sc.dimension == 3 and r["world"]["dimension"] == 3
    assert r["vehicle"]["u3_max_g"] == 2.0
    assert r["vehicle"]["flight_path_deg"] == [-20.0, 20.0]
    assert r["swarm"]["flight_path_deg"] == 0.0
    assert r["planner"]["max_climb_deg"] == 10.0
    assert r["uncertainty"]["f3"] == {"amplitude": 0.1, "omega": 0.2, "phase": 0.0}
    assert r["uncertainty"]["f3"] == r["uncertainty"]["f1"]
    assert r["event"] == [] and r["zone"] == []
    kinds = [o["kind"] for o in r["obstacle"]]
    assert kinds == ["sphere", "prism", "cylinder", "cuboid", "radar"]
    assert r["obstacle"][1]["shape"]["kind"] == "polygon"
    assert r["obstacle"][3]["angle_deg"] == 30.0


def test_three_d_round_trips():
    """from_dict(to_dict()) and from_dict(resolved()) give the same 3-D scenario."""
    sc = load3()
    assert sw.Scenario.from_dict(sc.to_dict()) == sc
    assert sw.Scenario.from_dict(sc.resolved()) == sc
    assert sc.to_dict()["world"] == {"dimension": 3}


def test_two_d_gains_only_the_dimension():
    """A 2-D scenario's resolved dict has world.dimension = 2 and no 3-D-only key; its
    given dict (to_dict, what results and hashes keep) is unchanged."""
    sc = sw.Scenario.load(DATA / "good" / "minimal.toml")
    r = sc.resolved()
    assert sc.dimension == 2 and r["world"]["dimension"] == 2
    assert "u3_max_g" not in r["vehicle"] and "flight_path_deg" not in r["vehicle"]
    assert "flight_path_deg" not in r["swarm"] and "max_climb_deg" not in r["planner"]
    assert set(r["uncertainty"]) == {"f1", "f2"}
    assert "world" not in sc.to_dict()
    assert sc.initial_positions().shape == (6, 2)
    assert sw.Scenario.from_dict({**sc.to_dict(), "world": {"dimension": 2}}) == sc


def test_dimension_values():
    """world.dimension is 2 or 3 (an integral float is taken); anything else is named."""
    assert load3(world={"dimension": 3.0}).dimension == 3
    # 10**400 (found by test_properties) once raised OverflowError converting to float.
    for bad in (4, 1, 2.5, True, "3", 10**400, -(10**400), float("inf"), float("nan")):
        d = base3(world={"dimension": bad})
        msg = error(d)
        assert msg.startswith("s3.toml: world.dimension: must be 2 or 3"), msg


# ----------------------------------------------------------------------------------
# points, 3-D-only keys and refused features
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("mission.start", [0.0, 0.0]),
        ("mission.goal", [1.0, 2.0]),
        ("swarm.spawn.center", [0.0, 0.0]),
        ("obstacle[0].center", [8000.0, 0.0]),
        ("obstacle[3].center", [5000.0, -3000.0]),
        ("obstacle[4].center", [10000.0, 5000.0]),
        ("obstacle[0].velocity", [1.0, 0.0]),
    ],
)
def test_pairs_are_refused_in_three_d(key, value):
    """A 2-element point in 3-D names its key and what 3-D wants."""
    sc = load3()
    with pytest.raises(sw.ScenarioError) as info:
        sc.replace(**{key: value})
    assert f": {key}: world.dimension = 3 wants [x, y, z]" in str(info.value)


def test_positions_are_used_as_given():
    """swarm.positions rows are [x, y, z] and come back as given, (N, 3)."""
    pos = [[0.0, 0.0, 900.0], [150.0, 0.0, 1000.0], [0.0, 150.0, 1100.0]]
    d = base3()
    d["swarm"] = {"positions": pos}
    sc = sw.Scenario.from_dict(d)
    np.testing.assert_array_equal(sc.initial_positions(), pos)
    d["swarm"] = {"positions": [[0.0, 0.0, 900.0], [150.0, 0.0]]}
    assert "swarm.positions[1]: world.dimension = 3 wants [x, y, z]" in error(d)


@pytest.mark.parametrize(
    ("table", "value", "key"),
    [
        ("vehicle", {"u3_max_g": 2.0}, "vehicle.u3_max_g"),
        ("vehicle", {"flight_path_deg": [-20.0, 20.0]}, "vehicle.flight_path_deg"),
        ("uncertainty", {"f3": {"amplitude": 0.1}}, "uncertainty.f3"),
        ("planner", {"max_climb_deg": 5.0}, "planner.max_climb_deg"),
        ("swarm", {"flight_path_deg": 0.0}, "swarm.flight_path_deg"),
    ],
)
def test_three_d_keys_are_refused_in_two_d(table, value, key):
    """Each 3-D-only key is an error in a 2-D world, and accepted in 3-D."""
    d = sw.Scenario.load(DATA / "good" / "minimal.toml").to_dict()
    d[table] = {**d.get(table, {}), **value}
    assert f"s3.toml: {key}: only with world.dimension = 3" in error(d)
    sc = load3(**{table: value})
    leaf = key.split(".")[-1]
    assert sc[key] == (value[leaf] if leaf != "f3" else sc["uncertainty.f3"])


@pytest.mark.parametrize("kind", ["sphere", "cuboid", "cylinder", "prism"])
def test_three_d_kinds_are_refused_in_two_d(kind):
    d = sw.Scenario.load(DATA / "good" / "minimal.toml").to_dict()
    d["obstacle"] = [{"kind": kind}]
    assert f"obstacle[0].kind: {kind!r} only with world.dimension = 3" in error(d)


@pytest.mark.parametrize("kind", ["circle", "polygon", "ellipse"])
def test_two_d_kinds_are_refused_in_three_d(kind):
    d = base3(obstacle=[{"kind": kind, "center": [1.0, 2.0], "radius": 3.0}])
    msg = error(d)
    assert (
        "obstacle[0].kind: " in msg
        and 'in 3-D, give it a floor and ceiling as kind = "prism"' in msg
    )


REFUSALS = [
    ({"event": [{"at": 1.0, "kind": "sensing", "range": 5000.0}]}, "event[0].kind"),
    (
        {"zone": [{"effect": "jamming", "kind": "circle", "center": [0.0, 0.0], "radius": 9.0}]},
        "zone",
    ),
    ({"sensing": {"range": 5000.0}}, "sensing.range"),
    ({"sensing": {"position_noise": 3.0}}, "sensing.position_noise"),
    ({"communication": {"sgc": "consensus"}}, "communication.sgc"),
    ({"communication": {"latency": 0.5}}, "communication.latency"),
    ({"safety": {"filter": "cbf"}}, "safety.filter"),
]


@pytest.mark.parametrize(("extra", "key"), REFUSALS, ids=[k for _, k in REFUSALS])
def test_features_not_in_three_d_are_refused(extra, key):
    """Each is refused in 3-D naming the key, and accepted by the same 2-D scenario."""
    assert error(base3(**extra)).startswith(f"s3.toml: {key}: {REFUSED}")
    d2 = {"swarm": {"count": 4}, "mission": {"start": [0.0, 0.0], "goal": [20000.0, 0.0]}}
    sw.Scenario.from_dict({**d2, **copy.deepcopy(extra)})


def test_formation_slots_are_refused_in_three_d():
    d = base3()
    d["swarm"] = {"count": 2, "formation_slots": [[0.0, 100.0], [0.0, -100.0]]}
    assert error(d) == f"s3.toml: swarm.formation_slots: {REFUSED}"


def test_defaults_of_refused_tables_are_accepted():
    """[sensing], [communication] and [safety] at their defaults, and empty [[event]] and
    [[zone]], load in 3-D; so does [[failure]]."""
    sc = load3(
        sensing={"position_noise": 0.0},
        communication={"sgc": "exact"},
        safety={"filter": "none", "gain": 3.0},
        event=[],
        zone=[],
        failure=[{"agent": 1, "at": 10.0}],
    )
    assert sc["failure"] == [{"agent": 1, "at": 10.0}]
    assert "failure[0].agent" in error(base3(failure=[{"agent": 4, "at": 1.0}]))


@pytest.mark.parametrize("model", ["point-mass", "kinematic", "double-integrator"])
def test_every_model_loads_in_three_d(model):
    extra = {"model": model, "speed": 0.0} if model == "double-integrator" else {"model": model}
    sc = load3(swarm={**base3()["swarm"], **extra})
    veh = sc["vehicle"]
    if model == "double-integrator":
        assert veh["u3_max_g"] is None and veh["flight_path_deg"] is None
    else:
        assert veh["u3_max_g"] == 2.0 and veh["flight_path_deg"] == [-20.0, 20.0]


# ----------------------------------------------------------------------------------
# bounds of the 3-D keys
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("extra", "key", "text"),
    [
        ({"vehicle": {"u3_max_g": 0.0}}, "vehicle.u3_max_g", "must be > 0"),
        ({"vehicle": {"flight_path_deg": [-10.0, -1.0]}}, "vehicle.flight_path_deg", "< 0 <"),
        ({"vehicle": {"flight_path_deg": [-80.0, 10.0]}}, "vehicle.flight_path_deg", "-80 <"),
        ({"vehicle": {"flight_path_deg": [-10.0]}}, "vehicle.flight_path_deg", "pair"),
        ({"planner": {"max_climb_deg": 0.0}}, "planner.max_climb_deg", "must be > 0"),
        ({"planner": {"max_climb_deg": 20.0}}, "planner.max_climb_deg", "must be < 20"),
        (
            {"vehicle": {"flight_path_deg": [-5.0, 30.0]}, "planner": {"max_climb_deg": 6.0}},
            "planner.max_climb_deg",
            "must be < 5",
        ),
        ({"uncertainty": {"f3": {"amplitude": 2e6}}}, "uncertainty.f3.amplitude", "<= 1e+06"),
        ({"uncertainty": {"f3": {"omega": "x"}}}, "uncertainty.f3.omega", "number"),
    ],
)
def test_three_d_key_bounds(extra, key, text):
    msg = error(base3(**extra))
    assert f"s3.toml: {key}: " in msg and text in msg, msg


def test_climb_and_initial_gamma_within_the_vehicle_limits():
    sc = load3(vehicle={"flight_path_deg": [-5.0, 30.0]}, planner={"max_climb_deg": 4.9})
    assert sc["planner.max_climb_deg"] == 4.9
    swarm = {**base3()["swarm"], "flight_path_deg": 30.0}
    lim = {"vehicle": {"flight_path_deg": [-5.0, 30.0]}, "planner": {"max_climb_deg": 4.0}}
    assert load3(swarm=swarm, **lim)["swarm.flight_path_deg"] == 30.0
    swarm["flight_path_deg"] = 30.5
    msg = error(base3(swarm=swarm, **lim))
    assert "swarm.flight_path_deg: must be within vehicle.flight_path_deg" in msg


def test_prism_footprint_is_checked_as_the_two_d_obstacle():
    """A prism's polygon gets the 2-D obstacle's own message, under obstacle[i].shape."""
    bowtie = [[0.0, 0.0], [1000.0, 1000.0], [1000.0, 0.0], [0.0, 1000.0]]
    d2 = {
        "swarm": {"count": 4},
        "mission": {"start": [-5000.0, 0.0], "goal": [20000.0, 0.0]},
        "obstacle": [{"kind": "polygon", "vertices": bowtie}],
    }
    with pytest.raises(sw.ScenarioError) as info:
        sw.Scenario.from_dict(d2, source="s3.toml")
    two_d = str(info.value).split("obstacle[0].vertices: ", 1)[1]
    prism = {"kind": "prism", "shape": {"kind": "polygon", "vertices": bowtie}}
    msg = error(base3(obstacle=[{**prism, "floor": 0.0, "ceiling": 10.0}]))
    assert msg == f"s3.toml: obstacle[0].shape.vertices: {two_d}"
    bad_key = {"kind": "circle", "center": [0.0, 0.0], "radius": 5.0, "raduis": 1.0}
    msg = error(base3(obstacle=[{**prism, "shape": bad_key, "floor": 0.0, "ceiling": 1.0}]))
    assert "obstacle[0].shape.raduis: unknown key (did you mean 'radius'?)" in msg
    msg = error(base3(obstacle=[{**prism, "floor": 0.0}]))
    assert "obstacle[0].ceiling: is required" in msg


def test_world_bounds_in_three_d():
    b = [[-1000.0, -9000.0, 0.0], [30000.0, 9000.0, 6000.0]]
    np.testing.assert_array_equal(load3(world={"dimension": 3, "bounds": b}).bounds(), b)
    b[1][2] = -1.0
    assert "world.bounds: must be [[xmin, ymin, zmin], [xmax, ymax, zmax]]" in error(
        base3(world={"dimension": 3, "bounds": b})
    )


def test_default_bounds_are_the_box_and_margin_from_the_ground():
    """x and y: the 2-D box and margin; z: from min(0, lowest point) to the top + margin."""
    sc = load3(obstacle=[{"kind": "sphere", "center": [8000.0, 0.0, 1200.0], "radius": 800.0}])
    x0 = sc.initial_positions()
    pts = np.vstack([x0, [[0.0, 0.0, 1000.0], [20000.0, 0.0, 1500.0]], [[7200, -800, 400]]])
    pts = np.vstack([pts, [[8800.0, 800.0, 2000.0]]])
    lo, hi = pts.min(0), pts.max(0)
    margin = max(2000.0, 0.1 * float((hi - lo).max()))
    want = [[lo[0] - margin, lo[1] - margin, 0.0], [hi[0] + margin, hi[1] + margin, 2000 + margin]]
    np.testing.assert_allclose(sc.bounds(), want)
    low = load3(obstacle=[{"kind": "sphere", "center": [8000.0, 0.0, -500.0], "radius": 800.0}])
    assert low.bounds()[0][2] == -1300.0


# ----------------------------------------------------------------------------------
# the spawn in a ball, and the obstacles' shapes
# ----------------------------------------------------------------------------------
def test_spawn_is_seeded_in_the_ball_and_keeps_its_spacing():
    sc = load3()
    x0 = sc.initial_positions()
    assert x0.shape == (4, 3)
    assert np.all(np.linalg.norm(x0 - [0.0, 0.0, 1000.0], axis=1) <= 300.0)
    np.testing.assert_array_equal(x0, load3().initial_positions())
    assert not np.array_equal(x0, load3(sim={"seed": 1}).initial_positions())
    big = load3(swarm={"count": 300, "spacing": 100.0})
    x = big.initial_positions()
    gaps = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(len(x)) * 1e9
    assert gaps.min() >= 50.0
    assert np.ptp(x[:, 2]) > 300.0  # a ball, not a disc


def test_spawn_is_uniform_in_the_ball():
    """(r/R)³ is uniform on [0, 1] and directions average to zero (2000 UAVs, δ = 1 ft)."""
    spawn = {"center": [0.0, 0.0, 5000.0], "radius": 1000.0}
    swarm = {"model": "kinematic", "count": 2000, "spacing": 1.0, "spawn": spawn}
    x = load3(swarm=swarm).initial_positions() - [0.0, 0.0, 5000.0]
    u = np.sort((np.linalg.norm(x, axis=1) / 1000.0) ** 3)
    ks = np.max(np.abs(u - (np.arange(1, len(u) + 1) / len(u))))
    assert ks < 1.63 / math.sqrt(len(u))  # Kolmogorov-Smirnov at 1%
    assert np.all(np.abs(x.mean(axis=0)) < 4 * 1000.0 / math.sqrt(5 * len(u)))


def test_spawn_ball_without_room_is_refused():
    msg = error(base3(swarm={"count": 50, "spacing": 100.0, "spawn": {"radius": 60.0}}))
    assert "swarm.spawn.radius: no room for 50 UAVs" in msg and "ball of radius 60 ft" in msg


def test_obstacles_are_three_d_shapes():
    obs = load3().obstacles()
    kinds = [type(o["shape"]).__name__ for o in obs]
    assert kinds == ["Sphere", "Prism", "Cylinder", "Cuboid", "Sphere"]
    cub = obs[3]["shape"]
    assert cub.size == (1000.0, 400.0, 1000.0) and cub.angle_deg == 30.0
    assert isinstance(obs[1]["shape"].shape, sw.Polygon)
    danger = obs[4]["danger"]
    assert isinstance(danger, sw.Sphere) and danger.radius == 3000.0
    assert danger.center == (10000.0, 5000.0, 0.0)
    assert obs[0]["shape"].distance([8000.0, 0.0, 3000.0]) == pytest.approx(1000.0)
    assert all(o["danger"] is None for o in obs[:4])


def test_waypoint_inside_a_three_d_obstacle_is_refused():
    m = {**base3()["mission"], "waypoints": [[16000.0, 3000.0, 2900.0]]}
    assert "mission.waypoints[0]: [16000.0, 3000.0, 2900.0] is inside obstacle[2]" in error(
        base3(mission=m)
    )
    m["waypoints"] = [[16000.0, 3000.0, 3100.0]]  # above the cylinder's ceiling
    assert load3(mission=m)["mission.waypoints"] == [[16000.0, 3000.0, 3100.0]]


def test_paper_gain_bound_in_three_d():
    """gain = "paper" loads in 3-D; an attraction that overflows the bound is named."""
    assert load3(controller={"gain": "paper"})["controller.gain"] == "paper"
    swarm = {**base3()["swarm"], "c1": 1e200, "c3": 1e4}
    msg = error(base3(controller={"gain": "paper"}, swarm=swarm))
    assert "swarm.c1: " in msg, msg


def test_replace_on_a_three_d_scenario():
    sc = load3().replace(**{"obstacle[0].radius": 900.0, "mission.goal": [1.0, 2.0, 3.0]})
    assert sc["obstacle"][0]["radius"] == 900.0 and sc["mission.goal"] == [1.0, 2.0, 3.0]
    assert sc.dimension == 3


# ----------------------------------------------------------------------------------
# the reference
# ----------------------------------------------------------------------------------
def test_reference_lists_the_three_d_keys():
    """Every 3-D-only key is in docs/scenario.md, marked 3-D only, with its default."""
    text = schema_markdown()
    rows = {
        line.split("|")[1].strip(): line for line in text.splitlines() if line.startswith("| `")
    }
    for table, spec in SCHEMA3.items():
        fields = getattr(spec, "fields", None)
        if not isinstance(fields, dict):
            continue
        for k in set(fields) - set(SCHEMA[table].fields):
            raise AssertionError(f"{table}.{k} is only in SCHEMA3")
    for key, default in [
        ("vehicle.u3_max_g", "—"),
        ("vehicle.flight_path_deg", "—"),
        ("planner.max_climb_deg", "10.0"),
        ("swarm.flight_path_deg", "0.0"),
    ]:
        row = rows[f"`{key}`"]
        assert "**3-D only**" in row and f"| {default} |" in row, row
    assert "## `[uncertainty.f3]` (3-D only)" in text
    for kind in ("sphere", "cuboid", "cylinder", "prism", "radar"):
        assert f'`kind = "{kind}"` (3-D):' in text
    assert "## Three dimensions" in text
    assert "`[[event]]` of kinds `sensing`, `communication` and `safety`, `[[zone]]`" in text
