//! Obstacles and their exact distance queries (eqs. 27 and 32: ρ = min ‖x − q‖ over the
//! obstacle). Circles and convex parts go through parry; the ellipse is exact
//! (Eberly's bisection) and also implements parry's `SupportMap`.

pub use self::circle::Circle;
pub use self::ellipse::Ellipse;
pub use self::grid::ObstacleGrid;
pub use self::polygon::Polygon;
pub use self::shape::{Projection, Shape};

mod circle;
mod ellipse;
mod grid;
mod polygon;
mod shape;

/// A 2-D point or vector, `[x, y]`, in ft.
pub type P2 = [f64; 2];

pub(crate) fn check_point(key: &str, p: P2) -> crate::Result<()> {
    if p[0].is_finite() && p[1].is_finite() {
        Ok(())
    } else {
        Err(crate::Error::invalid(
            key,
            format!("must be finite, got [{}, {}]", p[0], p[1]),
        ))
    }
}
