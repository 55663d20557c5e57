//! `[communication]`: how each UAV learns the SGC, and the links it learns it over.
//!
//! Messages live on the step grid. In every step whose index is a multiple of the send
//! period (`round(1/(rate·dt))` steps, every step by default), each UAV in the swarm
//! broadcasts its estimator state to every other within `range`. A message from `j` to
//! `i` is lost when either is inside a jamming zone at the send step, or with
//! probability `loss` (independent per message and receiver, seeded). A message sent in
//! step `k` is read in step `k + 1 + round(latency/dt)` and every step after it until
//! the next round from the same sender is due; a receiver then counts the sender as a
//! link only if that round's message reached it. Rounds are read in sender order.

use super::consensus::{ConsensusGains, Heard};
use super::noise::{uniform, Stream};
use super::sensing::{check_rate, steps_per_sample};
use crate::error::{Error, Result};
use std::collections::VecDeque;

/// Where each UAV's SGC comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SgcMode {
    /// Every UAV knows the SGC exactly (the paper).
    Exact,
    /// Each UAV estimates it from messages ([`super::Consensus`]).
    Consensus,
}

/// The `[communication]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Communication {
    /// Where the SGC comes from.
    pub sgc: SgcMode,
    /// ft: a link exists within it (∞: unlimited).
    pub range: f64,
    /// s.
    pub latency: f64,
    /// Probability that one message is lost.
    pub loss: f64,
    /// Hz: messages each UAV sends (`None`: every step).
    pub rate: Option<f64>,
    /// The estimator's gains.
    pub gains: ConsensusGains,
}

impl Default for Communication {
    fn default() -> Self {
        Self {
            sgc: SgcMode::Exact,
            range: f64::INFINITY,
            latency: 0.0,
            loss: 0.0,
            rate: None,
            gains: ConsensusGains::default(),
        }
    }
}

impl Communication {
    /// Whether UAVs estimate the SGC.
    pub fn consensus(&self) -> bool {
        self.sgc == SgcMode::Consensus
    }

    /// Steps between two rounds of messages.
    pub fn period(&self, dt: f64) -> u64 {
        self.rate.map_or(1, |r| steps_per_sample(r, dt))
    }

    /// Steps a message spends in flight beyond the next step.
    pub fn latency_steps(&self, dt: f64) -> u64 {
        (self.latency / dt).round() as u64
    }

    /// Checks the values; errors name `key.field`.
    pub fn validate(&self, key: &str, dt: f64) -> Result<()> {
        if self.range.is_nan() || self.range <= 0.0 {
            return Err(Error::invalid(
                format!("{key}.range"),
                format!("must be > 0, got {}", self.range),
            ));
        }
        if !(self.latency.is_finite() && (0.0..=3600.0).contains(&self.latency)) {
            return Err(Error::invalid(
                format!("{key}.latency"),
                format!("must be within [0, 3600] s, got {}", self.latency),
            ));
        }
        if !(0.0..=1.0).contains(&self.loss) {
            return Err(Error::invalid(
                format!("{key}.loss"),
                format!("must be a probability in [0, 1], got {}", self.loss),
            ));
        }
        if let Some(r) = self.rate {
            check_rate(&format!("{key}.rate"), r, dt)?;
        }
        if self.consensus() {
            self.gains.validate(key, dt)?;
        }
        Ok(())
    }
}

/// Messages sent, delivered, lost at random and lost to jamming, so far. A message
/// neither lost nor jammed is in flight until its round becomes readable (`latency`
/// later): then it is delivered, or it is dropped unread if a newer round or a
/// reconfiguration of the links overtook it first. What is in flight at the end is
/// `sent − delivered − lost − jammed − dropped`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MessageCounts {
    /// One per sender and receiver within range.
    pub sent: u64,
    /// Reached the receiver: its round became readable.
    pub delivered: u64,
    /// Lost at random.
    pub lost: u64,
    /// Lost because the sender or the receiver was inside a jamming zone.
    pub jammed: u64,
    /// Never readable: overtaken by a newer round, or forgotten when the links changed.
    pub dropped: u64,
}

impl MessageCounts {
    /// Sent and neither delivered, lost, jammed nor dropped: still in flight.
    pub fn in_flight(&self) -> u64 {
        self.sent - self.delivered - self.lost - self.jammed - self.dropped
    }
}

/// One round of messages: what each sender said and who heard it.
#[derive(Debug, Clone)]
struct Round<const W: usize> {
    step: u64,
    /// Whether it has been readable (its messages count as delivered from then).
    read: bool,
    said: Vec<Option<Heard<W>>>,
    /// Per receiver, the senders whose message reached it (CSR).
    start: Vec<usize>,
    from: Vec<u32>,
}

/// The messages in flight and the counts.
#[derive(Debug, Clone, Default)]
pub struct Links<const W: usize> {
    rounds: VecDeque<Round<W>>,
    /// Rounds no longer readable, kept to reuse their memory (no allocation per send).
    spare: Vec<Round<W>>,
    /// So far.
    pub counts: MessageCounts,
}

impl<const W: usize> Links<W> {
    /// Sends one round at `step`: `said[j]` for each UAV (None: not in the swarm),
    /// `in_range(i)` the UAVs within range of `i`, `jammed[i]` whether `i` is jammed.
    pub fn send<'a>(
        &mut self,
        step: u64,
        seed: u64,
        loss: f64,
        said: Vec<Option<Heard<W>>>,
        jammed: &[bool],
        in_range: impl Fn(usize) -> &'a [u32],
    ) {
        let n = said.len();
        let (mut start, mut from) = match self.spare.pop() {
            Some(r) => (r.start, r.from),
            None => (Vec::with_capacity(n + 1), Vec::new()),
        };
        start.clear();
        from.clear();
        start.push(0);
        for i in 0..n {
            if said[i].is_some() {
                for &j in in_range(i) {
                    let j = j as usize;
                    if said[j].is_none() {
                        continue;
                    }
                    self.counts.sent += 1;
                    if jammed[i] || jammed[j] {
                        self.counts.jammed += 1;
                    } else if loss > 0.0
                        && uniform(seed, Stream::Loss, step, j as u64, i as u64, 0) < loss
                    {
                        self.counts.lost += 1;
                    } else {
                        from.push(j as u32);
                    }
                }
            }
            start.push(from.len());
        }
        self.rounds.push_back(Round {
            step,
            read: false,
            said,
            start,
            from,
        });
    }

    /// The round readable at `step` with `latency` steps in flight (the newest sent at
    /// or before `step − 1 − latency`), dropping the older ones. Returns its send step.
    fn readable(&mut self, step: u64, latency: u64) -> Option<&Round<W>> {
        let last = step.checked_sub(1 + latency)?;
        while self.rounds.len() > 1 && self.rounds[1].step <= last {
            if let Some(r) = self.rounds.pop_front() {
                self.retire(r);
            }
        }
        let r = self.rounds.front_mut().filter(|r| r.step <= last)?;
        if !r.read {
            r.read = true;
            self.counts.delivered += r.from.len() as u64;
        }
        Some(r)
    }

    /// A round out of the queue: its messages count as dropped if it was never
    /// readable; its memory is kept for reuse.
    fn retire(&mut self, r: Round<W>) {
        if !r.read {
            self.counts.dropped += r.from.len() as u64;
        }
        self.spare.push(r);
    }

    /// What UAV `i` reads at `step`: each message that reached it, carried forward
    /// from its send step to the previous step (the time the estimator's correction
    /// refers to) at its drift (`z += age·ṙ_j`), into `out`.
    pub fn read(&mut self, i: usize, step: u64, latency: u64, dt: f64, out: &mut Vec<Heard<W>>) {
        out.clear();
        let Some(r) = self.readable(step, latency) else {
            return;
        };
        let age = (step - 1 - r.step) as f64 * dt;
        for &j in &r.from[r.start[i]..r.start[i + 1]] {
            if let Some(mut h) = r.said[j as usize] {
                for k in 0..W {
                    h.z[k] += age * h.drift[k];
                }
                out.push(h);
            }
        }
    }

    /// Forgets every message in flight (the links were reconfigured).
    pub fn clear(&mut self) {
        while let Some(r) = self.rounds.pop_front() {
            self.retire(r);
        }
        self.spare.clear();
    }

    /// A `said` vector of `n` empty entries for the next [`Links::send`], reusing a
    /// spare round's memory.
    pub fn said_buffer(&mut self, n: usize) -> Vec<Option<Heard<W>>> {
        let mut v = self
            .spare
            .last_mut()
            .map(|r| std::mem::take(&mut r.said))
            .unwrap_or_default();
        v.clear();
        v.resize(n, None);
        v
    }
}
