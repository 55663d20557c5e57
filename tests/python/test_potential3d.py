"""The 3-D swarm potential (issue 27): ``SwarmPotential.gradient``, ``.gradient_rate``
and ``.energy`` on (N, 3) points against numpy oracles written from the paper's eq. (6),

    J = sum_{i<j} [c1/2 |x_i - x_j|^2 + c2_ij c3/2 exp(-|x_i - x_j|^2 / c3)],

and NOTES.md (a formation's c2_ij = c1 exp(delta_ij^2 / c3), from eq. 7), not from the
library: a vectorised closed-form gradient, central finite differences of the numpy
energy, and a finite difference of the numpy gradient along V for d/dt grad J."""

import math

import numpy as np
import pytest
import swarmsmc as sw

C1, C2, C3 = 0.01, 20.0, 1e4
SIZES = [1, 2, 3, 4, 7, 13, 30, 60]


# ----------------------------------------------------------------------------------
# numpy oracles (eq. 6, any dimension)
# ----------------------------------------------------------------------------------
def c2_of(n, c2=C2, D=None, c1=C1, c3=C3):
    """Per-pair c2: a constant, or c1 exp(D_ij^2 / c3) (eq. 7 solved for c2)."""
    if D is None:
        return np.full((n, n), float(c2))
    return c1 * np.exp(np.asarray(D, float) ** 2 / c3)


def np_energy(X, c2m, c1=C1, c3=C3):
    X = np.asarray(X, float)
    iu = np.triu_indices(len(X), 1)
    d = X[:, None, :] - X[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", d, d)[iu]
    return float(np.sum(0.5 * c1 * r2 + 0.5 * c2m[iu] * c3 * np.exp(-r2 / c3)))


def np_gradient(X, c2m, c1=C1, c3=C3):
    """d J / d x_i = sum_j (x_i - x_j)(c1 - c2_ij exp(-r_ij^2 / c3)), by hand from eq. 6."""
    X = np.asarray(X, float)
    d = X[:, None, :] - X[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", d, d)
    w = c1 - c2m * np.exp(-r2 / c3)
    np.fill_diagonal(w, 0.0)
    return np.einsum("ij,ijk->ik", w, d)


def fd_energy_gradient(X, c2m, h=1e-2):
    X = np.asarray(X, float)
    G = np.zeros_like(X)
    for i in range(X.shape[0]):
        for k in range(X.shape[1]):
            Xp, Xm = X.copy(), X.copy()
            Xp[i, k] += h
            Xm[i, k] -= h
            G[i, k] = (np_energy(Xp, c2m) - np_energy(Xm, c2m)) / (2 * h)
    return G


def rel(a, b):
    """max-norm relative error of a against the oracle b."""
    scale = max(np.abs(b).max(initial=0.0), 1e-300)
    return float(np.abs(np.asarray(a) - b).max(initial=0.0) / scale)


def cloud(n, seed, spread=120.0, offset=(5000.0, -3000.0, 1500.0)):
    """A random 3-D cloud with pair distances of the order of sqrt(c3) = 100 ft, where
    the repulsive term matters."""
    rng = np.random.default_rng(seed)
    return np.asarray(offset) + rng.normal(scale=spread * max(1.0, n ** (1 / 3)), size=(n, 3))


def formation_D(n, seed):
    """A symmetric delta_ij matrix (zero diagonal) of spacings 60..250 ft."""
    rng = np.random.default_rng(seed + 1000)
    A = rng.uniform(60.0, 250.0, size=(n, n))
    D = np.triu(A, 1)
    return D + D.T


def potentials(n, seed):
    """(label, library potential, oracle c2 matrix): uniform c2 and a formation."""
    D = formation_D(n, seed)
    return [
        ("uniform", sw.SwarmPotential(C1, C2, C3), c2_of(n)),
        ("formation", sw.SwarmPotential.formation(D, c1=C1, c3=C3), c2_of(n, D=D)),
    ]


# ----------------------------------------------------------------------------------
# gradient, energy, gradient_rate against numpy
# ----------------------------------------------------------------------------------
MAX_ERR: dict[str, float] = {}


@pytest.mark.parametrize("n", SIZES)
def test_gradient_matches_the_closed_form_and_finite_differences(n):
    """The 3-D gradient of eq. (6), uniform c2 and per-pair c2_ij, on 3 random clouds of
    each size: against the closed form to 1e-12 and against central differences of the
    numpy energy to 1e-7 (relative, max norm)."""
    for seed in range(3):
        X = cloud(n, seed)
        for label, pot, c2m in potentials(n, seed):
            g = np.asarray(pot.gradient(X))
            assert g.shape == (n, 3) and g.dtype == np.float64
            ref = np_gradient(X, c2m)
            fd = fd_energy_gradient(X, c2m)
            if n == 1:
                np.testing.assert_array_equal(g, 0.0)
                continue
            e_cf, e_fd = rel(g, ref), rel(g, fd)
            MAX_ERR[f"{label} closed form"] = max(MAX_ERR.get(f"{label} closed form", 0), e_cf)
            MAX_ERR[f"{label} fd"] = max(MAX_ERR.get(f"{label} fd", 0), e_fd)
            assert e_cf < 1e-12, (label, n, seed, e_cf)
            assert e_fd < 1e-7, (label, n, seed, e_fd)
            # Theorem 1: symmetric pair forces sum to zero.
            assert np.abs(g.sum(axis=0)).max() <= 1e-9 * np.abs(g).max()


def test_formation_c2_matrix_is_eq7_solved_per_pair():
    D = formation_D(5, 0)
    pot = sw.SwarmPotential.formation(D, c1=C1, c3=C3)
    off = ~np.eye(5, dtype=bool)
    np.testing.assert_allclose(np.asarray(pot.c2_matrix)[off], c2_of(5, D=D)[off], rtol=1e-13)


def test_a_formation_at_its_deltas_is_an_equilibrium_in_3d():
    """A regular tetrahedron with every delta_ij its edge: every pair at its eq. (7)
    minimum, so the 3-D gradient is zero (a non-planar shape the plane cannot hold)."""
    e = 180.0
    X = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float) * e / math.sqrt(8)
    D = np.where(np.eye(4, dtype=bool), 0.0, e)
    pot = sw.SwarmPotential.formation(D, c1=C1, c3=C3)
    g = np.asarray(pot.gradient(X + [100.0, 200.0, 3000.0]))
    assert np.abs(g).max() < 1e-12


@pytest.mark.parametrize("n", SIZES)
def test_energy_matches_numpy(n):
    for seed in range(3):
        X = cloud(n, seed)
        for label, pot, c2m in potentials(n, seed):
            J = pot.energy(X)
            ref = np_energy(X, c2m)
            assert isinstance(J, float)
            if n == 1:
                assert J == 0.0
                continue
            assert abs(J - ref) <= 1e-12 * abs(ref), (label, n, J, ref)


@pytest.mark.parametrize("n", SIZES)
def test_gradient_rate_matches_a_finite_difference_along_v(n):
    """d/dt grad J at (X, V) against the central difference (g(X + hV) - g(X - hV)) / 2h
    of the numpy gradient, Richardson-extrapolated (h = 1e-4 s and h/2: O(h^4)), on the
    cloud moved to its centroid (eq. 6 is translation invariant; the shift keeps the
    round-off of X + hV small)."""
    h = 1e-4

    def central(Xc, V, c2m, h):
        return (np_gradient(Xc + h * V, c2m) - np_gradient(Xc - h * V, c2m)) / (2 * h)

    for seed in range(3):
        X = cloud(n, seed)
        V = np.random.default_rng(seed + 77).normal(scale=150.0, size=(n, 3))
        for label, pot, c2m in potentials(n, seed):
            r = np.asarray(pot.gradient_rate(X, V))
            assert r.shape == (n, 3)
            Xc = X - X.mean(axis=0)
            fd = (4 * central(Xc, V, c2m, h / 2) - central(Xc, V, c2m, h)) / 3
            if n == 1:
                np.testing.assert_array_equal(r, 0.0)
                continue
            err = rel(r, fd)
            MAX_ERR[f"{label} rate fd"] = max(MAX_ERR.get(f"{label} rate fd", 0), err)
            assert err < 1e-9, (label, n, seed, err)


def test_gradient_rate_of_a_rigid_translation_is_zero():
    X = cloud(10, 5)
    V = np.tile([120.0, -40.0, 15.0], (10, 1))
    r = np.asarray(sw.SwarmPotential(C1, C2, C3).gradient_rate(X, V))
    assert np.abs(r).max() < 1e-12


def test_planar_points_in_3d_give_the_2d_gradient():
    """Points with z = const in 3-D give the (N, 2) gradient in x, y and 0 in z."""
    X2 = cloud(12, 9)[:, :2]
    X3 = np.column_stack([X2, np.full(12, 777.0)])
    pot = sw.SwarmPotential(C1, C2, C3)
    g2, g3 = np.asarray(pot.gradient(X2)), np.asarray(pot.gradient(X3))
    np.testing.assert_allclose(g3[:, :2], g2, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(g3[:, 2], 0.0)


def test_report_max_relative_errors():
    """Runs after the sweeps above (file order): the measured maxima, for the report."""
    print("\n3-D potential max relative errors:", {k: f"{v:.2e}" for k, v in MAX_ERR.items()})
    assert MAX_ERR, "the gradient tests did not run first"


# ----------------------------------------------------------------------------------
# bad inputs: clear errors, no panic
# ----------------------------------------------------------------------------------
def _raises(fn, *args, match=None):
    with pytest.raises(ValueError, match=match) as info:
        fn(*args)
    assert "panic" not in str(info.value).lower()
    return str(info.value)


@pytest.mark.parametrize("method", ["gradient", "energy"])
def test_four_columns_are_refused(method):
    pot = sw.SwarmPotential(C1, C2, C3)
    msg = _raises(getattr(pot, method), np.zeros((5, 4)))
    assert "X" in msg and "(5, 4)" in msg, msg


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e300])
@pytest.mark.parametrize("method", ["gradient", "energy", "gradient_rate"])
def test_non_finite_points_are_refused(method, bad):
    pot = sw.SwarmPotential(C1, C2, C3)
    X = cloud(4, 0)
    X[2, 1] = bad
    args = (X, np.zeros((4, 3))) if method == "gradient_rate" else (X,)
    msg = _raises(getattr(pot, method), *args)
    assert "row 2" in msg and "finite" in msg, msg


def test_non_finite_velocity_is_refused():
    pot = sw.SwarmPotential(C1, C2, C3)
    V = np.zeros((4, 3))
    V[3, 2] = math.nan
    msg = _raises(pot.gradient_rate, cloud(4, 0), V)
    assert "V" in msg and "row 3" in msg, msg


@pytest.mark.parametrize("shape", [(4, 2), (5, 3), (3, 3), (4,), (4, 3, 1)])
def test_wrong_velocity_shape_is_refused(shape):
    pot = sw.SwarmPotential(C1, C2, C3)
    msg = _raises(pot.gradient_rate, cloud(4, 0), np.zeros(shape))
    assert "V" in msg, msg


def test_lattice_refuses_3d_points():
    lat = sw.SwarmPotential.lattice(100.0)
    X = cloud(5, 0)
    for fn, args in [
        (lat.gradient, (X,)),
        (lat.energy, (X,)),
        (lat.gradient_rate, (X, np.zeros((5, 3)))),
    ]:
        msg = _raises(fn, *args)
        assert "lattice" in msg and "3-D" in msg, msg


def test_formation_size_mismatch_in_3d():
    pot = sw.SwarmPotential.formation(formation_D(4, 0), c1=C1, c3=C3)
    msg = _raises(pot.gradient, cloud(5, 0))
    assert "4" in msg and "5" in msg, msg


def test_empty_cloud():
    pot = sw.SwarmPotential(C1, C2, C3)
    g = np.asarray(pot.gradient(np.zeros((0, 3))))
    assert g.shape in ((0, 3), (0, 2))
    assert pot.energy(np.zeros((0, 3))) == 0.0


def test_four_columns_message_names_both_shapes():
    msg = _raises(sw.SwarmPotential(C1, C2, C3).gradient, np.zeros((5, 4)))
    assert "(N, 3)" in msg, msg
