//! Jump Point Search on 26-connected 3D grids with canonical ordering (after Nobes,
//! Harabor, Wybrow and Walsh, "The JPS Pathfinding System in 3D", SoCS 2022): the one
//! engine on the jump-point graph of a 3D [`GridMap`], under either corner rule, with the
//! same optimal cost as [`GridMap::astar`].
//!
//! **Canonical ordering.** A move `e` *follows* a move `d` when it keeps only some of
//! `d`'s axes with their signs (`e ⊑ d`: `e[i]` is 0 or `d[i]` on every axis). In free
//! space every cell is reached from a node by exactly one *canonical* path, whose moves
//! each follow the one before (3D diagonals first, then 2D diagonals, then axis moves),
//! and that path is optimal.
//!
//! **Jumps.** From a node in direction `e` the search steps while the move is legal and
//! stops at the goal, at a cell *next to an obstacle* (a blocked cell in its 3x3x3
//! block), or, for a diagonal `e`, at a cell from which a jump along one of `e`'s proper
//! sub-directions stops somewhere. Those cells are the jump points, the engine's nodes;
//! each expands all 26 directions, joined to the jump points it reaches by straight runs
//! at their exact length (`k` times 1, sqrt2 or sqrt3 cells). The successors do not
//! depend on the parent, so the jump points and runs are one fixed graph and the engine's
//! A* (octile heuristic, consistent on it) finds its shortest path.
//!
//! **Why the cost is A*'s.** Take an optimal path and, at any cell with an all-free block
//! where the path turns non-canonically (moves `a` then `b`, `b` not following `a`),
//! replace the two moves by the canonical pair to the same cell: it lies in that block
//! (every move legal under either corner rule), is no longer (shorter is impossible, the
//! path being optimal), and puts a more diagonal move first, so the rewriting ends. The
//! path it leaves is canonical between the cells next to obstacles; a jump along it stops
//! only at cells of it (goal, next to an obstacle, or a turn towards one), and those are
//! nodes that expand every direction, so the graph holds a path as short. This is the
//! canonical-ordering argument with a conservative jump-point rule: a cell next to an
//! obstacle is always a jump point (Nobes et al. stop only where a neighbour is forced),
//! which costs more jump points along walls and no optimality.
//!
//! ```
//! use skyroute_core::grid::Grid;
//! use skyroute_core::search::{GridMap, GridSearch, GridSearchOptions, SearchStatus};
//! // A 12 x 12 x 6 room with a wall at x = 6 open only at its top layer.
//! let mut g = Grid::new(3, [12, 12, 6], [0.0; 3], 1.0);
//! for z in 0..5 {
//!     for y in 0..12 {
//!         let i = g.index([6, y, z]);
//!         g.blocked[i] = true;
//!     }
//! }
//! let map = GridMap::new(&g).unwrap();
//! let mut search = GridSearch::new();
//! for corner_cutting in [false, true] {
//!     let opts = GridSearchOptions { corner_cutting, ..Default::default() };
//!     let a = map.astar([0, 0, 0], [11, 11, 0], &opts, &mut search).unwrap();
//!     let j = map.jps([0, 0, 0], [11, 11, 0], &opts, &mut search).unwrap();
//!     assert_eq!(j.status, SearchStatus::Found);
//!     assert!((a.cost - j.cost).abs() < 1e-9 * a.cost);
//!     // The full cell-by-cell path, over the wall's top layer.
//!     assert_eq!(j.nodes.len(), a.nodes.len());
//!     assert!(j.nodes.iter().any(|c| c[0] == 6 && c[2] == 5));
//! }
//! ```

use super::graph::Graph;
use super::grid_astar::{GridPath, GridSearch, GridSearchOptions};
use super::lattice::{GridMap, SQRT2, SQRT3};
use crate::error::Result;
use std::sync::OnceLock;

/// The centre bit of a 3x3x3 block (`nbit([0, 0, 0])`).
const CENTRE: usize = 13;
/// Every bit of a 3x3x3 block.
const FULL: u32 = (1 << 27) - 1;

/// Direction tables on neighbourhood bits (see [`nbit`]), built once.
struct Tables {
    /// The proper sub-directions of each direction (`e ⊑ d`, `e != d`), axis moves first.
    sub: [Vec<u8>; 27],
    /// The block bits each move needs free: `[no corner cutting, corner cutting]` (the
    /// box it spans, or its target).
    need: [[u32; 27]; 2],
    /// Each move's length in cells (1, sqrt2, sqrt3).
    len: [f64; 27],
    /// Each direction's delta.
    delta: [[i32; 3]; 27],
}

/// `e ⊑ d`: `e` keeps only some of `d`'s axes, with their signs (`e` nonzero).
fn follows(e: [i32; 3], d: [i32; 3]) -> bool {
    e != [0; 3] && (0..3).all(|a| e[a] == 0 || e[a] == d[a])
}

fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let delta: [[i32; 3]; 27] =
            std::array::from_fn(|b| [(b % 3) as i32 - 1, ((b / 3) % 3) as i32 - 1, (b / 9) as i32 - 1]);
        let mut sub: [Vec<u8>; 27] = std::array::from_fn(|_| Vec::new());
        let mut need = [[0u32; 27]; 2];
        let mut len = [0.0; 27];
        let nz = |d: [i32; 3]| d.iter().filter(|&&v| v != 0).count();
        for b in 0..27 {
            len[b] = [0.0, 1.0, SQRT2, SQRT3][nz(delta[b])];
            for e in 0..27 {
                if follows(delta[e], delta[b]) {
                    need[0][b] |= 1 << e;
                    if e != b {
                        sub[b].push(e as u8);
                    }
                }
            }
            need[1][b] = if b == CENTRE { 0 } else { 1 << b };
            sub[b].sort_by_key(|&e| nz(delta[e as usize]));
        }
        Tables { sub, need, len, delta }
    })
}

impl GridMap {
    /// Jump Point Search on a 3D map (see the module docs; called by [`GridMap::jps`]).
    pub(super) fn jps3d(
        &self,
        start: [usize; 3],
        goal: [usize; 3],
        opts: &GridSearchOptions,
        search: &mut GridSearch,
    ) -> Result<GridPath> {
        opts.validate()?;
        let s = self.endpoint("start", start)?;
        let g = self.endpoint("goal", goal)?;
        let t = tables();
        let off: [isize; 27] = std::array::from_fn(|b| {
            let d = t.delta[b];
            d[0] as isize
                + d[1] as isize * self.lat.pdims[0] as isize
                + d[2] as isize * (self.lat.pdims[0] * self.lat.pdims[1]) as isize
        });
        let graph = Jps3dGraph {
            map: self,
            t,
            off,
            goal: g,
            goal_c: self.icoord(g),
            cut: opts.corner_cutting,
            res: self.resolution,
        };
        let r = search.astar.run(&graph, s, &opts.limits())?;
        let nodes = self.unjump(&r.path);
        Ok(GridPath { status: r.status, nodes, cost: r.cost, expansions: r.expansions })
    }
}

/// The jump-point graph of a 3D map. Node ids are the map's padded indices; the blocked
/// border stops every jump.
struct Jps3dGraph<'m> {
    map: &'m GridMap,
    t: &'static Tables,
    /// Id offset of each direction bit.
    off: [isize; 27],
    goal: u32,
    goal_c: [i32; 3],
    /// Corner cutting: a diagonal move needs only its target free.
    cut: bool,
    res: f64,
}

impl Jps3dGraph<'_> {
    /// The free bits of the block around node `x` (the centre included).
    #[inline(always)]
    fn block(&self, x: isize) -> u32 {
        let free = &self.map.free;
        let mut m = 0u32;
        for b in 0..27 {
            m |= u32::from(free[(x + self.off[b]) as usize]) << b;
        }
        m
    }

    #[inline(always)]
    fn need(&self, d: usize) -> u32 {
        self.t.need[usize::from(self.cut)][d]
    }

    /// Jumps from `x` (block `free`) in direction `d`: the jump point and its steps, or
    /// `None` where the ray ends.
    fn jump(&self, mut x: isize, mut free: u32, d: usize) -> Option<(isize, u32)> {
        let need = self.need(d);
        let goal = self.goal as isize;
        let o = self.off[d];
        let mut k = 0u32;
        loop {
            if free & need != need {
                return None;
            }
            x += o;
            k += 1;
            if x == goal {
                return Some((x, k));
            }
            free = self.block(x);
            if free != FULL {
                return Some((x, k));
            }
            for &s in &self.t.sub[d] {
                if self.jump(x, free, s as usize).is_some() {
                    return Some((x, k));
                }
            }
        }
    }
}

impl Graph for Jps3dGraph<'_> {
    fn num_nodes(&self) -> usize {
        self.map.node_count()
    }

    #[inline]
    fn heuristic(&self, node: u32) -> f64 {
        let c = self.map.icoord(node);
        let mut d = [(c[0] - self.goal_c[0]).abs(), (c[1] - self.goal_c[1]).abs(), (c[2] - self.goal_c[2]).abs()];
        d.sort_unstable();
        let (lo, mid, hi) = (d[0] as f64, d[1] as f64, d[2] as f64);
        self.res * ((hi - mid) + SQRT2 * (mid - lo) + SQRT3 * lo)
    }

    #[inline]
    fn is_goal(&self, node: u32) -> bool {
        node == self.goal
    }

    fn successors<F: FnMut(u32, f64)>(&self, node: u32, mut visit: F) {
        let x = node as isize;
        let free = self.block(x);
        for d in (0..27).filter(|&d| d != CENTRE) {
            if let Some((j, k)) = self.jump(x, free, d) {
                visit(j as u32, self.res * self.t.len[d] * f64::from(k));
            }
        }
    }
}
