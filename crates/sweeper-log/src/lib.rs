//! sweeper-log: what robots record, read and written as one stream of
//! time-stamped frames (odometry pose, optional laser scan, optional true pose).
//!
//! Readers turn a recording into a [`Recording`]; SLAM, the simulator and the
//! evaluation tools only ever see that type. [`read_log`] takes any kind:
//! CARMEN logs ([`carmen`], plain or gzip-compressed), ROS 1 bags ([`bag`]),
//! MCAP files with ROS 2 messages ([`mcap_file`]) and rosbag2 folders, with
//! odometry interpolated to each scan ([`read`]). [`write::RosWriter`] writes
//! bags and MCAP files that ROS tools and Foxglove open; [`info`] lists what a
//! recording holds. Trajectories are TUM text ([`tum`]). Message layouts are in
//! [`msg`] over the two byte encodings of [`wire`] (ROS 1, CDR).
#![forbid(unsafe_code)]

pub mod bag;
pub mod carmen;
pub mod info;
pub mod mcap_file;
pub mod msg;
mod output;
pub mod read;
mod recording;
pub mod source;
pub mod tum;
pub mod wire;
pub mod write;

pub use read::{read_log, ReadConfig, ReadSummary, Topics};
pub use recording::{Frame, LogError, LogWarning, Recording};
pub use source::Format;
