//! Sensing in unknown environments (apf.md section 6, mission.md constraint 5): the UAV
//! knows only what it has sensed within its sensor range.
//!
//! - Analytic worlds ([`KnownShapes`]): an obstacle becomes known when its surface is
//!   within range and visible, i.e. the segment from the UAV to the obstacle's nearest
//!   surface point is not blocked by another obstacle of the true world.
//! - Grid and voxel worlds ([`KnownGrid`]): ray casting (Amanatides-Woo traversal) from
//!   the UAV to every cell of the boundary of the range box; cells a ray passes are known
//!   free, the first blocked cell it meets is known blocked and stops it.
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
use crate::termination::{Deadline, Stop};
use crate::validity::ShapeIndex;
use crate::world::World;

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
}

/// A node no ray has reached.
pub const UNKNOWN: u8 = 0;
/// A node a ray passed through.
pub const FREE: u8 = 1;
/// A node a ray stopped at: blocked in the true map.
pub const BLOCKED: u8 = 2;

impl KnownGrid {
    /// All unknown, with the geometry of `truth`.
    pub fn new(truth: &Grid) -> Self {
        KnownGrid {
            dim: truth.dim,
            size: truth.size,
            origin: truth.origin,
            resolution: truth.resolution,
            state: vec![UNKNOWN; truth.len()],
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

    /// Casts rays from `p` to every cell on the boundary of the box of half-size `range`
    /// (clipped to the grid); returns the newly known blocked node indices.
    pub fn sense(&mut self, truth: &Grid, p: P3, range: f64) -> Vec<usize> {
        self.sense_until(truth, p, range, &Deadline::never()).unwrap_or_default()
    }

    /// As [`KnownGrid::sense`], stopping at `deadline` (checked every 16 rays).
    pub fn sense_until(&mut self, truth: &Grid, p: P3, range: f64, deadline: &Deadline) -> Result<Vec<usize>, Stop> {
        let mut ticker = deadline.ticker(16);
        let r = self.resolution;
        let h = (range / r).ceil() as i64;
        let dim = self.dim;
        let mut c0 = [0i64; 3];
        for k in 0..dim {
            c0[k] = ((p[k] - self.origin[k]) / r).round() as i64;
        }
        let lo: [i64; 3] = std::array::from_fn(|k| if k < dim { (c0[k] - h).max(0) } else { 0 });
        let hi: [i64; 3] = std::array::from_fn(|k| if k < dim { (c0[k] + h).min(self.size[k] as i64 - 1) } else { 0 });
        let mut new = Vec::new();
        for z in lo[2]..=hi[2] {
            let z_face = dim == 3 && (z == lo[2] || z == hi[2]);
            for y in lo[1]..=hi[1] {
                let full = z_face || y == lo[1] || y == hi[1];
                // A whole row on a face, else the row's two ends.
                let step = if full { 1 } else { (hi[0] - lo[0]).max(1) };
                let mut x = lo[0];
                while x <= hi[0] {
                    let target =
                        [self.origin[0] + x as f64 * r, self.origin[1] + y as f64 * r, self.origin[2] + z as f64 * r];
                    ticker.tick("sensing")?;
                    self.cast(truth, p, target, range, &mut new);
                    x += step;
                }
            }
        }
        Ok(new)
    }

    /// Amanatides-Woo traversal from `a` towards `b`, at most `range` metres.
    fn cast(&mut self, truth: &Grid, a: P3, b: P3, range: f64, new: &mut Vec<usize>) {
        let r = self.resolution;
        let dim = self.dim;
        // Continuous cell coordinates: node c covers [c - 0.5, c + 0.5).
        let mut u = [0.0; 3];
        let mut dir = [0.0; 3];
        for k in 0..dim {
            u[k] = (a[k] - self.origin[k]) / r + 0.5;
            dir[k] = (b[k] - a[k]) / r;
        }
        let len = (0..dim).map(|k| dir[k] * dir[k]).sum::<f64>().sqrt();
        if len < 1e-12 {
            return;
        }
        for d in dir.iter_mut().take(dim) {
            *d /= len;
        }
        let tmax_total = (range / r).min(len);
        let mut cell = [0i64; 3];
        let mut step = [0i64; 3];
        let mut t_next = [f64::INFINITY; 3];
        let mut t_delta = [f64::INFINITY; 3];
        for k in 0..dim {
            cell[k] = u[k].floor() as i64;
            if dir[k] > 0.0 {
                step[k] = 1;
                t_delta[k] = 1.0 / dir[k];
                t_next[k] = ((cell[k] + 1) as f64 - u[k]) / dir[k];
            } else if dir[k] < 0.0 {
                step[k] = -1;
                t_delta[k] = -1.0 / dir[k];
                t_next[k] = (u[k] - cell[k] as f64) / -dir[k];
            }
        }
        // The flat index walks with the cell: one stride per axis step. An axis the ray
        // does not move along (z in 2D) keeps `t_next = inf` and is never chosen.
        let n = [self.size[0] as i64, self.size[1] as i64, self.size[2] as i64];
        let stride = [1i64, n[0], n[0] * n[1]];
        if (0..dim).any(|k| cell[k] < 0 || cell[k] >= n[k]) {
            return;
        }
        let mut idx = (cell[0] + stride[1] * cell[1] + stride[2] * cell[2]) as usize;
        let (state, blocked) = (&mut self.state[..], &truth.blocked[..]);
        // Each iteration moves one cell; a ray crosses at most 3 * (range / r + 1) cells.
        let max_iter = 3 * (tmax_total as usize + 2);
        for _ in 0..max_iter {
            if blocked[idx] {
                if state[idx] != BLOCKED {
                    state[idx] = BLOCKED;
                    new.push(idx);
                }
                return;
            }
            state[idx] = FREE;
            // The axis whose cell boundary comes first (ties: the lowest axis).
            let k = if t_next[0] <= t_next[1] {
                if t_next[0] <= t_next[2] {
                    0
                } else {
                    2
                }
            } else if t_next[1] <= t_next[2] {
                1
            } else {
                2
            };
            if t_next[k] > tmax_total {
                return;
            }
            cell[k] += step[k];
            if cell[k] < 0 || cell[k] >= n[k] {
                return;
            }
            idx = (idx as i64 + step[k] * stride[k]) as usize;
            t_next[k] += t_delta[k];
        }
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
