//! A cell list for finite-range pair potentials (the α-lattice): agents sorted by the
//! square cell of side `side` they fall in, and every pair in the same or adjacent
//! cells visited exactly once (a half shell of neighbours). Every pair closer than
//! `side` is among them. The visiting order depends only on the positions: cells in
//! row-major order `(cy, cx)`, agents within a cell by increasing index.
//!
//! When the swarm's bounding box spans at most `4·N + 1024` cells (a swarm at bounded
//! density), the cells are a dense array: a counting sort in O(N) and O(1) look-ups of
//! the neighbour cells. A swarm spread farther keeps only the occupied cells, found by
//! binary search (O(N log N)). Both visit the same pairs in the same order.
//!
//! The pair sums accumulate into per-sorted-agent buffers ([`Sorted`]), so that the hot
//! loop reads and writes memory in cell order, not in the agents' index order.

use std::ops::Range;

/// The dense array is used while it has at most `DENSE_PER_AGENT·N + DENSE_EXTRA` cells.
const DENSE_PER_AGENT: u64 = 4;
const DENSE_EXTRA: u64 = 1024;

/// Scratch for the cell list; keep one alive across steps to avoid allocating.
#[derive(Debug, Clone, Default)]
pub struct Grid {
    pub(crate) list: CellList,
    pub(crate) work: Sorted,
}

/// Per-agent buffers in the cell list's sorted order, for the sums over pairs.
#[derive(Debug, Clone, Default)]
pub(crate) struct Sorted {
    /// Sums, x.
    pub(crate) ax: Vec<f64>,
    /// Sums, y.
    pub(crate) ay: Vec<f64>,
    /// Second sums (the rate, in the joint pass), x.
    pub(crate) bx: Vec<f64>,
    /// Second sums, y.
    pub(crate) by: Vec<f64>,
    /// Velocities gathered into sorted order.
    pub(crate) vx: Vec<f64>,
    /// Velocities gathered into sorted order.
    pub(crate) vy: Vec<f64>,
    /// Smallest squared distances.
    pub(crate) d2: Vec<f64>,
}

/// The cell list proper.
#[derive(Debug, Clone, Default)]
pub(crate) struct CellList {
    keys: Vec<(u64, u64, u32)>,
    /// Occupied cells `(cy, cx, start, end)` over the sorted agents, in row-major order.
    runs: Vec<(u64, u64, u32, u32)>,
    /// Dense layout: start of each cell `cy·nx + cx` (and the end); empty if sparse.
    start: Vec<u32>,
    fill: Vec<u32>,
    nx: u64,
    ny: u64,
    side: f64,
    /// Original index of each sorted agent.
    pub(crate) order: Vec<u32>,
    /// Sorted positions.
    pub(crate) sx: Vec<f64>,
    /// Sorted positions.
    pub(crate) sy: Vec<f64>,
    /// The input of the last build (it is skipped when called again with the same).
    built: Option<(u64, Vec<f64>, Vec<f64>)>,
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.to_bits() == q.to_bits())
}

impl Grid {
    /// Sorts the agents into cells of side `side` (> 0). Called again with the same
    /// positions and side (bit for bit), it keeps the list it has.
    pub fn build(&mut self, xs: &[f64], ys: &[f64], side: f64) {
        self.list.build(xs, ys, side);
    }

    /// Calls `f(a, b)` once for every unordered pair of sorted agents in the same or
    /// adjacent cells (`a`, `b` index [`Grid::sx`], [`Grid::order`]).
    #[inline]
    pub fn for_each_pair<F: FnMut(usize, usize)>(&self, f: F) {
        self.list.for_each_pair(f);
    }

    /// Original index of each sorted agent.
    pub fn order(&self) -> &[u32] {
        &self.list.order
    }

    /// Sorted positions, x.
    pub fn sx(&self) -> &[f64] {
        &self.list.sx
    }

    /// Sorted positions, y.
    pub fn sy(&self) -> &[f64] {
        &self.list.sy
    }
}

impl CellList {
    fn build(&mut self, xs: &[f64], ys: &[f64], side: f64) {
        if let Some((s, bx, by)) = &self.built {
            if *s == side.to_bits() && same_bits(bx, xs) && same_bits(by, ys) {
                return;
            }
        }
        let n = xs.len();
        let x0 = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let inv = 1.0 / side;
        self.side = side;
        let (mut mx, mut my) = (0u64, 0u64);
        self.keys.clear();
        self.keys.extend((0..n).map(|i| {
            let cx = ((xs[i] - x0) * inv) as u64;
            let cy = ((ys[i] - y0) * inv) as u64;
            (mx, my) = (mx.max(cx), my.max(cy));
            (cy, cx, i as u32)
        }));
        let cells = (mx.saturating_add(1)).checked_mul(my.saturating_add(1));
        let limit = DENSE_PER_AGENT * n as u64 + DENSE_EXTRA;
        match cells {
            Some(c) if c <= limit => self.sort_dense(mx + 1, my + 1),
            _ => self.sort_sparse(),
        }
        self.sx.clear();
        self.sy.clear();
        self.sx.extend(self.order.iter().map(|&i| xs[i as usize]));
        self.sy.extend(self.order.iter().map(|&i| ys[i as usize]));
        let (mut bx, mut by) = self.built.take().map(|b| (b.1, b.2)).unwrap_or_default();
        bx.clear();
        bx.extend_from_slice(xs);
        by.clear();
        by.extend_from_slice(ys);
        self.built = Some((side.to_bits(), bx, by));
    }

    /// Counting sort into `nx × ny` cells (stable: by index within a cell, the order
    /// of sorting the keys `(cy, cx, i)`).
    fn sort_dense(&mut self, nx: u64, ny: u64) {
        (self.nx, self.ny) = (nx, ny);
        let nc = (nx * ny) as usize;
        self.start.clear();
        self.start.resize(nc + 1, 0);
        for &(cy, cx, _) in &self.keys {
            self.start[(cy * nx + cx) as usize + 1] += 1;
        }
        for c in 0..nc {
            self.start[c + 1] += self.start[c];
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..nc]);
        self.order.clear();
        self.order.resize(self.keys.len(), 0);
        for &(cy, cx, i) in &self.keys {
            let c = (cy * nx + cx) as usize;
            self.order[self.fill[c] as usize] = i;
            self.fill[c] += 1;
        }
        self.runs.clear();
        for cy in 0..ny {
            for cx in 0..nx {
                let c = (cy * nx + cx) as usize;
                let (s, e) = (self.start[c], self.start[c + 1]);
                if s < e {
                    self.runs.push((cy, cx, s, e));
                }
            }
        }
    }

    /// Sorts the keys; only the occupied cells are kept.
    fn sort_sparse(&mut self) {
        (self.nx, self.ny) = (0, 0);
        self.start.clear();
        self.keys.sort_unstable();
        self.order.clear();
        self.order.extend(self.keys.iter().map(|k| k.2));
        self.runs.clear();
        let n = self.keys.len();
        let mut a = 0;
        while a < n {
            let (cy, cx, _) = self.keys[a];
            let mut b = a + 1;
            while b < n && self.keys[b].0 == cy && self.keys[b].1 == cx {
                b += 1;
            }
            self.runs.push((cy, cx, a as u32, b as u32));
            a = b;
        }
    }

    /// The sorted range of agents in cell `(cy, cx)` (empty if none).
    #[inline(always)]
    fn cell(&self, cy: u64, cx: u64) -> Range<usize> {
        if !self.start.is_empty() {
            if cx < self.nx && cy < self.ny {
                let c = (cy * self.nx + cx) as usize;
                return self.start[c] as usize..self.start[c + 1] as usize;
            }
            return 0..0;
        }
        match self.runs.binary_search_by(|r| (r.0, r.1).cmp(&(cy, cx))) {
            Ok(k) => self.runs[k].2 as usize..self.runs[k].3 as usize,
            Err(_) => 0..0,
        }
    }

    #[inline]
    pub(crate) fn for_each_pair<F: FnMut(usize, usize)>(&self, mut f: F) {
        for &(cy, cx, s, e) in &self.runs {
            let (s, e) = (s as usize, e as usize);
            for a in s..e {
                for b in (a + 1)..e {
                    f(a, b);
                }
            }
            // Half shell: (+1, 0), (−1, +1), (0, +1), (+1, +1).
            let shell = [
                (cy, cx + 1),
                (cy + 1, cx.wrapping_sub(1)),
                (cy + 1, cx),
                (cy + 1, cx + 1),
            ];
            for (k, &(qy, qx)) in shell.iter().enumerate() {
                if k == 1 && cx == 0 {
                    continue;
                }
                let other = self.cell(qy, qx);
                for a in s..e {
                    for b in other.clone() {
                        f(a, b);
                    }
                }
            }
        }
    }

    /// For every sorted agent whose `d2` is still above `rr` (no neighbour within
    /// range), its exact smallest squared distance to any other agent (the minimum of
    /// `d2` and those distances). Dense layout: rings of cells outwards; sparse: all.
    pub(crate) fn nearest_beyond(&self, rr: f64, d2: &mut [f64]) {
        let n = self.sx.len();
        for &(cy, cx, s, e) in &self.runs {
            let (s, e) = (s as usize, e as usize);
            for (a, d) in (s..e).zip(&mut d2[s..e]) {
                if *d <= rr {
                    continue;
                }
                *d = if self.start.is_empty() {
                    self.scan(a, 0..n, *d)
                } else {
                    self.rings(a, cy, cx, *d)
                };
            }
        }
    }

    /// `min(m, ‖x_a − x_b‖²)` over the sorted agents `b` in `range`, b ≠ a.
    #[inline]
    fn scan(&self, a: usize, range: Range<usize>, mut m: f64) -> f64 {
        let (xa, ya) = (self.sx[a], self.sy[a]);
        for b in range {
            if b != a {
                let (dx, dy) = (xa - self.sx[b], ya - self.sy[b]);
                m = m.min(dx * dx + dy * dy);
            }
        }
        m
    }

    /// [`CellList::scan`] over rings of cells around `(cy, cx)` at Chebyshev distance
    /// k = 0, 1, …, until the agents not yet seen must be farther than the best found:
    /// a cell k + 1 rings out is more than k·side away (k − 1 is used, to be safe from
    /// rounding in the cell index).
    fn rings(&self, a: usize, cy: u64, cx: u64, mut m: f64) -> f64 {
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let (cx, cy) = (cx as i64, cy as i64);
        let reach = nx.max(ny);
        for k in 0..=reach {
            for qy in (cy - k).max(0)..=(cy + k).min(ny - 1) {
                let edge = qy == cy - k || qy == cy + k;
                let step = if edge || k == 0 { 1 } else { 2 * k };
                let mut qx = cx - k;
                while qx <= cx + k {
                    if (0..nx).contains(&qx) {
                        m = self.scan(a, self.cell(qy as u64, qx as u64), m);
                    }
                    qx += step;
                }
            }
            let clear = (k - 1).max(0) as f64 * self.side;
            if m <= clear * clear {
                break;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed;
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Every pair the grid visits, as (original i, original j) in visiting order.
    fn visits(xs: &[f64], ys: &[f64], side: f64) -> Vec<(u32, u32)> {
        let mut g = Grid::default();
        g.build(xs, ys, side);
        let mut v = Vec::new();
        g.for_each_pair(|a, b| v.push((g.order()[a], g.order()[b])));
        v
    }

    #[test]
    fn every_close_pair_is_visited_exactly_once() {
        let mut next = lcg(12345);
        let n = 700;
        let xs: Vec<f64> = (0..n).map(|_| 3000.0 * next() - 1000.0).collect();
        let ys: Vec<f64> = (0..n).map(|_| 2000.0 * next()).collect();
        let side = 120.0;
        let mut seen = std::collections::HashMap::new();
        for (i, j) in visits(&xs, &ys, side) {
            let (i, j) = (i as usize, j as usize);
            *seen.entry((i.min(j), i.max(j))).or_insert(0) += 1;
        }
        assert!(seen.values().all(|&c| c == 1), "a pair visited twice");
        let mut close = 0;
        for i in 0..n {
            for j in (i + 1)..n {
                if (xs[i] - xs[j]).hypot(ys[i] - ys[j]) < side {
                    close += 1;
                    assert!(seen.contains_key(&(i, j)), "missed pair {i}, {j}");
                }
            }
        }
        assert!(close > 100, "the test needs close pairs, got {close}");
    }

    #[test]
    fn the_dense_and_sparse_layouts_visit_the_same_pairs_in_the_same_order() {
        // A compact cloud (dense) plus, in the second set, one far outlier that blows
        // the bounding box past 4N + 1024 cells (sparse); the outlier's own pairs are
        // none, so the two sequences must agree exactly.
        let mut next = lcg(7);
        let n = 500;
        let mut xs: Vec<f64> = (0..n).map(|_| 1500.0 * next()).collect();
        let mut ys: Vec<f64> = (0..n).map(|_| 1500.0 * next()).collect();
        let mut g = Grid::default();
        g.build(&xs, &ys, 100.0);
        assert!(
            !g.list.start.is_empty(),
            "the compact cloud must use the dense layout"
        );
        let dense = visits(&xs, &ys, 100.0);
        xs.push(1500.0 + 1e6);
        ys.push(1500.0 + 1e6);
        g.build(&xs, &ys, 100.0);
        assert!(
            g.list.start.is_empty(),
            "the outlier must force the sparse layout"
        );
        assert_eq!(visits(&xs, &ys, 100.0), dense);
    }

    #[test]
    fn nearest_beyond_is_the_brute_force_nearest_neighbour() {
        // Sparse clumps far apart: many agents have no neighbour within the side.
        let mut next = lcg(3);
        let n = 400;
        let xs: Vec<f64> = (0..n).map(|_| 20_000.0 * next()).collect();
        let ys: Vec<f64> = (0..n).map(|_| 9_000.0 * next()).collect();
        for side in [60.0, 500.0, 2_500.0] {
            let mut g = Grid::default();
            g.build(&xs, &ys, side);
            let mut d2 = vec![f64::INFINITY; n];
            g.list.nearest_beyond(side * side, &mut d2);
            for (&i, &got) in g.order().iter().zip(&d2) {
                let i = i as usize;
                let brute = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| {
                        let (dx, dy) = (xs[i] - xs[j], ys[i] - ys[j]);
                        dx * dx + dy * dy
                    })
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(got, brute, "agent {i}, side {side}");
            }
        }
    }

    #[test]
    fn a_second_build_with_other_positions_is_not_skipped() {
        let xs = [0.0, 50.0, 400.0];
        let ys = [0.0, 0.0, 0.0];
        let mut g = Grid::default();
        g.build(&xs, &ys, 100.0);
        assert_eq!(g.sx(), &xs);
        let xs2 = [0.0, 300.0, 50.0];
        g.build(&xs2, &ys, 100.0);
        assert_eq!(g.sx(), &[0.0, 50.0, 300.0]);
        assert_eq!(g.order(), &[0, 2, 1]);
    }
}
