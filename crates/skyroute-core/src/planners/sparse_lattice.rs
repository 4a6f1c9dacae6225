//! The sparse planning path of `astar` and `theta_star` (`grid = "sparse"`, or `"auto"`
//! on a large world): the same lattice as the dense grid (nodes at
//! `world.bounds.min + i * world.resolution`, 8- or 26-connected), never rasterised.
//! A node is evaluated the first time the search sees it, from the exact inflated shapes
//! ([`ObstacleSet`], through the one spatial index of shapes) and the altitude band over
//! the terrain, and
//! interned ([`NodeTable`]): memory and time follow the nodes the search touches, not the
//! world's volume.
//!
//! - `astar` ([`SparseGraph`] with `ANY = false`): a node is free when its exact
//!   clearance keeps the certified inflation (the UAV's plus half a cell diagonal,
//!   [`super::gridplan::certified_inflation`], as the dense grid rasterises it) and it is
//!   inside the band; a move needs every node of the box it spans free unless
//!   `corner_cutting`. Every edge between free nodes keeps the inflation (the clearance is
//!   1-Lipschitz), so the search is the dense grid's, node for node and cost for cost.
//!   Over a terrain an edge whose ends are near the band's floor is also checked over
//!   its whole length (`Scenario::segment_altitude_ok`).
//! - `theta_star` (`ANY = true`, Lazy Theta*): a node is free when it keeps the plain
//!   inflation; every link is verified before it is used, by the node margins where they
//!   prove it clear, else by the exact segment test ([`ObstacleSet::segment_clear`]) and the
//!   exact band test over the terrain. Long links walk only the index cells they cross.
//!
//! The engine is the one generic A* ([`AStar`]); the graph interns ids as it goes
//! ([`Graph::GROWS`]), so its buffers grow with the search. Budgets: `max_expansions`,
//! `deadline_s` (status `timeout` with the partial path to the expanded node nearest the
//! goal) and the memory budget, which caps the expansions at what the interned nodes may
//! hold (`max_memory_mb` then ends the search the same way).

use super::gridplan::certified_inflation;
use crate::cost::CostModel;
use crate::error::{Error, Result};
use crate::geom::{dist, polyline_length, P3};
use crate::params::HEURISTIC_WEIGHT;
use crate::plan::{Event, EventKind, Plan, Source, Status};
use crate::scenario::{PlannerConfig, Scenario};
use crate::search::lattice::{moves, nbit, Lattice};
use crate::search::sparse::{NodeTable, MAX_XY, MAX_Z};
use crate::search::{AStar, Graph, SearchLimits, SearchStatus};
use crate::shapes::Shape;
use crate::termination::{Deadline, Limits, Stop};
use crate::validity::ObstacleSet;
use std::cell::{Cell, RefCell};

/// Bytes a sparse search holds per interned node, about: the table (key, map slot), the
/// node's state, the engine's buffers (stamp, g, parent) and its open-list entries.
pub const SPARSE_BYTES_PER_NODE: u64 = 8 + 16 + 8 + 16 + 32;

/// A node's state, computed once: its exact margin (clearance minus the inflation,
/// capped) and its class.
#[derive(Debug, Clone, Copy)]
struct NodeState {
    margin: f32,
    class: u8,
}

/// Outside the lattice, the band, or an inflated obstacle (no node of the graph).
const BLOCKED: u8 = 0;
/// A node of the graph whose links are tested exactly.
const FREE: u8 = 1;
/// A node clear by the certified inflation: a link to a neighbour in this class keeps
/// the inflation.
const SAFE: u8 = 2;

/// How the search moves on the lattice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SparseOptions {
    /// A diagonal move needs only its target free (`astar`'s `corner_cutting`).
    pub corner_cutting: bool,
    /// Diagonal moves allowed (`astar`'s `allow_diagonal`).
    pub allow_diagonal: bool,
}

/// The world's lattice as a lazy search graph. `ANY`: Lazy Theta*'s any-angle links.
pub struct SparseGraph<'a, const ANY: bool> {
    scn: &'a Scenario,
    shapes: &'a ObstacleSet<'a>,
    cost: CostModel,
    dim: usize,
    origin: P3,
    res: f64,
    size: [u32; 3],
    table: RefCell<NodeTable>,
    state: RefCell<Vec<NodeState>>,
    /// Moves: offset, neighbourhood bit, the bits that must be free, the fuel-only cost.
    moves: Vec<([i32; 3], u32, u32, f64)>,
    /// The margin a node needs: 0 (`theta_star`) or half a cell diagonal (`astar`).
    need_margin: f64,
    half_diag: f64,
    /// The capped clearance a node's margin is computed to.
    cap: f64,
    band: bool,
    /// Over a terrain: the segment test of the band is needed.
    terrain: bool,
    /// `h_min` and the terrain's highest point: a segment whose lowest end is above
    /// `max_height + h_min` is in the band wherever it goes.
    floor_clear_z: f64,
    plain: bool,
    octile: bool,
    goal: u32,
    goal_p: P3,
    h_scale: f64,
    /// The last `from` of [`Graph::direct_cost`] and its point.
    from_cache: Cell<(u32, P3)>,
}

impl<'a, const ANY: bool> SparseGraph<'a, ANY> {
    /// The lazy graph of `scn`'s lattice, its obstacles in `shapes` (inflated by the
    /// UAV). Errors: a lattice too large for the packed node keys.
    pub fn new(scn: &'a Scenario, shapes: &'a ObstacleSet<'a>, opts: SparseOptions) -> Result<Self> {
        let w = &scn.world;
        let dim = w.dim;
        let res = w.resolution;
        let mut size = [1u32; 3];
        for (k, size_k) in size.iter_mut().enumerate().take(dim) {
            let [lo, hi] = w.bounds[k];
            let n = ((hi - lo) / res + 1e-9).floor() + 1.0;
            let max = if k == 2 { MAX_Z } else { MAX_XY };
            if n >= max as f64 {
                return Err(Error::invalid(
                    "world.resolution",
                    res,
                    format!("the sparse lattice allows at most {} nodes along axis {k}, this needs {n}", max - 1),
                ));
            }
            *size_k = n as u32;
        }
        let lat = Lattice::new(dim, [1, 1, 1]);
        let cost = scn.cost;
        let need = if opts.corner_cutting || ANY { &lat.need_target } else { &lat.need_box };
        let mv = moves(dim)
            .into_iter()
            .zip(need)
            .filter(|(d, _)| opts.allow_diagonal || ANY || d.iter().filter(|&&v| v != 0).count() == 1)
            .map(|(d, &need)| {
                let b = [d[0] as f64 * res, d[1] as f64 * res, d[2] as f64 * res];
                (d, nbit(d), need, cost.w_fuel * cost.segment_fuel([0.0; 3], b))
            })
            .collect();
        let half_diag = 0.5 * res * (dim as f64).sqrt();
        let need_margin = if ANY { 0.0 } else { certified_inflation(0.0, res, dim) };
        let plain = (cost.w_threat == 0.0 || w.threats.is_empty()) && cost.w_altitude == 0.0;
        let terrain = dim == 3 && w.terrain.is_some();
        let h_min = scn.constraints.h_min.unwrap_or(0.0);
        let floor_clear_z = match (&w.terrain, scn.constraints.h_max_agl) {
            (Some(t), None) => t.max_height + h_min + 1e-9,
            (Some(_), Some(_)) => f64::INFINITY,
            (None, _) => f64::NEG_INFINITY,
        };
        Ok(SparseGraph {
            scn,
            shapes,
            cost,
            dim,
            origin: [w.bounds[0][0], w.bounds[1][0], w.bounds[2][0]],
            res,
            size,
            table: RefCell::new(NodeTable::with_extent(size)),
            state: RefCell::new(Vec::new()),
            moves: mv,
            need_margin,
            half_diag,
            cap: 4.0 * half_diag,
            band: scn.has_altitude_band(),
            terrain,
            floor_clear_z,
            plain,
            octile: !ANY,
            goal: u32::MAX,
            goal_p: [0.0; 3],
            h_scale: cost.w_fuel * cost.fuel_per_m,
            from_cache: Cell::new((u32::MAX, [0.0; 3])),
        })
    }

    /// The point of lattice coordinates `c`.
    #[inline]
    fn at(&self, c: [u32; 3]) -> P3 {
        [
            self.origin[0] + c[0] as f64 * self.res,
            self.origin[1] + c[1] as f64 * self.res,
            self.origin[2] + c[2] as f64 * self.res,
        ]
    }

    /// The point of node `id`.
    #[inline]
    pub fn point(&self, id: u32) -> P3 {
        self.at(self.table.borrow().coord(id))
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

    /// How many nodes the search has touched (interned).
    pub fn nodes_touched(&self) -> usize {
        self.table.borrow().len()
    }

    /// The id of lattice node `c`, evaluated on first sight.
    fn node(&self, c: [u32; 3]) -> (u32, NodeState) {
        let (id, new) = self.table.borrow_mut().intern(c);
        if new {
            let s = self.evaluate(self.at(c));
            self.state.borrow_mut().push(s);
            (id, s)
        } else {
            (id, self.state.borrow()[id as usize])
        }
    }

    /// The state of a node at `p`: in the band, its margin from the index.
    fn evaluate(&self, p: P3) -> NodeState {
        if self.band && !self.scn.altitude_ok(p) {
            return NodeState { margin: -1.0, class: BLOCKED };
        }
        let m = self.shapes.clearance(p, self.cap);
        // Rounded down to f32, so the stored value stays a lower bound.
        let mut f = m as f32;
        if f as f64 > m {
            f -= f.abs() * f32::EPSILON + f32::MIN_POSITIVE;
        }
        let class = if m < self.need_margin {
            BLOCKED
        } else if m >= self.half_diag {
            SAFE
        } else {
            FREE
        };
        NodeState { margin: f, class }
    }

    /// True when the band holds along the whole segment `a`-`b` between two nodes in it
    /// (flat limits: the ends decide; over a terrain the exact test, unless the segment
    /// stays above the highest ground plus `h_min`).
    #[inline]
    fn band_ok(&self, a: P3, b: P3) -> bool {
        !self.terrain || a[2].min(b[2]) >= self.floor_clear_z || self.scn.segment_altitude_ok(a, b)
    }

    /// Makes the lattice node nearest `p` whose straight connection to `p` is valid the
    /// goal (searched in growing rings up to 3 cells); false when none is.
    pub fn set_goal(&mut self, p: P3) -> bool {
        match self.connect(p) {
            Some(id) => {
                self.goal = id;
                self.goal_p = self.point(id);
                true
            }
            None => false,
        }
    }

    /// The free node nearest `p` whose straight connection to `p` is valid (searched in
    /// growing rings up to 3 cells, as [`super::gridplan::connect_node`]).
    pub fn connect(&self, p: P3) -> Option<u32> {
        let mut best: Option<(f64, [u32; 3])> = None;
        for ring in 1..=3i64 {
            let mut lo = [0u32; 3];
            let mut hi = [0u32; 3];
            for k in 0..self.dim {
                let f = (p[k] - self.origin[k]) / self.res;
                let a = (f - ring as f64).ceil().max(0.0);
                let b = (f + ring as f64).floor().min(self.size[k] as f64 - 1.0);
                if a > b {
                    return None;
                }
                (lo[k], hi[k]) = (a as u32, b as u32);
            }
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        let c = [x, y, z];
                        let q = self.at(c);
                        let d = dist(p, q);
                        if best.is_some_and(|(bd, _)| bd <= d) {
                            continue;
                        }
                        let (_, s) = self.node(c);
                        if s.class == BLOCKED {
                            continue;
                        }
                        if d < 1e-12 || (self.shapes.segment_clear(p, q) && self.band_ok(p, q)) {
                            best = Some((d, c));
                        }
                    }
                }
            }
            if let Some((_, c)) = best {
                return Some(self.node(c).0);
            }
        }
        None
    }

    /// The mission cost of the straight segment between two points.
    #[inline]
    fn segment_cost(&self, a: P3, b: P3) -> f64 {
        self.cost.link_cost(&self.scn.world, a, b, 0.5 * self.res)
    }

    /// True when the straight link between nodes `a` and `b` keeps the inflation and
    /// the band over its whole length.
    fn link_clear(&self, a: u32, b: u32) -> bool {
        let (ca, cb, sa, sb) = {
            let t = self.table.borrow();
            let st = self.state.borrow();
            (t.coord(a), t.coord(b), st[a as usize], st[b as usize])
        };
        let (pa, pb) = (self.at(ca), self.at(cb));
        if !self.band_ok(pa, pb) {
            return false;
        }
        let l = dist(pa, pb);
        // The clearance is 1-Lipschitz: end margins that sum to the length prove it.
        if sa.margin as f64 + sb.margin as f64 >= l {
            return true;
        }
        self.shapes.segment_clear(pa, pb)
    }
}

impl<const ANY: bool> SparseGraph<'_, ANY> {
    /// True when the straight segment between two points of the lattice's box keeps the
    /// inflation and the band (both ends in the band).
    fn segment_ok(&self, a: P3, b: P3) -> bool {
        self.band_ok(a, b) && self.shapes.segment_clear(a, b)
    }

    /// Pulls an any-angle path taut (the last, exact step of sparse Theta*): each interior
    /// vertex moves towards the nearest point of the chord between its neighbours, by the
    /// largest step of 1, 1/2, ..., 1/64 of the way that lowers the two legs' mission
    /// cost and keeps both legs valid by the exact tests; a vertex that reaches the chord
    /// is dropped. Sweeps repeat until one gains less than 1e-7 of the cost (at most 16),
    /// or the deadline passes. The lattice leaves a vertex up to half a cell off the
    /// tangent of the corner it turns round; this takes most of that back.
    fn tighten(&self, pts: &mut Vec<P3>, deadline: &Deadline) {
        for _ in 0..16 {
            if pts.len() < 3 || deadline.passed() {
                return;
            }
            let total: f64 = pts.windows(2).map(|w| self.segment_cost(w[0], w[1])).sum();
            let mut gain = 0.0;
            let mut i = 1;
            while i + 1 < pts.len() {
                let (a, v, b) = (pts[i - 1], pts[i], pts[i + 1]);
                let m = crate::geom::lerp(a, b, crate::geom::segment_param(v, a, b));
                let old = self.segment_cost(a, v) + self.segment_cost(v, b);
                let mut moved = false;
                if dist(v, m) > 1e-9 {
                    let mut t = 1.0;
                    for _ in 0..7 {
                        let q = if t == 1.0 { m } else { crate::geom::lerp(v, m, t) };
                        let new = self.segment_cost(a, q) + self.segment_cost(q, b);
                        if new < old - 1e-12 * old && self.segment_ok(a, q) && self.segment_ok(q, b) {
                            gain += old - new;
                            pts[i] = q;
                            moved = t == 1.0;
                            break;
                        }
                        t *= 0.5;
                    }
                } else {
                    moved = true;
                }
                if moved && self.segment_ok(a, b) {
                    // On the chord (or as good as): the vertex goes.
                    let removed = [a, pts[i], b];
                    let keep = self.segment_cost(removed[0], removed[1]) + self.segment_cost(removed[1], removed[2]);
                    if self.segment_cost(a, b) <= keep + 1e-12 * keep {
                        pts.remove(i);
                        continue;
                    }
                }
                i += 1;
            }
            if gain < 1e-7 * total {
                return;
            }
        }
    }
}

impl<const ANY: bool> Graph for SparseGraph<'_, ANY> {
    const ANY_ANGLE: bool = ANY;
    const GROWS: bool = true;

    fn num_nodes(&self) -> usize {
        self.table.borrow().len()
    }

    /// The fuel of the straight (Theta*) or octile (A*) distance to the goal, with the
    /// climb and descent fuel of the net height difference: admissible and consistent.
    fn heuristic(&self, node: u32) -> f64 {
        let p = self.point(node);
        let d = if self.octile {
            let mut v = [(p[0] - self.goal_p[0]).abs(), (p[1] - self.goal_p[1]).abs(), (p[2] - self.goal_p[2]).abs()];
            v.sort_by(|a, b| b.total_cmp(a));
            if self.moves.len() <= 6 {
                v[0] + v[1] + v[2]
            } else {
                (v[0] - v[1]) + std::f64::consts::SQRT_2 * (v[1] - v[2]) + crate::search::lattice::SQRT3 * v[2]
            }
        } else {
            dist(p, self.goal_p)
        };
        // The octile length may round a few ulps above the true path length: shaved so
        // the estimate stays below the cost.
        self.h_scale * d * (1.0 - 1e-12) + self.cost.w_fuel * self.cost.vertical_fuel(self.goal_p[2] - p[2])
    }

    fn is_goal(&self, node: u32) -> bool {
        node == self.goal
    }

    fn successors<F: FnMut(u32, f64)>(&self, node: u32, mut visit: F) {
        let mut table = self.table.borrow_mut();
        let mut state = self.state.borrow_mut();
        let c = table.coord(node);
        let mut ids = [(0u32, 0u8); 26];
        let mut mask = 0u32;
        for (k, &(d, bit, _, _)) in self.moves.iter().enumerate() {
            let mut n = [0u32; 3];
            let mut inside = true;
            for a in 0..3 {
                let v = c[a] as i64 + d[a] as i64;
                inside &= v >= 0 && v < self.size[a] as i64;
                n[a] = v.max(0) as u32;
            }
            if !inside {
                continue;
            }
            let (id, new) = table.intern(n);
            let s = if new {
                let s = self.evaluate(self.at(n));
                state.push(s);
                s
            } else {
                state[id as usize]
            };
            ids[k] = (id, s.class);
            if s.class != BLOCKED {
                mask |= 1 << bit;
            }
        }
        drop((table, state));
        let p = self.at(c);
        let check_band = self.terrain && !ANY && p[2] < self.floor_clear_z;
        for (k, &(d, _, need, fuel)) in self.moves.iter().enumerate() {
            if mask & need != need {
                continue;
            }
            let (id, _) = ids[k];
            let q = [p[0] + d[0] as f64 * self.res, p[1] + d[1] as f64 * self.res, p[2] + d[2] as f64 * self.res];
            if check_band && !self.band_ok(p, q) {
                continue;
            }
            let cost = if self.plain { fuel } else { self.segment_cost(p, q) };
            visit(id, cost);
        }
    }

    #[inline]
    fn direct_cost(&self, from: u32, to: u32) -> f64 {
        let (a, b) = (self.link_start(from), self.point(to));
        self.segment_cost(a, b)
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
        self.link_clear(from, to)
    }
}

/// The heuristic weight of a sparse search when `heuristic_weight` is not given: 1.01.
/// An optimal search (weight 1) expands every node whose `g + h` is below the path's
/// cost, an ellipsoid around the straight line as wide as the detours the buildings
/// force (a 0.2 % detour over 28 km is a band 900 m wide: tens of millions of nodes);
/// weighted A* expands a tube around the path instead, and its cost is within the weight
/// of the lattice's optimum (Pohl 1970): in practice within 0.2 % on the benchmark
/// cities (`docs/scale.md`). Give `heuristic_weight = 1` for the optimum.
pub const SPARSE_HEURISTIC_WEIGHT: f64 = 1.01;

/// Plans `scn` on the sparse lattice: `any_angle` selects Lazy Theta* (`theta_star`),
/// else A* with `opts` (`astar`). `heuristic_weight` as the dense planners read it, used
/// when `cfg` gives it, else [`SPARSE_HEURISTIC_WEIGHT`].
pub fn plan_within(
    name: &str,
    scn: &Scenario,
    cfg: &PlannerConfig,
    limits: &Limits,
    any_angle: bool,
    heuristic_weight: f64,
    opts: SparseOptions,
) -> Result<Plan, Stop> {
    if scn.world.map.is_some() {
        return Err(Error::param("grid", "sparse", "needs an analytic world (this one has a voxel map)").into());
    }
    let heuristic_weight =
        if cfg.params.contains_key(HEURISTIC_WEIGHT.name) { heuristic_weight } else { SPARSE_HEURISTIC_WEIGHT };
    let deadline = limits.deadline;
    let inflation = scn.uav.inflation();
    let distinct = scn.world.distinct_obstacles_until(&deadline)?;
    let refs: Vec<&Shape> = distinct.iter().map(|&i| &scn.world.obstacles[i]).collect();
    let shapes = ObstacleSet::of_shapes_until(&refs, scn.world.dim, inflation, &deadline)?;
    deadline.check("building the obstacle index")?;
    if any_angle {
        let g = SparseGraph::<true>::new(scn, &shapes, opts)?;
        search(name, scn, cfg, limits, g, heuristic_weight, Source::ThetaStar)
    } else {
        let g = SparseGraph::<false>::new(scn, &shapes, opts)?;
        search(name, scn, cfg, limits, g, heuristic_weight, Source::Astar)
    }
}

fn search<const ANY: bool>(
    name: &str,
    scn: &Scenario,
    cfg: &PlannerConfig,
    limits: &Limits,
    mut graph: SparseGraph<'_, ANY>,
    heuristic_weight: f64,
    source: Source,
) -> Result<Plan, Stop> {
    let deadline = limits.deadline;
    let mut plan = Plan::new(name, scn.world.dim, Status::Infeasible);
    let start = graph.connect(scn.start);
    let (Some(s), true) = (start, graph.set_goal(scn.goal)) else {
        let mut e = Event::new(0, EventKind::NoPath);
        e.detail = Some("no free node of the sparse lattice connects to the start or the goal".into());
        plan.events.push(e);
        return Ok(plan);
    };
    deadline.check("connecting the start and the goal")?;
    // What the interned nodes may hold: an expansion interns at most 26.
    let by_memory = (limits.memory.bytes() / (26 * SPARSE_BYTES_PER_NODE)).max(1);
    let max_expansions = Some(cfg.max_expansions.map_or(by_memory, |m| m.min(by_memory)));
    let search_limits = SearchLimits { heuristic_weight, max_expansions, deadline };
    let t = std::time::Instant::now();
    let found = AStar::new().run(&graph, s, &search_limits)?;
    plan.stats.search_time_s = t.elapsed().as_secs_f64();
    plan.stats.expansions = found.expansions;
    plan.status = Status::from_search(found.status);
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
                format!("the goal is unreachable on the sparse lattice ({} nodes touched)", graph.nodes_touched()),
            ));
            return Ok(plan);
        }
        SearchStatus::Budget => {
            let detail = if cfg.max_expansions.is_some_and(|m| m <= by_memory) {
                format!("max_expansions = {} reached", cfg.max_expansions.unwrap_or_default())
            } else {
                format!(
                    "max_memory_mb = {} reached ({} nodes touched)",
                    limits.memory.bytes() as f64 / 1e6,
                    graph.nodes_touched()
                )
            };
            plan.events.push(event(EventKind::Timeout, detail));
        }
        SearchStatus::Deadline => plan
            .events
            .push(event(EventKind::Timeout, format!("deadline_s = {} passed", cfg.deadline_s.unwrap_or_default()))),
    }
    let mut points = vec![scn.start];
    for &id in &found.path {
        let p = graph.point(id);
        if points.last() != Some(&p) {
            points.push(p);
        }
    }
    if found.status == SearchStatus::Found && points.last() != Some(&scn.goal) {
        points.push(scn.goal);
    }
    if ANY && found.status == SearchStatus::Found {
        graph.tighten(&mut points, &deadline);
    }
    plan.source = vec![source; points.len()];
    plan.length = polyline_length(&points);
    plan.cost = scn.cost.path_cost(&scn.world, &points);
    plan.path.points = points;
    // `graph` (the interned nodes) is dropped here, before the post-processing.
    drop(graph);
    Ok(plan)
}

/// What one escape search on the sparse lattice gave ([`escape`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Escape {
    /// How the search ended.
    pub status: SearchStatus,
    /// Found: the lattice points from `from` (exclusive) to the goal (inclusive).
    pub points: Vec<P3>,
    /// Nodes expanded.
    pub expansions: u64,
}

/// An A* search of `scn`'s sparse lattice from `from` to the goal around `shapes` alone
/// (the hybrid's escape: the obstacles known so far, each inflated by the UAV), with the
/// moves of `opts`. `None` when no lattice node connects to `from` or to the goal.
pub fn escape(
    scn: &Scenario,
    shapes: &[&Shape],
    from: P3,
    opts: SparseOptions,
    limits: &SearchLimits,
) -> Result<Option<Escape>> {
    let index = ObstacleSet::of_shapes_until(shapes, scn.world.dim, scn.uav.inflation(), &Deadline::never())
        .map_err(Stop::into_error)?;
    let mut graph = SparseGraph::<false>::new(scn, &index, opts)?;
    let (Some(s), true) = (graph.connect(from), graph.set_goal(scn.goal)) else { return Ok(None) };
    let found = AStar::new().run(&graph, s, limits)?;
    let mut points: Vec<P3> = Vec::with_capacity(found.path.len() + 1);
    if found.status == SearchStatus::Found {
        for &id in &found.path {
            let q = graph.point(id);
            if dist(q, from) > 1e-12 && points.last() != Some(&q) {
                points.push(q);
            }
        }
        if points.last() != Some(&scn.goal) {
            points.push(scn.goal);
        }
    }
    Ok(Some(Escape { status: found.status, points, expansions: found.expansions }))
}
