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
    /// An obstacle was added, removed, or changed velocity.
    Obstacle,
    /// The goal moved and the swarm follows a new path (relocation).
    Relocate,
    /// The formation started to change.
    Formation,
    /// The controller's settings changed.
    Controller,
    /// A UAV came under an outside command, or was released from it.
    Command,
    /// The `[sensing]` settings changed.
    Sensing,
    /// The `[communication]` settings changed.
    Communication,
    /// A zone was added, removed, appeared or disappeared.
    Zone,
    /// The sensing graph split into several groups.
    Split,
    /// The sensing graph is one group again.
    Join,
    /// The `[safety]` settings changed.
    Safety,
    /// A run of steps in which a UAV's limits allowed no safe command.
    SafetyInfeasible,
}

impl EventKind {
    /// The name used in Python: "popup", "collision", "goal", "failure".
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Popup => "popup",
            EventKind::Collision => "collision",
            EventKind::Goal => "goal",
            EventKind::Failure => "failure",
            EventKind::Obstacle => "obstacle",
            EventKind::Relocate => "relocate",
            EventKind::Formation => "formation",
            EventKind::Controller => "controller",
            EventKind::Command => "command",
            EventKind::Sensing => "sensing",
            EventKind::Communication => "communication",
            EventKind::Zone => "zone",
            EventKind::Split => "split",
            EventKind::Join => "join",
            EventKind::Safety => "safety",
            EventKind::SafetyInfeasible => "safety_infeasible",
        }
    }
}

/// One event. `data` carries numbers whose meaning depends on the kind:
/// - popup: `[obstacle, cx, cy, a, b, angle, reshaped]`
/// - collision, an episode from `t` to `until`: `[obstacle, deepest, until]` for an
///   obstacle, where `deepest` is the most negative signed distance reached inside it
///   (minus the greatest depth, ft; 0 for a UAV on the boundary), and `[-1, closest,
///   until]` for another UAV, `closest` its smallest distance to the other UAV
///   (`until` is NaN while the episode lasts)
/// - goal: `[distance from SGC to goal, UAVs within the tolerance, UAVs in the swarm]`
/// - failure: `[]`
/// - obstacle: `[k, 0, cx, cy]` added, `[k, 1]` removed, `[k, 2, vx, vy]` new velocity
/// - relocate: `[gx, gy]`
/// - formation: `[blend, spacing]` (spacing NaN for a δ_ij matrix)
/// - controller: `[gain, u0, switching, boundary_layer, epsilon]`, gain 0 equivalent,
///   1 paper, 2 constant u0; switching 0 sign, 1 sat, 2 tanh
/// - command: `[1, ax, ay]` engaged, `[0]` released
/// - sensing: `[range, position_noise, velocity_noise, rate]` (∞ unlimited, NaN every step)
/// - communication: `[sgc, range, latency, loss, rate]`, sgc 0 exact, 1 consensus
/// - zone: `[k, code]`, code 0 added, 1 removed, 2 appeared, 3 disappeared
/// - split: `[groups]` of the sensing graph; join: `[1]`
/// - safety: `[filter, distance, obstacle_distance, gain, commanded]`, filter 0 none,
///   1 cbf; commanded 1 if commanded UAVs are filtered
/// - safety_infeasible, a run from `t` to `until`: `[until, largest violation ft/s²,
///   steps]` (`until` is NaN while it lasts)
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

impl Event {
    /// An event.
    pub fn new(t: f64, kind: EventKind, agent: Option<usize>, data: Vec<f64>) -> Self {
        Self {
            t,
            kind,
            agent,
            data,
        }
    }
}
