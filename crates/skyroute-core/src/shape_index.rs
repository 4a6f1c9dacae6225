//! A uniform x-y bucket grid of shape bounding boxes: the spatial index under every
//! obstacle query of many shapes ([`crate::validity::ObstacleSet`]'s buckets, and the
//! sensor's [`ShapeIndex`]), built in O(n log n) whatever the overlap, under a deadline.

use crate::geom::P3;
use crate::shapes::Shape;
use crate::termination::{Deadline, Stop};

/// A uniform x-y grid of shape indices by bounding box (cells clamped at the border, so
/// a shape outside the grid's extent lands in a border cell and is still found).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Buckets {
    origin: [f64; 2],
    /// The cell edge, metres.
    pub(crate) cell: f64,
    n: [usize; 2],
    cells: Vec<Vec<u32>>,
}

impl Buckets {
    /// The bucket grid of `boxes`, stopping at `deadline` (checked every 1,024 boxes in
    /// each pass: 20,000 shapes take milliseconds, a 10 ms deadline's whole slack).
    pub(crate) fn build_until(boxes: &[(P3, P3)], deadline: &Deadline) -> Result<Option<Self>, Stop> {
        const STAGE: &str = "building the obstacle index";
        let mut ticker = deadline.ticker(1024);
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for (a, b) in boxes {
            for k in 0..2 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
            return Ok(None);
        }
        let ext = [(hi[0] - lo[0]).max(1e-6), (hi[1] - lo[1]).max(1e-6)];
        // About one shape per cell; at most 1024 cells a side.
        let mut cell = (ext[0] * ext[1] / boxes.len() as f64).sqrt().max(ext[0].max(ext[1]) / 1024.0);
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
                c(b) - c(a) + 1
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
        let mut b = Buckets { origin: lo, cell, n, cells: vec![Vec::new(); n[0] * n[1]] };
        for (i, (lo, hi)) in boxes.iter().enumerate() {
            ticker.tick(STAGE)?;
            b.insert(i, *lo, *hi);
        }
        Ok(Some(b))
    }

    #[inline]
    pub(crate) fn cell_of(&self, x: f64, k: usize) -> usize {
        let f = ((x - self.origin[k]) / self.cell).floor();
        if f > 0.0 {
            (f as usize).min(self.n[k] - 1)
        } else {
            0
        }
    }

    pub(crate) fn insert(&mut self, i: usize, lo: P3, hi: P3) {
        for cy in self.cell_of(lo[1], 1)..=self.cell_of(hi[1], 1) {
            for cx in self.cell_of(lo[0], 0)..=self.cell_of(hi[0], 0) {
                self.cells[cx + self.n[0] * cy].push(i as u32);
            }
        }
    }

    /// Calls `f` once with every shape whose box meets the x-y box `[qlo, qhi]`; false
    /// (and nothing called) when the query covers more cells than there are shapes.
    #[inline]
    pub(crate) fn query(&self, boxes: &[(P3, P3)], qlo: [f64; 2], qhi: [f64; 2], f: &mut impl FnMut(usize)) -> bool {
        let (x0, x1) = (self.cell_of(qlo[0], 0), self.cell_of(qhi[0], 0));
        let (y0, y1) = (self.cell_of(qlo[1], 1), self.cell_of(qhi[1], 1));
        if (x1 - x0 + 1) * (y1 - y0 + 1) > boxes.len() {
            return false;
        }
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                for &i in &self.cells[cx + self.n[0] * cy] {
                    let (lo, hi) = boxes[i as usize];
                    if lo[0] > qhi[0] || hi[0] < qlo[0] || lo[1] > qhi[1] || hi[1] < qlo[1] {
                        continue;
                    }
                    // Report a shape once: from the cell of the overlap's lower corner.
                    if self.cell_of(lo[0].max(qlo[0]), 0) != cx || self.cell_of(lo[1].max(qlo[1]), 1) != cy {
                        continue;
                    }
                    f(i as usize);
                }
            }
        }
        true
    }
}

/// A spatial index over a list of shapes, owned (no borrow): the same x-y bucket grid of
/// bounding boxes as [`ObstacleSet`] keeps, over every shape of the list (copies too, so
/// the indices are those of the list). Sensing asks it for the shapes near the UAV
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
    buckets: Option<Buckets>,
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
        let buckets = if boxes.len() >= 32 { Buckets::build_until(&boxes, deadline)? } else { None };
        Ok(ShapeIndex { dim, boxes, buckets })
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
        let box_near = |i: usize| {
            let (lo, hi) = self.boxes[i];
            let mut s = 0.0;
            for k in 0..self.dim {
                let e = (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0);
                s += e * e;
            }
            s.sqrt() <= reach
        };
        let mut out = Vec::new();
        if let Some(b) = &self.buckets {
            if reach.is_finite()
                && b.query(&self.boxes, [p[0] - reach, p[1] - reach], [p[0] + reach, p[1] + reach], &mut |i| {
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
