//! [`FlightSession`]: online planning for a UAV that senses as it flies. It holds what is
//! known (the occupancy map and its distance field, [`Known`]), takes scans
//! ([`FlightSession::insert_points`], [`FlightSession::insert_depth`]) and answers
//! [`FlightSession::replan`] with a [`Plan`] from where the UAV is to the goal.
//!
//! **Plan reuse with hysteresis.** The last path is kept while it stays clear: a replan
//! trims it to the UAV's position and checks it against the map (a few hundred distance
//! field lookups), with no search. A search runs when there is no path, when the kept one
//! is blocked or the UAV left it, and, rate-limited, every `improve_every` calls while the
//! map has changed; its path replaces a still-clear kept one only when it is shorter by
//! more than the hysteresis (`hysteresis` of the kept length plus `hysteresis_m`, plus the
//! cost of stopping and turning back when the new path starts against the velocity). The
//! search is the one A* engine ([`crate::search::AStar`], its buffers reused across
//! replans) on the window graph ([`super::window`]) with a deadline; its path is
//! shortcut by line of sight on the distance field.
//!
//! **Robustness.** Every call returns within `deadline_s` plus the time of one check of
//! the kept path. An optimal search gets half of it; when it runs out, a weighted search
//! (w = 3) gets the rest, and when that runs out too the best path so far (to the node
//! nearest the goal by the heuristic) comes back with status `timeout`. A goal inside a known
//! obstacle's clearance is replaced by the nearest clear cell (status `approximate`,
//! [`SessionStatus::GoalBlocked`]), and so is a goal in a pocket of free-reading cells
//! closed all round by occupied ones (the unobserved inside of an obstacle seen from
//! every side), found when a search fails; a goal no path reaches gives the path to the
//! nearest reachable point ([`SessionStatus::Unreachable`]), and that answer is reused,
//! with no new search, until the map changes, so the session never replans in a loop. A
//! UAV inside a newly seen obstacle's clearance is a status too
//! ([`SessionStatus::StartBlocked`]): the path leaves by the nearest clear cell.
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! use skyroute_core::session::{FlightSession, SessionParams, SessionStatus};
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 40], [0, 20], [0, 10]]
//!     [mission]
//!     start = [2, 10, 5]
//!     goal = [38, 10, 5]
//! "#, None).unwrap();
//! let mut s = FlightSession::new(&scn, &SessionParams::default()).unwrap();
//! // A wall seen ahead, from y = 4 to 16.
//! let wall: Vec<[f64; 3]> = (4..=16).flat_map(|y| (0..=10).map(move |z| [20.5, y as f64 + 0.5, z as f64 + 0.5])).collect();
//! s.insert_points(&wall, [2.0, 10.0, 5.0], 30.0).unwrap();
//! let plan = s.replan([2.0, 10.0, 5.0], None).unwrap();
//! assert_eq!(s.status(), SessionStatus::Tracking);
//! assert_eq!(plan.status, skyroute_core::plan::Status::Exact);
//! assert!(plan.length > 36.0 && plan.length < 42.0);
//! // The path is still clear: the next replan keeps it, with no search.
//! let again = s.replan([2.5, 10.0, 5.0], None).unwrap();
//! assert_eq!(again.stats.searches, 0);
//! ```

use crate::error::{Error, Result};
use crate::geom::{dist, dot, polyline_length, segment_param, sub, P3};
use crate::plan::{Event, EventKind, Plan, Source, Status};
use crate::scenario::Scenario;
use crate::search::{AStar, SearchLimits, SearchStatus};
use crate::session::blocks::Cell;
use crate::session::depth::{depth_scan, Intrinsics, Pose};
use crate::session::follow::FieldFollow;
use crate::session::known::Known;
use crate::session::map::MapParams;
use crate::session::params::{FollowMode, SessionParams};
use crate::session::window::{Window, WindowGraph};
use crate::termination::Deadline;
use std::time::Instant;

/// The largest pocket of clear cells [`FlightSession::replan`] looks for round a goal
/// it cannot reach (a goal inside an obstacle seen all round).
pub const POCKET_CELLS: usize = 2048;

/// Where the session stands after a replan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SessionStatus {
    /// No replan yet.
    Idle,
    /// Flying a path that reaches the goal on what is known.
    Tracking,
    /// At the goal.
    Reached,
    /// The goal lies inside a known obstacle's clearance: the path ends at the nearest
    /// clear point (reached or not).
    GoalBlocked,
    /// No path reaches the goal: the path ends at the nearest reachable point.
    Unreachable,
    /// The UAV is inside a known obstacle's clearance: the path leaves by the nearest
    /// clear cell.
    StartBlocked,
    /// The search ran out of time or budget: the best path so far.
    Timeout,
}

impl SessionStatus {
    /// The status's name (Python: `Session.status`).
    pub fn as_str(&self) -> &'static str {
        match self {
            SessionStatus::Idle => "idle",
            SessionStatus::Tracking => "tracking",
            SessionStatus::Reached => "reached",
            SessionStatus::GoalBlocked => "goal_blocked",
            SessionStatus::Unreachable => "unreachable",
            SessionStatus::StartBlocked => "start_blocked",
            SessionStatus::Timeout => "timeout",
        }
    }
}

/// Counters over the session's life.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SessionStats {
    /// Replan calls.
    pub replans: u64,
    /// Searches run.
    pub searches: u64,
    /// Replans that kept the previous path.
    pub kept: u64,
    /// New paths adopted.
    pub adopted: u64,
    /// Expansions of all searches.
    pub expansions: u64,
    /// Scans inserted.
    pub scans: u64,
    /// Points (or depth pixels) inserted.
    pub points: u64,
}

/// A kept path and what it was planned to.
#[derive(Debug, Clone)]
struct Kept {
    points: Vec<P3>,
    target: P3,
    status: SessionStatus,
    /// A rollout of the field (`hybrid` mode), not an A* path.
    field: bool,
}

/// The online planning session (see the module docs).
#[derive(Debug)]
pub struct FlightSession {
    dim: usize,
    lo: P3,
    hi: P3,
    goal: P3,
    params: SessionParams,
    sensor_range: f64,
    half_cells: i32,
    goal_tol: f64,
    known: Known,
    astar: AStar,
    kept: Option<Kept>,
    since_search: u64,
    searched_version: u64,
    /// The goal used, cached per map version: (version, goal or its nearest clear point, blocked).
    target: Option<(u64, P3, bool)>,
    status: SessionStatus,
    stats: SessionStats,
    scan_buf: Vec<(P3, bool)>,
    clear_cache: crate::session::window::ClearCache,
    /// The goal was found inside a pocket of clear cells closed by occupied ones.
    goal_in_pocket: bool,
    /// The field of the `hybrid` mode.
    field: Option<FieldFollow>,
    /// In `hybrid` mode, escaping a trap by A*: the distance to the goal at the trap.
    escape_from: Option<f64>,
}

impl FlightSession {
    /// A session for `scn`'s bounds, UAV and goal; nothing is known yet (the obstacles of
    /// the scenario are the truth a simulator renders, not prior knowledge). Errors: a
    /// parameter out of its domain.
    pub fn new(scn: &Scenario, params: &SessionParams) -> Result<Self> {
        let w = &scn.world;
        let res = params.resolution_m.unwrap_or(w.resolution).max(0.05);
        let sensor_range = params.sensor_range_m.or(scn.uav.sensor_range).unwrap_or(15.0);
        let window_m = params.window_m.unwrap_or((3.0 * sensor_range).max(30.0));
        let keep = params.keep_radius_m.unwrap_or((2.0 * window_m).max(60.0));
        let lo = [w.bounds[0][0], w.bounds[1][0], w.bounds[2][0]];
        let hi = [w.bounds[0][1], w.bounds[1][1], w.bounds[2][1]];
        let cells = (0..w.dim).map(|k| ((hi[k] - lo[k]) / res).ceil()).product::<f64>();
        if cells > 4.0e12 {
            return Err(Error::param("resolution_m", res, "gives more than 4e12 cells over the world's bounds"));
        }
        let mp =
            MapParams { resolution_m: res, max_blocks: params.max_blocks, keep_radius_m: keep, ..MapParams::default() };
        let known = Known::new(w.dim, lo, hi, mp, scn.uav.inflation(), params.max_distance_m);
        Ok(FlightSession {
            dim: w.dim,
            lo,
            hi,
            goal: scn.goal,
            params: *params,
            sensor_range,
            half_cells: (window_m / res).ceil() as i32,
            goal_tol: params.goal_tolerance_m.unwrap_or(res.max(0.5)),
            known,
            astar: AStar::new(),
            kept: None,
            since_search: 0,
            searched_version: u64::MAX,
            target: None,
            status: SessionStatus::Idle,
            stats: SessionStats::default(),
            scan_buf: Vec::new(),
            clear_cache: Default::default(),
            goal_in_pocket: false,
            field: match params.mode {
                FollowMode::Hybrid => Some(FieldFollow::new(scn)?),
                FollowMode::Astar => None,
            },
            escape_from: None,
        })
    }

    /// What is known.
    pub fn known(&self) -> &Known {
        &self.known
    }

    /// The status of the last replan.
    pub fn status(&self) -> SessionStatus {
        self.status
    }

    /// The counters.
    pub fn stats(&self) -> SessionStats {
        self.stats
    }

    /// The sensor range, metres.
    pub fn sensor_range(&self) -> f64 {
        self.sensor_range
    }

    /// The goal.
    pub fn goal(&self) -> P3 {
        self.goal
    }

    /// The parameters.
    pub fn params(&self) -> &SessionParams {
        &self.params
    }

    /// Sets a new goal (the kept path is dropped). Errors name `goal`: not finite or
    /// outside the bounds.
    pub fn set_goal(&mut self, goal: P3) -> Result<()> {
        self.check_point("goal", goal)?;
        self.goal = goal;
        self.kept = None;
        self.target = None;
        self.goal_in_pocket = false;
        self.escape_from = None;
        Ok(())
    }

    fn check_point(&self, field: &str, p: P3) -> Result<()> {
        let n = self.dim;
        if p[..n].iter().any(|x| !x.is_finite()) {
            return Err(Error::invalid(field, &p[..n], "must be finite"));
        }
        if (0..n).any(|k| p[k] < self.lo[k] || p[k] > self.hi[k]) {
            return Err(Error::invalid(field, &p[..n], "is outside the world bounds"));
        }
        Ok(())
    }

    /// Inserts points measured from `origin` (see [`crate::session::map::OccupancyMap::insert_points`]),
    /// clipped at the sensor range.
    pub fn insert_points(&mut self, points: &[P3], origin: P3, max_range: f64) -> Result<()> {
        self.known.map.insert_points(points, origin, max_range)?;
        if !self.params.defer_field {
            self.known.sync();
        }
        self.stats.scans += 1;
        self.stats.points += points.len() as u64;
        Ok(())
    }

    /// Inserts a `width` x `height` depth image (row-major, metres along the optical
    /// axis; see [`crate::session::depth`]) taken from `pose`. Errors name the argument:
    /// `depth` of the wrong length, `pose` outside the bounds, `fx` ... `cy`, `max_range`.
    pub fn insert_depth(
        &mut self,
        depth: &[f32],
        width: usize,
        height: usize,
        pose: &Pose,
        k: &Intrinsics,
        max_range: f64,
    ) -> Result<()> {
        if width == 0 || height == 0 || depth.len() != width * height {
            return Err(Error::Shape {
                field: "depth".into(),
                expected: format!("{height} x {width} = {} values", width * height),
                got: format!("{} values", depth.len()),
            });
        }
        let k = Intrinsics::new(k.fx, k.fy, k.cx, k.cy)?;
        if let Err(e) = self.known.map.check_scan(pose.position, max_range) {
            return Err(match e.field().as_str() {
                "origin" => {
                    Error::invalid("pose", &pose.position[..self.dim], "its position is outside the world bounds")
                }
                _ => e,
            });
        }
        let mut buf = std::mem::take(&mut self.scan_buf);
        buf.clear();
        depth_scan(depth, width, pose, &k, max_range, &mut buf);
        self.known.insert_checked(buf.iter().copied(), pose.position, max_range, !self.params.defer_field);
        self.stats.scans += 1;
        self.stats.points += depth.len() as u64;
        self.scan_buf = buf;
        Ok(())
    }

    /// Brings the distance field up to date (with `defer_field`, the inserts leave it to
    /// this; replans and clearance queries call it).
    pub fn update_field(&mut self) {
        self.known.sync();
    }

    /// The known map's clearance at each point (see [`Known::clearance`]). Errors name
    /// `points[i]` for a non-finite coordinate.
    pub fn clearance(&mut self, points: &[P3]) -> Result<Vec<f64>> {
        self.known.sync();
        points
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                if p[..self.dim].iter().any(|x| !x.is_finite()) {
                    return Err(Error::invalid(format!("points[{i}]"), &p[..self.dim], "must be finite"));
                }
                Ok(self.known.clearance(p))
            })
            .collect()
    }

    /// The goal to plan to: the goal, or the nearest clear point when the goal is not clear.
    fn target(&mut self) -> (P3, bool) {
        let v = self.known.map.version();
        if let Some((tv, t, b)) = self.target {
            if tv == v {
                return (t, b);
            }
        }
        let (t, b) = if self.known.point_clear(self.goal) {
            // A goal found in a pocket before stays blocked while the pocket stands.
            match self.goal_in_pocket.then(|| self.pocket_exit(self.goal)).flatten() {
                Some(exit) => (exit, true),
                None => {
                    self.goal_in_pocket = false;
                    (self.goal, false)
                }
            }
        } else {
            let reach = (self.known.max_distance_m() / self.known.map.resolution()).ceil() as i32 * 4;
            (self.nearest_clear(self.goal, reach).unwrap_or(self.goal), true)
        };
        self.target = Some((v, t, b));
        (t, b)
    }

    /// The centre of the clear cell nearest `p`, within `reach` cells (shells of growing
    /// Chebyshev radius, until no nearer cell can follow).
    fn nearest_clear(&self, p: P3, reach: i32) -> Option<P3> {
        self.nearest_clear_where(p, reach, |_| true)
    }

    /// [`FlightSession::nearest_clear`] among the cells `accept` takes.
    fn nearest_clear_where(&self, p: P3, reach: i32, accept: impl Fn(Cell) -> bool) -> Option<P3> {
        let m = &self.known.map;
        let c0 = m.cell(p);
        let r = m.resolution();
        let mut best: Option<(f64, P3)> = None;
        let zr = |s: i32| if self.dim == 2 { 0 } else { s };
        for s in 1..=reach {
            if best.is_some_and(|(d, _)| d < (s as f64 - 1.0) * r) {
                break;
            }
            for dz in -zr(s)..=zr(s) {
                for dy in -s..=s {
                    for dx in -s..=s {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != s {
                            continue;
                        }
                        let c: Cell = [c0[0] + dx, c0[1] + dy, c0[2] + dz];
                        if !m.in_bounds(c) || !self.known.cell_clear(c) || !accept(c) {
                            continue;
                        }
                        let q = m.center(c);
                        let d = dist(p, q);
                        if best.is_none_or(|(bd, _)| d < bd) {
                            best = Some((d, q));
                        }
                    }
                }
            }
        }
        best.map(|b| b.1)
    }

    /// When `goal` lies in a pocket of clear cells closed all round by occupied ones (the
    /// inside of an obstacle whose surface has been seen all round: its inside is never
    /// observed, so it reads free), the nearest clear cell outside the pocket. `None`
    /// when the clear cells around the goal reach beyond [`POCKET_CELLS`].
    fn pocket_exit(&self, goal: P3) -> Option<P3> {
        let m = &self.known.map;
        let g = m.clamp_cell(m.cell(goal));
        if !self.known.cell_clear(g) {
            return None;
        }
        let key = |c: Cell| (c[0] as u64) | ((c[1] as u64) << 21) | ((c[2] as u64) << 42);
        let mut pocket: std::collections::HashSet<
            u64,
            std::hash::BuildHasherDefault<crate::session::blocks::KeyHasher>,
        > = Default::default();
        let mut queue = std::collections::VecDeque::from([g]);
        pocket.insert(key(g));
        let zs: &[i32] = if self.dim == 2 { &[0] } else { &[-1, 0, 1] };
        let mut extent = 0;
        while let Some(c) = queue.pop_front() {
            for &dz in zs {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let n = [c[0] + dx, c[1] + dy, c[2] + dz];
                        if !m.in_bounds(n) || !self.known.cell_clear(n) || !pocket.insert(key(n)) {
                            continue;
                        }
                        if pocket.len() > POCKET_CELLS {
                            return None;
                        }
                        extent = extent.max((0..3).map(|k| (n[k] - g[k]).abs()).max().unwrap_or(0));
                        queue.push_back(n);
                    }
                }
            }
        }
        let reach = extent + (self.known.clear_m() / m.resolution()).ceil() as i32 + 2;
        self.nearest_clear_where(goal, reach, |c| !pocket.contains(&key(c)))
    }

    /// The kept path from `position` on: trimmed at the nearest point of its first legs;
    /// `None` when the UAV is more than two cells off it.
    fn trimmed(&self, k: &Kept, position: P3) -> Option<Vec<P3>> {
        let pts = &k.points;
        if pts.len() < 2 {
            return None;
        }
        let (mut best, mut at) = (f64::INFINITY, 0);
        for i in 0..pts.len() - 1 {
            let t = segment_param(position, pts[i], pts[i + 1]);
            let q = crate::geom::lerp(pts[i], pts[i + 1], t);
            let d = dist(position, q);
            if d < best {
                best = d;
                at = i;
            }
            if i > 8 && best < 1e-9 {
                break;
            }
        }
        if best > 2.0 * self.known.map.resolution().max(0.5) {
            return None;
        }
        let mut out = vec![position];
        out.extend_from_slice(&pts[at + 1..]);
        Some(out)
    }

    /// True when every leg of `path` is clear; a start inside a clearance is allowed its
    /// first leg while that leg moves away from the obstacle.
    fn path_clear(&self, path: &[P3]) -> bool {
        let start_clear = self.known.point_clear(path[0]);
        path.windows(2).enumerate().all(|(i, w)| {
            if i == 0 && !start_clear {
                self.known.clearance(w[1]) >= self.known.clear_m()
            } else {
                self.known.segment_clear(w[0], w[1])
            }
        })
    }

    /// Plans from `position` (with `velocity`, m/s, when known) to the goal on what is
    /// known; see the module docs. The plan's status: `exact` (a path to the goal),
    /// `approximate` (to the nearest clear or reachable point), `timeout` (the best path
    /// so far) or `infeasible` (no clear cell to leave by); [`FlightSession::status`]
    /// says which case. Errors name `position` or `velocity` (not finite; outside the
    /// bounds).
    pub fn replan(&mut self, position: P3, velocity: Option<P3>) -> Result<Plan> {
        let t0 = Instant::now();
        self.check_point("position", position)?;
        if let Some(v) = velocity {
            if v[..self.dim].iter().any(|x| !x.is_finite()) {
                return Err(Error::invalid("velocity", &v[..self.dim], "must be finite"));
            }
        }
        self.known.sync();
        let mut position = position;
        if self.dim == 2 {
            position[2] = 0.0;
        }
        self.stats.replans += 1;
        self.since_search += 1;
        let mut events = Vec::new();
        let step = self.stats.replans;
        let (mut target, mut goal_blocked) = self.target();
        let version = self.known.map.version();
        let mut expansions = 0;
        let mut searches = 0;

        // At the goal (or at the nearest clear point to a blocked goal).
        if dist(position, target) <= self.goal_tol {
            self.status = if goal_blocked { SessionStatus::GoalBlocked } else { SessionStatus::Reached };
            self.kept = None;
            let status = if goal_blocked { Status::Approximate } else { Status::Exact };
            return Ok(self.plan(status, vec![position], events, 0, 0, t0));
        }

        // The hybrid mode: the field while it is not trapped, else the A* below.
        if self.field.is_some() {
            if let Some(d) = self.escape_from {
                if dist(position, target) < d - self.goal_tol {
                    // Nearer the goal than where the field was trapped: back to the field.
                    self.escape_from = None;
                    self.kept = None;
                    let mut e = Event::new(step, EventKind::Replan);
                    e.position = Some(position);
                    e.detail = Some("past the trap: the field flies on".into());
                    events.push(e);
                }
            }
            if self.escape_from.is_none() {
                match self.follow_field(position, target, step, &mut events) {
                    Some(path) => {
                        self.status = if goal_blocked { SessionStatus::GoalBlocked } else { SessionStatus::Tracking };
                        let status = if goal_blocked { Status::Approximate } else { Status::Exact };
                        return Ok(self.plan(status, path, events, 0, 0, t0));
                    }
                    None => self.kept = None,
                }
            }
        }

        // The kept path, if it still fits.
        let kept = self
            .kept
            .as_ref()
            .filter(|k| dist(k.target, target) < 1e-9 && !k.field)
            .and_then(|k| self.trimmed(k, position));
        let kept_status = self.kept.as_ref().map_or(SessionStatus::Tracking, |k| k.status);
        let kept_ok = kept.as_ref().is_some_and(|p| self.path_clear(p));
        // An unreachable answer stands until the map changes: no replanning in a loop.
        let settled = kept_status == SessionStatus::Unreachable && version == self.searched_version;
        // No search for a shorter path when none can be adopted: a new path is no shorter
        // than the straight line, so when the kept one is within the hysteresis of it the
        // search is skipped (the previous path as the bound).
        let can_improve = kept.as_ref().is_none_or(|p| {
            let lo = polyline_length(p);
            dist(position, target) < lo * (1.0 - self.params.hysteresis) - self.params.hysteresis_m
        });
        let improve = can_improve && self.since_search >= self.params.improve_every && version != self.searched_version;
        // A kept path that a timed-out search left (the best so far, short of the target)
        // is searched again at every call until a whole path replaces it: else a UAV at
        // its end, seeing nothing new, would hover there for good.
        let partial = kept_ok && kept_status == SessionStatus::Timeout;
        let need = !kept_ok || partial || (improve && !settled);

        let mut chosen: Option<(Vec<P3>, SessionStatus)> =
            if kept_ok { kept.clone().map(|p| (p, kept_status)) } else { None };
        if need {
            let reason = if kept.is_none() {
                "no path"
            } else if !kept_ok {
                "the path is blocked"
            } else if partial {
                "the path stops short of the target"
            } else {
                "looking for a shorter path"
            };
            // Half the deadline for an optimal search; when it fails, the rest for a second
            // one: to the exit of the goal's pocket when the goal sits in one (a goal inside
            // an obstacle seen all round reads free), else a weighted search (w = 3, the
            // first pass of an anytime search: quick round long walls; a later improving
            // search may shorten it).
            let budget = self.params.deadline_s;
            let deadline = Deadline::from_secs(Some(0.5 * budget));
            let (mut found, mut st, mut n) = self.search(position, target, &deadline, 1.0);
            if matches!(st, SessionStatus::Timeout | SessionStatus::Unreachable) {
                let rest = Deadline::from_secs(Some((budget - t0.elapsed().as_secs_f64()).max(1e-4)));
                let exit = if goal_blocked { None } else { self.pocket_exit(target) };
                let retry = match exit {
                    Some(exit) => {
                        target = exit;
                        goal_blocked = true;
                        self.goal_in_pocket = true;
                        self.target = Some((version, exit, true));
                        Some(1.0)
                    }
                    None => (st == SessionStatus::Timeout).then_some(3.0),
                };
                if let Some(w) = retry {
                    let (f2, s2, n2) = self.search(position, target, &rest, w);
                    if s2 != SessionStatus::Timeout || exit.is_some() {
                        (found, st) = (f2, s2);
                    }
                    n += n2;
                }
            }
            expansions = n;
            searches = 1;
            self.stats.searches += 1;
            self.stats.expansions += n;
            self.since_search = 0;
            self.searched_version = version;
            match found {
                Some(path) => {
                    let whole = st == SessionStatus::Tracking || st == SessionStatus::GoalBlocked;
                    let adopt = match &chosen {
                        // A whole path replaces a partial one, whatever their lengths.
                        Some((_, SessionStatus::Timeout)) if whole => true,
                        Some((old, _)) if whole => {
                            let (lo, ln) =
                                (polyline_length(old), polyline_length(&path) + self.turn_penalty(&path, velocity));
                            ln < lo * (1.0 - self.params.hysteresis) - self.params.hysteresis_m
                        }
                        Some(_) => false,
                        None => true,
                    };
                    if adopt {
                        let mut e = Event::new(step, EventKind::Replan);
                        e.position = Some(position);
                        e.detail = Some(format!("new path ({reason}): {:.2} m", polyline_length(&path)));
                        events.push(e);
                        self.stats.adopted += 1;
                        chosen = Some((path, st));
                    } else {
                        self.stats.kept += 1;
                    }
                }
                None if chosen.is_none() => {
                    let mut e = Event::new(step, EventKind::Infeasible);
                    e.position = Some(position);
                    e.detail = Some("no clear cell to leave by: holding position".into());
                    events.push(e);
                }
                None => self.stats.kept += 1,
            }
        } else {
            self.stats.kept += 1;
        }

        let Some((path, mut st)) = chosen else {
            self.status = SessionStatus::StartBlocked;
            self.kept = None;
            return Ok(self.plan(Status::Infeasible, vec![position], events, expansions, searches, t0));
        };
        if goal_blocked && st == SessionStatus::Tracking {
            st = SessionStatus::GoalBlocked;
        }
        let status = match st {
            SessionStatus::Tracking | SessionStatus::Reached => Status::Exact,
            SessionStatus::Timeout => Status::Timeout,
            _ => Status::Approximate,
        };
        if searches > 0 {
            let note = match st {
                SessionStatus::GoalBlocked => Some((
                    EventKind::NoPath,
                    "the goal is inside a known obstacle's clearance: flying to the nearest clear point",
                )),
                SessionStatus::Unreachable => Some((
                    EventKind::NoPath,
                    "no path reaches the goal on what is known: flying to the nearest reachable point",
                )),
                SessionStatus::StartBlocked => Some((
                    EventKind::Infeasible,
                    "the UAV is inside a newly seen obstacle's clearance: leaving by the nearest clear cell",
                )),
                SessionStatus::Timeout => {
                    Some((EventKind::Timeout, "the search ran out of time: the best path so far"))
                }
                _ => None,
            };
            if let Some((kind, text)) = note {
                let mut e = Event::new(step, kind);
                e.position = Some(position);
                e.detail = Some(text.into());
                events.push(e);
            }
        }
        self.status = st;
        self.kept = Some(Kept { points: path.clone(), target, status: st, field: false });
        Ok(self.plan(status, path, events, expansions, searches, t0))
    }

    /// The `hybrid` mode's path from `position`: the kept rollout while it is clear and
    /// more than half a horizon of it is left (or it ends at the target), else a new
    /// rollout of the field; `None` when the field is trapped on it (the A* takes over,
    /// until the UAV is nearer the goal than the trap: [`FollowMode::Hybrid`]).
    fn follow_field(&mut self, position: P3, target: P3, step: u64, events: &mut Vec<Event>) -> Option<Vec<P3>> {
        let horizon = self.sensor_range;
        let kept = self
            .kept
            .as_ref()
            .filter(|k| k.field && dist(k.target, target) < 1e-9)
            .and_then(|k| self.trimmed(k, position))
            .filter(|p| {
                let ends_at_target = p.last().is_some_and(|&q| dist(q, target) < 1e-9);
                (ends_at_target || polyline_length(p) > 0.5 * horizon) && self.path_clear(p)
            });
        if let Some(p) = kept {
            self.stats.kept += 1;
            return Some(p);
        }
        let field = self.field.as_ref().expect("hybrid mode");
        let r = field.rollout(&self.known, position, target, horizon);
        // The stepper certifies each step against the known balls; the session's own test
        // has the last word (a leg it does not pass ends the rollout there).
        let mut path = vec![position];
        for w in r.path.windows(2) {
            if !self.known.segment_clear(w[0], w[1]) {
                break;
            }
            path.push(w[1]);
        }
        let cut = path.len() < r.path.len();
        let progress = path.len() >= 2 && (r.reached || !cut || polyline_length(&path) >= 2.0 * field.step_m());
        let trapped = r.trapped.map(|(c, at)| (c.as_str(), at)).or((!progress).then_some(("no clear step", position)));
        if let Some((why, at)) = trapped {
            self.escape_from = Some(dist(position, target).min(dist(at, target)));
            let mut e = Event::new(step, EventKind::LocalMinimum);
            e.position = Some(at);
            e.detail = Some(format!("the field is trapped ({why}): an A* escape"));
            events.push(e);
            return None;
        }
        self.kept = Some(Kept { points: path.clone(), target, status: SessionStatus::Tracking, field: true });
        Some(path)
    }

    /// The cost of stopping and turning back when `path` starts against `velocity`: the
    /// braking distance twice (there and back), metres.
    fn turn_penalty(&self, path: &[P3], velocity: Option<P3>) -> f64 {
        let (Some(v), true) = (velocity, path.len() >= 2) else { return 0.0 };
        let d = sub(path[1], path[0]);
        let (sv, sd) = (dot(v, v).sqrt(), dot(d, d).sqrt());
        if sv == 0.0 || sd == 0.0 || dot(v, d) >= 0.0 {
            return 0.0;
        }
        sv * sv / 3.0 // v^2 / (2 a) twice, for a = 3 m/s^2
    }

    /// One search from `position` to `target` with heuristic weight `weight`: the path (position first) and its status,
    /// and the expansions.
    fn search(
        &mut self,
        position: P3,
        target: P3,
        deadline: &Deadline,
        weight: f64,
    ) -> (Option<Vec<P3>>, SessionStatus, u64) {
        let m = &self.known.map;
        let mut start = m.clamp_cell(m.cell(position));
        let mut prefix = vec![position];
        let mut start_blocked = false;
        if !self.known.cell_clear(start) {
            let reach = (self.known.clear_m() / m.resolution()).ceil() as i32 + 2;
            match self.nearest_clear(position, reach) {
                Some(q) => {
                    prefix.push(q);
                    start = m.cell(q);
                    start_blocked = true;
                }
                None => return (None, SessionStatus::StartBlocked, 0),
            }
        }
        let win = Window::around(&self.known, start, self.half_cells, target);
        self.clear_cache.begin(win.len());
        let graph = WindowGraph::new(&win, &self.known, &self.clear_cache);
        let limits =
            SearchLimits { heuristic_weight: weight, max_expansions: self.params.max_expansions, deadline: *deadline };
        let r = match self.astar.run(&graph, win.id(start), &limits) {
            Ok(r) => r,
            Err(_) => return (None, SessionStatus::Unreachable, 0),
        };
        let mut pts: Vec<P3> = r.path.iter().map(|&n| graph.point(n)).collect();
        // The start node's centre is replaced by the UAV's position (or the escape cell).
        if !pts.is_empty() {
            pts.remove(0);
        }
        let mut path = prefix;
        path.extend(pts);
        let st = match r.status {
            SearchStatus::Found => SessionStatus::Tracking,
            SearchStatus::NoPath => SessionStatus::Unreachable,
            SearchStatus::Budget | SearchStatus::Deadline => SessionStatus::Timeout,
        };
        let st = if start_blocked && st == SessionStatus::Tracking { SessionStatus::StartBlocked } else { st };
        // Shortcut by line of sight on the field (the escape leg kept as it is).
        let fixed = if start_blocked { 1 } else { 0 };
        let tail = &path[fixed..];
        let keep = crate::smooth::shortcut_indices_by(tail, &|a, b| self.known.segment_clear(a, b));
        let mut out: Vec<P3> = path[..fixed].to_vec();
        out.extend(keep.iter().map(|&i| tail[i]));
        if out.len() == 1 {
            // No move: the UAV is where the search ends (the nearest reachable point).
            out.push(out[0]);
        }
        (Some(out), st, r.expansions)
    }

    fn plan(
        &self,
        status: Status,
        path: Vec<P3>,
        events: Vec<Event>,
        expansions: u64,
        searches: u64,
        t0: Instant,
    ) -> Plan {
        let mut p = Plan::new("session", self.dim, status);
        let field = self.kept.as_ref().is_some_and(|k| k.field) && searches == 0;
        p.source = vec![if field { Source::Apf } else { Source::Astar }; path.len()];
        p.length = polyline_length(&path);
        p.path.points = path;
        p.events = events;
        p.stats.expansions = expansions;
        p.stats.searches = searches;
        p.stats.replans = self.stats.replans;
        p.stats.time_s = t0.elapsed().as_secs_f64();
        p.stats.search_time_s = if searches > 0 { p.stats.time_s } else { 0.0 };
        p
    }
}
