//! The one padded grid layout every grid search uses (A*, Jump Point Search, Lazy
//! Theta*): node ids index a copy of the grid padded with one blocked cell on every side
//! (neighbours never need bounds checks), x fastest; the 8 (2D) or 26 (3D) moves in one
//! fixed order, each with its neighbourhood bit `(dx+1) + 3 (dy+1) + 9 (dz+1)` in the
//! 3x3(x3) block around a node, its id offset, and the neighbourhood bits it needs free
//! under each corner rule. [`GridMap`] is a free/blocked byte per node on this layout.

use super::graph::NO_PARENT;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::termination::{Deadline, Stop};

pub(crate) const SQRT2: f64 = std::f64::consts::SQRT_2;
/// The neighbourhood bit of the node itself, `nbit([0, 0, 0])`.
const CENTRE: u32 = 1 << 13;
/// sqrt(3), to the last bit.
pub(crate) const SQRT3: f64 = 1.732_050_807_568_877_2;

/// Reverses the axes of a 2D or 3D coordinate (its own inverse).
#[inline]
pub(super) fn rev(dim: usize, c: [usize; 3]) -> [usize; 3] {
    if dim == 3 {
        [c[2], c[1], c[0]]
    } else {
        [c[1], c[0], 0]
    }
}

/// The 26 (3D) or 8 (2D) moves in a fixed order, with their neighbourhood bit
/// `(dx+1) + 3 (dy+1) + 9 (dz+1)` in the 3x3x3 block around a node.
pub fn moves(dim: usize) -> Vec<[i32; 3]> {
    let zs: &[i32] = if dim == 3 { &[-1, 0, 1] } else { &[0] };
    let mut out = Vec::new();
    for &dz in zs {
        for dy in -1..=1 {
            for dx in -1..=1 {
                if (dx, dy, dz) != (0, 0, 0) {
                    out.push([dx, dy, dz]);
                }
            }
        }
    }
    out
}

/// The neighbourhood bit of move `d`: `(dx+1) + 3 (dy+1) + 9 (dz+1)`.
#[inline]
pub fn nbit(d: [i32; 3]) -> u32 {
    ((d[0] + 1) + 3 * (d[1] + 1) + 9 * (d[2] + 1)) as u32
}

/// The padded layout of a `dim`-dimensional grid of `size` nodes: padded dimensions, the
/// moves in their fixed order ([`moves`]), their id offsets and neighbourhood bits, and
/// the bits each move needs free.
#[derive(Debug, Clone)]
pub struct Lattice {
    /// 2 or 3.
    pub dim: usize,
    /// Padded nodes per axis (`pdims[2] == 1` in 2D: no padding in z).
    pub pdims: [usize; 3],
    /// Offsets of the 3x3(x3) neighbourhood cells, by neighbourhood bit (in move order).
    pub block_off: Vec<(u32, isize)>,
    /// The moves, in the order of [`moves`].
    pub moves: Vec<[i32; 3]>,
    /// Id offset of each move.
    pub move_off: Vec<isize>,
    /// Neighbourhood bits that must be free, per move, under the no-corner-cutting rule:
    /// every cell of the box the move spans.
    pub need_box: Vec<u32>,
    /// As `need_box` under corner cutting: the target cell only.
    pub need_target: Vec<u32>,
    /// Axis moves only: a diagonal needs the centre bit, which is never free.
    pub need_axis: Vec<u32>,
    /// `1 / pdims[0]` and `1 / (pdims[0] * pdims[1])`, for [`Lattice::coord_mul`].
    inv: [f64; 2],
    /// Each move's coordinate delta packed as [`Lattice::pack`] packs coordinates (two's
    /// complement per field: adding it to a packed coordinate moves it), when every
    /// padded dimension fits [`PACK_BITS`]; `None` otherwise.
    pub move_pack: Option<Vec<u64>>,
}

/// Bits per axis of a packed padded coordinate ([`Lattice::pack`]).
pub const PACK_BITS: u32 = 21;
const PACK_MASK: u64 = (1 << PACK_BITS) - 1;

impl Lattice {
    /// The layout of a grid of `size` nodes (x fastest; `size[2]` ignored in 2D).
    pub fn new(dim: usize, size: [usize; 3]) -> Self {
        let pdims = if dim == 3 { [size[0] + 2, size[1] + 2, size[2] + 2] } else { [size[0] + 2, size[1] + 2, 1] };
        let (sx, sy) = (1isize, pdims[0] as isize);
        let sz = (pdims[0] * pdims[1]) as isize;
        let off = |d: [i32; 3]| d[0] as isize * sx + d[1] as isize * sy + d[2] as isize * sz;
        let mv = moves(dim);
        let block_off = mv.iter().map(|&d| (nbit(d), off(d))).collect();
        let mut move_off = Vec::new();
        let mut need_box = Vec::new();
        let mut need_target = Vec::new();
        let mut need_axis = Vec::new();
        for &d in &mv {
            move_off.push(off(d));
            let k = d.iter().filter(|&&v| v != 0).count();
            need_target.push(1u32 << nbit(d));
            need_axis.push(if k == 1 { 1u32 << nbit(d) } else { 1u32 << nbit([0, 0, 0]) });
            let mut m = 0u32;
            for &e in &mv {
                // e is in the box spanned by d: on every axis e is 0 or d's component.
                if (0..3).all(|a| e[a] == 0 || e[a] == d[a]) {
                    m |= 1 << nbit(e);
                }
            }
            need_box.push(m);
        }
        let packs = pdims.iter().all(|&p| (p as u64) <= PACK_MASK);
        let move_pack = packs.then(|| {
            mv.iter()
                .map(|d| {
                    let v = d[0] as i64 + ((d[1] as i64) << PACK_BITS) + ((d[2] as i64) << (2 * PACK_BITS));
                    v as u64
                })
                .collect()
        });
        Lattice {
            dim,
            pdims,
            move_pack,
            block_off,
            moves: mv,
            move_off,
            need_box,
            need_target,
            need_axis,
            inv: [1.0 / pdims[0] as f64, 1.0 / (pdims[0] * pdims[1]) as f64],
        }
    }

    /// The number of node ids (padding included), as `u128` so that it cannot overflow.
    pub fn padded_len(dim: usize, size: [usize; 3]) -> u128 {
        let p = |k: usize| size[k] as u128 + 2;
        if dim == 3 {
            p(0) * p(1) * p(2)
        } else {
            p(0) * p(1)
        }
    }

    /// The number of node ids (padding included).
    #[inline]
    pub fn len(&self) -> usize {
        self.pdims[0] * self.pdims[1] * self.pdims[2]
    }

    /// Never true: a lattice has at least its padding.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The id of the first interior node of row `(y, z)` (grid coordinates).
    #[inline]
    pub fn row_start(&self, y: usize, z: usize) -> usize {
        let zpad = usize::from(self.dim == 3);
        1 + self.pdims[0] * ((y + 1) + self.pdims[1] * (z + zpad))
    }

    /// The node id of grid coordinates `c` (x fastest; not checked).
    #[inline]
    pub fn id(&self, c: [usize; 3]) -> u32 {
        let z = if self.dim == 3 { c[2] + 1 } else { 0 };
        ((c[0] + 1) + self.pdims[0] * ((c[1] + 1) + self.pdims[1] * z)) as u32
    }

    /// Grid coordinates of a node id, by division.
    #[inline]
    pub fn coord(&self, id: u32) -> [usize; 3] {
        let (i, px, py) = (id as usize, self.pdims[0], self.pdims[1]);
        let x = i % px - 1;
        let t = i / px;
        let y = t % py - 1;
        let z = if self.dim == 3 { t / py - 1 } else { 0 };
        [x, y, z]
    }

    /// Grid coordinates of a node id, by multiplication: floor((i + 1/2) / d) is exact,
    /// as ids are below 2^32 and the divisors below 2^21 (the rounding errors are below
    /// 2^-20, the distance of (i + 1/2) / d from an integer at least 1 / (2d)).
    #[inline]
    pub fn coord_mul(&self, id: u32) -> [usize; 3] {
        let (px, py) = (self.pdims[0], self.pdims[1]);
        let i = id as usize;
        let f = id as f64 + 0.5;
        let zq = (f * self.inv[1]) as usize;
        let r = i - zq * px * py;
        let yq = ((r as f64 + 0.5) * self.inv[0]) as usize;
        let x = r - yq * px;
        let z = if self.dim == 3 { zq - 1 } else { 0 };
        [x - 1, yq - 1, z]
    }

    /// Padded coordinates packed in one `u64`, [`PACK_BITS`] per axis, x lowest (only
    /// meaningful when [`Lattice::move_pack`] is `Some`).
    #[inline]
    pub fn pack(c: [i32; 3]) -> u64 {
        c[0] as u64 | ((c[1] as u64) << PACK_BITS) | ((c[2] as u64) << (2 * PACK_BITS))
    }

    /// The inverse of [`Lattice::pack`].
    #[inline]
    pub fn unpack(p: u64) -> [i32; 3] {
        [(p & PACK_MASK) as i32, ((p >> PACK_BITS) & PACK_MASK) as i32, (p >> (2 * PACK_BITS)) as i32]
    }

    /// Padded coordinates of a node id (the padding at 0).
    #[inline]
    pub fn icoord(&self, id: u32) -> [i32; 3] {
        let (i, px, py) = (id, self.pdims[0] as u32, self.pdims[1] as u32);
        let t = i / px;
        [(i % px) as i32, (t % py) as i32, (t / py) as i32]
    }
}

/// A grid prepared for searching: a free/blocked byte per node on the padded
/// [`Lattice`] (the border blocked), precomputed move lengths, and the cells each move
/// needs free under both corner rules. Build it once and run many queries on it with
/// [`GridMap::astar`] or [`GridMap::jps`].
#[derive(Debug, Clone)]
pub struct GridMap {
    /// 2 or 3.
    pub dim: usize,
    /// Nodes per axis, in the caller's axis order (`size[2] == 1` in 2D).
    pub size: [usize; 3],
    /// Built by [`GridMap::from_row_major`]: the caller's axes are the search's reversed.
    reversed: bool,
    /// Node spacing, metres (1 for [`GridMap::from_row_major`]).
    pub resolution: f64,
    pub(super) lat: Lattice,
    /// 1 = free, padded layout.
    pub(super) free: Vec<u8>,
    /// Length of each move (1, sqrt2, sqrt3 times the resolution).
    pub(super) move_len: Vec<f64>,
}

/// The number of axes of an occupancy array's `shape`: 2 or 3, else the typed error that
/// names `occupancy` and the shape.
fn array_dim(shape: &[usize]) -> Result<usize> {
    match shape.len() {
        d @ (2 | 3) => Ok(d),
        _ => Err(Error::Shape {
            field: "occupancy".into(),
            expected: "a 2D or 3D array".into(),
            got: format!("shape {shape:?}"),
        }),
    }
}

impl GridMap {
    /// Prepares `grid`. Errors: a dimension other than 2/3, a `blocked` vector of the wrong
    /// length, or a grid too large for 32-bit node ids.
    pub fn new(grid: &Grid) -> Result<Self> {
        Self::new_until(grid, &Deadline::never()).map_err(Stop::into_error)
    }

    /// As [`GridMap::new`], stopping at `deadline` (checked every 64 rows).
    pub fn new_until(grid: &Grid, deadline: &Deadline) -> Result<Self, Stop> {
        Self::from_flat(grid.dim, grid.size, grid.resolution, &grid.blocked, |b| b, false, "grid.blocked", deadline)
    }

    /// Prepares a row-major (C-order) occupancy array indexed `[x, y]` or `[x, y, z]`
    /// (`shape` its shape, `cells` its elements in memory order, `is_blocked` tells which
    /// are blocked), without transposing it: the search runs with the array's last axis
    /// innermost, and every coordinate this map takes or returns is in the array's
    /// `[x, y(, z)]` order. Resolution 1. This is what a numpy array gives a binding.
    ///
    /// ```
    /// use skyroute_core::search::{GridMap, GridSearch, GridSearchOptions};
    /// // occ[x][y]: a 3 x 2 array, row-major; the cell x = 1, y = 0 is blocked.
    /// let occ = [false, false, true, false, false, false];
    /// let map = GridMap::from_row_major(&[3, 2], &occ, |b| b).unwrap();
    /// assert!(!map.is_free([1, 0, 0]) && map.is_free([0, 1, 0]));
    /// let p = map.astar([0, 0, 0], [2, 0, 0], &GridSearchOptions::default(), &mut GridSearch::new()).unwrap();
    /// assert_eq!(p.nodes, vec![[0, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0], [2, 0, 0]]);
    /// ```
    pub fn from_row_major<T: Copy>(shape: &[usize], cells: &[T], is_blocked: impl Fn(T) -> bool) -> Result<Self> {
        let dim = array_dim(shape)?;
        let size = if dim == 3 { [shape[2], shape[1], shape[0]] } else { [shape[1], shape[0], 1] };
        Self::from_flat(dim, size, 1.0, cells, is_blocked, true, "occupancy", &Deadline::never())
            .map_err(Stop::into_error)
    }

    /// Prepares a column-major (Fortran-order) occupancy array indexed `[x, y]` or
    /// `[x, y, z]` (`shape` its shape, `cells` its elements in memory order, x fastest):
    /// the grid's own order, read without a copy or a transposition. Resolution 1. This
    /// is what a Fortran-ordered numpy array (the arrays `skyroute.load_movingai`
    /// returns) gives a binding.
    ///
    /// ```
    /// use skyroute_core::search::GridMap;
    /// // occ[x][y] of a 3 x 2 array in column-major order: x fastest; (1, 0) blocked.
    /// let occ = [0u8, 1, 0, 0, 0, 0];
    /// let map = GridMap::from_col_major(&[3, 2], &occ, |v| v != 0).unwrap();
    /// assert!(!map.is_free([1, 0, 0]) && map.is_free([0, 1, 0]) && !map.is_reversed());
    /// ```
    pub fn from_col_major<T: Copy>(shape: &[usize], cells: &[T], is_blocked: impl Fn(T) -> bool) -> Result<Self> {
        let dim = array_dim(shape)?;
        let size = if dim == 3 { [shape[0], shape[1], shape[2]] } else { [shape[0], shape[1], 1] };
        Self::from_flat(dim, size, 1.0, cells, is_blocked, false, "occupancy", &Deadline::never())
            .map_err(Stop::into_error)
    }

    /// Per-node values on the map's padded layout: `cells` holds one value per grid cell
    /// in the map's memory order (the order of the `cells` it was built from), `fill`
    /// goes to the padding. Errors: a length other than the map's cell count
    /// ([`Error::Shape`] naming `field`).
    pub fn lay_out<T: Copy, U: Copy>(&self, field: &str, cells: &[T], fill: U, f: impl Fn(T) -> U) -> Result<Vec<U>> {
        let size =
            [self.lat.pdims[0] - 2, self.lat.pdims[1] - 2, if self.dim == 3 { self.lat.pdims[2] - 2 } else { 1 }];
        let n: usize = size.iter().product();
        if cells.len() != n {
            return Err(Error::Shape {
                field: field.into(),
                expected: format!("{n} cells (an array of shape {:?})", &self.size[..self.dim]),
                got: format!("{} cells", cells.len()),
            });
        }
        let mut out = vec![fill; self.lat.len()];
        for z in 0..size[2] {
            for y in 0..size[1] {
                let src = size[0] * (y + size[1] * z);
                let dst = self.lat.row_start(y, z);
                for (o, &c) in out[dst..dst + size[0]].iter_mut().zip(&cells[src..src + size[0]]) {
                    *o = f(c);
                }
            }
        }
        Ok(out)
    }

    /// `size` and `cells` in the search's own order (x fastest).
    #[allow(clippy::too_many_arguments)] // one private constructor behind three public ones
    fn from_flat<T: Copy>(
        dim: usize,
        size: [usize; 3],
        resolution: f64,
        cells: &[T],
        is_blocked: impl Fn(T) -> bool,
        reversed: bool,
        field: &str,
        deadline: &Deadline,
    ) -> Result<Self, Stop> {
        let mut ticker = deadline.ticker(64);
        if dim != 2 && dim != 3 {
            return Err(Error::invalid("grid.dim", dim, "must be 2 or 3").into());
        }
        let size = if dim == 2 { [size[0], size[1], 1] } else { size };
        let n: usize = size.iter().product();
        if cells.len() != n || n == 0 {
            return Err(Error::Shape {
                field: field.into(),
                expected: format!("{n} > 0 cells for size {size:?}"),
                got: format!("{}", cells.len()),
            }
            .into());
        }
        let pn = Lattice::padded_len(dim, size);
        if pn >= NO_PARENT as u128 {
            return Err(Error::invalid("grid.size", size, "too many cells for 32-bit node ids").into());
        }
        let lat = Lattice::new(dim, size);
        let mut free = vec![0u8; pn as usize];
        for z in 0..size[2] {
            for y in 0..size[1] {
                ticker.tick("building the search map")?;
                let src = size[0] * (y + size[1] * z);
                let dst = lat.row_start(y, z);
                for (f, &c) in free[dst..dst + size[0]].iter_mut().zip(&cells[src..src + size[0]]) {
                    *f = u8::from(!is_blocked(c));
                }
            }
        }
        let r = resolution;
        let move_len =
            lat.moves.iter().map(|d| r * [0.0, 1.0, SQRT2, SQRT3][d.iter().filter(|&&v| v != 0).count()]).collect();
        let user_size = match (reversed, dim) {
            (false, _) => size,
            (true, 3) => [size[2], size[1], size[0]],
            (true, _) => [size[1], size[0], 1],
        };
        Ok(GridMap { dim, size: user_size, reversed, resolution: r, lat, free, move_len })
    }

    /// The padded layout the map's node ids index.
    pub fn lattice(&self) -> &Lattice {
        &self.lat
    }

    /// True for a map built by [`GridMap::from_row_major`] (coordinates in the array's
    /// order, the search's reversed).
    pub fn is_reversed(&self) -> bool {
        self.reversed
    }

    /// The number of node ids (padding included): the size of a search's buffers.
    pub fn node_count(&self) -> usize {
        self.free.len()
    }

    /// The node id (padded index) of grid coordinates `c` (not checked).
    #[inline]
    pub fn id(&self, c: [usize; 3]) -> u32 {
        let c = if self.reversed { rev(self.dim, c) } else { c };
        self.lat.id(c)
    }

    /// Grid coordinates of a node id.
    #[inline]
    pub fn coord(&self, id: u32) -> [usize; 3] {
        let c = self.lat.coord(id);
        if self.reversed {
            rev(self.dim, c)
        } else {
            c
        }
    }

    #[inline]
    pub(super) fn icoord(&self, id: u32) -> [i32; 3] {
        self.lat.icoord(id)
    }

    /// The grid coordinates of every node along a path of straight jumps (each pair of
    /// consecutive ids a straight or diagonal run of equal steps, as 2D and 3D Jump Point
    /// Search return it), the first node included.
    pub(super) fn unjump(&self, path: &[u32]) -> Vec<[usize; 3]> {
        let p = &self.lat.pdims;
        let stride = [1isize, p[0] as isize, (p[0] * p[1]) as isize];
        let mut nodes = Vec::with_capacity(path.len());
        if let Some(&first) = path.first() {
            nodes.push(self.coord(first));
        }
        for w in path.windows(2) {
            let (a, b) = (self.icoord(w[0]), self.icoord(w[1]));
            let step: isize = (0..3).map(|k| (b[k] - a[k]).signum() as isize * stride[k]).sum();
            let n = (0..3).map(|k| (b[k] - a[k]).abs()).max().unwrap_or(0);
            let mut id = w[0] as isize;
            for _ in 0..n {
                id += step;
                nodes.push(self.coord(id as u32));
            }
        }
        nodes
    }

    /// True when grid coordinates `c` are a free node.
    pub fn is_free(&self, c: [usize; 3]) -> bool {
        self.in_range(c) && self.free[self.id(c) as usize] == 1
    }

    /// Marks grid coordinates `c` blocked (or free) for the next queries: O(1), the
    /// neighbour masks are computed on the fly, so a map can grow with what a sensor
    /// finds without being rebuilt. Coordinates outside the grid are ignored.
    ///
    /// ```
    /// use skyroute_core::search::{GridMap, GridSearch, GridSearchOptions, SearchStatus};
    /// use skyroute_core::grid::Grid;
    /// let mut map = GridMap::new(&Grid::new(2, [3, 1, 1], [0.0; 3], 1.0)).unwrap();
    /// map.set_blocked([1, 0, 0], true);
    /// let p = map.astar([0, 0, 0], [2, 0, 0], &GridSearchOptions::default(), &mut GridSearch::new()).unwrap();
    /// assert_eq!(p.status, SearchStatus::NoPath);
    /// ```
    pub fn set_blocked(&mut self, c: [usize; 3], blocked: bool) {
        if self.in_range(c) {
            let id = self.id(c) as usize;
            self.free[id] = u8::from(!blocked);
        }
    }

    pub(super) fn in_range(&self, c: [usize; 3]) -> bool {
        (0..3).all(|k| c[k] < self.size[k])
    }

    /// The neighbourhood bits of the free cells around node `id` (never the node's own
    /// bit, 13: [`Lattice::need_axis`] disables a diagonal by needing it). Read a row of
    /// three cells at a time: 3 (2D) or 9 (3D) slice reads, each one bounds check,
    /// instead of 8 or 26 byte reads.
    #[inline]
    pub(super) fn free_bits(&self, id: u32) -> u32 {
        let px = self.lat.pdims[0];
        let pxy = px * self.lat.pdims[1];
        let i = id as usize;
        let row = |start: usize| -> u32 {
            let r: &[u8; 3] = self.free[start..start + 3].try_into().unwrap_or(&[0; 3]);
            u32::from(r[0]) | (u32::from(r[1]) << 1) | (u32::from(r[2]) << 2)
        };
        if self.dim == 3 {
            let mut m = 0;
            let base = i - pxy - px - 1;
            for dz in 0..3 {
                for dy in 0..3 {
                    m |= row(base + dz * pxy + dy * px) << (3 * dy + 9 * dz);
                }
            }
            m & !CENTRE
        } else {
            // dz = 0: the bits from 9 on.
            let base = i - px - 1;
            ((row(base) | (row(base + px) << 3) | (row(base + 2 * px) << 6)) << 9) & !CENTRE
        }
    }

    /// Node coordinates checked for a search endpoint.
    pub(super) fn endpoint(&self, field: &str, c: [usize; 3]) -> Result<u32> {
        let shown = &c[..self.dim];
        if !self.in_range(c) {
            return Err(Error::endpoint(
                field,
                shown,
                format!("is outside the grid of size {:?}", &self.size[..self.dim]),
            ));
        }
        if self.free[self.id(c) as usize] == 0 {
            return Err(Error::endpoint(field, shown, "is a blocked cell"));
        }
        Ok(self.id(c))
    }
}
