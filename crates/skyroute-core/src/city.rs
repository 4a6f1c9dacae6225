//! A seeded city of box buildings (`[world.random] kind = "city"`): `count` buildings
//! with footprints and heights drawn uniformly from their ranges, standing on the
//! terrain when there is one (a building's roof is its height above the highest ground
//! under its footprint; its walls go down to the bottom of the world), either scattered
//! uniformly over the world (`layout = "scattered"`, footprints may overlap) or one to a
//! lot of a street grid (`layout = "grid"`: square lots of side `sqrt(area / count)`,
//! streets `street_m` wide between them, each footprint inside its lot and its place in
//! the lot drawn at random). Buildings within `keep_clear` (plus the UAV's inflation) of
//! the start or the goal are drawn again.
//!
//! ```
//! use skyroute_core::city::{city, CitySpec, Layout};
//! let spec = CitySpec {
//!     seed: 3, count: 50, footprint: [10.0, 30.0], height: [10.0, 60.0],
//!     layout: Layout::Grid, street_m: 12.0,
//! };
//! let keep = [([5.0, 5.0, 10.0], 3.0)];
//! let b = city(&spec, [[0.0, 500.0], [0.0, 500.0], [0.0, 100.0]], 3, None, &keep).unwrap();
//! assert_eq!(b.len(), 50);
//! assert_eq!(b, city(&spec, [[0.0, 500.0], [0.0, 500.0], [0.0, 100.0]], 3, None, &keep).unwrap());
//! ```

use crate::error::{Error, Result};
use crate::geom::P3;
use crate::shapes::Shape;
use crate::terrain::Terrain;
use rand::{Rng, SeedableRng};

/// Where the buildings stand.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// Uniformly over the world, overlaps allowed.
    Scattered,
    /// One per lot of a square street grid.
    Grid,
}

/// The city generator's parameters (`[world.random]` with `kind = "city"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CitySpec {
    /// The random seed.
    pub seed: u64,
    /// How many buildings (at most [`MAX_BUILDINGS`]).
    pub count: usize,
    /// `[min, max]` edge length of a footprint, metres (each edge drawn on its own).
    pub footprint: [f64; 2],
    /// `[min, max]` height above the ground, metres.
    pub height: [f64; 2],
    /// Scattered or on a street grid.
    pub layout: Layout,
    /// Street width of the grid layout, metres.
    pub street_m: f64,
}

/// The most buildings a city may have.
pub const MAX_BUILDINGS: usize = 1_000_000;

fn range(field: &str, r: [f64; 2]) -> Result<()> {
    for (k, v) in r.iter().enumerate() {
        if !(v.is_finite() && *v > 0.0) {
            return Err(Error::invalid(format!("{field}[{k}]"), v, "must be a finite number > 0"));
        }
    }
    if r[1] < r[0] {
        return Err(Error::invalid(field, r, "max must not be below min"));
    }
    Ok(())
}

/// Uniform in `[lo, hi]` (`lo` when they are equal).
fn draw(rng: &mut rand_pcg::Pcg64, r: [f64; 2]) -> f64 {
    if r[1] > r[0] {
        rng.random_range(r[0]..r[1])
    } else {
        r[0]
    }
}

/// The buildings of `spec` in a world of `bounds` (`dim` 2: footprints only), standing
/// on `terrain`, none within its distance of any `keep` point (`(point, distance)`).
/// Errors name `world.random.*`: a bad range, a count above [`MAX_BUILDINGS`], streets
/// leaving no room, or a city that does not fit around the kept points.
pub fn city(
    spec: &CitySpec,
    bounds: [[f64; 2]; 3],
    dim: usize,
    terrain: Option<&Terrain>,
    keep: &[(P3, f64)],
) -> Result<Vec<Shape>> {
    let f = "world.random";
    range(&format!("{f}.footprint"), spec.footprint)?;
    range(&format!("{f}.height"), spec.height)?;
    if spec.count > MAX_BUILDINGS {
        return Err(Error::invalid(format!("{f}.count"), spec.count, format!("must be at most {MAX_BUILDINGS}")));
    }
    if !(spec.street_m.is_finite() && spec.street_m >= 0.0) {
        return Err(Error::invalid(format!("{f}.street_m"), spec.street_m, "must be a finite number >= 0"));
    }
    let ext = [bounds[0][1] - bounds[0][0], bounds[1][1] - bounds[1][0]];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(spec.seed);
    let z0 = bounds[2][0];
    let n = spec.count;
    // The grid: lots of side `pitch`, `cols x rows` of them, at least `count`.
    let pitch = (ext[0] * ext[1] / n.max(1) as f64).sqrt();
    let cols = ((ext[0] / pitch).floor() as usize).max(1);
    let rows = n.div_ceil(cols).max(1);
    let (px, py) = (ext[0] / cols as f64, ext[1] / rows as f64);
    let room = [px - spec.street_m, py - spec.street_m];
    if spec.layout == Layout::Grid && (room[0] < spec.footprint[0] || room[1] < spec.footprint[0]) {
        return Err(Error::invalid(
            format!("{f}.street_m"),
            spec.street_m,
            format!(
                "leaves lots of {:.1} x {:.1} m for {n} buildings, below the smallest footprint {}",
                room[0], room[1], spec.footprint[0]
            ),
        ));
    }
    let mut out = Vec::with_capacity(n);
    let max_tries = 1000 * n.max(1);
    let mut tries = 0;
    // Grid lots in a seeded order, so fewer buildings than lots spread over the city.
    let mut lots: Vec<usize> = (0..cols * rows).collect();
    if spec.layout == Layout::Grid {
        for i in (1..lots.len()).rev() {
            lots.swap(i, rng.random_range(0..=i));
        }
    }
    let mut lot = 0usize;
    while out.len() < n {
        tries += 1;
        if tries > max_tries {
            return Err(Error::invalid(
                format!("{f}.count"),
                n,
                format!("only {} buildings fit clear of the start and the goal after {max_tries} tries", out.len()),
            ));
        }
        let mut w = [draw(&mut rng, spec.footprint), draw(&mut rng, spec.footprint)];
        let h = draw(&mut rng, spec.height);
        let lo = match spec.layout {
            Layout::Scattered => [
                bounds[0][0] + rng.random_range(0.0..1.0) * (ext[0] - w[0]).max(0.0),
                bounds[1][0] + rng.random_range(0.0..1.0) * (ext[1] - w[1]).max(0.0),
            ],
            Layout::Grid => {
                if lot >= lots.len() {
                    lot = 0;
                }
                let l = lots[lot];
                lot += 1;
                let (cx, cy) = (l % cols, l / cols);
                w = [w[0].min(room[0]), w[1].min(room[1])];
                [
                    bounds[0][0] + cx as f64 * px + 0.5 * spec.street_m + rng.random_range(0.0..1.0) * (room[0] - w[0]),
                    bounds[1][0] + cy as f64 * py + 0.5 * spec.street_m + rng.random_range(0.0..1.0) * (room[1] - w[1]),
                ]
            }
        };
        let hi = [(lo[0] + w[0]).min(bounds[0][1]), (lo[1] + w[1]).min(bounds[1][1])];
        if hi[0] <= lo[0] || hi[1] <= lo[1] {
            continue;
        }
        let shape = if dim == 3 {
            let ground = terrain.map_or(0.0, |t| {
                let mut g = f64::NEG_INFINITY;
                for (x, y) in [
                    (lo[0], lo[1]),
                    (hi[0], lo[1]),
                    (lo[0], hi[1]),
                    (hi[0], hi[1]),
                    (0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])),
                ] {
                    g = g.max(t.height(x, y));
                }
                g
            });
            let top = (ground + h).min(bounds[2][1]).max(z0 + 1e-3);
            Shape::Box { min: [lo[0], lo[1], z0], max: [hi[0], hi[1], top] }
        } else {
            Shape::Box { min: [lo[0], lo[1], 0.0], max: [hi[0], hi[1], 0.0] }
        };
        if keep.iter().any(|&(p, d)| shape.signed_distance(p, dim).0 < d) {
            continue;
        }
        out.push(shape);
    }
    Ok(out)
}
