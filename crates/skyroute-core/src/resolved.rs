//! The resolved scenario as JSON: what a plan's `"scenario"` key holds (name, dim,
//! bounds, resolution, start, goal, uav, obstacles including the generated ones, threats,
//! map, terrain, geo origin, cost, constraints, planner, random), so that exports, plots
//! and the viewer need nothing else. The terrain is its inline file form
//! (`{"resolution", "heights"}`, `heights[ix][iy]`, however the file gave it: inline, a
//! `.npy`, or a raster resolved by the loader), so a scenario rebuilt from the JSON stands
//! on the same ground. Obstacle and threat objects use the scenario-file keys, with
//! points of the world's dimension and no null keys.

use crate::scenario::Scenario;
use serde_json::{json, Map, Value};

/// Keeps the first `dim` coordinates of the point-valued keys of a shape or threat
/// object, and drops keys whose value is null (an omitted optional key of the file).
fn file_keys(mut v: Value, dim: usize) -> Value {
    if let Value::Object(o) = &mut v {
        o.retain(|_, x| !x.is_null());
        for key in ["center", "min", "max"] {
            if let Some(Value::Array(a)) = o.get_mut(key) {
                a.truncate(dim);
            }
        }
    }
    v
}

fn non_null(v: Value) -> Value {
    match v {
        Value::Object(o) => Value::Object(o.into_iter().filter(|(_, x)| !x.is_null()).collect::<Map<_, _>>()),
        other => other,
    }
}

fn items<T: serde::Serialize>(xs: &[T], dim: usize) -> Value {
    Value::Array(xs.iter().map(|x| file_keys(serde_json::to_value(x).unwrap_or(Value::Null), dim)).collect())
}

/// The obstacles (the generated ones included) as scenario-file objects.
pub fn obstacles_json(s: &Scenario) -> Value {
    items(&s.world.obstacles, s.world.dim)
}

/// The threats as scenario-file objects.
pub fn threats_json(s: &Scenario) -> Value {
    items(&s.world.threats, s.world.dim)
}

/// The `[planner]` table: name, budgets and parameters.
pub fn planner_json(s: &Scenario) -> Value {
    serde_json::to_value(&s.planner).unwrap_or(Value::Null)
}

/// The terrain as the file's inline `[world.terrain]` table, or null.
pub fn terrain_json(s: &Scenario) -> Value {
    let Some(t) = &s.world.terrain else { return Value::Null };
    let rows: Vec<Vec<f64>> = (0..t.nx).map(|ix| (0..t.ny).map(|iy| t.heights[ix + t.nx * iy]).collect()).collect();
    json!({ "resolution": t.resolution, "heights": rows })
}

/// The resolved scenario as a JSON object (see the module doc).
///
/// ```
/// use skyroute_core::scenario::Scenario;
/// let scn = Scenario::from_toml_str(r#"
///     [world]
///     bounds = [[0, 20], [0, 20]]
///     [[world.obstacles]]
///     kind = "circle"
///     center = [10, 10]
///     radius = 3
///     [mission]
///     start = [1, 1]
///     goal = [18, 18]
/// "#, None).unwrap();
/// let v = skyroute_core::resolved::scenario_json(&scn);
/// assert_eq!(v["dim"], 2);
/// assert_eq!(v["obstacles"][0]["center"], serde_json::json!([10.0, 10.0]));
/// ```
pub fn scenario_json(s: &Scenario) -> Value {
    let d = s.world.dim;
    let point = |p: [f64; 3]| p[..d].to_vec();
    let mut v = json!({
        "name": s.name,
        "dim": d,
        "bounds": s.world.bounds[..d].to_vec(),
        "resolution": s.world.resolution,
        "start": point(s.start),
        "goal": point(s.goal),
        "uav": s.uav,
        "obstacles": obstacles_json(s),
        "threats": threats_json(s),
        "map": s.world.map_source,
        "terrain": terrain_json(s),
        "geo_origin": s.geo_origin,
        "cost": s.cost,
        "constraints": non_null(serde_json::to_value(&s.constraints).unwrap_or(Value::Null)),
        "planner": planner_json(s),
        "random": s.random,
    });
    // Only when given, so that the JSON of a scenario without them stays as it was.
    if let Some(d) = &s.geo_datum {
        v["geo_datum"] = json!(d);
    }
    if let Some(n) = s.geo_geoid_height_m {
        v["geo_geoid_height_m"] = json!(n);
    }
    v
}
