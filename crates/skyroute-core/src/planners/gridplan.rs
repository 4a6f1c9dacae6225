//! Grid helpers shared by the planners that search a rasterised world (`astar`,
//! `hybrid`): the edge-certified inflation, the planning grid, the
//! altitude band, and connecting a continuous point to the grid.

use super::apf::ObstacleSet;
use crate::geom::{dist, P3};
use crate::grid::Grid;
use crate::scenario::Scenario;
use crate::termination::{Deadline, Limits, Stop};

/// The inflation that makes every edge between free grid nodes safe: the world's
/// clearance is 1-Lipschitz, so when both ends of an edge of length `L` keep clearance
/// `inflation + L/2`, every point of the edge keeps `inflation`. The longest edge is the
/// cell diagonal `resolution * sqrt(dim)`, so nodes are blocked within
/// `inflation + resolution * sqrt(dim) / 2` of an obstacle. A path on such a grid never
/// touches the inflated obstacles between its nodes, at the price of closing gaps
/// narrower than about one cell more than the plain inflation would.
pub fn certified_inflation(inflation: f64, resolution: f64, dim: usize) -> f64 {
    inflation + 0.5 * resolution * (dim as f64).sqrt()
}

/// The inflation to rasterise `world` with for a search whose edges must stay clear:
/// [`certified_inflation`], except for a pure voxel world (a MovingAI map, no analytic
/// shapes) flown by a point UAV (`inflation == 0`) under the no-corner-cutting rule:
/// there every edge between free nodes stays inside the free cells it spans, so the map
/// is used as it is (and paths keep the benchmark's optimal lengths).
pub fn grid_inflation(world: &crate::world::World, inflation: f64, corner_cutting: bool) -> f64 {
    if world.obstacles.is_empty() && world.map.is_some() && inflation == 0.0 && !corner_cutting {
        0.0
    } else {
        certified_inflation(inflation, world.resolution, world.dim)
    }
}

/// Blocks the nodes outside the altitude band (3D): below `terrain + h_min`, above
/// `h_max`. Planners never leave the band.
pub fn block_outside_band(grid: &mut Grid, scn: &Scenario) {
    let _ = block_outside_band_until(grid, scn, &Deadline::never());
}

/// As [`block_outside_band`], stopping at `deadline` (checked every 256 columns).
pub fn block_outside_band_until(grid: &mut Grid, scn: &Scenario, deadline: &Deadline) -> Result<(), Stop> {
    if grid.dim != 3 || !scn.has_altitude_band() {
        return Ok(());
    }
    let mut ticker = deadline.ticker(256);
    // The band depends on (x, y) only: one terrain lookup per column, and only the nodes
    // outside it are visited (the test is `Scenario::altitude_ok`'s, node by node).
    let nz = grid.size[2];
    let (oz, res) = (grid.origin[2], grid.resolution);
    for y in 0..grid.size[1] {
        for x in 0..grid.size[0] {
            ticker.tick("blocking the nodes outside the altitude band")?;
            let (lo, hi) = scn.altitude_band(grid.point([x, y, 0]));
            let inside = |z: usize| {
                let h = oz + z as f64 * res;
                h >= lo - 1e-9 && h <= hi + 1e-9
            };
            // The first and last node inside, from the formula, then checked.
            let guess = |v: f64| ((v - oz) / res).round().clamp(0.0, nz as f64 - 1.0) as usize;
            let mut z0 = guess(lo);
            while z0 > 0 && inside(z0 - 1) {
                z0 -= 1;
            }
            while z0 < nz && !inside(z0) {
                z0 += 1;
            }
            let mut z1 = guess(hi).max(z0);
            while z1 + 1 < nz && inside(z1 + 1) {
                z1 += 1;
            }
            while z1 > z0 && !inside(z1) {
                z1 -= 1;
            }
            let base = grid.index([x, y, 0]);
            let stride = grid.size[0] * grid.size[1];
            for z in (0..z0).chain(if z0 < nz { z1 + 1..nz } else { nz..nz }) {
                grid.blocked[base + z * stride] = true;
            }
        }
    }
    Ok(())
}

/// The free node nearest to `p` whose straight connection to `p` is clear of `obs`
/// (searched in growing rings up to 3 cells).
pub fn connect_node(grid: &Grid, obs: &ObstacleSet, p: P3) -> Option<[usize; 3]> {
    connect_node_where(grid, |c| grid.blocked[grid.index(c)], obs, p)
}

/// As [`connect_node`], with the nodes `blocked` tells (a grid whose `blocked` array
/// leaves some blocked nodes out, as the hybrid's known grid leaves the nodes off its
/// voxel map).
pub fn connect_node_where(
    grid: &Grid,
    blocked: impl Fn([usize; 3]) -> bool,
    obs: &ObstacleSet,
    p: P3,
) -> Option<[usize; 3]> {
    let r = grid.resolution;
    let mut best: Option<(f64, [usize; 3])> = None;
    for ring in 1..=3usize {
        let h = ring as f64 * r;
        let (a, b) = grid.node_range([p[0] - h, p[1] - h, p[2] - h], [p[0] + h, p[1] + h, p[2] + h])?;
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    let c = [x, y, z];
                    if blocked(c) {
                        continue;
                    }
                    let q = grid.point(c);
                    let d = dist(p, q);
                    if best.is_some_and(|(bd, _)| bd <= d) {
                        continue;
                    }
                    if d < 1e-12 || obs.segment_clear(p, q) {
                        best = Some((d, c));
                    }
                }
            }
        }
        if best.is_some() {
            return best.map(|(_, c)| c);
        }
    }
    None
}

/// True when [`Grid::rasterise`] of `world` puts its nodes exactly on the nodes of `m`.
pub fn same_lattice(world: &crate::world::World, m: &Grid) -> bool {
    m.dim == world.dim
        && m.resolution == world.resolution
        && (0..world.dim).all(|k| {
            let [lo, hi] = world.bounds[k];
            let n = ((hi - lo) / world.resolution + 1e-9).floor() + 1.0;
            lo == m.origin[k] && n == m.size[k] as f64
        })
}

/// The grid a search runs on: `world` rasterised with `inflation`, except that a pure
/// voxel world (a MovingAI map, no shapes) searched with zero inflation on the map's own
/// lattice is the map itself (a copy: no distance field, no per-node test).
pub fn planning_grid(world: &crate::world::World, inflation: f64) -> crate::error::Result<Grid> {
    planning_grid_within(world, inflation, &Limits::default()).map_err(Stop::into_error)
}

/// As [`planning_grid`], within `limits` ([`Grid::rasterise_within`]).
pub fn planning_grid_within(world: &crate::world::World, inflation: f64, limits: &Limits) -> Result<Grid, Stop> {
    match world.map.as_deref() {
        Some(m) if world.obstacles.is_empty() && inflation == 0.0 && same_lattice(world, m) => Ok(m.clone()),
        _ => Grid::rasterise_within(world, inflation, limits),
    }
}

/// The dense node count above which `grid = "auto"` plans on the sparse lattice: 2^20
/// (1.05 million nodes, about 40 MB of dense `theta_star` grids; every shipped scenario
/// is below it). Below it the dense grid is built in milliseconds and searched without
/// hashing, with the optimal default weight; above it building the grid dominates a
/// plan whose search touches a small part of it (on the 1 km benchmark city, 2.5
/// million nodes, the sparse plan is 9 times faster: `docs/scale.md`).
pub const AUTO_SPARSE_NODES: u128 = 1 << 20;

/// True when a grid search of `scn` with `choice` runs on the sparse lattice
/// (`planners::sparse_lattice`): `"sparse"`, or `"auto"` on an analytic world (no voxel
/// map) whose dense lattice has more than [`AUTO_SPARSE_NODES`] nodes. Errors:
/// `"sparse"` on a world with a voxel map (its cells are the world: there is nothing to
/// evaluate lazily).
pub fn use_sparse(scn: &Scenario, choice: crate::params::GridChoice) -> crate::error::Result<bool> {
    use crate::params::GridChoice;
    let w = &scn.world;
    match choice {
        GridChoice::Dense => Ok(false),
        GridChoice::Sparse if w.map.is_some() => Err(crate::error::Error::param(
            "grid",
            "sparse",
            "needs an analytic world (this one has a voxel map: use dense or auto)",
        )),
        GridChoice::Sparse => Ok(true),
        GridChoice::Auto => Ok(w.map.is_none() && dense_nodes(w) > AUTO_SPARSE_NODES),
    }
}

/// The node count of `world`'s dense lattice (nodes per axis multiplied), saturating.
pub fn dense_nodes(world: &crate::world::World) -> u128 {
    let mut n = 1u128;
    for k in 0..world.dim {
        let per = ((world.bounds[k][1] - world.bounds[k][0]) / world.resolution + 1e-9).floor() as u128;
        n = n.saturating_mul(per.saturating_add(1));
    }
    n
}

/// [`use_sparse`] with the `grid` parameter of `cfg` (read alone: the planner reads and
/// checks the rest). Planners without a grid search never use the sparse lattice.
pub fn config_uses_sparse(scn: &Scenario, cfg: &crate::scenario::PlannerConfig) -> crate::error::Result<bool> {
    if !["astar", "theta_star", "hybrid"].contains(&cfg.name.as_str()) {
        return Ok(false);
    }
    let choice = crate::params::GridChoice::read(&mut crate::params::ParamReader::new(&cfg.params))?;
    use_sparse(scn, choice)
}
