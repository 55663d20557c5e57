//! A uniform-grid broad phase: which obstacles can be within `reach` of a point.

use super::P2;

/// Obstacle AABBs, inflated by each obstacle's reach, binned into square cells.
/// A lookup returns the candidates in increasing index order, so sums over them are
/// deterministic.
#[derive(Debug, Clone, Default)]
pub struct ObstacleGrid {
    origin: P2,
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    /// Obstacles too large to bin (always checked).
    always: Vec<u32>,
    empty: Vec<u32>,
}

const MAX_CELLS: usize = 1 << 20;

impl ObstacleGrid {
    /// Builds the grid from `(aabb_min, aabb_max)` boxes already inflated by their reach.
    pub fn new(boxes: &[(P2, P2)]) -> Self {
        if boxes.is_empty() {
            return Self::default();
        }
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        let mut sizes: Vec<f64> = Vec::with_capacity(boxes.len());
        for (a, b) in boxes {
            for k in 0..2 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
            sizes.push((b[0] - a[0]).max(b[1] - a[1]));
        }
        sizes.sort_by(f64::total_cmp);
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
        // Cells about the size of a typical inflated obstacle, and not too many of them.
        let mut cell = sizes[sizes.len() / 2].max(span / 1024.0).max(1e-6);
        let (mut nx, mut ny);
        loop {
            nx = ((hi[0] - lo[0]) / cell).floor() as usize + 1;
            ny = ((hi[1] - lo[1]) / cell).floor() as usize + 1;
            if nx.saturating_mul(ny) <= MAX_CELLS {
                break;
            }
            cell *= 2.0;
        }
        let mut counts = vec![0u32; nx * ny + 1];
        let mut always = Vec::new();
        let mut ranges = Vec::with_capacity(boxes.len());
        for (i, (a, b)) in boxes.iter().enumerate() {
            let (i0, j0) = Self::cell_of(lo, cell, nx, ny, *a);
            let (i1, j1) = Self::cell_of(lo, cell, nx, ny, *b);
            if (i1 - i0 + 1) * (j1 - j0 + 1) > 4096 {
                always.push(i as u32);
                ranges.push(None);
                continue;
            }
            for j in j0..=j1 {
                for ii in i0..=i1 {
                    counts[j * nx + ii] += 1;
                }
            }
            ranges.push(Some((i0, j0, i1, j1)));
        }
        let mut start = vec![0u32; nx * ny + 1];
        for c in 0..nx * ny {
            start[c + 1] = start[c] + counts[c];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; start[nx * ny] as usize];
        for (i, r) in ranges.iter().enumerate() {
            if let Some((i0, j0, i1, j1)) = *r {
                for j in j0..=j1 {
                    for ii in i0..=i1 {
                        let c = j * nx + ii;
                        items[fill[c] as usize] = i as u32;
                        fill[c] += 1;
                    }
                }
            }
        }
        Self {
            origin: lo,
            cell,
            nx,
            ny,
            start,
            items,
            always,
            empty: Vec::new(),
        }
    }

    fn cell_of(lo: P2, cell: f64, nx: usize, ny: usize, p: P2) -> (usize, usize) {
        let fx = ((p[0] - lo[0]) / cell).floor();
        let fy = ((p[1] - lo[1]) / cell).floor();
        let i = if fx.is_finite() {
            fx.clamp(0.0, (nx - 1) as f64) as usize
        } else {
            0
        };
        let j = if fy.is_finite() {
            fy.clamp(0.0, (ny - 1) as f64) as usize
        } else {
            0
        };
        (i, j)
    }

    /// Obstacles whose inflated box may contain `p` (binned ones), in increasing order.
    /// Also check [`ObstacleGrid::always`].
    #[inline]
    pub fn candidates(&self, p: P2) -> &[u32] {
        if self.nx == 0 {
            return &self.empty;
        }
        let inside = p[0] >= self.origin[0]
            && p[1] >= self.origin[1]
            && p[0] <= self.origin[0] + self.cell * self.nx as f64
            && p[1] <= self.origin[1] + self.cell * self.ny as f64;
        if !inside {
            return &self.empty;
        }
        let (i, j) = Self::cell_of(self.origin, self.cell, self.nx, self.ny, p);
        let c = j * self.nx + i;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// Obstacles that are too large to bin, checked for every point.
    #[inline]
    pub fn always(&self) -> &[u32] {
        &self.always
    }
}
