//! Regulated Pure Pursuit, as Nav2's `nav2_regulated_pure_pursuit_controller`
//! computes its commands (Macenski, Singh, Martín, Ginés, "Regulated Pure
//! Pursuit for Robot Path Tracking", Autonomous Robots 2023).
//!
//! Each control period (20 Hz) the controller
//! 1. finds the robot's projection on the path, searching forward from the
//!    last one only (so a boustrophedon lane never jumps to its neighbour);
//! 2. takes the carrot at the lookahead distance along the path (0.6 m, or
//!    |v|·1.5 s clamped to 0.3–0.9 m with velocity scaling); past the path's
//!    end the carrot continues along the last segment, which keeps the
//!    curvature steady as the robot arrives;
//! 3. rotates in place towards the carrot when it is more than 0.785 rad
//!    off the heading (on until it is within 0.1 rad: a turn that stopped
//!    at the threshold would restart at every step), and to the final
//!    heading once the goal is reached;
//! 4. otherwise drives on the arc through the carrot (κ = 2y/L²) at the
//!    desired speed, regulated down: by the turning radius below 0.9 m
//!    (v·r/0.9), by proximity to obstacles from the costmap (v·d/0.3 within
//!    0.3 m), never below 0.25 m/s by either, and approaching the goal
//!    (v·s/0.6 within 0.6 m of the end or of the next sharp corner, not
//!    below 0.05 m/s);
//! 5. keeps the command within the base's speed and acceleration limits,
//!    keeping the arc's curvature when the yaw rate has to be cut;
//! 6. projects the command forward (up to 1 s, not beyond the carrot) and
//!    stops when the robot's centre would enter an inscribed cell.
//!
//! The cross-track error (distance from the robot's centre to the path) is
//! returned with every command; [`CrossTrackStats`] accumulates it.

use crate::command::{VelocityCommand, VelocityLimits};
use crate::costmap::cost_at;
use crate::error::{non_negative, positive, NavError};
use sweeper_map::costmap::{Costmap, FREE, INSCRIBED, LETHAL, NO_INFORMATION};
use sweeper_map::{normalize_angle, Pose2};

/// Regulated Pure Pursuit parameters. Defaults are Nav2's (the
/// `nav2_regulated_pure_pursuit_controller` README / docs.nav2.org
/// configuration guide) unless noted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RppConfig {
    /// Cruise speed when a path does not set its own, m/s. Nav2
    /// `desired_linear_vel` 0.5. Cleaning lanes ask for
    /// [`RppConfig::CLEANING_SPEED_MPS`].
    pub desired_linear_vel_mps: f64,
    /// Lookahead distance, m. Nav2 `lookahead_dist` 0.6.
    pub lookahead_dist_m: f64,
    /// Bounds of the velocity-scaled lookahead, m. Nav2 0.3 and 0.9.
    pub min_lookahead_dist_m: f64,
    pub max_lookahead_dist_m: f64,
    /// Lookahead = |v| · this, s, with velocity scaling. Nav2 1.5.
    pub lookahead_time_s: f64,
    /// Scale the lookahead with speed. Nav2 default false.
    pub use_velocity_scaled_lookahead_dist: bool,
    /// Rotate in place towards the path when the carrot's bearing exceeds
    /// `rotate_to_heading_min_angle_rad`, and to the goal's heading at the
    /// goal. Nav2 `use_rotate_to_heading` true.
    pub use_rotate_to_heading: bool,
    /// Nav2 `rotate_to_heading_min_angle` 0.785 rad.
    pub rotate_to_heading_min_angle_rad: f64,
    /// Yaw rate of in-place rotations, rad/s. Nav2
    /// `rotate_to_heading_angular_vel` 1.8.
    pub rotate_to_heading_angular_vel_radps: f64,
    /// Angular acceleration of in-place rotations, rad/s². Nav2
    /// `max_angular_accel` 3.2.
    pub max_angular_accel_radps2: f64,
    /// Slow down on arcs tighter than this radius, m. Nav2
    /// `regulated_linear_scaling_min_radius` 0.9.
    pub regulated_linear_scaling_min_radius_m: f64,
    /// Floor of the curvature and cost regulation, m/s. Nav2
    /// `regulated_linear_scaling_min_speed` 0.25.
    pub regulated_linear_scaling_min_speed_mps: f64,
    /// Nav2 `use_regulated_linear_velocity_scaling` true.
    pub use_regulated_linear_velocity_scaling: bool,
    /// Nav2 `use_cost_regulated_linear_velocity_scaling` true.
    pub use_cost_regulated_linear_velocity_scaling: bool,
    /// Slow down closer than this to an obstacle, m. Nav2
    /// `cost_scaling_dist` 0.3.
    pub cost_scaling_dist_m: f64,
    /// Nav2 `cost_scaling_gain` 1.0.
    pub cost_scaling_gain: f64,
    /// The costmap's exponential decay rate k, 1/m, used to turn a cost back
    /// into a distance. Nav2 `inflation_cost_scaling_factor` 3.0 must equal
    /// the inflation layer's; ours is costmap_2d's default 10
    /// ([`sweeper_map::costmap::CostmapConfig`]).
    pub inflation_cost_scaling_factor: f64,
    /// Inscribed radius of the costmap, m: the Kobuki's 0.177 m plus half a
    /// cell, as [`crate::costmap::default_inflation`].
    pub inscribed_radius_m: f64,
    /// Slow down within this path length of the goal, m. Nav2
    /// `approach_velocity_scaling_dist` 0.6.
    pub approach_velocity_scaling_dist_m: f64,
    /// Nav2 `min_approach_linear_velocity` 0.05 m/s.
    pub min_approach_linear_velocity_mps: f64,
    /// The goal is reached within this distance, m. Nav2's goal checker
    /// (`xy_goal_tolerance`) uses 0.25 m for point goals; a cleaning lane's
    /// end has to be driven to, so the default is one 5 cm map cell.
    pub xy_goal_tolerance_m: f64,
    /// A robot past the path's end (beyond the line through the goal
    /// across the last segment) has arrived when it is within this of the
    /// goal, m; farther off, it turns back to the goal. Default 0.1 (two
    /// map cells): an arc that overshoots the goal by less than that is
    /// not worth a turn, while one that passes it a lane's width off has
    /// not arrived (its next lane would start that far off its line).
    pub past_end_tolerance_m: f64,
    /// Final heading tolerance, rad. Nav2 `yaw_goal_tolerance` 0.25.
    pub yaw_goal_tolerance_rad: f64,
    /// Look for the robot's projection this far along the path ahead of the
    /// last one, m. Nav2 `max_robot_pose_search_dist` defaults to the local
    /// costmap's half width: 1.5 m for our 3 m window.
    pub max_robot_pose_search_dist_m: f64,
    /// A path vertex where the direction turns by more than this is a
    /// corner the carrot stops at, rad. Default 1.0: above Nav2's
    /// `rotate_to_heading_min_angle` (0.785), a turn the controller makes
    /// in place anyway once the carrot is past it, and above the 45° steps
    /// of an 8-connected grid plan, which are smoothed over as before. `PI`
    /// (or more) turns corner stops off (Nav2's plain behaviour on
    /// forward-only paths).
    pub corner_min_angle_rad: f64,
    /// The robot is at a corner within this distance of it (or once its
    /// projection on the path reaches it), m. Default 0.02: the approach
    /// slow-down brings the robot in at 0.05 m/s, 2.5 mm per control
    /// period.
    pub corner_tolerance_m: f64,
    /// When the arc to the carrot would collide, nearer carrots are tried
    /// (the lookahead halved each time) down to this distance before the
    /// controller stops, m. Default 0.1: two costmap cells, about the
    /// distance covered in the 1 s collision horizon at the slowest
    /// regulated speed.
    pub min_retry_lookahead_dist_m: f64,
    /// When every arc collides, the robot first turns on the spot to face
    /// the nearest carrot to within this angle, rad. Default 0.1 (about
    /// the yaw tolerance of a 5 cm cell seen from 0.5 m).
    pub collision_face_angle_rad: f64,
    /// Nav2 `use_collision_detection` true.
    pub use_collision_detection: bool,
    /// Nav2 `max_allowed_time_to_collision_up_to_carrot` 1.0 s.
    pub max_allowed_time_to_collision_s: f64,
    /// A projected centre on a cell of at least this cost is a collision.
    /// Default 253 (inscribed: Nav2's test for a circular footprint); 254
    /// tests the obstacle cells only, for paths planned right at the
    /// robot's radius from walls when the localisation error is larger
    /// than the costmap's cell.
    pub collision_min_cost: u8,
    /// Control period, s. Nav2 `controller_frequency` 20 Hz.
    pub control_period_s: f64,
    /// The base's limits (Kobuki).
    pub limits: VelocityLimits,
}

impl RppConfig {
    /// Speed along cleaning lanes, m/s: robot vacuums clean at 0.2–0.3 m/s;
    /// the figure.
    pub const CLEANING_SPEED_MPS: f64 = 0.3;
}

impl Default for RppConfig {
    fn default() -> Self {
        RppConfig {
            desired_linear_vel_mps: 0.5,
            lookahead_dist_m: 0.6,
            min_lookahead_dist_m: 0.3,
            max_lookahead_dist_m: 0.9,
            lookahead_time_s: 1.5,
            use_velocity_scaled_lookahead_dist: false,
            use_rotate_to_heading: true,
            rotate_to_heading_min_angle_rad: 0.785,
            rotate_to_heading_angular_vel_radps: 1.8,
            max_angular_accel_radps2: 3.2,
            regulated_linear_scaling_min_radius_m: 0.9,
            regulated_linear_scaling_min_speed_mps: 0.25,
            use_regulated_linear_velocity_scaling: true,
            use_cost_regulated_linear_velocity_scaling: true,
            cost_scaling_dist_m: 0.3,
            cost_scaling_gain: 1.0,
            inflation_cost_scaling_factor: 10.0,
            inscribed_radius_m: 0.202,
            approach_velocity_scaling_dist_m: 0.6,
            min_approach_linear_velocity_mps: 0.05,
            xy_goal_tolerance_m: 0.05,
            past_end_tolerance_m: 0.1,
            yaw_goal_tolerance_rad: 0.25,
            max_robot_pose_search_dist_m: 1.5,
            corner_min_angle_rad: 1.0,
            corner_tolerance_m: 0.02,
            min_retry_lookahead_dist_m: 0.1,
            collision_face_angle_rad: 0.1,
            use_collision_detection: true,
            max_allowed_time_to_collision_s: 1.0,
            collision_min_cost: INSCRIBED,
            control_period_s: 0.05,
            limits: VelocityLimits::default(),
        }
    }
}

impl RppConfig {
    /// Checks every parameter.
    pub fn check(&self) -> Result<(), NavError> {
        positive("desired_linear_vel_mps", self.desired_linear_vel_mps)?;
        positive("lookahead_dist_m", self.lookahead_dist_m)?;
        positive("min_lookahead_dist_m", self.min_lookahead_dist_m)?;
        positive("max_lookahead_dist_m", self.max_lookahead_dist_m)?;
        if self.max_lookahead_dist_m < self.min_lookahead_dist_m {
            return Err(NavError::BadParameter {
                name: "max_lookahead_dist_m",
                expected: "≥ min_lookahead_dist_m",
                value: self.max_lookahead_dist_m,
            });
        }
        non_negative("lookahead_time_s", self.lookahead_time_s)?;
        non_negative(
            "rotate_to_heading_min_angle_rad",
            self.rotate_to_heading_min_angle_rad,
        )?;
        positive(
            "rotate_to_heading_angular_vel_radps",
            self.rotate_to_heading_angular_vel_radps,
        )?;
        positive("max_angular_accel_radps2", self.max_angular_accel_radps2)?;
        non_negative(
            "regulated_linear_scaling_min_radius_m",
            self.regulated_linear_scaling_min_radius_m,
        )?;
        non_negative(
            "regulated_linear_scaling_min_speed_mps",
            self.regulated_linear_scaling_min_speed_mps,
        )?;
        positive("cost_scaling_dist_m", self.cost_scaling_dist_m)?;
        non_negative("cost_scaling_gain", self.cost_scaling_gain)?;
        positive(
            "inflation_cost_scaling_factor",
            self.inflation_cost_scaling_factor,
        )?;
        non_negative("inscribed_radius_m", self.inscribed_radius_m)?;
        non_negative(
            "approach_velocity_scaling_dist_m",
            self.approach_velocity_scaling_dist_m,
        )?;
        non_negative(
            "min_approach_linear_velocity_mps",
            self.min_approach_linear_velocity_mps,
        )?;
        positive("xy_goal_tolerance_m", self.xy_goal_tolerance_m)?;
        non_negative("past_end_tolerance_m", self.past_end_tolerance_m)?;
        positive("yaw_goal_tolerance_rad", self.yaw_goal_tolerance_rad)?;
        positive(
            "max_robot_pose_search_dist_m",
            self.max_robot_pose_search_dist_m,
        )?;
        non_negative("corner_min_angle_rad", self.corner_min_angle_rad)?;
        positive("corner_tolerance_m", self.corner_tolerance_m)?;
        positive("collision_face_angle_rad", self.collision_face_angle_rad)?;
        positive(
            "min_retry_lookahead_dist_m",
            self.min_retry_lookahead_dist_m,
        )?;
        non_negative(
            "max_allowed_time_to_collision_s",
            self.max_allowed_time_to_collision_s,
        )?;
        positive("control_period_s", self.control_period_s)?;
        self.limits.check()
    }
}

/// What the controller is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlState {
    /// No path to follow.
    Idle,
    /// Driving along the path.
    Following,
    /// Turning in place towards the path (carrot more than 0.785 rad off).
    RotatingToPath,
    /// At the goal, turning in place to its heading.
    RotatingToGoal,
    /// At the goal with its heading: done (the command is a stop).
    GoalReached,
    /// The command would take the robot into an inscribed or lethal cell
    /// within the collision horizon: stopped.
    CollisionAhead,
}

/// One control period's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    pub cmd: VelocityCommand,
    pub state: ControlState,
    /// Distance from the robot's centre to the path, m.
    pub cross_track_m: f64,
    /// Path length from the robot's projection to the path's end, m.
    pub remaining_m: f64,
}

/// The controller: one path at a time.
#[derive(Debug, Clone)]
pub struct RegulatedPurePursuit {
    cfg: RppConfig,
    path: Vec<Pose2>,
    /// Arc length at each pose.
    cum: Vec<f64>,
    /// Arc lengths of the sharp corners, increasing.
    corners: Vec<f64>,
    /// Corners before this index have been passed.
    next_corner: usize,
    /// Turning on the spot (at a corner just passed, or because the carrot
    /// was more than `rotate_to_heading_min_angle_rad` off): keep turning
    /// until the carrot is within `collision_face_angle_rad`.
    aligning: bool,
    speed_mps: f64,
    /// Index of the segment holding the robot's last projection.
    seg: usize,
    at_goal: bool,
    last: VelocityCommand,
}

impl RegulatedPurePursuit {
    pub fn new(cfg: RppConfig) -> Result<Self, NavError> {
        cfg.check()?;
        Ok(RegulatedPurePursuit {
            cfg,
            path: Vec::new(),
            cum: Vec::new(),
            corners: Vec::new(),
            next_corner: 0,
            aligning: false,
            speed_mps: cfg.desired_linear_vel_mps,
            seg: 0,
            at_goal: false,
            last: VelocityCommand::STOP,
        })
    }

    pub fn config(&self) -> &RppConfig {
        &self.cfg
    }

    /// Follows `path` (map frame; the last pose's yaw is the goal heading) at
    /// up to `speed_mps` (capped by the base's limit). The velocity the robot
    /// has now is kept for the acceleration limits.
    pub fn set_path(&mut self, path: &[Pose2], speed_mps: f64) -> Result<(), NavError> {
        if path.is_empty() {
            return Err(NavError::EmptyPath);
        }
        positive("path speed", speed_mps)?;
        if let Some(p) = path
            .iter()
            .find(|p| !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite()))
        {
            return Err(NavError::OutsideMap { x: p.x, y: p.y });
        }
        self.path = path.to_vec();
        self.cum = Vec::with_capacity(path.len());
        let mut s = 0.0;
        for (i, p) in path.iter().enumerate() {
            if i > 0 {
                s += p.distance(&path[i - 1]);
            }
            self.cum.push(s);
        }
        self.corners.clear();
        self.next_corner = 0;
        self.aligning = false;
        self.speed_mps = speed_mps.min(self.cfg.limits.max_linear_mps);
        self.seg = 0;
        self.at_goal = false;
        Ok(())
    }

    /// Follows `path` as [`Self::set_path`] does, stopping at each of its
    /// sharp corners (see `corner_min_angle_rad`) to turn there on the
    /// spot: for paths that are meant to be driven exactly, such as a
    /// cleaning lane and the link into it. A plan from a grid planner is
    /// followed with [`Self::set_path`]: its corners hug what it goes round,
    /// and pure pursuit's rounding keeps the body off it.
    pub fn set_lane(&mut self, path: &[Pose2], speed_mps: f64) -> Result<(), NavError> {
        self.set_path(path, speed_mps)?;
        self.corners = corners(&self.path, &self.cum, self.cfg.corner_min_angle_rad);
        Ok(())
    }

    /// Drops the path; the next commands bring the robot to a stop.
    pub fn clear_path(&mut self) {
        self.path.clear();
        self.cum.clear();
        self.corners.clear();
        self.next_corner = 0;
        self.aligning = false;
        self.seg = 0;
        self.at_goal = false;
    }

    pub fn path(&self) -> &[Pose2] {
        &self.path
    }

    /// Tells the controller the velocity the base really has (after a bump
    /// or an outside stop); otherwise it assumes its last command.
    pub fn set_current_velocity(&mut self, v: VelocityCommand) {
        self.last = v;
    }

    /// One control period: the command for the robot at `pose` (map frame).
    /// `costmap` (normally the local one) regulates the speed near obstacles
    /// and is checked for collisions ahead.
    pub fn step(&mut self, pose: &Pose2, costmap: Option<&Costmap>) -> ControlOutput {
        match costmap {
            Some(cm) => self.step_in(pose, &[(cm, *pose)]),
            None => self.step_in(pose, &[]),
        }
    }

    /// [`Self::step`] with costmaps in frames of their own: each comes
    /// with the robot's pose in its frame; speed regulation takes the
    /// highest cost and any of them can stop the robot. A local costmap
    /// kept in the odometry frame (costmap_2d's `global_frame: odom`) is
    /// marked from the sensors at the odometry pose, so what it holds stays
    /// where it was seen relative to the robot when the localisation
    /// corrects the map pose; the global one (map frame) holds what the
    /// sensors cannot see now, such as a wall inside the Kinect's 0.8 m
    /// minimum range. The path is followed in the map frame.
    pub fn step_in(&mut self, pose: &Pose2, costmaps: &[(&Costmap, Pose2)]) -> ControlOutput {
        let out = self.compute(pose, costmaps);
        self.last = out.cmd;
        out
    }

    fn compute(&mut self, pose: &Pose2, costmaps: &[(&Costmap, Pose2)]) -> ControlOutput {
        let cfg = self.cfg;
        if self.path.is_empty() {
            return ControlOutput {
                cmd: self.stop(),
                state: ControlState::Idle,
                cross_track_m: 0.0,
                remaining_m: 0.0,
            };
        }
        let (seg, along, cross_track_m) = self.project(pose);
        self.seg = seg;
        let total = *self.cum.last().unwrap_or(&0.0);
        let remaining_m = (total - along).max(0.0);
        let goal = self.path[self.path.len() - 1];
        let to_goal = pose.distance(&goal);
        // Past the end along the last segment's direction, near the goal,
        // counts as arrived.
        let (dx, dy) = self.end_direction();
        let beyond_end = (pose.x - goal.x) * dx + (pose.y - goal.y) * dy >= 0.0;
        let past_end = beyond_end && remaining_m <= 0.0;
        if self.at_goal
            || to_goal < cfg.xy_goal_tolerance_m
            || (past_end && to_goal < cfg.past_end_tolerance_m)
        {
            self.at_goal = true;
            let yaw_err = normalize_angle(goal.yaw - pose.yaw);
            if !cfg.use_rotate_to_heading || yaw_err.abs() < cfg.yaw_goal_tolerance_rad {
                return ControlOutput {
                    cmd: self.stop(),
                    state: ControlState::GoalReached,
                    cross_track_m,
                    remaining_m: 0.0,
                };
            }
            return ControlOutput {
                cmd: self.rotate(yaw_err),
                state: ControlState::RotatingToGoal,
                cross_track_m,
                remaining_m: 0.0,
            };
        }
        let lookahead = if cfg.use_velocity_scaled_lookahead_dist {
            (self.last.v_mps.abs() * cfg.lookahead_time_s)
                .clamp(cfg.min_lookahead_dist_m, cfg.max_lookahead_dist_m)
        } else {
            cfg.lookahead_dist_m
        };
        // The next corner ahead, passed once the robot is at it.
        while let Some(&c) = self.corners.get(self.next_corner) {
            let (kx, ky) = self.point_at(c);
            if along >= c || (kx - pose.x).hypot(ky - pose.y) < cfg.corner_tolerance_m {
                self.next_corner += 1;
                self.aligning = true;
            } else {
                break;
            }
        }
        let corner = self.corners.get(self.next_corner).copied();
        let to_stop_m = corner.map_or(remaining_m, |c| (c - along).max(0.0));
        // The carrot at the lookahead; when the arc through it would
        // collide, nearer carrots (halving the lookahead) keep closer to
        // the path, which the planner kept clear: pure pursuit's corner
        // cutting is what runs into the inflated zone of what a plan goes
        // round.
        let mut look = lookahead;
        loop {
            let carrot_s = corner.map_or(along + look, |c| (along + look).min(c));
            // Past the end and off it: back to the goal itself.
            let (cx, cy) = if past_end {
                (goal.x, goal.y)
            } else {
                self.point_at(carrot_s)
            };
            // The carrot in the robot frame.
            let (s, c) = pose.yaw.sin_cos();
            let (wx, wy) = (cx - pose.x, cy - pose.y);
            let (rx, ry) = (c * wx + s * wy, -s * wx + c * wy);
            let bearing = ry.atan2(rx);
            // A turn on the spot (at a lane's corner, or towards a carrot
            // far off the heading) goes all the way round to the carrot,
            // not only to within `rotate_to_heading_min_angle_rad`: from
            // there an arc would swing wide of the path, and a robot that
            // stops turning at the threshold creeps forward a few
            // millimetres at each restart, which takes the carrot back
            // past the threshold; it then alternates between turning and
            // starting without ever driving off.
            let min_angle = if self.aligning {
                cfg.collision_face_angle_rad
            } else {
                cfg.rotate_to_heading_min_angle_rad
            };
            if cfg.use_rotate_to_heading && bearing.abs() > min_angle {
                self.aligning = true;
                return ControlOutput {
                    cmd: self.rotate(bearing),
                    state: ControlState::RotatingToPath,
                    cross_track_m,
                    remaining_m,
                };
            }
            self.aligning = false;
            let l2 = rx * rx + ry * ry;
            let curvature = if l2 > 1e-9 { 2.0 * ry / l2 } else { 0.0 };
            let v = self.regulated_speed(curvature, to_stop_m, costmaps);
            let cmd = self.limit(v, curvature);
            let collides = cfg.use_collision_detection
                && costmaps.iter().any(|(cm, cm_pose)| {
                    self.collision_ahead(cm_pose, cmd, l2.sqrt(), to_stop_m, cm)
                });
            if !collides {
                return ControlOutput {
                    cmd,
                    state: ControlState::Following,
                    cross_track_m,
                    remaining_m,
                };
            }
            look *= 0.5;
            if look < cfg.min_retry_lookahead_dist_m {
                // Every arc collides. Turning on the spot cannot (the body
                // is round): face the nearest carrot first, and only a
                // robot already facing it is stopped by what is ahead.
                if cfg.use_rotate_to_heading && bearing.abs() > cfg.collision_face_angle_rad {
                    return ControlOutput {
                        cmd: self.rotate(bearing),
                        state: ControlState::RotatingToPath,
                        cross_track_m,
                        remaining_m,
                    };
                }
                return ControlOutput {
                    cmd: self.stop(),
                    state: ControlState::CollisionAhead,
                    cross_track_m,
                    remaining_m,
                };
            }
        }
    }

    /// The speed after Nav2's curvature, cost and approach regulation.
    fn regulated_speed(
        &self,
        curvature: f64,
        remaining_m: f64,
        costmaps: &[(&Costmap, Pose2)],
    ) -> f64 {
        let cfg = &self.cfg;
        let desired = self.speed_mps;
        let mut v = desired;
        if cfg.use_regulated_linear_velocity_scaling {
            let radius = 1.0 / curvature.abs();
            if radius < cfg.regulated_linear_scaling_min_radius_m {
                v = desired * radius / cfg.regulated_linear_scaling_min_radius_m;
            }
        }
        if cfg.use_cost_regulated_linear_velocity_scaling {
            if let Some(cost) = costmaps
                .iter()
                .filter_map(|(cm, p)| cost_at(cm, p.x, p.y))
                .filter(|&c| c != NO_INFORMATION)
                .max()
            {
                if cost != FREE && cost != NO_INFORMATION {
                    // Invert the inflation decay: cost = 252·e^(−k(d − r)).
                    let d = -(f64::from(cost) / f64::from(INSCRIBED - 1)).ln()
                        / cfg.inflation_cost_scaling_factor
                        + cfg.inscribed_radius_m;
                    if d < cfg.cost_scaling_dist_m {
                        v = v.min(desired * cfg.cost_scaling_gain * d / cfg.cost_scaling_dist_m);
                    }
                }
            }
        }
        v = v.max(cfg.regulated_linear_scaling_min_speed_mps);
        if remaining_m < cfg.approach_velocity_scaling_dist_m {
            let approach = (v * remaining_m / cfg.approach_velocity_scaling_dist_m)
                .max(cfg.min_approach_linear_velocity_mps);
            v = v.min(approach);
        }
        v.clamp(0.0, desired)
    }

    /// The base's limits on (v, κ·v): speed and acceleration, keeping the
    /// curvature when the yaw rate is what binds.
    fn limit(&self, v_target: f64, curvature: f64) -> VelocityCommand {
        let l = &self.cfg.limits;
        let dt = self.cfg.control_period_s;
        let mut v = VelocityLimits::ramp(
            self.last.v_mps,
            v_target.min(l.max_linear_mps),
            l.linear_accel_mps2,
            l.linear_decel_mps2,
            dt,
        );
        let w_target = v * curvature;
        let w = VelocityLimits::ramp(
            self.last.w_radps,
            w_target.clamp(-l.max_angular_radps, l.max_angular_radps),
            l.angular_accel_radps2,
            l.angular_decel_radps2,
            dt,
        );
        if w.abs() < w_target.abs() && curvature.abs() > 1e-9 {
            v = v.min(w.abs() / curvature.abs());
        }
        VelocityCommand::new(v, w)
    }

    /// Nav2's `rotateToHeading`: the in-place yaw rate, limited by the
    /// angular acceleration, and slowing to stop at the target angle.
    fn rotate(&self, angle: f64) -> VelocityCommand {
        let cfg = &self.cfg;
        let dt = cfg.control_period_s;
        // A target almost straight behind keeps the way the robot is
        // already turning: with the estimate moving by a few centimetres
        // between steps, its bearing flips across ±π and the robot would
        // swing back and forth without ever turning round.
        let turning = self.last.w_radps;
        let sign = if angle.abs() > std::f64::consts::FRAC_PI_2 * 1.5 && turning.abs() > 1e-6 {
            turning.signum()
        } else if angle > 0.0 {
            1.0
        } else {
            -1.0
        };
        let a = cfg.max_angular_accel_radps2;
        let stop_at_angle = (2.0 * a * angle.abs()).sqrt();
        let w = (sign * cfg.rotate_to_heading_angular_vel_radps.min(stop_at_angle))
            .clamp(self.last.w_radps - a * dt, self.last.w_radps + a * dt)
            .clamp(-cfg.limits.max_angular_radps, cfg.limits.max_angular_radps);
        VelocityCommand::new(0.0, w)
    }

    /// Decelerates towards standstill within the base's limits.
    fn stop(&self) -> VelocityCommand {
        let l = &self.cfg.limits;
        let dt = self.cfg.control_period_s;
        VelocityCommand::new(
            VelocityLimits::ramp(
                self.last.v_mps,
                0.0,
                l.linear_accel_mps2,
                l.linear_decel_mps2,
                dt,
            ),
            VelocityLimits::ramp(
                self.last.w_radps,
                0.0,
                l.angular_accel_radps2,
                l.angular_decel_radps2,
                dt,
            ),
        )
    }

    /// Projects the command forward on its arc for up to
    /// `max_allowed_time_to_collision_s` (not beyond the carrot, unless the
    /// carrot is nearer than the braking distance) and checks the robot's
    /// centre against inscribed cells.
    fn collision_ahead(
        &self,
        pose: &Pose2,
        cmd: VelocityCommand,
        carrot_m: f64,
        to_stop_m: f64,
        cm: &Costmap,
    ) -> bool {
        let v = cmd.v_mps.abs().max(1e-3);
        // Up to the carrot (Nav2), but never shorter than what the robot
        // needs to stop from this speed within one more control period (a
        // near carrot must not hide what it would run into), unless the
        // path itself ends or turns on the spot before that: the robot
        // stops there anyway.
        let l = &self.cfg.limits;
        let stop_m =
            v * v / (2.0 * l.linear_decel_mps2) + v * self.cfg.control_period_s + cm.resolution_m();
        let horizon_s = self
            .cfg
            .max_allowed_time_to_collision_s
            .min(carrot_m.max(stop_m.min(to_stop_m)) / v);
        let step_s = (cm.resolution_m() / v).min(horizon_s.max(1e-3));
        // A robot already inside the inscribed zone (a mark of a noisy
        // return a cell short of a wall it passes close to) may move on
        // through it, but not onto an obstacle cell: otherwise every
        // command, the way out included, would count as a collision and
        // the robot would stay there for good.
        let min = if cost_at(cm, pose.x, pose.y)
            .is_some_and(|c| c >= self.cfg.collision_min_cost && c != NO_INFORMATION)
        {
            LETHAL
        } else {
            self.cfg.collision_min_cost
        };
        let mut t = step_s;
        while t <= horizon_s + 1e-9 {
            let p = arc(pose, cmd, t);
            if cost_at(cm, p.x, p.y).is_some_and(|c| c >= min && c != NO_INFORMATION) {
                return true;
            }
            t += step_s;
        }
        false
    }

    /// The robot's projection on the path, searching forward from the last
    /// segment: (segment, arc length of the projection, distance to it).
    fn project(&self, pose: &Pose2) -> (usize, f64, f64) {
        if self.path.len() == 1 {
            return (0, 0.0, pose.distance(&self.path[0]));
        }
        let start = self.seg.min(self.path.len() - 2);
        let limit = self.cum[start] + self.cfg.max_robot_pose_search_dist_m;
        let mut best = (start, self.cum[start], f64::INFINITY);
        for i in start..self.path.len() - 1 {
            if self.cum[i] > limit {
                break;
            }
            let (a, b) = (self.path[i], self.path[i + 1]);
            let (d, t) = point_segment(pose.x, pose.y, a.x, a.y, b.x, b.y);
            if d < best.2 {
                best = (i, self.cum[i] + t * (self.cum[i + 1] - self.cum[i]), d);
            }
        }
        best
    }

    /// The point at arc length `s` along the path, continued past its end
    /// along the last segment's direction.
    fn point_at(&self, s: f64) -> (f64, f64) {
        let total = *self.cum.last().unwrap_or(&0.0);
        if s >= total {
            let g = self.path[self.path.len() - 1];
            let (dx, dy) = self.end_direction();
            return (g.x + dx * (s - total), g.y + dy * (s - total));
        }
        let i = self.cum.partition_point(|&c| c <= s).saturating_sub(1);
        let i = i.min(self.path.len() - 2);
        let (a, b) = (self.path[i], self.path[i + 1]);
        let len = self.cum[i + 1] - self.cum[i];
        let t = if len > 0.0 {
            (s - self.cum[i]) / len
        } else {
            0.0
        };
        (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y))
    }

    /// Unit direction of the path's last non-empty segment (the goal's
    /// heading for a single pose).
    fn end_direction(&self) -> (f64, f64) {
        for w in self.path.windows(2).rev() {
            let (dx, dy) = (w[1].x - w[0].x, w[1].y - w[0].y);
            let n = dx.hypot(dy);
            if n > 1e-9 {
                return (dx / n, dy / n);
            }
        }
        let yaw = self.path[self.path.len() - 1].yaw;
        (yaw.cos(), yaw.sin())
    }
}

/// Arc lengths of the vertices of `path` where its direction turns by more
/// than `min_angle_rad` (zero-length segments skipped).
fn corners(path: &[Pose2], cum: &[f64], min_angle_rad: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut prev: Option<f64> = None;
    for i in 1..path.len() {
        let (dx, dy) = (path[i].x - path[i - 1].x, path[i].y - path[i - 1].y);
        if dx.hypot(dy) < 1e-9 {
            continue;
        }
        let dir = dy.atan2(dx);
        if let Some(p) = prev {
            if normalize_angle(dir - p).abs() > min_angle_rad {
                out.push(cum[i - 1]);
            }
        }
        prev = Some(dir);
    }
    out
}

/// Where a robot at `pose` is after driving `cmd` for `t` seconds.
fn arc(pose: &Pose2, cmd: VelocityCommand, t: f64) -> Pose2 {
    let th = cmd.w_radps * t;
    let (dx, dy) = if cmd.w_radps.abs() < 1e-9 {
        (cmd.v_mps * t, 0.0)
    } else {
        let r = cmd.v_mps / cmd.w_radps;
        (r * th.sin(), r * (1.0 - th.cos()))
    };
    pose.compose(&Pose2::new(dx, dy, th))
}

/// Distance from (px, py) to the segment a→b, and the projection's
/// parameter t ∈ [0, 1].
fn point_segment(px: f64, py: f64, ax: f64, ay: f64, bx: f64, by: f64) -> (f64, f64) {
    let (dx, dy) = (bx - ax, by - ay);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((px - ax) * dx + (py - ay) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((px - ax - t * dx).hypot(py - ay - t * dy), t)
}

/// Distance from a point to a polyline (the cross-track error of a robot
/// centre against a path), m; infinite for an empty path.
pub fn cross_track_error_m(path: &[Pose2], x: f64, y: f64) -> f64 {
    match path {
        [] => f64::INFINITY,
        [p] => (x - p.x).hypot(y - p.y),
        _ => path
            .windows(2)
            .map(|w| point_segment(x, y, w[0].x, w[0].y, w[1].x, w[1].y).0)
            .fold(f64::INFINITY, f64::min),
    }
}

/// Running cross-track error statistics over control steps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CrossTrackStats {
    pub count: usize,
    sum_sq: f64,
    pub max_m: f64,
}

impl CrossTrackStats {
    pub fn add(&mut self, error_m: f64) {
        if error_m.is_finite() {
            self.count += 1;
            self.sum_sq += error_m * error_m;
            self.max_m = self.max_m.max(error_m);
        }
    }
    /// Root mean square of the added errors, m (0 with none).
    pub fn rmse_m(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            (self.sum_sq / self.count as f64).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;
    use sweeper_map::{CellState, GridCell, OccupancyGrid};
    use sweeper_sim::kinematics::integrate_arc;

    /// A unicycle with the Kobuki's acceleration limits, stepped at 20 Hz.
    struct Robot {
        pose: Pose2,
        v: VelocityCommand,
    }

    impl Robot {
        fn apply(&mut self, cmd: VelocityCommand) {
            let l = VelocityLimits::default();
            let dt = 0.05;
            self.v.v_mps = VelocityLimits::ramp(
                self.v.v_mps,
                cmd.v_mps,
                l.linear_accel_mps2 * 1.01,
                l.linear_decel_mps2 * 1.01,
                dt,
            );
            self.v.w_radps = VelocityLimits::ramp(
                self.v.w_radps,
                cmd.w_radps,
                l.angular_accel_radps2 * 1.01,
                l.angular_decel_radps2 * 1.01,
                dt,
            );
            self.pose = integrate_arc(self.pose, self.v.v_mps, self.v.w_radps, dt);
        }
    }

    struct Run {
        outputs: Vec<ControlOutput>,
        poses: Vec<Pose2>,
        end: Pose2,
    }

    fn drive(path: &[Pose2], start: Pose2, speed: f64, cm: Option<&Costmap>, steps: usize) -> Run {
        drive_with(path, start, speed, cm, steps, false)
    }

    fn drive_with(
        path: &[Pose2],
        start: Pose2,
        speed: f64,
        cm: Option<&Costmap>,
        steps: usize,
        as_lane: bool,
    ) -> Run {
        let mut c = RegulatedPurePursuit::new(RppConfig::default()).unwrap();
        if as_lane {
            c.set_lane(path, speed).unwrap();
        } else {
            c.set_path(path, speed).unwrap();
        }
        let mut robot = Robot {
            pose: start,
            v: VelocityCommand::STOP,
        };
        let mut outputs = Vec::new();
        let mut poses = Vec::new();
        for _ in 0..steps {
            let out = c.step(&robot.pose, cm);
            outputs.push(out);
            poses.push(robot.pose);
            if out.state == ControlState::GoalReached && robot.v.v_mps.abs() < 1e-6 {
                break;
            }
            robot.apply(out.cmd);
        }
        Run {
            outputs,
            poses,
            end: robot.pose,
        }
    }

    fn lane(x0: f64, x1: f64, y: f64, n: usize, final_yaw: f64) -> Vec<Pose2> {
        (0..=n)
            .map(|i| {
                let x = x0 + (x1 - x0) * i as f64 / n as f64;
                Pose2::new(x, y, if i == n { final_yaw } else { 0.0 })
            })
            .collect()
    }

    #[test]
    fn straight_lane_at_cleaning_speed() {
        let path = lane(0.0, 4.0, 1.0, 80, 0.0);
        let run = drive(
            &path,
            Pose2::new(0.0, 1.0, 0.0),
            RppConfig::CLEANING_SPEED_MPS,
            None,
            2000,
        );
        let last = run.outputs.last().unwrap();
        assert_eq!(last.state, ControlState::GoalReached);
        assert!(run.end.distance(&path[80]) < 0.05, "{:?}", run.end);
        let max_ct = run
            .outputs
            .iter()
            .map(|o| o.cross_track_m)
            .fold(0.0, f64::max);
        assert!(max_ct < 1e-6, "cross-track {max_ct}");
        // Cruises at the lane speed in the middle and never faster.
        let mid = run
            .poses
            .iter()
            .zip(&run.outputs)
            .find(|(p, _)| p.x > 2.0)
            .unwrap()
            .1;
        assert!((mid.cmd.v_mps - 0.3).abs() < 1e-9, "{:?}", mid.cmd);
        assert!(run.outputs.iter().all(|o| o.cmd.v_mps <= 0.3 + 1e-12));
        // It slows down approaching the goal.
        let near = run
            .poses
            .iter()
            .zip(&run.outputs)
            .find(|(p, _)| p.x > 3.8)
            .unwrap()
            .1;
        assert!(near.cmd.v_mps < 0.15, "{:?}", near.cmd);
    }

    #[test]
    fn ninety_degree_corner() {
        let mut path = lane(0.0, 2.0, 0.0, 40, FRAC_PI_2);
        path.extend((1..=40).map(|i| Pose2::new(2.0, 0.05 * i as f64, FRAC_PI_2)));
        let run = drive(&path, Pose2::new(0.0, 0.0, 0.0), 0.5, None, 4000);
        assert_eq!(run.outputs.last().unwrap().state, ControlState::GoalReached);
        assert!(run.end.distance(&Pose2::new(2.0, 2.0, 0.0)) < 0.05);
        assert!(normalize_angle(run.end.yaw - FRAC_PI_2).abs() < 0.25);
        // Pure pursuit cuts the corner by well under the lookahead.
        let max_ct = run
            .outputs
            .iter()
            .map(|o| o.cross_track_m)
            .fold(0.0, f64::max);
        assert!(max_ct > 0.01 && max_ct < 0.2, "cross-track {max_ct}");
        // Curvature regulation slows it in the corner; limits hold throughout.
        let corner_v = run
            .poses
            .iter()
            .zip(&run.outputs)
            .filter(|(p, _)| p.distance(&Pose2::new(2.0, 0.0, 0.0)) < 0.3)
            .map(|(_, o)| o.cmd.v_mps)
            .fold(f64::INFINITY, f64::min);
        assert!(corner_v < 0.45, "corner speed {corner_v}");
        for o in &run.outputs {
            assert!(o.cmd.v_mps <= 0.7 && o.cmd.w_radps.abs() <= std::f64::consts::PI);
        }
        for w in run.outputs.windows(2) {
            let dv = w[1].cmd.v_mps - w[0].cmd.v_mps;
            assert!(dv <= 0.5 * 0.05 + 1e-9, "acceleration {dv}");
        }
    }

    #[test]
    fn a_lane_turns_its_corners_on_the_spot() {
        // Lane, 0.6 m link, next lane back: a boustrophedon turn at 0.3 m/s.
        let mut path = lane(0.0, 2.0, 0.0, 40, 0.0);
        path.extend((1..=12).map(|i| Pose2::new(2.0, 0.05 * i as f64, 0.0)));
        path.extend((1..=40).map(|i| Pose2::new(2.0 - 0.05 * i as f64, 0.6, 0.0)));
        if let Some(last) = path.last_mut() {
            last.yaw = std::f64::consts::PI;
        }
        let start = Pose2::new(0.0, 0.0, 0.0);
        let lane_run = drive_with(&path, start, 0.3, None, 6000, true);
        let plain = drive_with(&path, start, 0.3, None, 6000, false);
        let max_ct = |r: &Run| {
            r.poses
                .iter()
                .map(|p| cross_track_error_m(&path, p.x, p.y))
                .fold(0.0, f64::max)
        };
        assert_eq!(
            lane_run.outputs.last().unwrap().state,
            ControlState::GoalReached
        );
        assert!(lane_run.end.distance(&Pose2::new(0.0, 0.6, 0.0)) < 0.05);
        // Stopping at both corners keeps the robot on the lanes within a
        // couple of centimetres (the 5 cm corner tolerance); pure pursuit's
        // 0.6 m lookahead cuts the 0.6 m link by far more.
        let (ct_lane, ct_plain) = (max_ct(&lane_run), max_ct(&plain));
        assert!(ct_lane < 0.03, "lane cross-track {ct_lane}");
        assert!(ct_plain > 0.1, "plain pure pursuit cross-track {ct_plain}");
        let rms = (lane_run
            .poses
            .iter()
            .map(|p| cross_track_error_m(&path, p.x, p.y).powi(2))
            .sum::<f64>()
            / lane_run.poses.len() as f64)
            .sqrt();
        assert!(rms < 0.01, "lane cross-track RMS {rms}");
        // It turns in place at the corners.
        let turns = lane_run
            .outputs
            .iter()
            .filter(|o| o.state == ControlState::RotatingToPath)
            .count();
        assert!(turns > 10, "{turns} in-place steps");
    }

    #[test]
    fn lane_end_rotates_to_the_next_heading() {
        // A lane whose end pose faces the next lane (+y).
        let path = lane(0.0, 2.0, 0.0, 40, FRAC_PI_2);
        let run = drive(&path, Pose2::new(0.0, 0.0, 0.0), 0.3, None, 2000);
        let states: Vec<ControlState> = run.outputs.iter().map(|o| o.state).collect();
        let first_rot = states
            .iter()
            .position(|&s| s == ControlState::RotatingToGoal)
            .expect("rotates at the lane end");
        assert!(states[..first_rot]
            .iter()
            .all(|&s| s == ControlState::Following));
        // In place: no forward command while rotating, and at the lane's end.
        for (o, p) in run.outputs.iter().zip(&run.poses) {
            if o.state == ControlState::RotatingToGoal {
                assert_eq!(o.cmd.v_mps, 0.0);
                assert!(o.cmd.w_radps >= 0.0, "turns the short way");
                assert!((p.x - 2.0).abs() < 0.06 && p.y.abs() < 0.01, "{p:?}");
            }
        }
        assert_eq!(*states.last().unwrap(), ControlState::GoalReached);
        assert!(normalize_angle(run.end.yaw - FRAC_PI_2).abs() < 0.25);
    }

    #[test]
    fn a_goal_passed_a_lane_width_off_is_driven_back_to() {
        // A short path whose end the robot is already past, 0.3 m to the
        // side: that is not arriving (the next lane would start 0.3 m off
        // its line); the robot turns back and drives to the goal.
        let path = lane(0.0, 0.5, 0.0, 10, 0.0);
        let run = drive(&path, Pose2::new(0.6, 0.3, 0.0), 0.3, None, 2000);
        let states: Vec<ControlState> = run.outputs.iter().map(|o| o.state).collect();
        assert_ne!(states[0], ControlState::GoalReached);
        assert_eq!(*states.last().unwrap(), ControlState::GoalReached);
        let tol = RppConfig::default().past_end_tolerance_m;
        assert!(
            run.end.distance(&path[path.len() - 1]) < tol,
            "{:?}",
            run.end
        );
        // Just past the end and near it: arrived at once.
        let run = drive(&path, Pose2::new(0.52, 0.03, 0.0), 0.3, None, 10);
        assert_eq!(run.outputs[0].state, ControlState::GoalReached);
    }

    #[test]
    fn rotates_to_the_path_before_driving() {
        let path = lane(0.0, 2.0, 0.0, 40, 0.0);
        let run = drive(&path, Pose2::new(0.0, 0.0, 3.0), 0.3, None, 2000);
        assert_eq!(run.outputs[0].state, ControlState::RotatingToPath);
        assert_eq!(run.outputs[0].cmd.v_mps, 0.0);
        // Acceleration-limited: 3.2 rad/s² · 0.05 s.
        assert!((run.outputs[0].cmd.w_radps.abs() - 0.16).abs() < 1e-9);
        assert_eq!(run.outputs.last().unwrap().state, ControlState::GoalReached);
    }

    fn costmap_with_wall(wall_row: usize) -> Costmap {
        let mut g = OccupancyGrid::new(100, 40, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        for col in 0..100 {
            g.set(GridCell { col, row: wall_row }, CellState::Occupied);
        }
        Costmap::from_grid(&g, &crate::costmap::default_inflation()).unwrap()
    }

    #[test]
    fn slows_down_near_obstacles() {
        // Lane at y = 1.0 (cells of centre y 1.025); a wall 0.25 m away
        // (row 25, centre y 1.275): cost 252·e^(−10·(0.25 − 0.202)), read
        // back as d = 0.25 m.
        let path = lane(0.0, 4.5, 1.0, 90, 0.0);
        let cm = costmap_with_wall(25);
        let free = costmap_with_wall(39);
        let near = drive(&path, Pose2::new(0.0, 1.0, 0.0), 0.5, Some(&cm), 3000);
        let far = drive(&path, Pose2::new(0.0, 1.0, 0.0), 0.5, Some(&free), 3000);
        let cruise = |r: &Run| {
            r.poses
                .iter()
                .zip(&r.outputs)
                .find(|(p, _)| p.x > 2.5)
                .unwrap()
                .1
                .cmd
                .v_mps
        };
        assert!((cruise(&far) - 0.5).abs() < 1e-9);
        // 0.5 · 0.25 / 0.3 = 0.4167 (above the 0.25 m/s floor).
        assert!(
            (cruise(&near) - 0.5 * 0.25 / 0.3).abs() < 0.01,
            "{}",
            cruise(&near)
        );
    }

    #[test]
    fn stops_before_an_obstacle_on_the_path() {
        let mut g = OccupancyGrid::new(100, 40, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        for row in 0..40 {
            g.set(GridCell { col: 50, row }, CellState::Occupied);
        }
        let cm = Costmap::from_grid(&g, &crate::costmap::default_inflation()).unwrap();
        let path = lane(0.0, 4.5, 1.0, 90, 0.0);
        let run = drive(&path, Pose2::new(0.0, 1.0, 0.0), 0.5, Some(&cm), 600);
        let blocked = run
            .outputs
            .iter()
            .position(|o| o.state == ControlState::CollisionAhead)
            .expect("sees the wall ahead");
        // The robot's centre never entered an inscribed cell (wall at x 2.5..2.55).
        for p in &run.poses {
            assert!(cost_at(&cm, p.x, p.y).unwrap() < INSCRIBED, "{p:?}");
            assert!(p.x < 2.5 - 0.177 + 0.025, "{p:?}");
        }
        assert!(run.poses[blocked].x > 1.0);
    }

    #[test]
    fn cross_track_of_a_polyline() {
        let path = lane(0.0, 2.0, 0.0, 2, 0.0);
        assert!((cross_track_error_m(&path, 1.0, 0.3) - 0.3).abs() < 1e-12);
        assert!((cross_track_error_m(&path, -0.4, 0.3) - 0.5).abs() < 1e-12);
        let mut s = CrossTrackStats::default();
        s.add(0.3);
        s.add(0.4);
        s.add(f64::NAN);
        assert_eq!(s.count, 2);
        assert!((s.rmse_m() - (0.125f64).sqrt()).abs() < 1e-12);
        assert!((s.max_m - 0.4).abs() < 1e-12);
    }

    #[test]
    fn refuses_bad_input() {
        let mut c = RegulatedPurePursuit::new(RppConfig::default()).unwrap();
        assert_eq!(c.set_path(&[], 0.3), Err(NavError::EmptyPath));
        assert!(c.set_path(&[Pose2::new(f64::NAN, 0.0, 0.0)], 0.3).is_err());
        assert!(c.set_path(&[Pose2::IDENTITY], -1.0).is_err());
        let bad = RppConfig {
            lookahead_dist_m: 0.0,
            ..RppConfig::default()
        };
        assert!(RegulatedPurePursuit::new(bad).is_err());
        let out = c.step(&Pose2::IDENTITY, None);
        assert_eq!(out.state, ControlState::Idle);
    }
}
