//! Who is within a radius of a point, for radii that differ from query to query: a
//! uniform grid of square cells (a counting sort of the agents by cell), queried by
//! visiting the cells a disc of that radius touches. The grid is kept dense: when the
//! agents spread over more than `4·N + 1024` cells, the cells grow until they fit.

/// A uniform grid over points.
#[derive(Debug, Clone, Default)]
pub struct Buckets {
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    /// `start[c]..start[c + 1]` indexes `items` for cell `c = cy·nx + cx`.
    start: Vec<u32>,
    items: Vec<u32>,
    key: Vec<u32>,
    fill: Vec<u32>,
}

impl Buckets {
    /// Sorts `xs`, `ys` into cells of side at least `cell` (> 0).
    pub fn build(&mut self, xs: &[f64], ys: &[f64], cell: f64) {
        let n = xs.len();
        let fold = |v: &[f64], f: fn(f64, f64) -> f64, s: f64| v.iter().copied().fold(s, f);
        let (x0, x1) = (
            fold(xs, f64::min, f64::INFINITY),
            fold(xs, f64::max, f64::NEG_INFINITY),
        );
        let (y0, y1) = (
            fold(ys, f64::min, f64::INFINITY),
            fold(ys, f64::max, f64::NEG_INFINITY),
        );
        let limit = (4 * n + 1024) as f64;
        // An infinite side is one cell; a side too small for the extent grows.
        let mut c = if cell > 0.0 { cell } else { f64::INFINITY };
        let span = |c: f64| (((x1 - x0) / c).floor() + 1.0) * (((y1 - y0) / c).floor() + 1.0);
        while n > 0 && span(c) > limit {
            c *= 2.0;
        }
        (self.x0, self.y0, self.cell) = (x0, y0, c);
        self.nx = if n == 0 {
            1
        } else {
            ((x1 - x0) / c) as usize + 1
        };
        self.ny = if n == 0 {
            1
        } else {
            ((y1 - y0) / c) as usize + 1
        };
        let cells = self.nx * self.ny;
        let mut key = std::mem::take(&mut self.key);
        key.clear();
        key.extend((0..n).map(|i| self.cell_of(xs[i], ys[i]) as u32));
        self.key = key;
        self.start.clear();
        self.start.resize(cells + 1, 0);
        for &k in &self.key {
            self.start[k as usize + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(n, 0);
        let mut fill = std::mem::take(&mut self.fill);
        fill.clear();
        fill.extend_from_slice(&self.start[..cells]);
        for (i, &k) in self.key.iter().enumerate() {
            self.items[fill[k as usize] as usize] = i as u32;
            fill[k as usize] += 1;
        }
        self.fill = fill;
    }

    fn coords(&self, x: f64, y: f64) -> (usize, usize) {
        let cx = ((x - self.x0) / self.cell).max(0.0) as usize;
        let cy = ((y - self.y0) / self.cell).max(0.0) as usize;
        (cx.min(self.nx - 1), cy.min(self.ny - 1))
    }

    fn cell_of(&self, x: f64, y: f64) -> usize {
        let (cx, cy) = self.coords(x, y);
        cy * self.nx + cx
    }

    /// Calls `f(j)` for every point `j` in a cell that the disc of `radius` about
    /// `(x, y)` touches: a superset of the points within `radius`, cell by cell.
    pub fn around(&self, x: f64, y: f64, radius: f64, mut f: impl FnMut(usize)) {
        if self.items.is_empty() {
            return;
        }
        let k = (radius / self.cell).ceil().min(1e9) as usize;
        let (cx, cy) = self.coords(x, y);
        let (xa, xb) = (cx.saturating_sub(k), (cx + k).min(self.nx - 1));
        let (ya, yb) = (cy.saturating_sub(k), (cy + k).min(self.ny - 1));
        for gy in ya..=yb {
            let row = gy * self.nx;
            let (s, e) = (
                self.start[row + xa] as usize,
                self.start[row + xb + 1] as usize,
            );
            for &j in &self.items[s..e] {
                f(j as usize);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_point_within_the_radius_is_visited() {
        let mut z = 7u64;
        let mut rnd = || {
            z = z
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        let n = 500;
        let xs: Vec<f64> = (0..n).map(|_| 3000.0 * rnd()).collect();
        let ys: Vec<f64> = (0..n).map(|_| 800.0 * rnd()).collect();
        for &cell in &[37.0, 250.0, 1e-3] {
            let mut g = Buckets::default();
            g.build(&xs, &ys, cell);
            for q in 0..40 {
                let r = 400.0 * rnd();
                let mut seen = vec![false; n];
                g.around(xs[q], ys[q], r, |j| seen[j] = true);
                for j in 0..n {
                    let d = (xs[j] - xs[q]).hypot(ys[j] - ys[q]);
                    assert!(d > r || seen[j], "cell {cell}: {j} at {d} missed (r {r})");
                }
            }
        }
    }
}
