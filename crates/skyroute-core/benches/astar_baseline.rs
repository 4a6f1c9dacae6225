//! skyroute's plain grid A* against a tuned native baseline, on the same grids in the
//! same run: `cargo bench -p skyroute-core --bench astar_baseline [-- --reps N]`.
//!
//! The baseline ([`Baseline`], below) is this file's own implementation of the recipe a
//! tuned native A* uses: a `std::collections::BinaryHeap` of packed `u64` keys (`f` as
//! `f32` bits in the high half, the node index in the low half; stale entries skipped on
//! pop), reused per-node buffers (a generation stamp instead of clearing), exact `f64`
//! `g`, a padded grid (no bounds tests at the border), the 3x3(x3) free mask read once per
//! expansion and the successor's coordinates from the node's plus the move.
//!
//! Both search a prepared grid (skyroute: [`GridMap`] built once, [`GridMap::astar`] per
//! query; the baseline: its padded byte array built once), corner to corner, pure length,
//! no corner cutting, on
//!
//! - `2d_1000`: 1000 x 1000, ~25 % random circles (seed 1);
//! - `3d_128`: 128^3, ~20 % random spheres and ground-standing cylinders (seed 2);
//!
//! the worlds of `astar.rs` (`common/worlds.rs`). Each query runs `--reps` times (default
//! 30) interleaved (skyroute, baseline, skyroute, ...) so that both see the same machine
//! load; the table shows the median and the minimum of each, and their ratios skyroute /
//! baseline (below 1: skyroute is faster; the minimum is the least disturbed by a loaded
//! machine), then one JSON line per grid. `--only skyroute` or `--only baseline`
//! times one side alone, for a profiler; `--grid 2d_1000` or `--grid 3d_128` one grid. The costs are asserted equal (to the
//! `f32` key's rounding) before anything is timed.

use skyroute_core::grid::Grid;
use skyroute_core::search::{GridMap, GridSearch, GridSearchOptions, SearchStatus};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::hint::black_box;
use std::time::Instant;

#[path = "common/worlds.rs"]
mod worlds;

const SQRT2: f64 = std::f64::consts::SQRT_2;
const SQRT3: f64 = 1.732_050_807_568_877_2;

/// The tuned baseline: A* on a padded occupancy byte array, 8- or 26-connected, no
/// corner cutting (a diagonal move needs every cell of the box it spans free).
struct Baseline {
    dim: usize,
    /// Padded sizes (one blocked cell on every side; `p[2] == 1` in 2D).
    p: [usize; 3],
    /// 1 = free.
    free: Vec<u8>,
    /// Per move: index offset, coordinate delta, length, the mask bits it needs free.
    moves: Vec<(isize, [i32; 3], f64, u32)>,
    /// Offsets of the neighbourhood cells with their mask bit.
    block: Vec<(isize, u32)>,
    stamp: Vec<u32>,
    g: Vec<f64>,
    parent: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Reverse<u64>>,
}

impl Baseline {
    fn new(grid: &Grid) -> Self {
        let dim = grid.dim;
        let s = grid.size;
        let p = if dim == 3 { [s[0] + 2, s[1] + 2, s[2] + 2] } else { [s[0] + 2, s[1] + 2, 1] };
        let n = p[0] * p[1] * p[2];
        let zp = usize::from(dim == 3);
        let mut free = vec![0u8; n];
        for z in 0..s[2] {
            for y in 0..s[1] {
                for x in 0..s[0] {
                    let i = (x + 1) + p[0] * ((y + 1) + p[1] * (z + zp));
                    free[i] = u8::from(!grid.blocked[grid.index([x, y, z])]);
                }
            }
        }
        let off = |d: [i32; 3]| d[0] as isize + d[1] as isize * p[0] as isize + d[2] as isize * (p[0] * p[1]) as isize;
        let bit = |d: [i32; 3]| ((d[0] + 1) + 3 * (d[1] + 1) + 9 * (d[2] + 1)) as u32;
        let zs: &[i32] = if dim == 3 { &[-1, 0, 1] } else { &[0] };
        let mut ds = Vec::new();
        for &dz in zs {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if (dx, dy, dz) != (0, 0, 0) {
                        ds.push([dx, dy, dz]);
                    }
                }
            }
        }
        let block = ds.iter().map(|&d| (off(d), bit(d))).collect();
        let moves = ds
            .iter()
            .map(|&d| {
                let k = d.iter().filter(|v| **v != 0).count();
                let mut need = 0u32;
                for &e in &ds {
                    if (0..3).all(|a| e[a] == 0 || e[a] == d[a]) {
                        need |= 1 << bit(e);
                    }
                }
                (off(d), d, [0.0, 1.0, SQRT2, SQRT3][k], need)
            })
            .collect();
        Baseline {
            dim,
            p,
            free,
            moves,
            block,
            stamp: vec![0; n],
            g: vec![0.0; n],
            parent: vec![u32::MAX; n],
            generation: 0,
            heap: BinaryHeap::new(),
        }
    }

    fn index(&self, c: [usize; 3]) -> u32 {
        let zp = usize::from(self.dim == 3);
        ((c[0] + 1) + self.p[0] * ((c[1] + 1) + self.p[1] * (c[2] + zp))) as u32
    }

    #[inline]
    fn octile(d: [i32; 3]) -> f64 {
        let mut a = [d[0].abs(), d[1].abs(), d[2].abs()];
        a.sort_unstable();
        let (lo, mid, hi) = (a[0] as f64, a[1] as f64, a[2] as f64);
        (hi - mid) + SQRT2 * (mid - lo) + SQRT3 * lo
    }

    /// Cost and expansions of the search `start -> goal` (`None`: no path).
    fn search(&mut self, start: [usize; 3], goal: [usize; 3]) -> (Option<f64>, u64) {
        self.generation += 2;
        let (open, closed) = (self.generation, self.generation + 1);
        self.heap.clear();
        let (s, t) = (self.index(start), self.index(goal));
        let gc = [goal[0] as i32 + 1, goal[1] as i32 + 1, goal[2] as i32 + i32::from(self.dim == 3)];
        let (px, py) = (self.p[0] as u32, self.p[1] as u32);
        let coord = |i: u32| [(i % px) as i32, (i / px % py) as i32, (i / (px * py)) as i32];
        let key = |f: f64, i: u32| Reverse((u64::from((f as f32).to_bits()) << 32) | u64::from(i));
        self.stamp[s as usize] = open;
        self.g[s as usize] = 0.0;
        self.parent[s as usize] = u32::MAX;
        let sc = coord(s);
        self.heap.push(key(Self::octile([sc[0] - gc[0], sc[1] - gc[1], sc[2] - gc[2]]), s));
        let mut expansions = 0;
        while let Some(Reverse(k)) = self.heap.pop() {
            let i = k as u32;
            if self.stamp[i as usize] == closed {
                continue;
            }
            if i == t {
                return (Some(self.g[i as usize]), expansions);
            }
            self.stamp[i as usize] = closed;
            expansions += 1;
            let gi = self.g[i as usize];
            let c = coord(i);
            let mut mask = 0u32;
            for &(o, b) in &self.block {
                mask |= u32::from(self.free[(i as isize + o) as usize]) << b;
            }
            for &(o, d, len, need) in &self.moves {
                if mask & need != need {
                    continue;
                }
                let j = (i as isize + o) as usize;
                let st = self.stamp[j];
                if st == closed {
                    continue;
                }
                let ng = gi + len;
                if st == open && ng >= self.g[j] {
                    continue;
                }
                self.stamp[j] = open;
                self.g[j] = ng;
                self.parent[j] = i;
                let h = Self::octile([c[0] + d[0] - gc[0], c[1] + d[1] - gc[1], c[2] + d[2] - gc[2]]);
                self.heap.push(key(ng + h, j as u32));
            }
        }
        (None, expansions)
    }
}

/// The smallest finite value.
fn min(v: &[f64]) -> f64 {
    v.iter().copied().filter(|x| x.is_finite()).fold(f64::INFINITY, f64::min)
}

/// The median of the finite values (NaN when there are none).
fn median(v: &mut Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let reps: usize = args
        .iter()
        .position(|a| a == "--reps")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(30);
    // `--only skyroute|baseline`: time one side alone (for a profiler).
    let only = args.iter().position(|a| a == "--only").and_then(|i| args.get(i + 1)).cloned();
    let grids =
        [("2d_1000", worlds::random_world(2, 1000, 0.25, 1)), ("3d_128", worlds::random_world(3, 128, 0.20, 2))];
    println!(
        "{:>8} {:>12} {:>12} {:>11} {:>11} {:>14} {:>14} {:>7} {:>10} {:>10} {:>7}",
        "grid",
        "cost",
        "base cost",
        "expansions",
        "base exp",
        "skyroute ms",
        "baseline ms",
        "ratio",
        "sky min",
        "base min",
        "ratio"
    );
    let mut json = Vec::new();
    let pick = args.iter().position(|a| a == "--grid").and_then(|i| args.get(i + 1)).cloned();
    for (name, g) in grids.iter().filter(|(n, _)| pick.as_deref().is_none_or(|p| p == *n)) {
        let goal = [g.size[0] - 1, g.size[1] - 1, g.size[2] - 1];
        let map = GridMap::new(g).unwrap();
        let opts = GridSearchOptions::default();
        let mut search = GridSearch::for_map(&map);
        let mut base = Baseline::new(g);
        let r = map.astar([0; 3], goal, &opts, &mut search).unwrap();
        let (bc, bexp) = base.search([0; 3], goal);
        assert_eq!(r.status, SearchStatus::Found, "{name}: skyroute found no path");
        let bc = bc.expect("the baseline finds the path");
        assert!((r.cost - bc).abs() <= 1e-6 * bc, "{name}: skyroute cost {} vs baseline {}", r.cost, bc);
        let (mut ts, mut tb) = (Vec::new(), Vec::new());
        for _ in 0..reps {
            if only.as_deref() != Some("baseline") {
                let t = Instant::now();
                black_box(map.astar([0; 3], goal, &opts, &mut search).unwrap());
                ts.push(t.elapsed().as_secs_f64());
            }
            if only.as_deref() != Some("skyroute") {
                let t = Instant::now();
                black_box(base.search([0; 3], goal));
                tb.push(t.elapsed().as_secs_f64());
            }
        }
        ts.push(f64::NAN);
        tb.push(f64::NAN);
        let (mins, minb) = (min(&ts) * 1e3, min(&tb) * 1e3);
        let (ms, mb) = (median(&mut ts) * 1e3, median(&mut tb) * 1e3);
        println!(
            "{name:>8} {:>12.4} {bc:>12.4} {:>11} {bexp:>11} {ms:>14.3} {mb:>14.3} {:>6.2}x {mins:>10.3} {minb:>10.3} {:>6.2}x",
            r.cost,
            r.expansions,
            ms / mb,
            mins / minb
        );
        json.push(format!(
            "{{\"grid\":\"{name}\",\"cost\":{},\"baseline_cost\":{bc},\"expansions\":{},\"baseline_expansions\":{bexp},\
             \"skyroute_ms\":{ms:.4},\"baseline_ms\":{mb:.4},\"ratio\":{:.4},\"skyroute_min_ms\":{mins:.4},\
             \"baseline_min_ms\":{minb:.4},\"ratio_min\":{:.4},\"reps\":{reps}}}",
            r.cost,
            r.expansions,
            ms / mb,
            mins / minb
        ));
    }
    for j in json {
        println!("{j}");
    }
}
