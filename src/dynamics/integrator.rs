//! Fixed-step integrators.

/// The fixed-step scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Classical 4th-order Runge–Kutta.
    Rk4,
    /// Forward Euler.
    Euler,
}

impl Integrator {
    /// Parses `"rk4"` or `"euler"`.
    pub fn parse(s: &str) -> crate::Result<Self> {
        match s {
            "rk4" => Ok(Integrator::Rk4),
            "euler" => Ok(Integrator::Euler),
            _ => Err(crate::Error::invalid(
                "integrator",
                format!("must be \"rk4\" or \"euler\", got {s:?}"),
            )),
        }
    }
}
