//! The mission model (mission.md): route cost on every plan, the threat weight, and each
//! flight constraint in a satisfying and a violating case with hand-computed numbers.

use skyroute_core::plan::Status;
use skyroute_core::planners;
use skyroute_core::scenario::{PlannerConfig, Scenario};

fn scn(extra: &str) -> Scenario {
    Scenario::from_toml_str(
        &format!(
            r#"
            [world]
            bounds = [[0, 100], [0, 40]]
            [mission]
            start = [0, 20]
            goal = [100, 20]
            {extra}
            "#
        ),
        None,
    )
    .unwrap()
}

fn plan(s: &Scenario) -> skyroute_core::plan::Plan {
    planners::plan(s, &PlannerConfig::named("astar")).unwrap()
}

fn check<'a>(p: &'a skyroute_core::plan::Plan, name: &str) -> &'a skyroute_core::plan::ConstraintCheck {
    p.constraints.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no {name} in {:?}", p.constraints))
}

#[test]
fn a_straight_flight_has_the_hand_computed_cost() {
    // 100 m straight, no threats: C_t = 0, C_o = 100, C = 0.5 * 100 = 50, F = 1 / 50.
    let p = plan(&scn(""));
    assert_eq!(p.status, Status::Exact);
    assert!((p.length - 100.0).abs() < 1e-9);
    assert_eq!(p.cost.threat, 0.0);
    assert!((p.cost.fuel - 100.0).abs() < 1e-9);
    assert!((p.cost.total - 50.0).abs() < 1e-9);
    assert!((p.cost.objective - 0.02).abs() < 1e-12);
}

#[test]
fn raising_w_threat_lowers_exposure_and_lengthens_the_route() {
    let threat = r#"
        [[world.threats]]
        kind = "radar"
        center = [50, 20]
        radius = 15
        intensity = 1.0
    "#;
    let low = plan(&scn(&format!("{threat}\n[cost]\nw_threat = 0.05\nw_fuel = 0.95\n")));
    let high = plan(&scn(&format!("{threat}\n[cost]\nw_threat = 0.9\nw_fuel = 0.1\n")));
    assert_eq!(low.status, Status::Exact);
    assert_eq!(high.status, Status::Exact);
    assert!(high.cost.threat < 0.5 * low.cost.threat, "exposure {} vs {}", high.cost.threat, low.cost.threat);
    assert!(high.length > low.length + 5.0, "length {} vs {}", high.length, low.length);
    // Straight through the radar, the exposure is the line integral of
    // 1 / (1 + (d / 7.5)^4) over d in [-15, 15]: about 2 * 7.5 * 1.0668 = 16.0.
    assert!(low.cost.threat > 10.0 && low.cost.threat < 16.5, "{}", low.cost.threat);
}

#[test]
fn range_and_fuel_fail_the_plan_but_keep_the_path() {
    let ok = plan(&scn("[constraints]\nmax_length = 100.5\nmax_fuel = 101\n"));
    assert_eq!(ok.status, Status::Exact);
    assert!(check(&ok, "max_length").ok && check(&ok, "max_fuel").ok);
    let bad = plan(&scn("[constraints]\nmax_length = 99\n"));
    assert_eq!(bad.status, Status::ConstraintViolated);
    let c = check(&bad, "max_length");
    assert!(!c.ok && (c.value - 100.0).abs() < 1e-9 && c.limit == 99.0);
    assert!(!bad.path.points.is_empty());
    let bad = plan(&scn("[constraints]\nmax_fuel = 80\n"));
    assert_eq!(bad.status, Status::ConstraintViolated);
    assert!(!check(&bad, "max_fuel").ok);
}

#[test]
fn exposure_limit() {
    let threat = "[[world.threats]]\nkind = \"sam\"\ncenter = [50, 20]\nradius = 8\nintensity = 2.0\n";
    // Straight through a SAM ring: density 2 * clamp((8 - d) / 2, 0, 1), integral over the
    // chord = 2 * (2 * 6 + 2 * 1) = 28 (plateau of 12 m, two ramps of 2 m at half).
    let p = plan(&scn(&format!("{threat}\n[cost]\nw_threat = 0.0\nw_fuel = 1.0\n[constraints]\nmax_exposure = 30\n")));
    assert!((p.cost.threat - 28.0).abs() < 0.05, "{}", p.cost.threat);
    assert!(check(&p, "max_exposure").ok);
    let p = plan(&scn(&format!("{threat}\n[cost]\nw_threat = 0.0\nw_fuel = 1.0\n[constraints]\nmax_exposure = 20\n")));
    assert_eq!(p.status, Status::ConstraintViolated);
}

#[test]
fn speed_and_acceleration_come_from_the_time_parameterisation() {
    // 100 m at a_max 3, v_max 10: accelerate 16.7 m, cruise 66.7 m, brake 16.7 m:
    // 10/3 + 66.67/10 + 10/3 = 13.33 s.
    let p = plan(&scn(""));
    let t = p.timing.as_ref().unwrap();
    assert!((t.flight_time_s - (20.0 / 3.0 + (100.0 - 100.0 / 3.0) / 10.0)).abs() < 1e-9);
    assert!(check(&p, "v_max").ok && check(&p, "a_max").ok);
    assert_eq!(check(&p, "v_max").value, 10.0);
    // A fixed-wing that must keep 12 m/s cannot on a 10 m/s airframe: v_min fails (reported).
    let p = plan(&scn("[uav]\nv_min = 12\nv_max = 15\na_max = 0.5\n"));
    let c = check(&p, "v_min");
    // Peak of a 100 m leg at 0.5 m/s^2 from and to rest: sqrt(0.5 * 100) = 7.07 < 12.
    assert!(!c.ok && (c.value - 50f64.sqrt()).abs() < 1e-9, "{c:?}");
}

#[test]
fn minimum_leg_is_enforced_by_waypoint_extraction() {
    let wall = "[[world.obstacles]]\nkind = \"box\"\nmin = [40, 0]\nmax = [42, 30]\n";
    let p = plan(&scn(&format!("{wall}\n[constraints]\nmin_segment = 5\n")));
    assert_eq!(p.status, Status::Exact);
    let c = check(&p, "min_segment");
    assert!(c.ok, "{c:?} waypoints {:?}", p.waypoints.points);
    for w in p.waypoints.points.windows(2) {
        let l = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        assert!(l >= 5.0 - 1e-9, "leg {l}");
    }
    // A 200 m minimum leg cannot be met on a 100 m route round a wall: reported.
    let p = plan(&scn(&format!("{wall}\n[constraints]\nmin_segment = 200\n")));
    assert!(!check(&p, "min_segment").ok);
}

#[test]
fn turn_angle_is_reported_and_smoothing_keeps_it() {
    let wall = "[[world.obstacles]]\nkind = \"box\"\nmin = [40, 0]\nmax = [42, 30]\n";
    let p = plan(&scn(&format!("{wall}\n[constraints]\nmax_turn_deg = 20\n")));
    // The grid path turns by 45 degrees at its corners.
    let c = check(&p, "max_turn_deg");
    assert!(!c.ok && (c.value - 45.0).abs() < 1e-6, "{c:?}");
    let mut cfg = PlannerConfig::named("astar");
    cfg.params.insert("smooth".into(), skyroute_core::params::ParamValue::Bool(true));
    let s = scn(&format!("{wall}\n[constraints]\nmax_turn_deg = 20\n"));
    let p = planners::plan(&s, &cfg).unwrap();
    assert!(check(&p, "max_turn_deg").ok, "{:?}", check(&p, "max_turn_deg"));
    assert!(p.source.iter().all(|s| *s == skyroute_core::plan::Source::Smooth));
    assert!(skyroute_core::smooth::path_free(&s.world, &p.path.points, s.uav.inflation()));
}

#[test]
fn entry_direction_plans_an_approach_leg() {
    // Arrive heading east (90 deg) through a 10 m approach leg.
    let p = plan(&scn("[constraints]\nentry_heading_deg = 90\nentry_tolerance_deg = 5\nentry_length = 10\n"));
    assert_eq!(p.status, Status::Exact);
    let c = check(&p, "entry_tolerance_deg");
    assert!(c.ok && c.value < 1e-6, "{c:?}");
    assert_eq!(p.source.last(), Some(&skyroute_core::plan::Source::Approach));
    // Arriving heading north (0 deg) at a goal 5 m under the top wall... fine; but an
    // approach point outside the world is infeasible, with the reason.
    let p = plan(&scn("[constraints]\nentry_heading_deg = 270\nentry_length = 10\n"));
    assert_eq!(p.status, Status::Infeasible);
    assert!(p.events.iter().any(|e| e.detail.as_deref().is_some_and(|d| d.contains("entry cone"))));
}

#[test]
fn altitude_band_is_never_left() {
    let s = Scenario::from_toml_str(
        r#"
        [world]
        bounds = [[0, 40], [0, 40], [0, 30]]
        [[world.obstacles]]
        kind = "box"
        min = [18, 0, 0]
        max = [22, 40, 12]
        [mission]
        start = [2, 20, 5]
        goal = [38, 20, 5]
        [constraints]
        h_min = 3
        h_max = 15
        "#,
        None,
    )
    .unwrap();
    let p = plan(&s);
    assert_eq!(p.status, Status::Exact);
    assert!(check(&p, "h_min").ok && check(&p, "h_max").ok, "{:?}", p.constraints);
    assert!(p.path.points.iter().all(|q| q[2] >= 3.0 - 1e-9 && q[2] <= 15.0 + 1e-9));
    // Over the 12 m wall with 1 m inflation and a certified grid: the highest point is 14.
    assert!(check(&p, "h_max").value >= 13.0);
    // A band too low to clear the wall: no path.
    let mut low = s.clone();
    low.constraints.h_max = Some(11.0);
    assert_eq!(plan(&low).status, Status::Infeasible);
}

#[test]
fn theta_star_is_any_angle_shorter_than_astar_and_never_touches_an_obstacle() {
    let cfg = |n: &str| PlannerConfig::named(n);
    for name in ["paper-2d.toml", "paper-3d.toml"] {
        let mut s =
            Scenario::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios").join(name))
                .unwrap();
        for seed in 1..=8 {
            s.reseed(seed).unwrap();
            let a = planners::plan(&s, &cfg("astar")).unwrap();
            let t = planners::plan(&s, &cfg("theta_star")).unwrap();
            assert_eq!(a.status, t.status, "{name} seed {seed}");
            if t.status != Status::Exact {
                continue;
            }
            // Both minimise the route cost C (fuel with its climb terms here).
            assert!(
                t.cost.total <= a.cost.total + 1e-9,
                "{name} seed {seed}: theta C {} > astar C {}",
                t.cost.total,
                a.cost.total
            );
            assert!(t.length <= a.length + 1e-9, "{name} seed {seed}: theta {} > astar {}", t.length, a.length);
            assert!(t.path.points.len() < a.path.points.len());
            let c = t.stats.min_clearance_m.unwrap();
            assert!(c >= -1e-9, "{name} seed {seed}: clearance {c}");
            assert!(skyroute_core::smooth::path_free(&s.world, &t.path.points, s.uav.inflation()));
        }
    }
}

#[test]
fn theta_star_with_exact_links_flies_a_gap_the_certified_grid_closes() {
    // A wall across the world with one gap 2.6 m wide (y from 8.8 to 11.4): the row of
    // nodes at y = 10 keeps 1.2 m and 1.4 m, above the 1 m inflation but below the
    // certified 1 + sqrt(2)/2 m of a 1 m grid.
    let s = Scenario::from_toml_str(
        r#"
        [world]
        bounds = [[0, 40], [0, 20]]
        [[world.obstacles]]
        kind = "box"
        min = [19, -1]
        max = [21, 8.8]
        [[world.obstacles]]
        kind = "box"
        min = [19, 11.4]
        max = [21, 21]
        [mission]
        start = [2, 10]
        goal = [38, 10]
        "#,
        None,
    )
    .unwrap();
    let mut cfg = PlannerConfig::named("theta_star");
    let exact = planners::plan(&s, &cfg).unwrap();
    assert_eq!(exact.status, Status::Exact);
    assert!((exact.length - 36.0).abs() < 1e-9, "{}", exact.length);
    assert!(skyroute_core::smooth::path_free(&s.world, &exact.path.points, s.uav.inflation()));
    assert!((exact.stats.min_clearance_m.unwrap() - 0.2).abs() < 1e-9);
    cfg.params.insert("exact_links".into(), skyroute_core::params::ParamValue::Bool(false));
    assert_eq!(planners::plan(&s, &cfg).unwrap().status, Status::Infeasible);
    assert_eq!(planners::plan(&s, &PlannerConfig::named("astar")).unwrap().status, Status::Infeasible);
}

#[test]
fn shortcut_pass_applies_to_every_planner() {
    let s = Scenario::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-3d.toml"))
        .unwrap();
    for name in ["astar", "apf3d_planes", "hybrid"] {
        let mut c = PlannerConfig::named(name);
        let raw = planners::plan(&s, &c).unwrap();
        c.params.insert("shortcut".into(), skyroute_core::params::ParamValue::Bool(true));
        let short = planners::plan(&s, &c).unwrap();
        assert_eq!(short.status, Status::Exact, "{name}");
        assert!(short.length <= raw.length + 1e-9, "{name}");
        assert!(short.path.points.len() < raw.path.points.len(), "{name}");
        assert!(skyroute_core::smooth::path_free(&s.world, &short.path.points, s.uav.inflation()), "{name}");
    }
}

#[test]
fn prefer_low_trades_length_for_altitude() {
    // A wall 20 m high across a 3D corridor, with a gap at the side at ground level.
    let base = r#"
        [world]
        bounds = [[0, 40], [0, 30], [0, 30]]
        [[world.obstacles]]
        kind = "box"
        min = [19, 0, 0]
        max = [21, 22, 20]
        [mission]
        start = [2, 4, 10]
        goal = [38, 4, 10]
        [cost]
        fuel_per_m_climb = 0
        [constraints]
        h_max = 30
    "#;
    let plain = Scenario::from_toml_str(base, None).unwrap();
    let low = Scenario::from_toml_str(&base.replace("h_max = 30", "h_max = 30\nprefer_low = true"), None).unwrap();
    assert_eq!(plain.cost.w_altitude, 0.0);
    assert_eq!(low.cost.w_altitude, skyroute_core::scenario::DEFAULT_W_ALTITUDE);
    let a = plan(&plain);
    let b = plan(&low);
    let top = |p: &skyroute_core::plan::Plan| p.path.points.iter().map(|q| q[2]).fold(0.0, f64::max);
    // Without the preference the route climbs over the wall; with it, it stays lower
    // (round the side, through the gap) at the price of a longer route.
    assert!(top(&a) > 20.0, "{}", top(&a));
    assert!(top(&b) < top(&a) - 5.0, "{} vs {}", top(&b), top(&a));
    assert!(b.length > a.length);
    assert!(b.cost.altitude > 0.0 && a.cost.altitude == 0.0);
    let total =
        low.cost.w_threat * b.cost.threat + low.cost.w_fuel * b.cost.fuel + low.cost.w_altitude * b.cost.altitude;
    assert!((b.cost.total - total).abs() < 1e-9);
}

#[test]
fn waypoints_stay_within_the_tolerance_of_a_field_path() {
    let s = Scenario::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-3d.toml"))
        .unwrap();
    let mut cfg = PlannerConfig::named("hybrid");
    let p = planners::plan(&s, &cfg).unwrap();
    assert_eq!(p.status, Status::Exact);
    let (path, wp) = (&p.path.points, &p.waypoints.points);
    // The field's path has a vertex every step; a mission needs far fewer.
    assert!(wp.len() * 5 < path.len(), "{} waypoints for {} path vertices", wp.len(), path.len());
    assert!(skyroute_core::smooth::path_free(&s.world, wp, s.uav.inflation()));
    // Every path vertex is within 0.5 m of the waypoint legs.
    let near = |q: [f64; 3]| {
        wp.windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let ab = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                let l2: f64 = ab.iter().map(|v| v * v).sum();
                let t = (((q[0] - a[0]) * ab[0] + (q[1] - a[1]) * ab[1] + (q[2] - a[2]) * ab[2]) / l2).clamp(0.0, 1.0);
                skyroute_core::geom::dist(q, [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]])
            })
            .fold(f64::INFINITY, f64::min)
    };
    let worst = path.iter().map(|&q| near(q)).fold(0.0, f64::max);
    assert!(worst <= 0.5 + 1e-9 && worst > 0.05, "{worst}");
    // Tolerance 0 keeps every vertex that is not collinear (legs merged to min_segment).
    cfg.params.insert("waypoint_tolerance".into(), skyroute_core::params::ParamValue::Float(0.0));
    let all = planners::plan(&s, &cfg).unwrap();
    assert!(all.waypoints.points.len() > 3 * wp.len());
    cfg.params.insert("waypoint_tolerance".into(), skyroute_core::params::ParamValue::Float(-1.0));
    let e = planners::plan(&s, &cfg).unwrap_err().to_string();
    assert!(e.contains("waypoint_tolerance") && e.contains("-1"), "{e}");
}

#[test]
fn continuous_shortcutting_is_clear_shorter_and_keeps_the_entry_leg_and_the_band() {
    // Hemispheres on rising terrain-free ground, a band, and an entry heading: the
    // shortcut pass (line of sight, then corners slid towards their chords) must keep the
    // approach leg as planned, stay in the band, and never touch an obstacle.
    let mut s = Scenario::load(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-3d.toml"))
        .unwrap();
    s.constraints.h_min = Some(2.0);
    s.constraints.h_max = Some(14.0);
    s.start = [1.0, 1.0, 2.0];
    s.constraints.entry_heading_deg = Some(45.0);
    s.constraints.entry_tolerance_deg = Some(2.0);
    for seed in 1..=6 {
        s.reseed(seed).unwrap();
        for name in ["astar", "theta_star"] {
            let mut cfg = PlannerConfig::named(name);
            let raw = planners::plan(&s, &cfg).unwrap();
            cfg.params.insert("shortcut".into(), skyroute_core::params::ParamValue::Bool(true));
            let p = planners::plan(&s, &cfg).unwrap();
            if raw.status != Status::Exact {
                continue;
            }
            assert_eq!(p.status, Status::Exact, "{name} seed {seed}");
            assert!(p.length <= raw.length + 1e-9, "{name} seed {seed}: {} > {}", p.length, raw.length);
            assert_eq!(p.source.last(), Some(&skyroute_core::plan::Source::Approach), "{name} seed {seed}");
            assert!(check(&p, "entry_tolerance_deg").ok, "{name} seed {seed}");
            assert!(p.path.points.iter().all(|&q| s.altitude_ok(q)), "{name} seed {seed}");
            // Dense sampling of the true clearance, independent of the segment tests.
            for w in p.path.points.windows(2) {
                let n = (skyroute_core::geom::dist(w[0], w[1]) / 0.01).ceil() as usize + 1;
                for i in 0..=n {
                    let t = i as f64 / n as f64;
                    let q = [0, 1, 2].map(|k| w[0][k] + t * (w[1][k] - w[0][k]));
                    assert!(s.world.clearance(q) >= s.uav.inflation() - 1e-6, "{name} seed {seed} at {q:?}");
                }
            }
        }
    }
}
