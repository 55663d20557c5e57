//! The 3-D point-mass UAV of issue 27, extending the planar model of eq. (10)
//! (`ẋ = V·cos ψ, ẏ = V·sin ψ, V̇ = u1 − f1, ψ̇ = (u2 − f2)/V`) by a flight-path angle γ:
//!
//! ```text
//! ẋ = V·cos γ·cos ψ,   ẏ = V·cos γ·sin ψ,   ż = V·sin γ,
//! V̇ = u1 − f1,         ψ̇ = (u2 − f2)/(V·cos γ),   γ̇ = (u3 − f3)/V.
//! ```
//!
//! ψ is the heading, measured in the horizontal plane from +x toward +y; γ is the
//! flight-path angle, positive climbing. As in the paper's planar model, `u` is the net
//! acceleration: gravity is not modelled separately (a user who wants it adds
//! `g·(sin γ, 0, cos γ)` to the command, or folds it into `f`).
//!
//! # Body frame
//!
//! The body axes are the columns of `T(ψ, γ) = [t h n]`:
//!
//! ```text
//! t = ( cγ·cψ,  cγ·sψ,  sγ)   along the velocity,
//! h = (   −sψ,     cψ,   0)   lateral, horizontal, to the left,
//! n = (−sγ·cψ, −sγ·sψ,  cγ)   normal, in the vertical plane of t, up.
//! ```
//!
//! They are orthonormal (`t·h = t·n = h·n = 0` by inspection, each of unit length) and
//! right-handed (`h × n = t`, so `det T = +1`). Since `∂t/∂ψ = cγ·h` and `∂t/∂γ = n`,
//! `ṫ = ψ̇·cγ·h + γ̇·n`, and the inertial acceleration of the velocity `V·t` is
//!
//! ```text
//! d/dt (V·t) = V̇·t + V·ψ̇·cγ·h + V·γ̇·n = (u1 − f1)·t + (u2 − f2)·h + (u3 − f3)·n,
//! ```
//!
//! i.e. `ẍ = T·(u − f)`, the 3-D form of eq. (14) (`ẍ = T(ψ)·(u − f)`). T is
//! orthogonal, so the inverse is `u − f = Tᵀ·ẍ`: [`to_body`] is `Tᵀ·a`, [`from_body`]
//! is `T·u`.

use super::Integrator;

/// The hard limits of §5.2 extended to 3-D: the speed range, a box on the three body
/// accelerations and a range of flight-path angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits3 {
    /// Lowest speed, ft/s.
    pub v_min: f64,
    /// Highest speed, ft/s.
    pub v_max: f64,
    /// |u1| limit (along the velocity), ft/s².
    pub u1_max: f64,
    /// |u2| limit (lateral), ft/s².
    pub u2_max: f64,
    /// |u3| limit (normal), ft/s².
    pub u3_max: f64,
    /// Lowest flight-path angle, rad (well above −π/2).
    pub gamma_min: f64,
    /// Highest flight-path angle, rad (well below π/2).
    pub gamma_max: f64,
}

impl Limits3 {
    /// Saturates a body control to the box `|u_k| ≤ u{k}_max`, component by component
    /// (the 3-D form of [`super::Limits::saturate`]).
    #[inline]
    pub fn saturate(&self, u: [f64; 3]) -> [f64; 3] {
        [
            u[0].clamp(-self.u1_max, self.u1_max),
            u[1].clamp(-self.u2_max, self.u2_max),
            u[2].clamp(-self.u3_max, self.u3_max),
        ]
    }
}

/// The bounded uncertainty of eq. (11) in 3-D: `f_k(t) = A_k·sin(ω_k·t + phase_k)`,
/// body components (along `t`, `h`, `n`), as eq. (10) subtracts it from `u`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Uncertainty3 {
    /// Amplitudes `[A1, A2, A3]`, ft/s².
    pub amplitude: [f64; 3],
    /// Angular frequencies, rad/s.
    pub omega: [f64; 3],
}

impl Uncertainty3 {
    /// `f(t)` for a UAV with phases `phase`: `A_k·sin(ω_k·t + phase_k)`.
    #[inline]
    pub fn at(&self, t: f64, phase: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|k| self.amplitude[k] * (self.omega[k] * t + phase[k]).sin())
    }

    /// f̄ of eq. (11): a bound on ‖f‖, the Euclidean norm of the amplitudes.
    pub fn bound(&self) -> f64 {
        let [a, b, c] = self.amplitude;
        a.hypot(b).hypot(c)
    }
}

/// The body frame `[t, h, n]` of the module doc (the columns of `T(ψ, γ)`): along the
/// velocity, lateral to the left, normal up. The 3-D `T` of eq. (13).
#[inline]
pub fn body_frame(psi: f64, gamma: f64) -> [[f64; 3]; 3] {
    let (sp, cp) = psi.sin_cos();
    let (sg, cg) = gamma.sin_cos();
    [
        [cg * cp, cg * sp, sg],
        [-sp, cp, 0.0],
        [-sg * cp, -sg * sp, cg],
    ]
}

/// The body components `Tᵀ·a` of an inertial acceleration `a`: the control that
/// produces `a` (`u − f = Tᵀ·ẍ`, the inverse of eq. (14) in 3-D).
#[inline]
pub fn to_body(psi: f64, gamma: f64, a: [f64; 3]) -> [f64; 3] {
    let [t, h, n] = body_frame(psi, gamma);
    let dot = |e: [f64; 3]| e[0] * a[0] + e[1] * a[1] + e[2] * a[2];
    [dot(t), dot(h), dot(n)]
}

/// The inertial acceleration `T·u = u1·t + u2·h + u3·n` of body components `u`
/// (eq. (14) in 3-D).
#[inline]
pub fn from_body(psi: f64, gamma: f64, u: [f64; 3]) -> [f64; 3] {
    let [t, h, n] = body_frame(psi, gamma);
    [0, 1, 2].map(|k| u[0] * t[k] + u[1] * h[k] + u[2] * n[k])
}

/// One UAV's 3-D state `(x, y, z, V, ψ, γ)`, the extension of eq. (10)'s `(x, y, V, ψ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMass3 {
    /// Position `(x, y, z)`, ft (z up).
    pub pos: [f64; 3],
    /// Speed, ft/s.
    pub v: f64,
    /// Heading, rad, from +x toward +y, in (−π, π].
    pub psi: f64,
    /// Flight-path angle, rad, positive climbing.
    pub gamma: f64,
}

impl PointMass3 {
    /// Inertial velocity `V·t = V·(cos γ·cos ψ, cos γ·sin ψ, sin γ)`.
    #[inline]
    pub fn velocity(&self) -> [f64; 3] {
        let (sp, cp) = self.psi.sin_cos();
        let (sg, cg) = self.gamma.sin_cos();
        [self.v * cg * cp, self.v * cg * sp, self.v * sg]
    }

    /// `(ẋ, ẏ, ż, V̇, ψ̇, γ̇)`, with the speed and flight-path ranges as hard limits: at
    /// a bound, V (or γ) does not move further out.
    #[inline]
    fn deriv(&self, u: [f64; 3], f: [f64; 3], lim: &Limits3) -> [f64; 6] {
        let (sp, cp) = self.psi.sin_cos();
        let (sg, cg) = self.gamma.sin_cos();
        let mut vd = u[0] - f[0];
        if (self.v >= lim.v_max && vd > 0.0) || (self.v <= lim.v_min && vd < 0.0) {
            vd = 0.0;
        }
        let v = self.v.max(lim.v_min).max(1e-9);
        let mut gd = (u[2] - f[2]) / v;
        if (self.gamma >= lim.gamma_max && gd > 0.0) || (self.gamma <= lim.gamma_min && gd < 0.0) {
            gd = 0.0;
        }
        [
            self.v * cg * cp,
            self.v * cg * sp,
            self.v * sg,
            vd,
            (u[1] - f[1]) / (v * cg.max(1e-9)),
            gd,
        ]
    }

    #[inline]
    fn add(&self, d: [f64; 6], h: f64) -> PointMass3 {
        PointMass3 {
            pos: [0, 1, 2].map(|k| self.pos[k] + h * d[k]),
            v: self.v + h * d[3],
            psi: self.psi + h * d[4],
            gamma: self.gamma + h * d[5],
        }
    }

    /// Advances one step of `dt` with the body control `u` held (zero-order hold), as
    /// [`super::PointMass::step`] does for eq. (10); `f` is the uncertainty at `t`,
    /// `t + dt/2` and `t + dt` (RK4's stage times; Euler uses the first). V is clamped
    /// to `[v_min, v_max]` and γ to `[gamma_min, gamma_max]` after the step, and ψ is
    /// wrapped to (−π, π]. `u` is not saturated here (see [`Limits3::saturate`]).
    pub fn step(
        &mut self,
        u: [f64; 3],
        f: &[[f64; 3]; 3],
        dt: f64,
        lim: &Limits3,
        integ: Integrator,
    ) {
        let next = match integ {
            Integrator::Euler => self.add(self.deriv(u, f[0], lim), dt),
            Integrator::Rk4 => {
                let k1 = self.deriv(u, f[0], lim);
                let k2 = self.add(k1, 0.5 * dt).deriv(u, f[1], lim);
                let k3 = self.add(k2, 0.5 * dt).deriv(u, f[1], lim);
                let k4 = self.add(k3, dt).deriv(u, f[2], lim);
                let d =
                    [0, 1, 2, 3, 4, 5].map(|i| (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0);
                self.add(d, dt)
            }
        };
        *self = next;
        self.v = self.v.clamp(lim.v_min, lim.v_max);
        self.gamma = self.gamma.clamp(lim.gamma_min, lim.gamma_max);
        let pi = std::f64::consts::PI;
        if self.psi > pi || self.psi <= -pi {
            self.psi = (self.psi + pi).rem_euclid(2.0 * pi) - pi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIM: Limits3 = Limits3 {
        v_min: 100.0,
        v_max: 300.0,
        u1_max: 48.0,
        u2_max: 96.0,
        u3_max: 96.0,
        gamma_min: -0.5,
        gamma_max: 0.5,
    };

    const NO_F: [[f64; 3]; 3] = [[0.0; 3]; 3];

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    fn norm(a: [f64; 3]) -> f64 {
        dot(a, a).sqrt()
    }

    fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }

    /// Runs `n` steps of `dt` with `u` held and no uncertainty.
    fn fly(s: &mut PointMass3, u: [f64; 3], n: usize, dt: f64, lim: &Limits3) {
        for _ in 0..n {
            s.step(u, &NO_F, dt, lim, Integrator::Rk4);
        }
    }

    #[test]
    fn body_frame_is_a_rotation_and_to_body_inverts_from_body() {
        let mut unit = crate::testing::uniform(0x9e37_79b9_7f4a_7c15_u64);
        let (mut e_orth, mut e_det, mut e_inv) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..10_000 {
            let psi = (unit() - 0.5) * 2.0 * std::f64::consts::PI;
            let gamma = (unit() - 0.5) * 3.0;
            let m = body_frame(psi, gamma);
            for i in 0..3 {
                for j in 0..3 {
                    let want = if i == j { 1.0 } else { 0.0 };
                    e_orth = e_orth.max((dot(m[i], m[j]) - want).abs());
                }
            }
            // det [t h n] = t · (h × n).
            let [t, h, n] = m;
            let cross = [
                h[1] * n[2] - h[2] * n[1],
                h[2] * n[0] - h[0] * n[2],
                h[0] * n[1] - h[1] * n[0],
            ];
            e_det = e_det.max((dot(t, cross) - 1.0).abs());
            let a = [0, 1, 2].map(|_| (unit() - 0.5) * 200.0);
            let back = from_body(psi, gamma, to_body(psi, gamma, a));
            e_inv = e_inv.max(norm(sub(back, a)) / norm(a));
        }
        eprintln!("orthonormality {e_orth:e}, det {e_det:e}, round trip {e_inv:e}");
        assert!(e_orth < 1e-12 && e_det < 1e-12 && e_inv < 1e-12);
    }

    #[test]
    fn body_frame_at_known_attitudes() {
        // Level, heading +x: t = x, h = y (left), n = z (up).
        let m = body_frame(0.0, 0.0);
        assert_eq!(m, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        // Heading +y, climbing at 30°: t = (0, √3/2, 1/2), h = −x, n = (0, −1/2, √3/2).
        let m = body_frame(std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_6);
        let r3 = 3f64.sqrt() / 2.0;
        let want = [[0.0, r3, 0.5], [-1.0, 0.0, 0.0], [0.0, -0.5, r3]];
        for i in 0..3 {
            assert!(norm(sub(m[i], want[i])) < 1e-15, "{m:?}");
        }
    }

    /// `from_body(ψ, γ, u − f)` against a central difference of the velocity
    /// `V·(cγcψ, cγsψ, sγ)` along a trajectory flown with `u` and `f` held.
    #[test]
    fn from_body_is_the_rate_of_the_velocity() {
        let lim = Limits3 {
            gamma_min: -1.2,
            gamma_max: 1.2,
            ..LIM
        };
        let vel = |s: &PointMass3| {
            let (v, p, g) = (s.v, s.psi, s.gamma);
            [v * g.cos() * p.cos(), v * g.cos() * p.sin(), v * g.sin()]
        };
        let mut unit = crate::testing::uniform(0x1234_5678_9abc_def1_u64);
        let mut worst = 0.0f64;
        for k in 0..500 {
            let mut s = PointMass3 {
                pos: [unit() * 1000.0, unit() * 1000.0, unit() * 1000.0],
                v: 150.0 + unit() * 100.0,
                psi: (unit() - 0.5) * 6.2,
                gamma: (unit() - 0.5) * 1.6,
            };
            let u = [
                (unit() - 0.5) * 2.0 * lim.u1_max,
                (unit() - 0.5) * 2.0 * lim.u2_max,
                (unit() - 0.5) * 2.0 * lim.u3_max,
            ];
            let f = if k % 2 == 0 {
                [0.0; 3]
            } else {
                [0, 1, 2].map(|_| (unit() - 0.5) * 10.0)
            };
            let (h, sub_steps) = (1e-3, 10);
            let dt = h / sub_steps as f64;
            let v0 = vel(&s);
            for _ in 0..sub_steps {
                s.step(u, &[f; 3], dt, &lim, Integrator::Rk4);
            }
            let mid = s;
            for _ in 0..sub_steps {
                s.step(u, &[f; 3], dt, &lim, Integrator::Rk4);
            }
            let fd = [0, 1, 2].map(|i| (vel(&s)[i] - v0[i]) / (2.0 * h));
            let want = from_body(mid.psi, mid.gamma, sub(u, f));
            worst = worst.max(norm(sub(fd, want)) / norm(want));
        }
        eprintln!("central difference vs from_body: {worst:e} relative");
        assert!(worst < 1e-6, "{worst}");
    }

    #[test]
    fn constant_lateral_acceleration_flies_the_analytic_helix() {
        // γ held at γ0 (u3 = 0), u1 = 0, u2 = a: ψ̇ = a/(V·cγ0), a horizontal circle of
        // radius R = V²·cγ0²/a climbing at V·sγ0. 20 s is 4.1 rad of turn, so ψ wraps.
        let (v, g0, a) = (200.0f64, 0.2f64, 40.0);
        let mut s = PointMass3 {
            pos: [0.0; 3],
            v,
            psi: 0.0,
            gamma: g0,
        };
        let (n, dt) = (2000, 0.01);
        fly(&mut s, [0.0, a, 0.0], n, dt, &LIM);
        let t = n as f64 * dt;
        let r = v * v * g0.cos().powi(2) / a;
        let th = a / (v * g0.cos()) * t;
        let want = [r * th.sin(), r * (1.0 - th.cos()), v * g0.sin() * t];
        let err = norm(sub(s.pos, want));
        eprintln!("helix R = {r:.3} ft after {th:.3} rad: {err:e} ft");
        assert!(err < 1e-6, "{:?} vs {want:?}", s.pos);
        assert_eq!((s.v, s.gamma), (v, g0));
        let psi_want = th - 2.0 * std::f64::consts::PI;
        assert!((s.psi - psi_want).abs() < 1e-9, "{} vs {psi_want}", s.psi);
    }

    #[test]
    fn constant_normal_acceleration_flies_the_vertical_circle() {
        // ψ fixed, u3 = V²/R: γ̇ = V/R, a circle of radius R in the x-z plane.
        let lim = Limits3 {
            gamma_min: -1.2,
            gamma_max: 1.2,
            ..LIM
        };
        let (v, r) = (200.0f64, 2000.0);
        let mut s = PointMass3 {
            pos: [0.0; 3],
            v,
            psi: 0.0,
            gamma: 0.0,
        };
        let (n, dt) = (1000, 0.01);
        fly(&mut s, [0.0, 0.0, v * v / r], n, dt, &lim);
        let g = v / r * n as f64 * dt;
        let want = [r * g.sin(), 0.0, r * (1.0 - g.cos())];
        let err = norm(sub(s.pos, want));
        eprintln!("vertical arc to γ = {g} rad: {err:e} ft");
        assert!(err < 1e-6, "{:?} vs {want:?}", s.pos);
        assert!((s.gamma - g).abs() < 1e-12 && s.psi == 0.0 && s.v == v);
    }

    #[test]
    fn straight_flight_is_exact() {
        let (v, psi, gamma) = (180.0f64, -2.4f64, 0.3f64);
        for integ in [Integrator::Rk4, Integrator::Euler] {
            let mut s = PointMass3 {
                pos: [0.0; 3],
                v,
                psi,
                gamma,
            };
            let (n, dt) = (1000, 0.01);
            for _ in 0..n {
                s.step([0.0; 3], &NO_F, dt, &LIM, integ);
            }
            let t = n as f64 * dt;
            let dir = [
                gamma.cos() * psi.cos(),
                gamma.cos() * psi.sin(),
                gamma.sin(),
            ];
            let want = dir.map(|d| v * t * d);
            let err = norm(sub(s.pos, want));
            eprintln!("straight flight {integ:?}: {err:e} ft over {} ft", v * t);
            assert!(err < 1e-12 * v * t, "{:?} vs {want:?}", s.pos);
            assert_eq!((s.v, s.psi, s.gamma), (v, psi, gamma));
        }
    }

    #[test]
    fn speed_and_flight_path_angle_never_leave_their_ranges() {
        let unc = Uncertainty3 {
            amplitude: [0.1, 0.1, 0.1],
            omega: [0.2, 0.3, 0.4],
        };
        for integ in [Integrator::Rk4, Integrator::Euler] {
            let mut s = PointMass3 {
                pos: [0.0; 3],
                v: 290.0,
                psi: 0.0,
                gamma: 0.4,
            };
            let mut reached = [false; 4];
            for (sign, n) in [(1.0, 1000), (-1.0, 1500)] {
                for k in 0..n {
                    let t = k as f64 * 0.01;
                    let f = [0.0, 0.005, 0.01].map(|d| unc.at(t + d, [0.0, 1.0, 2.0]));
                    let u = LIM.saturate([sign * 1e3, 1e3, sign * 1e3]);
                    s.step(u, &f, 0.01, &LIM, integ);
                    assert!((LIM.v_min..=LIM.v_max).contains(&s.v), "{s:?}");
                    assert!((LIM.gamma_min..=LIM.gamma_max).contains(&s.gamma), "{s:?}");
                    reached[0] |= s.v == LIM.v_max;
                    reached[1] |= s.v == LIM.v_min;
                    reached[2] |= s.gamma == LIM.gamma_max;
                    reached[3] |= s.gamma == LIM.gamma_min;
                }
            }
            assert_eq!(reached, [true; 4], "{integ:?}: every bound must be hit");
        }
    }

    #[test]
    fn at_the_gamma_bound_a_push_outward_is_dropped() {
        // Held at γ_max with u3 > 0 the UAV keeps γ exactly and still turns laterally.
        let mut s = PointMass3 {
            pos: [0.0; 3],
            v: 200.0,
            psi: 0.0,
            gamma: LIM.gamma_max,
        };
        fly(&mut s, [0.0, 30.0, 50.0], 100, 0.01, &LIM);
        assert_eq!(s.gamma, LIM.gamma_max);
        let want = 30.0 / (200.0 * LIM.gamma_max.cos());
        assert!((s.psi - want).abs() < 1e-12, "{}", s.psi);
        // A push inward leaves the bound.
        fly(&mut s, [0.0, 0.0, -50.0], 1, 0.01, &LIM);
        assert!(s.gamma < LIM.gamma_max);
    }

    #[test]
    fn saturation_and_uncertainty_by_hand() {
        assert_eq!(LIM.saturate([100.0, -100.0, 50.0]), [48.0, -96.0, 50.0]);
        let unc = Uncertainty3 {
            amplitude: [2.0, 3.0, 6.0],
            omega: [0.5, 1.0, 2.0],
        };
        assert_eq!(unc.bound(), 7.0);
        let f = unc.at(1.0, [0.0, 0.5, -1.0]);
        let want = [2.0 * 0.5f64.sin(), 3.0 * 1.5f64.sin(), 6.0 * 1.0f64.sin()];
        assert!(norm(sub(f, want)) < 1e-15);
    }
}
