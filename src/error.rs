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
    /// An allocation whose size the input decides could not be made.
    OutOfMemory {
        /// What was being allocated (an argument or a buffer).
        what: String,
        /// How many bytes were asked for.
        bytes: u128,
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
            Error::OutOfMemory { what, bytes } => {
                write!(f, "{what}: cannot allocate {:.3e} bytes", *bytes as f64)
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

/// An empty vector with room for `n` elements, or [`Error::OutOfMemory`] naming `what`.
pub fn try_with_capacity<T>(what: &str, n: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| oom::<T>(what, n))?;
    Ok(v)
}

/// `vec![fill; n]`, or [`Error::OutOfMemory`] naming `what`.
pub fn try_filled<T: Clone>(what: &str, n: usize, fill: T) -> Result<Vec<T>> {
    let mut v = try_with_capacity(what, n)?;
    v.resize(n, fill);
    Ok(v)
}

/// Grows `v` to length `n` (filled with `fill`) without aborting on exhaustion.
pub fn try_resize<T: Clone>(what: &str, v: &mut Vec<T>, n: usize, fill: T) -> Result<()> {
    if n > v.len() {
        v.try_reserve_exact(n - v.len())
            .map_err(|_| oom::<T>(what, n))?;
    }
    v.resize(n, fill);
    Ok(())
}

fn oom<T>(what: &str, n: usize) -> Error {
    Error::OutOfMemory {
        what: what.into(),
        bytes: n as u128 * std::mem::size_of::<T>() as u128,
    }
}
