//! One obstacle of the scenario as given (its shape, its Khatib constants of eq. 33,
//! when it appears and leaves, how it moves): plain data that the configuration, the
//! changes in flight and the world all read.

use crate::obstacles::{Shape, P2};
use crate::potential::Khatib;

/// One obstacle of the scenario.
#[derive(Debug, Clone)]
pub struct ObstacleSpec {
    /// The shape as given (the critical area, for a radar).
    pub shape: Shape,
    /// η and ρ0 of eq. (33).
    pub khatib: Khatib,
    /// A pop-up: appears at this time (s); `None` for a known obstacle.
    pub appear_at: Option<f64>,
    /// A pop-up enters the potential once the nearest active UAV is this close (ft);
    /// `None`: as soon as it appears.
    pub detect_range: Option<f64>,
    /// A pop-up is replaced by the oval of eqs. (34) to (36) when detected.
    pub reshape: bool,
    /// The obstacle moves at this velocity from t = 0 (ft/s); `[0, 0]` for a fixed one.
    pub velocity: P2,
    /// The obstacle leaves the potential at this time (s); `None`: it stays.
    pub disappear_at: Option<f64>,
    /// A radar's danger area (a larger circle around it), for the `danger_time` tracker.
    pub danger: Option<Shape>,
}

impl ObstacleSpec {
    /// A fixed obstacle, known from the start, with no danger area.
    pub fn fixed(shape: Shape, khatib: Khatib) -> Self {
        Self {
            shape,
            khatib,
            appear_at: None,
            detect_range: None,
            reshape: false,
            velocity: [0.0; 2],
            disappear_at: None,
            danger: None,
        }
    }
}
