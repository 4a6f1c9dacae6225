//! The geometry of a polygon slab (an airspace volume): a polygon with holes, concave or
//! not, extruded between a floor and a ceiling. [`crate::shapes::Shape::Slab`] uses it.
//!
//! - [`rings_distance`]: the exact signed distance of the footprint (a polygon with
//!   holes) in the x-y plane, with its gradient: the distance to the nearest edge of any
//!   ring, negative inside by the even-odd rule over all rings.
//! - [`slab_distance`]: the footprint and the z interval `[floor, ceiling]` combined
//!   exactly (they are orthogonal: the solid is their Cartesian product).
//! - [`trapezoids`]: the footprint cut into convex pieces by vertical lines through every
//!   vertex, so that the exact convex segment tests decide a concave slab too (the
//!   smallest distance to a union of closed convex pieces, where positive, is the
//!   smallest over the pieces).
//! - [`rings_problem`]: why rings are not a valid polygon with holes.
//!
//! ```
//! use skyroute_core::slab::slab_distance;
//! // A 10 x 10 square with a 2 x 2 hole, between z = 100 and z = 300.
//! let outline = vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
//! let holes = vec![vec![[4.0, 4.0], [6.0, 4.0], [6.0, 6.0], [4.0, 6.0]]];
//! let (d, _) = slab_distance([5.0, 5.0, 200.0], &outline, &holes, 100.0, 300.0, 3);
//! assert!((d - 1.0).abs() < 1e-12); // in the hole: 1 m from its edges
//! let (d, n) = slab_distance([2.0, 2.0, 50.0], &outline, &holes, 100.0, 300.0, 3);
//! assert!((d - 50.0).abs() < 1e-12 && n[2] == -1.0); // under the floor
//! ```

use crate::geom::P3;

/// Every edge `(a, b)` of the outline and the holes.
fn edges<'r>(outline: &'r [[f64; 2]], holes: &'r [Vec<[f64; 2]>]) -> impl Iterator<Item = ([f64; 2], [f64; 2])> + 'r {
    std::iter::once(outline)
        .chain(holes.iter().map(Vec::as_slice))
        .flat_map(|r| (0..r.len()).map(move |i| (r[i], r[(i + 1) % r.len()])))
}

/// Signed distance and outward normal (in the x-y plane) of the polygon with holes:
/// the distance to the nearest edge of any ring, negative inside (even-odd over all
/// rings, so a point in a hole is outside).
pub fn rings_distance(p: P3, outline: &[[f64; 2]], holes: &[Vec<[f64; 2]>]) -> (f64, P3) {
    let (x, y) = (p[0], p[1]);
    let mut best = f64::INFINITY;
    let mut nearest = [x, y];
    let mut inside = false;
    for (a, b) in edges(outline, holes) {
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let len2 = ex * ex + ey * ey;
        let t = if len2 > 0.0 { (((x - a[0]) * ex + (y - a[1]) * ey) / len2).clamp(0.0, 1.0) } else { 0.0 };
        let q = [a[0] + t * ex, a[1] + t * ey];
        let d2 = (x - q[0]).powi(2) + (y - q[1]).powi(2);
        if d2 < best {
            best = d2;
            nearest = q;
        }
        if (a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) / (b[1] - a[1]) * ex {
            inside = !inside;
        }
    }
    let d = best.sqrt();
    let n = if d > 1e-12 { [(x - nearest[0]) / d, (y - nearest[1]) / d, 0.0] } else { [1.0, 0.0, 0.0] };
    if inside {
        (-d, [-n[0], -n[1], 0.0])
    } else {
        (d, n)
    }
}

/// Signed distance and outward normal of the slab: the footprint between `floor` and
/// `ceiling` (3D), or the footprint alone (`dim == 2`). Exact: outside both the prism and
/// the z interval the distance is `hypot` of the two; elsewhere the larger of the two.
pub fn slab_distance(
    p: P3,
    outline: &[[f64; 2]],
    holes: &[Vec<[f64; 2]>],
    floor: f64,
    ceiling: f64,
    dim: usize,
) -> (f64, P3) {
    let (da, na) = rings_distance(p, outline, holes);
    if dim != 3 {
        return (da, na);
    }
    let (db, nb) = if p[2] - ceiling >= floor - p[2] {
        (p[2] - ceiling, [0.0, 0.0, 1.0])
    } else {
        (floor - p[2], [0.0, 0.0, -1.0])
    };
    if da > 0.0 && db > 0.0 {
        let d = (da * da + db * db).sqrt();
        (d, [da * na[0] / d, da * na[1] / d, db * nb[2] / d])
    } else if da >= db {
        (da, na)
    } else {
        (db, nb)
    }
}

/// The footprint cut into convex pieces (trapezoids, some degenerate to triangles) by
/// vertical lines through every vertex: between two consecutive vertex abscissae the
/// edges that span the strip are ordered by height and paired inside/outside (even-odd),
/// each pair bounding one trapezoid. The pieces are closed, meet only along their
/// boundaries and cover exactly the footprint. Each is returned as its vertex ring
/// (counter-clockwise, repeated corners dropped).
///
/// ```
/// use skyroute_core::slab::trapezoids;
/// // An L: two strips, one trapezoid each (their areas sum to the L's, 3).
/// let l = vec![[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]];
/// let pieces = trapezoids(&l, &[]);
/// assert_eq!(pieces.len(), 2);
/// ```
pub fn trapezoids(outline: &[[f64; 2]], holes: &[Vec<[f64; 2]>]) -> Vec<Vec<[f64; 2]>> {
    let mut xs: Vec<f64> = edges(outline, holes).map(|(a, _)| a[0]).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let mut out = Vec::new();
    let mut spans: Vec<(f64, f64, f64)> = Vec::new();
    for w in xs.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        if x1 <= x0 {
            continue;
        }
        let xm = 0.5 * (x0 + x1);
        spans.clear();
        for (a, b) in edges(outline, holes) {
            let (l, r) = if a[0] <= b[0] { (a, b) } else { (b, a) };
            if l[0] <= x0 && r[0] >= x1 && r[0] > l[0] {
                let y = |x: f64| l[1] + (r[1] - l[1]) * ((x - l[0]) / (r[0] - l[0]));
                spans.push((y(xm), y(x0), y(x1)));
            }
        }
        spans.sort_by(|p, q| p.0.total_cmp(&q.0));
        for pair in spans.chunks_exact(2) {
            let (lo, hi) = (pair[0], pair[1]);
            let mut ring: Vec<[f64; 2]> = Vec::with_capacity(4);
            for v in [[x0, lo.1], [x1, lo.2], [x1, hi.2], [x0, hi.1]] {
                if ring.last() != Some(&v) && ring.first() != Some(&v) {
                    ring.push(v);
                }
            }
            if ring.len() >= 3 {
                out.push(ring);
            }
        }
    }
    out
}

/// True when the segments `a`-`b` and `c`-`d` meet (cross or touch), within `eps`.
fn segments_meet(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2], eps: f64) -> bool {
    let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| -> f64 {
        let o = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
        if o.abs() <= eps {
            0.0
        } else {
            o.signum()
        }
    };
    let on = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        r[0] >= p[0].min(q[0]) - eps
            && r[0] <= p[0].max(q[0]) + eps
            && r[1] >= p[1].min(q[1]) - eps
            && r[1] <= p[1].max(q[1]) + eps
    };
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    (o1 * o2 < 0.0 && o3 * o4 < 0.0)
        || (o1 == 0.0 && on(a, b, c))
        || (o2 == 0.0 && on(a, b, d))
        || (o3 == 0.0 && on(c, d, a))
        || (o4 == 0.0 && on(c, d, b))
}

/// True when `p` is strictly inside the simple ring `r` (even-odd).
pub fn inside_ring(p: [f64; 2], r: &[[f64; 2]]) -> bool {
    let mut inside = false;
    for i in 0..r.len() {
        let (a, b) = (r[i], r[(i + 1) % r.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) {
            inside = !inside;
        }
    }
    inside
}

/// Why `holes` are not valid holes of the simple polygon `outline`, or `None`: each hole
/// (itself simple, checked by the caller) lies inside the outline, outside every other
/// hole, and no edge of a ring meets an edge of another ring (tolerance 1e-12 of the
/// outline's extent). The message names the hole by its index.
pub fn rings_problem(outline: &[[f64; 2]], holes: &[Vec<[f64; 2]>]) -> Option<String> {
    let mut ext = 0.0f64;
    for k in 0..2 {
        let lo = outline.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min);
        let hi = outline.iter().map(|v| v[k]).fold(f64::NEG_INFINITY, f64::max);
        ext = ext.max(hi - lo);
    }
    let eps = 1e-12 * ext * ext.max(1.0);
    let ring_edges =
        |r: &[[f64; 2]]| -> Vec<([f64; 2], [f64; 2])> { (0..r.len()).map(|i| (r[i], r[(i + 1) % r.len()])).collect() };
    let rings: Vec<&[[f64; 2]]> = std::iter::once(outline).chain(holes.iter().map(Vec::as_slice)).collect();
    for (h, hole) in holes.iter().enumerate() {
        if !inside_ring(hole[0], outline) {
            return Some(format!("hole {h} is not inside the outline (its vertex 0 {:?} is outside)", hole[0]));
        }
        for (g, other) in holes.iter().enumerate() {
            if g != h && inside_ring(hole[0], other) {
                return Some(format!("hole {h} lies inside hole {g} (holes must be disjoint)"));
            }
        }
    }
    for i in 0..rings.len() {
        for j in i + 1..rings.len() {
            for (a, b) in ring_edges(rings[i]) {
                for (c, d) in ring_edges(rings[j]) {
                    if segments_meet(a, b, c, d, eps) {
                        let name =
                            |k: usize| if k == 0 { "the outline".to_string() } else { format!("hole {}", k - 1) };
                        return Some(format!(
                            "{} meets {} (edge {a:?}-{b:?} and edge {c:?}-{d:?}); rings must not touch",
                            name(i),
                            name(j)
                        ));
                    }
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(r: &[[f64; 2]]) -> f64 {
        0.5 * (0..r.len())
            .map(|i| {
                let (a, b) = (r[i], r[(i + 1) % r.len()]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum::<f64>()
    }

    #[test]
    fn trapezoids_cover_the_footprint_with_holes() {
        // A concave outline (a U) with a square hole in its base.
        let u =
            vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [7.0, 10.0], [7.0, 4.0], [3.0, 4.0], [3.0, 10.0], [0.0, 10.0]];
        let holes = vec![vec![[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]]];
        let pieces = trapezoids(&u, &holes);
        let total: f64 = pieces.iter().map(|p| area(p).abs()).sum();
        assert!((total - (area(&u).abs() - 1.0)).abs() < 1e-9, "{total}");
        // Every piece is convex and inside: its centroid is inside the footprint.
        for p in &pieces {
            let c = [
                p.iter().map(|v| v[0]).sum::<f64>() / p.len() as f64,
                p.iter().map(|v| v[1]).sum::<f64>() / p.len() as f64,
                0.0,
            ];
            assert!(rings_distance(c, &u, &holes).0 <= 1e-9, "{p:?}");
        }
    }

    #[test]
    fn ring_problems_are_named() {
        let sq = vec![[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        let out = vec![vec![[20.0, 20.0], [21.0, 20.0], [21.0, 21.0]]];
        assert!(rings_problem(&sq, &out).unwrap().contains("not inside"));
        let crossing = vec![vec![[5.0, 5.0], [15.0, 5.0], [15.0, 6.0]]];
        assert!(rings_problem(&sq, &crossing).unwrap().contains("meets"));
        let ok = vec![vec![[4.0, 4.0], [6.0, 4.0], [6.0, 6.0]]];
        assert!(rings_problem(&sq, &ok).is_none());
    }
}
