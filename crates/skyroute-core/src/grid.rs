//! Occupancy grids. Nodes sit on the lattice `origin + i * resolution` (so a start at a
//! bound lands exactly on a node); index = `x + nx * (y + ny * z)`; 2D grids have `nz = 1`.
//! A MovingAI map is a grid with origin 0 and resolution 1: node `(x, y)` is cell `(x, y)`,
//! and a blocked cell is the unit square (cube) centred on its node.

use crate::geom::P3;

/// A 2D or 3D occupancy grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub dim: usize,
    /// Nodes per axis; `size[2] == 1` in 2D.
    pub size: [usize; 3],
    pub origin: P3,
    pub resolution: f64,
    /// `true` = blocked, flat in index order.
    pub blocked: Vec<bool>,
}

impl Grid {
    /// An all-free grid.
    pub fn new(dim: usize, size: [usize; 3], origin: P3, resolution: f64) -> Self {
        let size = if dim == 2 { [size[0], size[1], 1] } else { size };
        Grid { dim, size, origin, resolution, blocked: vec![false; size[0] * size[1] * size[2]] }
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.blocked.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.blocked.is_empty()
    }

    #[inline]
    pub fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.size[0] * (c[1] + self.size[1] * c[2])
    }

    #[inline]
    pub fn coord(&self, i: usize) -> [usize; 3] {
        let nx = self.size[0];
        let ny = self.size[1];
        [i % nx, (i / nx) % ny, i / (nx * ny)]
    }

    /// World position of a node.
    #[inline]
    pub fn point(&self, c: [usize; 3]) -> P3 {
        let r = self.resolution;
        [self.origin[0] + c[0] as f64 * r, self.origin[1] + c[1] as f64 * r, self.origin[2] + c[2] as f64 * r]
    }

    /// The node nearest to `p`, or `None` outside the grid.
    pub fn node_of(&self, p: P3) -> Option<[usize; 3]> {
        let mut c = [0usize; 3];
        for k in 0..self.dim {
            let f = ((p[k] - self.origin[k]) / self.resolution).round();
            if !(f >= 0.0 && f < self.size[k] as f64) {
                return None;
            }
            c[k] = f as usize;
        }
        Some(c)
    }

    /// True when the node nearest to `p` is blocked, or `p` is outside the grid.
    pub fn is_blocked_point(&self, p: P3) -> bool {
        self.node_of(p).is_none_or(|c| self.blocked[self.index(c)])
    }

    /// The inclusive node-coordinate box of the nodes within `r` (per axis) of `c`, or
    /// `None` when it misses the grid. Infinite or NaN extents cover the whole axis.
    pub fn node_box(&self, c: P3, r: f64) -> Option<([usize; 3], [usize; 3])> {
        self.node_range([c[0] - r, c[1] - r, c[2] - r], [c[0] + r, c[1] + r, c[2] + r])
    }

    /// The inclusive node-coordinate box of the nodes inside the box `[lo, hi]`, or `None`
    /// when it misses the grid. Infinite extents cover the whole axis.
    pub fn node_range(&self, lo: P3, hi: P3) -> Option<([usize; 3], [usize; 3])> {
        let mut a = [0usize; 3];
        let mut b = [0usize; 3];
        for k in 0..self.dim {
            let n = self.size[k] as f64;
            let l = ((lo[k] - self.origin[k]) / self.resolution).ceil();
            let h = ((hi[k] - self.origin[k]) / self.resolution).floor();
            let l = if l.is_nan() { 0.0 } else { l.max(0.0) };
            let h = if h.is_nan() { n - 1.0 } else { h.min(n - 1.0) };
            if l > h {
                return None;
            }
            a[k] = l as usize;
            b[k] = h as usize;
        }
        Some((a, b))
    }

    /// Distance from `p` to the surface of the nearest blocked cell (negative inside one).
    pub fn surface_distance(&self, p: P3) -> f64 {
        // Exact for the cell model: distance to the nearest blocked cell's box.
        let h = 0.5 * self.resolution;
        let mut best = f64::INFINITY;
        for (i, &b) in self.blocked.iter().enumerate() {
            if !b {
                continue;
            }
            let q = self.point(self.coord(i));
            let mut o = 0.0;
            let mut inside = f64::NEG_INFINITY;
            for k in 0..self.dim {
                let d = (p[k] - q[k]).abs() - h;
                inside = inside.max(d);
                o += d.max(0.0).powi(2);
            }
            let d = if inside < 0.0 { inside } else { o.sqrt() };
            best = best.min(d);
        }
        best
    }
}
