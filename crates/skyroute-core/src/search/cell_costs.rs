//! Per-cell traversal multipliers on a [`GridMap`] (the convention tcod's users know): a
//! move into cell `c` costs its length (1, sqrt2, sqrt3 times the resolution) times
//! `cost[c] >= 1`. The octile heuristic scaled by the smallest multiplier stays
//! admissible and consistent, so A* on these costs is optimal.

use super::grid_astar::{EdgeCost, GridCosts, HeuristicScale};
use super::lattice::{rev, GridMap};
use crate::error::{Error, Result};

/// Per-cell cost multipliers laid out on a map's padded lattice.
///
/// ```
/// use skyroute_core::search::{CellCosts, GridMap, GridSearch, GridSearchOptions};
/// // A 3 x 2 free map (row-major [x][y]); the cell x = 1, y = 0 costs 5 times its length.
/// let map = GridMap::from_row_major(&[3, 2], &[0u8; 6], |v| v != 0).unwrap();
/// let costs = CellCosts::new(&map, &[1.0, 1.0, 5.0, 1.0, 1.0, 1.0], |c| c).unwrap();
/// let opts = GridSearchOptions::default();
/// let p = map.astar_with([0, 0, 0], [2, 0, 0], &opts, &costs, &mut GridSearch::new()).unwrap();
/// // Around the expensive cell: up-right, right, down-right (no corner rule problem here).
/// assert_eq!(p.nodes, vec![[0, 0, 0], [1, 1, 0], [2, 0, 0]]);
/// assert!((p.cost - 2.0 * 2f64.sqrt()).abs() < 1e-12);
/// // A multiplier below 1 is an error naming `costs` and the cell.
/// let e = CellCosts::new(&map, &[1.0, 1.0, 0.5, 1.0, 1.0, 1.0], |c| c).unwrap_err();
/// assert_eq!(e.field(), "costs");
/// assert!(e.to_string().contains("[1, 0]"));
/// ```
#[derive(Debug, Clone)]
pub struct CellCosts {
    /// Multiplier per padded node (1 on the padding).
    per_node: Vec<f64>,
    min: f64,
    max: f64,
}

impl CellCosts {
    /// Reads one multiplier per cell, `cells` in the map's memory order (the order of the
    /// occupancy it was built from), through `value`. Errors name `costs`: the wrong
    /// number of cells ([`Error::Shape`]), a multiplier below 1 or not finite (with the
    /// cell's coordinates).
    pub fn new<T: Copy>(map: &GridMap, cells: &[T], value: impl Fn(T) -> f64) -> Result<Self> {
        let per_node = map.lay_out("costs", cells, 1.0, &value)?;
        let (mut min, mut max) = (f64::INFINITY, 1.0f64);
        for (k, &c) in cells.iter().enumerate() {
            let v = value(c);
            if !(v.is_finite() && v >= 1.0) {
                return Err(Error::invalid(
                    "costs",
                    v,
                    format!("at cell {:?} must be a finite multiplier >= 1", cell_of(map, k)),
                ));
            }
            min = min.min(v);
            max = max.max(v);
        }
        Ok(CellCosts { per_node, min, max })
    }

    /// The smallest multiplier.
    pub fn min(&self) -> f64 {
        self.min
    }

    /// True when every cell has the same multiplier (Jump Point Search then applies).
    pub fn is_uniform(&self) -> bool {
        self.min == self.max
    }

    /// Bytes per node this layout takes.
    pub const BYTES_PER_NODE: u64 = 8;
}

/// The grid coordinates (the caller's axis order) of the `k`-th cell in memory order.
fn cell_of(map: &GridMap, k: usize) -> Vec<usize> {
    let p = map.lattice().pdims;
    let (sx, sy) = (p[0] - 2, p[1] - 2);
    let c = [k % sx, (k / sx) % sy, k / (sx * sy)];
    let c = if map.is_reversed() { rev(map.dim, c) } else { c };
    c[..map.dim].to_vec()
}

/// The edge costs of one query: length times the target's multiplier.
#[derive(Debug, Clone, Copy)]
pub struct CellEdge<'b> {
    per_node: &'b [f64],
}

impl EdgeCost for CellEdge<'_> {
    #[inline(always)]
    fn cost(&self, map: &GridMap, _from: u32, to: u32, mv: usize) -> f64 {
        map.move_len[mv] * self.per_node[to as usize]
    }
}

impl GridCosts for CellCosts {
    type Edge<'b> = CellEdge<'b>;

    fn check(&self, map: &GridMap) -> Result<()> {
        if self.per_node.len() != map.node_count() {
            return Err(Error::Shape {
                field: "costs".into(),
                expected: format!("costs laid out for a map of {} nodes", map.node_count()),
                got: format!("{} nodes", self.per_node.len()),
            });
        }
        Ok(())
    }

    fn edge<'b>(&'b self, _map: &GridMap) -> CellEdge<'b> {
        CellEdge { per_node: &self.per_node }
    }

    fn heuristic(&self, map: &GridMap) -> HeuristicScale {
        HeuristicScale { per_m: self.min, ..HeuristicScale::length(map) }
    }
}
