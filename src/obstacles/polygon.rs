//! A simple polygon: convex ones become a parry `ConvexPolygon`; concave ones are
//! triangulated by parry's ear clipping, merged into convex parts by parry's
//! Hertel–Mehlhorn, and queried as a parry `Compound`. Distances to the union are exact.

use super::{check_point, Projection, P2};
use crate::error::{Error, Result};
use parry2d_f64::math::{Isometry, Point};
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::{Compound, ConvexPolygon, SharedShape, TriMesh};
use parry2d_f64::transformation::hertel_mehlhorn;

#[derive(Debug, Clone)]
enum Parts {
    Convex(ConvexPolygon),
    Compound(Compound),
}

/// A simple polygon obstacle (a no-fly zone), in either winding.
#[derive(Debug, Clone)]
pub struct Polygon {
    /// Vertices, counter-clockwise, without repeats.
    verts: Vec<P2>,
    parts: Parts,
    n_parts: usize,
}

fn cross(o: P2, a: P2, b: P2) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Signed area (> 0 for counter-clockwise), relative to the first vertex so that a
/// small polygon far from the origin keeps its sign.
fn signed_area(v: &[P2]) -> f64 {
    let n = v.len();
    if n < 3 {
        return 0.0;
    }
    let o = v[0];
    let mut a2 = 0.0;
    for i in 1..n - 1 {
        a2 += cross(o, v[i], v[i + 1]);
    }
    0.5 * a2
}

/// Whether o→a and o→b are collinear to round-off (relative to their lengths).
fn collinear(o: P2, a: P2, b: P2) -> bool {
    let la = (a[0] - o[0]).hypot(a[1] - o[1]);
    let lb = (b[0] - o[0]).hypot(b[1] - o[1]);
    cross(o, a, b).abs() <= 1e-12 * la * lb
}

/// Whether closed segments ab and cd intersect.
fn segments_intersect(a: P2, b: P2, c: P2, d: P2) -> bool {
    let d1 = cross(c, d, a);
    let d2 = cross(c, d, b);
    let d3 = cross(a, b, c);
    let d4 = cross(a, b, d);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: P2, q: P2, r: P2| {
        r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// Drops repeated consecutive vertices and vertices exactly between their neighbours.
fn clean(v: &[P2]) -> Vec<P2> {
    let mut out: Vec<P2> = Vec::with_capacity(v.len());
    for &p in v {
        if out.last() != Some(&p) {
            out.push(p);
        }
    }
    while out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    // Remove collinear vertices (relative to the edge lengths) until none are left.
    let mut changed = true;
    while changed && out.len() > 3 {
        changed = false;
        let n = out.len();
        for i in 0..n {
            let (a, b, c) = (out[(i + n - 1) % n], out[i], out[(i + 1) % n]);
            let scale = ((b[0] - a[0]).hypot(b[1] - a[1])) * ((c[0] - b[0]).hypot(c[1] - b[1]));
            let dot = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]);
            if cross(a, b, c).abs() <= 1e-14 * scale && dot > 0.0 {
                out.remove(i);
                changed = true;
                break;
            }
        }
    }
    out
}

fn to_points(v: &[P2]) -> Vec<Point<f64>> {
    v.iter().map(|p| Point::new(p[0], p[1])).collect()
}

/// The most vertices a polygon may have. The simplicity check, the ear clipping and
/// the merge into convex parts cost O(n²) to O(n³) (measured: 0.09 s at 1000 vertices,
/// 0.7 s at 2000, 2.6 s at 4000), so larger outlines are refused with a clear error
/// rather than stalling a load; split a larger no-fly zone into several polygons.
pub const MAX_VERTICES: usize = 2000;

impl Polygon {
    /// A polygon from its vertices (either winding, not closed). It must have at least
    /// three distinct vertices, a non-zero area, no self-intersection, and at most
    /// [`MAX_VERTICES`] vertices.
    pub fn new(vertices: &[P2]) -> Result<Self> {
        if vertices.len() > MAX_VERTICES {
            return Err(Error::invalid(
                "vertices",
                format!(
                    "at most {MAX_VERTICES} vertices are supported, got {} (split the outline into several polygons)",
                    vertices.len()
                ),
            ));
        }
        for (i, &p) in vertices.iter().enumerate() {
            check_point(&format!("vertices[{i}]"), p)?;
        }
        let mut v = clean(vertices);
        if v.len() < 3 {
            return Err(Error::invalid(
                "vertices",
                format!("need at least 3 distinct vertices, got {}", v.len()),
            ));
        }
        let n = v.len();
        for i in 0..n {
            if crate::interrupt::poll() {
                return Err(Error::invalid("vertices", "interrupted"));
            }
            for j in (i + 1)..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                let (a, b) = (v[i], v[(i + 1) % n]);
                let (c, d) = (v[j], v[(j + 1) % n]);
                if adjacent {
                    // Adjacent edges share a vertex; they must not fold back over each other.
                    let (o, p, q) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                    let dot = (p[0] - o[0]) * (q[0] - o[0]) + (p[1] - o[1]) * (q[1] - o[1]);
                    if collinear(o, p, q) && dot > 0.0 {
                        return Err(Error::invalid(
                            "vertices",
                            format!("edges {i} and {j} overlap (the polygon folds back)"),
                        ));
                    }
                } else if segments_intersect(a, b, c, d) {
                    return Err(Error::invalid(
                        "vertices",
                        format!("the polygon is not simple: edge {i} crosses edge {j}"),
                    ));
                }
            }
        }
        let area = signed_area(&v);
        if area == 0.0 || !area.is_finite() {
            return Err(Error::invalid("vertices", "the polygon has zero area"));
        }
        if area < 0.0 {
            v.reverse();
        }
        let convex = (0..n).all(|i| cross(v[i], v[(i + 1) % n], v[(i + 2) % n]) >= 0.0);
        let (parts, n_parts) = if convex {
            let cp = ConvexPolygon::from_convex_polyline_unmodified(to_points(&v))
                .ok_or_else(|| Error::invalid("vertices", "degenerate convex polygon"))?;
            (Parts::Convex(cp), 1)
        } else {
            let pieces = decompose(&v)?;
            let k = pieces.len();
            let shapes = pieces
                .into_iter()
                .map(|cp| (Isometry::identity(), SharedShape::new(cp)))
                .collect::<Vec<_>>();
            (Parts::Compound(Compound::new(shapes)), k)
        };
        Ok(Self {
            verts: v,
            parts,
            n_parts,
        })
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[P2] {
        &self.verts
    }

    /// How many convex parts the polygon was split into (1 if convex).
    pub fn n_parts(&self) -> usize {
        self.n_parts
    }

    /// The convex parts, each as a counter-clockwise vertex list.
    pub fn parts(&self) -> Vec<Vec<P2>> {
        let pts = |c: &ConvexPolygon| c.points().iter().map(|p| [p.x, p.y]).collect::<Vec<_>>();
        match &self.parts {
            Parts::Convex(c) => vec![pts(c)],
            Parts::Compound(c) => c
                .shapes()
                .iter()
                .filter_map(|(_, s)| s.as_convex_polygon().map(pts))
                .collect(),
        }
    }

    /// Area centroid.
    pub fn centroid(&self) -> P2 {
        let v = &self.verts;
        let n = v.len();
        let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
        let o = v[0];
        for i in 0..n {
            let (p, q) = (
                [v[i][0] - o[0], v[i][1] - o[1]],
                [v[(i + 1) % n][0] - o[0], v[(i + 1) % n][1] - o[1]],
            );
            let c = p[0] * q[1] - q[0] * p[1];
            a2 += c;
            cx += (p[0] + q[0]) * c;
            cy += (p[1] + q[1]) * c;
        }
        [o[0] + cx / (3.0 * a2), o[1] + cy / (3.0 * a2)]
    }

    fn solid_query(&self, p: P2) -> (bool, P2) {
        let id = Isometry::identity();
        let pt = Point::new(p[0], p[1]);
        let pr = match &self.parts {
            Parts::Convex(c) => c.project_point(&id, &pt, true),
            Parts::Compound(c) => c.project_point(&id, &pt, true),
        };
        (pr.is_inside, [pr.point.x, pr.point.y])
    }

    /// The nearest point on the boundary edges, with the edge's outward normal.
    fn nearest_edge_point(&self, p: P2) -> (P2, P2, f64) {
        let v = &self.verts;
        let n = v.len();
        let mut best = (v[0], [0.0, 0.0], f64::INFINITY);
        for i in 0..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            let e = [b[0] - a[0], b[1] - a[1]];
            let l2 = e[0] * e[0] + e[1] * e[1];
            let t = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / l2).clamp(0.0, 1.0);
            let q = [a[0] + t * e[0], a[1] + t * e[1]];
            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if d2 < best.2 {
                let l = l2.sqrt();
                best = (q, [e[1] / l, -e[0] / l], d2);
            }
        }
        best
    }

    /// Exact projection. Outside: parry's nearest point of the convex parts. Inside: the
    /// nearest point of the boundary edges, so that the push points out of the polygon.
    pub fn project(&self, p: P2) -> Projection {
        let (inside, q) = self.solid_query(p);
        if !inside {
            let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
            let d = dx.hypot(dy);
            if d > 0.0 {
                return Projection {
                    closest: q,
                    distance: d,
                    inside: false,
                    normal: [dx / d, dy / d],
                    curvature_radius: if self.is_vertex(q) {
                        0.0
                    } else {
                        f64::INFINITY
                    },
                };
            }
        }
        let (q, en, d2) = self.nearest_edge_point(p);
        let d = d2.sqrt();
        let normal = if d > 0.0 {
            [(q[0] - p[0]) / d, (q[1] - p[1]) / d]
        } else {
            en
        };
        Projection {
            closest: q,
            distance: 0.0,
            inside: true,
            normal,
            curvature_radius: if self.is_vertex(q) {
                0.0
            } else {
                f64::INFINITY
            },
        }
    }

    /// Whether `q` is (to round-off) one of the vertices.
    fn is_vertex(&self, q: P2) -> bool {
        self.verts.iter().any(|v| {
            let tol = 1e-9 * (1.0 + v[0].abs().max(v[1].abs()));
            (v[0] - q[0]).abs() <= tol && (v[1] - q[1]).abs() <= tol
        })
    }

    /// Distance, 0 on or inside.
    pub fn distance(&self, p: P2) -> f64 {
        let (inside, q) = self.solid_query(p);
        if inside {
            0.0
        } else {
            (p[0] - q[0]).hypot(p[1] - q[1])
        }
    }

    /// Signed distance: [`Polygon::distance`] outside; on or inside, minus the distance
    /// to the nearest point of the outline (not to a convex part's internal edge).
    pub fn signed_distance(&self, p: P2) -> f64 {
        let d = self.distance(p);
        if d > 0.0 {
            return d;
        }
        -self.nearest_edge_point(p).2.sqrt() + 0.0
    }

    /// Point-in-polygon (closed).
    pub fn contains(&self, p: P2) -> bool {
        self.distance(p) == 0.0
    }

    /// Bounding box.
    pub fn aabb(&self) -> (P2, P2) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for v in &self.verts {
            for k in 0..2 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        (lo, hi)
    }
}

/// Ear clipping (parry's `TriMesh::from_polygon`) then Hertel–Mehlhorn (parry).
fn decompose(v: &[P2]) -> Result<Vec<ConvexPolygon>> {
    let pts = to_points(v);
    // parry's TriMesh::new unwraps internally; a validated simple polygon never trips it,
    // but keep a panic from ever crossing into Python.
    let mesh = std::panic::catch_unwind(|| TriMesh::from_polygon(pts.clone()))
        .ok()
        .flatten()
        .ok_or_else(|| Error::invalid("vertices", "could not triangulate the polygon"))?;
    let idx: Vec<[u32; 3]> = mesh.indices().to_vec();
    let area = signed_area(v).abs();
    let merged = to_convex(
        hertel_mehlhorn(&pts, &idx)
            .into_iter()
            .map(|piece| piece.iter().map(|q| [q.x, q.y]).collect()),
    );
    // The parts must tile the polygon exactly; a sliver the triangulation mishandled
    // (a folded spike, say) shows up as a missing area.
    let tiles = |parts: &[(ConvexPolygon, f64)]| {
        (parts.iter().map(|p| p.1).sum::<f64>() - area).abs() <= 1e-9 * area
    };
    if tiles(&merged) {
        return Ok(merged.into_iter().map(|p| p.0).collect());
    }
    let triangles = to_convex(
        idx.iter()
            .map(|t| t.iter().map(|&k| v[k as usize]).collect()),
    );
    if tiles(&triangles) {
        return Ok(triangles.into_iter().map(|p| p.0).collect());
    }
    let got: f64 = triangles.iter().map(|p| p.1).sum();
    Err(Error::invalid(
        "vertices",
        format!("could not split the polygon into convex parts exactly (parts cover {got} of {area} ft²); remove near-degenerate spikes"),
    ))
}

/// Cleaned, counter-clockwise convex parts with their areas (degenerate ones dropped).
fn to_convex(pieces: impl Iterator<Item = Vec<P2>>) -> Vec<(ConvexPolygon, f64)> {
    let mut out = Vec::new();
    for p in pieces {
        let mut p = clean(&p);
        if p.len() < 3 {
            continue;
        }
        if signed_area(&p) < 0.0 {
            p.reverse();
        }
        let a = signed_area(&p);
        if a <= 0.0 {
            continue;
        }
        if let Some(cp) = ConvexPolygon::from_convex_polyline_unmodified(to_points(&p)) {
            out.push((cp, a));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_shape(cw: bool) -> Polygon {
        let mut v = vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        if cw {
            v.reverse();
        }
        Polygon::new(&v).unwrap()
    }

    #[test]
    fn concave_l_is_split_and_exact_in_both_windings() {
        for cw in [false, true] {
            let p = l_shape(cw);
            assert!(p.n_parts() >= 2);
            // In the notch, 0.5 from both inner edges; beyond the outer corner, radial.
            assert!((p.distance([1.5, 1.5]) - 0.5).abs() < 1e-12);
            assert!((p.distance([3.0, 2.0]) - 2.0f64.sqrt()).abs() < 1e-12);
            assert_eq!(p.distance([0.5, 0.5]), 0.0);
            assert!(!p.contains([1.5, 1.5]));
            let pr = p.project([0.5, 1.9]);
            assert!(pr.inside && (pr.closest[1] - 2.0).abs() < 1e-12 && pr.normal == [0.0, 1.0]);
        }
    }

    #[test]
    fn refuses_more_than_max_vertices() {
        let star = |n: usize| -> Vec<P2> {
            (0..n)
                .map(|k| {
                    let t = k as f64 * std::f64::consts::TAU / n as f64;
                    let r = if k % 2 == 0 { 1000.0 } else { 700.0 };
                    [r * t.cos(), r * t.sin()]
                })
                .collect()
        };
        // (The largest allowed one is built in tests/python/test_reliability.py, in a
        // release build: 0.7 s there, half a minute unoptimised.)
        assert!(Polygon::new(&star(64)).is_ok());
        let e = Polygon::new(&star(MAX_VERTICES + 2))
            .unwrap_err()
            .to_string();
        assert!(e.contains("at most 2000 vertices"), "{e}");
    }

    #[test]
    fn rejects_bowtie_and_too_few_vertices() {
        assert!(Polygon::new(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]).is_err());
        assert!(Polygon::new(&[[0.0, 0.0], [1.0, 1.0]]).is_err());
        assert!(Polygon::new(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_err());
    }

    /// Whether `a`–`b` is an edge of the outline (in either direction).
    fn on_outline(p: &Polygon, a: P2, b: P2) -> bool {
        let v = p.vertices();
        let n = v.len();
        (0..n).any(|i| {
            let (c, d) = (v[i], v[(i + 1) % n]);
            (c == a && d == b) || (c == b && d == a)
        })
    }

    #[test]
    fn signed_distance_inside_is_to_the_outline_not_to_a_part() {
        // A U: the notch x ∈ [1, 2], y ∈ [1, 3] is cut from the 3 × 3 square. The depth
        // of an inside point is its distance to the nearest of the eight outline edges,
        // worked out by hand below.
        let u = Polygon::new(&[
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 3.0],
            [2.0, 3.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 3.0],
            [0.0, 3.0],
        ])
        .unwrap();
        assert!(u.n_parts() >= 2);
        for (p, depth) in [
            ([0.5, 0.5], 0.5), // as close to x = 0 as to y = 0
            ([1.5, 0.4], 0.4), // under the notch: its floor y = 1 is 0.6 away
            ([1.5, 0.7], 0.3), // the notch's floor
            ([0.3, 2.0], 0.3), // the left arm's outer wall
            ([0.9, 2.5], 0.1), // the notch's left wall
            ([2.5, 0.5], 0.5),
        ] {
            let sd = u.signed_distance(p);
            assert!((sd + depth).abs() < 1e-12, "{p:?}: {sd} vs −{depth}");
        }
        // Beside every internal edge of the split (an edge of a part that is not on the
        // outline), a hair inside: the depth is the distance to the outline (brute
        // force over its eight edges), never the hair to the internal edge.
        let seg = |p: P2, a: P2, b: P2| {
            let e = [b[0] - a[0], b[1] - a[1]];
            let t = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / (e[0] * e[0] + e[1] * e[1]))
                .clamp(0.0, 1.0);
            (p[0] - a[0] - t * e[0]).hypot(p[1] - a[1] - t * e[1])
        };
        let v = u.vertices().to_vec();
        let outline = |p: P2| {
            (0..v.len())
                .map(|i| seg(p, v[i], v[(i + 1) % v.len()]))
                .fold(f64::INFINITY, f64::min)
        };
        let mut internal = 0;
        for part in u.parts() {
            let m = part.len();
            for i in 0..m {
                let (a, b) = (part[i], part[(i + 1) % m]);
                if on_outline(&u, a, b) {
                    continue;
                }
                internal += 1;
                // 1e-6 off the edge's midpoint, towards the part's own centre.
                let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
                let c = part
                    .iter()
                    .fold([0.0, 0.0], |s, q| [s[0] + q[0], s[1] + q[1]]);
                let c = [c[0] / m as f64, c[1] / m as f64];
                let l = (c[0] - mid[0]).hypot(c[1] - mid[1]);
                let hair = [
                    mid[0] + 1e-6 * (c[0] - mid[0]) / l,
                    mid[1] + 1e-6 * (c[1] - mid[1]) / l,
                ];
                let (sd, want) = (u.signed_distance(hair), outline(hair));
                assert!(
                    want > 0.1 && (sd + want).abs() < 1e-12,
                    "{hair:?}: {sd} vs −{want}"
                );
            }
        }
        assert!(internal >= 1);
        // On the outline 0, outside exactly ρ.
        assert_eq!(u.signed_distance([1.5, 1.0]), 0.0);
        for p in [[1.5, 2.0], [4.0, 4.0], [-1.0, 1.0]] {
            assert_eq!(u.signed_distance(p).to_bits(), u.distance(p).to_bits());
        }
    }
}
