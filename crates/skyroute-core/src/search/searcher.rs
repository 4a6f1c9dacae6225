//! [`GridSearcher`]: one prepared grid (its [`GridMap`], optional [`CellCosts`], a corner
//! rule) that answers any number of queries, one at a time or many in parallel, with
//! search buffers kept between queries: the map is converted once, not per query.
//!
//! Memory is compared with a [`MemoryBudget`] before anything grows with the map: the
//! searcher checks that the map, the costs and one set of search buffers fit when it is
//! built, and [`GridSearcher::search_many`] runs only as many workers as the budget has
//! buffers for.

use super::algorithm::GridAlgorithm;
use super::cell_costs::CellCosts;
use super::grid_astar::{GridPath, GridSearch, GridSearchOptions};
use super::lattice::GridMap;
use crate::error::{Error, Result};
use crate::termination::MemoryBudget;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Bytes of one set of search buffers per node (the engine's `u32` stamp, `f64` g and
/// `u32` parent).
pub const SEARCH_BUFFER_BYTES_PER_NODE: u64 = 16;

/// A grid prepared for many queries.
///
/// ```
/// use skyroute_core::search::{GridAlgorithm, GridMap, GridSearchOptions, GridSearcher, SearchStatus};
/// use skyroute_core::termination::MemoryBudget;
/// // occ[x][y], 4 x 3, row-major; a wall at x = 2 except at y = 2.
/// let mut occ = [0u8; 12];
/// occ[2 * 3] = 1;
/// occ[2 * 3 + 1] = 1;
/// let map = GridMap::from_row_major(&[4, 3], &occ, |v| v != 0).unwrap();
/// let s = GridSearcher::new(map, None, false, MemoryBudget::default()).unwrap();
/// let opts = GridSearchOptions::default();
/// let one = s.search([0, 0, 0], [3, 0, 0], GridAlgorithm::Auto, &opts).unwrap();
/// assert_eq!(one.status, SearchStatus::Found);
/// let many = s.search_many(&[([0, 0, 0], [3, 0, 0]), ([0, 0, 0], [9, 0, 0])], GridAlgorithm::Auto, &opts, None);
/// assert_eq!(many[0].as_ref().unwrap().cost, one.cost);
/// assert_eq!(many[1].as_ref().unwrap_err().field(), "goal");
/// ```
#[derive(Debug)]
pub struct GridSearcher {
    map: GridMap,
    costs: Option<CellCosts>,
    corner_cutting: bool,
    budget: MemoryBudget,
    /// Buffers of finished queries, taken by the next ones (one per concurrent query).
    pool: Mutex<Vec<GridSearch>>,
}

impl GridSearcher {
    /// A searcher over `map` with optional per-cell `costs` (multipliers >= 1; all 1 is
    /// the same as none) and a corner rule (`false`: a diagonal move needs every cell of
    /// the box it spans free). Errors: the map, the costs and one set of search buffers
    /// exceed `budget` ([`Error::Memory`] naming `occupancy`).
    pub fn new(map: GridMap, costs: Option<CellCosts>, corner_cutting: bool, budget: MemoryBudget) -> Result<Self> {
        let costs = costs.filter(|c| !(c.is_uniform() && c.min() == 1.0));
        let s = GridSearcher { map, costs, corner_cutting, budget, pool: Mutex::new(Vec::new()) };
        s.check_memory(1)?;
        Ok(s)
    }

    /// Bytes per node of the map, its costs and `workers` sets of search buffers.
    pub fn bytes_per_node(dim_costs: bool, workers: u64) -> u64 {
        1 + if dim_costs { CellCosts::BYTES_PER_NODE } else { 0 } + workers * SEARCH_BUFFER_BYTES_PER_NODE
    }

    fn check_memory(&self, workers: u64) -> Result<()> {
        let what = format!("a grid searcher on a map of shape {:?} with {workers} search buffer(s)", self.shape());
        self.budget.check(
            "occupancy",
            &what,
            self.map.node_count() as u128,
            Self::bytes_per_node(self.costs.is_some(), workers),
        )
    }

    /// The prepared map.
    pub fn map(&self) -> &GridMap {
        &self.map
    }

    /// Cells per axis, in the caller's order.
    pub fn shape(&self) -> &[usize] {
        &self.map.size[..self.map.dim]
    }

    /// The corner rule of every query.
    pub fn corner_cutting(&self) -> bool {
        self.corner_cutting
    }

    /// True when every move costs its length times one multiplier (no costs, or all
    /// equal): Jump Point Search applies.
    pub fn uniform(&self) -> bool {
        self.costs.as_ref().is_none_or(CellCosts::is_uniform)
    }

    /// The algorithm a query with `algorithm` runs: `Auto` is Jump Point Search where
    /// the costs are uniform and it is the faster search ([`GridMap::auto_is_jps`]: 2D),
    /// A* otherwise. Errors: JPS asked for on non-uniform costs
    /// (naming `algorithm`).
    pub fn resolve(&self, algorithm: GridAlgorithm) -> Result<GridAlgorithm> {
        match algorithm {
            GridAlgorithm::Auto if self.uniform() && self.map.auto_is_jps() => Ok(GridAlgorithm::Jps),
            GridAlgorithm::Auto => Ok(GridAlgorithm::Astar),
            GridAlgorithm::Jps if !self.uniform() => {
                Err(Error::invalid("algorithm", "jps", "needs uniform costs (use \"astar\" or \"auto\")"))
            }
            a => Ok(a),
        }
    }

    /// One query from `start` to `goal` (grid coordinates, `z = 0` in 2D). The corner
    /// rule is the searcher's (`opts.corner_cutting` is ignored); weight and budgets are
    /// the query's. Errors: as [`GridMap::astar`], and [`GridSearcher::resolve`]'s.
    pub fn search(
        &self,
        start: [usize; 3],
        goal: [usize; 3],
        algorithm: GridAlgorithm,
        opts: &GridSearchOptions,
    ) -> Result<GridPath> {
        let algorithm = self.resolve(algorithm)?;
        let mut buf = self.take_buffer();
        let r = self.run(start, goal, algorithm, opts, &mut buf);
        self.pool.lock().unwrap_or_else(|e| e.into_inner()).push(buf);
        r
    }

    fn take_buffer(&self) -> GridSearch {
        let mut pool = self.pool.lock().unwrap_or_else(|e| e.into_inner());
        pool.pop().unwrap_or_else(|| GridSearch::for_map(&self.map))
    }

    fn run(
        &self,
        start: [usize; 3],
        goal: [usize; 3],
        algorithm: GridAlgorithm,
        opts: &GridSearchOptions,
        buf: &mut GridSearch,
    ) -> Result<GridPath> {
        let opts = GridSearchOptions { corner_cutting: self.corner_cutting, ..*opts };
        match (&self.costs, algorithm) {
            (Some(c), GridAlgorithm::Jps) => {
                // Uniform multiplier m: the unit-cost optimum, its cost times m.
                let mut p = self.map.jps(start, goal, &opts, buf)?;
                p.cost *= c.min();
                Ok(p)
            }
            (Some(c), _) => self.map.astar_with(start, goal, &opts, c, buf),
            (None, a) => self.map.search(a, start, goal, &opts, buf),
        }
    }

    /// Many queries, in parallel on the rayon pool (at most `threads` workers, default
    /// the pool's size, and no more than the memory budget has search buffers for; each
    /// worker takes the next query as it finishes one), results in the order of
    /// `pairs`. Each result is what [`GridSearcher::search`] returns for its pair.
    pub fn search_many(
        &self,
        pairs: &[([usize; 3], [usize; 3])],
        algorithm: GridAlgorithm,
        opts: &GridSearchOptions,
        threads: Option<usize>,
    ) -> Vec<Result<GridPath>> {
        let algorithm = match self.resolve(algorithm) {
            Ok(a) => a,
            Err(e) => return pairs.iter().map(|_| Err(e.clone())).collect(),
        };
        let want = threads.unwrap_or_else(rayon::current_num_threads).clamp(1, pairs.len().max(1));
        let workers = (1..=want).rev().find(|&w| self.check_memory(w as u64).is_ok()).unwrap_or(1);
        let next = AtomicUsize::new(0);
        let done: Mutex<Vec<(usize, Result<GridPath>)>> = Mutex::new(Vec::with_capacity(pairs.len()));
        let work = || {
            let mut buf = self.take_buffer();
            let mut mine = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(&(s, g)) = pairs.get(i) else { break };
                mine.push((i, self.run(s, g, algorithm, opts, &mut buf)));
            }
            done.lock().unwrap_or_else(|e| e.into_inner()).extend(mine);
            self.pool.lock().unwrap_or_else(|e| e.into_inner()).push(buf);
        };
        if workers == 1 {
            work();
        } else {
            rayon::scope(|sc| {
                for _ in 0..workers {
                    sc.spawn(|_| work());
                }
            });
        }
        let mut done = done.into_inner().unwrap_or_else(|e| e.into_inner());
        done.sort_unstable_by_key(|r| r.0);
        done.into_iter().map(|r| r.1).collect()
    }
}
