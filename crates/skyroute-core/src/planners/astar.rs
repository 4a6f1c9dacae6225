//! Grid A* on a scenario's world (placeholder: replaced by the grid-search work).

use crate::error::Result;
use crate::plan::{Plan, Status};
use crate::scenario::{PlannerConfig, Scenario};

/// Plans `scn` with grid A*.
pub fn plan(scn: &Scenario, _cfg: &PlannerConfig) -> Result<Plan> {
    Ok(Plan::new("astar", scn.world.dim, Status::Infeasible))
}
