//! The world: the obstacles of eq. (33) as they are now. Known obstacles act from the
//! start; pop-ups appear (and become the oval of eqs. 34 to 36 when detected); any
//! obstacle may move, and may leave at `disappear_at` or through the API. A moving
//! obstacle's position is exact and piecewise linear in time: `o(t) = o_c + v·(t − t_c)`
//! since its last change of velocity at `t_c`.

use super::obstacle_spec::ObstacleSpec;
use super::popup::oval;
use crate::error::{Error, Result};
use crate::events::{Event, EventKind};
use crate::guidance::Guidance;
use crate::obstacles::{Shape, P2};
use crate::potential::ObstacleField;

/// One obstacle's life.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// As given (its shape at its position at t = 0, or when it was added).
    pub spec: ObstacleSpec,
    /// Counts as a pop-up threat in Table 1 (appears during the run).
    pub popup: bool,
    /// Has appeared (known obstacles: from the start).
    pub appeared: bool,
    /// Acts in the potential (a pop-up once detected).
    pub detected: bool,
    /// Left for good.
    pub gone: bool,
    /// How far the shape in `spec` has been moved from where it was given (a moving
    /// pop-up is re-based where it appears).
    moved: P2,
    /// Motion: offset `o_c` at time `t_c`, velocity `v`.
    base: P2,
    t_c: f64,
    v: P2,
}

impl Obstacle {
    fn new(spec: ObstacleSpec, popup: bool, t: f64) -> Self {
        let v = spec.velocity;
        Self {
            appeared: !popup,
            detected: !popup,
            popup,
            gone: false,
            moved: [0.0; 2],
            base: [0.0; 2],
            t_c: t,
            v,
            spec,
        }
    }

    /// Translation from the spec's position at time `t`, ft.
    pub fn offset(&self, t: f64) -> P2 {
        let dt = t - self.t_c;
        [self.base[0] + self.v[0] * dt, self.base[1] + self.v[1] * dt]
    }

    /// Translation from where it was given (its scenario or `add_obstacle` shape), ft.
    pub fn displacement(&self, t: f64) -> P2 {
        let o = self.offset(t);
        [self.moved[0] + o[0], self.moved[1] + o[1]]
    }

    /// Whether it ever moves.
    pub fn moves(&self) -> bool {
        self.v != [0.0; 2] || self.base != [0.0; 2]
    }

    /// Velocity now, ft/s.
    pub fn velocity(&self) -> P2 {
        self.v
    }

    /// Distance from `p` to the obstacle's own shape (not its oval) at time `t`.
    pub fn distance(&self, p: P2, t: f64) -> f64 {
        let o = self.offset(t);
        self.spec.shape.distance([p[0] - o[0], p[1] - o[1]])
    }

    /// [`Shape::signed_distance`] from `p` to the obstacle's own shape at time `t`:
    /// [`Obstacle::distance`] outside, minus the depth inside.
    pub fn signed_distance(&self, p: P2, t: f64) -> f64 {
        let o = self.offset(t);
        self.spec.shape.signed_distance([p[0] - o[0], p[1] - o[1]])
    }

    /// Whether it can be met now (appeared, not gone).
    pub fn present(&self) -> bool {
        self.appeared && !self.gone
    }
}

/// Every obstacle, and the field of those acting now.
#[derive(Debug, Clone)]
pub struct World {
    /// Every obstacle, in index order (added ones last).
    pub obstacles: Vec<Obstacle>,
    field: ObstacleField,
}

impl World {
    /// The obstacles of a scenario at t = 0 (pop-ups not yet in the potential).
    pub fn new(specs: &[ObstacleSpec]) -> Self {
        let field = ObstacleField::new(
            specs.iter().map(|o| o.shape.clone()).collect(),
            specs.iter().map(|o| o.khatib).collect(),
        );
        let mut w = Self {
            obstacles: specs
                .iter()
                .map(|s| Obstacle::new(s.clone(), s.appear_at.is_some(), 0.0))
                .collect(),
            field,
        };
        for k in 0..w.obstacles.len() {
            w.field.set_active(k, w.obstacles[k].detected);
            if w.obstacles[k].moves() {
                w.field.set_motion(k, [0.0; 2], w.obstacles[k].v);
            }
        }
        w
    }

    /// Number of obstacles, present or not.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// Whether some obstacle has yet to appear or to be detected: only then does
    /// [`World::update`] read the UAVs' positions and SGC.
    pub fn awaits_detection(&self) -> bool {
        self.obstacles.iter().any(|o| !o.gone && !o.detected)
    }

    /// The field as it acts now.
    pub fn field(&self) -> &ObstacleField {
        &self.field
    }

    /// Moves every moving obstacle to where it is at time `t`.
    pub fn place(&mut self, t: f64) {
        for (k, o) in self.obstacles.iter().enumerate() {
            if o.moves() {
                self.field.set_motion(k, o.offset(t), o.v);
            }
        }
    }

    /// An obstacle enters now; it counts as a pop-up. Returns its index.
    pub fn add(&mut self, spec: ObstacleSpec, t: f64, events: &mut Vec<Event>) -> usize {
        let k = self.field.push(spec.shape.clone(), spec.khatib);
        let c = spec.shape.center();
        let mut o = Obstacle::new(spec, true, t);
        o.appeared = true;
        o.detected = true;
        self.obstacles.push(o);
        if self.obstacles[k].moves() {
            self.field.set_motion(k, [0.0; 2], self.obstacles[k].v);
        }
        events.push(Event::new(
            t,
            EventKind::Obstacle,
            None,
            vec![k as f64, 0.0, c[0], c[1]],
        ));
        k
    }

    /// Obstacle `k` leaves for good (the API's `remove_obstacle`). Removing one that
    /// has left already (removed, or past its `disappear_at`) is an error naming `key`:
    /// it would record nothing and say nothing.
    pub fn remove(&mut self, k: usize, t: f64, key: &str, events: &mut Vec<Event>) -> Result<()> {
        if self.obstacles[k].gone {
            return Err(Error::invalid(
                key,
                format!("obstacle {k} has left already (removed, or past its disappear_at)"),
            ));
        }
        self.leave(k, t, events);
        Ok(())
    }

    fn leave(&mut self, k: usize, t: f64, events: &mut Vec<Event>) {
        let o = &mut self.obstacles[k];
        o.gone = true;
        self.field.set_active(k, false);
        events.push(Event::new(
            t,
            EventKind::Obstacle,
            None,
            vec![k as f64, 1.0],
        ));
    }

    /// Obstacle `k` moves with `v` from time `t` on. An obstacle that has left cannot
    /// be set moving (an error naming `key`): the change would act on nothing.
    pub fn set_velocity(
        &mut self,
        k: usize,
        v: P2,
        t: f64,
        key: &str,
        events: &mut Vec<Event>,
    ) -> Result<()> {
        let o = &mut self.obstacles[k];
        if o.gone {
            return Err(Error::invalid(
                key,
                format!(
                    "obstacle {k} has left (removed, or past its disappear_at); its velocity \
                     cannot be set"
                ),
            ));
        }
        o.base = o.offset(t);
        o.t_c = t;
        o.v = v;
        self.field.set_motion(k, o.base, v);
        events.push(Event::new(
            t,
            EventKind::Obstacle,
            None,
            vec![k as f64, 2.0, v[0], v[1]],
        ));
        Ok(())
    }

    /// Appearances, detections (eqs. 34 to 36) and departures due at `t`, for the
    /// active UAVs at `pts` whose SGC is `sgc`. Runs every step: no allocation until
    /// something happens.
    pub fn update(
        &mut self,
        t: f64,
        eps: f64,
        pts: &[P2],
        sgc: P2,
        guidance: &Guidance,
        events: &mut Vec<Event>,
    ) -> Result<()> {
        for k in 0..self.obstacles.len() {
            let o = &self.obstacles[k];
            if o.gone {
                continue;
            }
            if o.spec.disappear_at.is_some_and(|d| d <= t + eps) {
                self.leave(k, t, events);
                continue;
            }
            if o.detected {
                continue;
            }
            if !o.appeared && o.spec.appear_at.unwrap_or(0.0) <= t + eps {
                self.appear(k, t)?;
            }
            let o = &self.obstacles[k];
            if !o.appeared {
                continue;
            }
            if let Some(r) = o.spec.detect_range {
                let near = pts
                    .iter()
                    .map(|&p| o.distance(p, t))
                    .fold(f64::INFINITY, f64::min);
                if near > r {
                    continue;
                }
            }
            self.detect(k, t, pts, sgc, guidance, events)?;
        }
        Ok(())
    }

    /// Pop-up `k` appears at `t`. A moving one is placed where it is now and its motion
    /// restarts from there, exactly as an obstacle added now with its velocity would be.
    fn appear(&mut self, k: usize, t: f64) -> Result<()> {
        let o = &mut self.obstacles[k];
        o.appeared = true;
        if o.moves() {
            let off = o.offset(t);
            o.spec.shape = o.spec.shape.translated(off)?;
            if let Some(d) = &o.spec.danger {
                o.spec.danger = Some(d.translated(off)?);
            }
            o.moved = [o.moved[0] + off[0], o.moved[1] + off[1]];
            o.base = [0.0; 2];
            o.t_c = t;
            self.field.replace(k, o.spec.shape.clone());
            self.field.set_motion(k, [0.0; 2], o.v);
        }
        Ok(())
    }

    /// Pop-up `k` enters the potential: as its oval (built where it is now, then
    /// carried with it) or as it is.
    fn detect(
        &mut self,
        k: usize,
        t: f64,
        pts: &[P2],
        sgc: P2,
        guidance: &Guidance,
        events: &mut Vec<Event>,
    ) -> Result<()> {
        let o = &mut self.obstacles[k];
        o.detected = true;
        let off = o.offset(t);
        let spec = &o.spec;
        let (shape, data) = if spec.reshape {
            let c = spec.shape.center();
            let c = [c[0] + off[0], c[1] + off[1]];
            // Eq. (34)'s ort axis is the swarm's direction of approach. The oval is
            // built, and carried, in the threat's own frame; there a moving threat is
            // approached along the swarm's velocity relative to it, V·t̂ − v_obs (for a
            // fixed threat: the path tangent, as in the paper). So a threat crossing
            // the route is stretched along the line the swarm closes on it by, not
            // along the route it then sweeps sideways across.
            let tan = approach_axis(guidance.tangent_near(c, sgc), guidance.cruise_speed(), o.v);
            // The oval in the obstacle's own frame: eq. (36) with the UAVs relative to it.
            let rel: Vec<P2> = pts.iter().map(|p| [p[0] - off[0], p[1] - off[1]]).collect();
            let e = oval(&spec.shape, tan, &rel, spec.khatib.rho0)?;
            let data = vec![
                k as f64,
                e.center[0] + off[0],
                e.center[1] + off[1],
                e.semi_axes[0],
                e.semi_axes[1],
                e.angle,
                1.0,
            ];
            (Shape::Ellipse(e), data)
        } else {
            let c = spec.shape.center();
            let r = spec.shape.r_max();
            let data = vec![k as f64, c[0] + off[0], c[1] + off[1], r, r, 0.0, 0.0];
            (spec.shape.clone(), data)
        };
        self.field.replace(k, shape);
        self.field.set_active(k, true);
        events.push(Event::new(t, EventKind::Popup, None, data));
        Ok(())
    }
}

/// The unit direction in which the swarm, flying at `speed` along `tangent`, closes on a
/// threat moving at `v`: `speed·tangent − v`, normalised (`tangent` itself for a fixed
/// threat, or when the two velocities cancel).
pub fn approach_axis(tangent: P2, speed: f64, v: P2) -> P2 {
    if v == [0.0; 2] {
        return tangent;
    }
    let rel = [speed * tangent[0] - v[0], speed * tangent[1] - v[1]];
    let l = rel[0].hypot(rel[1]);
    if l > 0.0 && l.is_finite() {
        [rel[0] / l, rel[1] / l]
    } else {
        tangent
    }
}

#[cfg(test)]
mod tests {
    use super::approach_axis;

    #[test]
    fn a_fixed_threat_is_approached_along_the_path() {
        assert_eq!(approach_axis([0.6, 0.8], 200.0, [0.0, 0.0]), [0.6, 0.8]);
    }

    #[test]
    fn a_crossing_threat_is_approached_along_the_relative_velocity() {
        // Swarm east at 200 ft/s, threat north at 150 ft/s: relative (200, -150) / 250.
        let a = approach_axis([1.0, 0.0], 200.0, [0.0, 150.0]);
        assert!((a[0] - 0.8).abs() < 1e-15 && (a[1] + 0.6).abs() < 1e-15);
        // A threat flying with the swarm at its speed: no relative motion, the path axis.
        assert_eq!(approach_axis([1.0, 0.0], 200.0, [200.0, 0.0]), [1.0, 0.0]);
    }
}
