//! `sweeper sim`: simulated worlds and recorded runs of the Kobuki + Kinect robot.

use anyhow::{bail, Context};
use clap::{Args, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use sweeper_log::carmen::{write_carmen, LaserLine, WriteOptions};
use sweeper_log::tum::write_tum;
use sweeper_map::io::{load_map, save_map_server, LoadOptions};
use sweeper_map::render::{colors, Picture};
use sweeper_sim::kinect::{KinectConfig, KinectRender};
use sweeper_sim::lidar::LidarConfig;
use sweeper_sim::noise::{GyroNoise, NoiseConfig};
use sweeper_sim::record::{record, RecordConfig};
use sweeper_sim::route::{plan_around_floor, plan_waypoints, Route, AROUND_OFFSET_M};
use sweeper_sim::worlds::{builtin, BUILTIN};
use sweeper_sim::{RobotParams, SensorConfig, SimConfig, World};

#[derive(Subcommand)]
pub enum SimCommand {
    /// List the built-in worlds
    Worlds,
    /// Write a built-in world as a ROS map_server map (YAML + PGM)
    World(WorldArgs),
    /// Drive a route in a world and record odometry + scans as a CARMEN log
    Record(Box<RecordArgs>),
}

#[derive(Args)]
pub struct WorldArgs {
    /// Built-in world name (see `sweeper sim worlds`)
    pub name: String,
    /// Output map_server YAML (the .pgm is written beside it)
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also draw the world (tables' overhanging tops tinted) to this PNG
    #[arg(long)]
    pub png: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum SensorArg {
    /// Kinect v1 depth camera turned into a scan (640×480, 57°, 0.8–6 m, 30 Hz)
    Kinect,
    /// 360-beam planar lidar (0.12–12 m, 10 Hz)
    Lidar,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum LaserLineArg {
    /// ROBOTLASER1: states the scan geometry (exact for any sensor)
    Robotlaser1,
    /// FLASER: the classic Radish line (geometry given by PARAM lines only)
    Flaser,
}

#[derive(Args)]
pub struct RecordArgs {
    /// A built-in world name or any map file sweeper reads (.yaml, .png, .pgm, .map)
    pub world: String,
    /// `around` (once around every room it can reach, through doors) or a path CSV of waypoints
    /// (`x,y[,yaw]` per line, map-frame metres; see the README)
    #[arg(long, default_value = "around")]
    pub route: String,
    #[arg(long, value_enum, default_value = "kinect")]
    pub sensor: SensorArg,
    /// Seed of every random draw (same seed → identical run)
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Noise preset: off, low, kobuki, high
    #[arg(long, default_value = "kobuki")]
    pub noise: String,
    /// Override the preset's wheel slip, m per √m rolled
    #[arg(long, allow_hyphen_values = true)]
    pub slip: Option<f64>,
    /// Override the preset's lidar range noise σ, m
    #[arg(long, allow_hyphen_values = true)]
    pub lidar_sigma: Option<f64>,
    /// Scale of the Kinect depth noise model (1 = Nguyen et al. 2012)
    #[arg(long, allow_hyphen_values = true)]
    pub depth_noise_scale: Option<f64>,
    /// Take the heading from a rate gyro (a typical MEMS one: bias 3.5°/h, noise 0.1°/s/√Hz)
    #[arg(long)]
    pub gyro: bool,
    /// Render every Kinect pixel instead of only the rows the scan uses (the
    /// scan is bit-identical either way)
    #[arg(long)]
    pub full_depth: bool,
    /// Snap Kinect depths to the sensor's disparity steps (0.00307·z² m, as
    /// a real Kinect v1)
    #[arg(long)]
    pub disparity_steps: bool,
    /// Wall offset of the `around` loop, m
    #[arg(long, default_value_t = AROUND_OFFSET_M, allow_hyphen_values = true)]
    pub offset: f64,
    /// Cruise speed of the route follower, m/s
    #[arg(long, default_value_t = 0.25, allow_hyphen_values = true)]
    pub speed: f64,
    /// Resolution for plain-image worlds, m per cell
    #[arg(long, allow_hyphen_values = true)]
    pub resolution: Option<f64>,
    /// Obstacle height of map-file worlds, m (default: floor to ceiling)
    #[arg(long, allow_hyphen_values = true)]
    pub height: Option<f64>,
    /// CARMEN laser line type
    #[arg(long, value_enum, default_value = "robotlaser1")]
    pub laser_line: LaserLineArg,
    /// Output CARMEN log
    #[arg(short, long)]
    pub output: PathBuf,
    /// Ground-truth trajectory (TUM: t x y z qx qy qz qw)
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Picture of the world, the route, the true and the odometry paths
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Also write the run as a ROS 1 bag (TurtleBot topics: /scan, /odom,
    /// /tf, /tf_static)
    #[arg(long, value_name = "OUT.bag")]
    pub bag: Option<PathBuf>,
    /// Also write the run as MCAP (ROS 2), same topics
    #[arg(long, value_name = "OUT.mcap")]
    pub mcap: Option<PathBuf>,
    /// With --bag/--mcap: also the Kinect's depth images (16UC1) on
    /// /camera/depth/image_raw and /camera/depth/camera_info, one per scan,
    /// rendered at the true pose
    #[arg(long)]
    pub depth_images: bool,
}

pub fn run(cmd: SimCommand) -> anyhow::Result<()> {
    match cmd {
        SimCommand::Worlds => {
            for (name, about) in BUILTIN {
                println!("{name:<22} {about}");
            }
            Ok(())
        }
        SimCommand::World(a) => run_world(a),
        SimCommand::Record(a) => run_record(*a),
    }
}

fn is_builtin(name: &str) -> bool {
    BUILTIN.iter().any(|(n, _)| *n == name) || name.starts_with("random-")
}

/// A built-in world or a map file.
fn open_world(spec: &str, resolution: Option<f64>, height: Option<f64>) -> anyhow::Result<World> {
    if is_builtin(spec) && !Path::new(spec).exists() {
        return Ok(builtin(spec)?);
    }
    let path = Path::new(spec);
    if !path.exists() {
        bail!(
            "{spec}: neither a built-in world (see `sweeper sim worlds`) nor an existing map file"
        );
    }
    let opts = LoadOptions {
        resolution_m: resolution,
        ..LoadOptions::default()
    };
    let grid = load_map(path, &opts)?;
    World::from_grid(&grid, height).with_context(|| spec.to_string())
}

fn world_picture(world: &World) -> anyhow::Result<Picture> {
    let grid = world.grid();
    let scale = Picture::fit_scale(grid, 1000);
    let mut pic = Picture::from_grid(grid, scale)?;
    let ext = world.extents();
    let blocked = world.blocked();
    pic.tint_cells(
        grid,
        |i| !ext[i].is_empty() && !blocked[i],
        [200, 150, 90],
        0.5,
    );
    Ok(pic)
}

fn run_world(a: WorldArgs) -> anyhow::Result<()> {
    let world = builtin(&a.name)?;
    save_map_server(&a.output, world.grid())?;
    if let Some(png) = &a.png {
        let mut pic = world_picture(&world)?;
        pic.scale_bar();
        pic.save_png(png)?;
    }
    let g = world.grid();
    println!(
        "{}: {} × {} cells at {} m ({:.1} × {:.1} m) → {}",
        a.name,
        g.width(),
        g.height(),
        g.resolution_m(),
        g.width_m(),
        g.height_m(),
        a.output.display()
    );
    Ok(())
}

fn run_record(a: RecordArgs) -> anyhow::Result<()> {
    let world = open_world(&a.world, a.resolution, a.height)?;
    let robot = RobotParams::KOBUKI;
    let mut noise = NoiseConfig::preset(&a.noise)?;
    if let Some(s) = a.slip {
        noise.odometry.slip_per_sqrt_m = s;
    }
    if let Some(s) = a.lidar_sigma {
        noise.lidar.sigma_m = s;
    }
    if let Some(s) = a.depth_noise_scale {
        noise.depth.axial_scale = s;
    }
    if a.gyro {
        noise.odometry.gyro = Some(GyroNoise {
            bias_radps: 1.7e-5,
            noise_density: 0.0017,
        });
    }
    if a.disparity_steps {
        noise.depth = noise.depth.with_disparity_steps();
    }
    noise.validate()?;
    if !(a.speed.is_finite() && a.speed > 0.0 && a.speed <= robot.max_speed_mps) {
        bail!(
            "--speed must be in (0, {}] m/s, got {}",
            robot.max_speed_mps,
            a.speed
        );
    }
    if !(a.offset.is_finite() && a.offset >= robot.body_radius_m) {
        bail!(
            "--offset must be at least the robot radius {} m, got {}",
            robot.body_radius_m,
            a.offset
        );
    }
    let route: Route = if a.route == "around" {
        plan_around_floor(&world, a.offset).with_context(|| a.world.clone())?
    } else {
        let path = Path::new(&a.route);
        let pts = sweeper_map::Path::load_csv(path)?.points();
        plan_waypoints(&world, &pts, robot.body_radius_m).with_context(|| a.route.clone())?
    };
    let sensor = match a.sensor {
        SensorArg::Kinect => SensorConfig::Kinect(KinectConfig {
            render: if a.full_depth {
                KinectRender::Full
            } else {
                KinectRender::ScanRows
            },
            ..KinectConfig::default()
        }),
        SensorArg::Lidar => SensorConfig::Lidar(LidarConfig::default()),
    };
    let sim_cfg = SimConfig {
        robot,
        noise,
        sensor,
        seed: a.seed,
        ..SimConfig::default()
    };
    let kinect_cfg = match &sim_cfg.sensor {
        SensorConfig::Kinect(k) => Some(k.clone()),
        _ => None,
    };
    if a.depth_images && (kinect_cfg.is_none() || (a.bag.is_none() && a.mcap.is_none())) {
        bail!("--depth-images needs --sensor kinect and --bag or --mcap");
    }
    let mut rcfg = RecordConfig::default();
    rcfg.follower.speed_mps = a.speed;
    let bar = super::progress::bar(1000, "driving", "‰");
    let route_pts = route.points.clone();
    let run = record(world.clone(), route, sim_cfg, &rcfg, |f| {
        if let Some(b) = &bar {
            b.set_position((f * 1000.0) as u64);
        }
    })
    .with_context(|| a.world.clone())?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut rec = run.recording.clone();
    // Geometry and provenance as PARAM lines (CARMEN names where they exist).
    if let Some(scan) = rec.frames.iter().find_map(|f| f.scan.as_ref()) {
        let n = scan.ranges.len();
        let fov = scan.angle_increment * (n.saturating_sub(1)) as f64;
        rec.params.push((
            "laser_front_laser_fov".into(),
            format!("{:.6}", fov.to_degrees()),
        ));
        rec.params.push((
            "laser_front_laser_resolution".into(),
            format!("{:.6}", scan.angle_increment.to_degrees()),
        ));
        rec.params.push((
            "robot_front_laser_max".into(),
            format!("{}", scan.range_max),
        ));
    }
    if let Some(f) = rec.frames.first() {
        rec.params.push((
            "robot_frontlaser_offset".into(),
            format!("{}", f.laser_offset.x),
        ));
    }
    let gm = noise.odometry.gmapping_equivalent(robot.wheel_base_m);
    for (k, v) in [
        ("sweeper_sim_world", a.world.clone()),
        ("sweeper_sim_seed", a.seed.to_string()),
        ("sweeper_sim_noise", a.noise.clone()),
        ("sweeper_gmapping_srr", format!("{:.6}", gm.srr)),
        ("sweeper_gmapping_srt", format!("{:.6}", gm.srt)),
        ("sweeper_gmapping_str", format!("{:.6}", gm.str_)),
        ("sweeper_gmapping_stt", format!("{:.6}", gm.stt)),
    ] {
        rec.params.push((k.to_string(), v));
    }
    let opts = WriteOptions {
        laser_line: match a.laser_line {
            LaserLineArg::Robotlaser1 => LaserLine::RobotLaser1,
            LaserLineArg::Flaser => LaserLine::Flaser,
        },
    };
    write_carmen(&a.output, &rec, &opts)?;
    for out in [&a.bag, &a.mcap].into_iter().flatten() {
        let depth = if a.depth_images {
            kinect_cfg.clone().map(|k| (k, noise.depth, a.seed))
        } else {
            None
        };
        write_ros_run(out, &world, &rec, &run.truth, depth)?;
    }
    if let Some(t) = &a.truth {
        write_tum(t, &run.truth)?;
    }
    if let Some(png) = &a.png {
        let mut pic = world_picture(&world)?;
        pic.polyline(&route_pts, [170, 170, 170], 2.0);
        let truth: Vec<(f64, f64)> = run.truth.iter().map(|(_, p)| (p.x, p.y)).collect();
        let odom: Vec<(f64, f64)> = rec.frames.iter().map(|f| (f.odom.x, f.odom.y)).collect();
        pic.polyline(&odom, colors::GOAL, 1.5);
        pic.polyline(&truth, colors::TRUTH, 1.5);
        if let Some((_, p)) = run.truth.first() {
            pic.pose(*p, 0.4, colors::START);
        }
        pic.scale_bar();
        pic.save_png(png)?;
    }
    let scans = rec.scan_count();
    let duration = rec.frames.last().map_or(0.0, |f| f.time_s);
    println!(
        "{}: {} frames, {} scans, {:.1} s simulated, {:.1} m driven (route {:.1} m), {} bumps",
        a.output.display(),
        rec.frames.len(),
        scans,
        duration,
        run.distance_m,
        run.route_length_m,
        run.bumps
    );
    println!(
        "odometry drift at the end: {:.3} m ({:.2} % of the distance); GMapping-equivalent srr {:.4} srt {:.4} str {:.4} stt {:.4}",
        run.final_position_error_m(),
        100.0 * run.final_position_error_m() / run.distance_m.max(1e-9),
        gm.srr,
        gm.srt,
        gm.str_,
        gm.stt
    );
    Ok(())
}

/// The recorded run as a ROS recording (bag or MCAP by extension), with the
/// Kinect's depth images rendered at the true pose of each scan when asked.
fn write_ros_run(
    out: &Path,
    world: &World,
    rec: &sweeper_log::Recording,
    truth: &[(f64, sweeper_map::Pose2)],
    depth: Option<(KinectConfig, sweeper_sim::noise::DepthNoise, u64)>,
) -> anyhow::Result<()> {
    let mut w = sweeper_log::write::RosWriter::create(out)?;
    w.recording(rec)?;
    if let Some((mut k, noise, seed)) = depth {
        k.render = KinectRender::Full;
        let frames = w.frames.clone();
        let t0 = rec.frames.first().map_or(0.0, |f| f.time_s);
        w.tf_static(t0, &[(&frames.base, &frames.camera, k.offset)])?;
        let camera = k.camera;
        let mut kinect = sweeper_sim::kinect::Kinect::new(k, seed)?;
        for (i, f) in rec.frames.iter().enumerate() {
            let (Some(_), Some((_, pose))) = (&f.scan, truth.get(i)) else {
                continue;
            };
            kinect.render(world, pose, &noise, i as u64);
            let mm = match kinect.image() {
                sweeper_sim::kinect::KinectImage::Millimetres(mm) => mm.clone(),
                sweeper_sim::kinect::KinectImage::Metres(m) => {
                    let data = m
                        .data()
                        .iter()
                        .map(|&d| {
                            if d.is_finite() && d > 0.0 {
                                (d * 1000.0).round().min(65535.0) as u16
                            } else {
                                0
                            }
                        })
                        .collect();
                    sweeper_sense::depth::DepthImageMm::new(m.width(), m.height(), data)?
                }
            };
            w.camera_info("/camera/depth/camera_info", f.time_s, &camera)?;
            w.depth_image("/camera/depth/image_raw", f.time_s, &mm)?;
        }
    }
    w.finish()?;
    Ok(())
}
