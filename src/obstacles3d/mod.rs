//! Three-dimensional obstacles and their exact distance queries: ρ = min ‖x − q‖ over
//! the obstacle (eqs. 27 and 32 of the paper, which hold for x ∈ Rⁿ), for spheres,
//! yawed cuboids, vertical cylinders and prisms (a 2-D [`Shape`](crate::obstacles::Shape)
//! extruded between a floor and a ceiling, the usual airspace volume).
//!
//! The sphere, the cuboid and the cylinder go through parry3d-f64's `Ball`, `Cuboid` and
//! `Cylinder` (non-solid `project_local_point`, which returns the nearest boundary point
//! also from inside); the prism is exact in closed form from the 2-D projection of its
//! footprint and the vertical interval (the distance to a product set).
//!
//! This module lives beside [`crate::obstacles`], not inside it, as parry3d lives beside
//! parry2d: the 2-D module and its bits are untouched, and the 3-D names (`P3`,
//! `Projection3`, `Shape3`) do not crowd the 2-D ones. The prism borrows the 2-D shapes.
//! Nothing here is wired into the simulator yet (issue 27).

pub use self::cuboid::Cuboid;
pub use self::cylinder::Cylinder;
pub use self::prism::Prism;
pub use self::projection::Projection3;
pub use self::shape::Shape3;
pub use self::sphere::Sphere;

mod cuboid;
mod cylinder;
mod prism;
mod projection;
mod shape;
mod sphere;

use crate::error::{Error, Result};
use crate::obstacles::MAX_COORD;

/// A 3-D point or vector, `[x, y, z]`, in ft (z up: altitude).
pub type P3 = [f64; 3];

/// `p` must be finite and within ±[`MAX_COORD`] in every coordinate.
pub(crate) fn check_point3(key: &str, p: P3) -> Result<()> {
    if p.iter().any(|c| !c.is_finite()) {
        return Err(Error::invalid(
            key,
            format!("must be finite, got [{}, {}, {}]", p[0], p[1], p[2]),
        ));
    }
    if p.iter().any(|c| c.abs() > MAX_COORD) {
        return Err(Error::invalid(
            key,
            format!("[{}, {}, {}] is beyond ±{MAX_COORD:e} ft", p[0], p[1], p[2]),
        ));
    }
    Ok(())
}

/// An altitude (`floor` or `ceiling`): finite and within ±[`MAX_COORD`].
fn check_altitude(key: &str, z: f64) -> Result<f64> {
    crate::error::finite(key, z)?;
    if z.abs() > MAX_COORD {
        return Err(Error::invalid(
            key,
            format!("must be within ±{MAX_COORD:e} ft, got {z}"),
        ));
    }
    Ok(z)
}

/// `floor` and `ceiling` checked, with `ceiling − floor ≥ 1e-6` ft (a volume, not a
/// sheet); the error names `ceiling` when the interval is empty.
pub(crate) fn check_interval(floor: f64, ceiling: f64) -> Result<(f64, f64)> {
    check_altitude("floor", floor)?;
    check_altitude("ceiling", ceiling)?;
    if ceiling - floor < 1e-6 {
        return Err(Error::invalid(
            "ceiling",
            format!(
                "must exceed the floor by at least 1e-6 ft, got floor {floor}, ceiling {ceiling}"
            ),
        ));
    }
    Ok((floor, ceiling))
}

/// `a − b`.
#[inline]
pub(crate) fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The Euclidean norm and the unit vector of `v`, robust to underflow and overflow:
/// `v` is scaled by its largest component before it is squared, so that an offset of
/// 1e-300 ft still gives a unit direction. `None` for the zero vector (or a non-finite one).
pub(crate) fn norm_unit(v: P3) -> Option<(f64, P3)> {
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    let w = [v[0] / m, v[1] / m, v[2] / m];
    let l = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    Some((m * l, [w[0] / l, w[1] / l, w[2] / l]))
}
