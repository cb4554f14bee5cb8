//! Diagnostic harness (test-only): the cleaning run with the robot's saved
//! map equal to the true world, so what is lost is the navigator's own
//! doing (controller, costmaps, mission loop), not the SLAM map's error.
//! The robot's software still sees only odometry, scans and the bumper;
//! only the map it is given is exact. Nothing of this is reachable from the
//! product (`sweeper demo`).
//!
//! `cargo test --release -p sweeper-mission --test clean_true_map -- --nocapture`
//! prints the per-piece log ranked by how pieces ended.

use std::collections::BTreeMap;
use sweeper_cover::{plan_coverage, CoverConfig};
use sweeper_map::Pose2;
use sweeper_mission::clean::{execute, CleanConfig, CleanRun};
use sweeper_mission::eval::executed_coverage;
use sweeper_nav::{NavStatus, NavigatorConfig};
use sweeper_sim::worlds::{place_hidden, random_indoor, HiddenConfig, RandomWorldConfig};
use sweeper_sim::{NoiseConfig, RobotParams, SimConfig, World};

/// The planning margin the demo adds to the body radius, m.
const MARGIN_M: f64 = 0.05;

struct Outcome {
    run: CleanRun,
    coverage: f64,
}

fn clean_on_true_map(world: &World, hidden: usize, low: usize, seed: u64) -> Outcome {
    let robot = RobotParams::KOBUKI;
    let r = robot.body_radius_m;
    let start = world.start().expect("the generated world has a start");
    let cover_cfg = CoverConfig {
        robot_radius_m: r + MARGIN_M,
        tool_radius_m: r,
        ..CoverConfig::default()
    };
    // The plan on the map the robot is given: the true world before the
    // hidden obstacles are placed.
    let plan = plan_coverage(world.grid(), &cover_cfg, Some((start.x, start.y))).unwrap();
    let hidden_cfg = HiddenConfig {
        count: hidden,
        low_count: low,
        robot_radius_m: r,
        ..HiddenConfig::default()
    };
    let hw = place_hidden(world, &hidden_cfg, seed, &[(start.x, start.y)], None).unwrap();
    let sim_cfg = SimConfig {
        robot,
        noise: NoiseConfig::preset("kobuki").unwrap(),
        seed,
        ..SimConfig::default()
    };
    let t = std::time::Instant::now();
    let run = execute(
        &hw.world,
        world.grid(),
        &plan,
        sim_cfg,
        NavigatorConfig::default(),
        start,
        start,
        start,
        &CleanConfig::default(),
        |_, _| {},
    )
    .unwrap();
    let wall = t.elapsed().as_secs_f64();
    let cov = executed_coverage(&hw.world, world.grid(), &run.truth, r, r).unwrap();
    report(&run, cov.coverage, wall);
    if let Ok(dir) = std::env::var("CLEAN_PNG") {
        picture(
            &hw,
            &plan,
            &run,
            &cov,
            &format!("{dir}/clean_true_map_{seed}.png"),
        );
    }
    Outcome {
        coverage: cov.coverage,
        run,
    }
}

/// Saves the run as a picture (`CLEAN_PNG=DIR`): missed scored floor in
/// red, cleaned floor blue, the plan grey, the true trajectory black, where
/// each piece ended that was not reached as an orange dot, hidden obstacles
/// magenta.
fn picture(
    hw: &sweeper_sim::worlds::HiddenWorld,
    plan: &sweeper_cover::CoveragePlan,
    run: &CleanRun,
    cov: &sweeper_mission::eval::ExecutedCoverage,
    path: &str,
) {
    use sweeper_map::render::Picture;
    let grid = hw.world.grid();
    let mut pic = Picture::from_grid(grid, 8.0).unwrap();
    pic.tint_cells(grid, |i| cov.passes[i] > 0, [150, 200, 255], 1.0);
    pic.tint_cells(
        grid,
        |i| cov.scored[i] && cov.passes[i] == 0,
        [230, 30, 30],
        1.0,
    );
    let plan_xy: Vec<(f64, f64)> = plan.poses.iter().map(|p| (p.x, p.y)).collect();
    pic.polyline(&plan_xy, [150, 150, 150], 1.0);
    let truth: Vec<(f64, f64)> = run.truth.iter().map(|(_, p)| (p.x, p.y)).collect();
    pic.polyline(&truth, [0, 0, 0], 1.0);
    for p in &run.log {
        if p.status != NavStatus::Reached {
            if let Some((_, q)) = run.truth.iter().find(|(t, _)| *t >= p.end_time_s) {
                pic.disc(q.x, q.y, 3.0, [255, 140, 0]);
            }
        }
    }
    for ob in &hw.obstacles {
        let (hx, hy) = (ob.size_x_m / 2.0, ob.size_y_m / 2.0);
        let c = [
            (ob.x_m - hx, ob.y_m - hy),
            (ob.x_m + hx, ob.y_m - hy),
            (ob.x_m + hx, ob.y_m + hy),
            (ob.x_m - hx, ob.y_m + hy),
            (ob.x_m - hx, ob.y_m - hy),
        ];
        pic.polyline(&c, [255, 0, 255], 2.0);
    }
    pic.save_png(std::path::Path::new(path)).unwrap();
}

/// Prints the run's figures and the pieces ranked by how they ended.
fn report(run: &CleanRun, coverage: f64, wall_s: f64) {
    eprintln!(
        "coverage {coverage:.3}  cross-track {:.3} m (lanes {:.3}, transits {:.3})  loc rmse {:.3} m  sim {:.0} s  wall {wall_s:.1} s  \
         bumps {}  collisions {}  done {} left {} revisited {} unreachable {}  {}",
        run.cross_track_rmse_m,
        run.lane_cross_track_rmse_m,
        run.plan_cross_track_rmse_m,
        run.localisation_rmse_m,
        run.cleaning_time_s,
        run.bumps,
        run.collisions,
        run.pieces_done,
        run.pieces_skipped,
        run.pieces_revisited,
        run.pieces_unreachable,
        run.status
    );
    if std::env::var("CLEAN_LOG").is_ok() {
        for p in &run.log {
            let at = run
                .truth
                .iter()
                .find(|(t, _)| *t >= p.end_time_s)
                .map(|(_, q)| *q)
                .unwrap_or_default();
            eprintln!(
                "  #{:<3} {} {:?} start_fail {} t {:.0} at ({:.2}, {:.2}) len {:.1} loc_err {:.2}",
                p.index,
                p.cleaning,
                p.status,
                p.failed_to_reach_start,
                p.end_time_s,
                at.x,
                at.y,
                p.length_m,
                p.localisation_error_m
            );
        }
    }
    let mut why: BTreeMap<String, (usize, f64)> = BTreeMap::new();
    for p in &run.log {
        let key = format!(
            "{}{}{} {}",
            if p.cleaning { "clean" } else { "transit" },
            if p.revisit { " revisit" } else { "" },
            if p.failed_to_reach_start {
                " (start not reached)"
            } else {
                ""
            },
            match p.status {
                NavStatus::Reached => "reached".to_string(),
                NavStatus::PartlyDone { reason, .. } => format!("partly: {reason}"),
                NavStatus::Unreachable { reason } => format!("unreachable: {reason}"),
                s => format!("{s:?}"),
            }
        );
        let lost = match p.status {
            NavStatus::Reached => 0.0,
            NavStatus::PartlyDone { done_m, .. } => (p.length_m - done_m).max(0.0),
            _ => p.length_m,
        };
        let e = why.entry(key).or_default();
        e.0 += 1;
        e.1 += lost;
    }
    let mut rows: Vec<_> = why.into_iter().collect();
    rows.sort_by(|a, b| b.1 .1.total_cmp(&a.1 .1));
    for (k, (n, lost)) in rows {
        eprintln!("  {n:>4} × {k:<60} {lost:>7.1} m not driven");
    }
}

fn small_world(seed: u64) -> World {
    let cfg = RandomWorldConfig {
        width_m: 6.0,
        height_m: 7.5,
        ..RandomWorldConfig::default()
    };
    random_indoor(&cfg, seed).unwrap()
}

/// What the navigator cleans of a small generated world (6 m × 7.5 m, four
/// rooms) on the exact map, no hidden obstacles: measured 0.824 (0.732
/// before session 9's controller and bump fixes; issue 15's target for the
/// whole mission is 0.97; BENCHMARKS.md, "The demo"). Guarded here a
/// little below the measured value; raise it as the navigator improves.
const SMALL_WORLD_TRUE_MAP_COVERAGE_FLOOR: f64 = 0.80;

#[test]
fn on_the_true_map_a_small_world_is_cleaned() {
    let world = small_world(1);
    let out = clean_on_true_map(&world, 0, 0, 1);
    assert_eq!(out.run.collisions, 0);
    assert!(
        out.coverage >= SMALL_WORLD_TRUE_MAP_COVERAGE_FLOOR,
        "coverage {:.3}",
        out.coverage
    );
    // Every piece ends with a status, and the run is bounded by its budget.
    assert!(out.run.log.iter().all(|p| p.status.is_final()));
    assert!(
        out.run.status == "complete" || out.run.status.starts_with("partly done: "),
        "{}",
        out.run.status
    );
}

/// The default demo's cleaning (conference room, 3 hidden obstacles) with
/// the robot given the true world as its map, seeds 1 and 2: the
/// navigator's share of what the mission loses.
/// `cargo test --release -p sweeper-mission --test clean_true_map -- --ignored --nocapture`
#[test]
#[ignore = "diagnostic: minutes of CPU; prints the figures for the report"]
fn diagnostic_conference_room_on_the_true_map() {
    let mut world = sweeper_sim::worlds::conference_room(&Default::default()).unwrap();
    if world.start().is_none() {
        world.set_start(Some(Pose2::new(1.5, 3.0, 0.0)));
    }
    // `CLEAN_SEEDS=1,3` runs other seeds.
    let seeds: Vec<u64> = std::env::var("CLEAN_SEEDS")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![1, 2]);
    for seed in seeds {
        eprintln!("conference room, true map, seed {seed}:");
        clean_on_true_map(&world, 3, 0, seed);
    }
}

/// The default demo itself (`sweeper demo --clean --seed N`: mapping, SLAM
/// map, cleaning on it) through the library, seeds 1 and 2.
#[test]
#[ignore = "diagnostic: minutes of CPU; prints the figures for the report"]
fn diagnostic_default_demo_on_the_slam_map() {
    use sweeper_mission::demo::{run, DemoConfig};
    let world = sweeper_sim::worlds::conference_room(&Default::default()).unwrap();
    for seed in [1, 2] {
        let cfg = DemoConfig {
            clean: true,
            seed,
            ..DemoConfig::default()
        };
        let t = std::time::Instant::now();
        let r = run(&world, &cfg, |_, _, _| {}).unwrap();
        let wall = t.elapsed().as_secs_f64();
        let c = r.clean.as_ref().expect("the demo cleans");
        let cov = r.executed.as_ref().map_or(0.0, |e| e.coverage);
        eprintln!(
            "demo seed {seed}: collisions {} bumps {}",
            r.collisions, r.bumps
        );
        report(c, cov, wall);
    }
}
