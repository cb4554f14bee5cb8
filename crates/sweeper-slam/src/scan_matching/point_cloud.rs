//! A scan as the correlative matchers see it: beam endpoints in the robot
//! frame, thinned to one per voxel so dense close-range walls do not
//! outvote far ones.

use sweeper_map::Pose2;
use sweeper_sense::LaserScan;

/// A scan's endpoints in the robot frame, thinned.
#[derive(Debug, Clone, Default)]
pub struct NodeCloud {
    pub pts: Vec<(f64, f64)>,
}

impl NodeCloud {
    /// Endpoints of `scan` taken from laser pose `offset` on the robot.
    pub fn from_scan(scan: &LaserScan, offset: &Pose2, max_range_m: f64, voxel_m: f64) -> Self {
        let max_r = scan.range_max.min(max_range_m);
        let mut seen = std::collections::HashSet::new();
        let mut pts = Vec::new();
        for (i, &r) in scan.ranges.iter().enumerate() {
            let r = r as f64;
            if !r.is_finite() || r <= scan.range_min.max(0.02) || r >= max_r {
                continue;
            }
            let b = scan.angle(i);
            let (x, y) = offset.transform_point(r * b.cos(), r * b.sin());
            let key = ((x / voxel_m).floor() as i64, (y / voxel_m).floor() as i64);
            if seen.insert(key) {
                pts.push((x, y));
            }
        }
        NodeCloud { pts }
    }
}
