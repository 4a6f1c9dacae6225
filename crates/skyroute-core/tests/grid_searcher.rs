//! `GridSearcher` and `CellCosts`: A* on per-cell multipliers against a plain Dijkstra on
//! seeded random 2D and 3D grids under both corner rules, `search_many` equal to one
//! search at a time and in order, `auto` against A*, the memory budget, and bad costs.

use rand::{Rng, SeedableRng};
use skyroute_core::search::{
    CellCosts, GridAlgorithm, GridMap, GridSearch, GridSearchOptions, GridSearcher, SearchStatus,
};
use skyroute_core::termination::MemoryBudget;
use std::collections::BinaryHeap;

/// A row-major occupancy (`[x][y](z)`, C order) and its shape.
fn random_occ(rng: &mut rand_pcg::Pcg64, dim: usize, p: f64) -> (Vec<usize>, Vec<u8>) {
    let shape: Vec<usize> = (0..dim).map(|_| rng.random_range(1..if dim == 2 { 14 } else { 7 })).collect();
    let n = shape.iter().product();
    (shape, (0..n).map(|_| u8::from(rng.random_bool(p))).collect())
}

/// Row-major index of `c` in `shape`.
fn flat(shape: &[usize], c: &[usize]) -> usize {
    c.iter().zip(shape).fold(0, |i, (&x, &n)| i * n + x)
}

/// Dijkstra on the same moves, corner rule and costs (move length times the target's
/// multiplier): the reference optimum.
fn dijkstra(shape: &[usize], occ: &[u8], costs: &[f64], s: &[usize], t: &[usize], cut: bool) -> Option<f64> {
    let dim = shape.len();
    let n = occ.len();
    let mut dist = vec![f64::INFINITY; n];
    let coord = |mut i: usize| {
        let mut c = vec![0; dim];
        for k in (0..dim).rev() {
            c[k] = i % shape[k];
            i /= shape[k];
        }
        c
    };
    let free = |c: &[i64]| {
        c.iter().zip(shape).all(|(&x, &m)| x >= 0 && (x as usize) < m) && {
            let u: Vec<usize> = c.iter().map(|&x| x as usize).collect();
            occ[flat(shape, &u)] == 0
        }
    };
    let mut heap = BinaryHeap::new();
    let si = flat(shape, s);
    dist[si] = 0.0;
    heap.push((std::cmp::Reverse(0u64), si));
    let deltas: Vec<Vec<i64>> = (0..3i64.pow(dim as u32))
        .map(|mut k| {
            (0..dim)
                .map(|_| {
                    let d = k % 3 - 1;
                    k /= 3;
                    d
                })
                .collect::<Vec<i64>>()
        })
        .filter(|d| d.iter().any(|&v| v != 0))
        .collect();
    while let Some((std::cmp::Reverse(kb), i)) = heap.pop() {
        let d = f64::from_bits(kb);
        if d > dist[i] {
            continue;
        }
        let c = coord(i);
        for dl in &deltas {
            let to: Vec<i64> = c.iter().zip(dl).map(|(&x, &e)| x as i64 + e).collect();
            if !free(&to) {
                continue;
            }
            if !cut {
                // Every cell of the box the move spans.
                let ok = (1..(1 << dim)).all(|mask: usize| {
                    let cc: Vec<i64> =
                        (0..dim).map(|k| c[k] as i64 + if mask >> k & 1 == 1 { dl[k] } else { 0 }).collect();
                    free(&cc)
                });
                if !ok {
                    continue;
                }
            }
            let u: Vec<usize> = to.iter().map(|&x| x as usize).collect();
            let j = flat(shape, &u);
            let len = (dl.iter().filter(|&&v| v != 0).count() as f64).sqrt();
            let nd = d + len * costs[j];
            if nd < dist[j] {
                dist[j] = nd;
                heap.push((std::cmp::Reverse(nd.to_bits()), j));
            }
        }
    }
    let ti = flat(shape, t);
    dist[ti].is_finite().then_some(dist[ti])
}

#[test]
fn costs_are_optimal_against_dijkstra() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    let (mut found, mut none) = (0, 0);
    for round in 0..160 {
        let dim = if round % 2 == 0 { 2 } else { 3 };
        let (shape, occ) = random_occ(&mut rng, dim, 0.25);
        let costs: Vec<f64> =
            (0..occ.len()).map(|_| if rng.random_bool(0.5) { 1.0 } else { rng.random_range(1.0..6.0) }).collect();
        let cut = round % 4 >= 2;
        let map = GridMap::from_row_major(&shape, &occ, |v| v != 0).unwrap();
        let cc = CellCosts::new(&map, &costs, |c| c).unwrap();
        let searcher = GridSearcher::new(map, Some(cc), cut, MemoryBudget::default()).unwrap();
        for _ in 0..6 {
            let s: Vec<usize> = shape.iter().map(|&n| rng.random_range(0..n)).collect();
            let t: Vec<usize> = shape.iter().map(|&n| rng.random_range(0..n)).collect();
            if occ[flat(&shape, &s)] != 0 || occ[flat(&shape, &t)] != 0 {
                continue;
            }
            let c3 = |v: &[usize]| [v[0], v[1], if dim == 3 { v[2] } else { 0 }];
            let r = searcher.search(c3(&s), c3(&t), GridAlgorithm::Auto, &GridSearchOptions::default()).unwrap();
            match dijkstra(&shape, &occ, &costs, &s, &t, cut) {
                Some(d) => {
                    found += 1;
                    assert_eq!(r.status, SearchStatus::Found, "round {round}: {s:?} -> {t:?}");
                    assert!((r.cost - d).abs() <= 1e-9 * d.max(1.0), "round {round}: cost {} vs {d}", r.cost);
                }
                None => {
                    none += 1;
                    assert_eq!(r.status, SearchStatus::NoPath, "round {round}");
                }
            }
        }
    }
    assert!(found > 200 && none > 10, "{found} found, {none} without a path");
}

#[test]
fn search_many_is_search_in_order_and_auto_is_optimal() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    for dim in [2, 3] {
        let shape = if dim == 2 { vec![60, 45] } else { vec![20, 18, 15] };
        let n: usize = shape.iter().product();
        let occ: Vec<u8> = (0..n).map(|_| u8::from(rng.random_bool(0.25))).collect();
        let map = GridMap::from_row_major(&shape, &occ, |v| v != 0).unwrap();
        let s = GridSearcher::new(map.clone(), None, false, MemoryBudget::default()).unwrap();
        let mut pairs = Vec::new();
        while pairs.len() < 60 {
            let a: Vec<usize> = shape.iter().map(|&m| rng.random_range(0..m)).collect();
            let b: Vec<usize> = shape.iter().map(|&m| rng.random_range(0..m)).collect();
            let c3 = |v: &[usize]| [v[0], v[1], if dim == 3 { v[2] } else { 0 }];
            pairs.push((c3(&a), c3(&b)));
        }
        let opts = GridSearchOptions::default();
        let many = s.search_many(&pairs, GridAlgorithm::Astar, &opts, Some(2));
        let auto = s.search_many(&pairs, GridAlgorithm::Auto, &opts, None);
        let mut buf = GridSearch::new();
        for (k, &(a, b)) in pairs.iter().enumerate() {
            let one = map.astar(a, b, &opts, &mut buf);
            match (&one, &many[k], &auto[k]) {
                (Ok(x), Ok(y), Ok(z)) => {
                    assert_eq!((x.status, &x.nodes, x.cost), (y.status, &y.nodes, y.cost), "{dim}D pair {k}");
                    assert_eq!(x.status, z.status, "{dim}D pair {k}: {a:?} -> {b:?} {x:?} vs {z:?}");
                    if x.status == SearchStatus::Found {
                        assert!((x.cost - z.cost).abs() <= 1e-9 * x.cost.max(1.0), "{dim}D pair {k}: auto");
                    }
                }
                (Err(x), Err(y), Err(z)) => assert!(x == y && y == z),
                _ => panic!("{dim}D pair {k}: {one:?} vs {:?} vs {:?}", many[k], auto[k]),
            }
        }
    }
}

#[test]
fn memory_budget_and_bad_costs() {
    let map = GridMap::from_row_major(&[100, 100], &[0u8; 10_000], |v| v != 0).unwrap();
    let e = GridSearcher::new(map.clone(), None, false, MemoryBudget::from_bytes(10_000)).unwrap_err();
    assert_eq!(e.field(), "occupancy");
    // Room for one set of buffers, not two: search_many runs one worker, same answers.
    let one = GridSearcher::bytes_per_node(false, 1) * map.node_count() as u64;
    let s = GridSearcher::new(map.clone(), None, false, MemoryBudget::from_bytes(one + 100)).unwrap();
    let pairs = [([0, 0, 0], [99, 99, 0]), ([5, 0, 0], [0, 5, 0])];
    let r = s.search_many(&pairs, GridAlgorithm::Astar, &GridSearchOptions::default(), Some(8));
    assert!(r.iter().all(|p| p.as_ref().is_ok_and(|p| p.status == SearchStatus::Found)));
    assert_eq!(CellCosts::new(&map, &[1.0; 99], |c| c).unwrap_err().field(), "costs");
    assert_eq!(CellCosts::new(&map, &[f64::NAN; 10_000], |c| c).unwrap_err().field(), "costs");
    let mut c = vec![1.0; 10_000];
    c[3 * 100 + 7] = 0.9;
    let e = CellCosts::new(&map, &c, |c| c).unwrap_err();
    assert!(e.to_string().contains("[3, 7]"), "{e}");
    // JPS on non-uniform costs names the algorithm.
    c[3 * 100 + 7] = 2.0;
    let s =
        GridSearcher::new(map.clone(), Some(CellCosts::new(&map, &c, |c| c).unwrap()), false, MemoryBudget::default())
            .unwrap();
    let e = s.search([0, 0, 0], [1, 1, 0], GridAlgorithm::Jps, &GridSearchOptions::default()).unwrap_err();
    assert_eq!(e.field(), "algorithm");
    assert_eq!(s.resolve(GridAlgorithm::Auto).unwrap(), GridAlgorithm::Astar);
}
