//! Ctrl-C inside long kernels: the hook that [`crate::interrupt`] asks, and the way a
//! binding runs interruptible work and turns an interrupt into the Python exception.

use crate::interrupt;
use pyo3::prelude::*;
use std::sync::Mutex;

/// The exception the signal handler raised, kept until the binding returns.
static PENDING: Mutex<Option<PyErr>> = Mutex::new(None);

/// Re-attaches the interpreter and runs its signal handlers; an exception they raise
/// (KeyboardInterrupt for SIGINT) is kept for [`error`].
fn hook() -> bool {
    Python::attach(|py| match py.check_signals() {
        Ok(()) => false,
        Err(e) => {
            if let Ok(mut p) = PENDING.lock() {
                *p = Some(e);
            }
            true
        }
    })
}

/// Installs the hook (once, at import).
pub(crate) fn install() {
    interrupt::set_hook(Some(hook));
}

/// The exception to raise for an interrupted call: the one the signal handler raised,
/// or a plain KeyboardInterrupt.
pub(crate) fn error() -> PyErr {
    PENDING
        .lock()
        .ok()
        .and_then(|mut p| p.take())
        .unwrap_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted"))
}

/// Runs `work` with the GIL released and the thread armed; raises what the signal
/// handler raised if the work was interrupted (its partial result is dropped).
pub(crate) fn detached<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    let guard = interrupt::arm();
    let out = py.detach(work);
    let stopped = interrupt::requested();
    drop(guard);
    if stopped {
        Err(error())
    } else {
        Ok(out)
    }
}

/// Like [`detached`], keeping the GIL (for work too small to pay for releasing it).
pub(crate) fn attached<T>(work: impl FnOnce() -> T) -> PyResult<T> {
    let guard = interrupt::arm();
    let out = work();
    let stopped = interrupt::requested();
    drop(guard);
    if stopped {
        Err(error())
    } else {
        Ok(out)
    }
}
