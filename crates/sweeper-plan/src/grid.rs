//! [`PaddedGrid`]: a planner's view of its grid — passability with a
//! one-cell blocked border (so neighbour tests need no bounds checks), the
//! allowed moves of every cell and connected-component labels. Shared by
//! the A* core ([`crate::planner`]) and jump point search ([`crate::jps`]).

use crate::config::{Connectivity, PlannerConfig};
use crate::error::PlanError;
use sweeper_map::grid_algo::{label_components, Connectivity as Adjacency};
use sweeper_map::GridCell;

// Move bits of `PaddedGrid::moves` (N = +row).
pub(crate) const E: u8 = 1;
pub(crate) const W: u8 = 2;
pub(crate) const N: u8 = 4;
pub(crate) const S: u8 = 8;
pub(crate) const NE: u8 = 16;
pub(crate) const NW: u8 = 32;
pub(crate) const SE: u8 = 64;
pub(crate) const SW: u8 = 128;

/// Largest padded cell count: indices must fit below `search::NO_PARENT`.
const MAX_CELLS: usize = u32::MAX as usize;

/// Passability, moves and components of one grid, padded by a blocked border.
#[derive(Clone, Debug)]
pub struct PaddedGrid {
    width: usize,
    height: usize,
    /// Padded width (`width + 2`).
    pw: usize,
    /// Padded passability, 1 = passable.
    pass: Vec<u8>,
    /// Padded bit set of allowed moves per cell (`E`, `W`, ... above).
    moves: Vec<u8>,
    /// Padded component labels (0 = blocked).
    labels: Vec<u32>,
}

impl PaddedGrid {
    /// A grid of `width` × `height` cells; `passable(index)` says whether
    /// cell `row * width + col` is passable. Moves follow `config`'s
    /// connectivity and corner rule.
    pub(crate) fn new(
        width: usize,
        height: usize,
        config: &PlannerConfig,
        mut passable: impl FnMut(usize) -> bool,
    ) -> Result<Self, PlanError> {
        let pw = width + 2;
        let n = pw * (height + 2);
        if n >= MAX_CELLS {
            return Err(PlanError::BadSize { width, height });
        }
        let mut pass = vec![0u8; n];
        for row in 0..height {
            for col in 0..width {
                pass[(row + 1) * pw + col + 1] = passable(row * width + col) as u8;
            }
        }
        let mut g = PaddedGrid {
            width,
            height,
            pw,
            pass,
            moves: vec![0; n],
            labels: Vec::new(),
        };
        g.compute_moves(config);
        // Every move rule here connects exactly the 4-connected regions: a
        // diagonal step always has a passable orthogonal neighbour (both
        // without corner cutting, one with it) through which the two cells
        // are also joined.
        let mask: Vec<bool> = g.pass.iter().map(|&p| p != 0).collect();
        g.labels = label_components(pw, height + 2, &mask, true, Adjacency::Four).labels;
        Ok(g)
    }

    fn compute_moves(&mut self, config: &PlannerConfig) {
        let pw = self.pw;
        let eight = config.connectivity == Connectivity::Eight;
        let diagonal_ok = |a: bool, b: bool| {
            if config.allow_corner_cutting {
                a || b
            } else {
                a && b
            }
        };
        let p = &self.pass;
        for n in pw..p.len() - pw {
            if p[n] == 0 {
                continue;
            }
            let (e, w, nn, s) = (p[n + 1] != 0, p[n - 1] != 0, p[n + pw] != 0, p[n - pw] != 0);
            let mut m = 0u8;
            for (ok, bit) in [(e, E), (w, W), (nn, N), (s, S)] {
                if ok {
                    m |= bit;
                }
            }
            if eight {
                for (a, b, d, bit) in [
                    (nn, e, n + pw + 1, NE),
                    (nn, w, n + pw - 1, NW),
                    (s, e, n - pw + 1, SE),
                    (s, w, n - pw - 1, SW),
                ] {
                    if diagonal_ok(a, b) && p[d] != 0 {
                        m |= bit;
                    }
                }
            }
            self.moves[n] = m;
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    /// Padded width (`width + 2`): the row stride of padded indices.
    #[inline]
    pub(crate) fn pw(&self) -> usize {
        self.pw
    }
    /// Padded passability (1 = passable).
    #[inline]
    pub(crate) fn pass(&self) -> &[u8] {
        &self.pass
    }
    /// Padded move bits.
    #[inline]
    pub(crate) fn moves(&self) -> &[u8] {
        &self.moves
    }
    /// Number of padded cells.
    #[inline]
    pub(crate) fn len(&self) -> usize {
        self.pass.len()
    }
    /// Padded index of a cell inside the grid.
    #[inline]
    pub(crate) fn idx(&self, c: GridCell) -> usize {
        (c.row + 1) * self.pw + c.col + 1
    }
    /// Cell of a padded index inside the grid.
    #[inline]
    pub(crate) fn cell_of(&self, i: usize) -> GridCell {
        GridCell {
            col: i % self.pw - 1,
            row: i / self.pw - 1,
        }
    }
    /// Component label of a padded index (0 = blocked).
    #[inline]
    pub(crate) fn label(&self, i: usize) -> u32 {
        self.labels[i]
    }

    /// True when the cell is inside the grid and passable.
    pub fn is_passable(&self, c: GridCell) -> bool {
        c.col < self.width && c.row < self.height && self.pass[self.idx(c)] != 0
    }

    /// Connected-component label of a passable cell (same label = mutually
    /// reachable), `None` for blocked or outside cells.
    pub fn component(&self, c: GridCell) -> Option<u32> {
        self.is_passable(c).then(|| self.labels[self.idx(c)])
    }

    /// The padded index of `c`, or why it cannot be planned from or to.
    pub(crate) fn check_cell(&self, what: &'static str, c: GridCell) -> Result<usize, PlanError> {
        if c.col >= self.width || c.row >= self.height {
            return Err(PlanError::OutOfBounds {
                what,
                col: c.col,
                row: c.row,
                width: self.width,
                height: self.height,
            });
        }
        let i = self.idx(c);
        if self.pass[i] == 0 {
            return Err(PlanError::Blocked {
                what,
                col: c.col,
                row: c.row,
            });
        }
        Ok(i)
    }
}
