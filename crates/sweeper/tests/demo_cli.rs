//! `sweeper demo` runs the whole job from the repository alone: simulate,
//! map, plan coverage, plan the way back.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `sweeper demo ARGS -o DIR/demo`; returns the output folder and its
/// summary.json.
fn run_demo(dir: &Path, args: &[&str]) -> (PathBuf, serde_json::Value) {
    let out = dir.join("demo");
    let res = Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .arg("demo")
        .args(args)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        res.status.success(),
        "demo {args:?} failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let summary = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap())
        .unwrap_or_else(|e| panic!("summary.json of demo {args:?}: {e}"));
    (out, summary)
}

/// A number of a summary.
fn num(s: &serde_json::Value, k: &str) -> f64 {
    s[k].as_f64()
        .unwrap_or_else(|| panic!("{k} missing in {s}"))
}

#[test]
fn demo_maps_the_room_and_plans_its_cleaning() {
    let dir = tempfile::tempdir().unwrap();
    let (out, s) = run_demo(dir.path(), &[]);
    for f in [
        "run.clf",
        "truth.tum",
        "slam.tum",
        "map.yaml",
        "map.pgm",
        "slam.png",
        "cover.png",
        "cover.csv",
        "summary.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let num = |k: &str| num(&s, k);
    // SLAM must beat raw odometry by far and agree with the true room.
    assert!(num("slam_ate_rmse_m") < 0.25, "{s}");
    assert!(
        num("slam_final_error_m") < num("odometry_final_error_m"),
        "{s}"
    );
    // Issue #6: the map agrees with the true room on >= 95 % of the cells
    // both call known (seed 1, the default).
    assert!(num("map_agreement") >= 0.95, "{s}");
    // BENCHMARKS.md, The demo: agreement is over the 27 550 cells both maps
    // call known at seed 1 (± 3 %): a sparser map would score higher on
    // fewer cells. And the lap it maps: 4 124 Kinect scans over 137.4 s
    // simulated and 32.8 m driven.
    let compared = num("map_cells_compared");
    assert!(
        (compared - 27_550.0).abs() <= 0.03 * 27_550.0,
        "{compared} cells compared, BENCHMARKS.md says 27 550: {s}"
    );
    assert_eq!(s["scans"].as_u64(), Some(4124), "{s}");
    assert!((num("simulated_s") - 137.4).abs() <= 0.05, "{s}");
    assert!((num("driven_m") - 32.8).abs() <= 0.05, "{s}");
    // The cleaning plan covers the mapped floor.
    assert!(num("coverage") >= 0.99, "{s}");
    assert!(num("return_path_m") > 0.0, "{s}");
    // The map loads back as ROS would load it.
    let info = Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(["map", "info", "--json"])
        .arg(out.join("map.yaml"))
        .output()
        .unwrap();
    assert!(info.status.success());
}

/// A real Kinect v1 quantises depth in disparity steps (77 mm at 5 m); the
/// map and trajectory must hold up on such scans too.
#[test]
fn demo_maps_the_room_from_disparity_stepped_kinect_scans() {
    let dir = tempfile::tempdir().unwrap();
    let (_, s) = run_demo(dir.path(), &["--disparity-steps"]);
    let num = |k: &str| num(&s, k);
    assert_eq!(s["disparity_steps"], serde_json::Value::Bool(true), "{s}");
    // Seeds 1-5 give 0.09-0.19 m and 95.3-97.0 %.
    assert!(num("slam_ate_rmse_m") < 0.25, "{s}");
    assert!(num("map_agreement") >= 0.95, "{s}");
}

/// Issue #6 on seeds 1-5 (the README's demo rows): every seed's map agrees
/// with the true room on >= 95 % of the cells both call known. About 30 s:
/// `cargo test --release -p sweeper --test demo_cli -- --ignored --nocapture`.
#[test]
#[ignore]
fn demo_seeds_1_to_5_map_the_room_within_95_percent() {
    for steps in [false, true] {
        for seed in 1..=5 {
            let dir = tempfile::tempdir().unwrap();
            let seed_arg = seed.to_string();
            let mut args = vec!["--seed", seed_arg.as_str()];
            if steps {
                args.push("--disparity-steps");
            }
            let (_, s) = run_demo(dir.path(), &args);
            let num = |k: &str| num(&s, k);
            eprintln!(
                "seed {seed}{}: RMSE {:.3} m, agreement {:.2} % ({:.2} % falsely occupied, {:.2} % falsely free), SLAM {:.1} s CPU",
                if steps { " (disparity steps)" } else { "" },
                num("slam_ate_rmse_m"),
                100.0 * num("map_agreement"),
                100.0 * num("map_false_occupied"),
                100.0 * num("map_false_free"),
                num("slam_cpu_s")
            );
            assert!(num("map_agreement") >= 0.95, "seed {seed}: {s}");
            assert!(num("slam_ate_rmse_m") < 0.25, "seed {seed}: {s}");
        }
    }
}

/// `demo --clean` executes the coverage plan with the robot's own software
/// in the simulator. Its coverage targets are not met yet (issue 15), but
/// what it already promises is checked: the run ends with a stated status,
/// writes the cleaning trajectories, and the true robot never comes within
/// its radius of a true obstacle cell centre.
#[test]
fn demo_clean_never_collides_and_ends_with_a_status() {
    let dir = tempfile::tempdir().unwrap();
    let (out, s) = run_demo(dir.path(), &["--clean"]);
    for f in ["clean_truth.tum", "clean_estimate.tum", "report.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_eq!(s["collisions"].as_u64(), Some(0), "{s}");
    let status = s["status"].as_str().unwrap_or_default();
    assert!(
        !status.is_empty() && status != "not cleaned",
        "status {status:?}"
    );
    let covered = num(&s, "coverage_executed");
    assert!((0.0..=1.0).contains(&covered), "{s}");
    assert!(num(&s, "cleaning_time_s") > 0.0, "{s}");
}
