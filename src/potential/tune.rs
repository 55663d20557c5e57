//! Two threads where they pay (issue 28): whether a kernel call runs on the caller
//! alone or on the pool is decided by timing both, not by a fixed swarm size.
//!
//! A workspace's first [`ROUNDS`] pairs of calls at a given N alternate between one
//! thread and `t`, each timed; then it keeps the faster (the pool only if its median
//! beats one thread's by [`MARGIN`]) for [`RECHECK`] calls, and measures again, so that
//! the choice follows the host's load. The choice only moves work between threads: the
//! block layout is a function of N alone, so the results are the same bits either way.

use std::sync::OnceLock;
use std::time::Instant;

/// Timed calls per side.
pub const ROUNDS: usize = 5;
/// Calls between two measurements.
pub const RECHECK: u32 = 1024;
/// The pool is chosen only if its median time is below this fraction of one thread's.
pub const MARGIN: f64 = 0.9;

/// Whether workspaces time their choice (`SWARMSMC_TUNE=0` turns it off: every call
/// then runs on the thread count it is given, for benchmarks).
pub fn tuning_enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| std::env::var("SWARMSMC_TUNE").map_or(true, |v| v != "0"))
}

/// The choice for one kind of kernel call.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Choice {
    n: usize,
    t: usize,
    calls: u32,
    /// Nanoseconds per call: one thread, and `t`.
    one: [u32; ROUNDS],
    many: [u32; ROUNDS],
    pick: usize,
}

/// A call in progress: how many threads it runs on, and its timer if it is measured.
#[derive(Debug)]
pub(crate) struct Probe {
    /// Threads for this call.
    pub threads: usize,
    timed: Option<(u32, Instant)>,
}

impl Probe {
    /// A call on `threads` threads, not timed.
    pub(crate) fn fixed(threads: usize) -> Self {
        Probe {
            threads: threads.max(1),
            timed: None,
        }
    }
}

fn median(v: &[u32; ROUNDS]) -> u32 {
    let mut s = *v;
    s.sort_unstable();
    s[ROUNDS / 2]
}

impl Choice {
    /// Starts a call of `n` agents that may use up to `t` threads.
    pub(crate) fn start(&mut self, n: usize, t: usize) -> Probe {
        if t <= 1 {
            return Probe {
                threads: 1,
                timed: None,
            };
        }
        if self.n != n || self.t != t || self.calls >= 2 * ROUNDS as u32 + RECHECK {
            *self = Choice {
                n,
                t,
                pick: self.pick.clamp(1, t),
                ..Choice::default()
            };
        }
        let c = self.calls;
        self.calls += 1;
        if c < 2 * ROUNDS as u32 {
            let threads = if c % 2 == 1 { t } else { 1 };
            return Probe {
                threads,
                timed: Some((c, Instant::now())),
            };
        }
        if c == 2 * ROUNDS as u32 {
            let many = f64::from(median(&self.many));
            self.pick = if many < MARGIN * f64::from(median(&self.one)) {
                t
            } else {
                1
            };
        }
        Probe {
            threads: self.pick,
            timed: None,
        }
    }

    /// Ends the call started by `probe`.
    pub(crate) fn finish(&mut self, probe: Probe) {
        if let Some((c, t0)) = probe.timed {
            let ns = u32::try_from(t0.elapsed().as_nanos()).unwrap_or(u32::MAX);
            let k = (c / 2) as usize;
            if c % 2 == 1 {
                self.many[k] = ns;
            } else {
                self.one[k] = ns;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_alternates_then_keeps_one_choice_then_measures_again() {
        let mut c = Choice::default();
        let mut seen = Vec::new();
        for _ in 0..(2 * ROUNDS as u32 + RECHECK + 4) {
            let p = c.start(200, 2);
            seen.push(p.threads);
            c.finish(p);
        }
        let m = 2 * ROUNDS;
        assert!(seen[..m]
            .iter()
            .enumerate()
            .all(|(k, &t)| t == if k % 2 == 1 { 2 } else { 1 }));
        let pick = seen[m];
        assert!(pick == 1 || pick == 2);
        assert!(seen[m..m + RECHECK as usize].iter().all(|&t| t == pick));
        // Then a new measurement, alternating again.
        assert_eq!(&seen[m + RECHECK as usize..], &[1, 2, 1, 2]);
    }

    #[test]
    fn one_thread_is_never_timed_and_a_new_n_starts_over() {
        let mut c = Choice::default();
        let p = c.start(100, 1);
        assert!(p.threads == 1 && p.timed.is_none());
        for _ in 0..3 {
            let p = c.start(100, 2);
            c.finish(p);
        }
        let p = c.start(101, 2);
        assert!(
            p.threads == 1 && p.timed.is_some(),
            "a new N measures from the start"
        );
    }

    #[test]
    fn the_faster_side_wins_by_the_margin() {
        let mut c = Choice {
            n: 1,
            t: 2,
            calls: 2 * ROUNDS as u32,
            one: [100; ROUNDS],
            many: [50, 50, 50, 1000, 1000],
            pick: 1,
        };
        assert_eq!(c.start(1, 2).threads, 2);
        c.calls = 2 * ROUNDS as u32;
        c.many = [95; ROUNDS];
        assert_eq!(
            c.start(1, 2).threads,
            1,
            "5% faster does not pay for a second core"
        );
    }
}
