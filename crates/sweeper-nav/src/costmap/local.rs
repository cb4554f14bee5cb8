//! The rolling local costmap: a window of the world around the robot.
//!
//! As costmap_2d with `rolling_window: true` (TurtleBot's local costmap:
//! 3 m × 3 m at 5 cm): the window stays centred on the robot on a fixed
//! lattice of cells, so what it has seen stays put as it rolls; cells that
//! leave the window are forgotten. Scans mark returns and clear along their
//! rays ([`super::ObstacleObservation`]); bumper hits are marked in a layer
//! of their own that rays do not clear (what the bumper found is below the
//! scan plane, so a ray passing over it says nothing about it). The layers
//! are inflated as the global costmap is.

use super::observe::ObstacleObservation;
use super::{ScanObservationConfig, BUMP, SCAN};
use crate::error::{positive, NavError};
use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::grid_algo::bresenham;
use sweeper_map::{CellState, OccupancyGrid, Pose2};

/// Local costmap parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalCostmapConfig {
    /// Side of the square window, m. Default 3.0 (turtlebot_navigation's
    /// `local_costmap_params.yaml`: width = height = 3.0... the 3 m).
    pub size_m: f64,
    /// Cell size, m. Default 0.05 (turtlebot_navigation; the saved map's).
    pub resolution_m: f64,
    /// Inflation: [`super::default_inflation`].
    pub inflation: CostmapConfig,
    /// Marking and clearing ranges (costmap_2d defaults).
    pub observation: ScanObservationConfig,
}

impl Default for LocalCostmapConfig {
    fn default() -> Self {
        LocalCostmapConfig {
            size_m: 3.0,
            resolution_m: 0.05,
            inflation: super::default_inflation(),
            observation: ScanObservationConfig::default(),
        }
    }
}

/// The rolling window.
#[derive(Debug, Clone)]
pub struct LocalCostmap {
    cfg: LocalCostmapConfig,
    /// Cells per side.
    n: usize,
    /// Lattice coordinates of the window's cell (0, 0).
    col0: i64,
    row0: i64,
    /// SCAN | BUMP flags per cell.
    layer: Vec<u8>,
    costmap: Costmap,
}

impl LocalCostmap {
    /// An empty window centred on `robot`.
    pub fn new(cfg: LocalCostmapConfig, robot: &Pose2) -> Result<Self, NavError> {
        positive("local costmap size_m", cfg.size_m)?;
        positive("local costmap resolution_m", cfg.resolution_m)?;
        cfg.observation.check()?;
        let n = (cfg.size_m / cfg.resolution_m).round().max(1.0) as usize;
        if n > 4096 {
            return Err(NavError::BadParameter {
                name: "local costmap size_m / resolution_m",
                expected: "at most 4096 cells per side",
                value: n as f64,
            });
        }
        let grid = OccupancyGrid::new(n, n, cfg.resolution_m, Pose2::IDENTITY, CellState::Free)
            .map_err(|e| NavError::BadScan(e.to_string()))?;
        let costmap = Costmap::from_grid(&grid, &cfg.inflation)?;
        let mut lc = LocalCostmap {
            cfg,
            n,
            col0: 0,
            row0: 0,
            layer: vec![0; n * n],
            costmap,
        };
        lc.roll_to(robot.x, robot.y);
        lc.rebuild()?;
        Ok(lc)
    }

    pub fn config(&self) -> &LocalCostmapConfig {
        &self.cfg
    }

    /// The inflated window (map frame geometry).
    pub fn costmap(&self) -> &Costmap {
        &self.costmap
    }

    /// Rolls the window to `robot`, clears and marks what `scan` saw and
    /// marks `bumper_hits` (map-frame points), then re-inflates.
    pub fn update(
        &mut self,
        robot: &Pose2,
        scan: Option<&ObstacleObservation>,
        bumper_hits: &[(f64, f64)],
    ) -> Result<(), NavError> {
        self.roll_to(robot.x, robot.y);
        if let Some(obs) = scan {
            let from = self.lattice(obs.sensor_x, obs.sensor_y);
            for &(x, y) in &obs.clear_to {
                let to = self.lattice(x, y);
                self.clear_ray(from, to);
            }
            for &(x, y) in &obs.marks {
                let (c, r) = self.lattice(x, y);
                if let Some(i) = self.local_index(c, r) {
                    self.layer[i] |= SCAN;
                }
            }
        }
        for &(x, y) in bumper_hits {
            let (c, r) = self.lattice(x, y);
            if let Some(i) = self.local_index(c, r) {
                self.layer[i] |= BUMP;
            }
        }
        self.rebuild()
    }

    /// True when the window holds an obstacle (scan or bumper) at (x, y).
    pub fn is_obstacle(&self, x: f64, y: f64) -> bool {
        let (c, r) = self.lattice(x, y);
        self.local_index(c, r).is_some_and(|i| self.layer[i] != 0)
    }

    fn lattice(&self, x: f64, y: f64) -> (i64, i64) {
        let res = self.cfg.resolution_m;
        ((x / res).floor() as i64, (y / res).floor() as i64)
    }

    fn local_index(&self, col: i64, row: i64) -> Option<usize> {
        let (c, r) = (col - self.col0, row - self.row0);
        let n = self.n as i64;
        (c >= 0 && r >= 0 && c < n && r < n).then(|| (r * n + c) as usize)
    }

    /// Clears scan marks on the cells from `a` to `b`, `b` itself excepted
    /// (costmap_2d's `raytraceFreespace`).
    fn clear_ray(&mut self, a: (i64, i64), b: (i64, i64)) {
        let clamp = |v: i64| v.clamp(i32::MIN as i64 / 2, i32::MAX as i64 / 2) as i32;
        let (a32, b32) = ((clamp(a.0), clamp(a.1)), (clamp(b.0), clamp(b.1)));
        let (col0, row0, n) = (self.col0, self.row0, self.n as i64);
        let layer = &mut self.layer;
        bresenham(a32, b32, |c, r| {
            if (c, r) == b32 {
                return;
            }
            let (lc, lr) = (i64::from(c) - col0, i64::from(r) - row0);
            if lc >= 0 && lr >= 0 && lc < n && lr < n {
                layer[(lr * n + lc) as usize] &= !SCAN;
            }
        });
    }

    /// Moves the window so that (x, y) is at its centre, keeping what the
    /// old and new windows share.
    fn roll_to(&mut self, x: f64, y: f64) {
        let (c, r) = self.lattice(x, y);
        let half = (self.n / 2) as i64;
        let (col0, row0) = (c - half, r - half);
        if (col0, row0) == (self.col0, self.row0) {
            return;
        }
        let n = self.n as i64;
        let mut next = vec![0u8; self.layer.len()];
        for lr in 0..n {
            let old_r = lr + row0 - self.row0;
            if !(0..n).contains(&old_r) {
                continue;
            }
            for lc in 0..n {
                let old_c = lc + col0 - self.col0;
                if (0..n).contains(&old_c) {
                    next[(lr * n + lc) as usize] = self.layer[(old_r * n + old_c) as usize];
                }
            }
        }
        self.layer = next;
        self.col0 = col0;
        self.row0 = row0;
    }

    fn rebuild(&mut self) -> Result<(), NavError> {
        let res = self.cfg.resolution_m;
        let origin = Pose2::new(self.col0 as f64 * res, self.row0 as f64 * res, 0.0);
        let cells = self
            .layer
            .iter()
            .map(|&f| {
                if f != 0 {
                    CellState::Occupied
                } else {
                    CellState::Free
                }
            })
            .collect();
        let grid = OccupancyGrid::from_cells(self.n, self.n, res, origin, cells)
            .map_err(|e| NavError::BadScan(e.to_string()))?;
        self.costmap = Costmap::from_grid(&grid, &self.cfg.inflation)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costmap::cost_at;
    use sweeper_map::costmap::{FREE, INSCRIBED, LETHAL};

    fn obs(sensor: (f64, f64), marks: &[(f64, f64)], clear: &[(f64, f64)]) -> ObstacleObservation {
        ObstacleObservation {
            sensor_x: sensor.0,
            sensor_y: sensor.1,
            marks: marks.to_vec(),
            clear_to: clear.to_vec(),
        }
    }

    #[test]
    fn marks_inflates_clears_and_rolls() {
        let robot = Pose2::new(10.0, 10.0, 0.0);
        let mut lc = LocalCostmap::new(LocalCostmapConfig::default(), &robot).unwrap();
        let cm = lc.costmap();
        assert_eq!((cm.width(), cm.height()), (60, 60));
        let o = cm.origin();
        assert!(
            (o.x - 8.5).abs() < 1e-9 && (o.y - 8.5).abs() < 1e-9,
            "{o:?}"
        );
        // A return 1 m ahead.
        lc.update(
            &robot,
            Some(&obs((10.0, 10.0), &[(11.025, 10.025)], &[(11.025, 10.025)])),
            &[],
        )
        .unwrap();
        assert_eq!(cost_at(lc.costmap(), 11.025, 10.025), Some(LETHAL));
        assert_eq!(cost_at(lc.costmap(), 10.875, 10.025), Some(INSCRIBED));
        assert_eq!(cost_at(lc.costmap(), 10.0, 10.0), Some(FREE));
        // The obstacle moved away: a ray through it clears it.
        lc.update(
            &robot,
            Some(&obs((10.0, 10.0), &[], &[(12.0, 10.025)])),
            &[],
        )
        .unwrap();
        assert_eq!(cost_at(lc.costmap(), 11.025, 10.025), Some(FREE));
        // A bumper mark is not cleared by rays.
        lc.update(&robot, None, &[(10.225, 10.025)]).unwrap();
        lc.update(
            &robot,
            Some(&obs((10.0, 10.0), &[], &[(12.0, 10.025)])),
            &[],
        )
        .unwrap();
        assert_eq!(cost_at(lc.costmap(), 10.225, 10.025), Some(LETHAL));
        // Rolling 1 m keeps it at the same world place; 3 m forgets it.
        let moved = Pose2::new(11.0, 10.0, 0.0);
        lc.update(&moved, None, &[]).unwrap();
        assert!(lc.is_obstacle(10.225, 10.025));
        assert_eq!(cost_at(lc.costmap(), 10.225, 10.025), Some(LETHAL));
        lc.update(&Pose2::new(14.0, 10.0, 0.0), None, &[]).unwrap();
        lc.update(&robot, None, &[]).unwrap();
        assert!(!lc.is_obstacle(10.225, 10.025));
    }
}
