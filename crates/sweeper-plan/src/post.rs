//! Path post-processing: line-of-sight shortening and world paths.
//!
//! A grid path only turns in multiples of 45°. [`GridPlanner::shorten`]
//! pulls the string: it keeps a waypoint only where the straight segment
//! from the previous kept waypoint would leave passable cells. Build the
//! planner on the grid inflated by the robot's inscribed radius and the
//! shortened path keeps that clearance too.

use crate::planner::GridPlanner;
use sweeper_map::grid_algo::line_of_sight;
use sweeper_map::{GridCell, OccupancyGrid, Pose2};

impl GridPlanner {
    /// True when the segment between the centres of `a` and `b` crosses only
    /// passable cells (the supercover walk of `sweeper_map::grid_algo`):
    /// where it passes exactly through a cell corner both cells beside the
    /// corner must be passable (no corner cutting).
    pub fn line_of_sight(&self, a: GridCell, b: GridCell) -> bool {
        if !self.is_passable(a) || !self.is_passable(b) {
            return false;
        }
        let centre = |c: GridCell| (c.col as f64 + 0.5, c.row as f64 + 0.5);
        line_of_sight(centre(a), centre(b), |col, row| {
            col >= 0
                && row >= 0
                && self.is_passable(GridCell {
                    col: col as usize,
                    row: row as usize,
                })
        })
    }

    /// Shortens a path by line of sight: returns waypoints (first and last
    /// kept) such that every segment between consecutive ones passes
    /// [`Self::line_of_sight`]. Never longer than the input.
    pub fn shorten(&self, cells: &[GridCell]) -> Vec<GridCell> {
        let mut out = Vec::new();
        let Some(&first) = cells.first() else {
            return out;
        };
        out.push(first);
        let mut i = 0;
        while i + 1 < cells.len() {
            let mut j = i + 1;
            while j + 1 < cells.len() && self.line_of_sight(cells[i], cells[j + 1]) {
                j += 1;
            }
            out.push(cells[j]);
            i = j;
        }
        out
    }
}

/// Length of a polyline of cell centres, in cells.
pub fn polyline_length_cells(cells: &[GridCell]) -> f64 {
    cells
        .windows(2)
        .map(|w| {
            let dx = w[1].col as f64 - w[0].col as f64;
            let dy = w[1].row as f64 - w[0].row as f64;
            dx.hypot(dy)
        })
        .sum()
}

/// A path in world coordinates (map frame, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct WorldPath {
    /// Cell centres; each yaw points toward the next pose (the last keeps
    /// the previous heading).
    pub poses: Vec<Pose2>,
    pub length_m: f64,
}

/// Converts cells of `grid` to world poses with headings.
pub fn world_path(grid: &OccupancyGrid, cells: &[GridCell]) -> WorldPath {
    let pts: Vec<(f64, f64)> = cells.iter().map(|&c| grid.cell_center(c)).collect();
    let mut poses = Vec::with_capacity(pts.len());
    let mut length_m = 0.0;
    let mut yaw = 0.0;
    for (i, &(x, y)) in pts.iter().enumerate() {
        if let Some(&(nx, ny)) = pts.get(i + 1) {
            yaw = (ny - y).atan2(nx - x);
            length_m += (nx - x).hypot(ny - y);
        }
        poses.push(Pose2::new(x, y, yaw));
    }
    WorldPath { poses, length_m }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Algorithm, PlannerConfig};

    fn room() -> GridPlanner {
        // 10×6 room with a pillar at cols 4..6, rows 1..4.
        let (w, h) = (10, 6);
        let mask: Vec<bool> = (0..w * h)
            .map(|i| {
                let (c, r) = (i % w, i / w);
                !((4..6).contains(&c) && (1..4).contains(&r))
            })
            .collect();
        GridPlanner::new(w, h, &mask, PlannerConfig::default()).unwrap()
    }

    #[test]
    fn line_of_sight_sees_around_not_through_the_pillar() {
        let p = room();
        let c = |col, row| GridCell { col, row };
        assert!(p.line_of_sight(c(0, 0), c(9, 0)));
        assert!(!p.line_of_sight(c(0, 2), c(9, 2)));
        assert!(p.line_of_sight(c(0, 5), c(9, 4)));
        // Exactly through the pillar's corner (3,0)->(4,1)... is blocked.
        assert!(!p.line_of_sight(c(3, 0), c(5, 2)));
    }

    #[test]
    fn shortening_keeps_clear_and_never_lengthens() {
        let mut p = room();
        let a = GridCell { col: 0, row: 2 };
        let b = GridCell { col: 9, row: 2 };
        let plan = p.plan(a, b, Algorithm::default()).unwrap();
        let short = p.shorten(&plan.cells);
        assert_eq!(short.first(), Some(&a));
        assert_eq!(short.last(), Some(&b));
        assert!(short.len() < plan.cells.len());
        assert!(short.windows(2).all(|w| p.line_of_sight(w[0], w[1])));
        assert!(polyline_length_cells(&short) <= plan.length_cells + 1e-9);
    }

    #[test]
    fn world_path_has_headings_and_length() {
        let g = OccupancyGrid::new(
            4,
            4,
            0.5,
            Pose2::new(1.0, 0.0, 0.0),
            sweeper_map::CellState::Free,
        )
        .unwrap();
        let cells = [
            GridCell { col: 0, row: 0 },
            GridCell { col: 1, row: 0 },
            GridCell { col: 2, row: 1 },
        ];
        let wp = world_path(&g, &cells);
        assert_eq!(wp.poses.len(), 3);
        assert!((wp.poses[0].x - 1.25).abs() < 1e-12);
        assert!(wp.poses[0].yaw.abs() < 1e-12);
        assert!((wp.poses[1].yaw - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((wp.poses[2].yaw - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((wp.length_m - (0.5 + 0.5 * std::f64::consts::SQRT_2)).abs() < 1e-12);
    }
}
