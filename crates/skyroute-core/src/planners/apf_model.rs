//! The three force models by name: [`Model`], one of `apf_classic`, `apf_improved` and
//! `apf3d_planes` chosen at run time, and the stepper of a planner configuration
//! ([`stepper`], [`stepper_as`]). The hybrid flies the model its `apf` parameter names,
//! and the force-field sampler draws any; the APF planners themselves fly their own
//! model type directly. This module stands above the models, which stand on
//! [`super::apf`] (so the stepper never names a model).
//!
//! ```
//! use skyroute_core::planners::apf_model;
//! use skyroute_core::planners::apf::ForceModel;
//! use skyroute_core::scenario::{PlannerConfig, Scenario};
//! let scn = Scenario::from_toml_str(
//!     "[world]\nbounds = [[0, 30], [0, 30]]\n[mission]\nstart = [2, 2]\ngoal = [28, 28]\n",
//!     None,
//! )
//! .unwrap();
//! let st = apf_model::stepper_as(&scn, &PlannerConfig::named("hybrid"), "apf_classic").unwrap();
//! assert_eq!(st.model.name(), "apf_classic");
//! assert!(apf_model::stepper(&scn, &PlannerConfig::named("astar")).is_err());
//! ```

use super::apf::{read_common, ApfStepper, Common, Direction, ForceModel, ObstacleSet};
use super::{apf3d_planes, apf_classic, apf_improved, PLANNERS};
use crate::error::{Error, Result};
use crate::geom::P3;
use crate::params::ParamReader;
use crate::scenario::{PlannerConfig, Scenario};
use crate::threat::Threat;

/// Which force law drives the steps, chosen by name.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    /// Khatib's field (`apf_classic`).
    Classic(apf_classic::ClassicParams),
    /// The improved field (`apf_improved`).
    Improved(apf_improved::ImprovedParams),
    /// The plane-decomposed 3D field (`apf3d_planes`).
    Planes(apf3d_planes::PlanesParams),
}

impl ForceModel for Model {
    fn name(&self) -> &'static str {
        match self {
            Model::Classic(m) => m.name(),
            Model::Improved(m) => m.name(),
            Model::Planes(m) => m.name(),
        }
    }

    #[inline]
    fn direction(&self, c: &Common, p: P3, goal: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction {
        match self {
            Model::Classic(m) => m.direction(c, p, goal, obs, threats),
            Model::Improved(m) => m.direction(c, p, goal, obs, threats),
            Model::Planes(m) => m.direction(c, p, goal, obs, threats),
        }
    }
}

/// The stepper of the APF planner `cfg.name` for `scn`, with its parameters read
/// (unknown names rejected).
pub fn stepper(scn: &Scenario, cfg: &PlannerConfig) -> Result<ApfStepper<Model>> {
    stepper_as(scn, cfg, &cfg.name)
}

/// As [`stepper`], for the model `name` whatever `cfg.name` says (the hybrid reads its
/// APF parameters this way).
pub fn stepper_as(scn: &Scenario, cfg: &PlannerConfig, name: &str) -> Result<ApfStepper<Model>> {
    let mut r = ParamReader::new(&cfg.params);
    let common = read_common(scn, cfg, &mut r)?;
    let model = match name {
        "apf_classic" => Model::Classic(apf_classic::ClassicParams::read(&mut r, &common)?),
        "apf_improved" => Model::Improved(apf_improved::ImprovedParams::read(&mut r, &common)?),
        "apf3d_planes" => Model::Planes(apf3d_planes::PlanesParams::read(&mut r, &common)?),
        other => return Err(Error::UnknownPlanner { name: other.into(), known: PLANNERS.join(", ") }),
    };
    r.finish()?;
    Ok(ApfStepper::in_scenario(model, common, scn))
}
