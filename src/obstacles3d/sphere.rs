//! A sphere, through parry3d's `Ball`.

use super::{check_point3, norm_unit, sub, Projection3, P3};
use crate::error::Result;
use crate::obstacles::check_length;
use parry3d_f64::math::Point;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::Ball;

/// A spherical obstacle `{x : ‖x − center‖ ≤ radius}` (a 3-D radar's danger volume).
#[derive(Debug, Clone)]
pub struct Sphere {
    center: P3,
    radius: f64,
    ball: Ball,
}

impl Sphere {
    /// A sphere; `center` must be finite (key `center`), `radius` finite and > 0
    /// (key `radius`).
    pub fn new(center: P3, radius: f64) -> Result<Self> {
        check_point3("center", center)?;
        check_length("radius", radius)?;
        Ok(Self {
            center,
            radius,
            ball: Ball::new(radius),
        })
    }

    /// The centre, ft.
    pub fn center(&self) -> P3 {
        self.center
    }

    /// The radius, ft.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The nearest point of the sphere's surface, `c + r·(p − c)/‖p − c‖` (parry's
    /// non-solid `Ball` projection in the sphere's frame); at the very centre, where
    /// every surface point is nearest, `c + r·x̂`. ρ = max(‖p − c‖ − r, 0).
    pub fn project(&self, p: P3) -> Projection3 {
        let d = sub(p, self.center);
        let Some((len, u)) = norm_unit(d) else {
            let q = [self.center[0] + self.radius, self.center[1], self.center[2]];
            return Projection3::from_closest(p, q, true, || [1.0, 0.0, 0.0]);
        };
        // parry divides by ‖d‖ computed from ‖d‖², which underflows within ~1e-154 ft
        // of the centre: there the unit vector from `norm_unit` does it instead.
        let local = if len > 1e-100 {
            let pr = self
                .ball
                .project_local_point(&Point::new(d[0], d[1], d[2]), false);
            [pr.point.x, pr.point.y, pr.point.z]
        } else {
            [self.radius * u[0], self.radius * u[1], self.radius * u[2]]
        };
        let q = [
            self.center[0] + local[0],
            self.center[1] + local[1],
            self.center[2] + local[2],
        ];
        Projection3::from_closest(p, q, len <= self.radius, || u)
    }

    /// Axis-aligned bounding box `(c − r, c + r)`.
    pub fn aabb(&self) -> (P3, P3) {
        let (c, r) = (self.center, self.radius);
        (
            [c[0] - r, c[1] - r, c[2] - r],
            [c[0] + r, c[1] + r, c[2] + r],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_and_near_centre_are_finite() {
        // At the centre and 1e-300 and 1e-160 ft from it (whose squares underflow).
        let s = Sphere::new([0.0; 3], 5.0).unwrap();
        for p in [[0.0; 3], [1e-300, 0.0, 0.0], [0.0, -1e-160, 1e-170]] {
            let pr = s.project(p);
            assert!(pr.inside && pr.distance == 0.0);
            let n = pr.normal;
            assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-15);
            assert!((pr.signed_distance(p) + 5.0).abs() < 1e-12, "{p:?}");
        }
        assert!(Sphere::new([0.0; 3], 0.0).is_err());
        assert!(Sphere::new([0.0, f64::NAN, 0.0], 1.0).is_err());
    }
}
