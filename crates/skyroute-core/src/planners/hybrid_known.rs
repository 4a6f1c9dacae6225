//! The hybrid's known world for its A* escapes: the occupancy grid it knows (obstacles
//! rasterised as they are sensed, voxels blocked as rays find them), the search form of
//! that grid kept in step with it node by node, and the search from the current position
//! to the goal ([`KnownMap::route`]). The flight itself is in [`super::hybrid`].
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! // A wall across an unknown world: the hybrid's escapes plan around it on the grid it
//! // knows, sensed as it flies.
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 40], [0, 30]]
//!     obstacles = [{ kind = "box", min = [18, 0], max = [20, 24] }]
//!     [uav]
//!     sensor_range = 8.0
//!     [mission]
//!     start = [5, 15]
//!     goal = [35, 15]
//!     [planner]
//!     name = "hybrid"
//! "#, None).unwrap();
//! let plan = skyroute_core::planners::plan(&scn, &scn.planner).unwrap();
//! assert_eq!(plan.status.as_str(), "exact");
//! ```

use super::apf::ObstacleSet;
use super::gridplan::connect_node_where;
use crate::cost_edges::MissionCost;
use crate::geom::{dist, P3};
use crate::grid::Grid;
use crate::scenario::Scenario;
use crate::search::lattice::{moves, SQRT2, SQRT3};
use crate::search::{GridMap, GridPath, GridSearch, GridSearchOptions, SearchStatus};
use crate::termination::{Deadline, Stop};
use crate::world::World;

/// What a grid search from the current position gave.
pub(super) enum Route {
    /// World points from the current position (exclusive) to the goal (inclusive).
    Found(Vec<P3>),
    NoPath(String),
    Budget(String),
}

/// The known world for A*: the occupancy grid (calloc'd: only its known-blocked nodes
/// are ever written), which nodes lie on the voxel map (per axis: the nodes off it are
/// blocked without being written), and the search form of a box of it (a
/// [`Window`]), kept in step with the grid node by node.
///
/// An escape searches a window around its start and goal first; the window's answer is
/// taken only when it is certified to be the whole grid's: the costs depend on the move
/// alone, the heuristic weight is 1, and every node of the window's inner boundary layer
/// (the nodes whose neighbourhood differs from the whole grid's) has
/// `lambda * octile(s, n) + h(n) > C` for the found cost `C`, where `lambda` is the
/// least cost per octile cell of a move. A* with a consistent heuristic expands only
/// nodes with `g + h <= C* <= C`, and the path to any node beyond the layer crosses it,
/// so the whole grid's search expands the same nodes in the same order (same
/// successors, same costs, same heap keys). Otherwise a window twice as wide, until it
/// would hold a quarter of the grid: then the whole grid (the search the planner always
/// ran).
pub(super) struct KnownMap {
    pub(super) grid: Grid,
    /// Per axis, whether each node coordinate lies on the voxel map (`None`: all do).
    on_map: Option<[Vec<bool>; 3]>,
    win: Option<Window>,
    pub(super) opts: GridSearchOptions,
}

/// The search form of the box `lo ..= hi` of the known grid.
struct Window {
    lo: [usize; 3],
    hi: [usize; 3],
    grid: Grid,
    map: GridMap,
    search: GridSearch,
}

impl Window {
    fn contains(&self, c: [usize; 3]) -> bool {
        (0..3).all(|k| c[k] >= self.lo[k] && c[k] <= self.hi[k])
    }

    fn local(&self, c: [usize; 3]) -> [usize; 3] {
        [c[0] - self.lo[0], c[1] - self.lo[1], c[2] - self.lo[2]]
    }

    fn block(&mut self, c: [usize; 3]) {
        if self.contains(c) {
            let l = self.local(c);
            let i = self.grid.index(l);
            self.grid.blocked[i] = true;
            self.map.set_blocked(l, true);
        }
    }
}

/// The octile norm of `d` in cells (the heuristic's own formula).
fn octile(d: [f64; 3]) -> f64 {
    let mut d = [d[0].abs(), d[1].abs(), d[2].abs()];
    d.sort_by(|a, b| b.total_cmp(a));
    (d[0] - d[1]) + SQRT2 * (d[1] - d[2]) + SQRT3 * d[2]
}

impl KnownMap {
    /// `grid` holds the known-blocked nodes; `on_map` tells, per axis, the node
    /// coordinates on the voxel map ([`on_map_axes`]; `None`: no map).
    pub(super) fn new(grid: Grid, on_map: Option<[Vec<bool>; 3]>, opts: GridSearchOptions) -> Self {
        KnownMap { grid, on_map, win: None, opts }
    }

    /// True when node `c` is blocked (known blocked or off the map).
    fn blocked(&self, c: [usize; 3]) -> bool {
        self.grid.blocked[self.grid.index(c)] || self.on_map.as_ref().is_some_and(|m| !(0..3).all(|k| m[k][c[k]]))
    }

    /// Blocks the nodes within `inflation` of `shape` in the grid and the search map.
    pub(super) fn block_shape(
        &mut self,
        shape: &crate::shapes::Shape,
        inflation: f64,
        deadline: &Deadline,
    ) -> Result<(), Stop> {
        let win = &mut self.win;
        self.grid.block_shape_until(shape, inflation, deadline, |c| {
            if let Some(w) = win.as_mut() {
                w.block(c)
            }
        })?;
        Ok(())
    }

    /// Blocks the nodes of the newly known voxel `v` of `truth`.
    pub(super) fn block_voxel(&mut self, truth: &Grid, v: usize, inflation: f64) {
        let win = &mut self.win;
        block_voxel(&mut self.grid, truth, v, inflation, |c| {
            if let Some(w) = win.as_mut() {
                w.block(c)
            }
        });
    }

    /// Whether the move `a -> b` between neighbouring grid nodes is still allowed on the
    /// known grid (both ends free and, without corner cutting, every cell of the box it
    /// spans); `None` when `a` or `b` is not a grid node or they are not neighbours.
    pub(super) fn edge_ok(&self, a: P3, b: P3) -> Option<bool> {
        let g = &self.grid;
        let node = |p: P3| g.node_of(p).filter(|&c| dist(g.point(c), p) <= 1e-9 * g.resolution);
        let (ca, cb) = (node(a)?, node(b)?);
        if (0..3).any(|k| ca[k].abs_diff(cb[k]) > 1) {
            return None;
        }
        if self.blocked(ca) || self.blocked(cb) {
            return Some(false);
        }
        if !self.opts.corner_cutting {
            let lo = [ca[0].min(cb[0]), ca[1].min(cb[1]), ca[2].min(cb[2])];
            let hi = [ca[0].max(cb[0]), ca[1].max(cb[1]), ca[2].max(cb[2])];
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        if self.blocked([x, y, z]) {
                            return Some(false);
                        }
                    }
                }
            }
        }
        Some(true)
    }

    /// The search form of the box `lo ..= hi` (the whole grid: the grid's own origin).
    fn build_window(&self, lo: [usize; 3], hi: [usize; 3], deadline: &Deadline) -> Result<Window, Stop> {
        let g = &self.grid;
        let size = [hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1];
        let origin = if lo == [0; 3] { g.origin } else { g.point(lo) };
        let mut w = Grid::new(g.dim, size, origin, g.resolution);
        let mut ticker = deadline.ticker(64);
        for z in 0..size[2] {
            for y in 0..size[1] {
                ticker.tick("building the known grid")?;
                let (gy, gz) = (lo[1] + y, lo[2] + z);
                let off_row = self.on_map.as_ref().is_some_and(|m| !(m[1][gy] && m[2][gz]));
                let src = g.index([lo[0], gy, gz]);
                let dst = w.index([0, y, z]);
                for x in 0..size[0] {
                    // Written only where blocked: the free pages stay untouched.
                    let off = off_row || self.on_map.as_ref().is_some_and(|m| !m[0][lo[0] + x]);
                    if off || g.blocked[src + x] {
                        w.blocked[dst + x] = true;
                    }
                }
            }
        }
        let map = GridMap::new_until(&w, deadline)?;
        let search = GridSearch::for_map(&map);
        Ok(Window { lo, hi, grid: w, map, search })
    }

    /// `(lambda, scale)` of the window certificate when windows can be certified: the
    /// least cost per octile cell of a move and the heuristic's cost per octile cell.
    fn certificate_scales(&self, scn: &Scenario, cost_world: &World) -> Option<(f64, f64)> {
        let m = &scn.cost;
        // The edge costs' altitude and threat terms (`MissionEdge`) depend on positions.
        let altitude = m.w_altitude > 0.0;
        let threat = m.w_threat > 0.0 && cost_world.threats.iter().any(|t| t.intensity > 0.0);
        let position_free = !(altitude || threat);
        let monotone = m.w_fuel >= 0.0 && m.fuel_per_m_climb >= 0.0 && m.fuel_per_m_descent >= 0.0;
        if !(position_free && monotone && self.opts.heuristic_weight == 1.0) {
            return None;
        }
        let r = self.grid.resolution;
        let lambda = moves(self.grid.dim)
            .iter()
            .map(|d| {
                let b = [d[0] as f64 * r, d[1] as f64 * r, d[2] as f64 * r];
                m.w_fuel * m.segment_fuel([0.0; 3], b) / octile([d[0] as f64, d[1] as f64, d[2] as f64])
            })
            .fold(f64::INFINITY, f64::min);
        let scale = m.w_fuel * m.fuel_per_m * r;
        (lambda.is_finite() && lambda > 0.0 && scale.is_finite() && scale > 0.0).then_some((lambda, scale))
    }

    /// True when no node of the window's inner boundary layer (its faces that are not
    /// the grid's) can be expanded by a search from `s` to `g` of cost `c`.
    fn certified(&self, w: &Window, s: [usize; 3], g: [usize; 3], c: f64, (lambda, scale): (f64, f64)) -> bool {
        let bound = c * (1.0 + 1e-6) + 1e-9;
        let dim = self.grid.dim;
        let f = |n: [usize; 3]| {
            let d = |a: [usize; 3]| [0, 1, 2].map(|k| n[k] as f64 - a[k] as f64);
            lambda * octile(d(s)) + scale * octile(d(g))
        };
        for k in 0..dim {
            let mut faces = Vec::new();
            if w.lo[k] > 0 {
                faces.push(w.lo[k]);
            }
            if w.hi[k] + 1 < self.grid.size[k] {
                faces.push(w.hi[k]);
            }
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            for &v in &faces {
                for i in w.lo[a]..=w.hi[a] {
                    for j in w.lo[b]..=w.hi[b] {
                        let mut n = [0; 3];
                        n[k] = v;
                        n[a] = i;
                        n[b] = j;
                        if f(n) <= bound {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }

    /// A* from `from` to the goal on the known grid.
    pub(super) fn route(
        &mut self,
        scn: &Scenario,
        cost_world: &World,
        obs: &ObstacleSet,
        from: P3,
        expansions: &mut u64,
        deadline: &Deadline,
    ) -> Result<Route, Stop> {
        let Some(s) = connect_node_where(&self.grid, |c| self.blocked(c), obs, from) else {
            return Ok(Route::NoPath(format!("no free grid node connects to {:?}", &from[..scn.world.dim])));
        };
        let Some(g) = connect_node_where(&self.grid, |c| self.blocked(c), obs, scn.goal) else {
            return Ok(Route::NoPath("the goal has no free grid node near it".into()));
        };
        let scales = self.certificate_scales(scn, cost_world);
        let size = self.grid.size;
        let top = [size[0] - 1, size[1] - 1, size[2] - 1];
        let cheb = (0..3).map(|k| s[k].abs_diff(g[k])).max().unwrap_or(0);
        let mut margin = 8 + cheb / 8;
        let found = loop {
            let lo = [0, 1, 2].map(|k| s[k].min(g[k]).saturating_sub(margin));
            let hi = [0, 1, 2].map(|k| (s[k].max(g[k]) + margin).min(top[k]));
            let volume: usize = (0..3).map(|k| hi[k] - lo[k] + 1).product();
            // A window over a quarter of the grid costs about what the whole grid does.
            let (lo, hi) = if scales.is_some() && 4 * volume <= self.grid.len() { (lo, hi) } else { ([0; 3], top) };
            let mut w = match self.win.take() {
                Some(w) if w.contains(lo) && w.contains(hi) => w,
                _ => self.build_window(lo, hi, deadline)?,
            };
            let whole = w.lo == [0; 3] && w.hi == top;
            let found = {
                let cost = MissionCost::new_until(cost_world, scn.cost, &w.grid, deadline)?;
                let (ls, lg) = (w.local(s), w.local(g));
                w.map.astar_with(ls, lg, &self.opts, &cost, &mut w.search)?
            };
            let ok = whole
                || (found.status == SearchStatus::Found
                    && scales.is_some_and(|sc| self.certified(&w, s, g, found.cost, sc)));
            let lo = w.lo;
            self.win = Some(w);
            if ok {
                break GridPath {
                    nodes: found.nodes.iter().map(|c| [0, 1, 2].map(|k| c[k] + lo[k])).collect(),
                    ..found
                };
            }
            margin *= 2;
        };
        *expansions += found.expansions;
        match found.status {
            SearchStatus::Found => {
                let mut pts: Vec<P3> = Vec::with_capacity(found.nodes.len() + 1);
                for &c in &found.nodes {
                    let q = self.grid.point(c);
                    if dist(q, from) > 1e-12 && pts.last() != Some(&q) {
                        pts.push(q);
                    }
                }
                if pts.last() != Some(&scn.goal) {
                    pts.push(scn.goal);
                }
                Ok(Route::Found(pts))
            }
            SearchStatus::NoPath => Ok(Route::NoPath(format!(
                "A* finds no path on the known {:?} grid inflated by {} m",
                &self.grid.size[..self.grid.dim],
                scn.uav.inflation()
            ))),
            SearchStatus::Budget => Ok(Route::Budget("max_expansions reached".into())),
            SearchStatus::Deadline => Ok(Route::Budget("deadline_s passed".into())),
        }
    }
}

/// Blocks the nodes of `grid` that the known voxel `v` of `truth` blocks, as
/// [`Grid::rasterise`] would: the node whose nearest map cell is `v`, and every node
/// within `inflation` of `v`'s cell box (exact distance). Calls `on_block` with each
/// node it newly blocks.
pub(super) fn block_voxel(
    grid: &mut Grid,
    truth: &Grid,
    v: usize,
    inflation: f64,
    mut on_block: impl FnMut([usize; 3]),
) {
    let cv = truth.coord(v);
    let q = truth.point(cv);
    let h = 0.5 * truth.resolution;
    let pad = h + inflation + 1e-9 * grid.resolution;
    let Some((a, b)) = grid.node_range([q[0] - pad, q[1] - pad, q[2] - pad], [q[0] + pad, q[1] + pad, q[2] + pad])
    else {
        return;
    };
    for z in a[2]..=b[2] {
        for y in a[1]..=b[1] {
            for x in a[0]..=b[0] {
                let c = [x, y, z];
                let i = grid.index(c);
                if grid.blocked[i] {
                    continue;
                }
                let p = grid.point(c);
                let d2: f64 = (0..grid.dim).map(|k| ((p[k] - q[k]).abs() - h).max(0.0).powi(2)).sum();
                if d2.sqrt() < inflation || truth.node_of(p) == Some(cv) {
                    grid.blocked[i] = true;
                    on_block(c);
                }
            }
        }
    }
}

/// Per axis, whether each node coordinate of `grid` lies on the map `truth`: a node is
/// off the map (blocked, as [`Grid::rasterise`] blocks it) when `truth.node_of` of its
/// point is `None`, that is when one of its axes is off, and each axis of a node's point
/// depends on that axis's coordinate alone. `None` when the map covers the grid.
pub(super) fn on_map_axes(grid: &Grid, truth: &Grid) -> Option<[Vec<bool>; 3]> {
    let covered = (0..grid.dim).all(|k| {
        let h = 0.5 * truth.resolution;
        let lo = truth.origin[k] - h;
        let hi = truth.origin[k] + (truth.size[k] as f64 - 0.5) * truth.resolution;
        grid.origin[k] >= lo && grid.origin[k] + (grid.size[k] - 1) as f64 * grid.resolution < hi
    });
    if covered {
        return None;
    }
    Some([0, 1, 2].map(|k| {
        (0..grid.size[k])
            .map(|i| {
                if k >= grid.dim {
                    return true;
                }
                let mut c = [0usize; 3];
                c[k] = i;
                let f = ((grid.point(c)[k] - truth.origin[k]) / truth.resolution).round();
                f >= 0.0 && f < truth.size[k] as f64
            })
            .collect()
    }))
}
