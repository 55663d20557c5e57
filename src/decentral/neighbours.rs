//! Who is within range of whom: for each UAV, the others closer than a range, in
//! increasing index order (so that every sum over them has one fixed order), found
//! through the cell list of [`crate::potential::Grid`] in O(N) for a finite range, and
//! the squared distance to each UAV's nearest other, whatever the range (Table 1).

use crate::potential::Grid;

/// Neighbour lists in compressed rows, over the positions last built.
#[derive(Debug, Clone, Default)]
pub struct Neighbours {
    /// `start[a]..start[a + 1]` indexes `list` for agent `a`.
    start: Vec<usize>,
    /// Neighbour indices, each row in increasing order.
    list: Vec<u32>,
    /// Squared distance from each agent to its nearest other (∞ when alone).
    pub nearest_d2: Vec<f64>,
    pairs: Vec<(u32, u32)>,
    fill: Vec<usize>,
    grid: Grid,
    xs: Vec<f64>,
    ys: Vec<f64>,
}

impl Neighbours {
    /// The lists for `pts` within `range` (∞: everyone), and each agent's nearest.
    pub fn build(&mut self, pts: &[[f64; 2]], range: f64) {
        let n = pts.len();
        self.nearest_d2.clear();
        self.nearest_d2.resize(n, f64::INFINITY);
        self.pairs.clear();
        let r2 = range * range;
        if range.is_finite() && n > 8 {
            self.xs.clear();
            self.ys.clear();
            self.xs.extend(pts.iter().map(|p| p[0]));
            self.ys.extend(pts.iter().map(|p| p[1]));
            self.grid.build(&self.xs, &self.ys, range);
            let order = self.grid.order();
            let (pairs, near) = (&mut self.pairs, &mut self.nearest_d2);
            self.grid.for_each_pair(|a, b| {
                let (i, j) = (order[a] as usize, order[b] as usize);
                let d2 = dist2(pts[i], pts[j]);
                near[i] = near[i].min(d2);
                near[j] = near[j].min(d2);
                if d2 <= r2 {
                    pairs.push((i as u32, j as u32));
                }
            });
            // A UAV with nobody within range: its nearest lies farther away.
            for i in 0..n {
                if self.nearest_d2[i] > r2 {
                    self.nearest_d2[i] = (0..n)
                        .filter(|&j| j != i)
                        .map(|j| dist2(pts[i], pts[j]))
                        .fold(f64::INFINITY, f64::min);
                }
            }
        } else {
            for i in 0..n {
                for j in (i + 1)..n {
                    let d2 = dist2(pts[i], pts[j]);
                    self.nearest_d2[i] = self.nearest_d2[i].min(d2);
                    self.nearest_d2[j] = self.nearest_d2[j].min(d2);
                    if d2 <= r2 {
                        self.pairs.push((i as u32, j as u32));
                    }
                }
            }
        }
        // Compressed rows by counting: each unordered pair in both rows, then each
        // (short) row sorted.
        self.start.clear();
        self.start.resize(n + 1, 0);
        for &(i, j) in &self.pairs {
            self.start[i as usize + 1] += 1;
            self.start[j as usize + 1] += 1;
        }
        for a in 0..n {
            self.start[a + 1] += self.start[a];
        }
        self.list.clear();
        self.list.resize(self.start[n], 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..n]);
        for &(i, j) in &self.pairs {
            let (i, j) = (i as usize, j as usize);
            self.list[self.fill[i]] = j as u32;
            self.fill[i] += 1;
            self.list[self.fill[j]] = i as u32;
            self.fill[j] += 1;
        }
        for a in 0..n {
            self.list[self.start[a]..self.start[a + 1]].sort_unstable();
        }
    }

    /// Agents listed.
    pub fn len(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// Whether no agent is listed.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Agent `a`'s neighbours, in increasing order.
    #[inline]
    pub fn of(&self, a: usize) -> &[u32] {
        &self.list[self.start[a]..self.start[a + 1]]
    }
}

#[inline(always)]
fn dist2<const D: usize>(a: [f64; D], b: [f64; D]) -> f64 {
    let mut s = 0.0;
    for k in 0..D {
        let d = a[k] - b[k];
        s += d * d;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(mut s: u64) -> impl FnMut() -> f64 {
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn the_cell_list_finds_exactly_the_pairs_a_double_loop_finds() {
        let mut r = lcg(3);
        let pts: Vec<[f64; 2]> = (0..300).map(|_| [3000.0 * r(), 2000.0 * r()]).collect();
        let mut nb = Neighbours::default();
        for range in [50.0, 180.0, 700.0] {
            nb.build(&pts, range);
            for i in 0..pts.len() {
                let want: Vec<u32> = (0..pts.len())
                    .filter(|&j| j != i && dist2(pts[i], pts[j]) <= range * range)
                    .map(|j| j as u32)
                    .collect();
                assert_eq!(nb.of(i), &want[..], "agent {i}, range {range}");
                let near = (0..pts.len())
                    .filter(|&j| j != i)
                    .map(|j| dist2(pts[i], pts[j]))
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(nb.nearest_d2[i], near);
            }
        }
    }
}
