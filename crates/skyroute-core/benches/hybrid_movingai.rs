//! The hybrid on the MovingAI 3D (Warframe) maps: a seeded sample of problems per map,
//! flown by a point UAV in a known environment. Reports success over the solvable
//! problems, path length relative to the file's optimal length, and time, side by side
//! with grid A* on the same scenarios.
//!
//! `cargo bench -p skyroute-core --bench hybrid_movingai [-- N MAP...]`
//! (default: 500 problems of Simple and Complex; A1, 896 x 390 x 255 voxels, on request).

use rand::seq::SliceRandom;
use rand::SeedableRng;
use skyroute_core::movingai::load_scenarios;
use skyroute_core::plan::Status;
use skyroute_core::planners;
use skyroute_core::scenario::{PlannerConfig, Scenario};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/benchmarks/movingai/3d")
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let n: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(500);
    let maps: Vec<String> = if args.len() > 1 { args[1..].to_vec() } else { vec!["Simple".into(), "Complex".into()] };
    println!("| map | planner | problems | solvable | success (solvable) | length / optimal | median ms | p95 ms | replan ms |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for name in maps {
        let map = dir().join(format!("{name}.3dmap"));
        let t0 = Instant::now();
        let grid = skyroute_core::movingai::load_map(&map).expect("map");
        let (sx, sy, sz) = (grid.size[0], grid.size[1], grid.size[2]);
        let mut problems = load_scenarios(&dir().join(format!("{name}.3dmap.3dscen"))).expect("scen");
        problems.shuffle(&mut rand_pcg::Pcg64::seed_from_u64(2026));
        problems.truncate(n);
        let p0 = &problems[0];
        let text = format!(
            "[world]\nbounds = [[0, {}], [0, {}], [0, {}]]\n[world.map]\nmovingai = {:?}\n[uav]\nradius = 0\nmargin = 0\n[cost]\nfuel_per_m_climb = 0\n\
             [mission]\nstart = {:?}\ngoal = {:?}\n",
            sx - 1,
            sy - 1,
            sz - 1,
            map.display().to_string(),
            p0.start,
            p0.goal
        );
        let base = Scenario::from_toml_str(&text, None).expect("scenario");
        let load_s = t0.elapsed().as_secs_f64();
        for planner in ["astar", "hybrid"] {
            let cfg = PlannerConfig::named(planner);
            let (mut solvable, mut ok, mut ratio, mut times) = (0usize, 0usize, Vec::new(), Vec::new());
            for p in &problems {
                let mut scn = base.clone();
                scn.start = [p.start[0] as f64, p.start[1] as f64, p.start[2] as f64];
                scn.goal = [p.goal[0] as f64, p.goal[1] as f64, p.goal[2] as f64];
                let t = Instant::now();
                let plan = planners::plan(&scn, &cfg).expect("plan");
                times.push(1e3 * t.elapsed().as_secs_f64());
                if p.optimal > 0.0 {
                    solvable += 1;
                    if plan.status == Status::Exact {
                        ok += 1;
                        ratio.push(plan.length / p.optimal);
                    }
                }
            }
            let mean_ratio = ratio.iter().sum::<f64>() / ratio.len().max(1) as f64;
            let mut sorted = times.clone();
            let med = median(&mut sorted);
            let p95 = sorted[(sorted.len() * 95 / 100).min(sorted.len() - 1)];
            println!(
                "| {name} | {planner} | {} | {solvable} | {:.1}% | {mean_ratio:.4} | {med:.2} | {p95:.2} | n/a (known) |",
                problems.len(),
                100.0 * ok as f64 / solvable.max(1) as f64
            );
        }
        eprintln!("{name}: map {sx}x{sy}x{sz} loaded in {load_s:.2} s");
    }
}
