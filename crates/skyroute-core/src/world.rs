//! The world: bounds, hard obstacles (analytic shapes and/or a voxel map) and soft threats.

use crate::geom::P3;
use crate::grid::Grid;
use crate::shapes::Shape;
use crate::termination::{Deadline, Stop};
use crate::threat::{total_density, Threat};
use serde::Serialize;
use std::collections::hash_map::{Entry, HashMap};
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::{Arc, OnceLock};

/// A fast hasher of machine words (the bits of bounding boxes; no adversary can make
/// them collide more than equal boxes already do, and those are compared anyway).
#[derive(Default)]
struct WordHasher(u64);

impl Hasher for WordHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// What is there. Planners read it; they never change it.
#[derive(Debug, Clone, Serialize)]
pub struct World {
    /// 2 or 3.
    pub dim: usize,
    /// `[min, max]` per axis; in 2D the z pair is `[0, 0]`.
    pub bounds: [[f64; 2]; 3],
    /// Grid cell edge (metres) for A* and distance fields.
    pub resolution: f64,
    /// The analytic obstacles.
    pub obstacles: Vec<Shape>,
    /// The threat zones.
    pub threats: Vec<Threat>,
    /// A grid world (a MovingAI map): blocked cells are obstacles of one cell edge.
    #[serde(skip)]
    pub map: Option<Arc<Grid>>,
    /// Path of the map file, for reports.
    pub map_source: Option<String>,
    /// A terrain height map (3D): the ground under the altitude band.
    pub terrain: Option<crate::terrain::Terrain>,
    /// The sight lines of the masked threats over the obstacles, indexed at the first
    /// masked query ([`crate::line_of_sight::Sight`]); [`World::clear_caches`] after
    /// changing the obstacles.
    #[serde(skip)]
    sight: OnceLock<Arc<crate::line_of_sight::Sight>>,
    /// The distinct obstacles ([`World::distinct_obstacles`]) in the spatial index of
    /// shapes, built at the first indexed clearance query ([`World::clearance_index`]).
    #[serde(skip)]
    index: OnceLock<Arc<(Vec<usize>, crate::shape_index::ShapeIndex)>>,
}

/// The nearest obstacle to a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nearest {
    /// Signed surface distance (negative inside).
    pub distance: f64,
    /// Outward unit normal at the nearest surface point.
    pub normal: P3,
    /// Index into `World::obstacles`, or `None` for the voxel map.
    pub obstacle: Option<usize>,
}

impl World {
    /// A world with no obstacles.
    pub fn empty(dim: usize, bounds: [[f64; 2]; 3], resolution: f64) -> Self {
        World {
            dim,
            bounds,
            resolution,
            obstacles: vec![],
            threats: vec![],
            map: None,
            map_source: None,
            terrain: None,
            sight: OnceLock::new(),
            index: OnceLock::new(),
        }
    }

    /// Forgets what was computed from the obstacles (the sight-line index): call it after
    /// changing them.
    pub fn clear_caches(&mut self) {
        self.sight = OnceLock::new();
        self.index = OnceLock::new();
    }

    /// The distinct obstacles (their indices in `obstacles`) and the spatial index over
    /// them (index `i` is obstacle `distinct[i]`), built once: many clearance queries
    /// ([`crate::validity::clearances`]) look only at the obstacles near each point.
    pub fn clearance_index(&self) -> &(Vec<usize>, crate::shape_index::ShapeIndex) {
        self.index.get_or_init(|| {
            let distinct = self.distinct_obstacles();
            let boxes = distinct.iter().map(|&i| self.obstacles[i].aabb()).collect();
            Arc::new((distinct, crate::shape_index::ShapeIndex::of_boxes(boxes, self.dim)))
        })
    }

    /// True when `p` is inside the bounds (inclusive).
    pub fn in_bounds(&self, p: P3) -> bool {
        (0..self.dim).all(|k| p[k] >= self.bounds[k][0] && p[k] <= self.bounds[k][1])
    }

    /// The indices of the obstacles that do not repeat an earlier one exactly, in order
    /// (a copy adds nothing to any distance, test or grid; a file of 20,000 copies of one
    /// cylinder is one cylinder). `O(n)`: shapes are compared only with shapes of the same
    /// bounding box.
    ///
    /// ```
    /// use skyroute_core::{shapes::Shape, world::World};
    /// let mut w = World::empty(2, [[0.0, 10.0], [0.0, 10.0], [0.0, 0.0]], 1.0);
    /// let c = Shape::Circle { center: [5.0, 5.0, 0.0], radius: 1.0 };
    /// w.obstacles = vec![c.clone(), Shape::Circle { center: [2.0, 2.0, 0.0], radius: 1.0 }, c];
    /// assert_eq!(w.distinct_obstacles(), vec![0, 1]);
    /// ```
    pub fn distinct_obstacles(&self) -> Vec<usize> {
        self.distinct_obstacles_until(&Deadline::never()).unwrap_or_default()
    }

    /// As [`World::distinct_obstacles`], stopping at `deadline` (checked every 256 shapes).
    pub fn distinct_obstacles_until(&self, deadline: &Deadline) -> Result<Vec<usize>, Stop> {
        let mut ticker = deadline.ticker(256);
        let n = self.obstacles.len();
        // By bounding box first (hashed, O(n)); shapes with equal boxes are compared with
        // the first one of that box and at most 16 more kept ones (bounded work however
        // many differ). The extra list allocates only when boxes collide.
        let mut by_box: HashMap<[u64; 6], (usize, Vec<usize>), BuildHasherDefault<WordHasher>> =
            HashMap::with_capacity_and_hasher(n, Default::default());
        let mut out = Vec::with_capacity(n);
        for (i, s) in self.obstacles.iter().enumerate() {
            ticker.tick("collecting the distinct obstacles")?;
            let (lo, hi) = s.aabb();
            let key = [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]].map(f64::to_bits);
            match by_box.entry(key) {
                Entry::Vacant(v) => {
                    v.insert((i, Vec::new()));
                }
                Entry::Occupied(mut o) => {
                    let (first, more) = o.get_mut();
                    if self.obstacles[*first] == *s || more.iter().any(|&b| self.obstacles[b] == *s) {
                        continue;
                    }
                    if more.len() < 16 {
                        more.push(i);
                    }
                }
            }
            out.push(i);
        }
        Ok(out)
    }

    /// The nearest analytic obstacle (ignores the voxel map), or `None` if there is none.
    pub fn nearest_shape(&self, p: P3) -> Option<Nearest> {
        let mut best: Option<Nearest> = None;
        for (i, s) in self.obstacles.iter().enumerate() {
            let (d, n) = s.signed_distance(p, self.dim);
            if best.is_none_or(|b| d < b.distance) {
                best = Some(Nearest { distance: d, normal: n, obstacle: Some(i) });
            }
        }
        best
    }

    /// Signed distance to the nearest obstacle of any kind (`+inf` in an empty world).
    /// For a voxel map this is the distance to the nearest blocked cell's surface. Every
    /// obstacle is looked at (the oracle of the indexed [`crate::validity::clearances`]).
    pub fn clearance(&self, p: P3) -> f64 {
        let mut d = self.nearest_shape(p).map_or(f64::INFINITY, |n| n.distance);
        if let Some(m) = &self.map {
            d = d.min(m.surface_distance(p));
        }
        d
    }

    /// Sum of the threat densities at `p`; a masked threat ([`Threat::mask`]) adds its
    /// density only where its antenna sees `p` over the terrain and the solid obstacles
    /// ([`crate::line_of_sight::clear`], exact).
    #[inline]
    pub fn threat_density(&self, p: P3) -> f64 {
        if self.threats.iter().all(|t| t.mask.is_none()) {
            return total_density(&self.threats, p, self.dim);
        }
        self.threats.iter().map(|t| self.seen_density(t, p)).sum()
    }

    /// The density of `t` at `p`, zero where `t` is masked and does not see `p`.
    pub fn seen_density(&self, t: &Threat, p: P3) -> f64 {
        let d = t.density(p, self.dim);
        match t.mask {
            Some(m)
                if d > 0.0 && !self.sight().clear(self.terrain.as_ref(), &self.obstacles, self.antenna(t, m), p) =>
            {
                0.0
            }
            _ => d,
        }
    }

    /// The sight-line index of the obstacles, built once.
    fn sight(&self) -> &crate::line_of_sight::Sight {
        self.sight.get_or_init(|| Arc::new(crate::line_of_sight::Sight::new(&self.obstacles)))
    }

    /// Where the antenna of a masked threat is: `mast_height` above the ground (the
    /// terrain, else z = 0) under the threat's centre.
    pub fn antenna(&self, t: &Threat, m: crate::threat::Mask) -> P3 {
        let (x, y) = (t.center[0], t.center[1]);
        let ground = self.terrain.as_ref().map_or(0.0, |g| g.height(x, y));
        [x, y, ground + m.mast_height]
    }

    /// Extent of each axis.
    pub fn size(&self) -> P3 {
        [
            self.bounds[0][1] - self.bounds[0][0],
            self.bounds[1][1] - self.bounds[1][0],
            self.bounds[2][1] - self.bounds[2][0],
        ]
    }
}
