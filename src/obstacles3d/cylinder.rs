//! A vertical cylinder, through parry3d's `Cylinder`.

use super::{check_interval, Projection3, P3};
use crate::error::Result;
use crate::obstacles::{check_length, check_point, P2};
use parry3d_f64::math::Point;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::Cylinder as ParryCylinder;

/// A solid vertical cylinder `{x : ‖(x, y) − axis‖ ≤ radius, floor ≤ z ≤ ceiling}`.
///
/// It is placed by its axis `(x, y)` and its floor and ceiling altitudes, like a
/// [`Prism`](super::Prism), so that no altitude is given twice; [`Cylinder::center`]
/// is the mid-point of the axis, `[x, y, (floor + ceiling)/2]`.
#[derive(Debug, Clone)]
pub struct Cylinder {
    axis: P2,
    radius: f64,
    floor: f64,
    ceiling: f64,
    mid: f64,
    cylinder: ParryCylinder,
}

impl Cylinder {
    /// A cylinder; `axis` finite (key `center`), `radius` finite and > 0 (key
    /// `radius`), `floor` and `ceiling` finite with `ceiling > floor` (keys `floor`,
    /// `ceiling`).
    pub fn new(axis: P2, radius: f64, floor: f64, ceiling: f64) -> Result<Self> {
        check_point("center", axis)?;
        check_length("radius", radius)?;
        let (floor, ceiling) = check_interval(floor, ceiling)?;
        Ok(Self {
            axis,
            radius,
            floor,
            ceiling,
            mid: 0.5 * floor + 0.5 * ceiling,
            cylinder: ParryCylinder::new(0.5 * (ceiling - floor), radius),
        })
    }

    /// The axis `(x, y)`, ft.
    pub fn axis(&self) -> P2 {
        self.axis
    }

    /// The mid-point of the axis, `[x, y, (floor + ceiling)/2]`.
    pub fn center(&self) -> P3 {
        [self.axis[0], self.axis[1], self.mid]
    }

    /// The radius, ft.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The floor (bottom face) altitude, ft.
    pub fn floor(&self) -> f64 {
        self.floor
    }

    /// The ceiling (top face) altitude, ft.
    pub fn ceiling(&self) -> f64 {
        self.ceiling
    }

    /// The nearest point of the cylinder's surface. Outside, parry's non-solid
    /// `Cylinder` projection: the altitude clamped to `[floor, ceiling]` and the planar
    /// offset to the disc. parry's cylinder stands on its local y axis; the query point
    /// is given to it as `(x − ax, z − mid, y − ay)`, a swap of y and z that the
    /// cylinder's mirror symmetry makes harmless and that, unlike a rotation by π/2,
    /// adds no round-off.
    ///
    /// Inside, the point moves onto the nearest of the side (depth `r − ‖(x, y) −
    /// axis‖`), the floor (`z − floor`) and the ceiling (`ceiling − z`), side first on a
    /// tie, then the floor. This is done here, not by parry: parry 0.25.3 sends a point
    /// equally far from floor and ceiling to the side even when the side is farther
    /// (on the mid-plane of a cylinder wider than it is tall).
    pub fn project(&self, p: P3) -> Projection3 {
        let l = [p[0] - self.axis[0], p[2] - self.mid, p[1] - self.axis[1]];
        let pr = self
            .cylinder
            .project_local_point(&Point::new(l[0], l[1], l[2]), false);
        if !pr.is_inside {
            let q = [
                self.axis[0] + pr.point.x,
                self.axis[1] + pr.point.z,
                self.mid + pr.point.y,
            ];
            return Projection3::from_closest(p, q, false, || self.face_normal(p));
        }
        let r = l[0].hypot(l[2]);
        let (side, below, above) = (self.radius - r, p[2] - self.floor, self.ceiling - p[2]);
        let q = if side <= below && side <= above {
            if r > 0.0 {
                let k = self.radius / r;
                [self.axis[0] + k * l[0], self.axis[1] + k * l[2], p[2]]
            } else {
                [self.axis[0] + self.radius, self.axis[1], p[2]]
            }
        } else if below <= above {
            [p[0], p[1], self.floor]
        } else {
            [p[0], p[1], self.ceiling]
        };
        Projection3::from_closest(p, q, true, || self.face_normal(p))
    }

    /// The outward normal of the face nearest to `p`: the largest of the radial gap
    /// `‖(x, y) − axis‖ − r`, `z − ceiling` and `floor − z`.
    fn face_normal(&self, p: P3) -> P3 {
        let (dx, dy) = (p[0] - self.axis[0], p[1] - self.axis[1]);
        let r = dx.hypot(dy);
        let side = r - self.radius;
        let (up, down) = (p[2] - self.ceiling, self.floor - p[2]);
        if up >= side && up >= down {
            [0.0, 0.0, 1.0]
        } else if down >= side {
            [0.0, 0.0, -1.0]
        } else if r > 0.0 {
            [dx / r, dy / r, 0.0]
        } else {
            [1.0, 0.0, 0.0]
        }
    }

    /// Axis-aligned bounding box: the disc's square between floor and ceiling.
    pub fn aabb(&self) -> (P3, P3) {
        let (a, r) = (self.axis, self.radius);
        (
            [a[0] - r, a[1] - r, self.floor],
            [a[0] + r, a[1] + r, self.ceiling],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn side_caps_and_rim() {
        let c = Cylinder::new([0.0, 0.0], 10.0, 100.0, 200.0).unwrap();
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let pr = c.project([0.0, 13.0, 150.0]);
        assert!(near(pr.distance, 3.0) && near(pr.normal[1], 1.0) && pr.normal[2] == 0.0);
        let pr = c.project([3.0, 4.0, 210.0]); // above the top face
        assert!(near(pr.distance, 10.0) && pr.closest[2] == 200.0 && pr.normal[2] == 1.0);
        let pr = c.project([16.0, 0.0, 92.0]); // beyond the bottom rim: 6 out, 8 down
        assert!(near(pr.distance, 10.0) && near(pr.closest[0], 10.0) && pr.closest[2] == 100.0);
        let p = [0.0, 1.0, 103.0]; // inside, 3 above the floor, 9 from the side
        let pr = c.project(p);
        assert!(pr.inside && near(pr.signed_distance(p), -3.0) && pr.normal == [0.0, 0.0, -1.0]);
        // Equally far from floor and ceiling, nearer to them than to the side (where
        // parry 0.25.3 answers the side).
        let wide = Cylinder::new([0.0, 0.0], 30.0, 0.0, 50.0).unwrap();
        let p = [1.0, 0.0, 25.0];
        let pr = wide.project(p);
        assert!(pr.inside && pr.signed_distance(p) == -25.0 && pr.closest == [1.0, 0.0, 0.0]);
        let l = Point::new(1.0, 0.0, 0.0);
        assert_eq!(wide.cylinder.project_local_point(&l, false).point.x, 30.0);
        assert!(Cylinder::new([0.0, 0.0], 10.0, 5.0, 5.0).is_err());
        assert!(Cylinder::new([0.0, 0.0], -1.0, 0.0, 5.0).is_err());
    }
}
