//! Two threads where they pay (issue 28): whether a kernel call runs on the caller
//! alone or on the pool is decided by timing both, not by a fixed swarm size.
//!
//! A workspace's first [`MEASURE`] calls at a given N alternate, two calls at a time,
//! between one thread and `t`, and the second call of each two is timed (the first
//! wakes a parked worker and warms the caches, as in a run that keeps one choice);
//! then the workspace keeps the faster (the pool only if its median beats one
//! thread's by [`MARGIN`]) for [`RECHECK`] calls, and measures again, so that the
//! choice follows the host's load. The choice only moves work between threads: the
//! block layout is a function of N alone, so the results are the same bits either way.

use std::sync::OnceLock;
use std::time::Instant;

/// Timed calls per side.
pub const ROUNDS: usize = 5;
/// Calls in one measurement: for each side, [`ROUNDS`] pairs of a warm-up and a timed
/// call.
pub const MEASURE: u32 = 4 * ROUNDS as u32;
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
    /// The sample it fills (`true`: the pool's side) and when it started.
    timed: Option<(usize, bool, Instant)>,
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
        if self.n != n || self.t != t || self.calls >= MEASURE + RECHECK {
            *self = Choice {
                n,
                t,
                pick: self.pick.clamp(1, t),
                ..Choice::default()
            };
        }
        let c = self.calls;
        self.calls += 1;
        if c < MEASURE {
            let many = (c / 2) % 2 == 1;
            let k = (c / 4) as usize;
            return Probe {
                threads: if many { t } else { 1 },
                timed: (c % 2 == 1).then(|| (k, many, Instant::now())),
            };
        }
        if c == MEASURE {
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
        if let Some((k, many, t0)) = probe.timed {
            let ns = u32::try_from(t0.elapsed().as_nanos()).unwrap_or(u32::MAX);
            if many {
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
        let mut timed = Vec::new();
        for _ in 0..(MEASURE + RECHECK + 6) {
            let p = c.start(200, 2);
            seen.push(p.threads);
            timed.push(p.timed.is_some());
            c.finish(p);
        }
        let m = MEASURE as usize;
        let want = |k: usize| if (k / 2) % 2 == 1 { 2 } else { 1 };
        assert!(seen[..m].iter().enumerate().all(|(k, &t)| t == want(k)));
        // Only the second call of each two is timed.
        assert!(timed[..m]
            .iter()
            .enumerate()
            .all(|(k, &t)| t == (k % 2 == 1)));
        let pick = seen[m];
        assert!(pick == 1 || pick == 2);
        assert!(seen[m..m + RECHECK as usize].iter().all(|&t| t == pick));
        assert!(!timed[m..m + RECHECK as usize].iter().any(|&t| t));
        // Then a new measurement, alternating again.
        assert_eq!(&seen[m + RECHECK as usize..], &[1, 1, 2, 2, 1, 1]);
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
        // A new N measures from the start: one thread, a warm-up, then a timed call.
        let p = c.start(101, 2);
        assert!(p.threads == 1 && p.timed.is_none());
        c.finish(p);
        let p = c.start(101, 2);
        assert!(p.threads == 1 && p.timed.is_some());
    }

    #[test]
    fn the_faster_side_wins_by_the_margin() {
        let mut c = Choice {
            n: 1,
            t: 2,
            calls: MEASURE,
            one: [100; ROUNDS],
            many: [50, 50, 50, 1000, 1000],
            pick: 1,
        };
        assert_eq!(c.start(1, 2).threads, 2);
        c.calls = MEASURE;
        c.many = [95; ROUNDS];
        assert_eq!(
            c.start(1, 2).threads,
            1,
            "5% faster does not pay for a second core"
        );
    }
}
