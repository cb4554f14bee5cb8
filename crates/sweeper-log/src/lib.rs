//! sweeper-log: what robots record, read and written as one stream of
//! time-stamped frames (odometry pose, optional laser scan, optional true pose).
//!
//! Readers turn a recording into a [`Recording`]; SLAM, the simulator and the
//! evaluation tools only ever see that type. Formats: CARMEN logs
//! ([`carmen`]), plain or gzip-compressed; trajectories as TUM text ([`tum`]).

#![forbid(unsafe_code)]

pub mod carmen;
mod recording;
pub mod tum;

pub use recording::{Frame, LogError, LogWarning, Recording};
