//! The repulsion pair loop of eq. (6), the hot loop of every simulation.
//!
//! - Each unordered pair is evaluated once and applied to both agents (Newton's third
//!   law); the attraction is done through the centroid by the caller.
//! - Structure-of-arrays positions, 8 lanes per chunk with per-lane accumulators, and a
//!   branch-free `exp`, so that LLVM vectorises the loop.
//! - Runtime dispatch: the same code compiled for AVX-512, AVX2+FMA, or the baseline.
//!   No FMA contraction happens (Rust never contracts), and the lane layout does not
//!   depend on the vector width, so every path gives bit-identical results.
//! - The block layout depends on N alone: one block below [`SPLIT_MIN_AGENTS`], two up
//!   to [`PAR_MIN_AGENTS`] (the first accumulated in place, the second into its own
//!   buffer, then added agent by agent), [`BLOCKS`] from there (each into its own
//!   buffer, added in block order). So the result does not depend on how many threads
//!   ran the blocks, and whether a second thread pays is left to a measurement
//!   ([`super::tune`]) that cannot change a bit. The blocks run on the workspace's
//!   [`crate::pool::Pool`].

use super::cells::{repulsion_cells, takes, Cells};
use super::fastexp::exp_nonpos;
use super::pairs::{Pairs, C2};
use super::tune::{tuning_enabled, Choice, Probe};
use crate::pool::{join_on, Pool};
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

const LANES: usize = 8;

/// From this many agents the pair triangle is two row blocks of equal work (below it,
/// one block on the calling thread): the first accumulated in place, the second into
/// its own buffer and then added, agent by agent. Whether a second thread runs the
/// second block is measured ([`super::tune`]); the layout, and so every bit of the
/// result, depends on N alone.
pub const SPLIT_MIN_AGENTS: usize = 64;
/// From this many agents the gradient runs in [`BLOCKS`] row blocks on up to
/// [`threads`] threads (whether more than one pays is measured, as for the two blocks).
pub const PAR_MIN_AGENTS: usize = 256;
/// From this many agents a spread-out swarm may use the cell list ([`super::cells`]).
pub const CELLS_MIN_AGENTS: usize = 512;
/// Number of row blocks for large swarms (fixed, so results do not depend on threads).
pub const BLOCKS: usize = 16;

/// The instruction set the kernel runs with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    /// Baseline x86-64 (SSE2) or any other target.
    Baseline,
    /// AVX2 + FMA.
    Avx2,
    /// AVX-512F.
    Avx512,
}

/// The best instruction set this CPU supports, unless `SWARMSMC_SIMD` (`baseline`,
/// `avx2`, `avx512`) asks for a lower one.
pub fn simd_level() -> Simd {
    static LEVEL: OnceLock<Simd> = OnceLock::new();
    *LEVEL.get_or_init(|| {
        let best = detect();
        match std::env::var("SWARMSMC_SIMD").as_deref() {
            Ok("baseline") => Simd::Baseline,
            Ok("avx2") if best != Simd::Baseline => Simd::Avx2,
            _ => best,
        }
    })
}

/// Every instruction set this CPU can run, best last (for tests and benchmarks).
pub fn available_simd() -> Vec<Simd> {
    let best = detect();
    let mut v = vec![Simd::Baseline];
    if best != Simd::Baseline {
        v.push(Simd::Avx2);
    }
    if best == Simd::Avx512 {
        v.push(Simd::Avx512);
    }
    v
}

fn detect() -> Simd {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return Simd::Avx512;
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return Simd::Avx2;
        }
    }
    Simd::Baseline
}

/// Whether spread swarms may use the cell list (`SWARMSMC_CELLS=0` turns it off, for
/// benchmarks and comparisons).
pub fn cells_enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| {
        std::env::var("SWARMSMC_CELLS")
            .map(|v| v != "0")
            .unwrap_or(true)
    })
}

static THREADS: AtomicUsize = AtomicUsize::new(0);

/// The most threads the kernel may use: [`set_threads`], else `SWARMSMC_THREADS`, else
/// `std::thread::available_parallelism`.
pub fn threads() -> usize {
    let t = THREADS.load(Ordering::Relaxed);
    if t > 0 {
        return t;
    }
    // available_parallelism reads cgroup files on Linux (~10 µs): ask once.
    static DEFAULT: OnceLock<usize> = OnceLock::new();
    *DEFAULT.get_or_init(|| {
        let env = std::env::var("SWARMSMC_THREADS")
            .ok()
            .and_then(|s| s.parse::<usize>().ok())
            .filter(|&t| t > 0);
        env.unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
    })
}

/// Sets the thread count (0 restores the default). Results do not depend on it.
pub fn set_threads(n: usize) {
    THREADS.store(n, Ordering::Relaxed);
}

/// One block's output: repulsion sums (to be subtracted from the attraction) and the
/// per-agent smallest squared distance, for agents `off..N` (a block of rows from
/// `off` on touches no agent before `off`).
pub(crate) struct Out<'a> {
    /// The first agent the outputs cover (`gx[0]` is agent `off`'s).
    pub off: usize,
    pub gx: &'a mut [f64],
    pub gy: &'a mut [f64],
    pub d2: &'a mut [f64],
    /// Scratch of length N for the pair terms of one row.
    pub tx: &'a mut [f64],
    /// Scratch of length N.
    pub ty: &'a mut [f64],
}

#[inline(always)]
fn rows_generic<const TRACK: bool>(p: &Pairs<'_>, rows: Range<usize>, o: &mut Out<'_>) {
    match p.c2 {
        C2::Uniform(c) => rows_c2::<TRACK, _>(p, rows, o, |_i, _j| c),
        C2::Matrix(m) => {
            let n = p.xs.len();
            rows_c2::<TRACK, _>(p, rows, o, |i, j| m[i * n + j])
        }
    }
}

/// The pair terms of row i against j > i, in two passes so that both vectorise:
/// a straight loop over j (no reduction in it) that updates agents j and stores
/// each term, then a lane-structured sum of the stored terms for agent i.
#[inline(always)]
fn rows_c2<const TRACK: bool, F: Fn(usize, usize) -> f64>(
    p: &Pairs<'_>,
    rows: Range<usize>,
    o: &mut Out<'_>,
    c2_of: F,
) {
    let n = p.xs.len();
    let (xs, ys) = (p.xs, p.ys);
    let inv = p.inv_c3;
    let off = o.off;
    debug_assert!(rows.start >= off && o.gx.len() == n - off);
    let tx = &mut *o.tx;
    let ty = &mut *o.ty;
    for i in rows {
        let (xi, yi) = (xs[i], ys[i]);
        let s = i + 1;
        let m = n - s;
        {
            let (cx, cy) = (&xs[s..], &ys[s..]);
            let (gx, gy) = (&mut o.gx[s - off..], &mut o.gy[s - off..]);
            let (bx, by) = (&mut tx[..m], &mut ty[..m]);
            for k in 0..m {
                let dx = xi - cx[k];
                let dy = yi - cy[k];
                let r2 = dx * dx + dy * dy;
                let w = c2_of(i, s + k) * exp_nonpos(-r2 * inv);
                let fx = dx * w;
                let fy = dy * w;
                gx[k] += fx;
                gy[k] += fy;
                bx[k] = fx;
                by[k] = fy;
            }
        }
        if TRACK {
            let (cx, cy) = (&xs[s..], &ys[s..]);
            let d2 = &mut o.d2[s - off..];
            let mut md = [f64::INFINITY; LANES];
            for k in 0..m {
                let dx = xi - cx[k];
                let dy = yi - cy[k];
                let r2 = dx * dx + dy * dy;
                d2[k] = d2[k].min(r2);
                md[k % LANES] = md[k % LANES].min(r2);
            }
            let mi = md.iter().copied().fold(f64::INFINITY, f64::min);
            o.d2[i - off] = o.d2[i - off].min(mi);
        }
        o.gx[i - off] -= lane_sum(&tx[..m]);
        o.gy[i - off] -= lane_sum(&ty[..m]);
    }
}

/// Σ v in a fixed order: 8 interleaved partial sums, then a fixed tree.
#[inline(always)]
pub(crate) fn lane_sum(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let mut ch = v.chunks_exact(LANES);
    for c in &mut ch {
        for l in 0..LANES {
            acc[l] += c[l];
        }
    }
    for (l, x) in ch.remainder().iter().enumerate() {
        acc[l] += x;
    }
    ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
}

/// One pair's term of `d/dt ∇J` for `d = x_i − x_j`, `dv = v_i − v_j` and
/// `w = c2·e^{−r²/c3}`: `dv·w − d·(2/c3)·w·(d·dv)` (shared by the rate rows and the fused
/// pass, so that both give the same bits).
#[inline(always)]
pub(crate) fn rate_term(d: [f64; 2], dv: [f64; 2], w: f64, inv_c3: f64) -> [f64; 2] {
    let h = 2.0 * inv_c3 * w * (d[0] * dv[0] + d[1] * dv[1]);
    [dv[0] * w - d[0] * h, dv[1] * w - d[1] * h]
}

/// Velocities of the agents, for the rate.
#[derive(Clone, Copy)]
pub(crate) struct Vel<'a> {
    pub vx: &'a [f64],
    pub vy: &'a [f64],
}

/// One block's output for the rate rows, for agents `off..N` (as [`Out`]).
pub(crate) struct RateOut<'a> {
    pub off: usize,
    pub ox: &'a mut [f64],
    pub oy: &'a mut [f64],
    /// Scratch of length N − off for the pair terms of one row.
    pub tx: &'a mut [f64],
    /// Scratch of length N − off.
    pub ty: &'a mut [f64],
}

/// The rows of `d/dt ∇J` (docs/paper.md): for the pair (i, j),
/// `f = (v_i − v_j)·w − (x_i − x_j)·(2/c3)·w·((x_i − x_j)·(v_i − v_j))`, `w = c2·e`,
/// added to agent j and subtracted from agent i. Two passes per row, as above.
#[inline(always)]
fn rate_generic<F: Fn(usize, usize) -> f64>(
    p: &Pairs<'_>,
    v: Vel<'_>,
    rows: Range<usize>,
    o: &mut RateOut<'_>,
    c2_of: F,
) {
    let n = p.xs.len();
    let (xs, ys, inv) = (p.xs, p.ys, p.inv_c3);
    let (vx, vy, off) = (v.vx, v.vy, o.off);
    debug_assert!(rows.start >= off && o.ox.len() == n - off);
    let every = crate::interrupt::rows_per_poll(n);
    for i in rows {
        if i % every == 0 && crate::interrupt::poll() {
            return;
        }
        let s = i + 1;
        let m = n - s;
        let (xi, yi, vxi, vyi) = (xs[i], ys[i], vx[i], vy[i]);
        {
            let (cx, cy, cvx, cvy) = (&xs[s..], &ys[s..], &vx[s..n], &vy[s..n]);
            let (gx, gy) = (&mut o.ox[s - off..], &mut o.oy[s - off..]);
            let (bx, by) = (&mut o.tx[..m], &mut o.ty[..m]);
            for q in 0..m {
                let dx = xi - cx[q];
                let dy = yi - cy[q];
                let dvx = vxi - cvx[q];
                let dvy = vyi - cvy[q];
                let r2 = dx * dx + dy * dy;
                let w = c2_of(i, s + q) * exp_nonpos(-r2 * inv);
                let [fx, fy] = rate_term([dx, dy], [dvx, dvy], w, inv);
                gx[q] += fx;
                gy[q] += fy;
                bx[q] = fx;
                by[q] = fy;
            }
        }
        o.ox[i - off] -= lane_sum(&o.tx[..m]);
        o.oy[i - off] -= lane_sum(&o.ty[..m]);
    }
}

#[inline(always)]
fn rate_dispatch(p: &Pairs<'_>, v: Vel<'_>, rows: Range<usize>, o: &mut RateOut<'_>) {
    let n = p.xs.len();
    match p.c2 {
        C2::Uniform(c) => rate_generic(p, v, rows, o, |_, _| c),
        C2::Matrix(m) => rate_generic(p, v, rows, o, |i, j| m[i * n + j]),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn rate_avx512(p: &Pairs<'_>, v: Vel<'_>, rows: Range<usize>, o: &mut RateOut<'_>) {
    rate_dispatch(p, v, rows, o)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn rate_avx2(p: &Pairs<'_>, v: Vel<'_>, rows: Range<usize>, o: &mut RateOut<'_>) {
    rate_dispatch(p, v, rows, o)
}

/// The rate rows `rows` into `o`, with the best instruction set.
fn rate_block(p: &Pairs<'_>, v: Vel<'_>, rows: Range<usize>, o: &mut RateOut<'_>) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: simd_level() only reports instruction sets detected on this CPU.
        match simd_level() {
            Simd::Avx512 => return unsafe { rate_avx512(p, v, rows, o) },
            Simd::Avx2 => return unsafe { rate_avx2(p, v, rows, o) },
            Simd::Baseline => {}
        }
    }
    rate_dispatch(p, v, rows, o)
}

/// The scratch [`rate_rows`] needs for `n` agents: 2·N, and 4·(N − r0) more for a
/// second block.
pub(crate) fn rate_scratch(n: usize) -> usize {
    2 * n + 4 * split_row(n).map_or(0, |r0| n - r0)
}

/// `d/dt ∇J` rows added into `(ox, oy)` (which hold the attraction part), in the
/// kernel's block layout for N ([`split_row`]), on the calling thread; `scratch` grows
/// to [`rate_scratch`] if it is shorter.
pub(crate) fn rate_rows(
    p: &Pairs<'_>,
    v: Vel<'_>,
    ox: &mut [f64],
    oy: &mut [f64],
    scratch: &mut Vec<f64>,
) {
    let n = p.xs.len();
    let r0 = split_row(n).unwrap_or(n);
    let tail = n - r0;
    if scratch.len() < rate_scratch(n) {
        scratch.resize(rate_scratch(n), 0.0);
    }
    let (mine, other) = scratch.split_at_mut(2 * n);
    let (tx, ty) = mine.split_at_mut(n);
    let mut o = RateOut {
        off: 0,
        ox,
        oy,
        tx,
        ty,
    };
    rate_block(p, v, 0..r0, &mut o);
    if tail == 0 {
        return;
    }
    let (bx, rest) = other[..4 * tail].split_at_mut(tail);
    let (by, rest) = rest.split_at_mut(tail);
    let (tx, ty) = rest.split_at_mut(tail);
    bx.fill(0.0);
    by.fill(0.0);
    let mut t = RateOut {
        off: r0,
        ox: bx,
        oy: by,
        tx,
        ty,
    };
    rate_block(p, v, r0..n, &mut t);
    add_tail(&mut o.ox[r0..], t.ox);
    add_tail(&mut o.oy[r0..], t.oy);
}

/// `a[k] += b[k]`: the second block's sums into the first's, in agent order.
#[inline]
pub(crate) fn add_tail(a: &mut [f64], b: &[f64]) {
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn rows_avx512<const TRACK: bool>(p: &Pairs<'_>, rows: Range<usize>, o: &mut Out<'_>) {
    rows_generic::<TRACK>(p, rows, o)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn rows_avx2<const TRACK: bool>(p: &Pairs<'_>, rows: Range<usize>, o: &mut Out<'_>) {
    rows_generic::<TRACK>(p, rows, o)
}

/// Runs rows of the triangle with the given instruction set.
pub(crate) fn rows(level: Simd, track: bool, p: &Pairs<'_>, r: Range<usize>, o: &mut Out<'_>) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: `level` only names instruction sets that `detect` found on this CPU
        // (`available_simd` and `simd_level` never return more).
        let ok = match level {
            Simd::Avx512 => detect() == Simd::Avx512,
            Simd::Avx2 => detect() != Simd::Baseline,
            Simd::Baseline => true,
        };
        if ok {
            match (level, track) {
                (Simd::Avx512, true) => return unsafe { rows_avx512::<true>(p, r, o) },
                (Simd::Avx512, false) => return unsafe { rows_avx512::<false>(p, r, o) },
                (Simd::Avx2, true) => return unsafe { rows_avx2::<true>(p, r, o) },
                (Simd::Avx2, false) => return unsafe { rows_avx2::<false>(p, r, o) },
                _ => {}
            }
        }
    }
    if track {
        rows_generic::<true>(p, r, o)
    } else {
        rows_generic::<false>(p, r, o)
    }
}

/// Runs the rows `r` (from `off` on) into `chunk` (5·(N − off): gx, gy, d2, scratch,
/// scratch, for agents `off..N`), from zero (and d2 from +∞). One task of the blocked
/// kernel, on whichever thread the pool gives it.
pub(crate) fn run_block(
    level: Simd,
    track: bool,
    p: &Pairs<'_>,
    r: Range<usize>,
    off: usize,
    chunk: &mut [f64],
) {
    let m = p.xs.len() - off;
    chunk[..2 * m].fill(0.0);
    chunk[2 * m..3 * m].fill(f64::INFINITY);
    let (gx, rest) = chunk.split_at_mut(m);
    let (gy, rest) = rest.split_at_mut(m);
    let (d2, rest) = rest.split_at_mut(m);
    let (tx, ty) = rest[..2 * m].split_at_mut(m);
    let mut o = Out {
        off,
        gx,
        gy,
        d2,
        tx,
        ty,
    };
    rows_polled(level, track, p, r, &mut o);
}

/// [`rows`], polling for an interrupt between groups of rows. Consecutive sub-ranges
/// run the same operations in the same order as the whole range, so polling does not
/// change the result.
pub(crate) fn rows_polled(
    level: Simd,
    track: bool,
    p: &Pairs<'_>,
    r: Range<usize>,
    o: &mut Out<'_>,
) {
    let step = crate::interrupt::rows_per_poll(p.xs.len());
    let mut i = r.start;
    while i < r.end {
        if crate::interrupt::poll() {
            return;
        }
        let e = (i + step).min(r.end);
        rows(level, track, p, i..e, o);
        i = e;
    }
}

/// The first row of the second block for `n` agents, if the triangle is split in two
/// (`SPLIT_MIN_AGENTS ≤ n < PAR_MIN_AGENTS`): the same boundary as `blocks(n, 2)`.
pub(crate) fn split_row(n: usize) -> Option<usize> {
    if !(SPLIT_MIN_AGENTS..PAR_MIN_AGENTS).contains(&n) {
        return None;
    }
    let total = (n * (n - 1) / 2) as f64;
    let mut acc = 0.0;
    for i in 0..n {
        acc += (n - 1 - i) as f64;
        if acc >= total * 0.5 {
            return Some(i + 1);
        }
    }
    Some(n)
}

/// Row ranges of about equal pair counts (row i has n−1−i pairs).
pub(crate) fn blocks(n: usize, k: usize) -> Vec<Range<usize>> {
    let k = k.max(1).min(n.max(1));
    let total = (n * n.saturating_sub(1) / 2) as f64;
    let mut out = Vec::with_capacity(k);
    let mut start = 0;
    let mut acc = 0.0;
    let mut next = 1;
    for i in 0..n {
        acc += (n - 1 - i) as f64;
        if next < k && acc >= total * next as f64 / k as f64 {
            out.push(start..i + 1);
            start = i + 1;
            next += 1;
        }
    }
    out.push(start..n);
    out
}

/// Up to this many agents a plain one-pass loop beats the vectorised two-pass one
/// (the closed loop of a 6-UAV swarm runs it every step).
pub const SMALL_AGENTS: usize = 24;

/// What else a pass of [`small`] computes from each pair's weight, beside the gradient:
/// nothing (`()`), or the rate ([`super::fused::small_gradient_rate`]).
pub(crate) trait PairSink {
    /// Before row `i`; `false` stops the pass.
    fn row_start(&mut self, i: usize) -> bool;
    /// The pair (i, j > i) with `d = x_i − x_j` and `w = c2_ij·e^{−r²/c3}`.
    fn pair(&mut self, i: usize, j: usize, d: [f64; 2], w: f64);
    /// After row `i`.
    fn row_end(&mut self, i: usize);
}

impl PairSink for () {
    #[inline(always)]
    fn row_start(&mut self, _: usize) -> bool {
        true
    }
    #[inline(always)]
    fn pair(&mut self, _: usize, _: usize, _: [f64; 2], _: f64) {}
    #[inline(always)]
    fn row_end(&mut self, _: usize) {}
}

/// The pair loop for a handful of agents: one pass, sequential sums; `sink` sees each
/// pair's weight too.
#[inline(always)]
pub(crate) fn small<const TRACK: bool, F: Fn(usize, usize) -> f64, S: PairSink>(
    p: &Pairs<'_>,
    (gx, gy): (&mut [f64], &mut [f64]),
    d2: &mut [f64],
    c2_of: F,
    sink: &mut S,
) {
    let n = p.xs.len();
    for i in 0..n {
        if !sink.row_start(i) {
            return;
        }
        let (xi, yi) = (p.xs[i], p.ys[i]);
        let (mut ax, mut ay, mut mi) = (0.0, 0.0, f64::INFINITY);
        for j in (i + 1)..n {
            let dx = xi - p.xs[j];
            let dy = yi - p.ys[j];
            let r2 = dx * dx + dy * dy;
            let w = c2_of(i, j) * exp_nonpos(-r2 * p.inv_c3);
            let (fx, fy) = (dx * w, dy * w);
            ax += fx;
            ay += fy;
            gx[j] += fx;
            gy[j] += fy;
            if TRACK {
                mi = mi.min(r2);
                d2[j] = d2[j].min(r2);
            }
            sink.pair(i, j, [dx, dy], w);
        }
        gx[i] -= ax;
        gy[i] -= ay;
        if TRACK {
            d2[i] = d2[i].min(mi);
        }
        sink.row_end(i);
    }
}

/// Scratch for the kernel: row buffers, one (gx, gy, d2) triple per block for large
/// swarms, and the persistent workers ([`crate::pool::Pool`]). Keep one alive across
/// steps and the kernel neither allocates nor spawns threads. Cloning gives a fresh,
/// empty workspace.
#[derive(Default)]
pub struct Workspace {
    rows: Vec<f64>,
    /// Every block's buffer, block-major (5·N each).
    parts: Vec<f64>,
    /// The row blocks for `blocks_n` agents.
    blocks: Vec<Range<usize>>,
    blocks_n: usize,
    pool: Option<Pool>,
    /// The worker count `pool` was asked for (it may hold fewer, if some could not be
    /// started).
    pool_extra: usize,
    cells: Cells,
    /// Whether the pool pays, per kind of call ([`Kind`]).
    tune: [Choice; 2],
    /// Run every call on the thread count given, untimed ([`Workspace::untuned`]).
    fixed: bool,
}

/// The kinds of kernel call a workspace times separately.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Kind {
    /// The gradient (with or without the nearest distances).
    Gradient = 0,
    /// The fused gradient-and-rate pass ([`super::fused`]).
    Fused = 1,
}

impl Workspace {
    /// Grows every buffer the kernel needs for `n` agents on `threads` threads, without
    /// aborting when memory is short: afterwards a gradient of `n` agents allocates
    /// nothing (worker threads that cannot be started leave their blocks to the
    /// others). Only what the kernel will use for these positions is reserved.
    pub(crate) fn try_reserve(
        &mut self,
        p: &Pairs<'_>,
        c1: f64,
        threads: usize,
    ) -> crate::Result<()> {
        use crate::error::try_resize;
        let n = p.xs.len();
        if n <= SMALL_AGENTS {
            return Ok(());
        }
        if n >= CELLS_MIN_AGENTS && cells_enabled() && takes(p, c1) {
            return self.cells.try_reserve(n);
        }
        if let Some(r0) = split_row(n) {
            try_resize("workspace", &mut self.rows, 2 * n, 0.0)?;
            try_resize("workspace", &mut self.parts, 5 * (n - r0), 0.0)?;
            self.pool_for(threads.min(2), false);
            return Ok(());
        }
        if n < PAR_MIN_AGENTS {
            return try_resize("workspace", &mut self.rows, 2 * n, 0.0);
        }
        let k = self.blocks_for(n).len();
        try_resize("workspace", &mut self.parts, k.saturating_mul(5 * n), 0.0)?;
        self.pool_for(threads.clamp(1, k), true);
        Ok(())
    }

    /// A workspace that runs every call on the thread count it is given, without timing
    /// whether the pool pays (for tests and benchmarks; the results are the same).
    pub fn untuned() -> Self {
        Self {
            fixed: true,
            ..Self::default()
        }
    }

    /// Starts a call of `kind` on `n` agents that may use `t` threads.
    pub(crate) fn probe(&mut self, kind: Kind, n: usize, t: usize) -> Probe {
        // Start the workers first, so that no measurement includes that.
        self.pool_for(t, false);
        if self.fixed || !tuning_enabled() {
            return Probe::fixed(t);
        }
        self.tune[kind as usize].start(n, t)
    }

    /// Ends the call of `kind` started by `probe`.
    pub(crate) fn finish(&mut self, kind: Kind, probe: Probe) {
        self.tune[kind as usize].finish(probe);
    }

    /// The split triangle's buffers: `mine` values of scratch for the first block,
    /// `other` for the second, and the pool when the call runs on `threads` ≥ 2.
    pub(crate) fn split_parts(
        &mut self,
        mine: usize,
        other: usize,
        threads: usize,
    ) -> (&mut [f64], &mut [f64], Option<&mut Pool>) {
        if self.rows.len() < mine {
            self.rows.resize(mine, 0.0);
        }
        if self.parts.len() < other {
            self.parts.resize(other, 0.0);
        }
        self.pool_for(threads, false);
        let pool = self.pool.as_mut().filter(|_| threads > 1);
        (&mut self.rows[..mine], &mut self.parts[..other], pool)
    }

    /// The row blocks for `n` agents ([`blocks`]), computed once per `n`.
    fn blocks_for(&mut self, n: usize) -> &[Range<usize>] {
        if self.blocks_n != n || self.blocks.is_empty() {
            self.blocks = blocks(n, BLOCKS);
            self.blocks_n = n;
        }
        &self.blocks
    }

    /// The pool for `t` threads (`None` for one), started on first use; `exact`: of
    /// width `t` (a call that uses all of it), else at least `t` wide (a call of `t`
    /// tasks).
    fn pool_for(&mut self, t: usize, exact: bool) -> Option<&mut Pool> {
        if t <= 1 {
            return None;
        }
        let fits = |e: usize| if exact { e == t - 1 } else { e >= t - 1 };
        if self.pool.is_none() || !fits(self.pool_extra) {
            self.pool = Some(Pool::new(t - 1));
            self.pool_extra = t - 1;
        }
        self.pool.as_mut()
    }
}

impl Clone for Workspace {
    fn clone(&self) -> Self {
        Workspace::default()
    }
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace")
            .field("threads", &self.pool.as_ref().map_or(1, Pool::width))
            .finish()
    }
}

/// Adds the repulsion of every pair into `(gx, gy)` (which hold the attraction) and,
/// if `d2` is given, lowers `d2[i]` to agent i's smallest squared pair distance.
pub(crate) fn repulsion(
    p: &Pairs<'_>,
    c1: f64,
    gx: &mut [f64],
    gy: &mut [f64],
    d2: Option<&mut [f64]>,
    ws: &mut Workspace,
    threads: usize,
) {
    let n = p.xs.len();
    let level = simd_level();
    let track = d2.is_some();
    // A spread-out swarm: only pairs within the cutoff (not when the caller needs
    // every pair's distance for Table 1).
    if !track
        && n >= CELLS_MIN_AGENTS
        && cells_enabled()
        && repulsion_cells(p, c1, gx, gy, &mut ws.cells)
    {
        return;
    }
    if n <= SMALL_AGENTS {
        match (p.c2, d2) {
            (C2::Uniform(c), Some(d)) => small::<true, _, _>(p, (gx, gy), d, |_, _| c, &mut ()),
            (C2::Uniform(c), None) => small::<false, _, _>(p, (gx, gy), &mut [], |_, _| c, &mut ()),
            (C2::Matrix(m), Some(d)) => {
                small::<true, _, _>(p, (gx, gy), d, |i, j| m[i * n + j], &mut ())
            }
            (C2::Matrix(m), None) => {
                small::<false, _, _>(p, (gx, gy), &mut [], |i, j| m[i * n + j], &mut ())
            }
        }
        return;
    }
    if let Some(r0) = split_row(n) {
        return split(p, level, (gx, gy, d2), ws, threads, r0);
    }
    if n < PAR_MIN_AGENTS {
        // One block, accumulated in place into the attraction: for the pair (i, j),
        // f = (x_i − x_j)·c2·e is added to agent j and subtracted from agent i.
        if ws.rows.len() < 2 * n {
            ws.rows.resize(2 * n, 0.0);
        }
        let (tx, ty) = ws.rows[..2 * n].split_at_mut(n);
        let mut o = Out {
            off: 0,
            gx,
            gy,
            d2: d2.unwrap_or(&mut []),
            tx,
            ty,
        };
        rows(level, track, p, 0..n, &mut o);
        return;
    }
    blocked(p, level, (gx, gy, d2), ws, threads);
}

/// The triangle in two blocks ([`SPLIT_MIN_AGENTS`]): rows `0..r0` in place into the
/// attraction on the caller, rows `r0..N` into their own buffer (on a worker when that
/// pays), then added agent by agent.
fn split(
    p: &Pairs<'_>,
    level: Simd,
    (gx, gy, d2): (&mut [f64], &mut [f64], Option<&mut [f64]>),
    ws: &mut Workspace,
    threads: usize,
    r0: usize,
) {
    let n = p.xs.len();
    let tail = n - r0;
    let track = d2.is_some();
    let probe = ws.probe(Kind::Gradient, n, threads.min(2));
    let (mine, other, pool) = ws.split_parts(2 * n, 5 * tail, probe.threads);
    let (tx, ty) = mine.split_at_mut(n);
    let mut o = Out {
        off: 0,
        gx,
        gy,
        d2: d2.unwrap_or(&mut []),
        tx,
        ty,
    };
    join_on(
        pool,
        || rows_polled(level, track, p, 0..r0, &mut o),
        || run_block(level, track, p, r0..n, r0, &mut other[..]),
    );
    add_tail(&mut o.gx[r0..], &other[..tail]);
    add_tail(&mut o.gy[r0..], &other[tail..2 * tail]);
    if track {
        for (d, e) in o.d2[r0..].iter_mut().zip(&other[2 * tail..3 * tail]) {
            *d = d.min(*e);
        }
    }
    ws.finish(Kind::Gradient, probe);
}

/// The blocked kernel: [`BLOCKS`] row blocks of equal work, block `b` into its own
/// buffer on thread `b % t` of the pool, reduced in block order (so the thread count
/// does not change the sums).
fn blocked(
    p: &Pairs<'_>,
    level: Simd,
    (gx, gy, d2): (&mut [f64], &mut [f64], Option<&mut [f64]>),
    ws: &mut Workspace,
    threads: usize,
) {
    let n = p.xs.len();
    let track = d2.is_some();
    // Per block: gx, gy, d2 (its result) and two rows of scratch.
    let per = 5 * n;
    let k = ws.blocks_for(n).len();
    if ws.parts.len() < k * per {
        ws.parts.resize(k * per, 0.0);
    }
    ws.pool_for(threads.clamp(1, k), true);
    let probe = ws.probe(Kind::Gradient, n, threads.clamp(1, k));
    let Workspace {
        parts,
        blocks,
        pool,
        ..
    } = &mut *ws;
    let parts = &mut parts[..k * per];
    let bl = &blocks[..];
    let job = |b: usize, chunk: &mut [f64]| run_block(level, track, p, bl[b].clone(), 0, chunk);
    match pool.as_mut().filter(|_| probe.threads > 1) {
        Some(pool) => pool.run_chunks(parts, per, &job),
        None => parts
            .chunks_mut(per)
            .enumerate()
            .for_each(|(b, c)| job(b, c)),
    }
    // Reduce in block order: independent of the thread count.
    for part in parts.chunks(per) {
        for i in 0..n {
            gx[i] += part[i];
            gy[i] += part[n + i];
        }
    }
    if let Some(d) = d2 {
        for part in parts.chunks(per) {
            for i in 0..n {
                d[i] = d[i].min(part[2 * n + i]);
            }
        }
    }
    ws.finish(Kind::Gradient, probe);
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::potential::SwarmPotential;

    fn cloud(n: usize, side: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        // A small LCG: the tests need varied points, not statistical quality.
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| (side * next(), side * next())).unzip()
    }

    fn naive(p: &SwarmPotential, xs: &[f64], ys: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = xs.len();
        let (mut gx, mut gy) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    let (dx, dy) = (xs[i] - xs[j], ys[i] - ys[j]);
                    let g = p.c1 - p.c2(i, j) * (-(dx * dx + dy * dy) / p.c3).exp();
                    gx[i] += dx * g;
                    gy[i] += dy * g;
                }
            }
        }
        (gx, gy)
    }

    fn run(
        p: &SwarmPotential,
        xs: &[f64],
        ys: &[f64],
        threads: usize,
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = xs.len();
        let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
        p.gradient_with(
            xs,
            ys,
            &mut gx,
            &mut gy,
            Some(&mut d2),
            &mut Workspace::untuned(),
            threads,
        );
        (gx, gy, d2)
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn the_split_boundary_is_that_of_two_equal_blocks() {
        for n in 0..PAR_MIN_AGENTS + 10 {
            let want = (SPLIT_MIN_AGENTS..PAR_MIN_AGENTS)
                .contains(&n)
                .then(|| blocks(n, 2)[0].end);
            assert_eq!(split_row(n), want, "n = {n}");
        }
    }

    #[test]
    fn two_blocks_give_the_same_bits_on_one_thread_and_two() {
        let p = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        for n in [SPLIT_MIN_AGENTS, 100, 200, PAR_MIN_AGENTS - 1] {
            let (xs, ys) = cloud(n, 60.0 * (n as f64).sqrt(), n as u64);
            let one = run(&p, &xs, &ys, 1);
            for t in [2, 3] {
                let r = run(&p, &xs, &ys, t);
                assert_eq!(bits(&r.0), bits(&one.0), "n = {n}, t = {t}");
                assert_eq!(bits(&r.1), bits(&one.1));
                assert_eq!(bits(&r.2), bits(&one.2));
            }
            // Without the distances: the same gradient.
            let (mut gx, mut gy) = (vec![0.0; n], vec![0.0; n]);
            let mut ws = Workspace::untuned();
            p.gradient_with(&xs, &ys, &mut gx, &mut gy, None, &mut ws, 2);
            assert_eq!((bits(&gx), bits(&gy)), (bits(&one.0), bits(&one.1)));
        }
    }

    #[test]
    fn a_tuned_workspace_gives_the_same_bits_on_every_call() {
        // Its first calls alternate between one thread and two (and then it keeps one):
        // every call must give the bits of an untuned single-threaded one.
        let p = SwarmPotential::new(0.01, 20.0, 1e4).unwrap();
        for n in [150, 300] {
            let (xs, ys) = cloud(n, 3000.0, 7);
            let want = run(&p, &xs, &ys, 1);
            let mut ws = Workspace::default();
            for call in 0..super::super::tune::MEASURE + 3 {
                let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
                p.gradient_with(&xs, &ys, &mut gx, &mut gy, Some(&mut d2), &mut ws, 2);
                let got = (bits(&gx), bits(&gy), bits(&d2));
                assert_eq!(
                    got,
                    (bits(&want.0), bits(&want.1), bits(&want.2)),
                    "n {n} call {call}"
                );
            }
        }
    }

    #[test]
    fn the_split_rate_matches_the_plain_double_loop() {
        let p = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        for n in [SPLIT_MIN_AGENTS - 1, SPLIT_MIN_AGENTS, 150] {
            let (xs, ys) = cloud(n, 50.0 * (n as f64).sqrt(), 3);
            let (vx, vy) = cloud(n, 40.0, 4);
            let (mut rx, mut ry) = (vec![0.0; n], vec![0.0; n]);
            p.gradient_rate_into(&xs, &ys, &vx, &vy, &mut rx, &mut ry);
            let (mut nx, mut ny) = (vec![0.0; n], vec![0.0; n]);
            let (cvx, cvy) = super::super::swarm_centroid(&vx, &vy);
            for i in 0..n {
                nx[i] = p.c1 * n as f64 * (vx[i] - cvx);
                ny[i] = p.c1 * n as f64 * (vy[i] - cvy);
                for j in 0..n {
                    if i == j {
                        continue;
                    }
                    let d = [xs[i] - xs[j], ys[i] - ys[j]];
                    let dv = [vx[i] - vx[j], vy[i] - vy[j]];
                    let w = p.c2(i, j) * (-(d[0] * d[0] + d[1] * d[1]) / p.c3).exp();
                    let [fx, fy] = rate_term(d, dv, w, 1.0 / p.c3);
                    nx[i] -= fx;
                    ny[i] -= fy;
                }
            }
            let scale = nx.iter().chain(&ny).fold(1e-300f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!((rx[i] - nx[i]).abs() <= 1e-12 * scale, "n {n} i {i}");
                assert!((ry[i] - ny[i]).abs() <= 1e-12 * scale, "n {n} i {i}");
            }
        }
    }

    #[test]
    fn matches_the_plain_double_loop_to_1e_12() {
        let p = SwarmPotential::new(0.01, 20.0, 1e4).unwrap();
        for &n in &[1usize, 2, 7, 9, 33, 200, 1000] {
            let side = 50.0 * (n as f64).sqrt() * 3.0;
            let (xs, ys) = cloud(n, side, n as u64);
            let (gx, gy, _) = run(&p, &xs, &ys, 2);
            let (nx, ny) = naive(&p, &xs, &ys);
            let scale = nx.iter().chain(&ny).fold(1e-300f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!(
                    (gx[i] - nx[i]).abs() <= 1e-12 * scale,
                    "n={n} i={i}: {} vs {}",
                    gx[i],
                    nx[i]
                );
                assert!((gy[i] - ny[i]).abs() <= 1e-12 * scale);
            }
        }
    }

    #[test]
    fn cell_list_on_a_spread_swarm_matches_all_pairs() {
        // 3000 agents over 60 000 ft: most pairs are far beyond the 666 ft cutoff.
        let p = SwarmPotential::new(0.01, 20.0, 1e4).unwrap();
        let n = 3000;
        let (xs, ys) = cloud(n, 60_000.0, 11);
        let mut cs = super::Cells::default();
        let pr = Pairs {
            xs: &xs,
            ys: &ys,
            c2: C2::Uniform(20.0),
            inv_c3: 1e-4,
        };
        let (mut gx, mut gy) = (vec![0.0; n], vec![0.0; n]);
        assert!(
            super::repulsion_cells(&pr, 0.01, &mut gx, &mut gy, &mut cs),
            "should use cells"
        );
        let (nx, ny) = naive(&p, &xs, &ys);
        let (ax, ay) = p.gradient(&xs, &ys); // public path: cells are chosen there too
        let scale = nx.iter().chain(&ny).fold(1e-300f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            assert!(
                (ax[i] - nx[i]).abs() <= 1e-12 * scale,
                "i={i}: {} vs {}",
                ax[i],
                nx[i]
            );
            assert!((ay[i] - ny[i]).abs() <= 1e-12 * scale);
        }
        // A compact swarm does not take the cell path.
        let (cx, cy) = cloud(n, 2000.0, 3);
        let pc = Pairs {
            xs: &cx,
            ys: &cy,
            c2: C2::Uniform(20.0),
            inv_c3: 1e-4,
        };
        assert!(!super::repulsion_cells(
            &pc, 0.01, &mut gx, &mut gy, &mut cs
        ));
    }

    #[test]
    fn bit_identical_for_any_thread_count() {
        let p = SwarmPotential::new(0.01, 20.0, 1e4).unwrap();
        let (xs, ys) = cloud(PAR_MIN_AGENTS + 37, 3000.0, 5);
        let one = run(&p, &xs, &ys, 1);
        for t in [2, 3, 5, 16, 64] {
            assert_eq!(run(&p, &xs, &ys, t), one, "threads = {t}");
        }
        // A formation (per-pair c2) runs on the same pool.
        let n = xs.len();
        let d: Vec<f64> = (0..n * n)
            .map(|k| {
                if k / n == k % n {
                    0.0
                } else {
                    90.0 + ((k / n + k % n) % 7) as f64
                }
            })
            .collect();
        let f = SwarmPotential::formation(&d, n, 0.01, 2000.0).unwrap();
        let one = run(&f, &xs, &ys, 1);
        assert_eq!(run(&f, &xs, &ys, 3), one);
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let p = SwarmPotential::with_spacing(100.0, 0.01, 2000.0).unwrap();
        for n in [5usize, 64, 301] {
            let (xs, ys) = cloud(n, 800.0, 9);
            let c2 = C2::Uniform(p.c2(0, 1));
            let pr = Pairs {
                xs: &xs,
                ys: &ys,
                c2,
                inv_c3: 1.0 / p.c3,
            };
            let mut outs = Vec::new();
            for level in available_simd() {
                let (mut gx, mut gy, mut d2) = (vec![0.0; n], vec![0.0; n], vec![f64::INFINITY; n]);
                let (mut tx, mut ty) = (vec![0.0; n], vec![0.0; n]);
                let mut o = Out {
                    off: 0,
                    gx: &mut gx,
                    gy: &mut gy,
                    d2: &mut d2,
                    tx: &mut tx,
                    ty: &mut ty,
                };
                rows(level, true, &pr, 0..n, &mut o);
                outs.push((level, gx, gy, d2));
            }
            for o in &outs[1..] {
                assert!(
                    o.1 == outs[0].1 && o.2 == outs[0].2 && o.3 == outs[0].3,
                    "{:?} differs from baseline",
                    o.0
                );
            }
        }
    }

    #[test]
    fn blocks_cover_the_rows_with_equal_work() {
        for n in [1usize, 10, 1000, 4097] {
            let b = blocks(n, BLOCKS);
            assert_eq!(b.first().map(|r| r.start), Some(0));
            assert_eq!(b.last().map(|r| r.end), Some(n));
            assert!(b.windows(2).all(|w| w[0].end == w[1].start));
            if n >= 1000 {
                let work = |r: &Range<usize>| r.clone().map(|i| (n - 1 - i) as f64).sum::<f64>();
                let w: Vec<f64> = b.iter().map(work).collect();
                let mean = w.iter().sum::<f64>() / w.len() as f64;
                assert!(
                    w.iter().all(|x| (x - mean).abs() < 0.02 * mean + n as f64),
                    "{w:?}"
                );
            }
        }
    }
}
