//! 3D Jump Point Search (`GridMap::jps` on a 3D map, `search::jps3d`) against grid A*:
//! the same optimal cost (1e-9 relative) on random 3D grids under both corner rules
//! (a proptest, and a seeded sweep over densities), a valid cell-by-cell path (each step
//! a legal move under the corner rule, its length the cost), no path, budgets and
//! partial paths, row-major maps, and the published optimal lengths of the vendored
//! Warframe problems (MovingAI 3D: `Simple`, `Complex`, `A1`; a seeded sample by default,
//! every problem, A1's too, with `SKYROUTE_JPS3D_FULL=1`).

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use skyroute_core::grid::Grid;
use skyroute_core::movingai::{load_map, load_scenarios};
use skyroute_core::search::{GridAlgorithm, GridMap, GridPath, GridSearch, GridSearchOptions, SearchStatus};

#[path = "common/data.rs"]
mod data;

fn random_grid(size: [usize; 3], p: f64, seed: u64) -> Grid {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut g = Grid::new(3, size, [0.0; 3], 1.0);
    for b in g.blocked.iter_mut() {
        *b = rng.random_bool(p);
    }
    g
}

/// Checks that `p` runs from `s` (to `t` when found) through free cells, one legal move
/// at a time under the corner rule, and that its length is its cost.
fn assert_valid(map: &GridMap, p: &GridPath, s: [usize; 3], t: [usize; 3], cut: bool, what: &str) {
    assert_eq!(p.nodes.first(), Some(&s), "{what}: path starts elsewhere");
    if p.status == SearchStatus::Found {
        assert_eq!(p.nodes.last(), Some(&t), "{what}: path ends elsewhere");
    }
    let mut len = 0.0;
    for w in p.nodes.windows(2) {
        let (a, b) = (w[0], w[1]);
        let d: Vec<i64> = (0..3).map(|k| b[k] as i64 - a[k] as i64).collect();
        assert!(d.iter().all(|v| v.abs() <= 1) && d.iter().any(|&v| v != 0), "{what}: {a:?} -> {b:?} is not a move");
        assert!(map.is_free(b), "{what}: {b:?} is blocked");
        let k = d.iter().filter(|&&v| v != 0).count();
        if !cut {
            // Every cell of the box the move spans.
            for m in 0..8usize {
                let c: [usize; 3] = std::array::from_fn(|ax| if m >> ax & 1 == 1 { b[ax] } else { a[ax] });
                assert!(map.is_free(c), "{what}: {a:?} -> {b:?} cuts the corner {c:?}");
            }
        }
        len += map.resolution * [0.0, 1.0, 2f64.sqrt(), 3f64.sqrt()][k];
    }
    assert!((len - p.cost).abs() <= 1e-9 * len.max(1.0), "{what}: path length {len} vs cost {}", p.cost);
}

/// A* and JPS from `s` to `t` on `map` under `cut`: the same status and cost, a valid
/// JPS path. Returns whether a path was found.
fn compare(map: &GridMap, s: [usize; 3], t: [usize; 3], cut: bool, what: &str) -> bool {
    let opts = GridSearchOptions { corner_cutting: cut, ..Default::default() };
    let a = map.astar(s, t, &opts, &mut GridSearch::new()).unwrap();
    let j = map.jps(s, t, &opts, &mut GridSearch::new()).unwrap();
    let what = format!("{what} {s:?} -> {t:?} cut {cut}");
    assert_eq!(a.status, j.status, "{what}");
    assert_valid(map, &j, s, t, cut, &what);
    if a.status == SearchStatus::Found {
        assert!((a.cost - j.cost).abs() <= 1e-9 * a.cost.max(1.0), "{what}: jps {} vs astar {}", j.cost, a.cost);
        assert!(j.expansions <= a.expansions.max(1) * 4, "{what}: jps expanded {} vs {}", j.expansions, a.expansions);
        true
    } else {
        assert_eq!(a.status, SearchStatus::NoPath, "{what}");
        false
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig {
        cases: std::env::var("SKYROUTE_PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256),
        failure_persistence: None,
        ..Default::default()
    })]

    /// 3D JPS finds A*'s optimal cost on random grids of random size, density, start and
    /// goal, under both corner rules, with a legal path.
    #[test]
    fn jps3d_matches_astar(
        seed in 0u64..1_000_000,
        p in 0.0..0.5f64,
        sx in 1usize..14, sy in 1usize..12, sz in 1usize..10,
        ends in proptest::prelude::any::<[u16; 6]>(),
    ) {
        let size = [sx, sy, sz];
        let mut g = random_grid(size, p, seed);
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
        let map = GridMap::new(&g).unwrap();
        for cut in [false, true] {
            compare(&map, s, t, cut, &format!("seed {seed} p {p:.3} size {size:?}"));
        }
    }
}

#[test]
fn jps3d_matches_astar_on_seeded_grids() {
    // Structured worlds too: random boxes (walls, floors, pillars) in an open volume.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    let (mut found, mut none) = (0, 0);
    for seed in 0..60u64 {
        let size = [rng.random_range(4..24), rng.random_range(4..24), rng.random_range(2..16)];
        let mut g = if seed % 2 == 0 {
            random_grid(size, [0.05, 0.15, 0.3, 0.45][seed as usize / 2 % 4], seed)
        } else {
            Grid::new(3, size, [0.0; 3], 1.0)
        };
        if seed % 2 == 1 {
            for _ in 0..rng.random_range(1..10) {
                let lo: Vec<usize> = (0..3).map(|a| rng.random_range(0..size[a])).collect();
                let hi: Vec<usize> = (0..3).map(|a| (lo[a] + rng.random_range(0..size[a])).min(size[a] - 1)).collect();
                let thin = rng.random_range(0..3);
                for z in lo[2]..=hi[2] {
                    for y in lo[1]..=hi[1] {
                        for x in lo[0]..=hi[0] {
                            if [x, y, z][thin] == lo[thin] {
                                let i = g.index([x, y, z]);
                                g.blocked[i] = true;
                            }
                        }
                    }
                }
            }
        }
        for _ in 0..6 {
            let s = [rng.random_range(0..size[0]), rng.random_range(0..size[1]), rng.random_range(0..size[2])];
            let t = [rng.random_range(0..size[0]), rng.random_range(0..size[1]), rng.random_range(0..size[2])];
            for c in [s, t] {
                let i = g.index(c);
                g.blocked[i] = false;
            }
            let map = GridMap::new(&g).unwrap();
            for cut in [false, true] {
                if compare(&map, s, t, cut, &format!("seed {seed} size {size:?}")) {
                    found += 1;
                } else {
                    none += 1;
                }
            }
        }
    }
    assert!(found > 500 && none > 2, "found {found}, no path {none}");
}

#[test]
fn jps3d_open_space_and_row_major() {
    // Open space away from the border: the canonical path, few jump points (the cells
    // next to the grid's border are jump points, as next to any obstacle).
    let g = Grid::new(3, [30, 20, 10], [0.0; 3], 0.5);
    let map = GridMap::new(&g).unwrap();
    let opts = GridSearchOptions::default();
    let (s, t) = ([1, 1, 1], [28, 14, 5]);
    let j = map.jps(s, t, &opts, &mut GridSearch::new()).unwrap();
    let a = map.astar(s, t, &opts, &mut GridSearch::new()).unwrap();
    assert_eq!(j.status, SearchStatus::Found);
    let want = 0.5 * (14.0 + 9.0 * 2f64.sqrt() + 4.0 * 3f64.sqrt());
    assert!((j.cost - want).abs() < 1e-12, "{} vs {want}", j.cost);
    assert!(j.expansions < a.expansions, "{} expansions in open space, A* {}", j.expansions, a.expansions);
    assert_eq!(j.nodes.len(), 28);
    assert_valid(&map, &j, s, t, false, "open space");
    // A row-major array: coordinates in the array's order, the same costs as A*.
    for seed in 0..10u64 {
        let g = random_grid([9, 7, 5], 0.3, 40 + seed);
        let occ: Vec<bool> = (0..9)
            .flat_map(|x| (0..7).flat_map(move |y| (0..5).map(move |z| (x, y, z))))
            .map(|(x, y, z)| g.blocked[g.index([x, y, z])])
            .collect();
        let rm = GridMap::from_row_major(&[9, 7, 5], &occ, |b| b).unwrap();
        let (s, t) = ([0, 0, 0], [8, 6, 4]);
        if rm.is_free(s) && rm.is_free(t) {
            for cut in [false, true] {
                compare(&rm, s, t, cut, &format!("row-major seed {seed}"));
            }
        }
    }
}

#[test]
fn jps3d_budgets_and_partial_paths() {
    // A wall at x = 10 with one hole far away: the search needs many jump points.
    let mut g = Grid::new(3, [20, 20, 20], [0.0; 3], 1.0);
    for z in 0..20 {
        for y in 0..20 {
            if (y, z) != (19, 19) {
                let i = g.index([10, y, z]);
                g.blocked[i] = true;
            }
        }
    }
    let map = GridMap::new(&g).unwrap();
    let (s, t) = ([0, 0, 0], [19, 0, 0]);
    let full = map.jps(s, t, &GridSearchOptions::default(), &mut GridSearch::new()).unwrap();
    assert_eq!(full.status, SearchStatus::Found);
    assert!(full.expansions > 2);
    let opts = GridSearchOptions { max_expansions: Some(2), ..Default::default() };
    let p = map.jps(s, t, &opts, &mut GridSearch::new()).unwrap();
    assert_eq!(p.status, SearchStatus::Budget);
    assert_eq!(p.expansions, 2);
    // The partial path is a legal walk from the start.
    assert_valid(&map, &p, s, t, false, "budget");
    // Walled in: no path.
    let i = g.index([10, 19, 19]);
    g.blocked[i] = true;
    let map = GridMap::new(&g).unwrap();
    let p = map.jps(s, t, &GridSearchOptions::default(), &mut GridSearch::new()).unwrap();
    assert_eq!(p.status, SearchStatus::NoPath);
    // Start on the goal, and bad input as A*'s.
    let p = map.jps(s, s, &GridSearchOptions::default(), &mut GridSearch::new()).unwrap();
    assert_eq!((p.status, p.cost, p.nodes.len()), (SearchStatus::Found, 0.0, 1));
    let e = map.jps([10, 0, 0], t, &GridSearchOptions::default(), &mut GridSearch::new()).unwrap_err();
    assert_eq!(e.field(), "start");
    let e = map.jps(s, [20, 0, 0], &GridSearchOptions::default(), &mut GridSearch::new()).unwrap_err();
    assert_eq!(e.field(), "goal");
    let bad = GridSearchOptions { heuristic_weight: 0.5, ..Default::default() };
    assert_eq!(map.jps(s, t, &bad, &mut GridSearch::new()).unwrap_err().field(), "heuristic_weight");
    // `jps` by name runs it on a 3D map; `auto` stays A* in 3D (see `auto_is_jps`).
    assert!(map.supports_jps() && !map.auto_is_jps());
    let o = GridSearchOptions::default();
    let j = map.search(GridAlgorithm::Jps, s, [9, 19, 19], &o, &mut GridSearch::new()).unwrap();
    let a = map.search(GridAlgorithm::Auto, s, [9, 19, 19], &o, &mut GridSearch::new()).unwrap();
    assert_eq!((j.status, a.status), (SearchStatus::Found, SearchStatus::Found));
    assert!((j.cost - a.cost).abs() < 1e-9 * a.cost);
}

/// Every problem (or a seeded sample of `n`) of a Warframe map against its published
/// optimum, no corner cutting, as `movingai_optimal.rs` checks A*.
fn warframe(map: &str, n: Option<usize>) {
    let grid = load_map(&data::movingai(&format!("3d/{map}"))).unwrap();
    let gm = GridMap::new(&grid).unwrap();
    let mut all = load_scenarios(&data::movingai(&format!("3d/{map}.3dscen"))).unwrap();
    if let Some(n) = n.filter(|&n| n < all.len()) {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(20_261_215);
        let mut idx = sample(&mut rng, all.len(), n).into_vec();
        idx.sort_unstable();
        all = idx.into_iter().map(|i| all[i].clone()).collect();
    }
    let opts = GridSearchOptions::default();
    let mut search = GridSearch::for_map(&gm);
    let mut bad = Vec::new();
    let (mut ta, mut tj) = (std::time::Duration::ZERO, std::time::Duration::ZERO);
    let (mut ea, mut ej) = (0, 0);
    for p in &all {
        let t0 = std::time::Instant::now();
        let a = gm.astar(p.start, p.goal, &opts, &mut search).unwrap();
        let t1 = std::time::Instant::now();
        let r = gm.jps(p.start, p.goal, &opts, &mut search).unwrap();
        tj += t1.elapsed();
        ta += t1 - t0;
        ea += a.expansions;
        ej += r.expansions;
        let tol = 0.5 * p.optimal_precision + 1e-9 * p.optimal;
        if r.status != SearchStatus::Found || (r.cost - p.optimal).abs() > tol {
            bad.push(format!("{:?} -> {:?}: {:?} {} vs {}", p.start, p.goal, r.status, r.cost, p.optimal));
        }
    }
    // Printed, not asserted (speed is the bench's): `--nocapture` shows it.
    eprintln!("{map}: {} problems, A* {ta:.2?} ({ea} expansions), JPS {tj:.2?} ({ej} jump points)", all.len());
    assert!(
        bad.is_empty(),
        "{map}: {} of {} not optimal:\n{}",
        bad.len(),
        all.len(),
        bad[..bad.len().min(20)].join("\n")
    );
}

fn full() -> bool {
    std::env::var("SKYROUTE_JPS3D_FULL").is_ok_and(|v| v == "1")
}

#[test]
fn warframe_simple() {
    warframe("Simple.3dmap", if full() { None } else { Some(40) });
}

#[test]
fn warframe_complex() {
    warframe("Complex.3dmap", if full() { None } else { Some(15) });
}

#[test]
fn warframe_a1() {
    // A1 (89 M nodes, long paths through open volumes) takes about a minute per problem
    // for 3D JPS on a loaded 2-core machine: only with `SKYROUTE_JPS3D_FULL=1`.
    if full() {
        warframe("A1.3dmap", None);
    }
}
