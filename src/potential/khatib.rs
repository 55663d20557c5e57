//! Khatib's obstacle potential, eq. (33):
//! `J_obs,i = ½·η·(1/ρ − 1/ρ0)²` for `ρ ≤ ρ0`, else 0, summed over the obstacles.

use crate::error::{positive, Error, Result};
use crate::obstacles::{ObstacleGrid, Projection, Shape, P2};
use std::sync::OnceLock;

/// Below `KHATIB_FLOOR_FRACTION·ρ0` (and on or inside an obstacle) the push keeps the
/// magnitude it has at that distance: large, finite, and along the outward normal.
pub const KHATIB_FLOOR_FRACTION: f64 = 0.01;

/// The shortest range of influence ρ0, ft (1/ρ⁴ at 1 % of it is 1e20).
pub const MIN_INFLUENCE: f64 = 1e-3;

/// The largest η, ft³/s (a million times the tactical field's 1e9).
pub const MAX_ETA: f64 = 1e15;

/// The parameters of eq. (33) for one obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Khatib {
    /// η, ft³/s (the gradient is a velocity).
    pub eta: f64,
    /// ρ0, the range of influence, ft.
    pub rho0: f64,
}

impl Khatib {
    /// Checks `0 < η ≤ MAX_ETA` and `MIN_INFLUENCE ≤ ρ0 ≤ 1e12`: within them every
    /// push, slope and energy is finite (ρ is floored at 1 % of ρ0), so no input makes a
    /// control NaN halfway through a run.
    pub fn new(eta: f64, rho0: f64) -> Result<Self> {
        positive("eta", eta)?;
        positive("influence", rho0)?;
        if eta > MAX_ETA {
            return Err(Error::invalid(
                "eta",
                format!("must be ≤ {MAX_ETA:e}, got {eta:e}"),
            ));
        }
        if !(MIN_INFLUENCE..=1e12).contains(&rho0) {
            return Err(Error::invalid(
                "influence",
                format!("must be within [{MIN_INFLUENCE}, 1e12] ft, got {rho0:e}"),
            ));
        }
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

    /// `d push/dρ`: `−η·(1/ρ⁴ + 2·(1/ρ − 1/ρ0)/ρ³)` on `[floor, ρ0]`, 0 elsewhere.
    #[inline]
    pub fn push_slope(&self, rho: f64) -> f64 {
        if rho > self.rho0 || rho < self.floor() {
            return 0.0;
        }
        let w = 1.0 / rho - 1.0 / self.rho0;
        -self.eta * (1.0 / rho.powi(4) + 2.0 * w / rho.powi(3))
    }

    /// The exact `d/dt ∇_x J` for a UAV moving with `v`:
    /// `−push'(ρ)·(n̂·v)·n̂ − push(ρ)·ṅ`, with `ṅ = (v − (n̂·v)·n̂)/(ρ + R)` and `R`
    /// the boundary's radius of curvature at the nearest point. Inside an obstacle, at
    /// depth `d`, the push is held at its floor value and only its direction turns,
    /// with `ṅ = (v − (n̂·v)·n̂)/(R − d)`.
    #[inline]
    pub fn gradient_rate(&self, pr: &Projection, p: P2, v: P2) -> P2 {
        if pr.distance > self.rho0 {
            return [0.0, 0.0];
        }
        let n = pr.normal;
        let vn = n[0] * v[0] + n[1] * v[1];
        let rho = if pr.inside { 0.0 } else { pr.distance };
        let m = self.push(rho);
        let ms = if pr.inside { 0.0 } else { self.push_slope(rho) };
        let denom = if pr.inside {
            let depth = (pr.closest[0] - p[0]).hypot(pr.closest[1] - p[1]);
            let d = pr.curvature_radius - depth;
            // Keep it finite at a centre of curvature (a collision anyway).
            if d.abs() < self.floor() {
                self.floor().copysign(d)
            } else {
                d
            }
        } else {
            rho.max(self.floor()) + pr.curvature_radius
        };
        let (tx, ty) = (v[0] - vn * n[0], v[1] - vn * n[1]);
        let k = if denom.is_finite() { m / denom } else { 0.0 };
        [-ms * vn * n[0] - k * tx, -ms * vn * n[1] - k * ty]
    }

    /// `(gradient(pr), gradient_rate(pr, p, v))` in one evaluation: the push, its slope
    /// and `1/ρ0` are formed once (the same operations, so the same bits; tested).
    #[inline]
    pub fn gradient_and_rate(&self, pr: &Projection, p: P2, v: P2) -> (P2, P2) {
        if pr.distance > self.rho0 {
            return ([0.0, 0.0], [0.0, 0.0]);
        }
        let inv0 = 1.0 / self.rho0;
        let floor = self.floor();
        let push = |rho: f64| {
            let r = rho.max(floor);
            self.eta * (1.0 / r - inv0) / (r * r)
        };
        let n = pr.normal;
        let m_g = push(pr.distance);
        let g = [-m_g * n[0], -m_g * n[1]];
        let vn = n[0] * v[0] + n[1] * v[1];
        let (m, ms, denom) = if pr.inside {
            let depth = (pr.closest[0] - p[0]).hypot(pr.closest[1] - p[1]);
            let d = pr.curvature_radius - depth;
            let d = if d.abs() < floor {
                floor.copysign(d)
            } else {
                d
            };
            (push(0.0), 0.0, d)
        } else {
            let rho = pr.distance;
            let ms = if rho < floor {
                0.0
            } else {
                let w = 1.0 / rho - inv0;
                -self.eta * (1.0 / rho.powi(4) + 2.0 * w / rho.powi(3))
            };
            (m_g, ms, rho.max(floor) + pr.curvature_radius)
        };
        let (tx, ty) = (v[0] - vn * n[0], v[1] - vn * n[1]);
        let k = if denom.is_finite() { m / denom } else { 0.0 };
        (g, [-ms * vn * n[0] - k * tx, -ms * vn * n[1] - k * ty])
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
    /// The broad phase, built on the first query after a change (so that adding n
    /// obstacles one by one costs O(n) in all, not a rebuild per add: issue 23).
    broad: OnceLock<Broad>,
    /// Each shape's box inflated by its ρ0, for a cheap reject (in the shape's own frame).
    reach: Vec<(P2, P2)>,
    /// Where each obstacle is now: its shape translated by `offset` (ft), moving with
    /// `velocity` (ft/s). A moving obstacle is left out of the grid and checked for
    /// every query, against its translated box.
    offset: Vec<P2>,
    velocity: Vec<P2>,
    moving: Vec<bool>,
}

/// The grid of the obstacles at rest, and the moving ones (checked for every query),
/// in increasing index order. A function of `reach` and `moving` alone, so building it
/// late gives the same candidates, in the same order, as building it at every change.
#[derive(Debug, Clone, Default)]
struct Broad {
    grid: ObstacleGrid,
    moving_ids: Vec<u32>,
}

/// A shape's box inflated by its ρ0.
fn reach_of(s: &Shape, k: &Khatib) -> (P2, P2) {
    let (a, b) = s.aabb();
    let r = k.rho0;
    ([a[0] - r, a[1] - r], [b[0] + r, b[1] + r])
}

impl ObstacleField {
    /// A field of obstacles, all active.
    pub fn new(shapes: Vec<Shape>, params: Vec<Khatib>) -> Self {
        let n = shapes.len();
        let mut f = Self {
            shapes,
            params,
            active: vec![true; n],
            broad: OnceLock::new(),
            reach: Vec::new(),
            offset: vec![[0.0; 2]; n],
            velocity: vec![[0.0; 2]; n],
            moving: vec![false; n],
        };
        f.reach = f
            .shapes
            .iter()
            .zip(&f.params)
            .map(|(s, k)| reach_of(s, k))
            .collect();
        f
    }

    /// The broad phase must be rebuilt before the next query.
    fn invalidate(&mut self) {
        self.broad = OnceLock::new();
    }

    /// The broad phase as the field is now (built here after a change).
    #[inline]
    fn broad(&self) -> &Broad {
        self.broad.get_or_init(|| Broad {
            grid: ObstacleGrid::new(&self.reach),
            moving_ids: (0..self.shapes.len() as u32)
                .filter(|&k| self.moving[k as usize])
                .collect(),
        })
    }

    /// Adds an obstacle (active, at rest where its shape is); returns its index.
    pub fn push(&mut self, shape: Shape, params: Khatib) -> usize {
        self.reach.push(reach_of(&shape, &params));
        self.shapes.push(shape);
        self.params.push(params);
        self.active.push(true);
        self.offset.push([0.0; 2]);
        self.velocity.push([0.0; 2]);
        self.moving.push(false);
        self.invalidate();
        self.shapes.len() - 1
    }

    /// Places obstacle `k` at its shape translated by `offset`, moving with `velocity`.
    /// The first call for an obstacle takes it out of the grid (a moving obstacle is
    /// checked for every query).
    pub fn set_motion(&mut self, k: usize, offset: P2, velocity: P2) {
        self.offset[k] = offset;
        self.velocity[k] = velocity;
        if !self.moving[k] {
            self.moving[k] = true;
            self.invalidate();
        }
    }

    /// Obstacle `k`'s velocity, ft/s.
    pub fn velocity(&self, k: usize) -> P2 {
        self.velocity[k]
    }

    /// The projection of `p` on obstacle `k` where it is now (the nearest point in the
    /// world frame).
    pub fn project_at(&self, k: usize, p: P2) -> Projection {
        let o = self.offset[k];
        let mut pr = self.shapes[k].project([p[0] - o[0], p[1] - o[1]]);
        pr.closest = [pr.closest[0] + o[0], pr.closest[1] + o[1]];
        pr
    }

    /// A lower bound on the distance from `p` to obstacle `k` where it is now: the
    /// distance to its bounding box (0 inside the box).
    pub fn box_distance(&self, k: usize, p: P2) -> f64 {
        let o = self.offset[k];
        // The shape's box is its reach box less ρ0 on every side.
        let (r, (lo, hi)) = (self.params[k].rho0, self.reach[k]);
        let (lo, hi) = ([lo[0] + r, lo[1] + r], [hi[0] - r, hi[1] - r]);
        let q = [p[0] - o[0], p[1] - o[1]];
        let dx = (lo[0] - q[0]).max(q[0] - hi[0]).max(0.0);
        let dy = (lo[1] - q[1]).max(q[1] - hi[1]).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }

    /// The translation of obstacle `k` from its shape's own position, ft.
    pub fn offset(&self, k: usize) -> P2 {
        self.offset[k]
    }

    /// Whether obstacle `k` acts in the potential.
    pub fn is_active(&self, k: usize) -> bool {
        self.active[k]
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
        self.reach[k] = reach_of(&shape, &self.params[k]);
        self.shapes[k] = shape;
        self.invalidate();
    }

    /// Adds `∇_x J_obs` at `p` into `g`, and returns the energy at `p`.
    /// `visit(k, projection)` sees every obstacle queried (those within reach).
    #[inline]
    pub fn accumulate(&self, p: P2, g: &mut P2, mut visit: impl FnMut(usize, &Projection)) -> f64 {
        let mut e = 0.0;
        self.near(p, |k, kh, pr| {
            visit(k, pr);
            if pr.distance <= kh.rho0 {
                let d = kh.gradient(pr);
                g[0] += d[0];
                g[1] += d[1];
                e += kh.energy(pr.distance);
            }
        });
        e
    }

    /// Calls `f` with the projection of `p` on every active obstacle whose box,
    /// inflated by its ρ0, contains `p` (the broad phase, then a cheap box reject).
    #[inline(always)]
    fn near(&self, p: P2, mut f: impl FnMut(usize, &Khatib, &Projection)) {
        let mut one = |k: usize, q: P2| {
            if !self.active[k] {
                return;
            }
            // Cheap reject: outside the box inflated by ρ0 means ρ > ρ0.
            let (lo, hi) = self.reach[k];
            if q[0] < lo[0] || q[0] > hi[0] || q[1] < lo[1] || q[1] > hi[1] {
                return;
            }
            f(k, &self.params[k], &self.shapes[k].project(q));
        };
        let broad = self.broad();
        for &k in broad.grid.candidates(p) {
            if !self.moving[k as usize] {
                one(k as usize, p);
            }
        }
        for &k in broad.grid.always() {
            if !self.moving[k as usize] {
                one(k as usize, p);
            }
        }
        for &k in &broad.moving_ids {
            // In the obstacle's own frame; the nearest point goes back to the world.
            let k = k as usize;
            let o = self.offset[k];
            let q = [p[0] - o[0], p[1] - o[1]];
            let (lo, hi) = self.reach[k];
            let out = q[0] < lo[0] || q[0] > hi[0] || q[1] < lo[1] || q[1] > hi[1];
            if self.active[k] && !out {
                let mut pr = self.shapes[k].project(q);
                pr.closest = [pr.closest[0] + o[0], pr.closest[1] + o[1]];
                f(k, &self.params[k], &pr);
            }
        }
    }

    /// A bound on the norm of the Hessian of `J_obs` at `p` (the obstacle part of β in
    /// eq. 19): per obstacle within reach, `max(|push'(ρ)|, push(ρ)/(ρ + R))`, the
    /// Hessian's eigenvalues along and across the normal, summed.
    pub fn hessian_bound_at(&self, p: P2) -> f64 {
        let mut b = 0.0;
        self.near(p, |_, kh, pr| {
            if pr.distance <= kh.rho0 {
                let rho = if pr.inside { 0.0 } else { pr.distance };
                let across = kh.push(rho) / (rho.max(kh.floor()) + pr.curvature_radius);
                let across = if across.is_finite() { across } else { 0.0 };
                b += kh.push_slope(rho).abs().max(across);
            }
        });
        b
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

    /// Adds `∇J_obs` at `p` into `g` and its exact time derivative for velocity `v`
    /// into `gd` ([`Khatib::gradient_rate`]), in one pass over the nearby obstacles.
    #[inline]
    pub fn accumulate_with_rate(
        &self,
        p: P2,
        v: P2,
        g: &mut P2,
        gd: &mut P2,
        mut visit: impl FnMut(usize, &Projection),
    ) {
        self.near(p, |k, kh, pr| {
            visit(k, pr);
            if pr.distance <= kh.rho0 {
                // J depends on p − o(t): its rate follows the relative velocity.
                let w = self.velocity[k];
                let (d, r) = kh.gradient_and_rate(pr, p, [v[0] - w[0], v[1] - w[1]]);
                g[0] += d[0];
                g[1] += d[1];
                gd[0] += r[0];
                gd[1] += r[1];
            }
        });
    }

    /// Adds `∇J_obs` at `p` into `g`, counting only the obstacles within `range` of
    /// `p` (a UAV that senses no farther), and with `gd`, their exact rate for
    /// velocity `v` into it.
    #[inline]
    pub fn accumulate_within(&self, p: P2, v: P2, range: f64, g: &mut P2, gd: Option<&mut P2>) {
        let mut rate = [0.0, 0.0];
        let with_rate = gd.is_some();
        self.near(p, |k, kh, pr| {
            if pr.distance <= kh.rho0 && pr.distance <= range {
                let d = kh.gradient(pr);
                g[0] += d[0];
                g[1] += d[1];
                if with_rate {
                    let w = self.velocity[k];
                    let r = kh.gradient_rate(pr, p, [v[0] - w[0], v[1] - w[1]]);
                    rate[0] += r[0];
                    rate[1] += r[1];
                }
            }
        });
        if let Some(gd) = gd {
            gd[0] += rate[0];
            gd[1] += rate[1];
        }
    }

    /// `d/dt ∇J_obs` for a UAV at `p` moving with velocity `v`: the Hessian times `v`,
    /// by a central directional difference with a step of `h` ft along `v` (a check
    /// on [`ObstacleField::accumulate_with_rate`]).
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
    use crate::obstacles::{Circle, Ellipse, Polygon};

    /// Guards the bounds of `Khatib::new`: within them the push, its slope and the
    /// energy are finite at every distance (the floor is where they peak); outside them
    /// a named error (ρ0 = 1e-160 once made a control NaN halfway through a run).
    #[test]
    fn within_the_bounds_every_term_is_finite() {
        for (eta, rho0) in [
            (MAX_ETA, MIN_INFLUENCE),
            (MAX_ETA, 1e12),
            (1e-300, MIN_INFLUENCE),
        ] {
            let k = Khatib::new(eta, rho0).unwrap();
            for rho in [0.0, 1e-300, k.floor(), 0.5 * rho0, rho0] {
                for v in [k.push(rho), k.push_slope(rho), k.energy(rho)] {
                    assert!(v.is_finite(), "η {eta:e}, ρ0 {rho0:e}, ρ {rho:e}: {v}");
                }
            }
        }
        assert!(Khatib::new(1e9, 1e-160).is_err());
        assert!(Khatib::new(1e9, 2e12).is_err());
        assert!(Khatib::new(1e300, 400.0).is_err());
    }

    /// Guards the fused evaluation of the hot loop: it must give `gradient` and
    /// `gradient_rate`'s bits, outside, at and below the floor, beyond ρ0 and inside.
    #[test]
    fn gradient_and_rate_is_the_two_calls_bit_for_bit() {
        let kh = Khatib::new(1e8, 400.0).unwrap();
        let shapes = [
            Shape::Circle(Circle::new([0.0, 0.0], 60.0).unwrap()),
            Shape::Ellipse(Ellipse::new([10.0, -5.0], [90.0, 40.0], 0.4).unwrap()),
        ];
        let mut unit = crate::testing::uniform(0x853c_49e6_748f_ea9b_u64);
        let bits = |v: P2| v.map(f64::to_bits);
        for shape in &shapes {
            for k in 0..4000 {
                let reach = [30.0, 65.0, 70.0, 500.0][k % 4];
                let p = [(unit() - 0.5) * 2.0 * reach, (unit() - 0.5) * 2.0 * reach];
                let v = [(unit() - 0.5) * 600.0, (unit() - 0.5) * 600.0];
                let pr = shape.project(p);
                let (g, r) = kh.gradient_and_rate(&pr, p, v);
                let want_g = if pr.distance <= kh.rho0 {
                    kh.gradient(&pr)
                } else {
                    [0.0; 2]
                };
                assert_eq!(bits(g), bits(want_g), "{p:?}");
                assert_eq!(bits(r), bits(kh.gradient_rate(&pr, p, v)), "{p:?}");
            }
        }
    }

    #[test]
    fn exact_rate_matches_a_finite_difference_for_every_shape() {
        let shapes = vec![
            Shape::Circle(Circle::new([0.0, 0.0], 300.0).unwrap()),
            Shape::Ellipse(Ellipse::new([3000.0, 0.0], [600.0, 200.0], 0.4).unwrap()),
            Shape::Polygon(
                Polygon::new(&[
                    [6000.0, 0.0],
                    [7000.0, 0.0],
                    [7000.0, 1000.0],
                    [6500.0, 400.0],
                    [6000.0, 1000.0],
                ])
                .unwrap(),
            ),
        ];
        let k = Khatib::new(1e8, 400.0).unwrap();
        let n = shapes.len();
        let f = ObstacleField::new(shapes, vec![k; n]);
        // Points near each shape: outside a circle, an ellipse flank and tip, a polygon
        // edge and a polygon vertex (the notch apex at (6500, 400) and a corner).
        let pts = [
            [250.0, 250.0],
            [-120.0, -330.0],
            [100.0, 50.0],
            [3100.0, 390.0],
            [3700.0, 300.0],
            [6500.0, -150.0],
            [7150.0, 1120.0],
            [6580.0, 700.0],
        ];
        let v = [170.0, -95.0];
        for p in pts {
            let (mut g, mut gd) = ([0.0; 2], [0.0; 2]);
            f.accumulate_with_rate(p, v, &mut g, &mut gd, |_, _| {});
            let fd = f.gradient_rate(p, v, 1e-4);
            let scale = fd[0].hypot(fd[1]).max(1e-9);
            assert!(scale > 1e-6, "{p:?} should be within reach");
            assert!(gd[0].is_finite() && gd[1].is_finite());
            for c in 0..2 {
                assert!(
                    (gd[c] - fd[c]).abs() < 1e-5 * scale,
                    "{p:?}[{c}]: exact {} vs fd {}",
                    gd[c],
                    fd[c]
                );
            }
        }
    }

    /// Issue 23: the broad phase is built on the first query after a change, not at
    /// every push; a field grown by pushes (queried between them, some obstacles set
    /// moving) answers bit for bit as one built at once.
    #[test]
    fn pushed_field_answers_bit_for_bit_as_one_built_at_once() {
        let circle = |i: usize| {
            let (x, y) = ((i % 7) as f64 * 90.0, (i / 7) as f64 * 90.0);
            Shape::Circle(Circle::new([x, y], 20.0 + i as f64).unwrap())
        };
        let k = Khatib::new(1e7, 150.0).unwrap();
        let n = 40;
        let mut grown = ObstacleField::new(vec![], vec![]);
        let probes: Vec<P2> = (0..200)
            .map(|j| [(j * 37 % 700) as f64 - 50.0, (j * 53 % 600) as f64 - 50.0])
            .collect();
        for (i, &p) in probes.iter().enumerate().take(n) {
            assert_eq!(grown.push(circle(i), k), i);
            if i % 5 == 0 {
                grown.set_motion(i, [3.0, -2.0], [1.0, 0.5]);
            }
            let _ = grown.gradient_at(p);
        }
        let mut whole = ObstacleField::new((0..n).map(circle).collect(), vec![k; n]);
        for i in (0..n).step_by(5) {
            whole.set_motion(i, [3.0, -2.0], [1.0, 0.5]);
        }
        for &p in &probes {
            let (a, b) = (grown.gradient_at(p), whole.gradient_at(p));
            assert_eq!(a[0].to_bits(), b[0].to_bits(), "{p:?}");
            assert_eq!(a[1].to_bits(), b[1].to_bits(), "{p:?}");
            assert_eq!(grown.energy_at(p).to_bits(), whole.energy_at(p).to_bits());
        }
    }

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
        assert_eq!(f.gradient_at([0.0, 501.0]), [0.0, 0.0]);
        let inside = f.gradient_at([10.0, 0.0]);
        assert!(
            inside[0].is_finite() && inside[0] < 0.0,
            "pushes outward: {inside:?}"
        );
    }
}
