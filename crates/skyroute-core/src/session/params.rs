//! The flight session's parameters ([`SessionParams`], Python: the keyword arguments of
//! `skyroute.Session`), each declared once in [`PARAMS`] (name with its unit, default,
//! range, doc; `skyroute planners session` lists them), and the follow mode
//! ([`FollowMode`]: the window A* alone, or the potential field with A* escapes).
//!
//! ```
//! use skyroute_core::session::{FollowMode, SessionParams};
//! let mut given = skyroute_core::params::Params::new();
//! given.insert("mode".into(), skyroute_core::params::ParamValue::Str("hybrid".into()));
//! let p = SessionParams::read(&given).unwrap();
//! assert_eq!(p.mode, FollowMode::Hybrid);
//! assert_eq!(SessionParams::default().mode, FollowMode::Astar);
//! ```

use crate::error::Result;
use crate::params::{Fallback, ParamKind, ParamReader, ParamSpec, Params, Range};

/// The session's parameters (Python: keyword arguments of `skyroute.Session`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SessionParams {
    /// Map cell edge, metres (`None`: the world's resolution).
    pub resolution_m: Option<f64>,
    /// The sensor's range, metres (`None`: the UAV's `sensor_range`, else 15).
    pub sensor_range_m: Option<f64>,
    /// Half-width of the searched window around the UAV, metres (`None`: three sensor
    /// ranges, at least 30).
    pub window_m: Option<f64>,
    /// Wall-clock limit of one replan's search, seconds.
    pub deadline_s: f64,
    /// Expansion budget of one search (`None`: only the deadline).
    pub max_expansions: Option<u64>,
    /// A search for a better path at most every this many replans (the rate limit).
    pub improve_every: u64,
    /// A new path replaces a still-clear one only when shorter by this share of it ...
    pub hysteresis: f64,
    /// ... plus this many metres.
    pub hysteresis_m: f64,
    /// The goal is reached within this distance, metres (`None`: the larger of the cell
    /// edge and 0.5).
    pub goal_tolerance_m: Option<f64>,
    /// The distance field's cap, metres (clearances beyond it read as the cap).
    pub max_distance_m: f64,
    /// Map blocks kept before the far ones are dropped.
    pub max_blocks: usize,
    /// Blocks within this distance of the sensor are kept, metres (`None`: twice the
    /// window's half-width, at least 60).
    pub keep_radius_m: Option<f64>,
    /// Inserts leave the distance field to the next replan or clearance query (which
    /// then take its update): the inserts' own time is then the map's alone, and many
    /// scans between two replans update the field once.
    pub defer_field: bool,
    /// How the session follows the goal: the window A* ([`FollowMode::Astar`]) or the
    /// hybrid's potential field with A* escapes ([`FollowMode::Hybrid`]).
    pub mode: FollowMode,
}

/// How a session follows the goal (`mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FollowMode {
    /// The window A* (shortcut by line of sight), its path kept while clear.
    Astar,
    /// The hybrid planner's flight: the potential field rolled out on what is known
    /// ([`crate::session::follow`]), and on a trap the window A* until the UAV is nearer
    /// the goal than where the field was trapped (the bug algorithms' leave rule, so it
    /// never loops between the two).
    Hybrid,
}

impl FollowMode {
    /// The mode's name.
    pub fn as_str(&self) -> &'static str {
        match self {
            FollowMode::Astar => "astar",
            FollowMode::Hybrid => "hybrid",
        }
    }
}

impl Default for SessionParams {
    fn default() -> Self {
        SessionParams {
            resolution_m: None,
            sensor_range_m: None,
            window_m: None,
            deadline_s: 0.05,
            max_expansions: None,
            improve_every: 10,
            hysteresis: 0.05,
            hysteresis_m: 1.0,
            goal_tolerance_m: None,
            max_distance_m: 4.0,
            max_blocks: 20_000,
            keep_radius_m: None,
            defer_field: false,
            mode: FollowMode::Astar,
        }
    }
}

/// The session's parameters, declared once ([`SessionParams`]'s fields), which
/// validate each value (Python: `skyroute.Session` keyword arguments).
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "resolution_m",
        aliases: &[],
        kind: ParamKind::number_by("world.resolution", Range::at_least(0.05)),
        unit: "m",
        doc: "map cell edge",
    },
    ParamSpec {
        name: "sensor_range_m",
        aliases: &[],
        kind: ParamKind::number_by("uav.sensor_range, else 15", Range::POSITIVE),
        unit: "m",
        doc: "the sensor's range",
    },
    ParamSpec {
        name: "window_m",
        aliases: &[],
        kind: ParamKind::number_by("3 * sensor_range_m, at least 30", Range::POSITIVE),
        unit: "m",
        doc: "half-width of the searched window around the UAV",
    },
    ParamSpec {
        name: "deadline_s",
        aliases: &[],
        kind: ParamKind::number(0.05, Range::POSITIVE),
        unit: "s",
        doc: "wall-clock limit of one replan's search",
    },
    ParamSpec {
        name: "max_expansions",
        aliases: &[],
        kind: ParamKind::Integer { default: 0, min: 0 },
        unit: "",
        doc: "expansion budget of one search (0: only the deadline)",
    },
    ParamSpec {
        name: "improve_every",
        aliases: &[],
        kind: ParamKind::Integer { default: 10, min: 1 },
        unit: "",
        doc: "a search for a better path at most every this many replans (the rate limit)",
    },
    ParamSpec {
        name: "hysteresis",
        aliases: &[],
        kind: ParamKind::number(0.05, Range::closed(0.0, 1.0)),
        unit: "",
        doc: "a new path replaces a still-clear one only when shorter by this share of it",
    },
    ParamSpec {
        name: "hysteresis_m",
        aliases: &[],
        kind: ParamKind::number(1.0, Range::NON_NEGATIVE),
        unit: "m",
        doc: "... plus this many metres",
    },
    ParamSpec {
        name: "goal_tolerance_m",
        aliases: &[],
        kind: ParamKind::number_by("max(resolution_m, 0.5)", Range::POSITIVE),
        unit: "m",
        doc: "the goal is reached within this distance",
    },
    ParamSpec {
        name: "max_distance_m",
        aliases: &[],
        kind: ParamKind::number(4.0, Range::POSITIVE),
        unit: "m",
        doc: "the distance field's cap (clearances beyond it read as the cap)",
    },
    ParamSpec {
        name: "max_blocks",
        aliases: &[],
        kind: ParamKind::Integer { default: 20_000, min: 1 },
        unit: "",
        doc: "map blocks kept before the far ones are dropped",
    },
    ParamSpec {
        name: "keep_radius_m",
        aliases: &[],
        kind: ParamKind::number_by("2 * window_m, at least 60", Range::POSITIVE),
        unit: "m",
        doc: "blocks within this distance of the sensor are kept",
    },
    ParamSpec {
        name: "defer_field",
        aliases: &[],
        kind: ParamKind::Flag { default: false },
        unit: "",
        doc: "inserts leave the distance field's update to the next replan or clearance query",
    },
    ParamSpec {
        name: "mode",
        aliases: &[],
        kind: ParamKind::Word { default: Fallback::Value("astar"), options: &["astar", "hybrid"] },
        unit: "",
        doc: "follow the window A* or the hybrid's potential field with A* escapes",
    },
];

impl SessionParams {
    /// The parameters by name, read through [`PARAMS`] (unknown names are errors).
    pub fn read(params: &Params) -> Result<SessionParams> {
        let mut r = ParamReader::new(params);
        let [res, range, window, deadline, max_exp, improve, hyst, hyst_m, goal_tol, max_dist, max_blocks, keep, defer, mode] =
            std::array::from_fn(|i| &PARAMS[i]);
        let out = SessionParams {
            resolution_m: r.number_opt(res)?,
            sensor_range_m: r.number_opt(range)?,
            window_m: r.number_opt(window)?,
            deadline_s: r.number(deadline)?,
            max_expansions: {
                let v = r.integer(max_exp)?;
                (v > 0).then_some(v as u64)
            },
            improve_every: r.integer(improve)? as u64,
            hysteresis: r.number(hyst)?,
            hysteresis_m: r.number(hyst_m)?,
            goal_tolerance_m: r.number_opt(goal_tol)?,
            max_distance_m: r.number(max_dist)?,
            max_blocks: usize::try_from(r.integer(max_blocks)?).unwrap_or(usize::MAX),
            keep_radius_m: r.number_opt(keep)?,
            defer_field: r.flag(defer)?,
            mode: if r.word(mode)? == "hybrid" { FollowMode::Hybrid } else { FollowMode::Astar },
        };
        r.finish()?;
        Ok(out)
    }
}
