//! The PyO3 bindings, `swarmsmc._core`. Conversion only: numpy in, plain Rust calls
//! with the GIL released, numpy out. Errors map onto two named exceptions.

use pyo3::prelude::*;

mod batch;
mod config;
mod convert;
mod decentral;
mod dict;
mod errors;
mod interrupt;
mod planning;
mod potential;
mod safety;
mod shapes;
mod shapes3;
mod sim;
mod sim3;

/// The native core of swarmsmc.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    interrupt::install();
    planning::register(m)?;
    potential::register(m)?;
    shapes::register(m)?;
    shapes3::register(m)?;
    sim::register(m)?;
    sim3::register(m)?;
    batch::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
