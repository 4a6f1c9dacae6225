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

/// A rasterised world as an any-angle search graph. Node ids index a copy of the grid
/// padded with one blocked cell on every side (no bounds checks in the hot loop); each
/// expansion reads its 3x3(x3) neighbourhood once into a bit mask, and a move is allowed
/// when every cell of the box it spans is free (the no-corner-cutting rule).
pub struct ThetaGraph<'a> {
    world: &'a World,
    cost: CostModel,
    dim: usize,
    pdims: [usize; 3],
    origin: P3,
    res: f64,
    /// 1 = free, padded layout.
    free: Vec<u8>,
    /// Neighbourhood cells: (bit, id offset).
    nb: Vec<(u32, isize)>,
    /// Moves: id offset, the neighbourhood bits that must be free, the fuel-only cost.
    moves: Vec<(isize, u32, f64)>,
    /// Threats or an altitude cost make segment costs position-dependent.
    plain: bool,
    goal: u32,
    goal_p: P3,
    h_scale: f64,
}

impl<'a> ThetaGraph<'a> {
    pub fn new(grid: &Grid, world: &'a World, cost: CostModel, goal: [usize; 3]) -> Self {
        let dim = grid.dim;
        let s = grid.size;
        let pdims = if dim == 3 { [s[0] + 2, s[1] + 2, s[2] + 2] } else { [s[0] + 2, s[1] + 2, 1] };
        let zpad = usize::from(dim == 3);
        let mut free = vec![0u8; pdims[0] * pdims[1] * pdims[2]];
        for z in 0..s[2] {
            for y in 0..s[1] {
                for x in 0..s[0] {
                    let i = (x + 1) + pdims[0] * ((y + 1) + pdims[1] * (z + zpad));
                    free[i] = u8::from(!grid.blocked[grid.index([x, y, z])]);
                }
            }
        }
        let zs: &[i64] = if dim == 3 { &[-1, 0, 1] } else { &[0] };
        let off = |d: [i64; 3]| d[0] as isize + pdims[0] as isize * (d[1] as isize + pdims[1] as isize * d[2] as isize);
        let bit = |d: [i64; 3]| ((d[0] + 1) + 3 * (d[1] + 1) + 9 * (d[2] + 1)) as u32;
        let mut deltas = Vec::new();
        for &dz in zs {
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    if [dx, dy, dz] != [0, 0, 0] {
                        deltas.push([dx, dy, dz]);
                    }
                }
            }
        }
        let nb = deltas.iter().map(|&d| (bit(d), off(d))).collect();
        let moves = deltas
            .iter()
            .map(|&d| {
                let need = deltas
                    .iter()
                    .filter(|e| (0..3).all(|k| e[k] == 0 || e[k] == d[k]))
                    .fold(0u32, |m, &e| m | (1 << bit(e)));
                let b = [d[0] as f64 * grid.resolution, d[1] as f64 * grid.resolution, d[2] as f64 * grid.resolution];
                (off(d), need, cost.w_fuel * cost.segment_fuel([0.0; 3], b))
            })
            .collect();
        let plain = (cost.w_threat == 0.0 || world.threats.is_empty()) && cost.w_altitude == 0.0;
        let mut g = ThetaGraph {
            world,
            cost,
            dim,
            pdims,
            origin: grid.origin,
            res: grid.resolution,
            free,
            nb,
            moves,
            plain,
            goal: 0,
            goal_p: grid.point(goal),
            h_scale: cost.w_fuel * cost.fuel_per_m,
        };
        g.goal = g.id(goal);
        g
    }

    /// The node id of grid coordinates.
    #[inline]
    pub fn id(&self, c: [usize; 3]) -> u32 {
        let z = if self.dim == 3 { c[2] + 1 } else { 0 };
        ((c[0] + 1) + self.pdims[0] * ((c[1] + 1) + self.pdims[1] * z)) as u32
    }

    /// Grid coordinates of a node id.
    #[inline]
    pub fn coord(&self, id: u32) -> [usize; 3] {
        let i = id as usize;
        let (px, py) = (self.pdims[0], self.pdims[1]);
        let z = if self.dim == 3 { i / (px * py) - 1 } else { 0 };
        [i % px - 1, (i / px) % py - 1, z]
    }

    #[inline]
    fn point(&self, id: u32) -> P3 {
        let c = self.coord(id);
        [
            self.origin[0] + c[0] as f64 * self.res,
            self.origin[1] + c[1] as f64 * self.res,
            self.origin[2] + c[2] as f64 * self.res,
        ]
    }

    /// The mission cost of the straight segment between two points.
    #[inline]
    fn segment_cost(&self, a: P3, b: P3) -> f64 {
        let mut c = self.cost.w_fuel * self.cost.segment_fuel(a, b);
        if self.cost.w_altitude > 0.0 {
            c += self.cost.w_altitude * CostModel::segment_altitude(self.world, a, b);
        }
        if self.cost.w_threat > 0.0 && !self.world.threats.is_empty() {
            c += self.cost.w_threat * CostModel::segment_exposure(self.world, a, b, 0.5 * self.res);
        }
        c
    }

    /// True when the straight segment between nodes `a` and `b` crosses only free node
    /// cells (Amanatides-Woo; at most `|b - a|_1 + 1` cells, all inside the box the two
    /// nodes span, so the padding is never crossed).
    pub fn line_of_sight(&self, a: u32, b: u32) -> bool {
        let (ca, cb) = (self.coord(a), self.coord(b));
        let stride = [1isize, self.pdims[0] as isize, (self.pdims[0] * self.pdims[1]) as isize];
        let mut id = a as isize;
        let mut step = [0isize; 3];
        let mut t_next = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        let mut n = 0usize;
        for k in 0..self.dim {
            let d = cb[k] as f64 - ca[k] as f64;
            if d != 0.0 {
                step[k] = if d > 0.0 { stride[k] } else { -stride[k] };
                t_delta[k] = 1.0 / d.abs();
                t_next[k] = 0.5 / d.abs();
                n += d.abs() as usize;
            }
        }
        for _ in 0..=n {
            if self.free[id as usize] == 0 {
                return false;
            }
            if id == b as isize {
                return true;
            }
            let mut k = 0;
            for j in 1..self.dim {
                if t_next[j] < t_next[k] {
                    k = j;
                }
            }
            if t_next[k] > 1.0 {
                return true;
            }
            id += step[k];
            t_next[k] += t_delta[k];
        }
        true
    }
}

impl Graph for ThetaGraph<'_> {
    const ANY_ANGLE: bool = true;

    fn num_nodes(&self) -> usize {
        self.free.len()
    }

    fn heuristic(&self, node: u32) -> f64 {
        self.h_scale * dist(self.point(node), self.goal_p)
    }

    fn is_goal(&self, node: u32) -> bool {
        node == self.goal
    }

    fn successors<F: FnMut(u32, f64)>(&self, node: u32, mut visit: F) {
        let mut mask = 0u32;
        for &(bit, off) in &self.nb {
            mask |= (self.free[(node as isize + off) as usize] as u32) << bit;
        }
        let p = if self.plain { [0.0; 3] } else { self.point(node) };
        for &(off, need, fuel) in &self.moves {
            if mask & need != need {
                continue;
            }
            let t = (node as isize + off) as u32;
            let c = if self.plain { fuel } else { self.segment_cost(p, self.point(t)) };
            visit(t, c);
        }
    }

    fn direct_cost(&self, from: u32, to: u32) -> f64 {
        self.segment_cost(self.point(from), self.point(to))
    }

    fn visible(&self, from: u32, to: u32) -> bool {
        let (a, b) = (self.coord(from), self.coord(to));
        // Grid neighbours were checked by `successors` (corner rule included).
        if (0..3).all(|k| a[k].abs_diff(b[k]) <= 1) {
            return true;
        }
        self.line_of_sight(from, to)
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
    let found = AStar::with_nodes(graph.num_nodes()).run(&graph, graph.id(s), &limits)?;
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
        let p = grid.point(graph.coord(id));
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
