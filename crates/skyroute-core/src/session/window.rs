//! The graph a replan searches: the lattice of map cells in a box around the UAV (the
//! *window*), 26-connected (8 in 2D), cells that are not clear left out, plus one virtual
//! goal node. The goal's cell links to it at the distance from its centre to the goal;
//! when the goal lies outside the window, every cell of the window's faces that are not
//! world bounds links to it at the straight-line distance to the goal (what lies beyond
//! the window is unknown, so free: the optimistic assumption), plus a penalty when that
//! straight line crosses a known obstacle within two window widths (so a face with a
//! clear way on wins). Every distance to the goal, the heuristic and the goal links
//! alike, is the *octile* distance (the 26-connected lattice's free-space path length,
//! [`octile`]): a norm, so the heuristic is consistent, and exact in free space, so a
//! search through open space expands little more than its path (with the Euclidean
//! distance it expanded the whole lens where the lattice's 8 % detours tie). The path is
//! shortcut by line of sight afterwards, so the lattice metric does not bend the flight.
//!
//! The clearance test of each cell is made once per search and kept in a [`ClearCache`]
//! stamped by search, so a new search does not clear the cache of the last one.
//!
//! The window bounds the search (and the engine's buffers) whatever the world's size: a
//! 10 km flight searches a box of `2 * window_m` around the UAV, not the world.

use crate::geom::{dist, P3};
use crate::search::Graph;
use crate::session::blocks::Cell;
use crate::session::known::Known;
use std::sync::atomic::{AtomicU32, Ordering};

/// The octile distance of the offset `d` (metres): the length of the shortest
/// 26-connected (8 in 2D) lattice path between two points so far apart, `max + (sqrt2 - 1)
/// mid + (sqrt3 - sqrt2) min` of the absolute coordinates; a norm (the gauge of the moves'
/// hull), so it keeps the triangle inequality.
///
/// ```
/// use skyroute_core::session::window::octile;
/// assert_eq!(octile([3.0, 0.0, 0.0]), 3.0);
/// assert!((octile([1.0, 1.0, 1.0]) - 3f64.sqrt()).abs() < 1e-12);
/// assert!((octile([2.0, 1.0, 0.0]) - (1.0 + 2f64.sqrt())).abs() < 1e-12);
/// ```
#[inline]
pub fn octile(d: P3) -> f64 {
    const S2: f64 = std::f64::consts::SQRT_2 - 1.0;
    const S3: f64 = 1.732_050_807_568_877_2 - std::f64::consts::SQRT_2;
    let (a, b, c) = (d[0].abs(), d[1].abs(), d[2].abs());
    let (hi, lo) = (a.max(b), a.min(b));
    let (hi, mid, lo) = if c >= hi {
        (c, hi, lo)
    } else if c >= lo {
        (hi, c, lo)
    } else {
        (hi, lo, c)
    };
    hi + S2 * mid + S3 * lo
}

/// A box of cells around the UAV, with the goal.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// The lowest cell.
    pub lo: Cell,
    /// Cells per axis.
    pub size: [i32; 3],
    /// The goal.
    pub goal: P3,
    /// The goal's cell, when inside the window.
    pub goal_cell: Option<Cell>,
    /// Per axis: whether the low / high face is a world bound (no link to the goal).
    open_faces: [[bool; 2]; 3],
}

impl Window {
    /// The window of half-width `half_cells` around `center`, clipped to the map's bounds.
    pub fn around(known: &Known, center: Cell, half_cells: i32, goal: P3) -> Self {
        let cells = known.map.cells();
        let mut lo = [0; 3];
        let mut size = [1; 3];
        let mut open_faces = [[false; 2]; 3];
        for k in 0..3 {
            let a = (center[k] - half_cells).max(0);
            let b = (center[k] + half_cells).min(cells[k] - 1);
            lo[k] = a;
            size[k] = (b - a + 1).max(1);
            open_faces[k] = [a > 0, b < cells[k] - 1];
        }
        // A goal on the upper bound lies in the last cell, not past it.
        let gc = known.map.clamp_cell(known.map.cell(goal));
        let inside = (0..3).all(|k| gc[k] >= lo[k] && gc[k] < lo[k] + size[k]);
        Window { lo, size, goal, goal_cell: inside.then_some(gc), open_faces }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        (self.size[0] as usize) * (self.size[1] as usize) * (self.size[2] as usize)
    }

    /// True when the window has no cell (never: a window holds its centre).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// True when `c` is inside.
    #[inline]
    pub fn contains(&self, c: Cell) -> bool {
        (0..3).all(|k| c[k] >= self.lo[k] && c[k] < self.lo[k] + self.size[k])
    }

    /// The node id of `c` (inside).
    #[inline]
    pub fn id(&self, c: Cell) -> u32 {
        let l = [c[0] - self.lo[0], c[1] - self.lo[1], c[2] - self.lo[2]];
        ((l[2] * self.size[1] + l[1]) * self.size[0] + l[0]) as u32
    }

    /// The cell of node `id` (not the virtual goal).
    #[inline]
    pub fn cell(&self, id: u32) -> Cell {
        let id = id as i32;
        let x = id % self.size[0];
        let y = (id / self.size[0]) % self.size[1];
        let z = id / (self.size[0] * self.size[1]);
        [self.lo[0] + x, self.lo[1] + y, self.lo[2] + z]
    }

    /// The virtual goal's id.
    #[inline]
    pub fn goal_id(&self) -> u32 {
        self.len() as u32
    }

    /// True when `c` lies on a face of the window that is not a world bound.
    #[inline]
    fn on_open_face(&self, c: Cell) -> bool {
        (0..3).any(|k| {
            (self.open_faces[k][0] && c[k] == self.lo[k])
                || (self.open_faces[k][1] && c[k] == self.lo[k] + self.size[k] - 1)
        })
    }
}

/// Each window cell's clearance test, made once per search: a stamp per cell, `2 *
/// search + clear` (relaxed atomics: one thread searches; atomic so the session is
/// `Sync`). [`ClearCache::begin`] starts a search by bumping the stamp, so the cache of
/// the last search is not cleared cell by cell (a 91^3 window is 750,000 cells); it is
/// allocated once, at the largest window.
#[derive(Debug, Default)]
pub struct ClearCache {
    stamps: Vec<AtomicU32>,
    search: u32,
}

impl ClearCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Starts a search over `n` cells: every cell reads as not asked yet.
    pub fn begin(&mut self, n: usize) {
        if self.stamps.len() < n {
            self.stamps.resize_with(n, || AtomicU32::new(0));
        }
        if self.search >= (u32::MAX >> 1) - 1 {
            self.stamps.iter_mut().for_each(|s| *s.get_mut() = 0);
            self.search = 0;
        }
        self.search += 1;
    }

    /// The cached test of cell `i`, else `test()` remembered.
    #[inline]
    fn get_or(&self, i: usize, test: impl FnOnce() -> bool) -> bool {
        let slot = &self.stamps[i];
        let v = slot.load(Ordering::Relaxed);
        if v >> 1 == self.search {
            return v & 1 == 1;
        }
        let ok = test();
        slot.store((self.search << 1) | u32::from(ok), Ordering::Relaxed);
        ok
    }
}

/// The window over the known map: the [`Graph`] the engine searches; each cell's test
/// (a distance field lookup) is made once per search and remembered in a [`ClearCache`]
/// the caller keeps across searches.
pub struct WindowGraph<'a> {
    /// The window.
    pub win: &'a Window,
    /// The map and field.
    pub known: &'a Known,
    /// Neighbour offsets with their lengths, metres.
    moves: Vec<(Cell, f64)>,
    clear: &'a ClearCache,
}

impl<'a> WindowGraph<'a> {
    /// The graph of `win` over `known`, with `clear` a cache begun
    /// ([`ClearCache::begin`]) for `win.len()` cells.
    pub fn new(win: &'a Window, known: &'a Known, clear: &'a ClearCache) -> Self {
        assert!(clear.stamps.len() >= win.len(), "the clearance cache must be begun for the window's cells");
        let r = known.map.resolution();
        let zs: &[i32] = if known.map.dim() == 2 { &[0] } else { &[-1, 0, 1] };
        let mut moves = vec![];
        for &z in zs {
            for y in -1..=1 {
                for x in -1..=1 {
                    if [x, y, z] != [0, 0, 0] {
                        moves.push(([x, y, z], r * ((x * x + y * y + z * z) as f64).sqrt()));
                    }
                }
            }
        }
        WindowGraph { win, known, moves, clear }
    }

    /// The centre of node `id` (the goal for the virtual goal).
    pub fn point(&self, id: u32) -> P3 {
        if id == self.win.goal_id() {
            self.win.goal
        } else {
            self.known.map.center(self.win.cell(id))
        }
    }
}

impl WindowGraph<'_> {
    /// True when the straight link from face cell `c` towards the goal crosses no
    /// occupied cell's clearance over its first two window widths (what lies beyond is
    /// forgotten or never seen); sampled a cell apart: a soft test, for the link's cost.
    fn link_known_clear(&self, c: Cell) -> bool {
        let a = self.known.map.center(c);
        let g = self.win.goal;
        let r = self.known.map.resolution();
        let d = dist(a, g);
        let reach = d.min(2.0 * self.win.size.iter().copied().max().unwrap_or(1) as f64 * r);
        let n = (reach / r).ceil() as usize;
        (1..=n).all(|i| {
            let t = (i as f64 * r).min(reach) / d;
            self.known.point_clear([a[0] + t * (g[0] - a[0]), a[1] + t * (g[1] - a[1]), a[2] + t * (g[2] - a[2])])
        })
    }

    /// What a face link that crosses a known obstacle costs on top of its length: two
    /// window diagonals, so a face whose way to the goal is clear wins when there is one.
    fn link_penalty(&self) -> f64 {
        let r = self.known.map.resolution();
        2.0 * r * self.win.size.iter().map(|&n| (n as f64) * (n as f64)).sum::<f64>().sqrt()
    }
}

impl Graph for WindowGraph<'_> {
    fn num_nodes(&self) -> usize {
        self.win.len() + 1
    }

    #[inline]
    fn heuristic(&self, node: u32) -> f64 {
        if node == self.win.goal_id() {
            0.0
        } else {
            let (c, g) = (self.known.map.center(self.win.cell(node)), self.win.goal);
            octile([g[0] - c[0], g[1] - c[1], g[2] - c[2]])
        }
    }

    #[inline]
    fn is_goal(&self, node: u32) -> bool {
        node == self.win.goal_id()
    }

    fn successors<F: FnMut(u32, f64)>(&self, node: u32, mut visit: F) {
        if node == self.win.goal_id() {
            return;
        }
        let c = self.win.cell(node);
        if self.win.goal_cell == Some(c) {
            visit(self.win.goal_id(), self.heuristic(node));
        } else if self.win.goal_cell.is_none() && self.win.on_open_face(c) {
            let h = self.heuristic(node);
            visit(self.win.goal_id(), if self.link_known_clear(c) { h } else { h + self.link_penalty() });
        }
        for &(d, len) in &self.moves {
            let n = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
            if !self.win.contains(n) {
                continue;
            }
            let id = self.win.id(n);
            if self.clear.get_or(id as usize, || self.known.cell_clear(n)) {
                visit(id, len);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The octile distance is a norm on the lattice's moves: the triangle inequality holds
    /// (so the heuristic is consistent), and it is each move's own length.
    #[test]
    fn octile_is_a_norm_that_prices_each_move_at_its_length() {
        let mut rng = 99u64;
        let mut r = || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((rng >> 11) as f64 / (1u64 << 53) as f64) * 20.0 - 10.0
        };
        for _ in 0..10_000 {
            let (a, b) = ([r(), r(), r()], [r(), r(), r()]);
            let s = [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
            assert!(octile(s) <= octile(a) + octile(b) + 1e-9, "{a:?} {b:?}");
            assert!(octile(a) >= dist([0.0; 3], a) - 1e-12);
        }
        for (m, len) in [([1.0, 0.0, 0.0], 1.0), ([0.0, -1.0, 1.0], 2f64.sqrt()), ([-1.0, 1.0, -1.0], 3f64.sqrt())] {
            assert!((octile(m) - len).abs() < 1e-12);
        }
    }
}
