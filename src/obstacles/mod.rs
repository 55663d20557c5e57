//! Obstacles and their exact distance queries (eqs. 27 and 32: ρ = min ‖x − q‖ over the
//! obstacle). Circles and convex parts go through parry; the ellipse is exact
//! (Eberly's bisection) and also implements parry's `SupportMap`.

pub use self::circle::Circle;
pub use self::ellipse::Ellipse;
pub use self::grid::ObstacleGrid;
pub use self::polygon::{Polygon, MAX_VERTICES};
pub use self::segment::SegmentField;
pub use self::shape::{Projection, Shape};
pub use self::velocity::{check_velocity, MAX_OBSTACLE_SPEED};

mod circle;
mod ellipse;
mod grid;
mod polygon;
mod segment;
mod shape;
mod velocity;

/// A 2-D point or vector, `[x, y]`, in ft.
pub type P2 = [f64; 2];

/// Coordinates and lengths beyond ±1e12 ft are refused (their squares would overflow).
pub const MAX_COORD: f64 = 1e12;

/// A length that must be > 0 and at most [`MAX_COORD`].
pub(crate) fn check_length(key: &str, v: f64) -> crate::Result<f64> {
    crate::error::positive(key, v)?;
    if v < 1e-6 {
        return Err(crate::Error::invalid(
            key,
            format!("must be at least 1e-6 ft, got {v}"),
        ));
    }
    if v > MAX_COORD {
        return Err(crate::Error::invalid(
            key,
            format!("must be at most {MAX_COORD:e} ft, got {v}"),
        ));
    }
    Ok(v)
}

pub(crate) fn check_point(key: &str, p: P2) -> crate::Result<()> {
    if p[0].is_finite() && p[1].is_finite() {
        if p[0].abs() > MAX_COORD || p[1].abs() > MAX_COORD {
            return Err(crate::Error::invalid(
                key,
                format!("[{}, {}] is beyond ±{MAX_COORD:e} ft", p[0], p[1]),
            ));
        }
        Ok(())
    } else {
        Err(crate::Error::invalid(
            key,
            format!("must be finite, got [{}, {}]", p[0], p[1]),
        ))
    }
}
