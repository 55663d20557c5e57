"""Independent checks of the swarm potential (eqs. 1, 6, 7), its gradient and the
kinematic swarm of eq. (9), against oracles that do not come from swarmsmc itself:
central finite differences, a plain numpy reference, closed-form results and the
theorems of the paper (see /work/shared/paper/NOTES.md)."""

import math

import numpy as np
import pytest
import swarmsmc as sw

C1, C2, C3 = 0.01, 20.0, 1e4


# ----------------------------------------------------------------------------------
# numpy oracles (written from eq. 6 and NOTES.md, not from the library)
# ----------------------------------------------------------------------------------
def c2_matrix(n, c2=C2, D=None, c1=C1, c3=C3):
    """Per-pair c2: a constant, or c1*exp(D_ij^2/c3) for a formation."""
    if D is None:
        return np.full((n, n), float(c2))
    return c1 * np.exp(np.asarray(D, float) ** 2 / c3)


def ref_gradient(X, c1, C2m, c3):
    """grad_i = sum_{j != i} (x_i - x_j)(c1 - c2_ij exp(-r^2/c3)), as a double loop."""
    X = np.asarray(X, float)
    n = len(X)
    G = np.zeros_like(X)
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            d = X[i] - X[j]
            r2 = d @ d
            G[i] += d * (c1 - C2m[i, j] * math.exp(-r2 / c3))
    return G


def ref_energy(X, c1, C2m, c3):
    """J = sum_{i<j} c1/2 r^2 + c2_ij c3/2 exp(-r^2/c3), vectorised."""
    X = np.asarray(X, float)
    n = len(X)
    iu = np.triu_indices(n, 1)
    d = X[:, None, :] - X[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", d, d)[iu]
    return float(np.sum(0.5 * c1 * r2 + 0.5 * C2m[iu] * c3 * np.exp(-r2 / c3)))


def fd_gradient(energy, X, h=1e-3):
    """Central finite differences of a scalar energy with respect to every coordinate."""
    X = np.asarray(X, float)
    G = np.zeros_like(X)
    for i in range(X.shape[0]):
        for k in range(2):
            Xp = X.copy()
            Xm = X.copy()
            Xp[i, k] += h
            Xm[i, k] -= h
            G[i, k] = (energy(Xp) - energy(Xm)) / (2 * h)
    return G


def rel_err(a, b):
    """Norm-relative error of a against the oracle b (absolute when b is zero)."""
    nb = np.linalg.norm(b)
    return np.linalg.norm(np.asarray(a) - b) / (nb if nb > 0 else 1.0)


def pair_dists(X):
    """All pairwise distances of an (N,2) array."""
    return np.linalg.norm(X[:, None, :] - X[None, :, :], axis=-1)


def positions(traj):
    """The (T,N,2) positions of an aggregate() result (array, or object with .positions)."""
    return np.asarray(getattr(traj, "positions", traj), float)


def spread_start(rng, n, side, min_sep):
    """Rejection-sample n points in a side x side square with a minimum separation."""
    pts = []
    while len(pts) < n:
        p = rng.uniform(0.0, side, 2)
        if all(np.linalg.norm(p - q) > min_sep for q in pts):
            pts.append(p)
    return np.array(pts)


def triangle_formation():
    """Six agents: the vertices and edge midpoints of an equilateral triangle, side 200."""
    A = np.array([0.0, 0.0])
    B = np.array([200.0, 0.0])
    C = np.array([100.0, 100.0 * math.sqrt(3.0)])
    T = np.array([A, B, C, (A + B) / 2, (B + C) / 2, (A + C) / 2])
    return T, pair_dists(T)


# ----------------------------------------------------------------------------------
# gradient and energy
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5])
def test_gradient_matches_finite_differences_of_energy(seed):
    """grad(X) equals central finite differences of energy(X) for random N in 1..50."""
    rng = np.random.default_rng(seed)
    pot = sw.SwarmPotential(C1, C2, C3)
    for n in sorted({1, 2, *rng.integers(1, 51, size=3).tolist(), 50 if seed == 0 else 3}):
        X = rng.uniform(-300.0, 300.0, size=(n, 2))
        G = pot.gradient(X)
        assert G.shape == (n, 2)
        fd = fd_gradient(pot.energy, X, h=1e-3)
        assert rel_err(G, fd) < 1e-6, (n, rel_err(G, fd))


def test_formation_gradient_matches_finite_differences_of_energy():
    """Formation (per-pair c2) gradient equals central differences of its energy."""
    rng = np.random.default_rng(11)
    n = 9
    D = rng.uniform(80.0, 250.0, size=(n, n))
    D = (D + D.T) / 2
    np.fill_diagonal(D, 0.0)
    pot = sw.SwarmPotential.formation(D, c1=C1, c3=C3)
    X = rng.uniform(-250.0, 250.0, size=(n, 2))
    assert rel_err(pot.gradient(X), fd_gradient(pot.energy, X)) < 1e-6


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gradient_and_energy_equal_numpy_double_loop(seed):
    """gradient and energy equal a plain numpy evaluation of eq. 6 to 1e-12 relative."""
    rng = np.random.default_rng(100 + seed)
    for n in (2, 7, 31):
        X = rng.uniform(-400.0, 400.0, size=(n, 2))
        c1, c2, c3 = rng.uniform(0.005, 0.05), rng.uniform(5.0, 50.0), rng.uniform(2e3, 2e4)
        pot = sw.SwarmPotential(c1=c1, c2=c2, c3=c3)
        C2m = c2_matrix(n, c2=c2)
        assert rel_err(pot.gradient(X), ref_gradient(X, c1, C2m, c3)) < 1e-12
        E_ref = ref_energy(X, c1, C2m, c3)
        assert abs(pot.energy(X) - E_ref) <= 1e-12 * abs(E_ref)


@pytest.mark.parametrize("seed", [0, 1])
def test_formation_gradient_equals_numpy_double_loop(seed):
    """Formation gradient uses c2_ij = c1 exp(D_ij^2/c3) per pair (numpy loop, 1e-12)."""
    rng = np.random.default_rng(200 + seed)
    n = 8
    D = rng.uniform(60.0, 300.0, size=(n, n))
    D = np.triu(D, 1)
    D = D + D.T
    c1, c3 = 0.02, 5e3
    pot = sw.SwarmPotential.formation(D, c1=c1, c3=c3)
    X = rng.uniform(-300.0, 300.0, size=(n, 2))
    C2m = c2_matrix(n, D=D, c1=c1, c3=c3)
    assert rel_err(pot.gradient(X), ref_gradient(X, c1, C2m, c3)) < 1e-12
    E_ref = ref_energy(X, c1, C2m, c3)
    assert abs(pot.energy(X) - E_ref) <= 1e-12 * abs(E_ref)


def test_triangle_formation_is_a_critical_point():
    """At the Fig. 4b triangle every pair sits at its own minimum, so the gradient vanishes."""
    T, D = triangle_formation()
    pot = sw.SwarmPotential.formation(D, c1=C1, c3=C3)
    # scale: one pair's attraction at that distance, c1 * 200
    assert np.abs(pot.gradient(T)).max() < 1e-9 * C1 * 200.0
    # and any small displacement raises the energy (numpy oracle energy)
    C2m = c2_matrix(6, D=D)
    E0 = ref_energy(T, C1, C2m, C3)
    rng = np.random.default_rng(3)
    for _ in range(20):
        dX = rng.normal(size=T.shape)
        assert ref_energy(T + 0.5 * dX, C1, C2m, C3) > E0
    assert abs(pot.energy(T) - E0) <= 1e-12 * abs(E0)


def test_pair_forces_sum_to_zero():
    """Assumption 1: sum_i grad_i J = 0 for any configuration (basis of Theorem 1)."""
    rng = np.random.default_rng(5)
    pot = sw.SwarmPotential()
    X = rng.uniform(-500, 500, size=(40, 2))
    G = pot.gradient(X)
    assert np.linalg.norm(G.sum(axis=0)) < 1e-10 * np.abs(G).sum()


# ----------------------------------------------------------------------------------
# eq. (7) and with_spacing
# ----------------------------------------------------------------------------------
def test_equilibrium_distance_formula_and_two_agent_settling():
    """Two agents settle at delta = sqrt(c3 ln(c2/c1)) = 275.70 ft (paper's 273 is a typo)."""
    delta = math.sqrt(C3 * math.log(C2 / C1))
    assert abs(delta - 275.70) < 5e-3  # the value NOTES.md fixes, to its two decimals
    pot = sw.SwarmPotential(C1, C2, C3)
    assert abs(pot.equilibrium_distance - delta) <= 1e-9 * delta
    for r0 in (60.0, 600.0):
        X0 = np.array([[10.0, -20.0], [10.0 + r0 * 0.6, -20.0 + r0 * 0.8]])
        traj = positions(sw.aggregate(X0, pot, dt=0.05, steps=2000))
        assert traj.shape == (2001, 2, 2)
        r_end = np.linalg.norm(traj[-1, 0] - traj[-1, 1])
        assert abs(r_end - delta) < 1e-3, (r0, r_end)
        assert abs(r_end - 275.70) < 5e-3


@pytest.mark.parametrize(
    "delta,c1,c3", [(100.0, 0.01, 2000.0), (275.0, 0.01, 1e4), (40.0, 0.3, 500.0)]
)
def test_with_spacing_gives_requested_equilibrium(delta, c1, c3):
    """with_spacing(delta) solves eq. 7: its pair force vanishes exactly at r = delta."""
    pot = sw.SwarmPotential.with_spacing(delta, c1=c1, c3=c3)
    assert abs(pot.equilibrium_distance - delta) <= 1e-9 * delta
    # the pair gradient at distance delta is zero, and changes sign across it
    for r, sign in ((delta, 0), (0.9 * delta, -1), (1.1 * delta, 1)):
        g = pot.gradient(np.array([[0.0, 0.0], [r, 0.0]]))
        # grad_0 = (x0 - x1) g(r) = -r g(r) in x: attraction (g>0) makes it negative
        gx = -g[0, 0] / r
        if sign == 0:
            assert abs(gx) < 1e-9 * c1
        else:
            assert np.sign(gx) == sign
    # c2 = c1 exp(delta^2 / c3), checked through the numpy oracle
    X = np.random.default_rng(1).uniform(-2 * delta, 2 * delta, size=(6, 2))
    C2m = c2_matrix(6, c2=c1 * math.exp(delta**2 / c3))
    assert rel_err(pot.gradient(X), ref_gradient(X, c1, C2m, c3)) < 1e-10


# ----------------------------------------------------------------------------------
# gradient_rate
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize("formation", [False, True])
def test_gradient_rate_matches_finite_difference_of_gradient(formation):
    """gradient_rate(X, V) equals (grad(X+hV) - grad(X-hV)) / 2h."""
    rng = np.random.default_rng(7 + formation)
    n = 12
    if formation:
        D = rng.uniform(80.0, 250.0, size=(n, n))
        D = np.triu(D, 1)
        D = D + D.T
        pot = sw.SwarmPotential.formation(D)
    else:
        pot = sw.SwarmPotential()
    X = rng.uniform(-300.0, 300.0, size=(n, 2))
    V = rng.uniform(-200.0, 200.0, size=(n, 2))
    h = 1e-5
    fd = (pot.gradient(X + h * V) - pot.gradient(X - h * V)) / (2 * h)
    R = pot.gradient_rate(X, V)
    assert R.shape == (n, 2)
    assert rel_err(R, fd) < 1e-6


def test_gradient_rate_of_uniform_translation_is_zero():
    """Equal velocities leave all relative positions fixed, so d/dt grad J = 0."""
    rng = np.random.default_rng(8)
    X = rng.uniform(-300.0, 300.0, size=(10, 2))
    V = np.tile([120.0, -45.0], (10, 1))
    R = sw.SwarmPotential().gradient_rate(X, V)
    assert np.abs(R).max() < 1e-12 * 120.0 * 10


# ----------------------------------------------------------------------------------
# kinematic swarm, eq. (9)
# ----------------------------------------------------------------------------------
def test_theorem1_centroid_stationary():
    """Theorem 1: with zero command the centroid of 20 agents moves < 1e-9 of their spread."""
    rng = np.random.default_rng(21)
    X0 = rng.uniform(-1000.0, 1000.0, size=(20, 2))
    traj = positions(sw.aggregate(X0, sw.SwarmPotential(), dt=0.05, steps=2000))
    assert traj.shape == (2001, 20, 2)
    spread = pair_dists(X0).max()
    drift = np.linalg.norm(traj.mean(axis=1) - X0.mean(axis=0), axis=1).max()
    assert drift < 1e-9 * spread
    # and the swarm did move (the test is not vacuous)
    assert np.abs(traj[-1] - X0).max() > 100.0


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_energy_never_increases_with_zero_command(integrator):
    """With zero command the gradient flow never raises J (checked at every step)."""
    rng = np.random.default_rng(31)
    X0 = spread_start(rng, 12, 1500.0, 50.0)
    traj = positions(
        sw.aggregate(X0, sw.SwarmPotential(), dt=0.05, steps=1500, integrator=integrator)
    )
    C2m = c2_matrix(12)
    E = np.array([ref_energy(X, C1, C2m, C3) for X in traj])
    dE = np.diff(E)
    assert np.all(dE <= 1e-9 * np.abs(E[1:])), dE.max()
    assert E[-1] < E[0]


def test_constant_command_translates_centroid_exactly():
    """A constant v_cmd moves the centroid by exactly v_cmd * t (eq. 9 plus Theorem 1)."""
    rng = np.random.default_rng(41)
    X0 = rng.uniform(0.0, 1200.0, size=(9, 2))
    v = np.array([37.5, -21.25])
    dt, steps = 0.05, 2000
    traj = positions(sw.aggregate(X0, sw.SwarmPotential(), v_cmd=tuple(v), dt=dt, steps=steps))
    t = dt * np.arange(steps + 1)
    disp = traj.mean(axis=1) - X0.mean(axis=0)
    expect = t[:, None] * v[None, :]
    err = np.linalg.norm(disp - expect, axis=1)
    assert np.all(err[1:] <= 1e-9 * np.linalg.norm(expect[1:], axis=1))
    # relative geometry converges to the same shape as with no command
    still = positions(sw.aggregate(X0, sw.SwarmPotential(), dt=dt, steps=steps))
    rel_cmd = traj[-1] - traj[-1].mean(axis=0)
    rel_still = still[-1] - still[-1].mean(axis=0)
    assert np.abs(rel_cmd - rel_still).max() < 1e-6


def test_fig4b_triangle_formation_converges():
    """Fig. 4b: six agents perturbed by +-40 ft recover every pair distance D_ij to 0.5 ft."""
    T, D = triangle_formation()
    vals = np.unique(np.round(D[np.triu_indices(6, 1)], 9))
    assert np.allclose(vals, [100.0, 100.0 * math.sqrt(3.0), 200.0])
    pot = sw.SwarmPotential.formation(D, c1=C1, c3=C3)
    iu = np.triu_indices(6, 1)
    for seed in range(4):
        rng = np.random.default_rng(seed)
        X0 = T + rng.uniform(-40.0, 40.0, size=T.shape)
        traj = positions(sw.aggregate(X0, pot, dt=0.05, steps=6000))
        R = pair_dists(traj[-1])
        assert len(R[iu]) == 15
        assert np.abs(R[iu] - D[iu]).max() < 0.5, (seed, np.abs(R - D).max())


@pytest.mark.parametrize("seed", [0, 1, 4])
def test_fig4a_aggregation_without_collision(seed):
    """Fig. 4a: 12 agents from a 2000 ft square aggregate near delta without collisions."""
    pot = sw.SwarmPotential(C1, C2, C3)
    delta = math.sqrt(C3 * math.log(C2 / C1))
    rng = np.random.default_rng(seed)
    X0 = spread_start(rng, 12, 2000.0, 150.0)
    traj = positions(sw.aggregate(X0, pot, dt=0.05, steps=4000))
    n = X0.shape[0]
    mask = ~np.eye(n, dtype=bool)
    min_pair = min(pair_dists(X)[mask].min() for X in traj)
    assert min_pair > 0.3 * delta
    X = traj[-1]
    # reached an equilibrium (numpy oracle gradient, scale c1 * delta)
    assert np.abs(ref_gradient(X, C1, c2_matrix(n), C3)).max() < 1e-3 * C1 * delta
    R = pair_dists(X)
    np.fill_diagonal(R, np.inf)
    nn = R.min(axis=1)
    assert np.all(nn > 0.5 * delta) and np.all(nn < 1.05 * delta), nn / delta
    # aggregated: the swarm is much tighter than at the start
    assert pair_dists(X).max() < 0.5 * pair_dists(X0).max()


# ----------------------------------------------------------------------------------
# input validation and array handling
# ----------------------------------------------------------------------------------
@pytest.mark.parametrize("shape", [(3, 4), (4,), (2, 2, 2), (3, 1)])
def test_wrong_shape_rejected(shape):
    """X that is neither (N, 2) nor (N, 3) (a 3-D swarm, issue 27) raises ValueError in
    gradient, energy and gradient_rate."""
    pot = sw.SwarmPotential()
    X = np.zeros(shape)
    for call in (pot.gradient, pot.energy, lambda A: pot.gradient_rate(A, A)):
        with pytest.raises(ValueError):
            call(X)
    with pytest.raises(ValueError):
        sw.aggregate(X, pot, steps=2)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_positions_rejected(bad):
    """NaN or inf in X (or V) raises ValueError instead of returning NaN."""
    pot = sw.SwarmPotential()
    X = np.random.default_rng(0).uniform(-100, 100, size=(4, 2))
    Y = X.copy()
    Y[2, 1] = bad
    with pytest.raises(ValueError):
        pot.gradient(Y)
    with pytest.raises(ValueError):
        pot.energy(Y)
    with pytest.raises(ValueError):
        pot.gradient_rate(X, Y)
    with pytest.raises(ValueError):
        sw.aggregate(Y, pot, steps=2)


def test_non_finite_error_names_the_right_entry():
    """The NaN error points at the offending entry (row 2 / flat index 5), not elsewhere."""
    Y = np.zeros((4, 2))
    Y[2, 1] = np.nan
    with pytest.raises(sw.ScenarioError) as ei:
        sw.SwarmPotential().gradient(Y)
    msg = str(ei.value)
    assert "nan" in msg.lower()
    # either a (row, col) style location or the row-major flat index 2*2+1 = 5
    assert any(
        s in msg for s in ("flat index 5", "row 2", "[2][1]", "[2, 1]", "(2, 1)", "[2,1]")
    ), msg


@pytest.mark.parametrize(
    "kwargs", [dict(c1=0.0), dict(c1=-0.01), dict(c3=0.0), dict(c3=-1e4), dict(c1=np.nan)]
)
def test_non_positive_parameters_rejected(kwargs):
    """c1 <= 0 or c3 <= 0 (or NaN) raise ValueError in all three constructors."""
    with pytest.raises(ValueError):
        sw.SwarmPotential(**kwargs)
    with pytest.raises(ValueError):
        sw.SwarmPotential.with_spacing(100.0, **kwargs)
    _, D = triangle_formation()
    with pytest.raises(ValueError):
        sw.SwarmPotential.formation(D, **kwargs)


@pytest.mark.parametrize("delta", [0.0, -50.0, np.nan, np.inf])
def test_bad_spacing_rejected(delta):
    """with_spacing needs a finite positive delta."""
    with pytest.raises(ValueError):
        sw.SwarmPotential.with_spacing(delta)


def test_bad_formation_matrix_rejected():
    """Non-symmetric, non-square, NaN or non-positive off-diagonal D raise ValueError."""
    _, D = triangle_formation()
    A = D.copy()
    A[0, 1] += 1.0
    with pytest.raises(ValueError):
        sw.SwarmPotential.formation(A)
    with pytest.raises(ValueError):
        sw.SwarmPotential.formation(D[:, :5])
    B = D.copy()
    B[1, 3] = B[3, 1] = np.nan
    with pytest.raises(ValueError):
        sw.SwarmPotential.formation(B)
    Z = D.copy()
    Z[1, 3] = Z[3, 1] = -100.0
    with pytest.raises(ValueError):
        sw.SwarmPotential.formation(Z)


def test_non_symmetric_error_is_a_scenario_error():
    """The non-symmetric formation error is a ScenarioError that says 'symmetric'."""
    _, D = triangle_formation()
    A = D.copy()
    A[2, 4] = 123.0
    with pytest.raises(sw.ScenarioError, match="(?i)symmetric"):
        sw.SwarmPotential.formation(A)


def test_formation_with_wrong_agent_count_rejected():
    """A 6-agent formation evaluated on 5 or 7 positions raises ValueError."""
    T, D = triangle_formation()
    pot = sw.SwarmPotential.formation(D)
    for X in (T[:5], np.vstack([T, [[0.0, 500.0]]])):
        with pytest.raises(ValueError):
            pot.gradient(X)
        with pytest.raises(ValueError):
            pot.energy(X)
        with pytest.raises(ValueError):
            pot.gradient_rate(X, np.zeros_like(X))
        with pytest.raises(ValueError):
            sw.aggregate(X, pot, steps=2)


def test_gradient_rate_shape_mismatch_rejected():
    """V must have the shape of X."""
    pot = sw.SwarmPotential()
    with pytest.raises(ValueError):
        pot.gradient_rate(np.zeros((3, 2)), np.zeros((2, 2)))


def test_array_layouts_and_dtypes_accepted():
    """Lists, Fortran order, strided views and int arrays give the C-contiguous result."""
    rng = np.random.default_rng(9)
    pot = sw.SwarmPotential()
    Xi = rng.integers(-300, 300, size=(7, 2))
    X = np.ascontiguousarray(Xi, dtype=np.float64)
    G = pot.gradient(X)
    E = pot.energy(X)
    R = pot.gradient_rate(X, X[::-1].copy())
    big = np.zeros((14, 4))
    big[::2, 1::2] = X
    variants = [
        X.tolist(),
        np.asfortranarray(X),
        big[::2, 1::2],  # non-contiguous view
        Xi,  # int64
        Xi.astype(np.int32),
    ]
    assert not variants[1].flags.c_contiguous and not variants[2].flags.c_contiguous
    for V in variants:
        assert np.array_equal(pot.gradient(V), G)
        assert pot.energy(V) == E
        assert np.array_equal(pot.gradient_rate(V, X[::-1].copy()), R)
    # the oracle agrees too (so the common answer is the right one)
    assert rel_err(G, ref_gradient(X, C1, c2_matrix(7), C3)) < 1e-12
    # aggregate accepts the same layouts
    ref = positions(sw.aggregate(X, pot, dt=0.05, steps=20))
    for V in variants:
        assert np.array_equal(positions(sw.aggregate(V, pot, dt=0.05, steps=20)), ref)


def test_formation_accepts_list_and_fortran_matrix():
    """formation(D) gives the same potential from a list, a Fortran array or int entries."""
    T, D = triangle_formation()
    X = T + 7.0
    G = sw.SwarmPotential.formation(D).gradient(X)
    for DD in (D.tolist(), np.asfortranarray(D)):
        assert np.array_equal(sw.SwarmPotential.formation(DD).gradient(X), G)
    Di = np.array([[0, 100, 150], [100, 0, 120], [150, 120, 0]])
    Xs = np.array([[0.0, 0.0], [90.0, 10.0], [30.0, 140.0]])
    ref = ref_gradient(Xs, C1, c2_matrix(3, D=Di), C3)
    assert rel_err(sw.SwarmPotential.formation(Di).gradient(Xs), ref) < 1e-12


def test_extreme_constants_give_eq7_or_a_named_error():
    # Guards SwarmPotential: c2/c1 beyond the doubles made equilibrium_distance inf
    # (eq. 7 gives δ = sqrt(c3·(ln c2 − ln c1)), finite), c1 = 1e300 made the gradient
    # inf, and with_spacing(1e-300) gave a potential with no spacing at all.

    for c1, c2, c3 in ((0.01, 1e200, 1e4), (1e-300, 1e10, 1e4)):
        want = math.sqrt(c3 * (math.log(c2) - math.log(c1)))
        got = sw.SwarmPotential(c1=c1, c2=c2, c3=c3).equilibrium_distance
        assert got == pytest.approx(want, rel=1e-12)
    # The ordinary case keeps ln(c2/c1), bit for bit.
    assert sw.SwarmPotential(c1=0.01, c2=1.0, c3=2000.0).equilibrium_distance == math.sqrt(
        2000.0 * math.log(1.0 / 0.01)
    )
    for kw, match in (
        ({"c1": 1e300, "c2": 1e301, "c3": 1e4}, "c1: must be ≤ 1e12"),
        ({"c1": 0.01, "c2": 1e308, "c3": 1e4}, "c2: must be ≤ 1e250"),
        ({"c1": 0.01, "c2": 1.0, "c3": 1e30}, "c3: must be ≤ 1e24"),
    ):
        with pytest.raises(sw.ScenarioError, match=match):
            sw.SwarmPotential(**kw)
    with pytest.raises(sw.ScenarioError, match="delta: .* rounds to c1"):
        sw.SwarmPotential.with_spacing(1e-300)
