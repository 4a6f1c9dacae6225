//! What the session knows: the occupancy map with its distance field, kept in step, and
//! the questions a planner asks of them (is this point, this segment, clear by the UAV's
//! inflation?).
//!
//! The obstacle surface a measured point stands for lies somewhere in its cell, so a
//! point is *clear* when it keeps `inflation + resolution * sqrt(3) / 2` from the centre
//! of every occupied cell: the inflation from the cell's whole box. Unknown space is
//! free (the optimistic assumption of planning in unknown environments).
//!
//! ```
//! use skyroute_core::session::{known::Known, map::MapParams};
//! let mut k = Known::new(3, [0.0; 3], [20.0; 3], MapParams::default(), 1.0, 4.0);
//! k.insert_points(&[[10.5, 10.5, 10.5]], [2.5, 10.5, 10.5], 15.0).unwrap();
//! assert!((k.clearance([13.5, 10.5, 10.5]) - 3.0).abs() < 1e-12);
//! assert!(!k.point_clear([11.5, 10.5, 10.5]) && k.point_clear([5.5, 10.5, 10.5]));
//! assert!(!k.segment_clear([5.5, 10.5, 10.5], [15.5, 10.5, 10.5]));
//! ```

use crate::error::Result;
use crate::geom::{dist, P3};
use crate::session::blocks::Cell;
use crate::session::distance::DistanceField;
use crate::session::map::{MapParams, OccupancyMap};

/// The map, its distance field and the clearance the UAV needs.
#[derive(Debug, Clone)]
pub struct Known {
    /// The occupancy map.
    pub map: OccupancyMap,
    /// Its distance field, updated after every insert.
    pub df: DistanceField,
    clear_m: f64,
    max_distance_m: f64,
    /// The map's count of dropped blocks when the field was last brought up to date.
    evicted_seen: u64,
}

impl Known {
    /// An empty map of `[lo, hi]` with the UAV's `inflation` (metres) and a distance field
    /// capped at `max_distance_m` (at least the clearance the UAV needs plus a cell).
    pub fn new(dim: usize, lo: P3, hi: P3, params: MapParams, inflation: f64, max_distance_m: f64) -> Self {
        let r = params.resolution_m;
        let clear_m = inflation + r * 3f64.sqrt() / 2.0;
        let max_distance_m = max_distance_m.max(clear_m + r);
        let map = OccupancyMap::new(dim, lo, hi, params);
        let df = DistanceField::new((max_distance_m / r).ceil() as i32);
        Known { map, df, clear_m, max_distance_m, evicted_seen: 0 }
    }

    /// The distance a point must keep from an occupied cell's centre, metres.
    pub fn clear_m(&self) -> f64 {
        self.clear_m
    }

    /// The distance field's cap, metres.
    pub fn max_distance_m(&self) -> f64 {
        self.max_distance_m
    }

    /// Inserts a scan (see [`OccupancyMap::insert_points`]) and updates the field.
    pub fn insert_points(&mut self, points: &[P3], origin: P3, max_range: f64) -> Result<()> {
        self.map.insert_points(points, origin, max_range)?;
        self.sync();
        Ok(())
    }

    /// Inserts checked endpoints (see `OccupancyMap::insert_checked`); the field is
    /// updated at once when `update_field`, else at the next [`Known::sync`].
    pub(crate) fn insert_checked(
        &mut self,
        ends: impl Iterator<Item = (P3, bool)>,
        origin: P3,
        max_range: f64,
        update_field: bool,
    ) {
        self.map.insert_checked(ends, origin, max_range);
        if update_field {
            self.sync();
        }
    }

    /// True when the map has changes the field has not taken yet.
    pub fn field_pending(&self) -> bool {
        self.map.has_changes() || self.map.evicted_blocks() > self.evicted_seen
    }

    /// Brings the field up to date with the map's changes (after the map dropped far
    /// blocks, the field drops its empty blocks too). The clearance queries read the
    /// field as it is: a caller that inserts without updating calls this first.
    pub fn sync(&mut self) {
        let ch = self.map.take_changes();
        if !ch.is_empty() {
            self.df.apply(&self.map, &ch);
        }
        if self.map.evicted_blocks() > self.evicted_seen {
            self.evicted_seen = self.map.evicted_blocks();
            self.df.drop_empty_blocks();
        }
    }

    /// Bytes the map and the field hold.
    pub fn memory_bytes(&self) -> usize {
        self.map.memory_bytes() + self.df.memory_bytes()
    }

    /// The distance from `p` to the centre of the nearest occupied cell (the site of
    /// `p`'s cell), up to [`Known::max_distance_m`].
    #[inline]
    pub fn clearance(&self, p: P3) -> f64 {
        let c = self.map.cell(p);
        match self.df.site(c) {
            Some(s) => dist(p, self.map.center(s)).min(self.max_distance_m),
            None => self.max_distance_m,
        }
    }

    /// True when cell `c` (its centre) is clear.
    #[inline]
    pub fn cell_clear(&self, c: Cell) -> bool {
        match self.df.distance2_cells(c) {
            None => true,
            Some(d2) => {
                let r = self.map.resolution();
                (d2 as f64) * r * r >= self.clear_m * self.clear_m
            }
        }
    }

    /// True when `p` is clear.
    #[inline]
    pub fn point_clear(&self, p: P3) -> bool {
        self.clearance(p) >= self.clear_m
    }

    /// True when `a -> b` is clear: sampled at most a quarter cell apart, and farther
    /// where the field allows it (sphere tracing: the clearance is a distance, 1-Lipschitz,
    /// so from a sample of clearance `c` the next `c - clear_m` metres are clear too; in
    /// open space a step is the field's cap less the clearance, not a quarter cell).
    pub fn segment_clear(&self, a: P3, b: P3) -> bool {
        let quarter = self.map.resolution() / 4.0;
        let len = dist(a, b);
        let mut s = 0.0;
        loop {
            let t = if len > 0.0 { s / len } else { 0.0 };
            let c = self.clearance([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])]);
            if c < self.clear_m {
                return false;
            }
            if s >= len {
                return true;
            }
            s = (s + (c - self.clear_m).max(quarter)).min(len);
        }
    }

    /// The smallest clearance along `a -> b` (sampled a quarter cell apart).
    pub fn segment_clearance(&self, a: P3, b: P3) -> f64 {
        let r = self.map.resolution();
        let n = ((dist(a, b) / (r / 4.0)).ceil() as usize).max(1);
        (0..=n)
            .map(|i| {
                let t = i as f64 / n as f64;
                self.clearance([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])])
            })
            .fold(f64::INFINITY, f64::min)
    }
}
