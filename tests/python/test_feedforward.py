"""The equivalent law's feed-forward d/dt ∇J against a finite difference along a run."""

import numpy as np
import swarmsmc as sw


def test_feedforward_matches_a_central_difference_of_the_gradient_along_the_trajectory():
    """Uncertainty off: d/dt ∇J (exact, from X and V) ≈ (∇J(t+dt) − ∇J(t−dt)) / 2dt."""
    sc = sw.Scenario.from_dict(
        {
            "sim": {"duration": 20.0, "record_every": 1, "dt": 0.01},
            "swarm": {"count": 6, "spawn": {"center": [0.0, 0.0], "radius": 150.0}},
            "mission": {"start": [0.0, 0.0], "goal": [30000.0, 5000.0]},
            "uncertainty": {"f1": {"amplitude": 0.0}, "f2": {"amplitude": 0.0}},
        }
    )
    res = sw.simulate(sc)
    pot = sc.potential()
    dt = sc["sim.dt"]
    worst = 0.0
    for k in range(50, len(res.t) - 1, 97):
        exact = pot.gradient_rate(res.positions[k], res.velocities[k])
        fd = (pot.gradient(res.positions[k + 1]) - pot.gradient(res.positions[k - 1])) / (2 * dt)
        scale = max(np.abs(exact).max(), 1e-3)
        worst = max(worst, np.abs(exact - fd).max() / scale)
    # The central difference of a smooth trajectory is O(dt²) accurate: well below 1%.
    assert worst < 1e-2, worst
