//! The potential-field machinery piece by piece: the force laws against their formulas
//! and gradients, the tangent rule, the trap detector's criteria, the certified segment
//! check, grid worlds through the distance field, threats, the altitude band, and the
//! stepping API the hybrid uses.

use rand::{Rng, SeedableRng};
use skyroute_core::geom::{dist, dot, norm, P3};
use skyroute_core::grid::Grid;
use skyroute_core::params::ParamValue;
use skyroute_core::plan::Status;
use skyroute_core::planners::apf::{
    path_min_clearance, ApfStepper, Common, Criterion, Observation, ObstacleSet, Sample, StepOutcome, TrapDetector,
    TrapParams,
};
use skyroute_core::planners::apf_classic::ClassicParams;
use skyroute_core::planners::apf_improved::{DirectionRule, GeCui};
use skyroute_core::planners::{self, apf3d_planes::PlanesParams, apf_model};
use skyroute_core::scenario::{PlannerConfig, Scenario};
use skyroute_core::shapes::Shape;
use std::sync::Arc;

fn common() -> Common {
    Common {
        step: 0.5,
        goal_tol: 0.5,
        rho0: 5.0,
        rho_min: 1e-3,
        threat_gain: 0.5,
        trap: TrapParams { n: 20, delta: 1.0, eps_g: 0.25, eps_f: 1e-3, osc_cos: -0.5, osc_frac: 0.5, max_steps: 1000 },
    }
}

fn gecui(kappa: f64, rule: DirectionRule) -> GeCui {
    GeCui { n: 2.0, rho_near: 2.5, n_near: 2.0, kappa, rule }
}

fn scn(text: &str) -> Scenario {
    Scenario::from_toml_str(text, None).unwrap()
}

#[test]
fn classic_force_is_khatibs_formula() {
    let c = common();
    let m = ClassicParams { k: 1.0, eta: 20.0, d_star: 10.0 };
    let circle = Shape::Circle { center: [10.0, 0.0, 0.0], radius: 2.0 };
    let mut obs = ObstacleSet::empty(2, 1.0);
    obs.push(&circle);
    // p = (5, 0): clearance 5 - 2 - 1 = 2, normal -x; goal 30 m away (conic: |F_att| = 10).
    let d = m.direction(&c, [5.0, 0.0, 0.0], [5.0, 30.0, 0.0], &obs, &[]);
    let rep = 20.0 * (1.0 / 2.0 - 1.0 / 5.0) / 4.0;
    let f = [-rep, 10.0, 0.0];
    assert!((d.attraction - 10.0).abs() < 1e-12);
    assert!((d.force - norm(f)).abs() < 1e-12);
    let u = d.dir.unwrap();
    assert!((u[0] - f[0] / norm(f)).abs() < 1e-12 && (u[1] - f[1] / norm(f)).abs() < 1e-12);
    // Within d_star the attraction is k (p_G - p).
    let d = m.direction(&c, [0.0, 0.0, 0.0], [0.0, 4.0, 0.0], &obs, &[]);
    assert!((d.attraction - 4.0).abs() < 1e-12);
}

/// Ge-Cui's potential `U = 1/2 (1/rho - 1/rho0)^2 rho_g^n` (unit gain) of one obstacle.
fn u_rep(shape: &Shape, p: P3, goal: P3, infl: f64, rho0: f64, n: f64, dim: usize) -> f64 {
    let rho = shape.signed_distance(p, dim).0 - infl;
    0.5 * (1.0 / rho - 1.0 / rho0).powi(2) * dist(p, goal).powf(n)
}

#[test]
fn far_ge_cui_force_is_minus_the_gradient_of_the_potential() {
    let c = common();
    let g = gecui(0.5, DirectionRule::Tangent);
    let sphere = Shape::Sphere { center: [10.0, 10.0, 10.0], radius: 3.0 };
    let goal = [30.0, 25.0, 12.0];
    // Far points (clearance in [rho_near, rho0)): no tangential term.
    for p in [[4.0, 7.0, 9.0], [10.0, 16.5, 11.0], [14.0, 14.0, 15.0]] {
        let (d, n) = sphere.signed_distance(p, 3);
        let s = Sample { clearance: d - 1.0, normal: n };
        assert!(s.clearance > 2.5 && s.clearance < 5.0, "{p:?}: {}", s.clearance);
        let v = [goal[0] - p[0], goal[1] - p[1], goal[2] - p[2]];
        let rho_g = norm(v);
        let gu = [v[0] / rho_g, v[1] / rho_g, v[2] / rho_g];
        let f = g.force(&c, &s, gu, rho_g);
        let h = 1e-6;
        for k in 0..3 {
            let (mut a, mut b) = (p, p);
            a[k] += h;
            b[k] -= h;
            let grad =
                (u_rep(&sphere, a, goal, 1.0, 5.0, 2.0, 3) - u_rep(&sphere, b, goal, 1.0, 5.0, 2.0, 3)) / (2.0 * h);
            assert!((f[k] + grad).abs() < 1e-5 * (1.0 + grad.abs()), "{p:?} axis {k}: F {} vs -grad {}", f[k], -grad);
        }
    }
}

#[test]
fn the_repulsion_vanishes_at_the_goal() {
    // The point of Ge-Cui: Y_r ~ rho_g^2 and Y_a ~ rho_g, so the goal beside an obstacle
    // is an equilibrium.
    let c = common();
    let g = gecui(0.5, DirectionRule::Tangent);
    let s = Sample { clearance: 1.0, normal: [-1.0, 0.0, 0.0] };
    let f = |rho_g: f64| norm(g.force(&c, &s, [0.0, 1.0, 0.0], rho_g));
    assert!(f(1e-3) < 1e-2 && f(1e-3) < f(1.0) && f(1.0) < f(10.0));
}

#[test]
fn tangent_rule_and_tie_break() {
    let g = gecui(0.5, DirectionRule::Tangent);
    // Generic case: perpendicular to n, towards the goal.
    let n = [-0.6, 0.8, 0.0];
    let goal_dir = [1.0, 0.0, 0.0];
    let t = g.tangent(n, goal_dir);
    assert!(dot(t, n).abs() < 1e-12 && dot(t, goal_dir) > 0.0 && (norm(t) - 1.0).abs() < 1e-12);
    // 3D: the projection of g on the tangent plane.
    let t = g.tangent([0.0, 0.0, 1.0], [0.6, 0.0, 0.8]);
    assert!((t[0] - 1.0).abs() < 1e-12);
    // Collinear (g = -n): n turned +90 degrees about z.
    let t = g.tangent([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    assert!((t[0]).abs() < 1e-12 && (t[1] + 1.0).abs() < 1e-12);
    // The paper's literal rule: always the perpendicular with positive y.
    let x = gecui(0.5, DirectionRule::XAxis);
    for n in [[-1.0, 0.0, 0.0], [0.6, 0.8, 0.0], [-0.6, -0.8, 0.0]] {
        let t = x.tangent(n, [1.0, 0.0, 0.0]);
        assert!(t[1] >= 0.0 && dot(t, n).abs() < 1e-12, "{n:?} -> {t:?}");
    }
}

#[test]
fn only_near_obstacles_ahead_get_the_tangential_term() {
    let c = common();
    let g = gecui(0.5, DirectionRule::Tangent);
    let plain = gecui(0.0, DirectionRule::Tangent);
    let goal_dir = [1.0, 0.0, 0.0];
    let ahead_near = Sample { clearance: 1.0, normal: [-0.8, 0.6, 0.0] };
    let behind_near = Sample { clearance: 1.0, normal: [0.8, 0.6, 0.0] };
    let ahead_far = Sample { clearance: 3.0, normal: [-0.8, 0.6, 0.0] };
    assert_ne!(g.force(&c, &ahead_near, goal_dir, 20.0), plain.force(&c, &ahead_near, goal_dir, 20.0));
    assert_eq!(g.force(&c, &behind_near, goal_dir, 20.0), plain.force(&c, &behind_near, goal_dir, 20.0));
    assert_eq!(g.force(&c, &ahead_far, goal_dir, 20.0), plain.force(&c, &ahead_far, goal_dir, 20.0));
    // The radial part always points out of the obstacle.
    let f = g.force(&c, &ahead_near, goal_dir, 20.0);
    let y_r = (1.0 - 0.2) * 400.0;
    let t = g.tangent(ahead_near.normal, goal_dir);
    let radial = dot(f, ahead_near.normal) - 0.5 * y_r * dot(t, ahead_near.normal);
    assert!(radial > 0.0);
}

fn detector() -> TrapDetector {
    TrapDetector::new(common().trap, [0.0; 3], 100.0)
}

fn obs(steps: u64, pos: P3, rho_g: f64, heading: Option<P3>) -> Observation {
    Observation { steps, pos, rho_g, force: 1.0, attraction: 1.0, heading }
}

#[test]
fn trap_detector_criteria() {
    // Steady flight to the goal: nothing fires.
    let mut t = detector();
    for k in 1..=100 {
        let x = 0.5 * k as f64;
        assert_eq!(t.observe(&obs(k, [x, 0.0, 0.0], 100.0 - x, Some([1.0, 0.0, 0.0]))), None, "step {k}");
    }
    // C1: circling in a small area (no reversals, no displacement after N steps).
    let mut t = detector();
    let mut got = None;
    for k in 1..=40 {
        let a = k as f64 * 0.7;
        let h = [-a.sin(), a.cos(), 0.0];
        got = t.observe(&obs(k, [0.3 * a.cos(), 0.3 * a.sin(), 0.0], 100.0, Some(h)));
        if got.is_some() {
            assert_eq!(k, 20);
            break;
        }
    }
    assert_eq!(got, Some(Criterion::C1));
    // C2: moving, but sideways (no progress on the goal distance).
    let mut t = detector();
    let got = (1..=40).find_map(|k| t.observe(&obs(k, [0.0, 0.5 * k as f64, 0.0], 100.0, Some([0.0, 1.0, 0.0]))));
    assert_eq!(got, Some(Criterion::C2));
    // C3: a vanishing force, at once.
    let mut t = detector();
    let o = Observation { force: 1e-4, attraction: 1.0, ..obs(1, [0.5, 0.0, 0.0], 99.5, Some([1.0, 0.0, 0.0])) };
    assert_eq!(t.observe(&o), Some(Criterion::C3));
    // C4: a zig-zag that still progresses (so C1 and C2 stay quiet): reversals every step.
    let mut t = detector();
    let mut got = None;
    for k in 1..=40u64 {
        let s = if k % 2 == 0 { 1.0 } else { -1.0 };
        let h = [0.3, 0.95 * s, 0.0];
        got = t.observe(&obs(k, [0.6 * k as f64, 0.0, 0.0], 100.0 - 0.6 * k as f64, Some(h)));
        if got.is_some() {
            assert_eq!(k, 20);
            break;
        }
    }
    assert_eq!(got, Some(Criterion::C4));
    // C5: the budget.
    let mut t = TrapDetector::new(TrapParams { max_steps: 3, ..common().trap }, [0.0; 3], 100.0);
    let got: Vec<_> = (1..=3).map(|k| t.observe(&obs(k, [k as f64, 0.0, 0.0], 100.0 - k as f64, None))).collect();
    assert_eq!(got, vec![None, None, Some(Criterion::C5)]);
    // reset() forgets the history.
    let mut t = detector();
    for k in 1..=19 {
        assert_eq!(t.observe(&obs(k, [0.0; 3], 100.0, None)), None);
    }
    t.reset([0.0; 3], 100.0);
    assert_eq!(t.observe(&obs(20, [0.0; 3], 100.0, None)), None);
}

#[test]
fn segment_check_agrees_with_dense_sampling() {
    let shapes = [
        Shape::Circle { center: [5.0, 5.0, 0.0], radius: 2.0 },
        Shape::Box { min: [9.0, 1.0, 0.0], max: [11.0, 8.0, 0.0] },
        Shape::Polygon { vertices: vec![[2.0, 10.0], [8.0, 11.0], [4.0, 15.0]], height: None },
    ];
    let mut set = ObstacleSet::empty(2, 1.0);
    for s in &shapes {
        set.push(s);
    }
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let (mut clear, mut blocked) = (0, 0);
    for _ in 0..3000 {
        let a = [rng.random_range(0.0..16.0), rng.random_range(0.0..16.0), 0.0];
        let b = [a[0] + rng.random_range(-3.0..3.0), a[1] + rng.random_range(-3.0..3.0), 0.0];
        let dense = path_min_clearance(&set, &[a, b]);
        let certified = set.segment_clear(a, b);
        if certified {
            clear += 1;
            assert!(dense >= -1e-12, "{a:?}->{b:?} certified clear but dips to {dense}");
        } else {
            blocked += 1;
            // Conservative only within the bisection floor.
            assert!(dense < 1e-3, "{a:?}->{b:?} refused but clear by {dense}");
        }
    }
    assert!(clear > 500 && blocked > 500, "{clear} clear, {blocked} blocked");
}

const OPEN_2D: &str = r#"
    name = "open"
    [world]
    bounds = [[0, 40], [0, 40]]
    [[world.obstacles]]
    kind = "circle"
    center = [22, 17]
    radius = 5
    [[world.obstacles]]
    kind = "box"
    min = [8, 24]
    max = [13, 30]
    [mission]
    start = [3, 3]
    goal = [36, 37]
"#;

#[test]
fn grid_world_distance_field_agrees_with_the_shapes_within_a_cell() {
    let a = scn(OPEN_2D);
    let grid = Grid::rasterise(&a.world, 0.0).unwrap();
    let field = grid.distance_field();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    for _ in 0..2000 {
        let p = [rng.random_range(1.0..39.0), rng.random_range(1.0..39.0), 0.0];
        let exact = a.world.obstacles.iter().map(|s| s.signed_distance(p, 2).0).fold(f64::INFINITY, f64::min);
        if exact.abs() > 6.0 {
            continue;
        }
        let (d, _) = field.sample(p);
        assert!((d - exact).abs() <= a.world.resolution, "{p:?}: field {d} vs shapes {exact}");
    }
}

#[test]
fn planners_fly_a_grid_world_like_the_analytic_one() {
    let a = scn(OPEN_2D);
    let mut g = a.clone();
    g.world.map = Some(Arc::new(Grid::rasterise(&a.world, 0.0).unwrap()));
    g.world.obstacles.clear();
    for planner in ["apf_classic", "apf_improved", "apf3d_planes"] {
        let pa = planners::plan(&a, &PlannerConfig::named(planner)).unwrap();
        let pg = planners::plan(&g, &PlannerConfig::named(planner)).unwrap();
        assert_eq!(pa.status, Status::Exact, "{planner} analytic");
        assert_eq!(pg.status, Status::Exact, "{planner} grid");
        // The circle bends the route (by 1.5 m), and the grid world bends it the same way.
        assert!(pa.length > dist(a.start, a.goal) + 1.0, "{planner}: {}", pa.length);
        assert!((pa.length - pg.length).abs() < 0.1, "{planner}: {} vs {}", pa.length, pg.length);
        // Never inside the grid's inflated obstacles, by the grid's own distance.
        let set = ObstacleSet::from_world(&g.world, g.uav.inflation()).unwrap();
        assert!(path_min_clearance(&set, &pg.path.points) >= -1e-9, "{planner}");
        // And within a cell of the analytic world's clearance.
        let truth = ObstacleSet::from_world(&a.world, a.uav.inflation()).unwrap();
        assert!(path_min_clearance(&truth, &pg.path.points) >= -a.world.resolution, "{planner}");
    }
}

#[test]
fn threats_repel_with_their_own_gain() {
    let text = r#"
        [world]
        bounds = [[0, 60], [0, 40]]
        [[world.threats]]
        kind = "radar"
        center = [30, 19]
        radius = 10
        intensity = 1.0
        [mission]
        start = [2, 20]
        goal = [58, 20]
    "#;
    let s = scn(text);
    for planner in ["apf_classic", "apf_improved", "apf3d_planes"] {
        let mut off = PlannerConfig::named(planner);
        off.params.insert("threat_gain".into(), ParamValue::Float(0.0));
        let straight = planners::plan(&s, &off).unwrap();
        let bent = planners::plan(&s, &PlannerConfig::named(planner)).unwrap();
        assert_eq!((straight.status, bent.status), (Status::Exact, Status::Exact), "{planner}");
        assert!((straight.length - 56.0).abs() < 1e-9, "{planner}: gain 0 flies straight");
        let ymax = bent.path.points.iter().map(|q| q[1]).fold(0.0, f64::max);
        assert!(ymax > 21.0, "{planner}: pushed north of the centre (y max {ymax})");
        assert!(bent.cost.threat < straight.cost.threat, "{planner}: {} vs {}", bent.cost.threat, straight.cost.threat);
    }
}

#[test]
fn planes_steps_are_unit_and_stay_in_the_altitude_band() {
    let text = |h_max: f64| {
        format!(
            r#"
            [world]
            bounds = [[0, 50], [0, 50], [0, 30]]
            [[world.obstacles]]
            kind = "hemisphere"
            center = [25, 25, 0]
            radius = 9
            [mission]
            start = [5, 5, 4]
            goal = [45, 38, 4]
            [constraints]
            h_min = 2.0
            h_max = {h_max}
            "#
        )
    };
    let high = scn(&text(30.0));
    let p = planners::plan(&high, &PlannerConfig::named("apf3d_planes")).unwrap();
    assert_eq!(p.status, Status::Exact);
    let zmax = p.path.points.iter().map(|q| q[2]).fold(0.0, f64::max);
    assert!(zmax > 8.0, "with room above, it climbs over the dome (z max {zmax})");
    let n = p.path.points.len();
    for w in p.path.points[..n - 1].windows(2) {
        assert!((dist(w[0], w[1]) - 0.5).abs() < 1e-9, "unit step: {}", dist(w[0], w[1]));
    }
    let low = scn(&text(6.0));
    let p = planners::plan(&low, &PlannerConfig::named("apf3d_planes")).unwrap();
    assert_eq!(p.status, Status::Exact);
    assert!(p.path.points.iter().all(|q| (2.0..=6.0).contains(&q[2])), "clamped into [2, 6]");
    assert!(path_min_clearance(&ObstacleSet::from_world(&low.world, 1.0).unwrap(), &p.path.points) >= -1e-9);
}

#[test]
fn planes_params_read_with_defaults() {
    let none = skyroute_core::params::Params::new();
    let mut r = skyroute_core::params::ParamReader::new(&none);
    let c = common();
    let p = PlanesParams::read(&mut r, &c).unwrap();
    assert_eq!((p.k1, p.k2, p.eta1, p.eta2, p.gamma_max_deg), (1.0, 1.0, 0.1, 0.1, 45.0));
    assert_eq!(p.gecui, gecui(0.5, DirectionRule::Tangent));
    r.finish().unwrap();
}

#[test]
fn stepper_flies_on_the_known_subset_and_resumes_after_a_trap() {
    let s = scn(r#"
        [world]
        bounds = [[0, 40], [0, 40]]
        [[world.obstacles]]
        kind = "circle"
        center = [20, 20]
        radius = 4
        [mission]
        start = [5, 20]
        goal = [35, 20]
    "#);
    let fly = |st: &mut ApfStepper<apf_model::Model>, known: &ObstacleSet| -> (Vec<P3>, StepOutcome) {
        let mut path = vec![st.position()];
        loop {
            match st.step(known, &[]) {
                StepOutcome::Moved { to } => path.push(to),
                other => return (path, other),
            }
        }
    };
    let truth = ObstacleSet::from_world(&s.world, s.uav.inflation()).unwrap();
    // Nothing sensed: the field flies straight through the (unknown) obstacle; detecting
    // that is the caller's job against the true world.
    let mut st = apf_model::stepper(&s, &PlannerConfig::named("apf_improved")).unwrap();
    let (path, out) = fly(&mut st, &ObstacleSet::empty(2, s.uav.inflation()));
    assert_eq!(out, StepOutcome::Reached { goal: s.goal });
    assert!(path_min_clearance(&truth, &path) < 0.0);
    // The classic field traps in front of it; the stepper keeps answering the trap...
    let mut st = apf_model::stepper(&s, &PlannerConfig::named("apf_classic")).unwrap();
    let (path, out) = fly(&mut st, &truth);
    let StepOutcome::Trapped { at, .. } = out else { panic!("{out:?}") };
    assert_eq!(st.step(&truth, &[]), out);
    assert_eq!(at, *path.last().unwrap());
    let steps = st.steps();
    // ... until an escape puts it past the obstacle, where it resumes to the goal.
    st.resume_at([27.0, 20.0, 0.0]);
    let (_, out) = fly(&mut st, &truth);
    assert_eq!(out, StepOutcome::Reached { goal: s.goal });
    assert_eq!(st.steps(), steps + 15, "16 m from the goal: 15 steps of 0.5 m, then the goal itself");
    // The field's direction is available for the hybrid's exit test.
    let d = st.direction_at([10.0, 20.0, 0.0], &truth, &[]);
    assert!(d.dir.unwrap()[0] > 0.0 && d.force > 0.0);
}

#[test]
fn a_step_never_enters_an_obstacle_even_when_the_repulsion_is_too_weak() {
    // With a negligible eta the attraction drives the UAV straight at the wall; the
    // certified step check shortens or slides the step, and the path never touches it.
    let s = scn(r#"
        [world]
        bounds = [[0, 40], [0, 40]]
        [[world.obstacles]]
        kind = "box"
        min = [18, 5]
        max = [20, 35]
        [[world.obstacles]]
        kind = "circle"
        center = [30, 30]
        radius = 3
        [mission]
        start = [3, 21]
        goal = [36, 19]
    "#);
    let truth = ObstacleSet::from_world(&s.world, s.uav.inflation()).unwrap();
    for planner in ["apf_classic", "apf_improved", "apf3d_planes"] {
        let mut cfg = PlannerConfig::named(planner);
        let gain = if planner == "apf3d_planes" { "eta1" } else { "eta" };
        cfg.params.insert(gain.into(), ParamValue::Float(1e-9));
        let p = planners::plan(&s, &cfg).unwrap();
        assert_ne!(p.status, Status::Exact, "{planner}");
        let c = path_min_clearance(&truth, &p.path.points);
        assert!((-1e-9..0.05).contains(&c), "{planner}: pressed against the wall but never into it ({c})");
    }
}

#[test]
fn the_bucket_index_answers_like_the_linear_scan() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
    let mut shapes = vec![];
    for i in 0..400 {
        let c = [rng.random_range(0.0..100.0), rng.random_range(0.0..100.0), rng.random_range(0.0..20.0)];
        let r = rng.random_range(0.3..4.0);
        shapes.push(match i % 4 {
            0 => Shape::Sphere { center: c, radius: r },
            1 => Shape::Box { min: c, max: [c[0] + r, c[1] + 2.0 * r, c[2] + r] },
            2 => Shape::Cylinder { center: [c[0], c[1], 0.0], radius: r, height: c[2] },
            _ => {
                Shape::Polygon { vertices: vec![[c[0], c[1]], [c[0] + r, c[1]], [c[0], c[1] + 3.0 * r]], height: None }
            }
        });
    }
    // One huge shape and one far outside the others' extent.
    shapes.push(Shape::Box { min: [-50.0, 40.0, 0.0], max: [150.0, 42.0, 5.0] });
    shapes.push(Shape::Sphere { center: [500.0, -300.0, 3.0], radius: 2.0 });
    let mut linear = ObstacleSet::empty(3, 0.7);
    let mut indexed = ObstacleSet::empty(3, 0.7);
    for s in &shapes[..200] {
        linear.push(s);
        indexed.push(s);
    }
    indexed.build_index();
    for s in &shapes[200..] {
        linear.push(s); // pushes after the index keep it current
        indexed.push(s);
    }
    for _ in 0..3000 {
        let p = [rng.random_range(-60.0..160.0), rng.random_range(-60.0..160.0), rng.random_range(0.0..25.0)];
        for cap in [0.5, 3.0, 20.0, f64::INFINITY] {
            assert_eq!(linear.clearance(p, cap), indexed.clearance(p, cap), "{p:?} cap {cap}");
        }
        let (mut a, mut b) = (vec![], vec![]);
        linear.for_each_within(p, 5.0, |s| a.push((s.clearance, s.normal)));
        indexed.for_each_within(p, 5.0, |s| b.push((s.clearance, s.normal)));
        let key = |v: &mut Vec<(f64, P3)>| v.sort_by(|x, y| x.partial_cmp(y).unwrap());
        key(&mut a);
        key(&mut b);
        assert_eq!(a, b, "{p:?}");
    }
    let p = [499.0, -300.0, 3.0];
    assert!((indexed.clearance(p, 10.0) - (-1.0 - 0.7)).abs() < 1e-12);
}
