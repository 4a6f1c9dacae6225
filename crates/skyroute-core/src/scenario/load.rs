//! Loading: the file's tables parsed and validated into a [`Scenario`] (every error
//! names the field and the value).

use super::config::{Constraints, PlannerConfig};
use super::raw::*;
use super::text::{check_nesting, toml_error};
use super::Scenario;
use crate::cost::CostModel;
use crate::error::{check_finite, check_non_negative, check_positive, Error, Result};
use crate::geom::{to_p3, P3};
use crate::shapes::Shape;
use crate::terrain::Terrain;
use crate::threat::{Threat, ThreatKind};
use crate::uav::Uav;
use crate::world::World;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The largest magnitude of a world bound (metres): lengths, squared distances and route
/// costs of any path inside the bounds then stay finite (1e12 m is some 7 astronomical
/// units; a real mission is below 1e7 m).
pub const MAX_COORDINATE_M: f64 = 1e12;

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

        let (mut geo_datum, mut geo_geoid_height_m) = (None, None);
        let geo_origin = match raw.geo {
            None => None,
            Some(g) => {
                if let Some(d) = &g.datum {
                    if d != "amsl" && d != "ellipsoid" {
                        return Err(Error::invalid("geo.datum", d, "must be \"amsl\" or \"ellipsoid\""));
                    }
                }
                if let Some(n) = g.geoid_height_m {
                    check_finite("geo.geoid_height_m", n)?;
                }
                geo_datum = g.datum.clone();
                geo_geoid_height_m = g.geoid_height_m;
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
            geo_datum,
            geo_geoid_height_m,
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
    if o.kind != "slab" {
        unused(&[("holes", o.holes.is_some()), ("floor", o.floor.is_some()), ("ceiling", o.ceiling.is_some())])?;
    }
    let ring = |field: &str, vs: &[Vec<f64>]| -> Result<Vec<[f64; 2]>> {
        if vs.len() < 3 {
            return Err(Error::invalid(field, vs, "a ring needs at least 3 vertices"));
        }
        vs.iter().enumerate().map(|(j, v)| vec_dim(&format!("{field}[{j}]"), v, 2).map(|p| [p[0], p[1]])).collect()
    };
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
        "slab" => {
            unused(&[
                ("center", o.center.is_some()),
                ("radius", o.radius.is_some()),
                ("min", o.min.is_some()),
                ("max", o.max.is_some()),
                ("height", o.height.is_some()),
            ])?;
            let vs = o
                .vertices
                .as_ref()
                .ok_or_else(|| Error::invalid(format!("{f}.vertices"), "missing", "a slab needs vertices"))?;
            let vertices = ring(&format!("{f}.vertices"), vs)?;
            let mut holes = Vec::new();
            for (h, hs) in o.holes.iter().flatten().enumerate() {
                holes.push(ring(&format!("{f}.holes[{h}]"), hs)?);
            }
            // Omitted: from the world's floor, up to its top (2D: the footprint alone).
            let (z0, z1) = if dim == 3 { (bounds[2][0], bounds[2][1]) } else { (0.0, 1.0) };
            let floor = o.floor.unwrap_or(z0);
            let ceiling = o.ceiling.unwrap_or(z1);
            check_finite(&format!("{f}.floor"), floor)?;
            check_finite(&format!("{f}.ceiling"), ceiling)?;
            Shape::Slab { vertices, holes, floor, ceiling }
        }
        other => {
            return Err(Error::invalid(
                format!("{f}.kind"),
                other,
                "must be one of circle, sphere, hemisphere, cylinder, box, polygon, slab",
            ));
        }
    };
    Ok(shape)
}

/// The most height nodes a terrain may have (4e9: 32 GB of heights).
pub const MAX_TERRAIN_NODES: f64 = 4.0e9;

fn parse_terrain(t: &RawTerrain, bounds: &[[f64; 2]; 3], dim: usize, base_dir: Option<&Path>) -> Result<Terrain> {
    let f = "world.terrain";
    if dim != 3 {
        return Err(Error::invalid(f, "given", "a terrain needs a 3D world"));
    }
    let res = check_positive(&format!("{f}.resolution"), t.resolution)?;
    // The grid the bounds ask for, before any file is read: a resolution so fine that
    // the node count overflows (a subnormal one makes it infinite) is refused by name.
    let nodes = ((bounds[0][1] - bounds[0][0]) / res + 1.0) * ((bounds[1][1] - bounds[1][0]) / res + 1.0);
    if nodes.is_nan() || nodes > MAX_TERRAIN_NODES {
        return Err(Error::invalid(
            format!("{f}.resolution"),
            res,
            format!("gives {nodes:.3e} height nodes over the world's bounds (at most {MAX_TERRAIN_NODES:.0e})"),
        ));
    }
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
    if t.masking {
        if dim != 3 {
            return Err(Error::invalid(format!("{f}.masking"), true, "masking by the terrain needs a 3D world"));
        }
        let mast_height = check_non_negative(&format!("{f}.mast_height"), t.mast_height.unwrap_or(10.0))?;
        th.mask = Some(crate::threat::Mask { masking: true, mast_height });
    } else if let Some(v) = t.mast_height {
        return Err(Error::invalid(format!("{f}.mast_height"), v, "is used only with masking = true"));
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
