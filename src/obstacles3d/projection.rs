//! What a 3-D point query returns, and how every shape forms it from its nearest
//! boundary point.

use super::{norm_unit, sub, P3};

/// The answer to a 3-D point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection3 {
    /// The nearest point of the obstacle's boundary surface (also from inside).
    pub closest: P3,
    /// ρ of eq. (32): the distance `‖p − closest‖` to the obstacle, 0 on or inside it.
    pub distance: f64,
    /// Whether the query point is on or inside the (closed) obstacle.
    pub inside: bool,
    /// The outward unit normal, always finite: outside `(p − closest)/ρ`; inside
    /// `(closest − p)/‖closest − p‖`, toward the nearest boundary point (outward
    /// there); on the boundary the outward normal of the face the point lies on. It is
    /// the gradient of [`Projection3::signed_distance`] wherever that is differentiable.
    pub normal: P3,
}

impl Projection3 {
    /// The signed distance of the projected point `p`: ρ outside, and on or inside
    /// minus the depth `‖p − closest‖`, the distance to the nearest boundary point
    /// (0 on the boundary, never −0).
    #[inline]
    pub fn signed_distance(&self, p: P3) -> f64 {
        if self.inside {
            -norm_unit(sub(p, self.closest)).map_or(0.0, |(d, _)| d) + 0.0
        } else {
            self.distance
        }
    }

    /// The projection of `p` from its nearest boundary point `closest` and whether
    /// `p` is in the closed solid (`solid_inside`). `face_normal` gives the outward
    /// normal where `p` lies on the boundary itself (`p == closest`, where the
    /// direction `p − closest` is undefined); it is only called there.
    ///
    /// A point the solid test calls outside but whose offset rounds to zero is on the
    /// boundary: it is reported inside with ρ = 0, so that `inside` ⇔ `ρ == 0` holds
    /// exactly.
    pub(crate) fn from_closest(
        p: P3,
        closest: P3,
        solid_inside: bool,
        face_normal: impl FnOnce() -> P3,
    ) -> Self {
        match norm_unit(sub(p, closest)) {
            Some((d, n)) if !solid_inside => Self {
                closest,
                distance: d,
                inside: false,
                normal: n,
            },
            Some((_, n)) => Self {
                closest,
                distance: 0.0,
                inside: true,
                normal: [-n[0], -n[1], -n[2]],
            },
            None => Self {
                closest,
                distance: 0.0,
                inside: true,
                normal: face_normal(),
            },
        }
    }
}
