//! The problem's settings a scenario file gives besides the world: the flight
//! constraints, the planner with its budgets and parameters, the random generator.

use crate::error::{check_positive, Result};
use crate::params::Params;
use serde::{Deserialize, Serialize};

/// The planner used when a scenario names none.
pub const DEFAULT_PLANNER: &str = "astar";

/// The flight constraints of mission.md; every one optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    /// Floor of the altitude band, metres (above the terrain where there is one).
    pub h_min: Option<f64>,
    /// Ceiling of the altitude band, metres.
    pub h_max: Option<f64>,
    /// Ceiling above the ground (AGL): the band's top at `(x, y)` is
    /// `min(h_max, terrain(x, y) + h_max_agl)` (the ground is z = 0 without a terrain).
    pub h_max_agl: Option<f64>,
    /// The longest path allowed (range), metres.
    pub max_length: Option<f64>,
    /// The most fuel (energy) allowed, in the cost model's fuel units.
    pub max_fuel: Option<f64>,
    /// The shortest waypoint leg, metres (shorter legs are merged when verified).
    pub min_segment: Option<f64>,
    /// The sharpest turn at a waypoint, degrees.
    pub max_turn_deg: Option<f64>,
    /// The heading of the final approach to the goal, degrees (mission.md).
    pub entry_heading_deg: Option<f64>,
    /// How far the final approach may deviate from `entry_heading_deg`, degrees.
    pub entry_tolerance_deg: Option<f64>,
    /// The length of the final approach leg, metres.
    pub entry_length: Option<f64>,
    /// The most threat exposure allowed (the exposure integral of the route).
    pub max_exposure: Option<f64>,
    /// Prefer low altitude (concealment, the paper's constraint 9): adds the altitude
    /// term to the route cost.
    pub prefer_low: Option<bool>,
}

/// Which planner, with its budgets and its own parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannerConfig {
    /// The planner's name (one of [`crate::planners::PLANNERS`]).
    pub name: String,
    /// Step budget of stepping planners (APF); `None`: the planner's default.
    pub max_steps: Option<u64>,
    /// Expansion budget of searches; `None`: unlimited.
    pub max_expansions: Option<u64>,
    /// Wall-clock deadline in seconds for the whole run (rasterising, distance fields,
    /// the obstacle index, sensing, the search and the post-processing); `None`: none.
    pub deadline_s: Option<f64>,
    /// Memory budget in megabytes (`10^6` bytes) for the grids, fields, maps and search
    /// buffers of the run; `None`: [`crate::termination::MemoryBudget::default`], a
    /// quarter of the machine's physical memory.
    pub max_memory_mb: Option<f64>,
    /// The planner's own parameters (`[planner.params]`; see [`crate::params`]).
    pub params: Params,
}

impl PlannerConfig {
    /// A configuration of planner `name` with no budgets and default parameters.
    pub fn named(name: &str) -> Self {
        PlannerConfig {
            name: name.into(),
            max_steps: None,
            max_expansions: None,
            deadline_s: None,
            max_memory_mb: None,
            params: Params::new(),
        }
    }

    /// Checks the budgets.
    pub fn validate(&self) -> Result<()> {
        if let Some(d) = self.deadline_s {
            check_positive("planner.deadline_s", d)?;
        }
        if let Some(m) = self.max_memory_mb {
            check_positive("planner.max_memory_mb", m)?;
        }
        Ok(())
    }

    /// The run's limits: the deadline, starting now, and the memory budget.
    pub fn limits(&self) -> Result<crate::termination::Limits> {
        self.validate()?;
        Ok(crate::termination::Limits::new(
            crate::termination::Deadline::from_secs(self.deadline_s),
            crate::termination::MemoryBudget::from_mb(self.max_memory_mb)?,
        ))
    }
}

/// The seeded random-obstacle generator of `[world.random]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSpec {
    /// The generator's seed.
    pub seed: u64,
    /// How many obstacles to place.
    pub count: usize,
    /// circle | sphere | hemisphere | cylinder | city ([`crate::city`])
    pub kind: String,
    /// `[min, max]` radius, uniform (not used by `city`).
    #[serde(default)]
    pub radius: [f64; 2],
    /// No obstacle surface within this distance of the start or the goal.
    #[serde(default)]
    pub keep_clear: f64,
    /// `[min, max]` height of cylinders (default: the world's height), of a city's
    /// buildings above the ground (default `[10, 120]`).
    pub height: Option<[f64; 2]>,
    /// city: `[min, max]` footprint edge, metres (default `[10, 40]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub footprint: Option<[f64; 2]>,
    /// city: `"scattered"` (default) or `"grid"` (a street grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<String>,
    /// city: street width of the grid layout, metres (default 12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub street_m: Option<f64>,
}
