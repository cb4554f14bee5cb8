//! ROS recordings through sweeper's own readers and writers: CLF → bag →
//! MCAP → CLF is lossless for scans and odometry (on the Intel log in
//! ../shared), a Kinect-only recording maps through depth-to-scan, and no
//! input — random, truncated or bit-flipped — makes a reader panic.

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use sweeper_log::carmen::{parse_carmen, read_carmen, ReadOptions};
use sweeper_log::read::{read_bag_bytes, read_mcap_bytes};
use sweeper_log::write::RosWriter;
use sweeper_log::{read_log, ReadConfig, Recording};
use sweeper_map::Pose2;
use sweeper_sense::depth::{DepthImageMm, KinectResolution, KinectV1};

/// The Intel log in ../shared (SKIP outside CI when absent, fail under CI).
fn intel910() -> Option<PathBuf> {
    sweeper_testkit::shared_data("slam/intel910_odom.clf")
}

fn assert_same_scans_and_odometry(a: &Recording, b: &Recording) {
    assert_eq!(a.frames.len(), b.frames.len());
    for (x, y) in a.frames.iter().zip(&b.frames) {
        assert_eq!(x.time_s, y.time_s);
        assert_eq!((x.odom.x, x.odom.y), (y.odom.x, y.odom.y));
        // Heading passes through a quaternion: within its float rounding.
        assert!(
            (x.odom.yaw - y.odom.yaw).abs() < 1e-15,
            "{} {}",
            x.odom.yaw,
            y.odom.yaw
        );
        assert_eq!(x.laser_offset, y.laser_offset);
        assert_eq!(x.scan, y.scan);
    }
}

#[test]
fn clf_to_bag_to_mcap_to_clf_is_lossless() {
    let Some(intel910) = intel910() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let orig = read_carmen(&intel910).unwrap();
    let cfg = ReadConfig::default();
    let bag = dir.path().join("a.bag");
    let mcap = dir.path().join("a.mcap");
    let clf = dir.path().join("a.clf");
    sweeper_log::info::convert(&intel910, &bag, &cfg).unwrap();
    let (from_bag, s) = read_log(&bag, &cfg).unwrap();
    assert_eq!(
        (s.scans, s.odometry, s.duplicates, s.out_of_order),
        (910, 910, 0, 0)
    );
    assert_same_scans_and_odometry(&orig, &from_bag);
    sweeper_log::info::convert(&bag, &mcap, &cfg).unwrap();
    let (from_mcap, _) = read_log(&mcap, &cfg).unwrap();
    assert_same_scans_and_odometry(&orig, &from_mcap);
    sweeper_log::info::convert(&mcap, &clf, &cfg).unwrap();
    let back = read_carmen(&clf).unwrap();
    assert_same_scans_and_odometry(&orig, &back);
}

/// A Kinect-only TurtleBot recording: odometry, camera_info, 16UC1 depth.
fn kinect_recording(path: &Path, with_info: bool, shuffle: bool) {
    let cam = KinectV1::intrinsics(KinectResolution::Qvga);
    let mut w = RosWriter::create(path).unwrap();
    w.tf_static(
        0.0,
        &[("base_link", "camera_depth_frame", Pose2::new(0.1, 0.0, 0.0))],
    )
    .unwrap();
    let mut stamps: Vec<usize> = (0..10).collect();
    if shuffle {
        stamps.swap(3, 6);
    }
    for &i in &stamps {
        let t = 100.0 + i as f64 * 0.1;
        w.odometry(
            "/odom",
            t - 0.05,
            &Pose2::new(0.1 * i as f64 - 0.05, 0.0, 0.0),
        )
        .unwrap();
        if with_info {
            w.camera_info("/camera/depth/camera_info", t, &cam).unwrap();
        }
        // A wall 2 m ahead (millimetres), the robot driving towards it.
        let mm = (2000.0 - 100.0 * i as f64) as u16;
        let img = DepthImageMm::filled(cam.width, cam.height, mm);
        w.depth_image("/camera/depth/image_raw", t, &img).unwrap();
    }
    w.odometry("/odom", 101.5, &Pose2::new(1.5, 0.0, 0.0))
        .unwrap();
    w.finish().unwrap();
}

#[test]
fn depth_images_become_scans_and_need_camera_info() {
    let dir = tempfile::tempdir().unwrap();
    for ext in ["bag", "mcap"] {
        let p = dir.path().join(format!("k.{ext}"));
        kinect_recording(&p, true, true);
        let (rec, s) = read_log(&p, &ReadConfig::default()).unwrap();
        assert_eq!(s.depth_frames, 10);
        assert_eq!(s.scans, 10);
        assert!(s.out_of_order >= 2, "{s}");
        let scans: Vec<_> = rec.scans().collect();
        assert_eq!(scans.len(), 10, "{s}");
        for (i, f) in scans.iter().enumerate() {
            // Odometry interpolated half-way between its 10 Hz messages.
            assert!(
                (f.odom.x - 0.1 * i as f64).abs() < 1e-9,
                "{i}: {:?}",
                f.odom
            );
            assert_eq!(f.laser_offset, Pose2::new(0.1, 0.0, 0.0));
            let scan = f.scan.as_ref().unwrap();
            let mid = scan.ranges[scan.ranges.len() / 2];
            assert!(
                (mid as f64 - (2.0 - 0.1 * i as f64)).abs() < 0.01,
                "{i}: {mid}"
            );
        }
        let p = dir.path().join(format!("noinfo.{ext}"));
        kinect_recording(&p, false, false);
        let e = read_log(&p, &ReadConfig::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("camera_info") && e.contains("noinfo"), "{e}");
    }
}

#[test]
fn duplicates_and_scans_without_odometry_are_counted() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("d.bag");
    let scan = sweeper_sense::LaserScan {
        angle_min: -1.0,
        angle_max: 1.0,
        angle_increment: 1.0,
        range_min: 0.0,
        range_max: 10.0,
        ranges: vec![1.0, 2.0, 3.0],
    };
    let mut w = RosWriter::create(&p).unwrap();
    w.odometry("/odom", 1.0, &Pose2::new(0.0, 0.0, 0.0))
        .unwrap();
    w.odometry("/odom", 1.0, &Pose2::new(0.0, 0.0, 0.0))
        .unwrap();
    w.odometry("/odom", 2.0, &Pose2::new(1.0, 0.0, 0.0))
        .unwrap();
    w.odometry("/odom", 9.0, &Pose2::new(2.0, 0.0, 0.0))
        .unwrap();
    for t in [0.5, 1.5, 1.5, 5.0] {
        w.scan("/scan", t, "laser", &scan).unwrap();
    }
    w.finish().unwrap();
    let (rec, s) = read_log(&p, &ReadConfig::default()).unwrap();
    assert_eq!(s.duplicates, 2, "{s}");
    // 0.5 s precedes all odometry; 5.0 s sits in a 7 s gap.
    assert_eq!(s.scans_without_odometry, 2, "{s}");
    let f = rec.scans().next().unwrap();
    assert!((f.odom.x - 0.5).abs() < 1e-12);
}

fn sample_bytes(ext: &str) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(format!("s.{ext}"));
    // A log made here, so the damaged-input properties need no ../shared data.
    let head = sweeper_testkit::carmen::square_room_clf(4);
    let rec = parse_carmen(head.as_bytes(), Path::new("x"), &ReadOptions::default()).unwrap();
    let mut w = RosWriter::create(&p).unwrap();
    w.recording(&rec).unwrap();
    w.finish().unwrap();
    std::fs::read(&p).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    #[test]
    fn damaged_bags_never_panic(cut in 0usize..100_000, flips in proptest::collection::vec((0usize..100_000, any::<u8>()), 0..4)) {
        let mut b = sample_bytes("bag");
        for (at, v) in flips { let n = b.len(); b[at % n] ^= v; }
        let n = b.len();
        b.truncate(cut % (n + 1));
        let _ = read_bag_bytes(&b, &ReadConfig::default());
    }

    #[test]
    fn damaged_mcaps_never_panic(cut in 0usize..100_000, flips in proptest::collection::vec((0usize..100_000, any::<u8>()), 0..4)) {
        let mut b = sample_bytes("mcap");
        for (at, v) in flips { let n = b.len(); b[at % n] ^= v; }
        let n = b.len();
        b.truncate(cut % (n + 1));
        let _ = read_mcap_bytes(&b, &ReadConfig::default());
    }

    #[test]
    fn random_messages_never_panic_the_decoders(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        use sweeper_log::msg::*;
        use sweeper_log::wire::WireReader;
        for cdr in [false, true] {
            let r = || if cdr { WireReader::cdr(&bytes).ok() } else { Some(WireReader::ros1(&bytes)) };
            if let Some(mut r) = r() { let _ = LaserScanMsg::decode(&mut r); }
            if let Some(mut r) = r() { let _ = OdometryMsg::decode(&mut r); }
            if let Some(mut r) = r() { let _ = decode_tf(&mut r); }
            if let Some(mut r) = r() { let _ = ImageMsg::decode(&mut r); }
            if let Some(mut r) = r() { let _ = CameraInfoMsg::decode(&mut r); }
            if let Some(mut r) = r() { let _ = OccupancyGridMsg::decode(&mut r); }
            if let Some(mut r) = r() { let _ = PathMsg::decode(&mut r); }
        }
    }

    #[test]
    fn random_carmen_text_never_panics(lines in proptest::collection::vec(
        (prop::sample::select(vec!["FLASER", "ODOM", "ROBOTLASER1", "TRUEPOS", "PARAM", "#", "X"]),
         proptest::collection::vec(prop::sample::select(vec!["0", "1", "-1", "3", "180", "nan", "inf", "1e308", "x", "2.5"]), 0..30)),
        0..20)) {
        let text: String = lines.iter().map(|(k, t)| format!("{k} {}\n", t.join(" "))).collect();
        let _ = parse_carmen(text.as_bytes(), Path::new("p"), &ReadOptions::default());
    }
}

/// `sim record --depth-images` writes both /scan and the depth stream: the
/// scans come from /scan alone, with nothing reported as duplicated.
#[test]
fn a_scan_topic_wins_over_the_depth_stream() {
    let cam = KinectV1::intrinsics(KinectResolution::Qvga);
    let dir = tempfile::tempdir().unwrap();
    let scan = sweeper_sense::LaserScan {
        angle_min: -0.5,
        angle_max: 0.5,
        angle_increment: 0.5,
        range_min: 0.45,
        range_max: 6.0,
        ranges: vec![1.0, 2.0, 3.0],
    };
    for ext in ["bag", "mcap"] {
        let p = dir.path().join(format!("both.{ext}"));
        let mut w = RosWriter::create(&p).unwrap();
        for i in 0..6 {
            let t = 10.0 + i as f64 * 0.1;
            w.odometry("/odom", t, &Pose2::new(0.1 * i as f64, 0.0, 0.0))
                .unwrap();
            w.scan("/scan", t, "camera_depth_frame", &scan).unwrap();
            w.camera_info("/camera/depth/camera_info", t, &cam).unwrap();
            let img = DepthImageMm::filled(cam.width, cam.height, 1500);
            w.depth_image("/camera/depth/image_raw", t, &img).unwrap();
        }
        w.finish().unwrap();
        let (rec, s) = read_log(&p, &ReadConfig::default()).unwrap();
        assert_eq!((s.scans, s.depth_frames, s.duplicates), (6, 0, 0), "{s}");
        assert!(rec.scans().all(|f| f.scan.as_ref() == Some(&scan)));
    }
}
