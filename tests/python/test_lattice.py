"""swarm.potential = "lattice": Olfati-Saber's α-lattice (issue 14, item 1).

The oracle is the paper's equations written out again here in NumPy (σ-norm, bump ρ_h,
action function φ_α), not the Rust code; the rate and the closed loop are checked
against finite differences and against the spacing the lattice is asked for.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import swarmsmc as sw
from scipy.spatial import cKDTree

#: A built-in switched to the lattice: eq. (6)'s c1 and c3 (given in the built-ins) do
#: not apply to it and are refused, so they are removed.
LATTICE = {"swarm.potential": "lattice", "swarm.c1": None, "swarm.c3": None}


def _paper_gradient(X: np.ndarray, d: float, r: float, h: float, eps: float, a: float, b: float):
    """∇_i J = Σ_j φ_α(‖u_ij‖_σ)·σ_ε(u_ij), u = (x_i − x_j)/(d/7) (Olfati-Saber 2006)."""
    ell = d / 7.0

    def sn(z2):
        return (np.sqrt(1 + eps * z2) - 1) / eps

    d_a, r_a = sn((d / ell) ** 2), sn((r / ell) ** 2)
    c = abs(a - b) / math.sqrt(4 * a * b)

    def rho(z):
        out = np.where(z < h, 1.0, 0.5 * (1 + np.cos(np.pi * (z - h) / (1 - h))))
        return np.where(z > 1, 0.0, out)

    def phi(z):
        s1 = (z + c) / np.sqrt(1 + (z + c) ** 2)
        return 0.5 * ((a + b) * s1 + (a - b))

    U = (X[:, None, :] - X[None, :, :]) / ell
    q = (U**2).sum(-1)
    s = sn(q)
    w = rho(s / r_a) * phi(s - d_a) / np.sqrt(1 + eps * q)
    np.fill_diagonal(w, 0.0)
    return (w[:, :, None] * U).sum(1)


def _cloud(n: int, side: float, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(0, side, (n, 2))


@pytest.mark.parametrize(
    "params", [(100.0, None, None, None, None, None), (80, 110, 0.3, 0.2, 2, 9)]
)
def test_gradient_is_the_papers_formula(params):
    """Guards the α-lattice's gradient against the paper's equations, defaults included."""
    pot = sw.SwarmPotential.lattice(*params)
    d, r, h, eps, a, b = pot.lattice_parameters
    assert (r, h, eps, a, b) == pytest.approx(
        [
            params[k] if params[k] is not None else v
            for k, v in enumerate([d, 1.2 * d, 0.9, 1.0, d / 100, d / 10])
        ][1:]
    )
    X = _cloud(60, 600.0, 1)
    want = _paper_gradient(X, d, r, h, eps, a, b)
    assert np.abs(want).max() > 0.1
    np.testing.assert_allclose(pot.gradient(X), want, rtol=1e-9, atol=1e-9)
    assert pot.equilibrium_distance == d
    assert pot.c2 is None


def test_gradient_rate_is_the_time_derivative_of_the_gradient():
    """Guards the exact d/dt ∇J feed-forward of the "equivalent" law with the lattice."""
    pot = sw.SwarmPotential.lattice(100.0)
    X = _cloud(40, 400.0, 2)
    V = np.random.default_rng(3).normal(0, 5, X.shape)
    h = 1e-5
    fd = (pot.gradient(X + h * V) - pot.gradient(X - h * V)) / (2 * h)
    np.testing.assert_allclose(pot.gradient_rate(X, V), fd, rtol=1e-5, atol=1e-6)


def test_gradient_is_minus_the_energys_slope():
    """Guards the energy (eq. 16's ψ_α by quadrature) against the gradient."""
    pot = sw.SwarmPotential.lattice(100.0)
    X = _cloud(12, 250.0, 4)
    g = pot.gradient(X)
    h = 1e-4
    for i, k in [(0, 0), (5, 1), (11, 0)]:
        E = np.zeros(2)
        for m, s in enumerate((h, -h)):
            Y = X.copy()
            Y[i, k] += s
            E[m] = pot.energy(Y)
        assert (E[0] - E[1]) / (2 * h) == pytest.approx(g[i, k], rel=1e-6, abs=1e-8)


@pytest.mark.parametrize(
    ("over", "key"),
    [
        ({"swarm.lattice.range": 90.0}, "swarm.lattice.range"),
        ({"swarm.lattice": {"a": 5.0, "b": 2.0}}, "swarm.lattice.b"),
        ({"swarm.c2": 20.0, "swarm.spacing": None}, "swarm.c2"),
        ({"event": [{"kind": "formation", "at": 1.0, "spacing": 200.0}]}, "event[0].kind"),
    ],
)
def test_bad_lattice_input_names_the_key(over, key):
    """Guards load-time errors: the key the user wrote, not a Rust panic or a default."""
    base = sw.Scenario.builtin("tracking").replace(**LATTICE)
    with pytest.raises(sw.ScenarioError, match=key.replace("[", r"\[").replace("]", r"\]")):
        base.replace(**over)


def test_lattice_keys_need_the_lattice():
    """Guards against a [swarm.lattice] key silently ignored under eq. (6)."""
    with pytest.raises(sw.ScenarioError, match="swarm.lattice.a"):
        sw.Scenario.builtin("tracking").replace(**{"swarm.lattice.a": 1.0})


def test_kinematic_aggregation_settles_at_the_spacing():
    """Guards the spacing at N = 50: median NN within 10% of δ, minimum ≥ 0.6 δ."""
    n = 50
    sc = sw.Scenario.builtin("aggregation").replace(
        **{
            "swarm.count": n,
            **LATTICE,
            "swarm.c2": None,
            "swarm.spacing": 100.0,
            "swarm.spawn.radius": 0.5 * 100.0 * math.sqrt(n),
            "sim.duration": 100.0,
        }
    )
    X = sw.simulate(sc).positions[-1]
    nn = cKDTree(X).query(X, k=2)[0][:, 1]
    assert abs(np.median(nn) / 100.0 - 1) < 0.1
    assert nn.min() >= 60.0


@pytest.mark.parametrize("gain", ["equivalent", "paper"])
def test_point_mass_swarm_flies_with_the_lattice(gain):
    """Guards the closed loop (feed-forward or the paper's β bound) with the lattice."""
    sc = sw.Scenario.builtin("tracking").replace(
        **{**LATTICE, "controller.gain": gain, "sim.duration": 20.0}
    )
    res = sw.simulate(sc)
    assert np.isfinite(res.positions).all()
    assert not [e for e in res.events if e.kind == "collision"]
    assert np.nanmin(res.min_distances().inter_uav) > 40.0


@pytest.mark.parametrize("bad", ["x", [100.0, 120.0], [100.0, 90.0, 0.9, 1.0, 1.0, 10.0]])
def test_core_config_with_a_bad_lattice_is_refused(bad):
    """Guards the core config: a malformed or invalid lattice entry is a ScenarioError."""
    from swarmsmc import _core
    from swarmsmc.simulate import build

    cfg, _ = build(sw.Scenario.builtin("tracking").replace(**LATTICE))
    assert len(cfg["lattice"]) == 6
    cfg["lattice"] = bad
    with pytest.raises(sw.ScenarioError, match="lattice"):
        _core.Simulator(cfg)


def _tracking_200(**over) -> sw.Result:
    """Issue 14's case: N = 200, lattice, the tracking field, spawn radius 0.5·δ·√N."""
    n = 200
    base = {
        "swarm.count": n,
        **LATTICE,
        "swarm.spawn.radius": 0.5 * 100.0 * math.sqrt(n),
    }
    return sw.simulate(sw.Scenario.builtin("tracking").replace(**base, **over))


def test_two_hundred_uavs_past_the_obstacles_on_the_planned_route_stay_apart():
    """Guards issue 14's criterion (closest pair ≥ 0.4·δ, no collision, goal reached)
    where the vehicles can meet it: on the planner's route round T1–T3. A lattice whose
    repulsion is too weak (e.g. b = a) merges pairs here (closest ≈ 1 ft)."""
    res = _tracking_200(**{"mission.waypoints": None})
    assert not res.collisions
    assert res.reached_goal
    assert np.nanmin(res.min_distances().inter_uav) >= 0.4 * 100.0


#: The safety filter that keeps the 200-UAV lattice apart on the hand-set path.
CBF_45 = {"safety.filter": "cbf", "safety.distance": 45.0, "safety.gain": 5.0}


@pytest.mark.parametrize("seed", [0, 3])
def test_two_hundred_uavs_on_the_hand_set_path_past_t1_stay_apart(seed):
    """Issue 14's criterion on the hand-set path, through the T1 pass (45 s), met with
    the safety filter (issue 25) keeping 45 ft between UAVs: closest pair ≥ 0.4·δ =
    40 ft and no collision. Measured on seeds 0-4: closest 44.2, 42.9, 44.2, 42.5,
    43.2 ft, with 426-1678 infeasible UAV-steps reported per run (the filter's limits
    cannot always keep 45 ft against the obstacles' push; they keep 40). Seed 3 is the
    closest of the five. Without the filter see the next test."""
    res = _tracking_200(**{"sim.duration": 45.0, "sim.seed": seed, **CBF_45})
    assert not res.collisions
    assert np.nanmin(res.min_distances().inter_uav) >= 0.4 * 100.0
    assert res.stats["safety_active"] > 0


def test_without_the_filter_the_hand_set_path_merges_pairs():
    """The contrast (issue 14, open for the law alone): the same run with the paper's
    law as it is merges pairs (closest ≈ 9.5 ft on seed 0, 5-9.5 ft on seeds 0-4). The
    hand-set path takes the swarm (~700 ft in radius) 400 ft from T1 (70.8 ft from T2);
    the obstacles' push (50-90 ft/s where pairs merge) beats the lattice's bounded
    repulsion (≤ 9.1 ft/s), and a contact barrier in the law strong enough to resist it
    asks more than the vehicles' 3 g (docs/physics.md). If the law alone comes to meet
    the criterion, this turns red: drop it and say so in docs/physics.md."""
    res = _tracking_200(**{"sim.duration": 45.0, "sim.seed": 0})
    assert np.nanmin(res.min_distances().inter_uav) < 0.4 * 100.0
