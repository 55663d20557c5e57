//! The sliding-mode law (eqs. 15–24) in 3-D: `s = ẋ + ∇J − ẋ_cmd` (eq. 15), and
//! `u = T(ψ, γ)ᵀ·(ẍ_cmd − ff − u0·σ(s))` for the point mass (docs/3d.md derives the
//! inverse: T is orthonormal), the same inertial command saturated to `‖u‖ ≤ a_max` for
//! the double integrator.

use super::config::Model3;
use super::guidance::Command3;
use crate::control::{Gain, Smc};
use crate::dynamics::{holonomic, Limits3};
use crate::error::{Error, Result};
use crate::obstacles3d::P3;
use crate::space::{add, norm, sub};

/// The law's state: the paper gain's fixed K (eq. 21), and the last u and s per UAV.
#[derive(Debug, Clone)]
pub(crate) struct Law3 {
    pub smc: Smc,
    pub k_bound: Option<f64>,
    pub u: Vec<[f64; 3]>,
    pub s: Vec<[f64; 3]>,
}

/// What the law reads for the UAVs in the swarm, indexed like `ids`.
pub(crate) struct Inputs<'a> {
    pub ids: &'a [usize],
    /// Velocities.
    pub v: &'a [P3],
    /// ∇J (swarm plus obstacles).
    pub g: &'a [P3],
    /// d/dt ∇J (zero for the paper gain).
    pub ff: &'a [P3],
    /// (ψ, γ) of each (point mass).
    pub attitude: &'a [(f64, f64)],
    /// J̄ of eq. (21) (paper gain; 0 otherwise).
    pub j_bar: f64,
    /// f̄.
    pub f_bar: f64,
    /// Per agent id, an outside command `(acceleration, reference velocity)`.
    pub commanded: &'a [Option<(P3, P3)>],
}

impl Law3 {
    pub fn new(smc: Smc, n: usize) -> Self {
        Self {
            smc,
            k_bound: None,
            u: vec![[0.0; 3]; n],
            s: vec![[0.0; 3]; n],
        }
    }

    /// J̄ = N·β·(K + α + ‖ẋ_cmd‖) of eq. (21) with `β` the Hessian bound, K fixed at
    /// the first step to `α + max‖ẋ_i − ẋ_cmd‖`.
    pub fn j_bar(&mut self, g: &[P3], v: &[P3], vc: P3, beta: f64) -> f64 {
        if !matches!(self.smc.gain, Gain::Paper) {
            return 0.0;
        }
        let alpha = g.iter().map(|x| norm(*x)).fold(0.0, f64::max);
        let k = *self
            .k_bound
            .get_or_insert_with(|| alpha + v.iter().map(|x| norm(sub(*x, vc))).fold(0.0, f64::max));
        g.len() as f64 * beta * (k + alpha + norm(vc))
    }

    /// u and s for every UAV in the swarm.
    pub fn control(
        &mut self,
        t: f64,
        model: Model3,
        cmd: &Command3,
        inp: &Inputs,
        lim: &Limits3,
    ) -> Result<()> {
        let u0 = self.smc.u0(inp.f_bar, inp.j_bar);
        let u0_own = inp.f_bar + self.smc.epsilon;
        for (a, &i) in inp.ids.iter().enumerate() {
            // A UAV under outside command tracks its own reference velocity (s = v − v_ref)
            // with the commanded acceleration fed forward, as in 2-D.
            let (s, a_cmd, ff, k) = match inp.commanded[i] {
                Some((acc, v_ref)) => (sub(inp.v[a], v_ref), acc, [0.0; 3], u0_own),
                None => (sub(add(inp.v[a], inp.g[a]), cmd.v), cmd.a, inp.ff[a], u0),
            };
            let w = self.smc.inertial_n(s, a_cmd, ff, k);
            let u = match model {
                Model3::DoubleIntegrator => holonomic::saturate_norm_n(w, lim.u1_max),
                _ => {
                    let (psi, gamma) = inp.attitude[a];
                    lim.saturate(crate::dynamics::to_body(psi, gamma, w))
                }
            };
            if !u.iter().chain(&s).all(|x| x.is_finite()) {
                return Err(Error::Simulation {
                    t,
                    agent: i,
                    what: format!("control is not finite (u = {u:?}, s = {s:?})"),
                });
            }
            self.u[i] = u;
            self.s[i] = s;
        }
        Ok(())
    }
}
