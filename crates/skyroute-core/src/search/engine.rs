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
const F_KEY_MASK: u64 = !0xFFFF;

/// An open-list entry packed in one `u128`, popped smallest first: `f` (its bits,
/// truncated by [`F_KEY_MASK`]: for finite `f >= 0` the bit order is the numeric order),
/// then the larger `g` (as `f32`, inverted: only a tie-break), then the node id.
#[inline]
fn entry(f: f64, g: f64, node: u32) -> u128 {
    let tie = !(g as f32).to_bits();
    (((f.to_bits() & F_KEY_MASK) as u128) << 64) | ((tie as u128) << 32) | node as u128
}

/// A 4-ary min-heap of packed entries (shallower than a binary heap: fewer cache misses
/// per pop on the large open lists of 3D searches).
#[derive(Debug, Default)]
struct MinHeap {
    v: Vec<u128>,
}

impl MinHeap {
    fn clear(&mut self) {
        self.v.clear();
    }

    #[inline]
    fn push(&mut self, x: u128) {
        let mut i = self.v.len();
        self.v.push(x);
        while i > 0 {
            let p = (i - 1) / 4;
            let pv = self.v[p];
            if pv <= x {
                break;
            }
            self.v[i] = pv;
            i = p;
        }
        self.v[i] = x;
    }

    #[inline]
    fn pop(&mut self) -> Option<u128> {
        let last = self.v.pop()?;
        if self.v.is_empty() {
            return Some(last);
        }
        let top = self.v[0];
        self.sift_down(last);
        Some(top)
    }

    /// Pops the smallest entry if it is smaller than `x` (then `x` takes its place), else
    /// returns `x` itself: one sift instead of a push and a pop.
    #[inline]
    fn pop_push(&mut self, x: u128) -> u128 {
        match self.v.first() {
            Some(&top) if top < x => {
                self.sift_down(x);
                top
            }
            _ => x,
        }
    }

    /// Puts `x` at the root (overwriting it) and sifts it down.
    #[inline]
    fn sift_down(&mut self, x: u128) {
        let n = self.v.len();
        let mut i = 0;
        loop {
            let c = 4 * i + 1;
            if c >= n {
                break;
            }
            let end = (c + 4).min(n);
            let (mut m, mut mv) = (c, self.v[c]);
            for j in c + 1..end {
                let y = self.v[j];
                if y < mv {
                    m = j;
                    mv = y;
                }
            }
            if mv >= x {
                break;
            }
            self.v[i] = mv;
            i = m;
        }
        self.v[i] = x;
    }
}

/// Grows the per-node buffers of a lazy graph ([`Graph::GROWS`]) to at least `n` nodes,
/// doubling, the new nodes untouched.
#[cold]
fn grow(stamp: &mut Vec<u32>, g: &mut Vec<f64>, parent: &mut Vec<u32>, n: usize) {
    let m = n.max(2 * stamp.len()).max(1024);
    stamp.resize(m, 0);
    g.resize(m, 0.0);
    parent.resize(m, NO_PARENT);
}

#[inline]
fn entry_parts(e: u128) -> (f64, u32) {
    (f64::from_bits((e >> 64) as u64), e as u32)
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
    /// Per node: `2 * generation` = seen in this query, `2 * generation + 1` = closed;
    /// anything else = untouched. Read first, and small (4 bytes a node), so the common
    /// "already closed" test stays in cache; `g` and `parent` are valid when seen.
    stamp: Vec<u32>,
    g: Vec<f64>,
    parent: Vec<u32>,
    generation: u32,
    heap: MinHeap,
}

impl AStar {
    /// Empty buffers; they grow to the largest graph searched.
    pub fn new() -> Self {
        Self::default()
    }

    /// Buffers for graphs of `n` nodes, allocated zeroed: pages are only touched where a
    /// search goes (see [`GridSearch::for_map`]), so a one-off search on a large graph
    /// does not pay for initialising every node.
    pub fn with_nodes(n: usize) -> Self {
        AStar { stamp: vec![0; n], g: vec![0.0; n], parent: vec![0; n], generation: 0, heap: MinHeap::default() }
    }

    /// Starts a query over `n` nodes: grows the buffers and bumps the generation.
    fn begin(&mut self, n: usize) -> (u32, u32) {
        if self.stamp.is_empty() && n > 0 {
            // Zeroed, as `with_nodes`: a first search on a large graph (the hybrid's known
            // grid of 16e6 nodes) does not write 256 MB before its first deadline check.
            (self.stamp, self.g, self.parent) = (vec![0; n], vec![0.0; n], vec![0; n]);
        } else if self.stamp.len() < n {
            self.stamp.resize(n, 0);
            self.g.resize(n, 0.0);
            self.parent.resize(n, NO_PARENT);
        }
        self.heap.clear();
        if self.generation >= (u32::MAX >> 1) - 1 {
            // Stamps would wrap: forget every old stamp once.
            self.stamp.iter_mut().for_each(|s| *s = 0);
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
        let (stamp, gs, parent) = (&mut self.stamp, &mut self.g, &mut self.parent);
        let heap = &mut self.heap;
        stamp[start as usize] = open;
        gs[start as usize] = 0.0;
        parent[start as usize] = NO_PARENT;
        let h0 = graph.heuristic(start);
        heap.push(entry(w * h0, 0.0, start));
        let mut best = (h0, start);
        let mut expansions = 0u64;
        let max_exp = limits.max_expansions.unwrap_or(u64::MAX);
        let mut status = SearchStatus::NoPath;
        let mut last = start;
        // The best new entry of the last expansion is held out of the heap: when it is
        // still the smallest (a search running straight along its path), it is expanded
        // next without a push and a pop.
        let mut held: Option<u128> = None;
        loop {
            let e = match held.take() {
                Some(h) => heap.pop_push(h),
                None => match heap.pop() {
                    Some(e) => e,
                    None => break,
                },
            };
            let (f, node) = entry_parts(e);
            if stamp[node as usize] == closed {
                // A stale entry: a node's first pop is its best one (its `h` is fixed, so
                // the smallest `f` is the smallest `g`, the one in its slot).
                continue;
            }
            if G::ANY_ANGLE {
                // Verified before the goal test too: the goal's link is assumed like any.
                let p = parent[node as usize];
                if p != NO_PARENT && !graph.visible(p, node) {
                    // The assumed link is blocked: take the best expanded neighbour whose
                    // link is visible.
                    match best_visible_link(graph, node, |nb| {
                        (stamp.get(nb as usize) == Some(&closed)).then(|| gs[nb as usize])
                    }) {
                        Some((g, nb)) => {
                            gs[node as usize] = g;
                            parent[node as usize] = nb;
                        }
                        None => {
                            // Unseen again: a later expansion may reach it by another link.
                            stamp[node as usize] = 0;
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
            stamp[node as usize] = closed;
            let g = gs[node as usize];
            let hn = (f - g) / w;
            if hn < best.0 {
                best = (hn, node);
            }
            let grand = if G::ANY_ANGLE { parent[node as usize] } else { NO_PARENT };
            let from_parent = if G::USES_PARENT { parent[node as usize] } else { NO_PARENT };
            graph.successors_from(node, from_parent, |succ, c| {
                let i = succ as usize;
                if G::GROWS && i >= stamp.len() {
                    grow(stamp, gs, parent, i + 1);
                }
                let st = stamp[i];
                if st == closed {
                    return;
                }
                // Lazy Theta*: assume the grandparent sees the successor; checked on expansion.
                let (from, ng) = if G::ANY_ANGLE && grand != NO_PARENT {
                    let gg = gs[grand as usize];
                    if st == open {
                        match graph.direct_cost_below(grand, succ, gs[i] - gg) {
                            Some(c) => (grand, gg + c),
                            None => return,
                        }
                    } else {
                        (grand, gg + graph.direct_cost(grand, succ))
                    }
                } else {
                    (node, g + c)
                };
                if st == open && ng >= gs[i] {
                    return;
                }
                stamp[i] = open;
                gs[i] = ng;
                parent[i] = from;
                let k = entry(ng + w * graph.heuristic(succ), ng, succ);
                match held {
                    Some(h) if h <= k => heap.push(k),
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
            let p = parent[cur as usize];
            if p == NO_PARENT {
                break;
            }
            cur = p;
        }
        path.reverse();
        Ok(SearchResult { status, path, cost: gs[last as usize], expansions })
    }
}
