//! The point-mass UAV of eq. (10):
//! `ẋ = V·cos ψ, ẏ = V·sin ψ, V̇ = u1 − f1, ψ̇ = (u2 − f2)/V`.

use super::Integrator;

/// The hard limits of §5.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lowest speed, ft/s.
    pub v_min: f64,
    /// Highest speed, ft/s.
    pub v_max: f64,
    /// |u1| limit, ft/s².
    pub u1_max: f64,
    /// |u2| limit, ft/s².
    pub u2_max: f64,
}

impl Limits {
    /// Saturates a control to the box `|u1| ≤ u1_max`, `|u2| ≤ u2_max`.
    #[inline]
    pub fn saturate(&self, u: [f64; 2]) -> [f64; 2] {
        [
            u[0].clamp(-self.u1_max, self.u1_max),
            u[1].clamp(-self.u2_max, self.u2_max),
        ]
    }
}

/// The bounded uncertainty of eq. (11): `f_k(t) = A_k·sin(ω_k·t + phase_k)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Uncertainty {
    /// Amplitudes `[A1, A2]`, ft/s².
    pub amplitude: [f64; 2],
    /// Angular frequencies, rad/s.
    pub omega: [f64; 2],
}

impl Uncertainty {
    /// `f(t)` for a UAV with phases `phase`.
    #[inline]
    pub fn at(&self, t: f64, phase: [f64; 2]) -> [f64; 2] {
        [
            self.amplitude[0] * (self.omega[0] * t + phase[0]).sin(),
            self.amplitude[1] * (self.omega[1] * t + phase[1]).sin(),
        ]
    }

    /// `(sin, cos)` of `ω_k·τ` at `τ = t, t + dt/2, t + dt`: shared by every UAV, so a
    /// step needs 6 `sin_cos` calls whatever the swarm size.
    pub fn trig(&self, t: f64, dt: f64) -> [[(f64, f64); 2]; 3] {
        let at = |tau: f64| {
            [
                (self.omega[0] * tau).sin_cos(),
                (self.omega[1] * tau).sin_cos(),
            ]
        };
        [at(t), at(t + 0.5 * dt), at(t + dt)]
    }

    /// [`Uncertainty::trig`], taking `τ = t` from `carry` when the last step's `t + dt`
    /// was this same float (it usually is: `t = k·dt`), and leaving this step's `t + dt`
    /// in it: 4 `sin_cos` calls a step instead of 6, the same bits.
    ///
    /// With a [`TrigCarry::shared`] carry, `t + dt/2` and `t + dt` come from a small
    /// per-thread memo when another simulator on this thread asked for the same time
    /// and frequencies (the copies of an environment batch, stepped in lockstep): the
    /// value is a function of its key alone, so a hit and a miss give the same bits.
    pub fn trig_carried(&self, t: f64, dt: f64, carry: &mut TrigCarry) -> [[(f64, f64); 2]; 3] {
        let key = |tau: f64| (tau.to_bits(), self.omega.map(f64::to_bits));
        let pairs = |tau: f64| {
            [
                (self.omega[0] * tau).sin_cos(),
                (self.omega[1] * tau).sin_cos(),
            ]
        };
        let shared = carry.shared;
        let at = |tau: f64| match shared {
            true => memo_trig(key(tau), || pairs(tau)),
            false => pairs(tau),
        };
        let first = match carry.last {
            Some((k, v)) if k == key(t) => v,
            _ => at(t),
        };
        let end = t + dt;
        let out = [first, at(t + 0.5 * dt), at(end)];
        carry.last = Some((key(end), out[2]));
        out
    }

    /// `f` at the three stage times for a UAV whose phases have `(cos φ_k, sin φ_k)`:
    /// `A·sin(ωτ + φ) = A·(sin ωτ·cos φ + cos ωτ·sin φ)`.
    #[inline]
    pub fn stages(&self, trig: &[[(f64, f64); 2]; 3], phase_cs: [(f64, f64); 2]) -> [[f64; 2]; 3] {
        let f = |k: usize, (s, c): (f64, f64)| {
            self.amplitude[k] * (s * phase_cs[k].0 + c * phase_cs[k].1)
        };
        [0, 1, 2].map(|m| [f(0, trig[m][0]), f(1, trig[m][1])])
    }

    /// f̄ of eq. (11): a bound on ‖f‖.
    pub fn bound(&self) -> f64 {
        self.amplitude[0].hypot(self.amplitude[1])
    }
}

/// The bits of a time `τ` and of the frequencies `ω_k`.
type TrigKey = (u64, [u64; 2]);

/// Slots of the per-thread memo of [`Uncertainty::trig_carried`] (direct-mapped).
const MEMO_SLOTS: usize = 128;

/// One memo slot: its key (when filled) and the `(sin, cos)` pairs.
type MemoSlot = (Option<TrigKey>, [(f64, f64); 2]);

thread_local! {
    static TRIG_MEMO: std::cell::RefCell<[MemoSlot; MEMO_SLOTS]> =
        const { std::cell::RefCell::new([(None, [(0.0, 0.0); 2]); MEMO_SLOTS]) };
}

/// `f()`, the pairs for `key`, from this thread's memo when it holds that key.
fn memo_trig(key: TrigKey, f: impl FnOnce() -> [(f64, f64); 2]) -> [(f64, f64); 2] {
    let h = key.0 ^ key.1[0].rotate_left(17) ^ key.1[1].rotate_left(41);
    let slot = (h.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 57) as usize % MEMO_SLOTS;
    TRIG_MEMO.with(|m| {
        let mut m = m.borrow_mut();
        match m[slot] {
            (Some(k), v) if k == key => v,
            _ => {
                let v = f();
                m[slot] = (Some(key), v);
                v
            }
        }
    })
}

/// What [`Uncertainty::trig_carried`] keeps from one step to the next: the last step's
/// `t + dt` (and the frequencies, bit for bit) with its `(sin, cos)` pairs, and
/// whether the per-thread memo is asked (for many simulators stepped in lockstep; a
/// lone simulator never meets its own times again, and skips it).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrigCarry {
    last: Option<(TrigKey, [(f64, f64); 2])>,
    shared: bool,
}

impl TrigCarry {
    /// A carry that asks the per-thread memo (an environment batch's copies).
    pub fn shared() -> Self {
        Self {
            last: None,
            shared: true,
        }
    }
}

/// One UAV's state `(x, y, V, ψ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMass {
    /// Position, ft.
    pub x: f64,
    /// Position, ft.
    pub y: f64,
    /// Speed, ft/s.
    pub v: f64,
    /// Heading, rad.
    pub psi: f64,
}

impl PointMass {
    /// Inertial velocity `V·(cos ψ, sin ψ)`.
    #[inline]
    pub fn velocity(&self) -> [f64; 2] {
        self.velocity_rotated(self.psi.sin_cos())
    }

    /// [`PointMass::velocity`] with `(sin ψ, cos ψ)` given.
    #[inline]
    pub fn velocity_rotated(&self, (s, c): (f64, f64)) -> [f64; 2] {
        [self.v * c, self.v * s]
    }

    #[inline]
    fn deriv(&self, u: [f64; 2], f: [f64; 2], lim: &Limits) -> [f64; 4] {
        self.deriv_rotated(self.psi.sin_cos(), u, f, lim)
    }

    /// [`PointMass::deriv`] with `(sin ψ, cos ψ)` of this state given.
    #[inline]
    fn deriv_rotated(
        &self,
        (s, c): (f64, f64),
        u: [f64; 2],
        f: [f64; 2],
        lim: &Limits,
    ) -> [f64; 4] {
        let mut vd = u[0] - f[0];
        // The speed range is a hard limit: at a bound, V does not move further out.
        if (self.v >= lim.v_max && vd > 0.0) || (self.v <= lim.v_min && vd < 0.0) {
            vd = 0.0;
        }
        [
            self.v * c,
            self.v * s,
            vd,
            (u[1] - f[1]) / self.v.max(lim.v_min).max(1e-9),
        ]
    }

    #[inline]
    fn add(&self, d: [f64; 4], h: f64) -> PointMass {
        PointMass {
            x: self.x + h * d[0],
            y: self.y + h * d[1],
            v: self.v + h * d[2],
            psi: self.psi + h * d[3],
        }
    }

    /// Advances one step of `dt` with the control `u` held (zero-order hold); `f` is
    /// the uncertainty at `t`, `t + dt/2` and `t + dt` (RK4's stage times; Euler uses the
    /// first). V is clamped to the range after the step, and ψ is wrapped to (−π, π].
    pub fn step(
        &mut self,
        u: [f64; 2],
        f: &[[f64; 2]; 3],
        dt: f64,
        lim: &Limits,
        integ: Integrator,
    ) {
        self.step_rotated(self.psi.sin_cos(), u, f, dt, lim, integ);
    }

    /// [`PointMass::step`] with `(sin ψ, cos ψ)` of the state at the start of the step
    /// given (the simulator keeps them from its sense stage): the same bits, one
    /// `sin_cos` fewer.
    pub fn step_rotated(
        &mut self,
        trig: (f64, f64),
        u: [f64; 2],
        f: &[[f64; 2]; 3],
        dt: f64,
        lim: &Limits,
        integ: Integrator,
    ) {
        match integ {
            Integrator::Euler => {
                let next = self.add(self.deriv_rotated(trig, u, f[0], lim), dt);
                self.settle(next, lim);
            }
            Integrator::Rk4 => {
                let k1 = self.deriv_rotated(trig, u, f[0], lim);
                let k2 = self.rk4_stage(k1, 0.5 * dt, u, f[1], lim);
                let k3 = self.rk4_stage(k2, 0.5 * dt, u, f[1], lim);
                let k4 = self.rk4_stage(k3, dt, u, f[2], lim);
                self.rk4_finish(&[k1, k2, k3, k4], dt, lim);
            }
        }
    }

    /// RK4's first stage `k1` of [`PointMass::step_rotated`] (no libm call).
    #[inline]
    pub fn rk4_first(&self, trig: (f64, f64), u: [f64; 2], f: [f64; 2], lim: &Limits) -> [f64; 4] {
        self.deriv_rotated(trig, u, f, lim)
    }

    /// RK4's next stage: the derivative at this state advanced by `h·k` (one
    /// `sin_cos`). A loop of these over the UAVs lets their calls overlap.
    #[inline]
    pub fn rk4_stage(
        &self,
        k: [f64; 4],
        h: f64,
        u: [f64; 2],
        f: [f64; 2],
        lim: &Limits,
    ) -> [f64; 4] {
        self.add(k, h).deriv(u, f, lim)
    }

    /// The step from the four stages (as [`PointMass::step_rotated`] ends it).
    #[inline]
    pub fn rk4_finish(&mut self, k: &[[f64; 4]; 4], dt: f64, lim: &Limits) {
        let mut d = [0.0; 4];
        for i in 0..4 {
            d[i] = (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]) / 6.0;
        }
        let next = self.add(d, dt);
        self.settle(next, lim);
    }

    /// The state `next`, V clamped to the range and ψ wrapped to (−π, π].
    #[inline]
    fn settle(&mut self, next: PointMass, lim: &Limits) {
        *self = next;
        self.v = self.v.clamp(lim.v_min, lim.v_max);
        let pi = std::f64::consts::PI;
        if self.psi > pi || self.psi <= -pi {
            self.psi = (self.psi + pi).rem_euclid(2.0 * pi) - pi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIM: Limits = Limits {
        v_min: 100.0,
        v_max: 300.0,
        u1_max: 48.0,
        u2_max: 96.0,
    };

    /// Guards [`Uncertainty::trig_carried`]: over steps `t = k·dt` (where `t + dt` and
    /// `(k + 1)·dt` sometimes differ in the last bit), a jump in time and a change of
    /// frequency, it gives the bits of [`Uncertainty::trig`], and it does reuse.
    #[test]
    fn carried_trig_is_the_trig_bit_for_bit() {
        let bits = |a: [[(f64, f64); 2]; 3]| a.map(|p| p.map(|(s, c)| (s.to_bits(), c.to_bits())));
        let mut u = Uncertainty {
            amplitude: [1.0, 2.0],
            omega: [0.7, 1.3],
        };
        let mut carry = TrigCarry::shared();
        let (mut reused, mut differ) = (0, 0);
        for dt in [0.01, 0.005, 0.1 / 3.0] {
            for k in (0..3000u64).chain(10_000_000..10_000_200) {
                if k == 1500 {
                    u.omega = [0.7000000000000001, 1.3];
                }
                let t = k as f64 * dt;
                reused += usize::from(carry.last.is_some_and(|(key, _)| key.0 == t.to_bits()));
                differ += usize::from((t + dt).to_bits() != ((k + 1) as f64 * dt).to_bits());
                assert_eq!(bits(u.trig_carried(t, dt, &mut carry)), bits(u.trig(t, dt)));
            }
        }
        assert!(
            reused > 5000 && differ > 100,
            "{reused} reused, {differ} differ"
        );
        // The per-thread memo holds these times now: asked again with other
        // frequencies (another simulator on this thread), it must not answer with theirs.
        let v = Uncertainty {
            amplitude: [1.0, 2.0],
            omega: [0.3, 1.3],
        };
        let (mut cv, mut cu) = (TrigCarry::shared(), TrigCarry::shared());
        for k in (0..3000u64).rev() {
            let t = k as f64 * 0.01;
            assert_eq!(
                bits(v.trig_carried(t, 0.01, &mut cv)),
                bits(v.trig(t, 0.01))
            );
            assert_eq!(
                bits(u.trig_carried(t, 0.01, &mut cu)),
                bits(u.trig(t, 0.01))
            );
        }
    }

    #[test]
    fn constant_turn_rate_traces_the_analytic_circle() {
        // u2 = V²/R gives a circle of radius R; RK4 with dt = 0.01 should be near-exact.
        let (v, r) = (200.0, 1000.0);
        let mut s = PointMass {
            x: 0.0,
            y: 0.0,
            v,
            psi: 0.0,
        };
        let unc = Uncertainty::default();
        let n = 1000;
        let dt = 0.01;
        for k in 0..n {
            let f = unc.stages(&unc.trig(k as f64 * dt, dt), [(1.0, 0.0); 2]);
            s.step([0.0, v * v / r], &f, dt, &LIM, Integrator::Rk4);
        }
        let t = n as f64 * dt;
        let th = v * t / r;
        let (ex, ey) = (r * th.sin(), r * (1.0 - th.cos()));
        assert!(
            (s.x - ex).abs() < 1e-6 && (s.y - ey).abs() < 1e-6,
            "{} {} vs {ex} {ey}",
            s.x,
            s.y
        );
    }

    #[test]
    fn shared_trig_gives_sin_of_omega_t_plus_phase() {
        let unc = Uncertainty {
            amplitude: [0.1, 0.3],
            omega: [0.2, 0.7],
        };
        let ph = [1.1f64, -2.3];
        let f = unc.stages(
            &unc.trig(13.7, 0.01),
            [(ph[0].cos(), ph[0].sin()), (ph[1].cos(), ph[1].sin())],
        );
        for (m, tau) in [13.7, 13.705, 13.71].into_iter().enumerate() {
            let want = unc.at(tau, ph);
            assert!((f[m][0] - want[0]).abs() < 1e-15 && (f[m][1] - want[1]).abs() < 1e-15);
        }
    }

    #[test]
    fn speed_never_leaves_its_range() {
        let mut s = PointMass {
            x: 0.0,
            y: 0.0,
            v: 290.0,
            psi: 0.0,
        };
        let unc = Uncertainty {
            amplitude: [0.1, 0.1],
            omega: [0.2, 0.2],
        };
        for k in 0..1000 {
            let f = unc.stages(&unc.trig(k as f64 * 0.01, 0.01), [(1.0, 0.0); 2]);
            s.step([48.0, 0.0], &f, 0.01, &LIM, Integrator::Rk4);
            assert!(s.v <= 300.0);
        }
        for k in 0..1000 {
            let f = unc.stages(&unc.trig(k as f64 * 0.01, 0.01), [(1.0, 0.0); 2]);
            s.step([-48.0, 0.0], &f, 0.01, &LIM, Integrator::Euler);
            assert!(s.v >= 100.0);
        }
    }
}
