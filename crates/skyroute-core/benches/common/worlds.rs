//! Seeded synthetic worlds shared by the A* benches (the Python benchmark
//! `skyroute.bench.astar_bench` draws grids with the same recipe in numpy).

use rand::{Rng, SeedableRng};
use skyroute_core::grid::Grid;
use skyroute_core::shapes::Shape;
use skyroute_core::world::World;

/// An `n`-per-axis grid (resolution 1) with random shapes added one at a time until
/// `fill` of the nodes are blocked: circles of radius 4..16 cells (scaled by `n / 1000`)
/// in 2D; in 3D spheres of radius 4..16 and ground-standing cylinders of radius
/// 2.4..9.6 and height 20..90 % of the grid (scaled by `n / 128`), half and half. Shapes
/// within 2 cells of the corners `0` and `n - 1` are skipped.
pub fn random_world(dim: usize, n: usize, fill: f64, seed: u64) -> Grid {
    let top = if dim == 3 { (n - 1) as f64 } else { 0.0 };
    let bounds = [[0.0, (n - 1) as f64], [0.0, (n - 1) as f64], [0.0, top]];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let corners = [[0.0; 3], [(n - 1) as f64, (n - 1) as f64, top]];
    let scale = n as f64 / if dim == 2 { 1000.0 } else { 128.0 };
    let mut g = Grid::rasterise(&World::empty(dim, bounds, 1.0), 0.0).unwrap();
    let mut blocked = 0usize;
    let want = (fill * g.len() as f64) as usize;
    while blocked < want {
        let r = rng.random_range(4.0..16.0) * scale;
        let c = [rng.random_range(0.0..n as f64), rng.random_range(0.0..n as f64), rng.random_range(0.0..=top)];
        let s = if dim == 2 {
            Shape::Circle { center: c, radius: r }
        } else if rng.random_bool(0.5) {
            Shape::Sphere { center: c, radius: r }
        } else {
            Shape::Cylinder { center: [c[0], c[1], 0.0], radius: r * 0.6, height: rng.random_range(0.2..0.9) * top }
        };
        if corners.iter().any(|p| s.signed_distance(*p, dim).0 <= 2.0) {
            continue;
        }
        let mut one = World::empty(dim, bounds, 1.0);
        one.obstacles.push(s);
        let o = Grid::rasterise(&one, 0.0).unwrap();
        for (b, &n) in g.blocked.iter_mut().zip(&o.blocked) {
            if n && !*b {
                *b = true;
                blocked += 1;
            }
        }
    }
    g
}
