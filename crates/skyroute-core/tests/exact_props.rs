//! Property tests of "`exact` means exact" (issue 16), on random worlds of every shape
//! kind: the exact segment test and the exact segment clearance against dense sampling,
//! and every planner's `exact` output (with and without shortcut and smoothing, with and
//! without a sensor range for the hybrid) collision-free and inside the band by an
//! independent 2 cm sampler of the true signed distances.
//!
//! Case counts keep `cargo test` to a few seconds; `SKYROUTE_PROPTEST_CASES=N` runs more
//! (the `exact_sweep` bench is the large measurement).

#[path = "../benches/common/random_scenes.rs"]
mod random_scenes;

use proptest::prelude::*;
use skyroute_core::geom::{dist, lerp, P3};
use skyroute_core::params::ParamValue;
use skyroute_core::plan::Status;
use skyroute_core::planners::{self, PLANNERS};
use skyroute_core::scenario::PlannerConfig;
use skyroute_core::shapes::Shape;

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("SKYROUTE_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default);
    ProptestConfig { cases: n, failure_persistence: None, ..ProptestConfig::default() }
}

fn coord() -> impl Strategy<Value = f64> {
    -2.0..12.0f64
}

fn point() -> impl Strategy<Value = P3> {
    (coord(), coord(), coord()).prop_map(|(x, y, z)| [x, y, z])
}

/// A simple polygon, star-shaped about its centre (convex when `r0 == r1`).
fn polygon() -> impl Strategy<Value = Vec<[f64; 2]>> {
    (2.0..8.0f64, 2.0..8.0f64, 0.3..1.0f64, prop::collection::vec((0.0..1.0f64, 0.4..1.0f64), 3..10), any::<bool>())
        .prop_map(|(cx, cy, r, spokes, convex)| {
            let n = spokes.len();
            (0..n)
                .map(|i| {
                    let a = (i as f64 + 0.4 * spokes[i].0) / n as f64 * std::f64::consts::TAU;
                    let rr = if convex { 3.0 * r } else { 3.0 * r * spokes[i].1 };
                    [cx + rr * a.cos(), cy + rr * a.sin()]
                })
                .collect()
        })
}

/// A polygon slab between a floor and a ceiling: a star-shaped outline (concave or
/// convex); a convex one may have a hole, the outline shrunk to a third about its
/// vertices' mean (inside it, since a convex polygon is star-shaped about that point).
fn slab() -> impl Strategy<Value = Shape> {
    (polygon(), any::<bool>(), -1.0..4.0f64, 0.5..6.0f64).prop_map(|(v, hole, floor, thick)| {
        let n = v.len() as f64;
        let c = [v.iter().map(|p| p[0]).sum::<f64>() / n, v.iter().map(|p| p[1]).sum::<f64>() / n];
        let convex = Shape::Polygon { vertices: v.clone(), height: None }.is_convex();
        let holes = if hole && convex {
            vec![v.iter().map(|p| [c[0] + (p[0] - c[0]) / 3.0, c[1] + (p[1] - c[1]) / 3.0]).collect()]
        } else {
            vec![]
        };
        Shape::Slab { vertices: v, holes, floor, ceiling: floor + thick }
    })
}

/// A valid shape of any kind.
fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (point(), 0.2..4.0f64).prop_map(|(c, r)| Shape::Circle { center: c, radius: r }),
        (point(), 0.2..4.0f64).prop_map(|(c, r)| Shape::Sphere { center: c, radius: r }),
        (point(), 0.2..4.0f64).prop_map(|(c, r)| Shape::Hemisphere { center: c, radius: r }),
        (point(), 0.2..4.0f64, 0.2..6.0f64).prop_map(|(c, r, h)| Shape::Cylinder { center: c, radius: r, height: h }),
        (point(), 0.05..6.0f64, 0.05..6.0f64, 0.05..6.0f64)
            .prop_map(|(c, a, b, d)| Shape::Box { min: c, max: [c[0] + a, c[1] + b, c[2] + d] }),
        (polygon(), prop::option::of(0.5..8.0f64)).prop_map(|(v, h)| Shape::Polygon { vertices: v, height: h }),
        slab(),
    ]
}

/// The smallest signed distance along `a`-`b` at `n + 1` evenly spaced samples.
fn sampled_min(s: &Shape, a: P3, b: P3, dim: usize, n: usize) -> f64 {
    (0..=n).map(|i| s.signed_distance(lerp(a, b, i as f64 / n as f64), dim).0).fold(f64::INFINITY, f64::min)
}

fn flat(mut p: P3, dim: usize) -> P3 {
    if dim == 2 {
        p[2] = 0.0;
    }
    p
}

proptest! {
    #![proptest_config(cases(400))]

    /// The exact segment test agrees with dense sampling wherever sampling can decide.
    #[test]
    fn segment_test_matches_dense_sampling(s in shape(), a in point(), b in point(), infl in 0.0..1.5f64, d3 in any::<bool>()) {
        let dim = if d3 { 3 } else { 2 };
        prop_assume!(s.validate("shape", dim).is_ok());
        let (a, b) = (flat(a, dim), flat(b, dim));
        let n = 4000;
        let min = sampled_min(&s, a, b, dim, n) - infl;
        let got = s.segment_clear(a, b, infl, dim);
        // Samples are |ab| / n apart: the true minimum is within half that of theirs.
        let tol = dist(a, b) / n as f64;
        if min > tol {
            prop_assert!(got, "{s:?} {dim}D {a:?}-{b:?} infl {infl}: sampled min {min} but blocked");
        }
        if min < 0.0 {
            prop_assert!(!got, "{s:?} {dim}D {a:?}-{b:?} infl {infl}: sampled min {min} but clear");
        }
    }

    /// The exact segment clearance is never above the sampled minimum, and within the
    /// sampling's resolution of it for convex shapes.
    #[test]
    fn segment_clearance_matches_dense_sampling(s in shape(), a in point(), b in point(), d3 in any::<bool>()) {
        let dim = if d3 { 3 } else { 2 };
        prop_assume!(s.validate("shape", dim).is_ok());
        let (a, b) = (flat(a, dim), flat(b, dim));
        let n = 4000;
        let min = sampled_min(&s, a, b, dim, n);
        let got = s.segment_min_distance(a, b, dim);
        prop_assert!(got <= min + 1e-9, "{s:?} {dim}D {a:?}-{b:?}: exact {got} above sampled {min}");
        let tol = dist(a, b) / n as f64 + 1e-6;
        prop_assert!(got >= min - tol, "{s:?} {dim}D {a:?}-{b:?}: exact {got} far below sampled {min}");
    }
}

proptest! {
    #![proptest_config(cases(6))]

    /// Every planner's `exact` plan, with every post-processing pass, is collision-free
    /// and inside the band by the independent 2 cm sampler.
    #[test]
    fn exact_plans_are_collision_free_and_in_band(seed in 0u64..1_000_000, sensed in any::<bool>()) {
        let Some(scn) = random_scenes::scene(seed, sensed) else { return Ok(()) };
        for name in PLANNERS {
            if sensed && *name != "hybrid" {
                continue;
            }
            for post in ["plain", "shortcut", "smooth"] {
                let mut cfg = PlannerConfig::named(name);
                cfg.deadline_s = Some(10.0);
                if post != "plain" {
                    cfg.params.insert(post.into(), ParamValue::Bool(true));
                }
                let p = planners::plan(&scn, &cfg).unwrap();
                if p.status != Status::Exact {
                    continue;
                }
                let c = random_scenes::check_path(&scn, &p.path.points, 0.02);
                prop_assert!(!c.collides(), "seed {seed} sensed {sensed} {name} {post}: sampled clearance {}", c.min_clearance);
                prop_assert!(!c.leaves_band(), "seed {seed} sensed {sensed} {name} {post}: band margin {}", c.band_margin);
                let reported = p.stats.min_clearance_m.unwrap_or(f64::INFINITY);
                prop_assert!(reported <= c.min_clearance + 1e-9, "seed {seed} {name} {post}: reported {reported} above sampled {}", c.min_clearance);
            }
        }
    }
}
