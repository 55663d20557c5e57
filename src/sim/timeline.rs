//! The timeline of scheduled changes: `[[failure]]` and `[[event]]` of the scenario file,
//! in time order (ties in file order). A change is due at the first step whose time is
//! at or after its `at`.

use super::change::{Change, Scheduled};
use super::config::Failure;

/// Scheduled changes, and how many have been applied.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    queue: Vec<Scheduled>,
    next: usize,
}

impl Timeline {
    /// The failures and changes of a scenario, in time order.
    pub fn new(failures: &[Failure], changes: &[Scheduled]) -> Self {
        let mut queue: Vec<Scheduled> = failures
            .iter()
            .map(|f| Scheduled {
                at: f.at,
                change: Change::Failure { agent: f.agent },
            })
            .chain(changes.iter().cloned())
            .collect();
        // Stable: equal times keep their order (failures first, then events).
        queue.sort_by(|a, b| a.at.total_cmp(&b.at));
        Self { queue, next: 0 }
    }

    /// The next change due by time `t` (within `eps`), if any.
    pub fn pop_due(&mut self, t: f64, eps: f64) -> Option<Change> {
        let s = self.queue.get(self.next)?;
        if s.at <= t + eps {
            self.next += 1;
            Some(s.change.clone())
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changes_come_in_time_order_with_ties_in_file_order() {
        let f = [Failure { agent: 2, at: 5.0 }];
        let c = [
            Scheduled {
                at: 9.0,
                change: Change::Release { agent: 0 },
            },
            Scheduled {
                at: 5.0,
                change: Change::Release { agent: 1 },
            },
        ];
        let mut t = Timeline::new(&f, &c);
        assert!(t.pop_due(4.9, 0.0).is_none());
        assert!(matches!(
            t.pop_due(5.0, 0.0),
            Some(Change::Failure { agent: 2 })
        ));
        assert!(matches!(
            t.pop_due(5.0, 0.0),
            Some(Change::Release { agent: 1 })
        ));
        assert!(t.pop_due(5.0, 0.0).is_none());
        assert!(matches!(
            t.pop_due(9.0, 0.0),
            Some(Change::Release { agent: 0 })
        ));
    }
}
