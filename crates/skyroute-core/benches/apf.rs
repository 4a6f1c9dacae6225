//! Potential-field speed: one step (force + certified segment check + trap detector) on
//! analytic worlds of 10, 100 and 1000 circles and on a grid world (distance field,
//! O(1) in the number of blocked cells), and a full `apf3d_planes` run on paper-3d.
//!
//! `cargo bench -p skyroute-core --bench apf`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use skyroute_core::grid::Grid;
use skyroute_core::planners::apf::ObstacleSet;
use skyroute_core::planners::apf_model;
use skyroute_core::planners::{self, apf3d_planes, apf_improved};
use skyroute_core::scenario::{PlannerConfig, Scenario};
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

fn random_world(count: usize) -> Scenario {
    let text = format!(
        r#"
        [world]
        bounds = [[0, 120], [0, 120]]
        [world.random]
        seed = 11
        count = {count}
        kind = "circle"
        radius = [0.5, 1.5]
        keep_clear = 3.0
        [mission]
        start = [1, 1]
        goal = [118, 118]
        "#
    );
    Scenario::from_toml_str(&text, None).unwrap()
}

fn load(name: &str) -> Scenario {
    let p = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(Path::new(&p)).unwrap()
}

/// Times one step from the start of `scn` (each sample from a fresh clone of the state).
fn bench_step(c: &mut Criterion, group: &str, id: &str, scn: &Scenario, planner: &str) {
    let st = apf_model::stepper(scn, &PlannerConfig::named(planner)).unwrap();
    let obs = ObstacleSet::from_world(&scn.world, scn.uav.inflation()).unwrap();
    let mut g = c.benchmark_group(group);
    g.throughput(Throughput::Elements(1));
    g.bench_function(id, |b| {
        b.iter_batched_ref(|| st.clone(), |s| black_box(s.step(&obs, &scn.world.threats)), BatchSize::SmallInput)
    });
    g.finish();
}

fn steps(c: &mut Criterion) {
    for n in [10, 100, 1000] {
        let scn = random_world(n);
        bench_step(c, "apf_improved_step", &format!("{n}_circles"), &scn, "apf_improved");
        bench_step(c, "apf3d_planes_step", &format!("{n}_circles"), &scn, "apf3d_planes");
    }
    // The same 1000 circles as a grid world: the distance field is one obstacle.
    let scn = random_world(1000);
    let mut grid = scn.clone();
    grid.world.map = Some(Arc::new(Grid::rasterise(&scn.world, 0.0).unwrap()));
    grid.world.obstacles.clear();
    if let Some(m) = &grid.world.map {
        m.distance_field();
    }
    bench_step(c, "apf_improved_step", "grid_1000_circles", &grid, "apf_improved");
}

fn full_runs(c: &mut Criterion) {
    // The planner alone (`planners::apf3d_planes::plan`), then the whole pipeline
    // (`planners::plan`: endpoint checks, post-processing, cost and constraints).
    let scn = load("paper-3d");
    let cfg = PlannerConfig::named("apf3d_planes");
    c.bench_function("apf3d_planes_paper_3d", |b| b.iter(|| black_box(apf3d_planes::plan(&scn, &cfg).unwrap())));
    c.bench_function("apf3d_planes_paper_3d_pipeline", |b| b.iter(|| black_box(planners::plan(&scn, &cfg).unwrap())));
    let scn = load("paper-2d");
    let cfg = PlannerConfig::named("apf_improved");
    c.bench_function("apf_improved_paper_2d", |b| b.iter(|| black_box(apf_improved::plan(&scn, &cfg).unwrap())));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2));
    targets = steps, full_runs
}
criterion_main!(benches);
