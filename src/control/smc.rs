//! The control law.

use super::Switching;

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
}
