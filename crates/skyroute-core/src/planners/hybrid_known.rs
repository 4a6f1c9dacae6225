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
use super::gridplan::connect_node;
use crate::cost_edges::MissionCost;
use crate::geom::{dist, P3};
use crate::grid::Grid;
use crate::scenario::Scenario;
use crate::search::{GridMap, GridSearch, GridSearchOptions, SearchStatus};
use crate::termination::{Deadline, Stop};
use crate::world::World;

/// What a grid search from the current position gave.
pub(super) enum Route {
    /// World points from the current position (exclusive) to the goal (inclusive).
    Found(Vec<P3>),
    NoPath(String),
    Budget(String),
}

/// The known world for A*: the occupancy grid, its search form (kept in step with the
/// grid node by node, never rebuilt), and the search buffers.
pub(super) struct KnownMap {
    pub(super) grid: Grid,
    pub(super) map: GridMap,
    search: GridSearch,
    pub(super) opts: GridSearchOptions,
}

impl KnownMap {
    pub(super) fn new(grid: Grid, opts: GridSearchOptions, deadline: &Deadline) -> Result<Self, Stop> {
        let map = GridMap::new_until(&grid, deadline)?;
        let search = GridSearch::for_map(&map);
        Ok(KnownMap { grid, map, search, opts })
    }

    /// Blocks the nodes within `inflation` of `shape` in the grid and the search map.
    pub(super) fn block_shape(
        &mut self,
        shape: &crate::shapes::Shape,
        inflation: f64,
        deadline: &Deadline,
    ) -> Result<(), Stop> {
        let map = &mut self.map;
        self.grid.block_shape_until(shape, inflation, deadline, |c| map.set_blocked(c, true))?;
        Ok(())
    }

    /// Blocks the nodes of the newly known voxel `v` of `truth`.
    pub(super) fn block_voxel(&mut self, truth: &Grid, v: usize, inflation: f64) {
        let map = &mut self.map;
        block_voxel(&mut self.grid, truth, v, inflation, |c| map.set_blocked(c, true));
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
        if g.blocked[g.index(ca)] || g.blocked[g.index(cb)] {
            return Some(false);
        }
        if !self.opts.corner_cutting {
            let lo = [ca[0].min(cb[0]), ca[1].min(cb[1]), ca[2].min(cb[2])];
            let hi = [ca[0].max(cb[0]), ca[1].max(cb[1]), ca[2].max(cb[2])];
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    for x in lo[0]..=hi[0] {
                        if g.blocked[g.index([x, y, z])] {
                            return Some(false);
                        }
                    }
                }
            }
        }
        Some(true)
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
        let Some(s) = connect_node(&self.grid, obs, from) else {
            return Ok(Route::NoPath(format!("no free grid node connects to {:?}", &from[..scn.world.dim])));
        };
        let Some(g) = connect_node(&self.grid, obs, scn.goal) else {
            return Ok(Route::NoPath("the goal has no free grid node near it".into()));
        };
        let cost = MissionCost::new_until(cost_world, scn.cost, &self.grid, deadline)?;
        let found = self.map.astar_with(s, g, &self.opts, &cost, &mut self.search)?;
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

/// Blocks the nodes of `grid` that lie outside the map `truth` (as [`Grid::rasterise`]
/// does); a no-op when the map covers the grid.
pub(super) fn block_outside_map(grid: &mut Grid, truth: &Grid) {
    let covered = (0..grid.dim).all(|k| {
        let h = 0.5 * truth.resolution;
        let lo = truth.origin[k] - h;
        let hi = truth.origin[k] + (truth.size[k] as f64 - 0.5) * truth.resolution;
        grid.origin[k] >= lo && grid.origin[k] + (grid.size[k] - 1) as f64 * grid.resolution < hi
    });
    if covered {
        return;
    }
    for i in 0..grid.len() {
        if !grid.blocked[i] && truth.node_of(grid.point(grid.coord(i))).is_none() {
            grid.blocked[i] = true;
        }
    }
}
