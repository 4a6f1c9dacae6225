//! The one walk over the cells of a grid that a segment passes (Amanatides and Woo, "A
//! fast voxel traversal algorithm for ray tracing", Eurographics 1987): every cell, in
//! order, with one comparison and one addition per cell, in 2D and 3D. The sensor's rays
//! ([`crate::sensing`]), the flight session's ray clearing
//! ([`crate::session::raycast`]) and the spatial index of shapes' segment queries (the
//! x-y cells a segment's shadow crosses, [`crate::shape_index`]) are this walk.
//!
//! Coordinates are in cell units: the cell `[i, j, k]` is the unit cube with its lowest
//! corner at `(i, j, k)`. A 2D walk is a 3D walk with no motion along z (an axis the
//! segment does not move along is never stepped).
//!
//! **Edges and corners.** Where the segment leaves its cell through an edge or a corner
//! (two or three axes' boundaries crossed at the same parameter, as computed: a crossing
//! computed at the same `t` on two axes is one point), [`Ties`] says what is visited:
//!
//! - [`Ties::LowestAxis`] / [`Ties::HighestAxis`]: one axis steps at a time, the lowest
//!   (highest) of the tied ones first, so one cell the segment only touches at that edge
//!   is visited before the cell it enters (the classic DDA's tie-breaks);
//! - [`Ties::Supercover`]: every cell the closed segment touches there, i.e. each cell
//!   that steps a non-empty proper subset of the tied axes (fewest axes first, lower
//!   axes first), then the cell it enters. A blocked cell that the segment grazes at an
//!   edge is met, so a ray never slips through the crack between two blocked cells that
//!   share only an edge.
//!
//! Every walk has a budget (`max_cells`): it visits at most that many cells.
//!
//! ```
//! use skyroute_core::grid_walk::{walk, Ties};
//! let mut cells = vec![];
//! walk([0.5, 0.5, 0.5], [3.5, 1.5, 0.5], 1.0, Ties::HighestAxis, 100, |c, _t| {
//!     cells.push(c);
//!     true
//! });
//! assert_eq!(cells.first(), Some(&[0, 0, 0]));
//! assert_eq!(cells.last(), Some(&[3, 1, 0]));
//! assert_eq!(cells.len(), 5); // four steps in x and one in y
//! // Exactly through a corner: the supercover also meets the two cells beside it.
//! let mut cells = vec![];
//! walk([0.5, 0.5, 0.5], [1.5, 1.5, 0.5], 1.0, Ties::Supercover, 100, |c, _| {
//!     cells.push(c);
//!     true
//! });
//! assert_eq!(cells, vec![[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]);
//! ```

use crate::geom::P3;

/// A cell of the walk: integer coordinates in cell units.
pub type Cell = [i64; 3];

/// What a walk visits where the segment passes exactly through an edge or a corner (see
/// the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ties {
    /// One axis at a time, the lowest tied axis first.
    LowestAxis,
    /// One axis at a time, the highest tied axis first.
    HighestAxis,
    /// Every cell the closed segment touches at the edge or corner, then the next cell.
    Supercover,
}

/// Walks the cells of the segment `a -> b` from `a`'s cell, in order, up to the parameter
/// `t_end` (`a + t (b - a)`, `0 <= t <= t_end`; 1: to `b`) and at most `max_cells`
/// cells, calling `visit(cell, t)` with `t` the parameter where the segment enters the
/// cell (0 for the first). Stops after `b`'s cell (when `t_end >= 1`), when `visit`
/// returns `false`, at `t_end`, or at the budget. Returns the number of cells visited.
///
/// The next boundary of each axis is the running sum `t_next += t_delta`, as in the
/// original algorithm (so a grid-aligned segment's crossings tie exactly where its
/// geometry does: `(c + 1 - a) / d` with the same operands on two axes).
pub fn walk(a: P3, b: P3, t_end: f64, ties: Ties, max_cells: usize, mut visit: impl FnMut(Cell, f64) -> bool) -> usize {
    let mut c: Cell = [a[0].floor() as i64, a[1].floor() as i64, a[2].floor() as i64];
    let end: Cell = [b[0].floor() as i64, b[1].floor() as i64, b[2].floor() as i64];
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let mut step = [0i64; 3];
    let mut t_next = [f64::INFINITY; 3];
    let mut t_delta = [f64::INFINITY; 3];
    for k in 0..3 {
        if d[k] > 0.0 {
            step[k] = 1;
            t_delta[k] = 1.0 / d[k];
            t_next[k] = (c[k] as f64 + 1.0 - a[k]) / d[k];
        } else if d[k] < 0.0 {
            step[k] = -1;
            t_delta[k] = -1.0 / d[k];
            t_next[k] = (c[k] as f64 - a[k]) / d[k];
        }
    }
    let mut n = 0usize;
    if max_cells == 0 {
        return 0;
    }
    n += 1;
    if !visit(c, 0.0) {
        return n;
    }
    loop {
        if (t_end >= 1.0 && c == end) || n >= max_cells {
            return n;
        }
        let t = t_next[0].min(t_next[1]).min(t_next[2]);
        if t.is_nan() || t > t_end {
            // Past the end (or no motion at all).
            return n;
        }
        let tied: [bool; 3] = std::array::from_fn(|k| t_next[k] == t);
        let count = tied.iter().filter(|&&x| x).count();
        match ties {
            Ties::Supercover if count > 1 => {
                // The cells that step a proper non-empty subset of the tied axes: with two
                // tied axes the two single steps; with three, the three single steps and
                // the three pairs.
                let axes: Vec<usize> = (0..3).filter(|&k| tied[k]).collect();
                let mut subsets: Vec<u8> = (1u8..(1 << axes.len()) - 1).collect();
                subsets.sort_by_key(|s| (s.count_ones(), *s));
                for s in subsets {
                    let mut side = c;
                    for (j, &k) in axes.iter().enumerate() {
                        if s & (1 << j) != 0 {
                            side[k] += step[k];
                        }
                    }
                    n += 1;
                    if !visit(side, t) || n >= max_cells {
                        return n;
                    }
                }
                for &k in &axes {
                    c[k] += step[k];
                    t_next[k] += t_delta[k];
                }
            }
            _ => {
                let k = match ties {
                    Ties::HighestAxis => (0..3).rev().find(|&k| tied[k]).unwrap_or(0),
                    _ => (0..3).find(|&k| tied[k]).unwrap_or(0),
                };
                c[k] += step[k];
                t_next[k] += t_delta[k];
            }
        }
        n += 1;
        if !visit(c, t) {
            return n;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded generator of uniform numbers in `[lo, hi)`.
    fn rng(seed: u64) -> impl FnMut(f64, f64) -> f64 {
        let mut s = seed;
        move |lo, hi| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            lo + ((s >> 11) as f64 / (1u64 << 53) as f64) * (hi - lo)
        }
    }

    fn cells(a: P3, b: P3, ties: Ties) -> Vec<Cell> {
        let mut v = vec![];
        walk(a, b, 1.0, ties, 10_000, |c, _| {
            v.push(c);
            true
        });
        v
    }

    /// The cells whose closed box meets the closed segment `a -> b`, by brute force:
    /// Liang-Barsky clipping against each cell of the segment's box grown by one.
    fn touched(a: P3, b: P3) -> Vec<Cell> {
        let lo: Cell = std::array::from_fn(|k| a[k].min(b[k]).floor() as i64 - 1);
        let hi: Cell = std::array::from_fn(|k| a[k].max(b[k]).floor() as i64 + 1);
        let mut out = vec![];
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    let c = [x, y, z];
                    let (mut t0, mut t1) = (0.0f64, 1.0f64);
                    for k in 0..3 {
                        let d = b[k] - a[k];
                        let (l, h) = (c[k] as f64, c[k] as f64 + 1.0);
                        if d == 0.0 {
                            if a[k] < l || a[k] > h {
                                t0 = 2.0;
                            }
                            continue;
                        }
                        let (mut u, mut v) = ((l - a[k]) / d, (h - a[k]) / d);
                        if u > v {
                            std::mem::swap(&mut u, &mut v);
                        }
                        t0 = t0.max(u);
                        t1 = t1.min(v);
                    }
                    if t0 <= t1 {
                        out.push(c);
                    }
                }
            }
        }
        out
    }

    /// Random segments: consecutive cells are face neighbours (one tie rule) or within the
    /// tied corner's cube (supercover), the walk ends in `b`'s cell, and every cell a dense
    /// sampling finds in a cell's interior is visited, in order of first contact.
    #[test]
    fn walk_matches_dense_sampling() {
        let mut r = rng(12345);
        for case in 0..600 {
            let dim = if case % 3 == 0 { 2 } else { 3 };
            let mut a = [r(-10.0, 10.0), r(-10.0, 10.0), 0.25];
            let mut b = [r(-10.0, 10.0), r(-10.0, 10.0), 0.25];
            if dim == 3 {
                a[2] = r(-10.0, 10.0);
                b[2] = r(-10.0, 10.0);
            }
            let floor = |p: P3| -> Cell { std::array::from_fn(|k| p[k].floor() as i64) };
            for ties in [Ties::LowestAxis, Ties::HighestAxis, Ties::Supercover] {
                let v = cells(a, b, ties);
                assert_eq!(v[0], floor(a));
                assert_eq!(*v.last().unwrap(), floor(b), "{a:?} -> {b:?} {ties:?}");
                for w in v.windows(2) {
                    let l1: i64 = (0..3).map(|k| (w[0][k] - w[1][k]).abs()).sum();
                    assert_eq!(l1, 1, "{a:?} -> {b:?} {ties:?}: {v:?}");
                }
                // Generic segments touch no edge: every sampled interior point's cell is
                // visited, and the visit order is the order along the segment.
                let mut last = 0;
                for s in 0..=4000 {
                    let t = s as f64 / 4000.0;
                    let p: P3 = std::array::from_fn(|k| a[k] + t * (b[k] - a[k]));
                    let c = floor(p);
                    let i = v.iter().position(|&x| x == c).unwrap_or_else(|| panic!("{a:?} -> {b:?} misses {c:?}"));
                    assert!(i >= last, "{a:?} -> {b:?}: {c:?} out of order");
                    last = i;
                }
            }
        }
    }

    /// Segments from a cell centre along a lattice direction (components in
    /// `{-m, 0, m}`), which pass exactly through edges and corners: the supercover visits
    /// exactly the cells the closed segment touches (brute force), each once; each tie rule
    /// visits a face-connected chain of them holding every cell whose interior the segment
    /// enters.
    #[test]
    fn corners_are_exact() {
        let mut r = rng(99);
        for _ in 0..500 {
            let a: P3 = std::array::from_fn(|_| r(-6.0, 6.0).round() + 0.5);
            let m = r(1.0, 7.0).floor();
            let s: P3 = std::array::from_fn(|_| r(-1.5, 1.5).round());
            if s == [0.0; 3] {
                continue;
            }
            let b: P3 = std::array::from_fn(|k| a[k] + m * s[k]);
            let sup = cells(a, b, Ties::Supercover);
            let mut want = touched(a, b);
            let mut got = sup.clone();
            want.sort_unstable();
            got.sort_unstable();
            assert_eq!(got, want, "{a:?} -> {b:?}: supercover {sup:?}");
            for ties in [Ties::LowestAxis, Ties::HighestAxis] {
                let one = cells(a, b, ties);
                for w in one.windows(2) {
                    let l1: i64 = (0..3).map(|k| (w[0][k] - w[1][k]).abs()).sum();
                    assert_eq!(l1, 1, "{a:?} -> {b:?} {ties:?}: {one:?}");
                }
                for c in &one {
                    assert!(sup.contains(c), "{a:?} -> {b:?} {ties:?} visits {c:?} outside the supercover");
                }
                for k in 0..=1000 {
                    let t = (k as f64 + 0.5) / 1001.0;
                    let p: P3 = std::array::from_fn(|j| a[j] + t * (b[j] - a[j]));
                    if p.iter().all(|x| x.fract() != 0.0) {
                        let c: Cell = std::array::from_fn(|j| p[j].floor() as i64);
                        assert!(one.contains(&c), "{a:?} -> {b:?} {ties:?} misses {c:?}");
                    }
                }
            }
        }
    }

    /// The DDA the session's ray clearing and the sensor used before this module (each
    /// its own copy, with its tie-break), kept here as the reference the walk must equal
    /// cell for cell.
    fn classic(a: P3, b: P3, lowest: bool) -> Vec<Cell> {
        let mut c: Cell = std::array::from_fn(|k| a[k].floor() as i64);
        let end: Cell = std::array::from_fn(|k| b[k].floor() as i64);
        let d: P3 = std::array::from_fn(|k| b[k] - a[k]);
        let (mut step, mut t_max, mut t_delta) = ([0i64; 3], [f64::INFINITY; 3], [f64::INFINITY; 3]);
        for k in 0..3 {
            if d[k] > 0.0 {
                step[k] = 1;
                t_delta[k] = 1.0 / d[k];
                t_max[k] = (c[k] as f64 + 1.0 - a[k]) / d[k];
            } else if d[k] < 0.0 {
                step[k] = -1;
                t_delta[k] = -1.0 / d[k];
                t_max[k] = (c[k] as f64 - a[k]) / d[k];
            }
        }
        let budget = (0..3).map(|k| (end[k] - c[k]).unsigned_abs() as usize).sum::<usize>() + 1;
        let mut out = vec![];
        loop {
            out.push(c);
            if c == end || out.len() >= budget {
                return out;
            }
            let k = if lowest {
                if t_max[0] <= t_max[1] {
                    if t_max[0] <= t_max[2] {
                        0
                    } else {
                        2
                    }
                } else if t_max[1] <= t_max[2] {
                    1
                } else {
                    2
                }
            } else if t_max[0] < t_max[1] {
                if t_max[0] < t_max[2] {
                    0
                } else {
                    2
                }
            } else if t_max[1] < t_max[2] {
                1
            } else {
                2
            };
            if t_max[k] > 1.0 {
                return out;
            }
            c[k] += step[k];
            t_max[k] += t_delta[k];
        }
    }

    /// The two tie rules are the two classic DDAs, cell for cell, on random and on
    /// lattice segments (which tie at every edge).
    #[test]
    fn tie_rules_are_the_classic_walks() {
        let mut r = rng(7);
        for case in 0..2000 {
            let (a, b): (P3, P3) = if case % 2 == 0 {
                (std::array::from_fn(|_| r(-8.0, 8.0)), std::array::from_fn(|_| r(-8.0, 8.0)))
            } else {
                let a: P3 = std::array::from_fn(|_| r(-6.0, 6.0).round() + 0.5);
                let m = r(1.0, 7.0).floor();
                (a, std::array::from_fn(|k| a[k] + m * r(-1.5, 1.5).round()))
            };
            let budget = (0..3).map(|k| (b[k].floor() - a[k].floor()).abs() as usize).sum::<usize>() + 1;
            for (ties, lowest) in [(Ties::LowestAxis, true), (Ties::HighestAxis, false)] {
                let mut v = vec![];
                walk(a, b, 1.0, ties, budget, |c, _| {
                    v.push(c);
                    true
                });
                assert_eq!(v, classic(a, b, lowest), "{a:?} -> {b:?} {ties:?}");
            }
        }
    }

    #[test]
    fn budget_and_end_parameter_bound_the_walk() {
        assert_eq!(walk([0.5; 3], [50.5, 0.5, 0.5], 1.0, Ties::LowestAxis, 7, |_, _| true), 7);
        let mut v = vec![];
        walk([0.5; 3], [10.5, 0.5, 0.5], 0.24, Ties::LowestAxis, 100, |c, t| {
            v.push((c, t));
            true
        });
        // 2.4 cells of 10: cells 0, 1, 2 (entered at t = 0.05 and 0.15).
        assert_eq!(v.iter().map(|x| x.0[0]).collect::<Vec<_>>(), vec![0, 1, 2]);
        assert!((v[1].1 - 0.05).abs() < 1e-12);
        // A stop from the visitor.
        assert_eq!(walk([0.5; 3], [10.5, 0.5, 0.5], 1.0, Ties::LowestAxis, 100, |c, _| c[0] < 3), 4);
        // No motion: the one cell.
        assert_eq!(walk([0.5; 3], [0.5; 3], 1.0, Ties::Supercover, 100, |_, _| true), 1);
    }
}
