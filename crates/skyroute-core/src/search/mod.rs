//! The search engine as a family, one idea per file (style.md, principles 4, 8 and 13):
//!
//! - [`graph`]: the [`Graph`] trait the engine searches;
//! - [`engine`]: the one generic A* ([`AStar`]) with its reusable buffers, heap, budgets
//!   and results;
//! - `links`: Lazy Theta*'s any-angle links (the engine's `ANY_ANGLE` variant);
//! - [`lattice`]: the one padded grid layout ([`Lattice`]: moves, neighbourhood bits,
//!   corner masks) and [`GridMap`], the free/blocked bytes on it, shared by grid A*, Jump
//!   Point Search and Theta*;
//! - [`grid_astar`](mod@grid_astar): A* on a [`GridMap`] with pluggable edge costs ([`GridCosts`]);
//! - [`jps`]: Jump Point Search on a 2D [`GridMap`];
//! - [`jps3d`]: Jump Point Search on a 26-connected 3D [`GridMap`] (canonical ordering);
//! - [`algorithm`]: the choice between the two by name ([`GridAlgorithm`]);
//! - [`cell_costs`]: per-cell traversal multipliers ([`CellCosts`]) as grid edge costs;
//! - [`searcher`]: [`GridSearcher`], a grid prepared once for many queries, one at a time
//!   or in parallel, with its buffers kept.
//!
//! The mission's edge costs live above, in [`crate::cost_edges`].

pub mod algorithm;
pub mod cell_costs;
pub mod engine;
pub mod graph;
pub mod grid_astar;
pub mod jps;
pub mod jps3d;
pub mod lattice;
mod links;
pub mod searcher;
pub mod sparse;

pub use algorithm::GridAlgorithm;
pub use cell_costs::CellCosts;
pub use engine::{AStar, SearchLimits, SearchResult, SearchStatus};
pub use graph::{Graph, NO_PARENT};
pub use grid_astar::{
    grid_astar, EdgeCost, GridCosts, GridPath, GridSearch, GridSearchOptions, HeuristicScale, LengthCost,
};
pub use lattice::{GridMap, Lattice};
pub use searcher::GridSearcher;
