//! The sparse lattice (`grid = "sparse"`, issue 11) on small seeded cities: every result
//! is exact by an independent dense sampler of the true clearance and the band; sparse
//! A* finds the dense A*'s cost; sparse Theta* plans as short as the dense one; budgets
//! end in `timeout` with the partial path; `auto` keeps small worlds dense; bad input is
//! a typed error.

use skyroute_core::error::Error;
use skyroute_core::geom::{dist, lerp, P3};
use skyroute_core::params::{GridChoice, ParamValue};
use skyroute_core::plan::{Plan, Status};
use skyroute_core::planners::{self, gridplan};
use skyroute_core::scenario::{PlannerConfig, Scenario};
use skyroute_core::shapes::Shape;

/// A city of `count` buildings on an `edge` m square, 3D, start and goal at opposite
/// corners (`terrain`: a gentle DEM under it and a band 10 m above the ground).
fn city(edge: f64, count: usize, seed: u64, layout: &str, terrain: bool) -> Scenario {
    let res = 2.0;
    let band = if terrain {
        let n = (edge / 20.0) as usize + 1;
        let rows: Vec<String> = (0..n)
            .map(|i| {
                let r: Vec<String> = (0..n)
                    .map(|j| format!("{:.3}", 8.0 * ((i as f64) * 0.35).sin() * ((j as f64) * 0.27).cos() + 8.0))
                    .collect();
                format!("[{}]", r.join(", "))
            })
            .collect();
        format!("[world.terrain]\nresolution = 20\nheights = [{}]\n[constraints]\nh_min = 10\n", rows.join(", "))
    } else {
        String::new()
    };
    let (sz, gz) = if terrain { (30.0, 34.0) } else { (12.0, 18.0) };
    let text = format!(
        r#"
        [world]
        bounds = [[0, {edge}], [0, {edge}], [0, 80]]
        resolution = {res}
        [world.random]
        kind = "city"
        seed = {seed}
        count = {count}
        footprint = [6, 20]
        height = [8, 60]
        layout = "{layout}"
        keep_clear = 2
        {band}
        [uav]
        radius = 1.0
        margin = 0.5
        [mission]
        start = [3, 3, {sz}]
        goal = [{g}, {g}, {gz}]
    "#,
        g = edge - 3.0
    );
    Scenario::from_toml_str(&text, None).unwrap()
}

fn run(scn: &Scenario, name: &str, grid: &str, extra: &[(&str, ParamValue)]) -> Plan {
    let mut cfg = PlannerConfig::named(name);
    cfg.params.insert("grid".into(), ParamValue::Str(grid.into()));
    for (k, v) in extra {
        cfg.params.insert((*k).into(), v.clone());
    }
    planners::plan(scn, &cfg).unwrap()
}

/// The smallest true clearance (signed distance minus the inflation) and the worst band
/// violation along `path`, sampled every 2 cm, from the shapes themselves.
fn sampled(scn: &Scenario, path: &[P3]) -> (f64, f64) {
    let infl = scn.uav.inflation();
    let (mut clear, mut band) = (f64::INFINITY, 0.0f64);
    for w in path.windows(2) {
        let n = (dist(w[0], w[1]) / 0.02).ceil().max(1.0) as usize;
        for i in 0..=n {
            let p = lerp(w[0], w[1], i as f64 / n as f64);
            for s in &scn.world.obstacles {
                clear = clear.min(s.signed_distance(p, 3).0 - infl);
            }
            let (lo, hi) = scn.altitude_band(p);
            if scn.has_altitude_band() {
                band = band.max(lo - p[2]).max(p[2] - hi);
            }
        }
    }
    (clear, band)
}

fn near_path(scn: &Scenario, path: &[P3]) -> Scenario {
    // Only the buildings near the path matter to the sampler (fast enough for make test).
    let mut s = scn.clone();
    s.world.obstacles.retain(|b: &Shape| {
        let (lo, hi) = b.aabb();
        path.windows(2)
            .any(|w| (0..2).all(|k| w[0][k].min(w[1][k]) <= hi[k] + 5.0 && w[0][k].max(w[1][k]) >= lo[k] - 5.0))
    });
    s
}

#[test]
fn sparse_results_are_exact_by_dense_sampling() {
    for (seed, layout, terrain) in [(1, "scattered", false), (2, "grid", false), (3, "scattered", true)] {
        let scn = city(300.0, 120, seed, layout, terrain);
        for name in ["astar", "theta_star"] {
            let plan = run(&scn, name, "sparse", &[]);
            assert_eq!(plan.status, Status::Exact, "{name} seed {seed}: {:?}", plan.events);
            let pts = &plan.path.points;
            assert_eq!((pts[0], *pts.last().unwrap()), (scn.start, scn.goal));
            let (clear, band) = sampled(&near_path(&scn, pts), pts);
            assert!(clear >= -1e-9, "{name} seed {seed}: clearance {clear}");
            assert!(band <= 1e-9, "{name} seed {seed}: {band} m outside the band");
            // The reported cost is the exact route cost of the returned path.
            let c = scn.cost.path_cost(&scn.world, pts);
            assert!((plan.cost.objective - c.objective).abs() <= 1e-9 * c.objective.max(1.0));
        }
    }
}

#[test]
fn sparse_agrees_with_dense() {
    for seed in [4, 5] {
        let scn = city(200.0, 60, seed, "scattered", false);
        let w1 = [("heuristic_weight", ParamValue::Float(1.0))];
        let (d, s) = (run(&scn, "astar", "dense", &[]), run(&scn, "astar", "sparse", &w1));
        assert_eq!((d.status, s.status), (Status::Exact, Status::Exact));
        // The same lattice, nodes and edges: the optimal cost is the same.
        let (cd, cs) = (d.cost.objective, s.cost.objective);
        assert!((cd - cs).abs() <= 1e-6 * cd, "seed {seed}: astar dense {cd} sparse {cs}");
        let (d, s) = (run(&scn, "theta_star", "dense", &[]), run(&scn, "theta_star", "sparse", &w1));
        assert_eq!((d.status, s.status), (Status::Exact, Status::Exact));
        // The same nodes with exact links: as short as the dense Theta* (within 0.5 %).
        assert!(s.length <= d.length * 1.005, "seed {seed}: theta dense {} sparse {}", d.length, s.length);
        assert!(s.length >= d.length * 0.98, "seed {seed}: theta dense {} sparse {}", d.length, s.length);
    }
}

#[test]
fn the_default_sparse_weight_stays_within_its_bound() {
    let scn = city(300.0, 120, 9, "scattered", false);
    for name in ["astar", "theta_star"] {
        let opt = run(&scn, name, "sparse", &[("heuristic_weight", ParamValue::Float(1.0))]);
        let fast = run(&scn, name, "sparse", &[]);
        assert_eq!((opt.status, fast.status), (Status::Exact, Status::Exact));
        assert!(fast.stats.expansions <= opt.stats.expansions, "{name}");
        let (a, b) = (opt.cost.objective, fast.cost.objective);
        assert!(b >= a * (1.0 - 1e-9) || name == "theta_star", "{name}: {b} below the optimum {a}");
        assert!(b <= a * planners::sparse_lattice::SPARSE_HEURISTIC_WEIGHT, "{name}: {b} vs {a}");
    }
}

#[test]
fn budgets_end_in_timeout_with_the_partial_path() {
    let scn = city(300.0, 120, 6, "scattered", false);
    for name in ["astar", "theta_star"] {
        let mut cfg = PlannerConfig::named(name);
        cfg.params.insert("grid".into(), ParamValue::Str("sparse".into()));
        cfg.max_expansions = Some(40);
        let plan = planners::plan(&scn, &cfg).unwrap();
        assert_eq!(plan.status, Status::Timeout, "{name}");
        assert_eq!(plan.stats.expansions, 40);
        let pts = &plan.path.points;
        assert!(pts.len() >= 2 && pts[0] == scn.start, "{name}: {pts:?}");
        assert!(dist(*pts.last().unwrap(), scn.goal) < dist(scn.start, scn.goal));
        let mut cfg = PlannerConfig::named(name);
        cfg.params.insert("grid".into(), ParamValue::Str("sparse".into()));
        cfg.deadline_s = Some(1e-9);
        assert_eq!(planners::plan(&scn, &cfg).unwrap().status, Status::Timeout, "{name}");
    }
}

#[test]
fn auto_keeps_small_worlds_dense() {
    let small = city(200.0, 30, 7, "scattered", false);
    assert!(!gridplan::use_sparse(&small, GridChoice::Auto).unwrap());
    assert!(gridplan::use_sparse(&small, GridChoice::Sparse).unwrap());
    let mut large = small.clone();
    large.world.bounds = [[0.0, 5000.0], [0.0, 5000.0], [0.0, 80.0]];
    assert!(gridplan::use_sparse(&large, GridChoice::Auto).unwrap());
    assert!(!gridplan::use_sparse(&large, GridChoice::Dense).unwrap());
}

#[test]
fn a_large_world_plans_sparse_and_dense_is_a_memory_error() {
    // 20 km x 20 km x 300 m at 5 m: 1e9 dense nodes.
    let text = r#"
        [world]
        bounds = [[0, 20000], [0, 20000], [0, 300]]
        resolution = 5
        [world.random]
        kind = "city"
        seed = 1
        count = 400
        [constraints]
        h_min = 10
        h_max = 150
        [mission]
        start = [5, 5, 20]
        goal = [19995, 19995, 30]
    "#;
    let scn = Scenario::from_toml_str(text, None).unwrap();
    let plan = run(&scn, "theta_star", "auto", &[]);
    assert_eq!(plan.status, Status::Exact, "{:?}", plan.events);
    assert!(plan.length < 28_284.3 * 1.002, "{}", plan.length);
    let mut cfg = PlannerConfig::named("theta_star");
    cfg.params.insert("grid".into(), ParamValue::Str("dense".into()));
    cfg.max_memory_mb = Some(1000.0);
    match planners::plan(&scn, &cfg).unwrap_err() {
        Error::Memory { nodes, bytes, .. } => {
            assert_eq!(nodes, 4001 * 4001 * 61);
            assert!(bytes > 1_000_000_000);
        }
        e => panic!("{e}"),
    }
}

#[test]
fn bad_grid_values_are_typed_errors() {
    let scn = city(100.0, 5, 8, "grid", false);
    for name in ["astar", "theta_star"] {
        let mut cfg = PlannerConfig::named(name);
        cfg.params.insert("grid".into(), ParamValue::Str("octree".into()));
        let e = planners::plan(&scn, &cfg).unwrap_err();
        assert_eq!(e.field(), "planner.params.grid", "{e}");
        cfg.params.insert("grid".into(), ParamValue::Bool(true));
        assert_eq!(planners::plan(&scn, &cfg).unwrap_err().field(), "planner.params.grid");
    }
    let bad = [
        ("layout = \"ring\"", "world.random.layout"),
        ("footprint = [0, 10]", "world.random.footprint[0]"),
        ("height = [50, 10]", "world.random.height"),
        ("layout = \"grid\"\nstreet_m = 500", "world.random.street_m"),
    ];
    for (line, field) in bad {
        let text = format!(
            "[world]\nbounds = [[0, 100], [0, 100], [0, 50]]\n[world.random]\nkind = \"city\"\nseed = 1\ncount = 20\n{line}\n[mission]\nstart = [1, 1, 5]\ngoal = [99, 99, 5]\n"
        );
        let e = Scenario::from_toml_str(&text, None).unwrap_err();
        assert_eq!(e.field(), field, "{line}: {e}");
    }
}

#[test]
fn the_hybrid_escapes_on_the_sparse_lattice_known_and_unknown() {
    for sensor in [None, Some(40.0)] {
        let mut scn = city(300.0, 120, 10, "grid", false);
        scn.uav.sensor_range = sensor;
        let plan = run(&scn, "hybrid", "sparse", &[]);
        assert!(
            matches!(plan.status, Status::Exact | Status::LocalMinimum | Status::Timeout),
            "{sensor:?}: {:?}",
            plan.status
        );
        // The escapes never build the known grid.
        assert_eq!(plan.stats.grid_builds, 0, "{sensor:?}");
        if plan.status == Status::Exact {
            let pts = &plan.path.points;
            let (clear, band) = sampled(&near_path(&scn, pts), pts);
            assert!(clear >= -1e-9 && band <= 1e-9, "{sensor:?}: {clear} {band}");
        }
    }
}
