//! `apf_classic`: Khatib's artificial potential field (shared/spec/apf.md section 1), in
//! 2D and 3D. Kept as the baseline the paper improves on: on the trap gallery it must
//! fail *by detecting* the trap (status `local_minimum`), never by hanging.
//!
//! ```text
//! F_att   = k (p_G - p)                 when rho_g <= d_star, else k d_star g (conic)
//! F_rep_i = eta (1/rho_i - 1/rho0) / rho_i^2 n_i       when rho_i <= rho0
//! p      <- p + l F / |F|
//! ```
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! use skyroute_core::plan::Status;
//! let mut scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 40], [0, 20]]
//!     [[world.obstacles]]
//!     kind = "circle"
//!     center = [20, 12]
//!     radius = 3
//!     [mission]
//!     start = [2, 10]
//!     goal = [38, 10]
//!     [planner]
//!     name = "apf_classic"
//! "#, None).unwrap();
//! let plan = skyroute_core::planners::plan(&scn, &scn.planner).unwrap();
//! assert_eq!(plan.status, Status::Exact);
//! ```

use super::apf::{
    fly_within, read_common, threat_force, ApfStepper, Common, Direction, ForceModel, ObstacleSet, ATTRACTION_GAIN,
};
use crate::error::Result;
use crate::geom::{add, norm, scale, sub, unit, P3};
use crate::params::{ParamKind, ParamReader, ParamSpec, Range};
use crate::plan::Plan;
use crate::scenario::{PlannerConfig, Scenario};
use crate::termination::{Limits, Stop};
use crate::threat::Threat;

/// Khatib's gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassicParams {
    /// `k`: attractive gain. Default 1 (only the ratio `eta / k` matters, the step
    /// length being fixed).
    pub k: f64,
    /// `eta`: repulsive gain. Default 20: with `d_star = 10` the attraction is at most
    /// 10, and the repulsion of an obstacle matches it at a clearance of about 1 m with
    /// `rho0 = 5` (at 0.5 m it is 14 times stronger), so the UAV turns away a few steps
    /// before the inflated surface yet passes gaps of a few metres.
    pub eta: f64,
    /// `d_star_m`: beyond it the attraction is conic (constant magnitude `k d_star`),
    /// so the balance with the repulsion is the same all over the 120 m map instead of
    /// 100 times weaker at the start than near the goal. Default 10 m; a value above the
    /// map's diagonal gives Khatib's purely quadratic attraction.
    pub d_star: f64,
}

/// The classic model's own parameters (beside [`super::apf::COMMON_PARAMS`]).
pub const PARAMS: &[ParamSpec] = &[
    ATTRACTION_GAIN,
    ParamSpec {
        name: "eta",
        aliases: &[],
        kind: ParamKind::number(20.0, Range::POSITIVE),
        unit: "",
        doc: "repulsion gain: the repulsion equals the capped pull at about 1 m clearance",
    },
    ParamSpec {
        name: "d_star_m",
        aliases: &["d_star"],
        kind: ParamKind::number(10.0, Range::POSITIVE),
        unit: "m",
        doc: "beyond it the attraction is conic (constant magnitude k * d_star_m)",
    },
];

impl ClassicParams {
    /// Reads `k`, `eta`, `d_star_m`.
    pub fn read(r: &mut ParamReader, _c: &Common) -> Result<Self> {
        Ok(ClassicParams { k: r.number(&PARAMS[0])?, eta: r.number(&PARAMS[1])?, d_star: r.number(&PARAMS[2])? })
    }

    /// The attractive force at `p`.
    #[inline]
    pub fn attraction(&self, p: P3, goal: P3) -> P3 {
        let v = sub(goal, p);
        let r = norm(v);
        if r <= self.d_star {
            scale(v, self.k)
        } else {
            scale(v, self.k * self.d_star / r)
        }
    }

    /// The total force at `p` and the step direction.
    pub fn direction(&self, c: &Common, p: P3, goal: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction {
        let att = self.attraction(p, goal);
        let mut f = att;
        obs.for_each_within(p, c.rho0, |s| {
            let rho = s.clearance.max(c.rho_min);
            let m = self.eta * (1.0 / rho - 1.0 / c.rho0) / (rho * rho);
            f = add(f, scale(s.normal, m));
        });
        if !threats.is_empty() {
            let g = unit(sub(goal, p)).unwrap_or([1.0, 0.0, 0.0]);
            f = add(f, threat_force(threats, p, g, norm(att), c.threat_gain, obs.dim()));
        }
        Direction { dir: unit(f), force: norm(f), attraction: norm(att) }
    }
}

impl ForceModel for ClassicParams {
    fn name(&self) -> &'static str {
        "apf_classic"
    }

    #[inline]
    fn direction(&self, c: &Common, p: P3, goal: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction {
        ClassicParams::direction(self, c, p, goal, obs, threats)
    }
}

/// Plans `scn` with the classic APF.
pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    super::finish_stop("apf_classic", scn, cfg, plan_within(scn, cfg, &cfg.limits()?))
}

/// As [`plan`], within `limits` (the deadline of the whole run, the memory budget).
pub fn plan_within(scn: &Scenario, cfg: &PlannerConfig, limits: &Limits) -> Result<Plan, Stop> {
    let mut r = ParamReader::new(&cfg.params);
    let common = read_common(scn, cfg, &mut r)?;
    let model = ClassicParams::read(&mut r, &common)?;
    r.finish()?;
    fly_within(scn, ApfStepper::in_scenario(model, common, scn), limits)
}
