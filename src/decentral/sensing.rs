//! `[sensing]`: what each UAV measures of the other UAVs and of the obstacles. By
//! default (unlimited range, no noise, every step) every UAV knows every other exactly,
//! as the paper assumes, and the simulator takes its exact, centralised path.

use crate::error::{Error, Result};

/// What each UAV measures, and how often.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensing {
    /// ft: UAVs and obstacles farther than this neither push nor pull (∞: unlimited).
    pub range: f64,
    /// ft, 1-σ per axis, on each relative-position measurement (of a UAV or of the
    /// obstacles).
    pub position_noise: f64,
    /// ft/s, 1-σ per axis, on each relative-velocity measurement.
    pub velocity_noise: f64,
    /// Hz: measurements are taken at this rate and held in between (`None`: every step).
    pub rate: Option<f64>,
}

impl Default for Sensing {
    fn default() -> Self {
        Self::EXACT
    }
}

impl Sensing {
    /// Unlimited, exact, every step: the paper's assumption.
    pub const EXACT: Sensing = Sensing {
        range: f64::INFINITY,
        position_noise: 0.0,
        velocity_noise: 0.0,
        rate: None,
    };

    /// Whether this is [`Sensing::EXACT`] (the simulator then keeps today's exact path).
    pub fn is_exact(&self) -> bool {
        *self == Self::EXACT
    }

    /// Whether the range is finite.
    pub fn limited(&self) -> bool {
        self.range.is_finite()
    }

    /// Measurements are taken every this many steps of `dt` (1: every step).
    pub fn every(&self, dt: f64) -> u64 {
        self.rate.map_or(1, |r| steps_per_sample(r, dt))
    }

    /// Checks the values; errors name `key.field`.
    pub fn validate(&self, key: &str, dt: f64) -> Result<()> {
        if self.range.is_nan() || self.range <= 0.0 {
            return Err(Error::invalid(
                format!("{key}.range"),
                format!("must be > 0, got {}", self.range),
            ));
        }
        for (name, v) in [
            ("position_noise", self.position_noise),
            ("velocity_noise", self.velocity_noise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    format!("{key}.{name}"),
                    format!("must be finite and ≥ 0, got {v}"),
                ));
            }
        }
        if let Some(r) = self.rate {
            check_rate(&format!("{key}.rate"), r, dt)?;
        }
        Ok(())
    }
}

/// Steps of `dt` between two samples at `rate` Hz: `round(1/(rate·dt))`, at least 1.
pub(crate) fn steps_per_sample(rate: f64, dt: f64) -> u64 {
    (1.0 / (rate * dt)).round().max(1.0) as u64
}

/// A rate in Hz must be finite, > 0, and at most one sample per step.
pub(crate) fn check_rate(key: &str, rate: f64, dt: f64) -> Result<()> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::invalid(key, format!("must be > 0 Hz, got {rate}")));
    }
    if rate * dt > 1.0 + 1e-9 {
        return Err(Error::invalid(
            key,
            format!(
                "{rate} Hz is faster than the step (sim.dt = {dt} s allows at most {} Hz)",
                1.0 / dt
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_round_to_whole_steps_and_are_checked() {
        let s = Sensing {
            rate: Some(20.0),
            ..Sensing::EXACT
        };
        assert_eq!(s.every(0.01), 5);
        assert_eq!(Sensing::EXACT.every(0.01), 1);
        assert!(s.validate("sensing", 0.01).is_ok());
        let fast = Sensing {
            rate: Some(200.0),
            ..Sensing::EXACT
        };
        let e = fast.validate("sensing", 0.01).unwrap_err().to_string();
        assert!(e.contains("sensing.rate") && e.contains("100 Hz"), "{e}");
        let bad = Sensing {
            range: -1.0,
            ..Sensing::EXACT
        };
        assert!(bad.validate("sensing", 0.01).is_err());
    }
}
