//! The growth sweep of the sparse lattice in the core alone (issue 11, `docs/scale.md`):
//! corner to corner over cities of 50 buildings per km² (the benchmark city of
//! `python -m skyroute.bench.city_bench`), world edge 1, 2, 5, 10, 20 and 50 km,
//! `theta_star` on the 5 m sparse lattice. Per edge: the plan time, the search time, the
//! expansions and the planning's peak memory: the resident high-water mark reset
//! (`/proc/self/clear_refs`) after the scenario is built, so it counts the indices, the
//! search and the final verification, not the city itself nor the Python objects the
//! binding returns. `cargo bench -p skyroute-core --bench city_scale -- [edge_km ...]`;
//! prints a table and one JSON line per edge.

use skyroute_core::params::ParamValue;
use skyroute_core::planners;
use skyroute_core::scenario::{PlannerConfig, Scenario};
use std::time::Instant;

fn status_kb(key: &str) -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() {
    let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let edges = if args.is_empty() { vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0] } else { args };
    println!("| edge | buildings | status | plan | search | expansions | planning peak memory | length |");
    println!("|---|---|---|---|---|---|---|---|");
    for e in edges {
        let edge = e * 1000.0;
        let count = (50.0 * e * e) as usize;
        let text = format!(
            "[world]\nbounds = [[0, {edge}], [0, {edge}], [0, 300]]\nresolution = 5\n\
             [world.random]\nkind = \"city\"\nseed = 1\ncount = {count}\nfootprint = [10, 40]\n\
             height = [10, 120]\nkeep_clear = 5\n[uav]\nradius = 1.0\nmargin = 0.5\n\
             [constraints]\nh_min = 10\nh_max = 150\n[mission]\nstart = [5, 5, 20]\n\
             goal = [{g}, {g}, 30]\n",
            g = edge - 5.0
        );
        let scn = Scenario::from_toml_str(&text, None).expect("scenario");
        // Reset the high-water mark to the current resident set (Linux 4.0 and later).
        let reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();
        let base = status_kb("VmRSS:").unwrap_or(0.0);
        let t = Instant::now();
        let mut cfg = PlannerConfig::named("theta_star");
        cfg.params.insert("grid".into(), ParamValue::Str("sparse".into()));
        let plan = planners::plan(&scn, &cfg).expect("plan");
        let el = t.elapsed().as_secs_f64();
        let peak = if reset { status_kb("VmHWM:").map(|h| (h - base) / 1e3) } else { None };
        let peak_s = peak.map_or("-".into(), |m| format!("{m:.1} MB"));
        println!(
            "| {e} km | {count} | {} | {el:.3} s | {:.3} s | {} | {peak_s} | {:.1} m |",
            plan.status.as_str(),
            plan.stats.search_time_s,
            plan.stats.expansions,
            plan.length
        );
        println!(
            "{{\"edge_km\": {e}, \"count\": {count}, \"status\": \"{}\", \"core_s\": {el}, \"search_s\": {}, \
             \"expansions\": {}, \"plan_mb\": {}, \"length\": {}}}",
            plan.status.as_str(),
            plan.stats.search_time_s,
            plan.stats.expansions,
            peak.map_or("null".into(), |m| m.to_string()),
            plan.length
        );
    }
}
