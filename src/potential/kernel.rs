//! The repulsion pair loop of eq. (6), the hot loop of every simulation.
//!
//! - Each unordered pair is evaluated once and applied to both agents (Newton's third
//!   law); the attraction is done through the centroid by the caller.
//! - Structure-of-arrays positions, 8 lanes per chunk with per-lane accumulators, and a
//!   branch-free `exp`, so that LLVM vectorises the loop.
//! - Runtime dispatch: the same code compiled for AVX-512, AVX2+FMA, or the baseline.
//!   No FMA contraction happens (Rust never contracts), and the lane layout does not
//!   depend on the vector width, so every path gives bit-identical results.
//! - Large swarms split the pair triangle into a fixed number of row blocks of equal
//!   work. Each block sums into its own buffer, and the buffers are added in block
//!   order, so the result does not depend on how many threads ran the blocks.

use super::cells::{repulsion_cells, takes, Cells};
use super::exp_neg;
use crate::pool::Pool;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

const LANES: usize = 8;

/// Below this many agents the triangle is one block, on the calling thread (with the
/// persistent pool, 2 threads pay from about 150 agents on the 2-vCPU CI machine when
/// it is quiet; 256 leaves a margin for a busy host).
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

/// The thread count for large swarms: [`set_threads`], else `SWARMSMC_THREADS`, else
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

/// The per-pair repulsion magnitudes `c2`.
#[derive(Clone, Copy)]
pub(crate) enum C2<'a> {
    Uniform(f64),
    /// Row-major N×N.
    Matrix(&'a [f64]),
}

/// What one pass over a block of rows needs.
#[derive(Clone, Copy)]
pub(crate) struct Pairs<'a> {
    pub xs: &'a [f64],
    pub ys: &'a [f64],
    pub c2: C2<'a>,
    pub inv_c3: f64,
}

/// One block's output: repulsion sums (to be subtracted from the attraction) and the
/// per-agent smallest squared distance.
pub(crate) struct Out<'a> {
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
    let tx = &mut *o.tx;
    let ty = &mut *o.ty;
    for i in rows {
        let (xi, yi) = (xs[i], ys[i]);
        let s = i + 1;
        let m = n - s;
        {
            let (cx, cy) = (&xs[s..], &ys[s..]);
            let (gx, gy) = (&mut o.gx[s..], &mut o.gy[s..]);
            let (bx, by) = (&mut tx[..m], &mut ty[..m]);
            for k in 0..m {
                let dx = xi - cx[k];
                let dy = yi - cy[k];
                let r2 = dx * dx + dy * dy;
                let w = c2_of(i, s + k) * exp_neg(-r2 * inv);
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
            let d2 = &mut o.d2[s..];
            let mut md = [f64::INFINITY; LANES];
            for k in 0..m {
                let dx = xi - cx[k];
                let dy = yi - cy[k];
                let r2 = dx * dx + dy * dy;
                d2[k] = d2[k].min(r2);
                md[k % LANES] = md[k % LANES].min(r2);
            }
            let mi = md.iter().copied().fold(f64::INFINITY, f64::min);
            o.d2[i] = o.d2[i].min(mi);
        }
        o.gx[i] -= lane_sum(&tx[..m]);
        o.gy[i] -= lane_sum(&ty[..m]);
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

/// The rows of `d/dt ∇J` (docs/paper.md): for the pair (i, j),
/// `f = (v_i − v_j)·w − (x_i − x_j)·(2/c3)·w·((x_i − x_j)·(v_i − v_j))`, `w = c2·e`,
/// added to agent j and subtracted from agent i. Two passes per row, as above.
#[inline(always)]
fn rate_generic<F: Fn(usize, usize) -> f64>(
    p: &Pairs<'_>,
    vx: &[f64],
    vy: &[f64],
    ox: &mut [f64],
    oy: &mut [f64],
    tx: &mut [f64],
    ty: &mut [f64],
    c2_of: F,
) {
    let n = p.xs.len();
    let (xs, ys, inv) = (p.xs, p.ys, p.inv_c3);
    let every = crate::interrupt::rows_per_poll(n);
    for i in 0..n {
        if i % every == 0 && crate::interrupt::poll() {
            return;
        }
        let s = i + 1;
        let m = n - s;
        let (xi, yi, vxi, vyi) = (xs[i], ys[i], vx[i], vy[i]);
        {
            let (cx, cy, cvx, cvy) = (&xs[s..], &ys[s..], &vx[s..n], &vy[s..n]);
            let (gx, gy) = (&mut ox[s..n], &mut oy[s..n]);
            let (bx, by) = (&mut tx[..m], &mut ty[..m]);
            for q in 0..m {
                let dx = xi - cx[q];
                let dy = yi - cy[q];
                let dvx = vxi - cvx[q];
                let dvy = vyi - cvy[q];
                let r2 = dx * dx + dy * dy;
                let w = c2_of(i, s + q) * exp_neg(-r2 * inv);
                let [fx, fy] = rate_term([dx, dy], [dvx, dvy], w, inv);
                gx[q] += fx;
                gy[q] += fy;
                bx[q] = fx;
                by[q] = fy;
            }
        }
        ox[i] -= lane_sum(&tx[..m]);
        oy[i] -= lane_sum(&ty[..m]);
    }
}

#[inline(always)]
fn rate_dispatch(
    p: &Pairs<'_>,
    vx: &[f64],
    vy: &[f64],
    ox: &mut [f64],
    oy: &mut [f64],
    tx: &mut [f64],
    ty: &mut [f64],
) {
    let n = p.xs.len();
    match p.c2 {
        C2::Uniform(c) => rate_generic(p, vx, vy, ox, oy, tx, ty, |_, _| c),
        C2::Matrix(m) => rate_generic(p, vx, vy, ox, oy, tx, ty, |i, j| m[i * n + j]),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn rate_avx512(
    p: &Pairs<'_>,
    vx: &[f64],
    vy: &[f64],
    ox: &mut [f64],
    oy: &mut [f64],
    tx: &mut [f64],
    ty: &mut [f64],
) {
    rate_dispatch(p, vx, vy, ox, oy, tx, ty)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn rate_avx2(
    p: &Pairs<'_>,
    vx: &[f64],
    vy: &[f64],
    ox: &mut [f64],
    oy: &mut [f64],
    tx: &mut [f64],
    ty: &mut [f64],
) {
    rate_dispatch(p, vx, vy, ox, oy, tx, ty)
}

/// `d/dt ∇J` rows added into `(ox, oy)`, with the best instruction set; `tx, ty` are
/// scratch of length N.
pub(crate) fn rate_rows(
    p: &Pairs<'_>,
    vx: &[f64],
    vy: &[f64],
    ox: &mut [f64],
    oy: &mut [f64],
    tx: &mut [f64],
    ty: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: simd_level() only reports instruction sets detected on this CPU.
        match simd_level() {
            Simd::Avx512 => return unsafe { rate_avx512(p, vx, vy, ox, oy, tx, ty) },
            Simd::Avx2 => return unsafe { rate_avx2(p, vx, vy, ox, oy, tx, ty) },
            Simd::Baseline => {}
        }
    }
    rate_dispatch(p, vx, vy, ox, oy, tx, ty)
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

/// Runs the rows `r` into `chunk` (5·N: gx, gy, d2, scratch, scratch), from zero (and
/// d2 from +∞). One task of the blocked kernel, on whichever thread the pool gives it.
pub(crate) fn run_block(
    level: Simd,
    track: bool,
    p: &Pairs<'_>,
    r: Range<usize>,
    chunk: &mut [f64],
) {
    let n = p.xs.len();
    chunk[..2 * n].fill(0.0);
    chunk[2 * n..3 * n].fill(f64::INFINITY);
    let (gx, rest) = chunk.split_at_mut(n);
    let (gy, rest) = rest.split_at_mut(n);
    let (d2, rest) = rest.split_at_mut(n);
    let (tx, ty) = rest[..2 * n].split_at_mut(n);
    let mut o = Out { gx, gy, d2, tx, ty };
    // Consecutive sub-ranges run the same operations in the same order as the whole
    // range, so polling between them does not change the result.
    let step = crate::interrupt::rows_per_poll(n);
    let mut i = r.start;
    while i < r.end {
        if crate::interrupt::poll() {
            return;
        }
        let e = (i + step).min(r.end);
        rows(level, track, p, i..e, &mut o);
        i = e;
    }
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

/// The pair loop for a handful of agents: one pass, sequential sums.
#[inline(always)]
fn small<const TRACK: bool, F: Fn(usize, usize) -> f64>(
    p: &Pairs<'_>,
    gx: &mut [f64],
    gy: &mut [f64],
    d2: &mut [f64],
    c2_of: F,
) {
    let n = p.xs.len();
    for i in 0..n {
        let (xi, yi) = (p.xs[i], p.ys[i]);
        let (mut ax, mut ay, mut mi) = (0.0, 0.0, f64::INFINITY);
        for j in (i + 1)..n {
            let dx = xi - p.xs[j];
            let dy = yi - p.ys[j];
            let r2 = dx * dx + dy * dy;
            let w = c2_of(i, j) * exp_neg(-r2 * p.inv_c3);
            let (fx, fy) = (dx * w, dy * w);
            ax += fx;
            ay += fy;
            gx[j] += fx;
            gy[j] += fy;
            if TRACK {
                mi = mi.min(r2);
                d2[j] = d2[j].min(r2);
            }
        }
        gx[i] -= ax;
        gy[i] -= ay;
        if TRACK {
            d2[i] = d2[i].min(mi);
        }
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
        if n < PAR_MIN_AGENTS {
            return try_resize("workspace", &mut self.rows, 2 * n, 0.0);
        }
        let k = self.blocks_for(n).len();
        try_resize("workspace", &mut self.parts, k.saturating_mul(5 * n), 0.0)?;
        self.pool_for(threads.clamp(1, k));
        Ok(())
    }

    /// `len` values of row scratch for the fused pass ([`super::fused`]; N < 256, so a
    /// few kB).
    pub(crate) fn fused_rows(&mut self, len: usize) -> &mut [f64] {
        if self.rows.len() < len {
            self.rows.resize(len, 0.0);
        }
        &mut self.rows[..len]
    }

    /// The row blocks for `n` agents ([`blocks`]), computed once per `n`.
    fn blocks_for(&mut self, n: usize) -> &[Range<usize>] {
        if self.blocks_n != n || self.blocks.is_empty() {
            self.blocks = blocks(n, BLOCKS);
            self.blocks_n = n;
        }
        &self.blocks
    }

    /// The pool for `t` threads (`None` for one), started on first use.
    fn pool_for(&mut self, t: usize) -> Option<&mut Pool> {
        if t <= 1 {
            return None;
        }
        if self.pool.is_none() || self.pool_extra != t - 1 {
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
            (C2::Uniform(c), Some(d)) => small::<true, _>(p, gx, gy, d, |_, _| c),
            (C2::Uniform(c), None) => small::<false, _>(p, gx, gy, &mut [], |_, _| c),
            (C2::Matrix(m), Some(d)) => small::<true, _>(p, gx, gy, d, |i, j| m[i * n + j]),
            (C2::Matrix(m), None) => small::<false, _>(p, gx, gy, &mut [], |i, j| m[i * n + j]),
        }
        return;
    }
    if n < PAR_MIN_AGENTS {
        // One block, accumulated in place into the attraction: for the pair (i, j),
        // f = (x_i − x_j)·c2·e is added to agent j and subtracted from agent i.
        if ws.rows.len() < 2 * n {
            ws.rows.resize(2 * n, 0.0);
        }
        let (tx, ty) = ws.rows[..2 * n].split_at_mut(n);
        let mut none: [f64; 0] = [];
        let d2s: &mut [f64] = match d2 {
            Some(d) => d,
            None => &mut none,
        };
        let mut o = Out {
            gx,
            gy,
            d2: d2s,
            tx,
            ty,
        };
        rows(level, track, p, 0..n, &mut o);
        return;
    }
    blocked(p, level, (gx, gy, d2), ws, threads);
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
    let t = threads.clamp(1, k);
    if ws.parts.len() < k * per {
        ws.parts.resize(k * per, 0.0);
    }
    ws.pool_for(t);
    let Workspace {
        parts,
        blocks,
        pool,
        ..
    } = ws;
    let parts = &mut parts[..k * per];
    let bl = &blocks[..];
    let job = |b: usize, chunk: &mut [f64]| run_block(level, track, p, bl[b].clone(), chunk);
    match pool.as_mut().filter(|_| t > 1) {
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
            &mut Workspace::default(),
            threads,
        );
        (gx, gy, d2)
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
