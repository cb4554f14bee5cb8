//! sweeper-slam: mapping with a Rao-Blackwellized particle filter.
//!
//! GMapping's design (Grisetti, Stachniss, Burgard 2007) — particles with
//! their own maps, a scan-matched proposal, adaptive resampling — with maps
//! shared copy-on-write between particles ([`tiled_map`]), a matcher refined by
//! Gauss–Newton ([`matcher`]), and a pose for every input scan; in front of
//! it scan-matched odometry ([`scan_odometry`]), behind it a loop-closing
//! pose graph ([`loop_closure`], [`pose_graph`]). [`online::OnlineSlam`]
//! runs all three incrementally on odometry and scans pushed in time order,
//! so a log file, a bag and a live robot feed the same code. [`relations`] is the accuracy metric of
//! Kümmerle et al. 2009 that the SLAM field scores itself with.

pub mod config;
pub mod driver;
pub mod error;
pub mod filter;
pub mod final_map;
pub mod loop_closure;
pub mod matcher;
pub mod motion;
pub mod online;
pub mod params;
pub mod pose_graph;
pub mod relations;
pub mod resample;
pub mod scan_geometry;
pub mod scan_matching;
pub mod scan_odometry;
#[cfg(test)]
pub(crate) mod test_world;
pub mod tiled_map;
pub mod trajectory;

pub use config::SlamConfig;
pub use error::SlamError;
pub use filter::{ParticleFilter, SlamFrame, SlamStats, StepInfo};
pub use online::{MapSnapshot, OnlineSlam, SlamResult};
pub use relations::{evaluate, read_relations, Relation, RelationReport};
pub use scan_geometry::ScanGeometry;
pub use trajectory::{TimedPose, Trajectory};
