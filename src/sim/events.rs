//! What happened during a run.

/// The kind of an [`Event`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A pop-up threat was detected (and possibly reshaped).
    Popup,
    /// A UAV entered an obstacle or came within the collision distance of another UAV.
    Collision,
    /// The SGC reached the goal.
    Goal,
    /// A UAV failed and dropped out.
    Failure,
}

impl EventKind {
    /// The name used in Python: "popup", "collision", "goal", "failure".
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Popup => "popup",
            EventKind::Collision => "collision",
            EventKind::Goal => "goal",
            EventKind::Failure => "failure",
        }
    }
}

/// One event. `data` carries numbers whose meaning depends on the kind:
/// - popup: `[obstacle, cx, cy, a, b, angle, reshaped]`
/// - collision: `[obstacle]` for an obstacle, `[-1, distance]` for another UAV
/// - goal: `[distance from SGC to goal]`
/// - failure: `[]`
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Time, s.
    pub t: f64,
    /// Kind.
    pub kind: EventKind,
    /// The UAV, if one is involved.
    pub agent: Option<usize>,
    /// Kind-specific numbers.
    pub data: Vec<f64>,
}
