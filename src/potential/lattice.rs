//! Olfati-Saber's α-lattice potential: a finite-range attraction/repulsion whose
//! equilibrium spacing `d` does not depend on the swarm size.
//!
//! R. Olfati-Saber, "Flocking for multi-agent dynamic systems: algorithms and theory",
//! IEEE Trans. Automatic Control 51(3), 2006, Section II-B and VIII-A:
//! - σ-norm (eq. 8): `‖z‖_σ = (√(1 + ε‖z‖²) − 1)/ε`, with gradient
//!   `σ_ε(z) = z/√(1 + ε‖z‖²)`;
//! - bump (eq. 10): `ρ_h(z) = 1` on `[0, h)`, `½(1 + cos(π(z − h)/(1 − h)))` on
//!   `[h, 1]`, 0 beyond;
//! - action function (eq. 15): `φ_α(z) = ρ_h(z/r_α)·φ(z − d_α)`,
//!   `φ(z) = ½[(a + b)·σ1(z + c) + (a − b)]`, `σ1(z) = z/√(1 + z²)`,
//!   `c = |a − b|/√(4ab)`, `r_α = ‖r‖_σ`, `d_α = ‖d‖_σ`;
//! - pair potential (eq. 16): `ψ_α(z) = ∫_{d_α}^{z} φ_α(s) ds`, and the gradient-based
//!   term of Algorithm 1 (eq. 23): `−∇_i V = Σ_j φ_α(‖x_j − x_i‖_σ)·σ_ε(x_j − x_i)`.
//!
//! Units. The σ-norm is taken of positions measured in units of `ℓ = d/7` (the paper's
//! Section VIII example has d = 7, r = 1.2·d, h = 0.2), so that the shape is the same
//! at every spacing; `a`, `b` are in ft/s. Defaults: see the constants below. With `u_ij = (x_i − x_j)/ℓ` and
//! `s_ij = ‖u_ij‖_σ`, this module's potential and gradient are
//! `J = ℓ·Σ_{i<j} ψ_α(s_ij)` and `∇_i J = Σ_{j≠i} φ_α(s_ij)·σ_ε(u_ij)` (ft/s), so that
//! the kinematic law `ẋ_i = −∇_i J + ẋ_cmd` is Algorithm 1's gradient term. Pairs
//! farther apart than `r` do not interact at all (`ρ_h = 0`), so a cell list of side
//! `r` visits every interacting pair and the cost is O(N).

use super::grid::{CellList, Grid, Sorted};
use crate::error::{Error, Result};

/// The paper's example spacing, in its units: `ℓ = d/D_UNITS`.
pub const D_UNITS: f64 = 7.0;
/// Default range `r = LATTICE_KAPPA·d` (the paper's κ = 1.2).
pub const LATTICE_KAPPA: f64 = 1.2;
/// Default bump parameter h. The paper's φ_α uses h = 0.2 (and 0.9 for its β-agents);
/// with 0.2 the bump has fallen to ρ_h ≈ 0.13 at the spacing itself, so the lattice
/// settles slowly and stays compressed (median spacing 0.90·d at N = 1000 after 150 s,
/// against 0.93·d with 0.9). With 0.9, ρ_h = 1 up to past d and falls to 0 at r.
pub const LATTICE_H: f64 = 0.9;
/// Default σ-norm parameter ε. The paper's example uses 0.1; with it, two UAVs squeezed
/// together (a dense start) can stay merged, because `ψ_α(0)` is finite and
/// `σ_ε(z) → 0` as `z → 0`: the pair's repulsion near contact is weaker than its
/// neighbours' pull. ε = 1 keeps the σ-norm's gradient near 1 at every range.
pub const LATTICE_EPSILON: f64 = 1.0;
/// Default attraction `a = d/LATTICE_A_PER` ft/s (1 ft/s at d = 100 ft).
pub const LATTICE_A_PER: f64 = 100.0;
/// Default repulsion `b = d/LATTICE_B_PER` ft/s (10 ft/s at d = 100 ft): b ≫ a keeps
/// a pair's repulsion near contact stronger than the neighbours' bonds.
pub const LATTICE_B_PER: f64 = 10.0;

/// The α-lattice of Olfati-Saber (2006) with spacing `d` and range `r` (ft).
#[derive(Debug, Clone, PartialEq)]
pub struct Lattice {
    /// Spacing d, ft.
    pub d: f64,
    /// Range r, ft (pairs farther apart do not interact).
    pub r: f64,
    /// Bump parameter h ∈ (0, 1).
    pub h: f64,
    /// σ-norm parameter ε > 0.
    pub eps: f64,
    /// Attraction a, ft/s.
    pub a: f64,
    /// Repulsion b ≥ a, ft/s.
    pub b: f64,
    inv_ell: f64,
    d_alpha: f64,
    r_alpha: f64,
    c: f64,
}

/// `σ1(z) = z/√(1 + z²)` and its derivative `(1 + z²)^{−3/2}`.
#[inline(always)]
fn sigma1(z: f64) -> (f64, f64) {
    let q = 1.0 + z * z;
    let s = q.sqrt();
    (z / s, 1.0 / (q * s))
}

impl Lattice {
    /// A lattice with every parameter given; the error names the parameter.
    pub fn new(d: f64, r: f64, h: f64, eps: f64, a: f64, b: f64) -> Result<Self> {
        let bad = |k: &str, m: String| Err(Error::invalid(k, m));
        if !(d.is_finite() && d > 0.0) {
            return bad("swarm.spacing", format!("must be > 0, got {d}"));
        }
        if !(r.is_finite() && r > d) {
            return bad(
                "swarm.lattice.range",
                format!("must be finite and > spacing {d}, got {r}"),
            );
        }
        if !(h > 0.0 && h < 1.0) {
            return bad("swarm.lattice.h", format!("must lie in (0, 1), got {h}"));
        }
        if !(eps.is_finite() && eps > 0.0) {
            return bad("swarm.lattice.epsilon", format!("must be > 0, got {eps}"));
        }
        if !(a.is_finite() && a > 0.0) {
            return bad("swarm.lattice.a", format!("must be > 0, got {a}"));
        }
        if !(b.is_finite() && b >= a) {
            return bad("swarm.lattice.b", format!("must be ≥ a = {a}, got {b}"));
        }
        let inv_ell = D_UNITS / d;
        let sn = |x: f64| ((1.0 + eps * x * x).sqrt() - 1.0) / eps;
        let (d_alpha, r_alpha) = (sn(d * inv_ell), sn(r * inv_ell));
        Ok(Self {
            d,
            r,
            h,
            eps,
            a,
            b,
            inv_ell,
            d_alpha,
            r_alpha,
            c: (a - b).abs() / (4.0 * a * b).sqrt(),
        })
    }

    /// The documented defaults at spacing `d`: r = 1.2·d, h = 0.9, ε = 1,
    /// a = d/100 ft/s, b = d/10 ft/s.
    pub fn with_spacing(d: f64) -> Result<Self> {
        Self::new(
            d,
            LATTICE_KAPPA * d,
            LATTICE_H,
            LATTICE_EPSILON,
            d / LATTICE_A_PER,
            d / LATTICE_B_PER,
        )
    }

    /// `ρ_h(z)` and its derivative (eq. 10).
    #[inline(always)]
    fn rho(&self, z: f64) -> (f64, f64) {
        let h = self.h;
        if z < h {
            (1.0, 0.0)
        } else if z <= 1.0 {
            let k = std::f64::consts::PI / (1.0 - h);
            let a = k * (z - h);
            (0.5 * (1.0 + a.cos()), -0.5 * k * a.sin())
        } else {
            (0.0, 0.0)
        }
    }

    /// `φ_α(s)` and `dφ_α/ds` (eq. 15).
    #[inline(always)]
    fn phi_alpha(&self, s: f64) -> (f64, f64) {
        let (rh, drh) = self.rho(s / self.r_alpha);
        let (s1, ds1) = sigma1(s - self.d_alpha + self.c);
        let ab = self.a + self.b;
        let phi = 0.5 * (ab * s1 + (self.a - self.b));
        (rh * phi, drh / self.r_alpha * phi + rh * 0.5 * ab * ds1)
    }

    /// For the pair offset `(dx, dy) = x_i − x_j` (ft) within range: the scaled offset
    /// `u`, `root = √(1 + ε‖u‖²)`, `s = ‖u‖_σ`, and `φ_α(s)`, `φ_α'(s)`.
    #[inline(always)]
    fn pair(&self, dx: f64, dy: f64) -> ([f64; 2], f64, f64, f64) {
        let u = [dx * self.inv_ell, dy * self.inv_ell];
        let root = (1.0 + self.eps * (u[0] * u[0] + u[1] * u[1])).sqrt();
        let s = (root - 1.0) / self.eps;
        let (p, dp) = self.phi_alpha(s);
        (u, root, p, dp)
    }

    /// The force of the pair on agent i, `φ_α(s_ij)·σ_ε(u_ij)` (ft/s): it is added to
    /// `∇_i J` and subtracted from `∇_j J`. Zero beyond the range.
    #[inline(always)]
    pub fn pair_gradient(&self, dx: f64, dy: f64) -> [f64; 2] {
        let (u, root, p, _) = self.pair(dx, dy);
        let w = p / root;
        [w * u[0], w * u[1]]
    }

    /// The time derivative of [`Lattice::pair_gradient`] along the relative velocity
    /// `(dvx, dvy) = v_i − v_j`: with `q = u·u̇`, `u̇ = (v_i − v_j)/ℓ`,
    /// `d/dt[φ_α·u/root] = u·q·(φ_α'/root² − ε·φ_α/root³) + u̇·φ_α/root`.
    #[inline(always)]
    pub fn pair_rate(&self, dx: f64, dy: f64, dvx: f64, dvy: f64) -> [f64; 2] {
        let (u, root, p, dp) = self.pair(dx, dy);
        let ud = [dvx * self.inv_ell, dvy * self.inv_ell];
        let q = u[0] * ud[0] + u[1] * ud[1];
        let r2 = root * root;
        let k = q * (dp / r2 - self.eps * p / (r2 * root));
        let w = p / root;
        [k * u[0] + w * ud[0], k * u[1] + w * ud[1]]
    }

    /// [`Lattice::pair_gradient`] and [`Lattice::pair_rate`] at once, sharing the
    /// σ-norm and φ_α (bit-identical to the two calls).
    #[inline(always)]
    fn pair_both(&self, dx: f64, dy: f64, dvx: f64, dvy: f64) -> ([f64; 2], [f64; 2]) {
        let (u, root, p, dp) = self.pair(dx, dy);
        let w = p / root;
        let ud = [dvx * self.inv_ell, dvy * self.inv_ell];
        let q = u[0] * ud[0] + u[1] * ud[1];
        let r2 = root * root;
        let k = q * (dp / r2 - self.eps * p / (r2 * root));
        (
            [w * u[0], w * u[1]],
            [k * u[0] + w * ud[0], k * u[1] + w * ud[1]],
        )
    }

    /// A bound on the norm of the pair's Hessian block `∇_{x_j}∇_{x_i} J`:
    /// `(1/ℓ)·(|φ_α'|·‖σ_ε(u)‖² + |φ_α|/root)` (the matrix `I/root − ε·u·uᵀ/root³` has
    /// eigenvalues `1/root` and `1/root³`).
    #[inline]
    pub fn pair_hessian_bound(&self, dx: f64, dy: f64) -> f64 {
        let (u, root, p, dp) = self.pair(dx, dy);
        let n2 = (u[0] * u[0] + u[1] * u[1]) / (root * root);
        self.inv_ell * (dp.abs() * n2 + p.abs() / root)
    }

    /// `ℓ·ψ_α(s)` for the pair offset, by composite Gauss–Legendre quadrature of eq. (16)
    /// (split at the bump's knee `h·r_α`, where φ_α is only C¹).
    pub fn pair_energy(&self, dx: f64, dy: f64) -> f64 {
        let (_, root, _, _) = self.pair(dx, dy);
        let s = ((root - 1.0) / self.eps).min(self.r_alpha);
        let knee = self.h * self.r_alpha;
        let mut pts = [
            self.d_alpha,
            s,
            knee.clamp(s.min(self.d_alpha), s.max(self.d_alpha)),
        ];
        pts.sort_by(f64::total_cmp);
        let mut sum = 0.0;
        for w in pts.windows(2) {
            sum += self.integrate(w[0], w[1]);
        }
        let sign = if s < self.d_alpha { -1.0 } else { 1.0 };
        sign * sum / self.inv_ell
    }

    /// ∫ φ_α over `[lo, hi]`: 64 panels of 5-point Gauss–Legendre.
    fn integrate(&self, lo: f64, hi: f64) -> f64 {
        const X: [f64; 5] = [
            0.0,
            0.538_469_310_105_683_1,
            -0.538_469_310_105_683_1,
            0.906_179_845_938_664,
            -0.906_179_845_938_664,
        ];
        const W: [f64; 5] = [
            0.568_888_888_888_888_9,
            0.478_628_670_499_366_5,
            0.478_628_670_499_366_5,
            0.236_926_885_056_189_1,
            0.236_926_885_056_189_1,
        ];
        let panels = 64;
        let hw = (hi - lo) / panels as f64;
        let mut sum = 0.0;
        for k in 0..panels {
            let mid = lo + (k as f64 + 0.5) * hw;
            for q in 0..5 {
                sum += W[q] * self.phi_alpha(mid + 0.5 * hw * X[q]).0;
            }
        }
        0.5 * hw * sum
    }
}

/// Swarm-wide sums over the pairs within range, through a cell list of side `r`.
impl Lattice {
    /// `∇_i J = Σ_{j≠i} φ_α(s_ij)·σ_ε(u_ij)` into `(gx, gy)` (overwritten). If `min_d2`
    /// is given, `min_d2[i]` is lowered to agent i's smallest squared distance to any
    /// other agent (exactly: an agent with no neighbour within `r` is compared with all).
    pub fn gradient_into(
        &self,
        xs: &[f64],
        ys: &[f64],
        gx: &mut [f64],
        gy: &mut [f64],
        min_d2: Option<&mut [f64]>,
        grid: &mut Grid,
    ) {
        let n = xs.len();
        if n < 2 {
            gx[..n].fill(0.0);
            gy[..n].fill(0.0);
            return;
        }
        let rr = self.r * self.r;
        grid.build(xs, ys, self.r);
        let Grid { list, work } = grid;
        let Sorted { ax, ay, d2, .. } = work;
        let track = min_d2.is_some();
        if let Some(d) = &min_d2 {
            gather(&list.order, d, d2);
        }
        sum_pairs(list, ax, ay, |a, b, dx, dy| {
            let r2 = dx * dx + dy * dy;
            if track {
                d2[a] = d2[a].min(r2);
                d2[b] = d2[b].min(r2);
            }
            (r2 < rr).then(|| self.pair_gradient(dx, dy))
        });
        scatter(&list.order, ax, gx);
        scatter(&list.order, ay, gy);
        if let Some(d) = min_d2 {
            list.nearest_beyond(rr, d2);
            scatter(&list.order, d2, d);
        }
    }

    /// The exact `d/dt ∇_i J` along velocities `(vx, vy)` into `(ox, oy)` (overwritten):
    /// [`Lattice::pair_rate`] summed over the pairs within range (the feed-forward of
    /// the "equivalent" law).
    #[allow(clippy::too_many_arguments)]
    pub fn rate_into(
        &self,
        xs: &[f64],
        ys: &[f64],
        vx: &[f64],
        vy: &[f64],
        ox: &mut [f64],
        oy: &mut [f64],
        grid: &mut Grid,
    ) {
        let n = xs.len();
        if n < 2 {
            ox[..n].fill(0.0);
            oy[..n].fill(0.0);
            return;
        }
        let rr = self.r * self.r;
        grid.build(xs, ys, self.r);
        let Grid { list, work } = grid;
        let Sorted {
            ax,
            ay,
            vx: svx,
            vy: svy,
            ..
        } = work;
        gather(&list.order, vx, svx);
        gather(&list.order, vy, svy);
        sum_pairs(list, ax, ay, |a, b, dx, dy| {
            (dx * dx + dy * dy < rr)
                .then(|| self.pair_rate(dx, dy, svx[a] - svx[b], svy[a] - svy[b]))
        });
        scatter(&list.order, ax, ox);
        scatter(&list.order, ay, oy);
    }

    /// [`Lattice::gradient_into`] (with `min_d2`) into `g` and [`Lattice::rate_into`]
    /// into `r` in one pass over the pairs, each pair's σ-norm and φ_α computed once.
    /// Bit-identical to the two calls: the same pairs are summed in the same order.
    #[allow(clippy::too_many_arguments)]
    pub fn gradient_and_rate_into(
        &self,
        xs: &[f64],
        ys: &[f64],
        vx: &[f64],
        vy: &[f64],
        g: (&mut [f64], &mut [f64]),
        r: (&mut [f64], &mut [f64]),
        min_d2: &mut [f64],
        grid: &mut Grid,
    ) {
        let n = xs.len();
        if n < 2 {
            for o in [g.0, g.1, r.0, r.1] {
                o[..n].fill(0.0);
            }
            return;
        }
        let rr = self.r * self.r;
        grid.build(xs, ys, self.r);
        let Grid { list, work } = grid;
        let Sorted {
            ax,
            ay,
            bx,
            by,
            vx: svx,
            vy: svy,
            d2,
        } = work;
        gather(&list.order, vx, svx);
        gather(&list.order, vy, svy);
        gather(&list.order, min_d2, d2);
        for v in [&mut *ax, &mut *ay, &mut *bx, &mut *by] {
            v.clear();
            v.resize(n, 0.0);
        }
        let (sx, sy) = (&list.sx, &list.sy);
        list.for_each_pair(|a, b| {
            let (dx, dy) = (sx[a] - sx[b], sy[a] - sy[b]);
            let r2 = dx * dx + dy * dy;
            d2[a] = d2[a].min(r2);
            d2[b] = d2[b].min(r2);
            if r2 < rr {
                let (f, h) = self.pair_both(dx, dy, svx[a] - svx[b], svy[a] - svy[b]);
                (ax[a], ay[a], ax[b], ay[b]) =
                    (ax[a] + f[0], ay[a] + f[1], ax[b] - f[0], ay[b] - f[1]);
                (bx[a], by[a], bx[b], by[b]) =
                    (bx[a] + h[0], by[a] + h[1], bx[b] - h[0], by[b] - h[1]);
            }
        });
        for (from, to) in [(&*ax, g.0), (&*ay, g.1), (&*bx, r.0), (&*by, r.1)] {
            scatter(&list.order, from, to);
        }
        list.nearest_beyond(rr, d2);
        scatter(&list.order, d2, min_d2);
    }

    /// β(x) of eq. (19) for the lattice: the largest pair-block bound
    /// [`Lattice::pair_hessian_bound`], or the largest diagonal block (the sum over an
    /// agent's neighbours), whichever is larger.
    pub fn hessian_bound(&self, xs: &[f64], ys: &[f64], grid: &mut Grid) -> f64 {
        let n = xs.len();
        if n < 2 {
            return 0.0;
        }
        grid.build(xs, ys, self.r);
        let rr = self.r * self.r;
        let Grid { list, work } = grid;
        let diag = &mut work.ax;
        diag.clear();
        diag.resize(n, 0.0);
        let mut beta: f64 = 0.0;
        let (sx, sy) = (&list.sx, &list.sy);
        list.for_each_pair(|a, b| {
            let (dx, dy) = (sx[a] - sx[b], sy[a] - sy[b]);
            if dx * dx + dy * dy < rr {
                let h = self.pair_hessian_bound(dx, dy);
                beta = beta.max(h);
                diag[a] += h;
                diag[b] += h;
            }
        });
        diag.iter().copied().fold(beta, f64::max)
    }

    /// `J = ℓ·Σ_{i<j} ψ_α(s_ij)` over every pair (O(N²); for tests and diagnostics).
    pub fn energy(&self, xs: &[f64], ys: &[f64]) -> f64 {
        let n = xs.len();
        let mut e = 0.0;
        for i in 0..n {
            for j in (i + 1)..n {
                e += self.pair_energy(xs[i] - xs[j], ys[i] - ys[j]);
            }
        }
        e
    }
}

/// Zeroes `(ax, ay)` (one per sorted agent), then for every pair `(a, b)` the cell list
/// visits, with `(dx, dy) = x_a − x_b`, adds `term(a, b, dx, dy)` to agent a and
/// subtracts it from agent b (Newton's third law: each unordered pair once). Indices are
/// in the list's sorted order, so the loop walks memory in cell order.
fn sum_pairs(
    list: &CellList,
    ax: &mut Vec<f64>,
    ay: &mut Vec<f64>,
    mut term: impl FnMut(usize, usize, f64, f64) -> Option<[f64; 2]>,
) {
    let n = list.order.len();
    for v in [&mut *ax, &mut *ay] {
        v.clear();
        v.resize(n, 0.0);
    }
    let (sx, sy) = (&list.sx, &list.sy);
    list.for_each_pair(|a, b| {
        if let Some(f) = term(a, b, sx[a] - sx[b], sy[a] - sy[b]) {
            ax[a] += f[0];
            ay[a] += f[1];
            ax[b] -= f[0];
            ay[b] -= f[1];
        }
    });
}

/// `to[a] = from[order[a]]`.
fn gather(order: &[u32], from: &[f64], to: &mut Vec<f64>) {
    to.clear();
    to.extend(order.iter().map(|&i| from[i as usize]));
}

/// `to[order[a]] = from[a]`.
fn scatter(order: &[u32], from: &[f64], to: &mut [f64]) {
    for (&i, &v) in order.iter().zip(from) {
        to[i as usize] = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud(n: usize, side: f64) -> (Vec<f64>, Vec<f64>) {
        let mut s = 99u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| (side * next(), side * next())).unzip()
    }

    #[test]
    fn the_swarm_gradient_matches_a_finite_difference_of_the_energy() {
        let l = Lattice::with_spacing(100.0).unwrap();
        let (mut xs, ys) = cloud(40, 500.0);
        let n = xs.len();
        let (mut gx, mut gy) = (vec![0.0; n], vec![0.0; n]);
        l.gradient_into(&xs, &ys, &mut gx, &mut gy, None, &mut Grid::default());
        assert!(
            gx.iter().any(|v| v.abs() > 0.1),
            "the test needs interacting pairs"
        );
        let h = 1e-4;
        for i in [0, 7, 19, 33] {
            let x0 = xs[i];
            xs[i] = x0 + h;
            let ep = l.energy(&xs, &ys);
            xs[i] = x0 - h;
            let em = l.energy(&xs, &ys);
            xs[i] = x0;
            let f = (ep - em) / (2.0 * h);
            assert!(
                (f - gx[i]).abs() < 1e-6 * (1.0 + f.abs()),
                "{i}: {f} vs {}",
                gx[i]
            );
        }
        // Newton's third law: the forces sum to zero.
        assert!(gx.iter().sum::<f64>().abs() < 1e-9 && gy.iter().sum::<f64>().abs() < 1e-9);
    }

    #[test]
    fn the_cell_list_gives_the_all_pairs_sums_and_the_true_nearest_neighbour() {
        let l = Lattice::with_spacing(100.0).unwrap();
        let (xs, ys) = cloud(600, 4000.0);
        let n = xs.len();
        let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
        l.gradient_into(
            &xs,
            &ys,
            &mut gx,
            &mut gy,
            Some(&mut d2),
            &mut Grid::default(),
        );
        let vx: Vec<f64> = (0..n).map(|i| (i % 7) as f64 - 3.0).collect();
        let vy: Vec<f64> = (0..n).map(|i| (i % 5) as f64 - 2.0).collect();
        let (mut rx, mut ry) = (vec![0.0; n], vec![0.0; n]);
        l.rate_into(&xs, &ys, &vx, &vy, &mut rx, &mut ry, &mut Grid::default());
        for i in 0..n {
            let (mut ax, mut ay, mut bx, mut by, mut m) = (0.0, 0.0, 0.0, 0.0, f64::INFINITY);
            for j in 0..n {
                if j == i {
                    continue;
                }
                let (dx, dy) = (xs[i] - xs[j], ys[i] - ys[j]);
                let f = l.pair_gradient(dx, dy);
                let r = l.pair_rate(dx, dy, vx[i] - vx[j], vy[i] - vy[j]);
                (ax, ay, bx, by) = (ax + f[0], ay + f[1], bx + r[0], by + r[1]);
                m = m.min(dx * dx + dy * dy);
            }
            assert!((ax - gx[i]).abs() < 1e-12 * (1.0 + ax.abs()) && (ay - gy[i]).abs() < 1e-9);
            assert!((bx - rx[i]).abs() < 1e-9 && (by - ry[i]).abs() < 1e-9);
            assert_eq!(m, d2[i], "nearest neighbour of {i}");
        }
    }

    #[test]
    fn the_joint_pass_gives_the_bits_of_the_gradient_and_the_rate_apart() {
        let l = Lattice::with_spacing(100.0).unwrap();
        // Spread enough that some agents have no neighbour within range.
        let (xs, ys) = cloud(900, 5000.0);
        let n = xs.len();
        let vx: Vec<f64> = (0..n).map(|i| ((i * 37) % 11) as f64 - 5.3).collect();
        let vy: Vec<f64> = (0..n).map(|i| ((i * 17) % 13) as f64 - 6.1).collect();
        let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
        let mut grid = Grid::default();
        l.gradient_into(&xs, &ys, &mut gx, &mut gy, Some(&mut d2), &mut grid);
        let (mut rx, mut ry) = (vec![0.0; n], vec![0.0; n]);
        l.rate_into(&xs, &ys, &vx, &vy, &mut rx, &mut ry, &mut Grid::default());
        let (mut jgx, mut jgy, mut jd2) = (vec![1.0; n], vec![1.0; n], vec![f64::INFINITY; n]);
        let (mut jrx, mut jry) = (vec![1.0; n], vec![1.0; n]);
        l.gradient_and_rate_into(
            &xs,
            &ys,
            &vx,
            &vy,
            (&mut jgx, &mut jgy),
            (&mut jrx, &mut jry),
            &mut jd2,
            &mut Grid::default(),
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert!(
            d2.iter().any(|&d| d > l.r * l.r),
            "the test needs isolated agents"
        );
        assert!(
            rx.iter().any(|v| v.abs() > 1e-3),
            "the test needs interacting pairs"
        );
        for (a, b) in [
            (&gx, &jgx),
            (&gy, &jgy),
            (&rx, &jrx),
            (&ry, &jry),
            (&d2, &jd2),
        ] {
            assert_eq!(bits(a), bits(b));
        }
    }

    #[test]
    fn the_force_vanishes_at_the_spacing_and_beyond_the_range() {
        let l = Lattice::with_spacing(100.0).unwrap();
        let g = l.pair_gradient(100.0, 0.0);
        assert!(g[0].abs() < 1e-12, "{g:?}");
        assert_eq!(l.pair_gradient(120.0, 0.0), [0.0, 0.0]);
        assert_eq!(l.pair_gradient(0.0, 130.0), [0.0, 0.0]);
        // Repulsive inside d, attractive between d and r (as ∇_i J along x_i − x_j).
        assert!(l.pair_gradient(60.0, 0.0)[0] < 0.0);
        assert!(l.pair_gradient(110.0, 0.0)[0] > 0.0);
    }

    #[test]
    fn the_pair_gradient_is_the_derivative_of_the_pair_energy() {
        let l = Lattice::new(80.0, 110.0, 0.3, 0.2, 2.0, 9.0).unwrap();
        let h = 1e-4;
        for &(dx, dy) in &[
            (30.0, 10.0),
            (-55.0, 40.0),
            (70.0, -20.0),
            (5.0, 90.0),
            (1.0, 2.0),
        ] {
            let g = l.pair_gradient(dx, dy);
            let fx = (l.pair_energy(dx + h, dy) - l.pair_energy(dx - h, dy)) / (2.0 * h);
            let fy = (l.pair_energy(dx, dy + h) - l.pair_energy(dx, dy - h)) / (2.0 * h);
            assert!(
                (fx - g[0]).abs() < 1e-6 * (1.0 + g[0].abs()),
                "{fx} vs {}",
                g[0]
            );
            assert!(
                (fy - g[1]).abs() < 1e-6 * (1.0 + g[1].abs()),
                "{fy} vs {}",
                g[1]
            );
        }
    }

    #[test]
    fn the_pair_rate_is_the_time_derivative_of_the_pair_gradient() {
        let l = Lattice::with_spacing(100.0).unwrap();
        let h = 1e-5;
        for &(dx, dy, vx, vy) in &[
            (30.0, 10.0, 3.0, -1.0),
            (-75.0, 40.0, -2.0, 5.0),
            (100.0, 10.0, 1.0, 1.0),
            (5.0, 2.0, 7.0, 0.5),
        ] {
            let r = l.pair_rate(dx, dy, vx, vy);
            let p = l.pair_gradient(dx + h * vx, dy + h * vy);
            let m = l.pair_gradient(dx - h * vx, dy - h * vy);
            for k in 0..2 {
                let f = (p[k] - m[k]) / (2.0 * h);
                assert!((f - r[k]).abs() < 1e-6 * (1.0 + f.abs()), "{f} vs {}", r[k]);
            }
        }
    }

    #[test]
    fn the_hessian_bound_holds_against_finite_differences() {
        let l = Lattice::with_spacing(100.0).unwrap();
        let h = 1e-5;
        for &(dx, dy) in &[(30.0, 10.0), (-75.0, 40.0), (90.0, 30.0), (2.0, 1.0)] {
            let mut m = [[0.0; 2]; 2];
            #[allow(clippy::needless_range_loop)]
            for c in 0..2 {
                let e = if c == 0 { [h, 0.0] } else { [0.0, h] };
                let p = l.pair_gradient(dx + e[0], dy + e[1]);
                let q = l.pair_gradient(dx - e[0], dy - e[1]);
                m[0][c] = (p[0] - q[0]) / (2.0 * h);
                m[1][c] = (p[1] - q[1]) / (2.0 * h);
            }
            // Spectral norm of a 2×2 matrix ≤ its Frobenius norm; check the exact one.
            let (a, b, c, d) = (m[0][0], m[0][1], m[1][0], m[1][1]);
            let t = a * a + b * b + c * c + d * d;
            let det = a * d - b * c;
            let norm = ((t + (t * t - 4.0 * det * det).max(0.0).sqrt()) / 2.0).sqrt();
            let bound = l.pair_hessian_bound(dx, dy);
            assert!(norm <= bound * (1.0 + 1e-6), "{norm} > {bound}");
        }
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        let e = Lattice::new(100.0, 90.0, 0.2, 0.1, 1.0, 2.0).unwrap_err();
        assert!(e.to_string().contains("swarm.lattice.range"), "{e}");
        let e = Lattice::new(100.0, 120.0, 0.2, 0.1, 3.0, 2.0).unwrap_err();
        assert!(e.to_string().contains("swarm.lattice.b"), "{e}");
        assert!(Lattice::new(100.0, 120.0, 1.0, 0.1, 1.0, 2.0).is_err());
    }
}
