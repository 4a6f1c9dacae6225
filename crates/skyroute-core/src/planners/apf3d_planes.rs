//! `apf3d_planes`: the paper's 3D APF by plane decomposition (shared/spec/apf.md
//! section 3). The horizontal plane and the vertical plane through the horizontal goal
//! direction `h` each get their own gains; the two headings are recombined into one
//! unit 3D step and the altitude is clamped into the band `[h_min, h_max]`
//! (`scn.constraints`, default the world's z bounds).
//!
//! ```text
//! F_h   = k1 P_h(p_G - p) + eta1 sum_i P_h f_i
//! F_v   = (k2 |P_h(p_G - p)| + eta2 sum_i f_i . h ,  k2 (z_G - z) + eta2 sum_i f_i . e_z)
//! psi   = atan2(F_h.y, F_h.x)
//! gamma = clamp(atan2(F_v.z, max(F_v.u, eps)), -gamma_max, gamma_max)
//! p    <- p + l (cos gamma cos psi, cos gamma sin psi, sin gamma)
//! ```
//!
//! `f_i` is obstacle `i`'s Ge-Cui force of section 2 at unit gain
//! ([`super::apf_improved::GeCui::force`]); threats add [`super::apf::threat_force`] to
//! both planes. In a 2D world the vertical plane is dropped (the step is `psi` alone).
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! use skyroute_core::plan::Status;
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 40], [0, 40], [0, 30]]
//!     [[world.obstacles]]
//!     kind = "hemisphere"
//!     center = [20, 20, 0]
//!     radius = 8
//!     [mission]
//!     start = [2, 2, 0]
//!     goal = [38, 38, 5]
//!     [planner]
//!     name = "apf3d_planes"
//! "#, None).unwrap();
//! let plan = skyroute_core::planners::plan(&scn, &scn.planner).unwrap();
//! assert_eq!(plan.status, Status::Exact);
//! ```

use super::apf::{fly_within, read_common, threat_force, ApfStepper, Common, Direction, ForceModel, ObstacleSet};
use super::apf_improved::GeCui;
use crate::error::Result;
use crate::geom::{add, dot, norm, sub, unit, P3};
use crate::params::{ParamKind, ParamReader, ParamSpec, Range};
use crate::plan::Plan;
use crate::scenario::{PlannerConfig, Scenario};
use crate::termination::{Limits, Stop};
use crate::threat::Threat;

/// Parameters of the plane-decomposed 3D APF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanesParams {
    /// `k1`: horizontal attraction. Default 1.
    pub k1: f64,
    /// `k2`: vertical attraction. Default 1: climbs towards the goal altitude as eagerly
    /// as it heads for it horizontally (the pitch is limited by `gamma_max`).
    pub k2: f64,
    /// `eta1`: horizontal repulsion gain. Default 0.1, the improved APF's `eta` (same
    /// balance against `k1 rho_g`, see [`super::apf_improved::ImprovedParams::eta`]).
    pub eta1: f64,
    /// `eta2`: vertical repulsion gain. Default 0.1 = `eta1`, so a dome pushes up as hard
    /// as it pushes sideways and the UAV climbs over a low hemisphere instead of
    /// circling it (60 of 60 seeds of `paper-3d` reach the goal).
    pub eta2: f64,
    /// `gamma_max_deg`: the largest climb or descent angle. Default 45 degrees, a
    /// quadrotor's comfortable climb at cruise; in (0, 90].
    pub gamma_max_deg: f64,
    /// The Ge-Cui repulsion's shape.
    pub gecui: GeCui,
}

/// The plane-decomposed model's gains and climb limit (beside
/// [`super::apf_improved::GECUI_PARAMS`] and [`super::apf::COMMON_PARAMS`]).
pub const PARAMS: [ParamSpec; 5] = [
    ParamSpec {
        name: "k1",
        aliases: &[],
        kind: ParamKind::number(1.0, Range::POSITIVE),
        unit: "",
        doc: "attraction gain in the horizontal plane",
    },
    ParamSpec {
        name: "k2",
        aliases: &[],
        kind: ParamKind::number(1.0, Range::POSITIVE),
        unit: "",
        doc: "attraction gain in the vertical plane",
    },
    ParamSpec {
        name: "eta1",
        aliases: &[],
        kind: ParamKind::number(0.1, Range::POSITIVE),
        unit: "",
        doc: "repulsion gain in the horizontal plane",
    },
    ParamSpec {
        name: "eta2",
        aliases: &[],
        kind: ParamKind::number(0.1, Range::POSITIVE),
        unit: "",
        doc: "repulsion gain in the vertical plane",
    },
    ParamSpec {
        name: "gamma_max_deg",
        aliases: &[],
        kind: ParamKind::number(45.0, Range::left_open(0.0, 90.0)),
        unit: "deg",
        doc: "the largest climb or descent angle",
    },
];

impl PlanesParams {
    /// Reads `k1`, `k2`, `eta1`, `eta2`, `gamma_max_deg` and the Ge-Cui shape.
    pub fn read(r: &mut ParamReader, c: &Common) -> Result<Self> {
        let [k1, k2, eta1, eta2, gamma_max_deg] = PARAMS.map(|spec| r.number(&spec));
        let (k1, k2, eta1, eta2, gamma_max_deg) = (k1?, k2?, eta1?, eta2?, gamma_max_deg?);
        let gecui = GeCui::read(r, c)?;
        Ok(PlanesParams { k1, k2, eta1, eta2, gamma_max_deg, gecui })
    }

    /// The recombined unit step direction at `p`.
    pub fn direction(&self, c: &Common, p: P3, goal: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction {
        let v = sub(goal, p);
        let rho_g = norm(v);
        let g = unit(v).unwrap_or([1.0, 0.0, 0.0]);
        let vh = [v[0], v[1], 0.0];
        let dh = norm(vh);
        // The horizontal goal direction; directly above or below the goal, any.
        let h = unit(vh).unwrap_or([1.0, 0.0, 0.0]);
        let mut sum = [0.0; 3];
        obs.for_each_within(p, c.rho0, |s| sum = add(sum, self.gecui.force(c, &s, g, rho_g)));
        let att3 = [self.k1 * vh[0], self.k1 * vh[1], if obs.dim() == 3 { self.k2 * v[2] } else { 0.0 }];
        let t = threat_force(threats, p, g, norm(att3), c.threat_gain, obs.dim());
        let fh = [self.k1 * vh[0] + self.eta1 * sum[0] + t[0], self.k1 * vh[1] + self.eta1 * sum[1] + t[1], 0.0];
        if obs.dim() == 2 {
            let att = self.k1 * dh;
            return Direction { dir: unit(fh), force: norm(fh), attraction: att };
        }
        let fu = self.k2 * dh + self.eta2 * dot(sum, h) + dot(t, h);
        let fz = self.k2 * v[2] + self.eta2 * sum[2] + t[2];
        let psi = fh[1].atan2(fh[0]);
        let gmax = self.gamma_max_deg.to_radians();
        let gamma = fz.atan2(fu.max(1e-9)).clamp(-gmax, gmax);
        let dir = [gamma.cos() * psi.cos(), gamma.cos() * psi.sin(), gamma.sin()];
        let force = norm([fh[0], fh[1], fz]);
        let attraction = norm(att3);
        let dir = if force > 0.0 { Some(dir) } else { None };
        Direction { dir, force, attraction }
    }
}

impl ForceModel for PlanesParams {
    fn name(&self) -> &'static str {
        "apf3d_planes"
    }

    #[inline]
    fn direction(&self, c: &Common, p: P3, goal: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction {
        PlanesParams::direction(self, c, p, goal, obs, threats)
    }
}

/// Plans `scn` with the plane-decomposed 3D APF.
pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    super::finish_stop("apf3d_planes", scn, cfg, plan_within(scn, cfg, &cfg.limits()?))
}

/// As [`plan`], within `limits` (the deadline of the whole run, the memory budget).
pub fn plan_within(scn: &Scenario, cfg: &PlannerConfig, limits: &Limits) -> Result<Plan, Stop> {
    let mut r = ParamReader::new(&cfg.params);
    let common = read_common(scn, cfg, &mut r)?;
    let model = PlanesParams::read(&mut r, &common)?;
    r.finish()?;
    fly_within(scn, ApfStepper::in_scenario(model, common, scn), limits)
}
