//! The mission: wires the robot's software (SLAM, coverage and path
//! planning) to the simulated world and scores what it did against the
//! world's truth.
//!
//! - [`demo`]: the demo mission — one mapping lap recorded in the
//!   simulator, SLAM on it, the thesis's A* leg, obstacles hidden in the
//!   true world, the cleaning run and the way back — with its report and
//!   pictures.
//! - [`clean`]: the cleaning run — the robot's navigator executes the
//!   coverage plan in the simulator, lane by lane, and is scored on the
//!   true floor it cleaned.
//! - [`recording`]: the demo as a ROS 2 recording (`demo.mcap`), the map
//!   kept as it grows.
//! - [`eval`]: evaluation against a true world, used by commands and tests:
//!   map agreement cell by cell, trajectory RMSE, path samples that collide.
//!
//! The robot's software sees only what a real robot would (odometry, scans,
//! its own map); only this crate looks at the truth, to score.

#![forbid(unsafe_code)]

pub mod clean;
pub mod demo;
pub mod error;
pub mod eval;
pub mod recording;

pub use error::MissionError;
