//! Costmaps as ROS costmap_2d keeps them, with its cost values
//! ([`sweeper_map::costmap`]: 254 lethal, 253 inscribed, 252·e^(−k(d−r))
//! decaying out to the inflation radius, 0 free, 255 unknown).
//!
//! - [`GlobalCostmap`]: the saved map plus every obstacle seen since (scans
//!   and bumper), inflated by the robot radius; what the navigator plans on.
//! - [`LocalCostmap`]: a rolling window (3 m × 3 m at 5 cm) around the robot,
//!   marked from scans and bumper hits and cleared by ray tracing; what the
//!   controller slows down for and checks collisions in.
//!
//! Both hand out a plain [`Costmap`]; [`cost_at`] reads it at a world point.

mod global;
mod local;
mod observe;

pub use global::{GlobalCostmap, GlobalCostmapConfig};
pub use local::{LocalCostmap, LocalCostmapConfig};
pub use observe::{bumper_points, ObstacleObservation, ScanObservationConfig};

use sweeper_map::costmap::{Costmap, CostmapConfig};

/// The inflation both costmaps use by default: costmap_2d's defaults
/// (0.55 m inflation radius, decay 10) with an inscribed radius of the
/// Kobuki's 0.177 m body plus half a 5 cm cell. costmap_2d measures to
/// cell centres, but an obstacle fills its whole square cell: a centre
/// just outside 0.177 m of an obstacle cell's centre puts the body up to
/// half a cell into that square (the simulator, like a real wall, stops it
/// there and the bumper fires). With the half cell, a robot kept out of
/// the inscribed zone clears an obstacle square it passes side-on.
pub fn default_inflation() -> CostmapConfig {
    CostmapConfig {
        robot_radius_m: CostmapConfig::default().robot_radius_m + 0.025,
        ..CostmapConfig::default()
    }
}

/// Layer flags of a marked cell: seen by a scan (cleared by rays) and hit
/// by the bumper (kept: rays pass over what only the bumper finds).
pub(crate) const SCAN: u8 = 1;
pub(crate) const BUMP: u8 = 2;
use sweeper_map::GridCell;

/// The cost of the costmap cell holding the world point (x, y), `None`
/// outside the costmap.
pub fn cost_at(costmap: &Costmap, x: f64, y: f64) -> Option<u8> {
    let cell = world_to_cell(costmap, x, y)?;
    costmap.get(cell)
}

/// The costmap cell holding the world point (x, y), `None` outside.
pub fn world_to_cell(costmap: &Costmap, x: f64, y: f64) -> Option<GridCell> {
    let o = costmap.origin();
    let (s, c) = o.yaw.sin_cos();
    let (dx, dy) = (x - o.x, y - o.y);
    let gx = (c * dx + s * dy) / costmap.resolution_m();
    let gy = (-s * dx + c * dy) / costmap.resolution_m();
    if !(gx >= 0.0 && gy >= 0.0) {
        return None;
    }
    let (col, row) = (gx.floor() as usize, gy.floor() as usize);
    (col < costmap.width() && row < costmap.height()).then_some(GridCell { col, row })
}
