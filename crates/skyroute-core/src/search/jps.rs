//! Jump Point Search (Harabor and Grastien, AAAI 2011; the no-corner-cutting variant of
//! SoCS 2012): the one engine on another graph of the 2D lattice, whose successors are the
//! jump points the pruning rules keep.

use super::graph::{Graph, NO_PARENT};
use super::grid_astar::{GridPath, GridSearch, GridSearchOptions};
use super::lattice::{GridMap, SQRT2};
use crate::error::Result;

impl GridMap {
    /// Jump Point Search (Harabor and Grastien, AAAI 2011; with `corner_cutting = false`
    /// the no-corner-cutting variant of SoCS 2012, where a diagonal move needs both
    /// adjacent axis cells free) from `start` to `goal`: the same optimal cost as
    /// [`GridMap::astar`] on 2D pure-length grids, usually with far fewer expansions. It is
    /// the one engine on another graph: a node's successors are the jump points reached
    /// from it along the directions the pruning rules keep, at their octile distance.
    /// The returned nodes are the full cell-by-cell path (the jump points joined by their
    /// straight or diagonal runs); `expansions` counts expanded jump points. Weight,
    /// `max_expansions` and the deadline work as in A*. On a 3D map it runs 3D Jump
    /// Point Search ([`crate::search::jps3d`]). Errors: those of [`GridMap::astar`].
    ///
    /// ```
    /// use skyroute_core::search::{GridMap, GridSearch, GridSearchOptions, SearchStatus};
    /// use skyroute_core::grid::Grid;
    /// let mut g = Grid::new(2, [6, 6, 1], [0.0; 3], 1.0);
    /// for y in 0..5 {
    ///     let i = g.index([3, y, 0]);
    ///     g.blocked[i] = true;
    /// }
    /// let map = GridMap::new(&g).unwrap();
    /// let (opts, mut search) = (GridSearchOptions::default(), GridSearch::new());
    /// let a = map.astar([0, 0, 0], [5, 0, 0], &opts, &mut search).unwrap();
    /// let j = map.jps([0, 0, 0], [5, 0, 0], &opts, &mut search).unwrap();
    /// assert_eq!(j.status, SearchStatus::Found);
    /// assert!((a.cost - j.cost).abs() < 1e-9);
    /// assert_eq!(j.nodes.len(), a.nodes.len());
    /// ```
    pub fn jps(
        &self,
        start: [usize; 3],
        goal: [usize; 3],
        opts: &GridSearchOptions,
        search: &mut GridSearch,
    ) -> Result<GridPath> {
        if self.dim == 3 {
            return self.jps3d(start, goal, opts, search);
        }
        opts.validate()?;
        let s = self.endpoint("start", start)?;
        let g = self.endpoint("goal", goal)?;
        let graph = JpsGraph {
            map: self,
            goal: g,
            goal_c: self.icoord(g),
            sy: self.lat.pdims[0] as isize,
            cut: opts.corner_cutting,
            res: self.resolution,
        };
        let r = search.astar.run(&graph, s, &opts.limits())?;
        let nodes = self.unjump(&r.path);
        Ok(GridPath { status: r.status, nodes, cost: r.cost, expansions: r.expansions })
    }
}

/// The jump-point graph of a 2D map (see [`GridMap::jps`]). Node ids are the map's padded
/// indices; the blocked border stops every jump.
struct JpsGraph<'m> {
    map: &'m GridMap,
    goal: u32,
    goal_c: [i32; 3],
    /// Index offset of one step in y.
    sy: isize,
    /// Corner cutting: a diagonal move needs only its target free.
    cut: bool,
    res: f64,
}

impl JpsGraph<'_> {
    #[inline(always)]
    fn free(&self, id: isize) -> bool {
        self.map.free[id as usize] != 0
    }

    /// True when the move from `x` by `(dx, dy)` (offsets `ox`, `oy`) is allowed.
    #[inline(always)]
    fn step_ok(&self, x: isize, ox: isize, oy: isize) -> bool {
        if !self.free(x + ox + oy) {
            return false;
        }
        self.cut || ox == 0 || oy == 0 || (self.free(x + ox) && self.free(x + oy))
    }

    /// Straight jump from `x` by offset `o` (`s`: the perpendicular offset): the first
    /// jump point on the ray, or `None` where the ray ends at a blocked cell.
    #[inline]
    fn jump_straight(&self, x: isize, o: isize, s: isize) -> Option<isize> {
        let goal = self.goal as isize;
        let mut n = x + o;
        loop {
            if !self.free(n) {
                return None;
            }
            if n == goal {
                return Some(n);
            }
            let forced = if self.cut {
                (self.free(n + o + s) && !self.free(n + s)) || (self.free(n + o - s) && !self.free(n - s))
            } else {
                (self.free(n + s) && !self.free(n - o + s)) || (self.free(n - s) && !self.free(n - o - s))
            };
            if forced {
                return Some(n);
            }
            n += o;
        }
    }

    /// Diagonal jump from `x` by offsets `ox + oy` (the first step is allowed).
    #[inline]
    fn jump_diagonal(&self, x: isize, ox: isize, oy: isize) -> Option<isize> {
        let goal = self.goal as isize;
        let mut n = x + ox + oy;
        loop {
            if n == goal {
                return Some(n);
            }
            if self.cut
                && ((self.free(n - ox + oy) && !self.free(n - ox)) || (self.free(n + ox - oy) && !self.free(n - oy)))
            {
                return Some(n);
            }
            if self.jump_straight(n, ox, oy).is_some() || self.jump_straight(n, oy, ox).is_some() {
                return Some(n);
            }
            if !self.step_ok(n, ox, oy) {
                return None;
            }
            n += ox + oy;
        }
    }

    /// Jumps from `x` in direction `(dx, dy)` and reports the jump point found.
    #[inline]
    fn jump<F: FnMut(u32, f64)>(&self, x: isize, dx: i32, dy: i32, visit: &mut F) {
        let (ox, oy) = (dx as isize, dy as isize * self.sy);
        if !self.step_ok(x, ox, oy) {
            return;
        }
        let found = if dx == 0 {
            self.jump_straight(x, oy, 1)
        } else if dy == 0 {
            self.jump_straight(x, ox, self.sy)
        } else {
            self.jump_diagonal(x, ox, oy)
        };
        if let Some(j) = found {
            let k = ((j - x) / (ox + oy)) as f64;
            let len = if dx != 0 && dy != 0 { SQRT2 * k } else { k };
            visit(j as u32, self.res * len);
        }
    }
}

impl Graph for JpsGraph<'_> {
    fn num_nodes(&self) -> usize {
        self.map.node_count()
    }

    #[inline]
    fn heuristic(&self, node: u32) -> f64 {
        let c = self.map.icoord(node);
        let (a, b) = ((c[0] - self.goal_c[0]).abs(), (c[1] - self.goal_c[1]).abs());
        let (hi, lo) = if a > b { (a, b) } else { (b, a) };
        self.res * ((hi - lo) as f64 + SQRT2 * lo as f64)
    }

    #[inline]
    fn is_goal(&self, node: u32) -> bool {
        node == self.goal
    }

    fn successors<F: FnMut(u32, f64)>(&self, node: u32, visit: F) {
        self.successors_from(node, NO_PARENT, visit)
    }

    const USES_PARENT: bool = true;

    #[inline]
    fn successors_from<F: FnMut(u32, f64)>(&self, node: u32, parent: u32, mut visit: F) {
        let x = node as isize;
        if parent == NO_PARENT {
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                self.jump(x, dx, dy, &mut visit);
            }
            return;
        }
        let (c, p) = (self.map.icoord(node), self.map.icoord(parent));
        let (dx, dy) = ((c[0] - p[0]).signum(), (c[1] - p[1]).signum());
        let sy = self.sy;
        let v = &mut visit;
        if dx != 0 && dy != 0 {
            self.jump(x, 0, dy, v);
            self.jump(x, dx, 0, v);
            self.jump(x, dx, dy, v);
            if self.cut {
                if !self.free(x - dx as isize) {
                    self.jump(x, -dx, dy, v);
                }
                if !self.free(x - dy as isize * sy) {
                    self.jump(x, dx, -dy, v);
                }
            }
        } else if self.cut {
            // Straight, corner cutting: the diagonal past a blocked side cell is forced.
            let s = if dx != 0 { sy } else { 1 };
            self.jump(x, dx, dy, v);
            let side = |sgn: i32| if dx != 0 { (dx, sgn) } else { (sgn, dy) };
            if !self.free(x + s) {
                let (a, b) = side(1);
                self.jump(x, a, b, v);
            }
            if !self.free(x - s) {
                let (a, b) = side(-1);
                self.jump(x, a, b, v);
            }
        } else {
            // Straight, no corner cutting: a side cell whose cell behind is blocked is
            // forced, and so is the diagonal past it (the other sides are reached at no
            // greater cost from the cell behind).
            let (o, s) = if dx != 0 { (dx as isize, sy) } else { (dy as isize * sy, 1) };
            self.jump(x, dx, dy, v);
            for sgn in [1, -1] {
                if self.free(x - o + sgn as isize * s) {
                    continue;
                }
                let (a, b) = if dx != 0 { (dx, sgn) } else { (sgn, dy) };
                let (ca, cb) = if dx != 0 { (0, sgn) } else { (sgn, 0) };
                self.jump(x, a, b, v);
                self.jump(x, ca, cb, v);
            }
        }
    }
}
