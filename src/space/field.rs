//! Khatib's potential (eq. 33) over the 3-D shapes: eqs. (27), (32) and (33) hold for
//! x ∈ Rⁿ, and only ρ and its outward normal come from the shape
//! ([`crate::obstacles3d::Shape3::project`], exact).

use super::vector::{add, norm, scale, sub};
use crate::obstacles3d::{Projection3, Shape3, P3};
use crate::potential::Khatib;

/// How far (ft) the feed-forward's central difference moves a UAV along its velocity.
pub const RATE_STEP_FT: f64 = 0.01;

/// Obstacles that push through eq. (33): each a shape, its η and ρ0, whether it is
/// there yet (a pop-up is not until it appears), and a constant velocity.
#[derive(Debug, Clone, Default)]
pub struct Field3 {
    shapes: Vec<Shape3>,
    params: Vec<Khatib>,
    active: Vec<bool>,
    velocity: Vec<P3>,
    offset: Vec<P3>,
    /// Where each obstacle's current leg of motion starts: `(offset, time)`.
    leg: Vec<(P3, f64)>,
    /// Each shape's bounding box in its own frame (the broad phase).
    boxes: Vec<(P3, P3)>,
}

/// The distance from `p` to the box `(lo, hi)` (0 inside): a lower bound on the distance
/// to anything in the box.
#[inline]
pub fn box_distance(p: P3, (lo, hi): (P3, P3)) -> f64 {
    let d: P3 = std::array::from_fn(|k| (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0));
    norm(d)
}

impl Field3 {
    /// Adds an obstacle (active, at rest); returns its index.
    pub fn push(&mut self, shape: Shape3, params: Khatib) -> usize {
        self.shapes.push(shape);
        self.params.push(params);
        self.active.push(true);
        self.velocity.push([0.0; 3]);
        self.offset.push([0.0; 3]);
        self.leg.push(([0.0; 3], 0.0));
        self.boxes.push(self.shapes[self.shapes.len() - 1].aabb());
        self.shapes.len() - 1
    }

    /// The number of obstacles (active or not).
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// Switches obstacle `k` on or off.
    pub fn set_active(&mut self, k: usize, on: bool) {
        self.active[k] = on;
    }

    /// Whether obstacle `k` acts.
    pub fn is_active(&self, k: usize) -> bool {
        self.active[k]
    }

    /// Gives obstacle `k` the velocity `v`, ft/s, from time `t` on (it keeps the place
    /// its earlier motion took it to).
    pub fn set_velocity(&mut self, k: usize, v: P3, t: f64) {
        let (base, t0) = self.leg[k];
        self.leg[k] = (add(base, scale(t - t0, self.velocity[k])), t);
        self.velocity[k] = v;
    }

    /// Moves every obstacle to where its motion has it at `t`.
    pub fn move_to(&mut self, t: f64) {
        for k in 0..self.len() {
            let (base, t0) = self.leg[k];
            self.offset[k] = add(base, scale(t - t0, self.velocity[k]));
        }
    }

    /// The projection of `p` onto obstacle `k` where it is now.
    pub fn project(&self, k: usize, p: P3) -> Projection3 {
        let o = self.offset[k];
        let mut pr = self.shapes[k].project(sub(p, o));
        pr.closest = add(pr.closest, o);
        pr
    }

    /// Replaces obstacle `k`'s shape (a pop-up reshaped on detection), in its own frame.
    pub fn replace(&mut self, k: usize, shape: Shape3) {
        self.boxes[k] = shape.aabb();
        self.shapes[k] = shape;
    }

    /// A lower bound on the distance from `p` to obstacle `k` where it is now (its
    /// bounding box's distance): 0 does not mean inside.
    pub fn lower_bound(&self, k: usize, p: P3) -> f64 {
        box_distance(sub(p, self.offset[k]), self.boxes[k])
    }

    /// Where obstacle `k` has moved from where it was given, ft.
    pub fn offset(&self, k: usize) -> P3 {
        self.offset[k]
    }

    /// The signed distance from `p` to `shape` carried with obstacle `k` (the threat as
    /// given, where the potential acts on its reshaped form).
    pub fn signed_distance_of(&self, shape: &Shape3, k: usize, p: P3) -> f64 {
        shape.signed_distance(sub(p, self.offset[k]))
    }

    /// The signed distance from `p` to obstacle `k` (negative inside).
    pub fn signed_distance(&self, k: usize, p: P3) -> f64 {
        self.project(k, p).signed_distance(p)
    }

    /// `∇_x Σ_k J_obs,k = −Σ push(ρ_k)·n̂_k` over the active obstacles within ρ0.
    pub fn gradient_at(&self, p: P3) -> P3 {
        self.gradient_moved(p, 0.0)
    }

    /// [`Field3::gradient_at`] with every obstacle moved on by `s` seconds.
    fn gradient_moved(&self, p: P3, s: f64) -> P3 {
        let mut g = [0.0; 3];
        for k in 0..self.len() {
            if !self.active[k] {
                continue;
            }
            let o = add(self.offset[k], scale(s, self.velocity[k]));
            let q = sub(p, o);
            let kh = &self.params[k];
            // The box is no nearer than the shape: beyond ρ0 from it, no push.
            if box_distance(q, self.boxes[k]) > kh.rho0 {
                continue;
            }
            let pr = self.shapes[k].project(q);
            if pr.distance <= kh.rho0 {
                g = sub(g, scale(kh.push(pr.distance), pr.normal));
            }
        }
        g
    }

    /// `d/dt ∇J_obs` for a UAV at `p` moving with `v` (obstacles moving with theirs):
    /// a central difference over ±[`RATE_STEP_FT`] along the velocity. In 3-D the
    /// normal turns with both principal curvatures of the surface; the difference
    /// needs neither (the sphere's closed form checks it in the tests).
    pub fn gradient_rate_at(&self, p: P3, v: P3) -> P3 {
        let speed = norm(v);
        if speed == 0.0 || self.is_empty() {
            return [0.0; 3];
        }
        let h = RATE_STEP_FT / speed;
        let gp = self.gradient_moved(add(p, scale(h, v)), h);
        let gm = self.gradient_moved(sub(p, scale(h, v)), -h);
        std::array::from_fn(|i| (gp[i] - gm[i]) / (2.0 * h))
    }

    /// A bound on the norm of the obstacle part's Hessian at `p` (eq. 19):
    /// `|push′(ρ)| + push(ρ)/ρ` per obstacle within ρ0 (the normal turns at a rate at
    /// most `1/ρ` of the tangential motion outside a convex or concave surface).
    pub fn hessian_bound_at(&self, p: P3) -> f64 {
        let mut b = 0.0;
        for k in 0..self.len() {
            if !self.active[k] {
                continue;
            }
            let kh = &self.params[k];
            if self.lower_bound(k, p) > kh.rho0 {
                continue;
            }
            let pr = self.project(k, p);
            if pr.distance > kh.rho0 {
                continue;
            }
            let rho = pr.distance.max(kh.floor());
            b += kh.push_slope(pr.distance).abs() + kh.push(pr.distance) / rho;
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::dot;

    fn sphere_field() -> Field3 {
        let mut f = Field3::default();
        f.push(
            Shape3::sphere([0.0, 0.0, 1000.0], 500.0).unwrap(),
            Khatib::new(1e9, 400.0).unwrap(),
        );
        f
    }

    #[test]
    fn the_push_is_radial_with_the_khatib_magnitude() {
        let f = sphere_field();
        let p = [300.0, 400.0, 1000.0 + 240.0]; // 700 ft from the centre (ρ = 200)
        let g = f.gradient_at(p);
        let kh = Khatib::new(1e9, 400.0).unwrap();
        let r = norm(sub(p, [0.0, 0.0, 1000.0]));
        let want = kh.eta * (1.0 / (r - 500.0) - 1.0 / 400.0) / (r - 500.0).powi(2);
        assert!((norm(g) - want).abs() < 1e-9 * want);
        // Pointing into the sphere (descent moves away).
        assert!(dot(g, sub(p, [0.0, 0.0, 1000.0])) < 0.0);
        assert_eq!(f.gradient_at([0.0, 0.0, 3000.0]), [0.0; 3]);
    }

    #[test]
    fn the_rate_matches_the_sphere_closed_form() {
        // d/dt(−m(ρ)·n̂) = −m′(ρ)(n̂·v)n̂ − m(ρ)(v − (n̂·v)n̂)/(ρ + R) for a sphere of radius R.
        let f = sphere_field();
        let kh = Khatib::new(1e9, 400.0).unwrap();
        let c = [0.0, 0.0, 1000.0];
        let p = [350.0, -300.0, 1100.0];
        let v = [-120.0, 90.0, 40.0];
        let d = sub(p, c);
        let r = norm(d);
        let n = scale(1.0 / r, d);
        let rho = r - 500.0;
        let vn = dot(n, v);
        let tang = sub(v, scale(vn, n));
        let want = sub(
            scale(-kh.push_slope(rho) * vn, n),
            scale(kh.push(rho) / (rho + 500.0), tang),
        );
        let got = f.gradient_rate_at(p, v);
        for i in 0..3 {
            assert!(
                (got[i] - want[i]).abs() < 1e-6 * norm(want),
                "{got:?} vs {want:?}"
            );
        }
    }
}
