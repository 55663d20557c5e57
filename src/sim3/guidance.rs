//! The SGC command of eq. (9) in 3-D: a constant command, foraging toward a goal, or a
//! virtual target on the planar rounded path at the profile's altitude.

use super::profile::Profile;
use crate::guidance::{target, Ramp, RoundedPath};
use crate::obstacles3d::P3;
use crate::space::{add, saturated, scale, sub};

/// What the swarm is told: the reference point, `ẋ_cmd` and `ẍ_cmd`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command3 {
    /// Where the SGC is told to be, ft.
    pub p_ref: P3,
    /// `ẋ_cmd`, ft/s.
    pub v: P3,
    /// `ẍ_cmd`, ft/s².
    pub a: P3,
}

/// How `ẋ_cmd` is formed (the 3-D [`crate::guidance::Guidance`]).
#[derive(Debug, Clone)]
pub enum Guidance3 {
    /// A constant `ẋ_cmd`; the reference moves with it from `origin`.
    Constant {
        /// ft/s.
        v: P3,
        /// The SGC at t = 0.
        origin: P3,
    },
    /// `ẋ_cmd = sat_speed(k·(goal − x_SGC))`.
    Goal {
        /// ft.
        goal: P3,
        /// ft/s.
        speed: f64,
        /// 1/s.
        gain: f64,
    },
    /// A virtual target moves along `path` at `speed` (horizontal speed, as in 2-D) at
    /// the altitude `profile(s)`; `ẋ_cmd = ṗ_ref + sat_c(k·(p_ref − x_SGC))`.
    Path {
        /// The horizontal route.
        path: RoundedPath,
        /// Its altitude along the horizontal arc length.
        profile: Profile,
        /// ft/s.
        speed: f64,
        /// 1/s.
        gain: f64,
        /// ft/s.
        max_correction: f64,
        /// A start-and-stop speed profile for vehicles that hover.
        ramp: Option<Ramp>,
    },
}

impl Guidance3 {
    /// The command at `t` for an SGC at `x` moving with `v`.
    pub fn command(&self, t: f64, x: P3, v: P3) -> Command3 {
        match self {
            Guidance3::Constant { v: c, origin } => Command3 {
                p_ref: add(*origin, scale(t, *c)),
                v: *c,
                a: [0.0; 3],
            },
            Guidance3::Goal { goal, speed, gain } => {
                // sat_speed(k·e) with ė = −ẋ_SGC: the capped correction itself.
                let (c, cd) = saturated(*gain, sub(*goal, x), scale(-1.0, v), *speed);
                Command3 {
                    p_ref: *goal,
                    v: c,
                    a: cd,
                }
            }
            Guidance3::Path {
                path,
                profile,
                speed,
                gain,
                max_correction,
                ramp,
            } => {
                let (s, vt, at) = target(path.length(), *speed, *ramp, t);
                let moving = s < path.length();
                let pp = path.eval(s);
                let (z, zp, zpp) = profile.eval(s);
                let p_ref = [pp.p[0], pp.p[1], z];
                let (vf, af) = if moving {
                    (
                        [vt * pp.t[0], vt * pp.t[1], vt * zp],
                        [
                            vt * vt * pp.kn[0] + at * pp.t[0],
                            vt * vt * pp.kn[1] + at * pp.t[1],
                            vt * vt * zpp + at * zp,
                        ],
                    )
                } else {
                    ([0.0; 3], [0.0; 3])
                };
                let cap = if moving {
                    *max_correction
                } else {
                    max_correction.max(*speed)
                };
                let (c, cd) = saturated(*gain, sub(p_ref, x), sub(vf, v), cap);
                Command3 {
                    p_ref,
                    v: add(vf, c),
                    a: add(af, cd),
                }
            }
        }
    }

    /// The horizontal unit direction of travel near `q` (eq. 34's ort axis).
    pub fn tangent_near(&self, q: [f64; 2], x_sgc: P3) -> [f64; 2] {
        let unit = |a: [f64; 2]| {
            let l = a[0].hypot(a[1]);
            if l > 0.0 {
                [a[0] / l, a[1] / l]
            } else {
                [1.0, 0.0]
            }
        };
        match self {
            Guidance3::Constant { v, .. } => unit([v[0], v[1]]),
            Guidance3::Goal { goal, .. } => unit([goal[0] - x_sgc[0], goal[1] - x_sgc[1]]),
            Guidance3::Path { path, .. } => path.eval(path.nearest(q)).t,
        }
    }

    /// The speed the swarm is told to fly at, ft/s.
    pub fn cruise_speed(&self) -> f64 {
        match self {
            Guidance3::Constant { v, .. } => crate::space::norm(*v),
            Guidance3::Goal { speed, .. } | Guidance3::Path { speed, .. } => *speed,
        }
    }

    /// The length of the horizontal route (0 without one).
    pub fn path_length(&self) -> f64 {
        match self {
            Guidance3::Path { path, .. } => path.length(),
            _ => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_path_command_is_the_derivative_of_the_reference() {
        let path =
            RoundedPath::new(&[[0.0, 0.0], [8000.0, 0.0], [8000.0, 6000.0]], 1500.0).unwrap();
        let profile =
            Profile::new(vec![0.0, 3000.0, 6000.0], vec![500.0, 900.0, 900.0], 1200.0).unwrap();
        let g = Guidance3::Path {
            path,
            profile,
            speed: 200.0,
            gain: 0.0,
            max_correction: 50.0,
            ramp: None,
        };
        let h = 1e-4;
        for t in [3.0, 14.0, 16.5, 29.0, 45.0, 52.0] {
            let c = g.command(t, [0.0; 3], [0.0; 3]);
            let cp = g.command(t + h, [0.0; 3], [0.0; 3]);
            let cm = g.command(t - h, [0.0; 3], [0.0; 3]);
            for k in 0..3 {
                let v = (cp.p_ref[k] - cm.p_ref[k]) / (2.0 * h);
                let a = (cp.v[k] - cm.v[k]) / (2.0 * h);
                assert!((v - c.v[k]).abs() < 1e-5, "t {t} v[{k}] {v} vs {}", c.v[k]);
                assert!((a - c.a[k]).abs() < 1e-4, "t {t} a[{k}] {a} vs {}", c.a[k]);
            }
        }
    }

    #[test]
    fn foraging_is_capped_at_the_speed() {
        let g = Guidance3::Goal {
            goal: [1e5, 0.0, 5e4],
            speed: 200.0,
            gain: 0.1,
        };
        let c = g.command(0.0, [0.0; 3], [10.0, 0.0, 0.0]);
        assert!((crate::space::norm(c.v) - 200.0).abs() < 1e-9);
    }
}
