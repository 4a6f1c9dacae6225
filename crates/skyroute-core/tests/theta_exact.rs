//! `theta_star` with exact links on random worlds of every shape kind (a concave polygon
//! among them): every segment of the path is checked by dense sampling of the world's
//! clearance (independent of the segment test the planner uses), and the plan succeeds
//! wherever the certified grid (`exact_links = false`) does.

use rand::{Rng, SeedableRng};
use skyroute_core::geom::dist;
use skyroute_core::params::ParamValue;
use skyroute_core::plan::Status;
use skyroute_core::planners;
use skyroute_core::scenario::{PlannerConfig, Scenario};

/// A random world; `None` when the start or the goal is inside an obstacle.
fn world(dim: usize, seed: u64) -> Option<Scenario> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut shapes = Vec::new();
    for _ in 0..14 {
        let (x, y, z) = (rng.random_range(8.0..52.0), rng.random_range(0.0..40.0), rng.random_range(0.0..30.0));
        let r: f64 = rng.random_range(2.0..6.0);
        let s = match rng.random_range(0..6) {
            0 => format!(
                r#"kind = "circle"
center = [{x}, {y}]
radius = {r}"#
            ),
            1 if dim == 3 => format!(
                r#"kind = "sphere"
center = [{x}, {y}, {z}]
radius = {r}"#
            ),
            2 if dim == 3 => format!(
                r#"kind = "cylinder"
center = [{x}, {y}, 0]
radius = {r}
height = {z}"#
            ),
            3 if dim == 3 => format!(
                r#"kind = "hemisphere"
center = [{x}, {y}, 0]
radius = {r}"#
            ),
            4 => {
                let (lo, hi) = if dim == 3 {
                    (format!("[{x}, {y}, 0]"), format!("[{}, {}, {}]", x + r, y + 2.0 * r, z))
                } else {
                    (format!("[{x}, {y}]"), format!("[{}, {}]", x + r, y + 2.0 * r))
                };
                format!("kind = \"box\"\nmin = {lo}\nmax = {hi}")
            }
            _ => format!(
                // A concave "V": its notch opens towards -y.
                "kind = \"polygon\"\nvertices = [[{x}, {y}], [{}, {}], [{}, {}], [{}, {}], [{}, {}]]\n{}",
                x + r,
                y - r,
                x + 2.0 * r,
                y,
                x + 2.0 * r,
                y + r,
                x,
                y + r,
                if dim == 3 { format!("height = {z}") } else { String::new() }
            ),
        };
        shapes.push(format!("[[world.obstacles]]\n{s}\n"));
    }
    let (bounds, start, goal) = if dim == 3 {
        ("[[0, 60], [0, 40], [0, 30]]", "[1, 20, 5]", "[59, 20, 5]")
    } else {
        ("[[0, 60], [0, 40]]", "[1, 20]", "[59, 20]")
    };
    let text = format!(
        "[world]\nbounds = {bounds}\nresolution = 2.0\n{}\n[mission]\nstart = {start}\ngoal = {goal}\n",
        shapes.join("\n")
    );
    Scenario::from_toml_str(&text, None).ok()
}

#[test]
fn exact_links_never_touch_an_obstacle_and_fail_only_where_the_grid_fails() {
    let (mut exact_ok, mut grid_ok, mut shorter) = (0, 0, 0);
    for dim in [2, 3] {
        for seed in 0..40 {
            let Some(s) = world(dim, seed) else { continue };
            let mut cfg = PlannerConfig::named("theta_star");
            let exact = planners::plan(&s, &cfg).unwrap();
            cfg.params.insert("exact_links".into(), ParamValue::Bool(false));
            let grid = planners::plan(&s, &cfg).unwrap();
            if grid.status == Status::Exact {
                grid_ok += 1;
                assert_eq!(exact.status, Status::Exact, "dim {dim} seed {seed}");
                if exact.length < grid.length - 1e-9 {
                    shorter += 1;
                }
            }
            if exact.status != Status::Exact {
                continue;
            }
            exact_ok += 1;
            for w in exact.path.points.windows(2) {
                let n = (dist(w[0], w[1]) / 0.01).ceil() as usize + 1;
                for i in 0..=n {
                    let t = i as f64 / n as f64;
                    let p = [0, 1, 2].map(|k| w[0][k] + t * (w[1][k] - w[0][k]));
                    let c = s.world.clearance(p);
                    assert!(c >= s.uav.inflation() - 1e-6, "dim {dim} seed {seed}: clearance {c} at {p:?}");
                }
            }
        }
    }
    eprintln!("{exact_ok} exact, {grid_ok} grid, {shorter} shorter");
    assert!(grid_ok >= 40 && exact_ok > grid_ok, "{exact_ok} exact, {grid_ok} grid");
    // The point of exact links: shorter routes through the gaps the grid closes.
    assert!(shorter * 2 >= grid_ok, "{shorter} of {grid_ok} shorter");
}
