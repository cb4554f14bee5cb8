//! Localisation on the saved map: Monte Carlo localisation as ROS amcl.
//!
//! [`Amcl`] combines the odometry motion model ([`motion_model`]) and the
//! likelihood-field sensor model ([`likelihood_field`]) in a KLD-sampling
//! particle filter; it works with any [`sweeper_sense::LaserScan`] — the
//! Kinect's 57° pseudo-scan or a 360° lidar.

mod amcl;
pub mod likelihood_field;
pub mod motion_model;

pub use amcl::{kld_limit, Amcl, AmclConfig, Particle, PoseEstimate};
pub use likelihood_field::{BeamCombination, LikelihoodField, LikelihoodFieldConfig};
pub use motion_model::{OdometryIncrement, OdometryMotionConfig};
