//! The demo mission: the whole job in a simulated world, with nothing but
//! this repository.
//!
//! 1. simulate the TurtleBot (Kobuki + Kinect, "kobuki" odometry noise)
//!    driving once around the world's largest room, recording odometry and
//!    Kinect scans;
//! 2. map the room from that recording with the particle filter
//!    (the one default, [`SlamConfig::adapted_to`] the Kinect's scans as
//!    `sweeper slam` adapts it to a log's);
//! 3. the thesis's point-to-point leg ([`point_to_point`]): A* on the saved,
//!    binarized, inflated map between the thesis's pixels, driven with the
//!    robot's own software;
//! 4. hide obstacles the map does not know in the true world
//!    ([`world_setup::hide_obstacles`]), plan full coverage on the SLAM map
//!    from the robot's pose and, with [`DemoConfig::clean`], execute it
//!    ([`crate::clean`]) and drive back to where mapping started;
//! 5. score everything against the simulator's truth ([`crate::eval`];
//!    [`report`] gathers the numbers, [`figures`] draws them).
//!
//! [`run`] does the work and returns every product; writing files is the
//! caller's (the CLI's `sweeper demo`).

pub mod figures;
pub mod point_to_point;
pub mod report;
pub mod world_setup;

use crate::clean::{execute, CleanConfig, CleanRun};
use crate::eval::{
    colliding_samples, collisions, contacts, executed_coverage, map_agreement, obstacle_contacts,
    trajectory_error, ExecutedCoverage, MapAgreement, TrajectoryError,
};
use crate::MissionError;
use point_to_point::{drive_leg, plan_leg, AstarLeg, DriveConfig};
use sweeper_cover::{plan_coverage, CoverConfig, CoveragePlan};
use sweeper_log::Recording;
use sweeper_map::costmap::{Costmap, CostmapConfig};
use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_nav::NavigatorConfig;
use sweeper_plan::{Algorithm, GridPlanner, PlannerConfig};
use sweeper_sim::record::{record, RecordConfig, Run};
use sweeper_sim::route::{plan_around, AROUND_OFFSET_M};
use sweeper_sim::worlds::{HiddenConfig, HiddenWorld};
use sweeper_sim::{NoiseConfig, RobotParams, SimConfig, World};
use sweeper_slam::{ScanGeometry, SlamConfig, SlamStats};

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
    /// The particle filter before it is adapted to the recorded scans'
    /// geometry ([`SlamConfig::adapted_to`]; default: [`SlamConfig::default`]).
    pub slam: SlamConfig,
    /// `name=value` SLAM parameters set after the adaptation (as `sweeper
    /// slam --param`).
    pub slam_params: Vec<String>,
    /// Drive the A* leg and execute the coverage plan in the simulator
    /// (false here: map and plan only, what the library's SLAM and
    /// localisation tests need; `sweeper demo` sets it unless given
    /// `--no-clean`).
    pub clean: bool,
    /// How the coverage plan is executed.
    pub clean_cfg: CleanConfig,
    /// Keep the SLAM map every this many seconds of log time for
    /// `demo.mcap` ([`crate::recording::MAP_UPDATE_INTERVAL_S`]); None: not.
    pub map_update_interval_s: Option<f64>,
    /// How the A* leg is driven.
    pub drive: DriveConfig,
    /// The A* leg's goal in the world frame (None: the thesis's pixel
    /// (200, 150) of the saved map). Must be free in the true world.
    pub astar_goal: Option<(f64, f64)>,
    /// Obstacles hidden in the true world before cleaning (3 boxes or
    /// chairs; low objects with `sweeper demo --low-obstacles`).
    pub hidden: HiddenConfig,
}

impl Default for DemoConfig {
    fn default() -> Self {
        DemoConfig {
            seed: 1,
            slam_every: 1,
            margin_m: 0.05,
            disparity_steps: false,
            robot: RobotParams::KOBUKI,
            slam: SlamConfig::default(),
            slam_params: Vec::new(),
            clean: false,
            clean_cfg: CleanConfig::default(),
            map_update_interval_s: Some(crate::recording::MAP_UPDATE_INTERVAL_S),
            drive: DriveConfig::default(),
            astar_goal: None,
            hidden: HiddenConfig::default(),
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
    /// The A* leg: planned and driven (no steps).
    AstarLeg,
    /// Coverage and the way home planned on the SLAM map (no steps).
    Planning,
    /// Executing the coverage plan (progress in plan pieces).
    Cleaning,
}

impl Stage {
    /// A short word for a progress display.
    pub fn label(self) -> &'static str {
        match self {
            Stage::Driving => "driving",
            Stage::Mapping => "mapping",
            Stage::AstarLeg => "A* leg",
            Stage::Planning => "planning",
            Stage::Cleaning => "cleaning",
        }
    }
    /// The stage's key in the report's `cpu_s`.
    pub fn key(self) -> &'static str {
        match self {
            Stage::Driving => "mapping_lap",
            Stage::Mapping => "slam",
            Stage::AstarLeg => "astar_leg",
            Stage::Planning => "planning",
            Stage::Cleaning => "cleaning",
        }
    }
    /// Every stage, in the order the mission runs them.
    pub const ALL: [Stage; 5] = [
        Stage::Driving,
        Stage::Mapping,
        Stage::AstarLeg,
        Stage::Planning,
        Stage::Cleaning,
    ];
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
    /// The thesis's A* leg on the saved map (driven when
    /// [`DemoConfig::clean`]).
    pub astar: AstarLeg,
    /// The true world the robot cleaned: with the hidden obstacles.
    pub hidden: HiddenWorld,
    /// The cleaning run, when [`DemoConfig::clean`].
    pub clean: Option<CleanRun>,
    /// Control steps of the A* leg and the cleaning run at which an
    /// obstacle on the map or at the scan's height had a cell centre within
    /// the robot's radius of its true centre ([`crate::eval::collisions`]).
    pub collisions: usize,
    /// Contacts with the low hidden objects, which only the bumper finds
    /// ([`crate::eval::contacts`], within [`BUMP_TOUCH_M`]).
    pub bumps: usize,
    /// Times the robot's disc touched any obstacle of the true world on
    /// the A* leg and the cleaning run, low objects included
    /// ([`crate::eval::obstacle_contacts`], within [`BUMP_TOUCH_M`]). The
    /// simulator holds the disc at contact, so this, not
    /// [`DemoRun::collisions`], shows the robot driving into things.
    pub obstacle_contacts: usize,
    /// What the cleaning run really cleaned on the true world's mapped
    /// floor ([`crate::eval::executed_coverage`]).
    pub executed: Option<ExecutedCoverage>,
    /// The robot's body radius the run is scored with, m.
    pub robot_radius_m: f64,
}

/// How close the body must come to a low object's cell to count as a bump:
/// the simulator stops the body at contact to within well under a
/// millimetre, so 1 cm only absorbs the rounding of the stop.
pub const BUMP_TOUCH_M: f64 = 0.01;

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
    // A goal the user gave must be free in the true world: found before
    // anything runs.
    if let Some((x, y)) = cfg.astar_goal {
        let finite = x.is_finite() && y.is_finite();
        if !(finite && world.disc_is_free(x, y, robot.body_radius_m)) {
            return Err(MissionError::GoalBlocked { x, y });
        }
    }
    world_setup::check_room(world, "the world", robot.body_radius_m)?;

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
    let mut slam_cfg = cfg
        .slam
        .adapted_to(&ScanGeometry::of_recording(&slam_recording)?);
    for p in &cfg.slam_params {
        slam_cfg.set_pair(p)?;
    }
    let (slam, map_updates) = crate::recording::slam_with_map_updates(
        &slam_recording,
        &slam_cfg,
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

    // 3. The thesis's A* leg on the saved map, driven from where the lap
    // ended (in the world as it was mapped).
    let radius_plan_m = robot.body_radius_m + cfg.margin_m;
    let last_true = lap.truth.last().map(|t| t.1).unwrap_or_default();
    let last_estimate = estimate.last().map(|p| p.1).unwrap_or_default();
    progress(Stage::AstarLeg, 0, 1);
    // A leg that cannot be planned on this map is reported, not fatal.
    let mut astar = plan_leg(&map, radius_plan_m, cfg.astar_goal)
        .unwrap_or_else(|e| AstarLeg::not_planned(e.to_string()));
    let (clean_start_true, clean_start_estimate) = if cfg.clean {
        let leg_sim = SimConfig {
            seed: cfg.seed.wrapping_add(2),
            ..sim_cfg.clone()
        };
        drive_leg(
            &mut astar,
            world,
            &map,
            leg_sim,
            NavigatorConfig::default(),
            last_true,
            last_estimate,
            &cfg.drive,
        )?;
        (
            astar.truth.last().map_or(last_true, |p| p.1),
            astar.estimate.last().map_or(last_estimate, |p| p.1),
        )
    } else {
        (last_true, last_estimate)
    };
    progress(Stage::AstarLeg, 1, 1);

    // 4. Coverage on the SLAM map from the robot's pose; the obstacles the
    // map does not know go into the true world, clear of where cleaning
    // starts and of the way home's end.
    progress(Stage::Planning, 0, 1);
    let plan_start = clean_start_estimate;
    let cover_cfg = CoverConfig {
        robot_radius_m: radius_plan_m,
        tool_radius_m: robot.body_radius_m,
        ..CoverConfig::default()
    };
    let plan = plan_coverage(&map, &cover_cfg, Some((plan_start.x, plan_start.y)))?;
    let start_pose = lap.truth.first().map(|t| t.1).unwrap_or_default();
    let hidden_cfg = HiddenConfig {
        robot_radius_m: robot.body_radius_m,
        ..cfg.hidden
    };
    let hidden = world_setup::hide_obstacles(
        world,
        &map,
        &hidden_cfg,
        cfg.seed,
        &[
            (clean_start_true.x, clean_start_true.y),
            (start_pose.x, start_pose.y),
        ],
    )?;
    let path: Vec<(f64, f64)> = plan.poses.iter().map(|p| (p.x, p.y)).collect();
    let colliding = colliding_samples(
        &hidden.world,
        &path,
        robot.body_radius_m,
        0.5 * map.resolution_m(),
    );

    // Back to the start: A* on the inflated SLAM map.
    let costmap = Costmap::from_grid(
        &map,
        &CostmapConfig {
            robot_radius_m: radius_plan_m,
            ..CostmapConfig::default()
        },
    )?;
    let mut planner = GridPlanner::from_costmap(&costmap, PlannerConfig::default())?;
    let end = plan.poses.last().copied().unwrap_or(plan_start);
    let home = plan_home(&mut planner, &map, end, start_pose)?;
    progress(Stage::Planning, 1, 1);

    // 5. Clean: the robot's software executes the plan in the true world
    // with the hidden obstacles, then drives back to where mapping started.
    let clean = if cfg.clean {
        let home_estimate = estimate.first().map(|p| p.1).unwrap_or(start_pose);
        let sim_cfg = SimConfig {
            seed: cfg.seed.wrapping_add(1),
            ..sim_cfg.clone()
        };
        progress(Stage::Cleaning, 0, 1);
        let run = execute(
            &hidden.world,
            &map,
            &plan,
            sim_cfg,
            NavigatorConfig::default(),
            clean_start_true,
            plan_start,
            home_estimate,
            &cfg.clean_cfg,
            |d, t| progress(Stage::Cleaning, d, t),
        )?;
        Some(run)
    } else {
        None
    };
    let r = robot.body_radius_m;
    let clean_truth: &[(f64, Pose2)] = clean.as_ref().map_or(&[], |c| &c.truth);
    let collisions = collisions(world, &astar.truth, r) + collisions(&hidden.seen, clean_truth, r);
    let bumps = contacts(
        &hidden.world,
        &hidden.low_cells,
        clean_truth,
        r,
        BUMP_TOUCH_M,
    );
    let obstacle_contacts = obstacle_contacts(world, &astar.truth, r, BUMP_TOUCH_M)
        + obstacle_contacts(&hidden.world, clean_truth, r, BUMP_TOUCH_M);
    let executed = match &clean {
        Some(c) => Some(executed_coverage(&hidden.world, &map, &c.truth, r, r)?),
        None => None,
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
        astar,
        hidden,
        clean,
        collisions,
        bumps,
        obstacle_contacts,
        executed,
        robot_radius_m: r,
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
