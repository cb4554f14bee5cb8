//! sweeper-sim: a simulated Kobuki + Kinect robot in 2D worlds, so every
//! stage of sweeper can be tested without hardware.
//!
//! - [`world`]: ground-truth worlds (a grid with obstacle heights per cell),
//!   from any map file or built in ([`worlds`]: the thesis's conference room,
//!   random indoor worlds).
//! - [`kinematics`], [`kobuki`]: differential drive (thesis eqs. 3.11–3.14)
//!   with the Kobuki's parameters and exact arc integration.
//! - [`noise`]: odometry, depth and lidar noise, presets, and the mapping of
//!   Thrun's α1…α4 to GMapping's srr/srt/str/stt.
//! - [`kinect`], [`lidar`]: the sensors; the Kinect renders a depth image and
//!   converts it with sweeper-sense's depth-to-scan, exactly as on the robot.
//!   Both cast their rays with one portable grid walk (a private module), and
//!   the Kinect draws its noise per pixel from a stream keyed by (seed, frame,
//!   pixel): a reference simulator, readable first and fast enough for
//!   testing (a conference-room lap costs well under 1/100 of its simulated
//!   time, `cargo bench -p sweeper-sim`).
//! - [`simulator`]: [`Simulator::step`] (command, dt) → [`Observation`], the
//!   loop a controller drives; the bumper stops the robot on contact.
//! - [`route`], [`follower`]: scripted waypoints and "around the room once",
//!   followed by a pure-pursuit controller.
//! - [`record`]: a whole run as a [`sweeper_log::Recording`] plus the true
//!   trajectory (TUM format).

#![forbid(unsafe_code)]

mod depth_sampler;
pub mod follower;
pub mod kinect;
pub mod kinematics;
pub mod kobuki;
pub mod lidar;
pub mod noise;
mod raycast;
pub mod record;
pub mod route;
pub mod simulator;
pub mod world;
pub mod worlds;

pub use kobuki::RobotParams;
pub use noise::NoiseConfig;
pub use simulator::{Command, Observation, SensorConfig, SimConfig, SimError, Simulator};
pub use world::{Extent, World, WorldError};
