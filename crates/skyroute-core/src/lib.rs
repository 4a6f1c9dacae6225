//! skyroute-core: the planning engine of skyroute, in pure Rust.
//!
//! The nouns are separate types, as in OMPL: a [`world::World`] (what is there), a
//! [`scenario::Scenario`] (a world plus the problem: start, goal, UAV, cost weights,
//! constraints, planner choice), the planners in [`planners`], and a [`plan::Plan`] (the
//! answer, with its status and statistics). Bad input is an [`error::Error`] that names
//! the field and the value; outcomes such as "no path" are a [`plan::Status`].
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 20], [0, 20]]
//!     [mission]
//!     start = [1, 1]
//!     goal = [18, 18]
//! "#, None).unwrap();
//! let plan = skyroute_core::planners::plan(&scn, &scn.planner).unwrap();
//! assert_eq!(plan.status, skyroute_core::plan::Status::Exact);
//! ```

#![deny(missing_docs)]

pub mod city;
pub mod constraints;
pub mod cost;
pub mod cost_edges;
pub mod error;
pub mod event;
pub mod geom;
pub mod grid;
pub mod grid_walk;
pub mod json_text;
pub mod line_of_sight;
pub mod link_memo;
pub mod movingai;
pub mod params;
pub mod plan;
pub mod planners;
pub mod raster;
pub mod request;
pub mod resolved;
// Being reworked on the `exact` branch (validity module): documented after that merge.
pub mod scenario;
pub mod search;
pub mod session;
// Being reworked on the `exact` branch (validity module): documented after that merge.
pub mod sensing;
// Being reworked on the `exact` branch (validity module): documented after that merge.
pub mod shape_index;
pub mod shapes;
pub mod slab;
pub mod smooth;
pub mod termination;
// Being reworked on the `exact` branch (validity module): documented after that merge.
pub mod terrain;
pub mod threat;
pub mod timing;
pub mod uav;
pub mod validity;
pub mod voxel_set;
pub mod world;

pub use error::{Error, Result};
