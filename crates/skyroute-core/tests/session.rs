//! The online session end to end: replans on sensed maps (correctness, hysteresis, the
//! deadline, the trap statuses) and short simulated flights with no collision.

use skyroute_core::plan::Status;
use skyroute_core::scenario::Scenario;
use skyroute_core::session::fly::{fly, FlyParams};
use skyroute_core::session::FollowMode;
use skyroute_core::session::{FlightSession, SessionParams, SessionStatus};
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name)).unwrap()
}

fn toml(text: &str) -> Scenario {
    Scenario::from_toml_str(text, None).unwrap()
}

/// A small camera keeps the debug-build tests quick.
fn small() -> FlyParams {
    FlyParams { width: 64, height: 48, ..FlyParams::default() }
}

const CORRIDOR: &str = r#"
    [world]
    bounds = [[0, 40], [0, 20], [0, 10]]
    [mission]
    start = [2, 10, 5]
    goal = [38, 10, 5]
"#;

/// A wall across y in [4, 16] at x = 20, every cell of its face.
fn wall(x: f64, y0: i32, y1: i32) -> Vec<[f64; 3]> {
    (y0..=y1).flat_map(|y| (0..10).map(move |z| [x, y as f64 + 0.5, z as f64 + 0.5])).collect()
}

#[test]
fn replan_goes_round_a_seen_wall_and_keeps_a_clear_path() {
    let scn = toml(CORRIDOR);
    let mut s = FlightSession::new(&scn, &SessionParams::default()).unwrap();
    let p0 = s.replan([2.0, 10.0, 5.0], None).unwrap();
    assert_eq!(p0.status, Status::Exact);
    assert!((p0.length - 36.0).abs() < 1e-9, "open space: the straight line, {}", p0.length);
    s.insert_points(&wall(20.5, 4, 16), [2.0, 10.0, 5.0], 30.0).unwrap();
    let p1 = s.replan([2.0, 10.0, 5.0], None).unwrap();
    assert_eq!(p1.stats.searches, 1, "the straight path is blocked");
    assert_eq!(s.status(), SessionStatus::Tracking);
    // Every leg keeps the clearance from every occupied cell.
    for w in p1.path.points.windows(2) {
        assert!(s.known().segment_clear(w[0], w[1]), "{w:?}");
    }
    assert!(p1.length > 36.0 && p1.length < 40.0, "{}", p1.length);
    // Hysteresis: moving along it, with nothing new seen, keeps it without a search.
    for i in 1..=9 {
        let q = s.replan(p1.path.points[0], None).unwrap();
        assert_eq!(q.stats.searches, 0, "call {i}");
        assert_eq!(q.path.points, p1.path.points);
    }
}

#[test]
fn a_still_clear_path_is_not_replaced_by_a_slightly_shorter_one() {
    let scn = toml(CORRIDOR);
    let params = SessionParams { improve_every: 1, ..SessionParams::default() };
    let mut s = FlightSession::new(&scn, &params).unwrap();
    s.insert_points(&wall(20.5, 4, 16), [2.0, 10.0, 5.0], 30.0).unwrap();
    let p1 = s.replan([2.0, 10.0, 5.0], None).unwrap();
    // A little of the wall disappears (seen through three times): a shorter path exists, by a few cm.
    for _ in 0..3 {
        s.insert_points(&[[30.0, 16.5, 0.5]], [2.0, 16.5, 0.5], 40.0).unwrap();
    }
    let p2 = s.replan([2.0, 10.0, 5.0], None).unwrap();
    assert_eq!(p2.stats.searches, 1, "the map changed and improve_every = 1: a search runs");
    assert_eq!(p2.path.points, p1.path.points, "but its path is not enough shorter to replace the kept one");
}

#[test]
fn a_goal_inside_a_seen_obstacle_gives_the_nearest_clear_point_and_settles() {
    let scn = toml(CORRIDOR);
    let mut s = FlightSession::new(&scn, &SessionParams::default()).unwrap();
    // A wall right through the goal.
    s.insert_points(&wall(38.5, 0, 19), [30.0, 10.0, 5.0], 30.0).unwrap();
    let p = s.replan([2.0, 10.0, 5.0], None).unwrap();
    assert_eq!(s.status(), SessionStatus::GoalBlocked);
    assert_eq!(p.status, Status::Approximate);
    let end = *p.path.points.last().unwrap();
    assert!(s.known().point_clear(end));
    assert!((end[0] - 36.5).abs() < 1.01, "the nearest clear cell before the wall: {end:?}");
    assert!(p.events.iter().any(|e| e.kind == "no_path"));
    // Arrived there: the status stays, the path is the position, no search.
    let q = s.replan(end, None).unwrap();
    assert_eq!(s.status(), SessionStatus::GoalBlocked);
    assert_eq!(q.path.points, vec![end]);
    assert_eq!(q.stats.searches, 0);
}

#[test]
fn an_enclosed_uav_gets_the_unreachable_status_once_not_a_search_per_call() {
    let scn = toml(CORRIDOR);
    let mut s = FlightSession::new(&scn, &SessionParams::default()).unwrap();
    // Walls all round x in [6, 14] (with the floor and the ceiling the bounds).
    let mut pts = wall(6.5, 0, 19);
    pts.extend(wall(14.5, 0, 19));
    for x in 6..=14 {
        for z in 0..10 {
            pts.push([x as f64 + 0.5, 0.5, z as f64 + 0.5]);
            pts.push([x as f64 + 0.5, 19.5, z as f64 + 0.5]);
        }
    }
    s.insert_points(&pts, [10.5, 10.5, 5.5], 30.0).unwrap();
    let p = s.replan([10.5, 10.5, 5.5], None).unwrap();
    assert_eq!(s.status(), SessionStatus::Unreachable);
    assert_eq!(p.status, Status::Approximate);
    let searches = s.stats().searches;
    let end = *p.path.points.last().unwrap();
    for _ in 0..20 {
        s.replan(end, None).unwrap();
        assert_eq!(s.status(), SessionStatus::Unreachable);
    }
    assert_eq!(s.stats().searches, searches, "the same map, the same answer: no new search");
}

#[test]
fn a_uav_inside_a_newly_seen_obstacle_is_a_status_not_an_error() {
    let scn = toml(CORRIDOR);
    let mut s = FlightSession::new(&scn, &SessionParams::default()).unwrap();
    s.insert_points(&wall(10.5, 4, 16), [2.0, 10.0, 5.0], 30.0).unwrap();
    let p = s.replan([10.6, 10.0, 5.0], None).unwrap();
    assert_eq!(s.status(), SessionStatus::StartBlocked);
    assert!(p.path.points.len() >= 2);
    assert!(s.known().point_clear(p.path.points[1]), "it leaves by a clear cell");
}

#[test]
fn every_replan_returns_within_its_deadline_with_the_best_path_so_far() {
    let scn = toml(
        r#"
        [world]
        bounds = [[0, 200], [0, 200], [0, 40]]
        [mission]
        start = [2, 100, 5]
        goal = [198, 100, 5]
    "#,
    );
    // A budget of a few expansions stands for a deadline that passes (no timed test).
    let params = SessionParams { max_expansions: Some(5), ..SessionParams::default() };
    let mut s = FlightSession::new(&scn, &params).unwrap();
    let p = s.replan([2.0, 100.0, 5.0], None).unwrap();
    assert_eq!(p.status, Status::Timeout);
    assert_eq!(s.status(), SessionStatus::Timeout);
    assert!(p.path.points.len() >= 2 && p.length > 0.0, "the best path so far");
}

#[test]
fn bad_input_is_an_error_naming_the_argument() {
    let scn = toml(CORRIDOR);
    let mut s = FlightSession::new(&scn, &SessionParams::default()).unwrap();
    assert_eq!(s.replan([f64::NAN, 1.0, 1.0], None).unwrap_err().field(), "position");
    assert_eq!(s.replan([100.0, 1.0, 1.0], None).unwrap_err().field(), "position");
    assert_eq!(s.replan([1.0, 1.0, 1.0], Some([f64::INFINITY, 0.0, 0.0])).unwrap_err().field(), "velocity");
    assert_eq!(s.insert_points(&[[1.0, 2.0, f64::NAN]], [1.0; 3], 10.0).unwrap_err().field(), "points[0]");
    assert_eq!(s.clearance(&[[0.0; 3], [f64::NAN; 3]]).unwrap_err().field(), "points[1]");
}

#[test]
fn fly_paper_3d_reaches_the_goal_with_no_collision() {
    let scn = scenario("paper-3d.toml");
    let r = fly(&scn, &small()).unwrap();
    assert!(r.reached, "{:?}", r.status);
    assert_eq!(r.collisions, 0);
    assert_eq!(r.plan.status, Status::Exact, "{:?}", r.plan.events);
    assert!(r.plan.stats.min_clearance_m.unwrap() >= 0.0);
}

#[test]
fn fly_the_u_trap_escapes_it() {
    let scn = scenario("traps/u_trap_3d.toml");
    let r = fly(&scn, &small()).unwrap();
    assert!(r.reached && r.collisions == 0, "{:?} {:?}", r.status, r.plan.events);
}

#[test]
fn fly_refuses_a_2d_world_with_a_typed_error() {
    let scn = scenario("paper-2d.toml");
    assert_eq!(fly(&scn, &small()).unwrap_err().field(), "world.dim");
}

#[test]
fn a_known_obstacle_beyond_the_window_is_not_flown_through() {
    let scn = toml(
        r#"
        [world]
        bounds = [[0, 120], [0, 120]]
        [mission]
        start = [1, 1]
        goal = [100, 100]
    "#,
    );
    let params = SessionParams { window_m: Some(30.0), ..SessionParams::default() };
    let mut s = FlightSession::new(&scn, &params).unwrap();
    // A wall seen from afar, outside the window round the start: the straight lines from
    // most of the window's faces to the goal cross it, those from its upper left do not.
    let wall: Vec<[f64; 3]> = (50..=90).map(|x| [x as f64 + 0.5, 60.5, 0.0]).collect();
    s.insert_points(&wall, [60.0, 40.0, 0.0], 60.0).unwrap();
    let p = s.replan([1.0, 1.0, 0.0], None).unwrap();
    assert_eq!(p.status, Status::Exact);
    for w in p.path.points.windows(2) {
        assert!(s.known().segment_clear(w[0], w[1]), "a leg crosses the known wall: {w:?}");
    }
}

/// The window's octile heuristic is exact in free space: a search through open space
/// expands about its path's cells, not the lens of lattice detours around the line.
#[test]
fn a_search_through_open_space_expands_about_its_path() {
    let scn = Scenario::from_toml_str(
        r#"
        [world]
        bounds = [[0, 60], [0, 60], [0, 30]]
        [mission]
        start = [3, 7, 4]
        goal = [57, 41, 22]
    "#,
        None,
    )
    .unwrap();
    let mut s = FlightSession::new(&scn, &SessionParams::default()).unwrap();
    let plan = s.replan([3.0, 7.0, 4.0], None).unwrap();
    assert_eq!(plan.status, skyroute_core::plan::Status::Exact);
    // 54 cells along x: the lattice path's length in cells, plus the goal's link.
    assert!(plan.stats.expansions <= 60, "{} expansions", plan.stats.expansions);
    assert!((plan.length - skyroute_core::geom::dist([3.0, 7.0, 4.0], [57.0, 41.0, 22.0])).abs() < 1e-6);
}

const LONG_WALL: &str = r#"
    [world]
    bounds = [[0, 60], [0, 100], [0, 20]]
    obstacles = [{ kind = "box", min = [28, 10, 0], max = [30, 95, 20] }]
    [uav]
    radius = 0.5
    margin = 0.5
    [mission]
    start = [5, 50, 8]
    goal = [55, 50, 8]
"#;

const GOAL_IN_OBSTACLE: &str = r#"
    [world]
    bounds = [[0, 60], [0, 60], [0, 20]]
    obstacles = [{ kind = "box", min = [40, 25, 0], max = [50, 35, 12] }]
    [uav]
    radius = 0.5
    margin = 0.5
    [mission]
    start = [5, 30, 8]
    goal = [55, 30, 8]
"#;

/// The trap gallery in both follow modes: the U, a long wall and the narrow gap are
/// escaped and reached, the goal inside an obstacle ends at its nearest clear point with
/// the `goal_blocked` status; no collision, and no endless replanning (searches stay a
/// fraction of the replans; a settled flight ends).
#[test]
fn the_trap_gallery_in_both_modes_ends_with_a_clear_status() {
    let cases = [
        ("U", scenario("traps/u_trap_3d.toml"), None, SessionStatus::Reached),
        ("long wall", toml(LONG_WALL), None, SessionStatus::Reached),
        // The scenario refuses a goal inside an obstacle; the session is given it.
        ("goal in obstacle", toml(GOAL_IN_OBSTACLE), Some([45.0, 30.0, 6.0]), SessionStatus::GoalBlocked),
        ("narrow gap", scenario("traps/narrow_gap_3d.toml"), None, SessionStatus::Reached),
    ];
    for mode in [FollowMode::Astar, FollowMode::Hybrid] {
        for (name, scn, goal, want) in &cases {
            let p = FlyParams { session: SessionParams { mode, ..SessionParams::default() }, goal: *goal, ..small() };
            let r = fly(scn, &p).unwrap();
            let ticks = r.replan_s.len();
            let searches = r.searched.iter().filter(|&&s| s).count();
            assert_eq!(r.status, *want, "{name}, {mode:?}: {:?}", r.plan.events);
            assert_eq!(r.collisions, 0, "{name}, {mode:?}");
            assert!(searches * 2 < ticks, "{name}, {mode:?}: {searches} searches in {ticks} replans");
            assert!(ticks < 400, "{name}, {mode:?}: {ticks} replans");
        }
    }
}

/// In `hybrid` mode the field flies the open stretches (its vertices are APF steps, no
/// search), and a trap hands over to the A* once, not a search per call.
#[test]
fn the_hybrid_mode_flies_the_field_and_escapes_a_trap_by_a_star() {
    let scn = scenario("traps/u_trap_3d.toml");
    let p = FlyParams { session: SessionParams { mode: FollowMode::Hybrid, ..SessionParams::default() }, ..small() };
    let r = fly(&scn, &p).unwrap();
    assert!(r.reached && r.collisions == 0);
    let trapped = r.plan.events.iter().filter(|e| e.detail.as_deref().is_some_and(|d| d.contains("trapped"))).count();
    assert!(trapped >= 1, "{:?}", r.plan.events);
    assert!(r.searched.iter().filter(|&&s| s).count() < r.replan_s.len() / 4);
    let bad = [("mode".to_string(), skyroute_core::params::ParamValue::Str("sideways".into()))].into_iter().collect();
    assert!(SessionParams::read(&bad).unwrap_err().field().ends_with("mode"));
}
