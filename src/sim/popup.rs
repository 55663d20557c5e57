//! Eqs. (34) to (36): a pop-up threat in front of the swarm becomes an oval.

use crate::error::Result;
use crate::obstacles::{Ellipse, Shape, P2};

/// The modified obstacle of eq. (35) for a threat `shape`, in the ort frame whose X axis
/// is the unit path tangent `tangent` (eq. 34): `b = r_max` and
/// `a = max(r_max, −max_i x_ort^i − ρ0)` (eq. 36), with `x_ort^i` the UAVs' ort-frame
/// abscissae. The oval contains the original threat.
pub fn oval(shape: &Shape, tangent: P2, uavs: &[P2], rho0: f64) -> Result<Ellipse> {
    let c = shape.center();
    let r = shape.r_max();
    let lead = uavs
        .iter()
        .map(|p| (p[0] - c[0]) * tangent[0] + (p[1] - c[1]) * tangent[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let a = if lead.is_finite() {
        r.max(-lead - rho0)
    } else {
        r
    };
    Ellipse::new(c, [a, r], tangent[1].atan2(tangent[0]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::Circle;

    #[test]
    fn oval_reaches_back_to_rho0_short_of_the_leader() {
        let s = Shape::Circle(Circle::new([1000.0, 0.0], 200.0).unwrap());
        let e = oval(&s, [1.0, 0.0], &[[-500.0, 10.0], [-400.0, -20.0]], 400.0).unwrap();
        assert!((e.semi_axes[0] - 1000.0).abs() < 1e-12 && e.semi_axes[1] == 200.0);
        // Its back tip is ρ0 in front of the leading UAV at x = −400.
        assert!((e.center[0] - e.semi_axes[0] - 0.0).abs() < 1e-9);
        // Close to the threat, a = r_max: never smaller than the threat.
        let e = oval(&s, [1.0, 0.0], &[[900.0, 300.0]], 400.0).unwrap();
        assert_eq!(e.semi_axes, [200.0, 200.0]);
    }
}
