//! Eqs. (34)–(36) in 3-D: a pop-up threat becomes the oval of its footprint between its
//! floor and ceiling, an oval prism.
//!
//! Why a prism and not an ellipsoid: the paper stretches a threat back along the
//! swarm's direction of approach so that the swarm turns early instead of pressing
//! into it (eq. 36 reaches back to the swarm). The approach is horizontal along the
//! route; a threat's vertical extent (a missile site's danger dome, a storm cell's
//! ceiling) does not depend on where the swarm comes from, and stretching it upward
//! would have the swarm climb where the paper has it turn. So the oval of eq. (35) is
//! built on the footprint, in the horizontal ort frame of eq. (34), with the UAVs'
//! horizontal positions in eq. (36), and extruded over the threat's own floor and
//! ceiling (a sphere's: its centre ± radius).

use crate::error::Result;
use crate::obstacles::{Circle, Polygon, Shape, P2};
use crate::obstacles3d::{Shape3, P3};
use crate::sim::oval;

/// The footprint of a 3-D shape as a 2-D shape, and its floor and ceiling.
pub(crate) fn footprint(s: &Shape3) -> Result<(Shape, f64, f64)> {
    let (lo, hi) = s.aabb();
    let shape = match s {
        Shape3::Sphere(b) => {
            let c = b.center();
            Shape::Circle(Circle::new([c[0], c[1]], b.radius())?)
        }
        Shape3::Cylinder(c) => Shape::Circle(Circle::new(c.axis(), c.radius())?),
        Shape3::Prism(p) => p.footprint().clone(),
        Shape3::Cuboid(b) => {
            let (c, h, (sn, cs)) = (b.center(), b.half_extents(), b.yaw().sin_cos());
            let corner = |u: f64, v: f64| [c[0] + u * cs - v * sn, c[1] + u * sn + v * cs];
            let v = [
                corner(-h[0], -h[1]),
                corner(h[0], -h[1]),
                corner(h[0], h[1]),
                corner(-h[0], h[1]),
            ];
            Shape::Polygon(Polygon::new(&v)?)
        }
    };
    Ok((shape, lo[2], hi[2]))
}

/// The oval prism for the threat `s` (in its own frame) approached along the horizontal
/// unit `tangent` by UAVs at `uavs` (relative to the threat's frame), with range ρ0.
pub(crate) fn oval_prism(s: &Shape3, tangent: P2, uavs: &[P3], rho0: f64) -> Result<Shape3> {
    let (fp, floor, ceiling) = footprint(s)?;
    let flat: Vec<P2> = uavs.iter().map(|p| [p[0], p[1]]).collect();
    let e = oval(&fp, tangent, &flat, rho0)?;
    Shape3::prism(Shape::Ellipse(e), floor, ceiling)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_oval_prism_holds_the_threat_and_reaches_back_to_the_swarm() {
        let s = Shape3::cylinder([10_000.0, 0.0], 800.0, 0.0, 3000.0).unwrap();
        let uavs = [[6000.0, 50.0, 1000.0], [6100.0, -50.0, 1100.0]];
        let o = oval_prism(&s, [1.0, 0.0], &uavs, 400.0).unwrap();
        // Every point of the cylinder is inside the prism (sampled on its surface).
        for k in 0..64 {
            let a = k as f64 * std::f64::consts::TAU / 64.0;
            for z in [0.0, 1500.0, 3000.0] {
                let p = [10_000.0 + 800.0 * a.cos(), 800.0 * a.sin(), z];
                assert!(o.signed_distance(p) <= 1e-6, "{p:?}");
            }
        }
        // Eq. (36): a = −x_ort(leader) − ρ0 = 4000 − 100 − 400 = 3500 ft about the
        // threat's centre, so the back tip is ρ0 in front of the leader (x = 6100);
        // the floor and ceiling are the threat's.
        let (lo, hi) = o.aabb();
        assert!(
            (lo[0] - 6500.0).abs() < 1e-6 && (hi[0] - 13_500.0).abs() < 1e-6,
            "{lo:?}"
        );
        assert!((hi[1] - 800.0).abs() < 1e-6 && (lo[2], hi[2]) == (0.0, 3000.0));
    }
}
