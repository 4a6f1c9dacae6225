//! Terrain height maps (`[world.terrain]`): a height grid over the world's x-y bounds,
//! inline (`heights`, indexed `[ix][iy]`) or in a `.npy` file of shape `(nx, ny)`.
//! With a terrain, `h_min` is measured above the ground and the altitude band at `(x, y)`
//! is `[terrain(x, y) + h_min, h_max]`.
//!
//! ```
//! use skyroute_core::terrain::Terrain;
//! let t = Terrain::new([0.0, 0.0], 10.0, 2, 2, vec![0.0, 10.0, 0.0, 10.0]).unwrap();
//! assert_eq!(t.height(5.0, 5.0), 5.0); // bilinear
//! ```

use crate::error::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// A height grid: node `(ix, iy)` at `origin + (ix, iy) * resolution`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Terrain {
    /// The x-y position of node `(0, 0)`.
    pub origin: [f64; 2],
    /// The node spacing, metres.
    pub resolution: f64,
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Heights, `ix + nx * iy`.
    #[serde(skip)]
    pub heights: Vec<f64>,
    /// Highest terrain point.
    pub max_height: f64,
    /// The highest node of each block of `BLOCK x BLOCK` cells (its `BLOCK + 1` nodes a
    /// side), `bx + nbx * by`: the bilinear ground over the block is never above it
    /// ([`crate::line_of_sight`] skips the blocks a sight line passes above).
    #[serde(skip)]
    pub block_max: Vec<f64>,
}

/// The cells a side of a [`Terrain::block_max`] block.
pub const BLOCK: usize = 8;

impl Terrain {
    /// A terrain from heights in `ix + nx * iy` order.
    pub fn new(origin: [f64; 2], resolution: f64, nx: usize, ny: usize, heights: Vec<f64>) -> Result<Self> {
        if nx < 2 || ny < 2 || nx.checked_mul(ny) != Some(heights.len()) {
            return Err(Error::Shape {
                field: "world.terrain.heights".into(),
                expected: "at least 2 x 2 heights".into(),
                got: format!("{nx} x {ny} ({} values)", heights.len()),
            });
        }
        if let Some((i, h)) = heights.iter().enumerate().find(|(_, h)| !h.is_finite()) {
            return Err(Error::invalid(format!("world.terrain.heights[{}][{}]", i % nx, i / nx), h, "must be finite"));
        }
        let max_height = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (nbx, nby) = ((nx - 2) / BLOCK + 1, (ny - 2) / BLOCK + 1);
        let mut block_max = vec![f64::NEG_INFINITY; nbx * nby];
        for iy in 0..ny {
            for ix in 0..nx {
                let h = heights[ix + nx * iy];
                // A node on a block line belongs to the blocks on both sides.
                for by in (iy.saturating_sub(1) / BLOCK)..=((iy / BLOCK).min(nby - 1)) {
                    for bx in (ix.saturating_sub(1) / BLOCK)..=((ix / BLOCK).min(nbx - 1)) {
                        let m = &mut block_max[bx + nbx * by];
                        *m = m.max(h);
                    }
                }
            }
        }
        Ok(Terrain { origin, resolution, nx, ny, heights, max_height, block_max })
    }

    /// Heights from rows `rows[ix][iy]`.
    pub fn from_rows(origin: [f64; 2], resolution: f64, rows: &[Vec<f64>]) -> Result<Self> {
        let nx = rows.len();
        let ny = rows.first().map_or(0, Vec::len);
        if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != ny) {
            return Err(Error::Shape {
                field: format!("world.terrain.heights[{i}]"),
                expected: format!("{ny} values like row 0"),
                got: format!("{}", r.len()),
            });
        }
        let mut h = vec![0.0; nx * ny];
        for (ix, r) in rows.iter().enumerate() {
            for (iy, v) in r.iter().enumerate() {
                h[ix + nx * iy] = *v;
            }
        }
        Self::new(origin, resolution, nx, ny, h)
    }

    /// Reads a 2D `.npy` array of shape `(nx, ny)` (float64 or float32, C or Fortran order).
    pub fn load_npy(path: &Path, origin: [f64; 2], resolution: f64) -> Result<Self> {
        let io = |m: String| Error::Io { path: path.display().to_string(), message: m };
        // A regular file, read up to the memory budget and no further (a device such as
        // /dev/zero never ends).
        let bytes = crate::termination::read_file_within(path, &crate::termination::MemoryBudget::default())?;
        let npy = npyz::NpyFile::new(&bytes[..]).map_err(|e| io(format!("not a .npy file: {e}")))?;
        let shape = npy.shape().to_vec();
        if shape.len() != 2 {
            return Err(Error::Shape {
                field: "world.terrain.file".into(),
                expected: "a 2D array (nx, ny)".into(),
                got: format!("shape {shape:?}"),
            });
        }
        let (nx, ny) = (shape[0] as usize, shape[1] as usize);
        // The header's shape against the file's size, before anything is allocated.
        let values = (shape[0] as u128).saturating_mul(shape[1] as u128);
        if values.saturating_mul(4) > bytes.len() as u128 {
            return Err(Error::Shape {
                field: "world.terrain.file".into(),
                expected: format!("the {values} values its header's shape {shape:?} gives"),
                got: format!("a file of {} bytes", bytes.len()),
            });
        }
        let fortran = npy.order() == npyz::Order::Fortran;
        let dtype = npy.dtype();
        let values: Vec<f64> = match dtype.descr().trim_matches('\'').trim_start_matches('|') {
            "<f8" => npy.into_vec::<f64>().map_err(|e| io(e.to_string()))?,
            "<f4" => npy.into_vec::<f32>().map_err(|e| io(e.to_string()))?.into_iter().map(f64::from).collect(),
            other => {
                return Err(Error::Shape {
                    field: "world.terrain.file".into(),
                    expected: "float64 or float32".into(),
                    got: other.into(),
                })
            }
        };
        // C order: [ix][iy] with iy fastest; Fortran: ix fastest (our layout).
        let heights = if fortran {
            values
        } else {
            let mut h = vec![0.0; nx * ny];
            for ix in 0..nx {
                for iy in 0..ny {
                    h[ix + nx * iy] = values[ix * ny + iy];
                }
            }
            h
        };
        Self::new(origin, resolution, nx, ny, heights)
    }

    /// The smallest height above the terrain, `z - height(x, y)`, along the segment
    /// `a`-`b`, exactly (up to rounding): the segment is cut where it crosses the
    /// terrain's grid lines, and on each piece the bilinear height is a quadratic in the
    /// segment's parameter, so its extremum is in closed form.
    ///
    /// ```
    /// use skyroute_core::terrain::Terrain;
    /// // A ridge at x = 10 (height 10), the ground at 0 at x = 0 and x = 20.
    /// let t = Terrain::new([0.0, 0.0], 10.0, 3, 2, vec![0.0, 10.0, 0.0, 0.0, 10.0, 0.0]).unwrap();
    /// // Both ends 8 m above the ground, but the ridge rises to 10 between them.
    /// let m = t.segment_min_above([0.0, 5.0, 8.0], [20.0, 5.0, 8.0]);
    /// assert!((m + 2.0).abs() < 1e-12);
    /// ```
    pub fn segment_min_above(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        self.segment_min_signed(a, b, 1.0)
    }

    /// The largest height above the terrain, `z - height(x, y)`, along the segment
    /// `a`-`b`, exactly as [`Terrain::segment_min_above`] finds the smallest (the AGL
    /// ceiling `h_max_agl` is checked with it).
    ///
    /// ```
    /// use skyroute_core::terrain::Terrain;
    /// // A valley at x = 10 (height 0) between ground at 10: the leg at z = 12 is 12 m up there.
    /// let t = Terrain::new([0.0, 0.0], 10.0, 3, 2, vec![10.0, 0.0, 10.0, 10.0, 0.0, 10.0]).unwrap();
    /// let m = t.segment_max_above([0.0, 5.0, 12.0], [20.0, 5.0, 12.0]);
    /// assert!((m - 12.0).abs() < 1e-12);
    /// ```
    pub fn segment_max_above(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        -self.segment_min_signed(a, b, -1.0)
    }

    /// The smallest `sign * (z - height(x, y))` along `a`-`b` (`sign` is 1 or -1).
    fn segment_min_signed(&self, a: [f64; 3], b: [f64; 3], sign: f64) -> f64 {
        let g = |t: f64| {
            let p = crate::geom::lerp(a, b, t);
            sign * (p[2] - self.height(p[0], p[1]))
        };
        // Breakpoints: where the (clamped) grid coordinates cross an integer.
        let mut ts = vec![0.0, 1.0];
        for (k, n) in [(0usize, self.nx), (1usize, self.ny)] {
            let fa = (a[k] - self.origin[k]) / self.resolution;
            let fb = (b[k] - self.origin[k]) / self.resolution;
            if fa == fb {
                continue;
            }
            let (lo, hi) = (fa.min(fb).max(0.0), fa.max(fb).min((n - 1) as f64));
            let mut i = lo.ceil();
            while i <= hi && ts.len() < 1_000_000 {
                ts.push((i - fa) / (fb - fa));
                i += 1.0;
            }
        }
        ts.retain(|t| (0.0..=1.0).contains(t));
        ts.sort_by(f64::total_cmp);
        let mut best = g(0.0).min(g(1.0));
        for w in ts.windows(2) {
            let (t0, t1) = (w[0], w[1]);
            if t1 - t0 <= 0.0 {
                continue;
            }
            let tm = 0.5 * (t0 + t1);
            let (g0, gm, g1) = (g(t0), g(tm), g(t1));
            best = best.min(g0).min(g1);
            // The parabola through the three values: its vertex, if inside the piece.
            let h = 0.5 * (t1 - t0);
            let c2 = (g0 - 2.0 * gm + g1) / (2.0 * h * h);
            if c2 > 0.0 {
                let c1 = (g1 - g0) / (2.0 * h);
                let tv = tm - c1 / (2.0 * c2);
                if tv > t0 && tv < t1 {
                    best = best.min(g(tv));
                }
            }
        }
        best
    }

    /// Bilinear height at `(x, y)`, clamped to the grid's edge outside it.
    pub fn height(&self, x: f64, y: f64) -> f64 {
        let fx = ((x - self.origin[0]) / self.resolution).clamp(0.0, (self.nx - 1) as f64);
        let fy = ((y - self.origin[1]) / self.resolution).clamp(0.0, (self.ny - 1) as f64);
        let (ix, iy) = ((fx.floor() as usize).min(self.nx - 2), (fy.floor() as usize).min(self.ny - 2));
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let h = |i: usize, j: usize| self.heights[i + self.nx * j];
        (1.0 - tx) * (1.0 - ty) * h(ix, iy)
            + tx * (1.0 - ty) * h(ix + 1, iy)
            + (1.0 - tx) * ty * h(ix, iy + 1)
            + tx * ty * h(ix + 1, iy + 1)
    }
}
