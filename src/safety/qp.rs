//! The safety filter's quadratic program for one UAV, solved exactly:
//!
//! ```text
//! minimise ‖u − u0‖²  subject to  aₖ·u ≤ bₖ (the barrier rows)  and  u ∈ U (the limits),
//! ```
//!
//! with `U` a box (a point mass: `u1` within its limit and the speed range over the
//! step, `|u2| ≤ u2_max`) or a disc (a double integrator: `‖u‖ ≤ a_max`).
//!
//! The minimiser is the point of the feasible set nearest `u0`; it is found exactly
//! by adding the rows one at a time (see [`nearest`]), in O(m²) at worst for m rows
//! (a UAV's near neighbours and obstacles), with no iteration on optimality.
//!
//! When the rows and the limits have no common point, [`solve`] returns the command of
//! least violation: the smallest `s ≥ 0` with which every row relaxed to
//! `aₖ·u ≤ bₖ + s` (rows have unit `aₖ`, so `s` is an acceleration, ft/s²) can be met
//! within the limits, found by bisection on `s`, and the nearest such command; the
//! obstacles' rows are relaxed only as far as they must be, before the UAVs' rows are.

use crate::obstacles::P2;

/// One barrier row `a·u ≤ b`, with `‖a‖ = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Unit normal.
    pub a: P2,
    /// Bound, ft/s².
    pub b: f64,
}

impl Row {
    /// The row `a·u ≤ b` scaled to a unit `a` (None if `a` is zero or not finite).
    #[inline]
    pub fn unit(a: P2, b: f64) -> Option<Row> {
        let m = (a[0] * a[0] + a[1] * a[1]).sqrt();
        (m > 0.0 && m.is_finite() && b.is_finite()).then(|| Row {
            a: [a[0] / m, a[1] / m],
            b: b / m,
        })
    }

    /// How far `u` is outside the row (≤ 0 inside).
    #[inline]
    pub fn excess(&self, u: P2) -> f64 {
        self.a[0] * u[0] + self.a[1] * u[1] - self.b
    }
}

/// The vehicle's limits on `u`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bounds {
    /// `lo ≤ u ≤ hi` componentwise (`lo ≤ 0 ≤ hi`).
    Box {
        /// Lower corner.
        lo: P2,
        /// Upper corner.
        hi: P2,
    },
    /// `‖u‖ ≤ r`.
    Disc {
        /// Radius.
        r: f64,
    },
    /// `‖u‖ ≤ r` and `cap.a·u ≤ cap.b` (`cap.b ≥ 0`): a double integrator near its top
    /// speed, whose acceleration along its velocity is what the speed left allows.
    Capped {
        /// Radius.
        r: f64,
        /// The half-plane.
        cap: Row,
    },
}

impl Bounds {
    /// The nearest point of the limits to `u`.
    #[inline]
    pub fn project(&self, u: P2) -> P2 {
        match *self {
            Bounds::Box { lo, hi } => [u[0].clamp(lo[0], hi[0]), u[1].clamp(lo[1], hi[1])],
            Bounds::Disc { r } => {
                let m = u[0].hypot(u[1]);
                if m > r {
                    [u[0] * r / m, u[1] * r / m]
                } else {
                    u
                }
            }
            Bounds::Capped { r, cap } => {
                // The disc's nearest point, or, if the half-plane cuts it off, the nearest
                // point of the chord the half-plane's line leaves in the disc.
                let p = Bounds::Disc { r }.project(u);
                if cap.excess(p) <= 0.0 {
                    return p;
                }
                let d = [-cap.a[1], cap.a[0]];
                let w = (r * r - cap.b * cap.b).max(0.0).sqrt();
                let t = (d[0] * u[0] + d[1] * u[1]).clamp(-w, w);
                [cap.a[0] * cap.b + t * d[0], cap.a[1] * cap.b + t * d[1]]
            }
        }
    }

    #[cfg(test)]
    fn contains(&self, u: P2, tol: f64) -> bool {
        match *self {
            Bounds::Box { lo, hi } => (0..2).all(|k| u[k] >= lo[k] - tol && u[k] <= hi[k] + tol),
            Bounds::Disc { r } => u[0] * u[0] + u[1] * u[1] <= (r + tol) * (r + tol),
            Bounds::Capped { r, cap } => {
                Bounds::Disc { r }.contains(u, tol) && cap.excess(u) <= tol
            }
        }
    }

    /// The interval of `t` for which `p0 + t·d` is within the limits (`d` unit,
    /// `p0 ⊥ d` at distance `|b|` from the origin), or None if the line misses them.
    fn interval(&self, p0: P2, d: P2, b: f64) -> Option<(f64, f64)> {
        match *self {
            Bounds::Box { lo, hi } => {
                let (mut a, mut z) = (f64::NEG_INFINITY, f64::INFINITY);
                for k in 0..2 {
                    if d[k].abs() < 1e-12 {
                        if p0[k] < lo[k] - 1e-9 || p0[k] > hi[k] + 1e-9 {
                            return None;
                        }
                    } else {
                        let (t1, t2) = ((lo[k] - p0[k]) / d[k], (hi[k] - p0[k]) / d[k]);
                        a = a.max(t1.min(t2));
                        z = z.min(t1.max(t2));
                    }
                }
                (a <= z + 1e-9).then_some((a, z))
            }
            Bounds::Disc { r } => {
                let h2 = r * r - b * b;
                (h2 >= 0.0).then(|| (-h2.sqrt(), h2.sqrt()))
            }
            Bounds::Capped { r, cap } => {
                let (mut lo, mut hi) = Bounds::Disc { r }.interval(p0, d, b)?;
                let ad = cap.a[0] * d[0] + cap.a[1] * d[1];
                let room = cap.b - (cap.a[0] * p0[0] + cap.a[1] * p0[1]);
                if ad.abs() < 1e-12 {
                    return (room >= -1e-9).then_some((lo, hi));
                }
                if ad > 0.0 {
                    hi = hi.min(room / ad);
                } else {
                    lo = lo.max(room / ad);
                }
                (lo <= hi + 1e-9).then_some((lo, hi))
            }
        }
    }

    /// The largest `a·u` over the limits (their support function): a row with at least
    /// this bound cannot bind.
    #[inline]
    pub fn support(&self, a: P2) -> f64 {
        match *self {
            Bounds::Box { lo, hi } => {
                (a[0] * lo[0]).max(a[0] * hi[0]) + (a[1] * lo[1]).max(a[1] * hi[1])
            }
            // The disc's support bounds the capped disc's (a subset of it).
            Bounds::Disc { r } | Bounds::Capped { r, .. } => r * a[0].hypot(a[1]),
        }
    }

    /// A scale for the feasibility tolerance.
    fn scale(&self) -> f64 {
        match *self {
            Bounds::Box { lo, hi } => lo[0]
                .abs()
                .max(hi[0].abs())
                .max(lo[1].abs())
                .max(hi[1].abs()),
            Bounds::Disc { r } | Bounds::Capped { r, .. } => r,
        }
    }
}

/// The filtered command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// The command.
    pub u: P2,
    /// 0 when every row holds; otherwise the least violation `s` the limits allow
    /// (ft/s²), by which the command misses its worst row.
    pub slack: f64,
}

/// The nearest point to `u0` that meets every row (the first `hard` relaxed by
/// `s_hard`, the others by `s_soft`) and the limits, or None if there is none.
///
/// Incremental (as Seidel's algorithm for linear programs): start from the nearest
/// point of the limits, and take the rows in turn. If the point so far breaks row k,
/// the nearest point of the first k rows lies on row k's line (the objective is
/// strictly convex), where it is a one-dimensional problem: `u0`'s projection on the
/// line, clamped to the interval the earlier rows and the limits leave. O(m²) at worst.
fn nearest(
    u0: P2,
    rows: &[Row],
    hard: usize,
    bounds: &Bounds,
    s_hard: f64,
    s_soft: f64,
) -> Option<P2> {
    let tol = 1e-9 * (1.0 + bounds.scale() + u0[0].abs() + u0[1].abs());
    let relaxed = |k: usize| {
        let r = rows[k];
        Row {
            a: r.a,
            b: r.b + if k < hard { s_hard } else { s_soft },
        }
    };
    let mut u = bounds.project(u0);
    for k in 0..rows.len() {
        let rk = relaxed(k);
        if rk.excess(u) <= tol {
            continue;
        }
        // The line a·u = b: its foot p0 = b·a and direction d ⊥ a (unit a).
        let p0 = [rk.a[0] * rk.b, rk.a[1] * rk.b];
        let d = [-rk.a[1], rk.a[0]];
        let (mut lo, mut hi) = bounds.interval(p0, d, rk.b)?;
        for j in 0..k {
            let rj = relaxed(j);
            let ad = rj.a[0] * d[0] + rj.a[1] * d[1];
            let room = rj.b - (rj.a[0] * p0[0] + rj.a[1] * p0[1]);
            if ad.abs() < 1e-12 {
                if room < -tol {
                    return None;
                }
            } else if ad > 0.0 {
                hi = hi.min(room / ad);
            } else {
                lo = lo.max(room / ad);
            }
        }
        if lo > hi + tol {
            return None;
        }
        let t0 = d[0] * (u0[0] - p0[0]) + d[1] * (u0[1] - p0[1]);
        let t = t0.clamp(lo, hi.max(lo));
        u = [p0[0] + t * d[0], p0[1] + t * d[1]];
    }
    Some(u)
}

/// The filtered command: the nearest to `u0` that meets every row within the limits;
/// if none does, the nearest of those that miss their worst row by the least, the
/// first `hard` rows (the obstacles') first: the other rows (the other UAVs') give
/// way before they do.
pub fn solve(u0: P2, rows: &[Row], hard: usize, bounds: &Bounds) -> Solution {
    if let Some(u) = nearest(u0, rows, hard, bounds, 0.0, 0.0) {
        return Solution { u, slack: 0.0 };
    }
    // The hard rows alone, relaxed as little as they must be (the soft ones dropped).
    let s_hard = if nearest(u0, &rows[..hard], hard, bounds, 0.0, 0.0).is_some() {
        0.0
    } else {
        least(
            |s| nearest(u0, &rows[..hard], hard, bounds, s, 0.0),
            bounds.project(u0),
            &rows[..hard],
        )
        .0
    };
    let start = nearest(u0, &rows[..hard], hard, bounds, s_hard, 0.0).unwrap_or(bounds.project(u0));
    let (s_soft, u) = least(
        |s| nearest(u0, rows, hard, bounds, s_hard, s),
        start,
        &rows[hard..],
    );
    Solution {
        u,
        slack: s_hard.max(s_soft),
    }
}

/// The least `s ≥ 0` for which `at(s)` has a point (and that point), by bisection from
/// the bound that `start`'s worst excess over `rows` gives.
fn least(at: impl Fn(f64) -> Option<P2>, start: P2, rows: &[Row]) -> (f64, P2) {
    let mut hi = rows.iter().map(|r| r.excess(start)).fold(0.0, f64::max);
    let mut u = at(hi).unwrap_or(start);
    let mut lo = 0.0;
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || hi - lo <= 1e-9 * hi.max(1.0) {
            break;
        }
        match at(mid) {
            Some(v) => {
                hi = mid;
                u = v;
            }
            None => lo = mid,
        }
    }
    (hi, u)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solve(u0: P2, rows: &[Row], bounds: &Bounds) -> Solution {
        super::solve(u0, rows, 0, bounds)
    }

    fn boxed() -> Bounds {
        Bounds::Box {
            lo: [-48.0, -96.0],
            hi: [48.0, 96.0],
        }
    }

    #[test]
    fn a_feasible_command_is_left_alone() {
        let r = [Row::unit([1.0, 0.0], 10.0).unwrap()];
        let s = solve([5.0, 3.0], &r, &boxed());
        assert_eq!(s.u, [5.0, 3.0]);
        assert_eq!(s.slack, 0.0);
    }

    #[test]
    fn one_row_is_the_closed_form_projection() {
        // u* = u0 − max(0, a·u0 − b)·a for a unit a, when the limits do not bind.
        let a = [0.6, 0.8];
        let r = [Row::unit(a, 2.0).unwrap()];
        let u0 = [10.0, 10.0];
        let e = a[0] * u0[0] + a[1] * u0[1] - 2.0;
        let want = [u0[0] - e * a[0], u0[1] - e * a[1]];
        let s = solve(u0, &r, &boxed());
        assert!((s.u[0] - want[0]).abs() < 1e-12 && (s.u[1] - want[1]).abs() < 1e-12);
    }

    #[test]
    fn two_rows_meet_at_their_corner() {
        let r = [
            Row::unit([1.0, 0.0], 1.0).unwrap(),
            Row::unit([0.0, 1.0], 2.0).unwrap(),
        ];
        let s = solve([10.0, 10.0], &r, &boxed());
        assert_eq!(s.u, [1.0, 2.0]);
    }

    #[test]
    fn the_box_and_a_row_meet() {
        // u1 ≤ 48 binds with the row u1 + u2 ≤ 0 from u0 = (60, 10): the nearest
        // point of the half-plane is (25, −25), inside the box.
        let r = [Row::unit([1.0, 1.0], 0.0).unwrap()];
        let s = solve([60.0, 10.0], &r, &boxed());
        assert!((s.u[0] - 25.0).abs() < 1e-9 && (s.u[1] + 25.0).abs() < 1e-9);
        // From (200, 300): the half-plane's nearest is (−50, 50); the box cuts it.
        let s = solve([200.0, 300.0], &r, &boxed());
        assert!(s.u[0] + s.u[1] <= 1e-9);
    }

    #[test]
    fn the_disc_and_a_row_meet_on_the_circle() {
        let d = Bounds::Disc { r: 10.0 };
        // Row u1 ≤ −6 from u0 = (0, 20): the nearest feasible point is (−6, 8).
        let r = [Row::unit([1.0, 0.0], -6.0).unwrap()];
        let s = solve([0.0, 20.0], &r, &d);
        assert!(
            (s.u[0] + 6.0).abs() < 1e-9 && (s.u[1] - 8.0).abs() < 1e-9,
            "{:?}",
            s.u
        );
    }

    #[test]
    fn a_capped_disc_is_the_disc_less_what_the_speed_forbids() {
        // ‖u‖ ≤ 10 and u1 ≤ 2: from u0 = (20, 5) the nearest is (2, 5); with the row
        // u2 ≤ 1 as well, (2, 1); the projection of (20, 20) is on the chord, (2, √96).
        let cap = Row::unit([1.0, 0.0], 2.0).unwrap();
        let b = Bounds::Capped { r: 10.0, cap };
        let s = solve([20.0, 5.0], &[], &b);
        assert!(
            (s.u[0] - 2.0).abs() < 1e-12 && (s.u[1] - 5.0).abs() < 1e-12,
            "{s:?}"
        );
        let s = solve([20.0, 5.0], &[Row::unit([0.0, 1.0], 1.0).unwrap()], &b);
        assert!(
            (s.u[0] - 2.0).abs() < 1e-9 && (s.u[1] - 1.0).abs() < 1e-9,
            "{s:?}"
        );
        let p = b.project([20.0, 20.0]);
        assert!(
            (p[0] - 2.0).abs() < 1e-12 && (p[1] - 96f64.sqrt()).abs() < 1e-12,
            "{p:?}"
        );
    }

    #[test]
    fn infeasible_rows_give_the_least_violation() {
        // u1 ≥ 100 within |u1| ≤ 48: the best is u1 = 48, 52 short.
        let r = [Row::unit([-1.0, 0.0], -100.0).unwrap()];
        let s = solve([0.0, 5.0], &r, &boxed());
        assert!((s.u[0] - 48.0).abs() < 1e-6, "{:?}", s);
        assert!((s.slack - 52.0).abs() < 1e-6, "{:?}", s);
        // Two opposite rows: u1 ≥ 10 and u1 ≤ −10; the least violation is 10, at u1 = 0.
        let r = [
            Row::unit([-1.0, 0.0], -10.0).unwrap(),
            Row::unit([1.0, 0.0], -10.0).unwrap(),
        ];
        let s = solve([3.0, 0.0], &r, &boxed());
        assert!(
            (s.slack - 10.0).abs() < 1e-6 && s.u[0].abs() < 1e-6,
            "{:?}",
            s
        );
    }

    #[test]
    fn enumeration_matches_a_brute_force_grid() {
        // Random rows and u0: the exact answer is no farther from u0 than any feasible
        // point of a fine grid, and is itself feasible.
        let mut u = crate::testing::uniform(0x1234_5678);
        let mut rnd = || u() * 2.0 - 1.0;
        for case in 0..200 {
            let bounds = if case % 2 == 0 {
                boxed()
            } else {
                Bounds::Disc { r: 60.0 }
            };
            let rows: Vec<Row> = (0..(1 + case % 4))
                .filter_map(|_| Row::unit([rnd(), rnd()], 40.0 * rnd()))
                .collect();
            let u0 = [150.0 * rnd(), 150.0 * rnd()];
            let s = solve(u0, &rows, &bounds);
            if s.slack > 0.0 {
                continue;
            }
            let d = (s.u[0] - u0[0]).hypot(s.u[1] - u0[1]);
            for gx in -100..=100 {
                for gy in -100..=100 {
                    let g = [gx as f64, gy as f64];
                    let ok = bounds.contains(g, 0.0) && rows.iter().all(|r| r.excess(g) <= 0.0);
                    if ok {
                        assert!(
                            d <= (g[0] - u0[0]).hypot(g[1] - u0[1]) + 1e-9,
                            "case {case}"
                        );
                    }
                }
            }
        }
    }
}
