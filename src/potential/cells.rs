//! A cell list for spread-out swarms.
//!
//! With the attraction taken through the centroid, only the repulsion needs pairs, and
//! a pair's repulsion `c2·e^{−r²/c3}·r` falls below 1e−16 of its attraction `c1·r` once
//! `r > r_c = sqrt(c3·ln(c2/(1e−16·c1)))` (666 ft for c1 = 0.01, c2 = 20, c3 = 10⁴).
//! Skipping those pairs changes no result beyond round-off. Cells of side `r_c` and a
//! half-shell of neighbours visit every pair within `r_c` exactly once.

use super::fastexp::exp_nonpos;
use super::pairs::{Pairs, C2};

/// Pairs whose repulsion is below this fraction of their attraction are skipped.
pub const CUTOFF_RATIO: f64 = 1e-16;

/// Use the cell list only when the swarm spans at least this many cells.
const MIN_CELLS: usize = 64;

/// Scratch for the cell list.
#[derive(Debug, Clone, Default)]
pub(crate) struct Cells {
    order: Vec<u32>,
    start: Vec<u32>,
    sx: Vec<f64>,
    sy: Vec<f64>,
    gx: Vec<f64>,
    gy: Vec<f64>,
    cell_of: Vec<u32>,
    fill: Vec<u32>,
}

impl Cells {
    /// Room for `n` agents (and the most cells the list ever uses for them), without
    /// aborting when memory is short.
    pub(crate) fn try_reserve(&mut self, n: usize) -> crate::Result<()> {
        let nc = 4 * n + 1024 + 1;
        let short = |_| crate::Error::OutOfMemory {
            what: "cell list".into(),
            bytes: (n as u128) * 40 + nc as u128 * 8,
        };
        for v in [&mut self.order, &mut self.cell_of] {
            v.try_reserve(n.saturating_sub(v.len())).map_err(short)?;
        }
        for v in [&mut self.start, &mut self.fill] {
            v.try_reserve(nc.saturating_sub(v.len())).map_err(short)?;
        }
        for v in [&mut self.sx, &mut self.sy, &mut self.gx, &mut self.gy] {
            v.try_reserve(n.saturating_sub(v.len())).map_err(short)?;
        }
        Ok(())
    }

    /// Counting sort of the agents by cell of `g` (stable: increasing index within a
    /// cell): `start`, `order` and the sorted positions `sx, sy`, with the sorted sums
    /// `gx, gy` zeroed.
    fn sort(&mut self, p: &Pairs<'_>, g: &Grid) {
        let (n, cs, nc) = (p.xs.len(), self, g.nx * g.ny);
        cs.cell_of.clear();
        cs.start.clear();
        cs.start.resize(nc + 1, 0);
        for i in 0..n {
            let cx = (((p.xs[i] - g.x0) / g.rc) as usize).min(g.nx - 1);
            let cy = (((p.ys[i] - g.y0) / g.rc) as usize).min(g.ny - 1);
            let c = (cy * g.nx + cx) as u32;
            cs.cell_of.push(c);
            cs.start[c as usize + 1] += 1;
        }
        for c in 0..nc {
            cs.start[c + 1] += cs.start[c];
        }
        cs.order.clear();
        cs.order.resize(n, 0);
        cs.fill.clear();
        cs.fill.extend_from_slice(&cs.start);
        for i in 0..n {
            let c = cs.cell_of[i] as usize;
            cs.order[cs.fill[c] as usize] = i as u32;
            cs.fill[c] += 1;
        }
        cs.sx.clear();
        cs.sy.clear();
        cs.sx.extend(cs.order.iter().map(|&i| p.xs[i as usize]));
        cs.sy.extend(cs.order.iter().map(|&i| p.ys[i as usize]));
        cs.gx.clear();
        cs.gx.resize(n, 0.0);
        cs.gy.clear();
        cs.gy.resize(n, 0.0);
    }
}

/// The cutoff distance `r_c` for the largest `c2`.
pub(crate) fn cutoff(c1: f64, c2_max: f64, c3: f64) -> f64 {
    let l = (c2_max / (CUTOFF_RATIO * c1)).ln();
    if l > 0.0 {
        (c3 * l).sqrt()
    } else {
        0.0
    }
}

/// The cells of side `r_c` over the swarm's bounding box.
struct Grid {
    x0: f64,
    y0: f64,
    rc: f64,
    nx: usize,
    ny: usize,
}

/// The grid the cell list would use, or `None` if it does not pay (or `c2` is a matrix).
fn grid(p: &Pairs<'_>, c1: f64) -> Option<Grid> {
    let C2::Uniform(c2) = p.c2 else { return None };
    let n = p.xs.len();
    let rc = cutoff(c1, c2, 1.0 / p.inv_c3);
    if !(rc > 0.0 && rc.is_finite()) {
        return None;
    }
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for i in 0..n {
        x0 = x0.min(p.xs[i]);
        x1 = x1.max(p.xs[i]);
        y0 = y0.min(p.ys[i]);
        y1 = y1.max(p.ys[i]);
    }
    let nx = ((x1 - x0) / rc).floor() as usize + 1;
    let ny = ((y1 - y0) / rc).floor() as usize + 1;
    if nx.saturating_mul(ny) < MIN_CELLS || nx.saturating_mul(ny) > 4 * n + 1024 {
        return None;
    }
    Some(Grid { x0, y0, rc, nx, ny })
}

/// Whether [`repulsion_cells`] would take these positions (for reserving memory).
pub(crate) fn takes(p: &Pairs<'_>, c1: f64) -> bool {
    grid(p, c1).is_some()
}

/// Adds the repulsion into `(gx, gy)` with a cell list, if the swarm is spread out
/// enough for it to pay (uniform `c2` only). Returns false, doing nothing, otherwise.
pub(crate) fn repulsion_cells(
    p: &Pairs<'_>,
    c1: f64,
    gx: &mut [f64],
    gy: &mut [f64],
    cs: &mut Cells,
) -> bool {
    let Some(g) = grid(p, c1) else {
        return false;
    };
    let Grid { rc, nx, ny, .. } = g;
    let C2::Uniform(c2) = p.c2 else { return false };
    cs.sort(p, &g);
    let rc2 = rc * rc;
    let inv = p.inv_c3;
    let (sx, sy, sgx, sgy) = (&cs.sx, &cs.sy, &mut cs.gx, &mut cs.gy);
    // Visit a range of agents a against a range b (b after a in the sorted order when
    // they are the same cell), adding +f to b and −f to a.
    let mut pair_block = |a: std::ops::Range<usize>,
                          b_of: &dyn Fn(usize) -> std::ops::Range<usize>| {
        for i in a {
            let (xi, yi) = (sx[i], sy[i]);
            let (mut ax, mut ay) = (0.0, 0.0);
            for j in b_of(i) {
                let dx = xi - sx[j];
                let dy = yi - sy[j];
                let r2 = dx * dx + dy * dy;
                if r2 > rc2 {
                    continue;
                }
                let w = c2 * exp_nonpos(-r2 * inv);
                let (fx, fy) = (dx * w, dy * w);
                ax += fx;
                ay += fy;
                sgx[j] += fx;
                sgy[j] += fy;
            }
            sgx[i] -= ax;
            sgy[i] -= ay;
        }
    };
    for cy in 0..ny {
        // The result of an interrupted pass is discarded by the caller.
        if crate::interrupt::poll() {
            return true;
        }
        for cx in 0..nx {
            let c = cy * nx + cx;
            let a = cs.start[c] as usize..cs.start[c + 1] as usize;
            if a.is_empty() {
                continue;
            }
            let end = a.end;
            pair_block(a.clone(), &|i| (i + 1)..end);
            // Half shell: (+1, 0), (−1, +1), (0, +1), (+1, +1).
            for (ox, oy) in [(1isize, 0isize), (-1, 1), (0, 1), (1, 1)] {
                let (qx, qy) = (cx as isize + ox, cy as isize + oy);
                if qx < 0 || qy < 0 || qx >= nx as isize || qy >= ny as isize {
                    continue;
                }
                let q = qy as usize * nx + qx as usize;
                let b = cs.start[q] as usize..cs.start[q + 1] as usize;
                if b.is_empty() {
                    continue;
                }
                pair_block(a.clone(), &|_| b.clone());
            }
        }
    }
    for (k, &i) in cs.order.iter().enumerate() {
        gx[i as usize] += cs.gx[k];
        gy[i as usize] += cs.gy[k];
    }
    true
}
