//! Gazi's potential (eq. 6) in D dimensions:
//! `J_ij = c1/2·‖x_i − x_j‖² + c2_ij·c3/2·exp(−‖x_i − x_j‖²/c3)`.
//!
//! Nothing in eq. (6), its gradient or its Hessian is planar; these are the formulas
//! of [`crate::potential::SwarmPotential`] over `[f64; D]` points (one unordered pair at
//! a time, applied to both agents). The Olfati-Saber lattice has no D-dimensional form
//! here: [`crate::sim3`] refuses it.

use super::vector::Vector;
use crate::potential::{SwarmPotential, EXP_CLAMP};

/// `exp(max(−r²/c3, EXP_CLAMP))·c2_ij`.
#[inline]
fn weight(pot: &SwarmPotential, i: usize, j: usize, r2: f64) -> f64 {
    pot.c2(i, j) * (-r2 / pot.c3).max(EXP_CLAMP).exp()
}

fn centroid<const D: usize>(x: &[Vector<D>]) -> Vector<D> {
    let inv = 1.0 / x.len().max(1) as f64;
    std::array::from_fn(|k| x.iter().map(|p| p[k]).sum::<f64>() * inv)
}

/// `g[i] = ∇_{x_i} J = c1·N·(x_i − x_G) − Σ_{j≠i} (x_i − x_j)·c2_ij·exp(−‖x_i − x_j‖²/c3)`;
/// `min_d2[i]` is lowered to agent i's smallest squared distance to another agent.
pub fn gradient<const D: usize>(
    pot: &SwarmPotential,
    x: &[Vector<D>],
    g: &mut [Vector<D>],
    min_d2: &mut [f64],
) {
    let n = x.len();
    let c = centroid(x);
    let k = pot.c1 * n as f64;
    for i in 0..n {
        g[i] = std::array::from_fn(|d| k * (x[i][d] - c[d]));
    }
    for i in 0..n {
        for j in (i + 1)..n {
            let d: Vector<D> = std::array::from_fn(|m| x[i][m] - x[j][m]);
            let r2: f64 = d.iter().map(|a| a * a).sum();
            min_d2[i] = min_d2[i].min(r2);
            min_d2[j] = min_d2[j].min(r2);
            let w = weight(pot, i, j, r2);
            for m in 0..D {
                g[i][m] -= w * d[m];
                g[j][m] += w * d[m];
            }
        }
    }
}

/// `r[i] = d/dt ∇_{x_i} J` for velocities `v`: `c1·N·(v_i − v_G) − Σ_j w_ij·(v_ij −
/// (2/c3)·(x_ij·v_ij)·x_ij)` with `w_ij = c2_ij·exp(−‖x_ij‖²/c3)` (the exact Hessian times
/// the velocities, the "equivalent" law's feed-forward).
pub fn gradient_rate<const D: usize>(
    pot: &SwarmPotential,
    x: &[Vector<D>],
    v: &[Vector<D>],
    r: &mut [Vector<D>],
) {
    let n = x.len();
    let c = centroid(v);
    let k = pot.c1 * n as f64;
    for i in 0..n {
        r[i] = std::array::from_fn(|d| k * (v[i][d] - c[d]));
    }
    for i in 0..n {
        for j in (i + 1)..n {
            let d: Vector<D> = std::array::from_fn(|m| x[i][m] - x[j][m]);
            let dv: Vector<D> = std::array::from_fn(|m| v[i][m] - v[j][m]);
            let r2: f64 = d.iter().map(|a| a * a).sum();
            let dd: f64 = (0..D).map(|m| d[m] * dv[m]).sum();
            let w = weight(pot, i, j, r2);
            let s = 2.0 * dd / pot.c3;
            for m in 0..D {
                let t = w * (dv[m] - s * d[m]);
                r[i][m] -= t;
                r[j][m] += t;
            }
        }
    }
}

/// Adds the explicit time term of a potential that moves (a formation blend,
/// [`crate::sim::Blend`]): `r[a] += ∂/∂t ∇_a J = −Σ_b ċ2_ab·exp(−‖x_ab‖²/c3)·x_ab`,
/// with `ċ2` from `blend` for the `m` UAVs at `x`.
pub fn add_blend_term<const D: usize>(
    blend: &crate::sim::Blend,
    c3: f64,
    x: &[Vector<D>],
    r: &mut [Vector<D>],
) {
    let m = x.len();
    for a in 0..m {
        for b in (a + 1)..m {
            let d: Vector<D> = std::array::from_fn(|k| x[a][k] - x[b][k]);
            let r2: f64 = d.iter().map(|v| v * v).sum();
            let w = blend.c2_rate(a, b, m) * (-r2 / c3).max(EXP_CLAMP).exp();
            for k in 0..D {
                r[a][k] -= w * d[k];
                r[b][k] += w * d[k];
            }
        }
    }
}

/// β(x) of eq. (19), as [`SwarmPotential::hessian_bound`]: each off-diagonal block
/// `−[w_ij·I − c1·I + (2·w_ij/c3)·d·dᵀ]` is bounded by `|c1 − w_ij| + 2·w_ij·r²/c3`, a
/// diagonal block by its row's sum.
pub fn hessian_bound<const D: usize>(pot: &SwarmPotential, x: &[Vector<D>]) -> f64 {
    let n = x.len();
    let mut diag = vec![0.0; n];
    let mut beta: f64 = 0.0;
    for i in 0..n {
        for j in (i + 1)..n {
            let r2: f64 = (0..D).map(|m| (x[i][m] - x[j][m]).powi(2)).sum();
            let w = weight(pot, i, j, r2);
            let b = (pot.c1 - w).abs() + 2.0 * w * r2 / pot.c3;
            beta = beta.max(b);
            diag[i] += b;
            diag[j] += b;
        }
    }
    diag.into_iter().fold(beta, f64::max)
}

/// `J(x)` of eq. (6), summed over unordered pairs.
pub fn energy<const D: usize>(pot: &SwarmPotential, x: &[Vector<D>]) -> f64 {
    let n = x.len();
    let mut e = 0.0;
    for i in 0..n {
        for j in (i + 1)..n {
            let r2: f64 = (0..D).map(|m| (x[i][m] - x[j][m]).powi(2)).sum();
            let rep = pot.c2(i, j) * pot.c3 * 0.5 * (-r2 / pot.c3).max(EXP_CLAMP).exp();
            e += 0.5 * pot.c1 * r2 + rep;
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::uniform;

    fn cloud<const D: usize>(n: usize, seed: u64) -> Vec<Vector<D>> {
        let mut u = uniform(seed);
        (0..n)
            .map(|_| std::array::from_fn(|_| 600.0 * (u() - 0.5)))
            .collect()
    }

    #[test]
    fn two_dimensions_agree_with_the_planar_kernel() {
        let pot = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        for n in [2, 6, 17, 40] {
            let x = cloud::<2>(n, n as u64);
            let (xs, ys): (Vec<f64>, Vec<f64>) = x.iter().map(|p| (p[0], p[1])).unzip();
            let (gx, gy) = pot.gradient(&xs, &ys);
            let mut g = vec![[0.0; 2]; n];
            gradient(&pot, &x, &mut g, &mut vec![f64::INFINITY; n]);
            let scale = gx.iter().chain(&gy).fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!((g[i][0] - gx[i]).abs() <= 1e-12 * scale);
                assert!((g[i][1] - gy[i]).abs() <= 1e-12 * scale);
            }
            let hb = pot.hessian_bound(&xs, &ys);
            assert!((hessian_bound(&pot, &x) - hb).abs() <= 1e-12 * hb);
            let e = pot.energy(&xs, &ys);
            assert!((energy(&pot, &x) - e).abs() <= 1e-12 * e.abs());
        }
    }

    #[test]
    fn the_blend_term_in_two_dimensions_is_the_planar_one() {
        // The planar Blend's own time term (tested against a finite difference in
        // time there) is the oracle for the D-dimensional one.
        use crate::sim::{Blend, Spacing};
        let pot = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        let n = 7;
        let x = cloud::<2>(n, 11);
        let ids: Vec<usize> = (0..n).collect();
        let mut b = Blend::new(&pot, &Spacing::Uniform(160.0), n, 0.0, 20.0).unwrap();
        let mut now = pot.clone();
        b.apply(7.5, &ids, &mut now);
        let (xs, ys): (Vec<f64>, Vec<f64>) = x.iter().map(|p| (p[0], p[1])).unzip();
        let (mut fx, mut fy) = (vec![0.0; n], vec![0.0; n]);
        b.add_time_term(pot.c3, &xs, &ys, &mut fx, &mut fy);
        let mut r = vec![[0.0; 2]; n];
        add_blend_term(&b, pot.c3, &x, &mut r);
        let scale = fx.iter().chain(&fy).fold(1e-300f64, |m, v| m.max(v.abs()));
        assert!(scale > 1e-9);
        for i in 0..n {
            assert!(
                (r[i][0] - fx[i]).abs() <= 1e-12 * scale
                    && (r[i][1] - fy[i]).abs() <= 1e-12 * scale
            );
        }
    }

    #[test]
    fn gradient_and_rate_match_finite_differences_in_three_dimensions() {
        let pot = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        let n = 9;
        let x = cloud::<3>(n, 7);
        let v = cloud::<3>(n, 8);
        let mut g = vec![[0.0; 3]; n];
        gradient(&pot, &x, &mut g, &mut vec![f64::INFINITY; n]);
        let h = 1e-3;
        for i in 0..n {
            for m in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i][m] += h;
                xm[i][m] -= h;
                let fd = (energy(&pot, &xp) - energy(&pot, &xm)) / (2.0 * h);
                assert!(
                    (fd - g[i][m]).abs() < 1e-6 * (1.0 + g[i][m].abs()),
                    "{fd} {}",
                    g[i][m]
                );
            }
        }
        let mut r = vec![[0.0; 3]; n];
        gradient_rate(&pot, &x, &v, &mut r);
        let step = |s: f64| -> Vec<Vector<3>> {
            let xs: Vec<Vector<3>> = (0..n)
                .map(|i| std::array::from_fn(|m| x[i][m] + s * v[i][m]))
                .collect();
            let mut g = vec![[0.0; 3]; n];
            gradient(&pot, &xs, &mut g, &mut vec![f64::INFINITY; n]);
            g
        };
        let (gp, gm) = (step(1e-5), step(-1e-5));
        for i in 0..n {
            for m in 0..3 {
                let fd = (gp[i][m] - gm[i][m]) / 2e-5;
                assert!(
                    (fd - r[i][m]).abs() < 1e-5 * (1.0 + r[i][m].abs()),
                    "{fd} {}",
                    r[i][m]
                );
            }
        }
    }
}
