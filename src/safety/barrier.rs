//! The barriers and their rows, over `[f64; D]` vectors so that they carry into 3-D.
//!
//! The control is an acceleration, so a barrier on distance alone has relative degree
//! two, and with bounded acceleration a condition on it can become impossible to meet
//! (a UAV closing at 250 ft/s cannot stop in the last few feet). The filter therefore
//! uses the braking-distance barriers of Wang, Ames & Egerstedt (2017), which fold the
//! acceleration limit into `h`, so that `h ≥ 0` means "braking at `ā` from now on
//! stops the approach before the distance is lost":
//!
//! - **Two UAVs**, `r = ‖Δp‖`, `n = Δp/r`, `c = ṙ = n·Δv` (Δ: i's minus j's):
//!   `h = σ(r − d) + c` with `σ(g) ≈ sign(g)·√(4ā|g|)` (both brake: 2ā relative;
//!   rounded off within a foot of the boundary, see [`braking`]), and
//!   `ḣ = σ'(r − d)·c + (‖Δv‖² − c²)/r + n·(aᵢ − aⱼ)`.
//! - **An obstacle**, `s` its signed distance (negative inside), `n` the outward normal
//!   at the nearest boundary point, `c = n·v_rel` with `v_rel` the velocity relative to
//!   the obstacle's: `h = σ(s − d_o) + c` with `σ(g) ≈ sign(g)·√(2ā|g|)`, and
//!   `ḣ = σ'(s − d_o)·c + κ + n·a`, where outside `κ = ‖v_rel,⊥‖²/(s + R) ≥ 0` (the
//!   distance function's Hessian, `R` the boundary's radius of curvature there, ∞ on
//!   a flat side); inside κ is dropped.
//!
//! On each the filter imposes `ḣ ≥ −γ·h` (a linear class-K function, `γ` the gain,
//! 1/s), which keeps `h ≥ 0`, and so the distance, once it holds (Ames et al. 2017).
//! Each condition is a row `aᵀu ≤ b` on the UAV's own acceleration with `‖a‖ = 1`, less
//! a margin `f̄` for the bounded uncertainty of eq. (11). Two UAVs that both filter each
//! take a `share` of ½ of their pair's condition (Wang et al.'s split).
//!
//! A row whose bound is at least the largest acceleration the limits allow cannot bind:
//! [`pair_reach`] and [`obstacle_reach`] give the distances beyond which every row is
//! of that kind, so only nearer UAVs and obstacles are looked at, and nothing is lost.

#[inline(always)]
fn dot<const D: usize>(a: [f64; D], b: [f64; D]) -> f64 {
    (0..D).map(|k| a[k] * b[k]).sum()
}

/// The braking term `σ(g) = sign(g)·(√(k(|g| + g₀)) − √(k·g₀))` and the factor
/// `k/(2√(k(|g| + g₀)))` of `ġ` in its rate. With `g₀` = [`SOFT`] the curve is
/// `√(k·g)` rounded off at the boundary: smooth there (a barrier whose rate has a
/// bounded factor, so a sampled step cannot ask for an unbounded acceleration), and
/// below `√(k·g)` everywhere (it allows a little less closing speed: conservative).
#[inline]
fn braking(g: f64, k: f64) -> (f64, f64) {
    let root = (k * (g.abs() + SOFT)).sqrt();
    ((root - (k * SOFT).sqrt()).copysign(g), 0.5 * k / root)
}

/// g₀ of [`braking`], ft.
pub const SOFT: f64 = 1.0;

/// The pair barrier `h = σ(r − d) + ṙ`, for `dp`, `dv` i's minus j's position and
/// velocity, and `brake` = ā.
#[inline]
pub fn pair_h<const D: usize>(dp: [f64; D], dv: [f64; D], d: f64, brake: f64) -> f64 {
    let r = dot(dp, dp).sqrt();
    let c = if r > 0.0 { dot(dp, dv) / r } else { 0.0 };
    braking(r - d, 4.0 * brake).0 + c
}

/// UAV i's row for its pair with j: `(a, b)` with `a·uᵢ ≤ b` and `‖a‖ = 1`;
/// `share` is i's part of the condition and `f_bar` the bound on the uncertainty.
/// With a share of 1 (j is not filtered, and is taken to hold its velocity) i brakes
/// alone, so the braking curve is `√(2ā·g)`, not the pair's `√(4ā·g)`.
/// None when the two are at one point (no direction to separate along).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn pair_row<const D: usize>(
    dp: [f64; D],
    dv: [f64; D],
    d: f64,
    gain: f64,
    brake: f64,
    share: f64,
    f_bar: f64,
) -> Option<([f64; D], f64)> {
    let r = dot(dp, dp).sqrt();
    if r.is_nan() || r <= 0.0 {
        return None;
    }
    let n = dp.map(|x| x / r);
    let c = dot(n, dv);
    let k = if share >= 1.0 { 2.0 } else { 4.0 };
    let (sig, rate) = braking(r - d, k * brake);
    let h = sig + c;
    let turn = ((dot(dv, dv) - c * c) / r).max(0.0);
    let big_b = gain * h + rate * c + turn;
    Some((n.map(|x| -x), share * big_b - f_bar))
}

/// The obstacle barrier `h = σ(s − d_o) + n·v_rel`.
#[inline]
pub fn obstacle_h<const D: usize>(
    s: f64,
    n: [f64; D],
    v_rel: [f64; D],
    d_o: f64,
    brake: f64,
) -> f64 {
    braking(s - d_o, 2.0 * brake).0 + dot(n, v_rel)
}

/// The row for an obstacle: `(a, b)` with `a·u ≤ b` and `‖a‖ = 1`. `s` is the signed
/// distance, `n` the outward unit normal at the nearest boundary point,
/// `curvature_radius` the boundary's radius of curvature there (∞ on a flat side),
/// `v_rel` the UAV's velocity relative to the obstacle's.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn obstacle_row<const D: usize>(
    s: f64,
    n: [f64; D],
    curvature_radius: f64,
    v_rel: [f64; D],
    d_o: f64,
    gain: f64,
    brake: f64,
    f_bar: f64,
) -> ([f64; D], f64) {
    let c = dot(n, v_rel);
    let (sig, rate) = braking(s - d_o, 2.0 * brake);
    let h = sig + c;
    // Outside, the distance function's Hessian is (I − nnᵀ)/(s + R) ⪰ 0 (R = ∞: 0).
    let perp2 = (dot(v_rel, v_rel) - c * c).max(0.0);
    let kappa = if s > 0.0 {
        perp2 / (s + curvature_radius.max(0.0))
    } else {
        0.0
    };
    let kappa = if kappa.is_finite() { kappa } else { 0.0 };
    (n.map(|x| -x), gain * h + rate * c + kappa - f_bar)
}

/// The distance beyond which a row's bound, at its worst (closing at `w`, nothing
/// sideways), is at least `a`: from `d` plus the `g` at which `q = √(k(g + g₀))` reaches
/// the larger root of `γq² − (γ(w + √(k·g₀)) + m·a)q − (k/2)w = 0` (σ = q − √(k·g₀), and
/// the rate factor is k/(2q)); `m` is 2 for a pair's half share, 1 for an obstacle.
/// Infinite if the gain or ā is not positive.
fn reach(gain: f64, d: f64, k: f64, a: f64, w: f64, m: f64) -> f64 {
    if !(gain > 0.0 && k > 0.0) {
        return f64::INFINITY;
    }
    let p = gain * (w + (k * SOFT).sqrt()) + m * a;
    let q = (p + (p * p + 2.0 * gain * k * w).sqrt()) / (2.0 * gain);
    d + (q * q / k - SOFT).max(0.0)
}

/// A distance beyond which no pair row can bind, for UAVs whose relative speed is at
/// most `w_max`, shares of at least ½ and accelerations of at most `a_max` (the limits'
/// largest, plus f̄).
pub fn pair_reach(gain: f64, d: f64, brake: f64, a_max: f64, w_max: f64) -> f64 {
    reach(gain, d, 4.0 * brake, a_max, w_max, 2.0)
}

/// As [`pair_reach`], for a UAV that takes the whole of a pair's condition and brakes
/// alone (its neighbour is not filtered).
pub fn pair_reach_alone(gain: f64, d: f64, brake: f64, a_max: f64, w_max: f64) -> f64 {
    reach(gain, d, 2.0 * brake, a_max, w_max, 1.0)
}

/// A distance from an obstacle's edge beyond which its row cannot bind, for a UAV no
/// faster than `speed` relative to it (κ ≥ 0, `c ≥ −speed`).
pub fn obstacle_reach(gain: f64, d_o: f64, brake: f64, a_max: f64, speed: f64) -> f64 {
    reach(gain, d_o, 2.0 * brake, a_max, speed, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions and velocities of two bodies at time `t` under constant accelerations.
    fn at(t: f64, p: [f64; 2], v: [f64; 2], a: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        (
            [0, 1].map(|k| p[k] + v[k] * t + 0.5 * a[k] * t * t),
            [0, 1].map(|k| v[k] + a[k] * t),
        )
    }

    #[test]
    fn the_pair_rows_are_the_barrier_condition() {
        // ḣ by a central difference along a trajectory with constant accelerations:
        // the two shares' slacks add up to ḣ + γh.
        let (pi, pj) = ([0.0, 0.0], [80.0, 10.0]);
        let (vi, vj) = ([30.0, 5.0], [-20.0, 0.0]);
        let (ai, aj) = ([3.0, -2.0], [1.0, 4.0]);
        let (d, gain, brake) = (30.0, 0.7, 40.0);
        let h = |t: f64| {
            let (x, u) = at(t, pi, vi, ai);
            let (y, w) = at(t, pj, vj, aj);
            pair_h(
                [x[0] - y[0], x[1] - y[1]],
                [u[0] - w[0], u[1] - w[1]],
                d,
                brake,
            )
        };
        let e = 1e-5;
        let want = (h(e) - h(-e)) / (2.0 * e) + gain * h(0.0);
        let dp = [pi[0] - pj[0], pi[1] - pj[1]];
        let dv = [vi[0] - vj[0], vi[1] - vj[1]];
        let (a_i, b_i) = pair_row(dp, dv, d, gain, brake, 0.5, 0.0).unwrap();
        let (a_j, b_j) =
            pair_row(dp.map(|c| -c), dv.map(|c| -c), d, gain, brake, 0.5, 0.0).unwrap();
        let slack = (b_i - dot(a_i, ai)) + (b_j - dot(a_j, aj));
        assert!(
            (slack - want).abs() < 1e-6 * want.abs().max(1.0),
            "{slack} vs {want}"
        );
    }

    #[test]
    fn the_obstacle_row_is_the_barrier_condition_on_a_circle() {
        // A circle of radius 50 at the origin moving at w; ḣ by a central difference.
        let (rad, w) = (50.0, [10.0, -4.0]);
        let (p0, v0, a0) = ([120.0, 40.0], [-60.0, 5.0], [2.0, 7.0]);
        let (d_o, gain, brake) = (5.0, 0.8, 30.0);
        let h = |t: f64| {
            let (p, v) = at(t, p0, v0, a0);
            let c = [w[0] * t, w[1] * t];
            let q = [p[0] - c[0], p[1] - c[1]];
            let r = q[0].hypot(q[1]);
            let n = [q[0] / r, q[1] / r];
            obstacle_h(r - rad, n, [v[0] - w[0], v[1] - w[1]], d_o, brake)
        };
        let e = 1e-5;
        let want = (h(e) - h(-e)) / (2.0 * e) + gain * h(0.0);
        let r = p0[0].hypot(p0[1]);
        let n = [p0[0] / r, p0[1] / r];
        let vr = [v0[0] - w[0], v0[1] - w[1]];
        let (a, b) = obstacle_row(r - rad, n, rad, vr, d_o, gain, brake, 0.0);
        let slack = b - dot(a, a0);
        assert!(
            (slack - want).abs() < 1e-6 * want.abs().max(1.0),
            "{slack} vs {want}"
        );
    }

    #[test]
    fn beyond_the_pair_reach_no_row_binds() {
        let (gain, d, brake, a, w) = (1.0, 30.0, 48.0, 110.0, 25.0);
        let r = pair_reach(gain, d, brake, a, w);
        for &rr in &[r, 1.5 * r, 4.0 * r] {
            // The worst case: closing at w, no sideways motion.
            let (_, b) = pair_row([rr, 0.0], [-w, 0.0], d, gain, brake, 0.5, 0.0).unwrap();
            assert!(b >= a - 1e-9, "r {rr}: {b} < {a}");
        }
        let (_, b) = pair_row([0.9 * r, 0.0], [-w, 0.0], d, gain, brake, 0.5, 0.0).unwrap();
        assert!(b < a);
    }

    #[test]
    fn beyond_the_obstacle_reach_no_row_binds() {
        let (gain, d_o, brake, a, v) = (1.0, 10.0, 48.0, 110.0, 300.0);
        let r = obstacle_reach(gain, d_o, brake, a, v);
        let (_, b) = obstacle_row(
            r,
            [1.0, 0.0],
            f64::INFINITY,
            [-v, 0.0],
            d_o,
            gain,
            brake,
            0.0,
        );
        assert!(b >= a - 1e-9, "{b}");
        let (_, b) = obstacle_row(
            0.9 * r,
            [1.0, 0.0],
            f64::INFINITY,
            [-v, 0.0],
            d_o,
            gain,
            brake,
            0.0,
        );
        assert!(b < a);
    }

    #[test]
    fn braking_at_the_limit_keeps_h_non_negative() {
        // h = 0 exactly: closing at √(4ā g). Both braking at ā along the line stops
        // the approach at r = d (the barrier's meaning).
        // (rounded off near the boundary: σ(g) = √(k(g + g₀)) − √(k·g₀) ≤ √(k·g)).
        let (d, brake, g): (f64, f64, f64) = (30.0, 40.0, 100.0);
        let k = 4.0 * brake;
        let c = -((k * (g + SOFT)).sqrt() - (k * SOFT).sqrt());
        assert!(pair_h([d + g, 0.0], [c, 0.0], d, brake).abs() < 1e-9);
        // Relative deceleration 2ā from closing speed |c| stops within c²/(4ā) ≤ g.
        assert!(c * c / k <= g);
    }
}
