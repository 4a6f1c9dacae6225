//! `hybrid`: the paper's main contribution (shared/spec/apf.md sections 5 and 6). The
//! potential field flies (the improved APF in 2D, the plane-decomposed APF in 3D); when
//! it is trapped in a local minimum, or the goal proves unreachable, A* plans a way out
//! on the known occupancy grid and the APF resumes at the exit node.
//!
//! 1. Fly APF steps ([`ApfStepper`]).
//! 2. On a trap at `p*`, plan A* on the known grid (obstacles inflated by the UAV's
//!    `radius + margin`, 8-/26-connected, the mission's edge costs) from `p*` to the goal.
//! 3. Follow that path to the exit node `q_j`: the first node with `|q_j - p*| >= D_exit`
//!    (default `rho0 + step`), `rho_g(q_j) < rho_g(p*)` and where the field agrees with
//!    the path, `F(q_j) . (q_(j+1) - q_j) > 0`. Resume APF there.
//! 4. Tabu: a trap within `goal_tol` of an earlier one doubles `D_exit`; after
//!    `max_escapes` traps, follow the A* path to the goal.
//! 5. No A* path: `infeasible`.
//!
//! **Unknown environments.** With `uav.sensor_range` set, the UAV starts knowing nothing.
//! Before each step it senses ([`KnownShapes::sense`]): obstacles whose surface is within
//! range and visible join the APF's obstacle set and are rasterised into the known grid
//! (incrementally: only the new obstacle's box of nodes). A* plans on the known grid with
//! unknown space free. While an A* segment is followed, a newly sensed obstacle that
//! blocks the rest of it triggers a replan from the current point. Every move is checked
//! against the true world: touching an obstacle not yet sensed is status `collision`,
//! reported with the path flown so far.
//!
//! **Unknown grid and voxel worlds** (a `world.map`, e.g. a MovingAI map). The UAV senses
//! by ray casting ([`KnownGrid::sense`]) within the sensor range, at the start and each
//! time it has moved at least half a cell: a cell a ray crosses is known free, the first
//! blocked cell a ray meets is known blocked. The known-blocked voxels are one obstacle
//! for the field ([`VoxelSet`]: the exact distance to the nearest known cell box, found
//! by scanning only the cells within `rho0 + inflation` of the UAV, so a step costs O(1)
//! in the number of known cells, and certified moves as for shapes). A* keeps one
//! known grid for the whole flight, with unknown space free (allocated zeroed: only its
//! known-blocked nodes are written; the nodes off the map are blocked per axis, never
//! written), and searches a window of it around the start and the goal whose answer is
//! certified to be the whole grid's, else a wider one, else the whole grid
//! (`hybrid_known::KnownMap`); it blocks the nodes of each newly known voxel in place
//! (`GridMap::set_blocked`, O(1) a node), reusing the window and its search buffers
//! while they hold the next search; a newly known voxel that breaks an edge of the rest of the A* path
//! being followed triggers a replan from the current node. Every move is checked
//! against the true map by exact cell-box distances: touching a voxel not yet sensed is
//! status `collision`. Analytic obstacles in the same world are sensed as above.
//!
//! Every vertex carries its source (`apf` or `astar`); `stats.escapes` counts the A*
//! escapes and `stats.replans` the replans; the events record each trap with its
//! criterion, each escape's start and end, each replan, each sensed obstacle
//! (`sensed_obstacle`) and each sensing that found new blocked voxels (`sensed_voxels`,
//! with the counts in its detail). The statistics give the time spent in A* apart
//! (`stats.search_time_s`: known grid built and searched), `stats.searches`,
//! `stats.grid_builds` with `stats.grid_build_time_s`, and `stats.sense_time_s`
//! (`grid_builds` is 0 or 1: the known grid is built once, at the first search, and only
//! updated in place after that; the windows' search maps are built within the searches'
//! time).
//!
//! Parameters: those of the APF model flown (see `apf_improved` / `apf3d_planes`), plus
//! the hybrid's own, declared in [`PARAMS`] (`apf`, `max_escapes`, `d_exit_m` and the shared
//! grid-search set); `docs/planners/hybrid.md` lists them.
//!
//! Budgets: `planner.max_steps` bounds the APF steps (C5, status `timeout`), and also the
//! A* nodes followed; `planner.max_expansions` each A* search; `planner.deadline_s` the
//! whole flight.
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! // A U-shaped trap facing the goal: the field alone is caught inside it.
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 40], [0, 30]]
//!     obstacles = [
//!         { kind = "box", min = [20, 8], max = [22, 22] },
//!         { kind = "box", min = [12, 20], max = [22, 22] },
//!         { kind = "box", min = [12, 8], max = [22, 10] },
//!     ]
//!     [mission]
//!     start = [5, 15]
//!     goal = [35, 15]
//!     [planner]
//!     name = "hybrid"
//! "#, None).unwrap();
//! let plan = skyroute_core::planners::plan(&scn, &scn.planner).unwrap();
//! assert_eq!(plan.status.as_str(), "exact");
//! assert!(plan.stats.escapes >= 1);
//! ```

use super::apf::{ApfStepper, ObstacleSet, StepOutcome, VoxelSet};
use super::apf_model::{self, Model};
use super::gridplan::{block_outside_band_until, grid_inflation, planning_grid_within, use_sparse};
use super::hybrid_known::{block_voxel, on_map_axes, KnownMap, Route};
use super::sparse_lattice::{self, SparseOptions};
use crate::error::{Error, Result};
use crate::event::EventKind;
use crate::geom::{dist, dot, sub, P3};
use crate::grid::Grid;
use crate::params::{
    select, Fallback, GridChoice, ParamKind, ParamReader, ParamSpec, Range, CORNER_CUTTING, GRID, HEURISTIC_WEIGHT,
};
use crate::plan::{Event, Plan, Source, Status};
use crate::scenario::{PlannerConfig, Scenario};
use crate::search::{GridSearchOptions, SearchLimits, SearchStatus};
use crate::sensing::{KnownGrid, KnownShapes};
use crate::termination::{Deadline, Limits, Stop};
use crate::world::World;
use std::time::Instant;

/// The hybrid's own parameters (the rest go to the APF model).
#[derive(Debug, Clone, PartialEq)]
pub struct HybridParams {
    /// The APF model flown ([`APF`]).
    pub apf: String,
    /// Escapes before A*'s path is followed to the goal ([`MAX_ESCAPES`]).
    pub max_escapes: u64,
    /// The exit distance, metres (`None`: `rho0_m + step_m`; [`D_EXIT`]).
    pub d_exit: Option<f64>,
    /// A*'s heuristic weight.
    pub heuristic_weight: f64,
    /// A*'s corner rule.
    pub corner_cutting: bool,
    /// The lattice of the A* escapes (`planners::sparse_lattice` when sparse).
    pub grid: GridChoice,
}

/// `apf`: the field flown.
pub const APF: ParamSpec = ParamSpec {
    name: "apf",
    aliases: &[],
    kind: ParamKind::Word {
        default: Fallback::Rule("apf_improved (2D), apf3d_planes (3D)"),
        options: &["apf_classic", "apf_improved", "apf3d_planes"],
    },
    unit: "",
    doc: "the field flown (its own parameters apply too)",
};
/// `max_escapes`: A* escapes before A* is followed to the goal.
pub const MAX_ESCAPES: ParamSpec = ParamSpec {
    name: "max_escapes",
    aliases: &[],
    kind: ParamKind::Integer { default: 3, min: 0 },
    unit: "",
    doc: "escapes before A*'s path is followed to the goal",
};
/// `d_exit_m`: how far an escape follows A* past the trap.
pub const D_EXIT: ParamSpec = ParamSpec {
    name: "d_exit_m",
    aliases: &["d_exit"],
    kind: ParamKind::number_by("rho0_m + step_m", Range::POSITIVE),
    unit: "m",
    doc: "exit distance: an escape follows A* until this far from the trap",
};

/// The hybrid's own parameters (the APF model it flies reads the rest).
pub const PARAMS: &[ParamSpec] = &[APF, MAX_ESCAPES, D_EXIT, HEURISTIC_WEIGHT, CORNER_CUTTING, GRID];

impl HybridParams {
    /// Splits `cfg` into the hybrid's parameters and the APF model's configuration.
    pub fn split(scn: &Scenario, cfg: &PlannerConfig) -> Result<(HybridParams, PlannerConfig)> {
        let mine = select(&cfg.params, PARAMS);
        let mut r = ParamReader::new(&mine);
        let default_apf = if scn.world.dim == 3 { "apf3d_planes" } else { "apf_improved" };
        let apf = r.word_or(&APF, default_apf)?;
        let max_escapes = u64::try_from(r.integer(&MAX_ESCAPES)?).unwrap_or(0);
        let d_exit = r.number_opt(&D_EXIT)?;
        let heuristic_weight = r.number(&HEURISTIC_WEIGHT)?;
        let corner_cutting = r.flag(&CORNER_CUTTING)?;
        let grid = GridChoice::read(&mut r)?;
        r.finish()?;
        let mut rest = cfg.clone();
        rest.params.retain(|k, _| !crate::params::declares(PARAMS, k));
        Ok((HybridParams { apf, max_escapes, d_exit, heuristic_weight, corner_cutting, grid }, rest))
    }
}

/// Sensing of an unknown grid world: what the rays have found so far.
struct VoxelSensing<'a> {
    truth: &'a Grid,
    known: KnownGrid,
    range: f64,
    /// Where the rays were last cast from.
    last: Option<P3>,
    /// The known blocked voxels (indices of `truth`), in the order sensed.
    order: Vec<usize>,
}

/// What a sensing found new.
#[derive(Debug, Clone, Copy, Default)]
struct Sensed {
    shapes: bool,
    voxels: bool,
}

impl Sensed {
    fn any(&self) -> bool {
        self.shapes || self.voxels
    }
}

/// The state of one hybrid flight.
struct Flight<'a> {
    scn: &'a Scenario,
    truth: ObstacleSet<'a>,
    known: ObstacleSet<'a>,
    sensed: Option<(KnownShapes, f64)>,
    /// Ray-cast sensing of the voxel map (an unknown grid world).
    voxels: Option<VoxelSensing<'a>>,
    /// The inflation the known grid is rasterised with ([`certified_inflation`]).
    grid_inflation: f64,
    /// The world A*'s costs read (threats; obstacles are in the grid).
    cost_world: World,
    /// The known grid, built at the first trap (a flight without traps never pays for
    /// rasterising the world) and then grown as obstacles are sensed.
    map: Option<KnownMap>,
    /// The escapes search the sparse lattice (`grid`), never building the known grid.
    sparse: bool,
    opts: GridSearchOptions,
    path: Vec<P3>,
    source: Vec<Source>,
    plan: Plan,
    deadline: Deadline,
    limits: Limits,
    /// Moves taken (APF steps and A* nodes), for the budget.
    moves: u64,
    max_moves: u64,
    /// Time in A* (known grid built, searches), in sensing, and the number of searches.
    route_s: f64,
    grid_build_s: f64,
    grid_builds: u64,
    sense_s: f64,
    searches: u64,
}

/// How a leg of the flight ended.
enum End {
    Done(Status),
    /// The leg ended normally; keep flying.
    Go,
    /// A move was not flown: the sensor saw that it would enter an obstacle not known
    /// before (now known); re-decide from the current position.
    Sensed,
}

impl<'a> Flight<'a> {
    /// Senses from the current position: what became known.
    fn sense(&mut self, at: P3) -> Result<Sensed, Stop> {
        // Voxel sensing times itself (it is skipped until the UAV has moved half a cell).
        let shapes = if self.sensed.is_some() {
            let t0 = std::time::Instant::now();
            let new = self.sense_shapes(at);
            self.sense_s += t0.elapsed().as_secs_f64();
            new?
        } else {
            false
        };
        let voxels = self.sense_voxels(at)?;
        Ok(Sensed { shapes, voxels })
    }

    /// Analytic obstacles; true when one became known.
    fn sense_shapes(&mut self, at: P3) -> Result<bool, Stop> {
        let deadline = self.deadline;
        let Some((known, range)) = self.sensed.as_mut() else { return Ok(false) };
        let new = known.sense_until(&self.scn.world, at, *range, &deadline)?;
        self.learn_shapes(&new, at, "")
    }

    /// Before the move `p -> q`: an obstacle not yet known that the move would enter
    /// and that the sensor at `p` sees ([`KnownShapes::sense_move`]); true when one
    /// became known (the move is then not flown).
    fn sense_move(&mut self, p: P3, q: P3) -> Result<bool, Stop> {
        let infl = self.truth.inflation();
        let Some((known, range)) = self.sensed.as_mut() else { return Ok(false) };
        let t0 = Instant::now();
        let new = known.sense_move(&self.scn.world, p, q, *range, infl);
        self.sense_s += t0.elapsed().as_secs_f64();
        self.learn_shapes(&new, p, ", seen across the next move")
    }

    /// Makes the obstacles `new` (just sensed from `at`) known; true when there are any.
    fn learn_shapes(&mut self, new: &[usize], at: P3, how: &str) -> Result<bool, Stop> {
        let deadline = self.deadline;
        if new.is_empty() {
            return Ok(false);
        }
        for &i in new {
            let s = &self.scn.world.obstacles[i];
            self.known.push(s);
            if let Some(m) = self.map.as_mut() {
                m.block_shape(s, self.grid_inflation, &deadline)?;
            }
            let mut e = Event::new(self.plan.stats.steps, EventKind::SensedObstacle);
            e.position = Some(at);
            e.detail = Some(format!("world.obstacles[{i}] ({}){how}", s.kind()));
            e.obstacles = Some(vec![i]);
            self.plan.events.push(e);
        }
        Ok(true)
    }

    /// The voxel map, by ray casting, once the UAV has moved half a cell since the last
    /// cast; true when a blocked voxel became known.
    fn sense_voxels(&mut self, at: P3) -> Result<bool, Stop> {
        let Some(vs) = self.voxels.as_mut() else { return Ok(false) };
        if vs.last.is_some_and(|l| dist(l, at) < 0.5 * vs.truth.resolution - 1e-9) {
            return Ok(false);
        }
        let t0 = Instant::now();
        vs.last = Some(at);
        let new = vs.known.sense_until(vs.truth, at, vs.range, &self.deadline)?;
        if !new.is_empty() {
            if let Some(kv) = self.known.voxels_mut() {
                for &v in &new {
                    kv.mark(v);
                }
            }
            if let Some(m) = self.map.as_mut() {
                for &v in &new {
                    m.block_voxel(vs.truth, v, self.grid_inflation);
                }
            }
            vs.order.extend_from_slice(&new);
            let mut e = Event::new(self.plan.stats.steps, EventKind::SensedVoxels);
            e.position = Some(at);
            e.detail = Some(format!("{} voxels newly known blocked ({} known in all)", new.len(), vs.order.len()));
            self.plan.events.push(e);
        }
        self.sense_s += t0.elapsed().as_secs_f64();
        Ok(!new.is_empty())
    }

    /// True when the rest of an A* route, from `q` on, is no longer valid on the known
    /// world: an edge through a newly known voxel (checked on the grid, O(1) an edge) or
    /// a segment into a newly known shape.
    fn rest_blocked(&self, q: P3, rest: &[P3], sensed: Sensed) -> bool {
        let mut prev = q;
        for &b in rest {
            let a = prev;
            prev = b;
            if sensed.voxels {
                match self.map.as_ref().and_then(|m| m.edge_ok(a, b)) {
                    Some(false) => return true,
                    Some(true) if !sensed.shapes => continue,
                    _ => {}
                }
            }
            if !self.known.segment_clear(a, b) {
                return true;
            }
        }
        false
    }

    /// A* from the trap `at` to the goal; when the trap sits in a pocket the grid cannot
    /// leave (the field flies with the exact inflation, the grid keeps a certified one,
    /// so a narrow gap the UAV slipped through may be closed on the grid), the UAV backs
    /// out along the path it flew (safe: flown) to the latest vertex from which A* finds
    /// a way, at most 64 tries, vertices at least two cells apart.
    fn route_or_backtrack(&mut self, at: P3) -> Result<Route, Stop> {
        let first = self.route(at)?;
        let Route::NoPath(why) = first else { return Ok(first) };
        let spacing = 2.0 * self.scn.world.resolution;
        let mut back: Vec<P3> = Vec::new();
        let mut last_try = at;
        let mut tries = 0;
        for k in (0..self.path.len().saturating_sub(1)).rev() {
            let q = self.path[k];
            back.push(q);
            if dist(q, last_try) < spacing && k > 0 {
                continue;
            }
            last_try = q;
            tries += 1;
            if tries > 64 {
                break;
            }
            match self.route(q)? {
                Route::Found(r) => {
                    self.event(
                        EventKind::Backtrack,
                        at,
                        Some(format!("backing out {} flown vertices to {:?}", back.len(), &q[..self.scn.world.dim])),
                    );
                    back.extend(r);
                    return Ok(Route::Found(back));
                }
                Route::Budget(b) => return Ok(Route::Budget(b)),
                Route::NoPath(_) => {}
            }
        }
        Ok(Route::NoPath(why))
    }

    /// A* from `from` to the goal on the known grid (built on first use), or on the
    /// sparse lattice around the known shapes.
    fn route(&mut self, from: P3) -> Result<Route, Stop> {
        let t0 = Instant::now();
        let deadline = self.deadline;
        if self.sparse {
            let w = &self.scn.world;
            let shapes: Vec<&crate::shapes::Shape> = match &self.sensed {
                Some((k, _)) => k.order.iter().map(|&i| &w.obstacles[i]).collect(),
                None => w.distinct_obstacles_until(&deadline)?.into_iter().map(|i| &w.obstacles[i]).collect(),
            };
            let opts = SparseOptions { corner_cutting: self.opts.corner_cutting, allow_diagonal: true };
            let limits = SearchLimits {
                heuristic_weight: self.opts.heuristic_weight,
                max_expansions: self.opts.max_expansions,
                deadline,
            };
            let out = match sparse_lattice::escape(self.scn, &shapes, from, opts, &limits)? {
                None => Route::NoPath(format!("no free lattice node connects to {:?} or the goal", &from[..w.dim])),
                Some(e) => {
                    self.plan.stats.expansions += e.expansions;
                    match e.status {
                        SearchStatus::Found => Route::Found(e.points),
                        SearchStatus::NoPath => Route::NoPath("A* finds no path on the sparse lattice".into()),
                        SearchStatus::Budget => Route::Budget("max_expansions reached".into()),
                        SearchStatus::Deadline => Route::Budget("deadline_s passed".into()),
                    }
                }
            };
            self.searches += 1;
            self.route_s += t0.elapsed().as_secs_f64();
            return Ok(out);
        }
        if self.map.is_none() {
            let world = &self.scn.world;
            let mut on_map = None;
            let mut g = if self.sensed.is_none() && self.voxels.is_none() {
                planning_grid_within(world, self.grid_inflation, &self.limits)?
            } else {
                // Only what is known: the sensed shapes and voxels on an empty grid.
                let mut empty = world.clone();
                empty.obstacles.clear();
                if self.voxels.is_some() {
                    empty.map = None;
                }
                let mut g = Grid::rasterise_within(&empty, self.grid_inflation, &self.limits)?;
                for &i in self.sensed.iter().flat_map(|(k, _)| &k.order) {
                    g.block_shape_until(&world.obstacles[i], self.grid_inflation, &deadline, |_| {})?;
                }
                if let Some(vs) = &self.voxels {
                    // The nodes off the map are blocked by `on_map`, never written.
                    on_map = on_map_axes(&g, vs.truth);
                    for &v in &vs.order {
                        block_voxel(&mut g, vs.truth, v, self.grid_inflation, |_| {});
                    }
                }
                g
            };
            block_outside_band_until(&mut g, self.scn, &deadline)?;
            deadline.check("building the known grid")?;
            self.map = Some(KnownMap::new(g, on_map, self.opts));
            self.grid_build_s += t0.elapsed().as_secs_f64();
            self.grid_builds += 1;
        }
        let remaining = self.deadline.remaining_s();
        let out = match self.map.as_mut() {
            Some(map) => {
                // Each search is bounded by the flight's own deadline (what is left of it).
                map.opts.deadline_s = remaining;
                map.opts.until = Some(self.deadline);
                map.route(self.scn, &self.cost_world, &self.known, from, &mut self.plan.stats.expansions, &deadline)?
            }
            None => Route::NoPath("no known grid".into()),
        };
        self.searches += 1;
        self.route_s += t0.elapsed().as_secs_f64();
        Ok(out)
    }

    fn event(&mut self, kind: EventKind, at: P3, detail: Option<String>) {
        let mut e = Event::new(self.plan.stats.steps, kind);
        e.position = Some(at);
        e.detail = detail;
        if let (Some((known, _)), EventKind::Replan | EventKind::EscapeStarted) = (&self.sensed, kind) {
            e.obstacles = Some(known.order.clone());
        }
        if let (Some(vs), EventKind::Replan | EventKind::EscapeStarted) = (&self.voxels, kind) {
            let n = vs.order.len();
            e.detail = Some(match e.detail.take() {
                Some(d) => format!("{d}; {n} voxels known blocked"),
                None => format!("{n} voxels known blocked"),
            });
        }
        self.plan.events.push(e);
    }

    /// Moves to `q` from the current position, checking the true world; `End::Sensed`
    /// (and no move) when the sensor sees that the move would enter an obstacle not yet
    /// known.
    ///
    /// A move longer than the sensor covers (`sensor_range - inflation`: an A* move
    /// across a coarse cell) is flown in pieces that short, sensing after each: the
    /// sensor at the start of a piece sees every obstacle the piece could enter
    /// ([`KnownShapes::sense_move`]).
    fn fly_to(&mut self, q: P3, src: Source) -> Result<Option<End>, Stop> {
        let p = *self.path.last().unwrap_or(&self.scn.start);
        let reach = self.sensed.as_ref().map_or(0.0, |(_, r)| r - self.truth.inflation());
        let l = dist(p, q);
        if reach > 0.0 && l > reach {
            let n = (l / (0.9 * reach)).ceil().min(1e6) as usize;
            for k in 1..n {
                let m = crate::geom::lerp(p, q, k as f64 / n as f64);
                if let Some(end) = self.fly_piece(m, src)? {
                    return Ok(Some(end));
                }
                self.sense(m)?;
            }
        }
        self.fly_piece(q, src)
    }

    /// One piece of [`Flight::fly_to`]: sensed across, then checked against the truth.
    fn fly_piece(&mut self, q: P3, src: Source) -> Result<Option<End>, Stop> {
        let p = *self.path.last().unwrap_or(&self.scn.start);
        self.moves += 1;
        // A move into an obstacle known now (sensed since the move was chosen, e.g. on
        // a piece before) is not flown either.
        if self.sense_move(p, q)? || !self.known.segment_clear(p, q) {
            return Ok(Some(End::Sensed));
        }
        if !self.truth.segment_clear(p, q) {
            self.event(
                EventKind::Collision,
                p,
                Some(format!("the move to {:?} touches an obstacle not yet sensed", &q[..self.scn.world.dim])),
            );
            return Ok(Some(End::Done(Status::Collision)));
        }
        self.path.push(q);
        self.source.push(src);
        Ok(None)
    }

    /// Follows an A* route from the current position; `exit` decides where to leave it
    /// (`None`: to the goal). Replans when a newly sensed obstacle blocks the rest.
    fn follow(&mut self, mut route: Vec<P3>, exit: Option<(&ApfStepper<Model>, P3, f64)>) -> Result<(End, P3), Stop> {
        let mut i = 0;
        loop {
            if i >= route.len() {
                return Ok((End::Done(Status::Exact), self.scn.goal));
            }
            if self.moves >= self.max_moves {
                let at = *self.path.last().unwrap_or(&self.scn.start);
                self.event(EventKind::Timeout, at, Some("max_steps reached while following A*".into()));
                return Ok((End::Done(Status::Timeout), at));
            }
            if self.deadline.passed() {
                let at = *self.path.last().unwrap_or(&self.scn.start);
                self.event(EventKind::Timeout, at, Some("deadline_s passed".into()));
                return Ok((End::Done(Status::Timeout), at));
            }
            let q = route[i];
            match self.fly_to(q, Source::Astar)? {
                Some(End::Sensed) => {
                    let at = *self.path.last().unwrap_or(&self.scn.start);
                    self.plan.stats.replans += 1;
                    self.event(EventKind::Replan, at, Some("a newly sensed obstacle blocks the next A* move".into()));
                    match self.route(at)? {
                        Route::Found(r) => {
                            route = r;
                            i = 0;
                            continue;
                        }
                        Route::NoPath(why) => {
                            self.event(EventKind::Infeasible, at, Some(why));
                            return Ok((End::Done(Status::Infeasible), at));
                        }
                        Route::Budget(why) => {
                            self.event(EventKind::Timeout, at, Some(why));
                            return Ok((End::Done(Status::Timeout), at));
                        }
                    }
                }
                Some(end) => return Ok((end, q)),
                None => {}
            }
            let sensed = self.sense(q)?;
            if sensed.any() && self.rest_blocked(q, &route[i + 1..], sensed) {
                self.plan.stats.replans += 1;
                self.event(EventKind::Replan, q, Some("a newly sensed obstacle blocks the A* path".into()));
                match self.route(q)? {
                    Route::Found(r) => {
                        route = r;
                        i = 0;
                        continue;
                    }
                    Route::NoPath(why) => {
                        self.event(EventKind::Infeasible, q, Some(why));
                        return Ok((End::Done(Status::Infeasible), q));
                    }
                    Route::Budget(why) => {
                        self.event(EventKind::Timeout, q, Some(why));
                        return Ok((End::Done(Status::Timeout), q));
                    }
                }
            }
            if let Some((apf, p_star, d_exit)) = exit {
                if i + 1 < route.len() {
                    let next = route[i + 1];
                    let far = dist(q, p_star) >= d_exit;
                    let closer = dist(q, self.scn.goal) < dist(p_star, self.scn.goal);
                    let agrees = apf
                        .direction_at(q, &self.known, &self.scn.world.threats)
                        .dir
                        .is_some_and(|d| dot(d, sub(next, q)) > 0.0);
                    if far && closer && agrees {
                        return Ok((End::Go, q));
                    }
                }
            }
            i += 1;
        }
    }
}

/// Plans `scn` with the hybrid APF + A* planner.
pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    super::finish_stop("hybrid", scn, cfg, plan_within(scn, cfg, &cfg.limits()?))
}

/// As [`plan`], within `limits`: the deadline covers the whole flight (the obstacle
/// index, sensing, the known grid, the searches), the memory budget the grids.
pub fn plan_within(scn: &Scenario, cfg: &PlannerConfig, limits: &Limits) -> Result<Plan, Stop> {
    let (hp, apf_cfg) = HybridParams::split(scn, cfg)?;
    let mut apf = apf_model::stepper_as(scn, &apf_cfg, &hp.apf)?;
    let infl = scn.uav.inflation();
    let world = &scn.world;
    let grid_infl = grid_inflation(world, infl, hp.corner_cutting);
    // An unknown grid world checks moves against the map's exact cell boxes: its distance
    // field (seconds on a large map) is never computed.
    let truth = if scn.uav.sensor_range.is_some() && world.map.is_some() {
        ObstacleSet::truth_within(world, infl, &limits.deadline)?
    } else {
        ObstacleSet::from_world_within(world, infl, limits)?
    };
    let n = world.obstacles.len();
    let mut truth = truth;
    let (known, sensed, voxels) = match scn.uav.sensor_range {
        None => (truth.clone(), None, None),
        Some(range) => {
            if !(range.is_finite() && range > 0.0) {
                return Err(Error::invalid("uav.sensor_range", range, "must be a finite number > 0").into());
            }
            let mut known = ObstacleSet::empty(world.dim, infl);
            let voxels = world.map.as_deref().map(|m| {
                // The truth by exact cell boxes, the same distance the known voxels use.
                truth.set_field(None);
                truth.set_voxels(Some(VoxelSet::of_grid(m)));
                known.set_voxels(Some(VoxelSet::unknown(m)));
                VoxelSensing { truth: m, known: KnownGrid::new(m), range, last: None, order: Vec::new() }
            });
            (known, Some((KnownShapes::new(n), range)), voxels)
        }
    };
    let sparse = use_sparse(scn, hp.grid)?;
    let heuristic_weight = if sparse && !cfg.params.contains_key(HEURISTIC_WEIGHT.name) {
        sparse_lattice::SPARSE_HEURISTIC_WEIGHT
    } else {
        hp.heuristic_weight
    };
    let opts = GridSearchOptions {
        corner_cutting: hp.corner_cutting,
        heuristic_weight,
        max_expansions: cfg.max_expansions,
        deadline_s: cfg.deadline_s,
        until: None,
    };
    let mut cost_world = world.clone();
    cost_world.obstacles.clear();
    cost_world.map = None;
    let max_moves = apf.common.trap.max_steps;
    let mut f = Flight {
        scn,
        truth,
        known,
        sensed,
        voxels,
        grid_inflation: grid_infl,
        cost_world,
        map: None,
        sparse,
        opts,
        path: vec![scn.start],
        source: vec![Source::Apf],
        plan: Plan::new("hybrid", world.dim, Status::Timeout),
        deadline: limits.deadline,
        limits: *limits,
        moves: 0,
        max_moves,
        route_s: 0.0,
        grid_build_s: 0.0,
        grid_builds: 0,
        sense_s: 0.0,
        searches: 0,
    };
    let d_exit0 = hp.d_exit.unwrap_or(apf.common.rho0 + apf.common.step);
    let mut d_exit = d_exit0;
    let mut traps: Vec<P3> = Vec::new();
    f.sense(scn.start)?;
    let status = loop {
        // A step (and its sensing) costs far more than reading the clock.
        if f.deadline.passed() {
            let at = apf.position();
            f.event(EventKind::Timeout, at, Some("deadline_s passed".into()));
            break Status::Timeout;
        }
        let outcome = apf.step(&f.known, &world.threats);
        f.plan.stats.steps = apf.steps();
        match outcome {
            StepOutcome::Moved { to } => match f.fly_to(to, Source::Apf)? {
                Some(End::Done(s)) => break s,
                Some(End::Sensed) => apf.resume_at(*f.path.last().unwrap_or(&scn.start)),
                _ => {
                    f.sense(to)?;
                }
            },
            StepOutcome::Reached { goal } => {
                if f.path.last() != Some(&goal) {
                    match f.fly_to(goal, Source::Apf)? {
                        Some(End::Done(s)) => break s,
                        Some(End::Sensed) => {
                            apf.resume_at(*f.path.last().unwrap_or(&scn.start));
                            continue;
                        }
                        _ => {}
                    }
                }
                break Status::Exact;
            }
            StepOutcome::Trapped { criterion, at } => {
                let mut e = Event::new(apf.steps(), EventKind::LocalMinimum);
                e.criterion = Some(criterion.as_str().into());
                e.position = Some(at);
                f.plan.events.push(e);
                if criterion == super::apf::Criterion::C5 {
                    break Status::Timeout;
                }
                if traps.iter().any(|&t| dist(t, at) <= apf.common.goal_tol) {
                    d_exit *= 2.0;
                }
                traps.push(at);
                f.plan.stats.escapes += 1;
                let route = match f.route_or_backtrack(at)? {
                    Route::Found(r) => r,
                    Route::NoPath(why) => {
                        f.event(EventKind::Infeasible, at, Some(why));
                        break Status::Infeasible;
                    }
                    Route::Budget(why) => {
                        f.event(EventKind::Timeout, at, Some(why));
                        break Status::Timeout;
                    }
                };
                let final_escape = f.plan.stats.escapes > hp.max_escapes;
                f.event(
                    EventKind::EscapeStarted,
                    at,
                    Some(if final_escape { "following A* to the goal".into() } else { format!("D_exit = {d_exit} m") }),
                );
                let exit = if final_escape { None } else { Some((&apf, at, d_exit)) };
                let (end, q) = f.follow(route, exit)?;
                match end {
                    End::Done(s) => break s,
                    End::Go | End::Sensed => {
                        f.event(EventKind::EscapeEnded, q, None);
                        apf.resume_at(q);
                    }
                }
            }
        }
    };
    f.plan.stats.search_time_s = f.route_s;
    f.plan.stats.sense_time_s = f.sense_s;
    f.plan.stats.searches = f.searches;
    f.plan.stats.grid_builds = f.grid_builds;
    f.plan.stats.grid_build_time_s = f.grid_build_s;
    let mut plan = f.plan;
    plan.status = status;
    plan.stats.steps = apf.steps();
    plan.length = crate::geom::polyline_length(&f.path);
    plan.cost = scn.cost.path_cost(world, &f.path);
    plan.source = f.source;
    plan.path.points = f.path;
    Ok(plan)
}
