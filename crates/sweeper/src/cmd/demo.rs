//! `sweeper demo`: the whole mission in a simulated world (the conference
//! room by default, any built-in world or map file, or a series of random
//! worlds), with nothing but this repository. The pipeline is
//! [`sweeper_mission::demo`]; this command parses the options, shows the
//! stage on a terminal, measures CPU per stage and writes the files.
//!
//! Every file is written atomically, and only after the mission ran: a
//! mission that fails leaves no output behind.

use super::clock::CpuClock;
use super::common::write_pose_csv;
use super::progress::bar;
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sweeper_log::carmen::{write_carmen, LaserLine, WriteOptions};
use sweeper_log::tum::write_tum;
use sweeper_map::io::save_map_server;
use sweeper_mission::demo::report::DemoReport;
use sweeper_mission::demo::world_setup::true_world;
use sweeper_mission::demo::{DemoConfig, DemoRun, Stage};
use sweeper_sim::World;

#[derive(clap::Args)]
pub struct DemoArgs {
    /// Output folder (created if missing).
    #[arg(short = 'o', long, default_value = "out/demo")]
    out: PathBuf,
    /// Seed of the simulation, the particle filter and the hidden
    /// obstacles (with --worlds random: of the first world).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The true world: a built-in name (see `sweeper sim worlds`) or a map
    /// file (map_server YAML, floor-plan PNG/PGM; the robot starts in its
    /// largest room).
    #[arg(long, default_value = "conference_room", conflicts_with = "worlds")]
    world: String,
    /// Run a series of generated worlds instead (`random`): `--count` of
    /// them, seeds from `--seed`; one row per mission and the aggregate.
    #[arg(long, value_parser = ["random"])]
    worlds: Option<String>,
    /// Missions with --worlds random.
    #[arg(long, default_value_t = 20, requires = "worlds")]
    count: u64,
    /// Boxes or chairs (at the scan's height) hidden in the true world
    /// before cleaning, not there while mapping.
    #[arg(long, default_value_t = 3)]
    hidden_obstacles: usize,
    /// Also hide objects below the scan plane, which only the bumper finds
    /// (2 when given without a number).
    #[arg(long, num_args = 0..=1, default_missing_value = "2", value_name = "N")]
    low_obstacles: Option<usize>,
    /// Goal of the A* leg in the world frame, `X,Y` metres (default: the
    /// thesis's pixel (200, 150) of the saved map). Must be free.
    #[arg(long, value_name = "X,Y", value_parser = parse_xy, allow_hyphen_values = true)]
    goal: Option<(f64, f64)>,
    /// Map and plan only: do not drive the A* leg or execute the coverage
    /// plan (by default the robot's own software, with localisation,
    /// controller, costmaps and bumper, cleans the true room and is scored
    /// on the true floor).
    #[arg(long)]
    no_clean: bool,
    /// Map with every N-th Kinect frame (1: all of them; the filter updates
    /// only after `linearUpdate` / `angularUpdate` of travel, so more frames
    /// cost little).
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
    /// `sweeper slam --param`); repeatable, applied after the defaults are
    /// adapted to the Kinect's scans.
    #[arg(long = "param", value_name = "KEY=VALUE")]
    params: Vec<String>,
    /// Clean (the default; kept for scripts that pass it).
    #[arg(long, hide = true, conflicts_with = "no_clean")]
    clean: bool,
    /// Do not write demo.mcap (the run as a ROS 2 recording: the lap's
    /// /scan, /odom and /tf, /map as it grows, /plan, /coverage_plan and the
    /// robot's /trajectory).
    #[arg(long)]
    no_mcap: bool,
}

fn parse_xy(s: &str) -> Result<(f64, f64), String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("expected X,Y in metres, got {s:?}"))?;
    let num = |v: &str| {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{v:?} is not a number of metres"))
    };
    Ok((num(x)?, num(y)?))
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
        // --clean is the default; it only conflicts with --no-clean.
        clean: a.clean || !a.no_clean,
        map_update_interval_s: (!a.no_mcap)
            .then_some(sweeper_mission::recording::MAP_UPDATE_INTERVAL_S),
        astar_goal: a.goal,
        ..DemoConfig::default()
    };
    cfg.hidden.count = a.hidden_obstacles;
    cfg.hidden.low_count = a.low_obstacles.unwrap_or(0);
    for p in &a.params {
        // Refuse a bad pair now rather than after the lap is simulated.
        sweeper_slam::SlamConfig::default().set_pair(p)?;
    }
    cfg.slam_params = a.params.clone();
    let radius = cfg.robot.body_radius_m;
    if a.worlds.is_none() {
        let world = true_world(&a.world, radius).with_context(|| a.world.clone())?;
        let report = mission(&world, &a.world, &cfg, &a.out, true)?;
        println!(
            "wrote      {}: report.json report.md world.yaml map.yaml slam.png astar.png cover.png{} …",
            a.out.display(),
            if report.coverage_executed.is_some() {
                " cleaned.png"
            } else {
                ""
            }
        );
        return Ok(());
    }
    // A series of generated worlds, each in its own folder.
    println!(
        "{:<10} {:>8} {:>8} {:>8} {:>6} {:>5} {:>7} {:>8}  status",
        "world", "map", "planned", "cleaned", "coll.", "bumps", "loc m", "sim s"
    );
    let mut rows = Vec::new();
    for i in 0..a.count {
        let seed = a.seed.wrapping_add(i);
        let name = format!("random-{seed}");
        let world = true_world(&name, radius).with_context(|| name.clone())?;
        let cfg = DemoConfig {
            seed,
            ..cfg.clone()
        };
        let r = mission(&world, &name, &cfg, &a.out.join(&name), false)?;
        let opt = |v: Option<f64>, d: usize| v.map_or("–".into(), |v| format!("{v:.d$}"));
        println!(
            "{:<10} {:>8.3} {:>8.3} {:>8} {:>6} {:>5} {:>7} {:>8}  {}",
            name,
            r.map_cell_agreement,
            r.coverage_planned,
            opt(r.coverage_executed, 3),
            r.collisions.map_or("–".into(), |v| v.to_string()),
            r.bumps.map_or("–".into(), |v| v.to_string()),
            opt(r.localisation_rmse_m, 3),
            opt(r.cleaning_time_s, 0),
            r.status
        );
        rows.push(r);
    }
    let n = rows.len().max(1) as f64;
    let mean = |f: &dyn Fn(&DemoReport) -> Option<f64>| {
        let v: Vec<f64> = rows.iter().filter_map(f).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let complete = rows.iter().filter(|r| r.status == "complete").count();
    let collisions: usize = rows.iter().filter_map(|r| r.collisions).sum();
    println!(
        "aggregate  {} missions, {} complete; mean map agreement {:.3}, planned {:.3}, cleaned {}; {} collisions in all; mean localisation RMSE {} m",
        rows.len(),
        complete,
        rows.iter().map(|r| r.map_cell_agreement).sum::<f64>() / n,
        rows.iter().map(|r| r.coverage_planned).sum::<f64>() / n,
        mean(&|r| r.coverage_executed).map_or("–".into(), |v| format!("{v:.3}")),
        collisions,
        mean(&|r| r.localisation_rmse_m).map_or("–".into(), |v| format!("{v:.3}")),
    );
    Ok(())
}

/// Runs one mission in `world` and writes its files to `out`; `verbose`
/// prints a line per stage.
fn mission(
    world: &World,
    name: &str,
    cfg: &DemoConfig,
    out: &Path,
    verbose: bool,
) -> anyhow::Result<DemoReport> {
    // Process CPU (every thread: SLAM weighs particles on a pool), each
    // stage counted once from its start to its end, so the stages add up
    // to the process's total (`cpu_total_s`) less what runs between them.
    let clock = CpuClock::process();
    let t_start = clock.now();
    let mut cpu_s: BTreeMap<&'static str, f64> = BTreeMap::new();
    let mut shown: Option<indicatif::ProgressBar> = None;
    let mut open: Option<(Stage, f64)> = None;
    let run = sweeper_mission::demo::run(world, cfg, |stage, done, total| {
        if open.is_none_or(|(s, _)| s != stage) {
            if let Some(b) = shown.take() {
                b.finish_and_clear();
            }
            if let Some((s, t0)) = open.take() {
                *cpu_s.entry(s.key()).or_insert(0.0) += clock.now() - t0;
            }
            shown = bar(total, &format!("{name}: {}", stage.label()), "");
            open = Some((stage, clock.now()));
        }
        if let Some(b) = &shown {
            b.set_position(done);
        }
        if done >= total {
            if let Some((s, t0)) = open.take() {
                *cpu_s.entry(s.key()).or_insert(0.0) += clock.now() - t0;
            }
            if let Some(b) = shown.take() {
                b.finish_and_clear();
            }
        }
    })
    .with_context(|| name.to_string())?;
    for s in Stage::ALL {
        if cfg.clean || !matches!(s, Stage::Cleaning) {
            cpu_s.entry(s.key()).or_insert(0.0);
        }
    }
    let cpu_total_s = clock.now() - t_start;
    let report = DemoReport::new(&run, name, cfg, cpu_s, cpu_total_s);
    write_files(&run, &report, out)?;
    // demo.mcap needs the map as it grew, which is kept unless --no-mcap.
    if cfg.map_update_interval_s.is_some() {
        sweeper_mission::recording::write_demo_mcap(&out.join("demo.mcap"), &run)?;
    }
    if verbose {
        print_summary(&run, &report);
    }
    Ok(report)
}

/// Writes every product of a mission into `out`.
fn write_files(run: &DemoRun, report: &DemoReport, out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("{}", out.display()))?;
    let f = |name: &str| out.join(name);
    let lap = &run.lap;
    write_carmen(
        &f("run.clf"),
        &lap.recording,
        &WriteOptions {
            laser_line: LaserLine::RobotLaser1,
        },
    )?;
    write_tum(&f("truth.tum"), &lap.truth)?;
    save_map_server(&f("map.yaml"), &run.map)?;
    save_map_server(&f("world.yaml"), run.hidden.world.grid())?;
    write_tum(&f("slam.tum"), &run.estimate)?;
    write_pose_csv(&f("cover.csv"), &run.plan.poses)?;
    if !run.astar.truth.is_empty() {
        write_tum(&f("astar_truth.tum"), &run.astar.truth)?;
    }
    if let Some(c) = &run.clean {
        write_tum(&f("clean_truth.tum"), &c.truth)?;
        write_tum(&f("clean_estimate.tum"), &c.estimate)?;
        sweeper_map::atomic::write_bytes_atomic(&f("clean_pieces.csv"), c.pieces_csv().as_bytes())
            .with_context(|| format!("{}", f("clean_pieces.csv").display()))?;
    }
    run.slam_picture()?.save_png(&f("slam.png"))?;
    run.astar_picture()?.save_png(&f("astar.png"))?;
    run.cover_picture()?.save_png(&f("cover.png"))?;
    if let Some(p) = run.cleaned_picture()? {
        p.save_png(&f("cleaned.png"))?;
    }
    let json = serde_json::to_string_pretty(report)?;
    // report.json is the name for it; summary.json stays for
    // existing readers.
    for name in ["report.json", "summary.json"] {
        sweeper_map::atomic::write_bytes_atomic(&f(name), json.as_bytes())
            .with_context(|| format!("{}", f(name).display()))?;
    }
    sweeper_map::atomic::write_bytes_atomic(&f("report.md"), report.markdown().as_bytes())
        .with_context(|| format!("{}", f("report.md").display()))?;
    Ok(())
}

fn print_summary(run: &DemoRun, r: &DemoReport) {
    let cpu = |k: &str| r.cpu_s.get(k).copied().unwrap_or(0.0);
    println!(
        "simulated  {} Kinect scans, {:.1} s, {:.1} m driven; odometry ends {:.2} m off",
        r.scans, r.simulated_s, r.lap_driven_m, r.odometry_final_error_m
    );
    println!(
        "mapped     {} updates, {} resamplings, {:.1} s CPU; trajectory RMSE {:.3} m vs truth; map agrees with the room on {:.1} % of the {} cells both call known ({:.1} % falsely occupied, {:.1} % falsely free)",
        run.slam_stats.updates,
        run.slam_stats.resamplings,
        cpu("slam"),
        r.slam_ate_rmse_m,
        100.0 * r.map_cell_agreement,
        r.map_cells_compared,
        100.0 * r.map_false_occupied,
        100.0 * r.map_false_free,
    );
    println!(
        "A* leg     pixel {:?} -> {:?}: {:.2} m, {:.2} ms; driven: {} ({:.2} m from the goal)",
        r.astar_from_px,
        r.astar_to_px,
        r.astar_length_m,
        r.astar_ms,
        r.astar_status,
        r.astar_end_error_m
    );
    println!(
        "coverage   {} cells, {:.1} % of the floor, repeat {:.1} %, {:.1} m, {} turns, {:.0} ms; {} path samples touch the real room's obstacles",
        r.coverage_cells,
        100.0 * r.coverage_planned,
        100.0 * r.coverage_repeat_fraction,
        r.coverage_path_m,
        r.coverage_turns,
        r.coverage_ms,
        r.coverage_samples_colliding_in_true_world
    );
    println!(
        "hidden     {} obstacles: {}",
        r.hidden_obstacles.len(),
        r.hidden_obstacles
            .iter()
            .map(|o| format!("{} at ({:.1}, {:.1})", o.kind, o.x_m, o.y_m))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "returning  {:.1} m from the end of the coverage plan to the start (A*, costmap-aware)",
        r.return_path_m
    );
    if let Some(c) = &run.clean {
        println!(
            "cleaned    {:.1} % of the true floor in {:.0} s (simulated), {:.1} m driven, repeat {:.1} %; {} collisions, {} bumps; localisation RMSE {:.3} m (max {:.2} m), cross-track RMSE {:.3} m; {}",
            100.0 * c.coverage_executed,
            c.cleaning_time_s,
            c.driven_m,
            100.0 * c.repeat_fraction,
            run.collisions,
            run.bumps,
            c.localisation_rmse_m,
            c.localisation_max_error_m,
            c.cross_track_rmse_m,
            c.status
        );
        println!(
            "revisit    the lanes skipped {:.1} m at blockages; revisited {:.1} m ({} stretches), {:.1} m unreachable ({} stretches), {} stretches left; edge pass {:.1} of {:.1} m driven; {}",
            c.skipped_m,
            c.revisited_m,
            c.pieces_revisited,
            c.unreachable_m,
            c.pieces_unreachable,
            c.pieces_skipped,
            c.edge_pass_done_m,
            c.edge_pass_planned_m,
            if c.returned_home {
                "back at the start"
            } else {
                "not back at the start"
            }
        );
    }
    let cpu_line: Vec<String> = r
        .cpu_s
        .iter()
        .map(|(k, v)| format!("{k} {v:.1} s"))
        .collect();
    println!(
        "CPU        {}; the mission {:.1} s (process CPU, every thread)",
        cpu_line.join(", "),
        r.cpu_total_s
    );
}
