//! The potential field of an APF planner sampled at points, for plots (the force field as
//! a quiver under the path): the step direction each point would take, with `|F|` and
//! `|F_att|`. The hybrid samples the field it flies.
//!
//! ```
//! use skyroute_core::planners::field::force_field;
//! use skyroute_core::scenario::{PlannerConfig, Scenario};
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 20], [0, 20]]
//!     [mission]
//!     start = [1, 1]
//!     goal = [19, 1]
//! "#, None).unwrap();
//! let f = force_field(&scn, &PlannerConfig::named("apf_classic"), &[[5.0, 1.0, 0.0]]).unwrap();
//! assert!((f[0].direction[0] - 1.0).abs() < 1e-12);   // straight at the goal
//! ```

use super::apf::ObstacleSet;
use super::apf_model;
use super::hybrid::HybridParams;
use crate::error::{Error, Result};
use crate::geom::P3;
use crate::scenario::{PlannerConfig, Scenario};

/// The field at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSample {
    /// Unit step direction (zero where the force vanishes).
    pub direction: P3,
    /// `|F|`.
    pub force: f64,
    /// `|F_att|`.
    pub attraction: f64,
}

/// Samples the field of the APF planner `cfg.name` (or the hybrid's) at `points`.
pub fn force_field(scn: &Scenario, cfg: &PlannerConfig, points: &[P3]) -> Result<Vec<FieldSample>> {
    let apf = match cfg.name.as_str() {
        "apf_classic" | "apf_improved" | "apf3d_planes" => {
            let (c, _) = super::post::split_options(cfg)?;
            apf_model::stepper(scn, &c)?
        }
        "hybrid" => {
            let (c, _) = super::post::split_options(cfg)?;
            let (hp, apf_cfg) = HybridParams::split(scn, &c)?;
            apf_model::stepper_as(scn, &apf_cfg, &hp.apf)?
        }
        other => {
            return Err(Error::invalid(
                "planner.name",
                other,
                "has no potential field (choose an APF planner or hybrid)",
            ))
        }
    };
    let obs = ObstacleSet::from_world(&scn.world, scn.uav.inflation())?;
    Ok(points
        .iter()
        .map(|&p| {
            let d = apf.direction_at(p, &obs, &scn.world.threats);
            FieldSample { direction: d.dir.unwrap_or([0.0; 3]), force: d.force, attraction: d.attraction }
        })
        .collect())
}
