//! Property tests of the obstacle geometry (`swarmsmc::obstacles`) with proptest.
//!
//! Polygons: random star-shaped polygons (random radii at sorted random angles, either
//! winding) are accepted by `Polygon::new`; for them and for any accepted polygon built
//! from hostile vertex lists (small integer grids full of repeats, collinear runs and
//! touching edges): distance >= 0, contains <=> distance == 0, outside the projection's
//! closest point is exactly `distance` away, lies on an edge and is the nearest edge
//! point (brute force over the edges), containment agrees with a crossing-number test,
//! and the convex parts are convex and add up to the shoelace area; `vertices()` is
//! counter-clockwise and the normal points out. Self-intersecting inputs (polygrams,
//! swapped neighbours of a convex polygon) are `Err`, never a panic.
//! Circles and ellipses: the same distance/containment/closest-point laws, with the
//! boundary checked analytically.

mod common;

use proptest::prelude::*;
use proptest::test_runner::Config;
use std::f64::consts::PI;
use swarmsmc::obstacles::{Circle, Ellipse, Polygon, Shape, P2};

/// 256 cases from a fixed seed (reproducible); PROPTEST_RNG_SEED / PROPTEST_CASES in
/// the environment override it for longer or different explorations.
fn config() -> Config {
    common::proptest_config(0x5eed_2026)
}

fn hypot(a: P2, b: P2) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// Signed shoelace area (> 0 counter-clockwise), about `o` to avoid cancellation.
fn shoelace_about(v: &[P2], o: P2) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            let (a, b) = ([a[0] - o[0], a[1] - o[1]], [b[0] - o[0], b[1] - o[1]]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

fn shoelace(v: &[P2]) -> f64 {
    v.first().map_or(0.0, |&o| shoelace_about(v, o))
}

/// The nearest point of segment ab to p.
fn seg_closest(p: P2, a: P2, b: P2) -> P2 {
    let e = [b[0] - a[0], b[1] - a[1]];
    let l2 = e[0] * e[0] + e[1] * e[1];
    if l2 == 0.0 {
        return a;
    }
    let t = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / l2).clamp(0.0, 1.0);
    [a[0] + t * e[0], a[1] + t * e[1]]
}

/// Exact distance from p to the polygon's boundary, by brute force over the edges.
fn boundary_distance(v: &[P2], p: P2) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| hypot(p, seg_closest(p, v[i], v[(i + 1) % n])))
        .fold(f64::INFINITY, f64::min)
}

fn scale_of(v: &[P2]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in v {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-300)
}

/// Round-off allowance: 1e-9 of the extent, plus a few dozen ulps of the coordinates.
fn tolerance(v: &[P2]) -> f64 {
    let big = v
        .iter()
        .fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs()));
    1e-9 * scale_of(v) + 64.0 * f64::EPSILON * big
}

/// Query points: random ones around the polygon, its vertices and its edge midpoints.
fn queries(v: &[P2], unit: &[(f64, f64)]) -> Vec<P2> {
    let s = scale_of(v);
    let c = v
        .iter()
        .fold([0.0, 0.0], |acc, p| [acc[0] + p[0], acc[1] + p[1]]);
    let c = [c[0] / v.len() as f64, c[1] / v.len() as f64];
    let mut out: Vec<P2> = unit
        .iter()
        .map(|&(x, y)| [c[0] + 2.0 * s * x, c[1] + 2.0 * s * y])
        .collect();
    let n = v.len();
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        out.push(a);
        out.push([0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]);
    }
    out
}

/// Every law a successfully built polygon must satisfy, for the input vertices `input`.
fn check_polygon(poly: &Polygon, input: &[P2], pts: &[P2]) -> Result<(), TestCaseError> {
    let v = poly.vertices();
    let s = scale_of(v);
    let tol = tolerance(v);
    let o = v[0];
    prop_assert!(v.len() >= 3);
    prop_assert!(shoelace(v) > 0.0, "vertices() must be counter-clockwise");
    // The cleaned polygon has the input's area (only repeats/collinear points dropped).
    let a_in = shoelace_about(input, o).abs();
    let a = shoelace_about(v, o);
    prop_assert!(
        (a - a_in).abs() <= 1e-9 * a_in.max(s * s * 1e-6),
        "area {} vs input {}",
        a,
        a_in
    );
    // Convex parts: convex, counter-clockwise, and they add up to the polygon's area.
    let parts = poly.parts();
    prop_assert!(!parts.is_empty());
    prop_assert_eq!(parts.len(), poly.n_parts());
    let mut sum = 0.0;
    for part in &parts {
        let k = part.len();
        prop_assert!(k >= 3);
        for i in 0..k {
            let (o, p, q) = (part[i], part[(i + 1) % k], part[(i + 2) % k]);
            let cr = (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
            prop_assert!(cr >= -1e-9 * s * s, "part not convex/CCW: {:?}", part);
        }
        sum += shoelace_about(part, o);
    }
    prop_assert!(
        (sum - a).abs() <= 1e-9 * a,
        "parts' area {} != polygon area {}",
        sum,
        a
    );
    let shape = Shape::Polygon(poly.clone());
    for &p in pts {
        let d = poly.distance(p);
        prop_assert!(d.is_finite() && d >= 0.0, "distance {} at {:?}", d, p);
        prop_assert_eq!(shape.distance(p), d);
        let inside = poly.contains(p);
        prop_assert_eq!(inside, d == 0.0, "contains vs distance at {:?}", p);
        prop_assert_eq!(shape.contains(p), inside);
        let pr = poly.project(p);
        prop_assert_eq!(pr.inside, inside);
        prop_assert!(pr.closest[0].is_finite() && pr.closest[1].is_finite());
        prop_assert!(pr.normal[0].is_finite() && pr.normal[1].is_finite());
        prop_assert!((pr.normal[0].hypot(pr.normal[1]) - 1.0).abs() < 1e-9);
        let bd = boundary_distance(v, p);
        // The closest point lies on an edge ...
        let on = boundary_distance(v, pr.closest);
        prop_assert!(
            on <= tol,
            "closest {:?} is {} off the boundary",
            pr.closest,
            on
        );
        // ... and is the nearest boundary point, inside and out.
        prop_assert!(
            (hypot(pr.closest, p) - bd).abs() <= tol,
            "|closest - p| = {} but the boundary is {} away (p = {:?})",
            hypot(pr.closest, p),
            bd,
            p
        );
        // The normal is the push direction: away from the nearest boundary point
        // outside, toward it (out of the polygon) inside.
        let gap = hypot(pr.closest, p);
        if gap > tol {
            let sign = if inside { -1.0 } else { 1.0 };
            let want = [
                sign * (p[0] - pr.closest[0]) / gap,
                sign * (p[1] - pr.closest[1]) / gap,
            ];
            prop_assert!(
                (pr.normal[0] - want[0]).abs() < 1e-6 && (pr.normal[1] - want[1]).abs() < 1e-6,
                "normal {:?}, expected {:?} at {:?}",
                pr.normal,
                want,
                p
            );
        }
        if inside {
            prop_assert_eq!(pr.distance, 0.0);
        } else {
            prop_assert!((pr.distance - d).abs() <= 1e-12 * d.max(s));
            prop_assert!((hypot(pr.closest, p) - d).abs() <= tol);
            prop_assert!((d - bd).abs() <= tol, "distance {} vs boundary {}", d, bd);
        }
        if bd > tol {
            prop_assert_eq!(
                inside,
                common::crossing_inside(v, p),
                "containment at {:?}",
                p
            );
        }
        // The signed distance: ρ bit for bit outside, minus the outline's distance
        // (brute force over the edges, never a convex part's) on or inside.
        let sd = shape.signed_distance(p);
        if inside {
            prop_assert!(
                sd <= 0.0 && (sd + bd).abs() <= tol,
                "signed {} vs −{} at {:?}",
                sd,
                bd,
                p
            );
        } else {
            prop_assert_eq!(sd.to_bits(), d.to_bits());
        }
    }
    Ok(())
}

/// A star-shaped polygon: `n` sorted angles (every gap < π) with random radii.
fn star() -> impl Strategy<Value = Vec<P2>> {
    (3usize..=16)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(0.05f64..1.0, n),
                prop::collection::vec(0.15f64..1.0, n),
                0.0f64..(2.0 * PI),
                (-1e4f64..1e4, -1e4f64..1e4, 1.0f64..1e4),
                any::<bool>(),
            )
        })
        .prop_filter_map(
            "a gap of π or more",
            |(gaps, radii, phase, (cx, cy, r), cw)| {
                let total: f64 = gaps.iter().sum();
                if gaps.iter().any(|g| 2.0 * PI * g / total >= 0.95 * PI) {
                    return None;
                }
                let mut a = phase;
                let mut v: Vec<P2> = gaps
                    .iter()
                    .zip(&radii)
                    .map(|(g, rho)| {
                        a += 2.0 * PI * g / total;
                        [cx + r * rho * a.cos(), cy + r * rho * a.sin()]
                    })
                    .collect();
                if cw {
                    v.reverse();
                }
                Some(v)
            },
        )
}

/// A convex polygon in convex position: equal radii at sorted random angles.
fn convex_ring(min_n: usize) -> impl Strategy<Value = Vec<P2>> {
    (min_n..=14)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(0.2f64..1.0, n),
                0.0f64..(2.0 * PI),
                (-1e4f64..1e4, -1e4f64..1e4, 1.0f64..1e4),
            )
        })
        .prop_map(|(gaps, phase, (cx, cy, r))| {
            let total: f64 = gaps.iter().sum();
            let mut a = phase;
            gaps.iter()
                .map(|g| {
                    a += 2.0 * PI * g / total;
                    [cx + r * a.cos(), cy + r * a.sin()]
                })
                .collect()
        })
}

fn unit_points() -> impl Strategy<Value = Vec<(f64, f64)>> {
    prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 1..24)
}

proptest! {
    #![proptest_config(config())]

    /// Star-shaped polygons (simple by construction) are accepted and obey every law.
    #[test]
    fn star_polygons_are_accepted_and_exact(v in star(), unit in unit_points()) {
        let poly = Polygon::new(&v);
        prop_assert!(poly.is_ok(), "a simple star polygon was rejected: {:?}: {:?}", v, poly.err());
        let poly = poly.unwrap();
        check_polygon(&poly, &v, &queries(&v, &unit))?;
    }

    /// Convex polygons are one convex part and obey every law.
    #[test]
    fn convex_polygons_are_one_part(v in convex_ring(3), unit in unit_points()) {
        let poly = Polygon::new(&v).map_err(|e| TestCaseError::fail(format!("{e}: {v:?}")))?;
        prop_assert_eq!(poly.n_parts(), 1);
        check_polygon(&poly, &v, &queries(&v, &unit))?;
    }

    /// Integer-grid vertex lists (repeats, collinear, crossings): no panic; Ok ones obey the laws.
    #[test]
    fn grid_vertex_lists_never_panic(
        raw in prop::collection::vec((0i32..5, 0i32..5), 0..10),
        unit in unit_points(),
        shift in -1e6f64..1e6,
        step in prop::sample::select(vec![1e-6, 1.0, 1e3, 1e6]),
    ) {
        let v: Vec<P2> = raw
            .iter()
            .map(|&(x, y)| [shift + step * f64::from(x), shift + step * f64::from(y)])
            .collect();
        if let Ok(poly) = Polygon::new(&v) {
            check_polygon(&poly, &v, &queries(&v, &unit))?;
        }
    }

    /// Arbitrary random vertex lists never panic; accepted ones obey every law.
    #[test]
    fn random_vertex_lists_never_panic(
        v in prop::collection::vec((-1e3f64..1e3, -1e3f64..1e3).prop_map(|(x, y)| [x, y]), 0..12),
        unit in unit_points(),
    ) {
        if let Ok(poly) = Polygon::new(&v) {
            check_polygon(&poly, &v, &queries(&v, &unit))?;
        }
    }

    /// Polygrams {n/2} of points in convex position cross themselves: Err, no panic.
    #[test]
    fn polygrams_are_rejected(mut v in convex_ring(5)) {
        if v.len() % 2 == 0 {
            v.pop(); // step 2 visits every vertex only when n is odd
        }
        let n = v.len();
        let star: Vec<P2> = (0..n).map(|i| v[(2 * i) % n]).collect();
        let r = Polygon::new(&star);
        prop_assert!(r.is_err(), "self-intersecting polygram accepted: {:?}", star);
    }

    /// Swapping two neighbours of a convex polygon (n >= 4) makes a crossing: Err.
    #[test]
    fn swapped_neighbours_are_rejected(v in convex_ring(4), i in 0usize..64) {
        let n = v.len();
        let i = i % n;
        let mut w = v.clone();
        w.swap(i, (i + 1) % n);
        prop_assert!(Polygon::new(&w).is_err(), "crossing polygon accepted: {:?}", w);
    }

    /// Circles: distance = max(|p - c| - r, 0); the closest point is on the circle.
    #[test]
    fn circle_laws(
        cx in -1e4f64..1e4, cy in -1e4f64..1e4, r in 1e-3f64..1e4,
        unit in unit_points(),
    ) {
        let c = Circle::new([cx, cy], r).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let shape = Shape::Circle(c.clone());
        for &(x, y) in &unit {
            let p = [cx + 3.0 * r * x, cy + 3.0 * r * y];
            let d = shape.distance(p);
            prop_assert!(d.is_finite() && d >= 0.0);
            prop_assert_eq!(shape.contains(p), d == 0.0);
            let pr = shape.project(p);
            prop_assert!((hypot(pr.closest, [cx, cy]) - r).abs() <= 1e-9 * r);
            let rho = hypot(p, [cx, cy]);
            prop_assert!((d - (rho - r).max(0.0)).abs() <= 1e-9 * r);
            if !pr.inside {
                prop_assert!((hypot(pr.closest, p) - d).abs() <= 1e-9 * r);
            } else {
                prop_assert!((hypot(pr.closest, p) - (r - rho)).abs() <= 1e-9 * r);
            }
            // Signed: ‖p − c‖ − r, inside and out.
            prop_assert!((shape.signed_distance(p) - (rho - r)).abs() <= 1e-9 * r);
        }
    }

    /// Ellipses: closest point on the ellipse, `distance` away, no sampled point nearer.
    #[test]
    fn ellipse_laws(
        cx in -1e4f64..1e4, cy in -1e4f64..1e4, a in 1.0f64..1e4, ratio in 0.05f64..1.0,
        angle in -PI..PI, unit in unit_points(),
    ) {
        let b = a * ratio;
        let e = Ellipse::new([cx, cy], [a, b], angle)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let shape = Shape::Ellipse(e);
        let (ca, sa) = (angle.cos(), angle.sin());
        let local = |q: P2| {
            let (dx, dy) = (q[0] - cx, q[1] - cy);
            (ca * dx + sa * dy, -sa * dx + ca * dy)
        };
        let samples: Vec<P2> = (0..2000)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / 2000.0;
                let (x, y) = (a * t.cos(), b * t.sin());
                [cx + ca * x - sa * y, cy + sa * x + ca * y]
            })
            .collect();
        for &(x, y) in &unit {
            let p = [cx + 3.0 * a * x, cy + 3.0 * a * y];
            let d = shape.distance(p);
            prop_assert!(d.is_finite() && d >= 0.0);
            prop_assert_eq!(shape.contains(p), d == 0.0);
            let pr = shape.project(p);
            let (u, w) = local(pr.closest);
            prop_assert!(((u / a).powi(2) + (w / b).powi(2) - 1.0).abs() < 1e-9, "off the ellipse");
            let (u, w) = local(p);
            let res = (u / a).powi(2) + (w / b).powi(2) - 1.0;
            if res.abs() > 1e-9 {
                prop_assert_eq!(pr.inside, res < 0.0);
            }
            let sampled = samples.iter().map(|q| hypot(*q, p)).fold(f64::INFINITY, f64::min);
            let sd = shape.signed_distance(p);
            if !pr.inside {
                prop_assert!((hypot(pr.closest, p) - d).abs() <= 1e-9 * a);
                prop_assert!(d <= sampled + 1e-9 * a, "distance {} > sampled {}", d, sampled);
                prop_assert_eq!(sd.to_bits(), d.to_bits());
            } else {
                // The depth: no sampled boundary point nearer, and (the samples are
                // 2π·a/2000 apart) none much further.
                prop_assert!(sd <= 0.0 && -sd <= sampled + 1e-9 * a, "depth {} > sampled {}", -sd, sampled);
                prop_assert!(sampled + sd <= 2e-2 * a, "depth {} ≪ sampled {}", -sd, sampled);
            }
        }
    }
}

/// A tiny CCW triangle at x, y ≈ 7.4e5 stays CCW (no cancellation in the signed area).
#[test]
fn small_triangle_far_from_origin_stays_counter_clockwise() {
    let (o, h) = (742_403.695_165_881, 1e-6);
    let v: Vec<P2> = [(0.0, 0.0), (4.0, 1.0), (1.0, 2.0)]
        .iter()
        .map(|&(x, y)| [o + h * x, o + h * y])
        .collect();
    assert!(shoelace(&v) > 0.0, "the input is counter-clockwise");
    let poly = Polygon::new(&v).expect("a non-degenerate triangle");
    assert!(
        shoelace(poly.vertices()) > 0.0,
        "vertices() came back clockwise: {:?}",
        poly.vertices()
    );
    let c = [o + h * 5.0 / 3.0, o + h];
    assert!(poly.contains(c), "the centroid is inside");
    let unit = [(0.3, 0.1), (-0.4, 0.2), (0.05, -0.05)];
    check_polygon(&poly, &v, &queries(&v, &unit)).expect("laws hold");
}

/// A zero-width spike (D on edge BC up to rounding) is rejected, or kept whole.
#[test]
fn folded_spike_is_rejected_or_kept() {
    let (o, h) = (432_350.279_833_098_47, 1e6);
    let v: Vec<P2> = [(0.0, 0.0), (2.0, 1.0), (4.0, 3.0), (3.0, 2.0)]
        .iter()
        .map(|&(x, y)| [o + h * x, o + h * y])
        .collect();
    if let Ok(poly) = Polygon::new(&v) {
        for &q in poly.vertices() {
            assert_eq!(
                poly.distance(q),
                0.0,
                "vertex {q:?} is outside its own polygon"
            );
        }
        let unit = [(0.3, 0.1), (-0.4, 0.2), (0.05, -0.05)];
        check_polygon(&poly, &v, &queries(&v, &unit)).expect("laws hold");
    }
}

/// The star generator is not vacuous: a fixed simple concave star is accepted and split.
#[test]
fn fixed_concave_star_is_split() {
    let v: Vec<P2> = (0..10)
        .map(|i| {
            let a = 2.0 * PI * f64::from(i) / 10.0;
            let r = if i % 2 == 0 { 100.0 } else { 40.0 };
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let poly = Polygon::new(&v).expect("a five-pointed star is simple");
    assert!(poly.n_parts() >= 2);
    let unit: Vec<(f64, f64)> = (0..50)
        .map(|k| {
            let t = f64::from(k) * 0.7;
            (t.sin() * 0.8, (1.3 * t).cos() * 0.8)
        })
        .collect();
    check_polygon(&poly, &v, &queries(&v, &unit)).expect("laws hold");
}
