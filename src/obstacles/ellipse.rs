//! An ellipse. parry has none, so this one is exact: the nearest point comes from
//! Eberly's robust bisection ("Distance from a point to an ellipse", 2013), which
//! converges to machine precision for points inside and outside. It also implements
//! parry's [`SupportMap`], so that parry's GJK queries accept it.

use super::{check_length, check_point, Projection, P2};
use crate::error::{finite, Result};
use parry2d_f64::math::{Point, Vector};
use parry2d_f64::shape::SupportMap;

/// An ellipse with `semi_axes = [a, b]` along its own axes, rotated by `angle` (rad).
#[derive(Debug, Clone)]
pub struct Ellipse {
    /// Centre, ft.
    pub center: P2,
    /// Semi-axes `[a, b]`, ft; `a` lies along the rotated x axis.
    pub semi_axes: [f64; 2],
    /// Rotation, rad, counter-clockwise.
    pub angle: f64,
    cos: f64,
    sin: f64,
}

/// An origin-centred, axis-aligned ellipse, for parry's GJK.
#[derive(Debug, Clone, Copy)]
pub struct LocalEllipse {
    /// Semi-axes.
    pub a: f64,
    /// Semi-axes.
    pub b: f64,
}

impl SupportMap for LocalEllipse {
    fn local_support_point(&self, dir: &Vector<f64>) -> Point<f64> {
        let (ax, by) = (self.a * dir.x, self.b * dir.y);
        let n = ax.hypot(by);
        if n == 0.0 {
            return Point::new(self.a, 0.0);
        }
        Point::new(self.a * ax / n, self.b * by / n)
    }
}

fn get_root(r0: f64, z0: f64, z1: f64, mut g: f64) -> f64 {
    let n0 = r0 * z0;
    let mut s0 = z1 - 1.0;
    let mut s1 = if g < 0.0 { 0.0 } else { n0.hypot(z1) - 1.0 };
    let mut s = 0.0;
    for _ in 0..1100 {
        s = 0.5 * (s0 + s1);
        if s == s0 || s == s1 {
            break;
        }
        let ratio0 = n0 / (s + r0);
        let ratio1 = z1 / (s + 1.0);
        g = ratio0 * ratio0 + ratio1 * ratio1 - 1.0;
        if g > 0.0 {
            s0 = s;
        } else if g < 0.0 {
            s1 = s;
        } else {
            break;
        }
    }
    s
}

/// Nearest point of the ellipse boundary `(x/e0)² + (y/e1)² = 1` to `(y0, y1)` in the
/// first quadrant, with `e0 ≥ e1 > 0`, `y0, y1 ≥ 0`.
fn nearest_first_quadrant(e0: f64, e1: f64, y0: f64, y1: f64) -> (f64, f64) {
    // A point on (or within round-off of) the major axis takes the axis branch: the
    // bisection below would have to resolve s + 1 ≈ y1/e1 next to −1, which a double
    // cannot (a regression: points inside a rotated ellipse gave ±inf and NaN pushes).
    // The error this makes is of the order of the threshold, 1e−9·e1.
    let y1 = if y1 <= 1e-9 * e1 { 0.0 } else { y1 };
    if y1 > 0.0 {
        if y0 > 0.0 {
            let z0 = y0 / e0;
            let z1 = y1 / e1;
            let g = z0 * z0 + z1 * z1 - 1.0;
            if g != 0.0 {
                let r0 = (e0 / e1) * (e0 / e1);
                let sbar = get_root(r0, z0, z1, g);
                (r0 * y0 / (sbar + r0), y1 / (sbar + 1.0))
            } else {
                (y0, y1)
            }
        } else {
            (0.0, e1)
        }
    } else {
        let numer0 = e0 * y0;
        let denom0 = e0 * e0 - e1 * e1;
        if numer0 < denom0 {
            let xde0 = numer0 / denom0;
            (e0 * xde0, e1 * (1.0 - xde0 * xde0).max(0.0).sqrt())
        } else {
            (e0, 0.0)
        }
    }
}

impl Ellipse {
    /// An ellipse; both semi-axes must be finite and > 0.
    pub fn new(center: P2, semi_axes: [f64; 2], angle: f64) -> Result<Self> {
        check_point("center", center)?;
        check_length("semi_axes[0]", semi_axes[0])?;
        check_length("semi_axes[1]", semi_axes[1])?;
        finite("angle", angle)?;
        Ok(Self {
            center,
            semi_axes,
            angle,
            cos: angle.cos(),
            sin: angle.sin(),
        })
    }

    /// The axis-aligned shape in the ellipse's own frame (for parry's GJK).
    pub fn local(&self) -> LocalEllipse {
        LocalEllipse {
            a: self.semi_axes[0],
            b: self.semi_axes[1],
        }
    }

    /// World → local frame.
    pub fn to_local(&self, p: P2) -> P2 {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        [
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
        ]
    }

    /// Local → world frame.
    pub fn to_world(&self, q: P2) -> P2 {
        [
            self.center[0] + self.cos * q[0] - self.sin * q[1],
            self.center[1] + self.sin * q[0] + self.cos * q[1],
        ]
    }

    fn rotate(&self, v: P2) -> P2 {
        [
            self.cos * v[0] - self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
        ]
    }

    /// Exact projection on the boundary, for points inside or outside.
    pub fn project(&self, p: P2) -> Projection {
        let q = self.to_local(p);
        let [a, b] = self.semi_axes;
        // Work with e0 ≥ e1 by swapping axes if needed.
        let swap = a < b;
        let (e0, e1, y0, y1) = if swap {
            (b, a, q[1], q[0])
        } else {
            (a, b, q[0], q[1])
        };
        let (x0, x1) = nearest_first_quadrant(e0, e1, y0.abs(), y1.abs());
        let (x0, x1) = (x0.copysign(y0), x1.copysign(y1));
        let c = if swap { [x1, x0] } else { [x0, x1] };
        let inside = (q[0] / a).powi(2) + (q[1] / b).powi(2) <= 1.0;
        let (dx, dy) = (q[0] - c[0], q[1] - c[1]);
        let d = dx.hypot(dy);
        // Outward normal at c: the gradient of (x/a)² + (y/b)².
        let (gx, gy) = (c[0] / (a * a), c[1] / (b * b));
        let gn = gx.hypot(gy);
        let n_local = if gn > 0.0 {
            [gx / gn, gy / gn]
        } else {
            [1.0, 0.0]
        };
        // Radius of curvature of the boundary at c: a²b²·(x²/a⁴ + y²/b⁴)^{3/2}.
        let k = (c[0] / (a * a)).powi(2) + (c[1] / (b * b)).powi(2);
        Projection {
            closest: self.to_world(c),
            distance: if inside { 0.0 } else { d },
            inside,
            normal: self.rotate(n_local),
            curvature_radius: a * a * b * b * k * k.sqrt(),
        }
    }

    /// Signed distance: the projection's distance outside; on or inside, minus the
    /// distance to the nearest boundary point (Eberly's projection, exact inside too).
    pub fn signed_distance(&self, p: P2) -> f64 {
        let pr = self.project(p);
        if !pr.inside {
            return pr.distance;
        }
        -(pr.closest[0] - p[0]).hypot(pr.closest[1] - p[1]) + 0.0
    }

    /// Point-in-ellipse (closed).
    pub fn contains(&self, p: P2) -> bool {
        let q = self.to_local(p);
        (q[0] / self.semi_axes[0]).powi(2) + (q[1] / self.semi_axes[1]).powi(2) <= 1.0
    }

    /// Tight bounding box.
    pub fn aabb(&self) -> (P2, P2) {
        let [a, b] = self.semi_axes;
        let hx = (a * self.cos).hypot(b * self.sin);
        let hy = (a * self.sin).hypot(b * self.cos);
        (
            [self.center[0] - hx, self.center[1] - hy],
            [self.center[0] + hx, self.center[1] + hy],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry2d_f64::query::details::local_point_projection_on_support_map;
    use parry2d_f64::query::gjk::VoronoiSimplex;

    fn sampled_distance(e: &Ellipse, p: P2) -> f64 {
        let n = 200_000;
        let mut best = f64::INFINITY;
        for k in 0..n {
            let t = k as f64 / n as f64 * std::f64::consts::TAU;
            let q = e.to_world([e.semi_axes[0] * t.cos(), e.semi_axes[1] * t.sin()]);
            best = best.min((q[0] - p[0]).hypot(q[1] - p[1]));
        }
        best
    }

    #[test]
    fn boundary_distance_matches_dense_sampling() {
        let e = Ellipse::new([100.0, -50.0], [300.0, 100.0], 0.5).unwrap();
        for p in [
            [100.0, -50.0],
            [101.0, -49.0],
            [700.0, 250.0],
            [-3000.0, 1000.0],
            [100.0 + 350.0 * 0.5f64.cos(), -50.0 + 350.0 * 0.5f64.sin()],
        ] {
            let pr = e.project(p);
            let boundary = (pr.closest[0] - p[0]).hypot(pr.closest[1] - p[1]);
            let oracle = sampled_distance(&e, p);
            assert!(
                (boundary - oracle).abs() < 1e-3,
                "{p:?}: {boundary} vs {oracle}"
            );
            let lq = e.to_local(pr.closest);
            assert!(((lq[0] / 300.0).powi(2) + (lq[1] / 100.0).powi(2) - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn points_inside_near_the_major_axis_stay_finite_and_exact() {
        // Regression: a round-off-sized y used to send the closest point to infinity.
        let e = Ellipse::new([10.0, 20.0], [400.0, 900.0], 0.3).unwrap();
        let p = [10.0 - 450.0 * 0.3f64.sin(), 20.0 + 450.0 * 0.3f64.cos()];
        let pr = e.project(p);
        let lq = e.to_local(pr.closest);
        assert!(pr.normal[0].is_finite() && pr.normal[1].is_finite());
        assert!(
            (lq[0].abs() - 312.86).abs() < 0.01 && (lq[1] - 560.77).abs() < 0.01,
            "{lq:?}"
        );
        let e = Ellipse::new([0.0, 0.0], [3000.0, 1000.0], 0.0).unwrap();
        let pr = e.project([1200.0, 1e-12]);
        assert!(
            (pr.closest[0] - 1350.0).abs() < 1e-6 && (pr.closest[1] - 893.03).abs() < 0.01,
            "{:?}",
            pr.closest
        );
    }

    #[test]
    fn parry_gjk_on_the_support_map_agrees_with_the_exact_projection() {
        let e = Ellipse::new([0.0, 0.0], [5.0, 2.0], 0.0).unwrap();
        for p in [[7.0, 3.0], [0.0, 9.0], [-6.0, -0.5]] {
            let pr = local_point_projection_on_support_map(
                &e.local(),
                &mut VoronoiSimplex::new(),
                &Point::new(p[0], p[1]),
                true,
            );
            let ours = e.project(p);
            let d_gjk = (pr.point.x - p[0]).hypot(pr.point.y - p[1]);
            assert!(
                (d_gjk - ours.distance).abs() < 1e-4,
                "{d_gjk} vs {}",
                ours.distance
            );
        }
    }

    #[test]
    fn signed_distance_inside_matches_closed_forms() {
        // a = 600, b = 300, rotated 30° about (1000, −400). On the minor axis (a² > 2b²)
        // the nearest boundary point is the co-vertex: depth b − |y|. On the major axis
        // within (a² − b²)/a of the centre it is b·√(1 − x²/(a² − b²)).
        let (a, b, th) = (600.0, 300.0, 30f64.to_radians());
        let e = Ellipse::new([1000.0, -400.0], [a, b], th).unwrap();
        let w = |x: f64, y: f64| e.to_world([x, y]);
        let sd = |x: f64, y: f64| e.signed_distance(w(x, y));
        assert!((sd(0.0, 0.0) + b).abs() < 1e-9);
        for y in [-250.0, -100.0, 40.0, 299.0] {
            assert!((sd(0.0, y) + (b - f64::abs(y))).abs() < 1e-9, "y = {y}");
        }
        let c2 = a * a - b * b;
        for x in [-400.0, -120.0, 10.0, 300.0, 440.0] {
            let depth = b * (1.0 - x * x / c2).sqrt();
            assert!((sd(x, 0.0) + depth).abs() < 1e-9, "x = {x}: {}", sd(x, 0.0));
        }
        // Near the major vertex the nearest point is the vertex: depth a − |x|.
        assert!((sd(590.0, 0.0) + 10.0).abs() < 1e-9);
        // Off the axes: against dense sampling of the boundary.
        for (x, y) in [(200.0, 150.0), (-450.0, -100.0), (0.0, 1.0)] {
            let o = sampled_distance(&e, w(x, y));
            assert!(
                (sd(x, y) + o).abs() < 1e-3,
                "({x}, {y}): {} vs −{o}",
                sd(x, y)
            );
        }
        // Outside it is ρ, bit for bit.
        for p in [w(700.0, 0.0), w(0.0, 301.0), [-5000.0, 3.0]] {
            assert_eq!(
                e.signed_distance(p).to_bits(),
                e.project(p).distance.to_bits()
            );
        }
    }
}
