//! Converts one 640×480 TUM frame N times and prints the mean time per frame:
//! `cargo run --release -p sweeper-sense --example depth_to_scan_loop -- N SCAN_HEIGHT [MODE]`,
//! MODE `convert` (default: a prepared conversion per frame), `oneshot`
//! (`DepthToScan::new` + convert per frame, no caching) or `from_u16` (raw
//! 16-bit frame → metres only).
//! For timing the whole process from outside (e.g. `/usr/bin/time -v`), where
//! CPU time is what counts on a shared machine.

use std::path::Path;
use std::time::Instant;
use sweeper_sense::depth::{
    read_depth_file, CameraIntrinsics, DepthImage, DepthToScan, DepthToScanConfig,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().as_deref().unwrap_or("10000").parse()?;
    let h: u32 = args.next().as_deref().unwrap_or("480").parse()?;
    let mode = args.next().unwrap_or_else(|| "convert".into());
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/depth/tum_fr2_1_depth.png");
    let img = read_depth_file(&path, 5000.0)?;
    let cam = CameraIntrinsics::new(640, 480, 520.908620, 521.007327, 325.141442, 249.701764)?;
    let cfg = DepthToScanConfig::default().with_centered_rows(h);
    let conv = DepthToScan::new(&cam, &cfg)?;
    let raw = sweeper_sense::depth::file::to_u16(&img, 5000.0)?;
    let mut scan = conv.empty_scan();
    let t = Instant::now();
    let mut valid = 0usize;
    for _ in 0..n {
        match mode.as_str() {
            "convert" => conv.convert_into(std::hint::black_box(&img), &mut scan)?,
            "oneshot" => {
                let c = DepthToScan::new(std::hint::black_box(&cam), &cfg)?;
                c.convert_into(&img, &mut scan)?
            }
            "from_u16" => {
                let d = DepthImage::from_u16(640, 480, std::hint::black_box(&raw), 5000.0)?;
                valid += d.data().len() - scan.ranges.len();
            }
            other => return Err(format!("unknown mode {other:?}").into()),
        }
        valid += scan.ranges.iter().filter(|r| r.is_finite()).count();
    }
    let dt = t.elapsed();
    println!(
        "{n} frames, scan_height {h}, {mode}: {:.3} us/frame wall, checksum {}",
        dt.as_secs_f64() * 1e6 / n.max(1) as f64,
        valid / n.max(1)
    );
    Ok(())
}
