//! `astar`: grid A* on a scenario's world (Hart, Nilsson and Raphael, "A Formal Basis for
//! the Heuristic Determination of Minimum Cost Paths", 1968).
//!
//! The world is rasterised at `world.resolution` with every obstacle inflated by the
//! UAV's `radius + margin` plus half a cell diagonal
//! ([`super::gridplan::certified_inflation`]: every edge between free nodes then keeps the
//! inflation, so the path never touches an obstacle between its nodes), nodes outside
//! the altitude band blocked; start and goal connect to their nearest free nodes with a
//! clear straight segment; the search (`crate::astar`) runs 8-connected in 2D, 26-connected in 3D, with
//! the mission's edge cost `w_fuel * fuel + w_threat * exposure` ([`MissionCost`]) and the
//! octile heuristic scaled by the least fuel per metre (admissible). The path is the node
//! chain with the exact start and goal added at its ends.
//!
//! Parameters (`[planner.params]`): declared once, in [`PARAMS`] (the shared grid-search
//! set, `allow_diagonal` and `grid`: the dense grid, or the sparse lattice of
//! [`super::sparse_lattice`] evaluated on demand, `auto` by the world's size), which
//! validates them; `docs/planners/astar.md` lists them.
//!
//! Budgets: `planner.max_expansions` and `planner.deadline_s` end the search with status
//! `timeout` and the partial path to the expanded node nearest the goal. No path at this
//! resolution is status `infeasible` (empty path).
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 30], [0, 20]]
//!     obstacles = [{ kind = "box", min = [10, 0], max = [12, 15] }]
//!     [mission]
//!     start = [2, 2]
//!     goal = [25, 2]
//!     [planner]
//!     name = "astar"
//!     params = { heuristic_weight = 1.0 }
//! "#, None).unwrap();
//! let plan = skyroute_core::planners::plan(&scn, &scn.planner).unwrap();
//! assert_eq!(plan.status.as_str(), "exact");
//! assert_eq!(plan.path.points.first(), Some(&[2.0, 2.0, 0.0]));
//! assert!(plan.length > 38.0);   // over the wall's free end, not through it
//! ```

use super::apf::ObstacleSet;
use super::gridplan::{block_outside_band_until, connect_node, grid_inflation, planning_grid_within, use_sparse};
use super::sparse_lattice::{self, SparseOptions};
use crate::cost_edges::MissionCost;
use crate::error::Result;
use crate::geom::{polyline_length, P3};
use crate::params::{GridChoice, ParamKind, ParamReader, ParamSpec, CORNER_CUTTING, GRID, HEURISTIC_WEIGHT};
use crate::plan::{Event, EventKind, Plan, Source, Status};
use crate::scenario::{PlannerConfig, Scenario};
use crate::search::{GridMap, GridSearch, GridSearchOptions, SearchStatus};
use crate::termination::{Limits, Stop};

/// The `astar` planner's parameters, with their defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AstarParams {
    /// `f = g + w * h`, `w >= 1` (default 1).
    pub heuristic_weight: f64,
    /// Allow diagonal moves past blocked corners (default false).
    pub corner_cutting: bool,
    /// Allow diagonal moves (default true).
    pub allow_diagonal: bool,
    /// The dense grid, the sparse lattice, or the choice by the world's size (default
    /// auto).
    pub grid: GridChoice,
}

/// `allow_diagonal`: diagonal moves (false: 4-/6-connected).
pub const ALLOW_DIAGONAL: ParamSpec = ParamSpec {
    name: "allow_diagonal",
    aliases: &[],
    kind: ParamKind::Flag { default: true },
    unit: "",
    doc: "allow diagonal moves (false: 4-/6-connected)",
};

/// A*'s parameters: the shared grid-search set, [`ALLOW_DIAGONAL`] and [`GRID`].
pub const PARAMS: &[ParamSpec] = &[HEURISTIC_WEIGHT, CORNER_CUTTING, ALLOW_DIAGONAL, GRID];

impl Default for AstarParams {
    fn default() -> Self {
        AstarParams { heuristic_weight: 1.0, corner_cutting: false, allow_diagonal: true, grid: GridChoice::Auto }
    }
}

impl AstarParams {
    /// Reads the parameters of `cfg` (unknown names are errors).
    pub fn from_config(cfg: &PlannerConfig) -> Result<Self> {
        let mut r = ParamReader::new(&cfg.params);
        let heuristic_weight = r.number(&HEURISTIC_WEIGHT)?;
        let corner_cutting = r.flag(&CORNER_CUTTING)?;
        let allow_diagonal = r.flag(&ALLOW_DIAGONAL)?;
        let grid = GridChoice::read(&mut r)?;
        r.finish()?;
        Ok(AstarParams { heuristic_weight, corner_cutting, allow_diagonal, grid })
    }
}

/// Plans `scn` with grid A*.
pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    super::finish_stop("astar", scn, cfg, plan_within(scn, cfg, &cfg.limits()?))
}

/// As [`plan`], within `limits`: the deadline covers the whole plan, rasterising
/// included; the memory budget the grid.
pub fn plan_within(scn: &Scenario, cfg: &PlannerConfig, limits: &Limits) -> Result<Plan, Stop> {
    let params = AstarParams::from_config(cfg)?;
    if use_sparse(scn, params.grid)? {
        let opts = SparseOptions { corner_cutting: params.corner_cutting, allow_diagonal: params.allow_diagonal };
        return sparse_lattice::plan_within("astar", scn, cfg, limits, false, params.heuristic_weight, opts);
    }
    let deadline = limits.deadline;
    let inflation = scn.uav.inflation();
    let grid_inflation = grid_inflation(&scn.world, inflation, params.corner_cutting);
    let mut grid = planning_grid_within(&scn.world, grid_inflation, limits)?;
    block_outside_band_until(&mut grid, scn, &deadline)?;
    let obstacles = ObstacleSet::from_world_within(&scn.world, inflation, limits)?;
    let (Some(s), Some(g)) = (connect_node(&grid, &obstacles, scn.start), connect_node(&grid, &obstacles, scn.goal))
    else {
        let mut plan = Plan::new("astar", scn.world.dim, Status::Infeasible);
        let mut e = Event::new(0, EventKind::NoPath);
        e.detail = Some(format!(
            "no free node of the {:?} grid (inflated by {grid_inflation:.3} m) connects to the start or the goal",
            &grid.size[..grid.dim]
        ));
        plan.events.push(e);
        return Ok(plan);
    };
    deadline.check("connecting the start and the goal")?;
    let map = GridMap::new_until(&grid, &deadline)?;
    deadline.check("building the search map")?;
    let cost = MissionCost::new_until(&scn.world, scn.cost, &grid, &deadline)?;
    let opts = GridSearchOptions {
        corner_cutting: params.corner_cutting,
        heuristic_weight: params.heuristic_weight,
        max_expansions: cfg.max_expansions,
        deadline_s: deadline.remaining_s(),
        until: Some(deadline),
    };
    let mut search = GridSearch::for_map(&map);
    let found = map.astar_moves(s, g, &opts, params.allow_diagonal, &cost, &mut search)?;
    let status = Status::from_search(found.status);
    let mut plan = Plan::new("astar", scn.world.dim, status);
    plan.stats.expansions = found.expansions;
    let event = |kind: EventKind, detail: String| {
        let mut e = Event::new(found.expansions, kind);
        e.detail = Some(detail);
        e
    };
    match found.status {
        SearchStatus::Found => {}
        SearchStatus::NoPath => {
            plan.events.push(event(
                EventKind::NoPath,
                format!("the goal is unreachable on the {:?} grid inflated by {inflation} m", &grid.size[..grid.dim]),
            ));
            return Ok(plan);
        }
        SearchStatus::Budget => plan.events.push(event(
            EventKind::Timeout,
            format!("max_expansions = {} reached", cfg.max_expansions.unwrap_or_default()),
        )),
        SearchStatus::Deadline => plan
            .events
            .push(event(EventKind::Timeout, format!("deadline_s = {} passed", cfg.deadline_s.unwrap_or_default()))),
    }
    let mut points: Vec<P3> = Vec::with_capacity(found.nodes.len() + 2);
    points.push(scn.start);
    for &c in &found.nodes {
        let p = grid.point(c);
        if points.last() != Some(&p) {
            points.push(p);
        }
    }
    if found.status == SearchStatus::Found && points.last() != Some(&scn.goal) {
        points.push(scn.goal);
    }
    plan.source = vec![Source::Astar; points.len()];
    plan.length = polyline_length(&points);
    plan.cost = scn.cost.path_cost(&scn.world, &points);
    plan.path.points = points;
    Ok(plan)
}
