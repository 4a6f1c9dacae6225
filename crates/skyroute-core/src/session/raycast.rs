//! 3D digital differential analyser (Amanatides and Woo, "A fast voxel traversal
//! algorithm for ray tracing", Eurographics 1987): every cell a segment passes, in order,
//! with one comparison and one addition per cell ([`crate::grid_walk`], the one walk).
//!
//! Coordinates are in cell units: the cell `[i, j, k]` is the unit cube with its lowest
//! corner at `(i, j, k)`.
//!
//! ```
//! use skyroute_core::session::raycast::traverse;
//! let mut cells = vec![];
//! traverse([0.5, 0.5, 0.5], [3.5, 1.5, 0.5], |c| { cells.push(c); true });
//! assert_eq!(cells.first(), Some(&[0, 0, 0]));
//! assert_eq!(cells.last(), Some(&[3, 1, 0]));
//! assert_eq!(cells.len(), 5); // four steps in x and one in y
//! ```

use crate::geom::{clip_ray, P3};
use crate::grid_walk::{walk, Ties};
use crate::session::blocks::Cell;

/// Calls `visit` for every cell the segment `a -> b` passes, from `a`'s cell to `b`'s
/// cell inclusive; stops early when `visit` returns `false`. Returns the number of cells
/// visited. At most `|di| + |dj| + |dk| + 1` cells (the segment's cell span), so the
/// loop is bounded by the segment's length.
pub fn traverse(a: P3, b: P3, mut visit: impl FnMut(Cell) -> bool) -> usize {
    let floor = |p: P3| [p[0].floor() as i32, p[1].floor() as i32, p[2].floor() as i32];
    let (c, end) = (floor(a), floor(b));
    let budget = (0..3).map(|k| (end[k] - c[k]).unsigned_abs() as usize).sum::<usize>() + 1;
    // The one grid walk; at an edge or corner the highest tied axis steps first.
    walk(a, b, 1.0, Ties::HighestAxis, budget, |c, _| visit([c[0] as i32, c[1] as i32, c[2] as i32]))
}

/// The part of the segment `a -> b` inside the box `[lo, hi]` (Liang-Barsky clipping), as
/// the parameters `(t0, t1)` with `0 <= t0 <= t1 <= 1`; `None` when it misses the box.
pub fn clip_to_box(a: P3, b: P3, lo: P3, hi: P3) -> Option<(f64, f64)> {
    clip_ray(a, [b[0] - a[0], b[1] - a[1], b[2] - a[2]], lo, hi, 1.0, 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every cell a densely sampled segment passes is visited, in order, and nothing else
    /// (up to cells the segment only grazes at a corner).
    #[test]
    fn traversal_matches_dense_sampling() {
        let mut rng = 12345u64;
        let mut r = || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((rng >> 11) as f64 / (1u64 << 53) as f64) * 20.0 - 10.0
        };
        for _ in 0..200 {
            let a = [r(), r(), r()];
            let b = [r(), r(), r()];
            let mut cells = vec![];
            traverse(a, b, |c| {
                cells.push(c);
                true
            });
            // Consecutive cells are face neighbours.
            for w in cells.windows(2) {
                let d: i32 = (0..3).map(|k| (w[0][k] - w[1][k]).abs()).sum();
                assert_eq!(d, 1, "{a:?} -> {b:?}: {cells:?}");
            }
            assert_eq!(*cells.last().unwrap(), [b[0].floor() as i32, b[1].floor() as i32, b[2].floor() as i32]);
            for s in 0..=2000 {
                let t = s as f64 / 2000.0;
                let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])];
                let c = [p[0].floor() as i32, p[1].floor() as i32, p[2].floor() as i32];
                assert!(cells.contains(&c), "{a:?} -> {b:?} misses {c:?}");
            }
        }
    }

    #[test]
    fn clipping_keeps_the_inside_part() {
        let (t0, t1) = clip_to_box([-5.0, 0.5, 0.5], [5.0, 0.5, 0.5], [0.0; 3], [1.0; 3]).unwrap();
        assert!((t0 - 0.5).abs() < 1e-12 && (t1 - 0.6).abs() < 1e-12);
        assert!(clip_to_box([-5.0, 2.0, 0.5], [5.0, 2.0, 0.5], [0.0; 3], [1.0; 3]).is_none());
    }
}
