//! The cleaning run: the robot's software ([`sweeper_nav::Navigator`]: AMCL
//! on the saved map, Regulated Pure Pursuit, costmaps, bumper) executes a
//! coverage plan in the simulator, which alone knows the true world and
//! pose, and the run is scored against that truth.
//!
//! The plan is cut into pieces: cleaning pieces (lanes, links between lanes,
//! the edge pass, sweep-up detours) are followed as given at the lane
//! speed; transit pieces are driven with the navigator's own planner. A
//! cleaning piece an unmapped obstacle blocks ends partly done; the robot
//! drives around to the next piece, and the blocked pieces are tried again
//! at the end (ipa_coverage_planning's "revisit areas"). Then the robot
//! goes back to where mapping started.
//!
//! The loop runs at the controller's 20 Hz of simulated time; the Kinect's
//! scans arrive with the simulator's steps at their own 30 Hz.

use crate::MissionError;
use sweeper_cover::cspace::build_space;
use sweeper_cover::{evaluate, CoverConfig, CoveragePlan, SegmentKind};
use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_nav::{NavStatus, Navigator, NavigatorConfig};
use sweeper_sim::{Command, SimConfig, Simulator, World};

/// How the plan is executed.
#[derive(Debug, Clone)]
pub struct CleanConfig {
    /// Speed along cleaning lanes, m/s. Default 0.3 (issue 15; typical robot
    /// vacuum cleaning speed).
    pub lane_speed_mps: f64,
    /// Speed on transits, m/s. Default 0.5 (below the Kobuki's 0.7 m/s).
    pub transit_speed_mps: f64,
    /// Control period, s. Default 0.05 (20 Hz, Nav2's controller frequency).
    pub control_period_s: f64,
    /// A piece whose start is farther than this from the estimated pose is
    /// reached by a planned transit first, m. Default 0.3.
    pub rejoin_m: f64,
    /// Simulated time allowed per piece beyond twice its length at speed
    /// (for recoveries), s. Default 30 (a few of the navigator's recovery
    /// rounds).
    pub piece_slack_s: f64,
}

impl Default for CleanConfig {
    fn default() -> Self {
        CleanConfig {
            lane_speed_mps: 0.3,
            transit_speed_mps: 0.5,
            control_period_s: 0.05,
            rejoin_m: 0.3,
            piece_slack_s: 30.0,
        }
    }
}

/// What the cleaning run did, scored against the truth.
#[derive(Debug, Clone)]
pub struct CleanRun {
    /// True and estimated poses at every control step (time, pose).
    pub truth: Vec<(f64, Pose2)>,
    pub estimate: Vec<(f64, Pose2)>,
    /// Control steps at which a true obstacle cell centre lies within the
    /// robot radius of the true robot centre.
    pub collisions: usize,
    /// Bumper contacts the navigator counted.
    pub bumps: usize,
    /// Coverage of the true world's coverable floor by the true
    /// trajectory's tool discs, and the share of it cleaned twice or more.
    pub coverage_executed: f64,
    pub repeat_fraction: f64,
    pub driven_m: f64,
    pub cleaning_time_s: f64,
    pub localisation_rmse_m: f64,
    pub localisation_max_error_m: f64,
    pub cross_track_rmse_m: f64,
    /// Cleaning pieces done, left partly done after the revisit, and
    /// revisited successfully.
    pub pieces_done: usize,
    pub pieces_skipped: usize,
    pub pieces_revisited: usize,
    /// Whether the robot got back to where mapping started.
    pub returned_home: bool,
    /// "complete", or what was left and why.
    pub status: String,
}

/// A stretch of the plan: its poses (the first is where it starts) and
/// whether it cleans.
#[derive(Debug, Clone)]
struct Piece {
    poses: Vec<Pose2>,
    cleaning: bool,
}

/// Most poses in one edge-pass or sweep-up piece, so a blockage costs
/// only a short stretch.
const MAX_PIECE_POSES: usize = 12;

/// The plan cut lane by lane: a cleaning piece is the link into a lane and
/// the lane (or a short stretch of the edge pass or a sweep-up); transits
/// are pieces of their own.
fn pieces(plan: &CoveragePlan) -> Vec<Piece> {
    let cleaning = |k: SegmentKind| {
        matches!(
            k,
            SegmentKind::Lane | SegmentKind::Link | SegmentKind::Edge | SegmentKind::SweepUp
        )
    };
    let mut out: Vec<Piece> = Vec::new();
    for i in 1..plan.poses.len() {
        let (k, prev) = (plan.kinds[i], plan.kinds[i - 1]);
        let c = cleaning(k);
        let lane_ended = prev == SegmentKind::Lane && k != SegmentKind::Lane;
        match out.last_mut() {
            Some(p) if p.cleaning == c && !lane_ended && p.poses.len() < MAX_PIECE_POSES => {
                p.poses.push(plan.poses[i])
            }
            _ => out.push(Piece {
                poses: vec![plan.poses[i - 1], plan.poses[i]],
                cleaning: c,
            }),
        }
    }
    out
}

fn length_m(poses: &[Pose2]) -> f64 {
    poses
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum()
}

/// The simulator and the navigator, stepped together, with the truth
/// recorded.
struct Loop<'a> {
    sim: Simulator,
    nav: Navigator,
    world: &'a World,
    cfg: &'a CleanConfig,
    robot_radius_m: f64,
    odom: Pose2,
    scan: Option<sweeper_sense::LaserScan>,
    bumped: bool,
    truth: Vec<(f64, Pose2)>,
    estimate: Vec<(f64, Pose2)>,
    collisions: usize,
}

impl Loop<'_> {
    /// Steps until the navigator's goal ends or `limit_s` of simulated time
    /// passes (then the goal is cancelled).
    fn run(&mut self, limit_s: f64) -> Result<NavStatus, MissionError> {
        let t_end = self.sim.time_s() + limit_s;
        loop {
            let t = self.sim.time_s();
            let status = self.nav.status();
            if status.is_final() {
                return Ok(status);
            }
            if t >= t_end {
                self.nav.cancel();
                return Ok(self.nav.status());
            }
            let cmd = self
                .nav
                .step(t, &self.odom, self.scan.as_ref(), self.bumped);
            let obs = self.sim.step(
                Command::Velocity {
                    v_mps: cmd.v_mps,
                    w_radps: cmd.w_radps,
                },
                self.cfg.control_period_s,
            )?;
            self.odom = obs.odom_pose;
            self.scan = obs.scan;
            self.bumped = obs.bumped;
            self.truth.push((obs.time_s, obs.true_pose));
            self.estimate.push((obs.time_s, self.nav.pose()));
            if touches_obstacle(self.world, obs.true_pose, self.robot_radius_m) {
                self.collisions += 1;
            }
        }
    }

    fn distance_to(&self, p: &Pose2) -> f64 {
        let e = self.nav.pose();
        (e.x - p.x).hypot(e.y - p.y)
    }

    /// Plans and drives to `goal`; true when reached.
    fn go_to(&mut self, goal: Pose2) -> Result<bool, MissionError> {
        let speed = self.cfg.transit_speed_mps;
        if self.nav.navigate_to(goal, speed).is_err() {
            return Ok(false);
        }
        let limit = 3.0 * self.distance_to(&goal) / speed + self.cfg.piece_slack_s;
        Ok(matches!(self.run(limit)?, NavStatus::Reached))
    }

    /// Follows a piece as given (after reaching its start); true when done.
    fn follow(&mut self, piece: &Piece) -> Result<bool, MissionError> {
        if self.distance_to(&piece.poses[0]) > self.cfg.rejoin_m && !self.go_to(piece.poses[0])? {
            return Ok(false);
        }
        let speed = if piece.cleaning {
            self.cfg.lane_speed_mps
        } else {
            self.cfg.transit_speed_mps
        };
        if self.nav.follow_path(&piece.poses, speed).is_err() {
            return Ok(false);
        }
        let limit = 2.0 * length_m(&piece.poses) / speed + self.cfg.piece_slack_s;
        Ok(matches!(self.run(limit)?, NavStatus::Reached))
    }
}

/// True when some blocked cell's centre of the true world lies within
/// `radius_m` of (x, y).
fn touches_obstacle(world: &World, p: Pose2, radius_m: f64) -> bool {
    let res = world.resolution_m();
    let (c, r) = world.cell_of(p.x, p.y);
    let k = (radius_m / res).ceil() as i64 + 1;
    for dr in -k..=k {
        for dc in -k..=k {
            let (cc, rr) = (c + dc, r + dr);
            if cc < 0 || rr < 0 || !world.is_blocked(cc, rr) {
                continue;
            }
            let (x, y) = world.cell_center(cc as usize, rr as usize);
            if (x - p.x).hypot(y - p.y) <= radius_m {
                return true;
            }
        }
    }
    false
}

/// Executes `plan` (on the saved `map`) in `world`, from the true pose
/// `start_true` where the robot believes it is at `start_estimate`, then
/// drives to `home`.
#[allow(clippy::too_many_arguments)]
pub fn execute(
    world: &World,
    map: &OccupancyGrid,
    plan: &CoveragePlan,
    sim_cfg: SimConfig,
    nav_cfg: NavigatorConfig,
    start_true: Pose2,
    start_estimate: Pose2,
    home: Pose2,
    cfg: &CleanConfig,
    mut progress: impl FnMut(u64, u64),
) -> Result<CleanRun, MissionError> {
    let robot_radius_m = sim_cfg.robot.body_radius_m;
    let sim = Simulator::new(world.clone(), sim_cfg, start_true)?;
    let nav_cfg = NavigatorConfig {
        sensor_offset: sim.sensor_offset(),
        ..nav_cfg
    };
    let odom = sim.odom_pose();
    let nav = Navigator::new(map, nav_cfg, start_estimate, odom)?;
    let t0 = sim.time_s();
    let mut lp = Loop {
        sim,
        nav,
        world,
        cfg,
        robot_radius_m,
        odom,
        scan: None,
        bumped: false,
        truth: vec![(t0, start_true)],
        estimate: vec![(t0, start_estimate)],
        collisions: 0,
    };
    let all = pieces(plan);
    let total = all.len() as u64 + 1;
    let mut skipped = Vec::new();
    let mut done = 0usize;
    for (i, piece) in all.iter().enumerate() {
        progress(i as u64, total);
        let ok = if piece.cleaning {
            lp.follow(piece)?
        } else {
            // Transits are driven with the navigator's planner, which knows
            // what the robot has seen since mapping.
            let goal = *piece.poses.last().unwrap_or(&piece.poses[0]);
            lp.go_to(goal)?
        };
        if ok {
            done += usize::from(piece.cleaning);
        } else if piece.cleaning {
            skipped.push(piece.clone());
        }
    }
    // Revisit what was blocked, where it can be reached now.
    let mut revisited = 0;
    let mut left = 0;
    for piece in &skipped {
        if lp.follow(piece)? {
            revisited += 1;
        } else {
            left += 1;
        }
    }
    let cleaning_time_s = lp.sim.time_s() - t0;
    let returned_home = lp.go_to(home)?;
    progress(total, total);

    // Scores against the truth.
    let cover_cfg = CoverConfig {
        robot_radius_m,
        tool_radius_m: robot_radius_m,
        ..CoverConfig::default()
    };
    let grid = world.grid();
    let space = build_space(
        grid,
        &cover_cfg,
        Some(grid.world_to_grid_f(start_true.x, start_true.y)),
    )?;
    let pts: Vec<(f64, f64)> = lp
        .truth
        .iter()
        .map(|(_, p)| grid.world_to_grid_f(p.x, p.y))
        .collect();
    let m = evaluate(&space, &pts, 0, 0.0);
    let errs: Vec<f64> = lp
        .truth
        .iter()
        .zip(&lp.estimate)
        .map(|((_, t), (_, e))| (t.x - e.x).hypot(t.y - e.y))
        .collect();
    let n = errs.len().max(1) as f64;
    let status = if left == 0 && returned_home {
        "complete".to_string()
    } else {
        let mut why = Vec::new();
        if left > 0 {
            why.push(format!("{left} cleaning pieces blocked after the revisit"));
        }
        if !returned_home {
            why.push("did not get back to the start".to_string());
        }
        format!("partly done: {}", why.join("; "))
    };
    Ok(CleanRun {
        coverage_executed: m.coverage,
        repeat_fraction: m.repeat_fraction,
        driven_m: m.path_length_m,
        cleaning_time_s,
        localisation_rmse_m: (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        localisation_max_error_m: errs.iter().copied().fold(0.0, f64::max),
        cross_track_rmse_m: lp.nav.cross_track().rmse_m(),
        bumps: lp.nav.bumps(),
        collisions: lp.collisions,
        pieces_done: done,
        pieces_skipped: left,
        pieces_revisited: revisited,
        returned_home,
        status,
        truth: lp.truth,
        estimate: lp.estimate,
    })
}
