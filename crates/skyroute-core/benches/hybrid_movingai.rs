//! The hybrid on the MovingAI 3D (Warframe) maps: a seeded sample of problems per map,
//! flown by a point UAV, in a known environment and in an unknown one (the UAV starts
//! knowing nothing of the map and senses by ray casting within `range` metres). Reports
//! success over the solvable problems, path length relative to the file's optimal
//! length, time (median, p95), and for the hybrid the median time spent in A* (known
//! grid built, searches and replans) apart, over all flights and over the flights that
//! searched at all, and the median time spent sensing (ray casting), side by side with
//! grid A* on the full map. Length / optimal is the mean over the successes.
//! Failures are listed by status on stderr. Grid A*'s paths stay on the map's lattice, so
//! each of its lengths is asserted to be no shorter than the published optimum (within the
//! file's printed precision); the hybrid flies any-angle and is only reported.
//!
//! `cargo bench -p skyroute-core --bench hybrid_movingai [-- N [range=R] [only=PLANNER] [unknown] [verbose] MAP...]`
//! (default: 500 problems of Simple and Complex, sensor range 10 m, both planners; A1,
//! 896 x 390 x 255 voxels, on request: `only=hybrid` skips grid A*, which rasterises the
//! whole map for every problem).

use rand::seq::SliceRandom;
use rand::SeedableRng;
use skyroute_core::movingai::load_scenarios;
use skyroute_core::plan::Status;
use skyroute_core::planners;
use skyroute_core::scenario::{PlannerConfig, Scenario};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

#[path = "../tests/common/data.rs"]
mod data;

fn dir() -> PathBuf {
    data::movingai("3d")
}

/// The `q`-quantile (nearest rank) of `v`, sorted in place.
fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[((v.len() as f64 * q) as usize).min(v.len() - 1)]
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let range: f64 =
        args.iter().find_map(|a| a.strip_prefix("range=")).map_or(10.0, |r| r.parse().expect("range=R metres"));
    if args.iter().any(|a| a == "sense_probe") {
        sense_probe(range);
        return;
    }
    let only: Option<&str> = args.iter().find_map(|a| a.strip_prefix("only="));
    // `verbose`: one line per flight on stderr (time, A*, sensing, steps, status).
    let verbose = args.iter().any(|a| a == "verbose");
    // `unknown`: only the flights in the unknown environment.
    let unknown_only = args.iter().any(|a| a == "unknown");
    let pos: Vec<&String> = args.iter().filter(|a| !a.contains('=') && *a != "verbose" && *a != "unknown").collect();
    let n: usize = pos.first().and_then(|a| a.parse().ok()).unwrap_or(500);
    let maps: Vec<String> = if pos.len() > 1 {
        pos[1..].iter().map(|s| s.to_string()).collect()
    } else {
        vec!["Simple".into(), "Complex".into()]
    };
    println!(
        "| map | planner | environment | problems | solvable | success (solvable) | length / optimal | median ms | p95 ms | median A* ms | median A* ms, flights that searched (n) | median sensing ms |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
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
        // The distance field the known flights use, computed once for the map (cached).
        // Not for the unknown flights alone: they never use it. The map's block occupancy
        // (the voxel distance queries' index) is cached with the map the same way.
        if let Some(m) = &base.world.map {
            if !unknown_only {
                m.distance_field();
            }
            m.block_occupancy();
        }
        let load_s = t0.elapsed().as_secs_f64();
        let cached = if unknown_only { "its block occupancy" } else { "its distance field and block occupancy" };
        for (planner, sensor) in [("astar", None), ("hybrid", None), ("hybrid", Some(range))] {
            if only.is_some_and(|o| o != planner) || (unknown_only && sensor.is_none()) {
                continue;
            }
            let cfg = PlannerConfig::named(planner);
            let (mut solvable, mut ok, mut ratio, mut times, mut astar_ms) = (0usize, 0usize, vec![], vec![], vec![]);
            let (mut astar_searched_ms, mut sense_ms) = (vec![], vec![]);
            let mut failures: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
            for (k, p) in problems.iter().enumerate() {
                let mut scn = base.clone();
                scn.start = [p.start[0] as f64, p.start[1] as f64, p.start[2] as f64];
                scn.goal = [p.goal[0] as f64, p.goal[1] as f64, p.goal[2] as f64];
                scn.uav.sensor_range = sensor;
                let t = Instant::now();
                let plan = planners::plan(&scn, &cfg).expect("plan");
                times.push(1e3 * t.elapsed().as_secs_f64());
                let s = plan.stats.search_time_s;
                astar_ms.push(1e3 * s);
                if plan.stats.searches > 0 {
                    astar_searched_ms.push(1e3 * s);
                }
                sense_ms.push(1e3 * plan.stats.sense_time_s);
                if verbose {
                    eprintln!(
                        "{name} {planner} {sensor:?} #{k}: {:.2} ms, A* {:.2} ms ({} searches, grid {:.2} ms), sensing {:.2} ms, {} steps, {} expansions, {}",
                        times.last().copied().unwrap_or(0.0),
                        1e3 * s,
                        plan.stats.searches,
                        1e3 * plan.stats.grid_build_time_s,
                        1e3 * plan.stats.sense_time_s,
                        plan.stats.steps,
                        plan.stats.expansions,
                        plan.status.as_str()
                    );
                }
                if p.optimal > 0.0 {
                    solvable += 1;
                    if plan.status == Status::Exact {
                        ok += 1;
                        ratio.push(plan.length / p.optimal);
                        let tol = 0.5 * p.optimal_precision + 1e-9 * p.optimal;
                        assert!(
                            planner != "astar" || plan.length >= p.optimal - tol,
                            "{name} #{k}: grid A* length {} is shorter than the published optimum {}",
                            plan.length,
                            p.optimal
                        );
                    } else {
                        failures.entry(plan.status.as_str()).or_default().push(k);
                    }
                }
            }
            let mean_ratio = ratio.iter().sum::<f64>() / ratio.len().max(1) as f64;
            let med = quantile(&mut times, 0.5);
            let p95 = quantile(&mut times, 0.95);
            let env = match sensor {
                None => "known".to_string(),
                Some(r) => format!("unknown, {r} m"),
            };
            let (a, a_searched, sensing) = if planner == "hybrid" {
                let searched = astar_searched_ms.len();
                (
                    format!("{:.2}", quantile(&mut astar_ms, 0.5)),
                    format!("{:.2} ({searched})", quantile(&mut astar_searched_ms, 0.5)),
                    if sensor.is_some() { format!("{:.2}", quantile(&mut sense_ms, 0.5)) } else { "-".into() },
                )
            } else {
                ("(all)".into(), "-".into(), "-".into())
            };
            println!(
                "| {name} | {planner} | {env} | {} | {solvable} | {:.1}% | {mean_ratio:.4} | {med:.2} | {p95:.2} | {a} | {a_searched} | {sensing} |",
                problems.len(),
                100.0 * ok as f64 / solvable.max(1) as f64
            );
            for (status, ks) in &failures {
                eprintln!("{name} {planner} {env}: {} x {status}: problems {:?}", ks.len(), &ks[..ks.len().min(20)]);
            }
        }
        eprintln!("{name}: map {sx}x{sy}x{sz} loaded (and {cached}) in {load_s:.2} s");
    }
}

/// Fixed work for the ray caster alone: one sensing (range `range`) from each of 400
/// free cells of Complex, fresh knowledge each time; prints the best of 5 rounds per
/// sensing. `cargo bench -p skyroute-core --bench hybrid_movingai -- sense_probe`
fn sense_probe(range: f64) {
    use skyroute_core::sensing::KnownGrid;
    let grid = skyroute_core::movingai::load_map(&dir().join("Complex.3dmap")).expect("map");
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let mut at = Vec::new();
    while at.len() < 400 {
        use rand::Rng;
        let c = [0, 1, 2].map(|k| rng.random_range(0..grid.size[k]));
        if !grid.blocked[grid.index(c)] {
            at.push(grid.point(c));
        }
    }
    let mut best = f64::INFINITY;
    let mut found = 0;
    for _ in 0..5 {
        let mut k = KnownGrid::new(&grid);
        let t = Instant::now();
        found = 0;
        for &p in &at {
            found += k.sense(&grid, p, range).len();
        }
        best = best.min(t.elapsed().as_secs_f64() / at.len() as f64);
    }
    println!("sense_probe: {:.1} us per sensing (range {range} m, {found} blocked voxels found)", 1e6 * best);
}
