//! Formation slots that turn with the path (`swarm.formation_slots`): each UAV `i` has
//! an offset `o_i = (along, cross)` in the path frame around the SGC, held by the added
//! potential term
//! `J_slot = (k/2)·Σ_i ‖x_i − x̄ − R(θ)·(o_i − ō)‖²`,
//! with `x̄` the SGC (eq. 8), `ō` the mean offset of the active UAVs, `θ(t)` the heading
//! of the path at the virtual target and `R(θ)` the rotation by θ (along = the path's
//! tangent, cross = its left normal). Because `Σ_i (x_i − x̄) = 0` and
//! `Σ_i (o_i − ō) = 0`, its gradient is
//! `∇_i J_slot = k·(x_i − x̄ − R(θ)·(o_i − ō))`, and its exact rate along the motion is
//! `d/dt ∇_i J_slot = k·(ẋ_i − ẋ̄ − θ̇·R(θ + π/2)·(o_i − ō))`.

use crate::error::{Error, Result};
use crate::obstacles::P2;

/// The slots of all N UAVs and the gain k.
#[derive(Debug, Clone, PartialEq)]
pub struct Slots {
    /// `(along, cross)` per UAV, ft.
    pub offsets: Vec<P2>,
    /// Gain k, 1/s.
    pub gain: f64,
}

impl Slots {
    /// Slots for `n` UAVs; the error names the key.
    pub fn new(offsets: Vec<P2>, gain: f64, n: usize) -> Result<Self> {
        if offsets.len() != n {
            return Err(Error::invalid(
                "swarm.formation_slots",
                format!(
                    "needs one [along, cross] per UAV ({n}), got {}",
                    offsets.len()
                ),
            ));
        }
        for (i, o) in offsets.iter().enumerate() {
            if !(o[0].is_finite() && o[1].is_finite()) {
                return Err(Error::invalid(
                    format!("swarm.formation_slots[{i}]"),
                    format!("must be finite, got {o:?}"),
                ));
            }
        }
        if !(gain.is_finite() && gain > 0.0) {
            return Err(Error::invalid(
                "swarm.slot_gain",
                format!("must be > 0, got {gain}"),
            ));
        }
        Ok(Self { offsets, gain })
    }

    /// `R(θ)·(o_i − ō)` for the active UAVs `ids`, with `(c, s) = (cos θ, sin θ)`.
    fn rotated(&self, ids: &[usize], c: f64, s: f64, a: usize, mean: P2) -> P2 {
        let o = self.offsets[ids[a]];
        let (u, v) = (o[0] - mean[0], o[1] - mean[1]);
        [c * u - s * v, s * u + c * v]
    }

    fn mean(&self, ids: &[usize]) -> P2 {
        let m = ids.len().max(1) as f64;
        let (sx, sy) = ids.iter().fold((0.0, 0.0), |(x, y), &i| {
            (x + self.offsets[i][0], y + self.offsets[i][1])
        });
        [sx / m, sy / m]
    }

    /// Adds `∇_i J_slot` into `(gx, gy)` for the active UAVs at `(xs, ys)`; `heading` is
    /// the unit tangent `(cos θ, sin θ)`.
    pub fn add_gradient(
        &self,
        ids: &[usize],
        xs: &[f64],
        ys: &[f64],
        heading: P2,
        g: [&mut [f64]; 2],
    ) {
        let m = ids.len();
        if m == 0 {
            return;
        }
        let inv = 1.0 / m as f64;
        let c = [xs.iter().sum::<f64>() * inv, ys.iter().sum::<f64>() * inv];
        let mean = self.mean(ids);
        let [gx, gy] = g;
        for a in 0..m {
            let r = self.rotated(ids, heading[0], heading[1], a, mean);
            gx[a] += self.gain * (xs[a] - c[0] - r[0]);
            gy[a] += self.gain * (ys[a] - c[1] - r[1]);
        }
    }

    /// Adds `d/dt ∇_i J_slot` into `(fx, fy)` for velocities `(vx, vy)`, the heading and
    /// its rate θ̇ (rad/s).
    #[allow(clippy::too_many_arguments)]
    pub fn add_rate(
        &self,
        ids: &[usize],
        vx: &[f64],
        vy: &[f64],
        heading: P2,
        theta_dot: f64,
        f: [&mut [f64]; 2],
    ) {
        let m = ids.len();
        if m == 0 {
            return;
        }
        let inv = 1.0 / m as f64;
        let c = [vx.iter().sum::<f64>() * inv, vy.iter().sum::<f64>() * inv];
        let mean = self.mean(ids);
        let [fx, fy] = f;
        // R(θ + π/2) = (cos, sin) → (−sin, cos).
        for a in 0..m {
            let r = self.rotated(ids, -heading[1], heading[0], a, mean);
            fx[a] += self.gain * (vx[a] - c[0] - theta_dot * r[0]);
            fy[a] += self.gain * (vy[a] - c[1] - theta_dot * r[1]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn energy(s: &Slots, ids: &[usize], xs: &[f64], ys: &[f64], th: f64) -> f64 {
        let m = ids.len() as f64;
        let (cx, cy) = (xs.iter().sum::<f64>() / m, ys.iter().sum::<f64>() / m);
        let mo = s.mean(ids);
        let mut e = 0.0;
        for (a, &i) in ids.iter().enumerate() {
            let (u, v) = (s.offsets[i][0] - mo[0], s.offsets[i][1] - mo[1]);
            let r = [th.cos() * u - th.sin() * v, th.sin() * u + th.cos() * v];
            e += (xs[a] - cx - r[0]).powi(2) + (ys[a] - cy - r[1]).powi(2);
        }
        0.5 * s.gain * e
    }

    #[test]
    fn gradient_and_rate_match_finite_differences_of_the_slot_energy() {
        let s = Slots::new(
            vec![
                [0.0, 0.0],
                [-150.0, 150.0],
                [-150.0, -150.0],
                [-300.0, 300.0],
                [-300.0, -300.0],
            ],
            0.5,
            5,
        )
        .unwrap();
        let ids = [0, 1, 3, 4]; // UAV 2 has failed
        let xs = [10.0, -120.0, -260.0, -310.0];
        let ys = [5.0, 170.0, 280.0, -320.0];
        let (vx, vy) = ([200.0, 190.0, 210.0, 205.0], [3.0, -4.0, 8.0, 1.0]);
        let (th, thd) = (0.7f64, 0.13);
        let h = 1e-5;
        let (mut gx, mut gy) = (vec![0.0; 4], vec![0.0; 4]);
        s.add_gradient(&ids, &xs, &ys, [th.cos(), th.sin()], [&mut gx, &mut gy]);
        for a in 0..4 {
            let (mut p, mut q) = (xs, xs);
            p[a] += h;
            q[a] -= h;
            let fd = (energy(&s, &ids, &p, &ys, th) - energy(&s, &ids, &q, &ys, th)) / (2.0 * h);
            assert!((fd - gx[a]).abs() < 1e-5, "{a}: {fd} vs {}", gx[a]);
        }
        // The rate: d/dt of the gradient along x + v·t, θ + θ̇·t.
        let grad = |t: f64| {
            let x: Vec<f64> = (0..4).map(|a| xs[a] + vx[a] * t).collect();
            let y: Vec<f64> = (0..4).map(|a| ys[a] + vy[a] * t).collect();
            let th = th + thd * t;
            let (mut gx, mut gy) = (vec![0.0; 4], vec![0.0; 4]);
            s.add_gradient(&ids, &x, &y, [th.cos(), th.sin()], [&mut gx, &mut gy]);
            (gx, gy)
        };
        let (p, q) = (grad(h), grad(-h));
        let (mut fx, mut fy) = (vec![0.0; 4], vec![0.0; 4]);
        s.add_rate(
            &ids,
            &vx,
            &vy,
            [th.cos(), th.sin()],
            thd,
            [&mut fx, &mut fy],
        );
        for a in 0..4 {
            assert!(((p.0[a] - q.0[a]) / (2.0 * h) - fx[a]).abs() < 1e-5);
            assert!(((p.1[a] - q.1[a]) / (2.0 * h) - fy[a]).abs() < 1e-5);
        }
        assert!(Slots::new(vec![[0.0; 2]], 0.5, 2).is_err());
        assert!(Slots::new(vec![[0.0; 2]], 0.0, 1).is_err());
    }
}
