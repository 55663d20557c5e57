//! Batched segment-against-shape distances for the planner: the distance from a straight
//! leg `a–b` of a reference path to an obstacle (eq. 32's ρ, minimised over the leg), 0
//! when the leg touches or crosses it.
//!
//! Circles are exact (point-to-segment distance minus the radius). Convex polygon parts
//! and ellipses go through parry's GJK (`distance_support_map_support_map`), whose answer
//! is within a relative `sqrt(10·ε) ≈ 5e-8` of the true distance; it is lowered by
//! [`GJK_REL`] so that every value returned is a lower bound of the exact distance, and a
//! clearance check on it is never looser than the truth.
//!
//! A broad phase skips the pairs whose boxes are further apart than the caller's
//! cutoff: shapes sorted by the left edge of their box, each segment scans only those
//! that start left of its own right edge.

use super::{Shape, P2};
use parry2d_f64::math::{Isometry, Point, Vector};
use parry2d_f64::query::details::distance_support_map_support_map;
use parry2d_f64::shape::{ConvexPolygon, Segment};

/// Relative amount by which a GJK distance is lowered to make it a lower bound.
pub const GJK_REL: f64 = 1e-7;

#[derive(Debug, Clone)]
enum Geom {
    Circle(P2, f64),
    /// Convex parts with their boxes.
    Convex(Vec<(ConvexPolygon, (P2, P2))>),
    Ellipse(Isometry<f64>, super::ellipse::LocalEllipse),
}

/// The shapes of a planning query, ready for batched segment distances.
#[derive(Debug, Clone)]
pub struct SegmentField {
    geoms: Vec<Geom>,
    boxes: Vec<(P2, P2)>,
}

fn seg_box(a: P2, b: P2) -> (P2, P2) {
    (
        [a[0].min(b[0]), a[1].min(b[1])],
        [a[0].max(b[0]), a[1].max(b[1])],
    )
}

/// The gap between two boxes (0 when they overlap): a lower bound of the distance of
/// anything inside one to anything inside the other.
fn box_gap(p: &(P2, P2), q: &(P2, P2)) -> f64 {
    let dx = (q.0[0] - p.1[0]).max(p.0[0] - q.1[0]).max(0.0);
    let dy = (q.0[1] - p.1[1]).max(p.0[1] - q.1[1]).max(0.0);
    dx.hypot(dy)
}

/// Distance from `q` to the segment `a–b`.
pub fn point_segment_distance(q: P2, a: P2, b: P2) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (qx, qy) = (q[0] - a[0], q[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        ((qx * dx + qy * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (qx - t * dx).hypot(qy - t * dy)
}

fn gjk(pos: &Isometry<f64>, seg: &Segment, g: &impl parry2d_f64::shape::SupportMap) -> f64 {
    // distance_support_map_support_map takes the pose of the second shape relative to
    // the first; the segment is in world coordinates (identity pose).
    let d = distance_support_map_support_map(pos, seg, g);
    (d * (1.0 - GJK_REL)).max(0.0)
}

impl SegmentField {
    /// The query structure for `shapes` (polygons are taken by their convex parts).
    pub fn new(shapes: &[Shape]) -> Self {
        let geoms = shapes.iter().map(Self::geom).collect();
        let boxes = shapes.iter().map(|s| s.aabb()).collect();
        Self { geoms, boxes }
    }

    fn geom(s: &Shape) -> Geom {
        match s {
            Shape::Circle(c) => Geom::Circle(c.center, c.radius),
            Shape::Polygon(p) => Geom::Convex(
                p.parts()
                    .into_iter()
                    .filter_map(|v| {
                        let bx = v.iter().fold(
                            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
                            |(lo, hi), q| {
                                (
                                    [lo[0].min(q[0]), lo[1].min(q[1])],
                                    [hi[0].max(q[0]), hi[1].max(q[1])],
                                )
                            },
                        );
                        let pts = v.iter().map(|q| Point::new(q[0], q[1])).collect();
                        ConvexPolygon::from_convex_polyline_unmodified(pts).map(|c| (c, bx))
                    })
                    .collect(),
            ),
            Shape::Ellipse(e) => Geom::Ellipse(
                Isometry::new(Vector::new(e.center[0], e.center[1]), e.angle),
                e.local(),
            ),
        }
    }

    /// How many shapes.
    pub fn len(&self) -> usize {
        self.geoms.len()
    }

    /// Whether there are no shapes.
    pub fn is_empty(&self) -> bool {
        self.geoms.is_empty()
    }

    /// A lower bound (exact for circles, within [`GJK_REL`] otherwise) of the distance
    /// from the segment `a–b` to shape `k`; 0 when they meet.
    pub fn distance(&self, k: usize, a: P2, b: P2) -> f64 {
        let seg = Segment::new(Point::new(a[0], a[1]), Point::new(b[0], b[1]));
        match &self.geoms[k] {
            Geom::Circle(c, r) => (point_segment_distance(*c, a, b) - r).max(0.0),
            Geom::Convex(parts) => {
                let sb = seg_box(a, b);
                let mut best = f64::INFINITY;
                for (cp, bx) in parts {
                    if box_gap(&sb, bx) < best {
                        best = best.min(gjk(&Isometry::identity(), &seg, cp));
                    }
                }
                best
            }
            Geom::Ellipse(pos, le) => gjk(pos, &seg, le),
        }
    }

    /// Distances of each segment `a[m]–b[m]` to each shape `k`, capped at `cutoff[k]`:
    /// row-major `(M, n)`. Pairs whose boxes are `cutoff[k]` or more apart are not
    /// measured and read `cutoff[k]` (a lower bound, enough to pass a clearance check of
    /// at most `cutoff[k]`).
    pub fn distances(&self, a: &[P2], b: &[P2], cutoff: &[f64]) -> Vec<f64> {
        let n = self.len();
        let mut order: Vec<usize> = (0..n).collect();
        let left = |k: usize| self.boxes[k].0[0] - cutoff[k];
        order.sort_by(|&i, &j| left(i).total_cmp(&left(j)));
        let lefts: Vec<f64> = order.iter().map(|&k| left(k)).collect();
        let mut out = Vec::with_capacity(a.len() * n);
        for (&p, &q) in a.iter().zip(b) {
            let row = out.len();
            out.extend_from_slice(cutoff);
            let sb = seg_box(p, q);
            let end = lefts.partition_point(|&x| x <= sb.1[0]);
            for &k in &order[..end] {
                if box_gap(&sb, &self.boxes[k]) < cutoff[k] {
                    out[row + k] = self.distance(k, p, q).min(cutoff[k]);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::{Circle, Ellipse, Polygon};

    /// Brute force: the smallest point distance over a fine sampling of the segment.
    fn sampled(s: &Shape, a: P2, b: P2) -> f64 {
        (0..=20_000)
            .map(|i| {
                let t = i as f64 / 20_000.0;
                s.distance([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn shapes() -> Vec<Shape> {
        vec![
            Shape::Circle(Circle::new([0.0, 0.0], 100.0).unwrap()),
            Shape::Polygon(
                Polygon::new(&[
                    [500.0, 0.0],
                    [900.0, 0.0],
                    [900.0, 400.0],
                    [700.0, 100.0],
                    [500.0, 400.0],
                ])
                .unwrap(),
            ),
            Shape::Ellipse(Ellipse::new([-600.0, 300.0], [300.0, 80.0], 0.7).unwrap()),
        ]
    }

    #[test]
    fn distances_are_lower_bounds_within_sampling_error() {
        let f = SegmentField::new(&shapes());
        let segs = [
            ([-300.0, 200.0], [300.0, 250.0]),
            ([700.0, 300.0], [700.0, 800.0]), // into the notch of the concave polygon
            ([-1000.0, -200.0], [-200.0, 700.0]),
            ([-50.0, -50.0], [50.0, 50.0]),   // crosses the circle
            ([600.0, 200.0], [600.0, 200.0]), // a point inside the polygon
        ];
        for (k, s) in shapes().iter().enumerate() {
            for &(a, b) in &segs {
                let d = f.distance(k, a, b);
                let oracle = sampled(s, a, b);
                // Sampling overestimates by at most (step/2)^2/(2 d) for curves; 0.05 ft.
                assert!(
                    d <= oracle + 1e-9 && d >= oracle - 0.05,
                    "{k} {a:?}-{b:?}: {d} vs {oracle}"
                );
            }
        }
    }

    #[test]
    fn broad_phase_caps_far_pairs_and_keeps_near_ones() {
        let sh = shapes();
        let f = SegmentField::new(&sh);
        let a = [[-300.0, 200.0], [5000.0, 5000.0]];
        let b = [[300.0, 250.0], [5100.0, 5000.0]];
        let cut = [150.0, 150.0, 150.0];
        let d = f.distances(&a, &b, &cut);
        for k in 0..3 {
            assert_eq!(d[3 + k], 150.0);
            let exact = f.distance(k, a[0], b[0]).min(150.0);
            assert_eq!(d[k], exact);
        }
    }
}
