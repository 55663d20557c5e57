//! A disc, through parry's `Ball`.

use super::{check_point, Projection, P2};
use crate::error::{positive, Result};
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
        positive("radius", radius)?;
        Ok(Self {
            center,
            radius,
            ball: Ball::new(radius),
            pos: Isometry::translation(center[0], center[1]),
        })
    }

    /// Exact projection on the boundary (parry, non-solid query).
    pub fn project(&self, p: P2) -> Projection {
        let pp = self
            .ball
            .project_point(&self.pos, &Point::new(p[0], p[1]), false);
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        let r = dx.hypot(dy);
        // Outward normal: radial; at the very centre any direction is outward.
        let normal = if r > 0.0 {
            [dx / r, dy / r]
        } else {
            [1.0, 0.0]
        };
        let closest = if r > 0.0 {
            [pp.point.x, pp.point.y]
        } else {
            [self.center[0] + self.radius, self.center[1]]
        };
        Projection {
            closest,
            distance: (r - self.radius).max(0.0),
            inside: pp.is_inside,
            normal,
        }
    }

    /// Distance, 0 inside (parry, solid query).
    pub fn distance(&self, p: P2) -> f64 {
        self.ball
            .distance_to_point(&self.pos, &Point::new(p[0], p[1]), true)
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
}
