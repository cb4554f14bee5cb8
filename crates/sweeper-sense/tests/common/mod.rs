//! Shared by the tests on real Kinect frames: where the TUM RGB-D Freiburg 2
//! depth frames are (../shared/data/depth/) and their depth scale.

use std::path::PathBuf;

/// TUM RGB-D depth PNGs store 5000 units per metre (shared/README.md).
pub const TUM_UNITS_PER_M: f64 = 5000.0;

/// The two frames, or `None` (SKIP outside CI) when shared/ lacks them.
pub fn frames() -> Option<Vec<PathBuf>> {
    ["tum_fr2_1_depth.png", "tum_fr2_2_depth.png"]
        .iter()
        .map(|f| sweeper_testkit::shared_data(&format!("depth/{f}")))
        .collect()
}
