//! The double integrator of issue 14: `ẍ = u + f(t)` in the inertial frame, with
//! `‖u‖ ≤ a_max` and `‖ẋ‖ ≤ v_max`. A holonomic vehicle (quadrotor, satellite, mobile
//! robot: the paper's conclusion) that may hover.
//!
//! The state shares [`PointMass`]'s fields: position, speed `V = ‖ẋ‖` and `ψ`, the
//! direction of `ẋ` (kept as it was while the vehicle hovers, `V = 0`). The step itself
//! runs in Cartesian coordinates, where the model is linear and has no singularity at
//! `V = 0`.

use super::{Integrator, Limits, PointMass};

/// `[x, y, ẋ, ẏ]`.
type State = [f64; 4];

/// `ẋ` and `ẍ = u + f`, with the speed limit as a hard limit: at `‖ẋ‖ = v_max` (to
/// within round-off: the state comes back from `(V, ψ)`) the outward part of the
/// acceleration is dropped, and a stage state that overshoots the disc moves at
/// `v_max`, so no stage, and no step, moves faster than `v_max`.
#[inline]
fn deriv(s: &State, u: [f64; 2], f: [f64; 2], v_max: f64) -> State {
    let mut a = [u[0] + f[0], u[1] + f[1]];
    let v2 = s[2] * s[2] + s[3] * s[3];
    let cap = v_max * v_max * (1.0 - 1e-12);
    let out = a[0] * s[2] + a[1] * s[3];
    // Both sides formed and one selected: at the speed limit under random commands
    // this branch is a coin toss, and a select costs less than its mispredictions.
    let m = out / v2;
    let dropped = [a[0] - m * s[2], a[1] - m * s[3]];
    if out > 0.0 && v2 >= cap {
        a = dropped;
    }
    let k = if v2 > v_max * v_max {
        v_max / v2.sqrt()
    } else {
        1.0
    };
    [k * s[2], k * s[3], a[0], a[1]]
}

#[inline]
fn add(s: &State, d: &State, h: f64) -> State {
    [0, 1, 2, 3].map(|k| s[k] + h * d[k])
}

/// `‖v‖ < r` for certain, told without `hypot`: `x² + y²` is within a few ulps of
/// `‖v‖²` (an underflow only lowers it, an overflow gives ∞), so a margin of 1e−12
/// leaves no case where `hypot` would say otherwise; near the circle, for a tiny `r`, or
/// with a NaN, this says false and the caller asks `hypot`.
#[inline]
pub fn within(v: [f64; 2], r: f64) -> bool {
    let r2 = r * r;
    r2 > 1e-200 && v[0] * v[0] + v[1] * v[1] < r2 * (1.0 - 1e-12)
}

/// Saturates `u` to the disc `‖u‖ ≤ a_max` (its direction kept).
#[inline]
pub fn saturate_norm(u: [f64; 2], a_max: f64) -> [f64; 2] {
    if within(u, a_max) {
        return u;
    }
    let m = u[0].hypot(u[1]);
    if m > a_max {
        let k = a_max / m;
        [u[0] * k, u[1] * k]
    } else {
        u
    }
}

/// Advances `s` one step of `dt` under `ẍ = u + f` with `u` held (zero-order hold);
/// `f` is the uncertainty at `t`, `t + dt/2` and `t + dt` (inertial components). The
/// speed is brought back to `lim.v_max` after the step if the scheme overshot it.
pub fn step(
    s: &mut PointMass,
    u: [f64; 2],
    f: &[[f64; 2]; 3],
    dt: f64,
    lim: &Limits,
    integ: Integrator,
) {
    let v = s.velocity();
    step_from(s, v, u, f, dt, lim, integ);
}

/// [`step`] with the velocity `s.velocity()` given (the simulator keeps it from its
/// sense stage): the same bits, one `sin_cos` fewer.
pub fn step_from(
    s: &mut PointMass,
    v: [f64; 2],
    u: [f64; 2],
    f: &[[f64; 2]; 3],
    dt: f64,
    lim: &Limits,
    integ: Integrator,
) {
    let next = advance([s.x, s.y], v, u, f, dt, lim.v_max, integ);
    settle(s, next, lim.v_max);
}

/// The arithmetic of [`step_from`]: `[x, y, ẋ, ẏ]` after one step from position `p`
/// and velocity `v` (no libm call, so that a loop of these over the UAVs overlaps).
#[inline]
pub fn advance(
    p: [f64; 2],
    v: [f64; 2],
    u: [f64; 2],
    f: &[[f64; 2]; 3],
    dt: f64,
    vm: f64,
    integ: Integrator,
) -> [f64; 4] {
    let y: State = [p[0], p[1], v[0], v[1]];
    match integ {
        Integrator::Euler => add(&y, &deriv(&y, u, f[0], vm), dt),
        Integrator::Rk4 => {
            let k1 = deriv(&y, u, f[0], vm);
            let k2 = deriv(&add(&y, &k1, 0.5 * dt), u, f[1], vm);
            let k3 = deriv(&add(&y, &k2, 0.5 * dt), u, f[1], vm);
            let k4 = deriv(&add(&y, &k3, dt), u, f[2], vm);
            let d = [0, 1, 2, 3].map(|k| (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]) / 6.0);
            add(&y, &d, dt)
        }
    }
}

/// The state after [`advance`]'s `next`: its position, and its velocity as speed and
/// heading (the speed capped at `vm`; the heading kept while it hovers).
#[inline]
pub fn settle(s: &mut PointMass, next: [f64; 4], vm: f64) {
    s.x = next[0];
    s.y = next[1];
    let speed = next[2].hypot(next[3]);
    if speed > 0.0 {
        s.psi = next[3].atan2(next[2]);
    }
    s.v = speed.min(vm);
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIM: Limits = Limits {
        v_min: 0.0,
        v_max: 60.0,
        u1_max: 16.0,
        u2_max: 16.0,
    };

    fn at_rest() -> PointMass {
        PointMass {
            x: 0.0,
            y: 0.0,
            v: 0.0,
            psi: 0.3,
        }
    }

    /// Guards the shortcut of [`within`]: wherever it says "inside", `hypot` says so
    /// too, so [`saturate_norm`] keeps the bits it had with `hypot` alone. Vectors
    /// straddle the circle to 1e-15 relative, with tiny, huge and NaN cases.
    #[test]
    fn within_never_disagrees_with_hypot() {
        let mut unit = crate::testing::uniform(0x2545_f491_4f6c_dd1d_u64);
        let mut inside = 0;
        for k in 0..200_000 {
            let r = [1e-120, 1e-3, 1.0, 16.1, 3e5, 1e150][k % 6];
            let rel = [1e-15, 1e-13, 1e-12, 1e-9, 0.5][k % 5];
            let (phi, m) = (unit() * 7.0, r * (1.0 + (unit() - 0.5) * 2.0 * rel));
            let v = [m * phi.cos(), m * phi.sin()];
            if within(v, r) {
                inside += 1;
                assert!(v[0].hypot(v[1]) < r, "{v:?} {r}");
            }
            let old = if v[0].hypot(v[1]) > r {
                let k = r / v[0].hypot(v[1]);
                [v[0] * k, v[1] * k]
            } else {
                v
            };
            assert_eq!(saturate_norm(v, r).map(f64::to_bits), old.map(f64::to_bits));
        }
        assert!(inside > 10_000, "the shortcut must be taken: {inside}");
        assert!(!within([f64::NAN, 0.0], 1.0));
        assert!(!within([1e300, 1e300], 1e200));
    }

    #[test]
    fn constant_acceleration_gives_the_parabola() {
        // x(t) = a·t²/2, ẋ = a·t: RK4 is exact for a quadratic.
        let mut s = at_rest();
        let a = [3.0, -4.0];
        let dt = 0.01;
        for _ in 0..500 {
            step(&mut s, a, &[[0.0; 2]; 3], dt, &LIM, Integrator::Rk4);
        }
        let t: f64 = 5.0;
        assert!((s.x - 0.5 * a[0] * t * t).abs() < 1e-9, "{}", s.x);
        assert!((s.y - 0.5 * a[1] * t * t).abs() < 1e-9, "{}", s.y);
        assert!((s.v - 5.0 * t).abs() < 1e-9, "{}", s.v);
        assert!((s.psi - (-4.0f64).atan2(3.0)).abs() < 1e-12);
    }

    #[test]
    fn zero_control_hovers_and_keeps_its_heading() {
        let mut s = at_rest();
        for _ in 0..100 {
            step(
                &mut s,
                [0.0; 2],
                &[[0.0; 2]; 3],
                0.01,
                &LIM,
                Integrator::Rk4,
            );
        }
        assert_eq!((s.x, s.y, s.v, s.psi), (0.0, 0.0, 0.0, 0.3));
    }

    #[test]
    fn speed_stays_under_v_max_and_turns_freely_there() {
        let mut s = PointMass {
            x: 0.0,
            y: 0.0,
            v: 59.0,
            psi: 0.0,
        };
        for _ in 0..1000 {
            step(
                &mut s,
                [16.0, 0.0],
                &[[0.0; 2]; 3],
                0.01,
                &LIM,
                Integrator::Rk4,
            );
            assert!(s.v <= LIM.v_max);
        }
        assert!((s.v - LIM.v_max).abs() < 1e-9);
        // A sideways push at top speed turns it without speeding it up.
        for _ in 0..100 {
            step(
                &mut s,
                [0.0, 16.0],
                &[[0.0; 2]; 3],
                0.01,
                &LIM,
                Integrator::Euler,
            );
            assert!(s.v <= LIM.v_max);
        }
        assert!(s.psi > 0.2, "{}", s.psi);
    }

    #[test]
    fn no_step_moves_faster_than_v_max() {
        // At top speed and pushed outward, every step's displacement is ≤ v_max·dt
        // (regression: RK4's stage states left the disc and moved the position faster).
        for (k, psi) in [0.0, 0.4, 1.1, 2.0, -2.9].into_iter().enumerate() {
            let mut s = PointMass {
                x: 0.0,
                y: 0.0,
                v: LIM.v_max,
                psi,
            };
            let u = [16.0 * (psi + 0.3).cos(), 16.0 * (psi + 0.3).sin()];
            for _ in 0..200 {
                let (x0, y0) = (s.x, s.y);
                step(
                    &mut s,
                    u,
                    &[[0.1 * k as f64; 2]; 3],
                    0.01,
                    &LIM,
                    Integrator::Rk4,
                );
                let d = (s.x - x0).hypot(s.y - y0);
                assert!(d <= LIM.v_max * 0.01 * (1.0 + 1e-12), "{d}");
            }
        }
    }

    #[test]
    fn saturation_keeps_the_direction() {
        let u = saturate_norm([30.0, 40.0], 10.0);
        assert!((u[0] - 6.0).abs() < 1e-12 && (u[1] - 8.0).abs() < 1e-12);
        assert_eq!(saturate_norm([3.0, 4.0], 10.0), [3.0, 4.0]);
    }
}
