//! One pair pass for everything a feed-forward step needs of eq. (6) (issue 14): the
//! repulsion part of `∇J`, the repulsion part of its exact rate `d/dt ∇J`
//! (docs/paper.md) and each agent's smallest squared pair distance (Table 1 and the
//! collision events). The gradient and the rate share the pair's `exp`, the costliest
//! operation of the loop, so one pass costs much less than the two it replaces.
//!
//! For the pair (i, j), with `w = c2_ij·e^{−r²/c3}`:
//! `g = (x_i − x_j)·w` and `f = (v_i − v_j)·w − (x_i − x_j)·(2/c3)·w·((x_i − x_j)·(v_i − v_j))`,
//! each added to agent j and subtracted from agent i.
//!
//! Every value is computed by the same operations, and summed in the same order, as in
//! the separate passes ([`super::kernel`]'s gradient rows and rate rows), so the results
//! are bit-identical to theirs: fusing changes the cost, never a trajectory. It covers
//! the single-block range `SMALL_AGENTS < N < PAR_MIN_AGENTS`; elsewhere the caller
//! runs the two passes.

use super::exp_neg;
use super::kernel::{lane_sum, rate_term, simd_level, Pairs, Simd, C2};

/// The outputs, each of length N: `g` and `r` already hold the attraction parts (and
/// receive the pair parts), `d2` the running minimum; `t` is scratch of 5·N.
pub(crate) struct Fused<'a> {
    pub gx: &'a mut [f64],
    pub gy: &'a mut [f64],
    pub rx: &'a mut [f64],
    pub ry: &'a mut [f64],
    pub d2: &'a mut [f64],
    pub t: &'a mut [f64],
}

/// Velocities of the agents, for the rate.
#[derive(Clone, Copy)]
pub(crate) struct Vel<'a> {
    pub vx: &'a [f64],
    pub vy: &'a [f64],
}

/// The rows of the triangle: per row, a straight loop over j > i (no reduction: it
/// vectorises) that updates agents j and stores the four terms and the squared
/// distances, then fixed-order lane sums (and the minimum) for agent i. Polls for an
/// interrupt as the rate rows do.
#[inline(always)]
fn rows_c2<F: Fn(usize, usize) -> f64>(p: &Pairs<'_>, v: Vel<'_>, o: &mut Fused<'_>, c2_of: F) {
    let n = p.xs.len();
    let (xs, ys, inv) = (p.xs, p.ys, p.inv_c3);
    let (t0, rest) = o.t[..5 * n].split_at_mut(n);
    let (t1, rest) = rest.split_at_mut(n);
    let (t2, rest) = rest.split_at_mut(n);
    let (t3, t4) = rest.split_at_mut(n);
    let every = crate::interrupt::rows_per_poll(n);
    for i in 0..n {
        if i % every == 0 && crate::interrupt::poll() {
            return;
        }
        let s = i + 1;
        let m = n - s;
        let (xi, yi, vxi, vyi) = (xs[i], ys[i], v.vx[i], v.vy[i]);
        {
            let (cx, cy, cvx, cvy) = (&xs[s..], &ys[s..], &v.vx[s..n], &v.vy[s..n]);
            let (gx, gy) = (&mut o.gx[s..n], &mut o.gy[s..n]);
            let (rx, ry, d2) = (&mut o.rx[s..n], &mut o.ry[s..n], &mut o.d2[s..n]);
            let (bx, by, cx2, cy2) = (&mut t0[..m], &mut t1[..m], &mut t2[..m], &mut t3[..m]);
            let b2 = &mut t4[..m];
            for q in 0..m {
                let dx = xi - cx[q];
                let dy = yi - cy[q];
                let r2 = dx * dx + dy * dy;
                d2[q] = d2[q].min(r2);
                b2[q] = r2;
                let w = c2_of(i, s + q) * exp_neg(-r2 * inv);
                let fx = dx * w;
                let fy = dy * w;
                gx[q] += fx;
                gy[q] += fy;
                bx[q] = fx;
                by[q] = fy;
                let dv = [vxi - cvx[q], vyi - cvy[q]];
                let [ex, ey] = rate_term([dx, dy], dv, w, inv);
                rx[q] += ex;
                ry[q] += ey;
                cx2[q] = ex;
                cy2[q] = ey;
            }
        }
        // A minimum does not depend on the order: the gradient rows' fold gives the
        // same value.
        o.d2[i] = o.d2[i].min(lane_min(&t4[..m]));
        o.gx[i] -= lane_sum(&t0[..m]);
        o.gy[i] -= lane_sum(&t1[..m]);
        o.rx[i] -= lane_sum(&t2[..m]);
        o.ry[i] -= lane_sum(&t3[..m]);
    }
}

/// min v over 8 interleaved lanes (so that it vectorises).
#[inline(always)]
fn lane_min(v: &[f64]) -> f64 {
    let mut acc = [f64::INFINITY; 8];
    let mut ch = v.chunks_exact(8);
    for c in &mut ch {
        for l in 0..8 {
            acc[l] = acc[l].min(c[l]);
        }
    }
    for (l, x) in ch.remainder().iter().enumerate() {
        acc[l] = acc[l].min(*x);
    }
    acc.iter().copied().fold(f64::INFINITY, f64::min)
}

#[inline(always)]
fn dispatch(p: &Pairs<'_>, v: Vel<'_>, o: &mut Fused<'_>) {
    let n = p.xs.len();
    match p.c2 {
        C2::Uniform(c) => rows_c2(p, v, o, |_, _| c),
        C2::Matrix(m) => rows_c2(p, v, o, |i, j| m[i * n + j]),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn run_avx512(p: &Pairs<'_>, v: Vel<'_>, o: &mut Fused<'_>) {
    dispatch(p, v, o)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2(p: &Pairs<'_>, v: Vel<'_>, o: &mut Fused<'_>) {
    dispatch(p, v, o)
}

/// Adds every pair's gradient and rate terms into `o` and lowers `o.d2`, with the best
/// instruction set. On an armed thread an interrupt leaves `o` partial
/// ([`crate::interrupt::requested`]).
pub(crate) fn gradient_rate_rows(p: &Pairs<'_>, v: Vel<'_>, o: &mut Fused<'_>) {
    debug_assert!(o.t.len() >= 5 * p.xs.len());
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: simd_level() only reports instruction sets detected on this CPU.
        match simd_level() {
            Simd::Avx512 => return unsafe { run_avx512(p, v, o) },
            Simd::Avx2 => return unsafe { run_avx2(p, v, o) },
            Simd::Baseline => {}
        }
    }
    dispatch(p, v, o)
}

#[cfg(test)]
mod tests {
    use crate::potential::{SwarmPotential, Workspace};

    /// Points on a jittered grid (spacing ~60 ft) and varied velocities.
    fn state(n: usize) -> [Vec<f64>; 4] {
        let f = |k: usize, a: f64| ((k as f64 * a).sin() * 43758.5453).fract();
        let side = (n as f64).sqrt().ceil() as usize;
        let xs = (0..n)
            .map(|k| (k % side) as f64 * 60.0 + 20.0 * f(k, 1.3))
            .collect();
        let ys = (0..n)
            .map(|k| (k / side) as f64 * 60.0 + 20.0 * f(k, 2.7))
            .collect();
        let vx = (0..n).map(|k| 200.0 + 30.0 * f(k, 0.7)).collect();
        let vy = (0..n).map(|k| 10.0 * f(k, 3.1)).collect();
        [xs, ys, vx, vy]
    }

    fn check(p: &SwarmPotential, n: usize) {
        let [xs, ys, vx, vy] = state(n);
        let mut ws = Workspace::default();
        let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
        p.gradient_with(&xs, &ys, &mut gx, &mut gy, Some(&mut d2), &mut ws, 1);
        let (mut rx, mut ry, mut scratch) = (vec![0.0; n], vec![0.0; n], Vec::new());
        p.gradient_rate_with(&xs, &ys, &vx, &vy, &mut rx, &mut ry, &mut scratch);
        let (mut fgx, mut fgy, mut fd2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
        let (mut frx, mut fry) = (vec![0.0; n], vec![0.0; n]);
        let fused = p.gradient_and_rate_with(
            &xs,
            &ys,
            &vx,
            &vy,
            (&mut fgx, &mut fgy),
            (&mut frx, &mut fry),
            &mut fd2,
            &mut ws,
            1,
        );
        assert!(fused, "N = {n} is in the fused range");
        // Bit for bit: the same operations in the same order.
        for (a, b) in [
            (&gx, &fgx),
            (&gy, &fgy),
            (&rx, &frx),
            (&ry, &fry),
            (&d2, &fd2),
        ] {
            assert!(
                a.iter().zip(b).all(|(u, v)| u.to_bits() == v.to_bits()),
                "N = {n}"
            );
        }
    }

    #[test]
    fn one_pass_equals_the_two_passes_bit_for_bit() {
        let p = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        for n in [25, 64, 200, 255] {
            check(&p, n);
        }
    }

    #[test]
    fn one_pass_equals_the_two_passes_for_a_formation() {
        let n = 40;
        let d: Vec<f64> = (0..n * n)
            .map(|k| {
                if k / n == k % n {
                    0.0
                } else {
                    80.0 + ((k / n + k % n) % 5) as f64 * 20.0
                }
            })
            .collect();
        let p = SwarmPotential::formation(&d, n, 0.01, 2000.0).unwrap();
        check(&p, n);
    }

    #[test]
    fn outside_the_range_it_leaves_the_rate_to_the_caller() {
        let p = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        for n in [6, 300] {
            let [xs, ys, vx, vy] = state(n);
            let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
            let (mut rx, mut ry) = (vec![0.0; n], vec![0.0; n]);
            let mut ws = Workspace::default();
            let g = (&mut gx[..], &mut gy[..]);
            let r = (&mut rx[..], &mut ry[..]);
            assert!(!p.gradient_and_rate_with(&xs, &ys, &vx, &vy, g, r, &mut d2, &mut ws, 1));
            assert!(d2.iter().all(|d| d.is_finite()) && gx.iter().any(|&g| g != 0.0));
        }
    }
}
