//! `sweeper log` and `sweeper slam` on ROS recordings, as a user runs them:
//! recordings written by the third-party Python package `rosbags`, sweeper's
//! MCAP output read back by `rosbags` and `mcap` + `mcap-ros2-support`, and
//! damaged input. Uses ../shared/data/slam/intel910_odom.clf (SKIP without it,
//! except the damaged-input cases, which make their own log).

use std::path::{Path, PathBuf};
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

/// Runs a command that must fail with exit 2 and one line naming each needle.
fn run_err(args: &[&str], needles: &[&str]) {
    let out = sweeper().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(2),
        "sweeper {args:?} should exit 2: {err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "one-line error, got {err:?}");
    assert!(err.starts_with("error: "), "{err}");
    for n in needles {
        assert!(err.contains(n), "error {err:?} should mention {n:?}");
    }
}

#[path = "../../sweeper-log/tests/common/mod.rs"]
mod common;

fn support(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../sweeper-log/tests/support")
        .join(name)
}

/// The Intel log in ../shared (SKIP outside CI when absent, fail under CI).
fn intel910() -> Option<PathBuf> {
    sweeper_testkit::shared_data("slam/intel910_odom.clf")
}

/// The third-party Python readers and writers; under CI they must be there
/// (.ci/run installs them), elsewhere the test prints SKIP and returns.
fn python_tools() -> bool {
    sweeper_testkit::python_modules(
        &["rosbags", "mcap", "mcap_ros2"],
        "rosbags==0.11.9 mcap==1.6.0 mcap-ros2-support==0.6.0",
    )
}

/// The first `n` laser lines of the Intel log, or `None` (SKIP) without it.
fn small_clf(dir: &Path, n: usize) -> Option<PathBuf> {
    let text = std::fs::read_to_string(intel910()?).unwrap();
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("FLASER"))
        .take(n)
        .collect();
    let p = dir.join("small.clf");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    Some(p)
}

fn read_tum(p: &Path) -> Vec<[f64; 8]> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            let mut a = [0.0; 8];
            a.copy_from_slice(&v[..8]);
            a
        })
        .collect()
}

#[test]
fn recordings_written_by_rosbags_map_exactly_like_the_carmen_log() {
    if !python_tools() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let Some(clf) = small_clf(d, 120) else {
        return;
    };
    let bag = d.join("intel.bag");
    let r2 = d.join("intel_r2");
    let st = Command::new("python3")
        .arg(support("rosbags_from_clf.py"))
        .args([&clf, &bag, &r2])
        .status()
        .unwrap();
    assert!(st.success(), "rosbags could not write the recordings");
    let mcap = std::fs::read_dir(&r2)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "mcap"))
        .unwrap();
    let mut tums = Vec::new();
    for (name, input) in [
        ("clf", &clf),
        ("bag", &bag),
        ("mcap", &mcap),
        ("folder", &r2),
    ] {
        let out = d.join(name);
        run_ok(&[
            "slam",
            input.to_str().unwrap(),
            "--seed",
            "7",
            "-o",
            out.to_str().unwrap(),
        ]);
        tums.push((name, read_tum(&out.with_extension("tum"))));
    }
    let (_, reference) = &tums[0];
    assert!(reference.len() > 100);
    for (name, t) in &tums[1..] {
        assert_eq!(t.len(), reference.len(), "{name}");
        for (a, b) in t.iter().zip(reference) {
            for k in 0..8 {
                assert!((a[k] - b[k]).abs() <= 1e-9, "{name}: {a:?} vs {b:?}");
            }
        }
    }
}

#[test]
fn slam_mcap_opens_in_third_party_ros2_readers() {
    if !python_tools() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let Some(clf) = small_clf(d, 80) else {
        return;
    };
    let out = d.join("run");
    let mcap = d.join("run.mcap");
    run_ok(&[
        "slam",
        clf.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    let o = Command::new("python3")
        .arg(support("check_mcap.py"))
        .args([&mcap, &out.with_extension("pgm")])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "third-party check failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let said = String::from_utf8_lossy(&o.stdout);
    // Every scan of the 80-scan log is on /scan, and the final map on /map.
    let counts = said
        .lines()
        .find_map(|l| l.strip_prefix("counts: "))
        .unwrap_or_else(|| panic!("no counts line: {said}"));
    let topics: Vec<&str> = counts.split_whitespace().collect();
    assert!(
        topics.contains(&"/scan=80") && topics.contains(&"/map=1"),
        "{said}"
    );
    // And the file's structure as the MCAP specification states it
    // (indexes, CRCs, statistics, summary offsets; `mcap doctor`'s checks).
    let doctor = common::doctor_mcap(&mcap).unwrap_or_else(|e| panic!("doctor: {e}"));
    assert!(doctor.starts_with("ok: "), "{doctor}");
}

#[test]
fn log_info_lists_topics_and_convert_goes_both_ways() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let Some(clf) = intel910() else {
        return;
    };
    let bag = d.join("i.bag");
    let mcap = d.join("i.mcap");
    let back = d.join("back.clf");
    let said = run_ok(&[
        "log",
        "convert",
        clf.to_str().unwrap(),
        bag.to_str().unwrap(),
    ]);
    assert!(said.contains("910 scans"), "{said}");
    run_ok(&[
        "log",
        "convert",
        bag.to_str().unwrap(),
        mcap.to_str().unwrap(),
    ]);
    run_ok(&[
        "log",
        "convert",
        mcap.to_str().unwrap(),
        back.to_str().unwrap(),
    ]);
    let info = run_ok(&["log", "info", bag.to_str().unwrap()]);
    assert!(
        info.contains("/scan") && info.contains("910 msgs  : sensor_msgs/LaserScan"),
        "{info}"
    );
    assert!(info.contains("duration:  2650.859 s"), "{info}");
    let info = run_ok(&["log", "info", mcap.to_str().unwrap()]);
    assert!(info.contains("nav_msgs/msg/Odometry"), "{info}");
    // The CARMEN log that comes back has the same laser lines as the input.
    let flaser = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("FLASER"))
            .map(|l| {
                // Host/logger fields differ by writer; compare the data.
                let t: Vec<&str> = l.split_whitespace().collect();
                t[..t.len() - 2]
                    .iter()
                    .map(|s| {
                        s.parse::<f64>()
                            .map_or(s.to_string(), |v| format!("{v:.6}"))
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect()
    };
    assert_eq!(flaser(&back), flaser(&clf));
}

#[test]
fn damaged_or_mismatched_recordings_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A log made here: error handling needs no ../shared data.
    let clf = d.join("room.clf");
    std::fs::write(&clf, sweeper_testkit::carmen::square_room_clf(20)).unwrap();
    let bag = d.join("s.bag");
    let mcap = d.join("s.mcap");
    run_ok(&[
        "log",
        "convert",
        clf.to_str().unwrap(),
        bag.to_str().unwrap(),
    ]);
    run_ok(&[
        "log",
        "convert",
        clf.to_str().unwrap(),
        mcap.to_str().unwrap(),
    ]);
    let (b, m) = (bag.to_str().unwrap(), mcap.to_str().unwrap());
    let out = d.join("o");
    let o = out.to_str().unwrap();

    // Truncated files.
    for (src, name) in [(&bag, "cut.bag"), (&mcap, "cut.mcap")] {
        let bytes = std::fs::read(src).unwrap();
        let cut = d.join(name);
        std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
        let c = cut.to_str().unwrap();
        run_err(&["slam", c, "-o", o], &[name]);
        run_err(&["log", "info", c], &[name]);
        assert!(!d.join("o.yaml").exists());
    }
    // A chosen topic of the wrong type, and an absent topic listing what exists.
    for f in [b, m] {
        run_err(
            &["slam", f, "--scan-topic", "/odom", "-o", o],
            &["/odom", "Odometry", "expected sensor_msgs/LaserScan"],
        );
        run_err(
            &["slam", f, "--scan-topic", "/base_scan", "-o", o],
            &["/base_scan", "/scan (sensor_msgs", "/odom (nav_msgs"],
        );
        run_err(
            &["log", "convert", f, d.join("x.txt").to_str().unwrap()],
            &["x.txt"],
        );
    }
    // A chunk whose CRC does not match its data.
    let mut bytes = std::fs::read(&mcap).unwrap();
    let at = bytes.len() / 3;
    bytes[at] ^= 0x5a;
    let bad = d.join("crc.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    run_err(
        &[
            "log",
            "convert",
            bad.to_str().unwrap(),
            d.join("y.clf").to_str().unwrap(),
        ],
        &["crc.mcap", "CRC"],
    );
    assert!(!d.join("y.clf").exists());
}

#[test]
fn plan_and_cover_write_map_and_path_that_ros_readers_decode() {
    if !python_tools() {
        return;
    }
    let Some(map) = sweeper_testkit::shared_data("maps/ros/turtlebot3_world/map.yaml") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let m = map.to_str().unwrap();
    let plan = dir.path().join("p.mcap");
    let cover = dir.path().join("c.bag");
    run_ok(&[
        "plan",
        m,
        "--from=-2,-0.5",
        "--to",
        "1.5,0.5",
        "--mcap",
        plan.to_str().unwrap(),
    ]);
    run_ok(&[
        "cover",
        m,
        "--robot-radius",
        "0.18",
        "--mcap",
        cover.to_str().unwrap(),
    ]);
    let script = r#"
import sys
from pathlib import Path
from rosbags.highlevel import AnyReader
got = {}
for f in sys.argv[1:]:
    with AnyReader([Path(f)]) as r:
        for conn, ts, raw in r.messages():
            m = r.deserialize(raw, conn.msgtype)
            got[conn.topic] = len(m.poses) if hasattr(m, "poses") else m.info.width * m.info.height
print(sorted(got.items()))
"#;
    let o = Command::new("python3")
        .args([
            "-c",
            script,
            plan.to_str().unwrap(),
            cover.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(said.contains("('/map', 147456)"), "{said}");
    assert!(
        said.contains("'/plan'") && said.contains("'/coverage_plan'"),
        "{said}"
    );
}
