//! A cell list for finite-range pair potentials (the α-lattice): agents sorted by the
//! square cell of side `side` they fall in, and every pair in the same or adjacent
//! cells visited exactly once (a half shell of neighbours). Every pair closer than
//! `side` is among them. Cells are kept sparse (only occupied ones, found by binary
//! search), so a swarm spread over any area costs O(N log N) to sort and O(N) pairs
//! at bounded density. The visiting order depends only on the positions.

/// Scratch for the cell list; keep one alive across steps to avoid allocating.
#[derive(Debug, Clone, Default)]
pub struct Grid {
    keys: Vec<(u64, u64, u32)>,
    /// Occupied cells `(cy, cx, start, end)` over the sorted agents.
    runs: Vec<(u64, u64, u32, u32)>,
    /// Original index of each sorted agent.
    pub order: Vec<u32>,
    /// Sorted positions.
    pub sx: Vec<f64>,
    /// Sorted positions.
    pub sy: Vec<f64>,
}

impl Grid {
    /// Sorts the agents into cells of side `side` (> 0).
    pub fn build(&mut self, xs: &[f64], ys: &[f64], side: f64) {
        let n = xs.len();
        let x0 = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let y0 = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let inv = 1.0 / side;
        self.keys.clear();
        self.keys.extend((0..n).map(|i| {
            let cx = ((xs[i] - x0) * inv) as u64;
            let cy = ((ys[i] - y0) * inv) as u64;
            (cy, cx, i as u32)
        }));
        self.keys.sort_unstable();
        self.order.clear();
        self.order.extend(self.keys.iter().map(|k| k.2));
        self.sx.clear();
        self.sy.clear();
        self.sx.extend(self.order.iter().map(|&i| xs[i as usize]));
        self.sy.extend(self.order.iter().map(|&i| ys[i as usize]));
        self.runs.clear();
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
    fn cell(&self, cy: u64, cx: u64) -> std::ops::Range<usize> {
        match self.runs.binary_search_by(|r| (r.0, r.1).cmp(&(cy, cx))) {
            Ok(k) => self.runs[k].2 as usize..self.runs[k].3 as usize,
            Err(_) => 0..0,
        }
    }

    /// Calls `f(a, b)` once for every unordered pair of sorted agents in the same or
    /// adjacent cells (`a`, `b` index [`Grid::sx`], [`Grid::order`]).
    #[inline]
    pub fn for_each_pair<F: FnMut(usize, usize)>(&self, mut f: F) {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_close_pair_is_visited_exactly_once() {
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 700;
        let xs: Vec<f64> = (0..n).map(|_| 3000.0 * next() - 1000.0).collect();
        let ys: Vec<f64> = (0..n).map(|_| 2000.0 * next()).collect();
        let side = 120.0;
        let mut g = Grid::default();
        g.build(&xs, &ys, side);
        let mut seen = std::collections::HashMap::new();
        g.for_each_pair(|a, b| {
            let (i, j) = (g.order[a] as usize, g.order[b] as usize);
            *seen.entry((i.min(j), i.max(j))).or_insert(0) += 1;
        });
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
}
