//! `sweeper depth2scan`: one depth image → one laser scan, as
//! depthimage_to_laserscan computes it (see `sweeper_sense::depth::convert`).

use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use sweeper_map::render::{colors, Picture, Rgb};
use sweeper_sense::depth::{
    read_depth_file, CameraIntrinsics, DepthFileFormat, DepthImage, DepthToScan, DepthToScanConfig,
    KinectResolution, KinectV1, ScanRows,
};
use sweeper_sense::LaserScan;

#[derive(clap::Args)]
pub struct Depth2ScanArgs {
    /// Depth image: 16-bit PNG or binary PGM (raw / --depth-scale = metres,
    /// 0 = no data) or grayscale PFM in float metres
    pub depth: PathBuf,
    /// ROS camera_info YAML (image_width, image_height, camera_matrix)
    #[arg(long, value_name = "CAMERA.yaml")]
    pub camera: Option<PathBuf>,
    /// Focal length along u, pixels (with --fy, --cx, --cy instead of --camera)
    #[arg(long, allow_negative_numbers = true)]
    pub fx: Option<f64>,
    /// Focal length along v, pixels
    #[arg(long, allow_negative_numbers = true)]
    pub fy: Option<f64>,
    /// Principal point column, pixels
    #[arg(long, allow_negative_numbers = true)]
    pub cx: Option<f64>,
    /// Principal point row, pixels
    #[arg(long, allow_negative_numbers = true)]
    pub cy: Option<f64>,
    /// Use the Kinect v1 preset (57°x43° field of view, thesis table 3.1) at
    /// the image's size (640x480 or 320x240) instead of a calibration
    #[arg(long)]
    pub kinect: bool,
    /// Raw 16-bit units per metre: 1000 for OpenNI/Kinect millimetres, 5000
    /// for TUM RGB-D (ignored for PFM)
    #[arg(
        long,
        default_value_t = 1000.0,
        value_name = "S",
        allow_negative_numbers = true
    )]
    pub depth_scale: f64,
    /// Image rows used per beam (depthimage_to_laserscan default 1), picked
    /// as depthimage_to_laserscan picks them: from (int)(cy − H/2), H/2 in
    /// integers; refused, as there, when H/2 exceeds cy or height − cy
    #[arg(long, default_value_t = 1, value_name = "H")]
    pub scan_height: u32,
    /// Use the explicit band of --scan-height rows starting at this row (0 = top)
    #[arg(long, value_name = "ROW")]
    pub first_row: Option<u32>,
    /// Use the --scan-height rows whose centres are nearest cy instead,
    /// shifted inside the image (so H = image height uses every row)
    #[arg(long, conflicts_with = "first_row")]
    pub center_rows: bool,
    /// Nearest accepted range, metres (depthimage_to_laserscan default 0.45)
    #[arg(
        long,
        default_value_t = 0.45,
        value_name = "M",
        allow_negative_numbers = true
    )]
    pub range_min: f64,
    /// Farthest accepted range, metres (depthimage_to_laserscan default 10)
    #[arg(
        long,
        default_value_t = 10.0,
        value_name = "M",
        allow_negative_numbers = true
    )]
    pub range_max: f64,
    /// Number of beams (default: one per image column)
    #[arg(long, value_name = "N")]
    pub beams: Option<usize>,
    /// Print the scan as one JSON object (no return = null)
    #[arg(long)]
    pub json: bool,
    /// Draw the depth image with the rows used and the scan in top view
    #[arg(short = 'o', long = "output", value_name = "scan.png")]
    pub output: Option<PathBuf>,
}

pub fn run(args: Depth2ScanArgs) -> anyhow::Result<()> {
    let depth_path = &args.depth;
    // Fail on a bad extension before reading anything else.
    let format = DepthFileFormat::from_path(depth_path)
        .with_context(|| format!("{}", depth_path.display()))?;
    let image = read_depth_file(depth_path, args.depth_scale)
        .with_context(|| format!("{}", depth_path.display()))?;
    let camera = camera(&args, &image)?;
    let config = DepthToScanConfig {
        range_min_m: args.range_min,
        range_max_m: args.range_max,
        rows: match args.first_row {
            Some(first_row) => ScanRows::Band {
                first_row,
                rows: args.scan_height,
            },
            None if args.center_rows => ScanRows::Centered {
                scan_height: args.scan_height,
            },
            None => ScanRows::Ros {
                scan_height: args.scan_height,
            },
        },
        beams: args.beams,
    };
    let conv =
        DepthToScan::new(&camera, &config).with_context(|| format!("{}", depth_path.display()))?;
    let scan = conv
        .convert(&image)
        .with_context(|| format!("{}", depth_path.display()))?;

    if let Some(out) = &args.output {
        let scale = if format.is_scaled() {
            Some(args.depth_scale)
        } else {
            None
        };
        draw(&image, &conv, &scan, scale)
            .and_then(|pic| pic.save_png(out).map_err(anyhow::Error::from))
            .with_context(|| format!("{}", out.display()))?;
    }
    if args.json {
        println!("{}", scan_json(&scan, &conv));
    } else {
        print_summary(&scan, &conv, depth_path);
    }
    Ok(())
}

/// Intrinsics from exactly one of --camera, --fx/--fy/--cx/--cy, --kinect.
fn camera(args: &Depth2ScanArgs, image: &DepthImage) -> anyhow::Result<CameraIntrinsics> {
    let manual = [args.fx, args.fy, args.cx, args.cy];
    let any_manual = manual.iter().any(Option::is_some);
    let sources = args.camera.is_some() as u8 + any_manual as u8 + args.kinect as u8;
    if sources != 1 {
        bail!("give exactly one camera model: --camera CAMERA.yaml, or --fx --fy --cx --cy, or --kinect");
    }
    if let Some(path) = &args.camera {
        let cam = CameraIntrinsics::load_camera_info(path)
            .with_context(|| format!("{}", path.display()))?;
        return Ok(cam);
    }
    if args.kinect {
        let res = match (image.width(), image.height()) {
            (640, 480) => KinectResolution::Vga,
            (320, 240) => KinectResolution::Qvga,
            (w, h) => bail!(
                "{}: --kinect needs a 640x480 or 320x240 image, this one is {w}x{h}",
                args.depth.display()
            ),
        };
        return Ok(KinectV1::intrinsics(res));
    }
    let [Some(fx), Some(fy), Some(cx), Some(cy)] = manual else {
        bail!("--fx, --fy, --cx and --cy must be given together");
    };
    CameraIntrinsics::new(image.width(), image.height(), fx, fy, cx, cy)
        .context("--fx/--fy/--cx/--cy")
}

/// The shortest decimal that reads back as this f32 (so 1.2 prints as 1.2,
/// not 1.2000000476837158).
fn short(v: f32) -> serde_json::Value {
    if v.is_finite() {
        v.to_string()
            .parse::<f64>()
            .ok()
            .and_then(serde_json::Number::from_f64)
            .map_or(serde_json::Value::Null, serde_json::Value::Number)
    } else {
        serde_json::Value::Null
    }
}

fn scan_json(scan: &LaserScan, conv: &DepthToScan) -> serde_json::Value {
    let rows = conv.rows();
    serde_json::json!({
        "angle_min": scan.angle_min,
        "angle_max": scan.angle_max,
        "angle_increment": scan.angle_increment,
        "range_min": scan.range_min,
        "range_max": scan.range_max,
        "ranges": scan.ranges.iter().map(|&r| short(r)).collect::<Vec<_>>(),
        "rows": [rows.start, rows.end],
        "image_width": conv.camera().width,
        "image_height": conv.camera().height,
        "valid_beams": scan.ranges.iter().filter(|r| r.is_finite()).count(),
    })
}

fn print_summary(scan: &LaserScan, conv: &DepthToScan, path: &Path) {
    let rows = conv.rows();
    let valid = scan.ranges.iter().filter(|r| r.is_finite()).count();
    println!(
        "{}: {}x{} image, rows {}..{} ({} used)",
        path.display(),
        conv.camera().width,
        conv.camera().height,
        rows.start,
        rows.end,
        rows.len()
    );
    println!(
        "scan: {} beams from {:.4} to {:.4} rad (increment {:.6} rad), range {}..{} m, {valid} with a return",
        scan.ranges.len(),
        scan.angle_min,
        scan.angle_max,
        scan.angle_increment,
        scan.range_min,
        scan.range_max
    );
    let nearest = scan
        .ranges
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_finite())
        .min_by(|a, b| a.1.total_cmp(b.1));
    let farthest = scan
        .ranges
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_finite())
        .max_by(|a, b| a.1.total_cmp(b.1));
    if let (Some((i, r)), Some((j, f))) = (nearest, farthest) {
        println!(
            "nearest {r:.3} m at {:.2}°, farthest {f:.3} m at {:.2}°",
            scan.angle(i).to_degrees(),
            scan.angle(j).to_degrees()
        );
    }
}

const NO_DATA: Rgb = [40, 60, 140];
const BAND: Rgb = [255, 40, 40];

/// Left: the depth image in gray (near bright, far dark, no data blue) with
/// the rows used marked red; right: the scan seen from above, forward up and
/// left on the left, as the depth image shows it.
fn draw(
    image: &DepthImage,
    conv: &DepthToScan,
    scan: &LaserScan,
    units_per_m: Option<f64>,
) -> anyhow::Result<Picture> {
    let (w, h) = (image.width(), image.height());
    // Gray scale stretched over the valid depths present.
    let (near, far) = image
        .data()
        .iter()
        .copied()
        .filter(|&z| DepthImage::is_valid_depth(z))
        .fold((f32::INFINITY, 0.0f32), |(a, b), z| (a.min(z), b.max(z)));
    let span = (far - near).max(1e-3);
    let mut rgb = Vec::with_capacity(image.data().len() * 3);
    for &z in image.data() {
        if DepthImage::is_valid_depth(z) {
            let g = (240.0 - 210.0 * ((z - near) / span).clamp(0.0, 1.0)) as u8;
            rgb.extend_from_slice(&[g, g, g]);
        } else {
            rgb.extend_from_slice(&NO_DATA);
        }
    }
    let mut left = Picture::from_rgb(w, h, &rgb)?;
    let rows = conv.rows();
    let (top, bottom) = (rows.start as f32, rows.end as f32);
    left.rect_px(0.0, top, w as f32, bottom - top, BAND, 0.2);
    left.line_px(0.0, top, w as f32, top, BAND, 1.0);
    left.line_px(0.0, bottom, w as f32, bottom, BAND, 1.0);
    let dot = (h as f32 / 240.0).max(1.0);
    let label = match units_per_m {
        Some(s) => format!("ROWS {}-{}  SCALE {s}", rows.start, rows.end - 1),
        None => format!("ROWS {}-{}", rows.start, rows.end - 1),
    };
    left.rect_px(
        2.0,
        2.0,
        label.len() as f32 * 4.0 * dot + 4.0,
        7.0 * dot,
        [255, 255, 255],
        0.8,
    );
    left.text(4.0, 3.0, &label, colors::TEXT, dot);

    // Top view in the picture's world frame: X = −y_laser (right), Y = x_laser (forward).
    let reach = scan
        .ranges
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .fold(0.0f32, f32::max)
        .max(1.0) as f64
        * 1.1;
    let side = scan
        .angle_min
        .abs()
        .max(scan.angle_max.abs())
        .min(1.5)
        .sin()
        * reach
        + 0.3;
    let px_per_m = h as f64 / (reach + 0.3);
    let mut right = Picture::for_extent(-side, -0.15, side, reach + 0.15, px_per_m, colors::FREE)?;
    let to_pic = |r: f64, a: f64| (-r * a.sin(), r * a.cos());
    for a in [scan.angle_min, scan.angle_max] {
        right.polyline(&[(0.0, 0.0), to_pic(reach, a)], colors::UNKNOWN, 1.0);
    }
    for ring in 1..=(reach as usize) {
        let arc: Vec<(f64, f64)> = (0..=32)
            .map(|k| {
                let a = scan.angle_min + (scan.angle_max - scan.angle_min) * k as f64 / 32.0;
                to_pic(ring as f64, a)
            })
            .collect();
        right.polyline(&arc, colors::UNKNOWN, 1.0);
        let (lx, ly) = right.world_to_px(0.0, ring as f64);
        right.text(
            lx + 3.0,
            ly + 3.0,
            &format!("{ring} m"),
            [150, 150, 150],
            dot,
        );
    }
    for (i, &r) in scan.ranges.iter().enumerate() {
        if r.is_finite() {
            let (x, y) = to_pic(r as f64, scan.angle(i));
            right.disc(x, y, 1.6, colors::SCAN);
        }
    }
    right.disc(0.0, 0.0, 4.0, colors::START);
    right.scale_bar();
    Ok(Picture::hstack(&[&left, &right], 8, [255, 255, 255])?)
}
