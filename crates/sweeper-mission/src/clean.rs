//! The cleaning run: the robot's software ([`sweeper_nav::Navigator`]: AMCL
//! on the saved map, Regulated Pure Pursuit, costmaps, bumper) executes a
//! coverage plan in the simulator, which alone knows the true world and
//! pose, and the run is scored against that truth.
//!
//! The plan is cut into pieces: cleaning pieces (lanes, links between lanes,
//! the edge pass, sweep-up detours) are followed as given at the lane
//! speed; transit pieces are driven with the navigator's own planner. A
//! cleaning piece an unmapped obstacle blocks is cleaned up to it; the
//! robot drives round to rejoin the piece [`CleanConfig::skip_m`] further
//! on, and the skipped stretches are tried again at the end
//! (ipa_coverage_planning's "revisit areas"), where a stretch the robot's
//! own costmap shows no way to counts as unreachable rather than left.
//! Then the robot goes back to where mapping started. Every piece tried is
//! logged ([`PieceRecord`]) with how it ended.
//!
//! The loop runs at the controller's 20 Hz of simulated time; the Kinect's
//! scans arrive with the simulator's steps at their own 30 Hz.

use crate::MissionError;
use sweeper_cover::cspace::build_space;
use sweeper_cover::{evaluate, CoverConfig, CoveragePlan, SegmentKind};
use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_nav::{NavStatus, Navigator, NavigatorConfig, StopReason};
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
    /// reached by a planned transit first, m. Default 0.1 (two map cells):
    /// a lane started from farther off is driven at that distance from the
    /// lane until pure pursuit has converged (about a lookahead, 0.6 m), so
    /// its first metre is neither cleaned where planned nor on track
    /// (with 0.3, a quarter of the lanes' squared cross-track error came
    /// from their first 0.5 m).
    pub rejoin_m: f64,
    /// Simulated time allowed per piece beyond twice its length at speed
    /// (for recoveries), s. Default 30 (a few of the navigator's recovery
    /// rounds).
    pub piece_slack_s: f64,
    /// When a cleaning piece is blocked, the robot rejoins it this far past
    /// where it stopped, m, and tries again (the skipped stretch is
    /// revisited at the end). Default 0.5: a little more than the robot's
    /// diameter, the least that gets the body past a chair leg or a box
    /// corner.
    pub skip_m: f64,
    /// Most rejoins per piece. Default 0 (off: a blocked piece's rest, from
    /// where it stopped, waits for the revisit): with 2 the default demo
    /// with hidden obstacles ran up thousands of bumper contacts, which is
    /// not yet understood.
    pub max_rejoins: usize,
    /// The whole run's simulated-time budget, as a multiple of the plan's
    /// own duration (every piece at its speed, plus [`TURN_S`] for each
    /// sharp turn). Past it no new piece starts, the revisit is skipped and
    /// the robot goes home; the run ends `partly done: time budget`.
    /// Default 3: room for the recoveries and detours of a run that goes
    /// well, while a run that spends its time stuck stays bounded.
    pub time_budget_factor: f64,
    /// The robot is stuck when its odometry stays within
    /// [`CleanConfig::stuck_radius_m`] of where it was this long ago, s of
    /// simulated time; the run then stops starting pieces, skips the
    /// revisit, tries to go home and ends `partly done: stuck`. What the
    /// robot measures decides, not the truth. Default off (infinite): the
    /// time budget already bounds a run, and robots held for five minutes
    /// often get free again (20 generated worlds: mean coverage 0.247 with
    /// a 300 s window, 0.290 without; the demo at seed 1: 0.135 against
    /// 0.545).
    pub stuck_window_s: f64,
    /// See [`CleanConfig::stuck_window_s`], m. Default 1.0: more than a
    /// back-off and a turn in place, less than any lane.
    pub stuck_radius_m: f64,
}

/// Time allowed for one sharp turn of the plan in the time budget, s: a
/// quarter turn at the controller's 1.8 rad/s with its 3.2 rad/s²
/// acceleration takes 1.4 s; rounded up.
pub const TURN_S: f64 = 2.0;

impl Default for CleanConfig {
    fn default() -> Self {
        CleanConfig {
            lane_speed_mps: 0.3,
            transit_speed_mps: 0.5,
            control_period_s: 0.05,
            rejoin_m: 0.1,
            piece_slack_s: 30.0,
            skip_m: 0.5,
            max_rejoins: 0,
            time_budget_factor: 3.0,
            stuck_window_s: f64::INFINITY,
            stuck_radius_m: 1.0,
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
    /// The cross-track RMSE over cleaning pieces (lanes, links, edge pass)
    /// only, and over the planned transits only, m.
    pub lane_cross_track_rmse_m: f64,
    pub plan_cross_track_rmse_m: f64,
    /// Cleaning pieces done in one go, stretches left undone after the
    /// revisit, stretches revisited successfully, and skipped stretches
    /// the robot's own costmap shows to be unreachable (under or behind
    /// what the map did not have).
    pub pieces_done: usize,
    pub pieces_skipped: usize,
    pub pieces_revisited: usize,
    pub pieces_unreachable: usize,
    /// Pieces of the plan never started (time budget or stuck).
    pub pieces_not_started: usize,
    /// The run stopped because the robot was stuck
    /// ([`CleanConfig::stuck_window_s`]).
    pub stuck: bool,
    /// Plan length of the stretches skipped on the first pass (blocked
    /// pieces' rest), of those cleaned at the revisit, and of those the
    /// robot's costmap shows no way to, m: how much floor the lanes left
    /// and how much of it the revisit got back.
    pub skipped_m: f64,
    pub revisited_m: f64,
    pub unreachable_m: f64,
    /// The edge pass (wall following): its planned length, and the length
    /// of it in pieces driven to their end on the first pass, m (a
    /// revisited stretch counts in [`CleanRun::revisited_m`]).
    pub edge_pass_planned_m: f64,
    pub edge_pass_done_m: f64,
    /// Whether the robot got back to where mapping started.
    pub returned_home: bool,
    /// One record per piece tried (revisits included), in order: how each
    /// ended and why.
    pub log: Vec<PieceRecord>,
    /// "complete", or what was left and why.
    pub status: String,
}

impl CleanRun {
    /// The cleaning run's piece log, one row per piece tried (revisits
    /// included): how each ended and why.
    pub fn pieces_csv(&self) -> String {
        let mut s = String::from(
            "index,cleaning,revisit,length_m,edge_m,status,reason,done_m,failed_to_reach_start,end_time_s,localisation_error_m\n",
        );
        for p in &self.log {
            let (status, reason, done_m) = match p.status {
                NavStatus::Reached => ("reached", String::new(), p.length_m),
                NavStatus::PartlyDone { reason, done_m } => {
                    ("partly done", reason.to_string(), done_m)
                }
                NavStatus::Unreachable { reason } => ("unreachable", reason.to_string(), 0.0),
                NavStatus::Idle | NavStatus::Active => ("unfinished", String::new(), 0.0),
            };
            s.push_str(&format!(
                "{},{},{},{:.3},{:.3},{status},\"{reason}\",{done_m:.3},{},{:.2},{:.3}\n",
                p.index,
                p.cleaning,
                p.revisit,
                p.length_m,
                p.edge_m,
                p.failed_to_reach_start,
                p.end_time_s,
                p.localisation_error_m
            ));
        }
        s
    }
}

/// How one piece of the plan went.
#[derive(Debug, Clone, PartialEq)]
pub struct PieceRecord {
    /// Index of the piece in the plan's cut.
    pub index: usize,
    /// A cleaning piece (lane, link, edge pass, sweep-up) or a transit.
    pub cleaning: bool,
    /// Length of the piece's edge-pass segments, m.
    pub edge_m: f64,
    /// A second try at the end of the run.
    pub revisit: bool,
    /// The piece's planned length, m.
    pub length_m: f64,
    /// How the navigator's goal ended (the transit to the piece's start,
    /// when that failed).
    pub status: NavStatus,
    /// The transit to the piece's start failed.
    pub failed_to_reach_start: bool,
    /// Simulated time when it ended, s.
    pub end_time_s: f64,
    /// True minus estimated position when it ended, m.
    pub localisation_error_m: f64,
}

/// A stretch of the plan: its poses (the first is where it starts) and
/// whether it cleans.
#[derive(Debug, Clone)]
struct Piece {
    poses: Vec<Pose2>,
    cleaning: bool,
    /// Length of its edge-pass (wall-following) segments, m (0 for a
    /// skipped stretch taken again at the revisit).
    edge_m: f64,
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
        let edge_m = if k == SegmentKind::Edge {
            plan.poses[i - 1].distance(&plan.poses[i])
        } else {
            0.0
        };
        let lane_ended = prev == SegmentKind::Lane && k != SegmentKind::Lane;
        match out.last_mut() {
            Some(p) if p.cleaning == c && !lane_ended && p.poses.len() < MAX_PIECE_POSES => {
                p.poses.push(plan.poses[i]);
                p.edge_m += edge_m;
            }
            _ => out.push(Piece {
                poses: vec![plan.poses[i - 1], plan.poses[i]],
                cleaning: c,
                edge_m,
            }),
        }
    }
    out
}

/// The stretch of `poses` between arc lengths `from_m` and `to_m` (the
/// ends interpolated).
fn stretch(poses: &[Pose2], from_m: f64, to_m: f64) -> Vec<Pose2> {
    let at = |i: usize, t: f64| {
        let (a, b) = (poses[i], poses[i + 1]);
        Pose2::new(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), b.yaw)
    };
    let mut out = Vec::new();
    let mut s = 0.0;
    for i in 0..poses.len().saturating_sub(1) {
        let len = poses[i].distance(&poses[i + 1]);
        let (s0, s1) = (s, s + len);
        s = s1;
        if s1 < from_m || len <= 0.0 {
            continue;
        }
        if out.is_empty() {
            out.push(at(i, ((from_m - s0) / len).clamp(0.0, 1.0)));
        }
        if s1 >= to_m {
            out.push(at(i, ((to_m - s0) / len).clamp(0.0, 1.0)));
            break;
        }
        out.push(poses[i + 1]);
    }
    out.dedup_by(|a, b| a.distance(b) < 1e-6);
    out
}

/// How long the plan takes driven as planned: every piece at its speed
/// and [`TURN_S`] per turn sharper than 1 rad, s.
fn planned_duration_s(pieces: &[Piece], cfg: &CleanConfig) -> f64 {
    pieces
        .iter()
        .map(|p| {
            let speed = if p.cleaning {
                cfg.lane_speed_mps
            } else {
                cfg.transit_speed_mps
            };
            let turns = p
                .poses
                .windows(3)
                .filter(|w| {
                    let a = (w[1].y - w[0].y).atan2(w[1].x - w[0].x);
                    let b = (w[2].y - w[1].y).atan2(w[2].x - w[1].x);
                    sweeper_map::normalize_angle(b - a).abs() > 1.0
                })
                .count();
            length_m(&p.poses) / speed + (turns + 1) as f64 * TURN_S
        })
        .sum()
}

/// True when `track` (time, x, y, in time order) goes back to `from_s`
/// and every position since then lies within `radius_m` of the one at
/// `from_s`.
fn stayed_within(track: &[(f64, f64, f64)], from_s: f64, radius_m: f64) -> bool {
    match track.first() {
        Some(first) if first.0 <= from_s => {}
        _ => return false,
    }
    let i = track.partition_point(|p| p.0 < from_s);
    let Some(&(_, x0, y0)) = track.get(i) else {
        return false;
    };
    track[i..]
        .iter()
        .all(|&(_, x, y)| (x - x0).hypot(y - y0) < radius_m)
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
    /// Simulated time at which the run's budget ends (the way home is
    /// not bound by it).
    deadline_s: f64,
    /// Odometry positions at every control step (time, x, y), for the
    /// stuck check.
    odom_track: Vec<(f64, f64, f64)>,
}

impl Loop<'_> {
    fn out_of_time(&self) -> bool {
        self.sim.time_s() >= self.deadline_s
    }

    /// True when the odometry has stayed within
    /// [`CleanConfig::stuck_radius_m`] of where it was
    /// [`CleanConfig::stuck_window_s`] ago.
    fn stuck(&self) -> bool {
        stayed_within(
            &self.odom_track,
            self.sim.time_s() - self.cfg.stuck_window_s,
            self.cfg.stuck_radius_m,
        )
    }

    /// Steps until the navigator's goal ends or `limit_s` of simulated time
    /// passes (then the goal is cancelled).
    fn run(&mut self, limit_s: f64) -> Result<NavStatus, MissionError> {
        let t_end = (self.sim.time_s() + limit_s).min(self.deadline_s);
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
            self.odom_track
                .push((obs.time_s, obs.odom_pose.x, obs.odom_pose.y));
            self.scan = obs.scan;
            self.bumped = obs.bumped;
            self.truth.push((obs.time_s, obs.true_pose));
            self.estimate.push((obs.time_s, self.nav.pose()));
            if crate::eval::collides(self.world, obs.true_pose, self.robot_radius_m) {
                self.collisions += 1;
            }
        }
    }

    fn distance_to(&self, p: &Pose2) -> f64 {
        let e = self.nav.pose();
        (e.x - p.x).hypot(e.y - p.y)
    }

    /// Plans and drives to `goal`; how the goal ended.
    fn go_to(&mut self, goal: Pose2) -> Result<NavStatus, MissionError> {
        let speed = self.cfg.transit_speed_mps;
        if self.nav.navigate_to(goal, speed).is_err() {
            return Ok(self.nav.status());
        }
        let limit = 3.0 * self.distance_to(&goal) / speed + self.cfg.piece_slack_s;
        self.run(limit)
    }

    /// Follows a piece as given (after reaching its start): how it ended,
    /// and whether it was the transit to its start that failed.
    fn follow(&mut self, piece: &Piece) -> Result<(NavStatus, bool), MissionError> {
        if self.distance_to(&piece.poses[0]) > self.cfg.rejoin_m {
            let s = self.go_to(piece.poses[0])?;
            if s != NavStatus::Reached {
                return Ok((s, true));
            }
        }
        let speed = if piece.cleaning {
            self.cfg.lane_speed_mps
        } else {
            self.cfg.transit_speed_mps
        };
        if self.nav.follow_path(&piece.poses, speed).is_err() {
            return Ok((self.nav.status(), false));
        }
        let limit = 2.0 * length_m(&piece.poses) / speed + self.cfg.piece_slack_s;
        Ok((self.run(limit)?, false))
    }

    /// The record of a piece that just ended.
    fn record(
        &self,
        index: usize,
        piece: &Piece,
        revisit: bool,
        r: (NavStatus, bool),
    ) -> PieceRecord {
        let (t, truth) = self.truth.last().copied().unwrap_or_default();
        let e = self.nav.pose();
        PieceRecord {
            index,
            cleaning: piece.cleaning,
            edge_m: piece.edge_m,
            revisit,
            length_m: length_m(&piece.poses),
            status: r.0,
            failed_to_reach_start: r.1,
            end_time_s: t,
            localisation_error_m: (truth.x - e.x).hypot(truth.y - e.y),
        }
    }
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
        deadline_s: f64::INFINITY,
        odom_track: vec![(t0, odom.x, odom.y)],
    };
    let all = pieces(plan);
    let budget_s = cfg.time_budget_factor * planned_duration_s(&all, cfg);
    lp.deadline_s = t0 + budget_s;
    let total = all.len() as u64 + 1;
    let mut skipped: Vec<(usize, Piece)> = Vec::new();
    let mut done = 0usize;
    let mut log = Vec::new();
    let mut stuck = false;
    let mut not_started = 0;
    for (i, piece) in all.iter().enumerate() {
        progress(i as u64, total);
        stuck = lp.stuck();
        if lp.out_of_time() || stuck {
            not_started = all.len() - i;
            break;
        }
        if !piece.cleaning {
            // Transits are driven with the navigator's planner, which knows
            // what the robot has seen since mapping.
            let goal = *piece.poses.last().unwrap_or(&piece.poses[0]);
            let r = (lp.go_to(goal)?, false);
            log.push(lp.record(i, piece, false, r));
            continue;
        }
        // A blocked piece is cleaned up to the blockage, rejoined past it,
        // and the stretch in between is left for the revisit.
        let mut rest = piece.clone();
        for attempt in 0..=cfg.max_rejoins {
            let r = lp.follow(&rest)?;
            log.push(lp.record(i, &rest, false, r));
            if r.0 == NavStatus::Reached {
                done += usize::from(attempt == 0);
                break;
            }
            let len = length_m(&rest.poses);
            let stopped = match r.0 {
                NavStatus::PartlyDone { done_m, .. } if !r.1 => done_m.min(len),
                _ => 0.0,
            };
            let rejoin = stopped + cfg.skip_m;
            let last = attempt == cfg.max_rejoins || rejoin + 0.5 * cfg.skip_m >= len;
            let skip_to = if last { len } else { rejoin };
            let gap = stretch(&rest.poses, stopped, skip_to);
            if gap.len() >= 2 {
                skipped.push((
                    i,
                    Piece {
                        poses: gap,
                        cleaning: true,
                        edge_m: 0.0,
                    },
                ));
            }
            if last {
                break;
            }
            rest.poses = stretch(&rest.poses, rejoin, len);
        }
    }
    // Revisit what was skipped, where it can be reached now.
    let (mut revisited, mut left, mut unreachable) = (0, 0, 0);
    let (mut revisited_m, mut unreachable_m) = (0.0, 0.0);
    for (i, piece) in &skipped {
        stuck = stuck || lp.stuck();
        if lp.out_of_time() || stuck {
            left += 1;
            continue;
        }
        let r = lp.follow(piece)?;
        log.push(lp.record(*i, piece, true, r));
        let len = length_m(&piece.poses);
        match r.0 {
            NavStatus::Reached => {
                revisited += 1;
                revisited_m += len;
            }
            // The planner, on what the robot has seen, finds no way there.
            NavStatus::Unreachable {
                reason: StopReason::NoPath | StopReason::GoalBlocked,
            } if r.1 => {
                unreachable += 1;
                unreachable_m += len;
            }
            _ => left += 1,
        }
    }
    let skipped_m: f64 = skipped.iter().map(|(_, p)| length_m(&p.poses)).sum();
    let edge_pass_planned_m = all.iter().map(|p| p.edge_m).sum::<f64>() + 0.0;
    let edge_pass_done_m = log
        .iter()
        .filter(|r| !r.revisit && r.status == NavStatus::Reached)
        .map(|r| r.edge_m)
        .sum::<f64>()
        + 0.0;
    let out_of_time = lp.out_of_time();
    let cleaning_time_s = lp.sim.time_s() - t0;
    lp.deadline_s = f64::INFINITY;
    let returned_home = lp.go_to(home)? == NavStatus::Reached;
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
    let status = if left == 0 && not_started == 0 && returned_home && !out_of_time && !stuck {
        "complete".to_string()
    } else {
        let mut why = Vec::new();
        if stuck {
            why.push(format!(
                "stuck (odometry within {:.1} m for {:.0} s simulated) at {:.0} s",
                cfg.stuck_radius_m, cfg.stuck_window_s, cleaning_time_s
            ));
        } else if out_of_time {
            why.push(format!("time budget ({budget_s:.0} s simulated)"));
        }
        if not_started > 0 {
            why.push(format!("{not_started} pieces of the plan not started"));
        }
        if left > 0 {
            why.push(format!(
                "{left} skipped stretches still blocked at the revisit"
            ));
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
        lane_cross_track_rmse_m: lp.nav.lane_cross_track().rmse_m(),
        plan_cross_track_rmse_m: lp.nav.plan_cross_track().rmse_m(),
        bumps: lp.nav.bumps(),
        collisions: lp.collisions,
        pieces_done: done,
        pieces_skipped: left,
        pieces_revisited: revisited,
        pieces_unreachable: unreachable,
        pieces_not_started: not_started,
        stuck,
        skipped_m,
        revisited_m,
        unreachable_m,
        edge_pass_planned_m,
        edge_pass_done_m,
        returned_home,
        log,
        status,
        truth: lp.truth,
        estimate: lp.estimate,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_robot_is_stuck_only_after_staying_put_for_the_whole_window() {
        // 0.1 s steps: driving 0.3 m/s for 100 s, then spinning and backing
        // off on the spot (±0.3 m) for 400 s.
        let mut track: Vec<(f64, f64, f64)> = (0..=1000)
            .map(|i| (0.1 * i as f64, 0.03 * i as f64, 0.0))
            .collect();
        for i in 1..=4000 {
            let wiggle = 0.3 * ((i as f64) * 0.01).sin();
            track.push((100.0 + 0.1 * i as f64, 30.0 + wiggle, 0.0));
        }
        let at = |now: f64| {
            let n = track.partition_point(|p| p.0 <= now);
            stayed_within(&track[..n], now - 300.0, 1.0)
        };
        assert!(!at(200.0), "the window reaches back before the track");
        assert!(!at(350.0), "the window still holds the drive");
        assert!(at(401.0), "300 s within 0.3 m of one spot");
        assert!(at(500.0));
        // A wider wiggle than the radius is not stuck.
        let n = track.len();
        assert!(!stayed_within(&track[..n], 200.0, 0.25));
    }

    #[test]
    fn a_stretch_is_cut_at_arc_lengths_with_interpolated_ends() {
        let lane = [
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(1.0, 0.0, 0.0),
            Pose2::new(1.0, 2.0, 1.5),
        ];
        let s = stretch(&lane, 0.5, 2.0);
        assert_eq!(s.len(), 3, "{s:?}");
        assert!(s[0].distance(&Pose2::new(0.5, 0.0, 0.0)) < 1e-12);
        assert!(s[1].distance(&lane[1]) < 1e-12);
        assert!(s[2].distance(&Pose2::new(1.0, 1.0, 0.0)) < 1e-12);
        assert!((length_m(&s) - 1.5).abs() < 1e-12);
        // The rest of the lane from 2.5 m on, and nothing past its end.
        let rest = stretch(&lane, 2.5, length_m(&lane));
        assert!((length_m(&rest) - 0.5).abs() < 1e-12, "{rest:?}");
        assert!(stretch(&lane, 3.5, 4.0).len() < 2);
    }
}
