//! The closed set of obstacle shapes and what a query returns.

use super::{Circle, Ellipse, Polygon, P2};

/// The answer to a point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// The nearest point of the obstacle's boundary.
    pub closest: P2,
    /// ρ of eq. (32): the distance to the obstacle, 0 on or inside it.
    pub distance: f64,
    /// Whether the query point is on or inside the obstacle.
    pub inside: bool,
    /// The outward unit normal at `closest`: the direction in which the obstacle
    /// pushes a UAV at the query point (always finite, even inside).
    pub normal: P2,
    /// The boundary's radius of curvature at `closest`: the circle's radius, the
    /// ellipse's local radius, 0 at a polygon vertex, infinite on a polygon edge.
    /// It gives the exact rate of turn of `normal`: `ṅ = (I − n·nᵀ)·v/(ρ + R)`.
    pub curvature_radius: f64,
}

impl Projection {
    /// The signed distance of the projected point `p`: ρ outside, minus the distance to
    /// the nearest boundary point inside ([`Shape::signed_distance`] from a projection
    /// already made).
    #[inline]
    pub fn signed_distance(&self, p: P2) -> f64 {
        if self.inside {
            -(p[0] - self.closest[0]).hypot(p[1] - self.closest[1])
        } else {
            self.distance
        }
    }
}

/// One obstacle: a circle, a simple polygon or an ellipse.
#[derive(Debug, Clone)]
pub enum Shape {
    /// A disc (parry `Ball`).
    Circle(Circle),
    /// A simple polygon, split into convex parts when concave.
    Polygon(Polygon),
    /// An ellipse.
    Ellipse(Ellipse),
}

impl Shape {
    /// Exact nearest boundary point, distance and outward normal for `p`.
    pub fn project(&self, p: P2) -> Projection {
        match self {
            Shape::Circle(s) => s.project(p),
            Shape::Polygon(s) => s.project(p),
            Shape::Ellipse(s) => s.project(p),
        }
    }

    /// ρ: distance from `p` to the shape, 0 on or inside.
    pub fn distance(&self, p: P2) -> f64 {
        match self {
            Shape::Circle(s) => s.distance(p),
            Shape::Polygon(s) => s.distance(p),
            Shape::Ellipse(_) => self.project(p).distance,
        }
    }

    /// The signed distance from `p` to the shape: ρ ([`Shape::distance`]) outside, and
    /// inside minus the depth, the distance from `p` to the nearest point of the
    /// boundary (0 on it). A UAV 70 ft inside reads −70 ft.
    ///
    /// It is exact like the projection: the circle's radial gap, the ellipse's Eberly
    /// projection, and for a polygon the nearest point of its outline (a concave one's
    /// convex parts and their internal edges play no part). Outside it is bit for bit
    /// [`Shape::distance`]. Like ρ it is 1-Lipschitz in `p`.
    pub fn signed_distance(&self, p: P2) -> f64 {
        match self {
            Shape::Circle(s) => s.signed_distance(p),
            Shape::Polygon(s) => s.signed_distance(p),
            Shape::Ellipse(s) => s.signed_distance(p),
        }
    }

    /// Whether `p` is on or inside the shape.
    pub fn contains(&self, p: P2) -> bool {
        match self {
            Shape::Circle(s) => s.contains(p),
            Shape::Polygon(s) => s.contains(p),
            Shape::Ellipse(s) => s.contains(p),
        }
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn aabb(&self) -> (P2, P2) {
        match self {
            Shape::Circle(s) => s.aabb(),
            Shape::Polygon(s) => s.aabb(),
            Shape::Ellipse(s) => s.aabb(),
        }
    }

    /// A reference centre: the circle's or ellipse's centre, the polygon's area centroid.
    pub fn center(&self) -> P2 {
        match self {
            Shape::Circle(s) => s.center,
            Shape::Polygon(s) => s.centroid(),
            Shape::Ellipse(s) => s.center,
        }
    }

    /// The same shape moved by `d` (ft).
    pub fn translated(&self, d: P2) -> crate::Result<Shape> {
        let m = |p: P2| [p[0] + d[0], p[1] + d[1]];
        Ok(match self {
            Shape::Circle(s) => Shape::Circle(Circle::new(m(s.center), s.radius)?),
            Shape::Polygon(s) => {
                let v: Vec<P2> = s.vertices().iter().map(|&p| m(p)).collect();
                Shape::Polygon(Polygon::new(&v)?)
            }
            Shape::Ellipse(s) => Shape::Ellipse(Ellipse::new(m(s.center), s.semi_axes, s.angle)?),
        })
    }

    /// r_max of eq. (36): the largest distance from [`Shape::center`] to a point of the shape.
    pub fn r_max(&self) -> f64 {
        match self {
            Shape::Circle(s) => s.radius,
            Shape::Polygon(s) => {
                let c = s.centroid();
                s.vertices()
                    .iter()
                    .map(|v| (v[0] - c[0]).hypot(v[1] - c[1]))
                    .fold(0.0, f64::max)
            }
            Shape::Ellipse(s) => s.semi_axes[0].max(s.semi_axes[1]),
        }
    }
}

#[cfg(test)]
mod projection_tests {
    use super::*;

    #[test]
    fn a_projections_signed_distance_is_the_shapes() {
        // Shape::signed_distance has a closed form per shape (the circle's radial gap,
        // the polygon's outline); the projection's, the nearest boundary point's.
        let shapes = [
            Shape::Circle(Circle::new([0.0, 0.0], 50.0).unwrap()),
            Shape::Ellipse(Ellipse::new([10.0, -5.0], [80.0, 30.0], 0.4).unwrap()),
            Shape::Polygon(
                Polygon::new(&[
                    [0.0, 0.0],
                    [100.0, 0.0],
                    [100.0, 100.0],
                    [50.0, 40.0],
                    [0.0, 100.0],
                ])
                .unwrap(),
            ),
        ];
        for s in &shapes {
            for k in 0..400 {
                let p = [-120.0 + 0.6 * k as f64, -60.0 + 0.37 * k as f64];
                let (a, b) = (s.project(p).signed_distance(p), s.signed_distance(p));
                assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{p:?}: {a} vs {b}");
            }
        }
    }
}
