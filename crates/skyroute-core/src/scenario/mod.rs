//! The scenario file (shared/spec/scenario.md): parsing, validation and the seeded
//! random-obstacle generator. A loader never plans; planners never parse.
//!
//! Validation errors name the field and the offending value
//! (`world.obstacles[2].radius = -1.0: must be > 0`); TOML syntax errors give the line;
//! unknown keys are errors that name the key.
//!
//! This module holds the [`Scenario`] (the world plus the problem) with its queries and
//! checks; its children: `raw` (the file's tables as serde reads them), `text` (TOML
//! errors with their line, the nesting limit), `config` (constraints, planner
//! configuration, generator settings), `load` (the tables parsed and validated into a
//! scenario) and `random` (the seeded obstacle generator).

mod config;
mod load;
mod random;
mod raw;
mod text;

pub use crate::uav::Uav;
pub use config::{Constraints, PlannerConfig, RandomSpec, DEFAULT_PLANNER};
pub use load::{DEFAULT_W_ALTITUDE, MAX_COORDINATE_M};
pub use text::MAX_NESTING;

use crate::cost::CostModel;
use crate::error::{Error, Result};
use crate::geom::P3;
use crate::world::World;
use serde::Serialize;

/// A validated scenario: the world plus the problem.
#[derive(Debug, Clone, Serialize)]
pub struct Scenario {
    /// The scenario's name.
    pub name: String,
    /// What is there: bounds, obstacles, threats, terrain, map.
    pub world: World,
    /// The vehicle: size, sensor, speeds, mass and power.
    pub uav: Uav,
    /// The start, in the local frame (z = 0 in 2D).
    pub start: P3,
    /// The goal, in the local frame (z = 0 in 2D).
    pub goal: P3,
    /// The route cost model (weights of fuel, threat and altitude).
    pub cost: CostModel,
    /// The flight constraints.
    pub constraints: Constraints,
    /// The planner, its budgets and parameters (`[planner]`).
    pub planner: PlannerConfig,
    /// `[lat, lon, alt]` of the local origin.
    pub geo_origin: Option<[f64; 3]>,
    /// What the origin's altitude means (`[geo] datum`): `"amsl"` (the default) or
    /// `"ellipsoid"` (WGS 84); the exports convert to each format's own datum.
    pub geo_datum: Option<String>,
    /// `[geo] geoid_height_m`: the geoid's height above the ellipsoid near the origin
    /// (ellipsoid height minus AMSL), the constant the exports use without a geoid model.
    pub geo_geoid_height_m: Option<f64>,
    /// The generator, kept so studies can re-seed the same scenario.
    pub random: Option<RandomSpec>,
    /// How many obstacles are the file's own (the rest come from the generator).
    pub fixed_obstacles: usize,
}

impl Scenario {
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
    /// ([`Terrain::segment_min_above`](crate::terrain::Terrain::segment_min_above)).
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

    /// Every obstacle must be geometrically valid ([`Shape::validate`](crate::shapes::Shape::validate)): the one check
    /// that the loaded, the generated and the imported shapes all pass (at load, and
    /// again before planning, for worlds built in code). The error names
    /// `world.obstacles[i]`.
    pub fn validate_obstacles(&self) -> Result<()> {
        for (i, s) in self.world.obstacles.iter().enumerate() {
            // The field's name is formatted only for a shape that fails (20,000 shapes
            // are validated in well under a millisecond this way, inside a 10 ms deadline).
            if s.validate("world.obstacles", self.world.dim).is_err() {
                s.validate(&format!("world.obstacles[{i}]"), self.world.dim)?;
            }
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
