//! The scenario file as serde reads it: one struct per table, unknown keys refused.

use super::config::{Constraints, RandomSpec, DEFAULT_PLANNER};
use crate::params::Params;
use crate::uav::Uav;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScenario {
    pub(super) name: Option<String>,
    pub(super) world: RawWorld,
    #[serde(default)]
    pub(super) uav: RawUav,
    pub(super) mission: RawMission,
    #[serde(default)]
    pub(super) cost: RawCost,
    #[serde(default)]
    pub(super) constraints: Constraints,
    #[serde(default)]
    pub(super) planner: RawPlanner,
    pub(super) geo: Option<RawGeo>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWorld {
    pub(super) bounds: Vec<Vec<f64>>,
    pub(super) resolution: Option<f64>,
    #[serde(default)]
    pub(super) obstacles: Vec<RawObstacle>,
    #[serde(default)]
    pub(super) threats: Vec<RawThreat>,
    pub(super) random: Option<RandomSpec>,
    pub(super) map: Option<RawMap>,
    pub(super) terrain: Option<RawTerrain>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTerrain {
    /// Spacing of the height grid (metres).
    pub(super) resolution: f64,
    /// Inline heights, `heights[ix][iy]`.
    pub(super) heights: Option<Vec<Vec<f64>>>,
    /// A `.npy` file of shape `(nx, ny)`, relative to the scenario file.
    pub(super) file: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObstacle {
    pub(super) kind: String,
    pub(super) center: Option<Vec<f64>>,
    pub(super) radius: Option<f64>,
    pub(super) height: Option<f64>,
    pub(super) min: Option<Vec<f64>>,
    pub(super) max: Option<Vec<f64>>,
    pub(super) vertices: Option<Vec<Vec<f64>>>,
    pub(super) holes: Option<Vec<Vec<Vec<f64>>>>,
    pub(super) floor: Option<f64>,
    pub(super) ceiling: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawThreat {
    pub(super) kind: String,
    pub(super) center: Vec<f64>,
    pub(super) radius: f64,
    #[serde(default = "one")]
    pub(super) intensity: f64,
    pub(super) r50: Option<f64>,
    pub(super) band: Option<f64>,
    #[serde(default)]
    pub(super) masking: bool,
    pub(super) mast_height: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMap {
    pub(super) movingai: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGeo {
    pub(super) origin: Vec<f64>,
    pub(super) datum: Option<String>,
    pub(super) geoid_height_m: Option<f64>,
}

/// The `[uav]` table; every key defaults to [`Uav::default`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct RawUav {
    pub(super) radius: f64,
    pub(super) margin: f64,
    pub(super) sensor_range: Option<f64>,
    pub(super) v_min: f64,
    pub(super) v_max: f64,
    pub(super) a_max: f64,
    pub(super) mass_kg: f64,
    pub(super) hover_power_w: f64,
}

impl Default for RawUav {
    fn default() -> Self {
        let d = Uav::default();
        RawUav {
            radius: d.radius,
            margin: d.margin,
            sensor_range: d.sensor_range,
            v_min: d.v_min,
            v_max: d.v_max,
            a_max: d.a_max,
            mass_kg: d.mass_kg,
            hover_power_w: d.hover_power_w,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMission {
    pub(super) start: Vec<f64>,
    pub(super) goal: Vec<f64>,
    #[serde(default = "one")]
    pub(super) value: f64,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCost {
    pub(super) w_threat: Option<f64>,
    pub(super) w_fuel: Option<f64>,
    pub(super) fuel_per_m: Option<f64>,
    pub(super) fuel_per_m_climb: Option<f64>,
    pub(super) fuel_per_m_descent: Option<f64>,
    pub(super) w_altitude: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPlanner {
    #[serde(default = "default_planner")]
    pub(super) name: String,
    pub(super) max_steps: Option<u64>,
    pub(super) max_expansions: Option<u64>,
    pub(super) deadline_s: Option<f64>,
    pub(super) max_memory_mb: Option<f64>,
    #[serde(default)]
    pub(super) params: Params,
}

impl Default for RawPlanner {
    fn default() -> Self {
        RawPlanner {
            name: default_planner(),
            max_steps: None,
            max_expansions: None,
            deadline_s: None,
            max_memory_mb: None,
            params: Params::new(),
        }
    }
}

fn one() -> f64 {
    1.0
}
fn default_planner() -> String {
    DEFAULT_PLANNER.to_string()
}
