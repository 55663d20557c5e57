"""The tactical mission of §5.2 (Figs 8 to 12, Table 1) as the built-in `tactical`."""

import numpy as np
import pytest
import swarmsmc as sw


@pytest.fixture(scope="module")
def run():
    sc = sw.Scenario.builtin("tactical")
    return sc, sw.simulate(sc)


def test_reaches_the_goal_without_collision(run):
    """The headline run: goal reached, no collision event, every UAV still flying."""
    sc, res = run
    assert res.reached_goal
    assert res.collisions == []
    goal = np.asarray(sc["mission.goal"])
    assert np.hypot(*(res.sgc[-1] - goal)) <= sc["mission.goal_tolerance"] + 1e-9


def test_table1_is_positive_and_uavs_keep_a_quarter_spacing(run):
    """Table 1: every distance > 0 and the inter-UAV minimum above 0.25·δ (issue 5)."""
    sc, res = run
    m = res.min_distances()
    for k in ("inter_uav", "known_obstacle", "popup"):
        assert np.all(np.isfinite(m[k])) and np.all(m[k] > 0), k
    assert m.inter_uav.min() > 0.25 * sc.spacing


def test_table1_agrees_with_the_recorded_geometry(run):
    """The minima over every step are ≤ what the recorded frames show (an upper bound)."""
    sc, res = run
    P = res.positions
    iu = np.triu_indices(P.shape[1], 1)
    d = np.hypot(P[:, iu[0], 0] - P[:, iu[1], 0], P[:, iu[0], 1] - P[:, iu[1], 1])
    per_uav = np.full(P.shape[1], np.inf)
    for k, (i, j) in enumerate(zip(*iu, strict=True)):
        per_uav[i] = min(per_uav[i], d[:, k].min())
        per_uav[j] = min(per_uav[j], d[:, k].min())
    assert np.all(res.min_distances().inter_uav <= per_uav + 1e-9)
    # Within a step's travel (V_max·dt·record_every) of the recorded minimum.
    slack = 2 * 300.0 * sc["sim.dt"] * sc["sim.record_every"]
    assert np.all(res.min_distances().inter_uav >= per_uav - slack)


def test_route_takes_both_narrow_passages(run):
    """N1 and N2 (the ridge gaps) are on the planned route and on every UAV's track."""
    sc, res = run
    for z in sc["zoom"][:2]:
        c = np.asarray(z["center"])
        assert np.hypot(*(res.path - c).T).min() < 600.0, z["name"]
        # Every UAV passes within the gap (half-width 125 ft) at the ridge's latitude.
        for i in range(res.positions.shape[1]):
            track = res.positions[:, i]
            near = np.abs(track[:, 1] - c[1]) < 900.0
            assert near.any() and np.abs(track[near, 0] - c[0]).max() < 125.0, (z["name"], i)


def test_both_popups_appear_and_are_reshaped_along_the_path(run):
    """P1 and P2 are detected, become ovals longer than their radius and contain them."""
    sc, res = run
    pops = [e for e in res.events if e.kind == "popup"]
    assert [e.detail["name"] for e in pops] == ["P1", "P2"]
    obstacles = {o["name"]: o for o in sc.obstacles()}
    for e in pops:
        a, b = e.detail["semi_axes"]
        r = obstacles[e.detail["name"]]["radius"]
        assert b == pytest.approx(r) and a > r
        oval = sw.Ellipse(e.detail["center"], (a, b), e.detail["angle"])
        circle = obstacles[e.detail["name"]]["shape"]
        ring = (
            np.asarray(circle.center)
            + r * np.c_[np.cos(np.linspace(0, 6.3, 64)), np.sin(np.linspace(0, 6.3, 64))]
        )
        assert np.all(oval.contains(ring * 0.999 + np.asarray(circle.center) * 0.001))


def test_limits_hold_in_the_tactical_run(run):
    """|u1| ≤ 1.5 G, |u2| ≤ 3 G, 100 ≤ V ≤ 300 on every recorded frame."""
    sc, res = run
    g = sc.g
    assert np.abs(res.controls[..., 0]).max() <= 1.5 * g + 1e-9
    assert np.abs(res.controls[..., 1]).max() <= 3.0 * g + 1e-9
    assert res.speeds.min() >= 100.0 - 1e-9 and res.speeds.max() <= 300.0 + 1e-9


def test_losing_two_uavs_mid_route_still_reaches_the_goal():
    """Decentralised design: 2 of 6 UAVs fail en route; the other 4 re-form and arrive."""
    sc = sw.Scenario.builtin("tactical").replace(
        **{"failure": [{"agent": 1, "at": 150.0}, {"agent": 4, "at": 400.0}]}
    )
    res = sw.simulate(sc)
    fails = [e for e in res.events if e.kind == "failure"]
    assert [(e.agent, e.t) for e in fails] == [(1, 150.0), (4, 400.0)]
    assert res.reached_goal
    # No collision among the UAVs still flying, nor with any obstacle.
    assert res.collisions == []
    after = res.t >= 400.0
    assert not res.active[after][:, [1, 4]].any()
    assert np.all(res.positions[after][:, 4] == res.positions[after][0, 4])
