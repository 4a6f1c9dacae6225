//! Rasterisation, the distance field and the threat grid against the world's own
//! closed-form answers.

use rand::{Rng, SeedableRng};
use skyroute_core::grid::{DistanceField, Grid};
use skyroute_core::shapes::Shape;
use skyroute_core::threat::{Threat, ThreatKind};
use skyroute_core::world::World;
use std::sync::Arc;

fn world_2d() -> World {
    let mut w = World::empty(2, [[0.0, 40.0], [0.0, 30.0], [0.0, 0.0]], 0.5);
    w.obstacles.push(Shape::Circle { center: [10.0, 10.0, 0.0], radius: 4.0 });
    w.obstacles.push(Shape::Box { min: [20.0, 5.0, 0.0], max: [26.0, 25.0, 0.0] });
    w.obstacles.push(Shape::Polygon { vertices: vec![[30.0, 2.0], [38.0, 4.0], [34.0, 12.0]], height: None });
    w
}

fn world_3d() -> World {
    let mut w = World::empty(3, [[0.0, 30.0], [0.0, 30.0], [0.0, 15.0]], 0.5);
    w.obstacles.push(Shape::Sphere { center: [8.0, 8.0, 7.0], radius: 4.0 });
    w.obstacles.push(Shape::Cylinder { center: [20.0, 20.0, 0.0], radius: 3.0, height: 10.0 });
    w.obstacles.push(Shape::Box { min: [15.0, 2.0, 3.0], max: [27.0, 8.0, 6.0] });
    w.obstacles.push(Shape::Hemisphere { center: [6.0, 24.0, 0.0], radius: 5.0 });
    w
}

#[test]
fn rasterise_blocks_exactly_the_nodes_below_the_inflation() {
    for w in [world_2d(), world_3d()] {
        for infl in [0.0, 0.7, 1.0] {
            let g = Grid::rasterise(&w, infl).unwrap();
            for i in 0..g.len() {
                let p = g.point(g.coord(i));
                let want = w.clearance(p) < infl;
                assert_eq!(g.blocked[i], want, "{}D inflation {infl} node {:?}", w.dim, g.coord(i));
            }
        }
    }
}

#[test]
fn rasterise_lattice_and_errors() {
    let w = World::empty(3, [[-2.0, 8.0], [0.0, 4.9], [1.0, 3.0]], 0.5);
    let g = Grid::rasterise(&w, 1.0).unwrap();
    assert_eq!(g.size, [21, 10, 5]);
    assert_eq!(g.origin, [-2.0, 0.0, 1.0]);
    assert_eq!(g.point([20, 9, 4]), [8.0, 4.5, 3.0]);
    assert!(g.blocked.iter().all(|b| !b));
    for bad in [-0.1, f64::NAN] {
        assert_eq!(Grid::rasterise(&w, bad).unwrap_err().field(), "inflation");
    }
    let mut w2 = w.clone();
    w2.resolution = 0.0;
    assert_eq!(Grid::rasterise(&w2, 0.0).unwrap_err().field(), "world.resolution");
}

#[test]
fn distance_field_agrees_with_analytic_shapes_within_a_cell() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    for w in [world_2d(), world_3d()] {
        let g = Grid::rasterise(&w, 0.0).unwrap();
        let f = DistanceField::new(&g);
        let r = g.resolution;
        for i in 0..g.len() {
            let c = g.coord(i);
            let d = w.clearance(g.point(c));
            assert!((f.at(c) - d).abs() <= r, "{}D node {c:?}: field {} vs shapes {d}", w.dim, f.at(c));
        }
        for _ in 0..2000 {
            let mut p = [0.0; 3];
            for (x, b) in p.iter_mut().zip(&w.bounds).take(w.dim) {
                *x = rng.random_range(b[0]..b[1]);
            }
            let (d, grad) = f.sample(p);
            let want = w.clearance(p);
            assert!((d - want).abs() <= 1.5 * r, "{}D at {p:?}: {d} vs {want}", w.dim);
            let mut ds: Vec<f64> = w.obstacles.iter().map(|o| o.signed_distance(p, w.dim).0).collect();
            ds.sort_by(f64::total_cmp);
            if want > 2.0 * r && ds[1] > ds[0] + 3.0 * r {
                // Away from the surfaces and the medial axis, the gradient is the normal.
                let n = w.nearest_shape(p).unwrap().normal;
                let dot: f64 = (0..w.dim).map(|k| grad[k] * n[k]).sum();
                assert!(dot > 0.8, "{}D at {p:?}: gradient {grad:?} vs normal {n:?}", w.dim);
            }
        }
    }
}

#[test]
fn voxel_maps_grow_by_the_inflation_in_the_cell_box_model() {
    // A map world: blocked cells are unit boxes; inflation grows them by the exact
    // box distance (a free node 1 cell from a blocked one is 0.5 away).
    let mut m = Grid::new(2, [12, 9, 1], [0.0; 3], 1.0);
    for c in [[5, 4, 0], [6, 4, 0], [2, 7, 0]] {
        let i = m.index(c);
        m.blocked[i] = true;
    }
    let mut w = World::empty(2, [[0.0, 11.0], [0.0, 8.0], [0.0, 0.0]], 1.0);
    w.map = Some(Arc::new(m.clone()));
    for infl in [0.0, 0.5, 0.8, 1.0, 1.6] {
        let g = Grid::rasterise(&w, infl).unwrap();
        assert_eq!(g.size, m.size);
        for i in 0..g.len() {
            let c = g.coord(i);
            let p = g.point(c);
            let brute = (0..m.len())
                .filter(|&j| m.blocked[j])
                .map(|j| {
                    let q = m.point(m.coord(j));
                    (0..2).map(|k| ((p[k] - q[k]).abs() - 0.5).max(0.0).powi(2)).sum::<f64>().sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            let want = m.blocked[i] || brute < infl;
            assert_eq!(g.blocked[i], want, "inflation {infl} node {c:?} (box distance {brute})");
        }
    }
    // A world bigger than its map: the nodes beyond the map are blocked.
    w.bounds = [[0.0, 13.0], [0.0, 8.0], [0.0, 0.0]];
    let g = Grid::rasterise(&w, 0.0).unwrap();
    assert!(g.blocked[g.index([13, 0, 0])] && !g.blocked[g.index([11, 0, 0])]);
}

#[test]
fn surface_distance_is_the_edt_field() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(8);
    let mut g = Grid::new(3, [20, 16, 12], [0.0; 3], 1.0);
    for b in g.blocked.iter_mut() {
        *b = rng.random_bool(0.05);
    }
    for _ in 0..200 {
        let c = [rng.random_range(0..20), rng.random_range(0..16), rng.random_range(0..12)];
        let p = g.point(c);
        let brute = (0..g.len())
            .filter(|&j| g.blocked[j])
            .map(|j| {
                let q = g.point(g.coord(j));
                (0..3).map(|k| ((p[k] - q[k]).abs() - 0.5).max(0.0).powi(2)).sum::<f64>().sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        let d = g.surface_distance(p);
        if g.blocked[g.index(c)] {
            assert!(d < 0.0);
        } else {
            assert!((d - brute).abs() < 1e-12, "{c:?}: {d} vs {brute}");
        }
    }
    // World::clearance of a grid world goes through the same field.
    let mut w = World::empty(3, [[0.0, 19.0], [0.0, 15.0], [0.0, 11.0]], 1.0);
    w.map = Some(Arc::new(g.clone()));
    assert_eq!(w.clearance([3.0, 4.0, 5.0]), g.surface_distance([3.0, 4.0, 5.0]));
}

#[test]
fn threat_grid_sums_the_densities() {
    let mut w = world_2d();
    w.threats.push(Threat::new(ThreatKind::Radar, [12.0, 12.0, 0.0], 8.0, 2.0));
    w.threats.push(Threat::new(ThreatKind::Sam, [16.0, 14.0, 0.0], 6.0, 1.0));
    let g = Grid::rasterise(&w, 0.0).unwrap();
    let t = g.threat_density(&w);
    assert_eq!(t.len(), g.len());
    for (i, ti) in t.iter().enumerate() {
        let want = w.threat_density(g.point(g.coord(i)));
        assert!((ti - want).abs() < 1e-12);
    }
    assert!(t.iter().any(|&v| v > 1.0));
}

#[test]
fn rasterise_a_thousand_shapes_on_128_cubed() {
    // Each shape touches only the nodes of its bounding box: 1000 shapes on 128^3 (2.1 M
    // nodes) take a fraction of a second optimised, a few seconds unoptimised.
    let mut w = World::empty(3, [[0.0, 127.0], [0.0, 127.0], [0.0, 127.0]], 1.0);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    for i in 0..1000 {
        let c = [rng.random_range(0.0..127.0), rng.random_range(0.0..127.0), rng.random_range(0.0..127.0)];
        let r = rng.random_range(1.0..4.0);
        w.obstacles.push(if i % 2 == 0 {
            Shape::Sphere { center: c, radius: r }
        } else {
            Shape::Cylinder { center: [c[0], c[1], 0.0], radius: r, height: c[2] }
        });
    }
    let t = std::time::Instant::now();
    let g = Grid::rasterise(&w, 1.0).unwrap();
    let dt = t.elapsed();
    let blocked = g.blocked.iter().filter(|b| **b).count();
    eprintln!("rasterise: 1000 shapes on 128^3 in {dt:.2?}, {blocked} blocked");
    // Spot-check against the closed form.
    for _ in 0..5000 {
        let c = [rng.random_range(0..128), rng.random_range(0..128), rng.random_range(0..128)];
        assert_eq!(g.blocked[g.index(c)], w.clearance(g.point(c)) < 1.0);
    }
}
