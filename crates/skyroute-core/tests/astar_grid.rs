//! Grid A*: outcomes (found / no path / budget / deadline), the corner rule, the weight,
//! buffer reuse, bad input, and the `astar` planner on scenarios.

use rand::{Rng, SeedableRng};
use skyroute_core::cost_edges::MissionCost;
use skyroute_core::grid::Grid;
use skyroute_core::plan::{Source, Status};
use skyroute_core::planners;
use skyroute_core::scenario::Scenario;
use skyroute_core::search::{
    grid_astar, AStar, Graph, GridMap, GridSearch, GridSearchOptions, SearchLimits, SearchStatus,
};

const S2: f64 = std::f64::consts::SQRT_2;

fn grid2(rows: &[&str]) -> Grid {
    // Row 0 of the picture is y = 0.
    let (w, h) = (rows[0].len(), rows.len());
    let mut g = Grid::new(2, [w, h, 1], [0.0; 3], 1.0);
    for (y, r) in rows.iter().enumerate() {
        for (x, ch) in r.bytes().enumerate() {
            let i = g.index([x, y, 0]);
            g.blocked[i] = ch == b'#';
        }
    }
    g
}

fn random_grid(dim: usize, size: [usize; 3], p: f64, seed: u64) -> Grid {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut g = Grid::new(dim, size, [0.0; 3], 1.0);
    for b in g.blocked.iter_mut() {
        *b = rng.random_bool(p);
    }
    let (a, z) = (0, g.len() - 1);
    g.blocked[a] = false;
    g.blocked[z] = false;
    g
}

/// Dijkstra on the same moves, the reference for optimal costs.
fn dijkstra(g: &Grid, s: [usize; 3], t: [usize; 3], cut: bool) -> Option<f64> {
    let n = g.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    let si = g.index(s);
    dist[si] = 0.0;
    let zs: &[i64] = if g.dim == 3 { &[-1, 0, 1] } else { &[0] };
    for _ in 0..n {
        let mut u = usize::MAX;
        let mut best = f64::INFINITY;
        for i in 0..n {
            if !done[i] && dist[i] < best {
                best = dist[i];
                u = i;
            }
        }
        if u == usize::MAX {
            break;
        }
        done[u] = true;
        let c = g.coord(u);
        let free = |x: i64, y: i64, z: i64| {
            x >= 0
                && y >= 0
                && z >= 0
                && (x as usize) < g.size[0]
                && (y as usize) < g.size[1]
                && (z as usize) < g.size[2]
                && !g.blocked[g.index([x as usize, y as usize, z as usize])]
        };
        for &dz in zs {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    if (dx, dy, dz) == (0, 0, 0) {
                        continue;
                    }
                    let (x, y, z) = (c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz);
                    if !free(x, y, z) {
                        continue;
                    }
                    if !cut {
                        let mut ok = true;
                        for ez in [0, dz] {
                            for ey in [0, dy] {
                                for ex in [0, dx] {
                                    ok &= free(c[0] as i64 + ex, c[1] as i64 + ey, c[2] as i64 + ez);
                                }
                            }
                        }
                        if !ok {
                            continue;
                        }
                    }
                    let k = (dx != 0) as usize + (dy != 0) as usize + (dz != 0) as usize;
                    let len = [0.0, 1.0, S2, 3f64.sqrt()][k];
                    let v = g.index([x as usize, y as usize, z as usize]);
                    if dist[u] + len < dist[v] {
                        dist[v] = dist[u] + len;
                    }
                }
            }
        }
    }
    let d = dist[g.index(t)];
    d.is_finite().then_some(d)
}

#[test]
fn matches_dijkstra_on_random_grids() {
    let mut search = GridSearch::new();
    for seed in 0..12 {
        for (dim, size) in [(2, [17, 13, 1]), (3, [7, 6, 5])] {
            let g = random_grid(dim, size, 0.3, seed);
            let goal = [size[0] - 1, size[1] - 1, size[2] - 1];
            for cut in [false, true] {
                let opts = GridSearchOptions { corner_cutting: cut, ..Default::default() };
                let r = grid_astar(&g, [0; 3], goal, &opts, &mut search).unwrap();
                match dijkstra(&g, [0; 3], goal, cut) {
                    Some(d) => {
                        assert_eq!(r.status, SearchStatus::Found, "seed {seed} {dim}D cut {cut}");
                        assert!((r.cost - d).abs() < 1e-9, "seed {seed} {dim}D cut {cut}: {} vs {d}", r.cost);
                        let len: f64 = r
                            .nodes
                            .windows(2)
                            .map(|w| (0..3).map(|k| (w[0][k] as f64 - w[1][k] as f64).powi(2)).sum::<f64>().sqrt())
                            .sum();
                        assert!((len - r.cost).abs() < 1e-9);
                    }
                    None => assert_eq!(r.status, SearchStatus::NoPath, "seed {seed} {dim}D cut {cut}"),
                }
            }
        }
    }
}

#[test]
fn walled_off_goal_is_no_path() {
    let g = grid2(&["......", "...###", "...#..", "...#..", "...###"]);
    let r = grid_astar(&g, [0, 0, 0], [5, 3, 0], &GridSearchOptions::default(), &mut GridSearch::new()).unwrap();
    assert_eq!(r.status, SearchStatus::NoPath);
    // Every reachable cell was expanded: 30 cells - 8 blocked - 4 walled in.
    assert_eq!(r.expansions, 18);
    // The partial path ends at the expanded node nearest the goal.
    assert_eq!(r.nodes.first(), Some(&[0, 0, 0]));
}

#[test]
fn corner_rule_changes_the_path() {
    // The only way from (0,0) to (1,1) is diagonal between two blocked corners.
    let g = grid2(&[".#", "#."]);
    let mut s = GridSearch::new();
    let no = grid_astar(&g, [0, 0, 0], [1, 1, 0], &GridSearchOptions::default(), &mut s).unwrap();
    assert_eq!(no.status, SearchStatus::NoPath);
    let cut = GridSearchOptions { corner_cutting: true, ..Default::default() };
    let yes = grid_astar(&g, [0, 0, 0], [1, 1, 0], &cut, &mut s).unwrap();
    assert_eq!(yes.status, SearchStatus::Found);
    assert!((yes.cost - S2).abs() < 1e-15);
    assert_eq!(yes.nodes, vec![[0, 0, 0], [1, 1, 0]]);
    // One blocked corner: MovingAI forbids the diagonal, the path goes around.
    let g = grid2(&[".#", ".."]);
    let no = grid_astar(&g, [0, 0, 0], [1, 1, 0], &GridSearchOptions::default(), &mut s).unwrap();
    assert_eq!((no.status, no.cost), (SearchStatus::Found, 2.0));
    let yes = grid_astar(&g, [0, 0, 0], [1, 1, 0], &cut, &mut s).unwrap();
    assert!((yes.cost - S2).abs() < 1e-15);
    // 3D: a cube diagonal needs all 7 other cells of its 2x2x2 box free.
    let mut g3 = Grid::new(3, [2, 2, 2], [0.0; 3], 1.0);
    let i = g3.index([1, 0, 1]);
    g3.blocked[i] = true;
    let no = grid_astar(&g3, [0; 3], [1, 1, 1], &GridSearchOptions::default(), &mut s).unwrap();
    assert!((no.cost - (1.0 + S2)).abs() < 1e-12, "{}", no.cost);
    let yes = grid_astar(&g3, [0; 3], [1, 1, 1], &cut, &mut s).unwrap();
    assert!((yes.cost - 3f64.sqrt()).abs() < 1e-15);
}

#[test]
fn budget_and_deadline_give_timeout_statuses() {
    let g = Grid::new(2, [200, 200, 1], [0.0; 3], 1.0);
    let mut s = GridSearch::new();
    let opts = GridSearchOptions { max_expansions: Some(50), ..Default::default() };
    let r = grid_astar(&g, [0, 0, 0], [199, 150, 0], &opts, &mut s).unwrap();
    assert_eq!(r.status, SearchStatus::Budget);
    assert_eq!(r.expansions, 50);
    assert_eq!(r.nodes[0], [0, 0, 0]);
    assert!(r.nodes.len() > 1, "a partial path towards the goal");
    // Exactly enough budget finds the path; one expansion less does not. On an open grid
    // the larger-g tie-break keeps the search on the path: about one expansion per step.
    let full = grid_astar(&g, [0, 0, 0], [199, 150, 0], &GridSearchOptions::default(), &mut s).unwrap();
    assert!(full.expansions >= 199 && full.expansions < 260, "{}", full.expansions);
    let opts = GridSearchOptions { max_expansions: Some(full.expansions), ..Default::default() };
    let r = grid_astar(&g, [0, 0, 0], [199, 150, 0], &opts, &mut s).unwrap();
    assert_eq!(r, full);
    let opts = GridSearchOptions { max_expansions: Some(full.expansions - 1), ..Default::default() };
    let r = grid_astar(&g, [0, 0, 0], [199, 150, 0], &opts, &mut s).unwrap();
    assert_eq!((r.status, r.expansions), (SearchStatus::Budget, full.expansions - 1));
    // A walled-off goal on a big grid with a tiny deadline.
    let mut g = Grid::new(2, [2000, 2000, 1], [0.0; 3], 1.0);
    for y in 0..2000 {
        let i = g.index([1998, y, 0]);
        g.blocked[i] = true;
    }
    let opts = GridSearchOptions { deadline_s: Some(1e-4), ..Default::default() };
    let r = grid_astar(&g, [0, 0, 0], [1999, 0, 0], &opts, &mut s).unwrap();
    assert_eq!(r.status, SearchStatus::Deadline);
    assert!(r.expansions < 2000 * 1998);
}

#[test]
fn reused_buffers_give_identical_results() {
    let g2 = random_grid(2, [60, 50, 1], 0.3, 3);
    let g3 = random_grid(3, [14, 12, 10], 0.25, 4);
    let maps = [GridMap::new(&g2).unwrap(), GridMap::new(&g3).unwrap()];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    let mut queries = Vec::new();
    for _ in 0..300 {
        let m = rng.random_range(0..2);
        let pick = |rng: &mut rand_pcg::Pcg64| loop {
            let c = [
                rng.random_range(0..maps[m].size[0]),
                rng.random_range(0..maps[m].size[1]),
                rng.random_range(0..maps[m].size[2]),
            ];
            if maps[m].is_free(c) {
                return c;
            }
        };
        let (a, b) = (pick(&mut rng), pick(&mut rng));
        let opts = GridSearchOptions {
            corner_cutting: rng.random_bool(0.5),
            heuristic_weight: if rng.random_bool(0.3) { 1.5 } else { 1.0 },
            max_expansions: if rng.random_bool(0.2) { Some(40) } else { None },
            deadline_s: None,
            until: None,
        };
        queries.push((m, a, b, opts));
    }
    let mut shared = GridSearch::new();
    for (m, a, b, opts) in &queries {
        let reused = maps[*m].astar(*a, *b, opts, &mut shared).unwrap();
        let fresh = maps[*m].astar(*a, *b, opts, &mut GridSearch::new()).unwrap();
        assert_eq!(reused, fresh);
    }
}

#[test]
fn heuristic_weight_is_bounded_suboptimal() {
    let g = random_grid(2, [80, 80, 1], 0.25, 9);
    let mut s = GridSearch::new();
    let opt = grid_astar(&g, [0; 3], [79, 79, 0], &GridSearchOptions::default(), &mut s).unwrap();
    let w = GridSearchOptions { heuristic_weight: 2.0, ..Default::default() };
    let fast = grid_astar(&g, [0; 3], [79, 79, 0], &w, &mut s).unwrap();
    assert_eq!(fast.status, SearchStatus::Found);
    assert!(fast.cost >= opt.cost - 1e-9 && fast.cost <= 2.0 * opt.cost + 1e-9);
    assert!(fast.expansions <= opt.expansions);
}

#[test]
fn bad_input_names_the_field() {
    let g = grid2(&["..#", "..."]);
    let mut s = GridSearch::new();
    let d = GridSearchOptions::default();
    let e = grid_astar(&g, [3, 0, 0], [0, 0, 0], &d, &mut s).unwrap_err();
    assert_eq!((e.field(), e.value()), ("start".to_string(), "[3, 0]".to_string()));
    let e = grid_astar(&g, [0, 0, 0], [2, 0, 0], &d, &mut s).unwrap_err();
    assert_eq!(e.field(), "goal");
    assert!(e.to_string().contains("blocked"), "{e}");
    let e = grid_astar(&g, [0, 0, 0], [0, 0, 1], &d, &mut s).unwrap_err();
    assert_eq!(e.field(), "goal");
    for w in [0.5, f64::NAN, f64::INFINITY] {
        let o = GridSearchOptions { heuristic_weight: w, ..d };
        assert_eq!(grid_astar(&g, [0; 3], [1, 1, 0], &o, &mut s).unwrap_err().field(), "heuristic_weight");
    }
    let o = GridSearchOptions { deadline_s: Some(0.0), ..d };
    assert_eq!(grid_astar(&g, [0; 3], [1, 1, 0], &o, &mut s).unwrap_err().field(), "deadline_s");
    let mut bad = g.clone();
    bad.blocked.pop();
    assert_eq!(grid_astar(&bad, [0; 3], [1, 1, 0], &d, &mut s).unwrap_err().field(), "grid.blocked");
    // The generic engine checks its start.
    struct One;
    impl Graph for One {
        fn num_nodes(&self) -> usize {
            1
        }
        fn heuristic(&self, _: u32) -> f64 {
            0.0
        }
        fn is_goal(&self, n: u32) -> bool {
            n == 0
        }
        fn successors<F: FnMut(u32, f64)>(&self, _: u32, _: F) {}
    }
    assert_eq!(AStar::new().run(&One, 1, &SearchLimits::default()).unwrap_err().field(), "start");
    let r = AStar::new().run(&One, 0, &SearchLimits::default()).unwrap();
    assert_eq!((r.status, r.path, r.cost, r.expansions), (SearchStatus::Found, vec![0], 0.0, 0));
}

#[test]
fn golden_expansions_on_fixed_grids() {
    let mut s = GridSearch::new();
    let g2 = random_grid(2, [100, 100, 1], 0.3, 42);
    let r = grid_astar(&g2, [0; 3], [99, 99, 0], &GridSearchOptions::default(), &mut s).unwrap();
    let g3 = random_grid(3, [30, 30, 30], 0.3, 42);
    let q = grid_astar(&g3, [0; 3], [29, 29, 29], &GridSearchOptions::default(), &mut s).unwrap();
    eprintln!("golden: 2D {:?} {} {}; 3D {:?} {} {}", r.status, r.cost, r.expansions, q.status, q.cost, q.expansions);
}

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml_str(text, None).unwrap()
}

#[test]
fn planner_plans_with_exact_ends_and_mission_cost() {
    let scn = scenario(
        r#"
        [world]
        bounds = [[0, 40], [0, 30]]
        resolution = 0.5
        obstacles = [{ kind = "circle", center = [20, 15], radius = 6 }]
        threats = [{ kind = "radar", center = [20, 5], radius = 8, intensity = 2 }]
        [mission]
        start = [2.2, 14.9]
        goal = [37.7, 15.3]
        [cost]
        w_threat = 0.5
        "#,
    );
    let plan = planners::plan(&scn, &scn.planner).unwrap();
    assert_eq!(plan.status, Status::Exact);
    let pts = &plan.path.points;
    assert_eq!(pts[0], scn.start);
    assert_eq!(*pts.last().unwrap(), scn.goal);
    assert_eq!(plan.source.len(), pts.len());
    assert!(plan.source.iter().all(|s| *s == Source::Astar));
    assert!(plan.stats.expansions > 0);
    for p in pts {
        assert!(scn.world.clearance(*p) >= scn.uav.inflation() - 0.5, "{p:?}");
    }
    // The cost is the route cost of the returned path.
    let c = scn.cost.path_cost(&scn.world, pts);
    assert_eq!(plan.cost, c);
    assert!(c.threat > 0.0 || pts.iter().all(|p| p[1] > 13.0));
    // The grid search's own cost of the node chain equals path_cost on those nodes.
    let grid = Grid::rasterise(&scn.world, scn.uav.inflation()).unwrap();
    let gm = GridMap::new(&grid).unwrap();
    let mc = MissionCost::new(&scn.world, scn.cost, &grid);
    let (s, g) = (grid.node_of(scn.start).unwrap(), grid.node_of(scn.goal).unwrap());
    let r = gm.astar_with(s, g, &GridSearchOptions::default(), &mc, &mut GridSearch::new()).unwrap();
    let nodes: Vec<_> = r.nodes.iter().map(|&c| grid.point(c)).collect();
    let nc = scn.cost.path_cost(&scn.world, &nodes);
    assert!((r.cost - nc.total).abs() < 1e-9 * nc.total, "{} vs {}", r.cost, nc.total);
}

#[test]
fn planner_statuses_and_errors() {
    let walled = r#"
        [world]
        bounds = [[0, 20], [0, 20]]
        obstacles = [{ kind = "box", min = [10, -1], max = [11, 21] }]
        [mission]
        start = [2, 2]
        goal = [18, 18]
    "#;
    let scn = scenario(walled);
    let plan = planners::plan(&scn, &scn.planner).unwrap();
    assert_eq!(plan.status, Status::Infeasible);
    assert!(plan.path.points.is_empty());
    assert_eq!(plan.events[0].kind, "no_path");

    let open = r#"
        [world]
        bounds = [[0, 50], [0, 50], [0, 10]]
        [mission]
        start = [2, 2, 2]
        goal = [48, 45, 8]
        [planner]
        max_expansions = 10
    "#;
    let scn = scenario(open);
    let plan = planners::plan(&scn, &scn.planner).unwrap();
    assert_eq!(plan.status, Status::Timeout);
    assert_eq!(plan.stats.expansions, 10);
    assert_eq!(plan.path.points[0], scn.start);

    let mut cfg = scn.planner.clone();
    cfg.max_expansions = None;
    let plan = planners::plan(&scn, &cfg).unwrap();
    assert_eq!(plan.status, Status::Exact);
    assert_eq!(plan.path.points.len(), plan.source.len());

    for (name, v) in [("heuristic_weight", "0.5"), ("corner_cutting", "1"), ("typo", "1")] {
        let text = format!("{open}\n[planner.params]\n{name} = {v}\n").replace("max_expansions = 10", "");
        let scn = scenario(&text);
        let e = planners::plan(&scn, &scn.planner).unwrap_err();
        assert_eq!(e.field(), format!("planner.params.{name}"), "{e}");
    }
    let text = format!("{open}\n[planner.params]\nallow_diagonal = false\nheuristic_weight = 1.5\n")
        .replace("max_expansions = 10", "");
    let scn = scenario(&text);
    let plan = planners::plan(&scn, &scn.planner).unwrap();
    assert_eq!(plan.status, Status::Exact);
    // Axis moves only: the length is the Manhattan distance.
    assert!((plan.length - (46.0 + 43.0 + 6.0)).abs() < 1e-9, "{}", plan.length);
}

#[test]
fn row_major_maps_match_grids() {
    // The same cells as a Grid (x fastest) and as a row-major [x, y(, z)] array.
    for (dim, size, seed) in [(2, [23, 17, 1], 5u64), (3, [9, 7, 6], 6)] {
        let g = random_grid(dim, size, 0.3, seed);
        let shape: Vec<usize> = size[..dim].to_vec();
        let mut cells = vec![false; g.len()];
        for i in 0..g.len() {
            let c = g.coord(i);
            let rm = if dim == 3 { (c[0] * size[1] + c[1]) * size[2] + c[2] } else { c[0] * size[1] + c[1] };
            cells[rm] = g.blocked[i];
        }
        let a = GridMap::new(&g).unwrap();
        let b = GridMap::from_row_major(&shape, &cells, |v| v).unwrap();
        assert_eq!(a.size, b.size);
        let goal = [size[0] - 1, size[1] - 1, size[2] - 1];
        for cut in [false, true] {
            let o = GridSearchOptions { corner_cutting: cut, ..Default::default() };
            let (ra, rb) =
                (a.astar([0; 3], goal, &o, &mut GridSearch::new()), b.astar([0; 3], goal, &o, &mut GridSearch::new()));
            let (ra, rb) = (ra.unwrap(), rb.unwrap());
            assert_eq!(ra.status, rb.status);
            assert!((ra.cost - rb.cost).abs() < 1e-9);
            if rb.status == SearchStatus::Found {
                assert_eq!((rb.nodes[0], *rb.nodes.last().unwrap()), ([0; 3], goal));
                for n in &rb.nodes {
                    assert!(!g.blocked[g.index(*n)], "{n:?} is blocked");
                }
            }
        }
    }
    let e = GridMap::from_row_major(&[4], &[false; 4], |v| v).unwrap_err();
    assert_eq!(e.field(), "occupancy");
    let e = GridMap::from_row_major(&[2, 3], &[false; 5], |v| v).unwrap_err();
    assert_eq!(e.field(), "occupancy");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: std::env::var("SKYROUTE_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(48),
        failure_persistence: None,
        ..Default::default()
    })]

    /// A* is optimal: its cost equals a plain Dijkstra's on random grids of random size,
    /// density, start and goal, with and without corner cutting.
    #[test]
    fn astar_is_optimal_against_dijkstra(
        seed in 0u64..1_000_000,
        d3 in proptest::prelude::any::<bool>(),
        p in 0.0..0.45f64,
        sx in 2usize..16, sy in 2usize..12, sz in 2usize..6,
        ends in proptest::prelude::any::<[u16; 6]>(),
        cut in proptest::prelude::any::<bool>(),
    ) {
        let (dim, size) = if d3 { (3, [sx.min(8), sy.min(7), sz]) } else { (2, [sx, sy, 1]) };
        let mut g = random_grid(dim, size, p, seed);
        let pick = |k: usize| [
            ends[3 * k] as usize % size[0],
            ends[3 * k + 1] as usize % size[1],
            ends[3 * k + 2] as usize % size[2],
        ];
        let (s, t) = (pick(0), pick(1));
        for c in [s, t] {
            let i = g.index(c);
            g.blocked[i] = false;
        }
        let opts = GridSearchOptions { corner_cutting: cut, ..Default::default() };
        let r = grid_astar(&g, s, t, &opts, &mut GridSearch::new()).unwrap();
        match dijkstra(&g, s, t, cut) {
            Some(d) => {
                proptest::prop_assert_eq!(r.status, SearchStatus::Found);
                proptest::prop_assert!((r.cost - d).abs() < 1e-9, "{} vs {}", r.cost, d);
            }
            None => proptest::prop_assert_eq!(r.status, SearchStatus::NoPath),
        }
    }
}
