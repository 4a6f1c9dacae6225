//! Sensing in unknown environments (apf.md section 6, mission.md constraint 5): the UAV
//! knows only what it has sensed within its sensor range.
//!
//! - Analytic worlds ([`KnownShapes`]): an obstacle becomes known when its surface is
//!   within range and visible, i.e. the segment from the UAV to the obstacle's nearest
//!   surface point is not blocked by another obstacle of the true world.
//! - Grid and voxel worlds ([`KnownGrid`]): ray casting ([`crate::grid_walk`], exact at
//!   edges and corners) from the centre of the UAV's node to every cell of the boundary of
//!   the range box, cut at the range; cells a ray passes are known free, the first blocked
//!   cell it meets (or grazes at an edge) is known blocked and stops it. The rays are cast
//!   once, as a trie of the cells they share, and each sensing walks that trie once; a
//!   node already sensed from is not sensed again (nothing would be new).
//!
//! Collisions are never checked against what is known: planners check the true world.
//!
//! ```
//! use skyroute_core::{sensing::KnownShapes, shapes::Shape, world::World};
//! let mut w = World::empty(2, [[0.0, 50.0], [0.0, 50.0], [0.0, 0.0]], 1.0);
//! w.obstacles.push(Shape::Circle { center: [10.0, 0.0, 0.0], radius: 2.0 }); // 8 m away
//! w.obstacles.push(Shape::Circle { center: [40.0, 0.0, 0.0], radius: 2.0 }); // 38 m away
//! let mut k = KnownShapes::new(w.obstacles.len());
//! assert_eq!(k.sense(&w, [0.0, 0.0, 0.0], 15.0), vec![0]);
//! assert!(k.is_known(0) && !k.is_known(1));
//! ```

use crate::geom::{dist, P3};
use crate::grid::Grid;
use crate::grid_walk::{walk, Ties};
use crate::termination::{Deadline, Stop};
use crate::validity::ShapeIndex;
use crate::world::World;
use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex};

/// Which analytic obstacles are known.
#[derive(Debug, Clone, PartialEq)]
pub struct KnownShapes {
    known: Vec<bool>,
    /// Indices in the order they were sensed.
    pub order: Vec<usize>,
    /// The world's shapes by bounding box (built at the first sensing): a sensing looks
    /// only at the shapes within its range, never at every shape of the world.
    index: Option<ShapeIndex>,
}

impl KnownShapes {
    /// Nothing known among `n` obstacles.
    pub fn new(n: usize) -> Self {
        KnownShapes { known: vec![false; n], order: vec![], index: None }
    }

    /// Everything known (a known environment).
    pub fn all(n: usize) -> Self {
        KnownShapes { known: vec![true; n], order: (0..n).collect(), index: None }
    }

    /// True when obstacle `i` of the world has been sensed.
    #[inline]
    pub fn is_known(&self, i: usize) -> bool {
        self.known.get(i).copied().unwrap_or(false)
    }

    /// Number of known obstacles.
    pub fn count(&self) -> usize {
        self.order.len()
    }

    /// Senses from `p` with range `range`; returns the newly known obstacle indices.
    pub fn sense(&mut self, world: &World, p: P3, range: f64) -> Vec<usize> {
        self.sense_until(world, p, range, &Deadline::never()).unwrap_or_default()
    }

    /// As [`KnownShapes::sense`], stopping at `deadline` (checked every 256 visibility
    /// tests: with many obstacles in range a sensing costs `O(k^2)` of them, `k` the
    /// obstacles in range). Only the shapes whose bounding box is within `range` are
    /// looked at (a query on the index of the world's shapes, [`ShapeIndex`]): an
    /// obstacle out of range is never sensed, and only an obstacle nearer than one in
    /// range can hide it. The obstacles found before the stop stay known.
    pub fn sense_until(&mut self, world: &World, p: P3, range: f64, deadline: &Deadline) -> Result<Vec<usize>, Stop> {
        let dim = world.dim;
        let mut ticker = deadline.ticker(256);
        let d: Vec<(usize, f64)> = self
            .near(world, p, range, deadline)?
            .into_iter()
            .map(|i| (i, world.obstacles[i].signed_distance(p, dim).0))
            .collect();
        let mut new = Vec::new();
        for &(i, di) in &d {
            ticker.tick("sensing")?;
            if self.known[i] || di > range {
                continue;
            }
            let q = world.obstacles[i].nearest_point(p, dim);
            // Only an obstacle nearer than obstacle i can hide its nearest point.
            let mut visible = true;
            for &(j, dj) in &d {
                if j != i && dj < di {
                    ticker.tick("sensing")?;
                    if segment_hits(world, j, p, q) {
                        visible = false;
                        break;
                    }
                }
            }
            if visible {
                self.known[i] = true;
                self.order.push(i);
                new.push(i);
            }
        }
        Ok(new)
    }

    /// The indices, ascending, of the world's shapes whose bounding box is within
    /// `reach` of `p` (the index is built on the first call, for this world).
    fn near(&mut self, world: &World, p: P3, reach: f64, deadline: &Deadline) -> Result<Vec<usize>, Stop> {
        if self.index.as_ref().is_none_or(|x| x.len() != world.obstacles.len()) {
            self.index = Some(ShapeIndex::new_until(&world.obstacles, world.dim, deadline)?);
        }
        Ok(self.index.as_ref().map(|x| x.near(p, reach)).unwrap_or_default())
    }
}

impl KnownShapes {
    /// The obstacles not yet known that the next move `p -> q` of the UAV (inflated by
    /// `inflation`) would enter first, when a sensor at `p` of range `range` sees them:
    /// they are marked known and returned (the move must then not be flown as planned).
    ///
    /// [`KnownShapes::sense`] looks at each obstacle's nearest point only, and another
    /// obstacle can hide that point (one that overlaps it holds it inside) while the part
    /// of it the move enters is in plain view. Soundly: let `x` be the last point of the
    /// move that keeps `inflation` from every obstacle and `s` the nearest point of the
    /// obstacle entered there; every point of the segment `p -> s` but `s` is closer than
    /// `inflation` to the segment `p -> x`, which is clear of every obstacle by
    /// `inflation`, so nothing hides `s`, and it is in range when `|p - s| <= range`.
    pub fn sense_move(&mut self, world: &World, p: P3, q: P3, range: f64, inflation: f64) -> Vec<usize> {
        let dim = world.dim;
        let mut first: Option<(f64, usize)> = None;
        for i in self.near(world, p, range, &Deadline::never()).unwrap_or_default() {
            let s = &world.obstacles[i];
            if s.signed_distance(p, dim).0 > range || s.segment_clear(p, q, inflation, dim) {
                continue;
            }
            // The parameter where the move enters obstacle i (bisection on the exact test).
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for _ in 0..48 {
                let m = 0.5 * (lo + hi);
                if s.segment_clear(p, crate::geom::lerp(p, q, m), inflation, dim) {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            if first.is_none_or(|(t, _)| lo < t) {
                first = Some((lo, i));
            }
        }
        let Some((t, i)) = first else { return Vec::new() };
        if self.known[i] {
            return Vec::new();
        }
        let x = crate::geom::lerp(p, q, t);
        let s = world.obstacles[i].nearest_point(x, dim);
        if dist(p, s) > range {
            return Vec::new();
        }
        self.known[i] = true;
        self.order.push(i);
        vec![i]
    }
}

/// True when the open segment `a -> b` enters obstacle `j` (sphere tracing on its exact
/// distance; the step floor bounds the loop at `1000 * |ab| / resolution + 2`).
fn segment_hits(world: &World, j: usize, a: P3, b: P3) -> bool {
    let s = &world.obstacles[j];
    let len = dist(a, b);
    let floor = 1e-3 * world.resolution;
    let mut t = 0.0;
    while t < len - floor {
        let u = t / len;
        let p = crate::geom::lerp(a, b, u);
        let c = s.signed_distance(p, world.dim).0;
        if c <= 0.0 {
            return true;
        }
        t += c.max(floor);
    }
    false
}

/// Knowledge of a grid: 0 unknown, 1 known free, 2 known blocked, per node.
#[derive(Debug, Clone, PartialEq)]
pub struct KnownGrid {
    /// The world dimension (2 or 3).
    pub dim: usize,
    /// Nodes per axis (1 on the unused z axis of a 2D grid).
    pub size: [usize; 3],
    /// The position of node `(0, 0, 0)`.
    pub origin: P3,
    /// The node spacing, metres.
    pub resolution: f64,
    /// Per node ([`Grid`]'s layout): [`UNKNOWN`], [`FREE`] or [`BLOCKED`].
    pub state: Vec<u8>,
    /// The rays of the last range sensed with ([`RayTree`], shared by every grid), and
    /// each trie node's offset in this grid's flat index.
    rays: Option<(Arc<RayTree>, Vec<i64>)>,
    /// The nodes sensed from (with `rays`): sensing again from one finds nothing new.
    sensed_from: HashSet<usize>,
}

/// A node no ray has reached.
pub const UNKNOWN: u8 = 0;
/// A node a ray passed through.
pub const FREE: u8 = 1;
/// A node a ray stopped at: blocked in the true map.
pub const BLOCKED: u8 = 2;

/// The sensor's rays from a node, cast once for a range and a grid layout and kept as a
/// trie of the cells they pass, in preorder: a cell shared by the first cells of many rays
/// is one node of the trie, so a sensing visits each cell of the fan once per distinct
/// way in, instead of once per ray.
///
/// **The rays.** One ray from the node's centre to the centre of every cell on the
/// boundary of the cube (square in 2D) of half-size `h = ceil(range / resolution)`
/// cells, cut at `range`: `(2h + 1)^3 - (2h - 1)^3` rays in 3D (2,402 at `h = 10`),
/// `8h` in 2D. Their spacing is one cell at the cube's boundary, at least `h` cells from
/// the node, so within range (`<= h` cells) neighbouring rays are at most one cell apart:
/// every cell within range of which a face is in view is met by a ray. A uniform set of
/// directions (a Fibonacci sphere) needs the same count for that spacing at the range,
/// `4 pi h^2 / (1 cell)^2` ~ 1,257 at `h = 10` against the cube's 2,402, but its rays
/// would not be the cells' own: each walk is a [`grid_walk::walk`] from a cell centre, so
/// the cube's rays (which end at cell centres) tie exactly at the edges and corners the
/// geometry passes, and the [`Ties::Supercover`] rule stops a ray at a blocked cell it
/// only grazes (it never sees through the crack between two blocked cells sharing an
/// edge).
///
/// **A sensing** walks the trie once: a cell outside the grid or blocked in the truth
/// ends every ray through it (its subtree is skipped; a blocked one becomes known
/// blocked), any other is known free. That is exactly casting every ray, in
/// `O(trie nodes)` (about 10 per ray at `h = 10`, against ~17 cells per ray walked).
#[derive(Debug, Clone, PartialEq)]
struct RayTree {
    dim: usize,
    /// Half-size of the ray cube, cells.
    h: i64,
    /// The range the rays are cut at, in cells.
    range_cells: f64,
    /// The trie in preorder.
    nodes: Vec<RayNode>,
}

/// One cell of the ray trie.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RayNode {
    /// Offset from the sensing node, cells.
    off: [i32; 3],
    /// Preorder index just past this node's subtree.
    next: u32,
}

/// The ray tries built so far, by dimension and range (cells): a flight senses with one
/// range, and every flight with that range shares its trie.
static RAY_TREES: Mutex<Vec<Arc<RayTree>>> = Mutex::new(Vec::new());

impl RayTree {
    /// The shared trie of range `range_cells` (cells) in `dim` dimensions.
    fn shared(dim: usize, range_cells: f64) -> Arc<RayTree> {
        let mut trees = RAY_TREES.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(t) = trees.iter().find(|t| t.dim == dim && t.range_cells == range_cells) {
            return t.clone();
        }
        let t = Arc::new(RayTree::new(dim, range_cells));
        if trees.len() >= 16 {
            trees.remove(0);
        }
        trees.push(t.clone());
        t
    }

    /// The rays of range `range_cells` (cells).
    fn new(dim: usize, range_cells: f64) -> Self {
        let h = range_cells.ceil().max(1.0) as i64;
        let zr = if dim == 3 { h } else { 0 };
        let mut children: Vec<Vec<u32>> = vec![vec![]];
        let mut offs: Vec<[i32; 3]> = vec![[0; 3]];
        let mut index: HashMap<(u32, [i32; 3]), u32> = HashMap::new();
        let centre = [0.5, 0.5, 0.5];
        let budget = 7 * (3 * h as usize + 3);
        for z in -zr..=zr {
            for y in -h..=h {
                for x in -h..=h {
                    if x.abs().max(y.abs()).max(z.abs()) != h {
                        continue;
                    }
                    let b = [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
                    let len = ((x * x + y * y + z * z) as f64).sqrt();
                    let t_end = (range_cells / len).min(1.0);
                    let mut at = 0u32;
                    walk(centre, b, t_end, Ties::Supercover, budget, |c, _| {
                        let off = [c[0] as i32, c[1] as i32, c[2] as i32];
                        if off == [0; 3] {
                            return true;
                        }
                        at = *index.entry((at, off)).or_insert_with(|| {
                            let id = offs.len() as u32;
                            offs.push(off);
                            children.push(vec![]);
                            children[at as usize].push(id);
                            id
                        });
                        true
                    });
                }
            }
        }
        // Preorder, with each node's subtree end.
        let mut nodes = Vec::with_capacity(offs.len());
        let mut stack: Vec<(u32, bool)> = vec![(0, false)];
        let mut open: Vec<usize> = Vec::new();
        while let Some((id, done)) = stack.pop() {
            if done {
                let k = open.pop().unwrap_or(0);
                nodes[k] = RayNode { next: nodes.len() as u32, ..nodes[k] };
                continue;
            }
            let o = offs[id as usize];
            open.push(nodes.len());
            nodes.push(RayNode { off: o, next: 0 });
            stack.push((id, true));
            for &ch in children[id as usize].iter().rev() {
                stack.push((ch, false));
            }
        }
        RayTree { dim, h, range_cells, nodes }
    }
}

impl KnownGrid {
    /// All unknown, with the geometry of `truth`.
    pub fn new(truth: &Grid) -> Self {
        KnownGrid {
            dim: truth.dim,
            size: truth.size,
            origin: truth.origin,
            resolution: truth.resolution,
            state: vec![UNKNOWN; truth.len()],
            rays: None,
            sensed_from: HashSet::new(),
        }
    }

    /// The known map as an occupancy grid with unknown space assumed free.
    pub fn optimistic(&self) -> Grid {
        let mut g = Grid::new(self.dim, self.size, self.origin, self.resolution);
        for (b, &s) in g.blocked.iter_mut().zip(&self.state) {
            *b = s == BLOCKED;
        }
        g
    }

    /// Casts the sensor's rays (`RayTree`: to every cell on the boundary of the cube of
    /// half-size `range`, cut at `range`) from the centre of the node nearest `p`;
    /// returns the newly known blocked node indices. Sensing again from a node already
    /// sensed from (with the same range) finds nothing new and costs nothing: the rays and
    /// the truth are the same.
    pub fn sense(&mut self, truth: &Grid, p: P3, range: f64) -> Vec<usize> {
        self.sense_until(truth, p, range, &Deadline::never()).unwrap_or_default()
    }

    /// As [`KnownGrid::sense`], stopping at `deadline` (checked every 4,096 cells). A
    /// sensing stopped part way is not remembered as done.
    pub fn sense_until(&mut self, truth: &Grid, p: P3, range: f64, deadline: &Deadline) -> Result<Vec<usize>, Stop> {
        let r = self.resolution;
        let dim = self.dim;
        let mut new = Vec::new();
        let range_cells = range / r;
        if !(range_cells.is_finite() && range_cells > 0.0) {
            return Ok(new);
        }
        let mut c0 = [0i64; 3];
        for k in 0..dim {
            let u = ((p[k] - self.origin[k]) / r + 0.5).floor();
            if !(u >= 0.0 && u < self.size[k] as f64) {
                return Ok(new);
            }
            c0[k] = u as i64;
        }
        let n = [self.size[0] as i64, self.size[1] as i64, self.size[2] as i64];
        if self.rays.as_ref().is_none_or(|(t, _)| t.range_cells != range_cells) {
            let tree = RayTree::shared(dim, range_cells);
            let stride = [1i64, n[0], n[0] * n[1]];
            let flat = tree.nodes.iter().map(|nd| (0..3).map(|k| i64::from(nd.off[k]) * stride[k]).sum()).collect();
            self.rays = Some((tree, flat));
            self.sensed_from.clear();
        }
        let base = c0[0] + n[0] * (c0[1] + n[1] * c0[2]);
        if self.sensed_from.contains(&(base as usize)) {
            return Ok(new);
        }
        let Some((tree, flat)) = self.rays.as_ref() else { return Ok(new) };
        let h = tree.h;
        // Every cell of the ray cube is in the grid: no test per cell.
        let inside = (0..dim).all(|k| c0[k] - h >= 0 && c0[k] + h < n[k]);
        let (state, blocked) = (&mut self.state[..], &truth.blocked[..]);
        let nodes = &tree.nodes[..];
        let mut i = 0usize;
        let mut ticks = 0u32;
        while i < nodes.len() {
            ticks += 1;
            if ticks & 4095 == 0 {
                deadline.check("sensing")?;
            }
            let nd = nodes[i];
            if !inside
                && (0..3).any(|k| {
                    let c = c0[k] + i64::from(nd.off[k]);
                    c < 0 || c >= n[k]
                })
            {
                i = nd.next as usize;
                continue;
            }
            let idx = (base + flat[i]) as usize;
            if blocked[idx] {
                if state[idx] != BLOCKED {
                    state[idx] = BLOCKED;
                    new.push(idx);
                }
                i = nd.next as usize;
            } else {
                state[idx] = FREE;
                i += 1;
            }
        }
        self.sensed_from.insert(base as usize);
        Ok(new)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::Shape;

    #[test]
    fn hidden_obstacles_stay_unknown() {
        let mut w = World::empty(2, [[0.0, 50.0], [0.0, 50.0], [0.0, 0.0]], 1.0);
        w.obstacles.push(Shape::Circle { center: [6.0, 0.0, 0.0], radius: 3.0 });
        w.obstacles.push(Shape::Circle { center: [13.0, 0.0, 0.0], radius: 1.0 }); // behind 0
        w.obstacles.push(Shape::Circle { center: [0.0, 10.0, 0.0], radius: 1.0 }); // in view
        let mut k = KnownShapes::new(3);
        assert_eq!(k.sense(&w, [0.0, 0.0, 0.0], 20.0), vec![0, 2]);
        // Fly around: from above, obstacle 1 comes into view.
        assert_eq!(k.sense(&w, [13.0, 6.0, 0.0], 20.0), vec![1]);
        assert_eq!(k.count(), 3);
    }

    #[test]
    fn rays_stop_at_walls_and_at_range() {
        let mut g = Grid::new(2, [30, 30, 1], [0.0; 3], 1.0);
        for y in 0..30 {
            let i = g.index([10, y, 0]);
            g.blocked[i] = true;
        }
        let mut k = KnownGrid::new(&g);
        let new = k.sense(&g, [5.0, 15.0, 0.0], 8.0);
        assert!(!new.is_empty());
        assert_eq!(k.state[g.index([10, 15, 0])], BLOCKED);
        assert_eq!(k.state[g.index([7, 15, 0])], FREE);
        assert_eq!(k.state[g.index([12, 15, 0])], UNKNOWN); // behind the wall
        assert_eq!(k.state[g.index([5, 25, 0])], UNKNOWN); // out of range
        assert!(k.optimistic().blocked[g.index([10, 15, 0])]);
        assert!(!k.optimistic().blocked[g.index([12, 15, 0])]);
        // Sensing again from the same place finds nothing new.
        assert!(k.sense(&g, [5.0, 15.0, 0.0], 8.0).is_empty());
    }

    /// The trie walk is exactly casting every ray on its own ([`walk`] from the node's
    /// centre, stopped by a blocked cell or the grid's border), on random grids in 2D and
    /// 3D, from nodes inside and at the border; and sensing again from a node adds nothing.
    #[test]
    fn ray_trie_is_every_ray_cast() {
        let mut seed = 5u64;
        let mut rnd = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) as usize
        };
        for (dim, size, range) in [(2, [40, 30, 1], 7.5), (3, [24, 20, 18], 6.0), (3, [16, 16, 16], 4.2)] {
            let mut g = Grid::new(dim, size, [0.0; 3], 1.0);
            for b in g.blocked.iter_mut() {
                *b = rnd() % 100 < 12;
            }
            for _ in 0..12 {
                let c = [rnd() % size[0], rnd() % size[1], if dim == 3 { rnd() % size[2] } else { 0 }];
                let p = g.point(c);
                let mut k = KnownGrid::new(&g);
                let mut new = k.sense(&g, p, range);
                new.sort_unstable();
                // Brute force: each ray walked alone.
                let mut want = vec![UNKNOWN; g.len()];
                let h = range.ceil() as i64;
                let zr = if dim == 3 { h } else { 0 };
                let n = [size[0] as i64, size[1] as i64, size[2] as i64];
                let ci = [c[0] as i64, c[1] as i64, c[2] as i64];
                for z in -zr..=zr {
                    for y in -h..=h {
                        for x in -h..=h {
                            if x.abs().max(y.abs()).max(z.abs()) != h {
                                continue;
                            }
                            let len = ((x * x + y * y + z * z) as f64).sqrt();
                            let b = [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
                            walk([0.5; 3], b, (range / len).min(1.0), Ties::Supercover, 1000, |o, _| {
                                let q = [ci[0] + o[0], ci[1] + o[1], ci[2] + o[2]];
                                if (0..3).any(|a| q[a] < 0 || q[a] >= n[a]) {
                                    return false;
                                }
                                let i = g.index([q[0] as usize, q[1] as usize, q[2] as usize]);
                                if g.blocked[i] {
                                    want[i] = BLOCKED;
                                    return false;
                                }
                                want[i] = FREE;
                                true
                            });
                        }
                    }
                }
                assert_eq!(k.state, want, "dim {dim}, from {c:?}");
                let mut want_new: Vec<usize> = (0..g.len()).filter(|&i| want[i] == BLOCKED).collect();
                want_new.sort_unstable();
                assert_eq!(new, want_new);
                assert!(k.sense(&g, p, range).is_empty());
            }
        }
    }

    #[test]
    fn voxel_rays_in_3d() {
        let mut g = Grid::new(3, [20, 20, 20], [0.0; 3], 1.0);
        let i = g.index([10, 10, 10]);
        g.blocked[i] = true;
        let mut k = KnownGrid::new(&g);
        k.sense(&g, [5.0, 10.0, 10.0], 6.0);
        assert_eq!(k.state[i], BLOCKED);
        assert_eq!(k.state[g.index([11, 10, 10])], UNKNOWN);
        assert_eq!(k.state[g.index([7, 10, 10])], FREE);
    }
}
