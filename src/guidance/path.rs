//! A reference path: a polyline whose corners are rounded into circular arcs, so that
//! the tangent is continuous and the curvature bounded (docs/paper.md, "Reference trajectory").

use crate::error::{positive, Error, Result};
use crate::obstacles::P2;

#[derive(Debug, Clone, Copy)]
enum Seg {
    Line { a: P2, dir: P2 },
    Arc { c: P2, r: f64, phi0: f64, sign: f64 },
}

/// Where the path is at an arc length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// Position, ft.
    pub p: P2,
    /// Unit tangent.
    pub t: P2,
    /// Curvature vector `κ·n̂` (points to the centre of turn), 1/ft.
    pub kn: P2,
}

/// A polyline with each corner replaced by an arc of radius `turn_radius`, tangent to
/// both legs. Where two corners are too close for the full radius, the arc shrinks to
/// use at most half of each leg.
#[derive(Debug, Clone)]
pub struct RoundedPath {
    segs: Vec<Seg>,
    /// Cumulative arc length at the start of each segment, plus the total.
    cum: Vec<f64>,
    /// The smallest arc radius actually used (infinite without arcs).
    pub min_radius: f64,
    /// Per segment, a box `[x0, y0, x1, y1]` holding every point [`RoundedPath::eval`]
    /// gives on it (widened for round-off): [`RoundedPath::nearest`] skips a segment
    /// whose box is farther than the best point found.
    boxes: Vec<[f64; 4]>,
    /// Per arc segment, `eval` at its start and its end (as `nearest` computes them).
    ends: Vec<[P2; 2]>,
}

fn unit(a: P2, b: P2) -> (P2, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l = dx.hypot(dy);
    ([dx / l, dy / l], l)
}

impl RoundedPath {
    /// Each of `waypoints`' corners as [`RoundedPath::new`] rounds it: its turn angle θ
    /// (rad) and the radius of its arc, both 0 at the two ends, at a repeat of the point
    /// before (dropped), and where the legs go straight on. An arc below `turn_radius`
    /// is a corner whose legs were too short for it (its tangents take half of a leg).
    pub fn corner_arcs(waypoints: &[P2], turn_radius: f64) -> Result<Vec<(f64, f64)>> {
        positive("turn_radius", turn_radius)?;
        let w = distinct(waypoints)?;
        let legs: Vec<(P2, f64)> = (0..w.len() - 1).map(|i| unit(w[i], w[i + 1])).collect();
        let c = corners(&legs, turn_radius);
        let mut out = vec![(0.0, 0.0); waypoints.len()];
        let mut k = 0;
        for i in 0..waypoints.len() {
            if i == 0 || waypoints[i] != waypoints[i - 1] {
                out[i] = (c.theta[k], c.rad[k]);
                k += 1;
            }
        }
        Ok(out)
    }

    /// Builds the path from at least two waypoints.
    pub fn new(waypoints: &[P2], turn_radius: f64) -> Result<Self> {
        positive("turn_radius", turn_radius)?;
        let w = distinct(waypoints)?;
        let m = w.len();
        let legs: Vec<(P2, f64)> = (0..m - 1).map(|i| unit(w[i], w[i + 1])).collect();
        let Corners {
            tl,
            rad,
            theta,
            sgn,
        } = corners(&legs, turn_radius);
        let mut segs = Vec::new();
        let mut min_radius = f64::INFINITY;
        let mut cursor = w[0];
        for i in 0..m - 1 {
            let (d, _) = legs[i];
            let end = [
                w[i + 1][0] - tl[i + 1] * d[0],
                w[i + 1][1] - tl[i + 1] * d[1],
            ];
            if (end[0] - cursor[0]).hypot(end[1] - cursor[1]) > 0.0 {
                segs.push((
                    Seg::Line { a: cursor, dir: d },
                    (end[0] - cursor[0]).hypot(end[1] - cursor[1]),
                ));
            }
            cursor = end;
            let j = i + 1;
            if j < m - 1 && theta[j] > 0.0 && rad[j] > 0.0 {
                let r = rad[j];
                let s = sgn[j];
                // Centre on the inside of the turn, one radius from the tangent point.
                let nrm = [-d[1] * s, d[0] * s];
                let c = [cursor[0] + r * nrm[0], cursor[1] + r * nrm[1]];
                let phi0 = (cursor[1] - c[1]).atan2(cursor[0] - c[0]);
                segs.push((
                    Seg::Arc {
                        c,
                        r,
                        phi0,
                        sign: s,
                    },
                    r * theta[j],
                ));
                min_radius = min_radius.min(r);
                let (d1, _) = legs[j];
                cursor = [w[j][0] + tl[j] * d1[0], w[j][1] + tl[j] * d1[1]];
            }
        }
        let mut cum = Vec::with_capacity(segs.len() + 1);
        let mut acc = 0.0;
        let mut out = Vec::with_capacity(segs.len());
        for (s, l) in segs {
            cum.push(acc);
            acc += l;
            out.push(s);
        }
        cum.push(acc);
        let mut path = Self {
            segs: out,
            cum,
            min_radius,
            boxes: Vec::new(),
            ends: Vec::new(),
        };
        path.boxes = (0..path.segs.len()).map(|k| path.seg_box(k)).collect();
        path.ends = (0..path.segs.len())
            .map(|k| {
                let (c0, len) = (path.cum[k], path.cum[k + 1] - path.cum[k]);
                [path.eval(c0).p, path.eval(c0 + len).p]
            })
            .collect();
        Ok(path)
    }

    /// A box around segment `k`'s points: a line's end points, an arc's whole circle,
    /// widened by 1e-9 of the coordinates' scale (the points' round-off is ~1e-16 of it).
    fn seg_box(&self, k: usize) -> [f64; 4] {
        let (lo, hi) = match self.segs[k] {
            Seg::Line { a, dir } => {
                let l = self.cum[k + 1] - self.cum[k];
                let b = [a[0] + l * dir[0], a[1] + l * dir[1]];
                (
                    [a[0].min(b[0]), a[1].min(b[1])],
                    [a[0].max(b[0]), a[1].max(b[1])],
                )
            }
            Seg::Arc { c, r, .. } => ([c[0] - r, c[1] - r], [c[0] + r, c[1] + r]),
        };
        let scale = lo.iter().chain(&hi).fold(1.0f64, |m, v| m.max(v.abs()));
        let w = 1e-9 * scale;
        [lo[0] - w, lo[1] - w, hi[0] + w, hi[1] + w]
    }

    /// A lower bound, with margin, on the distance from `q` to any point of segment
    /// `k`: when it exceeds the best distance found, the segment cannot improve on it.
    fn seg_lower_bound(&self, k: usize, q: P2) -> f64 {
        let [x0, y0, x1, y1] = self.boxes[k];
        let dx = (x0 - q[0]).max(q[0] - x1).max(0.0);
        let dy = (y0 - q[1]).max(q[1] - y1).max(0.0);
        (dx * dx + dy * dy).sqrt() * (1.0 - 1e-12)
    }

    /// Total arc length, ft.
    pub fn length(&self) -> f64 {
        *self.cum.last().unwrap_or(&0.0)
    }

    fn seg_index(&self, s: f64) -> usize {
        let k = self.cum.partition_point(|&c| c <= s);
        k.saturating_sub(1).min(self.segs.len() - 1)
    }

    /// Position, tangent and curvature vector at arc length `s` (clamped to the path).
    pub fn eval(&self, s: f64) -> PathPoint {
        let s = s.clamp(0.0, self.length());
        let k = self.seg_index(s);
        let u = s - self.cum[k];
        match self.segs[k] {
            Seg::Line { a, dir } => PathPoint {
                p: [a[0] + u * dir[0], a[1] + u * dir[1]],
                t: dir,
                kn: [0.0, 0.0],
            },
            Seg::Arc { c, r, phi0, sign } => {
                let phi = phi0 + sign * u / r;
                let (sn, cs) = phi.sin_cos();
                let p = [c[0] + r * cs, c[1] + r * sn];
                PathPoint {
                    p,
                    t: [-sign * sn, sign * cs],
                    kn: [-cs / r, -sn / r],
                }
            }
        }
    }

    /// The arc length of the path point nearest to `q`.
    pub fn nearest(&self, q: P2) -> f64 {
        self.nearest_by(q, true)
    }

    /// [`RoundedPath::nearest`]; `prune`: skip the segments that cannot be nearer
    /// (the same answer, bit for bit: tested against `prune = false`).
    fn nearest_by(&self, q: P2, prune: bool) -> f64 {
        let mut best = (f64::INFINITY, 0.0);
        for (k, seg) in self.segs.iter().enumerate() {
            // Its distance could only tie or lose (d < best is what updates).
            if prune && self.seg_lower_bound(k, q) > best.0 {
                continue;
            }
            let len = self.cum[k + 1] - self.cum[k];
            let u = match *seg {
                Seg::Line { a, dir } => {
                    ((q[0] - a[0]) * dir[0] + (q[1] - a[1]) * dir[1]).clamp(0.0, len)
                }
                Seg::Arc { c, r, phi0, sign } => {
                    let phi = (q[1] - c[1]).atan2(q[0] - c[0]);
                    let mut d = sign * (phi - phi0);
                    d = d.rem_euclid(std::f64::consts::TAU);
                    let u = d * r;
                    if u <= len {
                        u
                    } else {
                        // Past the arc's end: whichever end is nearer.
                        let [ps, pe] = self.ends[k];
                        if (pe[0] - q[0]).hypot(pe[1] - q[1]) < (ps[0] - q[0]).hypot(ps[1] - q[1]) {
                            len
                        } else {
                            0.0
                        }
                    }
                }
            };
            let p = self.eval(self.cum[k] + u).p;
            let d = (p[0] - q[0]).hypot(p[1] - q[1]);
            if d < best.0 {
                best = (d, self.cum[k] + u);
            }
        }
        best.1
    }

    /// Points along the path every `spacing` ft, ending at the path's end.
    /// Fails with [`crate::Error::OutOfMemory`] rather than aborting when the points
    /// cannot be allocated.
    pub fn try_sample(&self, spacing: f64) -> crate::Result<Vec<P2>> {
        let l = self.length();
        let n = ((l / spacing.max(1e-9)).ceil() as usize).clamp(1, 10_000_000);
        let mut out = crate::error::try_with_capacity("the sampled path", n + 1)?;
        out.extend((0..=n).map(|i| self.eval(l * i as f64 / n as f64).p));
        Ok(out)
    }
}

/// The waypoints with repeats dropped (each checked), at least two of them.
fn distinct(waypoints: &[P2]) -> Result<Vec<P2>> {
    let mut w: Vec<P2> = Vec::with_capacity(waypoints.len());
    for (i, &p) in waypoints.iter().enumerate() {
        crate::obstacles::check_point(&format!("waypoints[{i}]"), p)?;
        if w.last() != Some(&p) {
            w.push(p);
        }
    }
    if w.len() < 2 {
        return Err(Error::invalid(
            "waypoints",
            "need at least two distinct points",
        ));
    }
    Ok(w)
}

/// Each waypoint's corner (0 at the two ends and where the legs are straight on).
struct Corners {
    /// Tangent length: how far before and after the corner the arc starts and ends.
    tl: Vec<f64>,
    /// The arc's radius.
    rad: Vec<f64>,
    /// The turn angle.
    theta: Vec<f64>,
    /// The turn's side: +1 left, −1 right.
    sgn: Vec<f64>,
}

/// The corners between `legs` (unit direction and length of each), each arc of radius
/// `turn_radius` unless the legs are too short for it (its tangents then take half of
/// the shorter leg).
fn corners(legs: &[(P2, f64)], turn_radius: f64) -> Corners {
    let m = legs.len() + 1;
    let mut c = Corners {
        tl: vec![0.0; m],
        rad: vec![0.0; m],
        theta: vec![0.0; m],
        sgn: vec![0.0; m],
    };
    for i in 1..m - 1 {
        let (d0, _) = legs[i - 1];
        let (d1, _) = legs[i];
        let cr = d0[0] * d1[1] - d0[1] * d1[0];
        let dt = (d0[0] * d1[0] + d0[1] * d1[1]).clamp(-1.0, 1.0);
        let th = cr.atan2(dt).abs();
        if th < 1e-9 {
            continue;
        }
        c.theta[i] = th;
        c.sgn[i] = cr.signum();
        let half = (th / 2.0).tan();
        let l = (turn_radius * half)
            .min(0.5 * legs[i - 1].1)
            .min(0.5 * legs[i].1);
        c.tl[i] = l;
        c.rad[i] = l / half;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Guards the corners the scenario's waypoint check reads: a right angle with long
    /// legs keeps R = turn_radius (tangents of R·tan 45° = R), a reversal 2 000 ft out
    /// and back keeps almost none, and a repeated point is dropped (0, 0).
    #[test]
    fn corner_arcs_are_the_rounded_corners() {
        let w = [[0.0, 0.0], [5000.0, 0.0], [5000.0, 0.0], [5000.0, 5000.0]];
        let a = RoundedPath::corner_arcs(&w, 800.0).unwrap();
        assert_eq!(a[0], (0.0, 0.0));
        assert!((a[1].0 - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((a[1].1 - 800.0).abs() < 1e-9);
        assert_eq!((a[2], a[3]), ((0.0, 0.0), (0.0, 0.0)));
        let back = [[0.0, 0.0], [2000.0, 0.0], [0.0, 10.0]];
        let b = RoundedPath::corner_arcs(&back, 800.0).unwrap();
        // θ = π − atan(10/2000), tangents capped at 1000 ft: r = 1000 / tan(θ/2).
        let th = std::f64::consts::PI - (10.0f64 / 2000.0).atan();
        assert!((b[1].0 - th).abs() < 1e-9);
        let want = 0.5 * (2000.0f64 * 2000.0 + 100.0).sqrt().min(2000.0) / (th / 2.0).tan();
        assert!(
            (b[1].1 - want).abs() < 1e-9 * want.max(1.0),
            "{} vs {want}",
            b[1].1
        );
    }

    /// Guards the pruned search: skipping the segments whose box is farther than the
    /// best point must give the full scan's arc length, bit for bit.
    #[test]
    fn pruned_nearest_is_the_full_scans() {
        let mut unit = crate::testing::uniform(0x9e37_79b9_7f4a_7c15_u64);
        let mut skipped = 0;
        for _ in 0..40 {
            let w: Vec<P2> = (0..2 + (unit() * 8.0) as usize)
                .map(|_| [unit() * 3e4, unit() * 2e4])
                .collect();
            let Ok(p) = RoundedPath::new(&w, 200.0 + unit() * 3000.0) else {
                continue;
            };
            for _ in 0..500 {
                let q = [unit() * 4e4 - 5e3, unit() * 3e4 - 5e3];
                assert_eq!(
                    p.nearest(q).to_bits(),
                    p.nearest_by(q, false).to_bits(),
                    "{q:?}"
                );
                skipped += (0..p.segs.len())
                    .filter(|&k| p.seg_lower_bound(k, q) > 0.0)
                    .count();
            }
        }
        assert!(
            skipped > 1000,
            "the boxes must exclude something: {skipped}"
        );
    }

    #[test]
    fn right_angle_corner_becomes_a_quarter_arc() {
        let p = RoundedPath::new(&[[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]], 200.0).unwrap();
        let quarter = std::f64::consts::FRAC_PI_2 * 200.0;
        assert!((p.length() - (800.0 + quarter + 800.0)).abs() < 1e-9);
        let mid = p.eval(800.0 + quarter / 2.0);
        let c = [800.0, 200.0];
        assert!(((mid.p[0] - c[0]).hypot(mid.p[1] - c[1]) - 200.0).abs() < 1e-9);
        assert!((mid.kn[0].hypot(mid.kn[1]) - 1.0 / 200.0).abs() < 1e-12);
        // Tangent is continuous at both ends of the arc.
        let a = p.eval(800.0 - 1e-9).t;
        let b = p.eval(800.0 + 1e-9).t;
        assert!((a[0] - b[0]).abs() < 1e-6 && (a[1] - b[1]).abs() < 1e-6);
        let e = p.eval(p.length()).p;
        assert!((e[0] - 1000.0).abs() < 1e-9 && (e[1] - 1000.0).abs() < 1e-9);
        assert!((p.nearest([900.0, 100.0]) - (800.0 + quarter / 2.0)).abs() < 1e-6);
    }
}
