//! Localisation on the saved map: Monte Carlo localisation as ROS amcl.
//!
//! [`Amcl`] combines the odometry motion model ([`motion_model`]) and the
//! likelihood-field sensor model ([`likelihood_field`]) in a KLD-sampling
//! particle filter; it works with any [`sweeper_sense::LaserScan`] — the
//! Kinect's 57° pseudo-scan or a 360° lidar. Each update's estimate is
//! refined against the map ([`scan_to_map`]).

mod amcl;
pub mod likelihood_field;
pub mod motion_model;
pub mod scan_to_map;

pub use amcl::{kld_limit, Amcl, AmclConfig, Particle, PoseEstimate};
pub use likelihood_field::{BeamCombination, LikelihoodField, LikelihoodFieldConfig};
pub use motion_model::{OdometryIncrement, OdometryMotionConfig};
pub use scan_to_map::{Refinement, ScanToMap, ScanToMapConfig};
