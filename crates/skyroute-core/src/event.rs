//! What happened during planning: an [`Event`] of a typed [`EventKind`] (a trap, an
//! escape, a replan, a stop, ...), with the step it happened at and what it is about.
//! Kinds serialise to their snake_case names, the `kind` strings of the plan JSON.

use crate::geom::P3;
use serde::Serialize;

/// The kind of an event; serialised as its snake_case name (`local_minimum`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A potential-field planner is trapped (the event's `criterion` says by what).
    LocalMinimum,
    /// A budget or the deadline stopped the run.
    Timeout,
    /// No path exists (the hybrid's search found none).
    Infeasible,
    /// A grid search found no path, or no grid node connects to an endpoint.
    NoPath,
    /// A path's cost is not a finite number.
    NonFiniteCost,
    /// Post-processing was skipped (the deadline had passed).
    PostSkipped,
    /// An obstacle came within the sensor range (unknown environments).
    SensedObstacle,
    /// Voxels of the map came within the sensor range.
    SensedVoxels,
    /// The smoothed path was rejected (it failed verification).
    SmoothingRejected,
    /// The hybrid planned a new A* route around a newly sensed obstacle.
    Replan,
    /// The hybrid left the potential field to follow an A* escape.
    EscapeStarted,
    /// The hybrid's escape ended; the potential field resumes.
    EscapeEnded,
    /// The flight touched an obstacle of the true world, or the final check found a
    /// path segment that enters an inflated obstacle.
    Collision,
    /// The final check found a vertex out of bounds or a segment out of the altitude band.
    ConstraintViolated,
    /// The hybrid backed out along its flown path to a vertex A* can route from.
    Backtrack,
}

/// Every kind, in declaration order.
pub const EVENT_KINDS: [EventKind; 15] = [
    EventKind::LocalMinimum,
    EventKind::Timeout,
    EventKind::Infeasible,
    EventKind::NoPath,
    EventKind::NonFiniteCost,
    EventKind::PostSkipped,
    EventKind::SensedObstacle,
    EventKind::SensedVoxels,
    EventKind::SmoothingRejected,
    EventKind::Replan,
    EventKind::EscapeStarted,
    EventKind::EscapeEnded,
    EventKind::Collision,
    EventKind::ConstraintViolated,
    EventKind::Backtrack,
];

impl EventKind {
    /// The kind's name in the plan JSON.
    pub fn as_str(&self) -> &'static str {
        match self {
            EventKind::LocalMinimum => "local_minimum",
            EventKind::Timeout => "timeout",
            EventKind::Infeasible => "infeasible",
            EventKind::NoPath => "no_path",
            EventKind::NonFiniteCost => "non_finite_cost",
            EventKind::PostSkipped => "post_skipped",
            EventKind::SensedObstacle => "sensed_obstacle",
            EventKind::SensedVoxels => "sensed_voxels",
            EventKind::SmoothingRejected => "smoothing_rejected",
            EventKind::Replan => "replan",
            EventKind::EscapeStarted => "escape_started",
            EventKind::EscapeEnded => "escape_ended",
            EventKind::Collision => "collision",
            EventKind::ConstraintViolated => "constraint_violated",
            EventKind::Backtrack => "backtrack",
        }
    }

    /// The kind named `name` (`None` for any other name).
    pub fn from_name(name: &str) -> Option<Self> {
        EVENT_KINDS.into_iter().find(|k| k.as_str() == name)
    }
}

impl PartialEq<&str> for EventKind {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Something that happened during planning (a trap, an escape, a replan, ...).
///
/// ```
/// use skyroute_core::event::{Event, EventKind};
/// let e = Event::new(3, EventKind::Replan);
/// assert_eq!(e.kind, "replan");
/// assert_eq!(serde_json::to_string(&e).unwrap(), r#"{"step":3,"kind":"replan"}"#);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Event {
    /// The planner's step (or expansion count) when it happened.
    pub step: u64,
    /// What happened.
    pub kind: EventKind,
    /// What detected it (a trap's criterion).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub criterion: Option<String>,
    /// Where it happened.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position: Option<P3>,
    /// A human-readable note.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
    /// Obstacle indices (into the scenario's obstacles) the event is about: the one just
    /// sensed, or every obstacle known at a replan or an escape (the flight record).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<usize>>,
}

impl Event {
    /// An event of `kind` at `step`, with nothing else.
    pub fn new(step: u64, kind: EventKind) -> Self {
        Event { step, kind, criterion: None, position: None, detail: None, obstacles: None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_serialise_as_the_plan_json_strings() {
        for k in EVENT_KINDS {
            assert_eq!(EventKind::from_name(k.as_str()), Some(k));
            assert_eq!(serde_json::to_value(k).unwrap(), serde_json::json!(k.as_str()));
        }
        assert_eq!(EventKind::from_name("search_time"), None);
    }
}
