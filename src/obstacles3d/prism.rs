//! A prism: a 2-D obstacle shape extruded between a floor and a ceiling altitude.

use super::{check_interval, norm_unit, Projection3, P3};
use crate::error::Result;
use crate::obstacles::Shape;

/// The airspace volume `{(x, y, z) : (x, y) ∈ footprint, floor ≤ z ≤ ceiling}` over a
/// 2-D [`Shape`] (a circle, a simple polygon, convex or not, or an ellipse).
#[derive(Debug, Clone)]
pub struct Prism {
    footprint: Shape,
    floor: f64,
    ceiling: f64,
}

impl Prism {
    /// A prism over `footprint` (already validated by its own constructor); `floor`
    /// and `ceiling` finite with `ceiling > floor` (keys `floor`, `ceiling`).
    pub fn new(footprint: Shape, floor: f64, ceiling: f64) -> Result<Self> {
        let (floor, ceiling) = check_interval(floor, ceiling)?;
        Ok(Self {
            footprint,
            floor,
            ceiling,
        })
    }

    /// The 2-D footprint.
    pub fn footprint(&self) -> &Shape {
        &self.footprint
    }

    /// The floor (bottom face) altitude, ft.
    pub fn floor(&self) -> f64 {
        self.floor
    }

    /// The ceiling (top face) altitude, ft.
    pub fn ceiling(&self) -> f64 {
        self.ceiling
    }

    /// Exact projection in closed form. The prism is the product A × [floor, ceiling]
    /// of the footprint A and the altitude interval, so:
    ///
    /// - outside, the nearest point is (the nearest point of A, the altitude clamped
    ///   to the interval), and ρ = √(ρ_A² + ρ_z²) with ρ_A the footprint's planar
    ///   distance ([`Shape::project`]) and ρ_z = max(floor − z, z − ceiling, 0);
    /// - inside, the boundary is ∂A × [floor, ceiling] ∪ A × {floor, ceiling}, and the
    ///   nearest of its points is the nearest of: the footprint's nearest outline point
    ///   at the same altitude (depth −[`Shape::signed_distance`]), the point straight
    ///   below on the floor (depth z − floor) and the one straight above on the ceiling
    ///   (depth ceiling − z). On a tie the side wins, then the floor.
    pub fn project(&self, p: P3) -> Projection3 {
        let xy = [p[0], p[1]];
        let pr = self.footprint.project(xy);
        let planar = pr.signed_distance(xy);
        let z = p[2];
        let (below, above) = (z - self.floor, self.ceiling - z);
        let side = [pr.normal[0], pr.normal[1], 0.0];
        if planar > 0.0 || below < 0.0 || above < 0.0 {
            let qxy = if planar > 0.0 { pr.closest } else { xy };
            let q = [qxy[0], qxy[1], z.clamp(self.floor, self.ceiling)];
            // Rounding can only make the offset vanish on the boundary itself, where
            // the face normal is the side's unless the point is past a cap.
            let cap = if below < 0.0 { -1.0 } else { 1.0 };
            let fallback = if planar > 0.0 { side } else { [0.0, 0.0, cap] };
            return Projection3::from_closest(p, q, false, || fallback);
        }
        let depth = -planar;
        let (q, face) = if depth <= below && depth <= above {
            ([pr.closest[0], pr.closest[1], z], side)
        } else if below <= above {
            ([p[0], p[1], self.floor], [0.0, 0.0, -1.0])
        } else {
            ([p[0], p[1], self.ceiling], [0.0, 0.0, 1.0])
        };
        let face = norm_unit(face).map_or([1.0, 0.0, 0.0], |(_, n)| n);
        Projection3::from_closest(p, q, true, || face)
    }

    /// Axis-aligned bounding box: the footprint's box between floor and ceiling.
    pub fn aabb(&self) -> (P3, P3) {
        let (lo, hi) = self.footprint.aabb();
        ([lo[0], lo[1], self.floor], [hi[0], hi[1], self.ceiling])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::{Circle, Polygon};

    #[test]
    fn outside_combines_planar_and_vertical_gaps_inside_takes_the_nearest_face() {
        let sq = Polygon::new(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]).unwrap();
        let pz = Prism::new(Shape::Polygon(sq), 0.0, 20.0).unwrap();
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let pr = pz.project([13.0, 5.0, 24.0]); // 3 out, 4 up
        assert!(!pr.inside && near(pr.distance, 5.0) && pr.closest == [10.0, 5.0, 20.0]);
        assert!(near(pr.normal[0], 0.6) && near(pr.normal[2], 0.8));
        let p = [5.0, 5.0, 2.0]; // inside: 5 from the walls, 2 from the floor
        let pr = pz.project(p);
        assert!(pr.inside && pr.closest == [5.0, 5.0, 0.0] && pr.normal == [0.0, 0.0, -1.0]);
        assert_eq!(pr.signed_distance(p), -2.0);
        let p = [1.0, 5.0, 10.0]; // inside, 1 from the wall x = 0
        let pr = pz.project(p);
        assert!(pr.closest == [0.0, 5.0, 10.0] && pr.normal == [-1.0, 0.0, 0.0]);
        let c = Shape::Circle(Circle::new([0.0, 0.0], 1.0).unwrap());
        assert_eq!(
            Prism::new(c.clone(), 3.0, 2.0)
                .unwrap_err()
                .to_string()
                .split(':')
                .next(),
            Some("ceiling")
        );
        assert!(Prism::new(c, f64::NAN, 2.0).is_err());
    }
}
