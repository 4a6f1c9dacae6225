//! The scenario file (shared/spec/scenario.md): parsing, validation and the seeded
//! random-obstacle generator. A loader never plans; planners never parse.
//!
//! Validation errors name the field and the offending value
//! (`world.obstacles[2].radius = -1.0: must be > 0`); TOML syntax errors give the line;
//! unknown keys are errors that name the key.

use crate::cost::CostModel;
use crate::error::{check_finite, check_non_negative, check_positive, Error, Result};
use crate::geom::{to_p3, P3};
use crate::params::Params;
use crate::shapes::Shape;
use crate::terrain::Terrain;
use crate::threat::{Threat, ThreatKind};
pub use crate::uav::Uav;
use crate::world::World;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

// ---------------------------------------------------------------------------------------
// The raw file, as serde reads it.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: Option<String>,
    world: RawWorld,
    #[serde(default)]
    uav: RawUav,
    mission: RawMission,
    #[serde(default)]
    cost: RawCost,
    #[serde(default)]
    constraints: Constraints,
    #[serde(default)]
    planner: RawPlanner,
    geo: Option<RawGeo>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWorld {
    bounds: Vec<Vec<f64>>,
    resolution: Option<f64>,
    #[serde(default)]
    obstacles: Vec<RawObstacle>,
    #[serde(default)]
    threats: Vec<RawThreat>,
    random: Option<RandomSpec>,
    map: Option<RawMap>,
    terrain: Option<RawTerrain>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTerrain {
    /// Spacing of the height grid (metres).
    resolution: f64,
    /// Inline heights, `heights[ix][iy]`.
    heights: Option<Vec<Vec<f64>>>,
    /// A `.npy` file of shape `(nx, ny)`, relative to the scenario file.
    file: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    kind: String,
    center: Option<Vec<f64>>,
    radius: Option<f64>,
    height: Option<f64>,
    min: Option<Vec<f64>>,
    max: Option<Vec<f64>>,
    vertices: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawThreat {
    kind: String,
    center: Vec<f64>,
    radius: f64,
    #[serde(default = "one")]
    intensity: f64,
    r50: Option<f64>,
    band: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMap {
    movingai: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGeo {
    origin: Vec<f64>,
}

/// The `[uav]` table; every key defaults to [`Uav::default`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct RawUav {
    radius: f64,
    margin: f64,
    sensor_range: Option<f64>,
    v_min: f64,
    v_max: f64,
    a_max: f64,
    mass_kg: f64,
    hover_power_w: f64,
}

impl Default for RawUav {
    fn default() -> Self {
        let d = Uav::default();
        RawUav {
            radius: d.radius,
            margin: d.margin,
            sensor_range: d.sensor_range,
            v_min: d.v_min,
            v_max: d.v_max,
            a_max: d.a_max,
            mass_kg: d.mass_kg,
            hover_power_w: d.hover_power_w,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMission {
    start: Vec<f64>,
    goal: Vec<f64>,
    #[serde(default = "one")]
    value: f64,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCost {
    w_threat: Option<f64>,
    w_fuel: Option<f64>,
    fuel_per_m: Option<f64>,
    fuel_per_m_climb: Option<f64>,
    fuel_per_m_descent: Option<f64>,
    w_altitude: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlanner {
    #[serde(default = "default_planner")]
    name: String,
    max_steps: Option<u64>,
    max_expansions: Option<u64>,
    deadline_s: Option<f64>,
    max_memory_mb: Option<f64>,
    #[serde(default)]
    params: Params,
}

impl Default for RawPlanner {
    fn default() -> Self {
        RawPlanner {
            name: default_planner(),
            max_steps: None,
            max_expansions: None,
            deadline_s: None,
            max_memory_mb: None,
            params: Params::new(),
        }
    }
}

fn one() -> f64 {
    1.0
}
fn default_planner() -> String {
    DEFAULT_PLANNER.to_string()
}

/// The largest magnitude of a world bound (metres): lengths, squared distances and route
/// costs of any path inside the bounds then stay finite (1e12 m is some 7 astronomical
/// units; a real mission is below 1e7 m).
pub const MAX_COORDINATE_M: f64 = 1e12;

/// The planner used when a scenario names none.
pub const DEFAULT_PLANNER: &str = "astar";

// ---------------------------------------------------------------------------------------
// The validated scenario.

/// The flight constraints of mission.md; every one optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    pub h_min: Option<f64>,
    pub h_max: Option<f64>,
    /// Ceiling above the ground (AGL): the band's top at `(x, y)` is
    /// `min(h_max, terrain(x, y) + h_max_agl)` (the ground is z = 0 without a terrain).
    pub h_max_agl: Option<f64>,
    pub max_length: Option<f64>,
    pub max_fuel: Option<f64>,
    pub min_segment: Option<f64>,
    pub max_turn_deg: Option<f64>,
    pub entry_heading_deg: Option<f64>,
    pub entry_tolerance_deg: Option<f64>,
    pub entry_length: Option<f64>,
    pub max_exposure: Option<f64>,
    pub prefer_low: Option<bool>,
}

/// Which planner, with its budgets and its own parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannerConfig {
    pub name: String,
    /// Step budget of stepping planners (APF); `None`: the planner's default.
    pub max_steps: Option<u64>,
    /// Expansion budget of searches; `None`: unlimited.
    pub max_expansions: Option<u64>,
    /// Wall-clock deadline in seconds for the whole run (rasterising, distance fields,
    /// the obstacle index, sensing, the search and the post-processing); `None`: none.
    pub deadline_s: Option<f64>,
    /// Memory budget in megabytes (`10^6` bytes) for the grids, fields, maps and search
    /// buffers of the run; `None`: [`crate::termination::MemoryBudget::default`], a
    /// quarter of the machine's physical memory.
    pub max_memory_mb: Option<f64>,
    pub params: Params,
}

impl PlannerConfig {
    /// A configuration of planner `name` with no budgets and default parameters.
    pub fn named(name: &str) -> Self {
        PlannerConfig {
            name: name.into(),
            max_steps: None,
            max_expansions: None,
            deadline_s: None,
            max_memory_mb: None,
            params: Params::new(),
        }
    }

    /// Checks the budgets.
    pub fn validate(&self) -> Result<()> {
        if let Some(d) = self.deadline_s {
            check_positive("planner.deadline_s", d)?;
        }
        if let Some(m) = self.max_memory_mb {
            check_positive("planner.max_memory_mb", m)?;
        }
        Ok(())
    }

    /// The run's limits: the deadline, starting now, and the memory budget.
    pub fn limits(&self) -> Result<crate::termination::Limits> {
        self.validate()?;
        Ok(crate::termination::Limits::new(
            crate::termination::Deadline::from_secs(self.deadline_s),
            crate::termination::MemoryBudget::from_mb(self.max_memory_mb)?,
        ))
    }
}

/// The seeded random-obstacle generator of `[world.random]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSpec {
    pub seed: u64,
    pub count: usize,
    /// circle | sphere | hemisphere | cylinder | city ([`crate::city`])
    pub kind: String,
    /// `[min, max]` radius, uniform (not used by `city`).
    #[serde(default)]
    pub radius: [f64; 2],
    /// No obstacle surface within this distance of the start or the goal.
    #[serde(default)]
    pub keep_clear: f64,
    /// `[min, max]` height of cylinders (default: the world's height), of a city's
    /// buildings above the ground (default `[10, 120]`).
    pub height: Option<[f64; 2]>,
    /// city: `[min, max]` footprint edge, metres (default `[10, 40]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub footprint: Option<[f64; 2]>,
    /// city: `"scattered"` (default) or `"grid"` (a street grid).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<String>,
    /// city: street width of the grid layout, metres (default 12).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub street_m: Option<f64>,
}

/// A validated scenario: the world plus the problem.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    pub name: String,
    pub world: World,
    pub uav: Uav,
    pub start: P3,
    pub goal: P3,
    pub cost: CostModel,
    pub constraints: Constraints,
    pub planner: PlannerConfig,
    /// `[lat, lon, alt]` of the local origin.
    pub geo_origin: Option<[f64; 3]>,
    /// The generator, kept so studies can re-seed the same scenario.
    pub random: Option<RandomSpec>,
    /// How many obstacles are the file's own (the rest come from the generator).
    pub fixed_obstacles: usize,
}

/// Maps a toml error to [`Error`], with a 1-based line where the error has a span.
/// An unknown field becomes [`Error::UnknownKey`] naming the key and its table.
fn toml_error(e: toml::de::Error, text: &str, source_name: &str) -> Error {
    let line =
        e.span().map_or(0, |s| text.as_bytes()[..s.start.min(text.len())].iter().filter(|&&c| c == b'\n').count() + 1);
    let message = e.message().to_string();
    if let Some(rest) = message.strip_prefix("unknown field `") {
        if let Some(end) = rest.find('`') {
            // The table is the last `[header]` at or above the offending line.
            let section = text
                .lines()
                .take(line.max(1))
                .filter_map(|l| l.trim().strip_prefix('[').and_then(|h| h.split(']').next()))
                .last()
                .map_or(String::new(), |h| h.trim_matches(|c| c == '[' || c == ' ').to_string());
            return Error::UnknownKey { section, key: rest[..end].to_string(), line };
        }
    }
    Error::Syntax { source_name: source_name.into(), line, message }
}

/// The deepest nesting of arrays and inline tables a scenario may have: the format needs
/// 3 (`vertices = [[x, y], ...]`); the parser recurses per level, so a hostile file of
/// 100,000 brackets would overflow the stack (an abort, not an error).
pub const MAX_NESTING: usize = 64;

/// Fails with [`Error::Syntax`] (with the line) when arrays or inline tables nest deeper
/// than [`MAX_NESTING`]. Skips strings and comments; a table header's brackets count
/// as one level.
fn check_nesting(text: &str, source_name: &str) -> Result<()> {
    let b = text.as_bytes();
    let (mut depth, mut line, mut i) = (0usize, 1usize, 0usize);
    while i < b.len() {
        match b[i] {
            b'\n' => line += 1,
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            q @ (b'"' | b'\'') => {
                let triple = b.len() >= i + 3 && b[i + 1] == q && b[i + 2] == q;
                let step = if triple { 3 } else { 1 };
                i += step;
                while i < b.len() {
                    if b[i] == b'\n' {
                        line += 1;
                    }
                    if q == b'"' && b[i] == b'\\' {
                        i += 2;
                        continue;
                    }
                    if b[i] == q && (!triple || (b.len() >= i + 3 && b[i + 1] == q && b[i + 2] == q)) {
                        i += step;
                        break;
                    }
                    i += 1;
                }
                continue;
            }
            b'[' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(Error::Syntax {
                        source_name: source_name.into(),
                        line,
                        message: format!("arrays or tables nested deeper than {MAX_NESTING} levels"),
                    });
                }
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

fn vec_dim(field: &str, v: &[f64], dim: usize) -> Result<P3> {
    if v.len() != dim {
        return Err(Error::invalid(field, v, format!("must have {dim} coordinates in a {dim}D world")));
    }
    for (k, x) in v.iter().enumerate() {
        check_finite(&format!("{field}[{k}]"), *x)?;
    }
    Ok(to_p3(v))
}

/// A point given with 2 or 3 coordinates (a footprint centre may omit z).
fn vec_2_or_3(field: &str, v: &[f64], dim: usize) -> Result<P3> {
    if v.len() != 2 && v.len() != dim {
        return Err(Error::invalid(field, v, format!("must have 2 or {dim} coordinates")));
    }
    vec_dim(field, v, v.len())
}

impl Scenario {
    /// Parses a TOML scenario. `base_dir` resolves relative paths (MovingAI maps).
    pub fn from_toml_str(text: &str, base_dir: Option<&Path>) -> Result<Self> {
        Self::from_toml_named(text, base_dir, "<scenario>")
    }

    fn from_toml_named(text: &str, base_dir: Option<&Path>, source_name: &str) -> Result<Self> {
        if text.trim().is_empty() {
            return Err(Error::Syntax {
                source_name: source_name.into(),
                line: 0,
                message: "the file is empty".into(),
            });
        }
        check_nesting(text, source_name)?;
        let raw: RawScenario = toml::from_str(text).map_err(|e| toml_error(e, text, source_name))?;
        Self::from_raw(raw, base_dir)
    }

    /// Parses a JSON scenario (the same structure as the TOML file).
    pub fn from_json_str(text: &str, base_dir: Option<&Path>) -> Result<Self> {
        if text.trim().is_empty() {
            return Err(Error::Syntax {
                source_name: "<scenario>".into(),
                line: 0,
                message: "the document is empty".into(),
            });
        }
        let raw: RawScenario = serde_json::from_str(text).map_err(|e| {
            let message = e.to_string();
            Error::Syntax { source_name: "<scenario>".into(), line: e.line(), message }
        })?;
        Self::from_raw(raw, base_dir)
    }

    /// Reads a scenario file (`.toml`, or `.json`).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Io { path: path.display().to_string(), message: e.to_string() })?;
        let base = path.parent().map(Path::to_path_buf);
        if path.extension().is_some_and(|e| e == "json") {
            Self::from_json_str(&text, base.as_deref())
        } else {
            Self::from_toml_named(&text, base.as_deref(), &path.display().to_string())
        }
    }

    fn from_raw(raw: RawScenario, base_dir: Option<&Path>) -> Result<Self> {
        let rw = raw.world;
        let dim = rw.bounds.len();
        if dim != 2 && dim != 3 {
            return Err(Error::invalid("world.bounds", &rw.bounds, "must hold 2 or 3 [min, max] pairs"));
        }
        let mut bounds = [[0.0; 2]; 3];
        for (k, b) in rw.bounds.iter().enumerate() {
            let f = format!("world.bounds[{k}]");
            if b.len() != 2 {
                return Err(Error::invalid(&f, b, "must be a [min, max] pair"));
            }
            check_finite(&f, b[0])?;
            check_finite(&f, b[1])?;
            if b[1] <= b[0] {
                return Err(Error::invalid(&f, b, "max must be greater than min"));
            }
            if b[0].abs() > MAX_COORDINATE_M || b[1].abs() > MAX_COORDINATE_M {
                // Beyond this, squared distances and route costs could overflow to inf.
                return Err(Error::invalid(&f, b, format!("must lie within +-{MAX_COORDINATE_M:e} m")));
            }
            bounds[k] = [b[0], b[1]];
        }
        let resolution = check_positive("world.resolution", rw.resolution.unwrap_or(1.0))?;
        let mut world = World::empty(dim, bounds, resolution);
        let cells: f64 = (0..dim).map(|k| ((bounds[k][1] - bounds[k][0]) / resolution).floor() + 1.0).product();
        // The sparse lattice (`planners::sparse_lattice`) allows far more nodes than a
        // dense grid (which `Grid::lattice` still limits to 2e9).
        if cells > 1.0e15 {
            return Err(Error::invalid(
                "world.resolution",
                resolution,
                format!("gives {cells:.0} lattice nodes (at most 1e15)"),
            ));
        }

        for (i, o) in rw.obstacles.iter().enumerate() {
            world.obstacles.push(parse_obstacle(o, &format!("world.obstacles[{i}]"), dim, &bounds)?);
        }
        for (i, t) in rw.threats.iter().enumerate() {
            world.threats.push(parse_threat(t, &format!("world.threats[{i}]"), dim)?);
        }
        if let Some(m) = &rw.map {
            let p = match base_dir {
                Some(b) => b.join(&m.movingai),
                None => PathBuf::from(&m.movingai),
            };
            let budget = crate::termination::MemoryBudget::from_mb(raw.planner.max_memory_mb)
                .map_err(|_| Error::invalid("planner.max_memory_mb", raw.planner.max_memory_mb, "must be > 0"))?;
            let grid = crate::movingai::load_map_within(&p, &budget)?;
            if grid.dim != dim {
                return Err(Error::invalid(
                    "world.map.movingai",
                    &m.movingai,
                    format!("is a {}D map in a {dim}D world", grid.dim),
                ));
            }
            world.map = Some(Arc::new(grid));
            world.map_source = Some(m.movingai.clone());
        }

        if let Some(t) = &rw.terrain {
            world.terrain = Some(parse_terrain(t, &bounds, dim, base_dir)?);
        }

        let u = raw.uav;
        check_non_negative("uav.radius", u.radius)?;
        check_non_negative("uav.margin", u.margin)?;
        if let Some(r) = u.sensor_range {
            check_positive("uav.sensor_range", r)?;
        }
        check_non_negative("uav.v_min", u.v_min)?;
        check_positive("uav.v_max", u.v_max)?;
        check_positive("uav.a_max", u.a_max)?;
        if u.v_min > u.v_max {
            return Err(Error::invalid("uav.v_min", u.v_min, format!("must not exceed uav.v_max = {}", u.v_max)));
        }
        let uav = Uav {
            radius: u.radius,
            margin: u.margin,
            sensor_range: u.sensor_range,
            v_min: u.v_min,
            v_max: u.v_max,
            a_max: u.a_max,
            mass_kg: check_positive("uav.mass_kg", u.mass_kg)?,
            hover_power_w: check_non_negative("uav.hover_power_w", u.hover_power_w)?,
        };

        let start = vec_dim("mission.start", &raw.mission.start, dim)?;
        let goal = vec_dim("mission.goal", &raw.mission.goal, dim)?;
        check_positive("mission.value", raw.mission.value)?;

        let cost = parse_cost(&raw.cost, raw.mission.value, raw.constraints.prefer_low.unwrap_or(false))?;
        validate_constraints(&raw.constraints)?;

        let rp = raw.planner;
        let planner = PlannerConfig {
            name: rp.name,
            max_steps: rp.max_steps,
            max_expansions: rp.max_expansions,
            deadline_s: rp.deadline_s,
            max_memory_mb: rp.max_memory_mb,
            params: rp.params,
        };
        planner.validate()?;

        let geo_origin = match raw.geo {
            None => None,
            Some(g) => {
                let o = vec_dim("geo.origin", &g.origin, 3)?;
                if !(-90.0..=90.0).contains(&o[0]) {
                    return Err(Error::invalid("geo.origin[0]", o[0], "latitude must be in [-90, 90]"));
                }
                if !(-180.0..=180.0).contains(&o[1]) {
                    return Err(Error::invalid("geo.origin[1]", o[1], "longitude must be in [-180, 180]"));
                }
                Some(o)
            }
        };

        let fixed_obstacles = world.obstacles.len();
        let mut scn = Scenario {
            name: raw.name.unwrap_or_else(|| "scenario".into()),
            world,
            uav,
            start,
            goal,
            cost,
            constraints: raw.constraints,
            planner,
            geo_origin,
            random: rw.random,
            fixed_obstacles,
        };
        if let Some(spec) = scn.random.clone() {
            scn.generate(&spec)?;
        }
        scn.validate_obstacles()?;
        scn.validate_endpoints()?;
        Ok(scn)
    }

    /// Height of the terrain under `p` (0 without a terrain map).
    pub fn terrain_height(&self, p: P3) -> f64 {
        self.world.terrain.as_ref().map_or(0.0, |t| t.height(p[0], p[1]))
    }

    /// The altitude band at `p` (3D): `[terrain + h_min, h_max]`, where `h_min` defaults
    /// to 0 (the ground) and `h_max` to the top of the world. Planners never leave it.
    pub fn altitude_band(&self, p: P3) -> (f64, f64) {
        let lo = self.terrain_height(p) + self.constraints.h_min.unwrap_or(0.0);
        let mut hi = self.constraints.h_max.unwrap_or(self.world.bounds[2][1]);
        if let Some(agl) = self.constraints.h_max_agl {
            hi = hi.min(self.terrain_height(p) + agl);
        }
        (lo, hi)
    }

    /// True when the scenario sets an altitude band (3D, with `h_min`, `h_max` or a
    /// terrain): the grid planners block the nodes outside it only then.
    pub fn has_altitude_band(&self) -> bool {
        self.world.dim == 3
            && (self.constraints.h_min.is_some()
                || self.constraints.h_max.is_some()
                || self.constraints.h_max_agl.is_some()
                || self.world.terrain.is_some())
    }

    /// True when `p` is inside the altitude band (always true in 2D).
    pub fn altitude_ok(&self, p: P3) -> bool {
        if self.world.dim != 3 {
            return true;
        }
        let (lo, hi) = self.altitude_band(p);
        p[2] >= lo - 1e-9 && p[2] <= hi + 1e-9
    }

    /// True when every point of the straight segment `a`-`b` is inside the altitude band
    /// (always true in 2D). `h_max` is flat and the segment straight, so its ends decide;
    /// over flat ground so does `h_min`; over a terrain a straight leg between two
    /// points in the band can dip under `terrain + h_min` (a ridge between them), so the
    /// lowest height above the terrain along the whole segment is checked
    /// ([`Terrain::segment_min_above`]).
    pub fn segment_altitude_ok(&self, a: P3, b: P3) -> bool {
        if self.world.dim != 3 {
            return true;
        }
        let hi = self.constraints.h_max.unwrap_or(self.world.bounds[2][1]);
        if a[2] > hi + 1e-9 || b[2] > hi + 1e-9 {
            return false;
        }
        let h_min = self.constraints.h_min.unwrap_or(0.0);
        // The AGL ceiling: over a terrain a straight leg can rise above it over a valley
        // between two points under it, so the highest point above the ground is found
        // along the whole segment ([`Terrain::segment_max_above`]).
        let agl_ok = |agl: f64| match &self.world.terrain {
            Some(t) => t.segment_max_above(a, b) <= agl + 1e-9,
            None => a[2] <= agl + 1e-9 && b[2] <= agl + 1e-9,
        };
        if !self.constraints.h_max_agl.is_none_or(agl_ok) {
            return false;
        }
        match &self.world.terrain {
            Some(t) => t.segment_min_above(a, b) >= h_min - 1e-9,
            None => a[2] >= h_min - 1e-9 && b[2] >= h_min - 1e-9,
        }
    }

    /// Replaces the generated obstacles with those of another seed (a seeded study).
    pub fn reseed(&mut self, seed: u64) -> Result<()> {
        let Some(mut spec) = self.random.clone() else {
            return Err(Error::invalid("world.random", "none", "the scenario has no random generator to re-seed"));
        };
        spec.seed = seed;
        self.world.obstacles.truncate(self.fixed_obstacles);
        self.generate(&spec)?;
        self.validate_obstacles()?;
        self.random = Some(spec);
        Ok(())
    }

    fn generate(&mut self, spec: &RandomSpec) -> Result<()> {
        let dim = self.world.dim;
        let b = self.world.bounds;
        let f = "world.random";
        if spec.kind == "city" {
            let layout = match spec.layout.as_deref().unwrap_or("scattered") {
                "scattered" => crate::city::Layout::Scattered,
                "grid" => crate::city::Layout::Grid,
                other => return Err(Error::invalid(format!("{f}.layout"), other, "must be scattered or grid")),
            };
            let city = crate::city::CitySpec {
                seed: spec.seed,
                count: spec.count,
                footprint: spec.footprint.unwrap_or([10.0, 40.0]),
                height: spec.height.unwrap_or([10.0, 120.0]),
                layout,
                street_m: spec.street_m.unwrap_or(12.0),
            };
            let clear = spec.keep_clear + self.uav.inflation();
            let keep = [(self.start, clear), (self.goal, clear)];
            let b = self.world.bounds;
            self.world.obstacles.extend(crate::city::city(&city, b, dim, self.world.terrain.as_ref(), &keep)?);
            return Ok(());
        }
        if !["circle", "sphere", "hemisphere", "cylinder"].contains(&spec.kind.as_str()) {
            return Err(Error::invalid(
                format!("{f}.kind"),
                &spec.kind,
                "must be circle, sphere, hemisphere, cylinder or city",
            ));
        }
        check_positive(&format!("{f}.radius[0]"), spec.radius[0])?;
        check_positive(&format!("{f}.radius[1]"), spec.radius[1])?;
        if spec.radius[1] < spec.radius[0] {
            return Err(Error::invalid(format!("{f}.radius"), spec.radius, "max must not be below min"));
        }
        check_non_negative(&format!("{f}.keep_clear"), spec.keep_clear)?;
        if spec.count > 100_000 {
            return Err(Error::invalid(format!("{f}.count"), spec.count, "must be at most 100000"));
        }
        let zspan = if dim == 3 { [b[2][0], b[2][1]] } else { [0.0, 0.0] };
        let hrange = match spec.height {
            Some(h) => {
                check_positive(&format!("{f}.height[0]"), h[0])?;
                check_positive(&format!("{f}.height[1]"), h[1])?;
                if h[1] < h[0] {
                    return Err(Error::invalid(format!("{f}.height"), h, "max must not be below min"));
                }
                h
            }
            None => [zspan[1] - zspan[0], zspan[1] - zspan[0]],
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(spec.seed);
        let mut placed = 0;
        let max_tries = 1000 * spec.count.max(1);
        let mut tries = 0;
        while placed < spec.count {
            tries += 1;
            if tries > max_tries {
                return Err(Error::invalid(
                    format!("{f}.count"),
                    spec.count,
                    format!(
                        "only {placed} obstacles fit with keep_clear = {} after {max_tries} tries",
                        spec.keep_clear
                    ),
                ));
            }
            let r = if spec.radius[1] > spec.radius[0] {
                rng.random_range(spec.radius[0]..spec.radius[1])
            } else {
                spec.radius[0]
            };
            let x = rng.random_range(b[0][0]..b[0][1]);
            let y = rng.random_range(b[1][0]..b[1][1]);
            let shape = match (spec.kind.as_str(), dim) {
                ("sphere", 3) => Shape::Sphere { center: [x, y, rng.random_range(zspan[0]..zspan[1])], radius: r },
                ("hemisphere", 3) => Shape::Hemisphere { center: [x, y, zspan[0]], radius: r },
                ("cylinder", 3) => {
                    let h = if hrange[1] > hrange[0] { rng.random_range(hrange[0]..hrange[1]) } else { hrange[0] };
                    Shape::Cylinder { center: [x, y, zspan[0]], radius: r, height: h }
                }
                _ => Shape::Circle { center: [x, y, 0.0], radius: r },
            };
            let clear = spec.keep_clear + self.uav.inflation();
            if shape.signed_distance(self.start, dim).0 < clear || shape.signed_distance(self.goal, dim).0 < clear {
                continue;
            }
            self.world.obstacles.push(shape);
            placed += 1;
        }
        Ok(())
    }

    /// Every obstacle must be geometrically valid ([`Shape::validate`]): the one check
    /// that the loaded, the generated and the imported shapes all pass (at load, and
    /// again before planning, for worlds built in code). The error names
    /// `world.obstacles[i]`.
    pub fn validate_obstacles(&self) -> Result<()> {
        for (i, s) in self.world.obstacles.iter().enumerate() {
            s.validate(&format!("world.obstacles[{i}]"), self.world.dim)?;
        }
        Ok(())
    }

    /// Start and goal must be in bounds and outside every inflated obstacle.
    pub fn validate_endpoints(&self) -> Result<()> {
        for (field, p) in [("mission.start", self.start), ("mission.goal", self.goal)] {
            validate_point(&self.world, &self.uav, field, p)?;
            if !self.altitude_ok(p) {
                let (lo, hi) = self.altitude_band(p);
                return Err(Error::endpoint(
                    field,
                    &p[..3],
                    format!("is outside the altitude band [{lo}, {hi}] (terrain + h_min, h_max / terrain + h_max_agl)"),
                ));
            }
        }
        Ok(())
    }
}

/// Checks that `p` is a usable start or goal in `world` for `uav`.
pub fn validate_point(world: &World, uav: &Uav, field: &str, p: P3) -> Result<()> {
    let dim = world.dim;
    let shown = &p[..dim];
    if shown.iter().any(|x| !x.is_finite()) {
        return Err(Error::endpoint(field, shown, "must be finite"));
    }
    if !world.in_bounds(p) {
        return Err(Error::endpoint(field, shown, format!("is outside the world bounds {:?}", &world.bounds[..dim])));
    }
    let infl = uav.inflation();
    for (i, s) in world.obstacles.iter().enumerate() {
        let d = s.signed_distance(p, dim).0;
        if d < infl {
            return Err(Error::endpoint(
                field,
                shown,
                format!("is inside world.obstacles[{i}] ({}) inflated by {infl} m (clearance {d:.3} m)", s.kind()),
            ));
        }
    }
    if let Some(m) = &world.map {
        if m.is_blocked_point(p) {
            return Err(Error::endpoint(field, shown, "is inside a blocked cell of the map"));
        }
    }
    Ok(())
}

fn parse_obstacle(o: &RawObstacle, f: &str, dim: usize, bounds: &[[f64; 2]; 3]) -> Result<Shape> {
    let need_center = || -> Result<P3> {
        let c = o
            .center
            .as_ref()
            .ok_or_else(|| Error::invalid(format!("{f}.center"), "missing", format!("a {} needs a center", o.kind)))?;
        vec_2_or_3(&format!("{f}.center"), c, dim)
    };
    let need_radius = || -> Result<f64> {
        let r = o
            .radius
            .ok_or_else(|| Error::invalid(format!("{f}.radius"), "missing", format!("a {} needs a radius", o.kind)))?;
        check_positive(&format!("{f}.radius"), r)
    };
    let unused = |names: &[(&str, bool)]| -> Result<()> {
        for (n, present) in names {
            if *present {
                return Err(Error::invalid(format!("{f}.{n}"), "given", format!("is not used by kind = {:?}", o.kind)));
            }
        }
        Ok(())
    };
    let ground = if dim == 3 { bounds[2][0] } else { 0.0 };
    let shape = match o.kind.as_str() {
        "circle" | "sphere" | "hemisphere" => {
            unused(&[
                ("height", o.height.is_some()),
                ("min", o.min.is_some()),
                ("max", o.max.is_some()),
                ("vertices", o.vertices.is_some()),
            ])?;
            let mut c = need_center()?;
            let r = need_radius()?;
            match o.kind.as_str() {
                "circle" => Shape::Circle { center: c, radius: r },
                "sphere" => Shape::Sphere { center: c, radius: r },
                _ => {
                    if o.center.as_ref().is_some_and(|v| v.len() == 2) {
                        c[2] = ground;
                    }
                    Shape::Hemisphere { center: c, radius: r }
                }
            }
        }
        "cylinder" => {
            unused(&[("min", o.min.is_some()), ("max", o.max.is_some()), ("vertices", o.vertices.is_some())])?;
            let mut c = need_center()?;
            if o.center.as_ref().is_some_and(|v| v.len() == 2) {
                c[2] = ground;
            }
            let r = need_radius()?;
            let h = match o.height {
                Some(h) => check_positive(&format!("{f}.height"), h)?,
                None => {
                    if dim == 3 {
                        bounds[2][1] - c[2]
                    } else {
                        1.0
                    }
                }
            };
            Shape::Cylinder { center: c, radius: r, height: h }
        }
        "box" => {
            unused(&[
                ("center", o.center.is_some()),
                ("radius", o.radius.is_some()),
                ("height", o.height.is_some()),
                ("vertices", o.vertices.is_some()),
            ])?;
            let lo = o
                .min
                .as_ref()
                .ok_or_else(|| Error::invalid(format!("{f}.min"), "missing", "a box needs min and max"))?;
            let hi = o
                .max
                .as_ref()
                .ok_or_else(|| Error::invalid(format!("{f}.max"), "missing", "a box needs min and max"))?;
            let lo = vec_dim(&format!("{f}.min"), lo, dim)?;
            let hi = vec_dim(&format!("{f}.max"), hi, dim)?;
            for k in 0..dim {
                if hi[k] <= lo[k] {
                    return Err(Error::invalid(
                        format!("{f}.max[{k}]"),
                        hi[k],
                        format!("must be greater than min[{k}] = {}", lo[k]),
                    ));
                }
            }
            Shape::Box { min: lo, max: hi }
        }
        "polygon" => {
            unused(&[
                ("center", o.center.is_some()),
                ("radius", o.radius.is_some()),
                ("min", o.min.is_some()),
                ("max", o.max.is_some()),
            ])?;
            let vs = o
                .vertices
                .as_ref()
                .ok_or_else(|| Error::invalid(format!("{f}.vertices"), "missing", "a polygon needs vertices"))?;
            if vs.len() < 3 {
                return Err(Error::invalid(format!("{f}.vertices"), vs, "a polygon needs at least 3 vertices"));
            }
            let mut out = Vec::with_capacity(vs.len());
            for (j, v) in vs.iter().enumerate() {
                let p = vec_dim(&format!("{f}.vertices[{j}]"), v, 2)?;
                out.push([p[0], p[1]]);
            }
            let height = match o.height {
                Some(h) => Some(check_positive(&format!("{f}.height"), h)?),
                None => None,
            };
            Shape::Polygon { vertices: out, height }
        }
        other => {
            return Err(Error::invalid(
                format!("{f}.kind"),
                other,
                "must be one of circle, sphere, hemisphere, cylinder, box, polygon",
            ));
        }
    };
    Ok(shape)
}

fn parse_terrain(t: &RawTerrain, bounds: &[[f64; 2]; 3], dim: usize, base_dir: Option<&Path>) -> Result<Terrain> {
    let f = "world.terrain";
    if dim != 3 {
        return Err(Error::invalid(f, "given", "a terrain needs a 3D world"));
    }
    let res = check_positive(&format!("{f}.resolution"), t.resolution)?;
    let origin = [bounds[0][0], bounds[1][0]];
    let terrain = match (&t.heights, &t.file) {
        (Some(rows), None) => Terrain::from_rows(origin, res, rows)?,
        (None, Some(file)) => {
            let p = base_dir.map_or_else(|| PathBuf::from(file), |b| b.join(file));
            Terrain::load_npy(&p, origin, res)?
        }
        _ => return Err(Error::invalid(f, "heights/file", "give exactly one of heights or file")),
    };
    let want = |k: usize| ((bounds[k][1] - bounds[k][0]) / res + 1e-9).floor() as usize + 1;
    if terrain.nx != want(0) || terrain.ny != want(1) {
        return Err(Error::Shape {
            field: format!("{f}.heights"),
            expected: format!(
                "({}, {}) heights for bounds {:?} x {:?} at resolution {res}",
                want(0),
                want(1),
                bounds[0],
                bounds[1]
            ),
            got: format!("({}, {})", terrain.nx, terrain.ny),
        });
    }
    Ok(terrain)
}

fn parse_threat(t: &RawThreat, f: &str, dim: usize) -> Result<Threat> {
    let kind = match t.kind.as_str() {
        "radar" => ThreatKind::Radar,
        "sam" | "fire" => ThreatKind::Sam,
        other => return Err(Error::invalid(format!("{f}.kind"), other, "must be radar or sam")),
    };
    let c = vec_2_or_3(&format!("{f}.center"), &t.center, dim)?;
    let r = check_positive(&format!("{f}.radius"), t.radius)?;
    let i = check_non_negative(&format!("{f}.intensity"), t.intensity)?;
    let mut th = Threat::new(kind, c, r, i);
    if let Some(v) = t.r50 {
        th.r50 = check_positive(&format!("{f}.r50"), v)?;
    }
    if let Some(v) = t.band {
        th.band = check_positive(&format!("{f}.band"), v)?;
    }
    Ok(th)
}

/// Weights: both default to 0.5; if only one is given the other is `1 - it`. Weights that
/// are negative or do not sum to 1 (within 1e-9) are an error (documented choice: a
/// silent renormalisation would change what the user asked to minimise).
fn parse_cost(c: &RawCost, value: f64, prefer_low: bool) -> Result<CostModel> {
    let (wt, wo) = match (c.w_threat, c.w_fuel) {
        (None, None) => (0.5, 0.5),
        (Some(t), None) => (t, 1.0 - t),
        (None, Some(o)) => (1.0 - o, o),
        (Some(t), Some(o)) => (t, o),
    };
    check_finite("cost.w_threat", wt)?;
    check_finite("cost.w_fuel", wo)?;
    if wt < 0.0 {
        return Err(Error::invalid("cost.w_threat", wt, "must be >= 0"));
    }
    if wo < 0.0 {
        return Err(Error::invalid("cost.w_fuel", wo, "must be >= 0"));
    }
    if (wt + wo - 1.0).abs() > 1e-9 {
        return Err(Error::invalid("cost.w_threat + cost.w_fuel", wt + wo, "the weights must sum to 1"));
    }
    let d = CostModel::default();
    Ok(CostModel {
        w_threat: wt,
        w_fuel: wo,
        fuel_per_m: check_non_negative("cost.fuel_per_m", c.fuel_per_m.unwrap_or(d.fuel_per_m))?,
        fuel_per_m_climb: check_non_negative(
            "cost.fuel_per_m_climb",
            c.fuel_per_m_climb.unwrap_or(d.fuel_per_m_climb),
        )?,
        fuel_per_m_descent: check_non_negative(
            "cost.fuel_per_m_descent",
            c.fuel_per_m_descent.unwrap_or(d.fuel_per_m_descent),
        )?,
        value,
        w_altitude: if prefer_low {
            check_non_negative("cost.w_altitude", c.w_altitude.unwrap_or(DEFAULT_W_ALTITUDE))?
        } else {
            0.0
        },
    })
}

/// `cost.w_altitude` when `constraints.prefer_low = true` and none is given.
pub const DEFAULT_W_ALTITUDE: f64 = 0.05;

fn validate_constraints(c: &Constraints) -> Result<()> {
    let pos = [
        ("constraints.max_length", c.max_length),
        ("constraints.max_fuel", c.max_fuel),
        ("constraints.entry_length", c.entry_length),
    ];
    for (f, v) in pos {
        if let Some(x) = v {
            check_positive(f, x)?;
        }
    }
    let nonneg = [
        ("constraints.min_segment", c.min_segment),
        ("constraints.max_exposure", c.max_exposure),
        ("constraints.entry_tolerance_deg", c.entry_tolerance_deg),
    ];
    for (f, v) in nonneg {
        if let Some(x) = v {
            check_non_negative(f, x)?;
        }
    }
    for (f, v) in [
        ("constraints.h_min", c.h_min),
        ("constraints.h_max", c.h_max),
        ("constraints.entry_heading_deg", c.entry_heading_deg),
    ] {
        if let Some(x) = v {
            check_finite(f, x)?;
        }
    }
    if let Some(t) = c.max_turn_deg {
        if !(t.is_finite() && t > 0.0 && t <= 180.0) {
            return Err(Error::invalid("constraints.max_turn_deg", t, "must be in (0, 180]"));
        }
    }
    if let Some(agl) = c.h_max_agl {
        check_positive("constraints.h_max_agl", agl)?;
        if let Some(lo) = c.h_min {
            if lo > agl {
                return Err(Error::invalid(
                    "constraints.h_min",
                    lo,
                    format!("must not exceed constraints.h_max_agl = {agl}"),
                ));
            }
        }
    }
    if let (Some(lo), Some(hi)) = (c.h_min, c.h_max) {
        if lo > hi {
            return Err(Error::invalid("constraints.h_min", lo, format!("must not exceed constraints.h_max = {hi}")));
        }
    }
    Ok(())
}
