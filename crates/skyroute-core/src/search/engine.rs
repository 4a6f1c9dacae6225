//! The one A* engine (style.md, principles 4 and 8): written once, generic over a
//! [`Graph`] (successors, heuristic, goal test), with flat per-node buffers that are
//! reused across queries (a generation stamp marks what belongs to the current query, so
//! nothing is cleared between searches), a 4-ary heap with lazy deletion, ties broken
//! towards the larger `g`, an expansion budget and a deadline.
//!
//! A node is *expanded* when it is taken from the open list and its successors are
//! generated; the goal's own pop is not an expansion. `max_expansions = N` allows at most
//! `N` expansions. Closed nodes are never reopened (with the default weight 1 and the
//! consistent heuristics used here, none would need to be).

use super::graph::{Graph, NO_PARENT};
use super::links::best_visible_link;
use crate::error::{Error, Result};
use crate::termination::Deadline;

/// How a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchStatus {
    /// A goal was reached; the path ends at it.
    Found,
    /// The open list ran empty: no goal is reachable.
    NoPath,
    /// `max_expansions` was reached first.
    Budget,
    /// The deadline passed first.
    Deadline,
}

impl SearchStatus {
    /// The status's name.
    pub fn as_str(&self) -> &'static str {
        match self {
            SearchStatus::Found => "found",
            SearchStatus::NoPath => "no_path",
            SearchStatus::Budget => "budget",
            SearchStatus::Deadline => "deadline",
        }
    }
}

/// Weight and budgets of one search.
#[derive(Debug, Clone, Copy)]
pub struct SearchLimits {
    /// `f = g + heuristic_weight * h`; must be finite and >= 1 (1: optimal).
    pub heuristic_weight: f64,
    /// At most this many expansions (`None`: unlimited).
    pub max_expansions: Option<u64>,
    /// Checked every 16 expansions.
    pub deadline: Deadline,
}

impl Default for SearchLimits {
    fn default() -> Self {
        SearchLimits { heuristic_weight: 1.0, max_expansions: None, deadline: Deadline::from_secs(None) }
    }
}

/// The answer of one search.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// How the search ended.
    pub status: SearchStatus,
    /// Found: start to goal. Otherwise the partial path from the start to the expanded
    /// node with the smallest heuristic (the nearest to the goal by the estimate).
    pub path: Vec<u32>,
    /// `g` of the path's last node.
    pub cost: f64,
    /// Nodes expanded.
    pub expansions: u64,
}

/// The low mantissa bits of `f` dropped from the heap key: `f` values that differ only by
/// rounding noise (the same lattice length summed in a different order) must tie, so that
/// the larger-`g` tie-break keeps an open-space search on its path instead of expanding
/// every node whose `f` happens to round a few ulps lower. 16 bits = a relative bucket of
/// 2^-36 (1.5e-11): the returned path's cost is within that of the optimum.
const F_DROP_BITS: u32 = 16;
/// Bits of the tie-break below `f` in a key.
const TIE_BITS: u32 = F_DROP_BITS + 1;
const TIE_MAX: u64 = (1 << TIE_BITS) - 1;

/// An open-list entry: a `u64` key, popped smallest first, and its node. The key is `f`'s
/// bits without the sign (for finite `f >= 0` the bit order is the numeric order) less
/// its low [`F_DROP_BITS`] mantissa bits, then the tie-break in the [`TIE_BITS`] freed:
/// the weighted heuristic `f - g` in steps of the start's `f / 2^17` (a per-query scale,
/// so no division per entry; larger values saturate), so that of two entries with the
/// same `f` the one with the larger `g` (the one further along) comes first.
#[derive(Debug, Clone, Copy)]
struct Entry {
    key: u64,
    node: u32,
}

#[inline]
fn entry(f: f64, g: f64, node: u32, tie_scale: f64) -> Entry {
    // `as u64` saturates: a negative rounding residue is 0, a large value TIE_MAX or more.
    let tie = (((f - g) * tie_scale) as u64).min(TIE_MAX);
    Entry { key: ((f.to_bits() << 1) & !TIE_MAX) | tie, node }
}

impl Entry {
    /// `f`, less the dropped bits.
    #[inline]
    fn f(&self) -> f64 {
        f64::from_bits((self.key & !TIE_MAX) >> 1)
    }
}

/// A 4-ary min-heap of entries laid out in cache-line groups (LaMarca and Ladner, "The
/// influence of caches on the performance of heaps", 1996): a node's four children are
/// one 64-byte [`Group`] (their keys, then their nodes), so a level of a sift touches
/// one cache line, and their minimum is found without a branch on the data. The root is
/// logical index 3 (slots 0..2 of the first group are unused), the children of `i` are
/// `4i - 8 .. 4i - 5`, its parent `i / 4 + 2`; free slots hold the key `u64::MAX`, which
/// no entry has, so every group compares all four.
#[derive(Debug, Default)]
struct MinHeap {
    groups: Vec<Group>,
    len: usize,
}

/// Four heap slots, one cache line.
#[derive(Debug, Clone, Copy)]
#[repr(align(64))]
struct Group {
    keys: [u64; 4],
    nodes: [u32; 4],
}

const EMPTY: Group = Group { keys: [u64::MAX; 4], nodes: [0; 4] };
const ROOT: usize = 3;

/// The smallest of four keys and its slot, without a branch on the data.
#[inline(always)]
fn min4(a: &[u64; 4]) -> (u64, usize) {
    let (m01, i01) = if a[1] < a[0] { (a[1], 1) } else { (a[0], 0) };
    let (m23, i23) = if a[3] < a[2] { (a[3], 3) } else { (a[2], 2) };
    if m23 < m01 {
        (m23, i23)
    } else {
        (m01, i01)
    }
}

impl Group {
    #[inline(always)]
    fn get(&self, slot: usize) -> Entry {
        Entry { key: self.keys[slot & 3], node: self.nodes[slot & 3] }
    }

    #[inline(always)]
    fn set(&mut self, slot: usize, e: Entry) {
        self.keys[slot & 3] = e.key;
        self.nodes[slot & 3] = e.node;
    }
}

impl MinHeap {
    fn clear(&mut self) {
        self.groups.clear();
        self.len = 0;
    }

    #[inline]
    fn push(&mut self, x: Entry) {
        let mut i = ROOT + self.len;
        self.len += 1;
        if i >> 2 >= self.groups.len() {
            self.groups.push(EMPTY);
        }
        let groups = &mut self.groups[..];
        while i > ROOT {
            let p = (i >> 2) + 2;
            let pv = groups[p >> 2].get(p);
            if pv.key <= x.key {
                break;
            }
            groups[i >> 2].set(i, pv);
            i = p;
        }
        groups[i >> 2].set(i, x);
    }

    #[inline]
    fn pop(&mut self) -> Option<Entry> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        let end = ROOT + self.len;
        let g = &mut self.groups[end >> 2];
        let last = g.get(end);
        g.keys[end & 3] = u64::MAX;
        if self.len == 0 {
            return Some(last);
        }
        let top = self.groups[0].get(ROOT);
        self.sift_down(last);
        Some(top)
    }

    /// Pops the smallest entry if it is smaller than `x` (then `x` takes its place), else
    /// returns `x` itself: one sift instead of a push and a pop.
    #[inline]
    fn pop_push(&mut self, x: Entry) -> Entry {
        if self.len > 0 {
            let top = self.groups[0].get(ROOT);
            if top.key < x.key {
                self.sift_down(x);
                return top;
            }
        }
        x
    }

    /// Puts `x` at the root (overwriting it) and sifts it down.
    #[inline]
    fn sift_down(&mut self, x: Entry) {
        let last = ROOT + self.len - 1;
        let groups = &mut self.groups[..];
        let mut i = ROOT;
        while 4 * i - 8 <= last {
            let c = 4 * i - 8;
            let Some(children) = groups.get(c >> 2) else { break };
            let (key, k) = min4(&children.keys);
            if key >= x.key {
                break;
            }
            let m = Entry { key, node: children.nodes[k & 3] };
            groups[i >> 2].set(i, m);
            i = c + k;
        }
        groups[i >> 2].set(i, x);
    }
}

/// The engine's reusable buffers. One `AStar` serves any number of queries on graphs of
/// any size (it grows to the largest); nothing is cleared between queries.
///
/// ```
/// use skyroute_core::search::{AStar, Graph, SearchLimits, SearchStatus};
/// // A line 0 - 1 - 2 - ... - 9 with unit edges; goal 9.
/// struct Line;
/// impl Graph for Line {
///     fn num_nodes(&self) -> usize { 10 }
///     fn heuristic(&self, n: u32) -> f64 { (9 - n) as f64 }
///     fn is_goal(&self, n: u32) -> bool { n == 9 }
///     fn successors<F: FnMut(u32, f64)>(&self, n: u32, mut visit: F) {
///         if n > 0 { visit(n - 1, 1.0) }
///         if n < 9 { visit(n + 1, 1.0) }
///     }
/// }
/// let mut astar = AStar::new();
/// let r = astar.run(&Line, 2, &SearchLimits::default()).unwrap();
/// assert_eq!(r.status, SearchStatus::Found);
/// assert_eq!(r.path, (2..10).collect::<Vec<u32>>());
/// assert_eq!(r.cost, 7.0);
/// assert_eq!(r.expansions, 7);
/// ```
#[derive(Debug, Default)]
pub struct AStar {
    nodes: Nodes,
    generation: u32,
    heap: MinHeap,
}

/// The per-node search state, one 16-byte record per node, `[g bits, stamp << 32 |
/// parent]`: the closed test, `g` and the parent of a successor are one cache access
/// (three separate arrays cost up to three misses per successor on a 3D grid, whose
/// neighbours lie a plane apart). The stamp is `2 * generation` when the node was seen
/// in this query, `2 * generation + 1` when it is closed, anything else: untouched (then
/// `g` and the parent are stale and never read).
#[derive(Debug, Default)]
struct Nodes(Vec<[u64; 2]>);

impl Nodes {
    /// `n` zeroed records: `vec!` of zeros is a zeroed allocation, whose pages are only
    /// touched where a search goes.
    fn zeroed(n: usize) -> Self {
        Nodes(vec![[0u64; 2]; n])
    }

    fn len(&self) -> usize {
        self.0.len()
    }

    /// Grows to at least `n` records (doubling; the new ones untouched), for a lazy
    /// graph whose ids appear as the search goes ([`Graph::GROWS`]).
    #[cold]
    fn grow(&mut self, n: usize) {
        let m = n.max(2 * self.0.len()).max(1024);
        self.0.resize(m, [0u64; 2]);
    }

    /// The stamp of `i`, or 0 (untouched) beyond the records (a lazy graph's node not yet
    /// reached).
    #[inline]
    fn stamp_or_untouched(&self, i: u32) -> u32 {
        self.0.get(i as usize).map_or(0, |r| (r[1] >> 32) as u32)
    }

    #[inline(always)]
    fn stamp(&self, i: u32) -> u32 {
        (self.0[i as usize][1] >> 32) as u32
    }

    #[inline(always)]
    fn g(&self, i: u32) -> f64 {
        f64::from_bits(self.0[i as usize][0])
    }

    #[inline(always)]
    fn parent(&self, i: u32) -> u32 {
        self.0[i as usize][1] as u32
    }

    #[inline(always)]
    fn set_stamp(&mut self, i: u32, stamp: u32) {
        let r = &mut self.0[i as usize][1];
        *r = (u64::from(stamp) << 32) | (*r & 0xFFFF_FFFF);
    }

    #[inline(always)]
    fn set(&mut self, i: u32, stamp: u32, g: f64, parent: u32) {
        self.0[i as usize] = [g.to_bits(), (u64::from(stamp) << 32) | u64::from(parent)];
    }
}

impl AStar {
    /// Empty buffers; they grow to the largest graph searched.
    pub fn new() -> Self {
        Self::default()
    }

    /// Buffers for graphs of `n` nodes, allocated zeroed: pages are only touched where a
    /// search goes (see [`GridSearch::for_map`](crate::search::GridSearch::for_map)), so a one-off search on a large graph
    /// does not pay for initialising every node.
    pub fn with_nodes(n: usize) -> Self {
        AStar { nodes: Nodes::zeroed(n), generation: 0, heap: MinHeap::default() }
    }

    /// Starts a query over `n` nodes: grows the buffers and bumps the generation.
    fn begin(&mut self, n: usize) -> (u32, u32) {
        if self.nodes.len() == 0 && n > 0 {
            // Zeroed, as `with_nodes`: a first search on a large graph (the hybrid's known
            // grid of 16e6 nodes) does not write 256 MB before its first deadline check.
            self.nodes = Nodes::zeroed(n);
        } else if self.nodes.len() < n {
            self.nodes.0.resize(n, [0; 2]);
        }
        self.heap.clear();
        if self.generation >= (u32::MAX >> 1) - 1 {
            // Stamps would wrap: forget every old stamp once.
            self.nodes.0.iter_mut().for_each(|r| r[1] &= 0xFFFF_FFFF);
            self.generation = 0;
        }
        self.generation += 1;
        (2 * self.generation, 2 * self.generation + 1)
    }

    /// Searches `graph` from `start`. Errors: `start` not a node of the graph, a
    /// heuristic weight that is not finite or below 1.
    pub fn run<G: Graph>(&mut self, graph: &G, start: u32, limits: &SearchLimits) -> Result<SearchResult> {
        let w = limits.heuristic_weight;
        if !(w.is_finite() && w >= 1.0) {
            return Err(Error::invalid("heuristic_weight", w, "must be a finite number >= 1"));
        }
        let n = graph.num_nodes();
        if n >= NO_PARENT as usize {
            return Err(Error::invalid("graph.num_nodes", n, format!("must be below {NO_PARENT}")));
        }
        if start as usize >= n {
            return Err(Error::invalid("start", start, format!("is not a node of a graph of {n} nodes")));
        }
        let (open, closed) = self.begin(n);
        let (nodes, heap) = (&mut self.nodes, &mut self.heap);
        nodes.set(start, open, 0.0, NO_PARENT);
        let h0 = graph.heuristic(start);
        let f0 = w * h0;
        let tie_scale = if f0 > 0.0 { TIE_MAX as f64 / f0 } else { 0.0 };
        heap.push(entry(f0, 0.0, start, tie_scale));
        // The expanded node with the smallest weighted heuristic `f - g` (the same node as
        // the smallest `h`: `w` is one constant), for a partial path.
        let mut best = (w * h0, start);
        let mut expansions = 0u64;
        let max_exp = limits.max_expansions.unwrap_or(u64::MAX);
        let mut status = SearchStatus::NoPath;
        let mut last = start;
        // The best new entry of the last expansion is held out of the heap: when it is
        // still the smallest (a search running straight along its path), it is expanded
        // next without a push and a pop.
        let mut held: Option<Entry> = None;
        loop {
            let e = match held.take() {
                Some(h) => heap.pop_push(h),
                None => match heap.pop() {
                    Some(e) => e,
                    None => break,
                },
            };
            let (f, node) = (e.f(), e.node);
            if nodes.stamp(node) == closed {
                // A stale entry: a node's first pop is its best one (its `h` is fixed, so
                // the smallest `f` is the smallest `g`, the one in its slot).
                continue;
            }
            if G::ANY_ANGLE {
                // Verified before the goal test too: the goal's link is assumed like any.
                let p = nodes.parent(node);
                if p != NO_PARENT && !graph.visible(p, node) {
                    // The assumed link is blocked: take the best expanded neighbour whose
                    // link is visible.
                    match best_visible_link(graph, node, |nb| {
                        (nodes.stamp_or_untouched(nb) == closed).then(|| nodes.g(nb))
                    }) {
                        Some((g, nb)) => nodes.set(node, open, g, nb),
                        None => {
                            // Unseen again: a later expansion may reach it by another link.
                            nodes.set_stamp(node, 0);
                            continue;
                        }
                    }
                }
            }
            if graph.is_goal(node) {
                status = SearchStatus::Found;
                last = node;
                break;
            }
            if expansions >= max_exp {
                status = SearchStatus::Budget;
                break;
            }
            // Every 16 expansions: one of Theta* with verified links can take 20-60 us
            // (128 of them were up to 7.6 ms); a clock read is ~25 ns.
            if expansions & 15 == 0 && limits.deadline.passed() {
                status = SearchStatus::Deadline;
                break;
            }
            expansions += 1;
            nodes.set_stamp(node, closed);
            let g = nodes.g(node);
            let hn = f - g;
            if hn < best.0 {
                best = (hn, node);
            }
            let grand = if G::ANY_ANGLE { nodes.parent(node) } else { NO_PARENT };
            let from_parent = if G::USES_PARENT { nodes.parent(node) } else { NO_PARENT };
            graph.successors_hinted(node, from_parent, |succ, c, hint| {
                if G::GROWS && succ as usize >= nodes.len() {
                    nodes.grow(succ as usize + 1);
                }
                // The successor's record, read once (one bounds check): its stamp and `g`.
                let rec = nodes.0[succ as usize];
                let st = (rec[1] >> 32) as u32;
                if st == closed {
                    return;
                }
                let g_succ = f64::from_bits(rec[0]);
                // Lazy Theta*: assume the grandparent sees the successor; checked on expansion.
                let (from, ng) = if G::ANY_ANGLE && grand != NO_PARENT {
                    let gg = nodes.g(grand);
                    if st == open {
                        match graph.direct_cost_below(grand, succ, g_succ - gg) {
                            Some(c) => (grand, gg + c),
                            None => return,
                        }
                    } else {
                        (grand, gg + graph.direct_cost(grand, succ))
                    }
                } else {
                    (node, g + c)
                };
                if st == open && ng >= g_succ {
                    return;
                }
                nodes.set(succ, open, ng, from);
                let k = entry(ng + w * graph.heuristic_hinted(succ, hint), ng, succ, tie_scale);
                match held {
                    Some(h) if h.key <= k.key => heap.push(k),
                    Some(h) => {
                        heap.push(h);
                        held = Some(k);
                    }
                    None => held = Some(k),
                }
            });
        }
        if status != SearchStatus::Found {
            last = best.1;
        }
        // Walk the parents back; a path has at most `expansions + 1` nodes.
        let mut path = Vec::new();
        let mut cur = last;
        for _ in 0..=expansions + 1 {
            path.push(cur);
            let p = nodes.parent(cur);
            if p == NO_PARENT {
                break;
            }
            cur = p;
        }
        path.reverse();
        Ok(SearchResult { status, path, cost: nodes.g(last), expansions })
    }
}
