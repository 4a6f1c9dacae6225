//! Termination (issue 16, OMPL's termination tests), the fast slice: every planner on a
//! few hard worlds at deadlines of 10 ms and 50 ms returns a plan with a status. The
//! timing bound here is generous (debug build, a shared machine); the strict
//! `deadline + 10 %` is measured over the full matrix by
//! `cargo bench -p skyroute-core --bench termination`.

mod hard_worlds;

use skyroute_core::planners;
use skyroute_core::scenario::PlannerConfig;
use std::time::Instant;

/// Slack of the debug-build slice: unoptimised code is 10-50 times slower between two
/// deadline checks, and the test threads share two cores with other work.
const SLACK_S: f64 = 1.5;

#[test]
fn every_planner_returns_a_status_by_its_deadline() {
    for name in ["maze2d", "cylinder_copies", "walled_goal3d", "circles20k"] {
        let base = hard_worlds::world(name, 0.1);
        for &(planner, sensor) in hard_worlds::PLANNERS {
            let mut scn = base.clone();
            scn.uav.sensor_range = sensor;
            for d in [0.01, 0.05] {
                let mut cfg = PlannerConfig::named(planner);
                cfg.deadline_s = Some(d);
                let t = Instant::now();
                let plan = planners::plan(&scn, &cfg).unwrap_or_else(|e| panic!("{name} {planner}: {e}"));
                let el = t.elapsed().as_secs_f64();
                assert!(el < d + SLACK_S, "{name} {planner} {sensor:?} at {d}: {el:.3} s ({:?})", plan.status);
            }
        }
    }
}

#[test]
fn a_stopped_stage_says_which() {
    // A grid this size cannot be rasterised in a millisecond in a debug build.
    let scn = hard_worlds::world("big2d", 1.0);
    let mut cfg = PlannerConfig::named("astar");
    cfg.deadline_s = Some(1e-3);
    // The dense grid (`auto` would not rasterise a world this large).
    cfg.params.insert("grid".into(), skyroute_core::params::ParamValue::Str("dense".into()));
    let plan = planners::plan(&scn, &cfg).unwrap();
    assert_eq!(plan.status.as_str(), "timeout");
    let e = plan.events.iter().find(|e| e.kind == "timeout").expect("a timeout event");
    assert!(e.detail.as_deref().unwrap_or("").contains("passed while"), "{e:?}");
}

/// OMPL's always-failing validity checker: worlds where every state but the endpoints'
/// pockets is invalid (a walled-in start, boxes covering the world, a map fully blocked,
/// 2D and 3D). Every planner returns a status that has not arrived, by its deadline and
/// without one (a complete search of the pocket, a potential field's step budget).
#[test]
fn an_always_invalid_world_ends_with_a_status() {
    for &name in hard_worlds::BLOCKED {
        let base = hard_worlds::world(name, 0.1);
        for &(planner, sensor) in hard_worlds::PLANNERS {
            let mut scn = base.clone();
            scn.uav.sensor_range = sensor;
            for d in [Some(0.01), Some(0.05), None] {
                let mut cfg = PlannerConfig::named(planner);
                cfg.deadline_s = d;
                let t = Instant::now();
                let plan = planners::plan(&scn, &cfg).unwrap_or_else(|e| panic!("{name} {planner}: {e}"));
                let el = t.elapsed().as_secs_f64();
                let label = format!("{name} {planner} {sensor:?} at {d:?}");
                assert!(el < d.unwrap_or(20.0) + SLACK_S, "{label}: {el:.3} s ({:?})", plan.status);
                assert!(
                    !matches!(plan.status.as_str(), "exact" | "approximate" | "collision"),
                    "{label}: {:?}",
                    plan.status
                );
            }
        }
    }
}

/// After the deadline a partial plan gets no obstacle set and no clearance statistic
/// (`None`, an event `post_skipped` says so); a plan that claims to have arrived is still
/// verified, and one whose verification cannot fit the grace is `timeout`, never `exact`.
#[test]
fn post_processing_after_the_deadline_does_what_the_plan_needs() {
    use skyroute_core::plan::{Plan, Status};
    use skyroute_core::planners::post::{self, PostOptions};
    use skyroute_core::termination::Deadline;
    let scn = hard_worlds::world("circles20k", 0.1);
    let opts = PostOptions { shortcut: true, smooth: false, smooth_corner_m: 2.0, waypoint_tolerance: 0.5 };
    let passed = Deadline::from_secs(Some(1e-9));
    std::thread::sleep(std::time::Duration::from_millis(2));
    let s = scn.start;
    let path = vec![s, [s[0] + 0.3, s[1] + 0.3, s[2]]];
    let mut partial = Plan::new("astar", 2, Status::Timeout);
    partial.path.points = path.clone();
    let p = post::finish_within(&scn, partial.clone(), &opts, &passed);
    assert_eq!(p.status, Status::Timeout);
    assert_eq!(p.stats.min_clearance_m, None);
    assert!(p.events.iter().any(|e| e.kind == "post_skipped"), "{:?}", p.events);
    assert_eq!(p.waypoints.points, path);
    // Without a deadline the same plan gets its statistic.
    let q = post::finish_within(&scn, partial, &opts, &Deadline::never());
    assert!(q.stats.min_clearance_m.is_some());
    // An exact plan past its deadline (a grace of 5 % of 1 ns): not verified, so timeout.
    let mut exact = Plan::new("astar", 2, Status::Exact);
    exact.path.points = path;
    let p = post::finish_within(&scn, exact.clone(), &opts, &passed);
    assert_eq!(p.status, Status::Timeout);
    let e = p.events.iter().find(|e| e.kind == "timeout").expect("a timeout event");
    assert!(e.detail.as_deref().unwrap_or("").contains("not verified"), "{e:?}");
    // In time it is verified and stays exact.
    let q = post::finish_within(&scn, exact, &opts, &Deadline::from_secs(Some(60.0)));
    assert_eq!(q.status, Status::Exact);
}
