//! Each UAV's estimate of the swarm's geometry centre (eq. 8) and its velocity, by
//! dynamic average consensus over the links it has.
//!
//! The estimator is the proportional–integral one of Freeman, Yang & Lynch (2006),
//! "Stability and convergence properties of dynamic average consensus estimators"
//! (IEEE CDC), with the input's own increment fed through as in Spanos, Olfati-Saber &
//! Murray (2005), "Dynamic consensus on mobile networks" (IFAC World Congress), so
//! that the swarm's common motion is followed without lag. For UAV i with input
//! `r_i = (x̂_i, ẋ_i)` (its own position fix and velocity), estimate `z_i` and
//! integral state `w_i`, over one step of `dt`:
//!
//! ```text
//! z_i(k) = z_i(k−1) + Δr_i(k)
//!          + dt·[γ(r_i − z_i) − kP Σ_j a_ij (z_i − ẑ_j) + kI Σ_j a_ij (w_i − ŵ_j)](k−1)
//! w_i(k) = w_i(k−1) − dt·kI Σ_j a_ij (z_i − ẑ_j)(k−1)
//! ```
//!
//! over the messages `(ẑ_j, ŵ_j)` it read this step, with Metropolis weights
//! `a_ij = 1/(1 + max(d_i, d_j))` (Xiao, Boyd & Lall 2005; `d` the number of links
//! heard), and `ẑ_j` carried forward from its send time to step k−1 at the rate its own input
//! moves it (the sender's velocity, sent with it: between two messages `z_j` moves by
//! `Δr_j`).
//! What it assumes: links are symmetric on average and the weights balanced (then the
//! mean of the `z_i` follows the mean of the `r_i` with the leak `γ`, from any start, so
//! lost or late messages bias it only for a while); clocks are shared (messages are
//! stamped); inputs change slowly against the consensus rate. On a fixed connected
//! graph with fixed inputs each Laplacian mode λ decays as the roots of
//! `s² + (γ + kP·λ)s + kI²λ² = 0`, and the leak sets the mean's rate; the slowest is
//! the algebraic connectivity λ2's (see the docs). A UAV that hears nobody carries its
//! estimate forward by its own increment only (no leak toward itself).

use crate::error::{Error, Result};

/// γ, kP, kI of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConsensusGains {
    /// γ, 1/s: how fast the mean of the estimates returns to the mean of the inputs.
    pub leak: f64,
    /// kP, 1/s.
    pub kp: f64,
    /// kI, 1/s.
    pub ki: f64,
}

impl Default for ConsensusGains {
    fn default() -> Self {
        Self {
            leak: 0.2,
            kp: 20.0,
            ki: 10.0,
        }
    }
}

impl ConsensusGains {
    /// Each gain finite and ≥ 0 (γ, kP > 0), and `dt·kP ≤ 1`, `dt·γ ≤ 1`, so that one
    /// step's correction is a convex combination (stable for any delay).
    pub fn validate(&self, key: &str, dt: f64) -> Result<()> {
        for (name, v, pos) in [
            ("leak", self.leak, true),
            ("kp", self.kp, true),
            ("ki", self.ki, false),
        ] {
            let ok = v.is_finite() && if pos { v > 0.0 } else { v >= 0.0 };
            if !ok {
                let want = if pos { "> 0" } else { "≥ 0" };
                return Err(Error::invalid(
                    format!("{key}.{name}"),
                    format!("must be finite and {want}, got {v:?}"),
                ));
            }
            if dt * v > 1.0 {
                return Err(Error::invalid(
                    format!("{key}.{name}"),
                    format!("{v:?}/s is too fast for sim.dt = {dt} s (need {name}·dt ≤ 1)"),
                ));
            }
        }
        Ok(())
    }
}

/// The estimator's state for `n` UAVs, each a `W = 2·D` vector (position, velocity).
#[derive(Debug, Clone)]
pub struct Consensus<const W: usize> {
    /// γ, kP, kI.
    pub gains: ConsensusGains,
    /// Estimates `z_i`: the SGC's position then velocity.
    pub z: Vec<[f64; W]>,
    /// Integral states `w_i`.
    pub w: Vec<[f64; W]>,
    /// Last input `r_i`.
    r_prev: Vec<[f64; W]>,
}

/// A message: the sender's `z` (as read: carried forward to the reader's time), `w`,
/// the rate at which its input alone moves `z` (its own velocity, for the position
/// part), and its links.
#[derive(Debug, Clone, Copy)]
pub struct Heard<const W: usize> {
    /// ẑ_j.
    pub z: [f64; W],
    /// ṙ_j: how `z_j` moves between messages by its input's increments.
    pub drift: [f64; W],
    /// ŵ_j.
    pub w: [f64; W],
    /// d_j.
    pub degree: u32,
}

impl<const W: usize> Consensus<W> {
    /// Estimates started at `z0` with inputs `r0`, integral states at zero.
    pub fn new(gains: ConsensusGains, z0: Vec<[f64; W]>, r0: Vec<[f64; W]>) -> Self {
        let n = z0.len();
        Self {
            gains,
            z: z0,
            w: vec![[0.0; W]; n],
            r_prev: r0,
        }
    }

    /// UAV `i` restarts from `z0` with input `r0`.
    pub fn restart(&mut self, i: usize, z0: [f64; W], r0: [f64; W]) {
        self.z[i] = z0;
        self.w[i] = [0.0; W];
        self.r_prev[i] = r0;
    }

    /// One step of UAV `i` with input `r` over the messages `heard`. Returns false if it
    /// heard nobody (it then carries its estimate forward by its input's increment).
    pub fn update(&mut self, i: usize, r: [f64; W], heard: &[Heard<W>], dt: f64) -> bool {
        let g = self.gains;
        // The correction compares states at the previous step: this UAV's estimate and
        // input then, and the others' estimates carried to then ([`super::Links::read`]),
        // so that each link's terms cancel between its two ends.
        let (zi, wi, ri) = (self.z[i], self.w[i], self.r_prev[i]);
        let mut z = zi;
        for k in 0..W {
            z[k] += r[k] - ri[k];
        }
        self.r_prev[i] = r;
        if heard.is_empty() {
            self.z[i] = z;
            return false;
        }
        let di = heard.len() as u32;
        let mut pz = [0.0; W];
        let mut iw = [0.0; W];
        for h in heard {
            let a = 1.0 / (1.0 + di.max(h.degree) as f64);
            for k in 0..W {
                pz[k] += a * (zi[k] - h.z[k]);
                iw[k] += a * (wi[k] - h.w[k]);
            }
        }
        for k in 0..W {
            z[k] += dt * (g.leak * (ri[k] - zi[k]) - g.kp * pz[k] + g.ki * iw[k]);
            self.w[i][k] = wi[k] - dt * g.ki * pz[k];
        }
        self.z[i] = z;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every UAV hears every other at once (no delay): the mean of the estimates
    /// follows the mean of the inputs exactly, whatever the weights.
    #[test]
    fn with_symmetric_links_the_mean_estimate_is_the_mean_input() {
        let n = 5;
        let r: Vec<[f64; 2]> = (0..n).map(|i| [i as f64 * 10.0, -(i as f64)]).collect();
        let mut c = Consensus::new(ConsensusGains::default(), r.clone(), r.clone());
        for step in 0..500 {
            let heard: Vec<Vec<Heard<2>>> = (0..n)
                .map(|i| {
                    (0..n)
                        .filter(|&j| j != i)
                        .map(|j| Heard {
                            z: c.z[j],
                            drift: [0.0; 2],
                            w: c.w[j],
                            degree: (n - 1) as u32,
                        })
                        .collect()
                })
                .collect();
            let shift = step as f64 * 0.5;
            for (i, h) in heard.iter().enumerate() {
                let ri = [r[i][0] + shift, r[i][1]];
                c.update(i, ri, h, 0.01);
            }
            let mz: f64 = c.z.iter().map(|z| z[0]).sum::<f64>() / n as f64;
            let mr: f64 = r.iter().map(|q| q[0] + shift).sum::<f64>() / n as f64;
            assert!((mz - mr).abs() < 1e-9, "step {step}: {mz} vs {mr}");
        }
        // And they agree on it.
        let spread =
            c.z.iter()
                .map(|z| (z[0] - c.z[0][0]).abs())
                .fold(0.0, f64::max);
        assert!(spread < 1e-3, "{spread}");
    }

    #[test]
    fn gains_that_overshoot_a_step_are_refused() {
        let g = ConsensusGains {
            kp: 200.0,
            ..Default::default()
        };
        let e = g.validate("communication", 0.01).unwrap_err().to_string();
        assert!(e.contains("communication.kp"), "{e}");
    }
}
