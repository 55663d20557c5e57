//! The control law.

use super::Switching;
use crate::dynamics::to_body;

/// How the switching gain u0 (eq. 24) and the feed-forward are chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gain {
    /// The paper's eq. (24): `u0 = f̄ + J̄ + ε` with `J̄ = N·β·(K + α + ‖ẋ_cmd‖)` (eq. 21)
    /// evaluated at the current state, and no feed-forward.
    Paper,
    /// Feed the exact `d/dt ∇J` forward and switch with `u0 = f̄ + ε`.
    Equivalent,
    /// Feed `d/dt ∇J` forward and switch with a fixed `u0`, ft/s².
    Constant(f64),
}

/// The controller's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smc {
    /// Gain choice.
    pub gain: Gain,
    /// σ(s).
    pub switching: Switching,
    /// ε of eq. (24), ft/s².
    pub epsilon: f64,
}

impl Smc {
    /// Whether the law feeds `d/dt ∇J` forward.
    pub fn feeds_forward(&self) -> bool {
        !matches!(self.gain, Gain::Paper)
    }

    /// u0 for this step. `f_bar` is the uncertainty bound; `j_bar` is eq. (21)'s bound
    /// (used only by [`Gain::Paper`]).
    pub fn u0(&self, f_bar: f64, j_bar: f64) -> f64 {
        match self.gain {
            Gain::Paper => f_bar + j_bar + self.epsilon,
            Gain::Equivalent => f_bar + self.epsilon,
            Gain::Constant(u0) => u0,
        }
    }

    /// The (unsaturated) inertial acceleration the law asks for,
    /// `ẍ_cmd − ff − u0·σ(s)`: a double integrator's control as it is.
    #[inline]
    pub fn inertial(&self, s: [f64; 2], a_cmd: [f64; 2], ff: [f64; 2], u0: f64) -> [f64; 2] {
        [
            a_cmd[0] - ff[0] - u0 * self.switching.apply(s[0]),
            a_cmd[1] - ff[1] - u0 * self.switching.apply(s[1]),
        ]
    }

    /// [`Smc::inertial`] in D dimensions: `ẍ_cmd − ff − u0·σ(s)` component by
    /// component (for D = 2 the same bits as [`Smc::inertial`]), the control of the
    /// double integrator in D dimensions as it is.
    #[inline]
    pub fn inertial_n<const D: usize>(
        &self,
        s: [f64; D],
        a_cmd: [f64; D],
        ff: [f64; D],
        u0: f64,
    ) -> [f64; D] {
        std::array::from_fn(|k| a_cmd[k] - ff[k] - u0 * self.switching.apply(s[k]))
    }

    /// The (unsaturated) 3-D body control `u = T(ψ, γ)ᵀ·(ẍ_cmd − ff − u0·σ(s))` for the
    /// point mass of [`crate::dynamics::PointMass3`]: the law of [`Smc::control`] (the
    /// inertial-frame correction of eq. (22) for the model of eq. (10)) with the 3-D
    /// body frame of [`crate::dynamics::body_frame`].
    #[inline]
    pub fn control3(
        &self,
        psi: f64,
        gamma: f64,
        s: [f64; 3],
        a_cmd: [f64; 3],
        ff: [f64; 3],
        u0: f64,
    ) -> [f64; 3] {
        to_body(psi, gamma, self.inertial_n(s, a_cmd, ff, u0))
    }

    /// The (unsaturated) control `u = T(ψ)ᵀ·(ẍ_cmd − ff − u0·σ(s))` in the body frame.
    #[inline]
    pub fn control(
        &self,
        psi: f64,
        s: [f64; 2],
        a_cmd: [f64; 2],
        ff: [f64; 2],
        u0: f64,
    ) -> [f64; 2] {
        self.control_rotated(psi.sin_cos(), s, a_cmd, ff, u0)
    }

    /// [`Smc::control`] with `(sin ψ, cos ψ)` given (the step computed them already).
    #[inline]
    pub fn control_rotated(
        &self,
        (sn, cs): (f64, f64),
        s: [f64; 2],
        a_cmd: [f64; 2],
        ff: [f64; 2],
        u0: f64,
    ) -> [f64; 2] {
        let [wx, wy] = self.inertial(s, a_cmd, ff, u0);
        [cs * wx + sn * wy, -sn * wx + cs * wy]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotating_back_gives_the_inertial_command() {
        // T(ψ)·u must equal the inertial acceleration we asked for.
        let c = Smc {
            gain: Gain::Equivalent,
            switching: Switching::Sat(5.0),
            epsilon: 20.0,
        };
        let psi = 0.7;
        let u = c.control(psi, [1.0, -2.0], [3.0, 4.0], [0.5, -0.5], 20.0);
        let (sn, cs) = psi.sin_cos();
        let ax = cs * u[0] - sn * u[1];
        let ay = sn * u[0] + cs * u[1];
        assert!((ax - (3.0 - 0.5 - 20.0 * 0.2)).abs() < 1e-12);
        assert!((ay - (4.0 + 0.5 + 20.0 * 0.4)).abs() < 1e-12);
    }

    #[test]
    fn inertial_n_in_2d_is_inertial_bit_for_bit() {
        let mut unit = crate::testing::uniform(0x6a09_e667_f3bc_c909_u64);
        for k in 0..30_000 {
            let c = Smc {
                gain: Gain::Equivalent,
                switching: [Switching::Sign, Switching::Sat(5.0), Switching::Tanh(3.0)][k % 3],
                epsilon: 20.0,
            };
            let mut r = || (unit() - 0.5) * [1e-3, 1.0, 20.0, 1e4][k % 4];
            let (s, a, ff, u0) = ([r(), r()], [r(), r()], [r(), r()], r().abs());
            let s = if k % 7 == 0 { [0.0, s[1]] } else { s };
            assert_eq!(
                c.inertial_n(s, a, ff, u0).map(f64::to_bits),
                c.inertial(s, a, ff, u0).map(f64::to_bits)
            );
        }
    }

    #[test]
    fn control3_rotates_the_inertial_command_into_the_body_frame() {
        let c = Smc {
            gain: Gain::Equivalent,
            switching: Switching::Sat(5.0),
            epsilon: 20.0,
        };
        let (s, a, ff, u0) = ([1.0, -2.0, 10.0], [3.0, 4.0, -1.0], [0.5, -0.5, 2.0], 20.0);
        // By hand: a − ff − u0·sat(s/5) = (3 − 0.5 − 4, 4 + 0.5 + 8, −1 − 2 − 20).
        let w = [-1.5, 12.5, -23.0];
        // Level, heading +x: the body axes are x, y, z.
        let u = c.control3(0.0, 0.0, s, a, ff, u0);
        assert_eq!(u, w);
        // Heading +y, level: t = y, h = −x, n = z.
        let u = c.control3(std::f64::consts::FRAC_PI_2, 0.0, s, a, ff, u0);
        let want = [w[1], -w[0], w[2]];
        assert!((0..3).all(|k| (u[k] - want[k]).abs() < 1e-12), "{u:?}");
        // Heading +x, climbing at 90°: t = z, h = y, n = −x.
        let u = c.control3(0.0, std::f64::consts::FRAC_PI_2, s, a, ff, u0);
        let want = [w[2], w[1], -w[0]];
        assert!((0..3).all(|k| (u[k] - want[k]).abs() < 1e-12), "{u:?}");
        // Any attitude: T·u gives the inertial command back.
        let (psi, gamma) = (-2.2, 0.35);
        let back = crate::dynamics::from_body(psi, gamma, c.control3(psi, gamma, s, a, ff, u0));
        assert!((0..3).all(|k| (back[k] - w[k]).abs() < 1e-12), "{back:?}");
    }
}
