//! Gazi's swarm potential, eq. (6):
//! `J_ij = c1/2·‖x_i − x_j‖² + c2_ij·c3/2·exp(−‖x_i − x_j‖²/c3)`.

use super::fastexp::EXP_CLAMP;
use super::fused::{gradient_rate, small_gradient_rate, Vel};
use super::grid::Grid;
use super::kernel::{
    rate_rows, rate_scratch, repulsion, threads, Workspace, PAR_MIN_AGENTS, SMALL_AGENTS,
};
use super::lattice::Lattice;
use super::pairs::{Pairs, C2};
use crate::error::try_filled;
use crate::error::{finite, positive, Error, Result};

/// The largest attraction `c1` (1/s): with coordinates within ±1e12 ft, `c1·r` and the
/// sums over a swarm stay finite.
pub const MAX_C1: f64 = 1e12;

/// The largest `c3` (ft²).
pub const MAX_C3: f64 = 1e24;

/// The largest repulsion magnitude `c2`.
pub const MAX_C2: f64 = 1e250;

/// `0 < c1 ≤ MAX_C1` and `0 < c3 ≤ MAX_C3`.
fn check_constants(c1: f64, c3: f64) -> Result<()> {
    positive("c1", c1)?;
    positive("c3", c3)?;
    if c1 > MAX_C1 {
        return Err(Error::invalid(
            "c1",
            format!("must be ≤ {MAX_C1:e}, got {c1:e}"),
        ));
    }
    if c3 > MAX_C3 {
        return Err(Error::invalid(
            "c3",
            format!("must be ≤ {MAX_C3:e}, got {c3:e}"),
        ));
    }
    Ok(())
}

/// The repulsion magnitude `c2`: one value for every pair, or one per pair (a formation).
#[derive(Debug, Clone, PartialEq)]
pub enum Repulsion {
    /// The same `c2` for every pair; eq. (7) gives the spacing.
    Uniform(f64),
    /// A symmetric N×N matrix of `c2_ij = c1·exp(δ_ij²/c3)`, row-major. The diagonal is unused.
    Pairwise {
        /// Number of agents.
        n: usize,
        /// Row-major N×N `c2_ij`.
        c2: Vec<f64>,
    },
    /// Not eq. (6): Olfati-Saber's α-lattice ([`Lattice`]), finite range, whose spacing
    /// does not depend on N. `c1` and `c3` are then unused (no global attraction).
    Lattice(Lattice),
}

/// The swarm potential of eq. (6) with attraction `c1`, repulsion `c2` and range `c3`.
#[derive(Debug, Clone, PartialEq)]
pub struct SwarmPotential {
    /// Attraction gain c1, 1/s.
    pub c1: f64,
    /// Repulsion range c3, ft².
    pub c3: f64,
    /// Repulsion magnitude c2, uniform or per pair.
    pub repulsion: Repulsion,
}

impl SwarmPotential {
    /// A potential with one `c2` for every pair.
    pub fn new(c1: f64, c2: f64, c3: f64) -> Result<Self> {
        check_constants(c1, c3)?;
        positive("c2", c2)?;
        if c2 > MAX_C2 {
            return Err(Error::invalid(
                "c2",
                format!("must be ≤ {MAX_C2:e}, got {c2:e}"),
            ));
        }
        Ok(Self {
            c1,
            c3,
            repulsion: Repulsion::Uniform(c2),
        })
    }

    /// Solves eq. (7) for `c2`: `c2 = c1·exp(δ²/c3)`, so that pairs settle at `delta`.
    pub fn with_spacing(delta: f64, c1: f64, c3: f64) -> Result<Self> {
        positive("delta", delta)?;
        check_constants(c1, c3)?;
        let c2 = c1 * (delta * delta / c3).exp();
        if c2 <= c1 {
            return Err(Error::invalid(
                "delta",
                format!(
                    "δ²/c3 = {:e} is too small: c2 = c1·exp(δ²/c3) rounds to c1, which has \
                     no spacing (eq. 7)",
                    delta * delta / c3
                ),
            ));
        }
        if !c2.is_finite() {
            return Err(Error::invalid(
                "delta",
                format!(
                    "δ²/c3 = {} is too large: c2 = c1·exp(δ²/c3) overflows",
                    delta * delta / c3
                ),
            ));
        }
        Self::new(c1, c2, c3)
    }

    /// A formation: each pair gets its own spacing δ_ij, through `c2_ij = c1·exp(δ_ij²/c3)`
    /// (docs/paper.md, Fig. 4b). `d` is the row-major N×N matrix of δ_ij; it must be
    /// symmetric with positive off-diagonal entries.
    pub fn formation(d: &[f64], n: usize, c1: f64, c3: f64) -> Result<Self> {
        check_constants(c1, c3)?;
        if d.len() != n * n {
            return Err(Error::invalid(
                "D",
                format!("must be N×N, got {} entries for N = {n}", d.len()),
            ));
        }
        let mut c2 = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let v = d[i * n + j];
                finite(&format!("D[{i}][{j}]"), v)?;
                if i == j {
                    continue;
                }
                if v <= 0.0 {
                    return Err(Error::invalid(
                        format!("D[{i}][{j}]"),
                        format!("must be > 0, got {v}"),
                    ));
                }
                let w = d[j * n + i];
                if (v - w).abs() > 1e-9 * v.abs().max(w.abs()) {
                    return Err(Error::invalid(
                        format!("D[{i}][{j}]"),
                        format!("must be symmetric: D[{i}][{j}] = {v} but D[{j}][{i}] = {w}"),
                    ));
                }
                let c = c1 * (v * v / c3).exp();
                if !c.is_finite() {
                    return Err(Error::invalid(
                        format!("D[{i}][{j}]"),
                        format!("δ = {v} is too large for c3 = {c3}"),
                    ));
                }
                c2[i * n + j] = c;
            }
        }
        // Make it exactly symmetric, so that Σ_i ∇_i J = 0 holds to round-off (Theorem 1).
        for i in 0..n {
            for j in (i + 1)..n {
                let c = 0.5 * (c2[i * n + j] + c2[j * n + i]);
                c2[i * n + j] = c;
                c2[j * n + i] = c;
            }
        }
        Ok(Self {
            c1,
            c3,
            repulsion: Repulsion::Pairwise { n, c2 },
        })
    }

    /// The α-lattice of Olfati-Saber (2006) instead of eq. (6) (`c1`, `c3` are kept
    /// only for what reads them; they do not act).
    pub fn lattice(lattice: Lattice, c1: f64, c3: f64) -> Self {
        Self {
            c1,
            c3,
            repulsion: Repulsion::Lattice(lattice),
        }
    }

    /// The lattice, if this is one.
    pub fn as_lattice(&self) -> Option<&Lattice> {
        match &self.repulsion {
            Repulsion::Lattice(l) => Some(l),
            _ => None,
        }
    }

    /// Eq. (7): `δ = sqrt(c3·ln(c2/c1))`, the distance at which a pair is in equilibrium
    /// (the lattice's `d`). `None` for a formation (each pair has its own), or when
    /// `c2 ≤ c1` (no repulsion zone).
    pub fn equilibrium_distance(&self) -> Option<f64> {
        match &self.repulsion {
            Repulsion::Uniform(c2) if *c2 > self.c1 => {
                // ln(c2/c1), or ln c2 − ln c1 where the ratio leaves the doubles (the
                // same bits wherever it does not).
                let r = c2 / self.c1;
                let l = if r.is_finite() {
                    r.ln()
                } else {
                    c2.ln() - self.c1.ln()
                };
                Some((self.c3 * l).sqrt())
            }
            Repulsion::Lattice(l) => Some(l.d),
            _ => None,
        }
    }

    /// Checks that the potential can act on `n` agents.
    pub fn check_count(&self, n: usize) -> Result<()> {
        match self.repulsion {
            Repulsion::Pairwise { n: m, .. } if m != n => Err(Error::invalid(
                "X",
                format!("the formation is for {m} agents, got {n} positions"),
            )),
            _ => Ok(()),
        }
    }

    /// The potential restricted to the agents in `ids` (for a swarm that lost members).
    pub fn subset(&self, ids: &[usize]) -> SwarmPotential {
        match &self.repulsion {
            Repulsion::Uniform(_) | Repulsion::Lattice(_) => self.clone(),
            Repulsion::Pairwise { n, c2 } => {
                let m = ids.len();
                let mut s = vec![0.0; m * m];
                for (a, &i) in ids.iter().enumerate() {
                    for (b, &j) in ids.iter().enumerate() {
                        s[a * m + b] = c2[i * n + j];
                    }
                }
                SwarmPotential {
                    c1: self.c1,
                    c3: self.c3,
                    repulsion: Repulsion::Pairwise { n: m, c2: s },
                }
            }
        }
    }

    #[inline(always)]
    fn c2_row<'a>(&'a self, i: usize) -> C2Row<'a> {
        match &self.repulsion {
            Repulsion::Uniform(c) => C2Row::Uniform(*c),
            Repulsion::Pairwise { n, c2 } => C2Row::Row(&c2[i * n..(i + 1) * n]),
            Repulsion::Lattice(_) => C2Row::Uniform(0.0),
        }
    }

    /// `c2_ij` for the pair (i, j) (0 for the lattice, which has none).
    #[inline]
    pub fn c2(&self, i: usize, j: usize) -> f64 {
        self.c2_row(i).get(j)
    }

    /// The gradient of eq. (6): row `i` is
    /// `∇_{x_i} J = c1·N·(x_i − x_G) − Σ_{j≠i} (x_i − x_j)·c2_ij·exp(−‖x_i − x_j‖²/c3)`
    /// (docs/paper.md). The attraction goes through the centroid in O(N); the repulsion
    /// visits each unordered pair once and applies it to both agents.
    ///
    /// If `min_d2` is given, `min_d2[i]` is lowered to the smallest squared distance
    /// from agent `i` to any other agent.
    ///
    /// On an armed thread the pair loop stops early once [`crate::interrupt::poll`]
    /// says so; the output is then partial and must be discarded
    /// ([`crate::interrupt::requested`]). The same holds for every pair kernel here.
    pub fn gradient_into(
        &self,
        xs: &[f64],
        ys: &[f64],
        gx: &mut [f64],
        gy: &mut [f64],
        min_d2: Option<&mut [f64]>,
    ) {
        let n = xs.len();
        debug_assert!(ys.len() == n && gx.len() == n && gy.len() == n);
        if n == 0 {
            return;
        }
        WS.with(|ws| match ws.try_borrow_mut() {
            Ok(mut ws) => self.gradient_with(xs, ys, gx, gy, min_d2, &mut ws, threads()),
            Err(_) => {
                self.gradient_with(xs, ys, gx, gy, min_d2, &mut Workspace::default(), threads())
            }
        });
    }

    /// Like [`SwarmPotential::gradient_into`], reusing `ws` (no allocation) and with an
    /// explicit thread count. The result does not depend on `threads`.
    #[allow(clippy::too_many_arguments)]
    pub fn gradient_with(
        &self,
        xs: &[f64],
        ys: &[f64],
        gx: &mut [f64],
        gy: &mut [f64],
        min_d2: Option<&mut [f64]>,
        ws: &mut Workspace,
        threads: usize,
    ) {
        let n = xs.len();
        if n == 0 {
            return;
        }
        if let Repulsion::Lattice(l) = &self.repulsion {
            // This thread's cell list, which the rate (the feed-forward) then finds
            // built for the same positions.
            return with_grid(|g| l.gradient_into(xs, ys, gx, gy, min_d2, g));
        }
        let (cx, cy) = centroid(xs, ys);
        let k = self.c1 * n as f64;
        for i in 0..n {
            gx[i] = k * (xs[i] - cx);
            gy[i] = k * (ys[i] - cy);
        }
        self.repulsion_into(xs, ys, gx, gy, min_d2, ws, threads);
    }

    #[allow(clippy::too_many_arguments)]
    fn repulsion_into(
        &self,
        xs: &[f64],
        ys: &[f64],
        gx: &mut [f64],
        gy: &mut [f64],
        min_d2: Option<&mut [f64]>,
        ws: &mut Workspace,
        threads: usize,
    ) {
        if let Some(p) = self.pairs(xs, ys) {
            repulsion(&p, self.c1, gx, gy, min_d2, ws, threads);
        }
    }

    /// The Gazi pair kernel's view of this potential at `(xs, ys)` (`None` for the
    /// lattice, which has its own).
    fn pairs<'a>(&'a self, xs: &'a [f64], ys: &'a [f64]) -> Option<Pairs<'a>> {
        let c2 = match &self.repulsion {
            Repulsion::Uniform(c) => C2::Uniform(*c),
            Repulsion::Pairwise { c2, .. } => C2::Matrix(c2),
            Repulsion::Lattice(_) => return None,
        };
        Some(Pairs {
            xs,
            ys,
            c2,
            inv_c3: 1.0 / self.c3,
        })
    }

    /// [`SwarmPotential::gradient`] that reports exhaustion as [`Error::OutOfMemory`]
    /// instead of aborting: the outputs and this thread's workspace are reserved first.
    pub fn try_gradient(&self, xs: &[f64], ys: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = xs.len();
        let gx = try_filled("gradient", n, 0.0)?;
        let gy = try_filled("gradient", n, 0.0)?;
        if let Some(p) = self.pairs(xs, ys) {
            WS.with(|ws| match ws.try_borrow_mut() {
                Ok(mut ws) => ws.try_reserve(&p, self.c1, threads()),
                Err(_) => Ok(()),
            })?;
        }
        let (mut gx, mut gy) = (gx, gy);
        self.gradient_into(xs, ys, &mut gx, &mut gy, None);
        Ok((gx, gy))
    }

    /// [`SwarmPotential::gradient_rate_into`] into fresh vectors, reporting exhaustion
    /// as [`Error::OutOfMemory`] instead of aborting.
    pub fn try_gradient_rate(
        &self,
        xs: &[f64],
        ys: &[f64],
        vx: &[f64],
        vy: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = xs.len();
        let mut ox = try_filled("gradient_rate", n, 0.0)?;
        let mut oy = try_filled("gradient_rate", n, 0.0)?;
        let mut scratch = try_filled("gradient_rate", rate_scratch(n), 0.0)?;
        self.gradient_rate_with(xs, ys, vx, vy, &mut ox, &mut oy, &mut scratch);
        Ok((ox, oy))
    }

    /// The gradient as a fresh pair of vectors.
    pub fn gradient(&self, xs: &[f64], ys: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut gx = vec![0.0; xs.len()];
        let mut gy = vec![0.0; xs.len()];
        self.gradient_into(xs, ys, &mut gx, &mut gy, None);
        (gx, gy)
    }

    /// J(x) of eq. (1) with the pair term of eq. (6), summed over `j = i+1 … N`.
    /// NaN if the armed caller was interrupted ([`crate::interrupt`]).
    pub fn energy(&self, xs: &[f64], ys: &[f64]) -> f64 {
        if let Repulsion::Lattice(l) = &self.repulsion {
            return l.energy(xs, ys);
        }
        let n = xs.len();
        let inv_c3 = 1.0 / self.c3;
        let mut att = 0.0;
        let mut rep = 0.0;
        let every = crate::interrupt::rows_per_poll(n);
        for i in 0..n {
            if i % every == 0 && crate::interrupt::poll() {
                return f64::NAN;
            }
            let row = self.c2_row(i);
            for j in (i + 1)..n {
                let dx = xs[i] - xs[j];
                let dy = ys[i] - ys[j];
                let r2 = dx * dx + dy * dy;
                att += r2;
                rep += row.get(j) * (-r2 * inv_c3).max(EXP_CLAMP).exp();
            }
        }
        0.5 * self.c1 * att + 0.5 * self.c3 * rep
    }

    /// The exact time derivative of the gradient along velocities `(vx, vy)` (docs/paper.md):
    /// `d/dt ∇_i J = c1·N·(v_i − v_G) − Σ_j [(v_i − v_j)·c2_ij·e_ij
    ///  − (x_i − x_j)·(2·c2_ij/c3)·e_ij·((x_i − x_j)·(v_i − v_j))]`.
    /// This is the feed-forward of the "equivalent" control law.
    pub fn gradient_rate_into(
        &self,
        xs: &[f64],
        ys: &[f64],
        vx: &[f64],
        vy: &[f64],
        out_x: &mut [f64],
        out_y: &mut [f64],
    ) {
        let mut scratch = Vec::new();
        self.gradient_rate_with(xs, ys, vx, vy, out_x, out_y, &mut scratch);
    }

    /// Like [`SwarmPotential::gradient_rate_into`], reusing `scratch` (no allocation once
    /// it has grown). The row loop is split in two passes, as in the gradient kernel, so
    /// that it vectorises: a straight loop over j that updates agents j and stores each
    /// term, then a fixed-order lane sum for agent i.
    #[allow(clippy::too_many_arguments)]
    pub fn gradient_rate_with(
        &self,
        xs: &[f64],
        ys: &[f64],
        vx: &[f64],
        vy: &[f64],
        out_x: &mut [f64],
        out_y: &mut [f64],
        scratch: &mut Vec<f64>,
    ) {
        let n = xs.len();
        if n == 0 {
            return;
        }
        if let Repulsion::Lattice(l) = &self.repulsion {
            return with_grid(|g| l.rate_into(xs, ys, vx, vy, out_x, out_y, g));
        }
        let (cvx, cvy) = centroid(vx, vy);
        let k = self.c1 * n as f64;
        for i in 0..n {
            out_x[i] = k * (vx[i] - cvx);
            out_y[i] = k * (vy[i] - cvy);
        }
        let inv_c3 = 1.0 / self.c3;
        let c2 = match &self.repulsion {
            Repulsion::Uniform(c) => C2::Uniform(*c),
            Repulsion::Pairwise { c2, .. } => C2::Matrix(c2),
            Repulsion::Lattice(_) => return, // handled above
        };
        let p = Pairs { xs, ys, c2, inv_c3 };
        rate_rows(&p, Vel { vx, vy }, out_x, out_y, scratch);
    }

    /// The gradient ([`SwarmPotential::gradient_with`], with each agent's smallest
    /// squared distance lowered into `min_d2`) and its exact rate along `(vx, vy)`
    /// ([`SwarmPotential::gradient_rate_with`]) into `(rx, ry)`, in one pair pass where
    /// the kernel has one (eq. 6 with `0 < N < PAR_MIN_AGENTS`,
    /// [`super::fused`]; the α-lattice at every N, [`Lattice::gradient_and_rate_into`]); the results are bit-identical to the two calls. Returns
    /// whether the rate was computed (`false`: only the gradient was, and the caller
    /// computes the rate itself).
    #[allow(clippy::too_many_arguments)]
    pub fn gradient_and_rate_with(
        &self,
        xs: &[f64],
        ys: &[f64],
        vx: &[f64],
        vy: &[f64],
        g: (&mut [f64], &mut [f64]),
        r: (&mut [f64], &mut [f64]),
        min_d2: &mut [f64],
        ws: &mut Workspace,
        threads: usize,
    ) -> bool {
        let n = xs.len();
        if let Repulsion::Lattice(l) = &self.repulsion {
            with_grid(|grid| l.gradient_and_rate_into(xs, ys, vx, vy, g, r, min_d2, grid));
            return true;
        }
        let (gx, gy) = g;
        let Some(p) = self.pairs(xs, ys).filter(|_| n > 0 && n < PAR_MIN_AGENTS) else {
            self.gradient_with(xs, ys, gx, gy, Some(min_d2), ws, threads);
            return false;
        };
        let (rx, ry) = r;
        let k = self.c1 * n as f64;
        let (cx, cy) = centroid(xs, ys);
        let (cvx, cvy) = centroid(vx, vy);
        for i in 0..n {
            gx[i] = k * (xs[i] - cx);
            gy[i] = k * (ys[i] - cy);
            rx[i] = k * (vx[i] - cvx);
            ry[i] = k * (vy[i] - cvy);
        }
        let v = Vel { vx, vy };
        if n <= SMALL_AGENTS {
            small_gradient_rate(&p, v, (gx, gy), (rx, ry), min_d2);
        } else {
            gradient_rate(&p, v, (gx, gy), (rx, ry), min_d2, ws, threads);
        }
        true
    }

    /// β(x) of eq. (19): an upper bound on the norm of every block `∇_{x_j}∇_{x_i} J`.
    /// For j ≠ i the block is `−[g_ij·I + (2·c2_ij/c3)·e_ij·d·dᵀ]`, bounded by
    /// `|g_ij| + 2·c2_ij·e_ij·r²/c3`; the diagonal block is bounded by the sum over j.
    /// NaN if the armed caller was interrupted ([`crate::interrupt`]).
    pub fn hessian_bound(&self, xs: &[f64], ys: &[f64]) -> f64 {
        if let Repulsion::Lattice(l) = &self.repulsion {
            return with_grid(|g| l.hessian_bound(xs, ys, g));
        }
        let n = xs.len();
        let inv_c3 = 1.0 / self.c3;
        let mut diag = vec![0.0; n];
        let mut beta: f64 = 0.0;
        let every = crate::interrupt::rows_per_poll(n);
        for i in 0..n {
            if i % every == 0 && crate::interrupt::poll() {
                return f64::NAN;
            }
            let row = self.c2_row(i);
            for j in (i + 1)..n {
                let dx = xs[i] - xs[j];
                let dy = ys[i] - ys[j];
                let r2 = dx * dx + dy * dy;
                let w = row.get(j) * (-r2 * inv_c3).max(EXP_CLAMP).exp();
                let b = (self.c1 - w).abs() + 2.0 * w * r2 * inv_c3;
                beta = beta.max(b);
                diag[i] += b;
                diag[j] += b;
            }
        }
        diag.into_iter().fold(beta, f64::max)
    }
}

thread_local! {
    /// One workspace (and worker pool) per calling thread, kept between calls.
    static WS: std::cell::RefCell<Workspace> = std::cell::RefCell::new(Workspace::default());
}

enum C2Row<'a> {
    Uniform(f64),
    Row(&'a [f64]),
}

impl C2Row<'_> {
    #[inline(always)]
    fn get(&self, j: usize) -> f64 {
        match self {
            C2Row::Uniform(c) => *c,
            C2Row::Row(r) => r[j],
        }
    }
}

/// Runs `f` with this thread's cell list (a fresh one if it is in use).
fn with_grid<R>(f: impl FnOnce(&mut Grid) -> R) -> R {
    thread_local! {
        static GRID: std::cell::RefCell<Grid> = std::cell::RefCell::new(Grid::default());
    }
    GRID.with(|g| match g.try_borrow_mut() {
        Ok(mut g) => f(&mut g),
        Err(_) => f(&mut Grid::default()),
    })
}

/// The mean of the points, eq. (8).
pub fn centroid(xs: &[f64], ys: &[f64]) -> (f64, f64) {
    let n = xs.len().max(1) as f64;
    (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Guards eq. (7) where c2/c1 leaves the doubles (it gave ∞): δ² = c3·(ln c2 − ln c1).
    #[test]
    fn equilibrium_distance_survives_an_extreme_ratio() {
        for (c1, c2, c3) in [(0.01, 1e200, 1e4), (1e-300, 1e10, 1e4)] {
            let want = (c3 * (f64::ln(c2) - f64::ln(c1))).sqrt();
            let got = SwarmPotential::new(c1, c2, c3)
                .unwrap()
                .equilibrium_distance()
                .unwrap();
            assert!((got - want).abs() <= 1e-12 * want, "{got} vs {want}");
        }
        assert!(SwarmPotential::new(1e300, 1e301, 1e4).is_err());
        assert!(SwarmPotential::new(0.01, 1e308, 1e4).is_err());
        assert!(SwarmPotential::with_spacing(1e-300, 0.01, 2000.0).is_err());
    }

    fn naive_gradient(p: &SwarmPotential, xs: &[f64], ys: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = xs.len();
        let mut gx = vec![0.0; n];
        let mut gy = vec![0.0; n];
        for i in 0..n {
            for j in 0..n {
                if i == j {
                    continue;
                }
                let dx = xs[i] - xs[j];
                let dy = ys[i] - ys[j];
                let r2 = dx * dx + dy * dy;
                let g = p.c1 - p.c2(i, j) * (-r2 / p.c3).exp();
                gx[i] += dx * g;
                gy[i] += dy * g;
            }
        }
        (gx, gy)
    }

    #[test]
    fn eq7_spacing_is_275_7_for_the_paper_constants() {
        let p = SwarmPotential::new(0.01, 20.0, 1e4).unwrap();
        let d = p.equilibrium_distance().unwrap();
        assert!((d - (1e4f64 * 2000f64.ln()).sqrt()).abs() < 1e-12);
        assert!((d - 275.70).abs() < 5e-3, "{d}");
    }

    #[test]
    fn centroid_form_matches_the_plain_double_loop() {
        let xs = [0.0, 130.0, -40.0, 77.0, 300.0];
        let ys = [10.0, -60.0, 90.0, 5.0, -250.0];
        let p = SwarmPotential::new(0.01, 20.0, 1e4).unwrap();
        let (gx, gy) = p.gradient(&xs, &ys);
        let (nx, ny) = naive_gradient(&p, &xs, &ys);
        for i in 0..xs.len() {
            assert!((gx[i] - nx[i]).abs() < 1e-12 * (1.0 + nx[i].abs()));
            assert!((gy[i] - ny[i]).abs() < 1e-12 * (1.0 + ny[i].abs()));
        }
    }

    #[test]
    fn formation_rejects_asymmetry_and_nonpositive_entries() {
        let d = [0.0, 100.0, 120.0, 0.0];
        assert!(SwarmPotential::formation(&d, 2, 0.01, 1e4).is_err());
        let d = [0.0, -1.0, -1.0, 0.0];
        assert!(SwarmPotential::formation(&d, 2, 0.01, 1e4).is_err());
    }

    #[test]
    fn gradient_rate_matches_a_finite_difference_along_the_motion() {
        let xs = [0.0, 60.0, -40.0, 20.0];
        let ys = [0.0, 30.0, 50.0, -70.0];
        let vx = [3.0, -2.0, 1.0, 4.0];
        let vy = [-1.0, 2.5, 0.5, -3.0];
        let p = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        let mut rx = [0.0; 4];
        let mut ry = [0.0; 4];
        p.gradient_rate_into(&xs, &ys, &vx, &vy, &mut rx, &mut ry);
        let h = 1e-4;
        let at = |s: f64| {
            let x: Vec<f64> = xs.iter().zip(&vx).map(|(a, b)| a + s * b).collect();
            let y: Vec<f64> = ys.iter().zip(&vy).map(|(a, b)| a + s * b).collect();
            p.gradient(&x, &y)
        };
        let (px, py) = at(h);
        let (mx, my) = at(-h);
        for i in 0..4 {
            let fx = (px[i] - mx[i]) / (2.0 * h);
            let fy = (py[i] - my[i]) / (2.0 * h);
            assert!(
                (fx - rx[i]).abs() < 1e-6 * (1.0 + fx.abs()),
                "{i}: {fx} vs {}",
                rx[i]
            );
            assert!(
                (fy - ry[i]).abs() < 1e-6 * (1.0 + fy.abs()),
                "{i}: {fy} vs {}",
                ry[i]
            );
        }
    }
}
