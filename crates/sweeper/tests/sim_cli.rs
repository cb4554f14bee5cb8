//! `sweeper sim` as a user runs it.

use std::path::Path;
use std::process::Command;

fn sweeper() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sweeper"))
}

fn run_ok(args: &[&str]) -> String {
    let out = sweeper().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "sweeper {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Runs a command that must fail with exit 2 and one line naming `needle`.
fn run_err(args: &[&str], needle: &str) {
    let out = sweeper().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "sweeper {args:?} should exit 2");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "one-line error, got {err:?}");
    assert!(
        err.contains(needle),
        "error {err:?} should mention {needle:?}"
    );
}

#[test]
fn worlds_are_listed_and_written_as_map_server_maps() {
    let list = run_ok(&["sim", "worlds"]);
    assert!(list.contains("conference_room") && list.contains("random-SEED"));
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("room.yaml");
    let y = yaml.to_str().unwrap();
    run_ok(&["sim", "world", "conference_room", "-o", y]);
    assert!(dir.path().join("room.pgm").exists());
    let grid = sweeper_map::io::load_map(&yaml, &Default::default()).unwrap();
    assert_eq!((grid.width(), grid.height()), (212, 204));
    assert_eq!(grid.resolution_m(), 0.05);
    let free = grid.counts().free as f64 * 0.0025;
    assert!(free > 80.0 && free < 90.0, "{free} m² free");
    // The shipped map is what the command writes.
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.pgm");
    assert_eq!(
        std::fs::read(shipped).unwrap(),
        std::fs::read(dir.path().join("room.pgm")).unwrap()
    );
    run_err(&["sim", "world", "atlantis", "-o", y], "atlantis");
}

#[test]
fn record_writes_a_carmen_log_and_tum_truth_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let route = dir.path().join("route.txt");
    std::fs::write(
        &route,
        "# corridor to the room\n1.0,1.0\n1.45,3.0\n4.0,3.2\n",
    )
    .unwrap();
    let (a, b) = (dir.path().join("a.clf"), dir.path().join("b.clf"));
    let truth = dir.path().join("truth.txt");
    let png = dir.path().join("run.png");
    for (out, extra) in [(&a, true), (&b, false)] {
        let mut args = vec![
            "sim",
            "record",
            "conference_room",
            "--route",
            route.to_str().unwrap(),
            "--sensor",
            "lidar",
            "--seed",
            "4",
            "-o",
            out.to_str().unwrap(),
        ];
        if extra {
            args.extend([
                "--truth",
                truth.to_str().unwrap(),
                "--png",
                png.to_str().unwrap(),
            ]);
        }
        run_ok(&args);
    }
    let text = std::fs::read_to_string(&a).unwrap();
    assert_eq!(
        text,
        std::fs::read_to_string(&b).unwrap(),
        "same seed, same log"
    );
    assert!(png.exists());
    let lasers = text
        .lines()
        .filter(|l| l.starts_with("ROBOTLASER1"))
        .count();
    let odoms = text.lines().filter(|l| l.starts_with("ODOM")).count();
    assert!(
        lasers > 50 && odoms > 2 * lasers - 5,
        "{lasers} scans, {odoms} ODOM lines"
    );
    assert_eq!(sweeper_log_read(&a), (lasers, lasers + odoms));
    // Truth: one TUM line per frame, starting at the first waypoint.
    let t = std::fs::read_to_string(&truth).unwrap();
    let rows: Vec<Vec<f64>> = t
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), lasers + odoms);
    assert!(rows.iter().all(|r| r.len() == 8));
    assert!((rows[0][1] - 1.0).abs() < 1e-6 && (rows[0][2] - 1.0).abs() < 1e-6);
    let last = rows.last().unwrap();
    assert!((last[1] - 4.0).hypot(last[2] - 3.2) < 0.1);
    // Another seed gives another run.
    let c = dir.path().join("c.clf");
    run_ok(&[
        "sim",
        "record",
        "conference_room",
        "--route",
        route.to_str().unwrap(),
        "--sensor",
        "lidar",
        "--seed",
        "5",
        "-o",
        c.to_str().unwrap(),
    ]);
    assert_ne!(text, std::fs::read_to_string(&c).unwrap());
}

/// (scan frames, frames) of a CARMEN log read back by sweeper's reader.
fn sweeper_log_read(path: &Path) -> (usize, usize) {
    let rec = sweeper_log::carmen::read_carmen(path).unwrap();
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    let scan = rec.scans().next().unwrap().scan.as_ref().unwrap();
    assert_eq!(scan.ranges.len(), 360);
    assert!((scan.angle_min + std::f64::consts::PI).abs() < 1e-6);
    assert!((scan.angle_increment - std::f64::consts::TAU / 360.0).abs() < 1e-6);
    (rec.scan_count(), rec.frames.len())
}

#[test]
fn record_around_with_the_kinect_from_a_map_file() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    let out = dir.path().join("k.clf");
    let summary = run_ok(&[
        "sim",
        "record",
        shipped.to_str().unwrap(),
        "--noise",
        "low",
        "--speed",
        "0.5",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(summary.contains("0 bumps"), "{summary}");
    let text = std::fs::read_to_string(&out).unwrap();
    let first = text.lines().find(|l| l.starts_with("ROBOTLASER1")).unwrap();
    let f: Vec<&str> = first.split_whitespace().collect();
    assert_eq!(f[8], "640", "one beam per Kinect column");
}

#[test]
fn full_depth_image_gives_the_same_scans_as_the_rows_only_render() {
    // The full 640×480 render (here with the Kinect's disparity steps, its
    // fast path) and the default rows-only render write the same log.
    let dir = tempfile::tempdir().unwrap();
    let route = dir.path().join("short.txt");
    std::fs::write(&route, "1.45,2.8\n3.0,3.2\n").unwrap();
    let mut logs = Vec::new();
    for extra in [&["--full-depth"][..], &[][..]] {
        let out = dir.path().join(format!("k{}.clf", logs.len()));
        let mut args = vec![
            "sim",
            "record",
            "conference_room",
            "--route",
            route.to_str().unwrap(),
            "--disparity-steps",
            "--seed",
            "4",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        run_ok(&args);
        logs.push(std::fs::read_to_string(&out).unwrap());
    }
    assert!(
        logs[0]
            .lines()
            .filter(|l| l.starts_with("ROBOTLASER1"))
            .count()
            > 100
    );
    assert_eq!(logs[0], logs[1]);
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.clf");
    let o = out.to_str().unwrap();
    let route = dir.path().join("wall.txt");
    std::fs::write(&route, "1.45,3.0\n0.1,5.0\n").unwrap();
    run_err(
        &[
            "sim",
            "record",
            "conference_room",
            "--route",
            route.to_str().unwrap(),
            "-o",
            o,
        ],
        "inside an obstacle",
    );
    std::fs::write(&route, "1.45,3.0\nseven,5.0\n").unwrap();
    run_err(
        &[
            "sim",
            "record",
            "conference_room",
            "--route",
            route.to_str().unwrap(),
            "-o",
            o,
        ],
        "line 2",
    );
    run_err(
        &[
            "sim",
            "record",
            "conference_room",
            "--slip",
            "-0.1",
            "-o",
            o,
        ],
        "slip",
    );
    run_err(
        &[
            "sim",
            "record",
            "conference_room",
            "--noise",
            "loud",
            "-o",
            o,
        ],
        "loud",
    );
    run_err(&["sim", "record", "nowhere.yaml", "-o", o], "nowhere.yaml");
    let full = dir.path().join("full.pgm");
    let mut pgm = b"P5\n4 4\n255\n".to_vec();
    pgm.extend([0u8; 16]);
    std::fs::write(&full, pgm).unwrap();
    run_err(
        &["sim", "record", full.to_str().unwrap(), "-o", o],
        "no free space",
    );
    assert!(!out.exists(), "no output after a failure");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        2,
        "no stray files"
    );
}
