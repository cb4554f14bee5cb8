//! Writing ROS recordings: one typed writer over both containers — a ROS 1
//! bag ([`crate::bag`], ROS 1 serialization) or an MCAP file
//! ([`crate::mcap_file`], ROS 2 CDR with `ros2msg` schemas) — chosen by the
//! output's extension. Messages go on the conventional topics with their
//! true stamps: `/scan`, `/odom`, `/tf` (map → odom → base_link), `/tf_static`
//! (base_link → laser), `/map`, `/plan`, `/coverage_plan`, `/trajectory`, and
//! the Kinect's `/camera/depth/image_raw` + `/camera/depth/camera_info`.
//!
//! The file appears under its name only when [`RosWriter::finish`] succeeds.
//!
//! ```no_run
//! use sweeper_log::write::RosWriter;
//! use sweeper_map::Pose2;
//! let mut w = RosWriter::create(std::path::Path::new("run.mcap")).unwrap();
//! w.tf(12.5, &[("map", "odom", Pose2::IDENTITY), ("odom", "base_link", Pose2::new(1.0, 0.0, 0.0))]).unwrap();
//! w.finish().unwrap();
//! ```

use crate::bag::BagWriter;
use crate::mcap_file::McapWriter;
use crate::msg::{
    encode_tf, CameraInfoMsg, Header, ImageMsg, LaserScanMsg, MsgKind, OccupancyGridMsg,
    OdometryMsg, PathMsg, PoseMsg, Stamp, TransformMsg,
};
use crate::output::AtomicFile;
use crate::recording::{LogError, Recording};
use crate::source::Format;
use crate::wire::WireWriter;
use std::path::{Path, PathBuf};
use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_sense::depth::{CameraIntrinsics, DepthImageMm};
use sweeper_sense::LaserScan;

// One sink per writer: the size difference of the variants costs nothing.
#[allow(clippy::large_enum_variant)]
enum Sink {
    Bag(Box<BagWriter<AtomicFile>>),
    Mcap(Box<McapWriter<AtomicFile>>),
}

/// Frame names of the output (REP 105).
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    pub map: String,
    pub odom: String,
    pub base: String,
    pub laser: String,
    pub camera: String,
}

impl Default for Frames {
    fn default() -> Self {
        Frames {
            map: "map".into(),
            odom: "odom".into(),
            base: "base_link".into(),
            laser: "laser".into(),
            camera: "camera_depth_frame".into(),
        }
    }
}

/// A ROS recording being written.
pub struct RosWriter {
    sink: Sink,
    path: PathBuf,
    pub frames: Frames,
    seq: u32,
    /// For a rosbag2 folder: what its metadata.yaml lists.
    rosbag2: Option<Rosbag2Meta>,
}

/// What a rosbag2 folder's `metadata.yaml` says about its one MCAP file.
struct Rosbag2Meta {
    dir: PathBuf,
    file_name: String,
    /// (topic, type, messages), in order of first message.
    topics: Vec<(String, MsgKind, u64)>,
    first_ns: u64,
    last_ns: u64,
}

impl Rosbag2Meta {
    fn count(&mut self, topic: &str, kind: MsgKind, ns: u64) {
        match self.topics.iter_mut().find(|t| t.0 == topic) {
            Some(t) => t.2 += 1,
            None => self.topics.push((topic.to_string(), kind, 1)),
        }
        self.first_ns = self.first_ns.min(ns);
        self.last_ns = self.last_ns.max(ns);
    }

    /// `metadata.yaml` as rosbag2 (Humble, version 5) writes it.
    fn yaml(&self) -> String {
        let total: u64 = self.topics.iter().map(|t| t.2).sum();
        let (start, dur) = if total == 0 {
            (0, 0)
        } else {
            (self.first_ns, self.last_ns - self.first_ns)
        };
        let mut y = format!(
            "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  duration:\n    nanoseconds: {dur}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  message_count: {total}\n  topics_with_message_count:\n"
        );
        for (topic, kind, n) in &self.topics {
            let qos = crate::mcap_file::offered_qos(topic).replace('\n', "\\n");
            y += &format!(
                "    - topic_metadata:\n        name: {topic}\n        type: {}\n        serialization_format: cdr\n        offered_qos_profiles: \"{qos}\"\n      message_count: {n}\n",
                kind.ros2_name()
            );
        }
        y += &format!(
            "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - {f}\n  files:\n    - path: {f}\n      starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        nanoseconds: {dur}\n      message_count: {total}\n",
            f = self.file_name
        );
        y
    }
}

fn header(stamp: Stamp, frame: &str, seq: u32) -> Header {
    Header {
        seq,
        stamp,
        frame_id: frame.to_string(),
    }
}

fn pose_msg(p: &Pose2) -> PoseMsg {
    PoseMsg::planar(p.x, p.y, p.yaw)
}

impl RosWriter {
    /// A bag (`.bag`) or MCAP (`.mcap`) file, by extension; a path without
    /// extension is a rosbag2 folder (as `ros2 bag record -o NAME` makes:
    /// `NAME/NAME_0.mcap` and `NAME/metadata.yaml`).
    pub fn create(path: &Path) -> Result<RosWriter, LogError> {
        let format = Format::from_output_path(path);
        let mut rosbag2 = None;
        if format == Some(Format::Rosbag2) {
            std::fs::create_dir_all(path).map_err(|e| LogError::io(path, e))?;
            let stem = path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("rosbag2");
            let file_name = format!("{stem}_0.mcap");
            let mcap = path.join(&file_name);
            let mut w = RosWriter::create(&mcap)?;
            w.rosbag2 = Some(Rosbag2Meta {
                dir: path.to_path_buf(),
                file_name,
                topics: Vec::new(),
                first_ns: u64::MAX,
                last_ns: 0,
            });
            rosbag2 = Some(w);
        }
        if let Some(w) = rosbag2 {
            return Ok(w);
        }
        let file = || AtomicFile::create(path).map_err(|e| LogError::io(path, e));
        let sink = match format {
            Some(Format::Bag) => Sink::Bag(Box::new(
                BagWriter::new(file()?).map_err(|e| LogError::io(path, e))?,
            )),
            Some(Format::Mcap) => Sink::Mcap(Box::new(
                McapWriter::new(file()?).map_err(|e| LogError::invalid(path, e))?,
            )),
            _ => {
                return Err(LogError::invalid(
                    path,
                    "a ROS recording is written as .bag (ROS 1), .mcap (ROS 2) or a rosbag2 folder (a name without extension)",
                ))
            }
        };
        Ok(RosWriter {
            sink,
            path: path.to_path_buf(),
            frames: Frames::default(),
            seq: 0,
            rosbag2: None,
        })
    }

    fn put(
        &mut self,
        topic: &str,
        kind: MsgKind,
        t_s: f64,
        encode: impl FnOnce(&mut WireWriter, u32),
    ) -> Result<(), LogError> {
        self.seq = self.seq.wrapping_add(1);
        let stamp = Stamp::from_secs(t_s);
        if let Some(m) = &mut self.rosbag2 {
            m.count(topic, kind, stamp.nanos());
        }
        match &mut self.sink {
            Sink::Bag(b) => {
                let mut w = WireWriter::ros1();
                encode(&mut w, self.seq);
                b.write(topic, kind, stamp, &w.into_bytes())
                    .map_err(|e| LogError::io(&self.path, e))
            }
            Sink::Mcap(m) => {
                let mut w = WireWriter::cdr();
                encode(&mut w, 0);
                m.write(topic, kind, stamp, &w.into_bytes())
                    .map_err(|e| LogError::invalid(&self.path, e))
            }
        }
    }

    /// A laser scan in `frame`.
    pub fn scan(
        &mut self,
        topic: &str,
        t_s: f64,
        frame: &str,
        s: &LaserScan,
    ) -> Result<(), LogError> {
        let stamp = Stamp::from_secs(t_s);
        let frame = frame.to_string();
        self.put(topic, MsgKind::LaserScan, t_s, |w, seq| {
            LaserScanMsg {
                header: header(stamp, &frame, seq),
                angle_min: s.angle_min as f32,
                angle_max: s.angle_max as f32,
                angle_increment: s.angle_increment as f32,
                time_increment: 0.0,
                scan_time: 0.0,
                range_min: s.range_min as f32,
                range_max: s.range_max as f32,
                ranges: s.ranges.clone(),
                intensities: Vec::new(),
            }
            .encode(w)
        })
    }

    /// Odometry of the base in the odometry frame.
    pub fn odometry(&mut self, topic: &str, t_s: f64, pose: &Pose2) -> Result<(), LogError> {
        let stamp = Stamp::from_secs(t_s);
        let (odom, base) = (self.frames.odom.clone(), self.frames.base.clone());
        self.put(topic, MsgKind::Odometry, t_s, |w, seq| {
            OdometryMsg {
                header: header(stamp, &odom, seq),
                child_frame_id: base,
                pose: pose_msg(pose),
                pose_covariance: vec![0.0; 36],
                twist: [0.0; 6],
                twist_covariance: vec![0.0; 36],
            }
            .encode(w)
        })
    }

    fn tf_on(
        &mut self,
        topic: &str,
        t_s: f64,
        edges: &[(&str, &str, Pose2)],
    ) -> Result<(), LogError> {
        let stamp = Stamp::from_secs(t_s);
        let tfs: Vec<TransformMsg> = edges
            .iter()
            .map(|(parent, child, p)| {
                let q = pose_msg(p);
                TransformMsg {
                    header: header(stamp, parent, 0),
                    child_frame_id: child.to_string(),
                    translation: q.position,
                    rotation: q.orientation,
                }
            })
            .collect();
        self.put(topic, MsgKind::TfMessage, t_s, |w, _| encode_tf(w, &tfs))
    }

    /// Transforms (parent, child, pose of child in parent) on `/tf`.
    pub fn tf(&mut self, t_s: f64, edges: &[(&str, &str, Pose2)]) -> Result<(), LogError> {
        self.tf_on("/tf", t_s, edges)
    }

    /// Fixed transforms on `/tf_static`.
    pub fn tf_static(&mut self, t_s: f64, edges: &[(&str, &str, Pose2)]) -> Result<(), LogError> {
        self.tf_on("/tf_static", t_s, edges)
    }

    /// An occupancy grid: free 0, occupied 100, unknown -1 (what map_server
    /// publishes for the saved trinary PGM), row 0 at the origin.
    pub fn map(&mut self, topic: &str, t_s: f64, grid: &OccupancyGrid) -> Result<(), LogError> {
        let stamp = Stamp::from_secs(t_s);
        let frame = self.frames.map.clone();
        let o = grid.origin();
        let data: Vec<i8> = grid
            .cells()
            .iter()
            .map(|&c| crate::msg::occupancy_value(c))
            .collect();
        let msg = OccupancyGridMsg {
            header: header(stamp, &frame, 0),
            map_load_time: stamp,
            resolution: grid.resolution_m() as f32,
            width: grid.width() as u32,
            height: grid.height() as u32,
            origin: pose_msg(&o),
            data,
        };
        self.put(topic, MsgKind::OccupancyGrid, t_s, |w, seq| {
            let mut m = msg;
            m.header.seq = seq;
            m.encode(w)
        })
    }

    /// A path of stamped poses in `frame` (each pose keeps its own stamp).
    pub fn path(
        &mut self,
        topic: &str,
        t_s: f64,
        frame: &str,
        poses: &[(f64, Pose2)],
    ) -> Result<(), LogError> {
        let msg = PathMsg {
            header: header(Stamp::from_secs(t_s), frame, 0),
            poses: poses
                .iter()
                .map(|(t, p)| (header(Stamp::from_secs(*t), frame, 0), pose_msg(p)))
                .collect(),
        };
        self.put(topic, MsgKind::Path, t_s, |w, seq| {
            let mut m = msg;
            m.header.seq = seq;
            m.encode(w)
        })
    }

    /// A depth image, 16UC1 millimetres (as the Kinect's openni driver).
    pub fn depth_image(
        &mut self,
        topic: &str,
        t_s: f64,
        img: &DepthImageMm,
    ) -> Result<(), LogError> {
        let stamp = Stamp::from_secs(t_s);
        let frame = self.frames.camera.clone();
        let mut data = Vec::with_capacity(img.data().len() * 2);
        for v in img.data() {
            data.extend_from_slice(&v.to_le_bytes());
        }
        let msg = ImageMsg {
            header: header(stamp, &frame, 0),
            height: img.height(),
            width: img.width(),
            encoding: "16UC1".into(),
            is_bigendian: false,
            step: img.width() * 2,
            data,
        };
        self.put(topic, MsgKind::Image, t_s, |w, seq| {
            let mut m = msg;
            m.header.seq = seq;
            m.encode(w)
        })
    }

    /// The camera's intrinsics (plumb-bob model, no distortion).
    pub fn camera_info(
        &mut self,
        topic: &str,
        t_s: f64,
        k: &CameraIntrinsics,
    ) -> Result<(), LogError> {
        let stamp = Stamp::from_secs(t_s);
        let frame = self.frames.camera.clone();
        let msg = CameraInfoMsg {
            header: header(stamp, &frame, 0),
            height: k.height,
            width: k.width,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0; 5],
            k: [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [
                k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
            ..Default::default()
        };
        self.put(topic, MsgKind::CameraInfo, t_s, |w, seq| {
            let mut m = msg;
            m.header.seq = seq;
            m.encode(w)
        })
    }

    /// A whole recording (scans and odometry): `/odom` and `/tf`
    /// odom → base_link for every frame, `/scan` for frames with a scan, and
    /// the laser's mounting once on `/tf_static`.
    pub fn recording(&mut self, rec: &Recording) -> Result<(), LogError> {
        let frames = self.frames.clone();
        if let Some(f) = rec.frames.iter().find(|f| f.scan.is_some()) {
            let t0 = rec.frames.first().map_or(f.time_s, |g| g.time_s);
            self.tf_static(t0, &[(&frames.base, &frames.laser, f.laser_offset)])?;
        }
        for f in &rec.frames {
            self.odometry("/odom", f.time_s, &f.odom)?;
            self.tf(f.time_s, &[(&frames.odom, &frames.base, f.odom)])?;
            if let Some(s) = &f.scan {
                self.scan("/scan", f.time_s, &frames.laser, s)?;
            }
        }
        Ok(())
    }

    /// A SLAM run, scrubbable in Foxglove: for every scan its `/scan`, and
    /// `/tf` map → odom (the correction) and odom → base_link (odometry) at
    /// its stamp; `/trajectory` (the corrected path so far) about once per
    /// second of log time and at the end; the final `/map` at the last stamp.
    /// `corrected` holds one map-frame base pose per scan frame of `rec`.
    pub fn slam_run(
        &mut self,
        rec: &Recording,
        corrected: &[(f64, Pose2)],
        map: Option<&OccupancyGrid>,
    ) -> Result<(), LogError> {
        let frames = self.frames.clone();
        let scans: Vec<&crate::Frame> = rec.scans().collect();
        if let Some(f) = scans.first() {
            self.tf_static(f.time_s, &[(&frames.base, &frames.laser, f.laser_offset)])?;
        }
        let mut last_path = f64::NEG_INFINITY;
        let n = scans.len().min(corrected.len());
        for (i, (f, (t, pose))) in scans.iter().zip(corrected).enumerate() {
            let map_to_odom = pose.compose(&f.odom.inverse());
            self.tf(
                f.time_s,
                &[
                    (&frames.map, &frames.odom, map_to_odom),
                    (&frames.odom, &frames.base, f.odom),
                ],
            )?;
            if let Some(s) = &f.scan {
                self.scan("/scan", f.time_s, &frames.laser, s)?;
            }
            if *t - last_path >= 1.0 || i + 1 == n {
                last_path = *t;
                let m = frames.map.clone();
                self.path("/trajectory", *t, &m, &corrected[..=i])?;
            }
        }
        if let (Some(grid), Some((t, _))) = (map, corrected.get(n.wrapping_sub(1))) {
            self.map("/map", *t, grid)?;
        }
        Ok(())
    }

    /// Finishes the file (index, summary) and gives it its name.
    pub fn finish(self) -> Result<(), LogError> {
        let path = self.path;
        match self.sink {
            Sink::Bag(b) => (*b)
                .finish()
                .and_then(AtomicFile::commit)
                .map_err(|e| LogError::io(&path, e)),
            Sink::Mcap(m) => {
                let f = (*m).finish().map_err(|e| LogError::invalid(&path, e))?;
                f.commit().map_err(|e| LogError::io(&path, e))?;
                if let Some(meta) = &self.rosbag2 {
                    let p = meta.dir.join("metadata.yaml");
                    sweeper_map::atomic::write_bytes_atomic(&p, meta.yaml().as_bytes())
                        .map_err(|e| LogError::io(&p, e))?;
                }
                Ok(())
            }
        }
    }
}

/// Now, as a ROS node stamps what it publishes (`ros::Time::now()`).
pub fn now_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// A planner's output as an MCAP or bag file: the map on `/map` and the path
/// on `topic` (`/plan`, `/coverage_plan`) in the map frame, both stamped `t_s`.
pub fn write_plan(
    path: &Path,
    grid: &OccupancyGrid,
    topic: &str,
    poses: &[Pose2],
    t_s: f64,
) -> Result<(), LogError> {
    let mut w = RosWriter::create(path)?;
    w.map("/map", t_s, grid)?;
    let frame = w.frames.map.clone();
    let stamped: Vec<(f64, Pose2)> = poses.iter().map(|p| (t_s, *p)).collect();
    w.path(topic, t_s, &frame, &stamped)?;
    w.finish()
}
