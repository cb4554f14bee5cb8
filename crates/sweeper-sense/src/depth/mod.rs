//! Depth camera → laser scan: the pinhole camera model, depth images and
//! the conversion the thesis uses (section 3.1.3, the ROS
//! depthimage_to_laserscan behaviour). See [`convert`] for the geometry.
//!
//! ```
//! use sweeper_sense::depth::{depth_to_scan, DepthImage, KinectResolution, KinectV1};
//!
//! // A Kinect looking at a flat wall 2 m ahead.
//! let camera = KinectV1::intrinsics(KinectResolution::Vga);
//! let image = DepthImage::filled(640, 480, 2.0);
//! let scan = depth_to_scan(&image, &camera, &KinectV1::scan_config()).unwrap();
//! assert_eq!(scan.ranges.len(), 640);
//! // Straight ahead the range is the depth; at the edges it is longer.
//! let mid = scan.ranges[320];
//! assert!((mid - 2.0).abs() < 1e-3);
//! assert!(scan.ranges.iter().filter(|r| r.is_finite()).all(|&r| r >= 2.0 && r < 2.3));
//! ```

pub mod camera;
pub mod convert;
pub mod depth_image;
pub mod depth_image_mm;
pub mod error;
pub mod file;
pub mod kinect;

pub use camera::CameraIntrinsics;
pub use convert::{depth_to_scan, DepthToScan, DepthToScanConfig, ScanRows};
pub use depth_image::DepthImage;
pub use depth_image_mm::{mm_to_m, DepthImageMm};
pub use error::DepthError;
pub use file::{read_depth_file, DepthFileFormat};
pub use kinect::{KinectResolution, KinectV1};
