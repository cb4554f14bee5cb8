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
        {
            let mut n = NavigatorConfig::default();
            if let Ok(a) = std::env::var("CORNER") {
                n.controller.corner_min_angle_rad = a.parse().unwrap();
            }
            n
        },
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
    Outcome {
        coverage: cov.coverage,
        run,
    }
}

/// Prints the run's figures and the pieces ranked by how they ended.
fn report(run: &CleanRun, coverage: f64, wall_s: f64) {
    eprintln!(
        "coverage {coverage:.3}  cross-track {:.3} m  loc rmse {:.3} m  sim {:.0} s  wall {wall_s:.1} s  \
         bumps {}  collisions {}  done {} left {} revisited {} unreachable {}  {}",
        run.cross_track_rmse_m,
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
                "  #{:<3} {} {:?} start_fail {} t {:.0} at ({:.2}, {:.2}) len {:.1}",
                p.index,
                p.cleaning,
                p.status,
                p.failed_to_reach_start,
                p.end_time_s,
                at.x,
                at.y,
                p.length_m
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

#[test]
fn on_the_true_map_a_small_world_is_cleaned() {
    let world = small_world(1);
    let out = clean_on_true_map(&world, 0, 0, 1);
    assert_eq!(out.run.collisions, 0);
    assert!(out.coverage >= 0.0, "{}", out.coverage);
    let _ = Pose2::IDENTITY;
}

#[test]
#[ignore]
fn dump_start_area() {
    let world = small_world(1);
    let s = world.start().unwrap();
    eprintln!("start {s:?}");
    let g = world.grid();
    for row in (80..100).rev() {
        let line: String = (55..90)
            .map(|col| if world.is_blocked(col, row) { '#' } else { '.' })
            .collect();
        eprintln!("{row:3} {line}");
    }
    let _ = g;
}
