//! Validity checking, a base noun every planner and pass uses (OMPL's
//! `StateValidityChecker` and `MotionValidator`): the obstacles of a world inflated by
//! the UAV's `radius + margin` as one set, with the point clearance, the exact segment
//! test ([`ObstacleSet::segment_clear`]) and the exact segment clearance
//! ([`ObstacleSet::segment_min_clearance`]); the blocked voxels of a grid as one
//! obstacle ([`VoxelSet`]). The potential fields read the same set for their forces.
//!
//! ```
//! use skyroute_core::shapes::Shape;
//! use skyroute_core::validity::ObstacleSet;
//! use skyroute_core::world::World;
//! let mut w = World::empty(2, [[0.0, 20.0], [0.0, 20.0], [0.0, 0.0]], 1.0);
//! w.obstacles.push(Shape::Circle { center: [10.0, 10.0, 0.0], radius: 2.0 });
//! let obs = ObstacleSet::truth(&w, 1.0);
//! assert!(obs.segment_clear([0.0, 13.0, 0.0], [20.0, 13.0, 0.0]));
//! assert!(!obs.segment_clear([0.0, 12.9, 0.0], [20.0, 12.9, 0.0]));
//! let c = obs.segment_min_clearance([0.0, 14.0, 0.0], [20.0, 14.0, 0.0]);
//! assert!((c - 1.0).abs() < 1e-9);
//! ```

use crate::error::Result;
use crate::geom::{add, dist, dot, scale, sub, unit, P3};
use crate::grid::DistanceField;
pub use crate::shape_index::ShapeIndex;
use crate::shape_index::{clearance_bound, BoxGrid};
use crate::shapes::Shape;
use crate::termination::{Deadline, Limits, Stop};
pub use crate::voxel_set::VoxelSet;
use crate::world::World;
/// One obstacle as the force laws see it at a point `p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// `d_i(p) - inflation`: the clearance of the UAV's disc/sphere, *not* clamped
    /// (callers clamp at `rho_min`).
    pub clearance: f64,
    /// Outward unit normal `n_i(p)` (the gradient of `d_i`).
    pub normal: P3,
}

/// The obstacles a potential field reacts to, inflated by the UAV's `radius + margin`:
/// analytic shapes (all of a world, or the subset known so far) with their bounding
/// boxes for a cheap range test, and optionally a grid world's [`DistanceField`]
/// (a MovingAI map), which acts as one obstacle: its interpolated distance and gradient
/// at `p`, so a step costs O(1) in the number of blocked cells.
///
/// Sets of many shapes ([`ObstacleSet::from_world`] with 32 or more, or after
/// [`ObstacleSet::build_index`]) keep the one spatial index of shapes
/// ([`crate::shape_index`]: a uniform x-y grid of the boxes grown by the inflation), so a
/// point query visits the cells around `p` and a segment test the cells its shadow
/// crosses, not every shape; the answers are those of the scan over every shape.
#[derive(Debug, Clone)]
pub struct ObstacleSet<'a> {
    dim: usize,
    inflation: f64,
    shapes: Vec<&'a Shape>,
    /// Per shape, its bounding box over the first `dim` axes.
    boxes: Vec<(P3, P3)>,
    /// Per shape, a ball holding it over the first `dim` axes (centre, radius; infinite
    /// for shapes unbounded in z): the cheap first test of a segment.
    balls: Vec<(P3, f64)>,
    field: Option<&'a DistanceField>,
    voxels: Option<VoxelSet<'a>>,
    grid: Option<BoxGrid>,
}

impl<'a> ObstacleSet<'a> {
    /// No obstacle known.
    pub fn empty(dim: usize, inflation: f64) -> Self {
        ObstacleSet {
            dim,
            inflation,
            shapes: Vec::new(),
            boxes: Vec::new(),
            balls: Vec::new(),
            field: None,
            voxels: None,
            grid: None,
        }
    }

    /// Every obstacle of `world` (the known-environment case): its shapes (each exact copy
    /// once, [`World::distinct_obstacles`]) and, for a grid world, its map's distance
    /// field (computed once and cached by the grid).
    pub fn from_world(world: &'a World, inflation: f64) -> Result<Self> {
        Self::from_world_within(world, inflation, &Limits::default()).map_err(Stop::into_error)
    }

    /// As [`ObstacleSet::from_world`], within `limits` (the map's distance field is the
    /// part that can take long or be large).
    pub fn from_world_within(world: &'a World, inflation: f64, limits: &Limits) -> Result<Self, Stop> {
        let stage = "building the obstacle index";
        let mut ticker = limits.deadline.ticker(256);
        let mut s = Self::empty(world.dim, inflation);
        for i in world.distinct_obstacles_until(&limits.deadline)? {
            ticker.tick(stage)?;
            s.push(&world.obstacles[i]);
        }
        if s.len() >= 32 {
            s.build_index_until(&limits.deadline)?;
        }
        limits.deadline.check(stage)?;
        if let Some(m) = &world.map {
            s.set_field(Some(m.distance_field_within(limits)?));
        }
        Ok(s)
    }

    /// Every obstacle of `world` as the final checks see it: its shapes and, for a grid
    /// world, its map's blocked cells by exact cell-box distances ([`VoxelSet`], not the
    /// interpolated field), so [`ObstacleSet::segment_clear`] and
    /// [`ObstacleSet::segment_min_clearance`] are exact for shapes and certified for maps.
    pub fn truth(world: &'a World, inflation: f64) -> Self {
        Self::truth_within(world, inflation, &Deadline::never()).expect("no deadline, no stop")
    }

    /// As [`ObstacleSet::truth`], stopping at `deadline` (checked every 256 shapes, and
    /// after the bucket grid and the map's blocked cells).
    pub fn truth_within(world: &'a World, inflation: f64, deadline: &Deadline) -> Result<Self, Stop> {
        let stage = "building the obstacle set of the final checks";
        let mut ticker = deadline.ticker(256);
        let mut s = Self::empty(world.dim, inflation);
        for i in world.distinct_obstacles_until(deadline)? {
            ticker.tick(stage)?;
            s.push(&world.obstacles[i]);
        }
        if s.len() >= 32 {
            s.build_index_until(deadline)?;
        }
        deadline.check(stage)?;
        if let Some(m) = &world.map {
            s.set_voxels(Some(VoxelSet::of_grid(m)));
        }
        deadline.check(stage)?;
        Ok(s)
    }

    /// Uses (or drops) a distance field as one more obstacle (a grid world's map, or the
    /// known part of it).
    pub fn set_field(&mut self, field: Option<&'a DistanceField>) {
        self.field = field;
    }

    /// Uses (or drops) a set of blocked voxels as one more obstacle, by exact cell-box
    /// distances ([`VoxelSet`]): a grid world's true map for the collision check of an
    /// unknown flight, or the voxels sensed so far, grown with [`ObstacleSet::voxels_mut`].
    pub fn set_voxels(&mut self, voxels: Option<VoxelSet<'a>>) {
        self.voxels = voxels;
    }

    /// The voxel obstacle, to mark newly sensed voxels blocked.
    pub fn voxels_mut(&mut self) -> Option<&mut VoxelSet<'a>> {
        self.voxels.as_mut()
    }

    /// The voxel obstacle, if any.
    pub fn voxels(&self) -> Option<&VoxelSet<'a>> {
        self.voxels.as_ref()
    }

    /// The Lipschitz constant of [`ObstacleSet::clearance`]: 1 for exact distances;
    /// `sqrt(dim)` with a field, whose multilinear interpolation is 1-Lipschitz only
    /// along each axis.
    #[inline]
    pub fn lipschitz(&self) -> f64 {
        if self.field.is_some() {
            (self.dim as f64).sqrt()
        } else {
            1.0
        }
    }

    /// Adds one obstacle (e.g. one the sensor has just seen).
    pub fn push(&mut self, shape: &'a Shape) {
        let (lo, hi) = shape.aabb();
        self.shapes.push(shape);
        self.boxes.push((lo, hi));
        self.balls.push(match *shape {
            Shape::Sphere { center, radius } | Shape::Circle { center, radius } if self.dim == 2 => {
                ([center[0], center[1], 0.0], radius)
            }
            Shape::Sphere { center, radius } => (center, radius),
            _ => {
                let mut c = [0.0; 3];
                let mut r2 = 0.0;
                for k in 0..self.dim {
                    c[k] = 0.5 * (lo[k] + hi[k]);
                    r2 += (0.5 * (hi[k] - lo[k])).powi(2);
                }
                (c, r2.sqrt())
            }
        });
        if let Some(g) = &mut self.grid {
            g.insert(lo, hi);
            // The shapes added after the build are scanned by every query: rebuilt
            // when they are many (amortised O(1) per shape).
            if g.late_len() > 64 + self.shapes.len() / 4 {
                self.build_index();
            }
        }
    }

    /// Builds (or rebuilds) the spatial index over the shapes known now; later
    /// [`ObstacleSet::push`]es keep it up to date.
    pub fn build_index(&mut self) {
        self.build_index_until(&Deadline::never()).expect("no deadline, no stop");
    }

    /// As [`ObstacleSet::build_index`], stopping at `deadline` (the index is then left
    /// as it was).
    pub fn build_index_until(&mut self, deadline: &Deadline) -> Result<(), Stop> {
        self.grid = BoxGrid::build_until(&self.boxes, self.dim, self.inflation, deadline)?;
        Ok(())
    }

    /// The spatial index, when built (tests look at its cells).
    #[cfg(test)]
    pub(crate) fn index(&self) -> Option<&BoxGrid> {
        self.grid.as_ref()
    }

    /// An index of `shapes` alone (no map), inflated by `inflation`, indexed when they
    /// are 32 or more (fewer are scanned as fast), stopping at `deadline`.
    pub fn of_shapes_until(
        shapes: &[&'a Shape],
        dim: usize,
        inflation: f64,
        deadline: &Deadline,
    ) -> Result<Self, Stop> {
        let mut s = Self::empty(dim, inflation);
        shapes.iter().for_each(|sh| s.push(sh));
        if s.len() >= 32 {
            s.build_index_until(deadline)?;
        }
        Ok(s)
    }

    /// Calls `f` with (a superset of) the shapes whose clearance at `p` may be `<= range`:
    /// those whose grown box meets the square of half-side `range` around `p`.
    #[inline]
    fn candidates(&self, p: P3, range: f64, mut f: impl FnMut(usize)) {
        if let Some(g) = &self.grid {
            let r = range.max(0.0);
            if g.rect([p[0] - r, p[1] - r], [p[0] + r, p[1] + r], &mut f) {
                return;
            }
        }
        for i in 0..self.shapes.len() {
            f(i);
        }
    }

    /// How many obstacles are known.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// True when no obstacle is known.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The world dimension (2 or 3) the set measures in.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The clearance every check keeps (`uav.radius + uav.margin`).
    pub fn inflation(&self) -> f64 {
        self.inflation
    }

    /// A lower bound of shape `i`'s clearance at `p`, by its box ([`clearance_bound`]).
    #[inline]
    fn bound(&self, i: usize, p: P3) -> f64 {
        clearance_bound(self.boxes[i], p, self.dim, self.inflation)
    }

    /// Calls `f` with every obstacle whose clearance at `p` may be `<= range`.
    #[inline]
    pub fn for_each_within(&self, p: P3, range: f64, mut f: impl FnMut(Sample)) {
        let reach = range + self.inflation;
        self.candidates(p, range, |i| {
            if self.bound(i, p) > range {
                return;
            }
            let (d, n) = self.shapes[i].signed_distance(p, self.dim);
            let c = d - self.inflation;
            if c <= range {
                f(Sample { clearance: c, normal: n });
            }
        });
        if let Some(field) = self.field {
            let (d, grad) = field.sample(p);
            let c = d - self.inflation;
            if c <= range {
                if let Some(n) = unit(grad) {
                    f(Sample { clearance: c, normal: n });
                }
            }
        }
        if let Some(v) = &self.voxels {
            if let Some((d, n)) = v.nearest(p, reach) {
                let c = d - self.inflation;
                if c <= range {
                    f(Sample { clearance: c, normal: n });
                }
            }
        }
    }

    /// `min(cap, min_i d_i(p) - inflation)`: the clearance at `p`, exact up to `cap`
    /// (inside obstacles too: the deepest of those holding `p`). With the index, by rings
    /// of cells around `p` ([`crate::shape_index`]): the same value as the scan over
    /// every shape, whose cost does not grow with the number of far shapes.
    #[inline]
    pub fn clearance(&self, p: P3, cap: f64) -> f64 {
        let eval = |i: usize| self.shapes[i].signed_distance(p, self.dim).0 - self.inflation;
        let indexed = self.grid.as_ref().map(|g| g.nearest(p, cap, eval));
        let mut best = indexed.unwrap_or_else(|| {
            let mut best = cap;
            for i in 0..self.shapes.len() {
                if self.bound(i, p) < best {
                    best = best.min(eval(i));
                }
            }
            best
        });
        if let Some(field) = self.field {
            best = best.min(field.sample(p).0 - self.inflation);
        }
        if let Some(v) = &self.voxels {
            if let Some(d) = v.distance(p, best + self.inflation) {
                best = best.min(d - self.inflation);
            }
        }
        best
    }

    /// The nearest obstacle's sample at `p` within `range`, if any.
    pub fn nearest(&self, p: P3, range: f64) -> Option<Sample> {
        let mut best: Option<Sample> = None;
        self.for_each_within(p, range, |s| {
            if best.is_none_or(|b| s.clearance < b.clearance) {
                best = Some(s);
            }
        });
        best
    }

    /// True when the whole segment `a -> b` keeps clearance `>= 0` (it never enters an
    /// inflated obstacle). Certified, not sampled: the clearance is `lip`-Lipschitz
    /// (`lip = 1` for shapes and voxels, `sqrt(dim)` with a distance field), so a segment of length
    /// `L` whose end clearances satisfy `c_a + c_b >= lip L` is clear everywhere;
    /// otherwise it is split in two, down to `L / 2^16`, and counted as blocked below
    /// that (conservative).
    pub fn segment_clear(&self, a: P3, b: P3) -> bool {
        let l = dist(a, b);
        if !self.shapes_clear(a, b) {
            return false;
        }
        if self.field.is_none() && self.voxels.is_none() {
            return true;
        }
        // The map or the voxels: Lipschitz bisection on their clearance.
        let cap = self.lipschitz() * l + 1.0;
        let f = |p: P3| self.other_clearance(p, cap) / self.lipschitz();
        crate::shapes::segment_clear_lipschitz(&f, a, f(a), b, f(b), 16)
    }

    /// The shapes' part of [`ObstacleSet::segment_clear`]: one by one, exactly
    /// (`Shape::segment_clear`), after a bounding-ball test; with the index, only the
    /// shapes whose grown box the segment meets, found along the cells its x-y shadow
    /// crosses (a 28 km link over a city visits a few hundred cells).
    fn shapes_clear(&self, a: P3, b: P3) -> bool {
        let clear_of = |i: usize| {
            let (c, r) = self.balls[i];
            let r = r + self.inflation;
            (r.is_finite() && self.flat_distance2(c, a, b) >= r * r)
                || self.shapes[i].segment_clear(a, b, self.inflation, self.dim)
        };
        if let Some(g) = &self.grid {
            return g.walk(a, b, clear_of);
        }
        (0..self.shapes.len()).all(clear_of)
    }

    /// A lower bound of the smallest clearance (signed distance minus inflation) along
    /// the segment `a -> b`, never sampled: per shape [`Shape::segment_min_distance`]
    /// (within 1e-9 m for convex shapes, a certified bound for concave polygons), for the
    /// map or the voxels a Lipschitz branch and bound
    /// ([`crate::shapes::segment_min_lipschitz`], within 1e-6 m). `+inf` with nothing
    /// to clear.
    pub fn segment_min_clearance(&self, a: P3, b: P3) -> f64 {
        let mut best = self.shapes_min_clearance(a, b);
        if let (Some(v), None) = (&self.voxels, self.field) {
            // Exact over the cell boxes near the segment, when they are few.
            let reach = best.min(self.other_clearance(a, f64::INFINITY)) + self.inflation + 1e-9;
            if let Some(d) = v.segment_min_distance(a, b, reach, 1 << 14) {
                return best.min(d - self.inflation);
            }
        }
        if self.field.is_some() || self.voxels.is_some() {
            let lip = self.lipschitz();
            // The minimum is at most the clearance at `a`: a cap above that (and above
            // the shapes' minimum) leaves the answer unchanged and keeps queries local.
            let cap = best.min(self.other_clearance(a, f64::INFINITY)) + 1.0;
            let f = |p: P3| self.other_clearance(p, cap) / lip;
            let m = crate::shapes::segment_min_lipschitz(&f, a, b, 1e-6, 1 << 12) * lip;
            best = best.min(m);
        }
        best
    }

    /// The shapes' part of [`ObstacleSet::segment_min_clearance`]. With the index,
    /// the shapes whose box meets the square of half-side `reach` around the segment's
    /// midpoint first: every other shape is farther than `reach - |ab| / 2` from each
    /// point of the segment, so once the minimum found is within that, it is the
    /// minimum over all (the same value: the same exact distances, fewer of them);
    /// otherwise `reach` doubles, and a query too wide for the grid scans every shape.
    fn shapes_min_clearance(&self, a: P3, b: P3) -> f64 {
        if let Some(g) = &self.grid {
            let half = 0.5 * dist(a, b);
            let mid = scale(add(a, b), 0.5);
            let mut reach = half + self.inflation + g.cell;
            let mut near = Vec::new();
            while reach.is_finite() {
                near.clear();
                // The grown boxes meeting the square of half-side `reach - inflation`
                // hold every shape whose box meets the square of half-side `reach`.
                let r = reach - self.inflation;
                let ok = g.rect([mid[0] - r, mid[1] - r], [mid[0] + r, mid[1] + r], &mut |i| near.push(i));
                if !ok {
                    break;
                }
                let best = self.min_clearance_over(a, b, &near);
                if best + self.inflation <= reach - half || near.len() == self.shapes.len() {
                    return best;
                }
                reach *= 2.0;
            }
        }
        let all: Vec<usize> = (0..self.shapes.len()).collect();
        self.min_clearance_over(a, b, &all)
    }

    /// The smallest `segment_min_distance - inflation` of the shapes `which` along
    /// `a -> b` (`+inf` for none), nearest bounding balls first, pruned by them.
    fn min_clearance_over(&self, a: P3, b: P3, which: &[usize]) -> f64 {
        let mut best = f64::INFINITY;
        let mut order: Vec<(f64, usize)> = Vec::with_capacity(which.len());
        for &i in which {
            let (c, r) = self.balls[i];
            let lb = if r.is_finite() { self.flat_distance2(c, a, b).sqrt() - r } else { f64::NEG_INFINITY };
            order.push((lb, i));
        }
        order.sort_by(|x, y| x.0.total_cmp(&y.0));
        for (lb, i) in order {
            if lb - self.inflation >= best {
                break;
            }
            best = best.min(self.shapes[i].segment_min_distance(a, b, self.dim) - self.inflation);
        }
        best
    }

    /// Squared distance from `p` to the segment `a`-`b` over the set's axes.
    #[inline]
    fn flat_distance2(&self, p: P3, a: P3, b: P3) -> f64 {
        let flat = |mut q: P3| {
            if self.dim == 2 {
                q[2] = 0.0;
            }
            q
        };
        let (p, a, b) = (flat(p), flat(a), flat(b));
        let v = sub(p, crate::geom::lerp(a, b, crate::geom::segment_param(p, a, b)));
        dot(v, v)
    }

    /// The clearance of the map field and the voxels alone (as [`ObstacleSet::clearance`]).
    fn other_clearance(&self, p: P3, cap: f64) -> f64 {
        let mut best = cap;
        if let Some(field) = self.field {
            best = best.min(field.sample(p).0 - self.inflation);
        }
        if let Some(v) = &self.voxels {
            if let Some(d) = v.distance(p, best + self.inflation) {
                best = best.min(d - self.inflation);
            }
        }
        best
    }
}

/// The clearance of each of `points` in `world`: the signed distance to the nearest
/// obstacle surface, no inflation, what [`World::clearance`] gives one point by looking at
/// every obstacle (`Scenario.clearance_at` on an array), to the bit. The obstacles are
/// looked up in the world's spatial index ([`World::clearance_index`], built at the first
/// call, kept for the next ones), so a query visits the cells around its point, not every
/// shape; a grid world's map is measured by its interpolated distance field, as
/// [`World::clearance`] does. That is not [`ObstacleSet::truth`], on purpose: the final
/// checks measure a map by exact cell-box distances (a certificate); this answers what
/// the world reports at a point. The two agree on the shapes.
///
/// ```
/// use skyroute_core::shapes::Shape;
/// use skyroute_core::validity::clearances;
/// use skyroute_core::world::World;
/// let mut w = World::empty(2, [[0.0, 1000.0], [0.0, 1000.0], [0.0, 0.0]], 1.0);
/// for i in 0..100 {
///     w.obstacles.push(Shape::Circle { center: [10.0 * i as f64, 500.0, 0.0], radius: 1.0 });
/// }
/// let pts = [[500.0, 503.0, 0.0], [500.0, 500.0, 0.0], [500.0, 900.0, 0.0]];
/// let c = clearances(&w, &pts);
/// assert!((c[0] - 2.0).abs() < 1e-12 && (c[1] + 1.0).abs() < 1e-12);
/// assert_eq!(c.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
///            pts.iter().map(|&p| w.clearance(p).to_bits()).collect::<Vec<_>>());
/// ```
pub fn clearances(world: &World, points: &[P3]) -> Vec<f64> {
    let (distinct, index) = world.clearance_index();
    let map = world.map.as_ref().map(|m| m.distance_field());
    points
        .iter()
        .map(|&p| {
            let d = index.min_over(p, f64::INFINITY, |i| world.obstacles[distinct[i]].signed_distance(p, world.dim).0);
            map.map_or(d, |f| d.min(f.sample(p).0))
        })
        .collect()
}

/// The smallest clearance (signed distance minus inflation) of a polyline against
/// `obstacles`, vertices and segments (segments by bisection to `1e-4` m). Used by tests
/// and reports; `>= 0` means the path never touches an inflated obstacle.
pub fn path_min_clearance(obstacles: &ObstacleSet, path: &[P3]) -> f64 {
    let mut worst = f64::INFINITY;
    for w in path.windows(2) {
        let l = dist(w[0], w[1]);
        let n = ((l / 1e-2).ceil() as usize).max(1);
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let p = add(w[0], scale(sub(w[1], w[0]), t));
            worst = worst.min(obstacles.clearance(p, f64::INFINITY));
        }
    }
    if let Some(p) = path.first() {
        worst = worst.min(obstacles.clearance(*p, f64::INFINITY));
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The indexed clearances of many points are the full scan's ([`World::clearance`]),
    /// to the bit: inside, near and far from 3,000 shapes of mixed kinds, in 3D.
    #[test]
    fn indexed_clearances_are_the_full_scan() {
        let mut w = World::empty(3, [[0.0, 500.0], [0.0, 500.0], [0.0, 100.0]], 1.0);
        let mut x = 987654321u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % 1_000_000) as f64 / 1_000_000.0
        };
        for i in 0..3000 {
            let c = [next() * 500.0, next() * 500.0, next() * 60.0];
            let r = 0.5 + 4.0 * next();
            w.obstacles.push(match i % 4 {
                0 => Shape::Sphere { center: c, radius: r },
                1 => Shape::Cylinder { center: [c[0], c[1], 0.0], radius: r, height: 10.0 + c[2] },
                2 => Shape::Box { min: [c[0], c[1], 0.0], max: [c[0] + r, c[1] + 2.0 * r, c[2] + 1.0] },
                _ => Shape::Circle { center: c, radius: r },
            });
        }
        let pts: Vec<P3> = (0..2000).map(|_| [next() * 520.0 - 10.0, next() * 520.0 - 10.0, next() * 100.0]).collect();
        let fast = clearances(&w, &pts);
        for (p, c) in pts.iter().zip(&fast) {
            assert_eq!(c.to_bits(), w.clearance(*p).to_bits(), "{p:?}");
        }
    }

    /// The indexed segment clearance (the buckets near the segment first) is the full
    /// scan's, to the bit.
    #[test]
    fn indexed_segment_clearance_is_the_full_scan() {
        let mut shapes = Vec::new();
        let mut x = 12345u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % 1_000_000) as f64 / 1_000_000.0
        };
        for _ in 0..3000 {
            shapes.push(Shape::Circle { center: [next() * 500.0, next() * 500.0, 0.0], radius: 0.5 + 2.0 * next() });
        }
        let mut indexed = ObstacleSet::empty(2, 0.4);
        let mut plain = ObstacleSet::empty(2, 0.4);
        for s in &shapes {
            indexed.push(s);
            plain.push(s);
        }
        indexed.build_index();
        assert!(indexed.grid.is_some() && plain.grid.is_none());
        for _ in 0..500 {
            let a = [next() * 520.0 - 10.0, next() * 520.0 - 10.0, 0.0];
            let len = if next() < 0.5 { 3.0 } else { 200.0 };
            let b = [a[0] + len * (next() - 0.5), a[1] + len * (next() - 0.5), 0.0];
            let (u, v) = (indexed.segment_min_clearance(a, b), plain.segment_min_clearance(a, b));
            assert_eq!(u.to_bits(), v.to_bits(), "{a:?} -> {b:?}: {u} vs {v}");
        }
    }

    /// The spatial index of shapes against the scan of every shape.
    mod index {
        use crate::shapes::Shape;
        use crate::validity::ObstacleSet;
        use rand::{Rng, SeedableRng};

        /// Mixed shapes over 500 m, some overlapping, some far outside the rest.
        fn shapes(rng: &mut rand_pcg::Pcg64) -> Vec<Shape> {
            let mut out = Vec::new();
            for _ in 0..300 {
                let (x, y) = (rng.random_range(0.0..480.0), rng.random_range(0.0..480.0));
                let (sx, sy, h) =
                    (rng.random_range(3.0..20.0), rng.random_range(3.0..20.0), rng.random_range(5.0..80.0));
                out.push(Shape::Box { min: [x, y, 0.0], max: [x + sx, y + sy, h] });
            }
            for _ in 0..30 {
                let c = [rng.random_range(0.0..500.0), rng.random_range(0.0..500.0), 0.0];
                out.push(Shape::Cylinder { center: c, radius: rng.random_range(2.0..10.0), height: 50.0 });
                let s = [rng.random_range(0.0..500.0), rng.random_range(0.0..500.0), rng.random_range(20.0..90.0)];
                out.push(Shape::Sphere { center: s, radius: rng.random_range(2.0..10.0) });
            }
            out
        }

        /// The oracle: every shape scanned, no index.
        fn scan_clearance(shapes: &[Shape], p: crate::geom::P3, infl: f64, cap: f64) -> f64 {
            shapes.iter().map(|s| s.signed_distance(p, 3).0 - infl).fold(cap, f64::min)
        }

        /// The indexed point clearance, segment test and segment clearance decide as the scan
        /// of every shape does, to the bit (inside the shapes too), with shapes added after
        /// the index was built, beyond its extent among them.
        #[test]
        fn the_index_answers_as_the_scan_of_every_shape() {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
            let mut all = shapes(&mut rng);
            let late = [
                Shape::Box { min: [600.0, 100.0, 0.0], max: [620.0, 130.0, 40.0] },
                Shape::Sphere { center: [250.0, 250.0, 50.0], radius: 12.0 },
            ];
            all.extend(late.iter().cloned());
            let n = all.len();
            for infl in [0.0, 1.5] {
                let mut set = ObstacleSet::empty(3, infl);
                all[..n - 2].iter().for_each(|s| set.push(s));
                set.build_index();
                let (mut clear, mut blocked, mut inside) = (0, 0, 0);
                for phase in 0..2 {
                    let shapes = if phase == 0 { &all[..n - 2] } else { &all[..] };
                    if phase == 1 {
                        set.push(&all[n - 2]);
                        set.push(&all[n - 1]);
                    }
                    for _ in 0..3000 {
                        let p = |rng: &mut rand_pcg::Pcg64| {
                            [
                                rng.random_range(-60.0..660.0),
                                rng.random_range(-60.0..560.0),
                                rng.random_range(0.0..120.0),
                            ]
                        };
                        let (a, b) = (p(&mut rng), p(&mut rng));
                        let want = shapes.iter().all(|s| s.segment_clear(a, b, infl, 3));
                        assert_eq!(set.segment_clear(a, b), want, "{a:?} -> {b:?}");
                        if want {
                            clear += 1;
                        } else {
                            blocked += 1;
                        }
                        for cap in [f64::INFINITY, 25.0] {
                            let (c, s) = (set.clearance(a, cap), scan_clearance(shapes, a, infl, cap));
                            assert_eq!(c.to_bits(), s.to_bits(), "{a:?} cap {cap}: {c} vs {s}");
                            inside += usize::from(s < -infl);
                        }
                    }
                }
                assert!(
                    clear > 500 && blocked > 500 && inside > 50,
                    "{clear} clear, {blocked} blocked, {inside} inside"
                );
            }
        }

        /// Segments along cell borders, through cell corners and wholly outside the extent.
        #[test]
        fn segments_on_cell_borders_and_corners() {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
            let all = shapes(&mut rng);
            let mut set = ObstacleSet::empty(3, 1.0);
            all.iter().for_each(|s| set.push(s));
            set.build_index();
            let g = set_grid(&set);
            let (o, cell) = (g.origin(), g.cell);
            for k in 0..200 {
                let v = o[0] + (k % 20) as f64 * cell;
                let z = 5.0 + (k % 7) as f64 * 10.0;
                let cases = [
                    ([v, -10.0, z], [v, 510.0, z]),
                    ([o[0], o[1], z], [o[0] + k as f64 * cell, o[1] + k as f64 * cell, z]),
                    ([o[0] - 5.0, -30.0 + k as f64, z], [o[0] - 5.0, 600.0, z]),
                    ([-100.0, o[1] + (k % 13) as f64 * cell, z], [700.0, o[1] + (k % 13) as f64 * cell, z]),
                ];
                for (a, b) in cases {
                    let want = all.iter().all(|s| s.segment_clear(a, b, 1.0, 3));
                    assert_eq!(set.segment_clear(a, b), want, "{a:?} -> {b:?}");
                }
            }
        }

        fn set_grid<'s>(set: &'s ObstacleSet) -> &'s crate::shape_index::BoxGrid {
            set.index().expect("indexed")
        }
    }
}
