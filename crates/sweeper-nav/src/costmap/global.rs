//! The global costmap: the saved map plus what has been seen since.
//!
//! As costmap_2d's static + obstacle + inflation layers: the saved map's
//! occupied (and unknown) cells are fixed; obstacles the scans find that the
//! map does not explain are marked on top and cleared again by rays that
//! pass through them; bumper hits are marked for good (nothing but the
//! bumper can see them). A return within `map_tolerance_m` of an occupied
//! cell of the saved map is taken as that obstacle seen slightly off (the
//! localisation's error), not as a new one — otherwise every wall would
//! grow into the free space beside it. Inflation is costmap_2d's
//! ([`sweeper_map::costmap`]), rebuilt by [`GlobalCostmap::refresh`] when
//! a mark changed.

use super::observe::ObstacleObservation;
use super::{ScanObservationConfig, BUMP, SCAN};
use crate::error::{non_negative, NavError};
use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::distance::distance_transform;
use sweeper_map::grid_algo::bresenham;
use sweeper_map::{CellState, GridCell, OccupancyGrid};

/// Global costmap parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalCostmapConfig {
    /// Inflation: [`super::default_inflation`].
    pub inflation: CostmapConfig,
    /// Marking and clearing ranges (costmap_2d defaults).
    pub observation: ScanObservationConfig,
    /// Returns this close to an occupied cell of the saved map are that
    /// obstacle, m. Default 0.1 m: two 5 cm cells, about twice the
    /// localisation error the issue asks for (≤ 5 cm).
    pub map_tolerance_m: f64,
}

impl Default for GlobalCostmapConfig {
    fn default() -> Self {
        GlobalCostmapConfig {
            inflation: super::default_inflation(),
            observation: ScanObservationConfig::default(),
            map_tolerance_m: 0.1,
        }
    }
}

/// The saved map with what has been seen since, inflated.
#[derive(Debug, Clone)]
pub struct GlobalCostmap {
    cfg: GlobalCostmapConfig,
    saved: OccupancyGrid,
    /// Distance of each cell to the saved map's nearest occupied cell, cells.
    saved_dist: Vec<f32>,
    layer: Vec<u8>,
    grid: OccupancyGrid,
    costmap: Costmap,
    dirty: bool,
}

impl GlobalCostmap {
    pub fn new(saved: &OccupancyGrid, cfg: GlobalCostmapConfig) -> Result<Self, NavError> {
        cfg.observation.check()?;
        non_negative("map_tolerance_m", cfg.map_tolerance_m)?;
        let costmap = Costmap::from_grid(saved, &cfg.inflation)?;
        Ok(GlobalCostmap {
            cfg,
            saved_dist: distance_transform(saved, |c| c == CellState::Occupied),
            layer: vec![0; saved.len()],
            grid: saved.clone(),
            saved: saved.clone(),
            costmap,
            dirty: false,
        })
    }

    pub fn config(&self) -> &GlobalCostmapConfig {
        &self.cfg
    }

    /// The saved map as given.
    pub fn saved_map(&self) -> &OccupancyGrid {
        &self.saved
    }

    /// The saved map with the marked obstacles in it.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// The inflated costmap as of the last [`Self::refresh`].
    pub fn costmap(&self) -> &Costmap {
        &self.costmap
    }

    /// Cells marked as obstacles since the map was saved (by scans or the bumper).
    pub fn marked_cells(&self) -> impl Iterator<Item = GridCell> + '_ {
        self.layer
            .iter()
            .enumerate()
            .filter(|(_, &f)| f != 0)
            .map(|(i, _)| self.saved.cell_at(i))
    }

    /// Cells the bumper found.
    pub fn bumper_cells(&self) -> impl Iterator<Item = GridCell> + '_ {
        self.layer
            .iter()
            .enumerate()
            .filter(|(_, &f)| f & BUMP != 0)
            .map(|(i, _)| self.saved.cell_at(i))
    }

    /// True when a return at the map point (x, y) is the saved map's own
    /// obstacle: within `map_tolerance_m` of one of its occupied cells.
    pub fn explains(&self, x: f64, y: f64) -> bool {
        let tol = self.cfg.map_tolerance_m / self.saved.resolution_m();
        self.saved
            .world_to_cell(x, y)
            .is_some_and(|cell| f64::from(self.saved_dist[self.saved.index(cell)]) <= tol)
    }

    /// Clears along the scan's rays and marks its unexplained returns.
    /// Returns true when a cell changed (call [`Self::refresh`]).
    pub fn add_scan(&mut self, obs: &ObstacleObservation) -> bool {
        let mut changed = false;
        let from = self.lattice(obs.sensor_x, obs.sensor_y);
        for &(x, y) in &obs.clear_to {
            let to = self.lattice(x, y);
            changed |= self.clear_ray(from, to);
        }
        let tol = self.cfg.map_tolerance_m / self.saved.resolution_m();
        for &(x, y) in &obs.marks {
            if let Some(cell) = self.saved.world_to_cell(x, y) {
                let i = self.saved.index(cell);
                let explained = f64::from(self.saved_dist[i]) <= tol;
                if !explained && self.saved.cells()[i] == CellState::Free {
                    changed |= self.set_flag(i, SCAN);
                }
            }
        }
        changed
    }

    /// Marks bumper contacts (map-frame points) for good; a contact within
    /// `map_tolerance_m` of the saved map's obstacles is that obstacle (a
    /// wall the localisation error brought the body against), as for scan
    /// returns. Returns true when a cell changed.
    pub fn add_bumper_hits(&mut self, points: &[(f64, f64)]) -> bool {
        let mut changed = false;
        let tol = self.cfg.map_tolerance_m / self.saved.resolution_m();
        for &(x, y) in points {
            if let Some(cell) = self.saved.world_to_cell(x, y) {
                let i = self.saved.index(cell);
                let explained = f64::from(self.saved_dist[i]) <= tol;
                if !explained && self.saved.cells()[i] == CellState::Free {
                    changed |= self.set_flag(i, BUMP);
                }
            }
        }
        changed
    }

    /// Re-inflates after marks changed; returns whether it did.
    pub fn refresh(&mut self) -> Result<bool, NavError> {
        if !self.dirty {
            return Ok(false);
        }
        self.costmap = Costmap::from_grid(&self.grid, &self.cfg.inflation)?;
        self.dirty = false;
        Ok(true)
    }

    fn set_flag(&mut self, i: usize, flag: u8) -> bool {
        let was = self.layer[i];
        self.layer[i] |= flag;
        if was == 0 {
            self.grid.cells_mut()[i] = CellState::Occupied;
            self.dirty = true;
            return true;
        }
        false
    }

    fn lattice(&self, x: f64, y: f64) -> (i32, i32) {
        let (gx, gy) = self.saved.world_to_grid_f(x, y);
        let clamp = |v: f64| v.floor().clamp(-1e9, 1e9) as i32;
        (clamp(gx), clamp(gy))
    }

    /// Clears scan marks from `a` to `b`, `b` excepted.
    fn clear_ray(&mut self, a: (i32, i32), b: (i32, i32)) -> bool {
        let (w, h) = (self.saved.width() as i32, self.saved.height() as i32);
        let mut changed = false;
        let layer = &mut self.layer;
        let cells = self.grid.cells_mut();
        bresenham(a, b, |c, r| {
            if (c, r) == b || c < 0 || r < 0 || c >= w || r >= h {
                return;
            }
            let i = (r * w + c) as usize;
            if layer[i] == SCAN {
                layer[i] = 0;
                cells[i] = CellState::Free;
                changed = true;
            }
        });
        self.dirty |= changed;
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costmap::cost_at;
    use sweeper_map::costmap::{FREE, INSCRIBED, LETHAL};
    use sweeper_map::Pose2;

    fn room() -> OccupancyGrid {
        let mut g = OccupancyGrid::new(80, 60, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        for col in 0..80 {
            g.set(GridCell { col, row: 0 }, CellState::Occupied);
            g.set(GridCell { col, row: 59 }, CellState::Occupied);
        }
        g
    }

    fn obs(marks: &[(f64, f64)], clear: &[(f64, f64)]) -> ObstacleObservation {
        ObstacleObservation {
            sensor_x: 1.0,
            sensor_y: 1.5,
            marks: marks.to_vec(),
            clear_to: clear.to_vec(),
        }
    }

    #[test]
    fn saved_map_inflated_with_decay() {
        let gc = GlobalCostmap::new(&room(), GlobalCostmapConfig::default()).unwrap();
        let cm = gc.costmap();
        assert_eq!(cost_at(cm, 1.0, 0.025), Some(LETHAL));
        assert_eq!(cost_at(cm, 1.0, 0.175), Some(INSCRIBED));
        // 0.25 m from the wall's centre: 252·e^(−10·(0.25 − 0.202)) = 155.
        assert_eq!(cost_at(cm, 1.0, 0.275), Some(155));
        assert_eq!(cost_at(cm, 1.0, 1.5), Some(FREE));
    }

    #[test]
    fn marks_new_obstacles_not_the_walls_and_clears_them() {
        let mut gc = GlobalCostmap::new(&room(), GlobalCostmapConfig::default()).unwrap();
        // A box at (2.0, 1.5), and a wall return 5 cm off the mapped wall.
        assert!(gc.add_scan(&obs(&[(2.025, 1.525), (1.5, 2.875)], &[(2.025, 1.525)])));
        assert!(gc.refresh().unwrap());
        assert_eq!(cost_at(gc.costmap(), 2.025, 1.525), Some(LETHAL));
        assert_ne!(cost_at(gc.costmap(), 1.5, 2.875), Some(LETHAL));
        assert_eq!(gc.marked_cells().count(), 1);
        // The box is taken away: a ray through it clears it.
        assert!(gc.add_scan(&obs(&[], &[(3.0, 1.525)])));
        gc.refresh().unwrap();
        assert_eq!(cost_at(gc.costmap(), 2.025, 1.525), Some(FREE));
        // Rays never clear the saved map or bumper marks.
        assert!(gc.add_bumper_hits(&[(2.525, 1.525)]));
        gc.add_scan(&ObstacleObservation {
            sensor_x: 1.0,
            sensor_y: 0.5,
            marks: vec![],
            clear_to: vec![(1.0, -0.5), (3.5, 1.525)],
        });
        gc.refresh().unwrap();
        assert_eq!(cost_at(gc.costmap(), 1.0, 0.025), Some(LETHAL));
        assert_eq!(cost_at(gc.costmap(), 2.525, 1.525), Some(LETHAL));
        assert_eq!(gc.bumper_cells().count(), 1);
        assert!(!gc.refresh().unwrap(), "nothing changed since");
    }
}
