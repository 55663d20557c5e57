//! A box rotated about the vertical, through parry3d's `Cuboid`.

use super::{check_point3, Projection3, P3};
use crate::error::{finite, Result};
use crate::obstacles::check_length;
use parry3d_f64::math::{Point, Vector};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::Cuboid as ParryCuboid;

/// A box `{x : |R(−yaw)·(x − center)|ᵢ ≤ half_extentsᵢ, i = 1..3}`: axis-aligned in its
/// own frame, which is turned by `yaw` (rad, counter-clockwise seen from above) about
/// the vertical through `center`. A building, or a block of restricted airspace.
#[derive(Debug, Clone)]
pub struct Cuboid {
    center: P3,
    half_extents: P3,
    yaw: f64,
    cos: f64,
    sin: f64,
    cuboid: ParryCuboid,
}

impl Cuboid {
    /// A cuboid; `center` finite (key `center`), every half-extent finite and > 0
    /// (key `half_extents`), `yaw` finite (key `yaw`).
    pub fn new(center: P3, half_extents: P3, yaw: f64) -> Result<Self> {
        check_point3("center", center)?;
        for h in half_extents {
            check_length("half_extents", h)?;
        }
        finite("yaw", yaw)?;
        let (sin, cos) = yaw.sin_cos();
        let h = half_extents;
        Ok(Self {
            center,
            half_extents,
            yaw,
            cos,
            sin,
            cuboid: ParryCuboid::new(Vector::new(h[0], h[1], h[2])),
        })
    }

    /// The centre, ft.
    pub fn center(&self) -> P3 {
        self.center
    }

    /// The half-extents along the box's own axes, ft.
    pub fn half_extents(&self) -> P3 {
        self.half_extents
    }

    /// The rotation about the vertical, rad.
    pub fn yaw(&self) -> f64 {
        self.yaw
    }

    /// `p` in the box's frame: `R(−yaw)·(p − center)`.
    fn to_local(&self, p: P3) -> P3 {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        [
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
            p[2] - self.center[2],
        ]
    }

    /// A vector of the box's frame turned back into the world: `R(yaw)·v`.
    fn rotate_out(&self, v: P3) -> P3 {
        [
            self.cos * v[0] - self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
            v[2],
        ]
    }

    /// The nearest point of the box's surface: in the box's frame parry's non-solid
    /// `Cuboid` projection, i.e. the clamp of the point to the box outside, and inside
    /// the point moved onto the nearest face (`argmaxᵢ |lᵢ| − hᵢ`).
    pub fn project(&self, p: P3) -> Projection3 {
        let l = self.to_local(p);
        let pr = self
            .cuboid
            .project_local_point(&Point::new(l[0], l[1], l[2]), false);
        let lq = self.rotate_out([pr.point.x, pr.point.y, pr.point.z]);
        let q = [
            self.center[0] + lq[0],
            self.center[1] + lq[1],
            self.center[2] + lq[2],
        ];
        Projection3::from_closest(p, q, pr.is_inside, || self.face_normal(l))
    }

    /// The outward normal of the face nearest to the local point `l`: the axis of
    /// largest `|lᵢ| − hᵢ`, signed as `lᵢ`.
    fn face_normal(&self, l: P3) -> P3 {
        let h = self.half_extents;
        let mut best = 0;
        for i in 1..3 {
            if l[i].abs() - h[i] > l[best].abs() - h[best] {
                best = i;
            }
        }
        let mut n = [0.0; 3];
        n[best] = if l[best] < 0.0 { -1.0 } else { 1.0 };
        self.rotate_out(n)
    }

    /// Axis-aligned bounding box: the box's horizontal half-widths after the yaw,
    /// `|cos|·hx + |sin|·hy` and `|sin|·hx + |cos|·hy`, and `hz` (exact).
    pub fn aabb(&self) -> (P3, P3) {
        let (c, s, h) = (self.cos.abs(), self.sin.abs(), self.half_extents);
        let e = [c * h[0] + s * h[1], s * h[0] + c * h[1], h[2]];
        let m = self.center;
        (
            [m[0] - e[0], m[1] - e[1], m[2] - e[2]],
            [m[0] + e[0], m[1] + e[1], m[2] + e[2]],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_edges_and_corners_of_a_yawed_box() {
        // A 2 × 4 × 6 box turned by 90°: its x half-width is 2, its y half-width 1.
        let b = Cuboid::new(
            [10.0, 0.0, 100.0],
            [1.0, 2.0, 3.0],
            std::f64::consts::FRAC_PI_2,
        )
        .unwrap();
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let pr = b.project([15.0, 0.0, 100.0]);
        assert!(!pr.inside && near(pr.distance, 3.0) && near(pr.normal[0], 1.0));
        let pr = b.project([10.0, 4.0, 107.0]); // beyond the edge y = 1, z = 103
        assert!(near(pr.distance, 5.0) && near(pr.closest[1], 1.0) && near(pr.closest[2], 103.0));
        let pr = b.project([10.5, 0.0, 100.0]); // inside, nearest the face y = ±1
        assert!(
            pr.inside && pr.distance == 0.0 && near(pr.signed_distance([10.5, 0.0, 100.0]), -1.0)
        );
        assert!(near(pr.normal[1].abs(), 1.0));
        let (lo, hi) = b.aabb();
        assert!(near(lo[0], 8.0) && near(hi[1], 1.0) && lo[2] == 97.0);
        assert!(Cuboid::new([0.0; 3], [1.0, 0.0, 1.0], 0.0).is_err());
        assert!(Cuboid::new([0.0; 3], [1.0; 3], f64::INFINITY).is_err());
    }
}
