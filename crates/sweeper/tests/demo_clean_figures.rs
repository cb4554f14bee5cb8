//! The cleaning run's figures as README.md ("Two commands": what `sweeper
//! demo --clean` cleans at seed 1) and BENCHMARKS.md ("The demo": the CLI
//! demo itself, seed 1) state them, guarded near their values (issue 18):
//! the run is `sweeper demo --clean -o DIR`, exactly the documented
//! command, so a change to the navigator, the mission loop or the scoring
//! that makes the run worse turns this red.
//!
//! The figures are not issue 15's targets (those are
//! `demo_cli::the_default_demo_meets_issue_15s_thresholds`, ignored until
//! met): they are what the run does today. When a change moves them,
//! re-measure (`sweeper demo --clean -o out/demo`, then `summary.json`) and
//! update README.md, BENCHMARKS.md and the constants below together.

use std::process::Command;

/// `coverage_executed` at seed 1: the share of the true reachable coverable
/// floor the true robot's tool disc swept (BENCHMARKS.md: 59.6 %).
const COVERAGE_EXECUTED: f64 = 0.596;
/// `coverage_executed_mapped_floor`: the same over the part of the floor
/// the SLAM map knows (BENCHMARKS.md: 71.4 %).
const COVERAGE_EXECUTED_MAPPED_FLOOR: f64 = 0.714;
/// `localisation_rmse_m`, the estimate against the truth (BENCHMARKS.md:
/// 0.740 m).
const LOCALISATION_RMSE_M: f64 = 0.740;
/// `cross_track_rmse_m`, the true robot against the planned lanes
/// (BENCHMARKS.md: 0.173 m).
const CROSS_TRACK_RMSE_M: f64 = 0.173;

/// Issue 18's margins: a coverage may lose at most one point, an error may
/// grow by at most a quarter.
const COVERAGE_MARGIN: f64 = 0.01;
const ERROR_FACTOR: f64 = 1.25;

fn num(s: &serde_json::Value, k: &str) -> f64 {
    s[k].as_f64()
        .unwrap_or_else(|| panic!("{k} missing in {s}"))
}

#[test]
fn default_clean_demo_keeps_the_figures_readme_and_benchmarks_state() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let res = Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(["demo", "--clean", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        res.status.success(),
        "sweeper demo --clean failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["seed"].as_u64(), Some(1), "the default seed: {s}");
    let num = |k: &str| num(&s, k);
    let covered = num("coverage_executed");
    assert!(
        covered >= COVERAGE_EXECUTED - COVERAGE_MARGIN,
        "coverage_executed {covered:.3}, BENCHMARKS.md says {COVERAGE_EXECUTED}: {s}"
    );
    let mapped = num("coverage_executed_mapped_floor");
    assert!(
        mapped >= COVERAGE_EXECUTED_MAPPED_FLOOR - COVERAGE_MARGIN,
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
    // What BENCHMARKS.md states as holding outright: no collision, and the
    // robot gets back to its start.
    assert_eq!(s["collisions"].as_u64(), Some(0), "{s}");
    assert_eq!(s["returned_home"].as_bool(), Some(true), "{s}");
}
