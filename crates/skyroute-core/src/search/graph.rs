//! The trait the engine searches: a [`Graph`] of `u32` node ids with successors, a
//! heuristic and a goal test, and the hooks of the two engine-level variants (successors
//! that depend on the parent, for Jump Point Search; any-angle links, for Lazy Theta*).

/// A graph the engine can search. Nodes are `u32` ids in `0..num_nodes()`.
pub trait Graph {
    /// Number of node ids; every id handed to or returned by the graph is below it.
    fn num_nodes(&self) -> usize;
    /// An admissible estimate of the remaining cost from `node` to a goal.
    fn heuristic(&self, node: u32) -> f64;
    /// True when `node` is a goal.
    fn is_goal(&self, node: u32) -> bool;
    /// Calls `visit(successor, edge_cost)` for every successor of `node`; costs are >= 0.
    fn successors<F: FnMut(u32, f64)>(&self, node: u32, visit: F);

    /// `true` when the successors depend on how a node was reached (Jump Point Search
    /// prunes by the direction of travel): the engine then reads the node's parent and
    /// calls [`Graph::successors_from`]. `false` (the default) compiles the read away.
    const USES_PARENT: bool = false;

    /// Successors of `node` reached from `parent` (`u32::MAX` for the start); called
    /// instead of [`Graph::successors`] on expansion. The default ignores the parent.
    #[inline]
    fn successors_from<F: FnMut(u32, f64)>(&self, node: u32, _parent: u32, visit: F) {
        self.successors(node, visit)
    }

    /// What the engine calls on expansion: [`Graph::successors_from`] with a hint per
    /// successor, `visit(successor, edge_cost, hint)`, that the engine hands back to
    /// [`Graph::heuristic_hinted`] when it needs the successor's heuristic (a grid passes
    /// the successor's coordinates, the node's plus the move, so that its heuristic needs
    /// no division). The default passes [`NO_HINT`].
    #[inline]
    fn successors_hinted<F: FnMut(u32, f64, u64)>(&self, node: u32, parent: u32, mut visit: F) {
        self.successors_from(node, parent, |s, c| visit(s, c, NO_HINT))
    }

    /// [`Graph::heuristic`] of `node`, given the hint its [`Graph::successors_hinted`]
    /// passed with it. The default ignores the hint.
    #[inline]
    fn heuristic_hinted(&self, node: u32, _hint: u64) -> f64 {
        self.heuristic(node)
    }

    /// Any-angle search, Lazy Theta* (Nash, Koenig and Tovey, AAAI 2010): `true` makes
    /// the engine link every successor `s` of a node `n` to `n`'s parent `p` directly,
    /// at the cost [`Graph::direct_cost`] gives, and check that link with
    /// [`Graph::visible`] only when `s` is expanded; a link that is not visible is
    /// replaced by the best visible link from an expanded neighbour (a graph whose
    /// successor edges are optimistic says so through `visible` for neighbours too);
    /// a node with no visible link is put back unseen, to be reached again from a later
    /// expansion. `false` (the default) compiles all of it away.
    const ANY_ANGLE: bool = false;

    /// `true` for a lazy graph whose node ids appear as the search goes (a sparse lattice
    /// interns a node on first sight, ids counting up from 0): `num_nodes` is then the
    /// count so far, and the engine grows its buffers when a successor's id is beyond
    /// them. `false` (the default) compiles the check away.
    const GROWS: bool = false;

    /// The cost of the straight link `from -> to` (called only when `ANY_ANGLE`).
    fn direct_cost(&self, _from: u32, _to: u32) -> f64 {
        f64::INFINITY
    }

    /// [`Graph::direct_cost`] when it is below `limit`, else `None` (a graph may skip
    /// the exact cost, e.g. a square root, when a cheap bound settles it).
    #[inline]
    fn direct_cost_below(&self, from: u32, to: u32, limit: f64) -> Option<f64> {
        let c = self.direct_cost(from, to);
        (c < limit).then_some(c)
    }

    /// True when the straight link `from -> to` is valid (line of sight; called only
    /// when `ANY_ANGLE`).
    fn visible(&self, _from: u32, _to: u32) -> bool {
        false
    }
}

/// The hint of a successor that has none ([`Graph::successors_hinted`]).
pub const NO_HINT: u64 = u64::MAX;

/// The parent of a node that has none (the start), and the largest node count plus one.
pub const NO_PARENT: u32 = u32::MAX;
