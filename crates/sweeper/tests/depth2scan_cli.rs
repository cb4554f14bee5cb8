//! `sweeper depth2scan` run as a user runs it, on the real TUM Freiburg 2
//! Kinect frames in ../shared/data/depth/ (Sturm et al., IROS 2012, CC BY 4.0)
//! and on broken input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use sweeper_sense::depth::{
    depth_to_scan, file, read_depth_file, CameraIntrinsics, DepthImage, DepthToScanConfig, ScanRows,
};

const TUM: [&str; 8] = [
    "--fx",
    "520.908620",
    "--fy",
    "521.007327",
    "--cx",
    "325.141442",
    "--cy",
    "249.701764",
];

fn tum_frame() -> Option<PathBuf> {
    sweeper_testkit::shared_data("depth/tum_fr2_1_depth.png")
}

fn sweeper(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .arg("depth2scan")
        .args(args)
        .output()
        .expect("run sweeper")
}

fn tum_camera() -> CameraIntrinsics {
    CameraIntrinsics::new(640, 480, 520.908620, 521.007327, 325.141442, 249.701764).unwrap()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// JSON ranges back to f32 (null = no return = +∞).
fn ranges(v: &serde_json::Value) -> Vec<f32> {
    v["ranges"]
        .as_array()
        .expect("ranges array")
        .iter()
        .map(|r| r.as_f64().map_or(f32::INFINITY, |x| x as f32))
        .collect()
}

/// Exit code 2, one `error:` line naming `needle`, no panic.
fn assert_user_error(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains(needle), "{needle:?} not in {err}");
}

#[test]
fn json_scan_of_a_real_frame_matches_the_library() {
    let Some(frame) = tum_frame() else { return };
    let f = frame.to_str().unwrap();
    let img = read_depth_file(&frame, 5000.0).unwrap();
    let cam = tum_camera();
    for (extra, cfg) in [
        (vec![], DepthToScanConfig::default()),
        (
            vec![
                "--scan-height",
                "480",
                "--center-rows",
                "--range-min",
                "0.8",
                "--range-max",
                "6",
            ],
            DepthToScanConfig {
                range_min_m: 0.8,
                range_max_m: 6.0,
                ..DepthToScanConfig::default().with_centered_rows(480)
            },
        ),
        (
            vec![
                "--scan-height",
                "60",
                "--first-row",
                "300",
                "--beams",
                "120",
            ],
            DepthToScanConfig {
                rows: ScanRows::Band {
                    first_row: 300,
                    rows: 60,
                },
                beams: Some(120),
                ..DepthToScanConfig::default()
            },
        ),
    ] {
        let mut args = vec![f, "--depth-scale", "5000", "--json"];
        args.extend(TUM);
        args.extend(&extra);
        let v = json(&sweeper(&args));
        let want = depth_to_scan(&img, &cam, &cfg).unwrap();
        for key in [
            "angle_min",
            "angle_max",
            "angle_increment",
            "range_min",
            "range_max",
        ] {
            assert!(v[key].is_f64(), "{key} missing in {extra:?}");
        }
        assert_eq!(v["angle_min"].as_f64().unwrap(), want.angle_min);
        assert_eq!(v["angle_max"].as_f64().unwrap(), want.angle_max);
        assert_eq!(v["angle_increment"].as_f64().unwrap(), want.angle_increment);
        assert_eq!(v["range_min"].as_f64().unwrap(), want.range_min);
        assert_eq!(v["range_max"].as_f64().unwrap(), want.range_max);
        let got = ranges(&v);
        assert_eq!(got, want.ranges, "{extra:?}");
        // A real frame has both returns and holes.
        assert!(got.iter().any(|r| r.is_finite()));
        assert!(v["ranges"].as_array().unwrap().iter().any(|r| r.is_null()));
    }
}

/// depthimage_to_laserscan's row offset, as its `convert` writes it:
/// `int offset = (int)(cam_model.cy() - scan_height / 2);` with an int
/// `scan_height` (integer halving, truncating cast).
fn ros_offset(cy: f64, scan_height: i64) -> i64 {
    (cy - (scan_height / 2) as f64) as i64
}

#[test]
fn default_rows_are_depthimage_to_laserscans_on_a_tum_frame() {
    let Some(frame) = tum_frame() else { return };
    let f = frame.to_str().unwrap();
    // The TUM calibration (cy = 249.70) and the same camera with cy = 240.25,
    // where integer and fractional halving pick different rows.
    for cy in ["249.701764", "240.25"] {
        let cam = [
            "--fx",
            "520.908620",
            "--fy",
            "521.007327",
            "--cx",
            "325.141442",
            "--cy",
            cy,
        ];
        let cy_f: f64 = cy.parse().unwrap();
        for h in [1i64, 2, 3, 10, 101, 459] {
            let hs = h.to_string();
            let mut args = vec![f, "--depth-scale", "5000", "--json", "--scan-height", &hs];
            args.extend(cam);
            let v = json(&sweeper(&args));
            let off = ros_offset(cy_f, h);
            assert_eq!(
                v["rows"],
                serde_json::json!([off, off + h]),
                "cy {cy}, scan_height {h}"
            );
            // The scan is that band's scan.
            let first = off.to_string();
            let mut band = vec![f, "--depth-scale", "5000", "--json", "--scan-height", &hs];
            band.extend(["--first-row", &first]);
            band.extend(cam);
            assert_eq!(ranges(&json(&sweeper(&band))), ranges(&v), "cy {cy}, h {h}");
        }
    }
    // cy = 240.25, one row: (int)(240.25 - 0) = 240; halving by 2.0 would
    // have given (int)239.75 = 239.
    assert_eq!(ros_offset(240.25, 1), 240);
    // Refused exactly where depthimage_to_laserscan refuses: H/2 > height − cy
    // (480 − 249.70 = 230.3): 461 rows are taken (from 19), 462 are not.
    let mut args = vec![f, "--depth-scale", "5000", "--json", "--scan-height", "461"];
    args.extend(TUM);
    assert_eq!(json(&sweeper(&args))["rows"], serde_json::json!([19, 480]));
    let mut args = vec![f, "--depth-scale", "5000", "--scan-height", "462"];
    args.extend(TUM);
    assert_user_error(&sweeper(&args), "too large for the image height");
}

#[test]
fn camera_yaml_pgm_and_pfm_inputs_give_the_same_scan() {
    let Some(frame) = tum_frame() else { return };
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("fr2.yaml");
    std::fs::write(&yaml, tum_camera().to_camera_info_yaml("tum_fr2")).unwrap();
    let img = read_depth_file(&frame, 5000.0).unwrap();
    let pgm = dir.path().join("d.pgm");
    std::fs::write(&pgm, file::encode_pgm16(&img, 5000.0).unwrap()).unwrap();
    let pfm = dir.path().join("d.pfm");
    std::fs::write(&pfm, file::encode_pfm(&img)).unwrap();
    let y = yaml.to_str().unwrap();
    let base = json(&sweeper(&[
        frame.to_str().unwrap(),
        "--camera",
        y,
        "--depth-scale",
        "5000",
        "--scan-height",
        "100",
        "--json",
    ]));
    let mut manual = vec![
        frame.to_str().unwrap(),
        "--depth-scale",
        "5000",
        "--scan-height",
        "100",
        "--json",
    ];
    manual.extend(TUM);
    assert_eq!(ranges(&json(&sweeper(&manual))), ranges(&base));
    for p in [&pgm, &pfm] {
        let v = json(&sweeper(&[
            p.to_str().unwrap(),
            "--camera",
            y,
            "--depth-scale",
            "5000",
            "--scan-height",
            "100",
            "--json",
        ]));
        assert_eq!(ranges(&v), ranges(&base), "{}", p.display());
    }
    // The OpenNI default scale (1000/m) on a TUM frame (5000/m) stretches
    // every range five-fold: beams nearer than 2 m become 5x as far, the rest
    // fall beyond range_max (10 m).
    let v = json(&sweeper(&[
        frame.to_str().unwrap(),
        "--camera",
        y,
        "--scan-height",
        "100",
        "--json",
    ]));
    let (wrong, right) = (ranges(&v), ranges(&base));
    assert!(right.iter().filter(|r| r.is_finite()).count() > 300);
    for (i, (&w, &r)) in wrong.iter().zip(&right).enumerate() {
        if r.is_finite() && r < 1.999 {
            assert!((w / r - 5.0).abs() < 1e-5, "beam {i}: {w} vs 5 x {r}");
        } else if r > 2.001 {
            assert_eq!(w, f32::INFINITY, "beam {i}: {w} from {r}");
        }
    }
}

#[test]
fn picture_is_written_and_summary_printed() {
    let Some(frame) = tum_frame() else { return };
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("scan.png");
    let mut args = vec![
        frame.to_str().unwrap(),
        "--depth-scale",
        "5000",
        "-o",
        png.to_str().unwrap(),
    ];
    args.extend(TUM);
    let out = sweeper(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("640 beams"), "{text}");
    // depthimage_to_laserscan's row choice by default: (int)(cy − 1/2) = 249.
    assert!(text.contains("rows 249..250"), "{text}");
    // Centred on cy = 249.70: the row nearest it.
    let mut centred = vec![
        frame.to_str().unwrap(),
        "--depth-scale",
        "5000",
        "--center-rows",
    ];
    centred.extend(TUM);
    let out = sweeper(&centred);
    assert!(String::from_utf8_lossy(&out.stdout).contains("rows 250..251"));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR: the depth panel (640 wide) plus the top view beside it, as tall
    // as the depth image.
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert!(w > 640 + 100, "{w}");
    assert_eq!(h, 480);
    // Nothing else left in the directory (atomic write, no temp files).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn bad_input_is_one_line_exit_2_and_no_output() {
    // Every input is made here: argument handling needs no ../shared data.
    let dir = tempfile::tempdir().unwrap();
    let frame = dir.path().join("wall.png");
    let wall = DepthImage::filled(640, 480, 2.0);
    std::fs::write(&frame, file::encode_png16(&wall, 1000.0).unwrap()).unwrap();
    let f = frame.to_str().unwrap();
    let rgb = dir.path().join("colour.png");
    write_rgb8_png(&rgb, 640, 480);
    let out_png = dir.path().join("never.png");
    let o = out_png.to_str().unwrap();
    let small_cam = dir.path().join("qvga.yaml");
    let qvga = tum_camera().resized(320, 240).unwrap();
    std::fs::write(&small_cam, qvga.to_camera_info_yaml("qvga")).unwrap();
    let broken_yaml = dir.path().join("broken.yaml");
    std::fs::write(
        &broken_yaml,
        "image_width: 640\ncamera_matrix: {data: [1, 2]}\n",
    )
    .unwrap();
    let truncated = dir.path().join("truncated.png");
    let bytes = std::fs::read(&frame).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 3]).unwrap();
    let tiff = dir.path().join("d.tiff");
    std::fs::write(&tiff, b"II*\0").unwrap();
    let sc = small_cam.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![rgb.to_str().unwrap(), "--kinect"], "16-bit"),
        (
            vec![f, "--camera", sc],
            "640x480 but the camera model is 320x240",
        ),
        (
            vec![f, "--kinect", "--scan-height", "481"],
            "scan height 481",
        ),
        (vec![f, "--kinect", "--scan-height", "0"], "scan height"),
        (
            vec![f, "--kinect", "--scan-height", "480"],
            "too large for the image height",
        ),
        (
            vec![f, "--kinect", "--scan-height", "50", "--first-row", "450"],
            "outside the image",
        ),
        (
            vec![f, "--fx", "0", "--fy", "520", "--cx", "320", "--cy", "240"],
            "focal lengths must be positive",
        ),
        (
            vec![f, "--fx", "-5", "--fy", "520", "--cx", "320", "--cy", "240"],
            "focal lengths must be positive",
        ),
        (
            vec![
                f, "--fx", "NaN", "--fy", "520", "--cx", "320", "--cy", "240",
            ],
            "fx is NaN",
        ),
        (
            vec![
                f, "--fx", "520", "--fy", "520", "--cx", "inf", "--cy", "240",
            ],
            "cx is inf",
        ),
        (vec![f, "--fx", "520"], "--fx, --fy, --cx and --cy"),
        (vec![f], "exactly one camera model"),
        (
            vec![f, "--kinect", "--camera", sc],
            "exactly one camera model",
        ),
        (
            vec![f, "--kinect", "--range-min", "5", "--range-max", "1"],
            "range limits",
        ),
        (vec![f, "--kinect", "--beams", "1"], "beam count"),
        (vec![f, "--kinect", "--depth-scale", "0"], "depth scale"),
        (vec![f, "--kinect", "--depth-scale", "-1000"], "depth scale"),
        (vec![f, "--kinect", "--range-min", "-1"], "range limits"),
        (
            vec![f, "--camera", broken_yaml.to_str().unwrap()],
            "broken.yaml",
        ),
        (
            vec![f, "--camera", "/nonexistent/cam.yaml"],
            "/nonexistent/cam.yaml",
        ),
        (vec!["/nonexistent/d.png", "--kinect"], "/nonexistent/d.png"),
        (
            vec![truncated.to_str().unwrap(), "--kinect"],
            "truncated.png",
        ),
        (
            vec![tiff.to_str().unwrap(), "--kinect"],
            "unsupported depth file type",
        ),
    ];
    for (mut args, needle) in cases {
        args.extend(["-o", o]);
        let out = sweeper(&args);
        assert_user_error(&out, needle);
        assert!(!out_png.exists(), "{args:?} left an output file");
    }
    // The six inputs made above, nothing else.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 6);
}

/// An 8-bit colour PNG (what a camera's RGB stream gives), mid grey.
fn write_rgb8_png(path: &Path, width: u32, height: u32) {
    let mut enc = png::Encoder::new(std::fs::File::create(path).unwrap(), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut w = enc.write_header().unwrap();
    w.write_image_data(&vec![128u8; (3 * width * height) as usize])
        .unwrap();
}
