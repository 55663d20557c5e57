//! `[[zone]]`: areas that change what UAVs can hear or where they think they are.
//! They push nothing. A zone may appear, move and disappear as an obstacle does; its
//! shape is where the zone is at its reference time (t = 0 for one from the scenario
//! file, the moment it was added for one added in flight), and it moves at its
//! velocity from then on.

use crate::error::{Error, Result};
use crate::events::{Event, EventKind};
use crate::obstacles::check_velocity;
use crate::obstacles::{Shape, P2};

/// What a zone does to a UAV inside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ZoneEffect {
    /// No message is sent or received inside.
    Jamming,
    /// The UAV's own position fix has this 1-σ error per axis, ft.
    GpsDenied {
        /// ft.
        position_noise: f64,
    },
}

/// One zone as given.
#[derive(Debug, Clone)]
pub struct ZoneSpec {
    /// The area, where it is at `t_ref`.
    pub shape: Shape,
    /// What it does.
    pub effect: ZoneEffect,
    /// s: it acts from then (`None`: from its reference time).
    pub appear_at: Option<f64>,
    /// s: it stops acting then (`None`: never).
    pub disappear_at: Option<f64>,
    /// ft/s.
    pub velocity: P2,
}

impl ZoneSpec {
    /// Checks the values; errors name `key.field`.
    pub fn validate(&self, key: &str) -> Result<()> {
        check_velocity(&format!("{key}.velocity"), self.velocity)?;
        if let ZoneEffect::GpsDenied { position_noise } = self.effect {
            if !(position_noise.is_finite() && position_noise >= 0.0) {
                return Err(Error::invalid(
                    format!("{key}.position_noise"),
                    format!("must be finite and ≥ 0, got {position_noise}"),
                ));
            }
        }
        if let Some(a) = self.appear_at {
            if !(a.is_finite() && a >= 0.0) {
                return Err(Error::invalid(
                    format!("{key}.appear_at"),
                    format!("must be ≥ 0, got {a}"),
                ));
            }
        }
        if let Some(d) = self.disappear_at {
            if !(d.is_finite() && d >= self.appear_at.unwrap_or(0.0)) {
                return Err(Error::invalid(
                    format!("{key}.disappear_at"),
                    format!("must be ≥ appear_at (or 0), got {d}"),
                ));
            }
        }
        Ok(())
    }
}

/// A zone in the run.
#[derive(Debug, Clone)]
pub struct Zone {
    /// As given.
    pub spec: ZoneSpec,
    /// When the shape is where it was given.
    pub t_ref: f64,
    /// Removed for good (in flight).
    pub removed: bool,
    /// Acting now.
    pub present: bool,
}

impl Zone {
    /// Its displacement from the given shape at `t`.
    pub fn offset(&self, t: f64) -> P2 {
        let dt = t - self.t_ref;
        [self.spec.velocity[0] * dt, self.spec.velocity[1] * dt]
    }

    /// Whether `p` is inside it at `t` (whether or not it is present).
    pub fn covers(&self, p: P2, t: f64) -> bool {
        let o = self.offset(t);
        self.spec.shape.contains([p[0] - o[0], p[1] - o[1]])
    }

    fn due(&self, t: f64, eps: f64) -> bool {
        let from = self.spec.appear_at.unwrap_or(self.t_ref);
        !self.removed && t + eps >= from && self.spec.disappear_at.is_none_or(|d| t + eps < d)
    }
}

/// Every zone of the run.
#[derive(Debug, Clone, Default)]
pub struct Zones {
    /// In order of index (the file's, then those added in flight).
    pub list: Vec<Zone>,
}

/// Zone event codes (`data[1]`): added, removed, appeared, disappeared.
const ADDED: f64 = 0.0;
const REMOVED: f64 = 1.0;
const APPEARED: f64 = 2.0;
const GONE: f64 = 3.0;

impl Zones {
    /// The scenario's zones, none acting before the first step places them.
    pub fn new(specs: &[ZoneSpec]) -> Self {
        Self {
            list: specs
                .iter()
                .map(|s| Zone {
                    spec: s.clone(),
                    t_ref: 0.0,
                    removed: false,
                    present: false,
                })
                .collect(),
        }
    }

    /// Whether there are no zones.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// A zone added now (`t`), acting at once; returns its index.
    pub fn add(&mut self, spec: ZoneSpec, t: f64, events: &mut Vec<Event>) -> usize {
        let k = self.list.len();
        self.list.push(Zone {
            spec,
            t_ref: t,
            removed: false,
            present: true,
        });
        events.push(Event::new(t, EventKind::Zone, None, vec![k as f64, ADDED]));
        k
    }

    /// Zone `k` stops acting for good. Errors if there is no such zone, or it was
    /// removed already.
    pub fn remove(&mut self, k: usize, t: f64, key: &str, events: &mut Vec<Event>) -> Result<()> {
        let n = self.list.len();
        let z = self
            .list
            .get_mut(k)
            .ok_or_else(|| Error::invalid(key, format!("no zone {k} (there are {n})")))?;
        if z.removed {
            return Err(Error::invalid(key, format!("zone {k} was removed already")));
        }
        z.removed = true;
        z.present = false;
        events.push(Event::new(
            t,
            EventKind::Zone,
            None,
            vec![k as f64, REMOVED],
        ));
        Ok(())
    }

    /// Zones appear and disappear at their times (an event each, for the file's).
    pub fn update(&mut self, t: f64, eps: f64, events: &mut Vec<Event>) {
        for (k, z) in self.list.iter_mut().enumerate() {
            let now = z.due(t, eps);
            if now != z.present {
                z.present = now;
                // A file zone present from t = 0 is no news.
                let quiet = now && t == 0.0 && z.spec.appear_at.is_none_or(|a| a <= 0.0);
                if !quiet {
                    let code = if now { APPEARED } else { GONE };
                    events.push(Event::new(t, EventKind::Zone, None, vec![k as f64, code]));
                }
            }
        }
    }

    /// Whether `p` is inside a present jamming zone at `t`.
    pub fn jammed(&self, p: P2, t: f64) -> bool {
        self.list
            .iter()
            .any(|z| z.present && matches!(z.spec.effect, ZoneEffect::Jamming) && z.covers(p, t))
    }

    /// The GPS error (1-σ, ft) at `p` at `t`: the largest of the present GPS-denied
    /// zones that cover it, 0 outside them.
    pub fn gps_noise(&self, p: P2, t: f64) -> f64 {
        self.list
            .iter()
            .filter(|z| z.present && z.covers(p, t))
            .map(|z| match z.spec.effect {
                ZoneEffect::GpsDenied { position_noise } => position_noise,
                ZoneEffect::Jamming => 0.0,
            })
            .fold(0.0, f64::max)
    }

    /// Whether a zone that denies GPS acts now (the UAVs' own position fixes then
    /// carry noise against the obstacles: the simulator takes the sensed path).
    pub fn any_gps(&self) -> bool {
        self.list
            .iter()
            .any(|z| z.present && matches!(z.spec.effect, ZoneEffect::GpsDenied { .. }))
    }

    /// Whether any zone jams (links must then be checked against zones).
    pub fn any_jamming(&self) -> bool {
        self.list
            .iter()
            .any(|z| !z.removed && matches!(z.spec.effect, ZoneEffect::Jamming))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::Circle;

    fn jam(appear: Option<f64>, gone: Option<f64>, v: P2) -> ZoneSpec {
        ZoneSpec {
            shape: Shape::Circle(Circle::new([0.0, 0.0], 100.0).unwrap()),
            effect: ZoneEffect::Jamming,
            appear_at: appear,
            disappear_at: gone,
            velocity: v,
        }
    }

    #[test]
    fn a_zone_appears_moves_and_disappears_on_time() {
        let mut z = Zones::new(&[jam(Some(10.0), Some(20.0), [10.0, 0.0])]);
        let mut ev = Vec::new();
        z.update(5.0, 1e-9, &mut ev);
        assert!(!z.jammed([50.0, 0.0], 5.0));
        z.update(10.0, 1e-9, &mut ev);
        // At t = 10 s the circle has moved 100 ft along x.
        assert!(z.jammed([150.0, 0.0], 10.0));
        assert!(!z.jammed([-50.0, 0.0], 10.0));
        z.update(20.0, 1e-9, &mut ev);
        assert!(!z.jammed([200.0, 0.0], 20.0));
        let codes: Vec<f64> = ev.iter().map(|e| e.data[1]).collect();
        assert_eq!(codes, vec![APPEARED, GONE]);
    }
}
