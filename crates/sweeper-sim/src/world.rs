//! Ground-truth worlds: a 2D grid of cells, each with the vertical extent of
//! the obstacle standing in it.
//!
//! Obstacles are vertical prisms over grid cells. A wall is floor to ceiling
//! (`[0, ∞)`), a table leg `[0, 0.75]`, a table top `[0.71, 0.75]`, a chair
//! seat block `[0, 0.45]`. Sensors see a cell where their ray's height falls
//! inside its extent (the Kinect sees legs at 0.3 m and tops further away);
//! the robot is stopped by a cell whose extent reaches below its height
//! ([`RobotParams::body_height_m`](crate::RobotParams)).
//!
//! Any map sweeper reads becomes a world: occupied cells are walls of a
//! given height (floor to ceiling by default), and unknown cells are walls
//! too, since a simulator must know what is there.

use sweeper_map::{CellState, GridCell, OccupancyGrid, Pose2};

/// The vertical extent of what stands in one cell, metres above the floor.
/// A cell is empty when `top_m <= bottom_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    pub bottom_m: f32,
    pub top_m: f32,
}

impl Extent {
    /// Nothing in the cell.
    pub const EMPTY: Extent = Extent {
        bottom_m: 0.0,
        top_m: 0.0,
    };
    /// Floor to ceiling.
    pub const WALL: Extent = Extent {
        bottom_m: 0.0,
        top_m: f32::INFINITY,
    };
    /// From the floor up to `height_m`.
    pub fn block(height_m: f32) -> Extent {
        Extent {
            bottom_m: 0.0,
            top_m: height_m,
        }
    }
    /// True when nothing stands in the cell.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.top_m <= self.bottom_m
    }
    /// True when a point at `height_m` is inside the obstacle.
    #[inline]
    pub fn contains_height(&self, height_m: f64) -> bool {
        !self.is_empty() && (self.bottom_m as f64) <= height_m && height_m <= self.top_m as f64
    }
    /// True when the obstacle reaches into the slab [0, height_m) (stops a robot that tall).
    #[inline]
    pub fn blocks_below(&self, height_m: f64) -> bool {
        !self.is_empty() && (self.bottom_m as f64) < height_m && self.top_m > 0.0
    }
}

/// Why a world could not be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum WorldError {
    #[error("the world has no free space for the robot")]
    NoFreeSpace,
    #[error("obstacle height must be a positive number of metres, got {0}")]
    BadHeight(f64),
    #[error("unknown built-in world {0:?} (try `sweeper sim worlds`)")]
    UnknownWorld(String),
    #[error("bad world parameters: {0}")]
    BadParams(String),
}

/// A world: grid geometry plus one [`Extent`] per cell (grid order).
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    grid: OccupancyGrid,
    extents: Vec<Extent>,
    /// Cells that stop a robot of `body_height_m` (cached).
    blocked: Vec<bool>,
    body_height_m: f64,
    /// Where a robot should start by default (a free pose), if the world says.
    start: Option<Pose2>,
    /// Per cell: Chebyshev distance in cells to the nearest cell with a
    /// different extent or the grid's edge (≥ 1), capped at 255. Ray casts
    /// jump across the uniform square it guarantees.
    clearance: Vec<u8>,
}

impl World {
    /// A world from an occupancy grid: occupied and unknown cells become
    /// obstacles `height_m` tall (`None`: floor to ceiling).
    pub fn from_grid(grid: &OccupancyGrid, height_m: Option<f64>) -> Result<World, WorldError> {
        let ext = match height_m {
            None => Extent::WALL,
            Some(h) if h.is_finite() && h > 0.0 => Extent::block(h as f32),
            Some(h) => return Err(WorldError::BadHeight(h)),
        };
        let extents = grid
            .cells()
            .iter()
            .map(|c| match c {
                CellState::Free => Extent::EMPTY,
                _ => ext,
            })
            .collect();
        World::from_extents(grid.clone(), extents, None)
    }

    /// A world from per-cell extents (grid order) on `grid`'s geometry; the
    /// grid's cell states are recomputed from the extents.
    pub fn from_extents(
        grid: OccupancyGrid,
        extents: Vec<Extent>,
        start: Option<Pose2>,
    ) -> Result<World, WorldError> {
        if extents.len() != grid.len() {
            return Err(WorldError::BadParams(format!(
                "{} extents for {} cells",
                extents.len(),
                grid.len()
            )));
        }
        let mut w = World {
            grid,
            extents,
            blocked: Vec::new(),
            body_height_m: crate::RobotParams::KOBUKI.body_height_m,
            start,
            clearance: Vec::new(),
        };
        w.clearance = clearance(w.grid.width(), w.grid.height(), &w.extents);
        w.refresh();
        if !w.blocked.iter().any(|b| !b) {
            return Err(WorldError::NoFreeSpace);
        }
        Ok(w)
    }

    fn refresh(&mut self) {
        let h = self.body_height_m;
        self.blocked = self.extents.iter().map(|e| e.blocks_below(h)).collect();
        let blocked = &self.blocked;
        for (c, b) in self.grid.cells_mut().iter_mut().zip(blocked) {
            *c = if *b {
                CellState::Occupied
            } else {
                CellState::Free
            };
        }
    }

    /// Sets the height of the robot that [`World::is_blocked`] answers for.
    pub fn set_body_height(&mut self, body_height_m: f64) {
        self.body_height_m = body_height_m;
        self.refresh();
    }

    /// The grid: geometry, and cell states as the robot meets them
    /// (occupied = stops a robot of the body height). This is the ground-truth map.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }
    pub fn width(&self) -> usize {
        self.grid.width()
    }
    pub fn height(&self) -> usize {
        self.grid.height()
    }
    pub fn resolution_m(&self) -> f64 {
        self.grid.resolution_m()
    }
    /// The extents in grid order.
    pub fn extents(&self) -> &[Extent] {
        &self.extents
    }
    /// Per cell (grid order): Chebyshev distance in cells to the nearest
    /// cell with a different extent, or past the grid's edge (≥ 1). Every
    /// cell within (clearance − 1) cells (Chebyshev) of a cell holds the same
    /// extent.
    pub(crate) fn clearance(&self) -> &[u8] {
        &self.clearance
    }
    /// What stands in a cell (`EMPTY` outside the grid is not returned: `None`).
    #[inline]
    pub fn extent(&self, col: i64, row: i64) -> Option<Extent> {
        if self.grid.contains(col, row) {
            Some(self.extents[row as usize * self.grid.width() + col as usize])
        } else {
            None
        }
    }
    /// True when the cell stops the robot; cells outside the grid do.
    #[inline]
    pub fn is_blocked(&self, col: i64, row: i64) -> bool {
        if self.grid.contains(col, row) {
            self.blocked[row as usize * self.grid.width() + col as usize]
        } else {
            true
        }
    }
    /// The blocked flags in grid order.
    pub fn blocked(&self) -> &[bool] {
        &self.blocked
    }
    /// The start pose the world suggests, if any.
    pub fn start(&self) -> Option<Pose2> {
        self.start
    }
    pub fn set_start(&mut self, start: Option<Pose2>) {
        self.start = start;
    }

    /// True when a disc of `radius_m` at world point (x, y) overlaps no
    /// blocked cell (and lies inside the grid).
    pub fn disc_is_free(&self, x: f64, y: f64, radius_m: f64) -> bool {
        let (gx, gy) = self.grid.world_to_grid_f(x, y);
        let r = radius_m / self.grid.resolution_m();
        if !(gx.is_finite() && gy.is_finite()) {
            return false;
        }
        let (c0, c1) = ((gx - r).floor() as i64, (gx + r).floor() as i64);
        let (r0, r1) = ((gy - r).floor() as i64, (gy + r).floor() as i64);
        let r2 = r * r;
        for row in r0..=r1 {
            // Nearest y of the cell square [row, row+1] to the centre.
            let dy = if gy < row as f64 {
                row as f64 - gy
            } else if gy > (row + 1) as f64 {
                gy - (row + 1) as f64
            } else {
                0.0
            };
            for col in c0..=c1 {
                if !self.is_blocked(col, row) {
                    continue;
                }
                let dx = if gx < col as f64 {
                    col as f64 - gx
                } else if gx > (col + 1) as f64 {
                    gx - (col + 1) as f64
                } else {
                    0.0
                };
                if dx * dx + dy * dy < r2 {
                    return false;
                }
            }
        }
        true
    }

    /// The cell of a world point, as signed grid indices (may be outside).
    pub fn cell_of(&self, x: f64, y: f64) -> (i64, i64) {
        let (gx, gy) = self.grid.world_to_grid_f(x, y);
        (gx.floor() as i64, gy.floor() as i64)
    }

    /// World coordinates of a cell centre.
    pub fn cell_center(&self, col: usize, row: usize) -> (f64, f64) {
        self.grid.cell_center(GridCell { col, row })
    }
}

/// Per cell, the Chebyshev distance in cells to the nearest cell with a
/// different extent (the grid's outside counting as different): 1 plus the
/// Chebyshev distance to the nearest boundary cell (one with a different
/// 8-neighbour), by two chamfer passes with unit weights (exact for this
/// metric). Capped at 255.
fn clearance(w: usize, h: usize, extents: &[Extent]) -> Vec<u8> {
    let differs = |i: usize, c: usize, r: usize| {
        let e = extents[i];
        if c == 0 || r == 0 || c + 1 == w || r + 1 == h {
            return true;
        }
        [
            i - w - 1,
            i - w,
            i - w + 1,
            i - 1,
            i + 1,
            i + w - 1,
            i + w,
            i + w + 1,
        ]
        .iter()
        .any(|&j| extents[j] != e)
    };
    let mut d: Vec<u16> = (0..w * h)
        .map(|i| {
            if differs(i, i % w, i / w) {
                1
            } else {
                u16::MAX
            }
        })
        .collect();
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            let mut m = d[i];
            if c > 0 {
                m = m.min(d[i - 1].saturating_add(1));
            }
            if r > 0 {
                m = m.min(d[i - w].saturating_add(1));
                if c > 0 {
                    m = m.min(d[i - w - 1].saturating_add(1));
                }
                if c + 1 < w {
                    m = m.min(d[i - w + 1].saturating_add(1));
                }
            }
            d[i] = m;
        }
    }
    for r in (0..h).rev() {
        for c in (0..w).rev() {
            let i = r * w + c;
            let mut m = d[i];
            if c + 1 < w {
                m = m.min(d[i + 1].saturating_add(1));
            }
            if r + 1 < h {
                m = m.min(d[i + w].saturating_add(1));
                if c + 1 < w {
                    m = m.min(d[i + w + 1].saturating_add(1));
                }
                if c > 0 {
                    m = m.min(d[i + w - 1].saturating_add(1));
                }
            }
            d[i] = m;
        }
    }
    d.into_iter().map(|x| x.min(255) as u8).collect()
}

/// Draws axis-aligned boxes of extents into a cell array (for world builders).
pub(crate) struct Canvas {
    pub width: usize,
    pub height: usize,
    pub resolution_m: f64,
    pub extents: Vec<Extent>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, resolution_m: f64, fill: Extent) -> Canvas {
        Canvas {
            width,
            height,
            resolution_m,
            extents: vec![fill; width * height],
        }
    }
    /// Sets every cell whose centre lies in [x0, x1] × [y0, y1] (metres from
    /// the grid corner).
    pub fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, e: Extent) {
        let res = self.resolution_m;
        let c0 = ((x0.min(x1) / res) - 0.5).ceil().max(0.0) as usize;
        let c1 = ((x0.max(x1) / res) - 0.5).floor();
        let r0 = ((y0.min(y1) / res) - 0.5).ceil().max(0.0) as usize;
        let r1 = ((y0.max(y1) / res) - 0.5).floor();
        if c1 < 0.0 || r1 < 0.0 {
            return;
        }
        let c1 = (c1 as usize).min(self.width - 1);
        let r1 = (r1 as usize).min(self.height - 1);
        for row in r0..=r1 {
            for col in c0..=c1 {
                self.extents[row * self.width + col] = e;
            }
        }
    }
    /// A table: four (or more) legs `leg_m` square under a top, seen either
    /// as legs plus an overhanging top, or as one solid block.
    #[allow(clippy::too_many_arguments)]
    pub fn table(
        &mut self,
        cx: f64,
        cy: f64,
        len_x: f64,
        len_y: f64,
        height_m: f64,
        legs_along_x: usize,
        solid: bool,
    ) {
        let (x0, x1) = (cx - len_x / 2.0, cx + len_x / 2.0);
        let (y0, y1) = (cy - len_y / 2.0, cy + len_y / 2.0);
        if solid {
            self.rect(x0, y0, x1, y1, Extent::block(height_m as f32));
            return;
        }
        let top = Extent {
            bottom_m: (height_m - 0.04) as f32,
            top_m: height_m as f32,
        };
        self.rect(x0, y0, x1, y1, top);
        let leg = Extent::block(height_m as f32);
        let leg_m = 0.1;
        let inset = 0.08;
        let n = legs_along_x.max(2);
        for i in 0..n {
            let lx = x0 + inset + (len_x - 2.0 * inset - leg_m) * i as f64 / (n - 1) as f64;
            for ly in [y0 + inset, y1 - inset - leg_m] {
                self.rect(lx, ly, lx + leg_m - 1e-9, ly + leg_m - 1e-9, leg);
            }
        }
    }
}
