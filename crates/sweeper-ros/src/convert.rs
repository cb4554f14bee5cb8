//! Conversion between the generated ROS messages and sweeper's plain data
//! types: stamps in seconds, [`LaserScan`], [`OccupancyGrid`], [`Pose2`]
//! (a pose in the plane: rotation about z only, REP 103).

use std::collections::HashMap;

use roslibrust::codegen::integral_types::Time;
use sweeper_map::{CellState, OccupancyGrid, Pose2};
use sweeper_sense::depth::{CameraIntrinsics, DepthImage, DepthImageMm};
use sweeper_sense::LaserScan;

use crate::msgs::{geometry_msgs, nav_msgs, sensor_msgs, std_msgs};

/// A ROS time in seconds, rounded as sweeper's recording readers round
/// it (so a message live and the same message in a bag carry one stamp).
pub fn stamp_s(t: &Time) -> f64 {
    sweeper_log::msg::Stamp {
        sec: i64::from(t.secs),
        nsec: t.nsecs.max(0) as u32,
    }
    .secs()
}

/// Seconds as a ROS time (rounded to the nanosecond; negative and
/// out-of-range times clamp, as a ROS time cannot hold them).
pub fn time(t_s: f64) -> Time {
    let ns = (t_s.max(0.0) * 1e9).round().min(i32::MAX as f64 * 1e9) as i64;
    Time {
        secs: (ns / 1_000_000_000) as i32,
        nsecs: (ns % 1_000_000_000) as i32,
    }
}

pub fn header(frame_id: &str, t_s: f64) -> std_msgs::Header {
    std_msgs::Header {
        seq: 0,
        stamp: time(t_s),
        frame_id: frame_id.to_string(),
    }
}

/// Heading about z of a quaternion (x, y, z, w).
pub fn yaw_of(q: &geometry_msgs::Quaternion) -> f64 {
    sweeper_log::msg::quaternion_yaw([q.x, q.y, q.z, q.w])
}

fn quaternion(yaw: f64) -> geometry_msgs::Quaternion {
    let (s, c) = (yaw / 2.0).sin_cos();
    geometry_msgs::Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

pub fn pose_msg(p: &Pose2) -> geometry_msgs::Pose {
    geometry_msgs::Pose {
        position: geometry_msgs::Point {
            x: p.x,
            y: p.y,
            z: 0.0,
        },
        orientation: quaternion(p.yaw),
    }
}

pub fn pose_of(p: &geometry_msgs::Pose) -> Pose2 {
    Pose2::new(p.position.x, p.position.y, yaw_of(&p.orientation))
}

pub fn transform_of(t: &geometry_msgs::Transform) -> Pose2 {
    Pose2::new(t.translation.x, t.translation.y, yaw_of(&t.rotation))
}

/// `child`'s pose `p` in `parent` as a stamped transform.
pub fn transform_stamped(
    parent: &str,
    child: &str,
    t_s: f64,
    p: &Pose2,
) -> geometry_msgs::TransformStamped {
    geometry_msgs::TransformStamped {
        header: header(parent, t_s),
        child_frame_id: child.to_string(),
        transform: geometry_msgs::Transform {
            translation: geometry_msgs::Vector3 {
                x: p.x,
                y: p.y,
                z: 0.0,
            },
            rotation: quaternion(p.yaw),
        },
    }
}

/// A `sensor_msgs/LaserScan` as sweeper's scan, its float32 fields read
/// as sweeper's bag reader reads them (angles as the p·π/q they round,
/// range limits as the shortest decimal; `angle_max` from the beam count),
/// so a scan live and the same scan in a bag are one scan. Ranges as sent;
/// beams outside [range_min, range_max) count as no return downstream.
pub fn scan_of(m: &sensor_msgs::LaserScan, angles: &mut HashMap<u32, f64>) -> LaserScan {
    use sweeper_log::read::{angle_from_f32, decimal_from_f32};
    let angle_min = angle_from_f32(m.angle_min, angles);
    let inc = angle_from_f32(m.angle_increment, angles);
    LaserScan {
        angle_min,
        angle_max: angle_min + inc * m.ranges.len().saturating_sub(1) as f64,
        angle_increment: inc,
        range_min: decimal_from_f32(m.range_min),
        range_max: decimal_from_f32(m.range_max),
        ranges: m.ranges.clone(),
    }
}

/// Sweeper's scan as a `sensor_msgs/LaserScan` in `frame_id`.
pub fn scan_msg(
    s: &LaserScan,
    frame_id: &str,
    t_s: f64,
    scan_time_s: f32,
) -> sensor_msgs::LaserScan {
    sensor_msgs::LaserScan {
        header: header(frame_id, t_s),
        angle_min: s.angle_min as f32,
        angle_max: s.angle_max as f32,
        angle_increment: s.angle_increment as f32,
        time_increment: 0.0,
        scan_time: scan_time_s,
        range_min: s.range_min as f32,
        range_max: s.range_max as f32,
        ranges: s.ranges.clone(),
        intensities: Vec::new(),
    }
}

/// The map as map_server and slam_gmapping publish it: row-major from the
/// origin, 0 free, 100 occupied, -1 unknown.
pub fn grid_msg(g: &OccupancyGrid, frame_id: &str, t_s: f64) -> nav_msgs::OccupancyGrid {
    nav_msgs::OccupancyGrid {
        header: header(frame_id, t_s),
        info: map_info(g, t_s),
        data: g
            .cells()
            .iter()
            .map(|&c| sweeper_log::msg::occupancy_value(c))
            .collect(),
    }
}

/// `nav_msgs/MapMetaData` of a map.
pub fn map_info(g: &OccupancyGrid, t_s: f64) -> nav_msgs::MapMetaData {
    nav_msgs::MapMetaData {
        map_load_time: time(t_s),
        resolution: g.resolution_m() as f32,
        width: g.width() as u32,
        height: g.height() as u32,
        origin: pose_msg(&g.origin()),
    }
}

/// A received map as sweeper's grid: values ≥ `occupied_min` occupied,
/// 0 ≤ v < `occupied_min` free, negative unknown (as map_server's trinary
/// reading; `occupied_min` 65 is its `occupied_thresh` 0.65 in percent).
/// The float32 resolution is read as the shortest decimal it rounds (0.05,
/// not 0.0500000007), as the map's YAML states it, so a map received and
/// the same map loaded from its file have one geometry.
pub fn grid_of(m: &nav_msgs::OccupancyGrid, occupied_min: i8) -> Result<OccupancyGrid, String> {
    let cells = m
        .data
        .iter()
        .map(|&v| {
            if v < 0 {
                CellState::Unknown
            } else if v >= occupied_min {
                CellState::Occupied
            } else {
                CellState::Free
            }
        })
        .collect();
    OccupancyGrid::from_cells(
        m.info.width as usize,
        m.info.height as usize,
        sweeper_log::read::decimal_from_f32(m.info.resolution),
        pose_of(&m.info.origin),
        cells,
    )
    .map_err(|e| format!("map {}x{}: {e}", m.info.width, m.info.height))
}

/// Poses in `frame_id` as a `nav_msgs/Path`, each stamped `t_s`.
pub fn path_msg(poses: &[Pose2], frame_id: &str, t_s: f64) -> nav_msgs::Path {
    nav_msgs::Path {
        header: header(frame_id, t_s),
        poses: poses
            .iter()
            .map(|p| geometry_msgs::PoseStamped {
                header: header(frame_id, t_s),
                pose: pose_msg(p),
            })
            .collect(),
    }
}

/// A depth image as received: ROS `16UC1` millimetres or `32FC1` metres,
/// the two encodings depthimage_to_laserscan converts.
#[derive(Debug, Clone, PartialEq)]
pub enum DepthFrame {
    Millimetres(DepthImageMm),
    Metres(DepthImage),
}

/// A `sensor_msgs/Image` as a depth frame: the row stride (`step`) and
/// byte order (`is_bigendian`) honoured; any other encoding, or data
/// shorter than `step · height`, is refused with the reason.
pub fn depth_frame_of(m: &sensor_msgs::Image) -> Result<DepthFrame, String> {
    let bytes_per_px = match m.encoding.as_str() {
        "16UC1" => 2,
        "32FC1" => 4,
        e => {
            return Err(format!(
                "depth image encoding {e:?} is not supported (16UC1 millimetres or 32FC1 metres)"
            ))
        }
    };
    let (w, h, step) = (m.width as usize, m.height as usize, m.step as usize);
    if w == 0 || h == 0 {
        return Err(format!("depth image is {w}x{h}"));
    }
    if step < w * bytes_per_px || m.data.len() < step * h {
        return Err(format!(
            "depth image {w}x{h} {}: step {step} and {} data bytes are too short",
            m.encoding,
            m.data.len()
        ));
    }
    let big = m.is_bigendian != 0;
    let rows = (0..h).map(|r| &m.data[r * step..r * step + w * bytes_per_px]);
    let bad = |e: sweeper_sense::depth::DepthError| e.to_string();
    if bytes_per_px == 2 {
        let mut px = Vec::with_capacity(w * h);
        for row in rows {
            px.extend(row.chunks_exact(2).map(|b| {
                let b = [b[0], b[1]];
                if big {
                    u16::from_be_bytes(b)
                } else {
                    u16::from_le_bytes(b)
                }
            }));
        }
        Ok(DepthFrame::Millimetres(
            DepthImageMm::new(m.width, m.height, px).map_err(bad)?,
        ))
    } else {
        let mut px = Vec::with_capacity(w * h);
        for row in rows {
            px.extend(row.chunks_exact(4).map(|b| {
                let b = [b[0], b[1], b[2], b[3]];
                if big {
                    f32::from_be_bytes(b)
                } else {
                    f32::from_le_bytes(b)
                }
            }));
        }
        Ok(DepthFrame::Metres(
            DepthImage::new(m.width, m.height, px).map_err(bad)?,
        ))
    }
}

/// The pinhole intrinsics of a `sensor_msgs/CameraInfo`, read as
/// image_geometry's PinholeCameraModel reads them for
/// depthimage_to_laserscan: fx, fy, cx, cy from the projection matrix P
/// (the rectified image's), or from K when P is unset (all zero, an
/// uncalibrated camera). Distortion is ignored, as in
/// [`sweeper_sense::depth::camera`].
pub fn camera_of(m: &sensor_msgs::CameraInfo) -> Result<CameraIntrinsics, String> {
    let p = &m.P;
    let (fx, fy, cx, cy) = if p[0] != 0.0 && p[5] != 0.0 {
        (p[0], p[5], p[2], p[6])
    } else {
        (m.K[0], m.K[4], m.K[2], m.K[5])
    };
    CameraIntrinsics::new(m.width, m.height, fx, fy, cx, cy).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_round_trip_to_the_nanosecond() {
        for t in [0.0, 1.5, 1_700_000_000.125, 12.5] {
            assert!((stamp_s(&time(t)) - t).abs() < 1e-6 * t.max(1.0), "{t}");
        }
        assert_eq!(
            time(2.25),
            Time {
                secs: 2,
                nsecs: 250_000_000
            }
        );
    }

    #[test]
    fn poses_and_grids_survive_the_messages() {
        let p = Pose2::new(1.0, -2.0, 3.0);
        let q = pose_of(&pose_msg(&p));
        assert!((q.x - p.x).abs() < 1e-12 && (q.yaw - p.yaw).abs() < 1e-12);
        let cells = vec![
            CellState::Free,
            CellState::Occupied,
            CellState::Unknown,
            CellState::Free,
        ];
        let g = OccupancyGrid::from_cells(2, 2, 0.05, Pose2::new(-1.0, 2.0, 0.0), cells).unwrap();
        let m = grid_msg(&g, "map", 3.0);
        assert_eq!(m.data, vec![0, 100, -1, 0]);
        let back = grid_of(&m, 65).unwrap();
        assert_eq!(back.cells(), g.cells());
        assert_eq!(back.origin(), g.origin());
    }

    fn image(
        encoding: &str,
        w: u32,
        h: u32,
        step: u32,
        big: bool,
        data: Vec<u8>,
    ) -> sensor_msgs::Image {
        sensor_msgs::Image {
            header: header("camera_depth_optical_frame", 1.0),
            height: h,
            width: w,
            encoding: encoding.into(),
            is_bigendian: u8::from(big),
            step,
            data,
        }
    }

    #[test]
    fn depth_images_honour_stride_and_byte_order() {
        // 2x2 millimetres, rows padded to 6 bytes, little and big endian.
        let le = image(
            "16UC1",
            2,
            2,
            6,
            false,
            vec![1, 0, 2, 0, 9, 9, 3, 0, 0, 1, 9, 9],
        );
        assert_eq!(
            depth_frame_of(&le).unwrap(),
            DepthFrame::Millimetres(DepthImageMm::new(2, 2, vec![1, 2, 3, 256]).unwrap())
        );
        let be = image("16UC1", 2, 1, 4, true, vec![0, 1, 1, 0]);
        assert_eq!(
            depth_frame_of(&be).unwrap(),
            DepthFrame::Millimetres(DepthImageMm::new(2, 1, vec![1, 256]).unwrap())
        );
        let mut f = Vec::new();
        f.extend_from_slice(&1.5f32.to_le_bytes());
        f.extend_from_slice(&f32::NAN.to_le_bytes());
        let DepthFrame::Metres(m) = depth_frame_of(&image("32FC1", 2, 1, 8, false, f)).unwrap()
        else {
            panic!("32FC1 is metres")
        };
        assert_eq!(m.data()[0], 1.5);
        assert!(m.data()[1].is_nan());
        for (bad, why) in [
            (image("rgb8", 1, 1, 3, false, vec![0; 3]), "rgb8"),
            (image("16UC1", 2, 2, 4, false, vec![0; 7]), "too short"),
            (image("16UC1", 2, 1, 3, false, vec![0; 4]), "too short"),
        ] {
            let e = depth_frame_of(&bad).unwrap_err();
            assert!(e.contains(why), "{e}");
        }
    }

    #[test]
    fn camera_info_reads_p_then_k() {
        let mut info = sensor_msgs::CameraInfo {
            header: header("camera", 0.0),
            height: 480,
            width: 640,
            distortion_model: "plumb_bob".into(),
            D: vec![0.0; 5],
            K: [520.0, 0.0, 325.0, 0.0, 521.0, 249.0, 0.0, 0.0, 1.0],
            R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            P: [0.0; 12],
            binning_x: 0,
            binning_y: 0,
            roi: Default::default(),
        };
        let k = camera_of(&info).unwrap();
        assert_eq!((k.fx, k.fy, k.cx, k.cy), (520.0, 521.0, 325.0, 249.0));
        info.P = [
            500.0, 0.0, 320.0, 0.0, 0.0, 501.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        ];
        let p = camera_of(&info).unwrap();
        assert_eq!((p.fx, p.fy, p.cx, p.cy), (500.0, 501.0, 320.0, 240.0));
        info.K = [0.0; 9];
        info.P = [0.0; 12];
        assert!(camera_of(&info).is_err());
    }

    #[test]
    fn a_received_maps_resolution_is_its_decimal() {
        let g =
            OccupancyGrid::from_cells(1, 1, 0.05, Pose2::new(0.0, 0.0, 0.0), vec![CellState::Free])
                .unwrap();
        let m = grid_msg(&g, "map", 0.0);
        assert_ne!(f64::from(m.info.resolution), 0.05);
        assert_eq!(grid_of(&m, 100).unwrap().resolution_m(), 0.05);
    }
}
