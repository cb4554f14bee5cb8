//! `sweeper demo`: the whole job on the built-in conference room, with
//! nothing but this repository.
//!
//! 1. simulate the TurtleBot (Kobuki + Kinect, "kobuki" odometry noise)
//!    driving once around the thesis's conference room, recording a CARMEN log;
//! 2. map the room from that log with the particle filter;
//! 3. plan a full-coverage cleaning path on the SLAM map;
//! 4. plan the way back to the start with A* on the inflated SLAM map;
//! 5. score everything against the simulator's ground truth and write the
//!    files and pictures into the output folder.

use super::common::{cpu_seconds, write_pose_csv};
use anyhow::Context;
use serde::Serialize;
use std::io::IsTerminal;
use std::path::PathBuf;
use sweeper_cover::{plan_coverage, CoverConfig};
use sweeper_log::carmen::{write_carmen, LaserLine, WriteOptions};
use sweeper_log::tum::write_tum;
use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::io::save_map_server;
use sweeper_map::render::{colors, Picture};
use sweeper_map::{CellState, OccupancyGrid, Pose2};
use sweeper_plan::{Algorithm, GridPlanner, PlannerConfig};
use sweeper_sim::record::{record, RecordConfig};
use sweeper_sim::route::{plan_around, AROUND_OFFSET_M};
use sweeper_sim::{NoiseConfig, RobotParams, SimConfig, World};
use sweeper_slam::SlamConfig;

#[derive(clap::Args)]
pub struct DemoArgs {
    /// Output folder (created if missing).
    #[arg(short = 'o', long, default_value = "out/demo")]
    out: PathBuf,
    /// Seed of the simulation and the particle filter.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Built-in world to run in (see `sweeper sim worlds`).
    #[arg(long, default_value = "conference_room")]
    world: String,
    /// Map with every N-th Kinect frame (1: all of them; the filter updates
    /// only after 1 m / 0.5 rad of travel, so more frames cost little).
    #[arg(long, default_value_t = 1)]
    slam_every: usize,
    /// Extra clearance (m) added to the robot radius when planning on the
    /// SLAM map, for the map's own error.
    #[arg(long, default_value_t = 0.05)]
    margin: f64,
    /// Extra SLAM parameter (`name=value`, GMapping or loop-closure names, as
    /// `sweeper slam --param`); repeatable, applied after the demo's own.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
}

#[derive(Serialize)]
struct Summary {
    world: String,
    seed: u64,
    scans: usize,
    simulated_s: f64,
    driven_m: f64,
    odometry_final_error_m: f64,
    slam_final_error_m: f64,
    slam_ate_rmse_m: f64,
    slam_cpu_s: f64,
    map_agreement: f64,
    coverage: f64,
    coverage_repeat_fraction: f64,
    coverage_path_m: f64,
    coverage_turns: usize,
    coverage_cells: usize,
    coverage_ms: f64,
    coverage_samples_colliding_in_true_world: usize,
    return_path_m: f64,
}

fn bar(len: u64, msg: &'static str) -> Option<indicatif::ProgressBar> {
    std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(len);
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg:>10} [{bar:40}] {pos}/{len} {per_sec}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_message(msg);
        b
    })
}

pub fn run(a: DemoArgs) -> anyhow::Result<()> {
    if !(a.margin.is_finite() && a.margin >= 0.0) {
        anyhow::bail!(
            "--margin must be a non-negative number of metres, got {}",
            a.margin
        );
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}", a.out.display()))?;
    let out = |name: &str| a.out.join(name);
    let world = sweeper_sim::worlds::builtin(&a.world).with_context(|| a.world.clone())?;
    let robot = RobotParams::KOBUKI;

    // 1. Drive around the room once, recording odometry and Kinect scans.
    let route = plan_around(&world, AROUND_OFFSET_M).with_context(|| a.world.clone())?;
    let sim_cfg = SimConfig {
        robot,
        noise: NoiseConfig::preset("kobuki")?,
        seed: a.seed,
        ..SimConfig::default()
    };
    let b = bar(1000, "driving");
    let run = record(
        world.clone(),
        route,
        sim_cfg,
        &RecordConfig::default(),
        |f| {
            if let Some(b) = &b {
                b.set_position((f * 1000.0) as u64);
            }
        },
    )
    .with_context(|| a.world.clone())?;
    if let Some(b) = b {
        b.finish_and_clear();
    }
    let rec = &run.recording;
    write_carmen(
        &out("run.clf"),
        rec,
        &WriteOptions {
            laser_line: LaserLine::RobotLaser1,
        },
    )?;
    write_tum(&out("truth.tum"), &run.truth)?;
    let scans = rec.scan_count();
    println!(
        "simulated  {scans} Kinect scans, {:.1} s, {:.1} m driven; odometry ends {:.2} m off",
        run.truth.last().map_or(0.0, |t| t.0),
        run.distance_m,
        run.final_position_error_m()
    );

    // 2. SLAM on the recording (every `slam_every`-th frame); the matcher climbs on
    // every 4th of the Kinect's 640 beams (the map still takes them all).
    let every = a.slam_every.max(1);
    let slam_rec = sweeper_log::Recording {
        params: rec.params.clone(),
        frames: rec
            .scans()
            .enumerate()
            .filter(|(i, _)| i % every == 0)
            .map(|(_, f)| f.clone())
            .collect(),
        ..Default::default()
    };
    let mut cfg = SlamConfig::default();
    cfg.set("beamSkip", "3")?;
    // Poses between filter updates carried by odometry (GMapping's way): on
    // the Kinect's 57° pseudo-scans, matching every scan drifts (seeds 1–3:
    // trajectory RMSE 0.15–1.2 m with it, 0.05–0.09 m without, at a tenth
    // of the CPU).
    cfg.set("trackEveryScan", "false")?;
    // The Kinect reports no return both for nothing within 6 m and for
    // surfaces nearer than its 0.8 m minimum, as the wall ahead at a corner
    // of the lap: such beams clear only up to cells already mapped as
    // occupied, not through the wall (seed 1: 2.0 % of the compared cells
    // were wall called free, 8 % of the known cells lay outside the world).
    cfg.log_odds.stop_free_above = 0.0;
    for p in &a.params {
        cfg.set_pair(p)?;
    }
    let b = bar(slam_rec.scan_count() as u64, "mapping");
    let t0 = cpu_seconds().unwrap_or(0.0);
    let slam = sweeper_slam::driver::run_recording(&slam_rec, &cfg, a.seed, |done, _, _| {
        if let Some(b) = &b {
            b.set_position(done as u64);
        }
    });
    let slam_cpu_s = cpu_seconds().unwrap_or(0.0) - t0;
    if let Some(b) = b {
        b.finish_and_clear();
    }
    let map = slam
        .map
        .context("the particle filter produced no map (no scans?)")?;
    save_map_server(&out("map.yaml"), &map)?;
    let truth_at_scans: Vec<Pose2> = slam_rec.frames.iter().filter_map(|f| f.true_pose).collect();
    let est: Vec<(f64, Pose2)> = slam
        .trajectory
        .poses
        .iter()
        .map(|p| (p.time_s, p.pose))
        .collect();
    write_tum(&out("slam.tum"), &est)?;
    let errors: Vec<f64> = est
        .iter()
        .zip(&truth_at_scans)
        .map(|((_, e), t)| e.distance(t))
        .collect();
    let ate = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    let slam_final = errors.last().copied().unwrap_or(0.0);
    let agreement = map_agreement(&map, &world);
    println!(
        "mapped     {} updates, {} resamplings, {:.1} s CPU; trajectory RMSE {:.3} m vs truth; map agrees with the room on {:.1} % of known cells",
        slam.stats.updates,
        slam.stats.resamplings,
        slam_cpu_s,
        ate,
        100.0 * agreement
    );

    // 3. Coverage on the SLAM map, starting where the robot stopped.
    let here = est.last().map(|p| p.1).unwrap_or_default();
    let cover_cfg = CoverConfig {
        robot_radius_m: robot.body_radius_m + a.margin,
        tool_radius_m: robot.body_radius_m,
        ..CoverConfig::default()
    };
    let plan = plan_coverage(&map, &cover_cfg, Some((here.x, here.y)))
        .context("coverage planning on the SLAM map")?;
    let m = &plan.metrics;
    let path: Vec<(f64, f64)> = plan.poses.iter().map(|p| (p.x, p.y)).collect();
    let colliding = colliding_samples(&world, &path, robot.body_radius_m, 0.5 * map.resolution_m());
    write_pose_csv(&out("cover.csv"), &plan.poses)?;
    println!(
        "coverage   {} cells, {:.1} % of the floor, repeat {:.1} %, {:.1} m, {} turns, {:.0} ms; {} path samples touch the real room's obstacles",
        m.cells,
        100.0 * m.coverage,
        100.0 * m.repeat_fraction,
        m.path_length_m,
        m.turns,
        m.compute_ms,
        colliding
    );

    // 4. Back to the start: A* on the inflated SLAM map.
    let costmap = Costmap::from_grid(
        &map,
        &CostmapConfig {
            robot_radius_m: robot.body_radius_m + a.margin,
            ..CostmapConfig::default()
        },
    )?;
    let mut planner = GridPlanner::from_costmap(&costmap, PlannerConfig::default())?;
    let end = plan.poses.last().copied().unwrap_or(here);
    let start_pose = run.truth.first().map(|t| t.1).unwrap_or_default();
    let home = plan_home(&mut planner, &map, end, start_pose)?;
    let home_m: f64 = home
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    println!("returning  {home_m:.1} m from the end of the cleaning run to the start (A*, costmap-aware)");

    // 5. Pictures and the summary.
    let scale = Picture::fit_scale(&map, 1000);
    let mut pic = Picture::from_grid(&map, scale)?;
    let truth_xy: Vec<(f64, f64)> = run.truth.iter().map(|t| (t.1.x, t.1.y)).collect();
    let odom_xy: Vec<(f64, f64)> = rec.frames.iter().map(|f| (f.odom.x, f.odom.y)).collect();
    pic.polyline(&odom_xy, colors::GOAL, 1.5);
    pic.polyline(&truth_xy, colors::TRUTH, 2.0);
    pic.polyline(
        &est.iter().map(|p| (p.1.x, p.1.y)).collect::<Vec<_>>(),
        colors::ESTIMATE,
        1.5,
    );
    pic.scale_bar();
    pic.save_png(&out("slam.png"))?;
    let mut pic = Picture::from_grid(&map, scale)?;
    let cell_of = &plan.cell_of;
    for (i, _) in plan.cells.iter().enumerate() {
        pic.tint_cells(
            &map,
            |k| cell_of[k] == i as u32 + 1,
            colors::palette(i),
            0.55,
        );
    }
    pic.polyline(&path, colors::PATH, 1.5);
    pic.polyline(&home, colors::TRANSIT, 2.5);
    pic.pose(here, 0.3, colors::START);
    pic.scale_bar();
    pic.save_png(&out("cover.png"))?;

    let summary = Summary {
        world: a.world.clone(),
        seed: a.seed,
        scans,
        simulated_s: run.truth.last().map_or(0.0, |t| t.0),
        driven_m: run.distance_m,
        odometry_final_error_m: run.final_position_error_m(),
        slam_final_error_m: slam_final,
        slam_ate_rmse_m: ate,
        slam_cpu_s,
        map_agreement: agreement,
        coverage: m.coverage,
        coverage_repeat_fraction: m.repeat_fraction,
        coverage_path_m: m.path_length_m,
        coverage_turns: m.turns,
        coverage_cells: m.cells,
        coverage_ms: m.compute_ms,
        coverage_samples_colliding_in_true_world: colliding,
        return_path_m: home_m,
    };
    let json = serde_json::to_string_pretty(&summary)?;
    sweeper_map::atomic::write_bytes_atomic(&out("summary.json"), json.as_bytes())
        .with_context(|| format!("{}", out("summary.json").display()))?;
    println!(
        "wrote      {}: run.clf truth.tum slam.tum map.yaml/.pgm slam.png cover.png cover.csv summary.json",
        a.out.display()
    );
    Ok(())
}

/// Share of the cells that both the SLAM map and the true world call known
/// (free or occupied) on which they agree. The SLAM map is in the world
/// frame because odometry starts at the true start pose.
fn map_agreement(map: &OccupancyGrid, world: &World) -> f64 {
    let truth = world.grid();
    let (mut both, mut agree) = (0usize, 0usize);
    for (cell, s) in map.iter() {
        if s == CellState::Unknown {
            continue;
        }
        let (x, y) = map.cell_center(cell);
        let Some(tc) = truth.world_to_cell(x, y) else {
            continue;
        };
        let t = truth.get(tc).unwrap_or(CellState::Unknown);
        if t == CellState::Unknown {
            continue;
        }
        both += 1;
        agree += usize::from(t == s);
    }
    agree as f64 / both.max(1) as f64
}

/// Points every `step_m` along the path where the robot body would touch an
/// obstacle of the true world.
fn colliding_samples(world: &World, path: &[(f64, f64)], radius_m: f64, step_m: f64) -> usize {
    let mut n = 0;
    for w in path.windows(2) {
        let len = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        let k = (len / step_m).ceil().max(1.0) as usize;
        for i in 0..k {
            let f = i as f64 / k as f64;
            let (x, y) = (
                w[0].0 + f * (w[1].0 - w[0].0),
                w[0].1 + f * (w[1].1 - w[0].1),
            );
            n += usize::from(!world.disc_is_free(x, y, radius_m));
        }
    }
    n
}

fn plan_home(
    planner: &mut GridPlanner,
    map: &OccupancyGrid,
    from: Pose2,
    to: Pose2,
) -> anyhow::Result<Vec<(f64, f64)>> {
    let snap = |p: Pose2, what: &str| -> anyhow::Result<sweeper_map::GridCell> {
        let (gx, gy) = map.world_to_grid_f(p.x, p.y);
        planner
            .nearest_passable(
                gx.floor() as i64,
                gy.floor() as i64,
                0.5 / map.resolution_m(),
            )
            .with_context(|| {
                format!(
                    "{what} ({:.2}, {:.2}) has no free cell within 0.5 m",
                    p.x, p.y
                )
            })
    };
    let (s, g) = (
        snap(from, "end of the cleaning run")?,
        snap(to, "start pose")?,
    );
    let plan = planner.plan(s, g, Algorithm::default())?;
    Ok(plan.cells.iter().map(|&c| map.cell_center(c)).collect())
}
