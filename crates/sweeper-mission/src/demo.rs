//! The demo pipeline: the whole job in a simulated world, with nothing but
//! this repository.
//!
//! 1. simulate the TurtleBot (Kobuki + Kinect, "kobuki" odometry noise)
//!    driving once around the world's largest room, recording odometry and
//!    Kinect scans;
//! 2. map the room from that recording with the particle filter
//!    ([`SlamConfig::turtlebot_kinect`]);
//! 3. plan a full-coverage cleaning path on the SLAM map, from where the
//!    robot stopped;
//! 4. plan the way back to the start with A* on the inflated SLAM map;
//! 5. with [`DemoConfig::clean`], execute the plan with the robot's own
//!    software ([`crate::clean`]) and drive back to the start;
//! 6. score everything against the simulator's truth ([`crate::eval`]).
//!
//! [`run`] does the work and returns every product; writing files is the
//! caller's (the CLI's `sweeper demo`).

use crate::clean::{execute, CleanConfig, CleanRun};
use crate::eval::{
    colliding_samples, map_agreement, trajectory_error, MapAgreement, TrajectoryError,
};
use crate::MissionError;
use serde::Serialize;
use sweeper_cover::{plan_coverage, CoverConfig, CoveragePlan};
use sweeper_log::Recording;
use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::render::{colors, Picture};
use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_nav::NavigatorConfig;
use sweeper_plan::{Algorithm, GridPlanner, PlannerConfig};
use sweeper_sim::record::{record, RecordConfig, Run};
use sweeper_sim::route::{plan_around, AROUND_OFFSET_M};
use sweeper_sim::{NoiseConfig, RobotParams, SimConfig, World};
use sweeper_slam::{SlamConfig, SlamStats};

/// What the demo does, and with which robot.
#[derive(Debug, Clone)]
pub struct DemoConfig {
    /// Seed of the simulation and of the particle filter (1).
    pub seed: u64,
    /// Map with every N-th Kinect frame (1: all of them; the filter updates
    /// only after the travel `slam` asks for, so more frames cost little).
    pub slam_every: usize,
    /// Extra clearance (0.05 m) added to the robot radius when planning on
    /// the SLAM map, for the map's own error.
    pub margin_m: f64,
    /// Snap the Kinect's depths to its disparity steps (off), as a real
    /// Kinect v1 quantises them.
    pub disparity_steps: bool,
    /// The robot (the Kobuki).
    pub robot: RobotParams,
    /// The particle filter ([`SlamConfig::turtlebot_kinect`]).
    pub slam: SlamConfig,
    /// Execute the coverage plan in the simulator (false: experimental until
    /// it meets issue 15's targets; `sweeper demo --clean`).
    pub clean: bool,
    /// How it is executed.
    pub clean_cfg: CleanConfig,
    /// Keep the SLAM map every this many seconds of log time for
    /// `demo.mcap` ([`crate::recording::MAP_UPDATE_INTERVAL_S`]); None: not.
    pub map_update_interval_s: Option<f64>,
}

impl Default for DemoConfig {
    fn default() -> Self {
        DemoConfig {
            seed: 1,
            slam_every: 1,
            margin_m: 0.05,
            disparity_steps: false,
            robot: RobotParams::KOBUKI,
            slam: SlamConfig::turtlebot_kinect(),
            clean: false,
            clean_cfg: CleanConfig::default(),
            map_update_interval_s: Some(crate::recording::MAP_UPDATE_INTERVAL_S),
        }
    }
}

/// A stage of the demo, for progress reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Driving the mapping lap (progress in thousandths of the route).
    Driving,
    /// SLAM on the recording (progress in scans).
    Mapping,
    /// Executing the coverage plan (progress in plan pieces).
    Cleaning,
}

impl Stage {
    /// A short word for a progress display.
    pub fn label(self) -> &'static str {
        match self {
            Stage::Driving => "driving",
            Stage::Mapping => "mapping",
            Stage::Cleaning => "cleaning",
        }
    }
}

/// Everything the demo made, with its scores.
#[derive(Debug, Clone)]
pub struct DemoRun {
    /// The mapping lap: the recording (odometry, scans) and the true poses.
    pub lap: Run,
    /// The frames SLAM was given (every `slam_every`-th scan of the lap).
    pub slam_recording: Recording,
    /// The SLAM map (world frame).
    pub map: OccupancyGrid,
    /// The map as it grew: (log time, map), every
    /// [`DemoConfig::map_update_interval_s`].
    pub map_updates: Vec<(f64, OccupancyGrid)>,
    /// The SLAM trajectory, one (time, pose) per scan it was given.
    pub estimate: Vec<(f64, Pose2)>,
    /// Particle-filter statistics.
    pub slam_stats: SlamStats,
    /// SLAM trajectory against the true poses at the same scans.
    pub trajectory: TrajectoryError,
    /// SLAM map against the true world.
    pub agreement: MapAgreement,
    /// The coverage plan on the SLAM map.
    pub plan: CoveragePlan,
    /// Where the plan starts: the last SLAM pose.
    pub plan_start: Pose2,
    /// Coverage path samples (every half map cell) where the real body
    /// would touch an obstacle of the true world.
    pub colliding_samples: usize,
    /// The A* way from the end of the plan back to the lap's start (cell
    /// centres, map frame).
    pub home: Vec<(f64, f64)>,
    /// The cleaning run, when [`DemoConfig::clean`].
    pub clean: Option<CleanRun>,
}

impl DemoRun {
    /// Simulated duration of the lap, s.
    pub fn simulated_s(&self) -> f64 {
        self.lap.truth.last().map_or(0.0, |t| t.0)
    }
    /// Length of the way home, m.
    pub fn home_length_m(&self) -> f64 {
        self.home
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum()
    }

    /// The summary of the run (`slam_cpu_s`: the CPU time the caller
    /// measured around [`Stage::Mapping`]).
    pub fn summary(&self, world: &str, cfg: &DemoConfig, slam_cpu_s: f64) -> DemoSummary {
        let m = &self.plan.metrics;
        DemoSummary {
            world: world.to_string(),
            seed: cfg.seed,
            disparity_steps: cfg.disparity_steps,
            scans: self.lap.recording.scan_count(),
            simulated_s: self.simulated_s(),
            driven_m: self.lap.distance_m,
            odometry_final_error_m: self.lap.final_position_error_m(),
            slam_final_error_m: self.trajectory.final_m,
            slam_ate_rmse_m: self.trajectory.rmse_m,
            slam_cpu_s,
            map_agreement: self.agreement.fraction(),
            map_cells_compared: self.agreement.both_known,
            map_false_occupied: self.agreement.false_occupied_fraction(),
            map_false_free: self.agreement.false_free_fraction(),
            coverage: m.coverage,
            coverage_repeat_fraction: m.repeat_fraction,
            coverage_path_m: m.path_length_m,
            coverage_turns: m.turns,
            coverage_cells: m.cells,
            coverage_ms: m.compute_ms,
            coverage_samples_colliding_in_true_world: self.colliding_samples,
            return_path_m: self.home_length_m(),
            robot_radius_m: cfg.robot.body_radius_m,
            tool_radius_m: cfg.robot.body_radius_m,
            coverage_planned: m.coverage,
            coverage_executed: self.clean.as_ref().map(|c| c.coverage_executed),
            repeat_fraction: self.clean.as_ref().map(|c| c.repeat_fraction),
            cleaning_driven_m: self.clean.as_ref().map(|c| c.driven_m),
            cleaning_time_s: self.clean.as_ref().map(|c| c.cleaning_time_s),
            collisions: self.clean.as_ref().map(|c| c.collisions),
            bumps: self.clean.as_ref().map(|c| c.bumps),
            localisation_rmse_m: self.clean.as_ref().map(|c| c.localisation_rmse_m),
            localisation_max_error_m: self.clean.as_ref().map(|c| c.localisation_max_error_m),
            cross_track_rmse_m: self.clean.as_ref().map(|c| c.cross_track_rmse_m),
            status: self
                .clean
                .as_ref()
                .map_or_else(|| "not cleaned".to_string(), |c| c.status.clone()),
        }
    }

    /// The SLAM map with the odometry, true and estimated trajectories.
    pub fn slam_picture(&self) -> Result<Picture, MissionError> {
        let scale = Picture::fit_scale(&self.map, 1000);
        let mut pic = Picture::from_grid(&self.map, scale)?;
        let truth_xy: Vec<(f64, f64)> = self.lap.truth.iter().map(|t| (t.1.x, t.1.y)).collect();
        let odom_xy: Vec<(f64, f64)> = self
            .lap
            .recording
            .frames
            .iter()
            .map(|f| (f.odom.x, f.odom.y))
            .collect();
        pic.polyline(&odom_xy, colors::GOAL, 1.5);
        pic.polyline(&truth_xy, colors::TRUTH, 2.0);
        pic.polyline(
            &self
                .estimate
                .iter()
                .map(|p| (p.1.x, p.1.y))
                .collect::<Vec<_>>(),
            colors::ESTIMATE,
            1.5,
        );
        pic.scale_bar();
        Ok(pic)
    }

    /// The SLAM map with the coverage cells tinted, the coverage path, the
    /// way home and the start pose.
    pub fn cover_picture(&self) -> Result<Picture, MissionError> {
        let scale = Picture::fit_scale(&self.map, 1000);
        let mut pic = Picture::from_grid(&self.map, scale)?;
        let cell_of = &self.plan.cell_of;
        for (i, _) in self.plan.cells.iter().enumerate() {
            pic.tint_cells(
                &self.map,
                |k| cell_of[k] == i as u32 + 1,
                colors::palette(i),
                0.55,
            );
        }
        let path: Vec<(f64, f64)> = self.plan.poses.iter().map(|p| (p.x, p.y)).collect();
        pic.polyline(&path, colors::PATH, 1.5);
        pic.polyline(&self.home, colors::TRANSIT, 2.5);
        pic.pose(self.plan_start, 0.3, colors::START);
        pic.scale_bar();
        Ok(pic)
    }
}

/// The demo's numbers, as `summary.json` holds them.
#[derive(Debug, Clone, Serialize)]
pub struct DemoSummary {
    pub world: String,
    pub seed: u64,
    pub disparity_steps: bool,
    pub scans: usize,
    pub simulated_s: f64,
    pub driven_m: f64,
    pub odometry_final_error_m: f64,
    pub slam_final_error_m: f64,
    pub slam_ate_rmse_m: f64,
    pub slam_cpu_s: f64,
    pub map_agreement: f64,
    /// Cells both the SLAM map and the world call known.
    pub map_cells_compared: usize,
    /// Share of those the SLAM map calls occupied where the world is free.
    pub map_false_occupied: f64,
    /// Share of those the SLAM map calls free where the world is blocked.
    pub map_false_free: f64,
    pub coverage: f64,
    pub coverage_repeat_fraction: f64,
    pub coverage_path_m: f64,
    pub coverage_turns: usize,
    pub coverage_cells: usize,
    pub coverage_ms: f64,
    pub coverage_samples_colliding_in_true_world: usize,
    pub return_path_m: f64,
    pub robot_radius_m: f64,
    pub tool_radius_m: f64,
    /// The plan's coverage of the SLAM map's coverable floor.
    pub coverage_planned: f64,
    /// The cleaning run's true trajectory over the true world's coverable
    /// floor (None without a cleaning run; so are the keys below).
    pub coverage_executed: Option<f64>,
    pub repeat_fraction: Option<f64>,
    pub cleaning_driven_m: Option<f64>,
    pub cleaning_time_s: Option<f64>,
    pub collisions: Option<usize>,
    pub bumps: Option<usize>,
    pub localisation_rmse_m: Option<f64>,
    pub localisation_max_error_m: Option<f64>,
    pub cross_track_rmse_m: Option<f64>,
    pub status: String,
}

/// Runs the demo in `world`. `progress(stage, done, total)` is called with
/// `done = 0` when a stage starts, now and then while it runs, and with
/// `done = total` when it ends (a caller may time a stage between those).
pub fn run(
    world: &World,
    cfg: &DemoConfig,
    mut progress: impl FnMut(Stage, u64, u64),
) -> Result<DemoRun, MissionError> {
    if !(cfg.margin_m.is_finite() && cfg.margin_m >= 0.0) {
        return Err(MissionError::Config(format!(
            "the margin must be a non-negative number of metres, got {}",
            cfg.margin_m
        )));
    }
    let robot = cfg.robot;

    // 1. Drive around the room once, recording odometry and Kinect scans.
    let route = plan_around(world, AROUND_OFFSET_M)?;
    let mut noise = NoiseConfig::preset("kobuki")?;
    if cfg.disparity_steps {
        noise.depth = noise.depth.with_disparity_steps();
    }
    let sim_cfg = SimConfig {
        robot,
        noise,
        seed: cfg.seed,
        ..SimConfig::default()
    };
    progress(Stage::Driving, 0, 1000);
    let lap = record(
        world.clone(),
        route,
        sim_cfg.clone(),
        &RecordConfig::default(),
        |f| progress(Stage::Driving, (f * 1000.0) as u64, 1000),
    )?;
    progress(Stage::Driving, 1000, 1000);

    // 2. SLAM on every `slam_every`-th frame of the recording.
    let every = cfg.slam_every.max(1);
    let rec = &lap.recording;
    let slam_recording = Recording {
        params: rec.params.clone(),
        frames: rec
            .scans()
            .enumerate()
            .filter(|(i, _)| i % every == 0)
            .map(|(_, f)| f.clone())
            .collect(),
        ..Default::default()
    };
    let total = slam_recording.scan_count() as u64;
    progress(Stage::Mapping, 0, total);
    let (slam, map_updates) = crate::recording::slam_with_map_updates(
        &slam_recording,
        &cfg.slam,
        cfg.seed,
        cfg.map_update_interval_s,
        |done, _| progress(Stage::Mapping, done as u64, total),
    )?;
    progress(Stage::Mapping, total, total);
    let map = slam.map.ok_or(MissionError::NoMap)?;
    let truth_at_scans: Vec<Pose2> = slam_recording
        .frames
        .iter()
        .filter_map(|f| f.true_pose)
        .collect();
    let estimate: Vec<(f64, Pose2)> = slam
        .trajectory
        .poses
        .iter()
        .map(|p| (p.time_s, p.pose))
        .collect();
    let est_poses: Vec<Pose2> = estimate.iter().map(|p| p.1).collect();
    let trajectory = trajectory_error(&est_poses, &truth_at_scans);
    let agreement = map_agreement(&map, world);

    // 3. Coverage on the SLAM map, starting where the robot stopped.
    let plan_start = estimate.last().map(|p| p.1).unwrap_or_default();
    let cover_cfg = CoverConfig {
        robot_radius_m: robot.body_radius_m + cfg.margin_m,
        tool_radius_m: robot.body_radius_m,
        ..CoverConfig::default()
    };
    let plan = plan_coverage(&map, &cover_cfg, Some((plan_start.x, plan_start.y)))?;
    let path: Vec<(f64, f64)> = plan.poses.iter().map(|p| (p.x, p.y)).collect();
    let colliding = colliding_samples(world, &path, robot.body_radius_m, 0.5 * map.resolution_m());

    // 4. Back to the start: A* on the inflated SLAM map.
    let costmap = Costmap::from_grid(
        &map,
        &CostmapConfig {
            robot_radius_m: robot.body_radius_m + cfg.margin_m,
            ..CostmapConfig::default()
        },
    )?;
    let mut planner = GridPlanner::from_costmap(&costmap, PlannerConfig::default())?;
    let end = plan.poses.last().copied().unwrap_or(plan_start);
    let start_pose = lap.truth.first().map(|t| t.1).unwrap_or_default();
    let home = plan_home(&mut planner, &map, end, start_pose)?;

    // 5. Clean: the robot's software executes the plan in the true world,
    // from where the lap ended, and drives back to where mapping started.
    let clean = if cfg.clean {
        let last_true = lap.truth.last().map(|t| t.1).unwrap_or_default();
        let home_estimate = estimate.first().map(|p| p.1).unwrap_or(start_pose);
        let sim_cfg = SimConfig {
            seed: cfg.seed.wrapping_add(1),
            ..sim_cfg.clone()
        };
        progress(Stage::Cleaning, 0, 1);
        let run = execute(
            world,
            &map,
            &plan,
            sim_cfg,
            NavigatorConfig::default(),
            last_true,
            plan_start,
            home_estimate,
            &cfg.clean_cfg,
            |d, t| progress(Stage::Cleaning, d, t),
        )?;
        Some(run)
    } else {
        None
    };

    Ok(DemoRun {
        lap,
        slam_recording,
        map,
        map_updates,
        estimate,
        slam_stats: slam.stats,
        trajectory,
        agreement,
        plan,
        plan_start,
        colliding_samples: colliding,
        home,
        clean,
    })
}

/// A* from `from` to `to`, each snapped to the nearest passable cell
/// within 0.5 m.
fn plan_home(
    planner: &mut GridPlanner,
    map: &OccupancyGrid,
    from: Pose2,
    to: Pose2,
) -> Result<Vec<(f64, f64)>, MissionError> {
    let snap = |p: Pose2, what: &'static str| {
        let (gx, gy) = map.world_to_grid_f(p.x, p.y);
        planner
            .nearest_passable(
                gx.floor() as i64,
                gy.floor() as i64,
                0.5 / map.resolution_m(),
            )
            .ok_or(MissionError::NoFreeCell {
                what,
                x: p.x,
                y: p.y,
            })
    };
    let (s, g) = (
        snap(from, "end of the cleaning run")?,
        snap(to, "start pose")?,
    );
    let plan = planner.plan(s, g, Algorithm::default())?;
    Ok(plan.cells.iter().map(|&c| map.cell_center(c)).collect())
}
