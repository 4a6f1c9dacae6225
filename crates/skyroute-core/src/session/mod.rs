//! Online planning: a [`FlightSession`] fed by point clouds and depth images as the UAV
//! flies, replanning on what it has seen (`docs/session.md`). One idea per file, on the
//! base modules (the search engine, the plan, the validity checker for the truth):
//!
//! - [`blocks`]: the hashed 8 x 8 x 8 blocks under the map and the field;
//! - [`raycast`]: the 3D DDA that walks a ray's cells;
//! - [`map`]: the log-odds occupancy map (OctoMap's update), bounded in memory;
//! - [`distance`]: its distance field, updated incrementally;
//! - [`known`]: the map and field in step, and the clearance tests a planner asks;
//! - [`window`]: the graph a replan searches (a window of cells and a virtual goal);
//! - [`depth`]: the pinhole camera (pose, intrinsics) and a depth image as a scan;
//! - [`follow`]: the `hybrid` mode's field, the APF stepper rolled out on what is known;
//! - [`flight`]: [`FlightSession`], replanning with plan reuse and hysteresis;
//! - [`render`]: depth images of the true world by exact ray casting (the simulator's camera);
//! - [`fly`]: the flight simulator over a scenario.

pub mod blocks;
pub mod depth;
pub mod distance;
pub mod flight;
pub mod fly;
pub mod follow;
pub mod known;
pub mod map;
pub mod params;
pub mod raycast;
pub mod render;
pub mod window;

pub use flight::{FlightSession, SessionStats, SessionStatus};
pub use params::{FollowMode, SessionParams, PARAMS};
