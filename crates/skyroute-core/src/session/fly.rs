//! The flight simulator: a UAV that uses a [`FlightSession`] as a robot would. At each
//! tick (`rate_hz`) it renders a depth image of the true world from its pose
//! ([`render_depth_over`]: the camera looks along the direction of flight), inserts it,
//! replans, and moves along the plan for one tick at its speed limits (a point mass
//! along the path: `v_max`, and `a_max` along the track, braking to stop at the path's
//! end). Every move is checked against the truth: a move that brings the UAV's body
//! (`uav.radius`) into an obstacle counts as a collision.
//!
//! The flight ends at the goal, when the UAV has held still for two seconds on a settled
//! answer (a goal inside an obstacle or unreachable: the session's status says which; a
//! search that ran out of time is retried while the UAV hovers), or at `max_time_s`. The flown path becomes a plan (planner `session`) with the session's
//! events and goes through the same post-processing and final verification as every
//! plan ([`crate::planners::post::finish`]).
//!
//! ```
//! use skyroute_core::scenario::Scenario;
//! use skyroute_core::session::fly::{fly, FlyParams};
//! let scn = Scenario::from_toml_str(r#"
//!     [world]
//!     bounds = [[0, 40], [0, 20], [0, 10]]
//!     obstacles = [{ kind = "box", min = [18, 4, 0], max = [20, 16, 10] }]
//!     [mission]
//!     start = [2, 10, 5]
//!     goal = [38, 10, 5]
//! "#, None).unwrap();
//! let r = fly(&scn, &FlyParams::default()).unwrap();
//! assert!(r.reached && r.collisions == 0);
//! assert_eq!(r.plan.status, skyroute_core::plan::Status::Exact);
//! ```

use crate::error::{Error, Result};
use crate::geom::{dist, norm, polyline_length, sub};
use crate::plan::{Event, EventKind, Plan, Source, Status};
use crate::planners::post::{self, PostOptions};
use crate::scenario::Scenario;
use crate::session::depth::{Intrinsics, Pose};
use crate::session::flight::{FlightSession, SessionStatus};
use crate::session::params::SessionParams;
use crate::session::render::render_depth_over;
use crate::validity::ObstacleSet;
use std::time::Instant;

/// The simulator's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlyParams {
    /// Depth image width, pixels.
    pub width: usize,
    /// Depth image height, pixels.
    pub height: usize,
    /// Horizontal field of view, degrees.
    pub hfov_deg: f64,
    /// Vertical field of view, degrees.
    pub vfov_deg: f64,
    /// Sensing and replanning rate, Hz.
    pub rate_hz: f64,
    /// Simulated time limit, seconds (`None`: four times the straight flight at
    /// `v_max`, plus a minute).
    pub max_time_s: Option<f64>,
    /// The goal to fly to instead of the scenario's (`None`: the scenario's). It is
    /// checked against the bounds only: a goal inside an obstacle is the session's to
    /// handle (status `goal_blocked` or `unreachable`).
    pub goal: Option<[f64; 3]>,
    /// The session's parameters.
    pub session: SessionParams,
}

impl Default for FlyParams {
    fn default() -> Self {
        FlyParams {
            width: 160,
            height: 120,
            hfov_deg: 90.0,
            vfov_deg: 60.0,
            rate_hz: 10.0,
            max_time_s: None,
            goal: None,
            session: SessionParams::default(),
        }
    }
}

/// What a flight did.
#[derive(Debug, Clone)]
pub struct FlightReport {
    /// The flown path as a plan, post-processed and verified against the truth.
    pub plan: Plan,
    /// True when the UAV reached the goal.
    pub reached: bool,
    /// Moves that brought the UAV's body into an obstacle of the truth.
    pub collisions: u64,
    /// The session's last status.
    pub status: SessionStatus,
    /// Simulated flight time, seconds.
    pub flight_time_s: f64,
    /// Wall-clock time of each replan, seconds.
    pub replan_s: Vec<f64>,
    /// Wall-clock time of each depth insert, seconds.
    pub insert_s: Vec<f64>,
    /// Wall-clock time of each render, seconds.
    pub render_s: Vec<f64>,
    /// Per replan: whether it searched.
    pub searched: Vec<bool>,
    /// The largest memory the map and distance field held, bytes.
    pub peak_map_bytes: usize,
}

/// Flies `scn` from its start to its goal (see the module docs). Errors: a 2D world or a
/// world with a voxel map (the camera renders analytic 3D obstacles: `world.dim`,
/// `world.map`), a bad image size, field of view or rate, a session parameter.
pub fn fly(scn: &Scenario, p: &FlyParams) -> Result<FlightReport> {
    let w = &scn.world;
    if w.dim != 3 {
        return Err(Error::invalid("world.dim", w.dim, "fly needs a 3D world (the depth camera renders 3D obstacles)"));
    }
    if w.map.is_some() {
        return Err(Error::invalid("world.map", "a voxel map", "fly renders analytic obstacles only"));
    }
    if !(p.rate_hz.is_finite() && p.rate_hz > 0.0 && p.rate_hz <= 1000.0) {
        return Err(Error::invalid("rate", p.rate_hz, "must be in (0, 1000] Hz"));
    }
    if let Some(t) = p.max_time_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::invalid("max_time_s", t, "must be a positive number of seconds"));
        }
    }
    let k = Intrinsics::from_fov(p.width, p.height, p.hfov_deg, p.vfov_deg)?;
    let mut session = FlightSession::new(scn, &p.session)?;
    if let Some(g) = p.goal {
        session.set_goal(g)?;
    }
    let goal = session.goal();
    let range = session.sensor_range();
    let truth = ObstacleSet::truth(w, scn.uav.radius);
    let (v_max, a_max) = (scn.uav.v_max.max(0.1), scn.uav.a_max.max(0.1));
    let dt = 1.0 / p.rate_hz;
    let max_time = p.max_time_s.unwrap_or(4.0 * dist(scn.start, goal) / v_max + 60.0);
    let max_ticks = (max_time / dt).ceil() as u64;
    let hold_ticks = (2.0 / dt).ceil() as u64;

    let t_run = Instant::now();
    let mut pos = scn.start;
    let mut heading = sub(goal, scn.start);
    let mut speed = 0.0f64;
    let mut vel = [0.0; 3];
    let mut flown = vec![pos];
    let mut events: Vec<Event> = Vec::new();
    let mut report = FlightReport {
        plan: Plan::new("session", 3, Status::Timeout),
        reached: false,
        collisions: 0,
        status: SessionStatus::Idle,
        flight_time_s: 0.0,
        replan_s: vec![],
        insert_s: vec![],
        render_s: vec![],
        searched: vec![],
        peak_map_bytes: 0,
    };
    let mut depth = Vec::new();
    let mut held = 0u64;
    let mut touching = false;
    let (mut expansions, mut sense_s, mut search_s) = (0u64, 0.0, 0.0);
    let mut tick = 0u64;
    while tick < max_ticks {
        tick += 1;
        let pose =
            Pose::looking_along(pos, heading).unwrap_or(Pose::looking_along(pos, [1.0, 0.0, 0.0]).expect("unit x"));
        let t = Instant::now();
        render_depth_over(&w.obstacles, w.terrain.as_ref(), &pose, &k, p.width, p.height, range, &mut depth);
        report.render_s.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        session.insert_depth(&depth, p.width, p.height, &pose, &k, range)?;
        let ti = t.elapsed().as_secs_f64();
        report.insert_s.push(ti);
        sense_s += ti;
        let t = Instant::now();
        let plan = session.replan(pos, Some(vel))?;
        let tr = t.elapsed().as_secs_f64();
        report.replan_s.push(tr);
        search_s += tr;
        report.searched.push(plan.stats.searches > 0);
        expansions += plan.stats.expansions;
        for mut e in plan.events {
            e.step = tick;
            events.push(e);
        }
        report.peak_map_bytes = report.peak_map_bytes.max(session.known().memory_bytes());
        report.status = session.status();
        if report.status == SessionStatus::Reached {
            report.reached = true;
            break;
        }
        // Move along the plan for one tick.
        let path = &plan.path.points;
        let remaining = polyline_length(path);
        if remaining < 1e-6 {
            held += 1;
            speed = 0.0;
            vel = [0.0; 3];
            // A settled answer (goal blocked, unreachable) ends the flight after two
            // seconds of holding; a search that ran out of time is retried.
            if held >= hold_ticks && report.status != SessionStatus::Timeout {
                break;
            }
            continue;
        }
        held = 0;
        let v_stop = (2.0 * a_max * remaining).sqrt();
        speed = (speed + a_max * dt).min(v_max).min(v_stop);
        let mut left = speed * dt;
        let mut q = pos;
        let mut dir = heading;
        for seg in path.windows(2) {
            let l = dist(seg[0], seg[1]);
            if l < 1e-12 {
                continue;
            }
            dir = sub(seg[1], seg[0]);
            let from = if dist(q, seg[0]) < 1e-9 { seg[0] } else { q };
            let lq = dist(from, seg[1]);
            if left < lq {
                let s = left / lq;
                q = [
                    from[0] + s * (seg[1][0] - from[0]),
                    from[1] + s * (seg[1][1] - from[1]),
                    from[2] + s * (seg[1][2] - from[2]),
                ];
                left = 0.0;
                break;
            }
            left -= lq;
            q = seg[1];
        }
        let _ = left;
        // The truth: does the body touch an obstacle on this move?
        let c = truth.segment_min_clearance(pos, q);
        if c < 0.0 {
            if !touching {
                report.collisions += 1;
                let mut e = Event::new(tick, EventKind::Collision);
                e.position = Some(q);
                e.detail = Some(format!("the UAV's body entered an obstacle by {:.3} m", -c));
                events.push(e);
            }
            touching = true;
        } else {
            touching = false;
        }
        vel = [(q[0] - pos[0]) / dt, (q[1] - pos[1]) / dt, (q[2] - pos[2]) / dt];
        if norm(dir) > 0.0 {
            heading = dir;
        }
        pos = q;
        flown.push(pos);
    }
    report.flight_time_s = tick as f64 * dt;

    let status = if report.collisions > 0 {
        Status::Collision
    } else if report.reached {
        Status::Exact
    } else if held >= hold_ticks && report.status != SessionStatus::Timeout {
        Status::Approximate
    } else {
        let mut e = Event::new(tick, EventKind::Timeout);
        e.detail = Some(format!("the flight reached its time limit of {max_time:.1} s"));
        events.push(e);
        Status::Timeout
    };
    // The goal itself closes an arrived flight, as every planner's path ends at it.
    if report.reached && dist(pos, goal) > 1e-9 && truth.segment_clear(pos, goal) {
        flown.push(goal);
    }
    let mut plan = Plan::new("session", 3, status);
    plan.source = vec![Source::Astar; flown.len()];
    plan.length = polyline_length(&flown);
    plan.path.points = flown;
    plan.events = events;
    let st = session.stats();
    plan.stats.steps = tick;
    plan.stats.replans = st.adopted;
    plan.stats.searches = st.searches;
    plan.stats.expansions = expansions;
    plan.stats.sense_time_s = sense_s;
    plan.stats.search_time_s = search_s;
    plan.stats.time_s = t_run.elapsed().as_secs_f64();
    let opts = PostOptions { shortcut: false, smooth: false, smooth_corner_m: 2.0, waypoint_tolerance: 0.5 };
    report.plan = post::finish(scn, plan, &opts);
    Ok(report)
}
