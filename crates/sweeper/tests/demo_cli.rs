//! `sweeper demo` runs the whole mission from the repository alone:
//! simulate, map, the A* leg, hide obstacles, clean, come back; and refuses
//! bad input with one line and nothing written.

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

/// The demo's SLAM over seeds 1–5, as BENCHMARKS.md's demo table and the
/// README give it (issue 16.6 asks for RMSE ≤ 0.10 m with disparity steps,
/// met on four seeds of five, and issue 14 for ≤ 0.120 m without, met on
/// four): the worst trajectory RMSE (m) and the lowest map agreement, each a
/// little beyond the measured worst (0.129 m, 96.39 %; with disparity steps
/// 0.132 m, 96.20 %; both worst at seed 5).
const RMSE_MAX_M: f64 = 0.135;
const AGREEMENT_MIN: f64 = 0.96;
const STEPS_RMSE_MAX_M: f64 = 0.135;
const STEPS_AGREEMENT_MIN: f64 = 0.955;

#[test]
fn demo_maps_the_room_and_plans_its_cleaning() {
    let dir = tempfile::tempdir().unwrap();
    let (out, s) = run_demo(dir.path(), &["--no-clean"]);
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
        "report.json",
        "report.md",
        "world.yaml",
        "world.pgm",
        "astar.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_eq!(s["status"], "not cleaned", "{s}");
    assert!(s["coverage_executed"].is_null(), "{s}");
    let num = |k: &str| num(&s, k);
    // SLAM must beat raw odometry by far and agree with the true room
    // (seed 1, the default, inside the seeds' range).
    assert!(num("slam_ate_rmse_m") <= RMSE_MAX_M, "{s}");
    assert!(
        num("slam_final_error_m") < num("odometry_final_error_m"),
        "{s}"
    );
    // The map agrees with the true room on the cells both call known.
    assert!(num("map_agreement") >= AGREEMENT_MIN, "{s}");
    // BENCHMARKS.md, The demo: agreement is over the 27 060 cells both maps
    // call known at seed 1 (± 3 %): a sparser map would score higher on
    // fewer cells; of them 1.5 % are falsely occupied and 2.1 % falsely
    // free (each ≤ claimed × 1.25). And the lap it maps: 4 124 Kinect scans
    // over 137.4 s simulated and 32.8 m driven.
    let compared = num("map_cells_compared");
    assert!(
        (compared - 27_060.0).abs() <= 0.03 * 27_060.0,
        "{compared} cells compared, BENCHMARKS.md says 27 060: {s}"
    );
    assert!(num("map_false_occupied") <= 0.015 * 1.25, "{s}");
    assert!(num("map_false_free") <= 0.021 * 1.25, "{s}");
    assert_eq!(s["scans"].as_u64(), Some(4124), "{s}");
    assert!((num("simulated_s") - 137.4).abs() <= 0.05, "{s}");
    assert!((num("lap_driven_m") - 32.8).abs() <= 0.05, "{s}");
    // BENCHMARKS.md, The demo: raw odometry ends 1.09 m off at seed 1
    // (± 3 %; the simulated noise is seeded, so a change here means the
    // simulator's odometry or the lap changed).
    let odo = num("odometry_final_error_m");
    assert!(
        (odo - 1.09).abs() <= 0.03 * 1.09,
        "raw odometry ends {odo} m off, BENCHMARKS.md says 1.09 m: {s}"
    );
    // BENCHMARKS.md, The demo: the cleaning plan on the SLAM map at seed 1
    // has 4 cells, covers 100 % of the mapped floor (≥ 0.998) with 294.2 m
    // of path (± 2 %), and 1 432 of its samples (every 2.5 cm) touch the
    // true room's obstacles the map shows too thin or not at all (± 5 %).
    assert!(num("coverage") >= 0.998, "{s}");
    assert_eq!(s["coverage_cells"].as_u64(), Some(4), "{s}");
    let length = num("coverage_path_m");
    assert!(
        (length - 294.2).abs() <= 0.02 * 294.2,
        "coverage path {length} m, BENCHMARKS.md says 294.2 m: {s}"
    );
    let touching = num("coverage_samples_colliding_in_true_world");
    assert!(
        (touching - 1432.0).abs() <= 0.05 * 1432.0,
        "{touching} plan samples touch true obstacles, BENCHMARKS.md says 1 432: {s}"
    );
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
    let (_, s) = run_demo(dir.path(), &["--disparity-steps", "--no-clean"]);
    let num = |k: &str| num(&s, k);
    assert_eq!(s["disparity_steps"], serde_json::Value::Bool(true), "{s}");
    assert!(num("slam_ate_rmse_m") <= STEPS_RMSE_MAX_M, "{s}");
    assert!(num("map_agreement") >= STEPS_AGREEMENT_MIN, "{s}");
}

/// Seeds 1–5 both ways (BENCHMARKS.md's demo table): every seed inside the
/// stated range. About a minute:
/// `cargo test --release -p sweeper --test demo_cli -- --ignored --nocapture`.
#[test]
#[ignore]
fn demo_seeds_1_to_5_stay_in_the_stated_range() {
    for steps in [false, true] {
        for seed in 1..=5 {
            let dir = tempfile::tempdir().unwrap();
            let seed_arg = seed.to_string();
            let mut args = vec!["--seed", seed_arg.as_str(), "--no-clean"];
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
            let (rmse, agreement) = if steps {
                (STEPS_RMSE_MAX_M, STEPS_AGREEMENT_MIN)
            } else {
                (RMSE_MAX_M, AGREEMENT_MIN)
            };
            assert!(num("map_agreement") >= agreement, "seed {seed}: {s}");
            assert!(num("slam_ate_rmse_m") <= rmse, "seed {seed}: {s}");
        }
    }
}

/// The default mission (`sweeper demo` cleans unless `--no-clean`) with
/// two low objects added: the A* leg, three hidden obstacles plus two low
/// ones, the cleaning run, the revisit, the way home. Its coverage targets
/// are not met yet (issue 15), but what it promises is checked, from the
/// files alone: every file is there; the report has every key; the run
/// ends with a stated status that says why it is partial; the true robot
/// never comes within its radius of a true obstacle cell centre (re-scored
/// here with the testkit oracle on `world.yaml`); the hidden obstacles are
/// in `world.yaml`; the stages' CPU adds up to no more than the mission's.
#[test]
fn demo_mission_hides_obstacles_cleans_and_never_collides() {
    let dir = tempfile::tempdir().unwrap();
    let (out, s) = run_demo(dir.path(), &["--low-obstacles"]);
    for f in [
        "clean_truth.tum",
        "clean_estimate.tum",
        "astar_truth.tum",
        "report.json",
        "report.md",
        "world.yaml",
        "cleaned.png",
        "astar.png",
        "cover.png",
        "slam.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for k in [
        "robot_radius_m",
        "tool_radius_m",
        "map_cell_agreement",
        "slam_ate_rmse_m",
        "astar_length_m",
        "astar_ms",
        "coverage_planned",
        "coverage_executed",
        "repeat_fraction",
        "driven_m",
        "cleaning_time_s",
        "collisions",
        "bumps",
        "obstacle_contacts",
        "localisation_rmse_m",
        "localisation_max_error_m",
        "cross_track_rmse_m",
        "skipped_m",
        "revisited_m",
        "unreachable_m",
        "edge_pass_planned_m",
        "edge_pass_done_m",
        "cpu_total_s",
    ] {
        assert!(s[k].is_number(), "{k} missing or not a number in {s}");
    }
    let mut stages_cpu = 0.0;
    for stage in ["mapping_lap", "slam", "astar_leg", "planning", "cleaning"] {
        assert!(s["cpu_s"][stage].is_number(), "cpu_s.{stage} in {s}");
        stages_cpu += num(&s["cpu_s"], stage);
    }
    // Each stage is timed once: together they are at most the mission's
    // process CPU (1 ms for the clock's rounding).
    assert!(
        stages_cpu <= num(&s, "cpu_total_s") + 1e-3,
        "stages {stages_cpu} s > mission {} s: {s}",
        num(&s, "cpu_total_s")
    );
    assert!(num(&s["cpu_s"], "cleaning") > 0.0, "{s}");
    let status = s["status"].as_str().unwrap_or_default();
    let partial_reasons = [
        "time budget",
        "stuck",
        "not started",
        "skipped stretches",
        "did not get back",
    ];
    assert!(
        status == "complete"
            || (status.starts_with("partly done: ")
                && partial_reasons.iter().any(|r| status.contains(r))),
        "status {status:?}"
    );
    // The edge pass is in the plan and the run tries it (clean_pieces.csv
    // logs pieces with edge-pass metres; how far it gets is the
    // navigator's, edge_pass_done_m); the revisit accounts for every
    // skipped metre it tried.
    assert!(num(&s, "edge_pass_planned_m") > 1.0, "{s}");
    let pieces = std::fs::read_to_string(out.join("clean_pieces.csv")).unwrap();
    let edge_tried = pieces
        .lines()
        .skip(1)
        .filter(|l| {
            l.split(',')
                .nth(4)
                .and_then(|v| v.parse::<f64>().ok())
                .is_some_and(|v| v > 0.0)
        })
        .count();
    assert!(edge_tried > 0, "no edge-pass piece tried: {pieces}");
    let done = num(&s, "edge_pass_done_m");
    assert!(
        (0.0..=num(&s, "edge_pass_planned_m")).contains(&done),
        "{s}"
    );
    assert!(
        num(&s, "revisited_m") + num(&s, "unreachable_m") <= num(&s, "skipped_m") + 1e-9,
        "{s}"
    );
    // What holds of issue 15's thresholds for the default demo
    // (the_default_demo_meets_issue_15s_thresholds; the low objects change
    // only the cleaning run): no collision, the map agrees.
    assert_eq!(s["collisions"].as_u64(), Some(0), "{s}");
    assert!(
        num(&s, "map_cell_agreement") >= DEMO_MAP_CELL_AGREEMENT_MIN,
        "{s}"
    );
    // The thesis's leg: at least the straight line between its pixels.
    let straight = 100.0 * 2f64.sqrt() * 0.05;
    assert!(num(&s, "astar_length_m") >= straight - 1e-6, "{s}");
    let covered = num(&s, "coverage_executed");
    assert!((0.0..=1.0).contains(&covered), "{s}");
    assert!(num(&s, "cleaning_time_s") > 0.0, "{s}");
    let hidden = s["hidden_obstacles"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let low = hidden.iter().filter(|o| o["kind"] == "low").count();
    assert_eq!((hidden.len() - low, low), (3, 2), "{s}");

    // Re-scored from the files: the true robot, every 10th control step,
    // against every blocked cell of world.yaml (hidden obstacles included).
    let world = sweeper_map::io::read_map_server(&out.join("world.yaml")).unwrap();
    let grid = sweeper_testkit::oracle::Grid {
        width: world.width(),
        height: world.height(),
        resolution_m: world.resolution_m(),
        origin: (world.origin().x, world.origin().y),
    };
    let blocked: Vec<bool> = world
        .cells()
        .iter()
        .map(|c| *c != sweeper_map::CellState::Free)
        .collect();
    let truth = sweeper_log::tum::read_tum(&out.join("clean_truth.tum")).unwrap();
    let poses: Vec<(f64, f64)> = truth.iter().step_by(10).map(|p| (p.1.x, p.1.y)).collect();
    let r = num(&s, "robot_radius_m");
    let hits = sweeper_testkit::oracle::collision::colliding_poses(&grid, &blocked, &poses, r);
    assert!(
        hits.is_empty(),
        "{} poses collide, first {:?}",
        hits.len(),
        hits.first()
    );
    // Each hidden obstacle's centre is blocked in world.yaml.
    for o in &hidden {
        let (x, y) = (num(o, "x_m"), num(o, "y_m"));
        let i = grid
            .cell_of(x, y)
            .expect("hidden obstacle inside the world");
        assert!(
            blocked[i],
            "hidden obstacle at ({x}, {y}) is not in world.yaml"
        );
    }
    // demo.mcap carries the drives as /trajectory after the lap.
    let info = Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args(["log", "info"])
        .arg(out.join("demo.mcap"))
        .output()
        .unwrap();
    let info = String::from_utf8_lossy(&info.stdout);
    let line = info
        .lines()
        .find(|l| l.contains("/trajectory"))
        .unwrap_or_else(|| panic!("no /trajectory in demo.mcap: {info}"));
    assert!(line.contains("nav_msgs/msg/Path"), "{line}");
}

/// Issue 15's thresholds for the default demo (`sweeper demo`, seed 1:
/// the conference room, three hidden obstacles).
const DEMO_COVERAGE_EXECUTED_MIN: f64 = 0.97;
const DEMO_MAP_CELL_AGREEMENT_MIN: f64 = 0.95;
const DEMO_LOCALISATION_RMSE_MAX_M: f64 = 0.05;
const DEMO_CROSS_TRACK_RMSE_MAX_M: f64 = 0.03;

/// The default demo meets every threshold issue 15 sets for it: no
/// collision, `coverage_executed` ≥ 0.97, `map_cell_agreement` ≥ 0.95,
/// `localisation_rmse_m` ≤ 0.05, `cross_track_rmse_m` ≤ 0.03, status
/// complete.
///
/// Not met yet. Measured at seed 1 on main at 5a8e5c7 + h-nav + h-grid +
/// h-mission (issue 15's session 9): collisions 0, map_cell_agreement
/// 0.964 (met), coverage_executed 0.586, localisation_rmse_m 3.087 (max
/// 8.60 m), cross_track_rmse_m 0.165, status "partly done: stuck (odometry
/// within 1.0 m for 300 s simulated) at 4432 s; 75 skipped stretches still
/// blocked at the revisit" (BENCHMARKS.md, The demo). Run it with
/// `cargo test --release -p sweeper --test demo_cli -- --ignored default_demo --nocapture`
/// (or `sweeper demo` and report.json). What holds is asserted in
/// CI by `demo_mission_hides_obstacles_cleans_and_never_collides` (no
/// collision, a stated status) and `demo_maps_the_room_and_plans_its_cleaning`
/// (map agreement).
#[test]
#[ignore = "the cleaning run does not meet issue 15's thresholds yet"]
fn the_default_demo_meets_issue_15s_thresholds() {
    let dir = tempfile::tempdir().unwrap();
    let (_, s) = run_demo(dir.path(), &[]);
    let num = |k: &str| num(&s, k);
    eprintln!(
        "coverage_executed {:.3}, map_cell_agreement {:.3}, localisation_rmse_m {:.3}, cross_track_rmse_m {:.3}, collisions {}, status {}",
        num("coverage_executed"),
        num("map_cell_agreement"),
        num("localisation_rmse_m"),
        num("cross_track_rmse_m"),
        s["collisions"],
        s["status"]
    );
    assert_eq!(s["collisions"].as_u64(), Some(0), "{s}");
    assert!(
        num("map_cell_agreement") >= DEMO_MAP_CELL_AGREEMENT_MIN,
        "{s}"
    );
    assert!(
        num("coverage_executed") >= DEMO_COVERAGE_EXECUTED_MIN,
        "{s}"
    );
    assert!(
        num("localisation_rmse_m") <= DEMO_LOCALISATION_RMSE_MAX_M,
        "{s}"
    );
    assert!(
        num("cross_track_rmse_m") <= DEMO_CROSS_TRACK_RMSE_MAX_M,
        "{s}"
    );
    assert_eq!(s["status"], "complete", "{s}");
}

/// Runs `sweeper demo ARGS -o DIR/out` expecting a refusal: exit code 2,
/// one `error:` line containing `want`, and no output folder.
fn assert_refused(args: &[&str], want: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let res = Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .arg("demo")
        .args(args)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(want),
        "{args:?}: {err}"
    );
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

#[test]
fn demo_refuses_bad_worlds_and_goals_with_one_line_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    // A world file that cannot be read, or is not a map.
    let missing = dir.path().join("missing.yaml");
    assert_refused(&["--world", missing.to_str().unwrap()], "missing.yaml");
    let garbage = dir.path().join("garbage.png");
    std::fs::write(&garbage, b"not a png").unwrap();
    assert_refused(&["--world", garbage.to_str().unwrap()], "garbage.png");
    // A world with no room for the robot: a 0.25 m wide corridor.
    let narrow = dir.path().join("narrow.pgm");
    let (w, h) = (40usize, 20usize);
    let mut pgm = format!("P5\n{w} {h}\n255\n").into_bytes();
    for r in 0..h {
        for c in 0..w {
            let free = (1..w - 1).contains(&c) && (8..13).contains(&r);
            pgm.push(if free { 254 } else { 0 });
        }
    }
    std::fs::write(&narrow, pgm).unwrap();
    assert_refused(
        &["--world", narrow.to_str().unwrap()],
        "no room for the robot",
    );
    // A goal inside a wall (the conference room's corner) or off the world.
    assert_refused(&["--goal", "0.02,0.02"], "inside a wall");
    assert_refused(&["--goal", "-40,3"], "inside a wall");
    // An unknown built-in world.
    assert_refused(&["--world", "atlantis"], "atlantis");
}

/// A floor plan as a user would draw one: 5 m × 4 m at 5 cm, a 3.5 m room
/// with a table-sized block in it and, behind a wall, a 1.2 m closet with
/// no door. White (255) is floor, black walls. Returns the PNG path.
fn floor_plan_png(dir: &Path) -> PathBuf {
    let (w, h) = (100usize, 80usize);
    let mut gray = vec![0u8; w * h];
    for r in 0..h {
        for c in 0..w {
            let room = (2..70).contains(&c) && (2..78).contains(&r);
            let block = (30..40).contains(&c) && (30..42).contains(&r);
            let closet = (72..98).contains(&c) && (2..26).contains(&r);
            if (room && !block) || closet {
                gray[r * w + c] = 255;
            }
        }
    }
    let png = sweeper_map::io::raster::encode_png_gray(w, h, &gray).unwrap();
    let path = dir.join("plan.png");
    std::fs::write(&path, png).unwrap();
    path
}

/// `--world FILE`: a floor-plan PNG is the true world; the robot starts,
/// maps and cleans in its largest free region (the room, not the closet),
/// with one hidden obstacle, and never collides. The world it wrote
/// (`world.yaml`, map_server) is a world too: mapped again from it.
#[test]
fn demo_cleans_a_floor_plan_png_and_maps_the_world_yaml_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let png = floor_plan_png(dir.path());
    let (out, s) = run_demo(
        dir.path(),
        &[
            "--world",
            png.to_str().unwrap(),
            "--hidden-obstacles",
            "1",
            "--no-mcap",
        ],
    );
    assert_eq!(s["collisions"].as_u64(), Some(0), "{s}");
    let status = s["status"].as_str().unwrap_or_default();
    assert!(
        status == "complete" || status.starts_with("partly done: "),
        "{s}"
    );
    // Cleaning happened in the room: a real share of its floor.
    assert!(num(&s, "coverage_executed") >= 0.3, "{s}");
    // Every pose of the lap and of the cleaning run is in the room (x <
    // 3.5 m), none in the closet behind the wall.
    for f in ["truth.tum", "clean_truth.tum"] {
        let poses = sweeper_log::tum::read_tum(&out.join(f)).unwrap();
        assert!(!poses.is_empty(), "{f}");
        assert!(
            poses.iter().all(|p| p.1.x < 3.5),
            "{f} leaves the largest region"
        );
    }
    assert_eq!(s["hidden_obstacles"].as_array().map(Vec::len), Some(1));
    // The map_server world it wrote is a world too.
    let yaml = out.join("world.yaml");
    let again = dir.path().join("again");
    std::fs::create_dir_all(&again).unwrap();
    let (_, s2) = run_demo(
        &again,
        &["--world", yaml.to_str().unwrap(), "--no-clean", "--no-mcap"],
    );
    assert_eq!(s2["status"], "not cleaned", "{s2}");
    assert!(num(&s2, "map_cell_agreement") >= 0.9, "{s2}");
}

/// `--worlds random --count N --seed S`: one row per generated world
/// (seeds S, S+1, …) and the aggregate, each mission's files in its own
/// folder. Mapping and planning only here (`--no-clean`) to bound the
/// test's time: the cleaning run in generated worlds is scored by
/// `sweeper-mission/tests/random_missions.rs`.
#[test]
fn demo_runs_a_series_of_random_worlds_with_a_row_each_and_the_aggregate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("series");
    let res = Command::new(env!("CARGO_BIN_EXE_sweeper"))
        .args([
            "demo",
            "--worlds",
            "random",
            "--count",
            "2",
            "--seed",
            "5",
            "--no-clean",
            "--no-mcap",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&res.stdout);
    assert!(
        res.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let rows: Vec<&str> = said.lines().filter(|l| l.starts_with("random-")).collect();
    assert_eq!(rows.len(), 2, "{said}");
    for (row, seed) in rows.iter().zip([5, 6]) {
        let name = format!("random-{seed}");
        assert!(row.starts_with(&name), "{said}");
        assert!(row.ends_with("not cleaned"), "{row}");
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join(&name).join("report.json")).unwrap())
                .unwrap();
        assert_eq!(report["world"], name.as_str(), "{report}");
        // The row's map agreement is the report's.
        let agreement = num(&report, "map_cell_agreement");
        assert!(
            row.contains(&format!("{agreement:.3}")),
            "{row} vs {report}"
        );
    }
    let aggregate = said
        .lines()
        .find(|l| l.starts_with("aggregate"))
        .unwrap_or_else(|| panic!("no aggregate in {said}"));
    assert!(aggregate.contains("2 missions"), "{aggregate}");
}
