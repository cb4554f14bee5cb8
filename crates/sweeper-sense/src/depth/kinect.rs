//! The Microsoft Kinect v1 depth camera as the thesis describes it (table 3.1).

use super::camera::CameraIntrinsics;
use super::convert::{DepthToScanConfig, ScanRows};

/// Kinect v1 figures from the thesis, table 3.1.
///
/// The intrinsics are the ideal pinhole of that field of view,
/// fx = (w/2)/tan(57°/2), fy = (h/2)/tan(43°/2), principal point at the image
/// centre ((w − 1)/2, (h − 1)/2): at 640×480 fx ≈ 589.4 px, fy ≈ 609.3 px.
/// (A calibrated Kinect has fx ≈ 580–585 and its own principal point; load
/// its camera_info YAML when you have one.)
#[derive(Debug, Clone, Copy)]
pub struct KinectV1;

/// The two depth resolutions of the Kinect v1, both at 30 frames per second.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KinectResolution {
    /// 640×480 (VGA).
    Vga,
    /// 320×240 (QVGA).
    Qvga,
}

impl KinectResolution {
    /// (width, height) in pixels.
    pub fn size(self) -> (u32, u32) {
        match self {
            KinectResolution::Vga => (640, 480),
            KinectResolution::Qvga => (320, 240),
        }
    }
}

impl KinectV1 {
    /// Horizontal field of view, degrees (thesis table 3.1).
    pub const HORIZONTAL_FOV_DEG: f64 = 57.0;
    /// Vertical field of view, degrees (thesis table 3.1).
    pub const VERTICAL_FOV_DEG: f64 = 43.0;
    /// Nearest usable depth, metres (thesis table 3.1).
    pub const RANGE_MIN_M: f64 = 0.8;
    /// Farthest usable depth, metres (thesis table 3.1).
    pub const RANGE_MAX_M: f64 = 6.0;
    /// Frame rate, frames per second (thesis table 3.1).
    pub const FRAME_RATE_HZ: f64 = 30.0;
    /// Raw 16-bit depth units per metre of the OpenNI driver (millimetres).
    pub const DEPTH_UNITS_PER_M: f64 = 1000.0;

    /// Ideal intrinsics at `resolution` from the field of view.
    pub fn intrinsics(resolution: KinectResolution) -> CameraIntrinsics {
        let (w, h) = resolution.size();
        let fx = w as f64 / 2.0 / (Self::HORIZONTAL_FOV_DEG.to_radians() / 2.0).tan();
        let fy = h as f64 / 2.0 / (Self::VERTICAL_FOV_DEG.to_radians() / 2.0).tan();
        CameraIntrinsics {
            width: w,
            height: h,
            fx,
            fy,
            cx: (w as f64 - 1.0) / 2.0,
            cy: (h as f64 - 1.0) / 2.0,
        }
    }

    /// Scan settings for the Kinect: its 0.8–6.0 m range, one beam per
    /// column and depthimage_to_laserscan's own row choice
    /// ([`ScanRows::Ros`], the converter's default): with this preset's
    /// cy = 239.5 (the image's middle, between rows 239 and 240) that is
    /// row (int)(239.5 − 0) = 239, the row a TurtleBot running the package
    /// scans. The simulator's recorded scans use this preset.
    pub fn scan_config() -> DepthToScanConfig {
        DepthToScanConfig {
            range_min_m: Self::RANGE_MIN_M,
            range_max_m: Self::RANGE_MAX_M,
            rows: ScanRows::Ros { scan_height: 1 },
            beams: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_matches_table_3_1() {
        for res in [KinectResolution::Vga, KinectResolution::Qvga] {
            let k = KinectV1::intrinsics(res);
            k.validate().unwrap();
            assert!((k.horizontal_fov_rad().to_degrees() - 57.0).abs() < 1e-9);
            assert!((k.vertical_fov_rad().to_degrees() - 43.0).abs() < 1e-9);
        }
        let k = KinectV1::intrinsics(KinectResolution::Vga);
        assert!((k.fx - 589.37).abs() < 0.01, "{}", k.fx);
        assert!((k.fy - 609.28).abs() < 0.01, "{}", k.fy);
        let q = KinectV1::intrinsics(KinectResolution::Qvga);
        assert!((q.fx * 2.0 - k.fx).abs() < 1e-9);
        assert_eq!(KinectV1::scan_config().range_max_m, 6.0);
        // depthimage_to_laserscan's row: (int)(cy − 1/2) with 1/2 = 0.
        let conv = crate::depth::DepthToScan::new(&k, &KinectV1::scan_config()).unwrap();
        assert_eq!(conv.rows(), 239..240);
    }
}
