//! Seed-1 figures of `sweeper demo` that README.md and BENCHMARKS.md state
//! and no other CI test holds near their value (issue 18): the cleaning
//! run's results (README "Two commands", BENCHMARKS "The demo": the CLI
//! demo itself) and the disparity-stepped mapping at seed 1 (BENCHMARKS'
//! demo table). Each test runs the documented command.
//!
//! The cleaning figures are not issue 15's targets (those are
//! `demo_cli::the_default_demo_meets_issue_15s_thresholds`, ignored until
//! met): they are what the run does today. When a change moves them,
//! re-measure (`sweeper demo --clean -o out/demo`, then `summary.json`) and
//! update README.md, BENCHMARKS.md and the constants below together.

use std::path::Path;
use std::process::Command;

/// `coverage_executed` at seed 1: the share of the true reachable coverable
/// floor the true robot's tool disc swept (BENCHMARKS.md: 54.5 %).
const COVERAGE_EXECUTED: f64 = 0.545;
/// `coverage_executed_mapped_floor`: the same over the part of the floor
/// the SLAM map knows (BENCHMARKS.md: 62.2 %).
const COVERAGE_EXECUTED_MAPPED_FLOOR: f64 = 0.622;
/// `localisation_rmse_m`, the estimate against the truth (BENCHMARKS.md:
/// 5.035 m).
const LOCALISATION_RMSE_M: f64 = 5.035;
/// `cross_track_rmse_m`, the true robot against the planned lanes
/// (BENCHMARKS.md: 0.187 m).
const CROSS_TRACK_RMSE_M: f64 = 0.187;

/// The demo table's seed-1 column with the Kinect v1's disparity steps:
/// trajectory RMSE 0.061 m, map agreement 97.7 %.
const STEPS_SEED_1_RMSE_M: f64 = 0.061;
const STEPS_SEED_1_AGREEMENT: f64 = 0.977;

/// Issue 18's margins: a coverage or agreement may lose at most one point,
/// an error may grow by at most a quarter.
const POINT: f64 = 0.01;
const ERROR_FACTOR: f64 = 1.25;

/// Runs `sweeper demo ARGS -o DIR/demo`; returns its summary.json.
fn demo(dir: &Path, args: &[&str]) -> serde_json::Value {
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
        "sweeper demo {args:?} failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["seed"].as_u64(), Some(1), "the default seed: {s}");
    s
}

fn num(s: &serde_json::Value, k: &str) -> f64 {
    s[k].as_f64()
        .unwrap_or_else(|| panic!("{k} missing in {s}"))
}

#[test]
fn default_clean_demo_keeps_the_figures_readme_and_benchmarks_state() {
    let dir = tempfile::tempdir().unwrap();
    let s = demo(dir.path(), &["--clean"]);
    let num = |k: &str| num(&s, k);
    let covered = num("coverage_executed");
    assert!(
        covered >= COVERAGE_EXECUTED - POINT,
        "coverage_executed {covered:.3}, BENCHMARKS.md says {COVERAGE_EXECUTED}: {s}"
    );
    let mapped = num("coverage_executed_mapped_floor");
    assert!(
        mapped >= COVERAGE_EXECUTED_MAPPED_FLOOR - POINT,
        "coverage_executed_mapped_floor {mapped:.3}, BENCHMARKS.md says \
         {COVERAGE_EXECUTED_MAPPED_FLOOR}: {s}"
    );
    let loc = num("localisation_rmse_m");
    assert!(
        loc <= LOCALISATION_RMSE_M * ERROR_FACTOR,
        "localisation_rmse_m {loc:.3}, BENCHMARKS.md says {LOCALISATION_RMSE_M}: {s}"
    );
    let track = num("cross_track_rmse_m");
    assert!(
        track <= CROSS_TRACK_RMSE_M * ERROR_FACTOR,
        "cross_track_rmse_m {track:.3}, BENCHMARKS.md says {CROSS_TRACK_RMSE_M}: {s}"
    );
    // What BENCHMARKS.md states as holding outright: no collision, and a
    // partial run says so.
    assert_eq!(s["collisions"].as_u64(), Some(0), "{s}");
    let status = s["status"].as_str().unwrap_or_default();
    assert!(
        status.starts_with("partly done: ") || status == "complete",
        "{s}"
    );
}

#[test]
fn disparity_stepped_demo_keeps_its_seed_1_column() {
    let dir = tempfile::tempdir().unwrap();
    let s = demo(dir.path(), &["--no-clean", "--disparity-steps"]);
    assert_eq!(s["disparity_steps"], serde_json::Value::Bool(true), "{s}");
    let rmse = num(&s, "slam_ate_rmse_m");
    assert!(
        rmse <= STEPS_SEED_1_RMSE_M * ERROR_FACTOR,
        "RMSE {rmse:.3} m, BENCHMARKS.md says {STEPS_SEED_1_RMSE_M} m at seed 1: {s}"
    );
    let agreement = num(&s, "map_agreement");
    assert!(
        agreement >= STEPS_SEED_1_AGREEMENT - POINT,
        "agreement {agreement:.4}, BENCHMARKS.md says {STEPS_SEED_1_AGREEMENT} at seed 1: {s}"
    );
}
