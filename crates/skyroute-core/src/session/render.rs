//! Depth images of the true world, by exact ray-shape intersection (closed form for every
//! analytic kind: spheres and domes by the quadratic, cylinders and columns by the
//! quadratic in x-y and their caps, boxes by slabs, polygon prisms by their edges and
//! their top face), and a terrain height grid by its bilinear cells (in each cell the
//! height along a ray is a quadratic in its parameter: the first root, [`terrain_hit`]).
//! The simulator's camera; a planner never sees the truth otherwise.
//!
//! ```
//! use skyroute_core::session::{depth::{Intrinsics, Pose}, render::render_depth};
//! use skyroute_core::{shapes::Shape, world::World};
//! let mut w = World::empty(3, [[0.0, 50.0], [0.0, 50.0], [0.0, 20.0]], 1.0);
//! w.obstacles.push(Shape::Box { min: [20.0, 0.0, 0.0], max: [22.0, 50.0, 20.0] });
//! let pose = Pose::looking_along([10.0, 25.0, 5.0], [1.0, 0.0, 0.0]).unwrap();
//! let k = Intrinsics::from_fov(16, 12, 90.0, 60.0).unwrap();
//! let mut depth = vec![];
//! render_depth(&w.obstacles, &pose, &k, 16, 12, 20.0, &mut depth);
//! // A wall 10 m ahead: every pixel reads depth 10 (along the optical axis).
//! assert!(depth.iter().all(|&d| (d - 10.0).abs() < 1e-4));
//! ```

use crate::geom::{clip_ray, dot, norm, P3};
use crate::session::depth::{Intrinsics, Pose};
use crate::shapes::Shape;
use crate::terrain::Terrain;

/// The smallest `t` in `[0, t_max]` at which the ray `o + t d` meets the ground of
/// `terrain` (`z <= terrain.height(x, y)`; 0 when `o` is at or below it), over the grid's
/// x-y extent (outside it there is no ground to see). Exact: the ray's x-y projection is
/// walked cell by cell, and in each cell the bilinear height along the ray is a quadratic
/// in `t`, whose first root in the cell is the hit.
///
/// ```
/// use skyroute_core::session::render::terrain_hit;
/// use skyroute_core::terrain::Terrain;
/// // A slope rising 1 m per metre along x from z = 0 at x = 0.
/// let t = Terrain::new([0.0, 0.0], 10.0, 3, 2, vec![0.0, 10.0, 20.0, 0.0, 10.0, 20.0]).unwrap();
/// let hit = terrain_hit(&t, [0.0, 5.0, 5.0], [1.0, 0.0, 0.0], 50.0).unwrap();
/// assert!((hit - 5.0).abs() < 1e-9);
/// assert_eq!(terrain_hit(&t, [0.0, 5.0, 5.0], [-1.0, 0.0, 0.0], 50.0), None);
/// ```
pub fn terrain_hit(terrain: &Terrain, o: P3, d: P3, t_max: f64) -> Option<f64> {
    let r = terrain.resolution;
    let n = [terrain.nx, terrain.ny];
    let f0 = [(o[0] - terrain.origin[0]) / r, (o[1] - terrain.origin[1]) / r];
    let df = [d[0] / r, d[1] / r];
    // The part of the ray over the grid.
    let (mut ta, mut tb) = (0.0f64, t_max);
    for k in 0..2 {
        let g = (n[k] - 1) as f64;
        if df[k] == 0.0 {
            if f0[k] < 0.0 || f0[k] > g {
                return None;
            }
        } else {
            let (u, v) = ((0.0 - f0[k]) / df[k], (g - f0[k]) / df[k]);
            ta = ta.max(u.min(v));
            tb = tb.min(u.max(v));
        }
    }
    if ta > tb || (o[2] + d[2] * ta).min(o[2] + d[2] * tb) > terrain.max_height {
        return None;
    }
    let h = |i: usize, j: usize| terrain.heights[i + terrain.nx * j];
    let mut s = ta;
    // Each piece ends on a cell boundary: at most nx + ny pieces, plus the rounding ones.
    for _ in 0..2 * (n[0] + n[1]) + 4 {
        // The cell the piece from `s` lies in (a boundary point belongs to the cell ahead).
        let cell = |k: usize| {
            let v = f0[k] + df[k] * s;
            let mut i = v.floor();
            if df[k] < 0.0 && v == i {
                i -= 1.0;
            }
            (i.max(0.0) as usize).min(n[k] - 2)
        };
        let c = [cell(0), cell(1)];
        let exit = |k: usize| {
            if df[k] > 0.0 {
                (c[k] as f64 + 1.0 - f0[k]) / df[k]
            } else if df[k] < 0.0 {
                (c[k] as f64 - f0[k]) / df[k]
            } else {
                f64::INFINITY
            }
        };
        let se = exit(0).min(exit(1)).min(tb).max(s);
        // The height along the piece: tx = ax + bx t, ty = ay + by t in the cell.
        let (h00, h10, h01, h11) = (h(c[0], c[1]), h(c[0] + 1, c[1]), h(c[0], c[1] + 1), h(c[0] + 1, c[1] + 1));
        let (ax, bx, ay, by) = (f0[0] - c[0] as f64, df[0], f0[1] - c[1] as f64, df[1]);
        let (b, cc, dd) = (h10 - h00, h01 - h00, h00 - h10 - h01 + h11);
        // g(t) = z(t) - height(t) = c0 + c1 t + c2 t^2.
        let c0 = o[2] - (h00 + b * ax + cc * ay + dd * ax * ay);
        let c1 = d[2] - (b * bx + cc * by + dd * (ax * by + ay * bx));
        let c2 = -dd * bx * by;
        if let Some(t) = first_root(c0, c1, c2, s, se) {
            return Some(t);
        }
        if se >= tb {
            return None;
        }
        // Past the boundary (a rounding step when the exit did not move).
        s = if se > s { se } else { s + 1e-9 * (1.0 + s.abs()) };
    }
    None
}

/// The smallest `t` in `[a, b]` with `c0 + c1 t + c2 t^2 <= 0` (`a` itself when it is).
fn first_root(c0: f64, c1: f64, c2: f64, a: f64, b: f64) -> Option<f64> {
    let g = |t: f64| c0 + c1 * t + c2 * t * t;
    if g(a) <= 0.0 {
        return Some(a);
    }
    let mut roots = [f64::NAN; 2];
    if c2.abs() < 1e-12 * (c1.abs() + c0.abs()).max(1e-300) {
        if c1 != 0.0 {
            roots[0] = -c0 / c1;
        }
    } else {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc < 0.0 {
            return None;
        }
        // The stable pair of roots.
        let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
        roots = [q / c2, if q != 0.0 { c0 / q } else { f64::NAN }];
    }
    roots.into_iter().filter(|t| t.is_finite() && *t >= a && *t <= b).min_by(f64::total_cmp)
}

/// The smallest `t` in `[0, t_max]` at which the ray `o + t d` (`d` a unit vector) meets
/// `shape` (0 when `o` is inside it), in 3D.
pub fn ray_hit(shape: &Shape, o: P3, d: P3, t_max: f64) -> Option<f64> {
    let t = match shape {
        Shape::Sphere { center, radius } => sphere(o, d, *center, *radius, f64::NEG_INFINITY),
        Shape::Hemisphere { center, radius } => {
            let dome = sphere(o, d, *center, *radius, center[2]);
            let base = disc_at(o, d, *center, *radius, center[2]);
            min_opt(dome, base)
        }
        Shape::Circle { center, radius } => column(o, d, *center, *radius, f64::NEG_INFINITY, f64::INFINITY),
        Shape::Cylinder { center, radius, height } => {
            let (z0, z1) = (center[2], center[2] + height);
            let side = column(o, d, *center, *radius, z0, z1);
            min_opt(side, min_opt(disc_at(o, d, *center, *radius, z0), disc_at(o, d, *center, *radius, z1)))
        }
        Shape::Box { min, max } => aabox(o, d, *min, *max),
        Shape::Polygon { vertices, height } => prism(o, d, vertices, *height),
        Shape::Slab { vertices, holes, floor, ceiling } => slab(o, d, vertices, holes, *floor, *ceiling),
    }?;
    (t <= t_max).then_some(t.max(0.0))
}

fn min_opt(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// The ball, or the part of it at `z >= z_min`.
fn sphere(o: P3, d: P3, c: P3, r: f64, z_min: f64) -> Option<f64> {
    let oc = [o[0] - c[0], o[1] - c[1], o[2] - c[2]];
    let cc = dot(oc, oc) - r * r;
    if cc <= 0.0 && o[2] >= z_min {
        return Some(0.0);
    }
    if cc <= 0.0 {
        // Inside the ball below the cut: the ray enters through the base (the caller's disc).
        return None;
    }
    let b = dot(oc, d);
    let disc = b * b - cc;
    if disc < 0.0 {
        return None;
    }
    // The entry into the ball; below the cut, it enters through the base instead.
    let t = -b - disc.sqrt();
    (t >= 0.0 && o[2] + t * d[2] >= z_min).then_some(t)
}

/// The disc of radius `r` around `c`'s x-y at height `z`.
fn disc_at(o: P3, d: P3, c: P3, r: f64, z: f64) -> Option<f64> {
    if d[2] == 0.0 {
        return None;
    }
    let t = (z - o[2]) / d[2];
    if t < 0.0 {
        return None;
    }
    let (x, y) = (o[0] + t * d[0] - c[0], o[1] + t * d[1] - c[1]);
    (x * x + y * y <= r * r).then_some(t)
}

/// The side of the vertical cylinder of radius `r` around `c`'s x-y, between `z0` and
/// `z1` (0 when `o` is inside it).
fn column(o: P3, d: P3, c: P3, r: f64, z0: f64, z1: f64) -> Option<f64> {
    let (ox, oy) = (o[0] - c[0], o[1] - c[1]);
    let cc = ox * ox + oy * oy - r * r;
    if cc <= 0.0 && o[2] >= z0 && o[2] <= z1 {
        return Some(0.0);
    }
    let a = d[0] * d[0] + d[1] * d[1];
    if a < 1e-18 || cc <= 0.0 {
        // Parallel to the axis, or above / below the column inside its footprint: only a
        // cap can be met (the caller tests those).
        return None;
    }
    let b = ox * d[0] + oy * d[1];
    let disc = b * b - a * cc;
    if disc < 0.0 {
        return None;
    }
    let t = (-b - disc.sqrt()) / a;
    let z = o[2] + t * d[2];
    (t >= 0.0 && z >= z0 && z <= z1).then_some(t)
}

fn aabox(o: P3, d: P3, lo: P3, hi: P3) -> Option<f64> {
    clip_ray(o, d, lo, hi, f64::INFINITY, 3).map(|(t0, _)| t0)
}

/// True when `(x, y)` is inside the polygon (crossing number: [`crate::slab::inside_ring`]).
fn in_polygon(v: &[[f64; 2]], x: f64, y: f64) -> bool {
    crate::slab::inside_ring([x, y], v)
}

/// The first hit of the ray on the vertical walls over the edges of `ring`, between
/// heights `z_lo` and `z_hi`.
fn wall_hit(o: P3, d: P3, ring: &[[f64; 2]], z_lo: f64, z_hi: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    let n = ring.len();
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = d[0] * e[1] - d[1] * e[0];
        if den.abs() < 1e-15 {
            continue;
        }
        let w = [a[0] - o[0], a[1] - o[1]];
        let t = (w[0] * e[1] - w[1] * e[0]) / den;
        let s = (w[0] * d[1] - w[1] * d[0]) / den;
        let z = o[2] + t * d[2];
        if t >= 0.0 && (0.0..=1.0).contains(&s) && z >= z_lo && z <= z_hi {
            best = min_opt(best, Some(t));
        }
    }
    best
}

/// The polygon extruded from below up to `height` (`None`: every height).
fn prism(o: P3, d: P3, v: &[[f64; 2]], height: Option<f64>) -> Option<f64> {
    let top = height.unwrap_or(f64::INFINITY);
    if o[2] <= top && in_polygon(v, o[0], o[1]) {
        return Some(0.0);
    }
    let mut best = wall_hit(o, d, v, f64::NEG_INFINITY, top);
    if let Some(h) = height {
        if d[2] != 0.0 {
            let t = (h - o[2]) / d[2];
            if t >= 0.0 && in_polygon(v, o[0] + t * d[0], o[1] + t * d[1]) {
                best = min_opt(best, Some(t));
            }
        }
    }
    best
}

/// The slab: the outline less its holes, between `floor` and `ceiling`. From outside,
/// the first point of its surface along the ray: a side wall (an edge of any ring,
/// within the band) or the floor or ceiling face (inside the outline, outside the holes).
fn slab(o: P3, d: P3, v: &[[f64; 2]], holes: &[Vec<[f64; 2]>], floor: f64, ceiling: f64) -> Option<f64> {
    let inside = |x: f64, y: f64| in_polygon(v, x, y) && !holes.iter().any(|h| in_polygon(h, x, y));
    if o[2] >= floor && o[2] <= ceiling && inside(o[0], o[1]) {
        return Some(0.0);
    }
    let mut best = wall_hit(o, d, v, floor, ceiling);
    for h in holes {
        best = min_opt(best, wall_hit(o, d, h, floor, ceiling));
    }
    if d[2] != 0.0 {
        for z in [floor, ceiling] {
            let t = (z - o[2]) / d[2];
            if t >= 0.0 && inside(o[0] + t * d[0], o[1] + t * d[1]) {
                best = min_opt(best, Some(t));
            }
        }
    }
    best
}

/// Renders a `width` x `height` depth image (row-major, metres along the optical axis)
/// of `shapes` seen from `pose` into `out`; a pixel with nothing within `max_range`
/// along its ray reads `+inf` (no return).
pub fn render_depth(
    shapes: &[Shape],
    pose: &Pose,
    k: &Intrinsics,
    width: usize,
    height: usize,
    max_range: f64,
    out: &mut Vec<f32>,
) {
    render_depth_over(shapes, None, pose, k, width, height, max_range, out)
}

/// [`render_depth`] of the shapes and, when given, a terrain's ground ([`terrain_hit`]).
#[allow(clippy::too_many_arguments)]
pub fn render_depth_over(
    shapes: &[Shape],
    terrain: Option<&Terrain>,
    pose: &Pose,
    k: &Intrinsics,
    width: usize,
    height: usize,
    max_range: f64,
    out: &mut Vec<f32>,
) {
    out.clear();
    out.reserve(width * height);
    let o = pose.position;
    // Only the shapes whose bounding box comes within range.
    let near: Vec<&Shape> = shapes
        .iter()
        .filter(|s| {
            let (lo, hi) = s.aabb();
            let e2: f64 = (0..3).map(|i| (lo[i] - o[i]).max(o[i] - hi[i]).max(0.0).powi(2)).sum();
            e2 <= max_range * max_range
        })
        .collect();
    for v in 0..height {
        for u in 0..width {
            let dir = pose.pixel_direction(k, u as f64, v as f64);
            let len = norm(dir);
            let d = [dir[0] / len, dir[1] / len, dir[2] / len];
            let mut t_best = max_range;
            let mut hit = false;
            for s in &near {
                if let Some(t) = ray_hit(s, o, d, t_best) {
                    t_best = t;
                    hit = true;
                }
            }
            if let Some(t) = terrain.and_then(|g| terrain_hit(g, o, d, t_best)) {
                t_best = t;
                hit = true;
            }
            out.push(if hit { (t_best / len) as f32 } else { f32::INFINITY });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ground hit lies on the terrain (its height sampled there), every point of the
    /// ray before it is above the ground (sampled densely), and a ray with no hit stays
    /// above the ground over the grid within its range.
    #[test]
    fn terrain_hits_lie_on_the_sampled_ground_and_nothing_is_met_before() {
        let (nx, ny, res) = (21usize, 17usize, 2.5);
        let heights: Vec<f64> = (0..nx * ny)
            .map(|i| {
                let (x, y) = ((i % nx) as f64, (i / nx) as f64);
                6.0 + 4.0 * (0.7 * x).sin() * (0.5 * y).cos() + 0.3 * x
            })
            .collect();
        let t = Terrain::new([1.0, -2.0], res, nx, ny, heights).unwrap();
        let mut rng = 4242u64;
        let mut r = || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut hits, mut misses) = (0, 0);
        for _ in 0..1000 {
            let o = [1.0 + 50.0 * r(), -2.0 + 40.0 * r(), 8.0 + 14.0 * r()];
            if o[2] <= t.height(o[0], o[1]) {
                continue;
            }
            let d = [r() - 0.5, r() - 0.5, -0.6 * r()];
            let len = norm(d);
            let d = [d[0] / len, d[1] / len, d[2] / len];
            let inside = |p: P3| p[0] >= 1.0 && p[0] <= 51.0 && p[1] >= -2.0 && p[1] <= 38.0;
            let hit = terrain_hit(&t, o, d, 30.0);
            let end = hit.unwrap_or(30.0);
            for k in 0..400 {
                let s = end * k as f64 / 400.0;
                let p = [o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]];
                if inside(p) {
                    assert!(p[2] - t.height(p[0], p[1]) > -1e-9, "{o:?} {d:?}: below the ground at {s} before {hit:?}");
                }
            }
            match hit {
                Some(s) => {
                    let p = [o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]];
                    assert!((p[2] - t.height(p[0], p[1])).abs() < 1e-7, "{o:?} {d:?}: {s}");
                    hits += 1;
                }
                None => misses += 1,
            }
        }
        assert!(hits > 200 && misses > 30, "{hits} hits, {misses} misses");
    }

    /// Every hit is on the surface (signed distance ~ 0), and just before it the ray is
    /// outside (distance > 0): checked against the shapes' exact signed distance.
    #[test]
    fn hits_lie_on_the_surface_and_nothing_is_met_before() {
        let shapes = [
            Shape::Sphere { center: [10.0, 0.0, 5.0], radius: 3.0 },
            Shape::Hemisphere { center: [10.0, 8.0, 0.0], radius: 4.0 },
            Shape::Circle { center: [0.0, 12.0, 0.0], radius: 2.0 },
            Shape::Cylinder { center: [-10.0, 0.0, 1.0], radius: 2.0, height: 5.0 },
            Shape::Box { min: [-4.0, -12.0, 0.0], max: [4.0, -9.0, 6.0] },
            Shape::Polygon { vertices: vec![[5.0, -5.0], [9.0, -6.0], [8.0, -2.0], [7.0, -4.0]], height: Some(4.0) },
            Shape::Slab {
                vertices: vec![[-9.0, 5.0], [-3.0, 5.0], [-3.0, 11.0], [-6.0, 8.0], [-9.0, 11.0]],
                holes: vec![vec![[-8.0, 6.0], [-6.0, 6.0], [-7.0, 7.5]]],
                floor: 2.0,
                ceiling: 4.5,
            },
        ];
        let mut rng = 7u64;
        let mut r = || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut hits = 0;
        for _ in 0..20000 {
            let o = [r() * 3.0, r() * 3.0, 3.0 + r() * 2.5];
            let d = [r(), r(), r() * 0.6];
            let n = norm(d);
            let d = [d[0] / n, d[1] / n, d[2] / n];
            for s in &shapes {
                let sd = |t: f64| s.signed_distance([o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]], 3).0;
                match ray_hit(s, o, d, 40.0) {
                    Some(t) => {
                        hits += 1;
                        assert!(sd(t).abs() < 1e-6, "{s:?} from {o:?} along {d:?}: t = {t}, sd = {}", sd(t));
                        // Nothing before it: sample the ray up to the hit.
                        for i in 0..200 {
                            let ti = t * i as f64 / 200.0;
                            assert!(sd(ti) > -1e-9, "{s:?}: inside at {ti} before the hit at {t}");
                        }
                    }
                    None => {
                        for i in 0..400 {
                            assert!(sd(40.0 * i as f64 / 400.0) > -1e-9, "{s:?}: missed from {o:?} along {d:?}");
                        }
                    }
                }
            }
        }
        assert!(hits > 3000, "{hits} hits");
    }
}
