//! The SGC command of eq. (9).

use super::{target, Ramp, RoundedPath};
use crate::obstacles::P2;

/// What the swarm is told: where the SGC should be, and the velocity and acceleration
/// commands `ẋ_cmd`, `ẍ_cmd`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Where the SGC is told to be, ft.
    pub p_ref: P2,
    /// `ẋ_cmd`, ft/s.
    pub v: P2,
    /// `ẍ_cmd`, ft/s².
    pub a: P2,
}

impl Command {
    /// All zeros: a placeholder where no UAV reads the command.
    pub const fn zero() -> Self {
        Self {
            p_ref: [0.0; 2],
            v: [0.0; 2],
            a: [0.0; 2],
        }
    }
}

/// How `ẋ_cmd` is formed.
#[derive(Debug, Clone)]
pub enum Guidance {
    /// A constant `ẋ_cmd` (Fig. 4; kinematic runs). The reference moves with it from `origin`.
    Constant {
        /// ẋ_cmd, ft/s.
        v: P2,
        /// The SGC at t = 0.
        origin: P2,
    },
    /// Forage toward a goal: `ẋ_cmd = sat_speed(k·(goal − x_SGC))` (Fig. 6).
    Goal {
        /// The goal, ft.
        goal: P2,
        /// Speed limit, ft/s.
        speed: f64,
        /// Gain k, 1/s.
        gain: f64,
    },
    /// Track a path: a virtual target moves along it at `speed`;
    /// `ẋ_cmd = v·t̂ + sat_c(k·(p_ref − x_SGC))` and `ẍ_cmd` its exact derivative,
    /// `v̇·t̂ + v²·κ·n̂ + k·(v·t̂ − ẋ_SGC)` while the correction is below `max_correction` = c.
    /// The cap keeps a swarm that fell behind (around a pop-up, say) from being
    /// dragged faster than the vehicles can fly. After the end, the target waits there
    /// and the cap becomes `max(max_correction, speed)`.
    Path {
        /// The rounded reference path.
        path: RoundedPath,
        /// Speed of the virtual target, ft/s.
        speed: f64,
        /// Gain k, 1/s.
        gain: f64,
        /// Largest correction speed ‖k·(p_ref − x_SGC)‖, ft/s.
        max_correction: f64,
        /// `Some(ramp)`: the target speeds up from `ramp.v_start` and slows to a stop at
        /// the path's end at `ramp.accel`, so that `ẋ_cmd` stays continuous (vehicles
        /// that hover); `None`: it moves at `speed` from the start and stops at once
        /// (the paper's fixed wing, which can neither start nor stop). See [`target`].
        ramp: Option<Ramp>,
    },
}

/// `c = sat_m(k·e)` and its time derivative for `ė`: `k·ė` inside the cap, else
/// `m·(I − ê·êᵀ)·ė/‖e‖`.
pub(crate) fn saturated(k: f64, e: P2, ed: P2, m: f64) -> (P2, P2) {
    let l = e[0].hypot(e[1]);
    if k * l <= m || l == 0.0 {
        return ([k * e[0], k * e[1]], [k * ed[0], k * ed[1]]);
    }
    let u = [e[0] / l, e[1] / l];
    let dot = u[0] * ed[0] + u[1] * ed[1];
    let g = m / l;
    (
        [m * u[0], m * u[1]],
        [g * (ed[0] - dot * u[0]), g * (ed[1] - dot * u[1])],
    )
}

impl Guidance {
    /// The command at time `t` for an SGC at `x` moving with `v`.
    pub fn command(&self, t: f64, x: P2, v: P2) -> Command {
        match self {
            Guidance::Constant { v: c, origin } => Command {
                p_ref: [origin[0] + c[0] * t, origin[1] + c[1] * t],
                v: *c,
                a: [0.0, 0.0],
            },
            Guidance::Goal { goal, speed, gain } => {
                let e = [goal[0] - x[0], goal[1] - x[1]];
                let raw = [gain * e[0], gain * e[1]];
                let m = raw[0].hypot(raw[1]);
                if m <= *speed {
                    Command {
                        p_ref: *goal,
                        v: raw,
                        a: [-gain * v[0], -gain * v[1]],
                    }
                } else {
                    // v = speed·ê; its derivative is speed·(I − ê·êᵀ)·ė/‖e‖ with ė = −ẋ_SGC.
                    let l = e[0].hypot(e[1]);
                    let u = [e[0] / l, e[1] / l];
                    let ed = [-v[0], -v[1]];
                    let dot = u[0] * ed[0] + u[1] * ed[1];
                    let k = speed / l;
                    Command {
                        p_ref: *goal,
                        v: [speed * u[0], speed * u[1]],
                        a: [k * (ed[0] - dot * u[0]), k * (ed[1] - dot * u[1])],
                    }
                }
            }
            Guidance::Path {
                path,
                speed,
                gain,
                max_correction,
                ramp,
            } => {
                let (s, vt, at) = target(path.length(), *speed, *ramp, t);
                // Under way until the end (a target ramping up from rest has vt = 0).
                let moving = s < path.length();
                let pp = path.eval(s);
                let (vf, af) = if moving {
                    (
                        [vt * pp.t[0], vt * pp.t[1]],
                        [
                            vt * vt * pp.kn[0] + at * pp.t[0],
                            vt * vt * pp.kn[1] + at * pp.t[1],
                        ],
                    )
                } else {
                    ([0.0, 0.0], [0.0, 0.0])
                };
                let e = [pp.p[0] - x[0], pp.p[1] - x[1]];
                let ed = [vf[0] - v[0], vf[1] - v[1]];
                // Once the target waits at the end, the swarm may close in at the
                // mission speed (a vehicle that cannot hover must not be told to crawl).
                let cap = if moving {
                    *max_correction
                } else {
                    max_correction.max(*speed)
                };
                let (c, cd) = saturated(*gain, e, ed, cap);
                Command {
                    p_ref: pp.p,
                    v: [vf[0] + c[0], vf[1] + c[1]],
                    a: [af[0] + cd[0], af[1] + cd[1]],
                }
            }
        }
    }

    /// The speed the swarm is told to fly at, ft/s (a constant command's magnitude).
    pub fn cruise_speed(&self) -> f64 {
        match self {
            Guidance::Constant { v, .. } => v[0].hypot(v[1]),
            Guidance::Goal { speed, .. } | Guidance::Path { speed, .. } => *speed,
        }
    }

    /// The unit direction of travel near `q`, for the ort frame of eq. (34).
    pub fn tangent_near(&self, q: P2, x_sgc: P2) -> P2 {
        let norm = |a: P2| {
            let l = a[0].hypot(a[1]);
            if l > 0.0 {
                [a[0] / l, a[1] / l]
            } else {
                [1.0, 0.0]
            }
        };
        match self {
            Guidance::Constant { v, .. } => norm(*v),
            Guidance::Goal { goal, .. } => norm([goal[0] - x_sgc[0], goal[1] - x_sgc[1]]),
            Guidance::Path { path, .. } => path.eval(path.nearest(q)).t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn braking_command_derivative_matches_finite_difference() {
        let path = RoundedPath::new(&[[0.0, 0.0], [400.0, 0.0], [400.0, 400.0]], 150.0).unwrap();
        let g = Guidance::Path {
            path,
            speed: 30.0,
            gain: 0.1,
            max_correction: 15.0,
            ramp: Some(Ramp {
                accel: 4.0,
                v_start: 5.0,
            }),
        };
        // It speeds up over the first 6.25 s (109.4 ft), brakes over the last 112.5 ft,
        // on the arc and the last leg.
        let line = ([10.0, -5.0], [28.0, 3.0]);
        rate_matches_finite_difference(&g, line, &[1.0, 5.0, 12.0, 18.0, 21.0, 23.0]);
    }

    /// d/dt of ẋ_cmd by a central difference equals ẍ_cmd at `times`, for an SGC on
    /// the line `x0 + v·t`.
    fn rate_matches_finite_difference(g: &Guidance, (x0, v): (P2, P2), times: &[f64]) {
        let x = |t: f64| [x0[0] + v[0] * t, x0[1] + v[1] * t];
        for &t in times {
            let h = 1e-5;
            let (cp, cm) = (g.command(t + h, x(t + h), v), g.command(t - h, x(t - h), v));
            let c = g.command(t, x(t), v);
            for k in 0..2 {
                let fd = (cp.v[k] - cm.v[k]) / (2.0 * h);
                assert!(
                    (fd - c.a[k]).abs() < 1e-4,
                    "t={t} k={k}: {fd} vs {}",
                    c.a[k]
                );
            }
        }
    }

    #[test]
    fn path_command_derivative_matches_finite_difference() {
        let path = RoundedPath::new(&[[0.0, 0.0], [2000.0, 0.0], [2000.0, 2000.0]], 500.0).unwrap();
        let g = Guidance::Path {
            path,
            speed: 200.0,
            gain: 0.1,
            max_correction: 50.0,
            ramp: None,
        };
        // An SGC moving on a straight line; compare d/dt of ẋ_cmd with ẍ_cmd. At the
        // late times the SGC is far from the target, so the correction is capped.
        let line = ([30.0, -20.0], [190.0, 15.0]);
        rate_matches_finite_difference(&g, line, &[2.0, 9.0, 11.0, 30.0, 60.0]);
    }
}
