//! The sparse store under the session's map and distance field: fixed-size blocks of
//! 8 x 8 x 8 cells, allocated on first write and found through a hash of the block's
//! coordinates, so memory follows what was seen, not the size of the world (voxblox's
//! and nvblox's hashed blocks). Cell coordinates are `i32` triples on the map's lattice.
//!
//! ```
//! use skyroute_core::session::blocks::{BlockStore, block_of, BLOCK_CELLS};
//! let mut s: BlockStore<[u8; BLOCK_CELLS]> = BlockStore::new();
//! let (key, i) = block_of([9, -1, 0]);
//! s.get_or_insert_with(key, || [0; BLOCK_CELLS])[i] = 7;
//! assert_eq!(s.get(key).unwrap()[i], 7);
//! assert_eq!(s.len(), 1);
//! ```

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Cells per block edge (a power of two).
pub const BLOCK_EDGE: i32 = 8;
/// log2 of [`BLOCK_EDGE`].
const BLOCK_SHIFT: i32 = 3;
/// Cells per block.
pub const BLOCK_CELLS: usize = (BLOCK_EDGE * BLOCK_EDGE * BLOCK_EDGE) as usize;

/// A cell on the map's lattice.
pub type Cell = [i32; 3];

/// The block holding `c` (its packed key) and the cell's index inside the block.
#[inline]
pub fn block_of(c: Cell) -> (u64, usize) {
    let m = BLOCK_EDGE - 1;
    let key = pack([c[0] >> BLOCK_SHIFT, c[1] >> BLOCK_SHIFT, c[2] >> BLOCK_SHIFT]);
    let i = (c[0] & m) | ((c[1] & m) << BLOCK_SHIFT) | ((c[2] & m) << (2 * BLOCK_SHIFT));
    (key, i as usize)
}

/// The first cell of the block `key` and the cell at index `i` of it.
#[inline]
pub fn cell_of(key: u64, i: usize) -> Cell {
    let b = unpack(key);
    let i = i as i32;
    let m = BLOCK_EDGE - 1;
    [
        (b[0] << BLOCK_SHIFT) | (i & m),
        (b[1] << BLOCK_SHIFT) | ((i >> BLOCK_SHIFT) & m),
        (b[2] << BLOCK_SHIFT) | ((i >> (2 * BLOCK_SHIFT)) & m),
    ]
}

/// Block coordinates (each within +-2^20) packed into one key.
#[inline]
fn pack(b: [i32; 3]) -> u64 {
    const OFF: i64 = 1 << 20;
    let f = |x: i32| ((x as i64 + OFF) as u64) & 0x1F_FFFF;
    (f(b[0]) << 42) | (f(b[1]) << 21) | f(b[2])
}

/// The inverse of `pack`.
#[inline]
pub fn unpack(k: u64) -> [i32; 3] {
    const OFF: i64 = 1 << 20;
    let f = |x: u64| ((x & 0x1F_FFFF) as i64 - OFF) as i32;
    [f(k >> 42), f(k >> 21), f(k)]
}

/// A multiplicative hash of the packed key (the keys are already well spread; one
/// multiply mixes the high bits down, as rustc's FxHash does).
#[derive(Default, Clone, Copy)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ b as u64).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }
    #[inline]
    fn write_u64(&mut self, k: u64) {
        self.0 = (k ^ (k >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// Blocks of `T` by key, with the block index of the last lookup remembered (a ray or a
/// search visits the same block many times in a row).
#[derive(Debug, Clone)]
pub struct BlockStore<T> {
    index: HashMap<u64, u32, BuildHasherDefault<KeyHasher>>,
    keys: Vec<u64>,
    blocks: Vec<Box<T>>,
}

impl<T> Default for BlockStore<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T> BlockStore<T> {
    /// An empty store.
    pub fn new() -> Self {
        BlockStore { index: HashMap::default(), keys: Vec::new(), blocks: Vec::new() }
    }

    /// Number of blocks.
    pub fn len(&self) -> usize {
        self.blocks.len()
    }

    /// True when no block is allocated.
    pub fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    /// The block `key`, if allocated.
    #[inline]
    pub fn get(&self, key: u64) -> Option<&T> {
        self.index.get(&key).map(|&i| &*self.blocks[i as usize])
    }

    /// The block `key`, mutably, if allocated.
    #[inline]
    pub fn get_mut(&mut self, key: u64) -> Option<&mut T> {
        match self.index.get(&key) {
            Some(&i) => Some(&mut *self.blocks[i as usize]),
            None => None,
        }
    }

    /// The slot of block `key`, allocating it with `make` when absent; the slot stays
    /// valid until a block is removed.
    #[inline]
    pub fn slot_or_insert_with(&mut self, key: u64, make: impl FnOnce() -> T) -> u32 {
        if let Some(&i) = self.index.get(&key) {
            return i;
        }
        let i = self.blocks.len() as u32;
        self.blocks.push(Box::new(make()));
        self.keys.push(key);
        self.index.insert(key, i);
        i
    }

    /// The slot of block `key`, if allocated.
    #[inline]
    pub fn slot(&self, key: u64) -> Option<u32> {
        self.index.get(&key).copied()
    }

    /// The block in `slot` (from [`BlockStore::slot_or_insert_with`]).
    #[inline]
    pub fn at(&self, slot: u32) -> &T {
        &self.blocks[slot as usize]
    }

    /// The block in `slot`, mutably.
    #[inline]
    pub fn at_mut(&mut self, slot: u32) -> &mut T {
        &mut self.blocks[slot as usize]
    }

    /// The block `key`, allocating it with `make` when absent.
    #[inline]
    pub fn get_or_insert_with(&mut self, key: u64, make: impl FnOnce() -> T) -> &mut T {
        let i = self.slot_or_insert_with(key, make);
        &mut self.blocks[i as usize]
    }

    /// The keys of every block, in no order.
    pub fn keys(&self) -> &[u64] {
        &self.keys
    }

    /// Removes block `key` (the last block moves into its slot); returns it.
    pub fn remove(&mut self, key: u64) -> Option<Box<T>> {
        let i = self.index.remove(&key)? as usize;
        let b = self.blocks.swap_remove(i);
        self.keys.swap_remove(i);
        if i < self.keys.len() {
            self.index.insert(self.keys[i], i as u32);
        }
        Some(b)
    }
}

/// Entries of a [`SlotCache`] (a power of two).
const CACHE_ENTRIES: usize = 64;

/// A small direct-mapped cache of block slots in front of a [`BlockStore`]'s hash index,
/// for a pass that looks up the blocks around a few cells again and again (the distance
/// field's waves look up 26 neighbours and their sites per cell, nearly all in the one or
/// two blocks of the cell). An entry holds a block key and its slot, or that the block is
/// absent. The cache is only valid while the store's slots are: make a new one after a
/// block is removed, and tell it of every block the pass inserts ([`SlotCache::put`]).
#[derive(Debug, Clone)]
pub struct SlotCache {
    keys: [u64; CACHE_ENTRIES],
    slots: [u32; CACHE_ENTRIES],
}

/// The slot recorded for an absent block.
const ABSENT: u32 = u32::MAX;

impl Default for SlotCache {
    fn default() -> Self {
        Self::new()
    }
}

impl SlotCache {
    /// An empty cache.
    pub fn new() -> Self {
        // No packed key is u64::MAX (keys use 63 bits).
        SlotCache { keys: [u64::MAX; CACHE_ENTRIES], slots: [ABSENT; CACHE_ENTRIES] }
    }

    #[inline]
    fn entry(key: u64) -> usize {
        // Neighbouring blocks differ in the low bits of one of the three 21-bit fields:
        // folding them together keeps the blocks around a cell in distinct entries.
        ((key ^ (key >> 19) ^ (key >> 40)).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 58) as usize
    }

    /// The slot of block `key` in `store` (`None`: absent), through the cache.
    #[inline]
    pub fn slot<T>(&mut self, store: &BlockStore<T>, key: u64) -> Option<u32> {
        let e = Self::entry(key);
        if self.keys[e] != key {
            self.keys[e] = key;
            self.slots[e] = store.slot(key).unwrap_or(ABSENT);
        }
        let s = self.slots[e];
        (s != ABSENT).then_some(s)
    }

    /// Records that block `key` is in `slot` (after the pass inserted it).
    #[inline]
    pub fn put(&mut self, key: u64, slot: u32) {
        let e = Self::entry(key);
        self.keys[e] = key;
        self.slots[e] = slot;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_round_trip_through_blocks_including_negative_coordinates() {
        for c in [[0, 0, 0], [7, 8, 9], [-1, -8, -9], [1000, -2000, 30], [-65536, 65535, 3]] {
            let (k, i) = block_of(c);
            assert_eq!(cell_of(k, i), c);
        }
    }

    #[test]
    fn remove_keeps_the_other_blocks_reachable() {
        let mut s: BlockStore<u32> = BlockStore::new();
        for x in 0..10 {
            *s.get_or_insert_with(block_of([x * 8, 0, 0]).0, || 0) = x as u32;
        }
        s.remove(block_of([0, 0, 0]).0);
        s.remove(block_of([40, 0, 0]).0);
        assert_eq!(s.len(), 8);
        for x in [1, 2, 3, 4, 6, 7, 8, 9] {
            assert_eq!(*s.get(block_of([x * 8, 0, 0]).0).unwrap(), x as u32);
        }
        assert!(s.get(block_of([0, 0, 0]).0).is_none());
    }

    #[test]
    fn the_slot_cache_answers_as_the_store_does() {
        let mut s: BlockStore<u32> = BlockStore::new();
        let mut cache = SlotCache::new();
        let keys: Vec<u64> = (-3..3).flat_map(|x| (-3..3).map(move |y| block_of([x * 8, y * 8, 5]).0)).collect();
        for (n, &k) in keys.iter().enumerate() {
            if n % 3 == 0 {
                let slot = s.slot_or_insert_with(k, || n as u32);
                cache.put(k, slot);
            }
        }
        for _ in 0..2 {
            for &k in &keys {
                assert_eq!(cache.slot(&s, k), s.slot(k));
            }
        }
    }
}
