//! The trap detector of the potential-field planners (shared/spec/apf.md section 4):
//! criteria C1-C5 over a window of recent steps, its parameters and their declarations.
//!
//! ```
//! use skyroute_core::planners::apf_trap::{Criterion, Observation, TrapDetector, TrapParams};
//! let params = TrapParams { n: 4, delta: 1.0, eps_g: 0.5, eps_f: 1e-3, osc_cos: -0.5, osc_frac: 0.5, max_steps: 100 };
//! let mut det = TrapDetector::new(params, [0.0; 3], 10.0);
//! let mut fired = None;
//! for k in 1..=8 {
//!     // Standing still: no displacement over the window is C1.
//!     let o = Observation { steps: k, pos: [0.0; 3], rho_g: 10.0, force: 1.0, attraction: 1.0, heading: None };
//!     fired = fired.or(det.observe(&o));
//! }
//! assert_eq!(fired, Some(Criterion::C1));
//! ```

use crate::error::Result;
use crate::geom::{dist, dot, P3};
use crate::params::{ParamKind, ParamReader, ParamSpec, Range};
use std::collections::VecDeque;

/// `trap_n`: the window of the trap criteria.
pub const TRAP_N: ParamSpec = ParamSpec {
    name: "trap_n",
    aliases: &[],
    kind: ParamKind::Integer { default: 20, min: 1 },
    unit: "steps",
    doc: "the window N of the trap criteria C1, C2 and C4 (apf.md section 4)",
};
/// `trap_delta_m`: C1's displacement threshold.
pub const TRAP_DELTA: ParamSpec = ParamSpec {
    name: "trap_delta_m",
    aliases: &["trap_delta"],
    kind: ParamKind::number_by("2 * step_m", Range::NON_NEGATIVE),
    unit: "m",
    doc: "C1: trapped when the UAV moved less than this over N steps",
};
/// `trap_eps_g_m`: C2's progress threshold.
pub const TRAP_EPS_G: ParamSpec = ParamSpec {
    name: "trap_eps_g_m",
    aliases: &["trap_eps_g"],
    kind: ParamKind::number_by("0.5 * step_m", Range::ANY),
    unit: "m",
    doc: "C2: trapped when the goal distance shrank by less than this over N steps",
};
/// `trap_eps_f`: C3's force threshold.
pub const TRAP_EPS_F: ParamSpec = ParamSpec {
    name: "trap_eps_f",
    aliases: &[],
    kind: ParamKind::number(1e-3, Range::NON_NEGATIVE),
    unit: "",
    doc: "C3: trapped when |F| < trap_eps_f * |F_att|",
};
/// `osc_cos`: C4's reversal test.
pub const OSC_COS: ParamSpec = ParamSpec {
    name: "osc_cos",
    aliases: &[],
    kind: ParamKind::number(-0.5, Range::closed(-1.0, 1.0)),
    unit: "",
    doc: "C4: a step whose heading has cos < osc_cos with the previous one is a reversal",
};
/// `osc_frac`: C4's share of reversals.
pub const OSC_FRAC: ParamSpec = ParamSpec {
    name: "osc_frac",
    aliases: &[],
    kind: ParamKind::number(0.5, Range::closed(0.0, 1.0)),
    unit: "",
    doc: "C4: trapped when at least this share of the last N steps are reversals",
};

/// Parameters of the trap detector (spec section 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrapParams {
    /// `trap_n`: the window `N` of C1, C2 and C4, in steps. Default 20 (spec).
    pub n: usize,
    /// `trap_delta_m`: C1 fires when `|p_k - p_(k-N)| < delta`. Default `2 * step`.
    pub delta: f64,
    /// `trap_eps_g_m`: C2 fires when the goal distance shrank by less than this over
    /// `N` steps. Default `0.5 * step`.
    pub eps_g: f64,
    /// `trap_eps_f`: C3 fires when `|F| < eps_f * |F_att|`. Default 1e-3.
    pub eps_f: f64,
    /// `osc_cos`: a step whose heading has `cos < osc_cos` with the previous one is a
    /// reversal (C4). Default -0.5 (spec).
    pub osc_cos: f64,
    /// `osc_frac`: C4 fires when at least this fraction of the last `N` steps are
    /// reversals. Default 0.5 ("half", spec).
    pub osc_frac: f64,
    /// C5: the step budget (`planner.max_steps`, default `10 * straight_line / step + 1000`).
    pub max_steps: u64,
}

impl TrapParams {
    /// Reads the detector's parameters (`step` for the defaults that scale with it).
    pub fn read(r: &mut ParamReader, step: f64, max_steps: u64) -> Result<TrapParams> {
        Ok(TrapParams {
            n: usize::try_from(r.integer(&TRAP_N)?).unwrap_or(usize::MAX),
            delta: r.number_or(&TRAP_DELTA, 2.0 * step)?,
            eps_g: r.number_or(&TRAP_EPS_G, 0.5 * step)?,
            eps_f: r.number(&TRAP_EPS_F)?,
            osc_cos: r.number(&OSC_COS)?,
            osc_frac: r.number(&OSC_FRAC)?,
            max_steps,
        })
    }
}

/// Which trap criterion of spec section 4 fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criterion {
    /// No displacement over `N` steps.
    C1,
    /// No progress towards the goal over `N` steps.
    C2,
    /// Vanishing total force.
    C3,
    /// Oscillation: heading reversals on at least half of the last `N` steps.
    C4,
    /// Step budget exhausted.
    C5,
}

impl Criterion {
    /// The criterion's name (`C1` .. `C5`), as events report it.
    pub fn as_str(&self) -> &'static str {
        match self {
            Criterion::C1 => "C1",
            Criterion::C2 => "C2",
            Criterion::C3 => "C3",
            Criterion::C4 => "C4",
            Criterion::C5 => "C5",
        }
    }
}

/// What one step looked like, for the [`TrapDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Steps taken so far (after this one).
    pub steps: u64,
    /// Position after the step.
    pub pos: P3,
    /// Goal distance after the step.
    pub rho_g: f64,
    /// `|F|` and `|F_att|` of the force that produced the step.
    pub force: f64,
    /// `|F_att|`.
    pub attraction: f64,
    /// Unit direction actually flown (`None`: the step did not move).
    pub heading: Option<P3>,
}

/// The trap detector of spec section 4, reusable on its own: feed it every step with
/// [`TrapDetector::observe`]; [`TrapDetector::reset`] after an escape.
#[derive(Debug, Clone)]
pub struct TrapDetector {
    params: TrapParams,
    /// The last `N + 1` positions with their goal distance.
    history: VecDeque<(P3, f64)>,
    /// For the last `N` steps: was it a heading reversal?
    reversals: VecDeque<bool>,
    reversal_count: usize,
    last_heading: Option<P3>,
}

impl TrapDetector {
    /// A detector that starts watching at `start`.
    pub fn new(params: TrapParams, start: P3, rho_g: f64) -> Self {
        let mut t = TrapDetector {
            params,
            history: VecDeque::with_capacity(params.n + 2),
            reversals: VecDeque::with_capacity(params.n + 1),
            reversal_count: 0,
            last_heading: None,
        };
        t.reset(start, rho_g);
        t
    }

    /// The detector's parameters.
    pub fn params(&self) -> &TrapParams {
        &self.params
    }

    /// Forgets the history (after an escape, or a jump of the position).
    pub fn reset(&mut self, at: P3, rho_g: f64) {
        self.history.clear();
        self.history.push_back((at, rho_g));
        self.reversals.clear();
        self.reversal_count = 0;
        self.last_heading = None;
    }

    /// Records one step; returns the first criterion (C1..C5 in order) that fires.
    pub fn observe(&mut self, o: &Observation) -> Option<Criterion> {
        let p = &self.params;
        let n = p.n;
        self.history.push_back((o.pos, o.rho_g));
        if self.history.len() > n + 1 {
            self.history.pop_front();
        }
        let rev = match (self.last_heading, o.heading) {
            (Some(a), Some(b)) => dot(a, b) < p.osc_cos,
            _ => false,
        };
        if o.heading.is_some() {
            self.last_heading = o.heading;
        }
        self.reversals.push_back(rev);
        self.reversal_count += rev as usize;
        if self.reversals.len() > n {
            self.reversal_count -= self.reversals.pop_front().unwrap_or(false) as usize;
        }
        let full = self.history.len() == n + 1;
        if full {
            let (old_p, old_rho) = self.history[0];
            if dist(o.pos, old_p) < p.delta {
                return Some(Criterion::C1);
            }
            if old_rho - o.rho_g < p.eps_g {
                return Some(Criterion::C2);
            }
        }
        if o.force < p.eps_f * o.attraction {
            return Some(Criterion::C3);
        }
        if self.reversals.len() == n && self.reversal_count as f64 >= p.osc_frac * n as f64 {
            return Some(Criterion::C4);
        }
        if o.steps >= p.max_steps {
            return Some(Criterion::C5);
        }
        None
    }
}
