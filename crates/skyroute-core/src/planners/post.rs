//! Mission post-processing shared by every planner (mission.md):
//!
//! - the entry direction (constraint 8): with `entry_heading_deg` set, the planner flies
//!   to the approach point `goal - entry_length * heading`, and a straight approach leg
//!   (source `approach`) arrives at the goal along the heading; an approach point that is
//!   out of bounds or blocked, or an approach leg that is blocked, is status `infeasible`
//!   with the reason in the events;
//! - `shortcut = true`: the line-of-sight shortcut pass (`smooth::shortcut`), then
//!   continuous shortcutting (`smooth::tighten`: corners slide towards their neighbours'
//!   chord while both legs stay clear and inside the altitude band); the entry approach
//!   leg is kept as planned;
//! - `smooth = true`: the verified B-spline (`smooth::bspline`), kept only when it is
//!   collision-free and passes `max_turn_deg` where that is set; otherwise an event says
//!   it was rejected and the polyline stays;
//! - waypoints within `waypoint_tolerance` of the path (default 0.5 m, every leg
//!   verified) that honour `min_segment`, the time parameterisation, the route cost and
//!   the constraint checks; a failed `max_length`, `max_fuel` or `max_exposure` turns an
//!   `exact` plan into `constraint_violated` (the path is still returned).
//!
//! These options are read from the planner parameters (`shortcut`, `smooth`,
//! `smooth_corner_m`, `waypoint_tolerance`) and removed before the planner reads its own.

use crate::constraints::{self, heading_vector, DEFAULT_ENTRY_LENGTH_M};
use crate::error::Result;
use crate::event::EventKind;
use crate::geom::P3;
use crate::params::{declares, select, ParamKind, ParamReader, ParamSpec, Range};
use crate::plan::{Event, Plan, Source, Status};
use crate::scenario::{validate_point, PlannerConfig, Scenario};
use crate::smooth;
use crate::termination::{Deadline, Stop};
use crate::timing;
use crate::validity::ObstacleSet;
use crate::world::World;

/// Post-processing options, common to every planner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PostOptions {
    /// Line-of-sight shortcut pass (default false: the planner's own path is kept).
    pub shortcut: bool,
    /// Curvature-continuous smoothing (default false).
    pub smooth: bool,
    /// Start distance of the spline's corner control points from each corner, metres
    /// (default 2: a gentle curve at a quadrotor's scale; halved until verified).
    pub smooth_corner_m: f64,
    /// How far the waypoints may leave the planned path, metres (default 0.5; 0 keeps
    /// every vertex but collinear ones): a potential-field path of hundreds of short
    /// steps becomes a mission an autopilot flies. Every leg is verified collision-free.
    pub waypoint_tolerance: f64,
}

/// The default [`PostOptions::waypoint_tolerance`], metres.
pub const DEFAULT_WAYPOINT_TOLERANCE_M: f64 = 0.5;

/// The most passes of continuous shortcutting ([`smooth::tighten`]).
const TIGHTEN_PASSES: usize = 8;

/// The post-processing options every planner takes ([`PostOptions`]).
pub const PARAMS: &[ParamSpec] = &[
    ParamSpec {
        name: "shortcut",
        aliases: &[],
        kind: ParamKind::Flag { default: false },
        unit: "",
        doc: "line-of-sight shortcut and continuous tightening of the path, every segment verified",
    },
    ParamSpec {
        name: "smooth",
        aliases: &[],
        kind: ParamKind::Flag { default: false },
        unit: "",
        doc: "curvature-continuous B-spline smoothing, kept only when verified",
    },
    ParamSpec {
        name: "smooth_corner_m",
        aliases: &[],
        kind: ParamKind::number(2.0, Range::POSITIVE),
        unit: "m",
        doc: "start distance of the spline's corner control points from each corner (halved until verified)",
    },
    ParamSpec {
        name: "waypoint_tolerance_m",
        aliases: &["waypoint_tolerance"],
        kind: ParamKind::number(DEFAULT_WAYPOINT_TOLERANCE_M, Range::NON_NEGATIVE),
        unit: "m",
        doc: "how far the waypoints may leave the planned path (0 keeps every vertex but collinear ones)",
    },
];

/// Splits the post-processing options off the planner parameters.
pub fn split_options(cfg: &PlannerConfig) -> Result<(PlannerConfig, PostOptions)> {
    let mine = select(&cfg.params, PARAMS);
    let mut r = ParamReader::new(&mine);
    let opts = PostOptions {
        shortcut: r.flag(&PARAMS[0])?,
        smooth: r.flag(&PARAMS[1])?,
        smooth_corner_m: r.number(&PARAMS[2])?,
        waypoint_tolerance: r.number(&PARAMS[3])?,
    };
    r.finish()?;
    let mut rest = cfg.clone();
    rest.params.retain(|k, _| !declares(PARAMS, k));
    Ok((rest, opts))
}

/// Plans with `planner`, honouring the entry direction when the scenario sets one.
pub fn with_entry_leg(
    scn: &Scenario,
    _opts: &PostOptions,
    planner: impl Fn(&Scenario) -> Result<Plan>,
) -> Result<Plan> {
    let Some(h) = scn.constraints.entry_heading_deg else {
        return planner(scn);
    };
    let len = scn.constraints.entry_length.unwrap_or(DEFAULT_ENTRY_LENGTH_M);
    let v = heading_vector(h);
    let goal = scn.goal;
    let approach: P3 = [goal[0] - len * v[0], goal[1] - len * v[1], goal[2]];
    let infeasible = |reason: String| {
        let mut p = Plan::new("", scn.world.dim, Status::Infeasible);
        let mut e = Event::new(0, EventKind::Infeasible);
        e.detail = Some(reason);
        e.position = Some(approach);
        p.events.push(e);
        p
    };
    if let Err(e) = validate_point(&scn.world, &scn.uav, "entry approach point", approach) {
        return Ok(infeasible(format!("the entry cone cannot be met: {e}")));
    }
    if !smooth::segment_free(&scn.world, approach, goal, scn.uav.inflation()) || !band_ok(scn, approach, goal) {
        return Ok(infeasible(format!(
            "the entry cone cannot be met: the {len} m approach leg on heading {h} deg is blocked"
        )));
    }
    let mut sub = scn.clone();
    sub.goal = approach;
    let mut plan = planner(&sub)?;
    if plan.status == Status::Exact {
        plan.path.points.push(goal);
        plan.source.push(Source::Approach);
    }
    Ok(plan)
}

/// Post-processes a planner's raw plan for the mission (see the module docs), with no
/// deadline.
pub fn finish(scn: &Scenario, plan: Plan, opts: &PostOptions) -> Plan {
    finish_within(scn, plan, opts, &Deadline::never())
}

/// The share of `deadline_s` by which the verification of a plan that arrived in time
/// (`exact`, `approximate`) may run past the deadline: half of the `+10 %` a run may
/// take. A verification that does not fit is never skipped: the plan is then `timeout`
/// (see [`finish_within`]).
pub const VERIFY_GRACE: f64 = 0.05;

/// As [`finish`], within `deadline` (the run's, started by [`crate::planners::plan`]).
/// What runs after the deadline is bounded by what the plan needs:
///
/// - **optional** — shortcut, smoothing, the waypoint simplification and the
///   `min_segment` merges (once the deadline has passed they are skipped, and a segment
///   test they ask after it answers "blocked", so each pass ends at once keeping the
///   path's own vertices), and the clearance statistic (`stats.min_clearance_m` is then
///   `None`). An event `post_skipped` names what was skipped;
/// - **mandatory, cheap** — the waypoints (the path's vertices, collinear runs merged),
///   the timing, the length, the route cost and the constraint checks: linear in the
///   path's vertices (the cost also in its samples times the threats);
/// - **mandatory for a plan that claims to have arrived** — the final verification
///   (`verify`) with its obstacle set ([`ObstacleSet::truth_within`]). It runs even
///   after the deadline, within [`VERIFY_GRACE`] of `deadline_s` more; a verification
///   that cannot finish in that grace leaves the plan unverified, and an unverified plan
///   never says `exact`: its status becomes `timeout` (the path kept as the partial path),
///   with an event `timeout` saying so.
///
/// A plan that has not arrived (`timeout`, `local_minimum`, `infeasible`, ...) is not
/// verified, so after the deadline no obstacle set is built for it at all.
pub fn finish_within(scn: &Scenario, mut plan: Plan, opts: &PostOptions, deadline: &Deadline) -> Plan {
    let infl = scn.uav.inflation();
    let world = &scn.world;
    let arrived = matches!(plan.status, Status::Exact | Status::Approximate);
    let mut opts = *opts;
    let mut skipped: Vec<&str> = Vec::new();
    if deadline.passed() && (opts.shortcut || opts.smooth || opts.waypoint_tolerance > 0.0) {
        // The optional passes are skipped, and the waypoints are the path's vertices
        // (collinear runs merged) instead of a verified simplification.
        opts.shortcut = false;
        opts.smooth = false;
        opts.waypoint_tolerance = 0.0;
        skipped.push("shortcut, smoothing and waypoint simplification");
    }
    // One obstacle set for every segment test of the post-processing and the final
    // check: exact for the shapes (`Shape::segment_clear`), certified for a map (its
    // blocked cells by exact box distances). Mandatory for a plan to verify (within the
    // grace), optional otherwise.
    let grace = deadline.extended(VERIFY_GRACE);
    let obs = if arrived {
        ObstacleSet::truth_within(world, infl, &grace).ok()
    } else if deadline.passed() {
        None
    } else {
        ObstacleSet::truth_within(world, infl, deadline).ok()
    };
    if arrived && obs.is_none() {
        unverified(&mut plan, "building the obstacle set of the final verification");
    }
    // A segment test asked after the deadline answers "blocked": every optional pass
    // then keeps what it has (the path's own legs), which the verification checks.
    let cut = std::cell::Cell::new(false);
    let clear = |a: P3, b: P3| {
        let Some(obs) = &obs else { return false };
        if cut.get() || deadline.passed() {
            cut.set(true);
            return false;
        }
        obs.segment_clear(a, b)
    };
    if plan.path.points.len() >= 2 && matches!(plan.status, Status::Exact | Status::Approximate) {
        if opts.shortcut {
            // The entry approach leg stays as planned (its heading is the constraint).
            let n = plan.path.points.len();
            let tail = approach_tail(&plan);
            let head = &plan.path.points[..n - tail];
            let keep = smooth::shortcut_indices_by(head, &clear);
            let kept: Vec<P3> = keep.iter().map(|&i| head[i]).collect();
            // Continuous shortcutting; moved corners stay inside the altitude band.
            let in_band = |a: P3, b: P3| scn.segment_altitude_ok(a, b) && clear(a, b);
            let tight = smooth::tighten(&kept, &in_band, TIGHTEN_PASSES);
            let source_of = |i: usize| plan.source.get(i).copied().unwrap_or(Source::Astar);
            let mut points: Vec<P3> = tight.iter().map(|v| v.1).collect();
            let mut source: Vec<Source> = tight.iter().map(|v| source_of(keep[v.0])).collect();
            if tail == 1 {
                points.push(plan.path.points[n - 1]);
                source.push(Source::Approach);
            }
            plan.path.points = points;
            plan.source = source;
        }
        if opts.smooth {
            let wp = smooth::extract_waypoints(&plan.path.points, 0.0, 0.0, &clear);
            // The spline's polyline is the path flown: each of its segments must pass the
            // exact test and stay in the band.
            let ok = |a: P3, b: P3| in_bounds(scn, b) && clear(a, b) && band_ok(scn, a, b);
            match smooth::bspline_by(&wp, world.resolution, opts.smooth_corner_m, &ok) {
                Some(curve) if turn_ok(scn, &curve) => {
                    plan.source = vec![Source::Smooth; curve.len()];
                    plan.path.points = curve;
                }
                other => {
                    let mut e = Event::new(plan.stats.steps, EventKind::SmoothingRejected);
                    e.detail = Some(
                        if cut.get() {
                            "deadline_s passed while verifying the spline"
                        } else if other.is_some() {
                            "the spline breaks max_turn_deg"
                        } else {
                            "no collision-free spline"
                        }
                        .into(),
                    );
                    plan.events.push(e);
                }
            }
        }
    }
    let path = &plan.path.points;
    // The `min_segment` merges test a segment each; after the deadline (or without an
    // obstacle set) they would all answer "blocked", so they are not tried.
    let min_seg = if obs.is_some() && !deadline.passed() { scn.constraints.min_segment.unwrap_or(0.0) } else { 0.0 };
    if min_seg == 0.0 && scn.constraints.min_segment.is_some_and(|m| m > 0.0) && path.len() > 2 {
        skipped.push("the min_segment merges");
    }
    let wp = if path.len() >= 2 {
        // The entry approach leg is a waypoint leg of its own (its heading is checked).
        let n = path.len();
        let tail = approach_tail(&plan);
        let extract = |tol: f64| {
            let mut wp = smooth::extract_waypoints(&path[..n - tail], min_seg, tol, &clear);
            if tail == 1 {
                wp.push(path[n - 1]);
            }
            wp
        };
        let wp = extract(opts.waypoint_tolerance);
        // Dropping vertices of a curve makes sharper turns: keep them all when that
        // breaks a turn limit the path itself keeps.
        if opts.waypoint_tolerance > 0.0 && !turn_ok(scn, &wp) {
            let all = extract(0.0);
            if turn_ok(scn, &all) {
                all
            } else {
                wp
            }
        } else {
            wp
        }
    } else {
        path.clone()
    };
    if cut.get() {
        skipped.push("the segment tests of the post-processing after the deadline (the path's own legs kept)");
    }
    let tm = (wp.len() >= 2).then(|| timing::parameterise(&wp, &scn.uav));
    plan.length = crate::geom::polyline_length(path);
    plan.cost = scn.cost.path_cost(world, path);
    plan.constraints = constraints::evaluate(scn, path, &wp, &plan.cost, tm.as_ref());
    if plan.status == Status::Exact
        && plan.constraints.iter().any(|c| !c.ok && constraints::HARD.contains(&c.name.as_str()))
    {
        plan.status = Status::ConstraintViolated;
    }
    plan.waypoints.points = wp;
    plan.timing = tm;
    if let Some(obs) = &obs {
        if verify(scn, obs, &mut plan, &grace).is_err() {
            unverified(&mut plan, "verifying the path");
        }
        // The clearance statistic is optional: skipped once the deadline has passed.
        plan.stats.min_clearance_m = match path_clearance_within(obs, &plan.path.points, deadline) {
            Ok(c) => c,
            Err(_) => {
                skipped.push("the path's clearance (stats.min_clearance_m is null)");
                None
            }
        };
    } else if !plan.path.points.is_empty() {
        skipped.push("the path's clearance (stats.min_clearance_m is null)");
    }
    if !skipped.is_empty() {
        let mut e = Event::new(plan.stats.steps, EventKind::PostSkipped);
        e.detail = Some(format!("deadline_s passed: {} skipped", skipped.join("; ")));
        plan.events.push(e);
    }
    plan
}

/// A plan whose verification could not finish in the grace after the deadline: it is
/// not reported as arrived (status `timeout`, the path kept as the partial path).
fn unverified(plan: &mut Plan, stage: &str) {
    if !matches!(plan.status, Status::Exact | Status::Approximate) {
        return;
    }
    let mut e = Event::new(plan.stats.steps, EventKind::Timeout);
    e.detail = Some(format!(
        "deadline_s passed while {stage}: the {} path found is not verified, so it is returned as a partial path",
        plan.status.as_str()
    ));
    plan.events.push(e);
    plan.status = Status::Timeout;
}

/// The final check, after every pass: each segment of the path must pass the exact
/// segment test against the true world inflated by the UAV (else `collision`) and stay
/// in the bounds and the altitude band over its whole length (else
/// `constraint_violated`), and the waypoint legs the same. Only a plan that claims to
/// have arrived (`exact`, `approximate`) is judged; an event names the first failing
/// segment. [`Stop::Deadline`] when `deadline` passes first (checked every 64
/// segments): the plan is then unjudged.
fn verify(scn: &Scenario, obs: &ObstacleSet, plan: &mut Plan, deadline: &Deadline) -> Result<(), Stop> {
    if !matches!(plan.status, Status::Exact | Status::Approximate) {
        return Ok(());
    }
    let stage = "verifying the path";
    let mut ticker = deadline.ticker(64);
    let dim = scn.world.dim;
    let show = |p: P3| format!("{:?}", &p[..dim]);
    for (what, pts) in [("path", &plan.path.points), ("waypoint leg", &plan.waypoints.points)] {
        for (i, w) in pts.windows(2).enumerate() {
            ticker.tick(stage)?;
            if !obs.segment_clear(w[0], w[1]) {
                let c = obs.segment_min_clearance(w[0], w[1]);
                let mut e = Event::new(plan.stats.steps, EventKind::Collision);
                e.position = Some(w[0]);
                e.detail = Some(format!(
                    "{what} segment {i} ({} -> {}) enters an obstacle inflated by {} m (clearance {c:.6} m)",
                    show(w[0]),
                    show(w[1]),
                    obs.inflation()
                ));
                plan.events.push(e);
                plan.status = Status::Collision;
                return Ok(());
            }
        }
    }
    for (what, pts) in [("path", &plan.path.points), ("waypoint leg", &plan.waypoints.points)] {
        let bad = pts.iter().position(|&p| !in_bounds(scn, p)).map(|i| (i, "vertex", "is outside the world bounds"));
        let bad = bad.or_else(|| {
            pts.windows(2)
                .position(|w| !band_ok(scn, w[0], w[1]))
                .map(|i| (i, "segment", "leaves the altitude band (terrain + h_min, h_max)"))
        });
        if let Some((i, kind, why)) = bad {
            let mut e = Event::new(plan.stats.steps, EventKind::ConstraintViolated);
            e.position = Some(pts[i]);
            let end = pts.get(i + 1).filter(|_| kind == "segment").map(|&q| format!(" -> {}", show(q)));
            e.detail = Some(format!("{what} {kind} {i} ({}{}) {why}", show(pts[i]), end.unwrap_or_default()));
            plan.events.push(e);
            plan.status = Status::ConstraintViolated;
            return Ok(());
        }
    }
    Ok(())
}

/// True when `p` is inside the world bounds, up to rounding (1e-9 m: a spline sample
/// is a convex combination of points in the bounds, computed in floating point).
fn in_bounds(scn: &Scenario, p: P3) -> bool {
    let b = &scn.world.bounds;
    (0..scn.world.dim).all(|k| p[k] >= b[k][0] - 1e-9 && p[k] <= b[k][1] + 1e-9)
}

/// True when the segment keeps inside the altitude band where the scenario sets one
/// ([`Scenario::segment_altitude_ok`]); always true otherwise.
fn band_ok(scn: &Scenario, a: P3, b: P3) -> bool {
    !scn.has_altitude_band() || scn.segment_altitude_ok(a, b)
}

/// Smallest clearance beyond the inflation along `path`, segment by segment, never
/// sampled ([`ObstacleSet::segment_min_clearance`]: within 1e-9 m for convex shapes, a
/// certified lower bound for concave polygons and maps). `None` for an empty path or a
/// world without obstacles.
pub fn path_clearance(obs: &ObstacleSet, path: &[P3]) -> Option<f64> {
    path_clearance_within(obs, path, &Deadline::never()).unwrap_or(None)
}

/// As [`path_clearance`], stopping at `deadline` (checked before each segment).
///
/// The same value, bit for bit, as the minimum over every segment, without computing
/// every segment where the obstacles are voxels alone (a map's exact cell boxes, no
/// shapes, no distance field): their clearance is 1-Lipschitz, so a segment `a -> b` of
/// length `L` keeps at least `(c(a) + c(b) - L) / 2` (the exact clearances of its ends),
/// and every value [`ObstacleSet::segment_min_clearance`] returns for voxels is at least
/// that (its exact box distances, or a Lipschitz branch and bound whose every interval
/// bound is at least that). The segments are computed in the order of that bound, and
/// one whose bound is above the minimum found so far cannot lower it: it is skipped. A
/// path flown through open space far from its nearest voxel computes the few segments
/// near one. With shapes (a concave polygon's bound may be looser) or a field, every
/// segment is computed.
pub fn path_clearance_within(obs: &ObstacleSet, path: &[P3], deadline: &Deadline) -> Result<Option<f64>, Stop> {
    let mut best = f64::INFINITY;
    let mut order: Vec<(f64, usize)> = Vec::with_capacity(path.len().saturating_sub(1));
    if obs.is_empty() && obs.voxels().is_some() && obs.lipschitz() == 1.0 && path.len() > 2 {
        let mut ends = Vec::with_capacity(path.len());
        for (i, &p) in path.iter().enumerate() {
            if i % 64 == 0 {
                deadline.check("computing the path's clearance")?;
            }
            ends.push(obs.clearance(p, f64::INFINITY));
        }
        for (i, w) in path.windows(2).enumerate() {
            order.push((0.5 * (ends[i] + ends[i + 1] - crate::geom::dist(w[0], w[1])), i));
        }
        order.sort_by(|x, y| x.0.total_cmp(&y.0));
    } else {
        order.extend((0..path.len().saturating_sub(1)).map(|i| (f64::NEG_INFINITY, i)));
    }
    for (bound, i) in order {
        // Rounding of the bound's own sum: a margin far below the 1e-6 m the segment
        // minimum is computed to.
        if bound - 1e-9 * (1.0 + bound.abs()) > best {
            break;
        }
        deadline.check("computing the path's clearance")?;
        best = best.min(obs.segment_min_clearance(path[i], path[i + 1]));
    }
    if path.len() == 1 {
        deadline.check("computing the path's clearance")?;
        best = obs.clearance(path[0], f64::INFINITY);
    }
    Ok(best.is_finite().then_some(best))
}

/// Smallest clearance beyond `inflation` along `path` ([`path_clearance`] over the
/// world's true obstacles).
pub fn min_clearance(world: &World, path: &[P3], inflation: f64) -> Option<f64> {
    path_clearance(&ObstacleSet::truth(world, inflation), path)
}

/// 1 when the plan ends with an entry approach leg (kept as planned by every pass), else 0.
fn approach_tail(plan: &Plan) -> usize {
    usize::from(plan.path.points.len() > 2 && plan.source.last() == Some(&Source::Approach))
}

/// True when the (dense) curve turns no more than `max_turn_deg` at any vertex.
fn turn_ok(scn: &Scenario, curve: &[P3]) -> bool {
    match scn.constraints.max_turn_deg {
        None => true,
        Some(t) => curve.windows(3).all(|w| smooth::turn_angle(w[0], w[1], w[2]).to_degrees() <= t + 1e-9),
    }
}
