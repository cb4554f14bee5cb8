//! `sweeper cover` and `sweeper eval coverage` run as a user would.

use std::path::{Path, PathBuf};
use std::process::Command;
use sweeper_map::io::{load_map, LoadOptions};
use sweeper_map::CellState;
use sweeper_testkit::oracle::{collision, coverage, Grid};

fn sweeper() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sweeper"))
}

fn ipa(name: &str) -> Option<PathBuf> {
    sweeper_testkit::shared_data(&format!("maps/ipa/{name}"))
}

/// The points of a path CSV (`x,y[,yaw]` in metres; a header line allowed).
fn read_path_csv(p: &Path) -> Vec<(f64, f64)> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let mut f = l.split(',').map(|v| v.trim().parse::<f64>());
            match (f.next(), f.next()) {
                (Some(Ok(x)), Some(Ok(y))) => Some((x, y)),
                _ => None,
            }
        })
        .collect()
}

/// A floor plan as the oracles take it: geometry and the free mask.
fn plain_map(map: &Path) -> (Grid, Vec<bool>) {
    let grid = load_map(map, &LoadOptions::default()).unwrap();
    let o = grid.origin();
    assert_eq!(o.yaw, 0.0);
    let g = Grid {
        width: grid.width(),
        height: grid.height(),
        resolution_m: grid.resolution_m(),
        origin: (o.x, o.y),
    };
    let free = grid.cells().iter().map(|&c| c == CellState::Free).collect();
    (g, free)
}

/// Runs `cover` at ipa's radii (0.3 m) with JSON, picture and CSV; returns
/// the JSON and the CSV's path.
fn cover_freiburg52(map: &Path, dir: &Path) -> (serde_json::Value, PathBuf) {
    let (png, csv) = (dir.join("cover.png"), dir.join("path.csv"));
    let out = sweeper()
        .arg("cover")
        .arg(map)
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
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    (serde_json::from_slice(&out.stdout).unwrap(), csv)
}

/// `eval coverage --json` of a CSV path at robot radius 0.3 m.
fn eval_coverage(map: &Path, csv: &Path) -> serde_json::Value {
    let ev = sweeper()
        .args(["eval", "coverage"])
        .arg(map)
        .arg(csv)
        .args(["--robot-radius", "0.3", "--json"])
        .output()
        .unwrap();
    assert!(
        ev.status.success(),
        "{}",
        String::from_utf8_lossy(&ev.stderr)
    );
    serde_json::from_slice(&ev.stdout).unwrap()
}

#[test]
fn cover_writes_picture_csv_and_json_and_its_path_clears_the_walls() {
    let Some(map) = ipa("Freiburg52_scan.png") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (j, csv) = cover_freiburg52(&map, dir.path());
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
    // The CSV is the planned path: its length is the one reported, and no
    // point of it comes within the robot radius less half a cell of an
    // obstacle cell centre (exact distance, sweeper-testkit's oracle; the
    // strict radius waits for issue 15, see ipa_maps.rs).
    let pts = read_path_csv(&csv);
    let len: f64 = pts
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    let reported = j["path_length_m"].as_f64().unwrap();
    assert!(
        (len - reported).abs() < 0.01 * reported,
        "{len} vs {reported}"
    );
    let (g, free) = plain_map(&map);
    let obstacle: Vec<bool> = free.iter().map(|&f| !f).collect();
    let bad = collision::colliding_segments(&g, &obstacle, &pts, 0.3 - 0.5 * g.resolution_m);
    assert!(bad.is_empty(), "segments {bad:?} collide");
    let e = eval_coverage(&map, &csv);
    assert_eq!(e["segments_in_collision"].as_u64(), Some(0));
}

/// `cover` and `eval coverage` report the coverage an independent oracle
/// (sweeper-testkit: brute-force disc stamping, issue 15's coverable floor)
/// finds for the same path and map.
#[test]
fn cover_and_eval_coverage_report_the_oracles_coverage() {
    let Some(map) = ipa("Freiburg52_scan.png") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (j, csv) = cover_freiburg52(&map, dir.path());
    let e = eval_coverage(&map, &csv);
    let (g, free) = plain_map(&map);
    let pts = read_path_csv(&csv);
    let o = coverage::coverage(&g, &free, 0.3, 0.3, coverage::Start::Largest, &pts);
    for (what, v) in [("cover", &j), ("eval coverage", &e)] {
        let c = v["coverage"].as_f64().unwrap();
        assert!(
            (c - o.fraction()).abs() <= 0.001,
            "{what} reports {c:.4}, the oracle {:.4} of {} cells",
            o.fraction(),
            o.coverable_cells()
        );
    }
}

#[test]
fn bad_input_is_a_one_line_error_with_exit_2() {
    // A floor plan made here (argument handling needs no ../shared data):
    // 10 m × 10 m of wall with a 4.5 m square room in its lower right.
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("room.png");
    write_floor_plan(&map, 200, (100..190, 100..190));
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

/// A `size` × `size` 8-bit grey floor plan (0.05 m a pixel by default):
/// white (free) in the pixel rectangle `room` (columns, rows; row 0 at the
/// top), black (wall) elsewhere.
fn write_floor_plan(path: &Path, size: u32, room: (std::ops::Range<u32>, std::ops::Range<u32>)) {
    let mut px = vec![0u8; (size * size) as usize];
    for r in room.1.clone() {
        for c in room.0.clone() {
            px[(r * size + c) as usize] = 255;
        }
    }
    let mut enc = png::Encoder::new(std::fs::File::create(path).unwrap(), size, size);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(&px).unwrap();
}
