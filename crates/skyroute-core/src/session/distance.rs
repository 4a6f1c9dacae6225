//! The distance field of the known map, updated incrementally: each cell keeps the
//! nearest occupied cell (its *site*) within `max_cells`, and a change of the map moves
//! only the part of the field it affects (the dynamic brushfire of Lau, Sprunk and
//! Burgard, "Efficient grid-based spatial representations for robot navigation in
//! dynamic environments", RAS 2013): a new obstacle sends a *lower* wave that hands its
//! site to every cell it is nearer to; a cleared obstacle sends a *raise* wave that
//! resets the cells whose site it was, and the still-valid sites around them flow back in.
//!
//! Sites propagate between the 26 neighbours of the lattice, as in Lau et al.; the
//! distance of a cell is exactly the distance between its centre and its site's centre,
//! and that site is the nearest occupied cell up to the rare lattice cases
//! site propagation misses (the tests compare with a brute force search).
//!
//! ```
//! use skyroute_core::session::{distance::DistanceField, map::{MapParams, OccupancyMap}};
//! let mut m = OccupancyMap::new(3, [0.0; 3], [20.0; 3], MapParams::default());
//! let mut df = DistanceField::new(4);
//! m.insert_points(&[[10.5, 10.5, 10.5]], [2.5, 10.5, 10.5], 15.0).unwrap();
//! df.apply(&m, &m.clone().take_changes());
//! assert_eq!(df.distance_cells([13, 10, 10]), Some(3.0));
//! assert_eq!(df.distance_cells([15, 10, 10]), None); // beyond 4 cells
//! ```

use crate::session::blocks::{block_of, BlockStore, Cell, SlotCache, BLOCK_CELLS};
use crate::session::map::{Change, OccupancyMap};
use std::collections::VecDeque;

/// No site.
const NONE: [i8; 3] = [i8::MIN, 0, 0];

/// One block of the field: per cell the offset to its site, and the cells the raise wave
/// of pass `pass` has queued for the lower wave already (a bit each).
#[derive(Debug, Clone)]
struct DfBlock {
    site: [[i8; 3]; BLOCK_CELLS],
    pass: u32,
    seeded: [u64; BLOCK_CELLS / 64],
}

impl DfBlock {
    fn new() -> Self {
        DfBlock { site: [NONE; BLOCK_CELLS], pass: 0, seeded: [0; BLOCK_CELLS / 64] }
    }

    /// True the first time cell `i` is asked about in pass `pass`.
    #[inline]
    fn first_seed(&mut self, pass: u32, i: usize) -> bool {
        if self.pass != pass {
            self.pass = pass;
            self.seeded = [0; BLOCK_CELLS / 64];
        }
        let (w, bit) = (i / 64, 1u64 << (i % 64));
        let first = self.seeded[w] & bit == 0;
        self.seeded[w] |= bit;
        first
    }
}

/// The incrementally updated distance field (see the module docs).
#[derive(Debug, Clone)]
pub struct DistanceField {
    max_cells: i32,
    blocks: BlockStore<DfBlock>,
    raise: VecDeque<Cell>,
    lower: VecDeque<Cell>,
    /// Cells whose site changed in the last [`DistanceField::apply`].
    updated: u64,
    /// Counts the calls of [`DistanceField::apply`] (the stamp of `DfBlock::seeded`).
    pass: u32,
}

#[inline]
fn d2(o: [i8; 3]) -> i32 {
    let (a, b, c) = (o[0] as i32, o[1] as i32, o[2] as i32);
    a * a + b * b + c * c
}

impl DistanceField {
    /// An empty field that tracks sites up to `max_cells` cells away (at most 120).
    pub fn new(max_cells: i32) -> Self {
        DistanceField {
            max_cells: max_cells.clamp(1, 120),
            blocks: BlockStore::new(),
            raise: VecDeque::new(),
            lower: VecDeque::new(),
            updated: 0,
            pass: 0,
        }
    }

    /// The cap, in cells.
    pub fn max_cells(&self) -> i32 {
        self.max_cells
    }

    /// Allocated blocks.
    pub fn block_count(&self) -> usize {
        self.blocks.len()
    }

    /// Bytes the blocks hold.
    pub fn memory_bytes(&self) -> usize {
        self.blocks.len() * (std::mem::size_of::<DfBlock>() + 8 + 16)
    }

    /// Cells whose site changed in the last [`DistanceField::apply`].
    pub fn last_updated(&self) -> u64 {
        self.updated
    }

    /// The offset from `c` to its site (`None`: no occupied cell within the cap).
    #[inline]
    pub fn site_offset(&self, c: Cell) -> Option<[i8; 3]> {
        let (k, i) = block_of(c);
        let s = self.blocks.get(k)?.site[i];
        (s != NONE).then_some(s)
    }

    /// The site of `c`: the nearest occupied cell within the cap.
    #[inline]
    pub fn site(&self, c: Cell) -> Option<Cell> {
        self.site_offset(c).map(|o| [c[0] + o[0] as i32, c[1] + o[1] as i32, c[2] + o[2] as i32])
    }

    /// The squared distance from `c` to its site, in cells squared (`None`: beyond the cap).
    #[inline]
    pub fn distance2_cells(&self, c: Cell) -> Option<i32> {
        self.site_offset(c).map(d2)
    }

    /// The distance from `c` to its site, in cells (`None`: beyond the cap).
    pub fn distance_cells(&self, c: Cell) -> Option<f64> {
        self.distance2_cells(c).map(|x| (x as f64).sqrt())
    }

    /// The offset from `c` to its site, the block found through `cache`.
    #[inline]
    fn offset_in(&self, cache: &mut SlotCache, c: Cell) -> Option<[i8; 3]> {
        let (k, i) = block_of(c);
        let s = self.blocks.at(cache.slot(&self.blocks, k)?).site[i];
        (s != NONE).then_some(s)
    }

    /// True the first time this pass asks about `c` (a cell with a site: its block is
    /// allocated).
    #[inline]
    fn first_seed_in(&mut self, cache: &mut SlotCache, c: Cell) -> bool {
        let (k, i) = block_of(c);
        let pass = self.pass;
        match cache.slot(&self.blocks, k) {
            Some(slot) => self.blocks.at_mut(slot).first_seed(pass, i),
            None => true,
        }
    }

    /// Sets the offset of `c`, the block found (or allocated and recorded) through `cache`.
    #[inline]
    fn set_in(&mut self, cache: &mut SlotCache, c: Cell, o: [i8; 3]) {
        let (k, i) = block_of(c);
        let slot = match cache.slot(&self.blocks, k) {
            Some(s) => s,
            None => {
                let s = self.blocks.slot_or_insert_with(k, DfBlock::new);
                cache.put(k, s);
                s
            }
        };
        self.blocks.at_mut(slot).site[i] = o;
        self.updated += 1;
    }

    /// Applies the map's changes (from [`OccupancyMap::take_changes`]); `map` is the map
    /// after them (a site is valid while its cell is occupied there).
    ///
    /// The waves look up each cell's 26 neighbours, their sites and whether those are
    /// still occupied: nearly all in the few blocks around the wave's front, so the
    /// lookups go through small direct-mapped caches of block slots ([`SlotCache`]), one
    /// for the field and one for the map, instead of the hash index.
    pub fn apply(&mut self, map: &OccupancyMap, changes: &[Change]) {
        self.updated = 0;
        self.pass = self.pass.wrapping_add(1).max(1);
        if self.pass == 1 {
            // 2^32 passes: forget the stamps (never in practice; kept correct).
            for &k in self.blocks.keys().to_vec().iter() {
                if let Some(b) = self.blocks.get_mut(k) {
                    b.pass = 0;
                }
            }
        }
        let nbrs = neighbours(map.dim());
        let (mut fc, mut mc) = (SlotCache::new(), SlotCache::new());
        for &(c, occupied) in changes {
            if occupied {
                if map.is_occupied_cached(&mut mc, c) {
                    self.set_in(&mut fc, c, [0, 0, 0]);
                    self.lower.push_back(c);
                }
            } else if !map.is_occupied_cached(&mut mc, c) && self.offset_in(&mut fc, c) == Some([0, 0, 0]) {
                self.set_in(&mut fc, c, NONE);
                self.raise.push_back(c);
            }
        }
        // Raise: reset every cell whose site is no longer occupied; the valid sites at the
        // wave's edge re-seed the lower wave, each cell once (a cell at the edge borders
        // many reset cells: queued from each, the lower wave would hand its site on a
        // dozen times over).
        while let Some(c) = self.raise.pop_front() {
            for d in &nbrs {
                let n = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
                let Some(o) = self.offset_in(&mut fc, n) else { continue };
                let s = [n[0] + o[0] as i32, n[1] + o[1] as i32, n[2] + o[2] as i32];
                if map.is_occupied_cached(&mut mc, s) {
                    if self.first_seed_in(&mut fc, n) {
                        self.lower.push_back(n);
                    }
                } else {
                    self.set_in(&mut fc, n, NONE);
                    self.raise.push_back(n);
                }
            }
        }
        // Lower: hand each cell's site to the neighbours it is nearer to.
        let cap2 = self.max_cells * self.max_cells;
        while let Some(c) = self.lower.pop_front() {
            let Some(co) = self.offset_in(&mut fc, c) else { continue };
            let s = [c[0] + co[0] as i32, c[1] + co[1] as i32, c[2] + co[2] as i32];
            if !map.is_occupied_cached(&mut mc, s) {
                continue;
            }
            for d in &nbrs {
                let n = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
                let o = [s[0] - n[0], s[1] - n[1], s[2] - n[2]];
                let dd = o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
                if dd > cap2 {
                    continue;
                }
                let better = match self.offset_in(&mut fc, n) {
                    None => true,
                    Some(cur) => {
                        let cd = d2(cur);
                        dd < cd
                            || (dd == cd
                                && !map.is_occupied_cached(
                                    &mut mc,
                                    [n[0] + cur[0] as i32, n[1] + cur[1] as i32, n[2] + cur[2] as i32],
                                ))
                    }
                };
                if better {
                    self.set_in(&mut fc, n, [o[0] as i8, o[1] as i8, o[2] as i8]);
                    self.lower.push_back(n);
                }
            }
        }
    }

    /// Drops the blocks that hold no site (after a map eviction emptied them).
    pub fn drop_empty_blocks(&mut self) {
        let empty: Vec<u64> = self
            .blocks
            .keys()
            .iter()
            .copied()
            .filter(|&k| self.blocks.get(k).is_some_and(|b| b.site.iter().all(|&s| s == NONE)))
            .collect();
        for k in empty {
            self.blocks.remove(k);
        }
    }
}

/// The 26 (3D) or 8 (2D) neighbour offsets.
fn neighbours(dim: usize) -> Vec<Cell> {
    let zs: &[i32] = if dim == 2 { &[0] } else { &[-1, 0, 1] };
    let mut v = vec![];
    for &z in zs {
        for y in -1..=1 {
            for x in -1..=1 {
                if [x, y, z] != [0, 0, 0] {
                    v.push([x, y, z]);
                }
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::P3;
    use crate::session::map::MapParams;

    /// The nearest occupied cell by brute force, squared, capped.
    fn brute(occ: &[Cell], c: Cell, cap: i32) -> Option<i32> {
        occ.iter().map(|s| (0..3).map(|k| (s[k] - c[k]) * (s[k] - c[k])).sum::<i32>()).filter(|&d| d <= cap * cap).min()
    }

    fn check(m: &OccupancyMap, df: &DistanceField) -> (usize, usize) {
        let occ = m.occupied_cells();
        let cap = df.max_cells();
        let (mut n, mut off) = (0, 0);
        for x in 0..24 {
            for y in 0..24 {
                for z in 0..12 {
                    let c = [x, y, z];
                    let (want, got) = (brute(&occ, c, cap), df.distance2_cells(c));
                    n += 1;
                    if want != got {
                        off += 1;
                        // Site propagation may miss the nearest site by a little, never more.
                        let (w, g) = (
                            want.map_or(cap as f64, |v| (v as f64).sqrt()),
                            got.map_or(cap as f64, |v| (v as f64).sqrt()),
                        );
                        assert!(g >= w - 1e-9 && g - w < 0.5, "{c:?}: field {got:?}, brute force {want:?}");
                    }
                }
            }
        }
        (n, off)
    }

    /// Random scans into a map, then a moved obstacle cleared: after every update the
    /// field agrees with a brute force search over the occupied cells.
    #[test]
    fn the_field_matches_brute_force_through_inserts_and_clearing() {
        let mut m = OccupancyMap::new(3, [0.0; 3], [24.0, 24.0, 12.0], MapParams::default());
        let mut df = DistanceField::new(5);
        let mut rng = 99u64;
        let mut r = |s: f64| {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64 * s
        };
        let (mut mismatched, mut total, mut cleared) = (0, 0, 0);
        for round in 0..8 {
            let o = [r(24.0), r(24.0), r(12.0)];
            let pts: Vec<P3> = if round < 4 {
                (0..60).map(|_| [r(24.0), r(24.0), r(12.0)]).collect()
            } else {
                // Rays through half of what is occupied, with no return: three scans clear it.
                let occ = m.occupied_cells();
                occ.iter()
                    .step_by(2)
                    .map(|c| {
                        let q = m.center(*c);
                        [o[0] + (q[0] - o[0]) * 50.0, o[1] + (q[1] - o[1]) * 50.0, o[2] + (q[2] - o[2]) * 50.0]
                    })
                    .collect()
            };
            for _ in 0..(if round < 4 { 1 } else { 3 }) {
                m.insert_points(&pts, o, 40.0).unwrap();
            }
            let ch = m.take_changes();
            cleared += ch.iter().filter(|c| !c.1).count();
            df.apply(&m, &ch);
            let (n, off) = check(&m, &df);
            total += n;
            mismatched += off;
        }
        assert!(cleared > 20, "only {cleared} cells cleared");
        assert!(mismatched * 1000 <= total, "{mismatched} of {total} cells off");
    }

    #[test]
    fn clearing_the_only_obstacle_empties_the_field() {
        let mut m = OccupancyMap::new(3, [0.0; 3], [20.0; 3], MapParams::default());
        let mut df = DistanceField::new(4);
        m.insert_points(&[[10.5, 10.5, 10.5]], [2.5, 10.5, 10.5], 15.0).unwrap();
        let ch = m.take_changes();
        df.apply(&m, &ch);
        assert!(df.distance_cells([12, 12, 12]).is_some());
        for _ in 0..3 {
            m.insert_points(&[[18.5, 10.5, 10.5]], [2.5, 10.5, 10.5], 17.0).unwrap();
        }
        let ch = m.take_changes();
        df.apply(&m, &ch);
        assert!(df.distance_cells([12, 12, 12]).is_none());
        assert_eq!(df.distance_cells([17, 10, 10]), Some(1.0));
        df.drop_empty_blocks();
    }
}
