//! The 3-D obstacle shapes (`swarmsmc::obstacles3d`) against oracles written here, not
//! derived from the code under test:
//!
//! - closed forms: the sphere `‖p − c‖ − r`; the classic box SDF
//!   `‖max(q, 0)‖ + min(maxᵢ qᵢ, 0)` with `q = |R(−yaw)(p − c)| − h`; the vertical
//!   cylinder and any extruded footprint as the 2-D box SDF of (planar signed gap,
//!   vertical signed gap); the planar gap of a polygon by brute force over its edges
//!   with a crossing-number inside test, of a circle by `‖xy − c‖ − r`;
//! - a brute-force oracle: dense samples of each boundary surface (an ellipse's and a
//!   concave polygon's prism too), with a known resolution `h`: |signed distance| is
//!   at most the distance to every sample and at least the least of them minus `h`;
//! - laws: the closest point is on the boundary (the oracle reads 0 there), `p −
//!   closest = signed_distance · normal` with a finite unit normal (outward outside,
//!   toward the nearest boundary point inside), `contains ⇔ signed_distance ≤ 0 ⇔
//!   distance = 0`, and signed distance is 1-Lipschitz;
//! - the prism over a square against the cuboid, the prism over a circle against the
//!   cylinder (parry's `Cylinder` against the closed-form prism).
//!
//! Fixed shapes first, then proptest over random shapes and points (256 cases from a
//! fixed seed, as in tests/geometry_props.rs).

// The oracle's helpers build shapes the tests chose valid.
#![allow(clippy::unwrap_used)]

mod common;

use proptest::prelude::*;
use proptest::test_runner::Config;
use std::f64::consts::{PI, TAU};
use swarmsmc::obstacles::{Circle, Ellipse, Polygon, Shape, P2};
use swarmsmc::obstacles3d::{Shape3, P3};

fn config() -> Config {
    common::proptest_config(0x5eed_3d3d)
}

fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(v: P3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn dist(a: P3, b: P3) -> f64 {
    norm(sub(a, b))
}

/// The 2-D box SDF of a point whose per-axis signed gaps are `q`: the exact signed
/// distance to a product of intervals (and, per axis group, of any product set).
fn combine(q: &[f64]) -> f64 {
    let out = q.iter().map(|x| x.max(0.0).powi(2)).sum::<f64>().sqrt();
    let inn = q.iter().cloned().fold(f64::NEG_INFINITY, f64::max).min(0.0);
    out + inn
}

/// A footprint, described independently of `swarmsmc::obstacles`.
#[derive(Debug, Clone)]
enum Foot {
    Circle { c: P2, r: f64 },
    Ellipse { c: P2, ab: [f64; 2], angle: f64 },
    Polygon(Vec<P2>),
}

fn seg_dist(p: P2, a: P2, b: P2) -> f64 {
    let e = [b[0] - a[0], b[1] - a[1]];
    let t = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / (e[0] * e[0] + e[1] * e[1]))
        .clamp(0.0, 1.0);
    (p[0] - a[0] - t * e[0]).hypot(p[1] - a[1] - t * e[1])
}

impl Foot {
    fn shape(&self) -> Shape {
        match self {
            Foot::Circle { c, r } => Shape::Circle(Circle::new(*c, *r).unwrap()),
            Foot::Ellipse { c, ab, angle } => {
                Shape::Ellipse(Ellipse::new(*c, *ab, *angle).unwrap())
            }
            Foot::Polygon(v) => Shape::Polygon(Polygon::new(v).unwrap()),
        }
    }

    /// The planar signed distance in closed form or by brute force over the edges
    /// (none for the ellipse).
    fn sd2(&self, p: P2) -> Option<f64> {
        match self {
            Foot::Circle { c, r } => Some((p[0] - c[0]).hypot(p[1] - c[1]) - r),
            Foot::Ellipse { .. } => None,
            Foot::Polygon(v) => {
                let n = v.len();
                let d = (0..n)
                    .map(|i| seg_dist(p, v[i], v[(i + 1) % n]))
                    .fold(f64::INFINITY, f64::min);
                Some(if common::crossing_inside(v, p) { -d } else { d })
            }
        }
    }

    fn contains(&self, p: P2) -> bool {
        match self {
            Foot::Ellipse { c, ab, angle } => {
                let (s, co) = angle.sin_cos();
                let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                let (u, v) = (co * dx + s * dy, -s * dx + co * dy);
                (u / ab[0]).powi(2) + (v / ab[1]).powi(2) <= 1.0
            }
            _ => self.sd2(p).is_some_and(|d| d <= 0.0),
        }
    }

    /// The footprint's bounding box.
    fn bounds(&self) -> (P2, P2) {
        match self {
            Foot::Circle { c, r } => ([c[0] - r, c[1] - r], [c[0] + r, c[1] + r]),
            Foot::Ellipse { c, ab, angle } => {
                let (s, co) = angle.sin_cos();
                let wx = (ab[0] * co).hypot(ab[1] * s);
                let wy = (ab[0] * s).hypot(ab[1] * co);
                ([c[0] - wx, c[1] - wy], [c[0] + wx, c[1] + wy])
            }
            Foot::Polygon(v) => bounds2(v),
        }
    }

    /// Points along the outline, no two consecutive ones more than `delta` apart.
    fn outline(&self, delta: f64) -> Vec<P2> {
        let ring = |n: usize, f: &dyn Fn(f64) -> P2| {
            (0..n).map(|k| f(TAU * k as f64 / n as f64)).collect()
        };
        match self {
            Foot::Circle { c, r } => {
                let n = (TAU * r / delta).ceil() as usize + 3;
                ring(n, &|t| [c[0] + r * t.cos(), c[1] + r * t.sin()])
            }
            Foot::Ellipse { c, ab, angle } => {
                let n = (TAU * ab[0].max(ab[1]) / delta).ceil() as usize + 3;
                let (s, co) = angle.sin_cos();
                ring(n, &|t| {
                    let (u, v) = (ab[0] * t.cos(), ab[1] * t.sin());
                    [c[0] + co * u - s * v, c[1] + s * u + co * v]
                })
            }
            Foot::Polygon(v) => {
                let mut out = Vec::new();
                for i in 0..v.len() {
                    let (a, b) = (v[i], v[(i + 1) % v.len()]);
                    let m = ((a[0] - b[0]).hypot(a[1] - b[1]) / delta).ceil().max(1.0) as usize;
                    for k in 0..m {
                        let t = k as f64 / m as f64;
                        out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
                    }
                }
                out
            }
        }
    }
}

/// A 3-D shape as the oracle sees it.
#[derive(Debug, Clone)]
enum Spec {
    Sphere {
        c: P3,
        r: f64,
    },
    Cuboid {
        c: P3,
        h: P3,
        yaw: f64,
    },
    /// A footprint between `floor` and `ceiling`; a circle with `cylinder` is built as
    /// a `Shape3::Cylinder`, anything else as a `Shape3::Prism`.
    Extruded {
        foot: Foot,
        floor: f64,
        ceiling: f64,
        cylinder: bool,
    },
}

impl Spec {
    fn build(&self) -> Shape3 {
        match self {
            Spec::Sphere { c, r } => Shape3::sphere(*c, *r).unwrap(),
            Spec::Cuboid { c, h, yaw } => Shape3::cuboid(*c, *h, *yaw).unwrap(),
            Spec::Extruded {
                foot: Foot::Circle { c, r },
                floor,
                ceiling,
                cylinder: true,
            } => Shape3::cylinder(*c, *r, *floor, *ceiling).unwrap(),
            Spec::Extruded {
                foot,
                floor,
                ceiling,
                ..
            } => Shape3::prism(foot.shape(), *floor, *ceiling).unwrap(),
        }
    }

    /// The box's frame: `R(−yaw)(p − c)`.
    fn box_local(c: P3, yaw: f64, p: P3) -> P3 {
        let (s, co) = yaw.sin_cos();
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        [co * dx + s * dy, -s * dx + co * dy, p[2] - c[2]]
    }

    /// The closed-form signed distance, where there is one.
    fn sdf(&self, p: P3) -> Option<f64> {
        match self {
            Spec::Sphere { c, r } => Some(dist(p, *c) - r),
            Spec::Cuboid { c, h, yaw } => {
                let l = Self::box_local(*c, *yaw, p);
                Some(combine(&[
                    l[0].abs() - h[0],
                    l[1].abs() - h[1],
                    l[2].abs() - h[2],
                ]))
            }
            Spec::Extruded {
                foot,
                floor,
                ceiling,
                ..
            } => {
                let planar = foot.sd2([p[0], p[1]])?;
                Some(combine(&[planar, (floor - p[2]).max(p[2] - ceiling)]))
            }
        }
    }

    /// A length scale: the largest extent.
    fn size(&self) -> f64 {
        match self {
            Spec::Sphere { r, .. } => 2.0 * r,
            Spec::Cuboid { h, .. } => 2.0 * h[0].max(h[1]).max(h[2]),
            Spec::Extruded {
                foot,
                floor,
                ceiling,
                ..
            } => {
                let (lo, hi) = foot.bounds();
                (hi[0] - lo[0]).max(hi[1] - lo[1]).max(ceiling - floor)
            }
        }
    }

    /// A reference point of the shape, around which queries are drawn.
    fn middle(&self) -> P3 {
        match self {
            Spec::Sphere { c, .. } | Spec::Cuboid { c, .. } => *c,
            Spec::Extruded {
                foot,
                floor,
                ceiling,
                ..
            } => {
                let (lo, hi) = foot.bounds();
                [
                    0.5 * (lo[0] + hi[0]),
                    0.5 * (lo[1] + hi[1]),
                    0.5 * (floor + ceiling),
                ]
            }
        }
    }
}

fn bounds2(v: &[P2]) -> (P2, P2) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in v {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

/// `n + 1` evenly spaced values from `a` to `b`, with `n` the steps of at most `delta`.
fn steps(a: f64, b: f64, delta: f64) -> Vec<f64> {
    let n = ((b - a) / delta).ceil().max(1.0) as usize;
    (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect()
}

/// Samples of the boundary surface, every surface point within `h` of one of them
/// (returned as `(samples, h)`), for a spacing `delta`.
fn surface(spec: &Spec, delta: f64) -> (Vec<P3>, f64) {
    let mut out = Vec::new();
    match spec {
        Spec::Sphere { c, r } => {
            // A latitude-longitude grid: a cell spans at most r·Δθ by r·Δφ.
            let nt = (PI * r / delta).ceil() as usize;
            let np = (TAU * r / delta).ceil() as usize;
            for i in 0..=nt {
                let th = PI * i as f64 / nt as f64;
                for j in 0..np {
                    let ph = TAU * j as f64 / np as f64;
                    out.push([
                        c[0] + r * th.sin() * ph.cos(),
                        c[1] + r * th.sin() * ph.sin(),
                        c[2] + r * th.cos(),
                    ]);
                }
            }
            (out, 2.0 * delta)
        }
        Spec::Cuboid { c, h, yaw } => {
            let (s, co) = yaw.sin_cos();
            for axis in 0..3 {
                let (j, k) = ((axis + 1) % 3, (axis + 2) % 3);
                for sign in [-1.0, 1.0] {
                    for u in steps(-h[j], h[j], delta) {
                        for v in steps(-h[k], h[k], delta) {
                            let mut l = [0.0; 3];
                            (l[axis], l[j], l[k]) = (sign * h[axis], u, v);
                            out.push([
                                c[0] + co * l[0] - s * l[1],
                                c[1] + s * l[0] + co * l[1],
                                c[2] + l[2],
                            ]);
                        }
                    }
                }
            }
            (out, 2.0 * delta)
        }
        Spec::Extruded {
            foot,
            floor,
            ceiling,
            ..
        } => extruded_surface(foot, *floor, *ceiling, delta),
    }
}

/// The walls (outline × altitudes) and the two caps (a grid over the footprint, kept
/// where the oracle's own inside test says so; the rim is on the walls).
fn extruded_surface(foot: &Foot, floor: f64, ceiling: f64, delta: f64) -> (Vec<P3>, f64) {
    let mut out = Vec::new();
    let ring = foot.outline(delta);
    for z in steps(floor, ceiling, delta) {
        out.extend(ring.iter().map(|o| [o[0], o[1], z]));
    }
    let (lo, hi) = bounds2(&ring);
    for x in steps(lo[0], hi[0], delta) {
        for y in steps(lo[1], hi[1], delta) {
            if foot.contains([x, y]) {
                out.push([x, y, floor]);
                out.push([x, y, ceiling]);
            }
        }
    }
    (out, 3.0 * delta)
}

/// Every law at `p`; `samples` with resolution `h` (may be empty).
fn check_at(shape: &Shape3, spec: &Spec, p: P3, samples: &[P3], h: f64) -> Result<(), String> {
    let big = p.iter().fold(spec.size(), |m, x| m.max(x.abs()));
    let tol = 1e-9 * big;
    let pr = shape.project(p);
    let (sd, d) = (shape.signed_distance(p), shape.distance(p));
    let fin = |v: P3| v.iter().all(|x| x.is_finite());
    let ctx = || format!("{spec:?} at {p:?}: {pr:?}, sd {sd}");
    if !(fin(pr.closest) && fin(pr.normal) && sd.is_finite() && d >= 0.0) {
        return Err(format!("non-finite or negative: {}", ctx()));
    }
    if (norm(pr.normal) - 1.0).abs() > 1e-12 {
        return Err(format!("normal not unit: {}", ctx()));
    }
    let c = shape.contains(p);
    if c != (sd <= 0.0) || c != (d == 0.0) || c != pr.inside || d != pr.distance {
        return Err(format!("contains {c}, distance {d} disagree: {}", ctx()));
    }
    let off = sub(p, pr.closest);
    let resid = sub(
        off,
        [sd * pr.normal[0], sd * pr.normal[1], sd * pr.normal[2]],
    );
    if norm(resid) > tol || (norm(off) - sd.abs()).abs() > tol {
        return Err(format!(
            "p − closest is not sd·normal (residual {resid:?}): {}",
            ctx()
        ));
    }
    let on = shape.signed_distance(pr.closest);
    if on.abs() > tol || shape.contains(pr.closest) != (on <= 0.0) {
        return Err(format!("closest reads {on} to the shape: {}", ctx()));
    }
    if let Some(want) = spec.sdf(p) {
        let on = spec.sdf(pr.closest).unwrap_or(0.0);
        if (sd - want).abs() > tol || on.abs() > tol {
            return Err(format!(
                "closed form {want} (and {on} at closest): {}",
                ctx()
            ));
        }
    }
    if !samples.is_empty() {
        let m = samples
            .iter()
            .map(|s| dist(p, *s))
            .fold(f64::INFINITY, f64::min);
        let mq = samples
            .iter()
            .map(|s| dist(pr.closest, *s))
            .fold(f64::INFINITY, f64::min);
        if sd.abs() > m + tol || sd.abs() < m - h || mq > h {
            return Err(format!(
                "samples: nearest {m} (closest's {mq}), h {h}: {}",
                ctx()
            ));
        }
    }
    Ok(())
}

/// A xorshift stream in [−1, 1), so that the fixed tests need no RNG crate.
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Query points: random ones in 1.5 × the shape's extent, the shape's middle, and
/// points a hair (1e-6 of the size) and a little (2 %) either side of random
/// boundary samples.
fn queries(spec: &Spec, samples: &[P3], n: usize, rng: &mut Stream) -> Vec<P3> {
    let (m, s) = (spec.middle(), spec.size());
    let mut out = vec![m];
    for _ in 0..n {
        out.push([
            m[0] + 1.5 * s * rng.next(),
            m[1] + 1.5 * s * rng.next(),
            m[2] + 1.5 * s * rng.next(),
        ]);
    }
    for _ in 0..n / 2 {
        let q = samples[((rng.next() + 1.0) * 0.5 * samples.len() as f64) as usize % samples.len()];
        let dir = sub(m, q);
        let l = norm(dir).max(1e-300);
        for t in [-0.02, -1e-6, 0.0, 1e-6, 0.02] {
            out.push([
                q[0] - t * s * dir[0] / l,
                q[1] - t * s * dir[1] / l,
                q[2] - t * s * dir[2] / l,
            ]);
        }
    }
    out
}

fn fixed_shapes() -> Vec<Spec> {
    let u = vec![
        [0.0, 0.0],
        [60.0, 0.0],
        [60.0, 60.0],
        [40.0, 60.0],
        [40.0, 20.0],
        [20.0, 20.0],
        [20.0, 60.0],
        [0.0, 60.0],
    ];
    let ext = |foot, floor, ceiling, cylinder| Spec::Extruded {
        foot,
        floor,
        ceiling,
        cylinder,
    };
    vec![
        Spec::Sphere {
            c: [100.0, -50.0, 300.0],
            r: 40.0,
        },
        Spec::Cuboid {
            c: [0.0, 0.0, 50.0],
            h: [30.0, 20.0, 10.0],
            yaw: 0.0,
        },
        Spec::Cuboid {
            c: [-5.0, 7.0, 20.0],
            h: [40.0, 10.0, 25.0],
            yaw: 0.7,
        },
        ext(
            Foot::Circle {
                c: [10.0, 20.0],
                r: 30.0,
            },
            0.0,
            50.0,
            true,
        ),
        ext(
            Foot::Circle {
                c: [10.0, 20.0],
                r: 30.0,
            },
            0.0,
            50.0,
            false,
        ),
        ext(
            Foot::Ellipse {
                c: [0.0, 0.0],
                ab: [50.0, 20.0],
                angle: 0.5,
            },
            10.0,
            40.0,
            false,
        ),
        ext(Foot::Polygon(u), -10.0, 30.0, false),
        ext(
            Foot::Polygon(vec![[0.0, 0.0], [50.0, 0.0], [50.0, 30.0], [0.0, 30.0]]),
            0.0,
            40.0,
            false,
        ),
    ]
}

#[test]
fn fixed_shapes_against_dense_boundary_samples_and_closed_forms() {
    let mut rng = Stream(0x3d3d_2027);
    for spec in fixed_shapes() {
        let shape = spec.build();
        let (samples, h) = surface(&spec, 1.0);
        let pts = queries(&spec, &samples, 120, &mut rng);
        for p in &pts {
            check_at(&shape, &spec, *p, &samples, h).unwrap();
        }
    }
}

#[test]
fn the_oracle_can_fail() {
    // The checks catch a wrong shape: the sphere queried against a slightly larger
    // sphere's oracle and samples, the L against the full square's.
    let spec = Spec::Sphere {
        c: [0.0; 3],
        r: 40.0,
    };
    let wrong = Spec::Sphere {
        c: [0.0; 3],
        r: 41.5,
    };
    let (samples, h) = surface(&wrong, 0.5);
    let shape = spec.build();
    assert!(check_at(&shape, &wrong, [100.0, 0.0, 0.0], &[], 0.0).is_err());
    assert!(check_at(
        &shape,
        &Spec::Sphere {
            c: [0.0; 3],
            r: 40.0
        },
        [100.0, 0.0, 0.0],
        &samples,
        h
    )
    .is_err());
    let l = vec![
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ];
    let sq = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
    let ls = Spec::Extruded {
        foot: Foot::Polygon(l),
        floor: 0.0,
        ceiling: 1.0,
        cylinder: false,
    };
    let ss = Spec::Extruded {
        foot: Foot::Polygon(sq),
        floor: 0.0,
        ceiling: 1.0,
        cylinder: false,
    };
    assert!(check_at(&ls.build(), &ss, [1.5, 1.5, 0.5], &[], 0.0).is_err());
}

#[test]
fn prism_over_a_square_is_the_cuboid_and_over_a_circle_the_cylinder() {
    let sq = Spec::Extruded {
        foot: Foot::Polygon(vec![
            [-30.0, -20.0],
            [30.0, -20.0],
            [30.0, 20.0],
            [-30.0, 20.0],
        ]),
        floor: 40.0,
        ceiling: 60.0,
        cylinder: false,
    };
    let pairs = [
        (
            sq.build(),
            Shape3::cuboid([0.0, 0.0, 50.0], [30.0, 20.0, 10.0], 0.0).unwrap(),
        ),
        (
            Shape3::prism(
                Shape::Circle(Circle::new([5.0, -3.0], 25.0).unwrap()),
                -10.0,
                70.0,
            )
            .unwrap(),
            Shape3::cylinder([5.0, -3.0], 25.0, -10.0, 70.0).unwrap(),
        ),
    ];
    let mut rng = Stream(0x00c0_b01d);
    for (a, b) in &pairs {
        for _ in 0..4000 {
            let p = [
                80.0 * rng.next(),
                80.0 * rng.next(),
                30.0 + 60.0 * rng.next(),
            ];
            let (pa, pb) = (a.project(p), b.project(p));
            let (sa, sb) = (a.signed_distance(p), b.signed_distance(p));
            assert!((sa - sb).abs() < 1e-9, "{p:?}: {sa} vs {sb}");
            assert_eq!(pa.inside, pb.inside, "{p:?}");
            // The nearest point is unique off the medial axis; there it may differ.
            if dist(pa.closest, pb.closest) > 1e-9 {
                assert!((dist(p, pa.closest) - dist(p, pb.closest)).abs() < 1e-9);
            }
            let (la, lb) = (a.aabb(), b.aabb());
            assert!(dist(la.0, lb.0) < 1e-12 && dist(la.1, lb.1) < 1e-12);
        }
    }
}

#[test]
fn signed_distance_is_1_lipschitz_and_contains_agrees() {
    let mut rng = Stream(0x11f5);
    for spec in fixed_shapes() {
        let shape = spec.build();
        let (m, s) = (spec.middle(), spec.size());
        let mut prev = m;
        for k in 0..3000 {
            // Alternate long jumps and short steps (1e-3 of the size).
            let r = if k % 2 == 0 { 1.5 * s } else { 1e-3 * s };
            let p = [
                prev[0] + r * rng.next(),
                prev[1] + r * rng.next(),
                prev[2] + r * rng.next(),
            ];
            let p = if dist(p, m) > 2.0 * s { m } else { p };
            let (a, b) = (shape.signed_distance(prev), shape.signed_distance(p));
            assert!(
                (a - b).abs() <= dist(p, prev) * (1.0 + 1e-12) + 1e-9 * s,
                "{spec:?} {prev:?} {p:?}"
            );
            assert_eq!(shape.contains(p), b <= 0.0);
            prev = p;
        }
    }
}

#[test]
fn constructors_name_the_key() {
    let key = |r: swarmsmc::Result<Shape3>| match r.unwrap_err() {
        swarmsmc::Error::Invalid { key, .. } => key,
        e => panic!("{e}"),
    };
    let c = || Shape::Circle(Circle::new([0.0, 0.0], 1.0).unwrap());
    assert_eq!(key(Shape3::sphere([0.0; 3], 0.0)), "radius");
    assert_eq!(key(Shape3::sphere([0.0, f64::NAN, 0.0], 1.0)), "center");
    assert_eq!(
        key(Shape3::cuboid([0.0; 3], [1.0, -1.0, 1.0], 0.0)),
        "half_extents"
    );
    assert_eq!(key(Shape3::cuboid([0.0; 3], [1.0; 3], f64::NAN)), "yaw");
    assert_eq!(key(Shape3::cylinder([0.0, 0.0], 1.0, 5.0, 4.0)), "ceiling");
    assert_eq!(
        key(Shape3::cylinder([0.0, 0.0], f64::INFINITY, 0.0, 4.0)),
        "radius"
    );
    assert_eq!(key(Shape3::prism(c(), f64::NAN, 4.0)), "floor");
    assert_eq!(key(Shape3::prism(c(), 0.0, f64::INFINITY)), "ceiling");
    assert_eq!(key(Shape3::prism(c(), 2.0, 2.0)), "ceiling");
}

// ---- proptest -----------------------------------------------------------------------

fn star(center: P2, r: f64) -> impl Strategy<Value = Vec<P2>> {
    (3usize..=12).prop_flat_map(move |n| {
        (
            prop::collection::vec(0.2f64..1.0, n),
            prop::collection::vec(0.2f64..1.0, n),
            0.0f64..TAU,
        )
            .prop_filter_map("a gap of π or more", move |(gaps, radii, phase)| {
                let total: f64 = gaps.iter().sum();
                if gaps.iter().any(|g| TAU * g / total >= 0.95 * PI) {
                    return None;
                }
                let mut a = phase;
                Some(
                    gaps.iter()
                        .zip(&radii)
                        .map(|(g, rho)| {
                            a += TAU * g / total;
                            [center[0] + r * rho * a.cos(), center[1] + r * rho * a.sin()]
                        })
                        .collect(),
                )
            })
    })
}

fn foot() -> impl Strategy<Value = Foot> {
    let c = (-1e4f64..1e4, -1e4f64..1e4);
    prop_oneof![
        (c.clone(), 1.0f64..500.0).prop_map(|((x, y), r)| Foot::Circle { c: [x, y], r }),
        (c.clone(), 1.0f64..500.0, 0.1f64..1.0, -PI..PI).prop_map(|((x, y), a, q, angle)| {
            Foot::Ellipse {
                c: [x, y],
                ab: [a, a * q],
                angle,
            }
        }),
        (c, 1.0f64..500.0)
            .prop_flat_map(|((x, y), r)| star([x, y], r))
            .prop_map(Foot::Polygon),
    ]
}

fn spec() -> impl Strategy<Value = Spec> {
    let c = (-1e4f64..1e4, -1e4f64..1e4, -1e3f64..1e4).prop_map(|(x, y, z)| [x, y, z]);
    let h = (1.0f64..300.0, 1.0f64..300.0, 1.0f64..300.0).prop_map(|(a, b, c)| [a, b, c]);
    prop_oneof![
        (c.clone(), 1.0f64..500.0).prop_map(|(c, r)| Spec::Sphere { c, r }),
        (c, h, prop_oneof![Just(0.0), -TAU..TAU]).prop_map(|(c, h, yaw)| Spec::Cuboid {
            c,
            h,
            yaw
        }),
        (foot(), -1e3f64..1e4, 1.0f64..500.0, any::<bool>()).prop_map(
            |(foot, floor, height, cylinder)| {
                Spec::Extruded {
                    foot,
                    floor,
                    ceiling: floor + height,
                    cylinder,
                }
            }
        ),
    ]
}

fn units() -> impl Strategy<Value = Vec<P3>> {
    prop::collection::vec(
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(x, y, z)| [x, y, z]),
        8..24,
    )
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_shapes_obey_the_laws(spec in spec(), unit in units()) {
        let shape = spec.build();
        let s = spec.size();
        // Spacing 1/30 of the largest extent: a few thousand samples.
        let (samples, h) = surface(&spec, s / 30.0);
        let m = spec.middle();
        let mut pts: Vec<P3> = unit.iter().map(|u| [m[0] + 1.5 * s * u[0], m[1] + 1.5 * s * u[1], m[2] + 1.5 * s * u[2]]).collect();
        // And just either side of a few boundary samples.
        for (k, q) in samples.iter().step_by(samples.len() / 5 + 1).enumerate() {
            let t = if k % 2 == 0 { 1e-7 } else { -1e-7 } * s;
            let d = sub(*q, m);
            let l = norm(d).max(1e-300);
            pts.push([q[0] + t * d[0] / l, q[1] + t * d[1] / l, q[2] + t * d[2] / l]);
        }
        for p in &pts {
            check_at(&shape, &spec, *p, &samples, h).map_err(TestCaseError::fail)?;
        }
        for w in pts.windows(2) {
            let (a, b) = (shape.signed_distance(w[0]), shape.signed_distance(w[1]));
            prop_assert!((a - b).abs() <= dist(w[0], w[1]) * (1.0 + 1e-12) + 1e-9 * (s + 2e4));
        }
        let (lo, hi) = shape.aabb();
        for q in &samples {
            let slack = 1e-9 * (s + 2e4);
            prop_assert!((0..3).all(|k| q[k] >= lo[k] - slack && q[k] <= hi[k] + slack), "{q:?} outside {lo:?}..{hi:?}");
        }
    }
}
