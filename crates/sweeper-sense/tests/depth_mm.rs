//! 16-bit millimetre images (ROS 16UC1) through `DepthToScan::convert_mm` on
//! real Kinect v1 frames: TUM RGB-D Freiburg 2 (Sturm et al., IROS 2012,
//! CC BY 4.0) from ../shared/data/depth/. TUM stores 5000 units per metre,
//! not millimetres, so each frame is first rescaled to millimetres
//! (raw · 1000 / 5000, truncated), as an OpenNI driver would have published
//! it; the millimetre path must then give the scan of its metre image bit for
//! bit, and stay within the 1 mm quantisation of the original frame's scan.

mod common;

use common::{frames, TUM_UNITS_PER_M};
use std::path::Path;
use sweeper_sense::depth::{
    read_depth_file, CameraIntrinsics, DepthImageMm, DepthToScan, DepthToScanConfig, ScanRows,
};

fn camera() -> CameraIntrinsics {
    // Freiburg 2 intrinsics (shared/README.md).
    CameraIntrinsics::new(640, 480, 520.908620, 521.007327, 325.141442, 249.701764).unwrap()
}

/// The frame's raw samples rescaled to millimetres.
fn frame_mm(path: &Path) -> DepthImageMm {
    let img = image::open(path).unwrap().into_luma16();
    let (w, h) = img.dimensions();
    let mm = img
        .into_raw()
        .into_iter()
        .map(|raw| (raw as u32 * 1000 / 5000) as u16)
        .collect();
    DepthImageMm::new(w, h, mm).unwrap()
}

#[test]
fn tum_frames_in_mm_give_the_metre_scan_bit_for_bit() {
    let Some(files) = frames() else { return };
    let cam = camera();
    for file in &files {
        let mm = frame_mm(file);
        let metres = mm.to_metres();
        assert_eq!(metres.valid_count(), mm.valid_count());
        let original = read_depth_file(file, TUM_UNITS_PER_M).unwrap();
        let row_choices = [
            ScanRows::Centered { scan_height: 1 },
            ScanRows::Centered { scan_height: 480 },
            ScanRows::Centered { scan_height: 40 },
            ScanRows::Ros { scan_height: 1 },
            ScanRows::Ros { scan_height: 100 },
            ScanRows::Band {
                first_row: 300,
                rows: 120,
            },
        ];
        for rows in row_choices {
            for beams in [None, Some(180), Some(1000)] {
                for (rmin, rmax) in [(0.45, 10.0), (0.8, 6.0), (0.0, 2.0), (1.2, 3.5)] {
                    let cfg = DepthToScanConfig {
                        range_min_m: rmin,
                        range_max_m: rmax,
                        rows,
                        beams,
                    };
                    let conv = DepthToScan::new(&cam, &cfg).unwrap();
                    let want = conv.convert(&metres).unwrap();
                    let got = conv.convert_mm(&mm).unwrap();
                    assert_eq!(got.angle_min, want.angle_min);
                    assert_eq!(got.angle_increment, want.angle_increment);
                    let got_bits: Vec<u32> = got.ranges.iter().map(|r| r.to_bits()).collect();
                    let want_bits: Vec<u32> = want.ranges.iter().map(|r| r.to_bits()).collect();
                    assert_eq!(got_bits, want_bits, "{} {cfg:?}", file.display());
                    let mut reused = conv.empty_scan();
                    conv.convert_mm_into(&mm, &mut reused).unwrap();
                    assert_eq!(reused, got);
                    // Against the frame at its full 0.2 mm resolution: the
                    // same beams return (away from the range limits) and
                    // agree within the 1 mm truncation times r/z (< 1.3).
                    let fine = conv.convert(&original).unwrap();
                    let (mut both, mut only_one) = (0, 0);
                    for (a, b) in got.ranges.iter().zip(&fine.ranges) {
                        match (a.is_finite(), b.is_finite()) {
                            (true, true) => {
                                both += 1;
                                // A pixel the truncation moved across a
                                // range limit changes the beam's winner.
                                let near_limit = |r: f32| {
                                    (r as f64 - rmin).abs() < 1.3e-3
                                        || (r as f64 - rmax).abs() < 1.3e-3
                                };
                                if near_limit(*a) || near_limit(*b) {
                                    continue;
                                }
                                assert!(
                                    (*a - *b).abs() <= 1.3e-3,
                                    "{a} vs {b} in {}",
                                    file.display()
                                );
                            }
                            (false, false) => {}
                            _ => only_one += 1,
                        }
                    }
                    assert!(both > 100, "{both} common returns for {cfg:?}");
                    assert!(only_one * 50 <= both, "{only_one} vs {both}");
                }
            }
        }
    }
}

/// What a 16UC1 pixel means, checked from the definition (metres = mm /
/// 1000, computed in f64 here) rather than from the library's own formula:
/// every millimetre value becomes the f32 nearest to mm / 1000, and 0 is
/// no data.
#[test]
fn millimetre_pixels_become_the_nearest_f32_metres_and_0_is_no_data() {
    let all: Vec<u16> = (0..=u16::MAX).collect();
    let metres = DepthImageMm::new(256, 256, all.clone())
        .unwrap()
        .to_metres();
    assert_eq!(
        metres.valid_count(),
        all.len() - 1,
        "only the 0 pixel is no data"
    );
    for (&mm, &z) in all.iter().zip(metres.data()).skip(1) {
        let exact = mm as f64 / 1000.0;
        let err = (z as f64 - exact).abs();
        for neighbour in [
            f32::from_bits(z.to_bits() + 1),
            f32::from_bits(z.to_bits() - 1),
        ] {
            assert!(
                err <= (neighbour as f64 - exact).abs(),
                "{mm} mm -> {z} m, but {neighbour} is nearer to {exact}"
            );
        }
    }
}
