//! The planners, selectable by name. Each module exposes
//! `pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan>`: it reads its own
//! parameters from `cfg.params` (a [`crate::params::ParamReader`], unknown names are
//! errors), honours the budgets in `cfg`, and returns a [`Plan`] whose status says how it
//! went. Bad input is an `Err`; "no path" or "budget hit" is a status. Each also has
//! `plan_within(scn, cfg, &Limits) -> Result<Plan, Stop>`: the same within the run's
//! [`Limits`] (the deadline started by [`plan`], the memory budget), where a stage the
//! deadline cut short is [`Stop::Deadline`], which [`finish_stop`] turns into a plan of
//! status `timeout`.

use crate::error::{Error, Result};
use crate::grid::{Grid, FIELD_BYTES_PER_NODE};
use crate::plan::{Event, EventKind, Plan, Status};
use crate::scenario::{PlannerConfig, Scenario};
use crate::termination::{node_count, Limits, MemoryBudget, Stop};
use std::time::Instant;

/// The deadline lives in the base module [`crate::termination`]; re-exported here for
/// compatibility.
pub use crate::termination::Deadline;

pub mod apf;
pub mod apf3d_planes;
pub mod apf_classic;
pub mod apf_improved;
pub mod apf_model;
pub mod apf_trap;
pub mod astar;
pub mod declared;
pub mod field;
pub mod gridplan;
pub mod hybrid;
mod hybrid_known;
pub mod post;
pub mod sparse_lattice;
pub mod theta_star;

/// The planner names a scenario, `skyroute.plan(..., planner=...)` and the CLI accept.
pub const PLANNERS: &[&str] = &["astar", "theta_star", "apf_classic", "apf_improved", "apf3d_planes", "hybrid"];

/// Plans `scn` with the planner and budgets of `cfg`, then post-processes the path for
/// the mission (see [`post`]): the entry approach leg, optional shortcut and smoothing,
/// waypoints, time parameterisation, route cost and the constraint checks.
///
/// `cfg.deadline_s` bounds the whole run, from here: rasterising, distance fields, the
/// obstacle index, sensing, the search and the optional post-processing passes (a
/// deadline hit is status `timeout`, with an event naming the stage). `cfg.max_memory_mb`
/// bounds what the run allocates by the size of its input: the planning grid and search
/// buffers ([`grid_bytes_per_node`]) and a map's distance field are compared with it
/// before anything is allocated ([`Error::Memory`]).
pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    plan_timed(scn, cfg, None)
}

/// Where a run's time went ([`plan_timed`]): the input checks, the planner (its grids,
/// indices, search or flight) and the post-processing, seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// The input checks: obstacles, endpoints, the memory budget.
    pub checks_s: f64,
    /// The planner itself: its grids, indices, search or flight.
    pub planner_s: f64,
    /// The post-processing, the final verification included.
    pub post_s: f64,
}

/// As [`plan`], recording in `stages` where the time went (the termination bench reads
/// it to name the stage of an overrun).
pub fn plan_timed(scn: &Scenario, cfg: &PlannerConfig, stages: Option<&mut StageTimes>) -> Result<Plan> {
    let t_in = Instant::now();
    let limits = cfg.limits()?;
    scn.validate_obstacles()?;
    scn.validate_endpoints()?;
    // The sparse lattice holds only the nodes a search touches (its budget caps them).
    if !gridplan::config_uses_sparse(scn, cfg)? {
        check_memory(scn, &cfg.name, &limits.memory)?;
    }
    let t0 = Instant::now();
    let (cfg, opts) = post::split_options(cfg)?;
    let plan = post::with_entry_leg(scn, &opts, |s| run_within(s, &cfg, &limits))?;
    let t_post = Instant::now();
    // After the deadline only what the plan needs runs (see `post::finish_within`).
    let mut plan = post::finish_within(scn, plan, &opts, &limits.deadline);
    if let Some(stages) = stages {
        stages.checks_s = (t0 - t_in).as_secs_f64();
        stages.planner_s = (t_post - t0).as_secs_f64();
        stages.post_s = t_post.elapsed().as_secs_f64();
    }
    if plan.planner.is_empty() {
        plan.planner = cfg.name.clone();
    }
    flag_non_finite_cost(&mut plan);
    plan.stats.time_s = t0.elapsed().as_secs_f64();
    Ok(plan)
}

/// A length or cost that overflowed (a cost weight or threat intensity near the largest
/// float, say) is never reported silently: an event `non_finite_cost` names the terms.
/// (The world bounds are limited to [`crate::scenario::MAX_COORDINATE_M`], so a path's
/// length itself stays finite.)
fn flag_non_finite_cost(plan: &mut Plan) {
    let c = plan.cost;
    let terms = [
        ("length", plan.length),
        ("cost.threat", c.threat),
        ("cost.fuel", c.fuel),
        ("cost.altitude", c.altitude),
        ("cost.total", c.total),
        ("cost.objective", c.objective),
    ];
    let bad: Vec<String> = terms.iter().filter(|t| !t.1.is_finite()).map(|t| format!("{} = {}", t.0, t.1)).collect();
    if !bad.is_empty() {
        let mut e = Event::new(plan.stats.steps, EventKind::NonFiniteCost);
        e.detail = Some(format!("{} (written as null in JSON)", bad.join(", ")));
        plan.events.push(e);
    }
}

/// Bytes per node of the planning grid that planner `name` allocates: the occupancy
/// grid(s), the search map, the per-node search buffers (`u32` stamp, `f64` g, `u32`
/// parent), per-node flags, and one open-list entry (16 bytes) per node, as a search that
/// reaches the whole grid pushes. The potential-field planners allocate no grid.
pub fn grid_bytes_per_node(name: &str) -> u64 {
    match name {
        // grid 1 + search map 1 + threat flags 1 + buffers 16 + open list 16
        "astar" | "hybrid" => 35,
        // certified grid 1 + plain grid 1 + node classes 1 + margins 4 + buffers 16 + open list 16
        "theta_star" => 39,
        _ => 0,
    }
}

/// Compares what a run of planner `name` on `scn` allocates by the size of its input
/// with `budget` ([`Error::Memory`] naming the field the size comes from).
pub fn check_memory(scn: &Scenario, name: &str, budget: &MemoryBudget) -> Result<()> {
    let per_node = grid_bytes_per_node(name);
    if per_node > 0 {
        // Beyond `Grid::lattice`'s 2e9 nodes (a world only the sparse lattice plans), the
        // count from the bounds: still the memory error, naming the nodes and the bytes.
        let nodes = match Grid::lattice(&scn.world) {
            Ok((size, _)) => node_count(scn.world.dim, size).unwrap_or(usize::MAX) as u128,
            Err(_) => gridplan::dense_nodes(&scn.world),
        };
        budget.check(
            "world.resolution",
            &format!("the {name} planning grid with its search buffers"),
            nodes,
            per_node,
        )?;
    }
    if let Some(m) = &scn.world.map {
        // The map's distance field (the potential fields and the clearance report read
        // it) and, flying it unknown, the sensed state and voxels (2 bytes a node).
        let extra = if scn.uav.sensor_range.is_some() { 2 } else { 0 };
        budget.check("world.map", "the map's distance field", m.len() as u128, FIELD_BYTES_PER_NODE + extra)?;
    }
    Ok(())
}

/// Runs one planner by name, without post-processing. Planners register here.
pub fn run(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    run_within(scn, cfg, &cfg.limits()?)
}

/// As [`run`], within `limits`: a deadline that passes in any stage is a plan of status
/// `timeout` (an event names the stage).
pub fn run_within(scn: &Scenario, cfg: &PlannerConfig, limits: &Limits) -> Result<Plan> {
    let name = cfg.name.as_str();
    let r = match name {
        "astar" => astar::plan_within(scn, cfg, limits),
        "apf_classic" => apf_classic::plan_within(scn, cfg, limits),
        "apf_improved" => apf_improved::plan_within(scn, cfg, limits),
        "apf3d_planes" => apf3d_planes::plan_within(scn, cfg, limits),
        "hybrid" => hybrid::plan_within(scn, cfg, limits),
        "theta_star" => theta_star::plan_within(scn, cfg, limits),
        other => return Err(Error::UnknownPlanner { name: other.into(), known: PLANNERS.join(", ") }),
    };
    finish_stop(name, scn, cfg, r)
}

/// A planner's result with a deadline stop turned into a plan of status `timeout`.
pub fn finish_stop(name: &str, scn: &Scenario, cfg: &PlannerConfig, r: Result<Plan, Stop>) -> Result<Plan> {
    match r {
        Ok(p) => Ok(p),
        Err(Stop::Error(e)) => Err(e),
        Err(Stop::Deadline(stage)) => {
            let mut p = Plan::new(name, scn.world.dim, Status::Timeout);
            let mut e = Event::new(0, EventKind::Timeout);
            e.detail = Some(format!("deadline_s = {} passed while {stage}", cfg.deadline_s.unwrap_or_default()));
            p.events.push(e);
            Ok(p)
        }
    }
}
