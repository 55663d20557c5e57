//! Changing a 3-D run in flight: failures, obstacles added, removed or set moving, a new
//! goal (with its new guidance), the controller, and outside commands for a UAV. Each
//! acts from the current step on, as in 2-D (docs/runtime.md).

use super::config::Obstacle3;
use super::guidance::Guidance3;
use super::simulator::Simulator3;
use crate::control::Smc;
use crate::error::{Error, Result};
use crate::obstacles3d::P3;

impl Simulator3 {
    fn agent(&self, i: usize) -> Result<()> {
        match i < self.active.len() {
            true => Ok(()),
            false => Err(Error::invalid(
                "agent",
                format!("must be below {}, got {i}", self.active.len()),
            )),
        }
    }

    fn obstacle_index(&self, k: usize) -> Result<()> {
        match k < self.cfg.obstacles.len() {
            true => Ok(()),
            false => Err(Error::invalid(
                "obstacle",
                format!("must be below {}, got {k}", self.cfg.obstacles.len()),
            )),
        }
    }

    /// UAV `i` drops out of the swarm now; false if it already had.
    pub fn fail(&mut self, i: usize) -> Result<bool> {
        self.agent(i)?;
        let t = self.time();
        Ok(self.drop_out(i, t))
    }

    /// An obstacle enters now (a pop-up with `appear_at` in the future waits for it);
    /// returns its index. Its velocity moves it from where it is given, from now on. It
    /// counts as a pop-up in Table 1 (it was not known at the start).
    pub fn add_obstacle(&mut self, mut o: Obstacle3) -> usize {
        let t = self.time();
        o.appear_at = Some(o.appear_at.unwrap_or(t));
        let k = self.field.push(o.shape.clone(), o.khatib);
        self.field.set_velocity(k, o.velocity, t);
        let now = o.appear_at.is_none_or(|at| at <= t);
        self.field.set_active(k, now);
        self.appeared.push(now);
        self.cfg.obstacles.push(o);
        k
    }

    /// Obstacle `k` leaves the potential now (for good: a pop-up not yet there never comes).
    pub fn remove_obstacle(&mut self, k: usize) -> Result<()> {
        self.obstacle_index(k)?;
        // Removing it again would record nothing and say nothing (as in 2-D).
        if self.appeared[k] && !self.field.is_active(k) {
            return Err(Error::invalid(
                "remove_obstacle",
                format!("obstacle {k} has left already (removed)"),
            ));
        }
        self.field.set_active(k, false);
        self.appeared[k] = true;
        Ok(())
    }

    /// Obstacle `k` moves at `v` (ft/s) from now on, from where it is.
    pub fn set_obstacle_velocity(&mut self, k: usize, v: P3) -> Result<()> {
        self.obstacle_index(k)?;
        if !v.iter().all(|x| x.is_finite()) {
            return Err(Error::invalid(
                "velocity",
                format!("must be finite, got {v:?}"),
            ));
        }
        let t = self.time();
        self.field.set_velocity(k, v, t);
        self.cfg.obstacles[k].velocity = v;
        Ok(())
    }

    /// Obstacle `k` where it is now: its shape as given and its offset from there.
    pub fn obstacle_offset(&self, k: usize) -> Result<P3> {
        self.obstacle_index(k)?;
        Ok(self.field.offset(k))
    }

    /// A new goal with the guidance that flies to it (planned from where the swarm is);
    /// the path's clock starts now and the run ends at the new goal (or hovers there).
    pub fn set_goal(&mut self, goal: P3, guidance: Guidance3) -> Result<()> {
        if !goal.iter().all(|x| x.is_finite()) {
            return Err(Error::invalid(
                "goal",
                format!("must be finite, got {goal:?}"),
            ));
        }
        self.cfg.goal = Some(goal);
        self.cfg.guidance = guidance;
        self.t_path = self.time();
        self.arrived = false;
        self.trackers.all_within_goal_at = f64::NAN;
        Ok(())
    }

    /// A new formation (eq. 7's spacing for every pair, or a δ_ij matrix over all N),
    /// blended over `duration` seconds from the potential in force now: the planar
    /// [`crate::sim::Blend`], whose time term the feed-forward adds.
    pub fn set_formation(&mut self, spacing: &crate::sim::Spacing, duration: f64) -> Result<()> {
        let n = self.active.len();
        crate::sim::check_formation("set_formation", spacing, duration, n)?;
        let t = self.time();
        if let Some(b) = self.blend.as_mut() {
            let all: Vec<usize> = (0..n).collect();
            let mut now = self.cfg.potential.clone();
            b.apply(t, &all, &mut now);
            self.cfg.potential = now;
        }
        let b = crate::sim::Blend::new(&self.cfg.potential, spacing, n, t, duration)?;
        self.cfg.potential = b.target(self.cfg.potential.c1, self.cfg.potential.c3);
        self.blend = Some(b);
        self.blend_to(t);
        Ok(())
    }

    /// The sliding-mode law from now on.
    pub fn set_controller(&mut self, smc: Smc) -> Result<()> {
        if self.cfg.model == super::Model3::Kinematic {
            crate::sim::check_controller("set_controller", crate::sim::Model::Kinematic)?;
        }
        self.law.smc = smc;
        self.law.k_bound = None;
        Ok(())
    }

    /// UAV `i` is flown by an outside inertial acceleration command (ft/s², held until
    /// changed): the law tracks a reference velocity that starts at the UAV's velocity
    /// and moves by `accel·dt` each step. True if the command is new.
    pub fn command(&mut self, i: usize, accel: P3) -> Result<bool> {
        self.agent(i)?;
        if !accel.iter().all(|x| x.is_finite()) {
            return Err(Error::invalid(
                "accel",
                format!("must be finite, got {accel:?}"),
            ));
        }
        if !self.active[i] {
            return Err(Error::invalid(
                "agent",
                format!("UAV {i} has left the swarm"),
            ));
        }
        if self.cfg.model == super::Model3::Kinematic {
            return Err(Error::invalid(
                "agent",
                "a kinematic swarm (eq. 9) has no acceleration to command",
            ));
        }
        Ok(match self.commanded[i].as_mut() {
            Some(c) => {
                c.0 = accel;
                false
            }
            None => {
                self.commanded[i] = Some((accel, self.fleet.v[i]));
                true
            }
        })
    }

    /// UAV `i` returns to the swarm law; false if it was not under command.
    pub fn release(&mut self, i: usize) -> Result<bool> {
        self.agent(i)?;
        Ok(self.commanded[i].take().is_some())
    }

    /// Whether UAV `i` is under an outside command.
    pub fn is_commanded(&self, i: usize) -> bool {
        self.commanded.get(i).is_some_and(Option::is_some)
    }
}
