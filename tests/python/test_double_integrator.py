"""swarm.model = "double-integrator" (issue 14, item 3): ẍ = u + f, ‖u‖ ≤ a_max,
‖ẋ‖ ≤ v_max, under the sliding surface of eq. (15) with the law in the inertial frame,
and the built-in `hover` scenario.

Oracles: the closed-form motion under a held acceleration (x + v·dt + u·dt²/2), the
equilibrium spacing of eq. (6) (√(c3·ln(c2/c1)), computed here from c1 and c2), the
sliding-mode property that the boundary layer |s_k| ≤ Φ is invariant once reached when
the law feeds d/dt ∇J forward and u0 > f̄ (eqs. 15–24), and the limits the issue asks for.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import swarmsmc as sw


@pytest.fixture(scope="module")
def hover():
    sc = sw.Scenario.builtin("hover")
    return sc, sw.simulate(sc)


def _a_max(sc) -> float:
    return sc["vehicle.accel_max_g"] * sc.g


def test_hover_arrives_and_holds_at_the_goal(hover):
    """Guards arrival and the hold: one "goal" event, the run goes on to the duration,
    and the SGC stays within 5 ft of the goal while the vehicles come to rest."""
    sc, res = hover
    goals = [e for e in res.events if e.kind == "goal"]
    assert len(goals) == 1
    assert res.t[-1] == pytest.approx(sc["sim.duration"])
    late = res.t > goals[0].t + 150.0
    assert late.sum() > 100
    err = np.hypot(*(res.sgc[late] - np.asarray(sc["mission.goal"])).T)
    assert err.max() < 5.0, err.max()
    assert res.speeds[late].max() < 1.0  # hovering: a fixed wing could not
    assert not res.collisions


def test_hover_keeps_its_limits(hover):
    """Guards ‖u‖ ≤ a_max (a disc, not the point mass's box) and 0 ≤ V ≤ v_max at every
    recorded frame, and that the summary reports the double integrator's own limits."""
    sc, res = hover
    a_max = _a_max(sc)
    lo, hi = sc["vehicle.speed_range"]
    u = np.hypot(res.controls[..., 0], res.controls[..., 1])
    assert u.max() <= a_max * (1 + 1e-12)
    assert res.speeds.min() >= lo and res.speeds.max() <= hi * (1 + 1e-12)
    v = np.hypot(res.velocities[..., 0], res.velocities[..., 1])
    np.testing.assert_allclose(v, res.speeds, rtol=1e-9, atol=1e-9)
    text = res.summary()
    assert "‖u‖" in text and "|u2|" not in text


def test_motion_is_the_closed_form_of_a_held_acceleration():
    """Guards the integration: with f = 0, each step is x + v·dt + u·dt²/2 and
    v + u·dt exactly (RK4 is exact for a constant acceleration), in the inertial frame."""
    sc = sw.Scenario.builtin("hover").replace(
        **{
            "swarm.count": 1,
            "swarm.spawn": None,
            "swarm.positions": [[0.0, 0.0]],
            "uncertainty.f1.amplitude": 0.0,
            "uncertainty.f2.amplitude": 0.0,
            "sim.duration": 40.0,
            "sim.record_every": 1,
        }
    )
    res = sw.simulate(sc)
    dt = sc["sim.dt"]
    x, v, u = res.positions[:, 0], res.velocities[:, 0], res.controls[:, 0]
    assert np.hypot(*v.T).max() < sc["vehicle.speed_range"][1]  # the cap never acts
    np.testing.assert_allclose(x[1:], x[:-1] + v[:-1] * dt + 0.5 * u[:-1] * dt**2, atol=1e-8)
    np.testing.assert_allclose(v[1:], v[:-1] + u[:-1] * dt, atol=1e-9)
    assert np.abs(u).max() > 1.0  # it did accelerate


def test_the_boundary_layer_is_invariant_once_reached(hover):
    """Guards the law: ṡ = −u0·σ(s) + f with u0 = f̄ + ε > f̄ holds only if the surface
    and the exact feed-forward are right; then every |s_k| stays ≤ Φ once inside, as
    long as ẋ_cmd is continuous. It is, because the virtual target brakes to a stop at
    the path's end (once it stopped at once: ẋ_cmd dropped by the mission speed and s
    left the layer for 7 s), so the bound holds to the end of the run."""
    sc, res = hover
    phi = sc["controller.boundary_layer"]
    u = np.hypot(res.controls[..., 0], res.controls[..., 1])
    assert u.max() < _a_max(sc)  # never saturated: the theorem applies
    worst = np.abs(res.sliding).max(axis=(1, 2))
    first = int(np.argmax(worst <= phi))
    assert worst[first] <= phi and res.t[first] < 30.0
    assert worst[first:].max() <= phi * (1 + 1e-9)


def test_the_target_ramps_up_and_brakes_to_a_stop_at_the_goal(hover):
    """Guards the speed ramp: the reference starts from rest, speeds up and slows at
    a_max/4 (closed form: V/a seconds each way) and stops at the path's end, the goal."""
    sc, res = hover
    ref, t = res.reference, res.t
    speed = np.hypot(*np.diff(ref, axis=0).T) / np.diff(t)
    a = 0.25 * _a_max(sc)
    v = sc["mission.speed"]
    assert np.abs(np.diff(speed)).max() <= a * (t[1] - t[0]) * (1 + 1e-6) + 1e-9
    # It starts from rest (the vehicles do) and speeds up at a.
    assert speed[0] <= a * (t[1] - t[0]) * (1 + 1e-6)
    assert np.flatnonzero(speed >= v * (1 - 1e-3))[0] * (t[1] - t[0]) == pytest.approx(
        v / a, abs=2 * (t[1] - t[0])
    )
    stop = int(np.flatnonzero(speed > 0)[-1]) + 1
    np.testing.assert_allclose(ref[stop], sc["mission.goal"], atol=1e-6)
    start = int(np.flatnonzero(speed >= v * (1 - 1e-3))[-1])  # the last frame at speed
    assert t[stop] - t[start] == pytest.approx(v / a, abs=2 * (t[1] - t[0]))


def test_a_pair_settles_at_the_spacing_of_eq_6_and_hovers():
    """Guards the swarm term on the surface: sliding, ẋ_i = ẋ_cmd − ∇_i J, so two
    vehicles hovering at the goal sit √(c3·ln(c2/c1)) apart."""
    c1, c2, c3 = 0.01, 1.5, 2000.0
    sc = sw.Scenario.builtin("hover").replace(
        **{
            "swarm.count": 2,
            "swarm.spawn": None,
            "swarm.positions": [[0.0, 0.0], [40.0, 30.0]],
            "swarm.spacing": None,
            "swarm.c3": c3,
            "swarm.c2": c2,
            "swarm.c1": c1,
            "mission.waypoints": None,
            "mission.goal": [3000.0, 0.0],
            "obstacle": [],
            "sim.duration": 400.0,
        }
    )
    res = sw.simulate(sc)
    d = np.hypot(*(res.positions[-1, 0] - res.positions[-1, 1]))
    assert d == pytest.approx(math.sqrt(c3 * math.log(c2 / c1)), rel=1e-3)
    assert res.speeds[-1].max() < 0.5


def test_same_seed_gives_identical_arrays(hover):
    """Guards determinism of the new model."""
    sc, res = hover
    again = sw.simulate(sc)
    for k in ("positions", "velocities", "controls", "sliding", "speeds", "headings"):
        assert np.array_equal(getattr(res, k), getattr(again, k)), k


@pytest.mark.parametrize(
    ("over", "key"),
    [
        ({"vehicle.speed_range": [10.0, 50.0]}, "vehicle.speed_range"),
        ({"vehicle.u1_max_g": 1.0}, "vehicle.u1_max_g"),
        ({"vehicle.u2_max_g": 1.0}, "vehicle.u2_max_g"),
        ({"mission.loiter_radius": 2000.0}, "mission.loiter_radius"),
        ({"mission.speed": 60.0}, "mission.speed"),
        ({"swarm.speed": 51.0}, "swarm.speed"),
        ({"vehicle.accel_max_g": 0.0}, "vehicle.accel_max_g"),
    ],
)
def test_bad_double_integrator_input_names_the_key(over, key):
    """Guards load-time errors: keys of the other model, a speed range that cannot
    hover, a target or a start faster than v_max."""
    with pytest.raises(sw.ScenarioError, match=key.replace(".", r"\.")):
        sw.Scenario.builtin("hover").replace(**over)


def test_a_point_mass_scenario_refuses_the_double_integrators_key():
    """Guards against a silently ignored key: accel_max_g does nothing for eq. (10)."""
    with pytest.raises(sw.ScenarioError, match=r"vehicle\.accel_max_g"):
        sw.Scenario.builtin("tracking").replace(**{"vehicle.accel_max_g": 1.0})


def test_environments_take_a_double_integrator():
    """Guards the envs on the new model: Gymnasium's and PettingZoo's checkers pass."""
    pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env
    from pettingzoo.test import parallel_api_test
    from swarmsmc.envs import SwarmEnv, SwarmParallelEnv

    sc = sw.Scenario.builtin("hover").replace(**{"sim.duration": 5.0})
    check_env(SwarmEnv(sc, action="raw"), skip_render_check=True)
    parallel_api_test(SwarmParallelEnv(sc), num_cycles=50)


def test_raw_action_is_inertial_for_a_double_integrator():
    """Guards action="raw": (0, 1) is a_max along +y whatever the heading (no T(ψ)), so
    vehicles at rest heading along the path's first leg (+x) gain speed along +y."""
    pytest.importorskip("gymnasium")
    from swarmsmc.envs import SwarmEnv

    sc = sw.Scenario.builtin("hover").replace(**{"sim.duration": 10.0, "obstacle": []})
    env = SwarmEnv(sc, action="raw", control="sgc")
    env.reset()
    for _ in range(20):
        env.step(np.array([0.0, 1.0], np.float32))
    h = env._batch.headings()[0]
    assert np.all(np.abs(h - np.pi / 2) < 0.2), h


def test_a_relocation_while_hovering_flies_on_and_hovers_at_the_new_goal():
    """Guards Arrival::Hover across a relocation: the hover ends, the swarm flies the
    replanned path, arrives again (a second "goal" event) and stops there."""
    sc = sw.Scenario.builtin("hover").replace(**{"sim.duration": 1500.0})
    sim = sw.Simulator(sc)
    sim.advance(1100.0)
    new = (24000.0, 16000.0)
    sim.set_goal(new)
    res = sim.run()
    goals = [e.t for e in res.events if e.kind == "goal"]
    assert len(goals) == 2 and 1100.0 < goals[1] < 1400.0
    assert np.hypot(*(res.sgc[-1] - new)) < 5.0
    assert res.speeds[-1].max() < 1.0
    # The summary's time at the goal excludes the flight between the two goals.
    held = (1100.0 - goals[0]) + (res.t[-1] - goals[1])
    m = re.search(r"while hovering at the goal \(([0-9.]+) s\)", res.summary())
    assert m and abs(float(m.group(1)) - held) < 0.05, res.summary()
    assert res.time_to_goal == goals[1]  # the goal it was last given
    # The new path's target starts from rest, as the swarm is: the sliding mode holds
    # through the relocation (regression: it once started at the mission speed, and
    # |s| jumped to 40 ft/s).
    after = res.t >= 1100.0
    assert np.abs(res.sliding[after]).max() <= sc["controller.boundary_layer"]
    assert (
        f"the SGC came within {sc['mission.goal_tolerance']:g} ft of the new goal (set at "
        f"t = 1100.0 s) at t = {goals[1]:.1f} s"
    ) in res.summary()


def test_a_relocation_that_is_not_reached_is_not_reported_as_arrived():
    """Guards the summary, time_to_goal and reached_goal after a relocation: reaching
    the first goal does not count once the goal has moved."""
    sc = sw.Scenario.builtin("hover").replace(**{"sim.duration": 1110.0})
    sim = sw.Simulator(sc)
    sim.advance(1100.0)
    sim.set_goal((24000.0, 16000.0))
    res = sim.run()
    assert [e.kind for e in res.events if e.kind in ("goal", "relocate")] == ["goal", "relocate"]
    assert res.time_to_goal is None and not res.reached_goal
    assert "did not reach the new goal (set at t = 1100.0 s) within 1110.0 s" in res.summary()


def test_no_step_moves_faster_than_v_max():
    """Guards the speed cap inside the RK4 stages: flying at v_max, no recorded step's
    displacement exceeds v_max·dt (the stages once moved the position faster)."""
    sc = sw.Scenario.builtin("hover").replace(
        **{
            "mission.speed": 50.0,
            "mission.max_correction": 10.0,
            "sim.duration": 120.0,
            "sim.record_every": 1,
        }
    )
    res = sw.simulate(sc)
    dt, v_max = sc["sim.dt"], sc["vehicle.speed_range"][1]
    step = np.hypot(*np.diff(res.positions, axis=0).transpose(2, 0, 1))
    assert res.speeds.max() == pytest.approx(v_max)  # it does fly at the cap
    assert step.max() <= v_max * dt * (1 + 1e-9), step.max() / dt


def test_stats_have_no_box_limits_for_a_double_integrator(hover):
    """Guards Result.stats: a double integrator has no |u2| limit and V_min = 0 is
    hovering, so those fractions are NaN, not a misleading 0."""
    _, res = hover
    st = res.stats
    assert math.isnan(st["at_u2_limit"]) and math.isnan(st["at_v_min"])
    assert 0.0 <= st["at_u1_limit"] <= 1.0 and 0.0 <= st["at_v_max"] <= 1.0


def test_raw_action_keeps_to_the_disc():
    """Guards action="raw" for a double integrator: the corner (1, 1) of the action box
    asks for a_max along 45°, not √2·a_max."""
    pytest.importorskip("gymnasium")
    from swarmsmc.envs import SwarmEnv
    from swarmsmc.envs._batch import to_accel

    env = SwarmEnv(sw.Scenario.builtin("hover").replace(**{"sim.duration": 5.0}), action="raw")
    a = to_accel(np.ones((6, 2)), np.zeros(6), env.options)
    a_max = env.options.u_max[0]
    np.testing.assert_allclose(np.hypot(a[:, 0], a[:, 1]), a_max, rtol=1e-12)
    np.testing.assert_allclose(a[:, 0], a[:, 1])


def test_the_viewer_names_the_inertial_controls(hover, tmp_path):
    """Guards the viewer's labels: a double integrator's controls are (u_x, u_y), not
    the point mass's (u1, u2) along and across the velocity."""
    import json
    import re

    _, res = hover
    text = res.to_html(tmp_path / "hover.html").read_text(encoding="utf-8")
    data = json.loads(re.search(r'id="swarm-data"[^>]*>(.*?)</script>', text, re.S).group(1))
    assert data["controls"] == ["u_x", "u_y"]
    assert data["limits"]["u1"] == data["limits"]["u2"]
