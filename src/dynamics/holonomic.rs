//! The double integrator of issue 14 in D dimensions (issue 27 flies it with D = 3):
//! `ẍ = u + f(t)` in the inertial frame, with `‖u‖ ≤ a_max` and `‖ẋ‖ ≤ v_max`. It is
//! the holonomic counterpart of the point mass of eq. (10) (the paper's conclusion), with
//! exactly the semantics of [`super::double_integrator`], but on a Cartesian state
//! `(p, v)` kept by the caller instead of [`super::PointMass`]'s `(V, ψ)`.
//!
//! The 2-D functions are left as they are (their results are bit-identical to before);
//! for D = 2 these agree with them to round-off (the tests ask for 1e-12 relative).

use super::Integrator;

/// `a·b`, summed in index order from −0 (the additive identity, so D = 2 gives
/// `a0·b0 + a1·b1` bit for bit).
#[inline]
fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut s = -0.0;
    for k in 0..D {
        s += a[k] * b[k];
    }
    s
}

/// `‖v‖` without overflow or underflow: `hypot` folded over the components (for D = 2,
/// `hypot(hypot(0, x), y) = hypot(x, y)` exactly).
#[inline]
fn norm<const D: usize>(v: &[f64; D]) -> f64 {
    v.iter().fold(0.0, |m, &x| m.hypot(x))
}

/// `‖v‖ < r` for certain, told without `hypot`, as
/// [`super::double_integrator::within`] in D dimensions: false near the sphere, for a
/// tiny `r` or with a NaN, where the caller asks `hypot`.
#[inline]
fn within<const D: usize>(v: &[f64; D], r: f64) -> bool {
    let r2 = r * r;
    r2 > 1e-200 && dot(v, v) < r2 * (1.0 - 1e-12)
}

/// `(ẋ, ẍ)` with `ẍ = u + f` and the speed limit as a hard limit: at `‖ẋ‖ = v_max` (to
/// within 1e-12 relative) the outward part of the acceleration is dropped, and a stage
/// state that overshoots the ball moves at `v_max`.
#[inline]
fn deriv<const D: usize>(
    v: &[f64; D],
    u: &[f64; D],
    f: &[f64; D],
    v_max: f64,
) -> ([f64; D], [f64; D]) {
    let mut a: [f64; D] = std::array::from_fn(|k| u[k] + f[k]);
    let v2 = dot(v, v);
    let cap = v_max * v_max * (1.0 - 1e-12);
    let out = dot(&a, v);
    if out > 0.0 && v2 >= cap {
        for k in 0..D {
            a[k] -= out / v2 * v[k];
        }
    }
    let scale = if v2 > v_max * v_max {
        v_max / v2.sqrt()
    } else {
        1.0
    };
    (v.map(|x| scale * x), a)
}

/// `(p, v) + h·(dp, dv)`.
#[inline]
fn add<const D: usize>(
    (p, v): (&[f64; D], &[f64; D]),
    (dp, dv): (&[f64; D], &[f64; D]),
    h: f64,
) -> ([f64; D], [f64; D]) {
    (
        std::array::from_fn(|k| p[k] + h * dp[k]),
        std::array::from_fn(|k| v[k] + h * dv[k]),
    )
}

/// Saturates `u` to the ball `‖u‖ ≤ a_max` (its direction kept): the D-dimensional
/// [`super::double_integrator::saturate_norm`] (for D = 2, the same bits).
#[inline]
pub fn saturate_norm_n<const D: usize>(u: [f64; D], a_max: f64) -> [f64; D] {
    if within(&u, a_max) {
        return u;
    }
    let m = norm(&u);
    if m > a_max {
        let k = a_max / m;
        u.map(|x| x * k)
    } else {
        u
    }
}

/// Advances position `p` and velocity `v` one step of `dt` under `ẍ = u + f` with `u`
/// held (zero-order hold); `f` is the uncertainty at `t`, `t + dt/2` and `t + dt`
/// (inertial components; Euler uses the first). The speed limit is hard, as in
/// [`super::double_integrator::step`]: the outward part of the acceleration is dropped
/// at `‖v‖ = v_max`, a stage that overshoots moves at `v_max`, and `v` is scaled back
/// to `v_max` after the step if the scheme overshot it. `u` is not saturated here
/// (see [`saturate_norm_n`]).
pub fn step_n<const D: usize>(
    p: &mut [f64; D],
    v: &mut [f64; D],
    u: [f64; D],
    f: &[[f64; D]; 3],
    dt: f64,
    v_max: f64,
    integ: Integrator,
) {
    let (np, mut nv) = match integ {
        Integrator::Euler => {
            let (dp, dv) = deriv(v, &u, &f[0], v_max);
            add((p, v), (&dp, &dv), dt)
        }
        Integrator::Rk4 => {
            let k1 = deriv(v, &u, &f[0], v_max);
            let y2 = add((p, v), (&k1.0, &k1.1), 0.5 * dt);
            let k2 = deriv(&y2.1, &u, &f[1], v_max);
            let y3 = add((p, v), (&k2.0, &k2.1), 0.5 * dt);
            let k3 = deriv(&y3.1, &u, &f[1], v_max);
            let y4 = add((p, v), (&k3.0, &k3.1), dt);
            let k4 = deriv(&y4.1, &u, &f[2], v_max);
            let avg = |a: &[f64; D], b: &[f64; D], c: &[f64; D], d: &[f64; D]| -> [f64; D] {
                std::array::from_fn(|k| (a[k] + 2.0 * b[k] + 2.0 * c[k] + d[k]) / 6.0)
            };
            let dp = avg(&k1.0, &k2.0, &k3.0, &k4.0);
            let dv = avg(&k1.1, &k2.1, &k3.1, &k4.1);
            add((p, v), (&dp, &dv), dt)
        }
    };
    if !within(&nv, v_max) {
        let speed = norm(&nv);
        if speed > v_max {
            let k = v_max / speed;
            nv = nv.map(|x| x * k);
        }
    }
    *p = np;
    *v = nv;
}

#[cfg(test)]
mod tests {
    use super::super::{double_integrator, Limits, PointMass};
    use super::*;

    const A_MAX: f64 = 16.0;
    const V_MAX: f64 = 60.0;

    fn rel(a: &[f64], b: &[f64]) -> f64 {
        let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
        let n: f64 = b.iter().map(|y| y * y).sum();
        d.sqrt() / n.sqrt().max(1.0)
    }

    /// For D = 2, [`step_n`] and [`saturate_norm_n`] against the untouched 2-D
    /// [`double_integrator::step`] and [`double_integrator::saturate_norm`] on random
    /// states (a third of them at top speed, pushed outward, where the cap acts),
    /// controls, uncertainties, steps and both schemes.
    #[test]
    fn d2_agrees_with_the_2d_double_integrator() {
        let lim = Limits {
            v_min: 0.0,
            v_max: V_MAX,
            u1_max: A_MAX,
            u2_max: A_MAX,
        };
        let mut unit = crate::testing::uniform(0x5851_f42d_4c95_7f2d_u64);
        let (mut worst_p, mut worst_v, mut worst_u) = (0.0f64, 0.0f64, 0.0f64);
        let mut capped = 0;
        for k in 0..20_000 {
            let v = match k % 3 {
                0 => V_MAX,
                1 => V_MAX * (1.0 - 1e-3 * unit()),
                _ => V_MAX * unit(),
            };
            let mut s = PointMass {
                x: (unit() - 0.5) * 2e4,
                y: (unit() - 0.5) * 2e4,
                v,
                psi: (unit() - 0.5) * std::f64::consts::TAU,
            };
            let raw = [(unit() - 0.5) * 4.0 * A_MAX, (unit() - 0.5) * 4.0 * A_MAX];
            let u = double_integrator::saturate_norm(raw, A_MAX);
            let un = saturate_norm_n(raw, A_MAX);
            worst_u = worst_u.max(rel(&un, &u));
            assert_eq!(un.map(f64::to_bits), u.map(f64::to_bits), "{raw:?}");
            let f = [0, 1, 2].map(|_| [(unit() - 0.5) * 2.0, (unit() - 0.5) * 2.0]);
            let dt = [0.01, 0.05, 0.2][k % 3];
            let integ = [Integrator::Rk4, Integrator::Euler][(k / 3) % 2];
            let (mut p, mut vel) = ([s.x, s.y], s.velocity());
            capped += usize::from(
                vel[0] * (u[0] + f[0][0]) + vel[1] * (u[1] + f[0][1]) > 0.0 && v == V_MAX,
            );
            step_n(&mut p, &mut vel, u, &f, dt, V_MAX, integ);
            double_integrator::step(&mut s, u, &f, dt, &lim, integ);
            worst_p = worst_p.max(rel(&p, &[s.x, s.y]));
            worst_v = worst_v.max(rel(&vel, &s.velocity()));
        }
        eprintln!("D = 2 vs 2-D: saturate {worst_u:e}, position {worst_p:e}, velocity {worst_v:e} relative; {capped} capped");
        assert!(capped > 1000, "{capped}");
        assert!(worst_p < 1e-12 && worst_v < 1e-12, "{worst_p} {worst_v}");
    }

    #[test]
    fn constant_acceleration_gives_the_parabola_in_3d() {
        // x(t) = x0 + a·t²/2, ẋ = a·t: RK4 is exact for a quadratic (‖a‖·t = 39 ft/s
        // stays under v_max = 100, so the cap never acts).
        let (mut p, mut v) = ([1.0, 2.0, 3.0], [0.0; 3]);
        let a = [3.0, -4.0, 6.0];
        for _ in 0..500 {
            step_n(
                &mut p,
                &mut v,
                a,
                &[[0.0; 3]; 3],
                0.01,
                100.0,
                Integrator::Rk4,
            );
        }
        let t: f64 = 5.0;
        for k in 0..3 {
            let want = [1.0, 2.0, 3.0][k] + 0.5 * a[k] * t * t;
            assert!((p[k] - want).abs() < 1e-9, "{p:?}");
            assert!((v[k] - a[k] * t).abs() < 1e-9, "{v:?}");
        }
    }

    #[test]
    fn speed_stays_under_v_max_and_no_step_moves_faster_in_3d() {
        let mut unit = crate::testing::uniform(0x2545_f491_4f6c_dd1d_u64);
        for integ in [Integrator::Rk4, Integrator::Euler] {
            let (mut p, mut v) = ([0.0; 3], [0.0, 0.0, V_MAX * 0.99]);
            for _ in 0..2000 {
                let raw = [0, 1, 2].map(|_| (unit() - 0.3) * 3.0 * A_MAX);
                let u = saturate_norm_n(raw, A_MAX);
                let m = u.iter().map(|x| x * x).sum::<f64>().sqrt();
                assert!(m <= A_MAX * (1.0 + 1e-15), "{m}");
                let p0 = p;
                step_n(&mut p, &mut v, u, &[[0.1; 3]; 3], 0.01, V_MAX, integ);
                let speed = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                assert!(speed <= V_MAX * (1.0 + 1e-15), "{speed}");
                let d = (0..3).map(|k| (p[k] - p0[k]).powi(2)).sum::<f64>().sqrt();
                assert!(d <= V_MAX * 0.01 * (1.0 + 1e-12), "{d}");
            }
            let speed = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(
                (speed - V_MAX).abs() < 1e-9,
                "the cap must be reached: {speed}"
            );
        }
    }
}
