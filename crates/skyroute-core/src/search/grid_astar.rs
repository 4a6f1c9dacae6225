//! Grid A*: the engine on the [`GridMap`] lattice, 8-connected in 2D and 26-connected in
//! 3D, with move lengths `1, sqrt2, sqrt3` (times the resolution), the octile heuristic,
//! an optional heuristic weight and the corner rule (MovingAI's no-corner-cutting, or
//! corner cutting allowed). Edge costs are pluggable ([`GridCosts`]): pure length here,
//! the mission's costs in [`crate::cost_edges`]. [`grid_astar`] searches a [`Grid`]
//! once; a [`GridMap`] prepares a grid for many queries.

use super::engine::{AStar, SearchLimits, SearchStatus};
use super::graph::{Graph, NO_HINT, NO_PARENT};
use super::lattice::{GridMap, Lattice, SQRT2, SQRT3};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::termination::Deadline;

/// Options of a grid search (the keyword arguments of `skyroute.astar`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSearchOptions {
    /// `false` (default): MovingAI's rule, a diagonal move needs every cell of the box it
    /// spans free. `true`: a diagonal move needs only its target cell free.
    pub corner_cutting: bool,
    /// `f = g + heuristic_weight * h`; >= 1 (default 1: optimal paths).
    pub heuristic_weight: f64,
    /// Expansion budget (`None`: unlimited).
    pub max_expansions: Option<u64>,
    /// Wall-clock deadline in seconds (`None`: none); must be > 0.
    pub deadline_s: Option<f64>,
    /// A deadline already running (a planner's run), which bounds the search instead of
    /// `deadline_s` counted from the search's start (so the time spent before it counts).
    pub until: Option<Deadline>,
}

impl Default for GridSearchOptions {
    fn default() -> Self {
        GridSearchOptions {
            corner_cutting: false,
            heuristic_weight: 1.0,
            max_expansions: None,
            deadline_s: None,
            until: None,
        }
    }
}

impl GridSearchOptions {
    /// Checks the weight and the deadline, naming the field.
    pub fn validate(&self) -> Result<()> {
        let w = self.heuristic_weight;
        if !(w.is_finite() && w >= 1.0) {
            return Err(Error::invalid("heuristic_weight", w, "must be a finite number >= 1"));
        }
        if let Some(d) = self.deadline_s {
            if !(d.is_finite() && d > 0.0) {
                return Err(Error::invalid("deadline_s", d, "must be a finite number > 0"));
            }
        }
        Ok(())
    }

    pub(super) fn limits(&self) -> SearchLimits {
        SearchLimits {
            heuristic_weight: self.heuristic_weight,
            max_expansions: self.max_expansions,
            deadline: self.until.unwrap_or_else(|| Deadline::from_secs(self.deadline_s)),
        }
    }
}

/// A grid path: node coordinates (start first), its cost and the search's statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// How the search ended.
    pub status: SearchStatus,
    /// Found: start to goal. Otherwise the partial path towards the goal (see
    /// [`SearchResult::path`](crate::search::SearchResult::path)).
    pub nodes: Vec<[usize; 3]>,
    /// Path cost: its length in metres (`cells * resolution`) in pure-length mode.
    pub cost: f64,
    /// Nodes expanded (jump points for JPS).
    pub expansions: u64,
}

/// Reusable search buffers for grid searches (one per thread; reuse it across queries).
#[derive(Debug, Default)]
pub struct GridSearch {
    pub(super) astar: AStar,
}

impl GridSearch {
    /// Empty buffers; they grow to the largest map searched.
    pub fn new() -> Self {
        Self::default()
    }

    /// Buffers sized for searches on `map`, allocated zeroed: the memory pages are only
    /// touched where a search goes, so a local search on a large map (the hybrid's
    /// escapes and replans on a MovingAI map) does not pay for initialising every node.
    /// Unseen nodes' `g` and parent are never read (the generation stamp says what is
    /// seen), so zero is as good as any value.
    pub fn for_map(map: &GridMap) -> Self {
        GridSearch { astar: AStar::with_nodes(map.node_count()) }
    }
}

/// The cost of one grid edge, `from -> to` by move `mv` (an index into the lattice's
/// moves).
pub trait EdgeCost {
    /// The edge's cost (>= 0).
    fn cost(&self, map: &GridMap, from: u32, to: u32, mv: usize) -> f64;
}

/// The octile distance in cells, times `res * per_m`, plus `up` per cell climbed and
/// `down` per cell descended to the goal (with the net height difference: a lower bound
/// of every path's fuel, admissible and consistent).
#[derive(Debug, Clone, Copy)]
pub struct HeuristicScale {
    /// Cost per metre of octile distance.
    pub per_m: f64,
    /// The grid's resolution, metres.
    pub res: f64,
    /// Cost per cell of net climb.
    pub up: f64,
    /// Cost per cell of net descent.
    pub down: f64,
}

impl HeuristicScale {
    /// The octile length in metres.
    pub fn length(map: &GridMap) -> Self {
        HeuristicScale { per_m: 1.0, res: map.resolution, up: 0.0, down: 0.0 }
    }
}

/// What the edges of a grid search cost: the per-query [`EdgeCost`] and the matching
/// heuristic.
pub trait GridCosts {
    /// The edge costs of one query.
    type Edge<'b>: EdgeCost
    where
        Self: 'b;
    /// Checks that these costs fit `map` (an error names the field).
    fn check(&self, _map: &GridMap) -> Result<()> {
        Ok(())
    }
    /// The edge costs of a query on `map`.
    fn edge<'b>(&'b self, map: &GridMap) -> Self::Edge<'b>;
    /// The heuristic's scale on `map` (admissible and consistent for these costs).
    fn heuristic(&self, map: &GridMap) -> HeuristicScale;
}

/// Pure length: 1, sqrt2, sqrt3 times the resolution.
#[derive(Debug, Clone, Copy, Default)]
pub struct LengthCost;

impl EdgeCost for LengthCost {
    #[inline(always)]
    fn cost(&self, map: &GridMap, _from: u32, _to: u32, mv: usize) -> f64 {
        map.move_len[mv]
    }
}

impl GridCosts for LengthCost {
    type Edge<'b> = LengthCost;
    fn edge(&self, _map: &GridMap) -> LengthCost {
        LengthCost
    }
    fn heuristic(&self, map: &GridMap) -> HeuristicScale {
        HeuristicScale::length(map)
    }
}

/// One allowed move of a query, with all it needs in one record: the neighbourhood
/// bits it needs free, its id offset, its index (for the edge cost) and its packed
/// coordinate delta.
#[derive(Debug, Clone, Copy, Default)]
struct Move {
    need: u32,
    mv: u32,
    off: isize,
    pack: u64,
}

struct GridGraph<'m, E> {
    map: &'m GridMap,
    /// The query's moves (the first `n_moves`), in the lattice's order.
    moves: [Move; 26],
    n_moves: usize,
    /// Successors carry their packed coordinates ([`Lattice::move_pack`] is `Some`).
    packs: bool,
    goal: u32,
    goal_c: [i32; 3],
    edge: E,
    /// `per_m * res`: the octile term's factor.
    scale: f64,
    /// The heuristic has a climb or descent term.
    climbs: bool,
    h: HeuristicScale,
}

impl<'m, E: EdgeCost> GridGraph<'m, E> {
    fn new(map: &'m GridMap, need: &[u32], goal: u32, edge: E, h: HeuristicScale) -> Self {
        let lat = &map.lat;
        let mut moves = [Move::default(); 26];
        for (k, m) in moves.iter_mut().enumerate().take(need.len()) {
            let pack = lat.move_pack.as_ref().map_or(0, |p| p[k]);
            *m = Move { need: need[k], mv: k as u32, off: lat.move_off[k], pack };
        }
        GridGraph {
            map,
            moves,
            n_moves: need.len(),
            packs: lat.move_pack.is_some(),
            goal,
            goal_c: map.icoord(goal),
            edge,
            scale: h.per_m * h.res,
            climbs: h.up != 0.0 || h.down != 0.0,
            h,
        }
    }

    /// The heuristic at padded coordinates `c`.
    #[inline(always)]
    fn heuristic_at(&self, c: [i32; 3]) -> f64 {
        let mut d = [(c[0] - self.goal_c[0]).abs(), (c[1] - self.goal_c[1]).abs(), (c[2] - self.goal_c[2]).abs()];
        if d[0] < d[1] {
            d.swap(0, 1);
        }
        if d[1] < d[2] {
            d.swap(1, 2);
        }
        if d[0] < d[1] {
            d.swap(0, 1);
        }
        let (a, b, cc) = (d[0] as f64, d[1] as f64, d[2] as f64);
        let oct = (a - b) + SQRT2 * (b - cc) + SQRT3 * cc;
        if !self.climbs {
            return self.scale * oct;
        }
        let dz = (self.goal_c[2] - c[2]) as f64;
        self.scale * oct + self.h.up * dz.max(0.0) + self.h.down * (-dz).max(0.0)
    }
}

impl<E: EdgeCost> Graph for GridGraph<'_, E> {
    fn num_nodes(&self) -> usize {
        self.map.node_count()
    }

    #[inline]
    fn heuristic(&self, node: u32) -> f64 {
        self.heuristic_at(self.map.icoord(node))
    }

    #[inline]
    fn is_goal(&self, node: u32) -> bool {
        node == self.goal
    }

    #[inline]
    fn successors<F: FnMut(u32, f64)>(&self, node: u32, mut visit: F) {
        self.successors_hinted(node, NO_PARENT, |s, c, _| visit(s, c))
    }

    /// The hint is the successor's packed coordinates (the node's plus the move's delta):
    /// the heuristic then needs no division.
    #[inline]
    fn successors_hinted<F: FnMut(u32, f64, u64)>(&self, node: u32, _parent: u32, mut visit: F) {
        let free = self.map.free_bits(node);
        let base = if self.packs { Lattice::pack(self.map.icoord(node)) } else { NO_HINT };
        for m in &self.moves[..self.n_moves] {
            if free & m.need == m.need {
                let to = (node as isize + m.off) as u32;
                let hint = if self.packs { base.wrapping_add(m.pack) } else { NO_HINT };
                visit(to, self.edge.cost(self.map, node, to, m.mv as usize), hint);
            }
        }
    }

    #[inline]
    fn heuristic_hinted(&self, node: u32, hint: u64) -> f64 {
        if hint == NO_HINT {
            self.heuristic(node)
        } else {
            self.heuristic_at(Lattice::unpack(hint))
        }
    }
}

impl GridMap {
    /// Pure-length A* from `start` to `goal` (grid coordinates; `z = 0` in 2D).
    pub fn astar(
        &self,
        start: [usize; 3],
        goal: [usize; 3],
        opts: &GridSearchOptions,
        search: &mut GridSearch,
    ) -> Result<GridPath> {
        self.astar_with(start, goal, opts, &LengthCost, search)
    }

    /// A* from `start` to `goal` with the edge costs of `cost`.
    pub fn astar_with<C: GridCosts>(
        &self,
        start: [usize; 3],
        goal: [usize; 3],
        opts: &GridSearchOptions,
        cost: &C,
        search: &mut GridSearch,
    ) -> Result<GridPath> {
        self.astar_moves(start, goal, opts, true, cost, search)
    }

    /// A* from `start` to `goal` with the edge costs of `cost`; `allow_diagonal = false`
    /// restricts the moves to the 4 (2D) or 6 (3D) axis neighbours.
    pub fn astar_moves<C: GridCosts>(
        &self,
        start: [usize; 3],
        goal: [usize; 3],
        opts: &GridSearchOptions,
        allow_diagonal: bool,
        cost: &C,
        search: &mut GridSearch,
    ) -> Result<GridPath> {
        opts.validate()?;
        let s = self.endpoint("start", start)?;
        let g = self.endpoint("goal", goal)?;
        let limits = opts.limits();
        let need = match (allow_diagonal, opts.corner_cutting) {
            (false, _) => &self.lat.need_axis,
            (true, true) => &self.lat.need_target,
            (true, false) => &self.lat.need_box,
        };
        cost.check(self)?;
        let graph = GridGraph::new(self, need, g, cost.edge(self), cost.heuristic(self));
        let r = search.astar.run(&graph, s, &limits)?;
        Ok(GridPath {
            status: r.status,
            nodes: r.path.iter().map(|&id| self.coord(id)).collect(),
            cost: r.cost,
            expansions: r.expansions,
        })
    }
}

/// Grid A* between two nodes of `grid` (coordinates `[x, y, z]`, `z = 0` in 2D), with
/// pure-length edge costs (1, sqrt2, sqrt3 times the resolution), the octile heuristic
/// and the options' corner rule, weight and budgets. `search` holds the buffers; reuse it.
/// For many queries on one grid, build a [`GridMap`] once and call [`GridMap::astar`].
///
/// Errors name the field: `start` / `goal` outside the grid or on a blocked cell,
/// `heuristic_weight` below 1 or not finite, `deadline_s` not > 0. "No path" and budget
/// hits are statuses, not errors.
///
/// ```
/// use skyroute_core::search::{grid_astar, GridSearch, GridSearchOptions, SearchStatus};
/// use skyroute_core::grid::Grid;
/// // A 5x5 map with a wall at x = 2 from y = 0 to y = 3; the gap is at y = 4.
/// let mut g = Grid::new(2, [5, 5, 1], [0.0; 3], 1.0);
/// for y in 0..4 {
///     let i = g.index([2, y, 0]);
///     g.blocked[i] = true;
/// }
/// let mut search = GridSearch::new();
/// let p = grid_astar(&g, [0, 0, 0], [4, 0, 0], &GridSearchOptions::default(), &mut search).unwrap();
/// assert_eq!(p.status, SearchStatus::Found);
/// assert_eq!(p.nodes.first(), Some(&[0, 0, 0]));
/// assert_eq!(p.nodes.last(), Some(&[4, 0, 0]));
/// assert!((p.cost - (8.0 + 2.0 * 2f64.sqrt())).abs() < 1e-12);
/// // Corner cutting lets the path slip diagonally past the wall's end.
/// let cut = GridSearchOptions { corner_cutting: true, ..Default::default() };
/// let q = grid_astar(&g, [0, 0, 0], [4, 0, 0], &cut, &mut search).unwrap();
/// assert!((q.cost - (4.0 + 4.0 * 2f64.sqrt())).abs() < 1e-12);
/// // A bad endpoint is an error naming the field.
/// let e = grid_astar(&g, [2, 0, 0], [4, 0, 0], &GridSearchOptions::default(), &mut search).unwrap_err();
/// assert_eq!(e.field(), "start");
/// ```
pub fn grid_astar(
    grid: &Grid,
    start: [usize; 3],
    goal: [usize; 3],
    opts: &GridSearchOptions,
    search: &mut GridSearch,
) -> Result<GridPath> {
    opts.validate()?;
    GridMap::new(grid)?.astar(start, goal, opts, search)
}
