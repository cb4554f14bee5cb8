//! `sweeper demo`: the whole job in a built-in world (the conference room by
//! default), with nothing but this repository. The pipeline is
//! [`sweeper_mission::demo`]; this command parses the options, shows
//! progress and writes the files.

use super::clock::CpuClock;
use super::common::write_pose_csv;
use super::progress::bar;
use anyhow::Context;
use std::path::PathBuf;
use sweeper_log::carmen::{write_carmen, LaserLine, WriteOptions};
use sweeper_log::tum::write_tum;
use sweeper_map::io::save_map_server;
use sweeper_mission::demo::{DemoConfig, Stage};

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
    /// only after 0.5 m / 0.436 rad of travel, so more frames cost little).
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
    /// `sweeper slam --param`); repeatable, applied after the TurtleBot
    /// Kinect profile's own.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
    /// Also execute the coverage plan with the robot's own software
    /// (localisation, controller, costmaps, bumper) and score the floor it
    /// really cleaned. Experimental: it does not yet reach its targets
    /// (issue 15), so it is off by default.
    #[arg(long)]
    clean: bool,
    /// Do not write demo.mcap (the run as a ROS 2 recording: the lap's
    /// /scan, /odom and /tf, /map as it grows, /coverage_plan, /plan and the
    /// cleaning run's /trajectory).
    #[arg(long)]
    no_mcap: bool,
}

pub fn run(a: DemoArgs) -> anyhow::Result<()> {
    if !(a.margin.is_finite() && a.margin >= 0.0) {
        anyhow::bail!(
            "--margin must be a non-negative number of metres, got {}",
            a.margin
        );
    }
    let mut cfg = DemoConfig {
        seed: a.seed,
        slam_every: a.slam_every,
        margin_m: a.margin,
        disparity_steps: a.disparity_steps,
        clean: a.clean,
        map_update_interval_s: (!a.no_mcap)
            .then_some(sweeper_mission::recording::MAP_UPDATE_INTERVAL_S),
        ..DemoConfig::default()
    };
    for p in &a.params {
        cfg.slam.set_pair(p)?;
    }
    let world = sweeper_sim::worlds::builtin(&a.world).with_context(|| a.world.clone())?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("{}", a.out.display()))?;
    let out = |name: &str| a.out.join(name);

    let clock = CpuClock::process();
    let (mut shown, mut mapping_started, mut slam_cpu_s) = (None, 0.0, 0.0);
    let run = sweeper_mission::demo::run(&world, &cfg, |stage, done, total| {
        if done == 0 {
            if let Some(b) = shown.take() {
                indicatif::ProgressBar::finish_and_clear(&b);
            }
            shown = bar(total, stage.label(), "");
            if stage == Stage::Mapping {
                mapping_started = clock.now();
            }
        }
        if let Some(b) = &shown {
            b.set_position(done);
        }
        if done == total {
            if stage == Stage::Mapping {
                slam_cpu_s = clock.now() - mapping_started;
            }
            if let Some(b) = shown.take() {
                b.finish_and_clear();
            }
        }
    })
    .with_context(|| a.world.clone())?;

    let lap = &run.lap;
    write_carmen(
        &out("run.clf"),
        &lap.recording,
        &WriteOptions {
            laser_line: LaserLine::RobotLaser1,
        },
    )?;
    write_tum(&out("truth.tum"), &lap.truth)?;
    println!(
        "simulated  {} Kinect scans, {:.1} s, {:.1} m driven; odometry ends {:.2} m off",
        lap.recording.scan_count(),
        run.simulated_s(),
        lap.distance_m,
        lap.final_position_error_m()
    );

    save_map_server(&out("map.yaml"), &run.map)?;
    write_tum(&out("slam.tum"), &run.estimate)?;
    let agree = &run.agreement;
    println!(
        "mapped     {} updates, {} resamplings, {:.1} s CPU; trajectory RMSE {:.3} m vs truth; map agrees with the room on {:.1} % of the {} cells both call known ({:.1} % falsely occupied, {:.1} % falsely free)",
        run.slam_stats.updates,
        run.slam_stats.resamplings,
        slam_cpu_s,
        run.trajectory.rmse_m,
        100.0 * agree.fraction(),
        agree.both_known,
        100.0 * agree.false_occupied_fraction(),
        100.0 * agree.false_free_fraction(),
    );

    let m = &run.plan.metrics;
    write_pose_csv(&out("cover.csv"), &run.plan.poses)?;
    println!(
        "coverage   {} cells, {:.1} % of the floor, repeat {:.1} %, {:.1} m, {} turns, {:.0} ms; {} path samples touch the real room's obstacles",
        m.cells,
        100.0 * m.coverage,
        100.0 * m.repeat_fraction,
        m.path_length_m,
        m.turns,
        m.compute_ms,
        run.colliding_samples
    );
    let from = if run.clean.is_some() {
        "the end of the cleaning run"
    } else {
        "the end of the coverage plan"
    };
    println!(
        "returning  {:.1} m from {from} to the start (A*, costmap-aware)",
        run.home_length_m()
    );

    if let Some(c) = &run.clean {
        write_tum(&out("clean_truth.tum"), &c.truth)?;
        write_tum(&out("clean_estimate.tum"), &c.estimate)?;
        println!(
            "cleaned    {:.1} % of the true floor in {:.0} s (simulated), {:.1} m driven, repeat {:.1} %; {} collisions, {} bumps; localisation RMSE {:.3} m (max {:.2} m), cross-track RMSE {:.3} m; {}",
            100.0 * c.coverage_executed,
            c.cleaning_time_s,
            c.driven_m,
            100.0 * c.repeat_fraction,
            c.collisions,
            c.bumps,
            c.localisation_rmse_m,
            c.localisation_max_error_m,
            c.cross_track_rmse_m,
            c.status
        );
    }
    run.slam_picture()?.save_png(&out("slam.png"))?;
    run.cover_picture()?.save_png(&out("cover.png"))?;
    let summary = run.summary(&a.world, &cfg, slam_cpu_s);
    let json = serde_json::to_string_pretty(&summary)?;
    // report.json is the name for it; summary.json stays for
    // existing readers.
    for name in ["report.json", "summary.json"] {
        sweeper_map::atomic::write_bytes_atomic(&out(name), json.as_bytes())
            .with_context(|| format!("{}", out(name).display()))?;
    }
    if !a.no_mcap {
        sweeper_mission::recording::write_demo_mcap(&out("demo.mcap"), &run)?;
    }
    let mcap_file = if a.no_mcap { "" } else { " demo.mcap" };
    let clean_files = if run.clean.is_some() {
        " clean_truth.tum clean_estimate.tum"
    } else {
        ""
    };
    println!(
        "wrote      {}: run.clf truth.tum slam.tum map.yaml/.pgm slam.png cover.png cover.csv{clean_files}{mcap_file} report.json summary.json",
        a.out.display()
    );
    Ok(())
}
