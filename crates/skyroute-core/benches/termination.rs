//! Termination matrix (issue 16; OMPL's termination tests): every planner, and the
//! hybrid flying unknown, on every hard world of `tests/hard_worlds`, at `deadline_s`
//! 0.01 and 0.05, repeated. Every call must return (a plan with a status, or a typed
//! error) within `deadline * 1.1 + SLACK`. Prints each overrun, the worst ratio and the
//! counts; exits non-zero on an overrun.
//!
//! `cargo bench -p skyroute-core --bench termination` (release build). Options after
//! `--`: `--reps N` (default 2), `--scale S` (default 1.0), `--slack-ms MS` (default 2),
//! `--world NAME` and `--planner NAME` (run only that world or planner, to profile one
//! case).
//!
//! SLACK: an absolute allowance for the scheduler. A run is one thread on a machine whose
//! other cores are busy; a time slice of a Linux CFS scheduler under load is a few
//! milliseconds (`sched_min_granularity` 0.75-3 ms), so a run can lose up to one slice
//! after its last deadline check through no fault of its own. 2 ms is one such slice;
//! the ratio printed is the strict one (elapsed / deadline), without the slack. Each
//! overrun also prints how long the run waited on a run queue (runnable, not running;
//! `/proc/thread-self/schedstat`), and the summary counts the overruns that remain with
//! that wait taken off: those are the code's, the others the scheduler's.

#[path = "../tests/hard_worlds/mod.rs"]
mod hard_worlds;

use skyroute_core::planners;
use skyroute_core::scenario::PlannerConfig;
use std::time::Instant;

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Nanoseconds this thread has waited on a run queue, runnable but not running
/// (`/proc/thread-self/schedstat`, second field): the part of a run's wall time the
/// scheduler gave to other work.
fn run_delay_ns() -> Option<u64> {
    let t = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    t.split_whitespace().nth(1)?.parse().ok()
}

/// The 1-minute load average (`/proc/loadavg`), for the record beside a measurement.
fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|t| t.split_whitespace().next().map(str::to_string))
        .unwrap_or_else(|| "?".into())
}

/// The value of a string option, if given.
fn arg_str(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned()
}

fn main() {
    let only_world = arg_str("--world");
    let only_planner = arg_str("--planner");
    let reps = arg("--reps", 2.0) as usize;
    let scale = arg("--scale", 1.0);
    let slack = arg("--slack-ms", 2.0) * 1e-3;
    let deadlines = [0.01, 0.05];
    let (mut runs, mut overruns, mut errors, mut on_cpu) = (0usize, 0usize, 0usize, 0usize);
    let mut worst = (0.0f64, String::new());
    let mut statuses = std::collections::BTreeMap::<String, usize>::new();
    let mut slowest: Vec<(f64, String)> = Vec::new();
    for &name in hard_worlds::WORLDS {
        if only_world.as_deref().is_some_and(|w| w != name) {
            continue;
        }
        let t = Instant::now();
        let base = hard_worlds::world(name, scale);
        println!("{name}: {} obstacles, loaded in {:.2} s", base.world.obstacles.len(), t.elapsed().as_secs_f64());
        for &(planner, sensor) in hard_worlds::PLANNERS {
            if only_planner.as_deref().is_some_and(|p| p != planner) {
                continue;
            }
            let mut scn = base.clone();
            scn.uav.sensor_range = sensor;
            for &d in &deadlines {
                for _ in 0..reps {
                    let mut cfg = PlannerConfig::named(planner);
                    cfg.deadline_s = Some(d);
                    let mut stages = planners::StageTimes::default();
                    let w0 = run_delay_ns();
                    let t0 = Instant::now();
                    let r = planners::plan_timed(&scn, &cfg, Some(&mut stages));
                    let el = t0.elapsed().as_secs_f64();
                    let wait = match (w0, run_delay_ns()) {
                        (Some(a), Some(b)) => b.saturating_sub(a) as f64 * 1e-9,
                        _ => 0.0,
                    };
                    runs += 1;
                    let label =
                        format!("{name} {planner}{} deadline {d}", if sensor.is_some() { "+sensor" } else { "" });
                    let what = match &r {
                        Ok(p) => p.status.as_str().to_string(),
                        Err(e) => {
                            errors += 1;
                            format!("error: {e}")
                        }
                    };
                    *statuses.entry(what.split(':').next().unwrap_or("").to_string()).or_default() += 1;
                    let ratio = el / d;
                    slowest.push((
                        ratio,
                        format!(
                            "{label}: {:.1} ms -> {what} [checks {:.1} ms, planner {:.1} ms, post {:.1} ms]",
                            el * 1e3,
                            stages.checks_s * 1e3,
                            stages.planner_s * 1e3,
                            stages.post_s * 1e3
                        ),
                    ));
                    if ratio > worst.0 {
                        worst = (ratio, label.clone());
                    }
                    if el > 1.1 * d + slack {
                        overruns += 1;
                        if el - wait > 1.1 * d + slack {
                            on_cpu += 1;
                        }
                        let stage = r
                            .as_ref()
                            .ok()
                            .and_then(|p| p.events.iter().rev().find(|e| e.kind == "timeout"))
                            .and_then(|e| e.detail.clone())
                            .unwrap_or_default();
                        println!(
                            "  OVERRUN {label}: {:.1} ms ({ratio:.2}x) -> {what} {stage} [checks {:.1} ms, planner {:.1} ms, post {:.1} ms; waited for the CPU {:.1} ms; load {}]",
                            el * 1e3,
                            stages.checks_s * 1e3,
                            stages.planner_s * 1e3,
                            stages.post_s * 1e3,
                            wait * 1e3,
                            load_average()
                        );
                    }
                }
            }
        }
    }
    println!(
        "{runs} runs, {overruns} overruns beyond deadline * 1.1 + {:.1} ms, worst ratio {:.3} ({}), {errors} errors",
        slack * 1e3,
        worst.0,
        worst.1
    );
    println!(
        "{on_cpu} of the {overruns} overruns remain once the time spent waiting for the CPU (runnable, \
         not running: /proc/thread-self/schedstat) is taken off"
    );
    println!("outcomes: {statuses:?}");
    slowest.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!("the slowest runs (elapsed / deadline, where the time went):");
    for (r, line) in slowest.iter().take(8) {
        println!("  {r:.3}x {line}");
    }
    println!("load average (1 min) at the end: {}", load_average());
    if overruns > 0 {
        std::process::exit(1);
    }
}
