//! The vehicles' states and how each model flies a step.

use super::config::{Config3, Model3};
use crate::dynamics::{holonomic, Integrator, Limits3, PointMass3, Uncertainty3};
use crate::obstacles3d::P3;

/// Every UAV's state: the point mass keeps (x, y, z, V, ψ, γ); the double integrator and
/// the kinematic swarm keep (x, ẋ). `p` and `v` always hold the inertial position and
/// velocity (the sense stage reads them).
#[derive(Debug, Clone)]
pub(crate) struct Fleet {
    pub model: Model3,
    pub pm: Vec<PointMass3>,
    pub p: Vec<P3>,
    pub v: Vec<P3>,
    /// The last (ψ, γ) of a UAV with a velocity, kept while a double integrator hovers.
    pub attitude: Vec<(f64, f64)>,
}

impl Fleet {
    pub fn new(cfg: &Config3) -> Self {
        let n = cfg.count();
        let pm: Vec<PointMass3> = (0..n)
            .map(|i| PointMass3 {
                pos: cfg.positions[i],
                v: cfg.speeds[i],
                psi: cfg.headings[i],
                gamma: cfg.gammas[i],
            })
            .collect();
        let v = match cfg.model {
            Model3::Kinematic => vec![[0.0; 3]; n],
            _ => pm.iter().map(|s| s.velocity()).collect(),
        };
        Self {
            model: cfg.model,
            p: cfg.positions.clone(),
            v,
            attitude: pm.iter().map(|s| (s.psi, s.gamma)).collect(),
            pm,
        }
    }

    /// `(V, ψ, γ)` of UAV `i`.
    pub fn speed_heading_gamma(&self, i: usize) -> (f64, f64, f64) {
        match self.model {
            Model3::PointMass => (self.pm[i].v, self.pm[i].psi, self.pm[i].gamma),
            _ => {
                let (psi, gamma) = self.attitude[i];
                (crate::space::norm(self.v[i]), psi, gamma)
            }
        }
    }

    /// Flies UAV `i` one step under `u` (body frame for the point mass, inertial for
    /// the double integrator) with the uncertainty `f` at the three stage times.
    pub fn fly(
        &mut self,
        i: usize,
        u: [f64; 3],
        f: &[[f64; 3]; 3],
        dt: f64,
        lim: &Limits3,
        integ: Integrator,
    ) {
        match self.model {
            Model3::PointMass => {
                self.pm[i].step(u, f, dt, lim, integ);
                self.p[i] = self.pm[i].pos;
                self.v[i] = self.pm[i].velocity();
            }
            Model3::DoubleIntegrator => {
                holonomic::step_n(&mut self.p[i], &mut self.v[i], u, f, dt, lim.v_max, integ);
                self.orient(i);
            }
            Model3::Kinematic => {}
        }
    }

    /// Updates the (ψ, γ) of a UAV with a velocity (kept as they were at rest).
    pub fn orient(&mut self, i: usize) {
        let v = self.v[i];
        let h = v[0].hypot(v[1]);
        if h > 0.0 || v[2] != 0.0 {
            self.attitude[i] = (
                if h > 0.0 {
                    v[1].atan2(v[0])
                } else {
                    self.attitude[i].0
                },
                v[2].atan2(h),
            );
        }
    }
}

/// `f_k(τ) = A_k·sin(ω_k·τ + φ_k)` at `t`, `t + dt/2` and `t + dt` for phases `ph`.
pub(crate) fn disturbance(unc: &Uncertainty3, ph: [f64; 3], t: f64, dt: f64) -> [[f64; 3]; 3] {
    [t, t + 0.5 * dt, t + dt].map(|tau| unc.at(tau, ph))
}
