//! `sweeper demo` writes `demo.mcap`, the whole run as a ROS 2 recording,
//! and third-party readers take it as a ROS 2 user's tools would: the Python
//! `mcap` + `mcap-ros2-support` and `rosbags` packages decode every message,
//! stamps are monotonic per topic, the tf tree is connected and the last
//! `/map` equals the saved map.pgm cell for cell
//! (`crates/sweeper-log/tests/support/check_mcap.py`); and its structure
//! passes the specification's checks (`doctor_mcap.py`).

use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

#[path = "../../sweeper-log/tests/common/mod.rs"]
mod common;

fn have_python_tools() -> bool {
    common::have_python(
        "rosbags, mcap, mcap_ros2",
        "rosbags==0.11.9 mcap==1.6.0 mcap-ros2-support==0.6.0",
    )
}

/// The number after `key` in `text` (`"137.4 s"` after `"Kinect scans, "`).
fn number_after(text: &str, key: &str) -> f64 {
    let rest = &text[text
        .find(key)
        .unwrap_or_else(|| panic!("{key:?} in {text}"))
        + key.len()..];
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn demo_mcap_holds_the_lap_the_growing_map_and_the_plans() {
    if !have_python_tools() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let res = Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(["demo", "--no-clean", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&res.stdout);
    assert!(
        res.status.success(),
        "demo failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let scans = number_after(&said, "simulated  ") as usize;
    let lap_s = number_after(&said, "Kinect scans, ");
    let mcap = out.join("demo.mcap");
    let o = Command::new("python3")
        .arg(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../sweeper-log/tests/support/check_mcap.py"),
        )
        .arg(&mcap)
        .arg(out.join("map.pgm"))
        .output()
        .unwrap();
    let checked = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "third-party check of demo.mcap failed: {checked}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The MCAP specification's structural checks (`mcap doctor`'s).
    let doctor = common::doctor_mcap(&mcap).unwrap_or_else(|e| panic!("doctor: {e}"));
    assert!(doctor.starts_with("ok: "), "{doctor}");
    let counts: HashMap<&str, usize> = checked
        .lines()
        .find_map(|l| l.strip_prefix("counts: "))
        .unwrap()
        .split_whitespace()
        .filter_map(|kv| kv.split_once('='))
        .map(|(k, v)| (k, v.parse().unwrap()))
        .collect();
    let n = |t: &str| counts.get(t).copied().unwrap_or(0);
    // The lap: every Kinect scan with its odometry and transforms.
    assert_eq!(n("/scan"), scans, "{checked}");
    assert!(n("/odom") >= scans && n("/tf") == scans, "{checked}");
    assert_eq!(n("/tf_static"), 1, "{checked}");
    // The map as it grew, every 5 s of the lap, then the final one.
    let updates = (lap_s / 5.0).floor() as usize;
    assert!(
        n("/map") >= updates && n("/map") <= updates + 2,
        "{checked}"
    );
    // The A* leg's path, then the way home with the coverage plan.
    assert_eq!((n("/coverage_plan"), n("/plan")), (1, 2), "{checked}");
    // Mapping and planning only (`--no-clean`): no drive, so no
    // /trajectory (the cleaning run's drives are checked in demo_cli).
    assert_eq!(n("/trajectory"), 0, "{checked}");
    let info = Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(["log", "info"])
        .arg(&mcap)
        .output()
        .unwrap();
    let info = String::from_utf8_lossy(&info.stdout);
    assert!(number_after(&info, "duration:") >= lap_s - 0.5, "{info}");
}
