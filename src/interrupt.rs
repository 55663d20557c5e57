//! Cooperative interruption of long computations (Ctrl-C), by wall time.
//!
//! The physics knows nothing of Python. A front end (the PyO3 bindings) installs a
//! [`set_hook`] function that says whether the user asked to stop (the bindings
//! re-attach the interpreter and run its signal handlers there). A caller that wants
//! its work to be interruptible [`arm`]s the current thread for the duration of the
//! call; the long kernels call [`poll`] between row blocks, cells or points, and return
//! early (with a partial, meaningless result) once it says `true`.
//!
//! - [`poll`] is cheap: one atomic load and a thread-local read on every call; on the
//!   armed thread, a clock read, and the hook at most once every [`PERIOD`].
//! - Worker threads of an armed call see the same request: the pool and the scoped
//!   threads carry the caller's [`token`] and [`adopt`] it.
//! - An unarmed thread never calls the hook and [`poll`] is always `false` there, so
//!   code that does not arm (pure Rust users, tests) behaves exactly as before.
//!
//! The protocol for a binding (or a simulator step):
//!
//! ```text
//! let guard = interrupt::arm();          // on the calling thread, before the work
//! let out = heavy_kernel(...);           // kernels poll() inside
//! if interrupt::requested() {            // the result is partial: discard it
//!     return Err(<the front end's interrupt error>);
//! }
//! drop(guard);
//! ```
//!
//! A time-stepping loop polls once per step (`if interrupt::poll() { break }`) and
//! checks [`requested`] after each kernel call; a step whose kernel was interrupted
//! must be discarded, the state not advanced.

use std::cell::Cell;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The hook is asked at most this often (wall time) on the armed thread.
pub const PERIOD: Duration = Duration::from_millis(20);

/// Pair loops poll about once per this many pairs (tens of µs of work).
pub const POLL_PAIRS: usize = 1 << 16;

/// How many rows of `n` pairs to run between two polls.
pub fn rows_per_poll(n: usize) -> usize {
    (POLL_PAIRS / n.max(1)).max(1)
}

/// The installed hook, as a `fn() -> bool` cast to usize (0: none).
static HOOK: AtomicUsize = AtomicUsize::new(0);
/// The token of the armed call that was interrupted (0: none).
static INTERRUPTED: AtomicU64 = AtomicU64::new(0);
/// Source of tokens.
static NEXT: AtomicU64 = AtomicU64::new(1);

thread_local! {
    /// The token this thread works for (0: not armed).
    static TOKEN: Cell<u64> = const { Cell::new(0) };
    /// Whether this thread armed the token itself (only it may call the hook).
    static OWNER: Cell<bool> = const { Cell::new(false) };
    /// When the hook was last asked on this thread.
    static LAST: Cell<Option<Instant>> = const { Cell::new(None) };
}

/// Installs the function that says whether the user asked to stop (`None` removes it).
/// It runs on the armed thread only, at most every [`PERIOD`]. The bindings install one
/// that re-attaches the interpreter and runs its signal handlers.
pub fn set_hook(hook: Option<fn() -> bool>) {
    HOOK.store(hook.map_or(0, |f| f as usize), Ordering::Release);
}

fn hook() -> Option<fn() -> bool> {
    let h = HOOK.load(Ordering::Acquire);
    if h == 0 {
        None
    } else {
        // SAFETY: HOOK only ever holds 0 or a `fn() -> bool` stored by `set_hook`.
        Some(unsafe { std::mem::transmute::<usize, fn() -> bool>(h) })
    }
}

/// Makes the current thread's work interruptible until the guard is dropped. Nested
/// arms on one thread share the outer token.
#[must_use = "the thread is armed only while the guard lives"]
pub fn arm() -> Guard {
    let outer = TOKEN.with(Cell::get);
    if outer != 0 {
        return Guard { token: 0 };
    }
    let token = NEXT.fetch_add(1, Ordering::Relaxed);
    TOKEN.with(|t| t.set(token));
    OWNER.with(|o| o.set(true));
    // The first poll asks the hook at once only after a full period.
    LAST.with(|l| l.set(Some(Instant::now())));
    Guard { token }
}

/// Disarms the thread when dropped (see [`arm`]).
#[derive(Debug)]
pub struct Guard {
    /// 0 for a nested guard, which leaves the outer one in charge.
    token: u64,
}

impl Drop for Guard {
    fn drop(&mut self) {
        if self.token == 0 {
            return;
        }
        let _ = INTERRUPTED.compare_exchange(self.token, 0, Ordering::AcqRel, Ordering::Relaxed);
        TOKEN.with(|t| t.set(0));
        OWNER.with(|o| o.set(false));
    }
}

/// The token of the current thread's armed call (0 if none), to hand to worker threads.
pub fn token() -> u64 {
    TOKEN.with(Cell::get)
}

/// Makes a worker thread see the interrupts of the armed call `token` (from [`token`]).
/// A worker never calls the hook itself. `adopt(0)` detaches it again.
pub fn adopt(token: u64) {
    TOKEN.with(|t| t.set(token));
    OWNER.with(|o| o.set(false));
}

/// Whether the current thread's armed call was interrupted. Cheap; never asks the hook.
pub fn requested() -> bool {
    let t = TOKEN.with(Cell::get);
    t != 0 && INTERRUPTED.load(Ordering::Acquire) == t
}

/// Whether to stop now. On the armed thread, asks the hook when [`PERIOD`] has passed
/// since it was last asked. `false` on unarmed threads.
#[inline]
pub fn poll() -> bool {
    let t = TOKEN.with(Cell::get);
    if t == 0 {
        return false;
    }
    if INTERRUPTED.load(Ordering::Acquire) == t {
        return true;
    }
    if !OWNER.with(Cell::get) {
        return false;
    }
    ask(t)
}

#[cold]
fn ask(t: u64) -> bool {
    let now = Instant::now();
    let due = LAST.with(|l| {
        l.get()
            .is_none_or(|last| now.duration_since(last) >= PERIOD)
    });
    if !due {
        return false;
    }
    LAST.with(|l| l.set(Some(now)));
    if hook().is_some_and(|h| h()) {
        INTERRUPTED.store(t, Ordering::Release);
        return true;
    }
    false
}

/// Marks the current thread's armed call as interrupted (for a front end that learns
/// of the request some other way, and for tests).
pub fn request() {
    let t = TOKEN.with(Cell::get);
    if t != 0 {
        INTERRUPTED.store(t, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unarmed_threads_never_stop_and_armed_ones_see_a_request() {
        assert!(!poll());
        assert!(!requested());
        let g = arm();
        assert!(!requested());
        request();
        assert!(poll() && requested());
        // A worker adopting the token sees it; one that does not, does not.
        let tok = token();
        let seen = std::thread::spawn(move || {
            let before = poll();
            adopt(tok);
            (before, poll())
        })
        .join()
        .unwrap();
        assert_eq!(seen, (false, true));
        drop(g);
        assert!(!poll() && !requested());
        // A fresh arm starts clean.
        let _g = arm();
        assert!(!requested());
    }
}
