//! sweeper-sense: what the robot's range sensors give.
//!
//! [`LaserScan`] is the plain scan type every later stage uses (the fields of
//! ROS `sensor_msgs/LaserScan`). [`depth`] holds the depth camera's pinhole
//! model, depth images and the depth-image-to-scan conversion the thesis
//! feeds its SLAM with (section 3.1.3), with the Kinect v1 preset.
//! [`RangeNoise`] reads from a sensor's scans how its range noise grows with
//! range (flat for a laser, with the square of the range for a Kinect).

// The only unsafe code: calling the AVX2 builds of two plain-Rust loops
// after checking the CPU has AVX2 (depth -> scan column minima, u16 depth
// scaling); every such block carries a SAFETY comment.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod depth;
pub mod range_noise;
pub mod scan;

pub use range_noise::RangeNoise;
pub use scan::LaserScan;
