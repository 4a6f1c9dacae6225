//! Node ids interned on demand, for lazy graphs ([`super::Graph::GROWS`]): a lattice of
//! any size (a 20 km x 20 km x 300 m world at 5 m is 1e9 nodes) whose search touches a
//! few hundred thousand of them keeps ids, coordinates and per-node state only for those,
//! numbered `0, 1, 2, ...` in the order they are first seen, so the engine's buffers grow
//! with the search, not with the world.
//!
//! ```
//! use skyroute_core::search::sparse::NodeTable;
//! let mut t = NodeTable::new();
//! assert_eq!(t.intern([5, 7, 2]), (0, true));
//! assert_eq!(t.intern([6, 7, 2]), (1, true));
//! assert_eq!(t.intern([5, 7, 2]), (0, false));
//! assert_eq!(t.coord(1), [6, 7, 2]);
//! assert_eq!(t.len(), 2);
//! ```

use std::collections::hash_map::Entry;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Lattice coordinates per axis below this (x, y) fit a key; z below [`MAX_Z`].
pub const MAX_XY: u32 = 1 << 24;
/// Lattice coordinates in z below this fit a key.
pub const MAX_Z: u32 = 1 << 16;

/// A multiplicative hash of one `u64` key (the keys are packed coordinates, not chosen
/// by an adversary; SipHash would be most of an interning's cost).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    #[inline]
    fn write_u64(&mut self, x: u64) {
        // Fibonacci hashing, then the high bits folded down (hashbrown reads the top 7
        // bits for its control bytes and the low bits for the bucket).
        let h = (self.0 ^ x).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = h ^ (h >> 29);
    }
}

/// Lattice coordinates packed in one `u64` (x: 24 bits, y: 24 bits, z: 16 bits).
#[inline]
pub fn pack(c: [u32; 3]) -> u64 {
    u64::from(c[0]) | (u64::from(c[1]) << 24) | (u64::from(c[2]) << 48)
}

/// The coordinates of a packed key.
#[inline]
pub fn unpack(k: u64) -> [u32; 3] {
    [(k & 0xFF_FFFF) as u32, ((k >> 24) & 0xFF_FFFF) as u32, (k >> 48) as u32]
}

/// Interned lattice nodes: packed coordinates to dense `u32` ids and back.
#[derive(Debug, Default)]
pub struct NodeTable {
    ids: HashMap<u64, u32, BuildHasherDefault<KeyHasher>>,
    keys: Vec<u64>,
    /// A lattice small enough to index directly ([`NodeTable::with_extent`]): per node
    /// (x fastest), its id plus one, 0 when not yet interned. Empty: the hash map.
    direct: Vec<u32>,
    /// The lattice's nodes along x and y (direct indexing only).
    extent: [u64; 2],
}

/// The largest lattice [`NodeTable::with_extent`] indexes directly (4 bytes a node,
/// allocated zeroed, so the pages a search never touches are never backed: at most
/// 64 MiB of address space, a 256³ lattice).
pub const MAX_DIRECT: u64 = 1 << 24;

impl std::fmt::Debug for KeyHasher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("KeyHasher")
    }
}

impl NodeTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// A table for a lattice of `size` nodes per axis: indexed directly when it has at
    /// most [`MAX_DIRECT`] nodes (an array look-up instead of a hash probe per
    /// neighbour; the ids, in first-seen order, are those of the hash map), else hashed.
    /// Coordinates given to a directly indexed table must lie inside `size`.
    ///
    /// ```
    /// use skyroute_core::search::sparse::NodeTable;
    /// let mut t = NodeTable::with_extent([100, 100, 10]);
    /// assert_eq!(t.intern([5, 7, 2]), (0, true));
    /// assert_eq!(t.intern([5, 7, 2]), (0, false));
    /// assert_eq!(t.get([5, 7, 2]), Some(0));
    /// assert_eq!(t.get([5, 7, 3]), None);
    /// ```
    pub fn with_extent(size: [u32; 3]) -> Self {
        let n = size.iter().map(|&v| u64::from(v)).product::<u64>();
        if n == 0 || n > MAX_DIRECT {
            return Self::new();
        }
        NodeTable {
            direct: vec![0u32; n as usize],
            extent: [u64::from(size[0]), u64::from(size[1])],
            ..Self::default()
        }
    }

    #[inline]
    fn slot(&self, c: [u32; 3]) -> usize {
        (u64::from(c[0]) + self.extent[0] * (u64::from(c[1]) + self.extent[1] * u64::from(c[2]))) as usize
    }

    /// The id of lattice node `c` (x, y below [`MAX_XY`], z below [`MAX_Z`]; not
    /// checked), and whether it was new.
    #[inline]
    pub fn intern(&mut self, c: [u32; 3]) -> (u32, bool) {
        let k = pack(c);
        let next = self.keys.len() as u32;
        if !self.direct.is_empty() {
            let i = self.slot(c);
            let v = self.direct[i];
            if v != 0 {
                return (v - 1, false);
            }
            self.direct[i] = next + 1;
            self.keys.push(k);
            return (next, true);
        }
        match self.ids.entry(k) {
            Entry::Occupied(o) => (*o.get(), false),
            Entry::Vacant(v) => {
                v.insert(next);
                self.keys.push(k);
                (next, true)
            }
        }
    }

    /// The id of `c` if it has been interned.
    pub fn get(&self, c: [u32; 3]) -> Option<u32> {
        if !self.direct.is_empty() {
            return self.direct.get(self.slot(c)).and_then(|&v| v.checked_sub(1));
        }
        self.ids.get(&pack(c)).copied()
    }

    /// The coordinates of node `id`.
    #[inline]
    pub fn coord(&self, id: u32) -> [u32; 3] {
        unpack(self.keys[id as usize])
    }

    /// How many nodes are interned.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// True before the first node.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// Bytes held, about (the key vector and the map's slots).
    pub fn bytes(&self) -> usize {
        // The direct index: at least 4 bytes per id (the pages the ids touched).
        self.keys.capacity() * 8 + self.ids.capacity() * 13 + self.keys.len().min(self.direct.len()) * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_round_trips() {
        for c in [[0, 0, 0], [MAX_XY - 1, MAX_XY - 1, MAX_Z - 1], [123_456, 7, 300]] {
            assert_eq!(unpack(pack(c)), c);
        }
        let mut t = NodeTable::new();
        for i in 0..10_000u32 {
            assert_eq!(t.intern([i % 100, i / 100, i % 7]).0, i);
        }
        assert_eq!(t.get([5, 3, 305 % 7]), Some(305));
        assert_eq!(t.get([5, 300, 0]), None);
    }

    #[test]
    fn direct_index_numbers_as_the_hash_map() {
        let mut h = NodeTable::new();
        let mut d = NodeTable::with_extent([37, 41, 13]);
        assert!(!d.direct.is_empty());
        let mut x = 12345u64;
        for _ in 0..20_000 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let c = [(x >> 20) as u32 % 37, (x >> 30) as u32 % 41, (x >> 40) as u32 % 13];
            assert_eq!(h.intern(c), d.intern(c));
            assert_eq!(d.coord(d.get(c).unwrap()), c);
        }
        assert_eq!(h.len(), d.len());
        assert!(NodeTable::with_extent([1 << 12, 1 << 12, 4]).direct.is_empty());
    }
}
