//! The safety filter's program (`swarmsmc::safety`, issue 25) against oracles written
//! here, not read from `src/safety/qp.rs`:
//!
//! - **the nearest safe command**: the minimiser of `‖u − u0‖²` over the limits (a box
//!   or a disc) and the rows lies in the relative interior of one face of that convex
//!   set, so it is one of a finite list of candidates: `u0` itself, `u0`'s projection
//!   on each row's line, on each side of the box or on the circle, and each point where
//!   two of those boundaries meet (the box's corners included). The nearest of the
//!   feasible candidates is the answer; none feasible means no safe command.
//! - **the least violation**: the smallest `s` with which the rows relaxed to
//!   `a·u ≤ b + s` have a point in the limits, by bisection over that same feasibility
//!   test; the obstacles' ("hard") rows are relaxed only when they alone have no point.
//! - **the pair barrier's meaning** (Wang, Ames & Egerstedt 2017, the module doc of
//!   `safety::barrier`): at `h = 0` a UAV braking at `ā` along the line meets its half
//!   of the condition.

mod common;

use proptest::prelude::*;
use proptest::test_runner::Config;
use swarmsmc::safety::{pair_h, pair_row, solve, Bounds, Row};

type P2 = [f64; 2];

/// 256 cases from a fixed seed (reproducible); PROPTEST_RNG_SEED / PROPTEST_CASES in
/// the environment override it.
fn config() -> Config {
    Config {
        // About half the draws have a safe command: the infeasible test skips them.
        max_global_rejects: 1 << 20,
        ..common::proptest_config(0x5afe_2025)
    }
}

fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn dist(a: P2, b: P2) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A line `a·u = b` (unit `a`).
#[derive(Clone, Copy)]
struct Line {
    a: P2,
    b: f64,
}

impl Line {
    fn project(&self, u: P2) -> P2 {
        let e = dot(self.a, u) - self.b;
        [u[0] - e * self.a[0], u[1] - e * self.a[1]]
    }

    fn meet(&self, o: &Line) -> Option<P2> {
        let det = self.a[0] * o.a[1] - self.a[1] * o.a[0];
        (det.abs() > 1e-12).then(|| {
            [
                (self.b * o.a[1] - o.b * self.a[1]) / det,
                (self.a[0] * o.b - o.a[0] * self.b) / det,
            ]
        })
    }

    /// Where the line crosses the circle of radius r about the origin.
    fn on_circle(&self, r: f64) -> Vec<P2> {
        let h2 = r * r - self.b * self.b;
        if h2 < 0.0 {
            return vec![];
        }
        let (p, d, h) = (
            [self.a[0] * self.b, self.a[1] * self.b],
            [-self.a[1], self.a[0]],
            h2.sqrt(),
        );
        vec![
            [p[0] + h * d[0], p[1] + h * d[1]],
            [p[0] - h * d[0], p[1] - h * d[1]],
        ]
    }
}

fn inside(bounds: &Bounds, u: P2, tol: f64) -> bool {
    match *bounds {
        Bounds::Box { lo, hi } => (0..2).all(|k| u[k] >= lo[k] - tol && u[k] <= hi[k] + tol),
        Bounds::Disc { r } => u[0].hypot(u[1]) <= r + tol,
        Bounds::Capped { r, cap } => u[0].hypot(u[1]) <= r + tol && dot(cap.a, u) <= cap.b + tol,
    }
}

/// The nearest point to `u0` of the limits and the rows (each relaxed by `slack[k]`),
/// by the candidates of the module doc; None if no candidate is feasible.
fn nearest(u0: P2, rows: &[Row], slack: &[f64], bounds: &Bounds, tol: f64) -> Option<P2> {
    let mut lines: Vec<Line> = rows
        .iter()
        .zip(slack)
        .map(|(r, s)| Line { a: r.a, b: r.b + s })
        .collect();
    let n_rows = lines.len();
    let mut cands = vec![u0];
    match *bounds {
        Bounds::Box { lo, hi } => {
            for k in 0..2 {
                for (v, sgn) in [(hi[k], 1.0), (lo[k], -1.0)] {
                    let mut a = [0.0; 2];
                    a[k] = sgn;
                    lines.push(Line { a, b: sgn * v });
                }
            }
        }
        Bounds::Disc { r } | Bounds::Capped { r, .. } => {
            if let Bounds::Capped { cap, .. } = *bounds {
                // The speed's half-plane: a boundary like a row's, never relaxed.
                lines.push(Line { a: cap.a, b: cap.b });
            }
            let m = u0[0].hypot(u0[1]);
            if m > 0.0 {
                cands.push([u0[0] * r / m, u0[1] * r / m]);
            }
            for l in &lines {
                cands.extend(l.on_circle(r));
            }
        }
    }
    for (i, l) in lines.iter().enumerate() {
        cands.push(l.project(u0));
        for o in &lines[i + 1..] {
            cands.extend(l.meet(o));
        }
    }
    let rows_of = &lines[..n_rows];
    cands
        .into_iter()
        .filter(|&c| inside(bounds, c, tol) && rows_of.iter().all(|l| dot(l.a, c) <= l.b + tol))
        .min_by(|p, q| dist(*p, u0).total_cmp(&dist(*q, u0)))
}

fn scale(bounds: &Bounds, u0: P2) -> f64 {
    let b = match *bounds {
        Bounds::Box { lo, hi } => lo[0].abs().max(hi[0]).max(lo[1].abs()).max(hi[1]),
        Bounds::Disc { r } | Bounds::Capped { r, .. } => r,
    };
    1.0 + b + u0[0].abs() + u0[1].abs()
}

/// The least uniform relaxation of `rows[from..]` (the others relaxed by `fixed`) with
/// which the program has a point, by bisection over [`nearest`]'s feasibility.
fn least(u0: P2, rows: &[Row], from: usize, fixed: f64, bounds: &Bounds, tol: f64) -> f64 {
    let relax = |s: f64| -> Vec<f64> {
        (0..rows.len())
            .map(|k| if k < from { fixed } else { s })
            .collect()
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    while nearest(u0, rows, &relax(hi), bounds, tol).is_none() {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if nearest(u0, rows, &relax(mid), bounds, tol).is_some() {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

fn bounds_strategy() -> impl Strategy<Value = Bounds> {
    prop_oneof![
        (5.0..60.0_f64, 5.0..120.0_f64, 0.0..1.0_f64).prop_map(|(u1, u2, f)| Bounds::Box {
            // A point mass's box: lo ≤ 0 ≤ hi, u1's range cut by the speed range.
            lo: [-u1 * f, -u2],
            hi: [u1, u2],
        }),
        (5.0..60.0_f64).prop_map(|r| Bounds::Disc { r }),
        // A double integrator near its top speed: the disc less what the speed forbids.
        (5.0..60.0_f64, 0.0..std::f64::consts::TAU, 0.0..1.0_f64).prop_map(|(r, t, f)| {
            Bounds::Capped {
                r,
                cap: Row {
                    a: [t.cos(), t.sin()],
                    b: f * r,
                },
            }
        }),
    ]
}

fn rows_strategy(n: std::ops::Range<usize>) -> impl Strategy<Value = Vec<Row>> {
    prop::collection::vec((0.0..std::f64::consts::TAU, -80.0..80.0_f64), n).prop_map(|v| {
        v.into_iter()
            .map(|(t, b)| Row {
                a: [t.cos(), t.sin()],
                b,
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(config())]

    /// Guards the exact QP: where a safe command exists, the filter's is feasible and
    /// as near to u0 as the candidates' best (to round-off); where none does, it says so.
    #[test]
    fn the_filtered_command_is_the_nearest_safe_one(
        bounds in bounds_strategy(),
        rows in rows_strategy(0..6),
        u0 in (-150.0..150.0_f64, -150.0..150.0_f64),
    ) {
        let u0 = [u0.0, u0.1];
        let tol = 1e-9 * scale(&bounds, u0);
        let sol = solve(u0, &rows, 0, &bounds);
        let zero = vec![0.0; rows.len()];
        match nearest(u0, &rows, &zero, &bounds, tol) {
            Some(best) => {
                prop_assert_eq!(sol.slack, 0.0, "a safe command exists: {:?}", best);
                prop_assert!(inside(&bounds, sol.u, 1e3 * tol));
                for r in &rows {
                    prop_assert!(r.excess(sol.u) <= 1e3 * tol, "{:?} breaks {:?}", sol.u, r);
                }
                prop_assert!(
                    (dist(sol.u, u0) - dist(best, u0)).abs() <= 1e-7 * scale(&bounds, u0),
                    "{:?} vs {:?}", sol.u, best
                );
            }
            None => prop_assert!(sol.slack > 0.0, "{:?}", sol),
        }
    }

    /// Guards the least-violation answer and the priority of the obstacles' rows: with
    /// no safe command, the slack is the least relaxation that has a point (the soft
    /// rows'), the hard rows hold whenever they alone can (relaxed by their own least
    /// slack otherwise), the soft rows miss by no more than theirs, and the command is
    /// within the limits.
    #[test]
    fn with_no_safe_command_the_violation_is_the_least(
        bounds in bounds_strategy(),
        rows in rows_strategy(1..6),
        hard in 0..3_usize,
        u0 in (-150.0..150.0_f64, -150.0..150.0_f64),
    ) {
        let u0 = [u0.0, u0.1];
        let hard = hard.min(rows.len());
        let tol = 1e-9 * scale(&bounds, u0);
        let zero = vec![0.0; rows.len()];
        prop_assume!(nearest(u0, &rows, &zero, &bounds, tol).is_none());
        let sol = solve(u0, &rows, hard, &bounds);
        let hard_alone = nearest(u0, &rows[..hard], &zero[..hard], &bounds, tol);
        let s_hard = if hard == 0 || hard_alone.is_some() {
            0.0
        } else {
            least(u0, &rows[..hard], 0, 0.0, &bounds, tol)
        };
        let s_soft = if hard == rows.len() {
            0.0
        } else {
            least(u0, &rows, hard, s_hard, &bounds, tol)
        };
        let want = s_hard.max(s_soft);
        // Relaxed hard rows that can only just be met leave a point or a segment, and a
        // slack off by δ moves it by up to √(2·R·δ) (a tangent to the disc), which the
        // soft rows' slack inherits: they are checked to that. Otherwise to the
        // bisections' tolerance.
        let tol_s = 1e-6 * want.max(1.0);
        let tol_soft = if s_hard > 0.0 {
            (2.0 * scale(&bounds, u0) * tol_s).sqrt()
        } else {
            tol_s
        };
        let tol_want = if s_soft > s_hard { tol_soft } else { tol_s };
        prop_assert!(
            (sol.slack - want).abs() <= tol_want,
            "slack {} vs {} (hard {}, soft {})",
            sol.slack,
            want,
            s_hard,
            s_soft
        );
        prop_assert!(inside(&bounds, sol.u, 1e-6 * scale(&bounds, u0)));
        for (k, r) in rows.iter().enumerate() {
            let (s, t) = if k < hard { (s_hard, tol_s) } else { (s_soft, tol_soft) };
            let e = r.excess(sol.u);
            prop_assert!(e <= s + t, "row {} ({:?}): {} > {}", k, r, e, s);
        }
    }

    /// Guards the pair barrier's meaning for two filtered UAVs (share ½): on the
    /// boundary h = 0, closing head-on, braking at ā (the relative 2ā split in two)
    /// meets each UAV's row, for any ā, d and gap; the rounded-off σ only helps. (With
    /// share 1, an unfiltered neighbour's, it does not: tests/python/test_safety.py's
    /// strict xfail on commanded = false.)
    #[test]
    fn on_the_boundary_braking_at_the_limit_meets_the_half_row(
        brake in 1.0..100.0_f64,
        d in 0.0..200.0_f64,
        gap in 0.0..5000.0_f64,
        gain in 0.1..50.0_f64,
        theta in 0.0..std::f64::consts::TAU,
    ) {
        let n = [theta.cos(), theta.sin()];
        let r = d + gap;
        let dp = [r * n[0], r * n[1]];
        // The closing speed c < 0 with h(c) = 0 (h is c plus σ, increasing in c).
        let k = 4.0 * brake;
        let c = -((k * (gap + 1.0)).sqrt() - k.sqrt());
        let dv = [c * n[0], c * n[1]];
        prop_assert!(pair_h(dp, dv, d, brake).abs() <= 1e-9 * (1.0 + c.abs()));
        let (a, b) = pair_row(dp, dv, d, gain, brake, 0.5, 0.0).unwrap();
        // Braking: accelerate away from j along n, at ā.
        let u = [brake * n[0], brake * n[1]];
        prop_assert!(dot(a, u) <= b + 1e-9 * brake, "{} > {}", dot(a, u), b);
    }
}

#[test]
fn a_two_row_corner_inside_a_disc_is_found() {
    // A hand case with a known answer: rows u1 ≤ −3 and u2 ≤ −4 from u0 = (10, 10)
    // inside ‖u‖ ≤ 10: the corner (−3, −4), 5 from the origin.
    let rows = [
        Row {
            a: [1.0, 0.0],
            b: -3.0,
        },
        Row {
            a: [0.0, 1.0],
            b: -4.0,
        },
    ];
    let sol = solve([10.0, 10.0], &rows, 0, &Bounds::Disc { r: 10.0 });
    assert_eq!(sol.slack, 0.0);
    assert!(dist(sol.u, [-3.0, -4.0]) < 1e-12, "{:?}", sol.u);
    let best = nearest(
        [10.0, 10.0],
        &rows,
        &[0.0, 0.0],
        &Bounds::Disc { r: 10.0 },
        1e-12,
    );
    assert!(dist(best.unwrap(), [-3.0, -4.0]) < 1e-12);
}
