//! Depth image → laser scan on a 640×480 frame (issue 4 targets: < 0.2 ms
//! with scan_height 480, < 20 µs with scan_height 1, one core).
//!
//! Uses the real TUM Freiburg 2 frame from ../shared/data/depth/ when present
//! (a synthetic wall otherwise); the millimetre rows (ROS 16UC1) use the same
//! frame rescaled to mm. Run: `cargo bench -p sweeper-sense --bench depth_to_scan`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::path::Path;
use sweeper_sense::depth::{
    depth_to_scan, read_depth_file, CameraIntrinsics, DepthImage, DepthImageMm, DepthToScan,
    DepthToScanConfig,
};

fn frame() -> DepthImage {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/depth/tum_fr2_1_depth.png");
    match read_depth_file(&path, 5000.0) {
        Ok(img) => img,
        Err(e) => {
            eprintln!(
                "SKIP real frame ({}: {e}); using a synthetic wall",
                path.display()
            );
            DepthImage::filled(640, 480, 2.0)
        }
    }
}

fn bench(c: &mut Criterion) {
    let cam = CameraIntrinsics::new(640, 480, 520.908620, 521.007327, 325.141442, 249.701764)
        .expect("valid intrinsics");
    let img = frame();
    let raw = sweeper_sense::depth::file::to_u16(&img, 5000.0).expect("scale");
    // The frame as an OpenNI driver would publish it: millimetres.
    let mm = DepthImageMm::new(640, 480, raw.iter().map(|&r| r / 5).collect()).expect("size");
    for h in [480u32, 1] {
        let cfg = DepthToScanConfig::default().with_centered_rows(h);
        // depth_to_scan keeps the last prepared conversion, so this is the
        // per-frame cost of a stream from one camera.
        c.bench_function(&format!("depth_to_scan 640x480 scan_height {h}"), |b| {
            b.iter(|| depth_to_scan(black_box(&img), &cam, &cfg).expect("converts"))
        });
        let conv = DepthToScan::new(&cam, &cfg).expect("config");
        let mut scan = conv.empty_scan();
        c.bench_function(&format!("prepared convert 640x480 scan_height {h}"), |b| {
            b.iter(|| {
                conv.convert_into(black_box(&img), &mut scan)
                    .expect("converts")
            })
        });
        c.bench_function(
            &format!("DepthToScan::convert_mm 640x480 scan_height {h}"),
            |b| {
                b.iter(|| {
                    conv.convert_mm_into(black_box(&mm), &mut scan)
                        .expect("converts")
                })
            },
        );
        // What convert_mm saves: turning the whole image into metres first.
        c.bench_function(
            &format!("DepthImageMm::to_metres + convert 640x480 scan_height {h}"),
            |b| {
                b.iter(|| {
                    conv.convert_into(&black_box(&mm).to_metres(), &mut scan)
                        .expect("converts")
                })
            },
        );
    }
    let cfg = DepthToScanConfig::default();
    c.bench_function(
        "DepthToScan::new 640 columns (first frame of a camera)",
        |b| b.iter(|| DepthToScan::new(black_box(&cam), &cfg).expect("config")),
    );
    c.bench_function("DepthImage::from_u16 640x480", |b| {
        b.iter(|| DepthImage::from_u16(640, 480, black_box(&raw), 5000.0).expect("size"))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
