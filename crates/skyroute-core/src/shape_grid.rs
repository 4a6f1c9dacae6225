//! A spatial index of inflated shapes for long segments: a uniform x-y grid of cells, each
//! listing the shapes whose bounding box, grown by the inflation, meets it (compressed
//! rows, built once). A point query visits the cells around the point; a segment query
//! walks only the cells the segment's x-y shadow crosses (Amanatides-Woo), so testing a
//! 28 km link over a city of 20,000 buildings costs a few hundred cells, not a scan of
//! every shape (the square query of [`crate::validity::ObstacleSet`] around a segment's
//! midpoint covers the whole world for a link that long). The tests themselves are the
//! exact ones of [`Shape::segment_clear`] and [`Shape::signed_distance`]; the grid only
//! prunes, by boxes that provably contain every point closer than the inflation.
//!
//! ```
//! use skyroute_core::shape_grid::ShapeGrid;
//! use skyroute_core::shapes::Shape;
//! let shapes: Vec<Shape> = (0..200)
//!     .map(|i| Shape::Box { min: [i as f64 * 50.0, 0.0, 0.0], max: [i as f64 * 50.0 + 10.0, 10.0, 30.0] })
//!     .collect();
//! let refs: Vec<&Shape> = shapes.iter().collect();
//! let g = ShapeGrid::new(&refs, 3, 1.0);
//! assert!(!g.segment_clear([-5.0, 5.0, 5.0], [10_000.0, 5.0, 5.0])); // through the row
//! assert!(g.segment_clear([-5.0, 5.0, 31.5], [10_000.0, 5.0, 31.5])); // over it
//! assert!((g.clearance([25.0, 5.0, 5.0], 100.0) - 14.0).abs() < 1e-12);
//! ```

use crate::geom::P3;
use crate::shapes::Shape;
use std::cell::Cell;

/// The shapes of a world inflated by `inflation`, indexed by a uniform x-y grid.
#[derive(Debug)]
pub struct ShapeGrid<'a> {
    dim: usize,
    inflation: f64,
    shapes: Vec<&'a Shape>,
    /// Per shape: its bounding box grown by the inflation (every point whose clearance
    /// is below 0 lies inside it).
    boxes: Vec<(P3, P3)>,
    origin: [f64; 2],
    cell: f64,
    n: [usize; 2],
    /// Compressed rows: the shapes of cell `c` are `items[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
    /// Per shape, the last query that tested it (a shape spans several cells).
    seen: Vec<Cell<u32>>,
    query: Cell<u32>,
}

/// Cells are padded by this fraction of a cell when a box is inserted, so a box that only
/// touches a cell border (or the corner a segment passes through) is in the cells on
/// both sides.
const PAD: f64 = 1e-6;

impl<'a> ShapeGrid<'a> {
    /// The index of `shapes` in a `dim`-dimensional world, inflated by `inflation`. About
    /// one shape per cell, at most 4 cells per shape and 2048 a side.
    pub fn new(shapes: &[&'a Shape], dim: usize, inflation: f64) -> Self {
        let boxes: Vec<(P3, P3)> = shapes
            .iter()
            .map(|s| {
                let (mut lo, mut hi) = s.aabb();
                for k in 0..3 {
                    lo[k] -= inflation;
                    hi[k] += inflation;
                }
                (lo, hi)
            })
            .collect();
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for (a, b) in &boxes {
            for k in 0..2 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        if boxes.is_empty() || !(lo.iter().chain(&hi).all(|v| v.is_finite())) {
            lo = [0.0; 2];
            hi = [1.0; 2];
        }
        let ext = [(hi[0] - lo[0]).max(1e-6), (hi[1] - lo[1]).max(1e-6)];
        let count = boxes.len().max(1) as f64;
        let cell = (ext[0] * ext[1] / count).sqrt().max(ext[0].max(ext[1]) / 2048.0).max(1e-6);
        let n = [((ext[0] / cell).ceil() as usize).clamp(1, 2048), ((ext[1] / cell).ceil() as usize).clamp(1, 2048)];
        let mut g = ShapeGrid {
            dim,
            inflation,
            shapes: shapes.to_vec(),
            seen: (0..boxes.len()).map(|_| Cell::new(0)).collect(),
            boxes,
            origin: lo,
            cell,
            n,
            start: Vec::new(),
            items: Vec::new(),
            query: Cell::new(0),
        };
        // Two passes: count per cell, then fill.
        let mut count = vec![0u32; n[0] * n[1] + 1];
        for i in 0..g.boxes.len() {
            g.for_cells_of(i, |c| count[c + 1] += 1);
        }
        for c in 1..count.len() {
            count[c] += count[c - 1];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; count[n[0] * n[1]] as usize];
        for i in 0..g.boxes.len() {
            g.for_cells_of(i, |c| {
                items[fill[c] as usize] = i as u32;
                fill[c] += 1;
            });
        }
        g.start = count;
        g.items = items;
        g
    }

    fn for_cells_of(&self, i: usize, mut f: impl FnMut(usize)) {
        let (lo, hi) = self.boxes[i];
        let pad = PAD * self.cell;
        let (x0, x1) = (self.cell_of(lo[0] - pad, 0), self.cell_of(hi[0] + pad, 0));
        let (y0, y1) = (self.cell_of(lo[1] - pad, 1), self.cell_of(hi[1] + pad, 1));
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                f(cx + self.n[0] * cy);
            }
        }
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

    /// How many shapes it holds.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// True when it holds no shape.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The inflation the shapes are grown by.
    pub fn inflation(&self) -> f64 {
        self.inflation
    }

    /// The shapes of cell `(cx, cy)`.
    #[inline]
    fn cell_items(&self, cx: usize, cy: usize) -> &[u32] {
        let c = cx + self.n[0] * cy;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// A fresh query stamp (every shape counts as untested).
    fn next_query(&self) -> u32 {
        let q = self.query.get().wrapping_add(1);
        if q == 0 {
            self.seen.iter().for_each(|s| s.set(0));
            self.query.set(1);
            return 1;
        }
        self.query.set(q);
        q
    }

    /// Distance from `p` to the grown box of shape `i` over the world's axes: a lower
    /// bound of the clearance (signed distance minus inflation) there.
    #[inline]
    fn box_distance(&self, i: usize, p: P3) -> f64 {
        let (lo, hi) = self.boxes[i];
        let mut s = 0.0;
        for k in 0..self.dim {
            let e = (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0);
            s += e * e;
        }
        s.sqrt()
    }

    /// `min(cap, min_i d_i(p) - inflation)`: the clearance at `p`, exact up to `cap`
    /// (every shape whose grown box holds `p` is evaluated, so a negative clearance is
    /// exact too).
    pub fn clearance(&self, p: P3, cap: f64) -> f64 {
        let mut best = cap;
        if self.shapes.is_empty() {
            return best;
        }
        let (x0, x1) = (self.cell_of(p[0] - cap, 0), self.cell_of(p[0] + cap, 0));
        let (y0, y1) = (self.cell_of(p[1] - cap, 1), self.cell_of(p[1] + cap, 1));
        let q = self.next_query();
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                for &i in self.cell_items(cx, cy) {
                    let i = i as usize;
                    // Outside the grown box the clearance is at least the distance to it;
                    // inside, it may be anything below the inflation: evaluated.
                    let d = self.box_distance(i, p);
                    if self.seen[i].replace(q) == q || (d > 0.0 && d >= best) {
                        continue;
                    }
                    best = best.min(self.shapes[i].signed_distance(p, self.dim).0 - self.inflation);
                }
            }
        }
        best
    }

    /// True when the whole segment `a`-`b` keeps clearance `>= 0` from every shape: the
    /// exact test of [`Shape::segment_clear`] on each shape whose grown box the segment
    /// meets, found by walking the cells its x-y shadow crosses.
    pub fn segment_clear(&self, a: P3, b: P3) -> bool {
        if self.shapes.is_empty() {
            return true;
        }
        let q = self.next_query();
        let mut clear = true;
        self.walk(a, b, |items| {
            for &i in items {
                let i = i as usize;
                if self.seen[i].replace(q) == q || !self.box_meets_segment(i, a, b) {
                    continue;
                }
                if !self.shapes[i].segment_clear(a, b, self.inflation, self.dim) {
                    clear = false;
                    return false;
                }
            }
            true
        });
        clear
    }

    /// True when the segment meets shape `i`'s grown box (slab test over the world's axes).
    #[inline]
    fn box_meets_segment(&self, i: usize, a: P3, b: P3) -> bool {
        let (lo, hi) = self.boxes[i];
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for k in 0..self.dim {
            let d = b[k] - a[k];
            if d == 0.0 {
                if a[k] < lo[k] || a[k] > hi[k] {
                    return false;
                }
                continue;
            }
            let (mut u, mut v) = ((lo[k] - a[k]) / d, (hi[k] - a[k]) / d);
            if u > v {
                std::mem::swap(&mut u, &mut v);
            }
            t0 = t0.max(u);
            t1 = t1.min(v);
            if t0 > t1 {
                return false;
            }
        }
        true
    }

    /// Calls `f` with the shapes of every cell the x-y shadow of `a`-`b` crosses, in
    /// order from `a`, until `f` returns false. Cells are visited with a margin: a
    /// segment crossing near a cell corner also visits the cells on both sides.
    fn walk(&self, a: P3, b: P3, mut f: impl FnMut(&[u32]) -> bool) {
        let fa = [(a[0] - self.origin[0]) / self.cell, (a[1] - self.origin[1]) / self.cell];
        let fb = [(b[0] - self.origin[0]) / self.cell, (b[1] - self.origin[1]) / self.cell];
        let clampc = |v: f64, k: usize| -> i64 { (v.floor() as i64).clamp(0, self.n[k] as i64 - 1) };
        let (mut cx, mut cy) = (clampc(fa[0], 0), clampc(fa[1], 1));
        let (ex, ey) = (clampc(fb[0], 0), clampc(fb[1], 1));
        let d = [fb[0] - fa[0], fb[1] - fa[1]];
        let step = [if d[0] > 0.0 { 1i64 } else { -1 }, if d[1] > 0.0 { 1i64 } else { -1 }];
        let next_t = |c: i64, k: usize| -> f64 {
            if d[k] == 0.0 {
                return f64::INFINITY;
            }
            let edge = if d[k] > 0.0 { (c + 1) as f64 } else { c as f64 };
            ((edge - fa[k]) / d[k]).max(0.0)
        };
        let delta = [
            if d[0] != 0.0 { 1.0 / d[0].abs() } else { f64::INFINITY },
            if d[1] != 0.0 { 1.0 / d[1].abs() } else { f64::INFINITY },
        ];
        let mut t = [next_t(cx, 0), next_t(cy, 1)];
        let limit = (ex - cx).unsigned_abs() + (ey - cy).unsigned_abs() + 2;
        let visit = |x: i64, y: i64, f: &mut dyn FnMut(&[u32]) -> bool| -> bool {
            if x < 0 || y < 0 || x >= self.n[0] as i64 || y >= self.n[1] as i64 {
                return true;
            }
            f(self.cell_items(x as usize, y as usize))
        };
        if !visit(cx, cy, &mut f) {
            return;
        }
        for _ in 0..limit {
            if cx == ex && cy == ey {
                return;
            }
            let tol = 1e-9;
            if (t[0] - t[1]).abs() <= tol {
                // Through a corner: the two side cells too.
                if !visit(cx + step[0], cy, &mut f) || !visit(cx, cy + step[1], &mut f) {
                    return;
                }
                cx += step[0];
                cy += step[1];
                t[0] += delta[0];
                t[1] += delta[1];
            } else if t[0] < t[1] {
                cx += step[0];
                t[0] += delta[0];
            } else {
                cy += step[1];
                t[1] += delta[1];
            }
            if cx < 0 || cy < 0 || cx >= self.n[0] as i64 || cy >= self.n[1] as i64 {
                // Left the grid (the segment's end is clamped into it): nothing beyond.
                return;
            }
            if !visit(cx, cy, &mut f) {
                return;
            }
        }
        // Never reached for a finite segment; if rounding ever made the walk miss its
        // end, every cell of the shadow's bounding rectangle is visited (a superset).
        let (x0, x1) = (clampc(fa[0].min(fb[0]), 0), clampc(fa[0].max(fb[0]), 0));
        let (y0, y1) = (clampc(fa[1].min(fb[1]), 1), clampc(fa[1].max(fb[1]), 1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                if !visit(x, y, &mut f) {
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validity::ObstacleSet;
    use crate::world::World;
    use rand::{Rng, SeedableRng};

    /// The grid decides every segment and clearance as the obstacle set does.
    #[test]
    fn agrees_with_the_obstacle_set() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut w = World::empty(3, [[0.0, 500.0], [0.0, 500.0], [0.0, 100.0]], 5.0);
        for _ in 0..300 {
            let (x, y) = (rng.random_range(0.0..480.0), rng.random_range(0.0..480.0));
            let (sx, sy, h) = (rng.random_range(3.0..20.0), rng.random_range(3.0..20.0), rng.random_range(5.0..80.0));
            w.obstacles.push(Shape::Box { min: [x, y, 0.0], max: [x + sx, y + sy, h] });
        }
        for _ in 0..30 {
            let c = [rng.random_range(0.0..500.0), rng.random_range(0.0..500.0), 0.0];
            w.obstacles.push(Shape::Cylinder { center: c, radius: rng.random_range(2.0..10.0), height: 50.0 });
        }
        let obs = ObstacleSet::from_world(&w, 1.5).unwrap();
        let refs: Vec<&Shape> = w.obstacles.iter().collect();
        let g = ShapeGrid::new(&refs, 3, 1.5);
        let (mut clear, mut blocked) = (0, 0);
        for _ in 0..5000 {
            let p = |rng: &mut rand_pcg::Pcg64| {
                [rng.random_range(-20.0..520.0), rng.random_range(-20.0..520.0), rng.random_range(0.0..100.0)]
            };
            let (a, b) = (p(&mut rng), p(&mut rng));
            let want = obs.segment_clear(a, b);
            assert_eq!(g.segment_clear(a, b), want, "{a:?} -> {b:?}");
            if want {
                clear += 1;
            } else {
                blocked += 1;
            }
            // The same clearance wherever it is above minus the inflation (deeper inside,
            // the obstacle set prunes by the boxes and may report less depth: never more).
            let (c, gc) = (obs.clearance(a, 30.0), g.clearance(a, 30.0));
            if c >= -1.5 {
                assert!((gc - c).abs() < 1e-12, "{a:?}: {gc} vs {c}");
            } else {
                assert!(gc <= c + 1e-12, "{a:?}: {gc} vs {c}");
            }
        }
        assert!(clear > 200 && blocked > 200, "{clear} clear, {blocked} blocked");
        // Axis-parallel segments along cell borders and through corners.
        let cell = g.cell;
        for k in 0..200 {
            let v = g.origin[0] + (k % 20) as f64 * cell;
            let (a, b) = ([v, -10.0, 20.0], [v, 510.0, 20.0]);
            assert_eq!(g.segment_clear(a, b), obs.segment_clear(a, b));
            let (a, b) = (
                [g.origin[0], g.origin[1], 20.0],
                [g.origin[0] + k as f64 * cell, g.origin[1] + k as f64 * cell, 20.0],
            );
            assert_eq!(g.segment_clear(a, b), obs.segment_clear(a, b));
        }
    }
}
