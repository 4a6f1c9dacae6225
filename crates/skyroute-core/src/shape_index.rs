//! The one spatial index of shapes: a uniform x-y grid of cells, each listing the shapes
//! whose bounding box, grown by an inflation, meets it. Every query of many shapes goes
//! through it: the point clearance, the exact segment test and the segment clearance of
//! [`crate::validity::ObstacleSet`] (so the sparse lattice's long links and
//! `Scenario.clearance_at` too), the sight lines of a masked radar over buildings
//! ([`crate::line_of_sight::Sight`]) and the sensor's [`ShapeIndex`].
//!
//! Why a uniform grid and not a BVH or an R-tree: the shapes of a world are footprints of
//! similar size spread over the x-y plane (buildings, zones, obstacles), so about one shape
//! per cell puts every query's work in the few cells around it, built in O(n) (two passes,
//! no sorting) and updated in O(1) per shape a sensor adds later; a segment walks just the
//! cells its shadow crosses (Amanatides-Woo), which a tree cannot do without descending
//! once per node the segment's box meets. Heavy overlap (thousands of copies of one shape)
//! is the grid's bad case: the cells are coarsened until the entries stay within 16 per
//! shape, so the build stays O(n log n) whatever the input.
//!
//! Three queries, each a superset of the exact answer that the caller then decides exactly
//! (the index only prunes, by boxes that provably contain every point of clearance below
//! zero, so no answer depends on it):
//! - `BoxGrid::rect`: the shapes whose grown box meets an x-y rectangle, each once;
//! - `BoxGrid::walk`: the shapes whose grown box meets a segment, found along the cells
//!   its x-y shadow crosses, in order from its start, each (almost always) once;
//! - `BoxGrid::nearest`: `min(cap, min_i eval(i))` over the shapes, by rings of cells
//!   around the point, each cell skipped when the distance to its cell box (its x-y
//!   square, and in 3D the z range of its shapes) cannot beat the best so far, each shape
//!   when its bounding box cannot: independent of the number of far shapes.
//!
//! ```
//! use skyroute_core::shapes::Shape;
//! use skyroute_core::validity::ObstacleSet;
//! // 200 boxes in a row: a 10 km segment through them, one over them, a point between.
//! let shapes: Vec<Shape> = (0..200)
//!     .map(|i| Shape::Box { min: [i as f64 * 50.0, 0.0, 0.0], max: [i as f64 * 50.0 + 10.0, 10.0, 30.0] })
//!     .collect();
//! let mut set = ObstacleSet::empty(3, 1.0);
//! shapes.iter().for_each(|s| set.push(s));
//! set.build_index();
//! assert!(!set.segment_clear([-5.0, 5.0, 5.0], [10_000.0, 5.0, 5.0])); // through the row
//! assert!(set.segment_clear([-5.0, 5.0, 31.5], [10_000.0, 5.0, 31.5])); // over it
//! assert!((set.clearance([25.0, 5.0, 5.0], 100.0) - 14.0).abs() < 1e-12);
//! ```

use crate::geom::{clip_ray, P3};
use crate::grid_walk::{walk, Ties};
use crate::shapes::Shape;
use crate::termination::{Deadline, Stop};

/// A lower bound of `d(p) - grow` for a shape whose bounding box is `(lo, hi)`, over the
/// first `dim` axes: the distance from `p` to the box minus `grow` outside the box, and
/// `-inf` inside it (a depth has no box bound). Every query prunes by it, with or without
/// an index.
#[inline]
pub(crate) fn clearance_bound((lo, hi): (P3, P3), p: P3, dim: usize, grow: f64) -> f64 {
    let mut s = 0.0;
    for k in 0..dim {
        let e = (lo[k] - p[k]).max(p[k] - hi[k]);
        if e > 0.0 {
            s += e * e;
        }
    }
    if s > 0.0 {
        s.sqrt() - grow
    } else {
        f64::NEG_INFINITY
    }
}

/// True when the segment `a`-`b` meets the box `(lo, hi)` grown by `grow` (slab test over
/// the first `dim` axes).
#[inline]
pub(crate) fn segment_meets_box((lo, hi): (P3, P3), grow: f64, a: P3, b: P3, dim: usize) -> bool {
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let (l, h) = ([lo[0] - grow, lo[1] - grow, lo[2] - grow], [hi[0] + grow, hi[1] + grow, hi[2] + grow]);
    clip_ray(a, d, l, h, 1.0, dim).is_some()
}

/// Cells are padded by this fraction of a cell when a box is inserted, so a box that only
/// touches a cell border (or the corner a segment passes through) is in the cells on both
/// sides.
const PAD: f64 = 1e-6;

/// The largest `f32` not above `x` (rounded down, so a box stored in `f32` still holds
/// the shape: its distance stays a lower bound).
#[inline]
fn down(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 <= x || f.is_nan() {
        return f;
    }
    if f > 0.0 {
        f32::from_bits(f.to_bits() - 1)
    } else if f == 0.0 {
        -f32::from_bits(1)
    } else {
        f32::from_bits(f.to_bits() + 1)
    }
}

/// The smallest `f32` not below `x`.
#[inline]
fn up(x: f64) -> f32 {
    -down(-x)
}

/// One shape in a cell list: its bounding box (not grown; in `f32` rounded outwards),
/// its cells `[x0, x1, y0, y1]` and its index. The box is kept inline and small, so a
/// query reads a cell's shapes from one short run of memory instead of fetching each
/// shape's box from a list (a query is bound by memory, not arithmetic).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    lo: [f32; 3],
    hi: [f32; 3],
    span: [u16; 4],
    i: u32,
}

impl Entry {
    fn new(lo: P3, hi: P3, span: [u16; 4], i: usize) -> Self {
        Entry { lo: lo.map(down), hi: hi.map(up), span, i: i as u32 }
    }

    /// The box, holding the shape's.
    #[inline]
    fn aabb(&self) -> (P3, P3) {
        (self.lo.map(f64::from), self.hi.map(f64::from))
    }

    #[inline]
    fn holds(&self, cx: usize, cy: usize) -> bool {
        let s = self.span;
        (s[0] as usize..=s[1] as usize).contains(&cx) && (s[2] as usize..=s[3] as usize).contains(&cy)
    }
}

/// The uniform x-y grid of shape boxes grown by `grow` (module doc), in compressed rows
/// (the shapes of cell `c` are `entries[start[c]..start[c + 1]]`), with the z range of
/// each cell's grown boxes. Shapes added after the build are kept in a list every query
/// also scans ([`BoxGrid::late_len`]: the owner rebuilds when it grows).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct BoxGrid {
    dim: usize,
    grow: f64,
    origin: [f64; 2],
    /// The cell edge, metres.
    pub(crate) cell: f64,
    n: [usize; 2],
    /// Per cell (and one past the last): where its shapes start in `entries`, and the z
    /// range of its grown boxes in `f32` rounded outwards (empty: `[inf, -inf]`), side by
    /// side so a query reads both from one place.
    head: Vec<(u32, [f32; 2])>,
    entries: Vec<Entry>,
    /// The shapes added after the build.
    late: Vec<Entry>,
    /// How many shapes it holds.
    count: usize,
}

impl BoxGrid {
    /// The grid of `boxes` grown by `grow` in a world of `dim` axes, stopping at
    /// `deadline` (checked every 1,024 boxes in each pass: 20,000 shapes take
    /// milliseconds). `None` when a box is not finite in x or y (the caller scans).
    pub(crate) fn build_until(
        boxes: &[(P3, P3)],
        dim: usize,
        grow: f64,
        deadline: &Deadline,
    ) -> Result<Option<Self>, Stop> {
        const STAGE: &str = "building the obstacle index";
        let mut ticker = deadline.ticker(1024);
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for (a, b) in boxes {
            for k in 0..2 {
                lo[k] = lo[k].min(a[k] - grow);
                hi[k] = hi[k].max(b[k] + grow);
            }
        }
        if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
            return Ok(None);
        }
        let ext = [(hi[0] - lo[0]).max(1e-6), (hi[1] - lo[1]).max(1e-6)];
        // About one shape per cell; at most 1024 cells a side.
        let mut cell = (ext[0] * ext[1] / boxes.len().max(1) as f64).sqrt().max(ext[0].max(ext[1]) / 1024.0);
        let dims = |cell: f64| {
            [((ext[0] / cell).ceil() as usize).clamp(1, 1024), ((ext[1] / cell).ceil() as usize).clamp(1, 1024)]
        };
        // Overlapping shapes would each fill many cells (20,000 copies of one shape, each
        // in every cell, is 4e8 entries): coarsen until the entries stay within 16 per
        // shape, so building the index is O(n log n) whatever the overlap.
        let limit = 16 * boxes.len() + 4096;
        loop {
            let n = dims(cell);
            if n == [1, 1] {
                break;
            }
            let span = |a: f64, b: f64, k: usize| {
                let c = |x: f64| (((x - lo[k]) / cell).floor().max(0.0) as usize).min(n[k] - 1);
                c(b + grow) - c(a - grow) + 1
            };
            let mut entries = 0usize;
            for (a, b) in boxes {
                ticker.tick(STAGE)?;
                entries = entries.saturating_add(span(a[0], b[0], 0).saturating_mul(span(a[1], b[1], 1)));
                if entries > limit {
                    break;
                }
            }
            if entries <= limit {
                break;
            }
            cell *= 2.0;
        }
        let n = dims(cell);
        let cells = n[0] * n[1];
        let mut g = BoxGrid {
            dim,
            grow,
            origin: lo,
            cell,
            n,
            head: vec![(0, [f32::INFINITY, f32::NEG_INFINITY]); cells + 1],
            entries: Vec::new(),
            late: Vec::new(),
            count: boxes.len(),
        };
        // Two passes: count per cell, then fill.
        let spans: Vec<[u16; 4]> = boxes.iter().map(|(a, b)| g.span_of(*a, *b)).collect();
        for s in &spans {
            ticker.tick(STAGE)?;
            for cy in s[2] as usize..=s[3] as usize {
                for cx in s[0] as usize..=s[1] as usize {
                    g.head[cx + n[0] * cy + 1].0 += 1;
                }
            }
        }
        for c in 1..=cells {
            g.head[c].0 += g.head[c - 1].0;
        }
        let mut fill: Vec<u32> = g.head.iter().map(|h| h.0).collect();
        let blank = Entry { lo: [0.0; 3], hi: [0.0; 3], span: [0; 4], i: 0 };
        g.entries = vec![blank; g.head[cells].0 as usize];
        for (i, ((a, b), s)) in boxes.iter().zip(&spans).enumerate() {
            ticker.tick(STAGE)?;
            let e = Entry::new(*a, *b, *s, i);
            for cy in s[2] as usize..=s[3] as usize {
                for cx in s[0] as usize..=s[1] as usize {
                    let c = cx + n[0] * cy;
                    g.entries[fill[c] as usize] = e;
                    fill[c] += 1;
                    let z = &mut g.head[c].1;
                    z[0] = z[0].min(down(a[2] - grow));
                    z[1] = z[1].max(up(b[2] + grow));
                }
            }
        }
        Ok(Some(g))
    }

    /// The cells `[x0, x1, y0, y1]` of the box `(lo, hi)` grown by `grow` and padded.
    fn span_of(&self, lo: P3, hi: P3) -> [u16; 4] {
        let (g, pad) = (self.grow, PAD * self.cell);
        let (x0, x1) = (self.cell_of(lo[0] - g - pad, 0), self.cell_of(hi[0] + g + pad, 0));
        let (y0, y1) = (self.cell_of(lo[1] - g - pad, 1), self.cell_of(hi[1] + g + pad, 1));
        [x0 as u16, x1 as u16, y0 as u16, y1 as u16]
    }

    /// The lower corner of the grid (tests cut segments along its cell borders).
    #[cfg(test)]
    pub(crate) fn origin(&self) -> [f64; 2] {
        self.origin
    }

    /// The cell index along axis `k` of coordinate `x`, clamped to the grid.
    #[inline]
    fn cell_of(&self, x: f64, k: usize) -> usize {
        let f = ((x - self.origin[k]) / self.cell).floor();
        if f > 0.0 {
            (f as usize).min(self.n[k] - 1)
        } else {
            0
        }
    }

    /// The shapes of cell `(cx, cy)`.
    #[inline]
    fn cell_entries(&self, c: usize) -> &[Entry] {
        &self.entries[self.head[c].0 as usize..self.head[c + 1].0 as usize]
    }

    /// Adds the next shape (index: the count so far), its bounding box `(lo, hi)`, to the
    /// list every query scans.
    pub(crate) fn insert(&mut self, lo: P3, hi: P3) {
        self.late.push(Entry::new(lo, hi, [u16::MAX, 0, u16::MAX, 0], self.count));
        self.count += 1;
    }

    /// How many shapes were added after the build (each query scans them).
    pub(crate) fn late_len(&self) -> usize {
        self.late.len()
    }

    /// Calls `f` once with every shape whose grown box meets the x-y rectangle
    /// `[qlo, qhi]`; false (and nothing called) when the query covers more cells than
    /// there are shapes (a scan is as cheap).
    #[inline]
    pub(crate) fn rect(&self, qlo: [f64; 2], qhi: [f64; 2], f: &mut impl FnMut(usize)) -> bool {
        if !(qlo.iter().chain(&qhi).all(|v| v.is_finite())) {
            return false;
        }
        if qlo[0] > qhi[0] || qlo[1] > qhi[1] {
            return true; // an empty rectangle meets nothing
        }
        let (x0, x1) = (self.cell_of(qlo[0], 0), self.cell_of(qhi[0], 0));
        let (y0, y1) = (self.cell_of(qlo[1], 1), self.cell_of(qhi[1], 1));
        if (x1 - x0 + 1) * (y1 - y0 + 1) > self.count {
            return false;
        }
        let g = self.grow;
        let meets = |e: &Entry| {
            let (lo, hi) = e.aabb();
            !(lo[0] - g > qhi[0] || hi[0] + g < qlo[0] || lo[1] - g > qhi[1] || hi[1] + g < qlo[1])
        };
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                for e in self.cell_entries(cx + self.n[0] * cy) {
                    // Report a shape once: from the first query cell it is in.
                    if meets(e) && (e.span[0] as usize).max(x0) == cx && (e.span[2] as usize).max(y0) == cy {
                        f(e.i as usize);
                    }
                }
            }
        }
        self.late.iter().filter(|e| meets(e)).for_each(|e| f(e.i as usize));
        true
    }

    /// `min(cap, min_i eval(i))` over the shapes whose [`clearance_bound`] (their box, the
    /// grid's `grow`) is below the best so far, by rings of cells around `p`: the same
    /// value as that scan over every shape (the pruned ones cannot be below it), for any
    /// `eval(i) >= clearance_bound(i)`.
    ///
    /// Best first within each batch (`p`'s cell with the shapes added late, then one ring
    /// at a time): the candidates the cells hold, sorted
    /// by their bound, are evaluated until the bound reaches the best, so the nearest
    /// shapes are evaluated first and the rest mostly pruned by their box. A ring none of
    /// whose cells can be nearer than the best ends the search.
    pub(crate) fn nearest(&self, p: P3, cap: f64, mut eval: impl FnMut(usize) -> f64) -> f64 {
        let mut best = cap;
        let (px, py) = (self.cell_of(p[0], 0), self.cell_of(p[1], 1));
        let (nx, ny) = (self.n[0], self.n[1]);
        let rmax = px.max(nx - 1 - px).max(py).max(ny - 1 - py);
        let mut cand: Vec<(f64, u32)> = Vec::with_capacity(32);
        for r in 0..=rmax {
            if r > 0 && self.ring_bound(p, px, py, r) >= best {
                break;
            }
            cand.clear();
            let mut visit = |cx: usize, cy: usize| {
                let c = cx + nx * cy;
                let entries = self.cell_entries(c);
                if entries.is_empty() {
                    return;
                }
                let lb = self.cell_bound(c, cx, cy, p);
                if lb > 0.0 && lb >= best {
                    return;
                }
                for e in entries {
                    let b = clearance_bound(e.aabb(), p, self.dim, self.grow);
                    if b < best {
                        cand.push((b, e.i));
                    }
                }
            };
            if r == 0 {
                // The first batch: p's cell, and the shapes added late.
                visit(px, py);
                for e in &self.late {
                    let b = clearance_bound(e.aabb(), p, self.dim, self.grow);
                    if b < best {
                        cand.push((b, e.i));
                    }
                }
            } else {
                let (x0, x1) = (px.saturating_sub(r), (px + r).min(nx - 1));
                let (y0, y1) = (py.saturating_sub(r), (py + r).min(ny - 1));
                // The ring's rows at y = py -+ r (when in the grid), then its columns between.
                for cy in [py.wrapping_sub(r), py + r] {
                    if cy < ny {
                        (x0..=x1).for_each(|cx| visit(cx, cy));
                    }
                }
                for cx in [px.wrapping_sub(r), px + r] {
                    if cx < nx {
                        (y0.max(py.saturating_sub(r - 1))..=y1.min(py + r - 1)).for_each(|cy| visit(cx, cy));
                    }
                }
            }
            cand.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut prev = u32::MAX;
            for &(b, i) in &cand {
                if b >= best {
                    break;
                }
                if i != prev {
                    best = best.min(eval(i as usize));
                    prev = i;
                }
            }
        }
        best
    }

    /// A lower bound of the x-y distance from `p` to every cell of ring `r` (Chebyshev
    /// radius `r` around `p`'s cell `(px, py)`): the least, over the ring's sides inside
    /// the grid, of the distance along that side's axis.
    #[inline]
    fn ring_bound(&self, p: P3, px: usize, py: usize, r: usize) -> f64 {
        let mut lb = f64::INFINITY;
        for (k, c, n) in [(0, px, self.n[0]), (1, py, self.n[1])] {
            if c + r < n {
                lb = lb.min(self.origin[k] + (c + r) as f64 * self.cell - p[k]);
            }
            if c >= r {
                lb = lb.min(p[k] - (self.origin[k] + (c - r + 1) as f64 * self.cell));
            }
        }
        lb.max(0.0)
    }

    /// The distance from `p` to cell `c = (cx, cy)`'s box: its x-y square (the border
    /// cells reach to infinity outward, holding whatever lies beyond the extent) and, in
    /// 3D, the z range of its grown boxes.
    #[inline]
    fn cell_bound(&self, c: usize, cx: usize, cy: usize, p: P3) -> f64 {
        let axis = |k: usize, i: usize| -> f64 {
            let lo = if i == 0 { f64::NEG_INFINITY } else { self.origin[k] + i as f64 * self.cell };
            let hi = if i + 1 == self.n[k] { f64::INFINITY } else { self.origin[k] + (i + 1) as f64 * self.cell };
            (lo - p[k]).max(p[k] - hi).max(0.0)
        };
        let (dx, dy) = (axis(0, cx), axis(1, cy));
        let z = self.head[c].1;
        let dz = if self.dim == 3 { (f64::from(z[0]) - p[2]).max(p[2] - f64::from(z[1])).max(0.0) } else { 0.0 };
        (dx * dx + dy * dy + dz * dz).sqrt()
    }

    /// Calls `f` with every shape whose grown box meets the segment `a`-`b` (over the
    /// world's axes), walking the cells its x-y shadow crosses from `a` (the shapes added
    /// late first), until `f` returns false; true when it never did. A shape is reported
    /// in the first cell of the walk it is in (one it shares with one of the three cells
    /// visited before is skipped), so each is tested about once.
    pub(crate) fn walk(&self, a: P3, b: P3, mut f: impl FnMut(usize) -> bool) -> bool {
        for e in &self.late {
            if segment_meets_box(e.aabb(), self.grow, a, b, self.dim) && !f(e.i as usize) {
                return false;
            }
        }
        let mut last = [(usize::MAX, usize::MAX); 3];
        let mut visit = |x: i64, y: i64| -> bool {
            if x < 0 || y < 0 || x >= self.n[0] as i64 || y >= self.n[1] as i64 {
                return true;
            }
            let (x, y) = (x as usize, y as usize);
            for e in self.cell_entries(x + self.n[0] * y) {
                if last.iter().any(|&(lx, ly)| lx != usize::MAX && e.holds(lx, ly))
                    || !segment_meets_box(e.aabb(), self.grow, a, b, self.dim)
                {
                    continue;
                }
                if !f(e.i as usize) {
                    return false;
                }
            }
            last = [(x, y), last[0], last[1]];
            true
        };
        self.cells_along(a, b, &mut visit)
    }

    /// Calls `visit(cx, cy)` for every cell the x-y shadow of `a`-`b` crosses inside the
    /// grid, in order from `a`, until it returns false (then false): the shadow is clipped
    /// to the grid's rectangle (no grown box reaches outside it) and walked by the one grid
    /// walk ([`crate::grid_walk::walk`], its supercover: a shadow through a cell corner
    /// visits the cells on both sides too). A cell the walk would miss by rounding at a
    /// border holds no box the segment meets that the cell beside it does not hold too
    /// (boxes are padded by [`PAD`] of a cell when inserted).
    fn cells_along(&self, a: P3, b: P3, visit: &mut impl FnMut(i64, i64) -> bool) -> bool {
        let (o, cell) = (self.origin, self.cell);
        let lo = [o[0], o[1], 0.0];
        let hi = [o[0] + self.n[0] as f64 * cell, o[1] + self.n[1] as f64 * cell, 0.0];
        let d = [b[0] - a[0], b[1] - a[1], 0.0];
        let Some((t0, t1)) = clip_ray(a, d, lo, hi, 1.0, 2) else { return true };
        let at = |t: f64| [(a[0] + t * d[0] - o[0]) / cell, (a[1] + t * d[1] - o[1]) / cell, 0.0];
        // A walk across the grid visits at most three cells a step (a corner's two sides).
        let budget = 3 * (self.n[0] + self.n[1]) + 8;
        let mut stopped = false;
        let visited = walk(at(t0), at(t1), 1.0, Ties::Supercover, budget, |c, _| {
            let inside = c[0] >= 0 && c[1] >= 0 && c[0] < self.n[0] as i64 && c[1] < self.n[1] as i64;
            stopped = inside && !visit(c[0], c[1]);
            !stopped
        });
        if stopped {
            return false;
        }
        if visited < budget {
            return true;
        }
        // Never reached for a finite segment; if rounding ever made the walk miss its
        // end, every cell of the shadow's bounding rectangle is visited (a superset).
        let clampc = |v: f64, k: usize| -> i64 { (((v - o[k]) / cell).floor() as i64).clamp(0, self.n[k] as i64 - 1) };
        let (x0, x1) = (clampc(a[0].min(b[0]), 0), clampc(a[0].max(b[0]), 0));
        let (y0, y1) = (clampc(a[1].min(b[1]), 1), clampc(a[1].max(b[1]), 1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                if !visit(x, y) {
                    return false;
                }
            }
        }
        true
    }
}

/// A spatial index over a list of shapes, owned (no borrow): the `BoxGrid` of their
/// bounding boxes (copies too, so the indices are those of the list), the same index as
/// [`crate::validity::ObstacleSet`] keeps. Sensing asks it for the shapes near the UAV
/// instead of scanning every shape of the world.
///
/// ```
/// use skyroute_core::shapes::Shape;
/// use skyroute_core::validity::ShapeIndex;
/// let shapes: Vec<Shape> = (0..100)
///     .map(|i| Shape::Circle { center: [i as f64 * 10.0, 0.0, 0.0], radius: 1.0 })
///     .collect();
/// let index = ShapeIndex::new(&shapes, 2);
/// assert_eq!(index.near([500.0, 0.0, 0.0], 12.0), vec![49, 50, 51]);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeIndex {
    dim: usize,
    boxes: Vec<(P3, P3)>,
    grid: Option<BoxGrid>,
}

impl ShapeIndex {
    /// The index of `shapes` in a world of `dim` axes.
    pub fn new(shapes: &[Shape], dim: usize) -> Self {
        Self::new_until(shapes, dim, &Deadline::never()).expect("no deadline, no stop")
    }

    /// As [`ShapeIndex::new`], stopping at `deadline` (the first sensing of a world of
    /// many shapes builds it, inside the run's deadline).
    pub fn new_until(shapes: &[Shape], dim: usize, deadline: &Deadline) -> Result<Self, Stop> {
        let boxes: Vec<(P3, P3)> = shapes.iter().map(Shape::aabb).collect();
        deadline.check("building the obstacle index")?;
        let grid = if boxes.len() >= 32 { BoxGrid::build_until(&boxes, dim, 0.0, deadline)? } else { None };
        Ok(ShapeIndex { dim, boxes, grid })
    }

    /// The index of the shapes whose bounding boxes are `boxes` (index `i` is `boxes[i]`).
    pub fn of_boxes(boxes: Vec<(P3, P3)>, dim: usize) -> Self {
        let grid = if boxes.len() >= 32 {
            BoxGrid::build_until(&boxes, dim, 0.0, &Deadline::never()).ok().flatten()
        } else {
            None
        };
        ShapeIndex { dim, boxes, grid }
    }

    /// `min(cap, min_i eval(i))` over the shapes, for an `eval(i)` never below the
    /// distance from `p` to shape `i`'s box (outside it; anything inside): a signed
    /// distance. The same value as that scan, looking only at the shapes near `p` (by
    /// rings of cells, best first, each shape pruned by its box).
    ///
    /// ```
    /// use skyroute_core::shapes::Shape;
    /// use skyroute_core::validity::ShapeIndex;
    /// let shapes: Vec<Shape> = (0..100)
    ///     .map(|i| Shape::Circle { center: [i as f64 * 10.0, 0.0, 0.0], radius: 1.0 })
    ///     .collect();
    /// let index = ShapeIndex::new(&shapes, 2);
    /// let p = [503.0, 4.0, 0.0];
    /// let d = index.min_over(p, f64::INFINITY, |i| shapes[i].signed_distance(p, 2).0);
    /// assert!((d - 4.0).abs() < 1e-12);
    /// ```
    pub fn min_over(&self, p: P3, cap: f64, mut eval: impl FnMut(usize) -> f64) -> f64 {
        if let Some(g) = &self.grid {
            return g.nearest(p, cap, eval);
        }
        let mut best = cap;
        for (i, b) in self.boxes.iter().enumerate() {
            if clearance_bound(*b, p, self.dim, 0.0) < best {
                best = best.min(eval(i));
            }
        }
        best
    }

    /// How many shapes it holds.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    /// True when it holds no shape.
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// The indices, ascending, of every shape whose bounding box is within `reach` of
    /// `p` (a superset of the shapes whose signed distance at `p` is `<= reach`).
    pub fn near(&self, p: P3, reach: f64) -> Vec<usize> {
        let box_near = |i: usize| clearance_bound(self.boxes[i], p, self.dim, 0.0) <= reach;
        let mut out = Vec::new();
        if let Some(g) = &self.grid {
            let r = reach.max(0.0);
            if reach.is_finite()
                && g.rect([p[0] - r, p[1] - r], [p[0] + r, p[1] + r], &mut |i| {
                    if box_near(i) {
                        out.push(i)
                    }
                })
            {
                out.sort_unstable();
                return out;
            }
            out.clear();
        }
        out.extend((0..self.boxes.len()).filter(|&i| box_near(i)));
        out
    }
}
