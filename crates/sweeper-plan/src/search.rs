//! Search state shared by the A* core and jump point search: fixed-point
//! costs, per-cell nodes stamped with a query generation (so buffers sized
//! once per grid are never cleared between queries), and the tie stack.
//!
//! Path costs are fixed-point integers (2³² per cell; a diagonal is
//! round(√2·2³²)), so equal-cost paths compare exactly equal and ties are
//! broken deterministically.

use crate::grid::PaddedGrid;
use crate::heap::HeapEntry;
use sweeper_map::GridCell;

/// Fixed-point cost of a straight step (one cell).
pub(crate) const ONE: u64 = 1 << 32;
/// Fixed-point cost of a diagonal step: round(√2 · 2³²).
pub(crate) const DIAG: u64 = 6_074_001_000;
pub(crate) const SCALE: f64 = ONE as f64;
/// Parent of a source node.
pub(crate) const NO_PARENT: u32 = u32::MAX;

#[derive(Clone, Copy, Default)]
pub(crate) struct Node {
    pub(crate) g: u64,
    pub(crate) parent: u32,
    /// `generation << 1 | closed`.
    pub(crate) stamp: u32,
}

/// Nodes of every padded cell plus the entries tied with the key being
/// expanded (they would pop next anyway, so they skip the open list: a large
/// saving on open ground, where most successors along the optimal direction
/// tie).
#[derive(Clone, Default)]
pub(crate) struct SearchState {
    pub(crate) nodes: Vec<Node>,
    generation: u32,
    pub(crate) ties: Vec<HeapEntry>,
}

impl SearchState {
    /// Starts a query over `len` padded cells: bumps the generation and
    /// returns `generation << 1` (the stamp of an open node).
    pub(crate) fn begin(&mut self, len: usize) -> u32 {
        if self.nodes.len() != len {
            self.nodes = vec![Node::default(); len];
            self.generation = 0;
        }
        self.generation += 1;
        if self.generation >= (1 << 30) {
            self.nodes.iter_mut().for_each(|n| n.stamp = 0);
            self.generation = 1;
        }
        self.ties.clear();
        self.generation << 1
    }

    /// The current query's generation.
    pub(crate) fn generation(&self) -> u32 {
        self.generation
    }

    /// Cells from the source to padded index `t`, following parents.
    pub(crate) fn path_to(&self, grid: &PaddedGrid, t: usize) -> Vec<GridCell> {
        let mut cells = Vec::new();
        let mut n = t as u32;
        while n != NO_PARENT {
            cells.push(grid.cell_of(n as usize));
            n = self.nodes[n as usize].parent;
        }
        cells.reverse();
        cells
    }
}
