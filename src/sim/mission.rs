//! The mission: where the SGC (eq. 8) is told to go (eq. 9), the goal, and relocation
//! to a new goal along a path replanned in flight.

use crate::error::{Error, Result};
use crate::events::{Event, EventKind};
use crate::guidance::{target, Command, Guidance, Orbit, RoundedPath};
use crate::obstacles::P2;

/// What the swarm does once the SGC is within the goal tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Arrival {
    /// The run ends there (the paper).
    Stop,
    /// It circles the goal at this radius (ft) until the duration ends ([`Orbit`]).
    Loiter {
        /// ft.
        radius: f64,
    },
    /// It holds at the goal until the duration ends: the guidance goes on (a path's
    /// virtual target waits at its end), and a vehicle that can hover stops there.
    Hover,
}

/// Guidance, goal and the SGC's last command.
#[derive(Debug, Clone)]
pub struct Mission {
    /// How ẋ_cmd is formed ([`Mission::guidance`]; changed by the mission's own
    /// methods only, which first settle a deferred command).
    guidance: Guidance,
    /// The guidance's time origin: the virtual target of a path starts at `t0`.
    t0: f64,
    /// The run ends (or loiters) once the SGC is within `goal_tolerance` of it.
    pub goal: Option<P2>,
    /// ft.
    pub goal_tolerance: f64,
    /// The SGC of the active UAVs at this step.
    pub sgc: P2,
    /// The command at this step ([`Mission::cmd`]), unless `pending`.
    cmd: Command,
    /// The inputs of this step's command when nothing needed it as the step was taken
    /// ([`Mission::defer`]): formed only if it is read ([`Mission::cmd`]).
    pending: Option<(f64, P2, P2)>,
    /// What to do at the goal.
    pub arrival: Arrival,
    /// The orbit flown since arriving (loiter only; [`Mission::loiter`]).
    loiter: Option<Orbit>,
    /// It has arrived (and loiters or hovers since).
    arrived: bool,
}

impl Mission {
    /// A mission that starts at t = 0.
    pub fn new(guidance: Guidance, goal: Option<P2>, goal_tolerance: f64) -> Self {
        Self {
            guidance,
            t0: 0.0,
            goal,
            goal_tolerance,
            sgc: [0.0; 2],
            cmd: Command {
                p_ref: [0.0; 2],
                v: [0.0; 2],
                a: [0.0; 2],
            },
            pending: None,
            arrival: Arrival::Stop,
            loiter: None,
            arrived: false,
        }
    }

    /// The heading of the reference at run time `t`, as the unit tangent
    /// `(cos θ, sin θ)`, and its rate θ̇ (rad/s): the path's tangent at the virtual
    /// target (θ̇ = V·(t̂ × κn̂) while it moves), the orbit's, or the constant command's.
    /// `None` for goal guidance (no path to turn with).
    pub fn heading(&self, t: f64) -> Option<(P2, f64)> {
        if let Some(o) = &self.loiter {
            let w = o.sense * o.speed / o.radius;
            let th = o.theta0 + w * (t - o.t0);
            return Some(([-o.sense * th.sin(), o.sense * th.cos()], w));
        }
        match &self.guidance {
            Guidance::Path {
                path, speed, ramp, ..
            } => {
                let (s, v, _) = target(path.length(), *speed, *ramp, self.local_time(t));
                let pp = path.eval(s);
                let w = if v > 0.0 {
                    v * (pp.t[0] * pp.kn[1] - pp.t[1] * pp.kn[0])
                } else {
                    0.0
                };
                Some((pp.t, w))
            }
            Guidance::Constant { v, .. } => {
                let l = v[0].hypot(v[1]);
                Some((
                    if l > 0.0 {
                        [v[0] / l, v[1] / l]
                    } else {
                        [1.0, 0.0]
                    },
                    0.0,
                ))
            }
            Guidance::Goal { .. } => None,
        }
    }

    /// Whether the swarm loiters or hovers at the goal (and the run goes on).
    pub fn loiters(&self) -> bool {
        self.arrival != Arrival::Stop
    }

    /// Whether it is loitering or hovering now (it has arrived).
    pub fn loitering(&self) -> bool {
        self.arrived
    }

    /// The swarm has arrived at `t`: with `Arrival::Loiter`, the orbit starts on the
    /// circle straight ahead of the SGC's command ([`Orbit::start`]).
    pub fn arrive(&mut self, t: f64) -> Result<()> {
        self.settle();
        self.arrived = self.loiters();
        let (Arrival::Loiter { radius }, Some(goal)) = (self.arrival, self.goal) else {
            return Ok(());
        };
        let (speed, gain, cap) = match &self.guidance {
            Guidance::Path {
                speed,
                gain,
                max_correction,
                ..
            } => (*speed, *gain, *max_correction),
            Guidance::Goal { speed, gain, .. } => (*speed, *gain, *speed),
            Guidance::Constant { .. } => return Ok(()),
        };
        let o = Orbit::start(goal, radius, speed, gain, cap, t, self.sgc, self.cmd.v)?;
        self.loiter = Some(o);
        Ok(())
    }

    /// The guidance's own time at run time `t`.
    pub fn local_time(&self, t: f64) -> f64 {
        t - self.t0
    }

    /// Forms the command for an SGC at `x` moving with `v` at time `t`.
    pub fn command(&mut self, t: f64, x: P2, v: P2) -> Command {
        self.sgc = x;
        self.pending = None;
        self.cmd = self.command_at(t, x, v);
        self.cmd
    }

    /// [`Mission::command`] for a step where no UAV flies by it (every one is under
    /// outside command): the SGC is set now, the command only if [`Mission::cmd`] asks
    /// for it, from the same inputs and so with the same bits.
    pub fn defer(&mut self, t: f64, x: P2, v: P2) {
        self.sgc = x;
        self.pending = Some((t, x, v));
    }

    /// This step's command (formed now if it was deferred).
    pub fn cmd(&mut self) -> Command {
        self.settle();
        self.cmd
    }

    /// Forms a deferred command before anything it depends on changes.
    fn settle(&mut self) {
        if let Some((t, x, v)) = self.pending.take() {
            self.cmd = self.command_at(t, x, v);
        }
    }

    /// How ẋ_cmd is formed.
    pub fn guidance(&self) -> &Guidance {
        &self.guidance
    }

    /// The orbit flown since arriving (loiter only).
    pub fn loiter(&self) -> Option<&Orbit> {
        self.loiter.as_ref()
    }

    /// The command for an SGC believed at `x` moving with `v` at time `t` (a UAV's
    /// own estimate), leaving the mission's record as it is.
    pub fn command_at(&self, t: f64, x: P2, v: P2) -> Command {
        match &self.loiter {
            Some(o) => o.command(t, x, v),
            None => self.guidance.command(self.local_time(t), x, v),
        }
    }

    /// Distance from the SGC to the goal, if there is one.
    pub fn goal_distance(&self) -> Option<f64> {
        self.goal
            .map(|g| (g[0] - self.sgc[0]).hypot(g[1] - self.sgc[1]))
    }

    /// Whether the SGC is within the goal tolerance: `goal_distance() ≤ goal_tolerance`
    /// exactly, told without `hypot` when the squared distance is clearly beyond (by a
    /// margin of 1e−12 that covers the few ulps of `dx² + dy²`; near the circle, for a
    /// tiny tolerance, or with a NaN or an overflow, `hypot` decides).
    pub fn at_goal(&self) -> bool {
        self.reached_from(self.sgc)
    }

    /// [`Mission::at_goal`] for an SGC at `x`.
    pub fn reached_from(&self, x: P2) -> bool {
        let Some(g) = self.goal else {
            return false;
        };
        let (dx, dy) = (g[0] - x[0], g[1] - x[1]);
        let tol = self.goal_tolerance;
        let d2 = dx * dx + dy * dy;
        if tol > 1e-150 && d2.is_finite() && d2 > tol * tol * (1.0 + 1e-12) {
            return false;
        }
        dx.hypot(dy) <= tol
    }

    /// Relocation at `t`: a new goal, and for path guidance the path to it, flown from
    /// its start by a virtual target that starts now.
    pub fn relocate(
        &mut self,
        t: f64,
        goal: P2,
        waypoints: &[P2],
        turn_radius: f64,
        events: &mut Vec<Event>,
    ) -> Result<()> {
        self.settle();
        let lt = self.local_time(t);
        match &mut self.guidance {
            Guidance::Path {
                path, speed, ramp, ..
            } => {
                let new = RoundedPath::new(waypoints, turn_radius)?;
                if let Some(r) = ramp {
                    // The new path's target starts at the speed the old one had now.
                    r.v_start = target(path.length(), *speed, Some(*r), lt).1;
                }
                *path = new;
                self.t0 = t;
            }
            Guidance::Goal { goal: g, .. } => *g = goal,
            Guidance::Constant { .. } => {
                return Err(Error::invalid(
                    "goal",
                    "this run has no goal to move (a constant command); give mission.goal",
                ))
            }
        }
        self.goal = Some(goal);
        self.loiter = None;
        self.arrived = false;
        events.push(Event::new(
            t,
            EventKind::Relocate,
            None,
            vec![goal[0], goal[1]],
        ));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Guards the shortcut of [`Mission::at_goal`]: it says what `goal_distance() ≤
    /// goal_tolerance` says, for SGCs straddling the circle to 1e−15 relative, with tiny,
    /// huge, infinite and NaN cases.
    #[test]
    fn at_goal_is_the_distance_test() {
        let mut unit = crate::testing::uniform(0x5851_f42d_4c95_7f2d);
        let guidance = Guidance::Constant {
            v: [0.0; 2],
            origin: [0.0; 2],
        };
        let mut m = Mission::new(guidance, Some([3.0, -7.0]), 1.0);
        let (mut inside, mut outside) = (0, 0);
        for k in 0..200_000 {
            m.goal_tolerance = [1e-160, 1e-3, 300.0, 1e150, 1e300, f64::INFINITY][k % 6];
            let tol = if m.goal_tolerance.is_finite() {
                m.goal_tolerance
            } else {
                1e3
            };
            let rel = [1e-15, 1e-13, 1e-12, 1e-9, 0.5][k % 5];
            let (phi, r) = (unit() * 7.0, tol * (1.0 + (unit() - 0.5) * 2.0 * rel));
            m.sgc = [3.0 + r * phi.cos(), -7.0 + r * phi.sin()];
            let want = m.goal_distance().is_some_and(|d| d <= m.goal_tolerance);
            assert_eq!(
                m.at_goal(),
                want,
                "sgc {:?} tol {}",
                m.sgc,
                m.goal_tolerance
            );
            if want {
                inside += 1;
            } else {
                outside += 1;
            }
        }
        assert!(inside > 10_000 && outside > 10_000, "{inside} / {outside}");
        m.sgc = [f64::NAN, 0.0];
        assert!(!m.at_goal());
        m.goal = None;
        assert!(!m.at_goal());
    }
}
