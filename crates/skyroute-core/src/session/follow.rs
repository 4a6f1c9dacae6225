//! The session's `hybrid` follow mode: the potential field of the APF planners (their
//! [`ForceModel`](crate::planners::apf::ForceModel) and [`ApfStepper`], `planners::apf*`) rolled out ahead of the UAV on
//! what is known, as the hybrid planner flies it; a trap on the rollout hands over to
//! the window A* ([`super::flight`] decides when).
//!
//! The known obstacles a rollout reacts to are the occupied cells within its reach of
//! the UAV, each a ball of radius half the cell's diagonal round its centre, inflated by
//! the UAV's `radius + margin`: exactly the clearance the session's own tests ask
//! ([`Known::cell_clear`]: the centre of an occupied cell kept `clear_m` away), so a
//! rollout step the stepper certifies clear is clear for the session too.
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! use skyroute_core::session::follow::FieldFollow;
//! use skyroute_core::session::known::Known;
//! use skyroute_core::session::map::MapParams;
//! let scn = Scenario::from_toml_str(
//!     "[world]\nbounds = [[0, 40], [0, 20], [0, 10]]\n[mission]\nstart = [2, 10, 5]\ngoal = [38, 10, 5]\n",
//!     None,
//! )
//! .unwrap();
//! let known = Known::new(3, [0.0; 3], [40.0, 20.0, 10.0], MapParams::default(), scn.uav.inflation(), 4.0);
//! let f = FieldFollow::new(&scn).unwrap();
//! // Nothing known: the field flies straight at the goal, a horizon's length of it.
//! let r = f.rollout(&known, [2.0, 10.0, 5.0], [38.0, 10.0, 5.0], 15.0);
//! assert!(r.trapped.is_none() && !r.reached);
//! assert!((r.path.last().unwrap()[0] - 17.0).abs() < 1.0);
//! ```

use crate::error::Result;
use crate::geom::{dist, P3};
use crate::planners::apf::{ApfStepper, Criterion, StepOutcome};
use crate::planners::apf_model::{self, Model};
use crate::scenario::{PlannerConfig, Scenario};
use crate::session::blocks::Cell;
use crate::session::known::Known;
use crate::shapes::Shape;
use crate::validity::ObstacleSet;

/// A rollout of the field from the UAV.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// The positions, the UAV's first.
    pub path: Vec<P3>,
    /// The rollout reached the goal.
    pub reached: bool,
    /// The trap criterion that stopped it, and where.
    pub trapped: Option<(Criterion, P3)>,
}

/// The field the session flies in its `hybrid` mode: the hybrid planner's own stepper
/// (its `apf` model's default, `apf3d_planes` in 3D and `apf_improved` in 2D, with that
/// model's default parameters).
#[derive(Debug, Clone)]
pub struct FieldFollow {
    stepper: ApfStepper<Model>,
    inflation: f64,
    dim: usize,
}

impl FieldFollow {
    /// The field for `scn`'s UAV and bounds. Errors: none for a valid scenario (the
    /// model's defaults are read as the hybrid reads them).
    pub fn new(scn: &Scenario) -> Result<Self> {
        let name = if scn.world.dim == 3 { "apf3d_planes" } else { "apf_improved" };
        let stepper = apf_model::stepper_as(scn, &PlannerConfig::named("hybrid"), name)?;
        Ok(FieldFollow { stepper, inflation: scn.uav.inflation(), dim: scn.world.dim })
    }

    /// The step length, metres.
    pub fn step_m(&self) -> f64 {
        self.stepper.common.step
    }

    /// Rolls the field out from `position` towards `goal` on `known`, for up to
    /// `horizon_m` metres of steps (and at most four times as many steps as that takes
    /// straight): until the goal, a trap (the stepper's criteria C1 to C5) or the horizon.
    pub fn rollout(&self, known: &Known, position: P3, goal: P3, horizon_m: f64) -> Rollout {
        let m = &known.map;
        let r = m.resolution();
        let c = &self.stepper.common;
        // The cells the rollout can feel: within its horizon plus the field's range.
        let reach = horizon_m + c.rho0.max(c.step) + self.inflation + 2.0 * r;
        let n = (reach / r).ceil() as i32;
        let c0 = m.cell(position);
        let zr = if self.dim == 2 { 0 } else { n };
        let mut balls: Vec<Shape> = Vec::new();
        let radius = r * 3f64.sqrt() / 2.0;
        let reach_c2 = (n as i64) * (n as i64);
        let lo = m.clamp_cell([c0[0] - n, c0[1] - n, c0[2] - zr]);
        let hi = m.clamp_cell([c0[0] + n, c0[1] + n, c0[2] + zr]);
        m.for_each_occupied_in(lo, hi, |cell: Cell| {
            let d: i64 = (0..3).map(|k| ((cell[k] - c0[k]) as i64).pow(2)).sum();
            if d <= reach_c2 {
                balls.push(Shape::Sphere { center: m.center(cell), radius });
            }
        });
        let mut obs = ObstacleSet::empty(self.dim, self.inflation);
        for b in &balls {
            obs.push(b);
        }
        obs.build_index();
        let mut st = self.stepper.clone();
        st.goal = goal;
        st.resume_at(position);
        let max_steps = (4.0 * horizon_m / c.step).ceil() as usize + 1;
        let mut path = vec![position];
        let mut flown = 0.0;
        for _ in 0..max_steps {
            match st.step(&obs, &[]) {
                StepOutcome::Moved { to } => {
                    flown += dist(*path.last().expect("the start"), to);
                    path.push(to);
                    if flown >= horizon_m {
                        break;
                    }
                }
                StepOutcome::Reached { goal } => {
                    if dist(*path.last().expect("the start"), goal) > 1e-12 {
                        path.push(goal);
                    }
                    return Rollout { path, reached: true, trapped: None };
                }
                StepOutcome::Trapped { criterion, at } => {
                    return Rollout { path, reached: false, trapped: Some((criterion, at)) };
                }
            }
        }
        Rollout { path, reached: false, trapped: None }
    }
}
