//! `theta_star`: any-angle grid search, Lazy Theta* (Nash, Koenig and Tovey, "Lazy
//! Theta*: Any-Angle Path Planning and Path Length Analysis in 3D", AAAI 2010; after
//! Theta*, Nash, Daniel, Koenig and Felner, AAAI 2007), on the same engine as A*
//! ([`crate::search::AStar`], `Graph::ANY_ANGLE`): a successor is linked straight to its
//! predecessor's parent, and the line of sight is checked once, when it is expanded, so
//! paths are not restricted to the 8/26 grid headings.
//!
//! Nodes and links. On an analytic world (shapes, no voxel map) the nodes are those whose
//! clearance is at least the plain inflation, and every link is verified before it is
//! used (`exact_links = true`, the default): the cells the segment crosses are walked
//! (Amanatides-Woo), and a link through cells whose nodes keep the certified inflation
//! ([`super::gridplan::certified_inflation`], half a cell diagonal more) is clear by the
//! 1-Lipschitz argument; a cell near an obstacle is judged by its node's exact margin and
//! the part of the segment inside it, and only when that cannot decide is the exact
//! segment test run ([`crate::shapes::Shape::segment_clear`], on that part alone). So the
//! gaps the certified grid closes (half a cell diagonal on each side) stay open, and a
//! coarse grid plans nearly as short as a fine one: on a 128 m world of 20 % spheres and
//! cylinders, a 4 m grid is within 1 % of a 1 m grid at a twentieth of the time
//! (`python -m skyroute.bench.ompl_bench`). `exact_links = false`, and any world with a
//! voxel map, use the `astar` grid (the certified inflation, nodes outside the altitude
//! band blocked) with the grid walk alone. Edge and segment costs are the mission's
//! `w_fuel * fuel + w_threat * exposure`; the heuristic is the straight-line fuel with
//! its climb and descent terms, admissible and consistent for any-angle paths.
//!
//! When the assumed link of an expanded node is blocked, its parent becomes the cheapest
//! expanded neighbour whose link is visible, priced by the link's own cost (climbing
//! costs more than descending).
//!
//! Parameters: `heuristic_weight` (default 1), `exact_links` (default true), `grid`
//! (default `"auto"`: the dense grid on small worlds, the sparse lattice of
//! [`super::sparse_lattice`] on large ones; `"dense"` or `"sparse"` force one). Budgets:
//! `planner.max_expansions`, `planner.deadline_s`.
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
#[cfg(test)]
use super::gridplan::certified_inflation;
use super::gridplan::{block_outside_band_until, connect_node, grid_inflation, planning_grid_within, use_sparse};
use super::sparse_lattice::{self, SparseOptions};
use crate::cost::CostModel;
use crate::error::Result;
use crate::geom::{dist, polyline_length, P3};
use crate::grid::Grid;
use crate::link_memo::LinkMemo;
use crate::params::{GridChoice, ParamKind, ParamReader, ParamSpec, GRID, HEURISTIC_WEIGHT};
use crate::plan::{Event, EventKind, Plan, Source, Status};
use crate::scenario::{PlannerConfig, Scenario};
use crate::search::{AStar, Graph, Lattice, SearchLimits, SearchStatus};
use crate::termination::{Deadline, Limits, Stop};
use crate::world::World;
use std::cell::Cell;

/// A rasterised world as an any-angle search graph. Node ids are those of the one padded
/// grid layout ([`Lattice`]: one blocked cell on every side, no bounds checks in the hot
/// loop); each expansion reads its 3x3(x3) neighbourhood once into a bit mask, and a move
/// is allowed when every cell of the box it spans is free (the no-corner-cutting rule).
pub struct ThetaGraph<'a> {
    world: &'a World,
    cost: CostModel,
    /// The padded layout: node ids, moves, neighbourhood bits, corner masks.
    lat: Lattice,
    origin: P3,
    res: f64,
    /// Per node, padded layout: [`BLOCKED`], [`OBSTACLE`], [`NEAR`] or [`SAFE`].
    class: Vec<u8>,
    /// The lowest class a node of the graph has: [`NEAR`] with an exact segment test,
    /// else [`SAFE`].
    node_min: u8,
    /// The exact segment test of an analytic world (`None`: the grid alone decides).
    exact: Option<&'a ObstacleSet<'a>>,
    /// Per node, its exact margin (clearance minus inflation) as `f32` bits, computed on
    /// first use; 0 = not yet (a margin of +0 is stored as -0).
    margin: &'a [Cell<u32>],
    /// Half a cell diagonal: the farthest a point of a node's cell is from the node.
    half_diag: f64,
    /// Moves: id offset, the neighbourhood bits that must be free, the fuel-only cost.
    moves: Vec<(isize, u32, f64)>,
    /// Threats or an altitude cost make segment costs position-dependent.
    plain: bool,
    goal: u32,
    goal_p: P3,
    h_scale: f64,
    /// The last `from` of [`Graph::direct_cost`] and its point: Lazy Theta* links all
    /// successors of an expansion to the same grandparent.
    from_cache: Cell<(u32, P3)>,
    /// The position-dependent costs of the links asked for ([`LinkMemo`]: the engine
    /// prices one grandparent's link to a node from each expansion that generates it).
    links: LinkMemo,
}

/// What a graph with exact links needs besides the certified grid.
pub struct ExactLinks<'a> {
    /// The world rasterised with the plain inflation and the band.
    pub plain: &'a Grid,
    /// The inflated obstacles, for the exact segment test and the node margins.
    pub obstacles: &'a ObstacleSet<'a>,
    /// True for a node (grid coordinates) inside the altitude band; `None`: no band.
    pub in_band: Option<&'a dyn Fn([usize; 3]) -> bool>,
    /// Zeroed scratch for the node margins, [`ThetaGraph::node_count`] long: allocate it
    /// as `vec![0u32; n]` (pages zeroed on first touch, so a search pays only for the
    /// nodes it looks at) and pass `Cell::from_mut(&mut v[..]).as_slice_of_cells()`.
    pub margins: &'a [Cell<u32>],
}

/// A node outside the altitude band, of a voxel map, or in the padding: no segment
/// crosses its cell.
pub const BLOCKED: u8 = 0;
/// A node within the inflation of an analytic obstacle: a segment may still cross a
/// corner of its cell (the exact test decides).
pub const OBSTACLE: u8 = 1;
/// A free node whose clearance is below the certified inflation: its links are tested
/// exactly.
pub const NEAR: u8 = 2;
/// A node clear by the certified inflation: a segment through its cell keeps the
/// inflation.
pub const SAFE: u8 = 3;

impl<'a> ThetaGraph<'a> {
    /// The graph of `safe` (the world rasterised with the certified inflation and the
    /// band): every node of the grid a search may use is free in `safe`.
    pub fn new(safe: &Grid, world: &'a World, cost: CostModel, goal: [usize; 3]) -> Self {
        Self::build(safe, None, world, cost, goal, &Deadline::never()).expect("no deadline, no stop")
    }

    /// The graph of an analytic world tested exactly (see [`ExactLinks`]): `safe` is the
    /// world rasterised with the certified inflation and the band. Nodes free in
    /// `links.plain` are nodes of the graph; a link between two nodes free in `safe` is
    /// certified by the grid, any other by the exact test. Successor edges are
    /// optimistic (every free neighbour): the engine checks each link with
    /// [`Graph::visible`] before it is used. The narrow gaps the certified inflation
    /// closes (half a cell diagonal on each side) stay open.
    pub fn exact(safe: &Grid, links: ExactLinks<'a>, world: &'a World, cost: CostModel, goal: [usize; 3]) -> Self {
        Self::build(safe, Some(links), world, cost, goal, &Deadline::never()).expect("no deadline, no stop")
    }

    /// The number of node ids of the graph of `grid` (padded by a cell on every side):
    /// the length of [`ExactLinks::margins`].
    pub fn node_count(grid: &Grid) -> usize {
        Lattice::padded_len(grid.dim, grid.size) as usize
    }

    /// As [`ThetaGraph::new`] (`links` None) or [`ThetaGraph::exact`], stopping at
    /// `deadline` (checked every 64 rows of the node classes).
    pub fn build(
        safe: &Grid,
        links: Option<ExactLinks<'a>>,
        world: &'a World,
        cost: CostModel,
        goal: [usize; 3],
        deadline: &Deadline,
    ) -> Result<Self, Stop> {
        let mut ticker = deadline.ticker(64);
        let grid = safe;
        let dim = grid.dim;
        let s = grid.size;
        let lat = Lattice::new(dim, s);
        let mut class = vec![BLOCKED; lat.len()];
        for z in 0..s[2] {
            for y in 0..s[1] {
                ticker.tick("building the search graph")?;
                let g0 = grid.index([0, y, z]);
                let p0 = lat.row_start(y, z);
                let out = &mut class[p0..p0 + s[0]];
                let certified = &grid.blocked[g0..g0 + s[0]];
                match &links {
                    None => {
                        for (c, &b) in out.iter_mut().zip(certified) {
                            *c = if b { BLOCKED } else { SAFE };
                        }
                    }
                    Some(l) => {
                        let plain = &l.plain.blocked[g0..g0 + s[0]];
                        for x in 0..s[0] {
                            out[x] = if !certified[x] {
                                SAFE
                            } else if !plain[x] {
                                NEAR
                            } else if l.in_band.is_none_or(|f| f([x, y, z])) {
                                OBSTACLE
                            } else {
                                BLOCKED
                            };
                        }
                    }
                }
            }
        }
        let exact = links.as_ref().map(|l| l.obstacles);
        let margin = links.as_ref().map_or(&[][..], |l| l.margins);
        assert!(exact.is_none() || margin.len() == class.len(), "ExactLinks::margins must hold node_count cells");
        // The grid alone: every cell of the box the move spans must be free (the
        // no-corner-cutting rule). Tested exactly: the target only.
        let need = if exact.is_some() { &lat.need_target } else { &lat.need_box };
        let moves = (lat.moves.iter().zip(&lat.move_off).zip(need))
            .map(|((d, &off), &need)| {
                let b = [d[0] as f64 * grid.resolution, d[1] as f64 * grid.resolution, d[2] as f64 * grid.resolution];
                (off, need, cost.w_fuel * cost.segment_fuel([0.0; 3], b))
            })
            .collect();
        let plain = (cost.w_threat == 0.0 || world.threats.is_empty()) && cost.w_altitude == 0.0;
        let mut g = ThetaGraph {
            world,
            cost,
            origin: grid.origin,
            res: grid.resolution,
            margin,
            class,
            node_min: if exact.is_some() { NEAR } else { SAFE },
            exact,
            half_diag: 0.5 * grid.resolution * (dim as f64).sqrt(),
            moves,
            plain,
            goal: 0,
            goal_p: grid.point(goal),
            h_scale: cost.w_fuel * cost.fuel_per_m,
            from_cache: Cell::new((u32::MAX, [0.0; 3])),
            links: LinkMemo::new(if plain { 4 } else { 16 }),
            lat,
        };
        g.goal = g.id(goal);
        Ok(g)
    }

    /// The node id of grid coordinates.
    #[inline]
    pub fn id(&self, c: [usize; 3]) -> u32 {
        self.lat.id(c)
    }

    /// Grid coordinates of a node id.
    #[inline]
    pub fn coord(&self, id: u32) -> [usize; 3] {
        self.lat.coord_mul(id)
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

    /// The point of `from`, through a one-entry cache: Lazy Theta* links all the
    /// successors of an expansion to the same grandparent.
    #[inline]
    fn link_start(&self, from: u32) -> P3 {
        let (id, p) = self.from_cache.get();
        if id == from {
            return p;
        }
        let p = self.point(from);
        self.from_cache.set((from, p));
        p
    }

    /// The mission cost of the straight segment between two points.
    #[inline]
    fn segment_cost(&self, a: P3, b: P3) -> f64 {
        self.cost.link_cost(self.world, a, b, 0.5 * self.res)
    }

    /// The exact margin of node `id` (clearance minus inflation), cached.
    fn node_margin(&self, id: u32, exact: &ObstacleSet) -> f64 {
        let cell = &self.margin[id as usize];
        let bits = cell.get();
        if bits != 0 {
            return f32::from_bits(bits) as f64;
        }
        let m = exact.clearance(self.point(id), 2.0 * self.half_diag);
        // Rounded down to f32, so the cached value stays a lower bound.
        let mut f = m as f32;
        if f as f64 > m {
            f -= f.abs() * f32::EPSILON + f32::MIN_POSITIVE;
        }
        cell.set(if f == 0.0 { (-0.0f32).to_bits() } else { f.to_bits() });
        f as f64
    }

    /// True when the straight segment between nodes `a` and `b` keeps the inflation.
    /// The cells it crosses are walked (Amanatides-Woo; at most `|b - a|_1 + 1` cells,
    /// all inside the box the two nodes span, so the padding is never crossed): all
    /// [`SAFE`] proves it clear, a [`BLOCKED`] cell or one wholly inside an inflated
    /// obstacle proves it blocked; otherwise the exact test decides.
    ///
    /// The walk starts at `b`: Lazy Theta* asks whether a node's assumed parent `a` sees
    /// it, where `a` sees a neighbour of `b`, so a blocking obstacle is nearer `b`.
    pub fn line_of_sight(&self, a: u32, b: u32) -> bool {
        match self.walk(b, a) {
            Walk::Clear => true,
            Walk::Blocked => false,
            Walk::Unsure(t0, t1) => match self.exact {
                Some(e) => {
                    // Only the part through the unsure cells (parameters of the walk from
                    // `b` to `a`): the rest is proven clear.
                    let (pb, pa) = (self.point(b), self.point(a));
                    e.segment_clear(crate::geom::lerp(pb, pa, t0), crate::geom::lerp(pb, pa, t1))
                }
                None => false,
            },
        }
    }

    /// Walks the cells the segment `a`-`b` crosses. A [`NEAR`] or [`OBSTACLE`] cell is
    /// judged by its node's exact margin `m` and the part of the segment inside it,
    /// whose points lie between `dmin` and `dmax` from the node (the clearance is
    /// 1-Lipschitz): clear when `m >= dmax`, blocked when `m + dmin < 0`, else unsure.
    fn walk(&self, a: u32, b: u32) -> Walk {
        let (ca, cb) = (self.coord(a), self.coord(b));
        let p = &self.lat.pdims;
        let stride = [1isize, p[0] as isize, (p[0] * p[1]) as isize];
        let mut id = a as isize;
        let mut step = [0isize; 3];
        let mut t_next = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        let mut n = 0usize;
        let mut dir = [0.0f64; 3];
        for k in 0..self.lat.dim {
            let d = cb[k] as f64 - ca[k] as f64;
            dir[k] = d;
            if d != 0.0 {
                step[k] = if d > 0.0 { stride[k] } else { -stride[k] };
                t_delta[k] = 1.0 / d.abs();
                t_next[k] = 0.5 / d.abs();
                n += d.abs() as usize;
            }
        }
        let dd = dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2];
        // The current cell's node relative to `a`, in cells.
        let mut rel = [0.0f64; 3];
        let mut t_in = 0.0f64;
        let mut unsure: Option<(f64, f64)> = None;
        for _ in 0..=n {
            let mut k = 0;
            for j in 1..self.lat.dim {
                if t_next[j] < t_next[k] {
                    k = j;
                }
            }
            let last = id == b as isize || t_next[k] > 1.0;
            match self.class[id as usize] {
                SAFE => {}
                BLOCKED => return Walk::Blocked,
                _ => {
                    let Some(e) = self.exact else { return Walk::Blocked };
                    let m = self.node_margin(id as u32, e) / self.res;
                    let t_out = t_next[k].min(1.0);
                    // Squared distances from the node to points of the segment.
                    let off2 = |t: f64| {
                        let v = [t * dir[0] - rel[0], t * dir[1] - rel[1], t * dir[2] - rel[2]];
                        v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
                    };
                    if m < 0.0 || m * m < off2(t_in).max(off2(t_out)) {
                        let tc = if dd > 0.0 {
                            ((rel[0] * dir[0] + rel[1] * dir[1] + rel[2] * dir[2]) / dd).clamp(t_in, t_out)
                        } else {
                            t_in
                        };
                        if m < 0.0 && off2(tc) < m * m {
                            return Walk::Blocked;
                        }
                        unsure = Some(match unsure {
                            None => (t_in, t_out),
                            Some((t0, _)) => (t0, t_out),
                        });
                    }
                }
            }
            if last {
                break;
            }
            id += step[k];
            rel[k] += dir[k].signum();
            t_in = t_next[k];
            t_next[k] += t_delta[k];
        }
        match unsure {
            Some((t0, t1)) => Walk::Unsure(t0, t1),
            None => Walk::Clear,
        }
    }
}

/// What walking a segment's cells proves.
enum Walk {
    Clear,
    Blocked,
    /// Proven clear outside the parameter interval `[t0, t1]` of the segment.
    Unsure(f64, f64),
}

impl Graph for ThetaGraph<'_> {
    const ANY_ANGLE: bool = true;

    fn num_nodes(&self) -> usize {
        self.class.len()
    }

    /// The fuel of the straight line to the goal, climb and descent included: any path
    /// climbs at least the height it must gain (consistent: each term obeys the
    /// triangle inequality of its edge-cost term).
    fn heuristic(&self, node: u32) -> f64 {
        let p = self.point(node);
        self.h_scale * dist(p, self.goal_p) + self.cost.w_fuel * self.cost.vertical_fuel(self.goal_p[2] - p[2])
    }

    fn is_goal(&self, node: u32) -> bool {
        node == self.goal
    }

    fn successors<F: FnMut(u32, f64)>(&self, node: u32, mut visit: F) {
        let mut mask = 0u32;
        for &(bit, off) in &self.lat.block_off {
            mask |= u32::from(self.class[(node as isize + off) as usize] >= self.node_min) << bit;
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

    #[inline]
    fn direct_cost(&self, from: u32, to: u32) -> f64 {
        if self.plain {
            self.cost.w_fuel * self.cost.segment_fuel(self.link_start(from), self.point(to))
        } else {
            self.links.get(from, to, |from, to| self.segment_cost(self.link_start(from), self.point(to)))
        }
    }

    /// Plain costs: [`CostModel::plain_link_below`].
    #[inline]
    fn direct_cost_below(&self, from: u32, to: u32, limit: f64) -> Option<f64> {
        if !self.plain {
            let c = self.direct_cost(from, to);
            return (c < limit).then_some(c);
        }
        self.cost.plain_link_below(self.link_start(from), self.point(to), limit)
    }

    fn visible(&self, from: u32, to: u32) -> bool {
        let (a, b) = (self.coord(from), self.coord(to));
        if (0..3).all(|k| a[k].abs_diff(b[k]) <= 1) {
            // Grid neighbours: checked by `successors` (corner rule included) on the grid
            // alone; tested exactly otherwise, unless both ends are certified (a link no
            // longer than a cell diagonal keeps the inflation then).
            return match self.exact {
                None => true,
                Some(_) if self.class[from as usize] == SAFE && self.class[to as usize] == SAFE => true,
                Some(e) => {
                    let l = self.res * ((0..3).map(|k| a[k].abs_diff(b[k]).pow(2)).sum::<usize>() as f64).sqrt();
                    self.node_margin(from, e) + self.node_margin(to, e) >= l
                        || e.segment_clear(self.point(from), self.point(to))
                }
            };
        }
        self.line_of_sight(from, to)
    }
}

/// `exact_links`: links verified by the exact segment test on nodes at the plain
/// inflation (false: every link on the certified grid).
pub const EXACT_LINKS: ParamSpec = ParamSpec {
    name: "exact_links",
    aliases: &[],
    kind: ParamKind::Flag { default: true },
    unit: "",
    doc: "analytic worlds: nodes at the plain inflation, every link verified exactly (false: the certified grid only)",
};

/// Theta*'s parameters.
pub const PARAMS: &[ParamSpec] = &[HEURISTIC_WEIGHT, EXACT_LINKS, GRID];

/// Plans `scn` with Theta*.
pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    super::finish_stop("theta_star", scn, cfg, plan_within(scn, cfg, &cfg.limits()?))
}

/// As [`plan`], within `limits`: the deadline covers the whole plan, rasterising
/// included; the memory budget the grids.
pub fn plan_within(scn: &Scenario, cfg: &PlannerConfig, limits: &Limits) -> Result<Plan, Stop> {
    let mut r = ParamReader::new(&cfg.params);
    let heuristic_weight = r.number(&HEURISTIC_WEIGHT)?;
    let exact_links = r.flag(&EXACT_LINKS)?;
    let grid_choice = GridChoice::read(&mut r)?;
    r.finish()?;
    if use_sparse(scn, grid_choice)? {
        let opts = SparseOptions { corner_cutting: false, allow_diagonal: true };
        return sparse_lattice::plan_within("theta_star", scn, cfg, limits, true, heuristic_weight, opts);
    }
    let deadline = limits.deadline;
    let inflation = scn.uav.inflation();
    let gi = grid_inflation(&scn.world, inflation, false);
    let mut grid = planning_grid_within(&scn.world, gi, limits)?;
    block_outside_band_until(&mut grid, scn, &deadline)?;
    let obstacles = ObstacleSet::from_world_within(&scn.world, inflation, limits)?;
    // Analytic shapes only (a voxel map's distance field is interpolated, not exact):
    // the nodes free at the plain inflation, links tested exactly.
    let plain = if exact_links && scn.world.map.is_none() && !scn.world.obstacles.is_empty() && gi > inflation {
        let mut p = Grid::rasterise_within(&scn.world, inflation, limits)?;
        block_outside_band_until(&mut p, scn, &deadline)?;
        Some(p)
    } else {
        None
    };
    let nodes = plain.as_ref().unwrap_or(&grid);
    let mut plan = Plan::new("theta_star", scn.world.dim, Status::Infeasible);
    let (Some(s), Some(g)) = (connect_node(nodes, &obstacles, scn.start), connect_node(nodes, &obstacles, scn.goal))
    else {
        let mut e = Event::new(0, EventKind::NoPath);
        let infl = if plain.is_some() { inflation } else { gi };
        e.detail = Some(format!("no free grid node (inflated by {infl:.3} m) connects to the start or the goal"));
        plan.events.push(e);
        return Ok(plan);
    };
    let band = |c: [usize; 3]| scn.altitude_ok(grid.point(c));
    let mut margins = vec![0u32; if plain.is_some() { ThetaGraph::node_count(&grid) } else { 0 }];
    let graph = match &plain {
        Some(p) => {
            let links = ExactLinks {
                plain: p,
                obstacles: &obstacles,
                in_band: if scn.has_altitude_band() { Some(&band) } else { None },
                margins: Cell::from_mut(&mut margins[..]).as_slice_of_cells(),
            };
            ThetaGraph::build(&grid, Some(links), &scn.world, scn.cost, g, &deadline)?
        }
        None => ThetaGraph::build(&grid, None, &scn.world, scn.cost, g, &deadline)?,
    };
    deadline.check("building the search graph")?;
    let limits = SearchLimits { heuristic_weight, max_expansions: cfg.max_expansions, deadline };
    let t = std::time::Instant::now();
    let found = AStar::with_nodes(graph.num_nodes()).run(&graph, graph.id(s), &limits)?;
    plan.stats.search_time_s = t.elapsed().as_secs_f64();
    plan.stats.expansions = found.expansions;
    plan.status = Status::from_search(found.status);
    if found.status == SearchStatus::NoPath {
        let mut e = Event::new(found.expansions, EventKind::NoPath);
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The grid walk with its exact fallback decides line of sight as the exact segment
    /// test does, between any two nodes of the graph.
    #[test]
    fn line_of_sight_is_the_exact_segment_test() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-3d.toml");
        let mut scn = Scenario::load(&path).unwrap();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let (mut clear, mut blocked) = (0, 0);
        for seed in [1, 4] {
            scn.reseed(seed).unwrap();
            let infl = scn.uav.inflation();
            let safe = Grid::rasterise(&scn.world, certified_inflation(infl, scn.world.resolution, 3)).unwrap();
            let plain = Grid::rasterise(&scn.world, infl).unwrap();
            let obs = ObstacleSet::from_world(&scn.world, infl).unwrap();
            let mut margins = vec![0u32; ThetaGraph::node_count(&safe)];
            let links = ExactLinks {
                plain: &plain,
                obstacles: &obs,
                in_band: None,
                margins: Cell::from_mut(&mut margins[..]).as_slice_of_cells(),
            };
            let g = ThetaGraph::exact(&safe, links, &scn.world, scn.cost, [0, 0, 0]);
            let s = safe.size;
            let node = |rng: &mut rand_pcg::Pcg64| loop {
                let c = [rng.random_range(0..s[0]), rng.random_range(0..s[1]), rng.random_range(0..12)];
                if !plain.blocked[plain.index(c)] {
                    return c;
                }
            };
            for _ in 0..20_000 {
                let (a, b) = (node(&mut rng), node(&mut rng));
                let want = obs.segment_clear(safe.point(a), safe.point(b));
                let got = g.line_of_sight(g.id(a), g.id(b));
                assert_eq!(got, want, "seed {seed}: {a:?} -> {b:?}");
                if want {
                    clear += 1;
                } else {
                    blocked += 1;
                }
            }
        }
        assert!(clear > 2000 && blocked > 2000, "{clear} clear, {blocked} blocked");
    }
}
