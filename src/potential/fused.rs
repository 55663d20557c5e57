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
//! `N < PAR_MIN_AGENTS`: up to `SMALL_AGENTS` in the small loop's order
//! ([`small_gradient_rate`], issue 28), above in the same block layout as the separate
//! passes (one block, or two from `SPLIT_MIN_AGENTS`, the second on a worker when that
//! pays); from `PAR_MIN_AGENTS` the caller runs the two passes.

use super::fastexp::exp_nonpos;
pub(crate) use super::kernel::Vel;
use super::kernel::{
    add_tail, lane_sum, rate_term, simd_level, small, split_row, Kind, PairSink, Simd, Workspace,
    SMALL_AGENTS,
};
use super::pairs::{Pairs, C2};
use crate::pool::join_on;
use std::ops::Range;

/// The outputs for agents `off..N` (each of length N − off): `g` and `r` already hold
/// the attraction parts, or zero (and receive the pair parts), `d2` the running
/// minimum; `t` is scratch of 5·(N − off).
pub(crate) struct Fused<'a> {
    pub off: usize,
    pub gx: &'a mut [f64],
    pub gy: &'a mut [f64],
    pub rx: &'a mut [f64],
    pub ry: &'a mut [f64],
    pub d2: &'a mut [f64],
    pub t: &'a mut [f64],
}

/// The rows `rows` of the triangle: per row, a straight loop over j > i (no
/// reduction: it vectorises) that updates agents j and stores the four terms and the
/// squared distances, then fixed-order lane sums (and the minimum) for agent i. Polls
/// for an interrupt as the rate rows do.
#[inline(always)]
fn rows_c2<F: Fn(usize, usize) -> f64>(
    p: &Pairs<'_>,
    v: Vel<'_>,
    rows: Range<usize>,
    o: &mut Fused<'_>,
    c2_of: F,
) {
    let n = p.xs.len();
    let (xs, ys, inv) = (p.xs, p.ys, p.inv_c3);
    let off = o.off;
    let w = n - off;
    debug_assert!(rows.start >= off && o.gx.len() == w);
    let (t0, rest) = o.t[..5 * w].split_at_mut(w);
    let (t1, rest) = rest.split_at_mut(w);
    let (t2, rest) = rest.split_at_mut(w);
    let (t3, t4) = rest.split_at_mut(w);
    let every = crate::interrupt::rows_per_poll(n);
    for i in rows {
        if i % every == 0 && crate::interrupt::poll() {
            return;
        }
        let s = i + 1;
        let m = n - s;
        let (xi, yi, vxi, vyi) = (xs[i], ys[i], v.vx[i], v.vy[i]);
        {
            let (cx, cy, cvx, cvy) = (&xs[s..], &ys[s..], &v.vx[s..n], &v.vy[s..n]);
            let (gx, gy) = (&mut o.gx[s - off..], &mut o.gy[s - off..]);
            let (rx, ry) = (&mut o.rx[s - off..], &mut o.ry[s - off..]);
            let d2 = &mut o.d2[s - off..];
            let (bx, by, cx2, cy2) = (&mut t0[..m], &mut t1[..m], &mut t2[..m], &mut t3[..m]);
            let b2 = &mut t4[..m];
            let c2 = |q: usize| c2_of(i, s + q);
            pair_row(
                [xi, yi, vxi, vyi],
                inv,
                c2,
                (cx, cy, cvx, cvy),
                (gx, gy, rx, ry, d2),
                (bx, by, cx2, cy2, b2),
            );
        }
        // A minimum does not depend on the order: the gradient rows' fold gives the
        // same value. (Kept in memory: a running minimum in the loop above stops LLVM
        // from vectorising it.)
        let k = i - off;
        o.d2[k] = o.d2[k].min(lane_min(&t4[..m]));
        o.gx[k] -= lane_sum(&t0[..m]);
        o.gy[k] -= lane_sum(&t1[..m]);
        o.rx[k] -= lane_sum(&t2[..m]);
        o.ry[k] -= lane_sum(&t3[..m]);
    }
}

/// One row's straight loop over j > i: updates agents j and stores the terms. Its own
/// function so that each slice is a separate argument, which LLVM knows do not alias
/// (inlined, it keeps that as scoped metadata); the loop then vectorises without
/// run-time overlap checks.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn pair_row<F: Fn(usize) -> f64>(
    [xi, yi, vxi, vyi]: [f64; 4],
    inv: f64,
    c2_of: F,
    (cx, cy, cvx, cvy): (&[f64], &[f64], &[f64], &[f64]),
    (gx, gy, rx, ry, d2): (&mut [f64], &mut [f64], &mut [f64], &mut [f64], &mut [f64]),
    (bx, by, cx2, cy2, b2): (&mut [f64], &mut [f64], &mut [f64], &mut [f64], &mut [f64]),
) {
    pair_row_flat(
        xi, yi, vxi, vyi, inv, c2_of, cx, cy, cvx, cvy, gx, gy, rx, ry, d2, bx, by, cx2, cy2, b2,
    )
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pair_row_flat<F: Fn(usize) -> f64>(
    xi: f64,
    yi: f64,
    vxi: f64,
    vyi: f64,
    inv: f64,
    c2_of: F,
    cx: &[f64],
    cy: &[f64],
    cvx: &[f64],
    cvy: &[f64],
    gx: &mut [f64],
    gy: &mut [f64],
    rx: &mut [f64],
    ry: &mut [f64],
    d2: &mut [f64],
    bx: &mut [f64],
    by: &mut [f64],
    cx2: &mut [f64],
    cy2: &mut [f64],
    b2: &mut [f64],
) {
    let m = b2.len();
    let (cx, cy, cvx, cvy) = (&cx[..m], &cy[..m], &cvx[..m], &cvy[..m]);
    let (gx, gy, rx, ry, d2) = (
        &mut gx[..m],
        &mut gy[..m],
        &mut rx[..m],
        &mut ry[..m],
        &mut d2[..m],
    );
    let (bx, by, cx2, cy2) = (&mut bx[..m], &mut by[..m], &mut cx2[..m], &mut cy2[..m]);
    for q in 0..m {
        let dx = xi - cx[q];
        let dy = yi - cy[q];
        let r2 = dx * dx + dy * dy;
        d2[q] = d2[q].min(r2);
        b2[q] = r2;
        let w = c2_of(q) * exp_nonpos(-r2 * inv);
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
fn dispatch(p: &Pairs<'_>, v: Vel<'_>, rows: Range<usize>, o: &mut Fused<'_>) {
    let n = p.xs.len();
    match p.c2 {
        C2::Uniform(c) => rows_c2(p, v, rows, o, |_, _| c),
        C2::Matrix(m) => rows_c2(p, v, rows, o, |i, j| m[i * n + j]),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn run_avx512(p: &Pairs<'_>, v: Vel<'_>, rows: Range<usize>, o: &mut Fused<'_>) {
    dispatch(p, v, rows, o)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2(p: &Pairs<'_>, v: Vel<'_>, rows: Range<usize>, o: &mut Fused<'_>) {
    dispatch(p, v, rows, o)
}

/// Adds the pair terms of `rows` into `o` and lowers `o.d2`, with the best instruction
/// set. On an armed thread an interrupt leaves `o` partial
/// ([`crate::interrupt::requested`]).
fn block(p: &Pairs<'_>, v: Vel<'_>, rows: Range<usize>, o: &mut Fused<'_>) {
    debug_assert!(o.t.len() >= 5 * (p.xs.len() - o.off));
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: simd_level() only reports instruction sets detected on this CPU.
        match simd_level() {
            Simd::Avx512 => return unsafe { run_avx512(p, v, rows, o) },
            Simd::Avx2 => return unsafe { run_avx2(p, v, rows, o) },
            Simd::Baseline => {}
        }
    }
    dispatch(p, v, rows, o)
}

/// The second block, rows `r0..N`, into `buf` (10·(N − r0): its g, r and d2, from zero
/// and +∞, then its scratch).
fn tail_block(p: &Pairs<'_>, v: Vel<'_>, r0: usize, buf: &mut [f64]) {
    let w = p.xs.len() - r0;
    buf[..4 * w].fill(0.0);
    buf[4 * w..5 * w].fill(f64::INFINITY);
    let (gx, rest) = buf.split_at_mut(w);
    let (gy, rest) = rest.split_at_mut(w);
    let (rx, rest) = rest.split_at_mut(w);
    let (ry, rest) = rest.split_at_mut(w);
    let (d2, t) = rest.split_at_mut(w);
    let mut o = Fused {
        off: r0,
        gx,
        gy,
        rx,
        ry,
        d2,
        t,
    };
    block(p, v, r0..p.xs.len(), &mut o);
}

/// Adds every pair's gradient and rate terms into `g` and `r` (which hold the
/// attraction parts) and lowers `d2`, in the kernel's block layout for N. The second
/// block runs on a worker when that pays ([`super::tune`]); the bits are the same
/// either way.
pub(crate) fn gradient_rate(
    p: &Pairs<'_>,
    v: Vel<'_>,
    (gx, gy): (&mut [f64], &mut [f64]),
    (rx, ry): (&mut [f64], &mut [f64]),
    d2: &mut [f64],
    ws: &mut Workspace,
    threads: usize,
) {
    let n = p.xs.len();
    let r0 = split_row(n);
    let w = r0.map_or(0, |r| n - r);
    let probe = ws.probe(Kind::Fused, n, if w > 0 { threads.min(2) } else { 1 });
    let (t, other, pool) = ws.split_parts(5 * n, 10 * w, probe.threads);
    let mut o = Fused {
        off: 0,
        gx,
        gy,
        rx,
        ry,
        d2,
        t,
    };
    let Some(r0) = r0 else {
        return block(p, v, 0..n, &mut o);
    };
    join_on(
        pool,
        || block(p, v, 0..r0, &mut o),
        || tail_block(p, v, r0, &mut other[..]),
    );
    add_tail(&mut o.gx[r0..], &other[..w]);
    add_tail(&mut o.gy[r0..], &other[w..2 * w]);
    add_tail(&mut o.rx[r0..], &other[2 * w..3 * w]);
    add_tail(&mut o.ry[r0..], &other[3 * w..4 * w]);
    for (d, e) in o.d2[r0..].iter_mut().zip(&other[4 * w..5 * w]) {
        *d = d.min(*e);
    }
    ws.finish(Kind::Fused, probe);
}

/// The one pass for a handful of agents (`N ≤ SMALL_AGENTS`, the closed loop of a
/// 6-UAV swarm): the kernel's small loop ([`small`], sequential row sums) with the rate
/// taken from each pair's weight in the rate rows' order (the row's terms stored, then
/// [`lane_sum`]). Every array gets the same operations in the same order as in the two
/// passes, so the same bits. Polls for an interrupt where the rate rows do (an
/// interrupted pass leaves `g` and `r` partial).
pub(crate) fn small_gradient_rate(
    p: &Pairs<'_>,
    v: Vel<'_>,
    g: (&mut [f64], &mut [f64]),
    (rx, ry): (&mut [f64], &mut [f64]),
    d2: &mut [f64],
) {
    let n = p.xs.len();
    debug_assert!(n <= SMALL_AGENTS);
    let mut rate = SmallRate {
        v,
        inv: p.inv_c3,
        rx,
        ry,
        t: [[0.0; SMALL_AGENTS]; 2],
        every: crate::interrupt::rows_per_poll(n),
        n,
    };
    match p.c2 {
        C2::Uniform(c) => small::<true, _, _>(p, g, d2, |_, _| c, &mut rate),
        C2::Matrix(m) => small::<true, _, _>(p, g, d2, |i, j| m[i * n + j], &mut rate),
    }
}

/// The rate rows' part of [`small_gradient_rate`]: `r` (the attraction part, then the
/// pairs') and row i's terms, summed at its end.
struct SmallRate<'a> {
    v: Vel<'a>,
    inv: f64,
    rx: &'a mut [f64],
    ry: &'a mut [f64],
    t: [[f64; SMALL_AGENTS]; 2],
    every: usize,
    n: usize,
}

impl PairSink for SmallRate<'_> {
    #[inline(always)]
    fn row_start(&mut self, i: usize) -> bool {
        !(i % self.every == 0 && crate::interrupt::poll())
    }

    #[inline(always)]
    fn pair(&mut self, i: usize, j: usize, d: [f64; 2], w: f64) {
        let (vx, vy) = (self.v.vx, self.v.vy);
        let [ex, ey] = rate_term(d, [vx[i] - vx[j], vy[i] - vy[j]], w, self.inv);
        self.rx[j] += ex;
        self.ry[j] += ey;
        self.t[0][j - i - 1] = ex;
        self.t[1][j - i - 1] = ey;
    }

    #[inline(always)]
    fn row_end(&mut self, i: usize) {
        let m = self.n - i - 1;
        self.rx[i] -= lane_sum(&self.t[0][..m]);
        self.ry[i] -= lane_sum(&self.t[1][..m]);
    }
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
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut first = None;
        for threads in [1, 2] {
            let mut ws = Workspace::untuned();
            let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
            p.gradient_with(&xs, &ys, &mut gx, &mut gy, Some(&mut d2), &mut ws, threads);
            let (mut rx, mut ry, mut scratch) = (vec![0.0; n], vec![0.0; n], Vec::new());
            p.gradient_rate_with(&xs, &ys, &vx, &vy, &mut rx, &mut ry, &mut scratch);
            let (mut fgx, mut fgy) = (vec![0.0; n], vec![0.0; n]);
            let (mut frx, mut fry, mut fd2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
            let fused = p.gradient_and_rate_with(
                &xs,
                &ys,
                &vx,
                &vy,
                (&mut fgx, &mut fgy),
                (&mut frx, &mut fry),
                &mut fd2,
                &mut ws,
                threads,
            );
            assert!(fused, "N = {n} is in the fused range");
            // Bit for bit: the same operations in the same order.
            let two = [&gx, &gy, &rx, &ry, &d2].map(|v| bits(v));
            let one = [&fgx, &fgy, &frx, &fry, &fd2].map(|v| bits(v));
            assert_eq!(one, two, "N = {n}, threads = {threads}");
            // And the same on every thread count.
            assert_eq!(first.get_or_insert_with(|| one.clone()), &one, "N = {n}");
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
    fn the_small_pass_equals_the_two_passes_bit_for_bit() {
        // Guards the one pass for N ≤ SMALL_AGENTS (the 6-UAV closed loop): the
        // gradient in the small loop's order and the rate in the rate rows' order.
        let p = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        for n in 1..=super::SMALL_AGENTS {
            check(&p, n);
        }
        // Far pairs (the exp at its clamp).
        let far = SwarmPotential::with_spacing(100.0, 0.01, 20.0).unwrap();
        check(&far, 7);
    }

    /// A formation of `n` with spacings `base + ((i + j) % kinds)·step`.
    fn formation(n: usize, base: f64, kinds: usize, step: f64) -> SwarmPotential {
        let d: Vec<f64> = (0..n * n)
            .map(|k| {
                if k / n == k % n {
                    0.0
                } else {
                    base + ((k / n + k % n) % kinds) as f64 * step
                }
            })
            .collect();
        SwarmPotential::formation(&d, n, 0.01, 2000.0).unwrap()
    }

    #[test]
    fn the_small_pass_equals_the_two_passes_for_a_formation() {
        for n in [2, 6, 24] {
            check(&formation(n, 60.0, 4, 25.0), n);
        }
    }

    #[test]
    fn one_pass_equals_the_two_passes_for_a_formation() {
        check(&formation(40, 80.0, 5, 20.0), 40);
    }

    #[test]
    fn outside_the_range_it_leaves_the_rate_to_the_caller() {
        let p = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        for n in [256, 300] {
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
