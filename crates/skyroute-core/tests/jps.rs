//! Jump Point Search (`GridMap::jps`) against grid A*: the same optimal cost on seeded
//! random 2D grids under both corner rules, a valid cell-by-cell path, no-path, budget,
//! deadline and weight behaviour, bad input, and the MovingAI published optimal lengths
//! (no corner cutting) on a sample of the 2D problems.

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use skyroute_core::grid::Grid;
use skyroute_core::movingai::{load_map, load_scenarios};
use skyroute_core::search::{GridMap, GridPath, GridSearch, GridSearchOptions, SearchStatus};

#[path = "common/data.rs"]
mod data;

fn random_grid(size: [usize; 2], p: f64, seed: u64) -> Grid {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut g = Grid::new(2, [size[0], size[1], 1], [0.0; 3], 1.0);
    for b in g.blocked.iter_mut() {
        *b = rng.random_bool(p);
    }
    g
}

fn grid2(rows: &[&str]) -> Grid {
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

/// Checks that `p` runs from `s` to `t` (when found) through free cells, one legal move
/// at a time under the corner rule, and that its length is its cost.
fn assert_valid(map: &GridMap, p: &GridPath, s: [usize; 3], t: [usize; 3], cut: bool, what: &str) {
    assert_eq!(p.nodes.first(), Some(&s), "{what}: path starts elsewhere");
    if p.status == SearchStatus::Found {
        assert_eq!(p.nodes.last(), Some(&t), "{what}: path ends elsewhere");
    }
    let mut len = 0.0;
    for w in p.nodes.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dx = b[0] as i64 - a[0] as i64;
        let dy = b[1] as i64 - a[1] as i64;
        assert!(
            dx.abs() <= 1 && dy.abs() <= 1 && (dx, dy) != (0, 0) && a[2] == 0 && b[2] == 0,
            "{what}: {a:?} -> {b:?} is not a move"
        );
        assert!(map.is_free(b), "{what}: {b:?} is blocked");
        if dx != 0 && dy != 0 {
            if !cut {
                let c1 = [b[0], a[1], 0];
                let c2 = [a[0], b[1], 0];
                assert!(map.is_free(c1) && map.is_free(c2), "{what}: {a:?} -> {b:?} cuts a corner");
            }
            len += std::f64::consts::SQRT_2;
        } else {
            len += 1.0;
        }
    }
    assert!((len - p.cost).abs() <= 1e-9 * len.max(1.0), "{what}: path length {len} vs cost {}", p.cost);
}

#[test]
fn jps_matches_astar_on_random_grids() {
    let (mut sa, mut sj) = (GridSearch::new(), GridSearch::new());
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let (mut found, mut none) = (0, 0);
    for seed in 0..150u64 {
        let density = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5][seed as usize % 6];
        let size = [rng.random_range(1..40), rng.random_range(1..40)];
        let g = random_grid(size, density, seed);
        let map = GridMap::new(&g).unwrap();
        for _ in 0..8 {
            let s = [rng.random_range(0..size[0]), rng.random_range(0..size[1]), 0];
            let t = [rng.random_range(0..size[0]), rng.random_range(0..size[1]), 0];
            if !map.is_free(s) || !map.is_free(t) {
                continue;
            }
            for cut in [false, true] {
                let opts = GridSearchOptions { corner_cutting: cut, ..Default::default() };
                let a = map.astar(s, t, &opts, &mut sa).unwrap();
                let j = map.jps(s, t, &opts, &mut sj).unwrap();
                let what = format!("seed {seed} size {size:?} {s:?} -> {t:?} cut {cut}");
                assert_eq!(a.status, j.status, "{what}");
                if a.status == SearchStatus::Found {
                    found += 1;
                    assert!(
                        (a.cost - j.cost).abs() <= 1e-9 * a.cost.max(1.0),
                        "{what}: jps {} vs astar {}",
                        j.cost,
                        a.cost
                    );
                    assert_valid(&map, &j, s, t, cut, &what);
                } else {
                    none += 1;
                    assert_eq!(a.status, SearchStatus::NoPath, "{what}");
                }
            }
        }
    }
    assert!(found > 500 && none > 20, "found {found}, no path {none}");
}

#[test]
fn jps_on_row_major_maps_and_resolution() {
    // A row-major map (axes reversed inside) and a grid with resolution 0.5.
    let mut search = GridSearch::new();
    for seed in 0..20u64 {
        let g = random_grid([31, 23], 0.3, 100 + seed);
        let occ: Vec<bool> =
            (0..31).flat_map(|x| (0..23).map(move |y| (x, y))).map(|(x, y)| g.blocked[g.index([x, y, 0])]).collect();
        let rm = GridMap::from_row_major(&[31, 23], &occ, |b| b).unwrap();
        let mut half = g.clone();
        half.resolution = 0.5;
        let hm = GridMap::new(&half).unwrap();
        let (s, t) = ([0, 0, 0], [30, 22, 0]);
        if !rm.is_free(s) || !rm.is_free(t) {
            continue;
        }
        for cut in [false, true] {
            let opts = GridSearchOptions { corner_cutting: cut, ..Default::default() };
            let a = rm.astar(s, t, &opts, &mut search).unwrap();
            let j = rm.jps(s, t, &opts, &mut search).unwrap();
            assert_eq!(a.status, j.status);
            if a.status == SearchStatus::Found {
                assert!((a.cost - j.cost).abs() <= 1e-9 * a.cost);
                assert_valid(&rm, &j, s, t, cut, "row-major");
                let h = hm.jps(s, t, &opts, &mut search).unwrap();
                assert!((h.cost - 0.5 * a.cost).abs() <= 1e-9 * a.cost);
            }
        }
    }
}

#[test]
fn jps_no_path_budget_deadline_and_weight() {
    let g = grid2(&["......", "...###", "...#..", "...#..", "...###"]);
    let map = GridMap::new(&g).unwrap();
    let mut search = GridSearch::new();
    for cut in [false, true] {
        let opts = GridSearchOptions { corner_cutting: cut, ..Default::default() };
        let r = map.jps([0, 0, 0], [5, 3, 0], &opts, &mut search).unwrap();
        // The goal's pocket is closed on every side and diagonal: no path either way.
        assert_eq!(r.status, SearchStatus::NoPath, "cut {cut}");
    }
    // Start == goal.
    let r = map.jps([1, 1, 0], [1, 1, 0], &GridSearchOptions::default(), &mut search).unwrap();
    assert_eq!((r.status, r.nodes.clone(), r.cost, r.expansions), (SearchStatus::Found, vec![[1, 1, 0]], 0.0, 0));

    let big = random_grid([300, 300], 0.3, 5);
    let mut big = big;
    for c in [[0, 0, 0], [299, 299, 0]] {
        let i = big.index(c);
        big.blocked[i] = false;
    }
    let bm = GridMap::new(&big).unwrap();
    let (s, t) = ([0, 0, 0], [299, 299, 0]);
    let full = bm.jps(s, t, &GridSearchOptions::default(), &mut search).unwrap();
    let a = bm.astar(s, t, &GridSearchOptions::default(), &mut search).unwrap();
    assert_eq!(full.status, a.status);
    if full.status == SearchStatus::Found {
        assert!(
            full.expansions > 5 && full.expansions < a.expansions,
            "jps {} vs astar {}",
            full.expansions,
            a.expansions
        );
        let w = GridSearchOptions { heuristic_weight: 1.5, ..Default::default() };
        let r = bm.jps(s, t, &w, &mut search).unwrap();
        assert_eq!(r.status, SearchStatus::Found);
        assert!(r.cost >= full.cost - 1e-9 && r.cost <= 1.5 * full.cost + 1e-9);
        assert_valid(&bm, &r, s, t, false, "weighted");
    }
    // Budget: at most `max_expansions` expansions, a valid partial path.
    let opts = GridSearchOptions { max_expansions: Some(3), ..Default::default() };
    let r = bm.jps(s, t, &opts, &mut search).unwrap();
    assert_eq!(r.status, SearchStatus::Budget);
    assert_eq!(r.expansions, 3);
    assert_valid(&bm, &r, s, t, false, "budget");
    let opts = GridSearchOptions { max_expansions: Some(0), ..Default::default() };
    let r = bm.jps(s, t, &opts, &mut search).unwrap();
    assert_eq!((r.status, r.nodes.clone()), (SearchStatus::Budget, vec![s]));
    // Deadline: a tiny deadline stops at the first check (expansion 0).
    std::thread::sleep(std::time::Duration::from_millis(2));
    let opts = GridSearchOptions { deadline_s: Some(1e-9), ..Default::default() };
    let r = bm.jps(s, t, &opts, &mut search).unwrap();
    assert_eq!(r.status, SearchStatus::Deadline);
}

#[test]
fn jps_bad_input_names_the_field() {
    // A 3D map runs 3D Jump Point Search (tests/jps3d.rs).
    let map3 = GridMap::new(&Grid::new(3, [4, 4, 4], [0.0; 3], 1.0)).unwrap();
    let r = map3.jps([0; 3], [3; 3], &GridSearchOptions::default(), &mut GridSearch::new()).unwrap();
    assert!((r.cost - 3.0 * 3f64.sqrt()).abs() < 1e-12);
    let map = GridMap::new(&grid2(&["..#", "..."])).unwrap();
    let mut search = GridSearch::new();
    let e = map.jps([2, 0, 0], [0, 0, 0], &GridSearchOptions::default(), &mut search).unwrap_err();
    assert_eq!(e.field(), "start");
    let e = map.jps([0, 0, 0], [5, 0, 0], &GridSearchOptions::default(), &mut search).unwrap_err();
    assert_eq!(e.field(), "goal");
    let w = GridSearchOptions { heuristic_weight: 0.5, ..Default::default() };
    assert_eq!(map.jps([0, 0, 0], [1, 1, 0], &w, &mut search).unwrap_err().field(), "heuristic_weight");
}

#[test]
fn jps_matches_movingai_optimal_lengths() {
    let mut search = GridSearch::new();
    for (name, n) in [("arena", 2000), ("Berlin_0_256", 300), ("Berlin_0_512", 300), ("maze512-1-0", 300)] {
        let (mp, sp) = (data::movingai(&format!("2d/{name}.map")), data::movingai(&format!("2d/{name}.map.scen")));
        let map = GridMap::new(&load_map(&mp).unwrap()).unwrap();
        let all = load_scenarios(&sp).unwrap();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(20_260_102);
        let mut idx = sample(&mut rng, all.len(), n.min(all.len())).into_vec();
        idx.sort_unstable();
        let opts = GridSearchOptions::default();
        for i in idx {
            let p = &all[i];
            let r = map.jps(p.start, p.goal, &opts, &mut search).unwrap();
            let tol = 0.5 * p.optimal_precision + 1e-9 * p.optimal;
            assert!(
                r.status == SearchStatus::Found && (r.cost - p.optimal).abs() <= tol,
                "{name} #{i} {:?} -> {:?}: {:?} cost {} vs optimal {}",
                p.start,
                p.goal,
                r.status,
                r.cost,
                p.optimal
            );
            assert_valid(&map, &r, p.start, p.goal, false, name);
        }
    }
}
