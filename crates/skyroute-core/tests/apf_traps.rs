//! The potential-field planners on the trap gallery (scenarios/traps, paper Fig. 2) and
//! on the paper's scenarios: who fails by detection, who reaches the goal, golden step
//! counts, budgets, bad parameters, and that no path ever touches an inflated obstacle.

use skyroute_core::error::Error;
use skyroute_core::geom::{dist, polyline_length, P3};
use skyroute_core::params::ParamValue;
use skyroute_core::plan::{Plan, Source, Status};
use skyroute_core::planners;
use skyroute_core::scenario::{PlannerConfig, Scenario};
use std::path::Path;

const APF: [&str; 3] = ["apf_classic", "apf_improved", "apf3d_planes"];

const GALLERY: [&str; 8] = [
    "traps/u_trap",
    "traps/collinear",
    "traps/goal_near_obstacle",
    "traps/narrow_gap",
    "traps/u_trap_3d",
    "traps/collinear_3d",
    "traps/goal_near_obstacle_3d",
    "traps/narrow_gap_3d",
];

fn load(name: &str) -> Scenario {
    let p = format!("{}/../../scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scenario::load(Path::new(&p)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn cfg(planner: &str, params: &[(&str, ParamValue)]) -> PlannerConfig {
    let mut c = PlannerConfig::named(planner);
    for (k, v) in params {
        c.params.insert((*k).into(), v.clone());
    }
    c
}

fn run(scn: &Scenario, planner: &str) -> Plan {
    planners::plan(scn, &cfg(planner, &[])).unwrap_or_else(|e| panic!("{} / {planner}: {e}", scn.name))
}

fn criterion(p: &Plan) -> Option<&str> {
    p.events.iter().find(|e| e.kind == "local_minimum").and_then(|e| e.criterion.as_deref())
}

/// Smallest clearance beyond the inflation along the path, from the world's own
/// `clearance` (independent of the planners' obstacle view), every vertex and every
/// segment sampled at 1 cm.
fn min_clearance(scn: &Scenario, path: &[P3]) -> f64 {
    let infl = scn.uav.inflation();
    let mut worst = f64::INFINITY;
    for w in path.windows(2) {
        let n = ((dist(w[0], w[1]) / 0.01).ceil() as usize).max(1);
        for i in 0..=n {
            let t = i as f64 / n as f64;
            let p = [
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
                w[0][2] + t * (w[1][2] - w[0][2]),
            ];
            worst = worst.min(scn.world.clearance(p) - infl);
        }
    }
    worst
}

#[test]
fn the_gallery_parses_with_the_right_dimension() {
    for name in GALLERY {
        let scn = load(name);
        let want = if name.ends_with("_3d") { 3 } else { 2 };
        assert_eq!(scn.world.dim, want, "{name}");
        assert!(!scn.world.obstacles.is_empty(), "{name}");
        assert_eq!(scn.name, name.trim_start_matches("traps/"));
    }
}

#[test]
fn classic_apf_detects_the_u_trap_and_the_collinear_deadlock() {
    for name in ["traps/u_trap", "traps/collinear", "traps/u_trap_3d", "traps/collinear_3d"] {
        let scn = load(name);
        let p = run(&scn, "apf_classic");
        assert_eq!(p.status, Status::LocalMinimum, "{name}");
        let e = p.events.iter().find(|e| e.kind == "local_minimum").expect("a local_minimum event");
        assert!(e.criterion.is_some(), "{name}: the event names the criterion");
        assert_eq!(e.step, p.stats.steps);
        assert_eq!(e.position, p.path.points.last().copied(), "{name}: the event is where the path ends");
        // Stopped in front of the obstacle, far from the goal.
        assert!(dist(*p.path.points.last().unwrap(), scn.goal) > 10.0, "{name}");
    }
}

#[test]
fn classic_apf_cannot_reach_a_goal_beside_an_obstacle() {
    // GNRON: with Khatib's repulsion the goal inside the influence region is not a
    // minimum; the UAV hovers off it and the detector stops it.
    for name in ["traps/goal_near_obstacle", "traps/goal_near_obstacle_3d"] {
        let scn = load(name);
        let p = run(&scn, "apf_classic");
        assert_eq!(p.status, Status::LocalMinimum, "{name}");
        let end = *p.path.points.last().unwrap();
        assert!(dist(end, scn.goal) > 1.0, "{name}: ended {:.3} m from the goal", dist(end, scn.goal));
        let closest = p.path.points.iter().map(|q| dist(*q, scn.goal)).fold(f64::INFINITY, f64::min);
        assert!(closest > 0.5, "{name}: came within {closest} of the goal, above goal_tol = 0.5");
    }
}

#[test]
fn improved_apf_reaches_the_goal_on_collinear_and_goal_beside_obstacle() {
    for name in ["traps/collinear", "traps/goal_near_obstacle", "traps/collinear_3d", "traps/goal_near_obstacle_3d"] {
        let scn = load(name);
        for planner in ["apf_improved", "apf3d_planes"] {
            let p = run(&scn, planner);
            assert_eq!(p.status, Status::Exact, "{name} / {planner}");
            assert_eq!(*p.path.points.last().unwrap(), scn.goal, "{name} / {planner}: ends on the goal");
            assert!(p.events.is_empty());
        }
    }
}

#[test]
fn the_collinear_tie_break_is_the_normal_turned_plus_90_degrees() {
    // Start, obstacle and goal on y = 20, goal to the east: in front of the obstacle its
    // normal is -x, turned +90 degrees it is -y, so the UAV goes round on the south side.
    let scn = load("traps/collinear");
    let p = run(&scn, "apf_improved");
    let ymax = p.path.points.iter().map(|q| q[1]).fold(f64::NEG_INFINITY, f64::max);
    let ymin = p.path.points.iter().map(|q| q[1]).fold(f64::INFINITY, f64::min);
    assert!(ymin < 16.0 && ymax <= 20.0 + 1e-9, "went round on -y: y in [{ymin}, {ymax}]");
}

/// Golden outcomes: (scenario, planner, status, steps, criterion).
const GOLDEN: &[(&str, &str, Status, u64, Option<&str>)] = &[
    ("traps/u_trap", "apf_classic", Status::LocalMinimum, 52, Some("C4")),
    ("traps/u_trap", "apf_improved", Status::LocalMinimum, 52, Some("C4")),
    ("traps/u_trap", "apf3d_planes", Status::LocalMinimum, 52, Some("C4")),
    ("traps/collinear", "apf_classic", Status::LocalMinimum, 28, Some("C4")),
    ("traps/collinear", "apf_improved", Status::Exact, 70, None),
    ("traps/collinear", "apf3d_planes", Status::Exact, 70, None),
    ("traps/goal_near_obstacle", "apf_classic", Status::LocalMinimum, 83, Some("C4")),
    ("traps/goal_near_obstacle", "apf_improved", Status::Exact, 70, None),
    ("traps/goal_near_obstacle", "apf3d_planes", Status::Exact, 70, None),
    ("traps/narrow_gap", "apf_classic", Status::LocalMinimum, 35, Some("C4")),
    ("traps/narrow_gap", "apf_improved", Status::Exact, 59, None),
    ("traps/narrow_gap", "apf3d_planes", Status::Exact, 59, None),
    ("traps/u_trap_3d", "apf_classic", Status::LocalMinimum, 52, Some("C4")),
    ("traps/u_trap_3d", "apf_improved", Status::LocalMinimum, 52, Some("C4")),
    ("traps/u_trap_3d", "apf3d_planes", Status::LocalMinimum, 52, Some("C4")),
    ("traps/collinear_3d", "apf_classic", Status::LocalMinimum, 28, Some("C4")),
    ("traps/collinear_3d", "apf_improved", Status::Exact, 70, None),
    ("traps/collinear_3d", "apf3d_planes", Status::Exact, 70, None),
    ("traps/goal_near_obstacle_3d", "apf_classic", Status::LocalMinimum, 83, Some("C4")),
    ("traps/goal_near_obstacle_3d", "apf_improved", Status::Exact, 70, None),
    ("traps/goal_near_obstacle_3d", "apf3d_planes", Status::Exact, 70, None),
    ("traps/narrow_gap_3d", "apf_classic", Status::LocalMinimum, 35, Some("C4")),
    ("traps/narrow_gap_3d", "apf_improved", Status::Exact, 59, None),
    ("traps/narrow_gap_3d", "apf3d_planes", Status::Exact, 59, None),
    // The paper's scenarios (seed 1 and 7 of their generators). paper-2d's seed 1 puts
    // two circles 0.93 m apart (after inflation) across the line to the goal: a true
    // minimum of every field there (the same stop at step 0.02 m), the hybrid's case.
    ("paper-2d", "apf_classic", Status::LocalMinimum, 217, Some("C4")),
    ("paper-2d", "apf_improved", Status::LocalMinimum, 230, Some("C4")),
    ("paper-2d", "apf3d_planes", Status::LocalMinimum, 230, Some("C4")),
    ("paper-3d", "apf_classic", Status::Exact, 173, None),
    ("paper-3d", "apf_improved", Status::Exact, 173, None),
    ("paper-3d", "apf3d_planes", Status::Exact, 173, None),
];

#[test]
fn golden_outcomes_on_the_gallery_and_the_paper_scenarios() {
    let mut bad = vec![];
    for &(name, planner, status, steps, crit) in GOLDEN {
        let scn = load(name);
        let p = run(&scn, planner);
        let got = (p.status, p.stats.steps, criterion(&p));
        if got != (status, steps, crit) {
            bad.push(format!("{name} / {planner}: got {got:?}, want {:?}", (status, steps, crit)));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn narrow_gap_is_threaded_exactly_in_the_middle_by_the_improved_field() {
    // Symmetric gap: the Ge-Cui repulsions cancel across it and their Y_a parts push
    // through; the straight line is kept (59 steps of 0.5 m + the last 0.5 m = 30 m).
    let scn = load("traps/narrow_gap");
    let p = run(&scn, "apf_improved");
    assert!(p.path.points.iter().all(|q| (q[1] - 20.0).abs() < 1e-9));
    assert!((p.length - 30.0).abs() < 1e-9, "length {}", p.length);
    let c = run(&scn, "apf_classic");
    let end = c.path.points.last().unwrap();
    assert!(end[0] < 20.0 && (end[1] - 20.0).abs() < 1e-9, "the classic field stops in the gap's mouth: {end:?}");
}

#[test]
fn no_planner_ever_touches_an_obstacle() {
    let mut names: Vec<&str> = GALLERY.to_vec();
    names.extend(["paper-2d", "paper-3d"]);
    for name in names {
        let scn = load(name);
        for planner in APF {
            let p = run(&scn, planner);
            let c = min_clearance(&scn, &p.path.points);
            assert!(c >= -1e-9, "{name} / {planner}: clearance {c} beyond the inflation");
        }
    }
    // Also over many random worlds, where the gaps are tight.
    let mut scn = load("paper-2d");
    for seed in 1..=20 {
        scn.reseed(seed).unwrap();
        for planner in APF {
            let p = run(&scn, planner);
            let c = min_clearance(&scn, &p.path.points);
            assert!(c >= -1e-9, "paper-2d seed {seed} / {planner}: clearance {c}");
        }
    }
}

#[test]
fn plans_carry_sources_length_and_cost() {
    let scn = load("traps/goal_near_obstacle");
    let p = run(&scn, "apf_improved");
    assert_eq!(p.planner, "apf_improved");
    assert_eq!(p.source.len(), p.path.points.len());
    assert!(p.source.iter().all(|s| *s == Source::Apf));
    assert_eq!(p.path.points[0], scn.start);
    assert_eq!(p.length, polyline_length(&p.path.points));
    assert_eq!(p.cost, scn.cost.path_cost(&scn.world, &p.path.points));
    // One vertex per step, plus the start and the goal.
    assert_eq!(p.path.points.len() as u64, p.stats.steps + 2);
    let trapped = run(&scn, "apf_classic");
    assert_eq!(trapped.path.points.len() as u64, trapped.stats.steps + 1);
    let json = trapped.to_json();
    assert!(json.contains(r#""kind":"local_minimum","criterion":"C4","position":["#), "{json}");
}

#[test]
fn the_step_budget_is_criterion_c5() {
    let scn = load("paper-2d");
    for planner in APF {
        let mut c = cfg(planner, &[]);
        c.max_steps = Some(7);
        let p = planners::plan(&scn, &c).unwrap();
        assert_eq!(p.status, Status::LocalMinimum, "{planner}");
        assert_eq!(criterion(&p), Some("C5"));
        assert_eq!(p.stats.steps, 7);
        assert_eq!(p.path.points.len(), 8);
        c.max_steps = Some(0);
        let p = planners::plan(&scn, &c).unwrap();
        assert_eq!((p.status, p.stats.steps, criterion(&p)), (Status::LocalMinimum, 0, Some("C5")));
    }
}

#[test]
fn the_default_budget_is_ten_straight_lines_plus_1000() {
    // With C1..C4 switched off, the classic field oscillates in front of the collinear
    // obstacle until C5: 10 * 30 m / 0.5 m + 1000 = 1600 steps.
    let scn = load("traps/collinear");
    let off = [
        ("trap_delta", ParamValue::Float(0.0)),
        ("trap_eps_g", ParamValue::Float(-1e9)),
        ("trap_eps_f", ParamValue::Float(0.0)),
        ("osc_cos", ParamValue::Float(-1.0)),
    ];
    let p = planners::plan(&scn, &cfg("apf_classic", &off)).unwrap();
    assert_eq!((p.status, p.stats.steps, criterion(&p)), (Status::LocalMinimum, 1600, Some("C5")));
}

#[test]
fn the_deadline_gives_timeout() {
    // A 1 mm step on the 120 m map would take ~150000 steps; 1 ms is not enough.
    let scn = load("paper-2d");
    for planner in APF {
        let mut c = cfg(planner, &[("step", ParamValue::Float(0.001))]);
        c.deadline_s = Some(1e-3);
        let p = planners::plan(&scn, &c).unwrap();
        assert_eq!(p.status, Status::Timeout, "{planner}");
        assert!(p.events.iter().any(|e| e.kind == "timeout"));
        assert!(p.stats.steps > 0 && p.stats.steps < 150_000, "{planner}: {} steps", p.stats.steps);
        assert!(p.stats.time_s < 0.5, "{planner}: {} s", p.stats.time_s);
        assert_eq!(p.path.points.len() as u64, p.stats.steps + 1);
    }
}

#[test]
fn bad_parameters_are_named_errors() {
    let scn = load("traps/collinear");
    let f = ParamValue::Float;
    let cases: &[(&str, &str, ParamValue)] = &[
        ("apf_classic", "step", f(0.0)),
        ("apf_improved", "step", f(-0.5)),
        ("apf3d_planes", "step", f(f64::NAN)),
        ("apf_classic", "step", f(f64::INFINITY)),
        ("apf_classic", "rho0", f(0.0)),
        ("apf_improved", "rho0", f(-1.0)),
        ("apf_classic", "k", f(0.0)),
        ("apf_classic", "eta", f(-2.0)),
        ("apf_classic", "d_star", f(0.0)),
        ("apf_improved", "eta", f(0.0)),
        ("apf_improved", "k", f(f64::NAN)),
        ("apf_improved", "goal_tol", f(0.2)),
        ("apf_improved", "kappa", f(1.5)),
        ("apf_improved", "rho_near", f(6.0)),
        ("apf_improved", "direction_rule", ParamValue::Str("y_axis".into())),
        ("apf_improved", "n", f(-1.0)),
        ("apf3d_planes", "k1", f(0.0)),
        ("apf3d_planes", "k2", f(-1.0)),
        ("apf3d_planes", "eta1", f(0.0)),
        ("apf3d_planes", "eta2", f(f64::NAN)),
        ("apf3d_planes", "gamma_max_deg", f(120.0)),
        ("apf3d_planes", "gamma_max_deg", f(0.0)),
        ("apf_classic", "rho_min", f(0.0)),
        ("apf_classic", "threat_gain", f(-1.0)),
        ("apf_classic", "trap_n", ParamValue::Int(0)),
        ("apf_classic", "osc_cos", f(2.0)),
        // A parameter of another planner is unknown here (and a typo is unknown anywhere).
        ("apf_classic", "kappa", f(0.5)),
        ("apf_improved", "d_star", f(10.0)),
        ("apf_improved", "etaa", f(1.0)),
    ];
    for (planner, name, value) in cases {
        let e = planners::plan(&scn, &cfg(planner, &[(name, value.clone())])).unwrap_err();
        match &e {
            Error::BadParameter { name: got, .. } => assert_eq!(got, name, "{planner}: {e}"),
            other => panic!("{planner} {name}: expected BadParameter, got {other:?}"),
        }
    }
    // goal_tol = step / 2 is the smallest that converges, and is accepted.
    let p = planners::plan(&scn, &cfg("apf_improved", &[("goal_tol", f(0.25))])).unwrap();
    assert_eq!(p.status, Status::Exact);
}

#[test]
fn x_axis_rule_reproduces_the_papers_layout() {
    // The paper's literal rule turns to +y ahead of an obstacle: on the collinear case it
    // goes round on the north side (the tangent rule's tie-break goes south).
    let scn = load("traps/collinear");
    let p =
        planners::plan(&scn, &cfg("apf_improved", &[("direction_rule", ParamValue::Str("x_axis".into()))])).unwrap();
    assert_eq!(p.status, Status::Exact);
    assert!(p.path.points.iter().all(|q| q[1] >= 20.0 - 1e-9));
    assert!(min_clearance(&scn, &p.path.points) >= -1e-9);
}

fn successes(name: &str, planner: &str, seeds: std::ops::RangeInclusive<u64>) -> usize {
    let mut scn = load(name);
    seeds
        .filter(|&s| {
            scn.reseed(s).unwrap();
            run(&scn, planner).status == Status::Exact
        })
        .count()
}

#[test]
fn success_rates_over_seeds_of_the_paper_scenarios() {
    // 60 seeds of each generator. The improved field beats Khatib's on the 2D circles
    // (the rest are true minima in front of gaps between overlapping circles, where the
    // hybrid's escape is needed); on the 3D hemispheres every planner gets through.
    let classic = successes("paper-2d", "apf_classic", 1..=60);
    let improved = successes("paper-2d", "apf_improved", 1..=60);
    assert_eq!((classic, improved), (30, 41));
    assert_eq!(successes("paper-3d", "apf3d_planes", 1..=60), 60);
    assert_eq!(successes("paper-3d", "apf_classic", 1..=60), 60);
}

#[test]
fn start_on_the_goal_is_exact_in_zero_steps() {
    let mut scn = load("traps/collinear");
    scn.goal = scn.start;
    for planner in APF {
        let p = run(&scn, planner);
        assert_eq!((p.status, p.stats.steps, p.path.points.len()), (Status::Exact, 0, 1), "{planner}");
    }
}
