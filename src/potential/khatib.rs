//! Khatib's obstacle potential, eq. (33):
//! `J_obs,i = ½·η·(1/ρ − 1/ρ0)²` for `ρ ≤ ρ0`, else 0, summed over the obstacles.

use crate::error::{positive, Result};
use crate::obstacles::{ObstacleGrid, Projection, Shape, P2};

/// Below `KHATIB_FLOOR_FRACTION·ρ0` (and on or inside an obstacle) the push keeps the
/// magnitude it has at that distance: large, finite, and along the outward normal.
pub const KHATIB_FLOOR_FRACTION: f64 = 0.01;

/// The parameters of eq. (33) for one obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Khatib {
    /// η, ft³/s (the gradient is a velocity).
    pub eta: f64,
    /// ρ0, the range of influence, ft.
    pub rho0: f64,
}

impl Khatib {
    /// Checks η > 0 and ρ0 > 0.
    pub fn new(eta: f64, rho0: f64) -> Result<Self> {
        positive("eta", eta)?;
        positive("influence", rho0)?;
        Ok(Self { eta, rho0 })
    }

    /// The distance below which the push is capped.
    #[inline]
    pub fn floor(&self) -> f64 {
        KHATIB_FLOOR_FRACTION * self.rho0
    }

    /// `J(ρ)` of eq. (33) (evaluated at the floor below it).
    #[inline]
    pub fn energy(&self, rho: f64) -> f64 {
        if rho > self.rho0 {
            return 0.0;
        }
        let r = rho.max(self.floor());
        let w = 1.0 / r - 1.0 / self.rho0;
        0.5 * self.eta * w * w
    }

    /// `−dJ/dρ = η·(1/ρ − 1/ρ0)/ρ² ≥ 0`: the magnitude of the outward push.
    #[inline]
    pub fn push(&self, rho: f64) -> f64 {
        if rho > self.rho0 {
            return 0.0;
        }
        let r = rho.max(self.floor());
        self.eta * (1.0 / r - 1.0 / self.rho0) / (r * r)
    }

    /// The gradient `∇_x J = −push(ρ)·n̂`, with `n̂` the outward normal at the nearest point.
    #[inline]
    pub fn gradient(&self, pr: &Projection) -> P2 {
        let m = self.push(pr.distance);
        [-m * pr.normal[0], -m * pr.normal[1]]
    }
}

/// A set of obstacles that act through eq. (33), with a broad phase so that each UAV
/// only queries the obstacles within their ρ0.
#[derive(Debug, Clone, Default)]
pub struct ObstacleField {
    shapes: Vec<Shape>,
    params: Vec<Khatib>,
    active: Vec<bool>,
    grid: ObstacleGrid,
}

impl ObstacleField {
    /// A field of obstacles, all active.
    pub fn new(shapes: Vec<Shape>, params: Vec<Khatib>) -> Self {
        let n = shapes.len();
        let mut f = Self {
            shapes,
            params,
            active: vec![true; n],
            grid: ObstacleGrid::default(),
        };
        f.rebuild();
        f
    }

    fn rebuild(&mut self) {
        let boxes: Vec<(P2, P2)> = self
            .shapes
            .iter()
            .zip(&self.params)
            .map(|(s, k)| {
                let (a, b) = s.aabb();
                let r = k.rho0;
                ([a[0] - r, a[1] - r], [b[0] + r, b[1] + r])
            })
            .collect();
        self.grid = ObstacleGrid::new(&boxes);
    }

    /// Number of obstacles, active or not.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Whether there are no obstacles.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The shapes.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Switches obstacle `k` on or off in the potential.
    pub fn set_active(&mut self, k: usize, on: bool) {
        self.active[k] = on;
    }

    /// Replaces the shape of obstacle `k` (a pop-up reshaped into its oval).
    pub fn replace(&mut self, k: usize, shape: Shape) {
        self.shapes[k] = shape;
        self.rebuild();
    }

    /// Adds `∇_x J_obs` at `p` into `g`, and returns the energy at `p`.
    /// `visit(k, projection)` sees every obstacle queried (those within reach).
    #[inline]
    pub fn accumulate(&self, p: P2, g: &mut P2, mut visit: impl FnMut(usize, &Projection)) -> f64 {
        let mut e = 0.0;
        let mut one = |k: usize| {
            if !self.active[k] {
                return;
            }
            let kh = &self.params[k];
            let (lo, hi) = self.shapes[k].aabb();
            // Cheap reject: outside the box inflated by ρ0 means ρ > ρ0.
            if p[0] < lo[0] - kh.rho0
                || p[0] > hi[0] + kh.rho0
                || p[1] < lo[1] - kh.rho0
                || p[1] > hi[1] + kh.rho0
            {
                return;
            }
            let pr = self.shapes[k].project(p);
            visit(k, &pr);
            if pr.distance <= kh.rho0 {
                let d = kh.gradient(&pr);
                g[0] += d[0];
                g[1] += d[1];
                e += kh.energy(pr.distance);
            }
        };
        for &k in self.grid.candidates(p) {
            one(k as usize);
        }
        for &k in self.grid.always() {
            one(k as usize);
        }
        e
    }

    /// `∇_x J_obs` at `p`.
    pub fn gradient_at(&self, p: P2) -> P2 {
        let mut g = [0.0, 0.0];
        self.accumulate(p, &mut g, |_, _| {});
        g
    }

    /// `J_obs` at `p`.
    pub fn energy_at(&self, p: P2) -> f64 {
        let mut g = [0.0, 0.0];
        self.accumulate(p, &mut g, |_, _| {})
    }

    /// `d/dt ∇J_obs` for a UAV at `p` moving with velocity `v`: the Hessian times `v`,
    /// by a central directional difference with a step of `h` ft along `v`.
    pub fn gradient_rate(&self, p: P2, v: P2, h: f64) -> P2 {
        let s = v[0].hypot(v[1]);
        if s == 0.0 || self.is_empty() {
            return [0.0, 0.0];
        }
        let (ux, uy) = (v[0] / s, v[1] / s);
        let gp = self.gradient_at([p[0] + h * ux, p[1] + h * uy]);
        let gm = self.gradient_at([p[0] - h * ux, p[1] - h * uy]);
        let k = s / (2.0 * h);
        [(gp[0] - gm[0]) * k, (gp[1] - gm[1]) * k]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::Circle;

    #[test]
    fn gradient_matches_finite_difference_and_vanishes_beyond_rho0() {
        let f = ObstacleField::new(
            vec![Shape::Circle(Circle::new([0.0, 0.0], 100.0).unwrap())],
            vec![Khatib::new(1e8, 400.0).unwrap()],
        );
        for p in [[250.0, 30.0], [-150.0, -120.0], [0.0, 480.0]] {
            let g = f.gradient_at(p);
            let h = 1e-4;
            let fx = (f.energy_at([p[0] + h, p[1]]) - f.energy_at([p[0] - h, p[1]])) / (2.0 * h);
            let fy = (f.energy_at([p[0], p[1] + h]) - f.energy_at([p[0], p[1] - h])) / (2.0 * h);
            assert!(
                (fx - g[0]).abs() < 1e-6 * (1.0 + g[0].abs()),
                "{fx} vs {}",
                g[0]
            );
            assert!((fy - g[1]).abs() < 1e-6 * (1.0 + g[1].abs()));
        }
        assert_eq!(f.gradient_at([0.0, 501.0]), [0.0, 0.0]);
        let inside = f.gradient_at([10.0, 0.0]);
        assert!(
            inside[0].is_finite() && inside[0] < 0.0,
            "pushes outward: {inside:?}"
        );
    }
}
