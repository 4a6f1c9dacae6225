//! A bounded memo of a pure function of two node ids: the mission cost of a link, whose
//! threat exposure (with a masked radar, a sight line per sample) costs far more than a
//! look-up. Lazy Theta* prices the link from one grandparent to the same node once from
//! each expansion that generates the node, so most links are asked for several times in a
//! row; the memo answers the repeats.
//!
//! Direct-mapped (each pair has one slot, a newer pair takes it): fixed memory, no
//! allocation while searching, and exact, since a slot answers only for the very pair it
//! holds, with the value computed for it.
//!
//! ```
//! use skyroute_core::link_memo::LinkMemo;
//! use std::cell::Cell;
//! let memo = LinkMemo::new(10);
//! let calls = Cell::new(0);
//! let f = |a: u32, b: u32| { calls.set(calls.get() + 1); a as f64 * 0.5 + b as f64 };
//! assert_eq!(memo.get(3, 7, f), 8.5);
//! assert_eq!(memo.get(3, 7, f), 8.5); // remembered
//! assert_eq!(memo.get(7, 3, f), 6.5); // another pair
//! assert_eq!(calls.get(), 2);
//! ```

use std::cell::Cell;

/// A direct-mapped memo of `f(a, b)` for node-id pairs, `2^bits` slots (module doc).
#[derive(Debug)]
pub struct LinkMemo {
    slots: Vec<Cell<(u32, u32, f64)>>,
    shift: u32,
}

impl LinkMemo {
    /// A memo of `2^bits` slots (`bits` clamped to 4..=24), all empty.
    pub fn new(bits: u32) -> Self {
        let bits = bits.clamp(4, 24);
        LinkMemo {
            slots: (0..1usize << bits).map(|_| Cell::new((u32::MAX, u32::MAX, 0.0))).collect(),
            shift: 64 - bits,
        }
    }

    /// `f(a, b)`, computed at most once while the pair keeps its slot. The pair
    /// `(u32::MAX, u32::MAX)` is never remembered (it marks an empty slot).
    #[inline]
    pub fn get(&self, a: u32, b: u32, f: impl FnOnce(u32, u32) -> f64) -> f64 {
        let key = (u64::from(a) << 32 | u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let slot = &self.slots[(key >> self.shift) as usize];
        let (sa, sb, v) = slot.get();
        if sa == a && sb == b && !(a == u32::MAX && b == u32::MAX) {
            return v;
        }
        let v = f(a, b);
        slot.set((a, b, v));
        v
    }
}
