//! The hybrid APF + A* planner (apf.md sections 5 and 6): the trap gallery in known and
//! unknown environments, the escape bookkeeping, infeasibility, budgets and bad input.

use skyroute_core::error::Error;
use skyroute_core::geom::P3;
use skyroute_core::params::ParamValue;
use skyroute_core::plan::{Plan, Source, Status};
use skyroute_core::planners::{self, apf::ObstacleSet};
use skyroute_core::scenario::{PlannerConfig, Scenario};
use std::path::Path;

fn load(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name)).unwrap()
}

fn cfg(params: &[(&str, ParamValue)]) -> PlannerConfig {
    let mut c = PlannerConfig::named("hybrid");
    for (k, v) in params {
        c.params.insert(k.to_string(), v.clone());
    }
    c
}

fn hybrid(scn: &Scenario) -> Plan {
    planners::plan(scn, &cfg(&[])).unwrap()
}

fn with_sensor(mut scn: Scenario, range: f64) -> Scenario {
    scn.uav.sensor_range = Some(range);
    scn
}

/// The smallest clearance of a path against the true world, beyond the inflation.
fn clearance(scn: &Scenario, path: &[P3]) -> f64 {
    let obs = ObstacleSet::from_world(&scn.world, scn.uav.inflation()).unwrap();
    skyroute_core::planners::apf::path_min_clearance(&obs, path)
}

const GALLERY: &[&str] = &[
    "traps/u_trap.toml",
    "traps/collinear.toml",
    "traps/goal_near_obstacle.toml",
    "traps/narrow_gap.toml",
    "traps/u_trap_3d.toml",
    "traps/collinear_3d.toml",
    "traps/goal_near_obstacle_3d.toml",
    "traps/narrow_gap_3d.toml",
];

#[test]
fn the_hybrid_succeeds_on_every_trap_known_and_unknown() {
    for name in GALLERY {
        for sensor in [None, Some(15.0)] {
            let mut scn = load(name);
            scn.uav.sensor_range = sensor;
            let p = hybrid(&scn);
            assert_eq!(p.status, Status::Exact, "{name} sensor {sensor:?}: {:?}", p.events);
            assert_eq!(p.path.points.first(), Some(&scn.start));
            assert_eq!(p.path.points.last(), Some(&scn.goal));
            assert_eq!(p.source.len(), p.path.points.len());
            let c = clearance(&scn, &p.path.points);
            assert!(c >= -1e-9, "{name} sensor {sensor:?}: the path touches an obstacle (clearance {c})");
        }
    }
}

#[test]
fn the_u_trap_is_escaped_with_astar_and_recorded() {
    let scn = load("traps/u_trap.toml");
    let p = hybrid(&scn);
    assert_eq!(p.status, Status::Exact);
    assert!(p.stats.escapes >= 1);
    assert!(p.stats.expansions > 0);
    // The time in A* (grid build included) is reported apart, within the total.
    assert!(p.stats.search_time_s > 0.0 && p.stats.search_time_s <= p.stats.time_s);
    assert_eq!(p.stats.sense_time_s, 0.0); // known environment: nothing sensed
    let kinds: Vec<&str> = p.events.iter().map(|e| e.kind.as_str()).collect();
    assert!(kinds.contains(&"local_minimum"), "{kinds:?}");
    assert!(kinds.contains(&"escape_started"), "{kinds:?}");
    let trap = p.events.iter().find(|e| e.kind == "local_minimum").unwrap();
    assert!(trap.criterion.as_deref().is_some_and(|c| c.starts_with('C')));
    assert!(p.source.contains(&Source::Astar) && p.source.contains(&Source::Apf));
    // The classic field alone stays trapped where the hybrid gets out.
    let classic = planners::plan(&scn, &PlannerConfig::named("apf_classic")).unwrap();
    assert_eq!(classic.status, Status::LocalMinimum);
}

#[test]
fn max_escapes_zero_follows_astar_to_the_goal_at_the_first_trap() {
    let scn = load("traps/u_trap.toml");
    let p = planners::plan(&scn, &cfg(&[("max_escapes", ParamValue::Int(0))])).unwrap();
    assert_eq!(p.status, Status::Exact);
    assert_eq!(p.stats.escapes, 1);
    // After the first trap every vertex is A*'s.
    let first_astar = p.source.iter().position(|s| *s == Source::Astar).unwrap();
    assert!(p.source[first_astar..].iter().all(|s| *s == Source::Astar));
    assert!(!p.events.iter().any(|e| e.kind == "escape_ended"));
}

#[test]
fn unknown_environments_sense_as_they_fly() {
    let scn = with_sensor(load("traps/u_trap.toml"), 15.0);
    let p = hybrid(&scn);
    assert_eq!(p.status, Status::Exact);
    assert!(p.stats.sense_time_s > 0.0 && p.stats.sense_time_s <= p.stats.time_s);
    let sensed = p.events.iter().filter(|e| e.kind == "sensed_obstacle").count();
    assert_eq!(sensed, scn.world.obstacles.len(), "every wall of the U is seen on the way");
    // The walls are sensed on the way in, before the field is trapped at the U's bottom.
    let first_sensed = p.events.iter().find(|e| e.kind == "sensed_obstacle").unwrap().step;
    let first_trap = p.events.iter().find(|e| e.kind == "local_minimum").unwrap().step;
    assert!(first_sensed < first_trap, "sensed at step {first_sensed}, trapped at {first_trap}");
    // Sensing is range-limited: nothing is known at the start, 15.3 m from the nearest wall.
    assert!(!p.events.iter().any(|e| e.kind == "sensed_obstacle" && e.position == Some(scn.start)));
}

#[test]
fn a_newly_sensed_obstacle_on_the_astar_path_triggers_a_replan() {
    // A U trap, and a wall beyond it that the A* escape (followed to the goal:
    // max_escapes = 0) runs into: sensed only 4 m ahead, it blocks the rest of the A*
    // path, and the UAV replans round its free end.
    let scn = Scenario::from_toml_str(
        r#"
        [world]
        bounds = [[0, 60], [0, 50]]
        obstacles = [
            { kind = "box", min = [28, 15], max = [30, 35] },
            { kind = "box", min = [18, 15], max = [28, 17] },
            { kind = "box", min = [18, 33], max = [28, 35] },
            { kind = "box", min = [40, 0], max = [42, 44] },
        ]
        [uav]
        sensor_range = 4
        [mission]
        start = [5, 25]
        goal = [55, 25]
        [planner]
        name = "hybrid"
        params = { rho0 = 3.0, max_escapes = 0 }
        "#,
        None,
    )
    .unwrap();
    let p = planners::plan(&scn, &scn.planner).unwrap();
    assert_eq!(p.status, Status::Exact, "{:?}", p.events);
    assert!(p.stats.replans >= 1, "{:?}", p.events.iter().map(|e| &e.kind).collect::<Vec<_>>());
    // The flight record: each replan lists the obstacles known then; the last one knows
    // the wall (3).
    let replan = p.events.iter().rev().find(|e| e.kind == "replan").unwrap();
    assert!(replan.obstacles.as_ref().is_some_and(|o| o.contains(&3)), "{replan:?}");
    assert!(clearance(&scn, &p.path.points) >= -1e-9);
}

#[test]
fn a_walled_off_goal_is_infeasible() {
    let scn = Scenario::from_toml_str(
        r#"
        [world]
        bounds = [[0, 40], [0, 30]]
        obstacles = [{ kind = "box", min = [20, 0], max = [22, 30] }]
        [mission]
        start = [5, 15]
        goal = [35, 15]
        "#,
        None,
    )
    .unwrap();
    for sensor in [None, Some(10.0)] {
        let mut s = scn.clone();
        s.uav.sensor_range = sensor;
        let p = hybrid(&s);
        assert_eq!(p.status, Status::Infeasible, "sensor {sensor:?}");
        assert!(p.events.iter().any(|e| e.kind == "infeasible"));
        assert!(clearance(&s, &p.path.points) >= -1e-9);
    }
}

#[test]
fn budgets_are_honoured() {
    let scn = load("traps/u_trap.toml");
    let mut c = cfg(&[]);
    c.max_steps = Some(30);
    let p = planners::plan(&scn, &c).unwrap();
    assert_eq!(p.status, Status::Timeout);
    assert!(p.stats.steps <= 30);
    let mut c = cfg(&[]);
    c.max_expansions = Some(3);
    let p = planners::plan(&scn, &c).unwrap();
    assert_eq!(p.status, Status::Timeout, "{:?}", p.events);
}

#[test]
fn bad_input_is_named() {
    let scn = load("traps/u_trap.toml");
    let e = planners::plan(&scn, &cfg(&[("max_escapes", ParamValue::Int(-1))])).unwrap_err();
    assert_eq!(e.field(), "planner.params.max_escapes", "{e}");
    let e = planners::plan(&scn, &cfg(&[("d_exit", ParamValue::Float(0.0))])).unwrap_err();
    assert_eq!(e.field(), "planner.params.d_exit", "{e}");
    let e = planners::plan(&scn, &cfg(&[("apf", ParamValue::Str("rrt".into()))])).unwrap_err();
    assert_eq!(e.field(), "planner.params.apf", "{e}");
    let e = planners::plan(&scn, &cfg(&[("stepp", ParamValue::Float(0.5))])).unwrap_err();
    assert_eq!(e.field(), "planner.params.stepp", "{e}");
    // A start inside an obstacle not yet sensed is still an error: checked against the truth.
    let mut s = with_sensor(load("traps/u_trap.toml"), 5.0);
    s.start = [29.0, 25.0, 0.0];
    assert!(matches!(planners::plan(&s, &cfg(&[])), Err(Error::BadEndpoint { .. })));
}

#[test]
fn paper_scenarios_are_flown_without_collision() {
    for name in ["paper-2d.toml", "paper-3d.toml"] {
        for sensor in [None, Some(15.0)] {
            let scn = with_sensor(load(name), 15.0);
            let mut scn = scn;
            scn.uav.sensor_range = sensor;
            let p = hybrid(&scn);
            assert_eq!(p.status, Status::Exact, "{name} {sensor:?}");
            assert!(clearance(&scn, &p.path.points) >= -1e-9, "{name} {sensor:?}");
        }
    }
}
