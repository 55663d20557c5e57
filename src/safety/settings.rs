//! `[safety]`: whether each UAV's command goes through the control-barrier-function
//! filter, and what the filter keeps.

use crate::error::{Error, Result};

/// γ when `[safety]` does not give it, 1/s. Measured (docs/safety.md): on `crossing`,
/// γ = 1 or 2 delays the goal by 10 s or more and leaves steps with no safe command,
/// while γ = 5 meets every barrier and arrives as without the filter.
pub const DEFAULT_GAIN: f64 = 5.0;

/// The filter in force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Filter {
    /// The swarm law's command as it is (the paper's).
    #[default]
    None,
    /// The command closest to the swarm law's that keeps every barrier `h ≥ 0` within
    /// the vehicle's limits ([`super::solve`]).
    Cbf,
}

/// The filter's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safety {
    /// Which filter.
    pub filter: Filter,
    /// ft kept between two UAVs (`h = ‖xᵢ − xⱼ‖² − d²`).
    pub distance: f64,
    /// ft kept from an obstacle's edge (`h = signed distance − d`), moving ones included.
    pub obstacle_distance: f64,
    /// The class-K gain γ of the barrier condition `ḣ ≥ −γ·h`, 1/s
    /// ([`super::barrier`]).
    pub gain: f64,
    /// Whether a UAV under an outside command ([`crate::sim::Simulator`]'s `command`)
    /// is filtered too (true by default; false leaves its command as given, and its
    /// neighbours take the whole of each constraint they share with it).
    pub commanded: bool,
}

impl Safety {
    /// No filter: the paper's law as it is.
    pub fn none(distance: f64) -> Self {
        Safety {
            filter: Filter::None,
            distance,
            obstacle_distance: 0.0,
            gain: DEFAULT_GAIN,
            commanded: true,
        }
    }

    /// Whether the filter acts.
    pub fn on(&self) -> bool {
        self.filter == Filter::Cbf
    }

    /// Checks the values; errors name `key.field`.
    pub fn validate(&self, key: &str) -> Result<()> {
        for (name, v) in [
            ("distance", self.distance),
            ("obstacle_distance", self.obstacle_distance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    format!("{key}.{name}"),
                    format!("must be finite and ≥ 0 ft, got {v}"),
                ));
            }
        }
        if !(self.gain.is_finite() && self.gain > 0.0) {
            return Err(Error::invalid(
                format!("{key}.gain"),
                format!("must be finite and > 0 (1/s), got {}", self.gain),
            ));
        }
        Ok(())
    }
}
