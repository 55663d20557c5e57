"""Parameters that cannot silently break (issue 14 item 5; issue 12 items 4, 7, 8, 12):
everything derived from the swarm keys is checked when a scenario is loaded or
replaced, with the file and the key the user wrote; c3 defaults so that c2/c1 is the
paper's 2000; the spawn keeps δ/2; pop-ups have defaults that keep the swarm whole;
sweep grid values come out in the schema's types."""

import math
import os
import re
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc.spawn import room_needed

SCRIPT = Path(sys.executable).with_name("swarmsmc")
LN2000 = math.log(2000.0)


def tracking_without_c3(**swarm):
    d = sw.Scenario.builtin("tracking").to_dict()
    del d["swarm"]["c3"]
    d["swarm"].update(swarm)
    return sw.Scenario.from_dict(d, source="mine.toml")


def pair_distances(x):
    """Every pairwise distance, by brute force."""
    i, j = np.triu_indices(len(x), 1)
    return np.hypot(*(x[i] - x[j]).T)


# -- 12.7 / 14.5: derived parameters are checked at load, naming the user's key ---------
@pytest.mark.parametrize("delta", [300.0, 2000.0])
def test_replace_spacing_too_large_for_c3_names_the_file_and_key(delta):
    """Regression (12.7): replace(swarm.spacing=2000) was accepted and failed later
    naming `delta`, with no file. It now fails at once, as `tracking.toml:
    swarm.spacing: ...`, with the ratio exp(δ²/c3) it derived."""
    sc = sw.Scenario.builtin("tracking")
    with pytest.raises(sw.ScenarioError) as ei:
        sc.replace(**{"swarm.spacing": delta})
    msg = str(ei.value)
    assert msg.startswith("tracking.toml: swarm.spacing: δ = ")
    assert "delta" not in msg and "c2/c1" in msg
    if delta == 300.0:
        assert f"{math.exp(300.0**2 / 2000.0):.3g}" in msg  # 3.49e+19


def test_formation_error_names_the_formation_entry_and_spacing_property_never_raises():
    """Regression (12.7): a formation failed with `D[0][5]: δ = 1250 is too large`,
    raised even by `Scenario.spacing`. The load now fails at `swarm.formation[i][j]`;
    a formation that loads has a potential and a `spacing` (None) that never raise."""
    d = [[0.0, 300.0, 848.0], [300.0, 0.0, 600.0], [848.0, 600.0, 0.0]]
    base = {"swarm": {"count": 3, "model": "kinematic", "c3": 2000.0, "formation": d}}
    with pytest.raises(sw.ScenarioError, match=r"^v\.toml: swarm\.formation\[0\]\[1\]: δ_ij = 300"):
        sw.Scenario.from_dict(base, source="v.toml")
    del base["swarm"]["c3"]
    sc = sw.Scenario.from_dict(base, source="v.toml")
    assert sc.spacing is None
    c2 = sc.potential().c2_matrix
    # c3 = max δ_ij²/ln 2000: the widest pair has the paper's c2/c1 = 2000.
    assert sc["swarm.c3"] == pytest.approx(848.0**2 / LN2000, rel=1e-12)
    assert c2[0, 2] / 0.01 == pytest.approx(2000.0, rel=1e-9)


@pytest.mark.parametrize(
    ("over", "key"),
    [
        ({"swarm.c2": 0.005, "swarm.spacing": None}, "swarm.c2"),  # c2 < c1: no spacing
        ({"swarm.c2": 1e5, "swarm.spacing": None}, "swarm.c2"),  # c2/c1 = 1e7
        ({"swarm.c3": 100.0}, "swarm.spacing"),  # δ²/c3 = 100
        ({"swarm.c1": 1e250, "controller.gain": "paper"}, "swarm.c1"),  # J̄ overflows
        ({"mission.speed": 350.0}, "mission.speed"),  # above V_max = 300
        ({"mission.speed": 80.0}, "mission.speed"),  # below V_min = 100
    ],
)
def test_derived_errors_name_the_key(over, key):
    """Each derived quantity out of range is a ScenarioError at its key, at replace."""
    with pytest.raises(sw.ScenarioError, match="^tracking\\.toml: " + re.escape(key) + ": "):
        sw.Scenario.builtin("tracking").replace(**over)


def test_ratio_bound_is_inclusive_of_the_papers_and_the_builtins():
    """c2/c1 = 2000 (the paper) and 10⁶ exactly load; just above 10⁶ does not."""
    sc = sw.Scenario.builtin("tracking")
    for ratio in (2000.0, 1e6 * (1 - 1e-9)):
        sc.replace(**{"swarm.c3": 100.0**2 / math.log(ratio)})
    with pytest.raises(sw.ScenarioError, match="swarm.spacing"):
        sc.replace(**{"swarm.c3": 100.0**2 / math.log(1e6 * (1 + 1e-6))})


def test_kinematic_runs_have_no_mission_speed_bound():
    """mission.speed is checked against the speed range only for point-mass runs."""
    sw.Scenario.from_dict(
        {
            "swarm": {"count": 2, "model": "kinematic"},
            "mission": {"goal": [0.0, 0.0], "speed": 900.0},
        }
    )


# -- 14.5: the default c3 ----------------------------------------------------------------
@pytest.mark.parametrize("delta", [40.0, 100.0, 300.0, 1000.0])
def test_default_c3_keeps_the_papers_ratio(delta):
    """With spacing given and c3 left out, c3 = δ²/ln 2000: c2/c1 = 2000 (the paper's
    20/0.01) and eq. (7) gives back δ, at any spacing."""
    sc = tracking_without_c3(spacing=delta, spawn={"center": [0.0, 0.0], "radius": 2 * delta})
    assert sc["swarm.c3"] == pytest.approx(delta**2 / LN2000, rel=1e-12)
    pot = sc.potential()
    assert pot.c2 / pot.c1 == pytest.approx(2000.0, rel=1e-12)
    assert pot.equilibrium_distance == pytest.approx(delta, rel=1e-12)
    # the pair force of eq. (6) vanishes at δ (finite difference of the energy)
    x = np.array([[0.0, 0.0], [delta, 0.0]])
    h = 1e-4 * delta
    e = [pot.energy(x + [[0.0, 0.0], [s, 0.0]]) for s in (-h, h)]
    assert abs(e[1] - e[0]) / (2 * h) < 1e-5 * pot.c1 * delta  # vs the attraction c1·δ


def test_default_c3_with_no_swarm_keys_and_with_c2():
    """No spacing key: the default δ = 100 ft gets c3 = 100²/ln 2000 = 1315.6; with c2
    given, c3 stays 2000."""
    sc = sw.Scenario.from_dict({"swarm": {"count": 3, "model": "kinematic"}})
    assert sc["swarm.c3"] == pytest.approx(1e4 / LN2000) == pytest.approx(1315.633, abs=1e-3)
    sc = sw.Scenario.from_dict({"swarm": {"count": 3, "model": "kinematic", "c2": 20.0}})
    assert sc["swarm.c3"] == 2000.0


def test_large_spacing_without_c3_flies_the_tracking_field():
    """Regression (14, 'parameters'): `spacing = 300` with the old fixed c3 = 2000 gave
    c2/c1 ≈ 3.5·10¹⁹ and a broken run. Without c3 it now flies like the paper's
    potential: goal reached, no collision, the closest pair above δ/2."""
    sc = tracking_without_c3(spacing=300.0, spawn={"center": [0.0, 0.0], "radius": 450.0})
    res = sw.simulate(sc)
    assert res.reached_goal and not res.collisions
    assert np.nanmin(res.min_distances().inter_uav) > 150.0


def test_builtins_state_c3_and_popup_fields():
    """The built-ins (Figs 4-12, Table 1) do not rely on the derived defaults: each
    states c3, and each pop-up its η and ρ0, so the reproductions are unchanged."""
    for name in sw.Scenario.builtins():
        text = resources.files("swarmsmc").joinpath("scenarios", f"{name}.toml").read_text()
        d = tomllib.loads(text)
        assert "c3" in d["swarm"], name
        for o in d.get("obstacle", []):
            if "appear_at" in o:
                assert "eta" in o and "influence" in o, (name, o.get("name"))


# -- 12.8: the spawn keeps δ/2 -----------------------------------------------------------
@pytest.mark.parametrize("radius", [1.0, 20.0, 96.0])
def test_spawn_without_room_is_refused(radius):
    """Regression (12.8): radius 1 gave a 0.3 ft pair, radius 20 a 6.9 ft pair, for a
    promised δ/2 = 50 ft. A disc without room is now refused at load, naming the key
    and the radius that would do."""
    with pytest.raises(sw.ScenarioError) as ei:
        sw.Scenario.builtin("tracking").replace(**{"swarm.spawn.radius": radius})
    msg = str(ei.value)
    assert msg.startswith("tracking.toml: swarm.spawn.radius: no room for 6 UAVs at least 50 ft")
    assert f"at least {math.ceil(room_needed(6, 50.0))} ft" in msg


@pytest.mark.parametrize(
    ("n", "delta", "radius"),
    [
        (6, 100.0, 97.0),
        (6, 100.0, 150.0),
        (40, 100.0, None),
        (400, 100.0, None),
        (50, 60.0, 300.0),
        (1000, 100.0, math.ceil(room_needed(1000, 50.0))),  # the tightest disc accepted
    ],
)
def test_spawn_keeps_half_the_spacing(n, delta, radius):
    """Every pair of a spawn, checked by brute force over seeds, is at least δ/2 apart
    and inside the disc; with no radius given, a large swarm gets a wider disc."""
    spawn = (
        {"center": [10.0, -5.0]} if radius is None else {"center": [10.0, -5.0], "radius": radius}
    )
    base = {"swarm": {"count": n, "model": "kinematic", "spacing": delta, "spawn": spawn}}
    r = radius if radius is not None else max(300.0, room_needed(n, delta / 2, 0.2))
    for seed in range(5):
        sc = sw.Scenario.from_dict({**base, "sim": {"seed": seed}})
        x = sc.initial_positions()
        assert x.shape == (n, 2)
        assert pair_distances(x).min() >= delta / 2
        assert np.hypot(*(x - [10.0, -5.0]).T).max() <= r * (1 + 1e-12)
    if radius is None and n == 400:
        assert r > 300.0  # widened: 300 ft has no room for 400 UAVs 50 ft apart


def test_formation_spawn_keeps_half_the_smallest_pair():
    """A formation's spawn keeps half its smallest δ_ij."""
    d = [[0.0, 80.0, 200.0], [80.0, 0.0, 150.0], [200.0, 150.0, 0.0]]
    for seed in range(10):
        sc = sw.Scenario.from_dict(
            {
                "sim": {"seed": seed},
                "swarm": {
                    "count": 3,
                    "model": "kinematic",
                    "formation": d,
                    "spawn": {"radius": 60.0},
                },
            }
        )
        assert pair_distances(sc.initial_positions()).min() >= 40.0


# -- 12.4: pop-up defaults ----------------------------------------------------------------
def popup_line(seed, **popup):
    ob = {"kind": "circle", "center": [30000.0, 0.0], "radius": 700.0, "appear_at": 130.0}
    return sw.Scenario.from_dict(
        {
            "sim": {"duration": 300.0, "seed": seed},
            "swarm": {
                "count": 6,
                "spawn": {"center": [0.0, 0.0], "radius": 200.0},
                "spacing": 100.0,
                "c3": 2000.0,
            },
            "mission": {"start": [0.0, 0.0], "goal": [50000.0, 0.0], "speed": 200.0},
            "obstacle": [
                {**ob, **popup},
                {"kind": "circle", "center": [9000.0, 3000.0], "radius": 500.0},
            ],
        }
    )


def test_popups_get_their_own_defaults():
    """A pop-up without eta/influence takes popup_eta = 3e9 and popup_influence = 600;
    a known obstacle keeps eta = 1e9 and influence = 400."""
    obs = popup_line(0).obstacles()
    assert (obs[0]["eta"], obs[0]["influence"]) == (3.0e9, 600.0)
    assert (obs[1]["eta"], obs[1]["influence"]) == (1.0e9, 400.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_popup_on_the_route_keeps_the_swarm_whole_with_the_defaults(seed):
    """Regression (12.4): with the default η and ρ0 a pop-up appearing 4000 ft ahead
    split the swarm and brought two UAVs within 3 ft (seeds 0-5). With the pop-up
    defaults every pair stays above a quarter of the spacing."""
    res = sw.simulate(popup_line(seed))
    assert res.reached_goal and not res.collisions
    assert np.nanmin(res.min_distances().inter_uav) > 25.0


# -- 12.7 (sweep) and 12.12 ----------------------------------------------------------------
def test_sweep_with_a_bad_derived_grid_value_exits_2_before_running(tmp_path):
    """Regression (12.7): `sweep tracking --seeds 2 --set swarm.spacing=100,2000` ran
    and exited 1. The up-front grid check now refuses it: exit 2, one line naming
    swarm.spacing, no CSV written."""
    cmd = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "swarmsmc.cli"]
    proc = subprocess.run(
        [*cmd, "sweep", "tracking", "--seeds", "2", "--set", "swarm.spacing=100,2000",
         "--out", "s.csv", "--no-progress"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120,
        env=dict(os.environ, MPLBACKEND="Agg", PYTHONIOENCODING="utf-8"),
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "tracking.toml: swarm.spacing: δ = 2000" in lines[0]
    assert not (tmp_path / "s.csv").exists()


def test_sweep_grid_values_take_the_schema_types(tmp_path):
    """Regression (12.12): `--set controller.boundary_layer=1,5` gave ints in the CSV,
    the API's [1.0, 5.0] floats. Both now give floats, and the CSV reads back floats."""
    from swarmsmc.sweep._engine import _points
    from swarmsmc.sweep.cli import parse_grid

    sc = sw.Scenario.builtin("tracking").replace(**{"sim.duration": 1.0})
    cli_grid = parse_grid(["controller.boundary_layer=1,5", "sim.record_every=5.0"])
    _, pts = _points(cli_grid)
    _, api_pts = _points({"controller.boundary_layer": [1.0, 5.0], "sim.record_every": [5]})
    assert pts == api_pts
    for p in pts:
        assert type(p["controller.boundary_layer"]) is float
        assert type(p["sim.record_every"]) is int
    table = sw.sweep(sc, seeds=1, grid=cli_grid, executor=None, workers=1)
    out = table.to_csv(tmp_path / "s.csv")
    back = sw.SweepTable.read_csv(out)
    assert [r["controller.boundary_layer"] for r in back.to_records()] == [1.0, 5.0]
    assert all(type(r["controller.boundary_layer"]) is float for r in back.to_records())
    assert "1.0" in out.read_text()
