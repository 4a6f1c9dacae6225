//! `theta_star`: any-angle grid search, Lazy Theta* (Nash, Koenig and Tovey, "Lazy
//! Theta*: Any-Angle Path Planning and Path Length Analysis in 3D", AAAI 2010; after
//! Theta*, Nash, Daniel, Koenig and Felner, AAAI 2007), on the same engine as A*
//! ([`crate::astar::AStar`], `Graph::ANY_ANGLE`): a successor is linked straight to its
//! predecessor's parent, and the line of sight is checked once, when it is expanded, so
//! paths are not restricted to the 8/26 grid headings.
//!
//! The grid is the `astar` planner's: the world rasterised with the edge-certified
//! inflation ([`super::gridplan::grid_inflation`]), nodes outside the altitude band
//! blocked. Line of sight is a voxel traversal (Amanatides-Woo) of the node cells a
//! segment crosses: every point of the segment lies in the closed cell of a free node,
//! whose clearance exceeds the inflation by half a cell diagonal, so the segment keeps
//! the inflation (the same 1-Lipschitz argument as for grid edges). Edge and segment
//! costs are the mission's `w_fuel * fuel + w_threat * exposure`; the heuristic is the
//! straight-line fuel, admissible for any-angle paths.
//!
//! Parameters: `heuristic_weight` (default 1). Budgets: `planner.max_expansions`,
//! `planner.deadline_s`.
//!
//! ```
//! use skyroute_core::scenario::{PlannerConfig, Scenario};
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 40], [0, 40]]
//!     [mission]
//!     start = [1, 1]
//!     goal = [39, 21]
//! "#, None).unwrap();
//! let theta = skyroute_core::planners::plan(&scn, &PlannerConfig::named("theta_star")).unwrap();
//! let astar = skyroute_core::planners::plan(&scn, &PlannerConfig::named("astar")).unwrap();
//! // Free space: Theta* flies the straight line, A* the octile path.
//! assert!((theta.length - (38f64.powi(2) + 20f64.powi(2)).sqrt()).abs() < 1e-9);
//! assert!(astar.length > theta.length + 1.0);
//! ```

use super::apf::ObstacleSet;
use super::gridplan::{block_outside_band, connect_node, grid_inflation, planning_grid};
use crate::astar::{AStar, Graph, SearchLimits, SearchStatus};
use crate::cost::CostModel;
use crate::error::{Error, Result};
use crate::geom::{dist, polyline_length, P3};
use crate::grid::Grid;
use crate::params::ParamReader;
use crate::plan::{Event, Plan, Source, Status};
use crate::scenario::{PlannerConfig, Scenario};
use crate::world::World;

/// A rasterised world as an any-angle search graph (node id = the grid's index).
pub struct ThetaGraph<'a> {
    grid: &'a Grid,
    world: &'a World,
    cost: CostModel,
    goal: u32,
    goal_p: P3,
    /// Per move: offset in the grid's index, the cells that must be free (the box it
    /// spans, the no-corner-cutting rule), and its delta.
    moves: Vec<([i64; 3], Vec<[i64; 3]>)>,
    h_scale: f64,
}

impl<'a> ThetaGraph<'a> {
    pub fn new(grid: &'a Grid, world: &'a World, cost: CostModel, goal: [usize; 3]) -> Self {
        let zs: &[i64] = if grid.dim == 3 { &[-1, 0, 1] } else { &[0] };
        let mut moves = Vec::new();
        for &dz in zs {
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let d = [dx, dy, dz];
                    if d == [0, 0, 0] {
                        continue;
                    }
                    let mut need = Vec::new();
                    for &ez in zs {
                        for ey in -1..=1i64 {
                            for ex in -1..=1i64 {
                                let e = [ex, ey, ez];
                                if e != [0, 0, 0] && (0..3).all(|k| e[k] == 0 || e[k] == d[k]) {
                                    need.push(e);
                                }
                            }
                        }
                    }
                    moves.push((d, need));
                }
            }
        }
        let goal_id = grid.index(goal) as u32;
        ThetaGraph {
            grid,
            world,
            cost,
            goal: goal_id,
            goal_p: grid.point(goal),
            moves,
            h_scale: cost.w_fuel * cost.fuel_per_m,
        }
    }

    #[inline]
    fn free_at(&self, c: [i64; 3]) -> bool {
        let s = self.grid.size;
        (0..3).all(|k| c[k] >= 0 && (c[k] as usize) < s[k])
            && !self.grid.blocked[self.grid.index([c[0] as usize, c[1] as usize, c[2] as usize])]
    }

    #[inline]
    fn icoord(&self, id: u32) -> [i64; 3] {
        let c = self.grid.coord(id as usize);
        [c[0] as i64, c[1] as i64, c[2] as i64]
    }

    /// The mission cost of the straight segment between two points.
    #[inline]
    fn segment_cost(&self, a: P3, b: P3) -> f64 {
        let mut c = self.cost.w_fuel * self.cost.segment_fuel(a, b);
        if self.cost.w_altitude > 0.0 {
            c += self.cost.w_altitude * CostModel::segment_altitude(self.world, a, b);
        }
        if self.cost.w_threat > 0.0 && !self.world.threats.is_empty() {
            c += self.cost.w_threat * CostModel::segment_exposure(self.world, a, b, 0.5 * self.grid.resolution);
        }
        c
    }

    /// True when the straight segment between nodes `a` and `b` crosses only free node
    /// cells (Amanatides-Woo; at most `|b - a|_1 + 1` cells).
    pub fn line_of_sight(&self, a: [i64; 3], b: [i64; 3]) -> bool {
        let dim = self.grid.dim;
        let mut cell = a;
        let mut step = [0i64; 3];
        let mut t_next = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        for k in 0..dim {
            let d = (b[k] - a[k]) as f64;
            if d != 0.0 {
                step[k] = d.signum() as i64;
                t_delta[k] = 1.0 / d.abs();
                t_next[k] = 0.5 / d.abs();
            }
        }
        let n: i64 = (0..dim).map(|k| (b[k] - a[k]).abs()).sum();
        for _ in 0..=n {
            if !self.free_at(cell) {
                return false;
            }
            if cell == b {
                return true;
            }
            let mut k = 0;
            for j in 1..dim {
                if t_next[j] < t_next[k] {
                    k = j;
                }
            }
            if t_next[k] > 1.0 {
                return true;
            }
            cell[k] += step[k];
            t_next[k] += t_delta[k];
        }
        true
    }
}

impl Graph for ThetaGraph<'_> {
    const ANY_ANGLE: bool = true;

    fn num_nodes(&self) -> usize {
        self.grid.len()
    }

    fn heuristic(&self, node: u32) -> f64 {
        self.h_scale * dist(self.grid.point(self.grid.coord(node as usize)), self.goal_p)
    }

    fn is_goal(&self, node: u32) -> bool {
        node == self.goal
    }

    fn successors<F: FnMut(u32, f64)>(&self, node: u32, mut visit: F) {
        let c = self.icoord(node);
        let p = self.grid.point(self.grid.coord(node as usize));
        for (d, need) in &self.moves {
            let t = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
            if !need.iter().all(|e| self.free_at([c[0] + e[0], c[1] + e[1], c[2] + e[2]])) {
                continue;
            }
            let tc = [t[0] as usize, t[1] as usize, t[2] as usize];
            visit(self.grid.index(tc) as u32, self.segment_cost(p, self.grid.point(tc)));
        }
    }

    fn direct_cost(&self, from: u32, to: u32) -> f64 {
        self.segment_cost(
            self.grid.point(self.grid.coord(from as usize)),
            self.grid.point(self.grid.coord(to as usize)),
        )
    }

    fn visible(&self, from: u32, to: u32) -> bool {
        let (a, b) = (self.icoord(from), self.icoord(to));
        // Grid neighbours were checked by `successors` (corner rule included).
        if (0..3).all(|k| (a[k] - b[k]).abs() <= 1) {
            return true;
        }
        self.line_of_sight(a, b)
    }
}

/// Plans `scn` with Theta*.
pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    let mut r = ParamReader::new(&cfg.params);
    let heuristic_weight = r.float("heuristic_weight", 1.0)?;
    if heuristic_weight < 1.0 {
        return Err(Error::param("heuristic_weight", heuristic_weight, "must be >= 1"));
    }
    r.finish()?;
    // The deadline covers the whole plan, rasterising included.
    let deadline = super::Deadline::from_secs(cfg.deadline_s);
    let inflation = scn.uav.inflation();
    let gi = grid_inflation(&scn.world, inflation, false);
    let mut grid = planning_grid(&scn.world, gi)?;
    block_outside_band(&mut grid, scn);
    let obstacles = ObstacleSet::from_world(&scn.world, inflation)?;
    let mut plan = Plan::new("theta_star", scn.world.dim, Status::Infeasible);
    let (Some(s), Some(g)) = (connect_node(&grid, &obstacles, scn.start), connect_node(&grid, &obstacles, scn.goal))
    else {
        let mut e = Event::new(0, "no_path");
        e.detail = Some(format!("no free grid node (inflated by {gi:.3} m) connects to the start or the goal"));
        plan.events.push(e);
        return Ok(plan);
    };
    let graph = ThetaGraph::new(&grid, &scn.world, scn.cost, g);
    let limits = SearchLimits { heuristic_weight, max_expansions: cfg.max_expansions, deadline };
    let found = AStar::new().run(&graph, grid.index(s) as u32, &limits)?;
    plan.stats.expansions = found.expansions;
    plan.status = match found.status {
        SearchStatus::Found => Status::Exact,
        SearchStatus::NoPath => Status::Infeasible,
        SearchStatus::Budget | SearchStatus::Deadline => Status::Timeout,
    };
    if found.status == SearchStatus::NoPath {
        let mut e = Event::new(found.expansions, "no_path");
        e.detail = Some(format!("the goal is unreachable on the {:?} grid", &grid.size[..grid.dim]));
        plan.events.push(e);
        return Ok(plan);
    }
    let mut points = vec![scn.start];
    for &id in &found.path {
        let p = grid.point(grid.coord(id as usize));
        if points.last() != Some(&p) {
            points.push(p);
        }
    }
    if found.status == SearchStatus::Found && points.last() != Some(&scn.goal) {
        points.push(scn.goal);
    }
    plan.source = vec![Source::ThetaStar; points.len()];
    plan.length = polyline_length(&points);
    plan.path.points = points;
    Ok(plan)
}
