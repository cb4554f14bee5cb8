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
    /// Snap the Kinect's depths to its disparity steps (0.00307·z² m: 12 mm
    /// at 2 m, 77 mm at 5 m), as a real Kinect v1 quantises them.
    #[arg(long)]
    disparity_steps: bool,
    /// Extra SLAM parameter (`name=value`, GMapping or loop-closure names, as
    /// `sweeper slam --param`); repeatable, applied after the demo's own.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
}

#[derive(Serialize)]
struct Summary {
    world: String,
    seed: u64,
    disparity_steps: bool,
    scans: usize,
    simulated_s: f64,
    driven_m: f64,
    odometry_final_error_m: f64,
    slam_final_error_m: f64,
    slam_ate_rmse_m: f64,
    slam_cpu_s: f64,
    map_agreement: f64,
    /// Cells both the SLAM map and the world call known.
    map_cells_compared: usize,
    /// Share of those the SLAM map calls occupied where the world is free.
    map_false_occupied: f64,
    /// Share of those the SLAM map calls free where the world is blocked.
    map_false_free: f64,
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
    let mut noise = NoiseConfig::preset("kobuki")?;
    if a.disparity_steps {
        noise.depth = noise.depth.with_disparity_steps();
    }
    let sim_cfg = SimConfig {
        robot,
        noise,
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
    // Filter updates every 0.5 m / 0.436 rad, as the TurtleBot's GMapping
    // launch file sets them (turtlebot_navigation gmapping.launch.xml), not
    // GMapping's 1 m / 0.5 rad: the narrow view needs the denser map (over
    // 5 runs × 3 filter seeds: worst map agreement 96.0 % instead of 94.0 %,
    // mean trajectory RMSE 0.10 m instead of 0.12 m).
    cfg.set("linearUpdate", "0.5")?;
    cfg.set("angularUpdate", "0.436")?;
    // Motion noise 0.3× GMapping's (srr 0.03, srt 0.06, str 0.03, stt 0.06),
    // pinned here so the demo does not move with the library's default. The
    // simulated Kobuki drifts about 3 % of the distance; over 5 runs × 3
    // filter seeds this and GMapping's own 0.1/0.2 both average 96.8-96.9 %
    // map agreement, but at GMapping's, demo seed 2 maps 94.9 %.
    for (k, v) in [
        ("srr", "0.03"),
        ("srt", "0.06"),
        ("str", "0.03"),
        ("stt", "0.06"),
    ] {
        cfg.set(k, v)?;
    }
    // The Kinect reports no return both for nothing within 6 m and for
    // surfaces nearer than its 0.8 m minimum, as the wall ahead at a corner
    // of the lap: such beams clear only up to cells already mapped as
    // occupied, not through the wall (seed 1: 2.0 % of the compared cells
    // were wall called free, 8 % of the known cells lay outside the world).
    cfg.set("noReturnStop", "true")?;
    for p in &a.params {
        cfg.set_pair(p)?;
    }
    let b = bar(slam_rec.scan_count() as u64, "mapping");
    let t0 = cpu_seconds().unwrap_or(0.0);
    let slam = sweeper_slam::driver::run_recording(&slam_rec, &cfg, a.seed, |done, _, _| {
        if let Some(b) = &b {
            b.set_position(done as u64);
        }
    })?;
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
    let agree = map_agreement(&map, &world);
    let agreement = agree.fraction();
    println!(
        "mapped     {} updates, {} resamplings, {:.1} s CPU; trajectory RMSE {:.3} m vs truth; map agrees with the room on {:.1} % of the {} cells both call known ({:.1} % falsely occupied, {:.1} % falsely free)",
        slam.stats.updates,
        slam.stats.resamplings,
        slam_cpu_s,
        ate,
        100.0 * agreement,
        agree.both_known,
        100.0 * agree.false_occupied as f64 / agree.both_known.max(1) as f64,
        100.0 * agree.false_free as f64 / agree.both_known.max(1) as f64,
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
        disparity_steps: a.disparity_steps,
        scans,
        simulated_s: run.truth.last().map_or(0.0, |t| t.0),
        driven_m: run.distance_m,
        odometry_final_error_m: run.final_position_error_m(),
        slam_final_error_m: slam_final,
        slam_ate_rmse_m: ate,
        slam_cpu_s,
        map_agreement: agreement,
        map_cells_compared: agree.both_known,
        map_false_occupied: agree.false_occupied as f64 / agree.both_known.max(1) as f64,
        map_false_free: agree.false_free as f64 / agree.both_known.max(1) as f64,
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

/// How the SLAM map agrees with the true world, cell by cell.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Agreement {
    /// Cells that both call known (free or occupied).
    both_known: usize,
    /// Of those, SLAM occupied where the world is free.
    false_occupied: usize,
    /// Of those, SLAM free where the world is blocked.
    false_free: usize,
}

impl Agreement {
    /// Share of the cells both call known on which they agree.
    fn fraction(&self) -> f64 {
        let bad = self.false_occupied + self.false_free;
        (self.both_known - bad.min(self.both_known)) as f64 / self.both_known.max(1) as f64
    }
}

/// Compares the SLAM map with the true world on every cell the SLAM map
/// calls known. The SLAM map is in the world frame because odometry starts
/// at the true start pose.
///
/// The truth is the world's grid as the robot meets it: occupied where an
/// obstacle reaches below the body height (0.42 m). That is also what the
/// scan sees: every obstacle of the conference room stands on the floor and
/// reaches above the Kinect's scan height (0.287 m) — walls, table legs,
/// chair blocks, the cabinet — while the table tops (0.71–0.75 m) neither
/// stop the robot nor show in the scan, so the floor under a table is free
/// in both. Cells outside the world's grid count as blocked, as the
/// simulator treats them (a SLAM cell cleared beyond the walls is an error,
/// not left out).
fn map_agreement(map: &OccupancyGrid, world: &World) -> Agreement {
    let truth = world.grid();
    let mut a = Agreement::default();
    for (cell, s) in map.iter() {
        if s == CellState::Unknown {
            continue;
        }
        let (x, y) = map.cell_center(cell);
        let t = truth
            .world_to_cell(x, y)
            .and_then(|tc| truth.get(tc))
            .unwrap_or(CellState::Occupied);
        if t == CellState::Unknown {
            continue;
        }
        a.both_known += 1;
        match (s, t) {
            (CellState::Occupied, CellState::Free) => a.false_occupied += 1,
            (CellState::Free, CellState::Occupied) => a.false_free += 1,
            _ => {}
        }
    }
    a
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
