//! The session's occupancy map: log-odds per cell as OctoMap keeps it (Hornung et al.,
//! "OctoMap: an efficient probabilistic 3D mapping framework based on octrees", Autonomous
//! Robots 2013), in hashed blocks ([`super::blocks`]) instead of an octree.
//!
//! - A measured point adds `hit` to its cell; every cell its ray passes before it adds
//!   `miss` (negative), so an obstacle that moves away is cleared by the rays that now
//!   pass through it. Values are clamped to `[clamp_min, clamp_max]`, so a cell seen
//!   occupied for a long time clears after a few misses, not after as many as it had hits.
//! - A scan updates each cell at most once, a hit before a miss (OctoMap's
//!   `computeUpdate`): the thousand rays through the cells near the sensor count once;
//!   it casts one ray per end cell (OctoMap's `discretize`), so the many pixels of a
//!   depth image that end in one cell cost one ray; and a ray walks from its end back to
//!   the sensor only until it meets a cell this scan already updated (Voxblox's fast
//!   integrator), so the cells near the sensor, which every ray passes, are walked about
//!   once.
//! - A cell is occupied when its log-odds exceed `occupied_threshold` (default 0, p = 0.5);
//!   a cell never observed is unknown, and the planner treats it as free.
//! - Memory is bounded: blocks farther than `keep_radius_m` from the last sensor position
//!   are dropped when the map holds more than `max_blocks` (a rolling map; the distance
//!   field treats what is dropped as cleared).
//!
//! Each change of a cell between occupied and not is recorded for the distance field.
//!
//! ```
//! use skyroute_core::session::map::{MapParams, OccupancyMap};
//! let mut m = OccupancyMap::new(3, [0.0; 3], [20.0, 20.0, 20.0], MapParams::default());
//! m.insert_points(&[[10.5, 1.5, 1.5]], [1.5, 1.5, 1.5], 15.0).unwrap();
//! assert!(m.is_occupied_point([10.5, 1.5, 1.5]));
//! assert!(m.is_free_point([5.5, 1.5, 1.5])); // on the ray
//! assert!(m.logodds_point([5.5, 5.5, 1.5]).is_none()); // never observed
//! ```

use crate::error::{Error, Result};
use crate::geom::P3;
use crate::session::blocks::{block_of, cell_of, unpack, BlockStore, Cell, SlotCache, BLOCK_CELLS, BLOCK_EDGE};
use crate::session::raycast::{clip_to_box, traverse};

/// The log-odds model and the memory bound of an [`OccupancyMap`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapParams {
    /// Edge of a cell, metres (the session uses the world's resolution by default).
    pub resolution_m: f64,
    /// Log-odds added by a hit (OctoMap: p = 0.7, 0.847).
    pub hit: f32,
    /// Log-odds added by a miss (OctoMap: p = 0.4, -0.405).
    pub miss: f32,
    /// Lowest log-odds (OctoMap: p = 0.12, -1.992).
    pub clamp_min: f32,
    /// Highest log-odds (OctoMap: p = 0.97, 3.476).
    pub clamp_max: f32,
    /// Occupied above this log-odds (0: p = 0.5).
    pub occupied_threshold: f32,
    /// Blocks kept before the far ones are dropped (8 x 8 x 8 cells, 3 KiB each).
    pub max_blocks: usize,
    /// Blocks within this distance of the sensor are never dropped, metres.
    pub keep_radius_m: f64,
}

impl Default for MapParams {
    fn default() -> Self {
        MapParams {
            resolution_m: 1.0,
            hit: 0.847,
            miss: -0.405,
            clamp_min: -1.992,
            clamp_max: 3.476,
            occupied_threshold: 0.0,
            max_blocks: 20_000,
            keep_radius_m: 100.0,
        }
    }
}

/// One block: log-odds and the scan that last updated each cell (0: never observed),
/// and the cells a ray of scan `ray_scan` ended in (a bit each).
#[derive(Debug, Clone)]
pub struct OccBlock {
    logodds: [f32; BLOCK_CELLS],
    stamp: [u32; BLOCK_CELLS],
    ray_scan: u32,
    ray_ends: [u64; BLOCK_CELLS / 64],
}

impl OccBlock {
    fn new() -> Self {
        OccBlock { logodds: [0.0; BLOCK_CELLS], stamp: [0; BLOCK_CELLS], ray_scan: 0, ray_ends: [0; BLOCK_CELLS / 64] }
    }

    /// True for the first ray of scan `scan` that ends in cell `i` (later ones are marked
    /// cast already).
    #[inline]
    fn first_ray_end(&mut self, scan: u32, i: usize) -> bool {
        if self.ray_scan != scan {
            self.ray_scan = scan;
            self.ray_ends = [0; BLOCK_CELLS / 64];
        }
        let (w, bit) = (i / 64, 1u64 << (i % 64));
        let first = self.ray_ends[w] & bit == 0;
        self.ray_ends[w] |= bit;
        first
    }
}

/// A ray stops after this many cells in a row that its scan already updated (see
/// [`OccupancyMap::insert_points`]).
pub const RAY_STOP_AFTER: u32 = 4;

/// A cell that changed between occupied (`true`) and not.
pub type Change = (Cell, bool);

/// The sparse log-odds map (see the module docs).
#[derive(Debug, Clone)]
pub struct OccupancyMap {
    params: MapParams,
    dim: usize,
    /// The world's lower corner: cell `[0, 0, 0]` starts there.
    origin: P3,
    /// The world's upper corner.
    upper: P3,
    /// Cells per axis inside the bounds (1 in z for a 2D world).
    cells: [i32; 3],
    blocks: BlockStore<OccBlock>,
    scan: u32,
    changes: Vec<Change>,
    version: u64,
    last_origin: P3,
    evicted: u64,
    /// Scratch of a scan: its rays (end point, end cell, return).
    rays: Vec<(P3, Cell, bool)>,
}

impl OccupancyMap {
    /// An empty map of the box `[lo, hi]` in a `dim`-dimensional world (2: one layer of
    /// cells at z = 0, whatever the z of the points).
    pub fn new(dim: usize, lo: P3, hi: P3, params: MapParams) -> Self {
        let r = params.resolution_m;
        let n = |k: usize| if dim == 2 && k == 2 { 1 } else { (((hi[k] - lo[k]) / r).ceil() as i32).max(1) };
        OccupancyMap {
            params,
            dim,
            origin: lo,
            upper: hi,
            cells: [n(0), n(1), n(2)],
            blocks: BlockStore::new(),
            scan: 0,
            changes: Vec::new(),
            version: 0,
            last_origin: lo,
            evicted: 0,
            rays: Vec::new(),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &MapParams {
        &self.params
    }

    /// Cell edge, metres.
    pub fn resolution(&self) -> f64 {
        self.params.resolution_m
    }

    /// The world's dimension (2 or 3).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Cells per axis inside the bounds.
    pub fn cells(&self) -> [i32; 3] {
        self.cells
    }

    /// Incremented by every scan that changed a cell between occupied and not.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Blocks dropped so far by the memory bound.
    pub fn evicted_blocks(&self) -> u64 {
        self.evicted
    }

    /// Allocated blocks.
    pub fn block_count(&self) -> usize {
        self.blocks.len()
    }

    /// Bytes the blocks hold (the map's memory, bar the hash index).
    pub fn memory_bytes(&self) -> usize {
        self.blocks.len() * (std::mem::size_of::<OccBlock>() + 8 + 16)
    }

    /// `p` in cell units (2D: z = 0.5, the middle of the one layer).
    #[inline]
    pub fn to_cell_units(&self, p: P3) -> P3 {
        let r = self.params.resolution_m;
        let z = if self.dim == 2 { 0.5 } else { (p[2] - self.origin[2]) / r };
        [(p[0] - self.origin[0]) / r, (p[1] - self.origin[1]) / r, z]
    }

    /// The cell holding `p` (any point: cells outside the bounds have coordinates too).
    #[inline]
    pub fn cell(&self, p: P3) -> Cell {
        let u = self.to_cell_units(p);
        [u[0].floor() as i32, u[1].floor() as i32, u[2].floor() as i32]
    }

    /// The centre of cell `c` (2D: z = 0).
    #[inline]
    pub fn center(&self, c: Cell) -> P3 {
        let r = self.params.resolution_m;
        let z = if self.dim == 2 { 0.0 } else { self.origin[2] + (c[2] as f64 + 0.5) * r };
        [self.origin[0] + (c[0] as f64 + 0.5) * r, self.origin[1] + (c[1] as f64 + 0.5) * r, z]
    }

    /// The cell of the bounds nearest `c` (each coordinate clamped).
    #[inline]
    pub fn clamp_cell(&self, c: Cell) -> Cell {
        std::array::from_fn(|k| c[k].clamp(0, self.cells[k] - 1))
    }

    /// True when `c` is inside the bounds.
    #[inline]
    pub fn in_bounds(&self, c: Cell) -> bool {
        (0..3).all(|k| c[k] >= 0 && c[k] < self.cells[k])
    }

    /// The log-odds of `c` (`None`: never observed).
    #[inline]
    pub fn logodds(&self, c: Cell) -> Option<f32> {
        let (k, i) = block_of(c);
        let b = self.blocks.get(k)?;
        (b.stamp[i] != 0).then_some(b.logodds[i])
    }

    /// The log-odds of the cell holding `p`.
    pub fn logodds_point(&self, p: P3) -> Option<f32> {
        self.logodds(self.cell(p))
    }

    /// True when `c` is occupied.
    #[inline]
    pub fn is_occupied(&self, c: Cell) -> bool {
        self.logodds(c).is_some_and(|l| l > self.params.occupied_threshold)
    }

    /// [`OccupancyMap::is_occupied`], the block found through `cache` (for passes that
    /// ask about many nearby cells; the cache is valid while the map is not changed).
    #[inline]
    pub fn is_occupied_cached(&self, cache: &mut SlotCache, c: Cell) -> bool {
        let (k, i) = block_of(c);
        let Some(slot) = cache.slot(&self.blocks, k) else { return false };
        let b = self.blocks.at(slot);
        b.stamp[i] != 0 && b.logodds[i] > self.params.occupied_threshold
    }

    /// Calls `f` with every occupied cell of the box of cells `[lo, hi]` (inclusive),
    /// visiting only the blocks that overlap it.
    pub fn for_each_occupied_in(&self, lo: Cell, hi: Cell, mut f: impl FnMut(Cell)) {
        let e = BLOCK_EDGE;
        let thr = self.params.occupied_threshold;
        for bz in lo[2].div_euclid(e)..=hi[2].div_euclid(e) {
            for by in lo[1].div_euclid(e)..=hi[1].div_euclid(e) {
                for bx in lo[0].div_euclid(e)..=hi[0].div_euclid(e) {
                    let (key, _) = block_of([bx * e, by * e, bz * e]);
                    let Some(b) = self.blocks.get(key) else { continue };
                    for i in 0..BLOCK_CELLS {
                        if b.stamp[i] == 0 || b.logodds[i] <= thr {
                            continue;
                        }
                        let c = cell_of(key, i);
                        if (0..3).all(|k| c[k] >= lo[k] && c[k] <= hi[k]) {
                            f(c);
                        }
                    }
                }
            }
        }
    }

    /// True when the cell holding `p` is occupied.
    pub fn is_occupied_point(&self, p: P3) -> bool {
        self.is_occupied(self.cell(p))
    }

    /// True when the cell holding `p` was observed and is not occupied.
    pub fn is_free_point(&self, p: P3) -> bool {
        self.logodds_point(p).is_some_and(|l| l <= self.params.occupied_threshold)
    }

    /// Every occupied cell (for tests and plots; linear in the allocated blocks).
    pub fn occupied_cells(&self) -> Vec<Cell> {
        let mut out = vec![];
        for &k in self.blocks.keys() {
            let b = self.blocks.get(k).expect("key of the store");
            for i in 0..BLOCK_CELLS {
                if b.stamp[i] != 0 && b.logodds[i] > self.params.occupied_threshold {
                    out.push(cell_of(k, i));
                }
            }
        }
        out
    }

    /// True when changes are recorded that [`OccupancyMap::take_changes`] has not taken.
    pub fn has_changes(&self) -> bool {
        !self.changes.is_empty()
    }

    /// How many changes are recorded that [`OccupancyMap::take_changes`] has not taken.
    pub fn pending_changes(&self) -> usize {
        self.changes.len()
    }

    /// The changes recorded since the last call, in order.
    pub fn take_changes(&mut self) -> Vec<Change> {
        std::mem::take(&mut self.changes)
    }

    /// Adds `delta` to cell `c` in block `slot` unless this scan already updated it;
    /// false when it had.
    #[inline]
    fn update(&mut self, slot: u32, i: usize, c: Cell, delta: f32) -> bool {
        let (scan, p) = (self.scan, self.params);
        let b = self.blocks.at_mut(slot);
        if b.stamp[i] == scan {
            return false;
        }
        let was = b.stamp[i] != 0 && b.logodds[i] > p.occupied_threshold;
        let l = (b.logodds[i] + delta).clamp(p.clamp_min, p.clamp_max);
        b.logodds[i] = l;
        b.stamp[i] = scan;
        let now = l > p.occupied_threshold;
        if now != was {
            self.changes.push((c, now));
        }
        true
    }

    fn next_scan(&mut self) {
        self.scan = self.scan.wrapping_add(1).max(1);
        if self.scan == 1 && !self.blocks.is_empty() {
            // 2^32 scans: restart the stamps (never in practice; kept correct).
            for &k in self.blocks.keys().to_vec().iter() {
                if let Some(b) = self.blocks.get_mut(k) {
                    for s in b.stamp.iter_mut().filter(|s| **s != 0) {
                        *s = u32::MAX;
                    }
                }
            }
        }
    }

    /// Inserts a scan: `points` measured from the sensor at `origin` (both in the world
    /// frame, metres). Each point's cell is hit and the cells its ray passes before it
    /// are missed; a point farther than `max_range` (or outside the bounds) only clears
    /// its ray up to that range (or to the bounds).
    ///
    /// Errors: a non-finite coordinate names `points[i]`; an `origin` outside the bounds
    /// names `origin`; a `max_range` that is not positive names `max_range`.
    pub fn insert_points(&mut self, points: &[P3], origin: P3, max_range: f64) -> Result<()> {
        self.check_scan(origin, max_range)?;
        for (i, p) in points.iter().enumerate() {
            let n = if self.dim == 2 { 2 } else { 3 };
            if p[..n].iter().any(|x| !x.is_finite()) {
                return Err(Error::invalid(format!("points[{i}]"), &p[..n], "must be finite"));
            }
        }
        self.insert_checked(points.iter().map(|&p| (p, true)), origin, max_range);
        Ok(())
    }

    /// Checks a scan's origin and range.
    pub fn check_scan(&self, origin: P3, max_range: f64) -> Result<()> {
        let n = if self.dim == 2 { 2 } else { 3 };
        if origin[..n].iter().any(|x| !x.is_finite()) {
            return Err(Error::invalid("origin", &origin[..n], "must be finite"));
        }
        if (0..n).any(|k| origin[k] < self.origin[k] || origin[k] > self.upper[k]) {
            return Err(Error::invalid("origin", &origin[..n], "is outside the world bounds"));
        }
        if !(max_range.is_finite() && max_range > 0.0) {
            return Err(Error::invalid("max_range", max_range, "must be a positive number of metres"));
        }
        Ok(())
    }

    /// Inserts checked endpoints: `(p, true)` a return at `p`, `(p, false)` a ray with
    /// no return that clears up to `p`.
    pub(crate) fn insert_checked(&mut self, ends: impl Iterator<Item = (P3, bool)>, origin: P3, max_range: f64) {
        self.next_scan();
        let before = self.changes.len();
        let r = self.params.resolution_m;
        let o = self.to_cell_units(origin);
        let range_c = max_range / r;
        let eps = 1e-9;
        let hi = [self.cells[0] as f64 - eps, self.cells[1] as f64 - eps, self.cells[2] as f64 - eps];
        // The scan discretised (OctoMap's `discretize`): one ray per end cell (a bit per
        // cell in its block, no hash set), a return winning over a ray that only passes (the
        // hits go first). A depth image's thousands of pixels that end in one cell cast one
        // ray.
        let mut rays = std::mem::take(&mut self.rays);
        rays.clear();
        for (p, hit) in ends {
            let mut u = self.to_cell_units(p);
            let d = [u[0] - o[0], u[1] - o[1], u[2] - o[2]];
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let mut is_return = hit;
            if len > range_c {
                let s = range_c / len;
                u = [o[0] + d[0] * s, o[1] + d[1] * s, o[2] + d[2] * s];
                is_return = false;
            }
            let Some((_, t1)) = clip_to_box(o, u, [0.0; 3], hi) else { continue };
            if t1 < 1.0 {
                u = [o[0] + (u[0] - o[0]) * t1, o[1] + (u[1] - o[1]) * t1, o[2] + (u[2] - o[2]) * t1];
                is_return = false;
            }
            let end = [u[0].floor() as i32, u[1].floor() as i32, u[2].floor() as i32];
            rays.push((u, end, is_return));
        }
        // Hits first, so that a cell both hit and passed in this scan counts as hit.
        let mut last_key = u64::MAX;
        let mut last_slot = 0u32;
        for &(_, c, is_return) in &rays {
            if !is_return {
                continue;
            }
            let (k, i) = block_of(c);
            if k != last_key {
                last_slot = self.blocks.slot_or_insert_with(k, OccBlock::new);
                last_key = k;
            }
            self.update(last_slot, i, c, self.params.hit);
        }
        // Then the rays, their end cell left out when it is a return, each walked from its
        // end back to the sensor and stopped after `RAY_STOP_AFTER` cells in a row that this
        // scan already updated (Voxblox's fast integrator stops at the first): the rest of
        // its way is, to within a cell, the way of the rays that updated them, which walked
        // on to the sensor. The rays of a scan all meet at the sensor, so most of their cells
        // near it are shared: a 10,000-point cloud walks each cell a few times instead of
        // every ray walking all its cells, and updates 99.9 % of the cells an exhaustive
        // walk does (the test below); the few left are between rays and the next scans'.
        let (miss, scan) = (self.params.miss, self.scan);
        for &(u, end, is_return) in &rays {
            let (k, i) = block_of(end);
            let (mut lk, mut ls) = (k, self.blocks.slot_or_insert_with(k, OccBlock::new));
            if !self.blocks.at_mut(ls).first_ray_end(scan, i) {
                continue;
            }
            let mut run = 0u32;
            traverse(u, o, |c| {
                if c == end && is_return {
                    return true;
                }
                if !self.in_bounds(c) {
                    return true;
                }
                let (k, i) = block_of(c);
                if k != lk {
                    ls = self.blocks.slot_or_insert_with(k, OccBlock::new);
                    lk = k;
                }
                run = if self.update(ls, i, c, miss) { 0 } else { run + 1 };
                run < RAY_STOP_AFTER
            });
        }
        self.rays = rays;
        if self.changes.len() > before {
            self.version += 1;
        }
        self.last_origin = origin;
        self.evict(origin);
    }

    /// Drops the blocks farther than `keep_radius_m` from `center` when the map holds more
    /// than `max_blocks`; their occupied cells are recorded as cleared.
    fn evict(&mut self, center: P3) {
        if self.blocks.len() <= self.params.max_blocks {
            return;
        }
        let r = self.params.resolution_m;
        let half = BLOCK_EDGE as f64 * r / 2.0;
        let keep = self.params.keep_radius_m + half * 3f64.sqrt();
        let far: Vec<u64> = self
            .blocks
            .keys()
            .iter()
            .copied()
            .filter(|&k| {
                let b = unpack(k);
                let c = self.center([b[0] * BLOCK_EDGE, b[1] * BLOCK_EDGE, b[2] * BLOCK_EDGE]);
                let m = [c[0] - r / 2.0 + half, c[1] - r / 2.0 + half, c[2] - r / 2.0 + half];
                crate::geom::dist(m, center) > keep
            })
            .collect();
        let mut changed = false;
        for k in far {
            if let Some(b) = self.blocks.remove(k) {
                self.evicted += 1;
                for i in 0..BLOCK_CELLS {
                    if b.stamp[i] != 0 && b.logodds[i] > self.params.occupied_threshold {
                        self.changes.push((cell_of(k, i), false));
                        changed = true;
                    }
                }
            }
        }
        if changed {
            self.version += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> OccupancyMap {
        OccupancyMap::new(3, [0.0; 3], [30.0, 30.0, 30.0], MapParams::default())
    }

    #[test]
    fn a_moved_obstacle_is_cleared_by_the_rays_through_it() {
        let mut m = map();
        let o = [1.5, 10.5, 10.5];
        m.insert_points(&[[10.5, 10.5, 10.5]], o, 25.0).unwrap();
        assert!(m.is_occupied_point([10.5, 10.5, 10.5]));
        assert_eq!(m.take_changes(), vec![([10, 10, 10], true)]);
        // The obstacle moved: the returns now come from 20 m, through the old cell.
        m.insert_points(&[[20.5, 10.5, 10.5]], o, 25.0).unwrap();
        m.insert_points(&[[20.5, 10.5, 10.5]], o, 25.0).unwrap();
        assert!(m.is_occupied_point([10.5, 10.5, 10.5]), "two misses do not clear a hit (0.847 - 0.81 > 0)");
        m.insert_points(&[[20.5, 10.5, 10.5]], o, 25.0).unwrap();
        assert!(!m.is_occupied_point([10.5, 10.5, 10.5]));
        assert!(m.take_changes().contains(&([10, 10, 10], false)));
    }

    #[test]
    fn log_odds_are_clamped_so_a_long_seen_cell_clears_in_a_few_scans() {
        let mut m = map();
        let o = [1.5, 1.5, 1.5];
        for _ in 0..100 {
            m.insert_points(&[[8.5, 1.5, 1.5]], o, 25.0).unwrap();
        }
        assert_eq!(m.logodds_point([8.5, 1.5, 1.5]), Some(3.476));
        let mut scans = 0;
        while m.is_occupied_point([8.5, 1.5, 1.5]) {
            m.insert_points(&[[20.5, 1.5, 1.5]], o, 25.0).unwrap();
            scans += 1;
        }
        assert_eq!(scans, 9); // ceil(3.476 / 0.405)
        assert_eq!(m.logodds_point([1.5, 1.5, 1.5]), Some(-1.992), "near the sensor: clamped low");
    }

    #[test]
    fn one_scan_updates_a_cell_once_and_a_hit_wins() {
        let mut m = map();
        let o = [1.5, 1.5, 1.5];
        // Many rays through the same cells and a hit on a cell another ray passes.
        let pts: Vec<P3> = (0..50).map(|_| [12.5, 1.5, 1.5]).chain([[6.5, 1.5, 1.5]]).collect();
        m.insert_points(&pts, o, 25.0).unwrap();
        assert_eq!(m.logodds_point([3.5, 1.5, 1.5]), Some(-0.405));
        assert_eq!(m.logodds_point([6.5, 1.5, 1.5]), Some(0.847));
    }

    #[test]
    fn points_beyond_range_clear_up_to_the_range_only() {
        let mut m = map();
        m.insert_points(&[[25.5, 1.5, 1.5]], [1.5, 1.5, 1.5], 10.0).unwrap();
        assert!(m.is_free_point([10.5, 1.5, 1.5]));
        assert!(m.logodds_point([12.5, 1.5, 1.5]).is_none());
        assert!(!m.is_occupied_point([25.5, 1.5, 1.5]));
    }

    #[test]
    fn bad_scans_are_errors_naming_the_argument() {
        let mut m = map();
        let e = m.insert_points(&[[1.0, f64::NAN, 1.0]], [1.0; 3], 10.0).unwrap_err();
        assert_eq!(e.field(), "points[0]");
        assert_eq!(m.insert_points(&[], [-1.0, 1.0, 1.0], 10.0).unwrap_err().field(), "origin");
        assert_eq!(m.insert_points(&[], [1.0; 3], 0.0).unwrap_err().field(), "max_range");
    }

    #[test]
    fn far_blocks_are_dropped_and_their_obstacles_reported_cleared() {
        let p = MapParams { max_blocks: 4, keep_radius_m: 10.0, ..MapParams::default() };
        let mut m = OccupancyMap::new(3, [0.0; 3], [200.0, 20.0, 20.0], p);
        m.insert_points(&[[4.5, 4.5, 4.5]], [0.5, 4.5, 4.5], 20.0).unwrap();
        m.take_changes();
        for x in (20..190).step_by(10) {
            let o = [x as f64 + 0.5, 4.5, 4.5];
            m.insert_points(&[[o[0] + 3.0, 4.5, 4.5]], o, 20.0).unwrap();
        }
        assert!(m.block_count() <= 8, "{} blocks", m.block_count());
        assert!(!m.is_occupied_point([4.5, 4.5, 4.5]));
        assert!(m.take_changes().contains(&([4, 4, 4], false)));
    }

    /// A ray stops after a few cells its scan already updated: on a 10,000-point cloud in
    /// a 15 m ball, at least 99.5 % of the cells an exhaustive walk of one ray per end
    /// cell passes are updated, and every end cell is.
    #[test]
    fn stopped_rays_update_nearly_every_cell_an_exhaustive_walk_does() {
        let mut m = OccupancyMap::new(3, [0.0; 3], [60.0; 3], MapParams::default());
        let mut rng = 7u64;
        let mut r = || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let o = [30.0, 30.0, 20.0];
        let pts: Vec<P3> = (0..10_000)
            .map(|_| {
                let d = [r() - 0.5, r() - 0.5, r() - 0.5];
                let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let l = 2.0 + 13.0 * r();
                [o[0] + d[0] / n * l, o[1] + d[1] / n * l, o[2] + d[2] / n * l]
            })
            .collect();
        m.insert_points(&pts, o, 15.0).unwrap();
        // The exhaustive walk of one ray per end cell (OctoMap's discretised scan).
        let (mut exact, mut ends) = (std::collections::HashSet::new(), std::collections::HashSet::new());
        for p in pts.iter().filter(|p| ends.insert(p.map(|x| x.floor() as i32))) {
            traverse(o, *p, |c| {
                exact.insert(c);
                true
            });
        }
        let covered = exact.iter().filter(|&&c| m.logodds(c).is_some()).count();
        assert!(covered as f64 >= 0.995 * exact.len() as f64, "{covered} of {}", exact.len());
        assert!(pts.iter().all(|&p| m.is_occupied_point(p)));
    }
}
