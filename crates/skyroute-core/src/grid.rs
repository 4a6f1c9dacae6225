//! Occupancy grids. Nodes sit on the lattice `origin + i * resolution` (so a start at a
//! bound lands exactly on a node); index = `x + nx * (y + ny * z)`; 2D grids have `nz = 1`.
//! A MovingAI map is a grid with origin 0 and resolution 1: node `(x, y)` is cell `(x, y)`,
//! and a blocked cell is the unit square (cube) centred on its node.
//!
//! Also here: the exact Euclidean distance transform ([`DistanceField`], Felzenszwalb and
//! Huttenlocher 2012). Rasterising a world into a grid (`Grid::rasterise`) and the
//! per-node threat density are in [`crate::raster`], above the world (which holds a grid
//! as its voxel map).
//!
//! **The cell-box model.** A blocked cell is the closed box of edge `resolution` centred
//! on its node, and the obstacle of a grid is the union of those boxes. Every distance in
//! this module is the Euclidean distance to that union: a free node next to a blocked one
//! is `resolution / 2` from it, a diagonal neighbour `resolution * sqrt(2) / 2`; inside,
//! the (negative) distance is minus the distance to the nearest free cell's box, so a
//! blocked node next to a free one is at `-resolution / 2`. Cells outside the grid are
//! neither (they are no obstacle and no free space).
//!
//! ```
//! use skyroute_core::grid::Grid;
//! let mut g = Grid::new(2, [9, 9, 1], [0.0; 3], 1.0);
//! let i = g.index([4, 4, 0]);
//! g.blocked[i] = true;
//! let f = g.distance_field();
//! assert_eq!(f.at([6, 4, 0]), 1.5);               // two cells east: 2 - 1/2
//! assert_eq!(f.at([4, 4, 0]), -0.5);              // the blocked node itself
//! let (d, grad) = f.sample([7.0, 4.0, 0.0]);      // trilinear between nodes
//! assert!((d - 2.5).abs() < 1e-12 && (grad[0] - 1.0).abs() < 1e-12);
//! assert_eq!(g.surface_distance([6.0, 4.0, 0.0]), 1.5);
//! ```

use crate::error::{Error, Result};
use crate::geom::P3;
use crate::shapes::Shape;
use crate::termination::{node_count, Deadline, Limits, MemoryBudget, Stop};
use std::sync::{Arc, OnceLock};

/// Bytes an occupancy grid takes per node (one `bool`).
pub const GRID_BYTES_PER_NODE: u64 = 1;

/// Bytes a [`DistanceField`] takes per node while it is built: its `f64` values and the
/// two `f64` transforms they come from.
pub const FIELD_BYTES_PER_NODE: u64 = 24;

/// The product of the first `dim` sizes, saturating (for error messages).
fn nodes_u128(dim: usize, size: [usize; 3]) -> u128 {
    size.iter().take(dim.clamp(1, 3)).fold(1u128, |n, &s| n.saturating_mul(s as u128))
}

/// Nodes a side of a block of [`Grid::block_occupancy`].
pub const BLOCK: usize = 8;
/// The z extent of a block, 2D (1: the one layer) and 3D.
const BLOCK_Z: [usize; 2] = [1, BLOCK];

/// A 2D or 3D occupancy grid.
///
/// The grid caches its [`DistanceField`] on first use ([`Grid::distance_field`],
/// [`Grid::surface_distance`]). `blocked` is public: after changing it on a grid whose
/// field was already used, call [`Grid::clear_cache`]. A clone starts without the cache
/// (clones are usually made to be changed).
#[derive(Debug)]
pub struct Grid {
    /// 2 or 3.
    pub dim: usize,
    /// Nodes per axis; `size[2] == 1` in 2D.
    pub size: [usize; 3],
    /// World position of node `[0, 0, 0]`.
    pub origin: P3,
    /// Node spacing, metres.
    pub resolution: f64,
    /// `true` = blocked, flat in index order.
    pub blocked: Vec<bool>,
    field: OnceLock<Arc<DistanceField>>,
    blocks: OnceLock<Arc<Vec<bool>>>,
}

impl Clone for Grid {
    fn clone(&self) -> Self {
        Grid {
            dim: self.dim,
            size: self.size,
            origin: self.origin,
            resolution: self.resolution,
            blocked: self.blocked.clone(),
            field: OnceLock::new(),
            blocks: OnceLock::new(),
        }
    }
}

impl PartialEq for Grid {
    /// Grids are equal when their geometry and cells are (the cache does not count).
    fn eq(&self, o: &Self) -> bool {
        self.dim == o.dim
            && self.size == o.size
            && self.origin == o.origin
            && self.resolution == o.resolution
            && self.blocked == o.blocked
    }
}

impl Grid {
    /// An all-free grid.
    ///
    /// # Panics
    ///
    /// When the node count overflows `usize` (input-driven sizes go through
    /// [`Grid::with_budget`], which returns an error instead).
    pub fn new(dim: usize, size: [usize; 3], origin: P3, resolution: f64) -> Self {
        match Self::with_budget(dim, size, origin, resolution, &MemoryBudget::from_bytes(u64::MAX), "grid.size") {
            Ok(g) => g,
            Err(e) => panic!("Grid::new: {e}"),
        }
    }

    /// An all-free grid whose node count is checked (no overflow) and whose memory is
    /// compared with `budget` before it is allocated; errors name `field`.
    ///
    /// ```
    /// use skyroute_core::grid::Grid;
    /// use skyroute_core::termination::MemoryBudget;
    /// let big = Grid::with_budget(3, [1 << 32, 1 << 32, 1], [0.0; 3], 1.0, &MemoryBudget::default(), "map");
    /// assert!(big.unwrap_err().to_string().contains("18446744073709551616 nodes"));
    /// ```
    pub fn with_budget(
        dim: usize,
        size: [usize; 3],
        origin: P3,
        resolution: f64,
        budget: &MemoryBudget,
        field: &str,
    ) -> Result<Self> {
        if dim != 2 && dim != 3 {
            return Err(Error::invalid(format!("{field}.dim"), dim, "must be 2 or 3"));
        }
        let size = if dim == 2 { [size[0], size[1], 1] } else { size };
        let what = "an occupancy grid";
        let n = node_count(dim, size).ok_or_else(|| Error::Memory {
            field: field.into(),
            what: what.into(),
            nodes: nodes_u128(dim, size),
            bytes: nodes_u128(dim, size),
            budget: budget.bytes(),
        })?;
        budget.check(field, what, n as u128, GRID_BYTES_PER_NODE)?;
        Ok(Grid {
            dim,
            size,
            origin,
            resolution,
            blocked: vec![false; n],
            field: OnceLock::new(),
            blocks: OnceLock::new(),
        })
    }

    /// The number of nodes.
    #[inline]
    pub fn len(&self) -> usize {
        self.blocked.len()
    }

    /// True for a grid of no node.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.blocked.is_empty()
    }

    /// The index of node coordinates `c` (`x + nx * (y + ny * z)`).
    #[inline]
    pub fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.size[0] * (c[1] + self.size[1] * c[2])
    }

    /// The node coordinates of index `i`.
    #[inline]
    pub fn coord(&self, i: usize) -> [usize; 3] {
        let nx = self.size[0];
        let ny = self.size[1];
        [i % nx, (i / nx) % ny, i / (nx * ny)]
    }

    /// World position of a node.
    #[inline]
    pub fn point(&self, c: [usize; 3]) -> P3 {
        let r = self.resolution;
        [self.origin[0] + c[0] as f64 * r, self.origin[1] + c[1] as f64 * r, self.origin[2] + c[2] as f64 * r]
    }

    /// The node nearest to `p`, or `None` outside the grid.
    pub fn node_of(&self, p: P3) -> Option<[usize; 3]> {
        let mut c = [0usize; 3];
        for k in 0..self.dim {
            let f = ((p[k] - self.origin[k]) / self.resolution).round();
            if !(f >= 0.0 && f < self.size[k] as f64) {
                return None;
            }
            c[k] = f as usize;
        }
        Some(c)
    }

    /// True when the node nearest to `p` is blocked, or `p` is outside the grid.
    pub fn is_blocked_point(&self, p: P3) -> bool {
        self.node_of(p).is_none_or(|c| self.blocked[self.index(c)])
    }

    /// The inclusive node-coordinate box of the nodes within `r` (per axis) of `c`, or
    /// `None` when it misses the grid. Infinite or NaN extents cover the whole axis.
    pub fn node_box(&self, c: P3, r: f64) -> Option<([usize; 3], [usize; 3])> {
        self.node_range([c[0] - r, c[1] - r, c[2] - r], [c[0] + r, c[1] + r, c[2] + r])
    }

    /// The inclusive node-coordinate box of the nodes inside the box `[lo, hi]`, or `None`
    /// when it misses the grid. Infinite extents cover the whole axis.
    pub fn node_range(&self, lo: P3, hi: P3) -> Option<([usize; 3], [usize; 3])> {
        let mut a = [0usize; 3];
        let mut b = [0usize; 3];
        for k in 0..self.dim {
            let n = self.size[k] as f64;
            let l = ((lo[k] - self.origin[k]) / self.resolution).ceil();
            let h = ((hi[k] - self.origin[k]) / self.resolution).floor();
            let l = if l.is_nan() { 0.0 } else { l.max(0.0) };
            let h = if h.is_nan() { n - 1.0 } else { h.min(n - 1.0) };
            if l > h {
                return None;
            }
            a[k] = l as usize;
            b[k] = h as usize;
        }
        Some((a, b))
    }

    /// The grid's distance field, computed on first use and cached (see
    /// [`Grid::clear_cache`]).
    pub fn distance_field(&self) -> &DistanceField {
        self.field.get_or_init(|| Arc::new(DistanceField::new(self)))
    }

    /// As [`Grid::distance_field`], within `limits`: the field's memory is compared with
    /// the budget first, and the transform stops at the deadline (nothing is cached then).
    pub fn distance_field_within(&self, limits: &Limits) -> Result<&DistanceField, Stop> {
        if let Some(f) = self.field.get() {
            return Ok(f);
        }
        let f = DistanceField::new_within(self, limits)?;
        Ok(self.field.get_or_init(|| Arc::new(f)))
    }

    /// Forgets the cached distance field (call it after changing `blocked`).
    pub fn clear_cache(&mut self) {
        self.field = OnceLock::new();
        self.blocks = OnceLock::new();
    }

    /// Per block of [`BLOCK`] nodes a side (blocks in index order, `ceil(size / BLOCK)`
    /// per used axis), whether any node in it is blocked: lets a nearest-voxel query skip
    /// empty space a block at a time ([`crate::voxel_set::VoxelSet::distance`]). Cached on
    /// first use, as the distance field ([`Grid::clear_cache`]).
    ///
    /// ```
    /// use skyroute_core::grid::{Grid, BLOCK};
    /// let mut g = Grid::new(2, [20, 10, 1], [0.0; 3], 1.0);
    /// let i = g.index([17, 3, 0]);
    /// g.blocked[i] = true;
    /// assert_eq!(g.block_occupancy(), &[false, false, true, false, false, false]);
    /// assert_eq!(BLOCK, 8);
    /// ```
    pub fn block_occupancy(&self) -> &[bool] {
        self.blocks.get_or_init(|| {
            let nb = self.block_counts();
            let mut out = vec![false; nb[0] * nb[1] * nb[2]];
            for z in 0..self.size[2] {
                for y in 0..self.size[1] {
                    let row = &self.blocked[self.size[0] * (y + self.size[1] * z)..][..self.size[0]];
                    let brow = nb[0] * (y / BLOCK + nb[1] * (z / BLOCK_Z[self.dim - 2]));
                    for (bx, chunk) in row.chunks(BLOCK).enumerate() {
                        if chunk.iter().any(|&b| b) {
                            out[brow + bx] = true;
                        }
                    }
                }
            }
            Arc::new(out)
        })
    }

    /// Blocks per axis of [`Grid::block_occupancy`].
    pub fn block_counts(&self) -> [usize; 3] {
        let z = if self.dim == 3 { self.size[2].div_ceil(BLOCK) } else { 1 };
        [self.size[0].div_ceil(BLOCK), self.size[1].div_ceil(BLOCK), z]
    }

    /// Distance from `p` to the surface of the nearest blocked cell (negative inside one),
    /// in the cell-box model: [`DistanceField::sample`] of the cached field (exact on
    /// nodes, interpolated between them). A point outside the grid adds its distance to
    /// the grid's node box (an upper bound). `+inf` when no cell is blocked.
    pub fn surface_distance(&self, p: P3) -> f64 {
        self.distance_field().sample(p).0
    }

    /// Blocks every node within `inflation` of `shape` (signed distance `< inflation`),
    /// touching only the nodes of its bounding box; returns how many it newly blocked.
    /// Incremental: a shape sensed later is added without re-rasterising the world.
    ///
    /// In 3D, the convex shapes (sphere, vertical cylinder, hemisphere) are
    /// filled column by column: the nodes of an `(x, y)` column within the inflation form
    /// one `z` interval known in closed form, so only its two end nodes are tested with
    /// the signed distance (which keeps the result exactly that of the per-node test).
    pub fn block_shape(&mut self, shape: &Shape, inflation: f64) -> usize {
        self.block_shape_with(shape, inflation, |_| {})
    }

    /// As [`Grid::block_shape`], calling `on_block` with each node it newly blocks (a
    /// search map kept in step with the grid updates just those).
    pub fn block_shape_with(&mut self, shape: &Shape, inflation: f64, on_block: impl FnMut([usize; 3])) -> usize {
        self.block_shape_until(shape, inflation, &Deadline::never(), on_block).unwrap_or(0)
    }

    /// As [`Grid::block_shape_with`], stopping at `deadline` (checked every 64 columns;
    /// the nodes blocked so far stay blocked).
    pub fn block_shape_until(
        &mut self,
        shape: &Shape,
        inflation: f64,
        deadline: &Deadline,
        mut on_block: impl FnMut([usize; 3]),
    ) -> Result<usize, Stop> {
        let mut ticker = deadline.ticker(64);
        let (lo, hi) = shape.aabb();
        let res = self.resolution;
        let pad = inflation + 1e-9 * res;
        let lo = [lo[0] - pad, lo[1] - pad, lo[2] - pad];
        let hi = [hi[0] + pad, hi[1] + pad, hi[2] + pad];
        let Some((a, b)) = self.node_range(lo, hi) else { return Ok(0) };
        let dim = self.dim;
        let mut n = 0;
        // The open z interval of the column through (x, y), for the shapes that have one.
        let column = |p: P3| -> Option<Option<(f64, f64)>> {
            let rr = |c: P3| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2);
            match *shape {
                Shape::Sphere { center: c, radius: r } => {
                    let big = (r + inflation).powi(2) - rr(c);
                    Some((big > 0.0).then(|| (c[2] - big.sqrt(), c[2] + big.sqrt())))
                }
                Shape::Cylinder { center: c, radius: r, height: h } => {
                    let dh = rr(c).sqrt() - r;
                    if dh < 0.0 {
                        Some(Some((c[2] - inflation, c[2] + h + inflation)))
                    } else if dh < inflation {
                        let e = (inflation * inflation - dh * dh).sqrt();
                        Some(Some((c[2] - e, c[2] + h + e)))
                    } else {
                        Some(None)
                    }
                }
                Shape::Hemisphere { center: c, radius: r } => {
                    // Above the base the inflated dome is the ball of radius r + inflation;
                    // below it, the base disc grown by the inflation (a rounded rim).
                    let big = (r + inflation).powi(2) - rr(c);
                    if big <= 0.0 {
                        return Some(None);
                    }
                    let top = c[2] + big.sqrt();
                    let dh = rr(c).sqrt() - r;
                    if dh < 0.0 {
                        Some(Some((c[2] - inflation, top)))
                    } else if dh < inflation {
                        Some(Some((c[2] - (inflation * inflation - dh * dh).sqrt(), top)))
                    } else {
                        Some(None)
                    }
                }
                _ => None,
            }
        };
        for y in a[1]..=b[1] {
            for x in a[0]..=b[0] {
                ticker.tick("rasterising the obstacles")?;
                let p0 = self.point([x, y, 0]);
                let span = if dim == 3 { column(p0) } else { None };
                let (z0, z1) = match span {
                    Some(None) => continue,
                    Some(Some((zl, zh))) => {
                        let oz = self.origin[2];
                        let k0 = (((zl - oz) / res).floor().max(a[2] as f64)) as usize;
                        let k1 = (((zh - oz) / res).ceil().min(b[2] as f64)) as usize;
                        if k0 > k1 {
                            continue;
                        }
                        (k0, k1)
                    }
                    None => (a[2], b[2]),
                };
                for z in z0..=z1 {
                    let i = self.index([x, y, z]);
                    if self.blocked[i] {
                        continue;
                    }
                    // Interior nodes of a closed-form column are inside by construction;
                    // the ends (and every node of other shapes) get the exact test.
                    let interior = span.is_some() && z > z0 + 1 && z + 1 < z1;
                    if interior || shape.signed_distance(self.point([x, y, z]), dim).0 < inflation {
                        self.blocked[i] = true;
                        n += 1;
                        on_block([x, y, z]);
                    }
                }
            }
        }
        Ok(n)
    }
}

// ---------------------------------------------------------------------------------------
// The exact Euclidean distance transform.

/// One 1D pass of the cell-box distance transform (Felzenszwalb and Huttenlocher's lower
/// envelope of parabolas). Input `f[j]`: squared distance so far at cell `j` (`inf`:
/// none). Output `d[y] = min_j f[j] + g(y - j)` with `g(0) = 0` and
/// `g(k) = (2|k| - 1)^2` otherwise: the squared distance, in half cells, from node `y` to
/// the box of cell `j`. For `k != 0`, `g(k)` is the smaller of the parabolas centred on
/// the box faces `2j - 1` and `2j + 1` (doubled coordinates), and the `k = 0` term is
/// `f[y]` itself; the faces of neighbouring cells coincide, so the envelope runs over
/// `n + 1` parabolas centred at `2m + 1`, `m = -1 .. n-1`, of height `min(f[m], f[m+1])`.
/// `v`, `z` and `h` are scratch buffers.
fn box_edt_1d(f: &[f64], d: &mut [f64], v: &mut Vec<f64>, z: &mut Vec<f64>, h: &mut Vec<f64>) {
    let n = f.len();
    v.clear();
    z.clear();
    h.clear();
    for m in -1..n as isize {
        let a = if m >= 0 { f[m as usize] } else { f64::INFINITY };
        let b = if m + 1 < n as isize { f[(m + 1) as usize] } else { f64::INFINITY };
        let fq = a.min(b);
        if !fq.is_finite() {
            continue;
        }
        let q = (2 * m + 1) as f64;
        loop {
            match v.last() {
                None => {
                    v.push(q);
                    h.push(fq);
                    z.push(f64::NEG_INFINITY);
                    break;
                }
                Some(&p) => {
                    let fp = h[h.len() - 1];
                    let s = ((fq + q * q) - (fp + p * p)) / (2.0 * (q - p));
                    if s <= z[z.len() - 1] {
                        v.pop();
                        h.pop();
                        z.pop();
                        continue;
                    }
                    v.push(q);
                    h.push(fq);
                    z.push(s);
                    break;
                }
            }
        }
    }
    if v.is_empty() {
        d.copy_from_slice(f);
        return;
    }
    let mut k = 0;
    for (y, out) in d.iter_mut().enumerate() {
        let x = (2 * y) as f64;
        while k + 1 < v.len() && z[k + 1] < x {
            k += 1;
        }
        let e = (x - v[k]) * (x - v[k]) + h[k];
        *out = e.min(f[y]);
    }
}

/// Squared cell-box distances (in half cells) from every node to the nearest cell with
/// `target[i] == true` (0 on those cells, `inf` when there is none), separably per axis.
fn box_edt(
    size: [usize; 3],
    dim: usize,
    target: impl Fn(usize) -> bool,
    deadline: &Deadline,
) -> Result<Vec<f64>, Stop> {
    let mut ticker = deadline.ticker(64);
    let n = size[0] * size[1] * size[2];
    let mut a: Vec<f64> = (0..n).map(|i| if target(i) { 0.0 } else { f64::INFINITY }).collect();
    let strides = [1, size[0], size[0] * size[1]];
    let (mut v, mut z, mut h) = (Vec::new(), Vec::new(), Vec::new());
    for axis in 0..dim {
        let len = size[axis];
        let stride = strides[axis];
        let mut line = vec![0.0; len];
        let mut out = vec![0.0; len];
        // Every line along `axis`: its start is a node with coordinate 0 on it, index
        // `lo + stride * len * hi` (`lo` below the axis' stride), enumerated directly (a
        // scan of every node for them would run unchecked between two ticks).
        for start in (0..n / (stride * len)).flat_map(|hi| (0..stride).map(move |lo| lo + stride * len * hi)) {
            ticker.tick("building the distance field")?;
            for (j, l) in line.iter_mut().enumerate() {
                *l = a[start + j * stride];
            }
            box_edt_1d(&line, &mut out, &mut v, &mut z, &mut h);
            for (j, o) in out.iter().enumerate() {
                a[start + j * stride] = *o;
            }
        }
    }
    Ok(a)
}

/// The signed distance field of a grid in the cell-box model (see the module doc):
/// exact at every node, by the separable exact Euclidean distance transform of
/// Felzenszwalb and Huttenlocher ("Distance transforms of sampled functions", Theory of
/// Computing 8, 2012), run once towards the blocked cells (free nodes) and once towards
/// the free cells (blocked nodes, negative). `O(cells)` time.
///
/// [`DistanceField::sample`] interpolates it (bi/trilinear) with its gradient; the
/// potential-field planners use it for grid worlds.
#[derive(Clone, PartialEq)]
pub struct DistanceField {
    /// 2 or 3.
    pub dim: usize,
    /// Nodes per axis.
    pub size: [usize; 3],
    /// World position of node `[0, 0, 0]`.
    pub origin: P3,
    /// Node spacing, metres.
    pub resolution: f64,
    /// Signed distance (metres) per node, in index order; `+inf` everywhere when no cell
    /// is blocked, `-inf` everywhere when none is free.
    pub values: Vec<f64>,
}

impl std::fmt::Debug for DistanceField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DistanceField")
            .field("dim", &self.dim)
            .field("size", &self.size)
            .field("origin", &self.origin)
            .field("resolution", &self.resolution)
            .finish_non_exhaustive()
    }
}

impl DistanceField {
    /// The exact signed distance field of `grid` (prefer the cached
    /// [`Grid::distance_field`]).
    pub fn new(grid: &Grid) -> Self {
        let unlimited = Limits::new(Deadline::never(), MemoryBudget::from_bytes(u64::MAX));
        match Self::new_within(grid, &unlimited) {
            Ok(f) => f,
            Err(e) => panic!("DistanceField::new: {}", e.into_error()),
        }
    }

    /// As [`DistanceField::new`], within `limits`: [`FIELD_BYTES_PER_NODE`] per node
    /// compared with the memory budget first, the deadline checked every 64 lines.
    pub fn new_within(grid: &Grid, limits: &Limits) -> Result<Self, Stop> {
        let size = grid.size;
        let dim = grid.dim;
        limits.memory.check("world.map", "a distance field", grid.len() as u128, FIELD_BYTES_PER_NODE)?;
        let deadline = &limits.deadline;
        let out = box_edt(size, dim, |i| grid.blocked[i], deadline)?;
        let has_free = grid.blocked.iter().any(|b| !b);
        let inside = if has_free { Some(box_edt(size, dim, |i| !grid.blocked[i], deadline)?) } else { None };
        let half = 0.5 * grid.resolution;
        let values = (0..grid.len())
            .map(|i| {
                if grid.blocked[i] {
                    inside.as_ref().map_or(f64::NEG_INFINITY, |v| -half * v[i].sqrt())
                } else {
                    half * out[i].sqrt()
                }
            })
            .collect();
        Ok(DistanceField { dim, size, origin: grid.origin, resolution: grid.resolution, values })
    }

    /// The signed distance at node `c` (exact).
    #[inline]
    pub fn at(&self, c: [usize; 3]) -> f64 {
        self.values[c[0] + self.size[0] * (c[1] + self.size[1] * c[2])]
    }

    /// The gradient at node `c` by central differences (one-sided on the border, 0 along
    /// an axis of one node or next to an infinite value).
    pub fn node_gradient(&self, c: [usize; 3]) -> P3 {
        let mut g = [0.0; 3];
        for (k, gk) in g.iter_mut().enumerate().take(self.dim) {
            let n = self.size[k];
            if n < 2 {
                continue;
            }
            let (mut lo, mut hi) = (c, c);
            lo[k] = c[k].saturating_sub(1);
            hi[k] = (c[k] + 1).min(n - 1);
            let d = (self.at(hi) - self.at(lo)) / ((hi[k] - lo[k]) as f64 * self.resolution);
            *gk = if d.is_finite() { d } else { 0.0 };
        }
        g
    }

    /// The distance at `p` and its gradient: bi/trilinear interpolation of the node values
    /// and of the nodes' central-difference gradients. `p` outside the grid is clamped to
    /// it and its distance to the grid's box added (an upper bound). In a field with no
    /// blocked cell the answer is `(+inf, 0)`.
    ///
    /// ```
    /// use skyroute_core::grid::{DistanceField, Grid};
    /// let mut g = Grid::new(3, [8, 8, 8], [0.0; 3], 0.5);
    /// let i = g.index([0, 0, 0]);
    /// g.blocked[i] = true;
    /// let f = DistanceField::new(&g);
    /// let (d, _) = f.sample([1.0, 0.0, 0.0]);
    /// assert!((d - 0.75).abs() < 1e-12); // node 2 on x: 1.0 - 0.25
    /// ```
    pub fn sample(&self, p: P3) -> (f64, P3) {
        let mut i0 = [0usize; 3];
        let mut t = [0.0; 3];
        let mut outside2 = 0.0;
        for k in 0..self.dim {
            let n = self.size[k];
            let u = (p[k] - self.origin[k]) / self.resolution;
            let hi = (n - 1) as f64;
            let uc = if u.is_nan() { 0.0 } else { u.clamp(0.0, hi) };
            outside2 += ((u - uc) * self.resolution).powi(2);
            let f = uc.floor().min((n.max(2) - 2) as f64).max(0.0);
            i0[k] = f as usize;
            t[k] = if n < 2 { 0.0 } else { uc - f };
        }
        let corners = 1usize << self.dim;
        let mut d = 0.0;
        let mut grad = [0.0; 3];
        for corner in 0..corners {
            let mut c = i0;
            let mut w = 1.0;
            for k in 0..self.dim {
                if corner >> k & 1 == 1 {
                    c[k] = (i0[k] + 1).min(self.size[k] - 1);
                    w *= t[k];
                } else {
                    w *= 1.0 - t[k];
                }
            }
            let v = self.at(c);
            if !v.is_finite() {
                return (v, [0.0; 3]);
            }
            if w == 0.0 {
                continue;
            }
            d += w * v;
            let gc = self.node_gradient(c);
            for k in 0..self.dim {
                grad[k] += w * gc[k];
            }
        }
        (d + outside2.sqrt(), grad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Brute force: signed distance from node `c` to the union of blocked boxes.
    fn brute(g: &Grid, c: [usize; 3]) -> f64 {
        let p = g.point(c);
        let me = g.blocked[g.index(c)];
        let h = 0.5 * g.resolution;
        let mut best = f64::INFINITY;
        for i in 0..g.len() {
            if g.blocked[i] == me {
                continue;
            }
            let q = g.point(g.coord(i));
            let o: f64 = (0..g.dim).map(|k| ((p[k] - q[k]).abs() - h).max(0.0).powi(2)).sum();
            best = best.min(o.sqrt());
        }
        if me {
            -best
        } else {
            best
        }
    }

    #[test]
    fn edt_matches_brute_force_2d_and_3d() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        for (dim, size, p) in [(2, [23, 17, 1], 0.2), (2, [9, 31, 1], 0.05), (3, [11, 9, 7], 0.15), (3, [6, 6, 6], 0.6)]
        {
            let mut g = Grid::new(dim, size, [1.0, -2.0, 0.5], 0.7);
            for b in g.blocked.iter_mut() {
                *b = rng.random_bool(p);
            }
            let f = DistanceField::new(&g);
            for i in 0..g.len() {
                let c = g.coord(i);
                let want = brute(&g, c);
                assert!((f.at(c) - want).abs() < 1e-9, "{dim}D {size:?} node {c:?}: {} vs {want}", f.at(c));
            }
        }
    }

    #[test]
    fn empty_and_full_fields() {
        let g = Grid::new(2, [4, 4, 1], [0.0; 3], 1.0);
        assert_eq!(g.surface_distance([1.0, 1.0, 0.0]), f64::INFINITY);
        let mut full = g.clone();
        full.blocked.iter_mut().for_each(|b| *b = true);
        assert_eq!(full.surface_distance([1.0, 1.0, 0.0]), f64::NEG_INFINITY);
    }

    #[test]
    fn cache_is_cleared() {
        let mut g = Grid::new(2, [5, 1, 1], [0.0; 3], 1.0);
        g.blocked[0] = true;
        assert_eq!(g.surface_distance([4.0, 0.0, 0.0]), 3.5);
        g.blocked[3] = true;
        g.clear_cache();
        assert_eq!(g.surface_distance([4.0, 0.0, 0.0]), 0.5);
    }

    #[test]
    fn gradient_points_away() {
        let mut g = Grid::new(2, [21, 21, 1], [0.0; 3], 1.0);
        let i = g.index([10, 10, 0]);
        g.blocked[i] = true;
        let f = g.distance_field();
        let (_, gr) = f.sample([15.3, 12.2, 0.0]);
        let dir = [5.3f64, 2.2];
        let n = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
        assert!(gr[0] * dir[0] / n + gr[1] * dir[1] / n > 0.95, "{gr:?}");
    }
}
