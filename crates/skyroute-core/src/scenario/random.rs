//! The seeded random-obstacle generator of `[world.random]`, and re-seeding.

use super::config::RandomSpec;
use super::Scenario;
use crate::error::{check_non_negative, check_positive, Error, Result};
use crate::shapes::Shape;
use rand::{Rng, SeedableRng};

impl Scenario {
    /// Replaces the generated obstacles with those of another seed (a seeded study).
    pub fn reseed(&mut self, seed: u64) -> Result<()> {
        let Some(mut spec) = self.random.clone() else {
            return Err(Error::invalid("world.random", "none", "the scenario has no random generator to re-seed"));
        };
        spec.seed = seed;
        self.world.obstacles.truncate(self.fixed_obstacles);
        self.world.clear_caches();
        self.generate(&spec)?;
        self.validate_obstacles()?;
        self.random = Some(spec);
        Ok(())
    }

    pub(super) fn generate(&mut self, spec: &RandomSpec) -> Result<()> {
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
}
