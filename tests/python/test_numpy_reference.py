"""swarmsmc against the independent numpy reference in benches/reference_numpy.py."""

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import swarmsmc as sw
from swarmsmc import _core

_REF = Path(__file__).resolve().parents[2] / "benches" / "reference_numpy.py"
_spec = importlib.util.spec_from_file_location("swarmsmc_reference_numpy", _REF)
rn = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = rn  # dataclasses look their module up while it executes
_spec.loader.exec_module(rn)

G = 32.174
C1, C3 = 0.01, 2000.0
C2 = C1 * math.exp(100.0**2 / C3)  # eq. (7): spacing 100 ft

# Two circles beside the straight path (along +x from the initial SGC at the origin):
# the swarm passes both within their rho0 = 400 ft, so the Khatib gradient and its
# finite-difference rate act on the trajectory.
CIRCLES = [(1500.0, 280.0, 100.0, 3e8, 400.0), (2800.0, -300.0, 150.0, 3e8, 400.0)]


def _scenario(speed=200.0, heading_spread=0.5, max_correction=50.0):
    # The circles sit where the swarm is at the same times whatever the speed.
    circles = [(cx * speed / 200.0, cy, r, eta, rho0) for cx, cy, r, eta, rho0 in CIRCLES]
    cfg = rn.straight_line_config(
        6, circles, duration=20.0, dt=0.01, speed=speed, max_correction=max_correction
    )
    cfg["headings"] = cfg["headings"] * (heading_spread / 0.2)
    cfg["speeds"] = np.clip(cfg["speeds"], cfg["v_min"], cfg["v_max"])
    assert cfg["c2"] == pytest.approx(C2, rel=1e-15)
    assert (cfg["c1"], cfg["c3"]) == (C1, C3)
    assert cfg["u1_max"] == 1.5 * G and cfg["u2_max"] == 3.0 * G
    assert (cfg["v_min"], cfg["v_max"]) == (100.0, 300.0)
    return cfg


def _both(cfg):
    sim = _core.Simulator(cfg)
    sim.step(10**9)  # runs to the end: frames at k = 0 .. 2000
    rust = sim.recorded()
    ref = rn.ClosedLoopNumpy.from_config(cfg).run(round(cfg["duration"] / cfg["dt"]))
    return rust, ref


# max_correction caps |k (p_ref - x_sgc)| in the path guidance: at 50 ft/s it never
# engages here (the plain eq. (9) command), at 2 ft/s it is engaged ~80 % of the time.
@pytest.fixture(scope="module", params=[50.0, 2.0], ids=["uncapped", "capped"])
def cruise(request):
    """The Rust and numpy closed loops of the 6-UAV, two-circle scenario at 200 ft/s."""
    return request.param, *_both(_scenario(max_correction=request.param))


def test_reference_scenario_exercises_obstacles_and_saturation(cruise):
    """The shared scenario passes both circles, saturates both inputs and keeps V inside."""
    cap, _, ref = cruise
    correction = 0.2 * np.hypot(*(ref["reference"] - ref["sgc"]).T)
    assert np.any(correction > cap) == (cap < 10.0)
    P, u = ref["positions"], ref["controls"]
    rho = min(np.min(np.hypot(P[..., 0] - cx, P[..., 1] - cy) - r) for cx, cy, r, _, _ in CIRCLES)
    assert 0.0 < rho < 200.0
    assert np.any(np.abs(u[..., 0]) == 1.5 * G) and np.any(np.abs(u[..., 1]) == 3.0 * G)
    # V stays strictly inside [100, 300] ft/s, see test_closed_loop_at_min_speed...
    assert 100.0 < ref["speeds"].min() and ref["speeds"].max() < 300.0
    assert np.abs(ref["sliding"][-200:]).max() < 0.1  # ||s|| has converged by t = 18 s


def test_closed_loop_positions_match_numpy_reference(cruise):
    """Positions, velocities, states and SGC agree with the numpy closed loop over 20 s."""
    _, rust, ref = cruise
    assert rust["t"].shape == ref["t"].shape == (2001,)
    np.testing.assert_array_equal(rust["t"], ref["t"])
    # Both sides do the same float64 maths in different orders (centroid vs pairwise
    # attraction, libm vs numpy's SIMD exp/sin/cos), so they differ by round-off only:
    # measured 5e-11 ft after ~4000 ft of flight, i.e. ~1e-14 relative, grown from
    # ulp-level differences through the stable loop. 1e-8 ft leaves ~200x margin for
    # other CPUs and libm builds while still catching any change of the maths.
    np.testing.assert_allclose(rust["positions"], ref["positions"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(rust["sgc"], ref["sgc"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(rust["reference"], ref["reference"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(rust["velocities"], ref["velocities"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(rust["speeds"], ref["speeds"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(rust["headings"], ref["headings"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(rust["sliding"], ref["sliding"], rtol=0, atol=1e-8)


def test_closed_loop_controls_match_numpy_reference(cruise):
    """Saturated controls u1, u2 agree with the numpy closed loop at every step."""
    _, rust, ref = cruise
    # The obstacle feed-forward is a central difference with h = 0.01 ft, which turns
    # ulp-level differences of grad J_obs (~100 ft/s) into ~1e-12 ft/s^2, and the
    # Hessian amplifies the 1e-11 ft position gap: measured 3e-9 ft/s^2 worst case
    # (u_max = 96.5 ft/s^2). 1e-6 leaves ~300x margin.
    np.testing.assert_allclose(rust["controls"], ref["controls"], rtol=0, atol=1e-6)


def test_closed_loop_at_min_speed_agrees_to_the_psi_dot_floor():
    """At V = v_min the loops differ only by the psi-dot denominator, well below a foot."""
    # Flying at 105 ft/s pins V at v_min about 9 % of the time. eq. (10) has
    # psi_dot = (u2 - f2)/V; the Rust stepper divides by max(V, v_min), which differs
    # when an RK4 stage state dips below v_min (V is clamped only after the step).
    # Measured: 4e-6 ft after 20 s (1e-11 ft with the Rust denominator).
    cfg = _scenario(speed=105.0)
    rust, ref = _both(cfg)
    assert np.mean(ref["speeds"] == 100.0) > 0.02
    np.testing.assert_allclose(rust["positions"], ref["positions"], rtol=0, atol=1e-4)
    np.testing.assert_allclose(rust["speeds"], ref["speeds"], rtol=0, atol=1e-4)


def _states():
    for n in (6, 100, 400):
        rng = np.random.default_rng(12345)
        x0 = rng.uniform(0.0, 50.0 * math.sqrt(n) * 10.0, (n, 2))
        yield f"spread-{n}", x0
        x = x0.copy()
        for _ in range(300):
            x = x + 0.01 * (np.array([200.0, 0.0]) - rn.gradient_numpy_tuned(x, 0.01, 20.0, 1e4))
        yield f"compact-{n}", x


@pytest.mark.parametrize(("c1", "c2", "c3"), [(0.01, 20.0, 1e4), (C1, C2, C3)])
def test_gradient_numpy_matches_swarm_potential(c1, c2, c3):
    """sw.SwarmPotential.gradient equals the broadcasting numpy gradient to 1e-12."""
    pot = sw.SwarmPotential(c1, c2, c3)
    for name, X in _states():
        g_ref = rn.gradient_numpy(X, c1, c2, c3)
        # Relative to the size of the terms summed into each row: near equilibrium the
        # attraction and repulsion cancel (compact N = 400: |g| is ~1e-3 of its terms),
        # so max|g| would measure the conditioning of the sum, not the kernel.
        d = X[:, None, :] - X[None, :, :]
        r2 = (d * d).sum(-1)
        scale = (np.sqrt(r2) * np.abs(c1 - c2 * np.exp(-r2 / c3))).sum(1).max()
        for got in (pot.gradient(X), rn.gradient_numpy_tuned(X, c1, c2, c3)):
            err = np.abs(got - g_ref).max() / scale
            assert err < 1e-12, f"{name}: {err:.2e}"
