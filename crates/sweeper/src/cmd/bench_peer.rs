//! The peer of `sweeper bench scen`: the `pathfinding` crate's A* on the
//! same grid and cost model. Only in builds with the `bench-peers` feature,
//! so the product binary does not depend on it.

use sweeper_map::{GridCell, OccupancyGrid};

/// Straight step cost for the peer (integer costs, as its API requires).
const PF_ONE: u64 = 1_000_000;
/// round(√2 · PF_ONE).
const PF_DIAG: u64 = 1_414_214;

/// The grid as the peer sees it.
pub struct PfGrid {
    w: i32,
    h: i32,
    free: Vec<bool>,
}

impl PfGrid {
    pub fn new(grid: &OccupancyGrid) -> Self {
        PfGrid {
            w: grid.width() as i32,
            h: grid.height() as i32,
            free: grid
                .cells()
                .iter()
                .map(|&c| c == sweeper_map::CellState::Free)
                .collect(),
        }
    }

    #[inline]
    fn ok(&self, x: i32, y: i32) -> bool {
        x >= 0 && y >= 0 && x < self.w && y < self.h && self.free[(y * self.w + x) as usize]
    }

    /// One query through `pathfinding::directed::astar::astar` with the same
    /// cost model (8-connected, no corner cutting, octile heuristic, integer
    /// costs, successors as an allocation-free iterator). Returns the length
    /// in cells (from the path's moves, NaN if none) and the number of
    /// successor calls (its expansions).
    pub fn astar(&self, a: GridCell, b: GridCell) -> (f64, u64) {
        let start = (a.col as i32, a.row as i32);
        let goal = (b.col as i32, b.row as i32);
        let mut expanded = 0u64;
        let r = pathfinding::directed::astar::astar(
            &start,
            |&(x, y)| {
                expanded += 1;
                sweeper_map::MOVES_8.iter().filter_map(move |&(dx, dy)| {
                    let (nx, ny) = (x + dx, y + dy);
                    if !self.ok(nx, ny) {
                        return None;
                    }
                    if dx != 0 && dy != 0 {
                        (self.ok(x + dx, y) && self.ok(x, y + dy)).then_some(((nx, ny), PF_DIAG))
                    } else {
                        Some(((nx, ny), PF_ONE))
                    }
                })
            },
            |&(x, y)| {
                let (dx, dy) = (
                    (x - goal.0).unsigned_abs() as u64,
                    (y - goal.1).unsigned_abs() as u64,
                );
                let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
                (hi - lo) * PF_ONE + lo * PF_DIAG
            },
            |&p| p == goal,
        );
        let len = match r {
            Some((path, _)) => path
                .windows(2)
                .map(|s| {
                    if s[0].0 != s[1].0 && s[0].1 != s[1].1 {
                        std::f64::consts::SQRT_2
                    } else {
                        1.0
                    }
                })
                .sum(),
            None => f64::NAN,
        };
        (len, expanded)
    }
}
