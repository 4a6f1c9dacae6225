//! The machinery shared by the potential-field planners (shared/spec/apf.md sections 0
//! and 4): the obstacle view the forces read, the certified collision check, the trap
//! detector (C1..C5, in [`super::apf_trap`]), the stepping state [`ApfStepper`] and the plan loop.
//!
//! The three force models live in their own modules ([`super::apf_classic`],
//! [`super::apf_improved`], [`super::apf3d_planes`]), which stand on this one; it only
//! needs a [`ForceModel`] that turns "where am I, what is near" into a step direction.
//! [`super::apf_model`], above the models, picks one by name (the hybrid flies any).
//!
//! The stepping API is public so that the hybrid planner can fly APF, stop at a trap,
//! run A*, and resume, and so that it can hand in only the obstacles sensed so far:
//!
//! ```
//! use skyroute_core::planners::apf::{ObstacleSet, StepOutcome};
//! use skyroute_core::planners::apf_model;
//! use skyroute_core::scenario::{PlannerConfig, Scenario};
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 30], [0, 30]]
//!     [[world.obstacles]]
//!     kind = "circle"
//!     center = [15, 14]
//!     radius = 3
//!     [mission]
//!     start = [2, 2]
//!     goal = [28, 28]
//! "#, None).unwrap();
//! let cfg = PlannerConfig::named("apf_improved");
//! let mut apf = apf_model::stepper(&scn, &cfg).unwrap();
//! // Known obstacles: none yet (an unknown environment); add what the sensor sees.
//! let mut known = ObstacleSet::empty(scn.world.dim, scn.uav.inflation());
//! known.push(&scn.world.obstacles[0]);
//! let outcome = loop {
//!     match apf.step(&known, &scn.world.threats) {
//!         StepOutcome::Moved { .. } => continue,
//!         other => break other,
//!     }
//! };
//! assert!(matches!(outcome, StepOutcome::Reached { .. }));
//! ```

use crate::error::{Error, Result};
use crate::event::EventKind;
use crate::geom::{add, dist, dot, norm, scale, sub, unit, P3};
use crate::params::{ParamKind, ParamReader, ParamSpec, Range};
use crate::plan::{Event, Plan, Source, Status};
use crate::scenario::{PlannerConfig, Scenario};
use crate::termination::{Limits, Stop};
use crate::threat::Threat;

// ---------------------------------------------------------------------------------------
pub use super::apf_trap::{Criterion, Observation, TrapDetector, TrapParams};
use super::apf_trap::{OSC_COS, OSC_FRAC, TRAP_DELTA, TRAP_EPS_F, TRAP_EPS_G, TRAP_N};
pub use crate::validity::{path_min_clearance, ObstacleSet, Sample, VoxelSet};

// ---------------------------------------------------------------------------------------
// Threats.

/// Repulsion of the soft threats (a documented skyroute choice; the paper treats threats
/// as obstacles): inside a threat of radius `R`, at distance `d` from its centre,
///
/// `F_t = threat_gain * intensity * (1 - d / R) * |F_att| * (p - c) / d`
///
/// It is measured in units of the attraction `|F_att|`, so a threat bends the route the
/// same way far from and near the goal, and it is bounded: a threat is a cost, not a
/// wall; with `threat_gain * intensity < 1` it can never by itself stop the UAV (flying
/// through is allowed when there is no way round), and a goal inside a threat stays
/// reachable because the push vanishes with the attraction. At the centre itself it
/// points perpendicular to the goal direction `g`.
///
/// ```
/// use skyroute_core::planners::apf::threat_force;
/// use skyroute_core::threat::{Threat, ThreatKind};
/// let t = [Threat::new(ThreatKind::Radar, [0.0, 0.0, 0.0], 10.0, 1.0)];
/// let f = threat_force(&t, [5.0, 0.0, 0.0], [0.0, 1.0, 0.0], 4.0, 0.5, 2);
/// assert!((f[0] - 0.5 * 0.5 * 4.0).abs() < 1e-12 && f[1] == 0.0);
/// ```
pub fn threat_force(threats: &[Threat], p: P3, g: P3, attraction: f64, gain: f64, dim: usize) -> P3 {
    let mut f = [0.0; 3];
    if gain == 0.0 {
        return f;
    }
    for t in threats {
        let mut v = sub(p, t.center);
        if dim == 2 {
            v[2] = 0.0;
        }
        let d = norm(v);
        if d >= t.radius {
            continue;
        }
        let u = unit(v).unwrap_or([-g[1], g[0], 0.0]);
        let m = gain * t.intensity * (1.0 - d / t.radius) * attraction;
        f = add(f, scale(u, m));
    }
    f
}

// ---------------------------------------------------------------------------------------
// Parameters every APF planner shares.

/// The parameters of section 0 and 4 shared by every APF planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Common {
    /// `step_m`: the length `l` of one step. Default 0.5 m = half the default grid
    /// resolution and half the default UAV inflation, so one step can never jump across
    /// the 1 m clearance band and the path is smooth at the paper's 120 m scale.
    pub step: f64,
    /// `goal_tol_m`: success radius. Default `step_m` (spec section 1). Must be
    /// `>= step_m / 2`: a fixed-length step can otherwise hop over the goal for ever.
    pub goal_tol: f64,
    /// `rho0_m`: influence distance. Default 5 m: a few steps of warning before a
    /// 1 m-inflated obstacle, and less than the smallest gap of the paper's random
    /// circles at which repulsion from both sides would close a corridor.
    pub rho0: f64,
    /// `rho_min_m`: clamp of the clearance, keeps the forces finite. Default 1e-3 m
    /// (spec section 0).
    pub rho_min: f64,
    /// `threat_gain`: gain of [`threat_force`], in units of the attraction. Default 0.5:
    /// at the centre of a unit-intensity threat the push is half the pull, so the route
    /// bends round a threat when it can (up to about 27 degrees) but a threat alone never
    /// traps the UAV; 0 ignores threats.
    pub threat_gain: f64,
    /// The trap detector's parameters.
    pub trap: TrapParams,
}

/// `step_m`: the length `l` of one step.
pub const STEP: ParamSpec = ParamSpec {
    name: "step_m",
    aliases: &["step"],
    kind: ParamKind::number(0.5, Range::POSITIVE),
    unit: "m",
    doc: "step length; half the default resolution and inflation, so a step never jumps the 1 m clearance band",
};
/// `goal_tol_m`: the success radius.
pub const GOAL_TOL: ParamSpec = ParamSpec {
    name: "goal_tol_m",
    aliases: &["goal_tol"],
    kind: ParamKind::number_by("step_m", Range::POSITIVE),
    unit: "m",
    doc: "success radius (must be >= step_m / 2)",
};
/// `rho0_m`: the influence distance.
pub const RHO0: ParamSpec = ParamSpec {
    name: "rho0_m",
    aliases: &["rho0"],
    kind: ParamKind::number(5.0, Range::POSITIVE),
    unit: "m",
    doc: "influence distance of an obstacle",
};
/// `rho_min_m`: the clamp of the clearance.
pub const RHO_MIN: ParamSpec = ParamSpec {
    name: "rho_min_m",
    aliases: &["rho_min"],
    kind: ParamKind::number(1e-3, Range::POSITIVE),
    unit: "m",
    doc: "clamp of the clearance, keeps the forces finite (below rho0_m)",
};
/// `threat_gain`: the threat repulsion, in units of the attraction.
pub const THREAT_GAIN: ParamSpec = ParamSpec {
    name: "threat_gain",
    aliases: &[],
    kind: ParamKind::number(0.5, Range::NON_NEGATIVE),
    unit: "",
    doc: "threat repulsion in units of the attraction (a threat alone never traps; 0 ignores threats)",
};
/// `k`: the attraction gain of the classic and the improved model (the plane model has
/// one per plane).
pub const ATTRACTION_GAIN: ParamSpec = ParamSpec {
    name: "k",
    aliases: &[],
    kind: ParamKind::number(1.0, Range::POSITIVE),
    unit: "",
    doc: "attraction gain",
};

/// The parameters every APF model reads ([`Common`], [`TrapParams`]).
pub const COMMON_PARAMS: &[ParamSpec] =
    &[STEP, GOAL_TOL, RHO0, RHO_MIN, THREAT_GAIN, TRAP_N, TRAP_DELTA, TRAP_EPS_G, TRAP_EPS_F, OSC_COS, OSC_FRAC];

impl Common {
    /// Reads the shared parameters; `max_steps` is the C5 budget.
    pub fn read(r: &mut ParamReader, max_steps: u64) -> Result<Common> {
        let step = r.number(&STEP)?;
        let goal_tol = r.number_or(&GOAL_TOL, step)?;
        if goal_tol < 0.5 * step {
            return Err(Error::param(
                r.given_name(&GOAL_TOL),
                goal_tol,
                format!("must be >= step_m / 2 = {} (a step of fixed length cannot otherwise converge)", 0.5 * step),
            ));
        }
        let rho0 = r.number(&RHO0)?;
        let rho_min = r.number(&RHO_MIN)?;
        if rho_min >= rho0 {
            return Err(Error::param(r.given_name(&RHO_MIN), rho_min, format!("must be below rho0_m = {rho0}")));
        }
        let threat_gain = r.number(&THREAT_GAIN)?;
        let trap = TrapParams::read(r, step, max_steps)?;
        Ok(Common { step, goal_tol, rho0, rho_min, threat_gain, trap })
    }
}

/// The default C5 budget: `10 * straight_line / step + 1000`.
pub fn default_max_steps(scn: &Scenario, step: f64) -> u64 {
    let s = 10.0 * dist(scn.start, scn.goal) / step + 1000.0;
    s.min(1e12) as u64
}

// ---------------------------------------------------------------------------------------
// The force models.

/// A step direction with the magnitudes the trap detector needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Direction {
    /// Unit direction of the step (`None`: the force vanished).
    pub dir: Option<P3>,
    /// `|F|`.
    pub force: f64,
    /// `|F_att|`.
    pub attraction: f64,
}

/// A force law: what turns "where am I, what is near" into a step direction. The three
/// models implement it (`ClassicParams`, `ImprovedParams`, `PlanesParams`), and
/// [`super::apf_model::Model`] for any of them chosen by name.
pub trait ForceModel {
    /// The planner name of the model.
    fn name(&self) -> &'static str;
    /// The step direction at `p` towards `goal`.
    fn direction(&self, c: &Common, p: P3, goal: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction;
}

/// The shared parameters of `cfg` ([`Common`]) with the C5 budget `cfg.max_steps`
/// (default [`default_max_steps`]), read from `r` (the model then reads its own).
pub fn read_common(scn: &Scenario, cfg: &PlannerConfig, r: &mut ParamReader) -> Result<Common> {
    let mut common = Common::read(r, 0)?;
    common.trap.max_steps = cfg.max_steps.unwrap_or_else(|| default_max_steps(scn, common.step));
    Ok(common)
}

// ---------------------------------------------------------------------------------------
// The stepping state.

/// What one call of [`ApfStepper::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// Took one step to `to`.
    Moved {
        /// The new position.
        to: P3,
    },
    /// Within `goal_tol` of the goal with a clear last segment: the position is now the
    /// goal itself (the caller appends it as the last vertex).
    Reached {
        /// The goal (the new position).
        goal: P3,
    },
    /// A trap (or the budget, C5) at `at`; the position did not change.
    Trapped {
        /// The criterion that fired.
        criterion: Criterion,
        /// Where.
        at: P3,
    },
}

/// The state of one potential-field flight under the force law `M`: position, step
/// count and trap detector.
#[derive(Debug, Clone)]
pub struct ApfStepper<M> {
    /// The force law.
    pub model: M,
    /// The shared parameters.
    pub common: Common,
    /// The goal.
    pub goal: P3,
    pos: P3,
    steps: u64,
    detector: TrapDetector,
    dim: usize,
    /// The box every position is clamped into (world bounds, altitude band).
    lo: P3,
    hi: P3,
    done: Option<StepOutcome>,
}

impl<M: ForceModel> ApfStepper<M> {
    /// A stepper from `start` to `goal` inside the box `[lo, hi]`.
    pub fn new(model: M, common: Common, dim: usize, start: P3, goal: P3, lo: P3, hi: P3) -> Self {
        let detector = TrapDetector::new(common.trap, start, dist(start, goal));
        ApfStepper { model, common, goal, pos: start, steps: 0, detector, dim, lo, hi, done: None }
    }

    /// A stepper for `scn`'s flight, from its start to its goal, inside its bounds and
    /// its flat altitude band.
    pub fn in_scenario(model: M, common: Common, scn: &Scenario) -> Self {
        let w = &scn.world;
        let mut lo = [w.bounds[0][0], w.bounds[1][0], w.bounds[2][0]];
        let mut hi = [w.bounds[0][1], w.bounds[1][1], w.bounds[2][1]];
        // Every model flies inside the flat altitude band (a step is clamped into the
        // box, so it can never leave it): h_min above flat ground, h_max. Over a terrain
        // the band follows the ground and is not a box; the final check of
        // `post::finish` then reports a plan that leaves it as `constraint_violated`.
        if w.dim == 3 {
            let ground = if w.terrain.is_some() { lo[2] } else { scn.constraints.h_min.unwrap_or(lo[2]) };
            lo[2] = ground.max(lo[2]);
            hi[2] = scn.constraints.h_max.unwrap_or(hi[2]).min(hi[2]);
        }
        Self::new(model, common, w.dim, scn.start, scn.goal, lo, hi)
    }

    /// The current position.
    pub fn position(&self) -> P3 {
        self.pos
    }

    /// Steps taken so far (all flights of this stepper together).
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The trap detector.
    pub fn detector(&self) -> &TrapDetector {
        &self.detector
    }

    /// The step direction the field gives at `p` (for the hybrid's exit test
    /// `F(q_j) . (q_(j+1) - q_j) > 0`).
    pub fn direction_at(&self, p: P3, obs: &ObstacleSet, threats: &[Threat]) -> Direction {
        self.model.direction(&self.common, p, self.goal, obs, threats)
    }

    /// Moves the UAV to `p` (the end of an escape) and clears the trap history, so the
    /// flight can resume. The step count is kept: the C5 budget covers the whole run.
    pub fn resume_at(&mut self, p: P3) {
        self.pos = p;
        self.done = None;
        self.detector.reset(p, dist(p, self.goal));
    }

    #[inline]
    fn clamp(&self, mut p: P3) -> P3 {
        for (k, x) in p.iter_mut().enumerate().take(self.dim) {
            *x = x.clamp(self.lo[k], self.hi[k]);
        }
        if self.dim == 2 {
            p[2] = 0.0;
        }
        p
    }

    /// The safe end of a step from `p` along `u` of length `l`: the full step if the
    /// segment is clear, else halved steps, else the direction with its component into
    /// the nearest obstacle removed; `None` if nothing short of `l / 16` is clear.
    fn safe_move(&self, obs: &ObstacleSet, p: P3, u: P3, l: f64) -> Option<P3> {
        let mut dirs = [Some(u), None];
        if let Some(s) = obs.nearest(p, l) {
            let inward = dot(u, s.normal);
            if inward < 0.0 {
                dirs[1] = unit(sub(u, scale(s.normal, inward)));
            }
        }
        for d in dirs.into_iter().flatten() {
            let mut len = l;
            for _ in 0..5 {
                let q = self.clamp(add(p, scale(d, len)));
                if dist(q, p) > 1e-12 && obs.segment_clear(p, q) {
                    return Some(q);
                }
                len *= 0.5;
            }
        }
        None
    }

    /// One step against the obstacles `obs` (all of them, or the subset known) and
    /// `threats`. After `Reached` or `Trapped` it keeps returning that outcome until
    /// [`ApfStepper::resume_at`].
    pub fn step(&mut self, obs: &ObstacleSet, threats: &[Threat]) -> StepOutcome {
        if let Some(d) = self.done {
            return d;
        }
        let p = self.pos;
        let rho_g = dist(p, self.goal);
        if rho_g <= self.common.goal_tol && obs.segment_clear(p, self.goal) {
            self.pos = self.goal;
            let out = StepOutcome::Reached { goal: self.goal };
            self.done = Some(out);
            return out;
        }
        if self.steps >= self.common.trap.max_steps {
            return self.trapped(Criterion::C5);
        }
        let d = self.model.direction(&self.common, p, self.goal, obs, threats);
        let Some(u) = d.dir else {
            return self.trapped(Criterion::C3);
        };
        let Some(q) = self.safe_move(obs, p, u, self.common.step) else {
            // Boxed in: no clear move at all is "no displacement".
            return self.trapped(Criterion::C1);
        };
        self.steps += 1;
        self.pos = q;
        let obs_rec = Observation {
            steps: self.steps,
            pos: q,
            rho_g: dist(q, self.goal),
            force: d.force,
            attraction: d.attraction,
            heading: unit(sub(q, p)),
        };
        // Section 4: traps are only looked for while the goal is not within tolerance.
        let watching = obs_rec.rho_g > self.common.goal_tol;
        if let Some(c) = if watching { self.detector.observe(&obs_rec) } else { None } {
            // The step was taken (it is part of the path); the trap is declared here.
            let out = StepOutcome::Trapped { criterion: c, at: q };
            self.done = Some(out);
            return StepOutcome::Moved { to: q };
        }
        StepOutcome::Moved { to: q }
    }

    fn trapped(&mut self, criterion: Criterion) -> StepOutcome {
        let out = StepOutcome::Trapped { criterion, at: self.pos };
        self.done = Some(out);
        out
    }
}

// ---------------------------------------------------------------------------------------
// The plan loop shared by the three planners.

/// Flies `st` over `scn` until the goal, a trap (status `local_minimum`, with an event
/// naming the criterion) or the deadline of `limits` (`timeout`): the plan of each APF
/// planner.
pub fn fly_within<M: ForceModel>(scn: &Scenario, mut st: ApfStepper<M>, limits: &Limits) -> Result<Plan, Stop> {
    let obs = ObstacleSet::from_world_within(&scn.world, scn.uav.inflation(), limits)?;
    let deadline = limits.deadline;
    let threats = &scn.world.threats;
    let mut path = vec![scn.start];
    let mut plan = Plan::new(st.model.name(), scn.world.dim, Status::Timeout);
    let status = loop {
        // One step costs far more than reading the clock (several obstacle queries).
        if deadline.passed() {
            let mut e = Event::new(st.steps(), EventKind::Timeout);
            e.position = Some(st.position());
            plan.events.push(e);
            break Status::Timeout;
        }
        match st.step(&obs, threats) {
            StepOutcome::Moved { to } => path.push(to),
            StepOutcome::Reached { goal } => {
                if path.last().is_none_or(|&l| l != goal) {
                    path.push(goal);
                }
                break Status::Exact;
            }
            StepOutcome::Trapped { criterion, at } => {
                let mut e = Event::new(st.steps(), EventKind::LocalMinimum);
                e.criterion = Some(criterion.as_str().into());
                e.position = Some(at);
                plan.events.push(e);
                break Status::LocalMinimum;
            }
        }
    };
    plan.status = status;
    plan.stats.steps = st.steps();
    plan.length = crate::geom::polyline_length(&path);
    plan.cost = scn.cost.path_cost(&scn.world, &path);
    plan.source = vec![Source::Apf; path.len()];
    plan.path.points = path;
    Ok(plan)
}
