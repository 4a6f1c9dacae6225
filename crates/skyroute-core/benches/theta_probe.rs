//! Any-angle probe for profilers: plans a scenario file with `theta_star` (plus the
//! shortcut pass) a fixed number of times and prints the time per plan, the phases and
//! the expansions. `cargo bench -p skyroute-core --bench theta_probe -- [FILE] [reps] [res=R]
//! [seed=N] [planner=NAME] [k=v ...]` (no file: the shipped paper-3d scenario).

use skyroute_core::params::ParamValue;
use skyroute_core::planners;
use skyroute_core::scenario::{PlannerConfig, Scenario};
use std::path::Path;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    // Without a file (as `cargo bench --workspace` runs it): the shipped paper-3d scenario.
    let default = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-3d.toml");
    let (file, rest) = match args.first() {
        Some(f) if !f.contains('=') && f.parse::<usize>().is_err() => (Path::new(f).to_path_buf(), &args[1..]),
        _ => (default, &args[..]),
    };
    let reps: usize = rest.iter().filter_map(|a| a.parse().ok()).next().unwrap_or(10);
    let mut scn = Scenario::load(&file).expect("scenario");
    let mut cfg = PlannerConfig::named("theta_star");
    cfg.params.insert("shortcut".into(), ParamValue::Bool(true));
    for a in rest.iter().filter(|a| a.contains('=')) {
        let (k, v) = a.split_once('=').unwrap();
        if k == "res" {
            scn.world.resolution = v.parse().unwrap();
        } else if k == "seed" {
            scn.reseed(v.parse().unwrap()).unwrap();
        } else if k == "planner" {
            cfg.name = v.into();
        } else if let Ok(f) = v.parse::<f64>() {
            cfg.params.insert(k.into(), ParamValue::Float(f));
        } else {
            cfg.params.insert(k.into(), ParamValue::Bool(v == "true"));
        }
    }
    let mut best = f64::INFINITY;
    let mut plan = None;
    for _ in 0..reps {
        let t = Instant::now();
        let p = planners::plan(&scn, &cfg).expect("plan");
        best = best.min(t.elapsed().as_secs_f64());
        plan = Some(p);
    }
    let p = plan.unwrap();
    if std::env::var("SKY_PATH").is_ok() {
        for q in &p.path.points {
            println!("  {:.2} {:.2} {:.2}", q[0], q[1], q[2]);
        }
    }
    println!(
        "{:?} length {:.3} C {:.3} best {:.2} ms, search {:.2} ms, {} expansions",
        p.status,
        p.length,
        p.cost.total,
        best * 1e3,
        p.stats.search_time_s * 1e3,
        p.stats.expansions
    );
}
