//! A map drawn from scans at settled poses.
//!
//! Once the pose graph has optimised the trajectory, the map is rebuilt
//! from the node scans at their optimised poses ([`crate::loop_closure`]),
//! with the same beams and inverse sensor model as the filter's own maps
//! ([`crate::filter::scan_beams`], [`TiledMap::integrate`]: a reading
//! counts by its range noise), so a closed loop shows as single walls.
//! (Rebuilding the demo's Kinect map from all 4 124 frames at the best
//! particle's trajectory was tried and mapped worse than the particle's
//! own map (at seed 1 six times the falsely free cells and a 0.100 m
//! localisation floor, against the 0.058 m measured on a particle's map);
//! it is not done.)

use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_sense::LaserScan;

use crate::config::SlamConfig;
use crate::filter::scan_beams;
use crate::tiled_map::TiledMap;

/// The occupancy grid of `scans`, each at its laser pose in the map; `None`
/// when no scan marks a cell.
pub fn map_at_poses<'a>(
    scans: impl IntoIterator<Item = (&'a LaserScan, Pose2)>,
    cfg: &SlamConfig,
) -> Option<OccupancyGrid> {
    let mut map = TiledMap::new(cfg.resolution_m);
    for (scan, laser) in scans {
        let beams = scan_beams(scan, cfg).0;
        // The matcher's endpoint layer is not needed for an occupancy grid.
        map.integrate_occupancy(&laser, &beams, &cfg.log_odds);
    }
    map.to_grid(cfg.occupied_thresh, cfg.free_thresh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_world::{cast, ring_lap, ring_world};
    use sweeper_map::CellState;

    #[test]
    fn every_scan_at_its_pose_draws_the_walls_and_clears_the_corridor() {
        let world = ring_world();
        let lap = ring_lap(0.25);
        let scans: Vec<(LaserScan, Pose2)> = lap.iter().map(|p| (cast(&world, p), *p)).collect();
        let cfg = SlamConfig::default();
        let map = map_at_poses(scans.iter().map(|(s, p)| (s, *p)), &cfg).unwrap();
        let at = |x: f64, y: f64| map.get(map.world_to_cell(x, y).unwrap()).unwrap();
        // The outer wall at y = −4 and the inner block's face at y = −1.5
        // (in the cell on one side of the line or the other); the corridor
        // between them is free.
        for wall in [-4.0, -1.5] {
            let occupied = [wall - 0.02, wall + 0.02]
                .iter()
                .any(|&y| at(0.0, y) == CellState::Occupied);
            assert!(occupied, "the wall at y = {wall}");
        }
        for y in [-3.5, -2.75, -2.0] {
            assert_eq!(at(0.0, y), CellState::Free, "y = {y}");
        }
        assert!(map_at_poses(std::iter::empty(), &cfg).is_none());
    }
}
