//! The occupancy grid every stage shares.
//!
//! # Cell convention (stated once, used everywhere)
//!
//! A grid is `width` × `height` square cells of `resolution_m` metres.
//! [`GridCell`] `{ col, row }` counts as ROS does: cell (0, 0) is the cell at
//! the map `origin`, rows grow along the map's +y axis, and the flat index is
//! `row * width + col`. `origin` is the pose of the *outer corner* of cell
//! (0, 0) — the lower-left corner of the image — exactly as map_server's
//! `origin: [x, y, yaw]`.
//!
//! Images are stored the other way up: [`Pixel`] `{ col, row }` has row 0 at
//! the *top* of the picture (as PGM/PNG files, the thesis and Moving AI count
//! them). `pixel.row = height − 1 − cell.row`; columns agree. Only file readers,
//! writers and pictures should need pixels.

use crate::pose::Pose2;
use serde::{Deserialize, Serialize};

/// What a cell holds, as ROS's trinary map does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum CellState {
    Free = 0,
    Occupied = 1,
    Unknown = 2,
}

/// A cell in grid coordinates: row 0 at the map origin (bottom of the image).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct GridCell {
    pub col: usize,
    pub row: usize,
}

/// A cell in image coordinates: row 0 at the top of the picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Pixel {
    pub col: usize,
    pub row: usize,
}

/// Cell counts by state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CellCounts {
    pub free: usize,
    pub occupied: usize,
    pub unknown: usize,
}

/// Why a grid could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GridError {
    #[error("resolution must be a positive number of metres per cell, got {0}")]
    BadResolution(f64),
    #[error("grid of {width}×{height} cells has no cells or is too large")]
    BadSize { width: usize, height: usize },
    #[error("expected {expected} cell values for the grid, got {got}")]
    WrongCellCount { expected: usize, got: usize },
    #[error("origin must be finite, got [{x}, {y}, {yaw}]")]
    BadOrigin { x: f64, y: f64, yaw: f64 },
}

/// Cells larger than this are refused (a 46 341² grid; far beyond any building).
pub const MAX_CELLS: usize = 1 << 31;

/// The eight moves between grid cells as (Δcol, Δrow): east, west, north,
/// south (north = +row), then NE, NW, SE, SW. Planners, coverage and
/// benchmarks use this one order (the jump tables' slots follow it).
pub const MOVES_8: [(i32, i32); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
    (-1, -1),
];

/// A 2D occupancy grid: trinary cell states, plus an optional occupancy
/// probability layer (p(occupied) per cell, NaN where unknown) that SLAM
/// fills and map_server's `scale` mode keeps.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution_m: f64,
    origin: Pose2,
    cells: Vec<CellState>,
    probability: Option<Vec<f32>>,
}

impl OccupancyGrid {
    /// A grid with every cell set to `fill`.
    pub fn new(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: Pose2,
        fill: CellState,
    ) -> Result<Self, GridError> {
        Self::check(width, height, resolution_m, &origin)?;
        Ok(OccupancyGrid {
            width,
            height,
            resolution_m,
            origin,
            cells: vec![fill; width * height],
            probability: None,
        })
    }

    /// A grid from cell states in grid order (`row * width + col`, row 0 at the origin).
    pub fn from_cells(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: Pose2,
        cells: Vec<CellState>,
    ) -> Result<Self, GridError> {
        Self::check(width, height, resolution_m, &origin)?;
        if cells.len() != width * height {
            return Err(GridError::WrongCellCount {
                expected: width * height,
                got: cells.len(),
            });
        }
        Ok(OccupancyGrid {
            width,
            height,
            resolution_m,
            origin,
            cells,
            probability: None,
        })
    }

    fn check(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin: &Pose2,
    ) -> Result<(), GridError> {
        if !(resolution_m.is_finite() && resolution_m > 0.0) {
            return Err(GridError::BadResolution(resolution_m));
        }
        if width == 0 || height == 0 || width.checked_mul(height).is_none_or(|n| n > MAX_CELLS) {
            return Err(GridError::BadSize { width, height });
        }
        if !(origin.x.is_finite() && origin.y.is_finite() && origin.yaw.is_finite()) {
            return Err(GridError::BadOrigin {
                x: origin.x,
                y: origin.y,
                yaw: origin.yaw,
            });
        }
        Ok(())
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }
    /// Pose of the outer corner of cell (0, 0), as map_server's `origin`.
    pub fn origin(&self) -> Pose2 {
        self.origin
    }
    pub fn set_origin(&mut self, origin: Pose2) {
        self.origin = origin;
    }
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
    pub fn width_m(&self) -> f64 {
        self.width as f64 * self.resolution_m
    }
    pub fn height_m(&self) -> f64 {
        self.height as f64 * self.resolution_m
    }
    /// Area of one cell in m².
    pub fn cell_area_m2(&self) -> f64 {
        self.resolution_m * self.resolution_m
    }

    /// All cell states in grid order (`row * width + col`).
    pub fn cells(&self) -> &[CellState] {
        &self.cells
    }
    pub fn cells_mut(&mut self) -> &mut [CellState] {
        &mut self.cells
    }

    /// The occupancy probability layer, if any (grid order; NaN = unknown).
    pub fn probability(&self) -> Option<&[f32]> {
        self.probability.as_deref()
    }
    /// Sets (or with `None` drops) the probability layer.
    pub fn set_probability(&mut self, p: Option<Vec<f32>>) -> Result<(), GridError> {
        if let Some(v) = &p {
            if v.len() != self.cells.len() {
                return Err(GridError::WrongCellCount {
                    expected: self.cells.len(),
                    got: v.len(),
                });
            }
        }
        self.probability = p;
        Ok(())
    }

    /// Flat index of an in-bounds cell.
    #[inline]
    pub fn index(&self, cell: GridCell) -> usize {
        cell.row * self.width + cell.col
    }
    /// The cell at a flat index.
    #[inline]
    pub fn cell_at(&self, index: usize) -> GridCell {
        GridCell {
            col: index % self.width,
            row: index / self.width,
        }
    }
    #[inline]
    pub fn contains(&self, col: i64, row: i64) -> bool {
        col >= 0 && row >= 0 && (col as usize) < self.width && (row as usize) < self.height
    }

    /// The state of a cell, or `None` outside the grid.
    #[inline]
    pub fn get(&self, cell: GridCell) -> Option<CellState> {
        if cell.col < self.width && cell.row < self.height {
            Some(self.cells[cell.row * self.width + cell.col])
        } else {
            None
        }
    }
    /// Sets a cell; returns false (and changes nothing) outside the grid.
    #[inline]
    pub fn set(&mut self, cell: GridCell, state: CellState) -> bool {
        if cell.col < self.width && cell.row < self.height {
            self.cells[cell.row * self.width + cell.col] = state;
            true
        } else {
            false
        }
    }
    /// True when the cell is inside the grid and free.
    #[inline]
    pub fn is_free(&self, cell: GridCell) -> bool {
        self.get(cell) == Some(CellState::Free)
    }

    /// Image pixel (row 0 at the top) of a grid cell.
    #[inline]
    pub fn cell_to_pixel(&self, cell: GridCell) -> Pixel {
        Pixel {
            col: cell.col,
            row: self.height - 1 - cell.row,
        }
    }
    /// Grid cell of an image pixel, or `None` outside the image.
    #[inline]
    pub fn pixel_to_cell(&self, px: Pixel) -> Option<GridCell> {
        if px.col < self.width && px.row < self.height {
            Some(GridCell {
                col: px.col,
                row: self.height - 1 - px.row,
            })
        } else {
            None
        }
    }

    /// World point (map frame, metres) in continuous cell units: (0.5, 0.5)
    /// is the centre of cell (0, 0). Honours the origin's yaw.
    pub fn world_to_grid_f(&self, x: f64, y: f64) -> (f64, f64) {
        let (lx, ly) = self.origin.inverse().transform_point(x, y);
        (lx / self.resolution_m, ly / self.resolution_m)
    }
    /// The cell containing a world point, or `None` outside the grid.
    pub fn world_to_cell(&self, x: f64, y: f64) -> Option<GridCell> {
        let (gx, gy) = self.world_to_grid_f(x, y);
        if !(gx.is_finite() && gy.is_finite()) || gx < 0.0 || gy < 0.0 {
            return None;
        }
        let (col, row) = (gx.floor() as usize, gy.floor() as usize);
        (col < self.width && row < self.height).then_some(GridCell { col, row })
    }
    /// Continuous cell coordinates back to a world point.
    pub fn grid_f_to_world(&self, gx: f64, gy: f64) -> (f64, f64) {
        self.origin
            .transform_point(gx * self.resolution_m, gy * self.resolution_m)
    }
    /// World coordinates of a cell's centre.
    pub fn cell_center(&self, cell: GridCell) -> (f64, f64) {
        self.grid_f_to_world(cell.col as f64 + 0.5, cell.row as f64 + 0.5)
    }

    /// Every cell with its state, in grid order.
    pub fn iter(&self) -> impl Iterator<Item = (GridCell, CellState)> + '_ {
        let w = self.width;
        self.cells.iter().enumerate().map(move |(i, &s)| {
            (
                GridCell {
                    col: i % w,
                    row: i / w,
                },
                s,
            )
        })
    }

    /// How many cells are free, occupied and unknown.
    pub fn counts(&self) -> CellCounts {
        let mut c = CellCounts::default();
        for s in &self.cells {
            match s {
                CellState::Free => c.free += 1,
                CellState::Occupied => c.occupied += 1,
                CellState::Unknown => c.unknown += 1,
            }
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> OccupancyGrid {
        OccupancyGrid::new(4, 3, 0.5, Pose2::new(-1.0, 2.0, 0.0), CellState::Free).unwrap()
    }

    #[test]
    fn world_and_cell_round_trip() {
        let g = grid();
        let c = GridCell { col: 3, row: 2 };
        let (x, y) = g.cell_center(c);
        assert!((x - 0.75).abs() < 1e-12 && (y - 3.25).abs() < 1e-12);
        assert_eq!(g.world_to_cell(x, y), Some(c));
        assert_eq!(g.world_to_cell(-1.01, 2.0), None);
        assert_eq!(g.world_to_cell(f64::NAN, 2.0), None);
    }

    #[test]
    fn pixels_count_rows_from_the_top() {
        let g = grid();
        let c = GridCell { col: 1, row: 0 };
        assert_eq!(g.cell_to_pixel(c), Pixel { col: 1, row: 2 });
        assert_eq!(g.pixel_to_cell(Pixel { col: 1, row: 2 }), Some(c));
        assert_eq!(g.pixel_to_cell(Pixel { col: 4, row: 0 }), None);
    }

    #[test]
    fn rotated_origin_is_honoured() {
        let g = OccupancyGrid::new(
            10,
            10,
            1.0,
            Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            CellState::Free,
        )
        .unwrap();
        // Grid +x points along world +y.
        assert_eq!(
            g.world_to_cell(-0.5, 3.5),
            Some(GridCell { col: 3, row: 0 })
        );
    }

    #[test]
    fn bad_geometry_is_refused() {
        assert!(OccupancyGrid::new(0, 3, 0.05, Pose2::IDENTITY, CellState::Free).is_err());
        assert!(OccupancyGrid::new(3, 3, 0.0, Pose2::IDENTITY, CellState::Free).is_err());
        assert!(OccupancyGrid::new(3, 3, f64::NAN, Pose2::IDENTITY, CellState::Free).is_err());
        assert!(
            OccupancyGrid::from_cells(2, 2, 0.05, Pose2::IDENTITY, vec![CellState::Free; 3])
                .is_err()
        );
    }

    #[test]
    fn counts_and_access() {
        let mut g = grid();
        assert!(g.set(GridCell { col: 0, row: 0 }, CellState::Occupied));
        assert!(!g.set(GridCell { col: 9, row: 0 }, CellState::Occupied));
        g.set(GridCell { col: 1, row: 0 }, CellState::Unknown);
        let c = g.counts();
        assert_eq!((c.free, c.occupied, c.unknown), (10, 1, 1));
        assert!(!g.is_free(GridCell { col: 0, row: 0 }));
        assert!(g.is_free(GridCell { col: 2, row: 0 }));
    }
}
