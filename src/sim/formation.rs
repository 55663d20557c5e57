//! Formation reconfiguration: the swarm potential of eq. (6) moves from one set of
//! `c2_ij` to another over a blend time, so that the pairs follow their equilibria
//! (eq. 7) instead of jumping.
//!
//! With `w(τ) = 3u² − 2u³`, `u = τ/T` (zero slope at both ends), the repulsion moves
//! geometrically: `c2(w) = c2_a^(1−w)·c2_b^w`, i.e. `δ²(w) = (1−w)·δ_a² + w·δ_b²` by
//! eq. (7). The potential then depends on time, and the feed-forward of the
//! "equivalent" law gains the explicit term `∂/∂t ∇_i J = −Σ_j ċ2_ij·e_ij·(x_i − x_j)`
//! with `ċ2 = c2·ln(c2_b/c2_a)·ẇ`.

use super::change::Spacing;
use crate::error::{Error, Result};
use crate::potential::{Repulsion, SwarmPotential};

/// `c2_ij` for all N UAVs: one value or an N×N matrix.
#[derive(Debug, Clone, PartialEq)]
enum C2s {
    Uniform(f64),
    Matrix(Vec<f64>),
}

impl C2s {
    fn get(&self, n: usize, i: usize, j: usize) -> f64 {
        match self {
            C2s::Uniform(c) => *c,
            C2s::Matrix(m) => m[i * n + j],
        }
    }
}

/// A blend in progress (or finished: `w = 1`).
#[derive(Debug, Clone)]
pub struct Blend {
    n: usize,
    from: C2s,
    to: C2s,
    t0: f64,
    duration: f64,
    /// `ċ2_ij` of the active pairs at the current step (row-major over the active UAVs).
    rate: Vec<f64>,
}

fn c2_of(full: &SwarmPotential) -> C2s {
    match &full.repulsion {
        Repulsion::Uniform(c) => C2s::Uniform(*c),
        Repulsion::Pairwise { c2, .. } => C2s::Matrix(c2.clone()),
        // Refused by Blend::new before it gets here.
        Repulsion::Lattice(_) => C2s::Uniform(f64::NAN),
    }
}

/// `c2 = c1·exp(δ²/c3)` (eq. 7), checked for overflow; the error names `key`.
fn c2_for(key: &str, delta: f64, c1: f64, c3: f64) -> Result<f64> {
    let c = c1 * (delta * delta / c3).exp();
    if c.is_finite() {
        Ok(c)
    } else {
        Err(Error::invalid(
            key,
            format!("δ = {delta} is too large for c3 = {c3}: c2 = c1·exp(δ²/c3) overflows"),
        ))
    }
}

impl Blend {
    /// A blend from the potential `full` (all N UAVs) to `spacing`, starting at `t0`.
    pub fn new(
        full: &SwarmPotential,
        spacing: &Spacing,
        n: usize,
        t0: f64,
        duration: f64,
    ) -> Result<Self> {
        if full.as_lattice().is_some() {
            return Err(Error::invalid(
                "event.kind",
                "a formation change needs swarm.potential = \"gazi\" (the lattice's \
                 spacing is fixed for the run)",
            ));
        }
        let to = match spacing {
            Spacing::Uniform(d) => C2s::Uniform(c2_for("spacing", *d, full.c1, full.c3)?),
            Spacing::Matrix(d) => {
                let mut m = vec![0.0; n * n];
                for i in 0..n {
                    for j in 0..n {
                        if i != j {
                            let key = format!("formation[{i}][{j}]");
                            m[i * n + j] = c2_for(&key, d[i * n + j], full.c1, full.c3)?;
                        }
                    }
                }
                C2s::Matrix(m)
            }
        };
        Ok(Self {
            n,
            from: c2_of(full),
            to,
            t0,
            duration,
            rate: Vec::new(),
        })
    }

    /// `(w, ẇ)` at time `t`.
    fn weight(&self, t: f64) -> (f64, f64) {
        if self.duration <= 0.0 {
            return (1.0, 0.0);
        }
        let u = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        if u >= 1.0 {
            return (1.0, 0.0);
        }
        (u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u) / self.duration)
    }

    /// Whether the blend is over at `t`.
    pub fn finished(&self, t: f64) -> bool {
        self.weight(t).0 >= 1.0
    }

    /// The potential over all N UAVs at the end of the blend.
    pub fn target(&self, c1: f64, c3: f64) -> SwarmPotential {
        let repulsion = match &self.to {
            C2s::Uniform(c) => Repulsion::Uniform(*c),
            C2s::Matrix(m) => Repulsion::Pairwise {
                n: self.n,
                c2: m.clone(),
            },
        };
        SwarmPotential { c1, c3, repulsion }
    }

    /// Writes the potential of the active UAVs `ids` at time `t` into `pot` (whose `c1`
    /// and `c3` are kept), and `ċ2` of their pairs into [`Blend::rate`].
    pub fn apply(&mut self, t: f64, ids: &[usize], pot: &mut SwarmPotential) {
        let (w, wd) = self.weight(t);
        let n = self.n;
        let mix = |a: f64, b: f64| {
            let c = a.powf(1.0 - w) * b.powf(w);
            (c, c * (b / a).ln() * wd)
        };
        if let (C2s::Uniform(a), C2s::Uniform(b)) = (&self.from, &self.to) {
            let (c, r) = mix(*a, *b);
            pot.repulsion = Repulsion::Uniform(c);
            self.rate.clear();
            self.rate.push(r);
            return;
        }
        let m = ids.len();
        let mut c2 = match std::mem::replace(&mut pot.repulsion, Repulsion::Uniform(0.0)) {
            Repulsion::Pairwise { c2, .. } => c2,
            Repulsion::Uniform(_) | Repulsion::Lattice(_) => Vec::new(),
        };
        c2.resize(m * m, 0.0);
        self.rate.resize(m * m, 0.0);
        for (a, &i) in ids.iter().enumerate() {
            for (b, &j) in ids.iter().enumerate() {
                let (c, r) = if i == j {
                    (0.0, 0.0)
                } else {
                    mix(self.from.get(n, i, j), self.to.get(n, i, j))
                };
                c2[a * m + b] = c;
                self.rate[a * m + b] = r;
            }
        }
        pot.repulsion = Repulsion::Pairwise { n: m, c2 };
    }

    /// `ċ2` of the pair of active UAVs `(a, b)` of `m` at the current step.
    pub fn c2_rate(&self, a: usize, b: usize, m: usize) -> f64 {
        match self.rate.len() {
            0 => 0.0,
            1 => self.rate[0],
            _ => self.rate.get(a * m + b).copied().unwrap_or(0.0),
        }
    }

    /// Adds the explicit time term `∂/∂t ∇_i J = −Σ_j ċ2_ij·e_ij·(x_i − x_j)` of the
    /// active UAVs at `(xs, ys)` into `(fx, fy)`: O(N²), only while blending.
    pub fn add_time_term(&self, c3: f64, xs: &[f64], ys: &[f64], fx: &mut [f64], fy: &mut [f64]) {
        let m = xs.len();
        let uniform = self.rate.len() == 1;
        for i in 0..m {
            for j in (i + 1)..m {
                let r = if uniform {
                    self.rate[0]
                } else {
                    self.rate[i * m + j]
                };
                if r == 0.0 {
                    continue;
                }
                let (dx, dy) = (xs[i] - xs[j], ys[i] - ys[j]);
                let e = (-(dx * dx + dy * dy) / c3)
                    .max(crate::potential::EXP_CLAMP)
                    .exp();
                let (tx, ty) = (r * e * dx, r * e * dy);
                fx[i] -= tx;
                fy[i] -= ty;
                fx[j] += tx;
                fy[j] += ty;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grad(pot: &SwarmPotential, xs: &[f64], ys: &[f64]) -> (Vec<f64>, Vec<f64>) {
        pot.gradient(xs, ys)
    }

    #[test]
    fn time_term_matches_a_finite_difference_in_time() {
        // Fixed positions: d/dt ∇J is then the explicit term alone.
        let full = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        let xs = [0.0, 90.0, 40.0, -60.0];
        let ys = [0.0, 10.0, 120.0, 50.0];
        let ids = [0, 1, 2, 3];
        let d: Vec<f64> = (0..16)
            .map(|k| {
                if k / 4 == k % 4 {
                    0.0
                } else {
                    80.0 + 10.0 * ((k / 4 + k % 4) as f64)
                }
            })
            .collect();
        for spacing in [Spacing::Uniform(150.0), Spacing::Matrix(d)] {
            let mut b = Blend::new(&full, &spacing, 4, 10.0, 8.0).unwrap();
            let t = 13.0;
            let h = 1e-5;
            let mut pot = full.clone();
            b.apply(t + h, &ids, &mut pot);
            let (gpx, gpy) = grad(&pot, &xs, &ys);
            b.apply(t - h, &ids, &mut pot);
            let (gmx, gmy) = grad(&pot, &xs, &ys);
            b.apply(t, &ids, &mut pot);
            let (mut fx, mut fy) = (vec![0.0; 4], vec![0.0; 4]);
            b.add_time_term(full.c3, &xs, &ys, &mut fx, &mut fy);
            for i in 0..4 {
                let (ex, ey) = ((gpx[i] - gmx[i]) / (2.0 * h), (gpy[i] - gmy[i]) / (2.0 * h));
                let s = ex.hypot(ey).max(1e-6);
                assert!(
                    (fx[i] - ex).abs() < 1e-5 * s && (fy[i] - ey).abs() < 1e-5 * s,
                    "{i}: {} {} vs {ex} {ey}",
                    fx[i],
                    fy[i]
                );
            }
        }
    }

    #[test]
    fn ends_exactly_at_the_target_spacing() {
        let full = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        let mut b = Blend::new(&full, &Spacing::Uniform(150.0), 3, 0.0, 5.0).unwrap();
        let mut pot = full.clone();
        b.apply(5.0, &[0, 1, 2], &mut pot);
        let want = SwarmPotential::with_spacing(150.0, 0.01, 2000.0).unwrap();
        assert_eq!(pot.repulsion, want.repulsion);
        assert!(b.finished(5.0) && !b.finished(4.99));
        assert!((pot.equilibrium_distance().unwrap() - 150.0).abs() < 1e-9);
    }
}
