//! depth_to_scan on real Kinect v1 frames: TUM RGB-D Freiburg 2 (Sturm et al.,
//! IROS 2012, CC BY 4.0), from ../shared/data/depth/. The scan is checked
//! beam by beam against a direct, pixel-by-pixel evaluation of the thesis's
//! eqs. 3.7–3.10 written here independently of the library, and against
//! plain geometric facts of the frame.

mod common;

use common::{frames, TUM_UNITS_PER_M};
use std::path::Path;
use sweeper_sense::depth::{
    depth_to_scan, read_depth_file, CameraIntrinsics, DepthToScan, DepthToScanConfig, ScanRows,
};
use sweeper_sense::LaserScan;

// Freiburg 2 intrinsics (depth registered to RGB) and depth scale, from
// shared/README.md.
const FX: f64 = 520.908620;
const FY: f64 = 521.007327;
const CX: f64 = 325.141442;
const CY: f64 = 249.701764;

/// Raw 16-bit samples read with the image crate directly (not through the
/// library's reader).
fn raw_u16(path: &Path) -> (u32, u32, Vec<u16>) {
    let img = image::open(path).unwrap().into_luma16();
    let (w, h) = img.dimensions();
    (w, h, img.into_raw())
}

fn camera() -> CameraIntrinsics {
    CameraIntrinsics::new(640, 480, FX, FY, CX, CY).unwrap()
}

/// The reference: every pixel (u, v) of `rows` with depth z (metres):
/// x = (u − cx)·z/fx (3.7), θ = −atan2(x, z) (3.8, laser frame: left
/// positive), n = ⌊(θ − α)/Δ⌋ (3.9 over N − 1 intervals), r = √(x² + z²)
/// (3.10); keep the nearest r in [rmin, rmax] per beam.
fn reference(
    raw: &[u16],
    w: usize,
    rows: std::ops::Range<usize>,
    beams: usize,
    rmin: f64,
    rmax: f64,
) -> (f64, f64, Vec<f64>) {
    let alpha = -((w as f64 - 1.0 - CX) / FX).atan();
    let beta = (CX / FX).atan();
    let delta = (beta - alpha) / (beams as f64 - 1.0);
    let mut out = vec![f64::INFINITY; beams];
    for v in rows {
        for u in 0..w {
            let d = raw[v * w + u];
            if d == 0 {
                continue;
            }
            let z = d as f64 / TUM_UNITS_PER_M;
            let x = (u as f64 - CX) * z / FX;
            let theta = -x.atan2(z);
            let n = (((theta - alpha) / delta) + 1e-9)
                .floor()
                .clamp(0.0, beams as f64 - 1.0) as usize;
            let r = (x * x + z * z).sqrt();
            if r >= rmin && r <= rmax && r < out[n] {
                out[n] = r;
            }
        }
    }
    (alpha, beta, out)
}

fn compare(scan: &LaserScan, alpha: f64, beta: f64, want: &[f64]) {
    assert!((scan.angle_min - alpha).abs() < 1e-12);
    assert!((scan.angle_max - beta).abs() < 1e-12);
    assert_eq!(scan.ranges.len(), want.len());
    for (i, (&got, &w)) in scan.ranges.iter().zip(want).enumerate() {
        if w.is_finite() {
            assert!(
                (got as f64 - w).abs() < 2e-6,
                "beam {i}: {got} vs reference {w}"
            );
        } else {
            assert_eq!(
                got,
                f32::INFINITY,
                "beam {i}: {got}, reference has no return"
            );
        }
    }
}

#[test]
fn tum_frames_agree_beam_by_beam_with_direct_evaluation() {
    let Some(files) = frames() else { return };
    let cam = camera();
    for file in &files {
        let (w, h, raw) = raw_u16(file);
        assert_eq!((w, h), (640, 480));
        let img = read_depth_file(file, TUM_UNITS_PER_M).unwrap();
        let cases = [
            (ScanRows::Centered { scan_height: 1 }, 250..251, None),
            (ScanRows::Centered { scan_height: 480 }, 0..480, None),
            (ScanRows::Centered { scan_height: 40 }, 230..270, None),
            (
                ScanRows::Band {
                    first_row: 300,
                    rows: 120,
                },
                300..420,
                Some(180),
            ),
            (
                ScanRows::Centered { scan_height: 100 },
                200..300,
                Some(1000),
            ),
        ];
        for (rows, expect_rows, beams) in cases {
            for (rmin, rmax) in [(0.45, 10.0), (0.8, 6.0), (0.0, 2.0)] {
                let cfg = DepthToScanConfig {
                    range_min_m: rmin,
                    range_max_m: rmax,
                    rows,
                    beams,
                };
                let conv = DepthToScan::new(&cam, &cfg).unwrap();
                assert_eq!(conv.rows(), expect_rows.clone());
                let scan = conv.convert(&img).unwrap();
                assert_eq!(scan, depth_to_scan(&img, &cam, &cfg).unwrap());
                let (a, b, want) = reference(
                    &raw,
                    640,
                    expect_rows.start as usize..expect_rows.end as usize,
                    beams.unwrap_or(640),
                    rmin,
                    rmax,
                );
                compare(&scan, a, b, &want);
            }
        }
    }
}

#[test]
fn tum_frames_valid_beams_and_nearest_return_come_from_the_band_pixels() {
    let Some(files) = frames() else { return };
    let cam = camera();
    for file in &files {
        let (_, _, raw) = raw_u16(file);
        let img = read_depth_file(file, TUM_UNITS_PER_M).unwrap();
        // About a third of the pixels have no data (shared/README.md).
        let holes = raw.iter().filter(|&&d| d == 0).count() as f64 / raw.len() as f64;
        assert!((0.1..0.6).contains(&holes), "hole fraction {holes}");
        for h in [1u32, 20, 480] {
            let cfg = DepthToScanConfig::default().with_centered_rows(h);
            let conv = DepthToScan::new(&cam, &cfg).unwrap();
            let scan = conv.convert(&img).unwrap();
            let rows = conv.rows();
            // Valid beams are exactly the beams of the columns that have a
            // pixel in range in the band.
            let mut expect_valid = vec![false; scan.ranges.len()];
            let mut nearest = (f64::INFINITY, 0u32);
            for v in rows.clone() {
                for u in 0..640u32 {
                    let d = raw[(v * 640 + u) as usize];
                    if d == 0 {
                        continue;
                    }
                    let z = d as f64 / TUM_UNITS_PER_M;
                    let r = z * (1.0 + ((u as f64 - CX) / FX).powi(2)).sqrt();
                    if (0.45..=10.0).contains(&r) {
                        expect_valid[conv.column_beam(u).unwrap()] = true;
                        if r < nearest.0 {
                            nearest = (r, u);
                        }
                    }
                }
            }
            let valid = scan.ranges.iter().filter(|r| r.is_finite()).count();
            let want_valid = expect_valid.iter().filter(|&&b| b).count();
            assert_eq!(valid, want_valid);
            assert!(
                valid > 300,
                "{valid} valid beams in {} with {h} rows",
                file.display()
            );
            for (i, r) in scan.ranges.iter().enumerate() {
                assert_eq!(r.is_finite(), expect_valid[i], "beam {i}");
            }
            // The nearest range of the scan is the band's nearest valid
            // pixel, on that pixel's beam, at that pixel's bearing.
            let (i_min, r_min) = scan
                .ranges
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .unwrap();
            assert!((*r_min as f64 - nearest.0).abs() < 2e-6);
            assert_eq!(scan.ranges[conv.column_beam(nearest.1).unwrap()], *r_min);
            let bearing = -((nearest.1 as f64 - CX) / FX).atan();
            assert!((scan.angle(i_min) - bearing).abs() <= scan.angle_increment + 1e-12);
            // More rows can only bring beams nearer.
            if h > 1 {
                let one = depth_to_scan(&img, &cam, &DepthToScanConfig::default()).unwrap();
                for (a, b) in scan.ranges.iter().zip(&one.ranges) {
                    assert!(a <= b);
                }
            }
        }
    }
}
