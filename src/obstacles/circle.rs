//! A disc, through parry's `Ball`.

use super::{check_length, check_point, Projection, P2};
use crate::error::Result;
use parry2d_f64::math::{Isometry, Point};
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::Ball;

/// A circular obstacle: a radar's critical area, or a pop-up threat.
#[derive(Debug, Clone)]
pub struct Circle {
    /// Centre, ft.
    pub center: P2,
    /// Radius, ft.
    pub radius: f64,
    ball: Ball,
    pos: Isometry<f64>,
}

impl Circle {
    /// A circle; the radius must be finite and > 0.
    pub fn new(center: P2, radius: f64) -> Result<Self> {
        check_point("center", center)?;
        check_length("radius", radius)?;
        Ok(Self {
            center,
            radius,
            ball: Ball::new(radius),
            pos: Isometry::translation(center[0], center[1]),
        })
    }

    /// Exact projection on the boundary. This is parry's `Ball` projection written out
    /// (the hot loop calls it for every UAV near a circle; a test checks it against
    /// parry's non-solid `project_point`).
    pub fn project(&self, p: P2) -> Projection {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let r2 = dx * dx + dy * dy;
        // Offsets a hair from the centre lose precision when squared (or are subnormal):
        // normalise a scaled copy there. The common case stays a plain sqrt.
        let (r, normal) = if r2 > 1e-200 {
            let r = r2.sqrt();
            (r, [dx / r, dy / r])
        } else if dx != 0.0 || dy != 0.0 {
            let k = 2f64.powi(600);
            let (sx, sy) = (dx * k, dy * k);
            let s = sx.hypot(sy);
            (dx.hypot(dy), [sx / s, sy / s])
        } else {
            // At the very centre any direction is outward.
            (0.0, [1.0, 0.0])
        };
        let closest = if r > 0.0 {
            [
                self.center[0] + self.radius * normal[0],
                self.center[1] + self.radius * normal[1],
            ]
        } else {
            [self.center[0] + self.radius, self.center[1]]
        };
        Projection {
            closest,
            distance: (r - self.radius).max(0.0),
            inside: r <= self.radius,
            normal,
            curvature_radius: self.radius,
        }
    }

    /// Distance, 0 inside (parry, solid query).
    pub fn distance(&self, p: P2) -> f64 {
        self.ball
            .distance_to_point(&self.pos, &Point::new(p[0], p[1]), true)
    }

    /// Signed distance: [`Circle::distance`] outside, `‖p − c‖ − r` (≤ 0) on or inside.
    pub fn signed_distance(&self, p: P2) -> f64 {
        let d = self.distance(p);
        if d > 0.0 {
            return d;
        }
        // `+ 0.0` turns a −0 on the boundary into 0.
        ((p[0] - self.center[0]).hypot(p[1] - self.center[1]) - self.radius).min(0.0) + 0.0
    }

    /// Point-in-disc (closed).
    pub fn contains(&self, p: P2) -> bool {
        self.ball.contains_point(&self.pos, &Point::new(p[0], p[1]))
    }

    /// Bounding box.
    pub fn aabb(&self) -> (P2, P2) {
        let r = self.radius;
        (
            [self.center[0] - r, self.center[1] - r],
            [self.center[0] + r, self.center[1] + r],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_projection_equals_parrys() {
        let c = Circle::new([10.0, -5.0], 3.0).unwrap();
        for p in [[14.0, -1.0], [10.5, -5.2], [-30.0, 7.0], [13.0, -5.0]] {
            let ours = c.project(p);
            let pp = c.ball.project_point(&c.pos, &Point::new(p[0], p[1]), false);
            assert!(
                (ours.closest[0] - pp.point.x).abs() < 1e-12
                    && (ours.closest[1] - pp.point.y).abs() < 1e-12
            );
            assert_eq!(ours.inside, pp.is_inside || ours.distance == 0.0);
            assert!((ours.distance - c.distance(p)).abs() < 1e-12);
        }
    }

    #[test]
    fn distance_is_radial_gap() {
        let c = Circle::new([10.0, -5.0], 3.0).unwrap();
        assert!((c.distance([10.0, 5.0]) - 7.0).abs() < 1e-12);
        assert_eq!(c.distance([11.0, -5.0]), 0.0);
        let pr = c.project([11.0, -5.0]);
        assert!(pr.inside);
        assert!((pr.closest[0] - 13.0).abs() < 1e-12 && pr.normal == [1.0, 0.0]);
        assert!(Circle::new([0.0, 0.0], 0.0).is_err());
        assert!(Circle::new([f64::NAN, 0.0], 1.0).is_err());
    }

    #[test]
    fn signed_distance_is_the_radial_gap_inside_and_out() {
        // Closed form: ‖p − c‖ − r, so the centre reads −r and the boundary 0.
        let c = Circle::new([10.0, -5.0], 3.0).unwrap();
        assert_eq!(c.signed_distance([10.0, -5.0]), -3.0);
        assert!((c.signed_distance([11.0, -5.0]) + 2.0).abs() < 1e-12);
        assert!((c.signed_distance([10.0 + 0.6, -5.0 - 0.8]) + 2.0).abs() < 1e-12);
        let on = c.signed_distance([13.0, -5.0]);
        assert!(on == 0.0 && on.is_sign_positive());
        for p in [[14.0, -1.0], [-30.0, 7.0], [13.5, -5.0]] {
            assert_eq!(c.signed_distance(p).to_bits(), c.distance(p).to_bits());
        }
    }
}
