//! sweeper-nav: the robot's own software.
//!
//! It sees only what a real robot sees — odometry, range scans
//! ([`sweeper_sense::LaserScan`]: the Kinect's 57° pseudo-scan or a lidar),
//! the bumper and the saved map ([`sweeper_map::OccupancyGrid`]) — never the
//! simulator's world or true pose, so the same code drives a real Kobuki.
//!
//! - [`controller`]: Regulated Pure Pursuit as Nav2 ships it, within the
//!   Kobuki's limits, with the cross-track error measured.
//! - [`costmap`]: the global costmap (saved map + obstacles seen since,
//!   inflated) and the rolling local costmap (3 m × 3 m), as costmap_2d.
//! - [`localization`]: Monte Carlo localisation as ROS amcl (likelihood
//!   field, KLD-sampling, odometry motion model).
//! - [`navigator`]: goals to velocity commands — A*/JPS plans on the global
//!   costmap, re-planning, bumper handling, recoveries, a status per goal.
//!
//! A mission loop drives it at 20 Hz:
//!
//! ```ignore
//! let mut nav = Navigator::new(&saved_map, NavigatorConfig::default(), start, odom)?;
//! nav.navigate_to(goal, 0.5)?;                 // or nav.follow_path(&lane, 0.3)?
//! while !nav.status().is_final() {
//!     let cmd = nav.step(t, &odom, scan.as_ref(), bumper);  // -> VelocityCommand
//!     // send cmd to the base, read odometry, scan and bumper, t += 0.05
//! }
//! ```
//!
//! Every algorithm takes one `Config` struct whose defaults say where they
//! come from; errors are [`NavError`].

#![forbid(unsafe_code)]

pub mod command;
pub mod controller;
pub mod costmap;
pub mod error;
pub mod localization;
pub mod navigator;

pub use command::{VelocityCommand, VelocityLimits};
pub use controller::{
    cross_track_error_m, ControlOutput, ControlState, CrossTrackStats, RegulatedPurePursuit,
    RppConfig,
};
pub use costmap::{GlobalCostmap, GlobalCostmapConfig, LocalCostmap, LocalCostmapConfig};
pub use error::NavError;
pub use localization::{Amcl, AmclConfig, PoseEstimate};
pub use navigator::{NavStatus, Navigator, NavigatorConfig, StopReason};
