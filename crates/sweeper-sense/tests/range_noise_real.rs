//! `RangeNoise::estimate` on real Kinect v1 frames (TUM RGB-D Freiburg 2,
//! Sturm et al. 2012, CC BY 4.0, from ../shared/data/depth/): every image
//! row turned into a scan as depthimage_to_laserscan turns its one row, and
//! the noise read from those scans must grow with range the way the
//! Kinect's is known to (Nguyen et al. 2012: σ(z) = 0.0012 + 0.0019·(z −
//! 0.4)² m; Khoshelham & Oude Elberink 2012: ∝ z²), not stay flat.

mod common;

use common::{frames, TUM_UNITS_PER_M};
use sweeper_sense::depth::{
    read_depth_file, CameraIntrinsics, DepthToScan, DepthToScanConfig, ScanRows,
};
use sweeper_sense::RangeNoise;

#[test]
fn real_kinect_frames_show_a_noise_growing_with_the_square_of_range() {
    let Some(paths) = frames() else { return };
    // Freiburg 2 intrinsics (shared/README.md).
    let cam =
        CameraIntrinsics::new(640, 480, 520.908620, 521.007327, 325.141442, 249.701764).unwrap();
    let mut scans = Vec::new();
    for p in &paths {
        let img = read_depth_file(p, TUM_UNITS_PER_M).unwrap();
        for row in 0..480 {
            let cfg = DepthToScanConfig {
                rows: ScanRows::Band {
                    first_row: row,
                    rows: 1,
                },
                ..DepthToScanConfig::default()
            };
            scans.push(DepthToScan::new(&cam, &cfg).unwrap().convert(&img).unwrap());
        }
    }
    let n = RangeNoise::estimate(&scans);
    let nguyen = |z: f64| 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
    println!(
        "{n:?}: σ(1 m) {:.4} m, σ(2 m) {:.4} m, σ(3 m) {:.4} m (Nguyen {:.4} / {:.4} / {:.4})",
        n.sigma_at(1.0),
        n.sigma_at(2.0),
        n.sigma_at(3.0),
        nguyen(1.0),
        nguyen(2.0),
        nguyen(3.0)
    );
    assert!(n.observed_to_m >= 2.0, "{n:?}");
    assert!(n.growth_per_m > 0.0, "{n:?}");
    // Within a factor of two of the published model where the frames have
    // surfaces (1–3 m).
    for z in [1.5, 2.5] {
        let (got, want) = (n.sigma_at(z), nguyen(z));
        assert!(
            got > 0.5 * want && got < 2.0 * want,
            "at {z} m: {got} against {want}"
        );
    }
}
