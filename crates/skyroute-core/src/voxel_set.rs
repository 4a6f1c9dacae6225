//! Blocked voxels of a grid as one obstacle, by exact cell-box distances: a true map in
//! the final checks, or the voxels sensed so far in an unknown environment.

use crate::geom::P3;
use crate::grid::{Grid, BLOCK};
use crate::shapes::Shape;
use std::borrow::Cow;

/// Blocked voxels of a grid as one obstacle, by exact distances in the cell-box model of
/// [`crate::grid`]: a blocked cell is the closed box of edge `resolution` centred on its
/// node, and the distance at `p` is the Euclidean distance to the nearest such box
/// (negative inside one: minus the depth below that box's nearest face), with the
/// outward normal from the box's nearest point. Outside a blocked box the distance is
/// that of the union of the boxes, so it is 1-Lipschitz and certifies
/// [`ObstacleSet::segment_clear`](crate::validity::ObstacleSet::segment_clear) like an analytic shape.
///
/// A query visits only the cells within its reach of `p`, in Chebyshev shells of growing
/// radius around `p`'s cell, and stops at the first shell that cannot hold a nearer box:
/// O(1) in the number of blocked cells (at most `(2 reach / resolution + 3)^dim` cells,
/// far fewer next to a wall). The cells can be borrowed (a true map) or owned and grown
/// one at a time ([`VoxelSet::mark`], the voxels sensed so far).
///
/// ```
/// use skyroute_core::grid::Grid;
/// use skyroute_core::planners::apf::VoxelSet;
/// let g = Grid::new(3, [10, 10, 10], [0.0; 3], 1.0);
/// let mut v = VoxelSet::unknown(&g);
/// assert!(v.nearest([5.0, 5.0, 5.0], 3.0).is_none());
/// v.mark(g.index([7, 5, 5])); // its box spans x in [6.5, 7.5]
/// let (d, n) = v.nearest([5.0, 5.0, 5.0], 3.0).unwrap();
/// assert!((d - 1.5).abs() < 1e-12 && n == [-1.0, 0.0, 0.0]);
/// assert!(v.nearest([5.0, 5.0, 5.0], 1.0).is_none()); // beyond the reach
/// ```
#[derive(Debug, Clone)]
pub struct VoxelSet<'a> {
    dim: usize,
    size: [usize; 3],
    origin: P3,
    resolution: f64,
    blocked: Cow<'a, [bool]>,
    /// No cell is blocked (queries return at once).
    none: bool,
    /// The grid the cells are borrowed from, for its block occupancy
    /// ([`VoxelSet::distance`]).
    source: Option<&'a Grid>,
}

impl<'a> VoxelSet<'a> {
    /// The blocked cells of `grid`, borrowed.
    pub fn of_grid(grid: &'a Grid) -> Self {
        VoxelSet {
            dim: grid.dim,
            size: grid.size,
            origin: grid.origin,
            resolution: grid.resolution,
            blocked: Cow::Borrowed(&grid.blocked),
            // Through the cached block occupancy: a large map is scanned once, not once
            // per set (a flight and its final checks each take one).
            none: !grid.block_occupancy().iter().any(|&b| b),
            source: Some(grid),
        }
    }

    /// No cell blocked yet, with the geometry of `grid` (cell indices are `grid`'s).
    pub fn unknown(grid: &Grid) -> VoxelSet<'static> {
        VoxelSet {
            dim: grid.dim,
            size: grid.size,
            origin: grid.origin,
            resolution: grid.resolution,
            blocked: Cow::Owned(vec![false; grid.len()]),
            none: true,
            source: None,
        }
    }

    /// Marks cell `index` blocked; true when it was not already (out of range: ignored).
    pub fn mark(&mut self, index: usize) -> bool {
        if index >= self.blocked.len() || self.blocked[index] {
            return false;
        }
        self.blocked.to_mut()[index] = true;
        self.none = false;
        true
    }

    /// True when cell `index` is blocked.
    pub fn is_blocked(&self, index: usize) -> bool {
        self.blocked.get(index).copied().unwrap_or(false)
    }

    /// The smallest signed distance to the blocked cell boxes along the segment `a`-`b`,
    /// exactly (each box within reach by [`Shape::segment_min_distance`], a convex box),
    /// when it is below `reach`: `Some(min(reach, d))`; `None` when more than
    /// `max_cells` cells lie within `reach` of the segment (the caller bounds it another
    /// way).
    pub fn segment_min_distance(&self, a: P3, b: P3, reach: f64, max_cells: usize) -> Option<f64> {
        if self.none {
            return Some(reach);
        }
        let dim = self.dim;
        let r = self.resolution;
        let h = 0.5 * r;
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        let mut cells = 1usize;
        for k in 0..dim {
            let (x0, x1) = (a[k].min(b[k]) - reach - h, a[k].max(b[k]) + reach + h);
            let n = self.size[k] as f64;
            let i0 = ((x0 - self.origin[k]) / r).ceil().max(0.0);
            let i1 = ((x1 - self.origin[k]) / r).floor().min(n - 1.0);
            if !(i0.is_finite() && i1.is_finite()) || i1 < i0 {
                return Some(reach);
            }
            lo[k] = i0 as usize;
            hi[k] = i1 as usize;
            cells = cells.saturating_mul(hi[k] - lo[k] + 1);
        }
        if cells > max_cells {
            return None;
        }
        let mut best = reach;
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    let i = x + self.size[0] * (y + self.size[1] * z);
                    if !self.blocked[i] {
                        continue;
                    }
                    let c =
                        [self.origin[0] + x as f64 * r, self.origin[1] + y as f64 * r, self.origin[2] + z as f64 * r];
                    let cell = Shape::Box { min: [c[0] - h, c[1] - h, c[2] - h], max: [c[0] + h, c[1] + h, c[2] + h] };
                    best = best.min(cell.segment_min_distance(a, b, dim));
                }
            }
        }
        Some(best)
    }

    /// The signed distance from `p` to the nearest blocked cell box and its outward unit
    /// normal, if a box lies within `reach` of `p` (`None` otherwise; an infinite reach
    /// searches the whole grid).
    pub fn nearest(&self, p: P3, reach: f64) -> Option<(f64, P3)> {
        if self.none || reach.is_nan() || reach < 0.0 {
            return None;
        }
        let dim = self.dim;
        let r = self.resolution;
        let h = 0.5 * r;
        let mut pc = [0i64; 3];
        let mut n = [1i64; 3];
        for k in 0..dim {
            let u = ((p[k] - self.origin[k]) / r).round();
            pc[k] = if u.is_finite() { u.clamp(-1e15, 1e15) as i64 } else { 0 };
            n[k] = self.size[k] as i64;
        }
        // A cell of shell k is at least (k - 1) * r from p (p lies within its own cell).
        let shells = if reach.is_finite() { (reach / r).ceil() as i64 + 1 } else { i64::MAX };
        let mut best: Option<(f64, P3)> = None;
        let mut best_d = reach;
        // The first shell that meets the grid (p may lie outside it).
        let mut k: i64 = (0..dim).map(|a| (-pc[a]).max(pc[a] - (n[a] - 1)).max(0)).max().unwrap_or(0);
        while k <= shells {
            if (k - 1).max(0) as f64 * r > best_d {
                break;
            }
            // Past the grid on every side: nothing more to find.
            if (0..dim).all(|a| pc[a] - k < 0 && pc[a] + k >= n[a]) && k > 0 {
                break;
            }
            let (z0, z1) = if dim == 3 { ((pc[2] - k).max(0), (pc[2] + k).min(n[2] - 1)) } else { (0, 0) };
            let (y0, y1) = ((pc[1] - k).max(0), (pc[1] + k).min(n[1] - 1));
            let (x0, x1) = ((pc[0] - k).max(0), (pc[0] + k).min(n[0] - 1));
            for z in z0..=z1 {
                let z_face = dim == 3 && (z - pc[2]).abs() == k;
                for y in y0..=y1 {
                    let row = (n[0] * (y + n[1] * z)) as usize;
                    let full = z_face || (y - pc[1]).abs() == k || k == 0;
                    let mut visit = |x: i64| {
                        if self.blocked[row + x as usize] {
                            let q = [
                                self.origin[0] + x as f64 * r,
                                self.origin[1] + y as f64 * r,
                                self.origin[2] + z as f64 * r,
                            ];
                            let (d, nrm) = box_distance(p, q, h, dim);
                            if d < best_d || (best.is_none() && d <= best_d) {
                                best_d = d;
                                best = Some((d, nrm));
                            }
                        }
                    };
                    if full {
                        for x in x0..=x1 {
                            visit(x);
                        }
                    } else {
                        for x in [pc[0] - k, pc[0] + k] {
                            if x >= 0 && x < n[0] {
                                visit(x);
                            }
                        }
                    }
                }
            }
            k += 1;
        }
        best
    }
}

impl VoxelSet<'_> {
    /// The signed distance of [`VoxelSet::nearest`] alone (the same value, bit for bit:
    /// the same box distances, fewer of them), fast far from the cells: on a borrowed
    /// grid a query with a reach over [`BLOCK`] cells visits the grid's blocks
    /// ([`Grid::block_occupancy`]) in Chebyshev shells around `p`'s block and scans the
    /// cells of an occupied block only when its box is within the best distance so far,
    /// stopping at the first shell that cannot hold a nearer box. A query 40 cells from
    /// the nearest cell visits ~3,000 blocks instead of ~500,000 cells.
    pub fn distance(&self, p: P3, reach: f64) -> Option<f64> {
        let r = self.resolution;
        let Some(grid) = self.source.filter(|_| reach > (BLOCK as f64) * r && !self.none) else {
            return self.nearest(p, reach).map(|x| x.0);
        };
        let dim = self.dim;
        let h = 0.5 * r;
        let blocks = grid.block_occupancy();
        let nb = grid.block_counts();
        let b = BLOCK as i64;
        let mut n = [1i64; 3];
        let mut pb = [0i64; 3];
        for k in 0..dim {
            let u = ((p[k] - self.origin[k]) / r).round();
            let pc = if u.is_finite() { u.clamp(-1e15, 1e15) as i64 } else { 0 };
            n[k] = self.size[k] as i64;
            pb[k] = pc.div_euclid(b);
        }
        let nbi = [nb[0] as i64, nb[1] as i64, nb[2] as i64];
        let mut best_d = reach;
        let mut found = false;
        let mut kb: i64 = (0..dim).map(|a| (-pb[a]).max(pb[a] - (nbi[a] - 1)).max(0)).max().unwrap_or(0);
        loop {
            // A block of shell kb is at least kb - 1 whole blocks from p's own block.
            if ((kb - 1).max(0) * b) as f64 * r > best_d {
                break;
            }
            if kb > 0 && (0..dim).all(|a| pb[a] - kb < 0 && pb[a] + kb >= nbi[a]) {
                break;
            }
            let (z0, z1) = if dim == 3 { ((pb[2] - kb).max(0), (pb[2] + kb).min(nbi[2] - 1)) } else { (0, 0) };
            let (y0, y1) = ((pb[1] - kb).max(0), (pb[1] + kb).min(nbi[1] - 1));
            let (x0, x1) = ((pb[0] - kb).max(0), (pb[0] + kb).min(nbi[0] - 1));
            for bz in z0..=z1 {
                let z_face = dim == 3 && (bz - pb[2]).abs() == kb;
                for by in y0..=y1 {
                    let full = z_face || (by - pb[1]).abs() == kb || kb == 0;
                    let mut visit = |bx: i64| {
                        if !blocks[(bx + nbi[0] * (by + nbi[1] * bz)) as usize] {
                            return;
                        }
                        let bc = [bx, by, bz];
                        // The block's nodes, and the distance from p to their boxes' hull.
                        let mut lo = [0i64; 3];
                        let mut hi = [0i64; 3];
                        let mut s2 = 0.0;
                        for k in 0..dim {
                            lo[k] = bc[k] * b;
                            hi[k] = (bc[k] * b + b - 1).min(n[k] - 1);
                            let a0 = self.origin[k] + lo[k] as f64 * r - h;
                            let a1 = self.origin[k] + hi[k] as f64 * r + h;
                            let o = (a0 - p[k]).max(p[k] - a1).max(0.0);
                            s2 += o * o;
                        }
                        if s2.sqrt() > best_d {
                            return;
                        }
                        for z in lo[2]..=hi[2] {
                            for y in lo[1]..=hi[1] {
                                let row = (n[0] * (y + n[1] * z)) as usize;
                                for x in lo[0]..=hi[0] {
                                    if self.blocked[row + x as usize] {
                                        let q = [
                                            self.origin[0] + x as f64 * r,
                                            self.origin[1] + y as f64 * r,
                                            self.origin[2] + z as f64 * r,
                                        ];
                                        let d = box_distance(p, q, h, dim).0;
                                        if d < best_d || (!found && d <= best_d) {
                                            best_d = d;
                                            found = true;
                                        }
                                    }
                                }
                            }
                        }
                    };
                    if full {
                        for bx in x0..=x1 {
                            visit(bx);
                        }
                    } else {
                        for bx in [pb[0] - kb, pb[0] + kb] {
                            if bx >= 0 && bx < nbi[0] {
                                visit(bx);
                            }
                        }
                    }
                }
            }
            kb += 1;
        }
        found.then_some(best_d)
    }
}

/// Signed distance from `p` to the box of half-edge `h` centred on `q`, with the outward
/// normal (inside: minus the depth below the nearest face, and that face's normal).
#[inline]
fn box_distance(p: P3, q: P3, h: f64, dim: usize) -> (f64, P3) {
    let mut e = [0.0; 3];
    let mut s = 0.0;
    for k in 0..dim {
        let d = p[k] - q[k];
        let o = d.abs() - h;
        if o > 0.0 {
            e[k] = o * d.signum();
            s += o * o;
        }
    }
    if s > 0.0 {
        let d = s.sqrt();
        return (d, [e[0] / d, e[1] / d, e[2] / d]);
    }
    // Inside (or on) the box: the nearest face.
    let mut best = (f64::INFINITY, 0usize);
    for k in 0..dim {
        let depth = h - (p[k] - q[k]).abs();
        if depth < best.0 {
            best = (depth, k);
        }
    }
    let mut nrm = [0.0; 3];
    nrm[best.1] = if p[best.1] >= q[best.1] { 1.0 } else { -1.0 };
    (-best.0, nrm)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`VoxelSet::distance`] is [`VoxelSet::nearest`]'s distance, bit for bit, on random
    /// sparse grids in 2D and 3D, from points inside, between and outside the cells, with
    /// reaches from a cell to infinite.
    #[test]
    fn block_distance_is_the_nearest_distance() {
        let mut s = 3u64;
        let mut rnd = move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for (dim, size, density) in [(2, [70, 45, 1], 0.002), (3, [40, 33, 29], 0.0005), (3, [30, 30, 30], 0.02)] {
            let mut g = Grid::new(dim, size, [1.0, -2.0, 0.5], 0.5);
            for b in g.blocked.iter_mut() {
                *b = rnd() < density;
            }
            let v = VoxelSet::of_grid(&g);
            for _ in 0..300 {
                let p: P3 = std::array::from_fn(|k| {
                    if k < dim {
                        g.origin[k] + (rnd() * 1.4 - 0.2) * size[k] as f64 * g.resolution
                    } else {
                        0.5
                    }
                });
                for reach in [0.3, 5.0, 12.0, 40.0, f64::INFINITY] {
                    let want = v.nearest(p, reach).map(|x| x.0.to_bits());
                    assert_eq!(v.distance(p, reach).map(f64::to_bits), want, "{p:?} reach {reach}");
                }
            }
        }
    }
}
