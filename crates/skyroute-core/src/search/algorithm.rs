//! Which grid search a caller asks for by name: `"astar"` ([`GridMap::astar`]),
//! `"jps"` ([`GridMap::jps`]) or `"auto"` (Jump Point Search where it applies, A*
//! elsewhere), the `algorithm` argument of `skyroute.astar` and `GridSearcher.search`.

use super::grid_astar::{GridPath, GridSearch, GridSearchOptions};
use super::lattice::GridMap;
use crate::error::{Error, Result};

/// A pure-length grid search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GridAlgorithm {
    /// A* ([`GridMap::astar`]).
    Astar,
    /// Jump Point Search ([`GridMap::jps`]).
    Jps,
    /// Jump Point Search where it is the faster search ([`GridMap::auto_is_jps`]) and
    /// the costs are uniform, A* otherwise: the same optimal cost either way.
    Auto,
}

impl GridAlgorithm {
    /// The algorithm named `name`. Errors: any other name (naming `algorithm`).
    ///
    /// ```
    /// use skyroute_core::search::GridAlgorithm;
    /// assert_eq!(GridAlgorithm::from_name("jps").unwrap(), GridAlgorithm::Jps);
    /// assert_eq!(GridAlgorithm::from_name("bfs").unwrap_err().field(), "algorithm");
    /// ```
    pub fn from_name(name: &str) -> Result<Self> {
        match name {
            "astar" => Ok(GridAlgorithm::Astar),
            "jps" => Ok(GridAlgorithm::Jps),
            "auto" => Ok(GridAlgorithm::Auto),
            other => Err(Error::invalid("algorithm", other, "must be \"auto\", \"astar\" or \"jps\"")),
        }
    }
}

impl GridMap {
    /// True when [`GridMap::jps`] can search this map: every map, 2D (Harabor and
    /// Grastien) or 3D ([`crate::search::jps3d`]).
    pub fn supports_jps(&self) -> bool {
        self.dim == 2 || self.dim == 3
    }

    /// True when `"auto"` runs Jump Point Search on this map (uniform costs): in 2D. In
    /// 3D `"auto"` stays A*: [`crate::search::jps3d`]'s conservative jump points make it
    /// optimal under both corner rules but slower than A* on the Warframe maps (it scans
    /// their open volumes ray by ray; `python -m skyroute.bench.astar_bench` measures
    /// both in one run), so it is there by name (`"jps"`), not by default.
    pub fn auto_is_jps(&self) -> bool {
        self.dim == 2
    }

    /// A pure-length search from `start` to `goal` with `algorithm`.
    pub fn search(
        &self,
        algorithm: GridAlgorithm,
        start: [usize; 3],
        goal: [usize; 3],
        opts: &GridSearchOptions,
        search: &mut GridSearch,
    ) -> Result<GridPath> {
        match algorithm {
            GridAlgorithm::Astar => self.astar(start, goal, opts, search),
            GridAlgorithm::Jps => self.jps(start, goal, opts, search),
            GridAlgorithm::Auto if self.auto_is_jps() => self.jps(start, goal, opts, search),
            GridAlgorithm::Auto => self.astar(start, goal, opts, search),
        }
    }
}
