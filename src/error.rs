//! The crate's error type. The physics modules return [`Error`]; the bindings map the
//! variants onto two named Python exceptions (`ScenarioError`, `SimulationError`).

use std::fmt;

/// Everything that can go wrong in the core.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// Bad input: a parameter, an array or a shape that cannot be used.
    /// `key` names the offending argument or field, `msg` says what is wrong.
    Invalid {
        /// Which argument or field.
        key: String,
        /// What is wrong with it (including the value seen).
        msg: String,
    },
    /// A failure during integration: a non-finite state or input.
    Simulation {
        /// Simulated time of the failure, s.
        t: f64,
        /// Index of the UAV involved (original numbering).
        agent: usize,
        /// The quantity that went bad.
        what: String,
    },
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(key: impl Into<String>, msg: impl Into<String>) -> Self {
        Error::Invalid {
            key: key.into(),
            msg: msg.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Invalid { key, msg } => write!(f, "{key}: {msg}"),
            Error::Simulation { t, agent, what } => {
                write!(f, "t = {t:.4} s: agent {agent}: {what}")
            }
        }
    }
}

impl std::error::Error for Error {}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that a scalar is finite, naming it in the error.
pub fn finite(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(key, format!("must be finite, got {v}")))
    }
}

/// Checks that a scalar is finite and strictly positive.
pub fn positive(key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::invalid(key, format!("must be > 0, got {v}")))
    }
}
