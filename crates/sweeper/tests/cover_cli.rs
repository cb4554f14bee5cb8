//! `sweeper cover` and `sweeper eval coverage` run as a user would.

use std::path::PathBuf;
use std::process::Command;

fn sweeper() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sweeper"))
}

fn ipa(name: &str) -> Option<PathBuf> {
    sweeper_testkit::shared_data(&format!("maps/ipa/{name}"))
}

#[test]
fn cover_writes_picture_csv_and_json_and_eval_agrees() {
    let Some(map) = ipa("Freiburg52_scan.png") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (png, csv) = (dir.path().join("cover.png"), dir.path().join("path.csv"));
    let out = sweeper()
        .arg("cover")
        .arg(&map)
        .args([
            "--robot-radius",
            "0.3",
            "--tool-radius",
            "0.3",
            "--json",
            "-o",
        ])
        .arg(&png)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "coverage",
        "repeat_fraction",
        "overlap_ratio",
        "path_length_m",
        "turns",
        "total_rotation_rad",
        "cells",
        "compute_ms",
        "path_m",
    ] {
        assert!(j.get(key).is_some(), "missing {key}");
    }
    let coverage = j["coverage"].as_f64().unwrap();
    assert!(coverage >= 0.99, "{coverage}");
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    // The CSV scored by `eval coverage` gives the same coverage and length.
    let ev = sweeper()
        .args(["eval", "coverage"])
        .arg(&map)
        .arg(&csv)
        .args(["--robot-radius", "0.3", "--json"])
        .output()
        .unwrap();
    assert!(
        ev.status.success(),
        "{}",
        String::from_utf8_lossy(&ev.stderr)
    );
    let e: serde_json::Value = serde_json::from_slice(&ev.stdout).unwrap();
    assert!((e["coverage"].as_f64().unwrap() - coverage).abs() < 0.002);
    let (l1, l2) = (
        e["path_length_m"].as_f64().unwrap(),
        j["path_length_m"].as_f64().unwrap(),
    );
    assert!((l1 - l2).abs() < 0.01 * l2, "{l1} vs {l2}");
    assert_eq!(e["segments_in_collision"].as_u64(), Some(0));
}

#[test]
fn bad_input_is_a_one_line_error_with_exit_2() {
    let Some(map) = ipa("lab_c_scan.png") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--robot-radius".into(), "5".into()],
            "no configuration space",
        ),
        (
            vec![
                "--robot-radius".into(),
                "0.3".into(),
                "--tool-radius".into(),
                "0".into(),
            ],
            "tool radius",
        ),
        (
            vec![
                "--robot-radius".into(),
                "0.3".into(),
                "--start".into(),
                "-50,-50".into(),
            ],
            "outside the map",
        ),
        (
            vec![
                "--robot-radius".into(),
                "0.3".into(),
                "--start-px".into(),
                "0,0".into(),
            ],
            "in a wall",
        ),
    ];
    for (args, needle) in cases {
        let png = dir.path().join("x.png");
        let out = sweeper()
            .arg("cover")
            .arg(&map)
            .args(&args)
            .arg("-o")
            .arg(&png)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!png.exists(), "no picture on error");
    }
    let bad_csv = dir.path().join("bad.csv");
    std::fs::write(&bad_csv, "x,y\n1.0,2.0\n3.0,oops\n").unwrap();
    let out = sweeper()
        .args(["eval", "coverage"])
        .arg(&map)
        .arg(&bad_csv)
        .args(["--robot-radius", "0.3"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 3"));
}

#[test]
fn one_thread_plans_the_same_path_and_profile_prints_stage_timings() {
    let map =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../maps/conference_room.yaml");
    let run = |extra: &[&str]| {
        let out = sweeper()
            .arg("cover")
            .arg(&map)
            .args(["--robot-radius", "0.177", "--json"])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (j, String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (two, quiet) = run(&[]);
    let (one, profile) = run(&["--threads", "1", "--profile"]);
    assert_eq!(one["path_m"], two["path_m"]);
    assert_eq!(one["coverage"], two["coverage"]);
    // Without --profile stderr stays empty; with it, one line per stage.
    assert!(quiet.is_empty(), "{quiet}");
    for stage in ["space + orientation", "prepare", "order"] {
        assert!(
            profile
                .lines()
                .any(|l| l.contains(stage) && l.ends_with(" ms")),
            "{profile}"
        );
    }
    let out = sweeper()
        .arg("cover")
        .arg(&map)
        .args(["--robot-radius", "0.177", "--threads", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--threads"));
}
