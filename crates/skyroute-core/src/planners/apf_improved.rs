//! `apf_improved`: the paper's improved 2D APF (shared/spec/apf.md section 2): Ge and
//! Cui's goal-scaled repulsion (IEEE T-RA 16(5), 2000) with the near/far split and the
//! tangential direction rule.
//!
//! For obstacle `i` at clearance `rho_i <= rho0` (exponent `e = n_near` when
//! `rho_i < rho_near`, else `n`; `m = eta`):
//!
//! ```text
//! Y_r_i = m (1/rho_i - 1/rho0) rho_g^e / rho_i^2                 along n_i
//! Y_a_i = (e/2) m (1/rho_i - 1/rho0)^2 rho_g^(e-1)               along g
//! F_i   = Y_r_i n_i + Y_a_i g + (near and ahead ? kappa Y_r_i t_i : 0)
//! F     = k (p_G - p) + sum_i F_i + F_threats ;   p <- p + l F / |F|
//! ```
//!
//! `t_i` is the unit vector perpendicular to `n_i` closest to `g` (its projection on the
//! tangent plane); when `g` is parallel to `n_i` (start, obstacle and goal collinear) the
//! tie-break is `n_i` rotated +90 degrees about z. "Ahead" means `(c_i - p) . g > 0` with
//! `c_i` the nearest surface point, i.e. `n_i . g < 0`. `direction_rule = "x_axis"` is the
//! paper's literal layout: ahead means `p.x < c_i.x`, and `t_i` is the perpendicular of
//! `n_i` in the x-y plane with `t.y >= 0`.
//!
//! In 3D the same formulas apply with 3D vectors (a full-3D force; the tangent is the
//! projection of `g` on the tangent plane of the obstacle). The paper's 3D method is the
//! plane decomposition of [`super::apf3d_planes`].
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! use skyroute_core::plan::Status;
//! // Start, obstacle and goal on one line: the tie-break goes round it.
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 40], [0, 20]]
//!     [[world.obstacles]]
//!     kind = "circle"
//!     center = [20, 10]
//!     radius = 3
//!     [mission]
//!     start = [2, 10]
//!     goal = [38, 10]
//!     [planner]
//!     name = "apf_improved"
//! "#, None).unwrap();
//! let plan = skyroute_core::planners::plan(&scn, &scn.planner).unwrap();
//! assert_eq!(plan.status, Status::Exact);
//! ```

use super::apf::{
    fly_within, read_common, threat_force, ApfStepper, Common, Direction, ForceModel, ObstacleSet, Sample,
    ATTRACTION_GAIN,
};
use crate::error::{Error, Result};
use crate::geom::{add, dot, norm, scale, sub, unit, P3};
use crate::params::{Fallback, ParamKind, ParamReader, ParamSpec, Range};
use crate::plan::Plan;
use crate::scenario::{PlannerConfig, Scenario};
use crate::termination::{Limits, Stop};
use crate::threat::Threat;

/// Which obstacles count as "ahead" and which way the tangential term turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectionRule {
    /// Ahead: `(c_i - p) . g > 0`; tangent: the perpendicular of `n_i` nearest to `g`.
    Tangent,
    /// The paper's literal rule: ahead: `p.x < c_i.x`; tangent with positive y.
    XAxis,
}

/// The shape of the Ge-Cui obstacle force (everything but the gain `m`); shared with
/// the plane-decomposed 3D planner, which uses it at unit gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeCui {
    /// `n`: exponent of `rho_g` in the repulsion of far obstacles. Default 2: the paper's
    /// `R_a = rho_g^2`.
    pub n: f64,
    /// `rho_near` (m): obstacles with `rho_i < rho_near` are near. Default `rho0 / 2`
    /// (spec).
    pub rho_near: f64,
    /// `n_near`: the exponent for near obstacles. Default `n` (spec; the circulating
    /// MATLAB code uses 0.5).
    pub n_near: f64,
    /// `kappa` in [0, 1]: weight of the tangential term. Default 0.5 (spec); 0 is plain
    /// Ge-Cui.
    pub kappa: f64,
    /// `direction_rule`: "tangent" (default) or "x_axis".
    pub rule: DirectionRule,
}

/// The Ge-Cui repulsion's parameters (`apf_improved` and `apf3d_planes` read them).
pub const GECUI_PARAMS: [ParamSpec; 5] = [
    ParamSpec {
        name: "n",
        aliases: &[],
        kind: ParamKind::number(2.0, Range::NON_NEGATIVE),
        unit: "",
        doc: "exponent of rho_g (the paper's R_a = rho_g^2)",
    },
    ParamSpec {
        name: "rho_near_m",
        aliases: &["rho_near"],
        kind: ParamKind::number_by("rho0_m / 2", Range::POSITIVE),
        unit: "m",
        doc: "near/far split of the obstacles (at most rho0_m)",
    },
    ParamSpec {
        name: "n_near",
        aliases: &[],
        kind: ParamKind::number_by("n", Range::NON_NEGATIVE),
        unit: "",
        doc: "exponent of rho_g for near obstacles",
    },
    ParamSpec {
        name: "kappa",
        aliases: &[],
        kind: ParamKind::number(0.5, Range::closed(0.0, 1.0)),
        unit: "",
        doc: "weight of the tangential term (0: plain Ge-Cui)",
    },
    ParamSpec {
        name: "direction_rule",
        aliases: &[],
        kind: ParamKind::Word { default: Fallback::Value("tangent"), options: &["tangent", "x_axis"] },
        unit: "",
        doc: "the tangent's side: `tangent` (toward the goal) or `x_axis` (the paper's literal rule)",
    },
];

/// The improved model's gains (beside [`GECUI_PARAMS`] and [`super::apf::COMMON_PARAMS`]).
pub const PARAMS: &[ParamSpec] = &[
    ATTRACTION_GAIN,
    ParamSpec {
        name: "eta",
        aliases: &[],
        kind: ParamKind::number(0.1, Range::POSITIVE),
        unit: "",
        doc: "repulsion gain (the balance point inside rho_near_m at 20-100 m from the goal)",
    },
];

impl GeCui {
    /// Reads `n`, `rho_near_m`, `n_near`, `kappa`, `direction_rule`.
    pub fn read(r: &mut ParamReader, c: &Common) -> Result<Self> {
        let [n_spec, rho_near_spec, n_near_spec, kappa_spec, rule_spec] = GECUI_PARAMS;
        let n = r.number(&n_spec)?;
        let rho_near = r.number_or(&rho_near_spec, 0.5 * c.rho0)?;
        if rho_near > c.rho0 {
            return Err(Error::param(
                r.given_name(&rho_near_spec),
                rho_near,
                format!("must not exceed rho0_m = {}", c.rho0),
            ));
        }
        let n_near = r.number_or(&n_near_spec, n)?;
        let kappa = r.number(&kappa_spec)?;
        let rule = match r.word(&rule_spec)?.as_str() {
            "x_axis" => DirectionRule::XAxis,
            _ => DirectionRule::Tangent,
        };
        Ok(GeCui { n, rho_near, n_near, kappa, rule })
    }

    /// The tangent `t_i` of section 2 (unit, perpendicular to `normal`).
    #[inline]
    pub fn tangent(&self, normal: P3, g: P3) -> P3 {
        let rot = [-normal[1], normal[0], 0.0];
        match self.rule {
            DirectionRule::Tangent => {
                let t = sub(g, scale(normal, dot(g, normal)));
                if norm(t) > 1e-9 {
                    return unit(t).unwrap_or(rot);
                }
                // Collinear: the fixed tie-break, n rotated +90 degrees about z.
                unit(rot).unwrap_or([1.0, 0.0, 0.0])
            }
            DirectionRule::XAxis => match unit(rot) {
                Some(t) if t[1] > 1e-12 => t,
                Some(t) if t[1] < -1e-12 => scale(t, -1.0),
                Some(t) => t,
                None => [0.0, 1.0, 0.0],
            },
        }
    }

    /// Obstacle `s`'s force at unit gain `m = 1`, with `g` the unit goal direction and
    /// `p` the position.
    #[inline]
    pub fn force(&self, c: &Common, s: &Sample, g: P3, rho_g: f64) -> P3 {
        let rho = s.clearance.max(c.rho_min);
        let near = rho < self.rho_near;
        let e = if near { self.n_near } else { self.n };
        let a = 1.0 / rho - 1.0 / c.rho0;
        let y_r = a * rho_g.powf(e) / (rho * rho);
        let y_a = 0.5 * e * a * a * rho_g.powf(e - 1.0);
        let mut f = add(scale(s.normal, y_r), scale(g, y_a));
        if near && self.kappa > 0.0 {
            let ahead = match self.rule {
                DirectionRule::Tangent => dot(s.normal, g) < 0.0,
                DirectionRule::XAxis => s.normal[0] < 0.0,
            };
            if ahead {
                f = add(f, scale(self.tangent(s.normal, g), self.kappa * y_r));
            }
        }
        f
    }
}

/// Parameters of the improved APF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImprovedParams {
    /// `k`: attractive gain. Default 1.
    pub k: f64,
    /// `eta` (the paper's `m`): repulsive gain. Default 0.1: the repulsion carries
    /// `rho_g^2`, so next to an obstacle at clearance `rho` it matches the attraction
    /// `k rho_g` where `eta (1/rho - 1/rho0) rho_g / rho^2 = k`; with 0.1 (and
    /// `rho0 = 5`) that is at about 1.2 m clearance 20 m from the goal and 1.9 m at 100 m
    /// (the paper's start distance), inside `rho_near = 2.5` where the tangential term
    /// turns the UAV round. Over 60 seeds of `paper-2d` it reaches the goal on 41
    /// (0.5: 35, 1: 30); the failures are true minima in front of gaps between
    /// overlapping circles, the hybrid's work.
    pub eta: f64,
    /// The Ge-Cui repulsion's shape.
    pub gecui: GeCui,
}

impl ImprovedParams {
    /// Reads `k`, `eta` and the Ge-Cui shape.
    pub fn read(r: &mut ParamReader, c: &Common) -> Result<Self> {
        let k = r.number(&PARAMS[0])?;
        let eta = r.number(&PARAMS[1])?;
        let gecui = GeCui::read(r, c)?;
        Ok(ImprovedParams { k, eta, gecui })
    }

    /// The total force at `p` and the step direction.
    pub fn direction(&self, c: &Common, p: P3, goal: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction {
        let v = sub(goal, p);
        let rho_g = norm(v);
        let g = unit(v).unwrap_or([1.0, 0.0, 0.0]);
        let att = scale(v, self.k);
        let mut rep = [0.0; 3];
        obs.for_each_within(p, c.rho0, |s| rep = add(rep, self.gecui.force(c, &s, g, rho_g)));
        let mut f = add(att, scale(rep, self.eta));
        if !threats.is_empty() {
            f = add(f, threat_force(threats, p, g, norm(att), c.threat_gain, obs.dim()));
        }
        Direction { dir: unit(f), force: norm(f), attraction: norm(att) }
    }
}

impl ForceModel for ImprovedParams {
    fn name(&self) -> &'static str {
        "apf_improved"
    }

    #[inline]
    fn direction(&self, c: &Common, p: P3, goal: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction {
        ImprovedParams::direction(self, c, p, goal, obs, threats)
    }
}

/// Plans `scn` with the improved APF.
pub fn plan(scn: &Scenario, cfg: &PlannerConfig) -> Result<Plan> {
    super::finish_stop("apf_improved", scn, cfg, plan_within(scn, cfg, &cfg.limits()?))
}

/// As [`plan`], within `limits` (the deadline of the whole run, the memory budget).
pub fn plan_within(scn: &Scenario, cfg: &PlannerConfig, limits: &Limits) -> Result<Plan, Stop> {
    let mut r = ParamReader::new(&cfg.params);
    let common = read_common(scn, cfg, &mut r)?;
    let model = ImprovedParams::read(&mut r, &common)?;
    r.finish()?;
    fly_within(scn, ApfStepper::in_scenario(model, common, scn), limits)
}
