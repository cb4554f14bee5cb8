//! The navigator: one goal at a time, from sensors to velocity commands.
//!
//! A mission loop calls [`Navigator::step`] at the control rate (20 Hz)
//! with the odometry, the latest scan (when one arrived) and the bumper.
//! Each step
//! 1. localises ([`Amcl`]) and updates both costmaps with the scan and any
//!    bumper contact;
//! 2. drives the current goal with Regulated Pure Pursuit on the local
//!    costmap (kept in the odometry frame, as costmap_2d's local costmap
//!    is, so a localisation correction does not move what was seen):
//!    - a **point goal** ([`Navigator::navigate_to`]) follows an A*/JPS plan
//!      on the global costmap ([`GridPlanner`]), re-planned when the rest of
//!      the plan runs into an inscribed cell (checked at 1 Hz, Nav2's
//!      `navigate_w_replanning_time` tree) or the controller sees a
//!      collision ahead;
//!    - a **lane** ([`Navigator::follow_path`], a cleaning lane) is followed
//!      as given; when an obstacle blocks it, it ends partly done with how
//!      far it got, for the mission to go around;
//! 3. on a bumper hit: stops, marks the contact in both costmaps, backs off
//!    and re-plans (a lane ends partly done);
//! 4. when the robot makes no progress (0.5 m in 10 s, Nav2's
//!    `SimpleProgressChecker`) or no plan exists, runs recoveries — back
//!    up, spin, wait, in turn (Nav2's recovery behaviours) — at most
//!    `max_recoveries` times before giving up.
//!
//! Every goal ends with a [`NavStatus`]: reached, partly done with the
//! reason, or unreachable.

use crate::command::VelocityCommand;
use crate::controller::{ControlState, CrossTrackStats, RegulatedPurePursuit, RppConfig};
use crate::costmap::{
    bumper_points, cost_at, GlobalCostmap, GlobalCostmapConfig, LocalCostmap, LocalCostmapConfig,
    ObstacleObservation,
};
use crate::error::{non_negative, positive, NavError};
use crate::localization::{Amcl, AmclConfig, PoseEstimate};
use sweeper_map::costmap::INSCRIBED;
use sweeper_map::{normalize_angle, OccupancyGrid, Pose2};
use sweeper_plan::post::world_path;
use sweeper_plan::{Algorithm, GridPlanner, PlanError, PlannerConfig};
use sweeper_sense::LaserScan;

/// Navigator parameters; each part's defaults are cited where declared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavigatorConfig {
    pub controller: RppConfig,
    pub localization: AmclConfig,
    pub global_costmap: GlobalCostmapConfig,
    pub local_costmap: LocalCostmapConfig,
    pub planner: PlannerConfig,
    /// Default A* with the octile heuristic (exact; JPS needs
    /// `planner.cost_weight = 0`).
    pub algorithm: Algorithm,
    /// Pose of the range sensor in the robot frame (the mission sets it
    /// from the robot's description). Default: at the robot's centre.
    pub sensor_offset: Pose2,
    /// Radius of the robot's round body, m: where a bumper contact is
    /// marked. Default 0.177 (Kobuki).
    pub body_radius_m: f64,
    /// Check the plan ahead and re-plan this often, s. Nav2's default
    /// navigation tree re-plans at 1 Hz.
    pub replan_period_s: f64,
    /// Progress checker: the robot must move `progress_radius_m` within
    /// `progress_time_s` (Nav2 `SimpleProgressChecker`: 0.5 m, 10 s).
    pub progress_radius_m: f64,
    pub progress_time_s: f64,
    /// Back-up recovery: distance and speed (Nav2's tree: 0.30 m at
    /// 0.05 m/s... we back at 0.1 m/s, the Kobuki bumper's safe creep).
    pub backup_dist_m: f64,
    pub backup_speed_mps: f64,
    /// After a bumper hit, back off this far before re-planning, m.
    /// Default 0.3: Nav2's back-up recovery distance. What the bumper
    /// marks is only the stretch of the face it touched; from a body
    /// radius off, the new plan has to start along that face, and the
    /// controller, stopped by the marks' inflation, cannot turn out of it.
    /// The back-off ends sooner where it would run into something known
    /// (in a small room an open-loop 0.3 m ran into the next wall and
    /// chained contacts: 254 on one run).
    pub bump_backoff_m: f64,
    /// Spin recovery angle, rad (Nav2's tree: 1.57).
    pub spin_rad: f64,
    /// Wait recovery, s (Nav2's tree: 5 s).
    pub wait_s: f64,
    /// Recoveries before a goal is given up (Nav2's tree: 6 retries).
    pub max_recoveries: usize,
    /// A recovery action that has not finished after this long is ended, s.
    pub recovery_timeout_s: f64,
    /// Search this far around a blocked goal cell for a free one, m.
    pub snap_radius_m: f64,
    /// Search this far around a blocked start cell for a free one, m. The
    /// estimate can sit in the inflated zone of a wall by the localisation
    /// error plus the lane's own clearance (lanes run at the robot radius
    /// from walls); a planner that then refused to start would strand the
    /// robot for good, so the start snaps farther than the goal. Default
    /// 0.5 (twice amcl's initial spread of 0.25 m... the filter's spread
    /// on a SLAM map reaches 0.3 m).
    pub start_snap_radius_m: f64,
    /// The pose the controller drives on follows the localisation filter's
    /// corrections at up to these rates, m/s and rad/s, instead of jumping
    /// with each update. amcl moves its map → odom correction at each
    /// filter update (every 0.25 m); on a SLAM map those steps reach
    /// 0.1–0.3 m, and a path follower that sees its pose jump back behind
    /// the carrot turns round, loses the lane and circles. Spreading a step
    /// over a second keeps every command continuous; the estimate still
    /// converges (0.5 m in under 4 s). Defaults 0.15 m/s (half the lane
    /// speed) and 0.3 rad/s; `f64::INFINITY` follows the filter exactly.
    pub correction_rate_mps: f64,
    pub correction_rate_radps: f64,
}

impl Default for NavigatorConfig {
    fn default() -> Self {
        NavigatorConfig {
            controller: RppConfig::default(),
            localization: AmclConfig::default(),
            global_costmap: GlobalCostmapConfig::default(),
            local_costmap: LocalCostmapConfig::default(),
            planner: PlannerConfig::default(),
            algorithm: Algorithm::default(),
            sensor_offset: Pose2::IDENTITY,
            body_radius_m: 0.177,
            replan_period_s: 1.0,
            progress_radius_m: 0.5,
            progress_time_s: 10.0,
            backup_dist_m: 0.3,
            backup_speed_mps: 0.1,
            bump_backoff_m: 0.3,
            spin_rad: std::f64::consts::FRAC_PI_2,
            wait_s: 5.0,
            max_recoveries: 6,
            recovery_timeout_s: 10.0,
            snap_radius_m: 0.2,
            start_snap_radius_m: 0.5,
            correction_rate_mps: 0.15,
            correction_rate_radps: 0.3,
        }
    }
}

impl NavigatorConfig {
    pub fn check(&self) -> Result<(), NavError> {
        self.controller.check()?;
        self.localization.check()?;
        positive("body_radius_m", self.body_radius_m)?;
        positive("replan_period_s", self.replan_period_s)?;
        positive("progress_radius_m", self.progress_radius_m)?;
        positive("progress_time_s", self.progress_time_s)?;
        non_negative("backup_dist_m", self.backup_dist_m)?;
        positive("backup_speed_mps", self.backup_speed_mps)?;
        non_negative("bump_backoff_m", self.bump_backoff_m)?;
        non_negative("spin_rad", self.spin_rad)?;
        non_negative("wait_s", self.wait_s)?;
        positive("recovery_timeout_s", self.recovery_timeout_s)?;
        non_negative("snap_radius_m", self.snap_radius_m)?;
        non_negative("start_snap_radius_m", self.start_snap_radius_m)?;
        positive("correction_rate_mps", self.correction_rate_mps)?;
        positive("correction_rate_radps", self.correction_rate_radps)
    }
}

/// Why a goal ended without being reached completely.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// An obstacle the lane runs into (seen by the range sensor).
    Blocked,
    /// The bumper hit something on the way.
    Bumped,
    /// No progress, and the recoveries did not help.
    RecoveriesExhausted,
    /// No collision-free path to the goal on the global costmap.
    NoPath,
    /// The goal or start lies in an obstacle or off the map.
    GoalBlocked,
    /// Replaced by a new goal or cancelled.
    Cancelled,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            StopReason::Blocked => "an obstacle blocks the way",
            StopReason::Bumped => "the bumper hit an obstacle",
            StopReason::RecoveriesExhausted => "no progress after every recovery",
            StopReason::NoPath => "no collision-free path to the goal",
            StopReason::GoalBlocked => "the goal is inside an obstacle or off the map",
            StopReason::Cancelled => "cancelled",
        })
    }
}

/// Where the current goal stands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NavStatus {
    /// No goal given yet.
    Idle,
    /// Driving (or recovering) towards the goal.
    Active,
    /// At the goal, with its heading.
    Reached,
    /// Part of the way: `done_m` metres of the lane (or of the plan's
    /// length from the start) were driven before `reason` stopped it.
    PartlyDone { reason: StopReason, done_m: f64 },
    /// Nothing could be driven towards it.
    Unreachable { reason: StopReason },
}

impl NavStatus {
    /// True once the goal has ended, one way or another.
    pub fn is_final(&self) -> bool {
        !matches!(self, NavStatus::Idle | NavStatus::Active)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Task {
    None,
    Point { goal: Pose2, speed_mps: f64 },
    Lane { path: Vec<Pose2>, speed_mps: f64 },
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Recovery {
    BackUp {
        dist_m: f64,
    },
    /// After a bumper hit: drive `dist_m` on the arc (v, w) that takes the
    /// body away from what it touches.
    Escape {
        v_mps: f64,
        w_radps: f64,
        dist_m: f64,
    },
    Spin,
    Wait,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Idle,
    Driving,
    Recovering {
        action: Recovery,
        start_odom: Pose2,
        start_t: f64,
        /// After the action: re-plan (point goals) or end the lane.
        then_end: Option<StopReason>,
    },
}

/// The robot's navigation software.
#[derive(Debug)]
pub struct Navigator {
    cfg: NavigatorConfig,
    amcl: Amcl,
    global: GlobalCostmap,
    local: LocalCostmap,
    controller: RegulatedPurePursuit,
    task: Task,
    mode: Mode,
    status: NavStatus,
    pose: Pose2,
    odom: Pose2,
    t_s: f64,
    last_replan_t: f64,
    progress_pose: Pose2,
    progress_t: f64,
    recoveries: usize,
    next_recovery: usize,
    /// Lane length driven before the current stretch (for PartlyDone).
    lane_done_m: f64,
    cross_track: CrossTrackStats,
    /// The same over lanes only, and over planned paths only.
    lane_cross_track: CrossTrackStats,
    plan_cross_track: CrossTrackStats,
    /// The last command sent: a bump while backing is behind the robot.
    last_cmd: VelocityCommand,
    bumps: usize,
    replans: usize,
    was_bumped: bool,
}

impl Navigator {
    /// The navigator on the saved `map`, the robot believed at `initial`
    /// (map frame) while its odometry reads `odom`.
    pub fn new(
        map: &OccupancyGrid,
        cfg: NavigatorConfig,
        initial: Pose2,
        odom: Pose2,
    ) -> Result<Self, NavError> {
        cfg.check()?;
        Ok(Navigator {
            amcl: Amcl::new(map, cfg.localization, initial, odom)?,
            global: GlobalCostmap::new(map, cfg.global_costmap)?,
            local: LocalCostmap::new(cfg.local_costmap, &odom)?,
            controller: RegulatedPurePursuit::new(cfg.controller)?,
            cfg,
            task: Task::None,
            mode: Mode::Idle,
            status: NavStatus::Idle,
            pose: initial,
            odom,
            t_s: 0.0,
            last_replan_t: f64::NEG_INFINITY,
            progress_pose: initial,
            progress_t: 0.0,
            recoveries: 0,
            next_recovery: 0,
            lane_done_m: 0.0,
            cross_track: CrossTrackStats::default(),
            lane_cross_track: CrossTrackStats::default(),
            plan_cross_track: CrossTrackStats::default(),
            last_cmd: VelocityCommand::STOP,
            bumps: 0,
            replans: 0,
            was_bumped: false,
        })
    }

    pub fn config(&self) -> &NavigatorConfig {
        &self.cfg
    }

    /// Drive to `goal` (map frame; its yaw is the final heading) on a
    /// planned path at up to `speed_mps`. Fails at once when the goal is
    /// off the map or inside an obstacle of the global costmap (the status
    /// then says so too).
    pub fn navigate_to(&mut self, goal: Pose2, speed_mps: f64) -> Result<(), NavError> {
        positive("goal speed", speed_mps)?;
        self.cancel();
        self.task = Task::Point { goal, speed_mps };
        self.start_goal();
        self.global.refresh()?;
        match self.replan() {
            Ok(()) => Ok(()),
            // The estimate sits where the planner has no free cell near
            // (in the inflated zone of what the bumper or a scan marked
            // around it): move off it first, away from what is known
            // around, and plan from there (bounded by `max_recoveries`).
            Err(PlanError::Blocked { what: "start", .. }) => {
                self.recoveries += 1;
                let (v_mps, w_radps) = self.escape_arc();
                self.start_recovery(
                    Recovery::Escape {
                        v_mps,
                        w_radps,
                        dist_m: self.cfg.backup_dist_m,
                    },
                    None,
                );
                Ok(())
            }
            Err(e) => {
                self.finish(NavStatus::Unreachable {
                    reason: match e {
                        PlanError::NoPath => StopReason::NoPath,
                        _ => StopReason::GoalBlocked,
                    },
                });
                Err(NavError::Plan(e))
            }
        }
    }

    /// Follow `path` (map frame, e.g. a cleaning lane) as given at up to
    /// `speed_mps`; an obstacle on it ends it partly done.
    pub fn follow_path(&mut self, path: &[Pose2], speed_mps: f64) -> Result<(), NavError> {
        self.controller.set_lane(path, speed_mps)?;
        self.cancel_keep_path();
        self.task = Task::Lane {
            path: path.to_vec(),
            speed_mps,
        };
        self.start_goal();
        Ok(())
    }

    /// Stops driving; an active goal ends as cancelled.
    pub fn cancel(&mut self) {
        self.cancel_keep_path();
        self.controller.clear_path();
    }

    fn cancel_keep_path(&mut self) {
        if self.status == NavStatus::Active {
            self.status = NavStatus::PartlyDone {
                reason: StopReason::Cancelled,
                done_m: self.done_m(),
            };
        }
        self.task = Task::None;
        self.mode = Mode::Idle;
    }

    fn start_goal(&mut self) {
        self.mode = Mode::Driving;
        self.status = NavStatus::Active;
        self.recoveries = 0;
        self.next_recovery = 0;
        self.lane_done_m = 0.0;
        self.progress_pose = self.pose;
        self.progress_t = self.t_s;
        self.last_replan_t = self.t_s;
    }

    /// One control period at time `t_s`: odometry, the scan that arrived
    /// since the last step (if any) and whether the bumper is pressed.
    pub fn step(
        &mut self,
        t_s: f64,
        odometry: &Pose2,
        scan: Option<&LaserScan>,
        bumper: bool,
    ) -> VelocityCommand {
        let cmd = self.step_inner(t_s, odometry, scan, bumper);
        self.last_cmd = cmd;
        cmd
    }

    fn step_inner(
        &mut self,
        t_s: f64,
        odometry: &Pose2,
        scan: Option<&LaserScan>,
        bumper: bool,
    ) -> VelocityCommand {
        let dt = (t_s - self.t_s).clamp(0.0, 1.0);
        let carried = self.pose.compose(&self.odom.between(odometry));
        self.t_s = t_s;
        // A bad reading (non-finite odometry) leaves the estimate where it was.
        if self
            .amcl
            .update(odometry, scan, &self.cfg.sensor_offset)
            .is_ok()
        {
            self.odom = *odometry;
            self.pose = self.follow_correction(carried, self.amcl.pose(odometry), dt);
        }
        let (pose, odom) = (self.pose, self.odom);
        let observe = |at: &Pose2| {
            scan.map(|s| {
                ObstacleObservation::from_scan(
                    at,
                    &self.cfg.sensor_offset,
                    s,
                    &self.cfg.local_costmap.observation,
                )
            })
        };
        // The global costmap in the map frame; the local one in the
        // odometry frame.
        let (obs, mut obs_odom) = (observe(&pose), observe(&odom));
        // What the saved map explains is checked on the global costmap,
        // where the map has it exactly; the local costmap keeps the rest.
        // Marked there too, a wall's noisy returns (a cell or two short of
        // it) would stop the robot on plans and lanes the global costmap
        // keeps just clear of that wall.
        if let (Some(m), Some(o)) = (&obs, &mut obs_odom) {
            let keep: Vec<bool> = m
                .marks
                .iter()
                .map(|&(x, y)| !self.global.explains(x, y))
                .collect();
            let mut k = keep.iter();
            o.marks.retain(|_| *k.next().unwrap_or(&true));
        }
        let new_bump = bumper && !self.was_bumped;
        self.was_bumped = bumper;
        let cell = self.cfg.local_costmap.resolution_m;
        let r = self.cfg.body_radius_m;
        let (hits, hits_odom) = if new_bump {
            self.bumps += 1;
            // The contact is on the side the body was moving to: behind a
            // robot that was backing (a recovery or an escape), in front
            // otherwise. Marked in front, a wall touched while backing
            // would put an obstacle on the floor the robot came from.
            let facing = |p: &Pose2| {
                if self.last_cmd.v_mps < -1e-3 {
                    Pose2::new(p.x, p.y, normalize_angle(p.yaw + std::f64::consts::PI))
                } else {
                    *p
                }
            };
            (
                bumper_points(&facing(&pose), r, cell),
                bumper_points(&facing(&odom), r, cell),
            )
        } else {
            ([(0.0, 0.0); 3], [(0.0, 0.0); 3])
        };
        let n = if new_bump { 3 } else { 0 };
        let (hits, hits_odom) = (&hits[..n], &hits_odom[..n]);
        // The local costmap rebuilds every step; the global one on demand.
        let _ = self.local.update(&odom, obs_odom.as_ref(), hits_odom);
        if let Some(o) = &obs {
            self.global.add_scan(o);
        }
        if !hits.is_empty() {
            self.global.add_bumper_hits(hits);
        }
        if new_bump && self.status == NavStatus::Active {
            return self.on_bump();
        }
        match self.mode {
            Mode::Idle => self.controller.step_in(&pose, &[]).cmd,
            Mode::Driving => self.drive(),
            Mode::Recovering { .. } => self.recover(),
        }
    }

    /// `carried` (the last pose moved by the odometry since) moved towards
    /// the filter's `target` by at most the correction rates over `dt`.
    fn follow_correction(&self, carried: Pose2, target: Pose2, dt: f64) -> Pose2 {
        let (dx, dy) = (target.x - carried.x, target.y - carried.y);
        let d = dx.hypot(dy);
        let max_d = self.cfg.correction_rate_mps * dt;
        let k = if d > max_d { max_d / d } else { 1.0 };
        let dyaw = normalize_angle(target.yaw - carried.yaw);
        let max_a = self.cfg.correction_rate_radps * dt;
        Pose2::new(
            carried.x + k * dx,
            carried.y + k * dy,
            normalize_angle(carried.yaw + dyaw.clamp(-max_a, max_a)),
        )
    }

    fn on_bump(&mut self) -> VelocityCommand {
        self.controller.set_current_velocity(VelocityCommand::STOP);
        // A back-off is a recovery too: a robot pinned against something it
        // keeps touching (rotating in contact presses the bumper again)
        // gives up after `max_recoveries` like any other.
        if self.recoveries >= self.cfg.max_recoveries {
            let done_m = self.done_m();
            let reason = StopReason::Bumped;
            self.finish(if done_m > 0.0 {
                NavStatus::PartlyDone { reason, done_m }
            } else {
                NavStatus::Unreachable { reason }
            });
            return VelocityCommand::STOP;
        }
        self.recoveries += 1;
        let then_end = match self.task {
            Task::Lane { .. } => Some(StopReason::Bumped),
            _ => None,
        };
        let (v_mps, w_radps) = self.escape_arc();
        self.start_recovery(
            Recovery::Escape {
                v_mps,
                w_radps,
                dist_m: self.cfg.bump_backoff_m,
            },
            then_end,
        );
        VelocityCommand::STOP
    }

    /// The arc that backs the body off what it touches: away from the
    /// obstacles known within a body radius and a cell of the body (the
    /// bumper's own marks in front included), in the robot frame. A
    /// straight back-off would keep a body touching a wall at its side in
    /// contact (a differential drive cannot move sideways), so the arc
    /// turns away from that side as it goes.
    fn escape_arc(&self) -> (f64, f64) {
        let reach = self.cfg.body_radius_m + 2.0 * self.cfg.local_costmap.resolution_m;
        let (mut ax, mut ay) = (0.0, 0.0);
        let mut push = |robot: &Pose2, x: f64, y: f64| {
            let (s, c) = robot.yaw.sin_cos();
            let (dx, dy) = (x - robot.x, y - robot.y);
            let d2 = dx * dx + dy * dy;
            if d2 > 1e-12 && d2 <= reach * reach {
                // Away from the obstacle, weighted by nearness.
                ax -= (c * dx + s * dy) / d2;
                ay -= (-s * dx + c * dy) / d2;
            }
        };
        let grid = self.global.grid();
        let res = grid.resolution_m();
        let k = (reach / res).ceil() as i64;
        let (gx, gy) = grid.world_to_grid_f(self.pose.x, self.pose.y);
        if gx.is_finite() && gy.is_finite() {
            let (c0, r0) = (gx.floor() as i64, gy.floor() as i64);
            for r in r0 - k..=r0 + k {
                for c in c0 - k..=c0 + k {
                    if c < 0 || r < 0 {
                        continue;
                    }
                    let cell = sweeper_map::GridCell {
                        col: c as usize,
                        row: r as usize,
                    };
                    if grid.get(cell) == Some(sweeper_map::CellState::Occupied) {
                        let (x, y) = grid.cell_center(cell);
                        push(&self.pose, x, y);
                    }
                }
            }
        }
        let lres = self.cfg.local_costmap.resolution_m;
        let kl = (reach / lres).ceil() as i64;
        let o = self.odom;
        for j in -kl..=kl {
            for i in -kl..=kl {
                let (x, y) = (o.x + i as f64 * lres, o.y + j as f64 * lres);
                if self.local.is_obstacle(x, y) {
                    let (cx, cy) = (
                        ((x / lres).floor() + 0.5) * lres,
                        ((y / lres).floor() + 0.5) * lres,
                    );
                    push(&o, cx, cy);
                }
            }
        }
        let v = self.cfg.backup_speed_mps;
        // Nothing known around: straight back (the bumper is in front).
        if ax.hypot(ay) < 1e-9 {
            return (-v, 0.0);
        }
        let v = if ax > 0.0 { v } else { -v };
        // Radius of the arc: two body radii, enough to take the side off a
        // wall within the back-off distance.
        let turn = (ay / ax.hypot(ay)) * v.abs() / (2.0 * self.cfg.body_radius_m);
        // Lateral motion towards +y needs w > 0 forwards, w < 0 backwards.
        (v, if v > 0.0 { turn } else { -turn })
    }

    fn drive(&mut self) -> VelocityCommand {
        let pose = self.pose;
        let is_lane = matches!(self.task, Task::Lane { .. });
        // Plan checks at the re-planning rate.
        if self.t_s - self.last_replan_t >= self.cfg.replan_period_s {
            self.last_replan_t = self.t_s;
            // A lane is driven up to what blocks it (the controller stops
            // short of it); a plan is re-made around it.
            if self.global.refresh().unwrap_or(false)
                && !is_lane
                && self.plan_blocked()
                && self.replan().is_err()
            {
                return self.recovery_or_give_up();
            }
        }
        if pose.distance(&self.progress_pose) >= self.cfg.progress_radius_m {
            self.progress_pose = pose;
            self.progress_t = self.t_s;
        } else if self.t_s - self.progress_t > self.cfg.progress_time_s {
            self.progress_pose = pose;
            self.progress_t = self.t_s;
            return self.recovery_or_give_up();
        }
        let out = self.controller.step_in(
            &pose,
            &[
                (self.local.costmap(), self.odom),
                (self.global.costmap(), pose),
            ],
        );
        match out.state {
            ControlState::GoalReached => {
                self.finish(NavStatus::Reached);
                out.cmd
            }
            ControlState::CollisionAhead => {
                if is_lane {
                    return self.end_lane(StopReason::Blocked);
                }
                let _ = self.global.refresh();
                if self.replan().is_err() {
                    return self.recovery_or_give_up();
                }
                out.cmd
            }
            ControlState::Following => {
                self.cross_track.add(out.cross_track_m);
                if is_lane {
                    self.lane_cross_track.add(out.cross_track_m);
                } else {
                    self.plan_cross_track.add(out.cross_track_m);
                }
                out.cmd
            }
            _ => out.cmd,
        }
    }

    /// True when the rest of the plan crosses an inscribed or lethal cell
    /// of the global costmap.
    fn plan_blocked(&self) -> bool {
        let cm = self.global.costmap();
        let path = self.controller.path();
        let near = path
            .iter()
            .enumerate()
            .min_by(|a, b| {
                a.1.distance(&self.pose)
                    .total_cmp(&b.1.distance(&self.pose))
            })
            .map_or(0, |(i, _)| i);
        path[near..]
            .iter()
            .any(|p| cost_at(cm, p.x, p.y).is_some_and(|c| (INSCRIBED..=254).contains(&c)))
    }

    /// Plans from the estimate to the point goal on the global costmap.
    fn replan(&mut self) -> Result<(), PlanError> {
        let Task::Point { goal, speed_mps } = self.task else {
            return Ok(());
        };
        self.replans += 1;
        let cm = self.global.costmap();
        let mut planner = GridPlanner::from_costmap(cm, self.cfg.planner)?;
        let grid = self.global.grid();
        let cell_of = |x: f64, y: f64, what: &'static str, snap_m: f64| {
            let snap = snap_m / grid.resolution_m();
            let (gx, gy) = grid.world_to_grid_f(x, y);
            if !(gx.is_finite() && gy.is_finite()) {
                return Err(PlanError::Blocked {
                    what,
                    col: 0,
                    row: 0,
                });
            }
            planner
                .nearest_passable(gx.floor() as i64, gy.floor() as i64, snap)
                .ok_or(PlanError::Blocked {
                    what,
                    col: gx.max(0.0) as usize,
                    row: gy.max(0.0) as usize,
                })
        };
        let start = cell_of(
            self.pose.x,
            self.pose.y,
            "start",
            self.cfg.start_snap_radius_m,
        )?;
        let target = cell_of(goal.x, goal.y, "goal", self.cfg.snap_radius_m)?;
        let plan = planner.plan(start, target, self.cfg.algorithm)?;
        let mut poses = world_path(grid, &plan.cells).poses;
        // Drive to the goal itself, not only to its cell's centre.
        if let Some(last) = poses.last_mut() {
            *last = goal;
        }
        if poses.len() == 1 {
            poses.insert(0, self.pose);
        }
        self.controller
            .set_path(&poses, speed_mps)
            .map_err(|_| PlanError::NoPath)?;
        Ok(())
    }

    fn recovery_or_give_up(&mut self) -> VelocityCommand {
        if self.recoveries >= self.cfg.max_recoveries {
            let reason = match self.task {
                Task::Point { .. } if self.controller.path().is_empty() => StopReason::NoPath,
                _ => StopReason::RecoveriesExhausted,
            };
            let done_m = self.done_m();
            self.finish(if done_m > 0.0 {
                NavStatus::PartlyDone { reason, done_m }
            } else {
                NavStatus::Unreachable { reason }
            });
            return VelocityCommand::STOP;
        }
        let actions = [
            Recovery::BackUp {
                dist_m: self.cfg.backup_dist_m,
            },
            Recovery::Spin,
            Recovery::Wait,
        ];
        let action = actions[self.next_recovery % actions.len()];
        self.next_recovery += 1;
        self.recoveries += 1;
        self.start_recovery(action, None);
        VelocityCommand::STOP
    }

    fn start_recovery(&mut self, action: Recovery, then_end: Option<StopReason>) {
        self.mode = Mode::Recovering {
            action,
            start_odom: self.odom,
            start_t: self.t_s,
            then_end,
        };
    }

    /// Runs the current recovery action on odometry (open loop, as Nav2's
    /// behaviours do), then re-plans or ends the lane.
    fn recover(&mut self) -> VelocityCommand {
        let Mode::Recovering {
            action,
            start_odom,
            start_t,
            then_end,
        } = self.mode
        else {
            return VelocityCommand::STOP;
        };
        let elapsed = self.t_s - start_t;
        let moved = start_odom.between(&self.odom);
        let timed_out = elapsed > self.cfg.recovery_timeout_s;
        let cmd = match action {
            Recovery::BackUp { dist_m } => {
                // Nothing behind us that we know of.
                let back = Pose2::new(-(moved.x.abs() + 0.1).min(dist_m + 0.1), 0.0, 0.0);
                let (behind, behind_map) = (self.odom.compose(&back), self.pose.compose(&back));
                let clear = cost_at(self.local.costmap(), behind.x, behind.y)
                    .is_none_or(|c| c < INSCRIBED)
                    && cost_at(self.global.costmap(), behind_map.x, behind_map.y)
                        .is_none_or(|c| c < INSCRIBED);
                if moved.x.hypot(moved.y) >= dist_m || !clear || timed_out {
                    None
                } else {
                    Some(VelocityCommand::new(-self.cfg.backup_speed_mps, 0.0))
                }
            }
            Recovery::Escape {
                v_mps,
                w_radps,
                dist_m,
            } => {
                // The arc is driven on odometry, but not into what is known
                // around: it ends where a step further would raise the cost
                // to the inscribed zone or beyond (in a tight spot the
                // escape is short rather than a new contact).
                let step = Pose2::new(0.05 * v_mps.signum(), 0.0, 0.0);
                let worse = |cm: &sweeper_map::costmap::Costmap, at: &Pose2| {
                    let next = at.compose(&step);
                    let c0 = cost_at(cm, at.x, at.y).unwrap_or(0);
                    cost_at(cm, next.x, next.y).is_some_and(|c| {
                        c != sweeper_map::costmap::NO_INFORMATION && c >= INSCRIBED && c > c0
                    })
                };
                let blocked = worse(self.local.costmap(), &self.odom)
                    || worse(self.global.costmap(), &self.pose);
                if moved.x.hypot(moved.y) >= dist_m || timed_out || blocked {
                    None
                } else {
                    Some(VelocityCommand::new(v_mps, w_radps))
                }
            }
            Recovery::Spin => {
                let turned = normalize_angle(self.odom.yaw - start_odom.yaw).abs();
                if turned >= self.cfg.spin_rad || timed_out {
                    None
                } else {
                    let left = self.cfg.spin_rad - turned;
                    let a = self.cfg.controller.max_angular_accel_radps2;
                    let w = self
                        .cfg
                        .controller
                        .rotate_to_heading_angular_vel_radps
                        .min((2.0 * a * left).sqrt())
                        .max(0.2);
                    Some(VelocityCommand::new(0.0, w))
                }
            }
            Recovery::Wait => (elapsed < self.cfg.wait_s).then_some(VelocityCommand::STOP),
        };
        if let Some(c) = cmd {
            self.controller.set_current_velocity(c);
            return c;
        }
        // The action is over.
        self.controller.set_current_velocity(VelocityCommand::STOP);
        if let Some(reason) = then_end {
            return self.end_lane(reason);
        }
        self.mode = Mode::Driving;
        self.progress_pose = self.pose;
        self.progress_t = self.t_s;
        self.last_replan_t = self.t_s;
        let _ = self.global.refresh();
        if self.replan().is_err() {
            return self.recovery_or_give_up();
        }
        VelocityCommand::STOP
    }

    fn end_lane(&mut self, reason: StopReason) -> VelocityCommand {
        let done_m = self.done_m();
        self.finish(NavStatus::PartlyDone { reason, done_m });
        self.controller.step(&self.pose.clone(), None).cmd
    }

    /// Path length driven along the current goal's path so far, m.
    fn done_m(&self) -> f64 {
        let path = self.controller.path();
        if path.len() < 2 {
            return self.lane_done_m;
        }
        let total: f64 = path.windows(2).map(|w| w[0].distance(&w[1])).sum();
        let mut best = (f64::INFINITY, 0.0);
        let mut s = 0.0;
        for w in path.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = a.distance(&b);
            let t = if len > 0.0 {
                (((self.pose.x - a.x) * (b.x - a.x) + (self.pose.y - a.y) * (b.y - a.y))
                    / (len * len))
                    .clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (px, py) = (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y));
            let d = (self.pose.x - px).hypot(self.pose.y - py);
            if d < best.0 {
                best = (d, s + t * len);
            }
            s += len;
        }
        self.lane_done_m + best.1.min(total)
    }

    fn finish(&mut self, status: NavStatus) {
        self.status = status;
        self.mode = Mode::Idle;
        self.task = Task::None;
        self.controller.clear_path();
    }

    // ---- status queries ----

    /// Where the current goal stands.
    pub fn status(&self) -> NavStatus {
        self.status
    }

    /// The pose estimate used at the last step (map frame).
    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// The last valid odometry reading: the robot's pose in the local
    /// costmap's frame.
    pub fn odometry(&self) -> Pose2 {
        self.odom
    }

    /// The localisation filter's last estimate, with its spread.
    pub fn localization(&self) -> PoseEstimate {
        self.amcl.estimate()
    }

    pub fn global_costmap(&self) -> &GlobalCostmap {
        &self.global
    }

    /// The rolling local costmap, in the odometry frame (see
    /// [`Navigator::odometry`]).
    pub fn local_costmap(&self) -> &LocalCostmap {
        &self.local
    }

    /// The path being followed (the plan or the lane), map frame.
    pub fn path(&self) -> &[Pose2] {
        self.controller.path()
    }

    /// Cross-track error statistics over every following step so far.
    pub fn cross_track(&self) -> CrossTrackStats {
        self.cross_track
    }

    /// Cross-track error statistics over the steps following a lane
    /// ([`Navigator::follow_path`]) only.
    pub fn lane_cross_track(&self) -> CrossTrackStats {
        self.lane_cross_track
    }

    /// Cross-track error statistics over the steps following a planned
    /// path ([`Navigator::navigate_to`]) only.
    pub fn plan_cross_track(&self) -> CrossTrackStats {
        self.plan_cross_track
    }

    /// Bumper contacts so far.
    pub fn bumps(&self) -> usize {
        self.bumps
    }

    /// Plans made so far (first plans and re-plans).
    pub fn plans(&self) -> usize {
        self.replans
    }

    /// Recoveries run for the current (or last) goal.
    pub fn recoveries(&self) -> usize {
        self.recoveries
    }

    /// True while a recovery action is running.
    pub fn is_recovering(&self) -> bool {
        matches!(self.mode, Mode::Recovering { .. })
    }
}
