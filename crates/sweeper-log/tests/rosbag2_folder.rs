//! A recording written as a rosbag2 folder (an output name without
//! extension, as `ros2 bag record -o NAME`): `NAME/NAME_0.mcap` and
//! `NAME/metadata.yaml`. sweeper reads it back losslessly, and the
//! third-party `rosbags` rosbag2 reader opens it through its metadata.yaml
//! and deserializes every message (`tests/support/check_rosbag2.py`).

use std::path::Path;
use std::process::Command;
use sweeper_log::carmen::read_carmen;
use sweeper_log::{read_log, Format, ReadConfig};

mod common;

#[test]
fn a_rosbag2_folder_reads_back_and_rosbags_opens_it() {
    let Some(clf) = sweeper_testkit::shared_data("slam/intel910_odom.clf") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("intel_r2");
    let cfg = ReadConfig::default();
    sweeper_log::info::convert(&clf, &out, &cfg).unwrap();
    assert!(out.join("intel_r2_0.mcap").is_file() && out.join("metadata.yaml").is_file());
    assert_eq!(Format::detect(&out).unwrap(), Format::Rosbag2);
    let orig = read_carmen(&clf).unwrap();
    let (back, s) = read_log(&out, &cfg).unwrap();
    assert_eq!((s.scans, s.odometry), (910, 910), "{s}");
    for (a, b) in orig.frames.iter().zip(&back.frames) {
        assert_eq!(
            (a.time_s, a.odom.x, a.odom.y),
            (b.time_s, b.odom.x, b.odom.y)
        );
        assert_eq!(a.scan, b.scan);
    }

    if !common::have_python("rosbags", "rosbags==0.11.9") {
        return;
    }
    let o = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/support/check_rosbag2.py"))
        .arg(&out)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "rosbags could not read the folder: {said}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for want in ["/scan=910", "/odom=910", "/tf=910", "/tf_static=1"] {
        assert!(said.contains(want), "{said}");
    }
}
