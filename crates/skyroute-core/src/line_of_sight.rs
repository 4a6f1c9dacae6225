//! Line of sight over the terrain and the solid obstacles: what a radar masked by the
//! terrain (`[[world.threats]] masking = true`) sees.
//!
//! The sight line from the radar's antenna (`eye`) to a point `p` is clear when no part
//! of the straight segment between them lies below the bilinear terrain
//! ([`Terrain::segment_min_above`]: exact, the segment cut at the height grid's lines
//! and the quadratic of each piece minimised in closed form) and none enters a solid
//! obstacle ([`Shape::segment_clear`] at zero inflation: exact). Regulatory volumes are
//! not solid and do not mask: a slab (an airspace) and a polygon without a height (a
//! no-fly zone over the whole altitude range).
//!
//! ```
//! use skyroute_core::line_of_sight::clear;
//! use skyroute_core::terrain::Terrain;
//! // A ridge 50 m high at x = 100, the ground at 0 at x = 0 and x = 200.
//! let t = Terrain::new([0.0, 0.0], 100.0, 3, 2, vec![0.0, 50.0, 0.0, 0.0, 50.0, 0.0]).unwrap();
//! let eye = [0.0, 50.0, 10.0];
//! assert!(!clear(Some(&t), &[], eye, [200.0, 50.0, 20.0])); // behind the ridge, low
//! assert!(clear(Some(&t), &[], eye, [200.0, 50.0, 95.0]));  // high enough to be seen
//! ```

use crate::geom::P3;
use crate::shape_index::{segment_meets_box, BoxGrid};
use crate::shapes::Shape;
use crate::termination::Deadline;
use crate::terrain::{Terrain, BLOCK};

/// True when `shape` is solid matter that blocks a sight line (see the module doc).
pub fn masks(shape: &Shape) -> bool {
    !matches!(shape, Shape::Slab { .. } | Shape::Polygon { height: None, .. })
}

/// True when the sight line from `eye` to `p` is clear of the terrain and of every
/// solid obstacle (3D). Touching the ground or an obstacle's surface still sees. An
/// obstacle that holds the eye itself (the radar's own building or tower) does not mask.
/// Every obstacle is looked at; for many sight lines over many obstacles, build a
/// [`Sight`] once (the same answers through the spatial index).
pub fn clear(terrain: Option<&Terrain>, obstacles: &[Shape], eye: P3, p: P3) -> bool {
    if let Some(t) = terrain {
        if !above_terrain(t, eye, p) {
            return false;
        }
    }
    obstacles.iter().filter(|s| masks(s)).all(|s| !blocks(s, s.aabb(), eye, p))
}

/// True when solid `shape` (bounding box `aabb`) blocks the sight line from `eye` to `p`:
/// the segment meets the shape's box, enters the shape (exact, zero inflation) and the
/// eye is not inside it.
#[inline]
fn blocks(shape: &Shape, aabb: (P3, P3), eye: P3, p: P3) -> bool {
    segment_meets_box(aabb, 0.0, eye, p, 3)
        && !shape.segment_clear(eye, p, 0.0, 3)
        && shape.signed_distance(eye, 3).0 >= 0.0
}

/// The sight lines over one list of obstacles: its solid ones ([`masks`]) in the spatial
/// index of shapes ([`crate::shape_index`]), built once, so a sight line looks only at the
/// obstacles whose boxes the cells along its shadow hold (a radar over a city of 50,000
/// buildings tests a few, not all). It keeps indices, not borrows (a world caches one,
/// [`crate::world::World::threat_density`]): each query is given the list it was built
/// from, and answers as [`clear`] does.
///
/// ```
/// use skyroute_core::line_of_sight::{clear, Sight};
/// use skyroute_core::shapes::Shape;
/// let city: Vec<Shape> = (0..400)
///     .map(|i| {
///         let (x, y) = ((i % 20) as f64 * 30.0, (i / 20) as f64 * 30.0);
///         Shape::Box { min: [x, y, 0.0], max: [x + 10.0, y + 10.0, 25.0] }
///     })
///     .collect();
/// let sight = Sight::new(&city);
/// let eye = [-20.0, -20.0, 30.0];
/// for p in [[305.0, 305.0, 10.0], [305.0, 305.0, 40.0], [590.0, 15.0, 5.0]] {
///     assert_eq!(sight.clear(None, &city, eye, p), clear(None, &city, eye, p));
/// }
/// assert!(!sight.clear(None, &city, eye, [305.0, 305.0, 10.0]));
/// assert!(sight.clear(None, &city, eye, [305.0, 305.0, 40.0]));
/// ```
#[derive(Debug, Clone)]
pub struct Sight {
    /// The length of the list it indexes.
    len: usize,
    /// The solid obstacles: their indices in the list, their boxes, the index over them.
    solid: Vec<u32>,
    boxes: Vec<(P3, P3)>,
    grid: Option<BoxGrid>,
}

impl Sight {
    /// The sight lines over the solid ones of `obstacles`.
    pub fn new(obstacles: &[Shape]) -> Self {
        let solid: Vec<u32> = (0..obstacles.len()).filter(|&i| masks(&obstacles[i])).map(|i| i as u32).collect();
        let boxes: Vec<(P3, P3)> = solid.iter().map(|&i| obstacles[i as usize].aabb()).collect();
        let grid = if boxes.len() >= 32 {
            BoxGrid::build_until(&boxes, 3, 0.0, &Deadline::never()).ok().flatten()
        } else {
            None
        };
        Sight { len: obstacles.len(), solid, boxes, grid }
    }

    /// As [`clear`] (the same answer), through the index; `obstacles` is the list it was
    /// built from (another list of another length is scanned whole).
    pub fn clear(&self, terrain: Option<&Terrain>, obstacles: &[Shape], eye: P3, p: P3) -> bool {
        if obstacles.len() != self.len {
            return clear(terrain, obstacles, eye, p);
        }
        if let Some(t) = terrain {
            if !above_terrain(t, eye, p) {
                return false;
            }
        }
        let free = |i: usize| !blocks(&obstacles[self.solid[i] as usize], self.boxes[i], eye, p);
        if let Some(g) = &self.grid {
            return g.walk(eye, p, free);
        }
        (0..self.solid.len()).all(free)
    }
}

/// Calls `piece(t0, t1)` for the pieces of `[t_start, t_end]` of the segment `a`-`b`
/// between its crossings of the terrain's grid lines `x, y = origin + k * spacing *
/// resolution` (`k` whole, the lines within the grid), in order, until one returns
/// false (then false). Each crossing's parameter is computed from its line's index, so
/// no rounding accumulates along the walk.
fn walk(
    t: &Terrain,
    a: P3,
    b: P3,
    (t_start, t_end): (f64, f64),
    spacing: f64,
    mut piece: impl FnMut(f64, f64) -> bool,
) -> bool {
    // Per axis: the ends' grid coordinates, the next line's index and its direction.
    let axis = |k: usize, n: usize| -> (f64, f64, f64, f64, f64) {
        let fa = (a[k] - t.origin[k]) / t.resolution;
        let fb = (b[k] - t.origin[k]) / t.resolution;
        let hi = (n - 1) as f64;
        let f0 = fa + t_start * (fb - fa);
        if fb > fa {
            (fa, fb, ((f0 / spacing).floor() + 1.0).max(0.0), 1.0, hi)
        } else if fb < fa {
            (fa, fb, ((f0 / spacing).ceil() - 1.0).min((hi / spacing).floor()), -1.0, hi)
        } else {
            (fa, fb, 0.0, 0.0, hi)
        }
    };
    let next = |(fa, fb, j, d, hi): (f64, f64, f64, f64, f64)| -> f64 {
        let line = j * spacing;
        let inside = (d > 0.0 && line <= hi) || (d < 0.0 && line >= 0.0);
        if inside {
            (line - fa) / (fb - fa)
        } else {
            f64::INFINITY
        }
    };
    let (mut ax, mut ay) = (axis(0, t.nx), axis(1, t.ny));
    let mut t0 = t_start;
    loop {
        let (nx, ny) = (next(ax), next(ay));
        let t1 = nx.min(ny).min(t_end);
        if t1 > t0 {
            if !piece(t0, t1) {
                return false;
            }
            t0 = t1;
        }
        if t1 >= t_end {
            return true;
        }
        if nx <= t1 {
            ax.2 += ax.3;
        }
        if ny <= t1 {
            ay.2 += ay.3;
        }
    }
}

/// True when no point of the segment `a`-`b` lies below the bilinear terrain
/// (`z >= height(x, y)` all along), as `Terrain::segment_min_above(a, b) >= 0` but
/// without allocating and stopping at the first piece that dips below. The segment is
/// walked through the terrain's blocks ([`Terrain::block_max`]): a piece above its
/// block's highest node (a linear `z` is lowest at an end) is clear; in the others it is
/// walked through the grid lines it crosses, and on each piece between crossings the
/// height above the ground is a quadratic whose minimum is found in closed form. A
/// segment wholly above the highest terrain point is clear at once.
pub fn above_terrain(t: &Terrain, a: P3, b: P3) -> bool {
    if a[2].min(b[2]) >= t.max_height {
        return true;
    }
    let at = |s: f64| crate::geom::lerp(a, b, s);
    let g = |s: f64| {
        let q = at(s);
        q[2] - t.height(q[0], q[1])
    };
    if g(0.0) < 0.0 || g(1.0) < 0.0 {
        return false;
    }
    let block = BLOCK as f64;
    let nbx = (t.nx - 2) / BLOCK + 1;
    let nby = (t.ny - 2) / BLOCK + 1;
    let cell_piece = |t0: f64, t1: f64| -> bool {
        let tm = 0.5 * (t0 + t1);
        let (g0, gm, g1) = (g(t0), g(tm), g(t1));
        if gm < 0.0 || g1 < 0.0 {
            return false;
        }
        // The parabola through the three values: its vertex, if inside the piece.
        let h = 0.5 * (t1 - t0);
        let c2 = (g0 - 2.0 * gm + g1) / (2.0 * h * h);
        if c2 > 0.0 {
            let tv = tm - (g1 - g0) / (4.0 * h * c2);
            if tv > t0 && tv < t1 && g(tv) < 0.0 {
                return false;
            }
        }
        true
    };
    walk(t, a, b, (0.0, 1.0), block, |t0, t1| {
        // The piece's block: that of its (clamped) middle; outside the grid the height is
        // that of its edge, in the same block.
        let m = at(0.5 * (t0 + t1));
        let fx = ((m[0] - t.origin[0]) / t.resolution).clamp(0.0, (t.nx - 1) as f64);
        let fy = ((m[1] - t.origin[1]) / t.resolution).clamp(0.0, (t.ny - 1) as f64);
        let bx = ((fx / block).floor() as usize).min(nbx - 1);
        let by = ((fy / block).floor() as usize).min(nby - 1);
        if at(t0)[2].min(at(t1)[2]) >= t.block_max[bx + nbx * by] {
            return true;
        }
        walk(t, a, b, (t0, t1), 1.0, cell_piece)
    })
}

/// A brute-force sight line, for tests: `n + 1` evenly spaced samples of the segment,
/// each above the terrain and outside every solid obstacle.
pub fn clear_sampled(terrain: Option<&Terrain>, obstacles: &[Shape], eye: P3, p: P3, n: usize) -> bool {
    (0..=n).all(|i| {
        let q = crate::geom::lerp(eye, p, i as f64 / n as f64);
        terrain.is_none_or(|t| q[2] >= t.height(q[0], q[1]))
            && obstacles.iter().filter(|s| masks(s)).all(|s| s.signed_distance(q, 3).0 >= 0.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn buildings_mask_but_not_the_radars_own() {
        let wall = Shape::Box { min: [40.0, -50.0, 0.0], max: [45.0, 50.0, 30.0] };
        let tower = Shape::Cylinder { center: [0.0, 0.0, 0.0], radius: 3.0, height: 20.0 };
        let no_fly = Shape::Polygon { vertices: vec![[60.0, -9.0], [70.0, -9.0], [70.0, 9.0]], height: None };
        let obstacles = [wall, tower, no_fly];
        // The eye inside its tower; behind the wall: hidden.
        let eye = [0.0, 0.0, 15.0];
        assert!(!clear(None, &obstacles, eye, [100.0, 0.0, 10.0]));
        // Above the wall, and through the full-height no-fly zone (not matter).
        assert!(clear(None, &obstacles, eye, [100.0, 0.0, 60.0]));
    }

    /// The indexed sight lines answer as the scan of every obstacle: over a terrain and a
    /// city of 600 buildings, with slabs (not solid) among them and eyes inside buildings.
    #[test]
    fn the_indexed_sight_answers_as_the_scan() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let (nx, ny, res) = (31, 31, 20.0);
        let h: Vec<f64> = (0..nx * ny).map(|i| 15.0 * (((i % nx) as f64 / 4.0).sin() + 1.0)).collect();
        let t = Terrain::new([0.0, 0.0], res, nx, ny, h).unwrap();
        let mut city = Vec::new();
        for _ in 0..600 {
            let (x, y) = (rng.random_range(0.0..590.0), rng.random_range(0.0..590.0));
            let (w, d, z) = (rng.random_range(4.0..15.0), rng.random_range(4.0..15.0), rng.random_range(10.0..70.0));
            city.push(Shape::Box { min: [x, y, 0.0], max: [x + w, y + d, z] });
        }
        city.push(Shape::Slab {
            vertices: vec![[100.0, 100.0], [400.0, 100.0], [250.0, 400.0]],
            holes: vec![],
            floor: 0.0,
            ceiling: 300.0,
        });
        city.push(Shape::Cylinder { center: [300.0, 300.0, 0.0], radius: 30.0, height: 80.0 });
        let sight = Sight::new(&city);
        assert!(sight.grid.is_some());
        let (mut seen, mut hidden) = (0, 0);
        for k in 0..4000 {
            let eye = if k % 4 == 0 {
                [300.0, 300.0, 40.0] // inside the tower: it does not mask itself
            } else {
                [rng.random_range(-50.0..650.0), rng.random_range(-50.0..650.0), rng.random_range(0.0..120.0)]
            };
            let p = [rng.random_range(-50.0..650.0), rng.random_range(-50.0..650.0), rng.random_range(0.0..120.0)];
            for terrain in [None, Some(&t)] {
                let want = clear(terrain, &city, eye, p);
                assert_eq!(sight.clear(terrain, &city, eye, p), want, "{eye:?} -> {p:?}");
                if want {
                    seen += 1;
                } else {
                    hidden += 1;
                }
            }
        }
        assert!(seen > 1000 && hidden > 1000, "{seen} seen, {hidden} hidden");
    }

    #[test]
    fn the_walk_agrees_with_the_terrain_minimum() {
        // A small grid (one block) and a larger one (blocks skipped), with segments that
        // leave the grid (clamped heights) and segments above and below the terrain.
        for (nx, ny, res) in [(9usize, 7usize, 4.0), (43, 31, 2.5)] {
            let h: Vec<f64> = (0..nx * ny).map(|i| ((i * 37 % 11) as f64) * 3.0 * ((i % 5) as f64 / 4.0)).collect();
            let t = Terrain::new([-5.0, 3.0], res, nx, ny, h).unwrap();
            let (w, d) = (nx as f64 * res, ny as f64 * res);
            let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
            let (mut differ, mut clear) = (0, 0);
            for _ in 0..20_000 {
                let mut r = || {
                    [rng.random_range(-15.0..w + 5.0), rng.random_range(-5.0..d + 10.0), rng.random_range(0.0..35.0)]
                };
                let (a, b) = (r(), r());
                let m = t.segment_min_above(a, b);
                let got = above_terrain(&t, a, b);
                if m.abs() > 1e-9 && (m >= 0.0) != got {
                    differ += 1;
                }
                clear += usize::from(got);
            }
            assert_eq!(differ, 0, "{nx} x {ny}");
            assert!(clear > 2000 && clear < 18_000, "{clear}");
        }
    }

    #[test]
    fn agrees_with_dense_sampling_over_a_ridge() {
        // A ridge along y with a saddle, on a 20 x 20 grid at 10 m; a building on top.
        let (nx, ny, res) = (21, 21, 10.0);
        let mut h = vec![0.0; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                let x = ix as f64 * res - 100.0;
                let y = iy as f64 * res - 100.0;
                h[ix + nx * iy] = 60.0 * (-(x / 25.0).powi(2)).exp() * (1.0 - 0.5 * (-(y / 40.0).powi(2)).exp());
            }
        }
        let t = Terrain::new([0.0, 0.0], res, nx, ny, h).unwrap();
        let obstacles = vec![
            Shape::Box { min: [150.0, 40.0, 0.0], max: [160.0, 60.0, 40.0] },
            Shape::Slab {
                vertices: vec![[0.0, 0.0], [200.0, 0.0], [200.0, 200.0]],
                holes: vec![],
                floor: 0.0,
                ceiling: 300.0,
            },
        ];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let (mut seen, mut hidden, mut close) = (0, 0, 0);
        for _ in 0..1500 {
            let eye = [rng.random_range(0.0..60.0), rng.random_range(0.0..200.0), 0.0];
            let eye = [eye[0], eye[1], t.height(eye[0], eye[1]) + 10.0];
            let x = rng.random_range(120.0..200.0);
            let y = rng.random_range(0.0..200.0);
            let p = [x, y, t.height(x, y) + rng.random_range(0.0..80.0)];
            let exact = clear(Some(&t), &obstacles, eye, p);
            let fine = clear_sampled(Some(&t), &obstacles, eye, p, 20_000);
            let coarse_margin = |dz: f64| {
                let up = [p[0], p[1], p[2] + dz];
                let down = [p[0], p[1], p[2] - dz];
                clear_sampled(Some(&t), &obstacles, eye, up, 20_000)
                    == clear_sampled(Some(&t), &obstacles, eye, down, 20_000)
            };
            if exact != fine {
                // Only a grazing line may differ from 20,000 samples: moving the target
                // by 1 cm must flip the sampled answer.
                assert!(!coarse_margin(0.01), "{eye:?} -> {p:?}: exact {exact}, sampled {fine}");
                close += 1;
            } else if exact {
                seen += 1;
            } else {
                hidden += 1;
            }
        }
        assert!(seen > 200 && hidden > 300 && close < 5, "{seen} seen, {hidden} hidden, {close} grazing");
    }
}
