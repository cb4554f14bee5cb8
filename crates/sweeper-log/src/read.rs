//! The one log reader: a CARMEN log (`.clf`, `.clf.gz`), a ROS 1 bag, an MCAP
//! file or a rosbag2 folder becomes one [`Recording`] — time-ordered frames
//! of odometry and scans, each scan with the odometry interpolated to its
//! stamp — plus a [`ReadSummary`] of what was repaired.
//!
//! From ROS recordings it takes:
//! - scans from `sensor_msgs/LaserScan` on the scan topic, or, when that topic
//!   is absent, from `sensor_msgs/Image` depth frames (16UC1 millimetres,
//!   32FC1 metres) turned into scans on the fly by the depth-to-scan stage
//!   with the intrinsics of `sensor_msgs/CameraInfo`;
//! - odometry from `nav_msgs/Odometry` on the odometry topic, or, when that is
//!   absent, from the `odom → base_link` transforms on `/tf`;
//! - the laser's mounting from the static `base_link → <scan frame>` chain on
//!   `/tf_static` (or `/tf`), `tf/tfMessage` and `tf2_msgs/TFMessage` alike.
//!
//! Messages are ordered by header stamp (what the sensor says), not by the
//! time the recorder wrote them: out-of-order messages are sorted and
//! counted, repeated stamps on a topic are dropped and counted, and a scan
//! with no odometry on both sides within [`ReadConfig::max_odom_gap_s`] is
//! dropped and counted (tf2 does not extrapolate either).
//!
//! ROS carries scan angles as float32. The driver computed them in double,
//! usually as a simple fraction of π (1°, π/359, …); the reader takes the
//! simplest fraction p·π/q (q ≤ 720) that rounds to the stored float32, which
//! is never further from the message than its float32 rounding, and recovers
//! the driver's double exactly in the common case (so a CARMEN log and its
//! bag map identically). Ranges limits come back as the shortest decimal.

use crate::carmen::{read_carmen_with, ReadOptions};
use crate::msg::{decode_tf, CameraInfoMsg, ImageMsg, LaserScanMsg, MsgKind, OdometryMsg, Stamp};
use crate::recording::{Frame, LogError, LogWarning, Recording};
use crate::source::{visit, Format, Topic, Visitor};
use crate::wire::{Flavor, WireError, WireReader};
use std::collections::HashMap;
use std::path::Path;
use sweeper_map::{normalize_angle, Pose2};
use sweeper_sense::depth::{
    CameraIntrinsics, DepthImage, DepthImageMm, DepthToScan, DepthToScanConfig, KinectV1,
};
use sweeper_sense::LaserScan;

/// Topic names and frames; the defaults are the TurtleBot's (turtlebot_bringup
/// with the Kinect and depthimage_to_laserscan).
#[derive(Debug, Clone, PartialEq)]
pub struct Topics {
    pub scan: String,
    pub odom: String,
    pub depth_image: String,
    pub camera_info: String,
    pub tf: String,
    pub tf_static: String,
    /// The robot's base frame (REP 105).
    pub base_frame: String,
    /// The odometry frame (REP 105), for odometry read from `/tf`.
    pub odom_frame: String,
}

impl Default for Topics {
    fn default() -> Self {
        Topics {
            scan: "/scan".into(),
            odom: "/odom".into(),
            depth_image: "/camera/depth/image_raw".into(),
            camera_info: "/camera/depth/camera_info".into(),
            tf: "/tf".into(),
            tf_static: "/tf_static".into(),
            base_frame: "base_link".into(),
            odom_frame: "odom".into(),
        }
    }
}

/// How to read a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct ReadConfig {
    pub topics: Topics,
    /// CARMEN specifics (beam geometry, maximum range).
    pub carmen: ReadOptions,
    /// Depth-image-to-scan settings for depth frames (default: the Kinect
    /// preset of the thesis, as depthimage_to_laserscan's launch file).
    pub depth: DepthToScanConfig,
    /// A scan is dropped when the odometry messages around its stamp are
    /// further apart than this. Default 1.0 s: AMCL's and Nav2's
    /// `transform_tolerance`.
    pub max_odom_gap_s: f64,
}

impl Default for ReadConfig {
    fn default() -> Self {
        ReadConfig {
            topics: Topics::default(),
            carmen: ReadOptions::default(),
            depth: KinectV1::scan_config(),
            max_odom_gap_s: 1.0,
        }
    }
}

/// What the reader found and repaired.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadSummary {
    pub format: Option<Format>,
    /// Messages (lines, for CARMEN) read.
    pub messages: usize,
    pub scans: usize,
    pub odometry: usize,
    /// Scans made from depth images.
    pub depth_frames: usize,
    /// Messages whose stamp was earlier than the one before on their topic.
    pub out_of_order: usize,
    /// Messages dropped for repeating a stamp already seen on their topic.
    pub duplicates: usize,
    /// Scans dropped for want of odometry around their stamp.
    pub scans_without_odometry: usize,
    /// Where the scans and odometry came from (topic names, or "CARMEN").
    pub scan_source: String,
    pub odom_source: String,
}

impl std::fmt::Display for ReadSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} messages, {} scans (from {}{}), {} odometry (from {}); {} out of order (sorted), {} duplicates dropped, {} scans without odometry dropped",
            self.format.map_or("log", Format::name),
            self.messages,
            self.scans,
            self.scan_source,
            if self.depth_frames > 0 {
                format!(", {} depth frames", self.depth_frames)
            } else {
                String::new()
            },
            self.odometry,
            self.odom_source,
            self.out_of_order,
            self.duplicates,
            self.scans_without_odometry
        )
    }
}

/// Reads any recording sweeper knows.
pub fn read_log(path: &Path, cfg: &ReadConfig) -> Result<(Recording, ReadSummary), LogError> {
    let format = Format::detect(path)?;
    if format == Format::Carmen {
        let rec = read_carmen_with(path, &cfg.carmen)?;
        let scans = rec.scan_count();
        let summary = ReadSummary {
            format: Some(format),
            messages: rec.frames.len() + rec.skipped_lines,
            scans,
            odometry: rec.frames.len(),
            out_of_order: rec
                .warnings
                .iter()
                .filter(|w| w.message.contains("back"))
                .count(),
            scan_source: "CARMEN laser lines".into(),
            odom_source: "CARMEN odometry fields".into(),
            ..Default::default()
        };
        return Ok((rec, summary));
    }
    let mut c = Collector::new(path, cfg, format);
    visit(path, format, &mut c)?;
    c.finish()
}

/// Reads a ROS 1 bag held in memory (for tests and fuzzing).
pub fn read_bag_bytes(
    bytes: &[u8],
    cfg: &ReadConfig,
) -> Result<(Recording, ReadSummary), LogError> {
    let path = Path::new("<bytes>");
    let mut c = Collector::new(path, cfg, Format::Bag);
    crate::source::visit_bag(path, bytes, bytes.len() as u64, &mut c)?;
    c.finish()
}

/// Reads an MCAP file held in memory (for tests and fuzzing).
pub fn read_mcap_bytes(
    bytes: &[u8],
    cfg: &ReadConfig,
) -> Result<(Recording, ReadSummary), LogError> {
    let path = Path::new("<bytes>");
    let mut c = Collector::new(path, cfg, Format::Mcap);
    crate::source::visit_mcap(path, bytes, bytes.len() as u64, &mut HashMap::new(), &mut c)?;
    c.finish()
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Scan,
    Odom,
    Tf,
    TfStatic,
    Depth,
    CameraInfo,
    Other,
}

struct TopicState {
    topic: Topic,
    role: Role,
    count: usize,
    last: Option<Stamp>,
}

/// A transform between two frames, planar.
#[derive(Clone)]
struct Edge {
    parent: String,
    pose: Pose2,
}

struct Collector<'a> {
    path: &'a Path,
    cfg: &'a ReadConfig,
    format: Format,
    topics: Vec<TopicState>,
    summary: ReadSummary,
    /// (stamp, arrival index, pose).
    odom: Vec<(Stamp, usize, Pose2)>,
    tf_odom: Vec<(Stamp, usize, Pose2)>,
    /// (stamp, arrival index, frame, scan).
    scans: Vec<(Stamp, usize, (String, LaserScan))>,
    /// The same, made from depth images (used only without a scan topic).
    depth_scans: Vec<(Stamp, usize, (String, LaserScan))>,
    /// Static frame tree: child -> parent edge.
    edges: HashMap<String, Edge>,
    camera: Option<(CameraIntrinsics, DepthToScan)>,
    pending_depth: usize,
    angle_cache: HashMap<u32, f64>,
    warnings: Vec<LogWarning>,
    arrival: usize,
}

fn wire<'b>(flavor: Flavor, data: &'b [u8]) -> Result<WireReader<'b>, WireError> {
    match flavor {
        Flavor::Ros1 => Ok(WireReader::ros1(data)),
        Flavor::Cdr => WireReader::cdr(data),
    }
}

/// The simplest p·π/q (q ≤ 720) whose float32 rounding is `v`, else `v`
/// (the angle a float32 field on the wire stands for; `cache` remembers them).
pub fn angle_from_f32(v: f32, cache: &mut HashMap<u32, f64>) -> f64 {
    if let Some(&a) = cache.get(&v.to_bits()) {
        return a;
    }
    let mut out = v as f64;
    if v.is_finite() && v != 0.0 && v.abs() <= 8.0 {
        for q in 1..=720u32 {
            let p = (v as f64 * q as f64 / std::f64::consts::PI).round();
            let cand = p * std::f64::consts::PI / q as f64;
            if cand as f32 == v {
                out = cand;
                break;
            }
        }
    }
    if cache.len() < 4096 {
        cache.insert(v.to_bits(), out);
    }
    out
}

/// The shortest decimal that rounds to `v` (0.45 rather than 0.449999988).
pub fn decimal_from_f32(v: f32) -> f64 {
    if !v.is_finite() {
        return v as f64;
    }
    v.to_string().parse().unwrap_or(v as f64)
}

impl<'a> Collector<'a> {
    fn new(path: &'a Path, cfg: &'a ReadConfig, format: Format) -> Self {
        Collector {
            path,
            cfg,
            format,
            topics: Vec::new(),
            summary: ReadSummary {
                format: Some(format),
                ..Default::default()
            },
            odom: Vec::new(),
            tf_odom: Vec::new(),
            scans: Vec::new(),
            depth_scans: Vec::new(),
            edges: HashMap::new(),
            camera: None,
            pending_depth: 0,
            angle_cache: HashMap::new(),
            warnings: Vec::new(),
            arrival: 0,
        }
    }

    fn topic_list(&self) -> String {
        if self.topics.is_empty() {
            return "none".into();
        }
        self.topics
            .iter()
            .map(|t| format!("{} ({})", t.topic.name, t.topic.msg_type))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn expect(&self, t: &Topic, kind: MsgKind) -> Result<(), LogError> {
        match MsgKind::from_type_name(&t.msg_type) {
            Some(k) if k == kind => Ok(()),
            _ => Err(LogError::invalid(
                self.path,
                format!(
                    "topic {} has type `{}`, expected {}",
                    t.name,
                    t.msg_type,
                    kind.ros1_name()
                ),
            )),
        }
    }

    fn scan_from_msg(&mut self, m: LaserScanMsg) -> LaserScan {
        let angle_min = angle_from_f32(m.angle_min, &mut self.angle_cache);
        let inc = angle_from_f32(m.angle_increment, &mut self.angle_cache);
        let n = m.ranges.len();
        LaserScan {
            angle_min,
            angle_max: angle_min + inc * n.saturating_sub(1) as f64,
            angle_increment: inc,
            range_min: decimal_from_f32(m.range_min),
            range_max: decimal_from_f32(m.range_max),
            ranges: m.ranges,
        }
    }

    fn decode(&mut self, id: usize, flavor: Flavor, data: &[u8]) -> Result<(), WireError> {
        let role = self.topics[id].role;
        let mut r = wire(flavor, data)?;
        let arrival = self.arrival;
        match role {
            Role::Scan => {
                let m = LaserScanMsg::decode(&mut r)?;
                let stamp = m.header.stamp;
                let frame = m.header.frame_id.clone();
                let scan = self.scan_from_msg(m);
                self.scans.push((stamp, arrival, (frame, scan)));
            }
            Role::Odom => {
                let (h, pose) = OdometryMsg::decode_pose(&mut r)?;
                let p = Pose2::new(pose.position[0], pose.position[1], pose.yaw());
                self.odom.push((h.stamp, arrival, p));
            }
            Role::Tf | Role::TfStatic => {
                let base = &self.cfg.topics.base_frame;
                let odom = &self.cfg.topics.odom_frame;
                for t in decode_tf(&mut r)? {
                    let parent = t.header.frame_id.trim_start_matches('/');
                    let child = t.child_frame_id.trim_start_matches('/');
                    let pose = Pose2::new(
                        t.translation[0],
                        t.translation[1],
                        crate::msg::quaternion_yaw(t.rotation),
                    );
                    if parent == odom && child == base {
                        self.tf_odom.push((t.header.stamp, arrival, pose));
                    } else if child != base
                        && (role == Role::TfStatic || !self.edges.contains_key(child))
                    {
                        self.edges.insert(
                            child.to_string(),
                            Edge {
                                parent: parent.to_string(),
                                pose,
                            },
                        );
                    }
                }
            }
            Role::CameraInfo => {
                if self.camera.is_none() {
                    let m = CameraInfoMsg::decode(&mut r)?;
                    let cam =
                        CameraIntrinsics::new(m.width, m.height, m.k[0], m.k[4], m.k[2], m.k[5])
                            .map_err(|e| WireError::Invalid(format!("camera_info: {e}")))?;
                    let conv = DepthToScan::new(&cam, &self.cfg.depth)
                        .map_err(|e| WireError::Invalid(format!("camera_info: {e}")))?;
                    self.camera = Some((cam, conv));
                }
            }
            Role::Depth => {
                // Scans come from the scan topic when there is one.
                if self.topics.iter().any(|t| t.role == Role::Scan) {
                    return Ok(());
                }
                let m = ImageMsg::decode(&mut r)?;
                let Some((_, conv)) = &self.camera else {
                    self.pending_depth += 1;
                    return Ok(());
                };
                let scan = depth_scan(&m, conv)?;
                self.depth_scans
                    .push((m.header.stamp, arrival, (m.header.frame_id, scan)));
            }
            Role::Other => {}
        }
        Ok(())
    }

    /// The pose of `frame` in the base frame, through the static tree.
    fn laser_offset(&self, frame: &str) -> Option<Pose2> {
        let base = &self.cfg.topics.base_frame;
        let mut frame = frame.trim_start_matches('/').to_string();
        // depthimage_to_laserscan's scans live in the camera's body frame,
        // not its optical frame (z forward), by REP 103's naming.
        if let Some(stem) = frame.strip_suffix("_optical_frame") {
            let body = format!("{stem}_frame");
            if self.edges.contains_key(&body) {
                frame = body;
            }
        }
        let mut pose = Pose2::IDENTITY;
        for _ in 0..64 {
            if &frame == base {
                return Some(pose);
            }
            let e = self.edges.get(&frame)?;
            pose = e.pose.compose(&pose);
            frame = e.parent.clone();
        }
        None
    }

    fn finish(mut self) -> Result<(Recording, ReadSummary), LogError> {
        let has = |role: Role| self.topics.iter().any(|t| t.role == role);
        let cfg = &self.cfg.topics;
        if !has(Role::Scan) && !has(Role::Depth) {
            return Err(LogError::invalid(
                self.path,
                format!(
                    "no scans: neither {} nor {} is in the recording; topics: {}",
                    cfg.scan,
                    cfg.depth_image,
                    self.topic_list()
                ),
            ));
        }
        if self.pending_depth > 0 && self.camera.is_none() && !has(Role::Scan) {
            return Err(LogError::invalid(
                self.path,
                format!(
                    "{} depth images but no camera_info on {} to turn them into scans; topics: {}",
                    self.pending_depth,
                    cfg.camera_info,
                    self.topic_list()
                ),
            ));
        }
        let mut odom = std::mem::take(&mut self.odom);
        self.summary.odom_source = cfg.odom.clone();
        if odom.is_empty() {
            odom = std::mem::take(&mut self.tf_odom);
            self.summary.odom_source =
                format!("{} ({} → {})", cfg.tf, cfg.odom_frame, cfg.base_frame);
        }
        if odom.is_empty() {
            return Err(LogError::invalid(
                self.path,
                format!(
                    "no odometry: {} is absent and {} holds no {} → {} transform; topics: {}",
                    cfg.odom,
                    cfg.tf,
                    cfg.odom_frame,
                    cfg.base_frame,
                    self.topic_list()
                ),
            ));
        }
        self.summary.scan_source = if has(Role::Scan) {
            cfg.scan.clone()
        } else {
            cfg.depth_image.clone()
        };
        let (out_o, dup_o) = sort_dedup(&mut odom, |a, b| a.2 == b.2);
        let mut scans = if has(Role::Scan) {
            std::mem::take(&mut self.scans)
        } else {
            let d = std::mem::take(&mut self.depth_scans);
            self.summary.depth_frames = d.len();
            d
        };
        let (out_s, dup_s) = sort_dedup(&mut scans, |_, _| true);
        self.summary.out_of_order += out_o + out_s;
        self.summary.duplicates += dup_o + dup_s;
        if dup_o > 0 {
            self.warnings.push(LogWarning {
                line: 0,
                message: format!("{dup_o} odometry messages repeat a stamp (first kept)"),
            });
        }

        let mut frames = Vec::with_capacity(odom.len() + scans.len());
        let mut offsets: HashMap<String, Pose2> = HashMap::new();
        let mut unknown_frames = Vec::new();
        let mut oi = 0; // first odometry not yet emitted
        let mut used = vec![false; odom.len()];
        for (stamp, arrival, (frame, scan)) in scans {
            // Odometry strictly before the scan goes out as odometry frames.
            let t = stamp.secs();
            let k = odom.partition_point(|o| o.0 < stamp);
            let pose = if k < odom.len() && odom[k].0 == stamp {
                used[k] = true;
                Some(odom[k].2)
            } else if k > 0 && k < odom.len() {
                let (a, b) = (&odom[k - 1], &odom[k]);
                let (ta, tb) = (a.0.secs(), b.0.secs());
                (tb - ta <= self.cfg.max_odom_gap_s)
                    .then(|| interpolate(&a.2, &b.2, (t - ta) / (tb - ta)))
            } else {
                None
            };
            while oi < odom.len() && odom[oi].0 < stamp {
                if !used[oi] {
                    frames.push(odom_frame(&odom[oi]));
                }
                oi += 1;
            }
            let Some(pose) = pose else {
                self.summary.scans_without_odometry += 1;
                continue;
            };
            let offset = match offsets.get(&frame) {
                Some(o) => *o,
                None => {
                    let o = self.laser_offset(&frame).unwrap_or_else(|| {
                        unknown_frames.push(frame.clone());
                        Pose2::IDENTITY
                    });
                    offsets.insert(frame.clone(), o);
                    o
                }
            };
            frames.push(Frame {
                time_s: t,
                odom: pose,
                scan: Some(scan),
                laser_offset: offset,
                true_pose: None,
                source_line: arrival + 1,
            });
            self.summary.scans += 1;
        }
        while oi < odom.len() {
            if !used[oi] {
                frames.push(odom_frame(&odom[oi]));
            }
            oi += 1;
        }
        self.summary.odometry = odom.len();
        for f in &unknown_frames {
            if !f.is_empty() && f != &self.cfg.topics.base_frame {
                self.warnings.push(LogWarning {
                    line: 0,
                    message: format!(
                        "no transform from {} to scan frame `{f}`: laser taken at the base",
                        self.cfg.topics.base_frame
                    ),
                });
            }
        }
        if self.summary.scans == 0 {
            return Err(LogError::invalid(
                self.path,
                format!(
                    "no scan has odometry around its stamp ({} scans dropped; odometry from {})",
                    self.summary.scans_without_odometry, self.summary.odom_source
                ),
            ));
        }
        let mut params = Vec::new();
        if let Some(o) = frames
            .iter()
            .find(|f| f.scan.is_some())
            .map(|f| f.laser_offset)
        {
            if o.y == 0.0 && o.yaw == 0.0 && o.x != 0.0 {
                params.push(("robot_frontlaser_offset".to_string(), format!("{}", o.x)));
            }
        }
        let _ = self.format;
        Ok((
            Recording {
                params,
                frames,
                warnings: self.warnings,
                skipped_lines: 0,
            },
            self.summary,
        ))
    }
}

fn odom_frame(o: &(Stamp, usize, Pose2)) -> Frame {
    Frame {
        time_s: o.0.secs(),
        odom: o.2,
        scan: None,
        laser_offset: Pose2::IDENTITY,
        true_pose: None,
        source_line: o.1 + 1,
    }
}

/// Sorts by stamp (stable: arrival order breaks ties), then drops entries that
/// repeat the previous stamp when `same` says they are the same message.
/// Returns (out-of-order arrivals, duplicates dropped).
fn sort_dedup<T>(
    v: &mut Vec<(Stamp, usize, T)>,
    same: impl Fn(&(Stamp, usize, T), &(Stamp, usize, T)) -> bool,
) -> (usize, usize)
where
    T: Sized,
{
    let mut out = 0;
    let mut max = None;
    for e in v.iter() {
        if max.is_some_and(|m| e.0 < m) {
            out += 1;
        } else {
            max = Some(e.0);
        }
    }
    if out > 0 {
        v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.cmp(&b.1)));
    }
    let before = v.len();
    let mut kept: Vec<(Stamp, usize, T)> = Vec::with_capacity(v.len());
    for e in v.drain(..) {
        if let Some(last) = kept.last() {
            if last.0 == e.0 && same(last, &e) {
                continue;
            }
        }
        kept.push(e);
    }
    let dups = before - kept.len();
    *v = kept;
    (out, dups)
}

/// Linear interpolation of position and shortest-way interpolation of heading.
pub fn interpolate(a: &Pose2, b: &Pose2, w: f64) -> Pose2 {
    Pose2::new(
        a.x + w * (b.x - a.x),
        a.y + w * (b.y - a.y),
        normalize_angle(a.yaw + w * normalize_angle(b.yaw - a.yaw)),
    )
}

fn depth_scan(m: &ImageMsg, conv: &DepthToScan) -> Result<LaserScan, WireError> {
    let (w, h) = (m.width as usize, m.height as usize);
    let px = w
        .checked_mul(h)
        .ok_or_else(|| WireError::Invalid("image size overflows".into()))?;
    let bad =
        |what: &str| WireError::Invalid(format!("depth image {}x{} {}: {what}", w, h, m.encoding));
    let bpp = match m.encoding.as_str() {
        "16UC1" | "mono16" => 2,
        "32FC1" => 4,
        other => {
            return Err(WireError::Invalid(format!(
                "depth image encoding `{other}` (16UC1 millimetres or 32FC1 metres are read)"
            )))
        }
    };
    let step = m.step as usize;
    if step < w * bpp || m.data.len() < step.saturating_mul(h.saturating_sub(1)) + w * bpp {
        return Err(bad("data shorter than width × height"));
    }
    let row = |v: usize| &m.data[v * step..v * step + w * bpp];
    let e = |e: sweeper_sense::depth::DepthError| WireError::Invalid(format!("depth image: {e}"));
    if bpp == 2 {
        let mut data = Vec::with_capacity(px);
        for v in 0..h {
            data.extend(row(v).chunks_exact(2).map(|c| {
                if m.is_bigendian {
                    u16::from_be_bytes([c[0], c[1]])
                } else {
                    u16::from_le_bytes([c[0], c[1]])
                }
            }));
        }
        let img = DepthImageMm::new(m.width, m.height, data).map_err(e)?;
        conv.convert_mm(&img).map_err(e)
    } else {
        let mut data = Vec::with_capacity(px);
        for v in 0..h {
            data.extend(row(v).chunks_exact(4).map(|c| {
                let a = [c[0], c[1], c[2], c[3]];
                if m.is_bigendian {
                    f32::from_be_bytes(a)
                } else {
                    f32::from_le_bytes(a)
                }
            }));
        }
        let img = DepthImage::new(m.width, m.height, data).map_err(e)?;
        conv.convert(&img).map_err(e)
    }
}

impl Visitor for Collector<'_> {
    fn topic(&mut self, id: usize, topic: &Topic) -> Result<(), LogError> {
        let t = &self.cfg.topics;
        let role = if topic.name == t.scan {
            self.expect(topic, MsgKind::LaserScan)?;
            Role::Scan
        } else if topic.name == t.odom {
            self.expect(topic, MsgKind::Odometry)?;
            Role::Odom
        } else if topic.name == t.tf {
            self.expect(topic, MsgKind::TfMessage)?;
            Role::Tf
        } else if topic.name == t.tf_static {
            self.expect(topic, MsgKind::TfMessage)?;
            Role::TfStatic
        } else if topic.name == t.depth_image {
            self.expect(topic, MsgKind::Image)?;
            Role::Depth
        } else if topic.name == t.camera_info {
            self.expect(topic, MsgKind::CameraInfo)?;
            Role::CameraInfo
        } else {
            Role::Other
        };
        debug_assert_eq!(id, self.topics.len());
        self.topics.push(TopicState {
            topic: topic.clone(),
            role,
            count: 0,
            last: None,
        });
        Ok(())
    }

    fn message(
        &mut self,
        id: usize,
        time: Stamp,
        flavor: Flavor,
        data: &[u8],
    ) -> Result<(), LogError> {
        self.summary.messages += 1;
        self.arrival += 1;
        let Some(ts) = self.topics.get_mut(id) else {
            return Ok(());
        };
        ts.count += 1;
        ts.last = Some(time);
        if ts.role == Role::Other {
            return Ok(());
        }
        // Depth images wait for their camera_info: keep reading, and fail at
        // the end only if none ever came.
        self.decode(id, flavor, data).map_err(|e| {
            LogError::invalid(
                self.path,
                format!(
                    "message {} on {} ({}): {e}",
                    self.arrival, self.topics[id].topic.name, self.topics[id].topic.msg_type
                ),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float32_angles_recover_the_drivers_double() {
        let mut c = HashMap::new();
        use std::f64::consts::PI;
        for v in [
            -PI / 2.0,
            PI / 180.0,
            PI / 359.0,
            -PI / 4.0,
            0.25 * PI / 180.0,
        ] {
            assert_eq!(angle_from_f32(v as f32, &mut c), v);
        }
        // Anything else stays within its float32 rounding.
        let v = 0.123_456_7f32;
        assert_eq!(angle_from_f32(v, &mut c) as f32, v);
        assert_eq!(decimal_from_f32(0.45), 0.45);
    }

    #[test]
    fn interpolation_takes_the_short_way_round() {
        let a = Pose2::new(0.0, 0.0, 3.0);
        let b = Pose2::new(1.0, 2.0, -3.0);
        let m = interpolate(&a, &b, 0.5);
        assert!((m.x - 0.5).abs() < 1e-12 && (m.y - 1.0).abs() < 1e-12);
        assert!(
            (m.yaw.abs() - std::f64::consts::PI).abs() < 1e-9,
            "{}",
            m.yaw
        );
    }

    #[test]
    fn sorting_counts_out_of_order_and_duplicates() {
        let s = |sec| Stamp { sec, nsec: 0 };
        let mut v = vec![(s(1), 0, 1), (s(3), 1, 3), (s(2), 2, 2), (s(3), 3, 3)];
        let (o, d) = sort_dedup(&mut v, |a, b| a.2 == b.2);
        assert_eq!((o, d), (1, 1));
        assert_eq!(v.iter().map(|e| e.2).collect::<Vec<_>>(), vec![1, 2, 3]);
    }
}
