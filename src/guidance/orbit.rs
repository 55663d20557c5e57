//! Loitering at the goal (`mission.arrival = "loiter"`): a virtual target circles the
//! goal at the mission speed, and the SGC is told to follow it as it follows a path
//! (eq. 9's command with the same capped correction).
//!
//! With `θ(t) = θ0 + σ·ω·(t − t0)`, `ω = V/R`, `σ = ±1`, the target is
//! `p = g + R·(cos θ, sin θ)`, its velocity `σ·V·(−sin θ, cos θ)` and its acceleration
//! `−(V²/R)·(cos θ, sin θ)`. The command is `ẋ_cmd = ṗ + sat_c(k·(p − x_SGC))` and
//! `ẍ_cmd = p̈ + d/dt sat_c(k·(p − x_SGC))` (exact, as for [`super::Guidance::Path`]).

use super::sgc::saturated;
use super::Command;
use crate::error::{Error, Result};
use crate::obstacles::P2;

/// A circle flown around the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// The goal, ft.
    pub center: P2,
    /// Radius R, ft.
    pub radius: f64,
    /// Target speed V, ft/s.
    pub speed: f64,
    /// +1 counter-clockwise, −1 clockwise.
    pub sense: f64,
    /// Angle of the target at `t0`, rad.
    pub theta0: f64,
    /// When the orbit began, s (run time).
    pub t0: f64,
    /// Gain k of the correction, 1/s.
    pub gain: f64,
    /// Cap on ‖k·(p − x_SGC)‖, ft/s.
    pub max_correction: f64,
}

impl Orbit {
    /// An orbit that starts at `t0` for an SGC at `x` told to move with `v`.
    #[allow(clippy::too_many_arguments)]
    pub fn start(
        center: P2,
        radius: f64,
        speed: f64,
        gain: f64,
        max_correction: f64,
        t0: f64,
        x: P2,
        v: P2,
    ) -> Result<Self> {
        for (k, val) in [("mission.loiter_radius", radius), ("mission.speed", speed)] {
            if !(val.is_finite() && val > 0.0) {
                return Err(Error::invalid(k, format!("must be > 0, got {val}")));
            }
        }
        let (dx, dy) = (x[0] - center[0], x[1] - center[1]);
        // The target starts on the circle straight ahead of the SGC (the swarm does
        // not turn back), or nearest it if it is at rest; it turns the way the SGC
        // goes round the goal (its angular momentum), counter-clockwise if none.
        let theta0 = if v[0] != 0.0 || v[1] != 0.0 {
            v[1].atan2(v[0])
        } else if dx != 0.0 || dy != 0.0 {
            dy.atan2(dx)
        } else {
            0.0
        };
        let spin = dx * v[1] - dy * v[0];
        Ok(Self {
            center,
            radius,
            speed,
            sense: if spin < 0.0 { -1.0 } else { 1.0 },
            theta0,
            t0,
            gain,
            max_correction,
        })
    }

    /// The target's position, velocity and acceleration at run time `t`.
    pub fn target(&self, t: f64) -> (P2, P2, P2) {
        let w = self.speed / self.radius;
        let th = self.theta0 + self.sense * w * (t - self.t0);
        let (s, c) = th.sin_cos();
        let (r, v) = (self.radius, self.speed);
        (
            [self.center[0] + r * c, self.center[1] + r * s],
            [-self.sense * v * s, self.sense * v * c],
            [-v * w * c, -v * w * s],
        )
    }

    /// The command at run time `t` for an SGC at `x` moving with `v`.
    pub fn command(&self, t: f64, x: P2, v: P2) -> Command {
        let (p, pv, pa) = self.target(t);
        let e = [p[0] - x[0], p[1] - x[1]];
        let ed = [pv[0] - v[0], pv[1] - v[1]];
        let (c, cd) = saturated(self.gain, e, ed, self.max_correction);
        Command {
            p_ref: p,
            v: [pv[0] + c[0], pv[1] + c[1]],
            a: [pa[0] + cd[0], pa[1] + cd[1]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_circles_the_goal_and_its_derivatives_are_exact() {
        let o = Orbit::start(
            [100.0, -50.0],
            1500.0,
            200.0,
            0.1,
            50.0,
            3.0,
            [400.0, 350.0],
            [10.0, -1.0],
        )
        .unwrap();
        assert_eq!(o.sense, -1.0, "going round clockwise at the start");
        assert!(
            (o.theta0 - (-1.0f64).atan2(10.0)).abs() < 1e-15,
            "straight ahead"
        );
        let h = 1e-4;
        for t in [3.0, 10.0, 47.5] {
            let (p, v, a) = o.target(t);
            let r = (p[0] - 100.0).hypot(p[1] + 50.0);
            assert!((r - 1500.0).abs() < 1e-9);
            let (pp, vp, _) = o.target(t + h);
            let (pm, vm, _) = o.target(t - h);
            for k in 0..2 {
                assert!(((pp[k] - pm[k]) / (2.0 * h) - v[k]).abs() < 1e-5);
                assert!(((vp[k] - vm[k]) / (2.0 * h) - a[k]).abs() < 1e-5);
            }
        }
        // On the target, moving with it: the command is the target's own motion.
        let (p, v, a) = o.target(20.0);
        let c = o.command(20.0, p, v);
        assert_eq!((c.v, c.a), (v, a));
        assert!(Orbit::start([0.0; 2], 0.0, 200.0, 0.1, 50.0, 0.0, [1.0, 0.0], [0.0; 2]).is_err());
    }
}
