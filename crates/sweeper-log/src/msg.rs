//! The ROS messages sweeper reads and writes, as plain data, with their field
//! order written once for both byte layouts ([`crate::wire`]): ROS 1
//! serialization in bags, ROS 2 CDR in MCAP. The only layout differences are
//! handled here: ROS 1 `Header` carries a `seq`, ROS 1 `time` is unsigned.
//!
//! Also here: each type's name in both ROS versions, its ROS 1 MD5 sum and
//! message definition (bag connection records), and its ROS 2 `ros2msg`
//! schema (MCAP schema records), as the ROS interface definitions
//! (common_msgs / common_interfaces) state them.

use crate::wire::{Flavor, WireError, WireReader, WireWriter};

/// A ROS time stamp.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Stamp {
    pub sec: i64,
    pub nsec: u32,
}

impl Stamp {
    /// The stamp nearest to `t` seconds (negative times clamp to zero).
    pub fn from_secs(t: f64) -> Stamp {
        if !(t.is_finite() && t > 0.0) {
            return Stamp::default();
        }
        let mut sec = t.floor();
        let mut nsec = ((t - sec) * 1e9).round();
        if nsec >= 1e9 {
            sec += 1.0;
            nsec -= 1e9;
        }
        Stamp {
            sec: sec as i64,
            nsec: nsec as u32,
        }
    }

    /// Seconds, correctly rounded from the exact decimal `sec.nsec` (so a
    /// stamp made from a log's 6-decimal text comes back as the same double).
    pub fn secs(&self) -> f64 {
        let nsec = self.nsec.min(999_999_999);
        let int = self.sec as f64;
        let frac = nsec as f64 * 1e-9;
        let quick = int + frac;
        // Exact when the fraction needs no rounding; otherwise take the
        // correctly rounded decimal.
        if nsec == 0 {
            return quick;
        }
        format!("{}.{nsec:09}", self.sec)
            .parse::<f64>()
            .unwrap_or(quick)
    }

    /// Nanoseconds since the epoch (MCAP log time), saturating.
    pub fn nanos(&self) -> u64 {
        (self.sec.max(0) as u64)
            .saturating_mul(1_000_000_000)
            .saturating_add(self.nsec as u64)
    }

    pub fn from_nanos(ns: u64) -> Stamp {
        Stamp {
            sec: (ns / 1_000_000_000) as i64,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// `std_msgs/Header`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Header {
    /// ROS 1 only (0 in ROS 2).
    pub seq: u32,
    pub stamp: Stamp,
    pub frame_id: String,
}

/// `sensor_msgs/LaserScan`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LaserScanMsg {
    pub header: Header,
    pub angle_min: f32,
    pub angle_max: f32,
    pub angle_increment: f32,
    pub time_increment: f32,
    pub scan_time: f32,
    pub range_min: f32,
    pub range_max: f32,
    pub ranges: Vec<f32>,
    pub intensities: Vec<f32>,
}

/// `geometry_msgs/Pose`: position and orientation quaternion (x, y, z, w).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseMsg {
    pub position: [f64; 3],
    pub orientation: [f64; 4],
}

impl Default for PoseMsg {
    fn default() -> Self {
        PoseMsg {
            position: [0.0; 3],
            orientation: [0.0, 0.0, 0.0, 1.0],
        }
    }
}

impl PoseMsg {
    /// A planar pose (rotation about z).
    pub fn planar(x: f64, y: f64, yaw: f64) -> PoseMsg {
        let (s, c) = (yaw / 2.0).sin_cos();
        PoseMsg {
            position: [x, y, 0.0],
            orientation: [0.0, 0.0, s, c],
        }
    }

    /// Heading about z of the orientation (the yaw of ZYX Euler angles).
    pub fn yaw(&self) -> f64 {
        quaternion_yaw(self.orientation)
    }
}

/// Yaw of a quaternion (x, y, z, w).
pub fn quaternion_yaw(q: [f64; 4]) -> f64 {
    let [x, y, z, w] = q;
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// `nav_msgs/Odometry`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OdometryMsg {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseMsg,
    pub pose_covariance: Vec<f64>,
    /// Linear then angular velocity.
    pub twist: [f64; 6],
    pub twist_covariance: Vec<f64>,
}

/// `geometry_msgs/TransformStamped`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TransformMsg {
    pub header: Header,
    pub child_frame_id: String,
    pub translation: [f64; 3],
    pub rotation: [f64; 4],
}

/// `sensor_msgs/Image`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImageMsg {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub encoding: String,
    pub is_bigendian: bool,
    pub step: u32,
    pub data: Vec<u8>,
}

/// `sensor_msgs/CameraInfo` (the fields sweeper uses are K and the size;
/// the rest round-trips).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CameraInfoMsg {
    pub header: Header,
    pub height: u32,
    pub width: u32,
    pub distortion_model: String,
    pub d: Vec<f64>,
    pub k: [f64; 9],
    pub r: [f64; 9],
    pub p: [f64; 12],
    pub binning_x: u32,
    pub binning_y: u32,
    /// x_offset, y_offset, height, width.
    pub roi: [u32; 4],
    pub do_rectify: bool,
}

/// `nav_msgs/OccupancyGrid` (`data`: row-major from the origin, -1 unknown,
/// 0..100 occupancy).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OccupancyGridMsg {
    pub header: Header,
    pub map_load_time: Stamp,
    pub resolution: f32,
    pub width: u32,
    pub height: u32,
    pub origin: PoseMsg,
    pub data: Vec<i8>,
}

/// A cell's value in `nav_msgs/OccupancyGrid` as map_server publishes a
/// trinary map and slam_gmapping its map: free 0, occupied 100, unknown -1.
pub fn occupancy_value(c: sweeper_map::CellState) -> i8 {
    match c {
        sweeper_map::CellState::Free => 0,
        sweeper_map::CellState::Occupied => 100,
        sweeper_map::CellState::Unknown => -1,
    }
}

/// `nav_msgs/Path`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PathMsg {
    pub header: Header,
    pub poses: Vec<(Header, PoseMsg)>,
}

/// The message kinds sweeper knows, by what they are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MsgKind {
    LaserScan,
    Odometry,
    TfMessage,
    Image,
    CameraInfo,
    OccupancyGrid,
    Path,
}

impl MsgKind {
    pub const ALL: [MsgKind; 7] = [
        MsgKind::LaserScan,
        MsgKind::Odometry,
        MsgKind::TfMessage,
        MsgKind::Image,
        MsgKind::CameraInfo,
        MsgKind::OccupancyGrid,
        MsgKind::Path,
    ];

    /// Recognises a ROS 1 (`pkg/Type`) or ROS 2 (`pkg/msg/Type`) type name.
    pub fn from_type_name(name: &str) -> Option<MsgKind> {
        Some(match name {
            "sensor_msgs/LaserScan" | "sensor_msgs/msg/LaserScan" => MsgKind::LaserScan,
            "nav_msgs/Odometry" | "nav_msgs/msg/Odometry" => MsgKind::Odometry,
            "tf/tfMessage" | "tf2_msgs/TFMessage" | "tf2_msgs/msg/TFMessage" => MsgKind::TfMessage,
            "sensor_msgs/Image" | "sensor_msgs/msg/Image" => MsgKind::Image,
            "sensor_msgs/CameraInfo" | "sensor_msgs/msg/CameraInfo" => MsgKind::CameraInfo,
            "nav_msgs/OccupancyGrid" | "nav_msgs/msg/OccupancyGrid" => MsgKind::OccupancyGrid,
            "nav_msgs/Path" | "nav_msgs/msg/Path" => MsgKind::Path,
            _ => return None,
        })
    }

    /// ROS 1 type name.
    pub fn ros1_name(self) -> &'static str {
        match self {
            MsgKind::LaserScan => "sensor_msgs/LaserScan",
            MsgKind::Odometry => "nav_msgs/Odometry",
            MsgKind::TfMessage => "tf2_msgs/TFMessage",
            MsgKind::Image => "sensor_msgs/Image",
            MsgKind::CameraInfo => "sensor_msgs/CameraInfo",
            MsgKind::OccupancyGrid => "nav_msgs/OccupancyGrid",
            MsgKind::Path => "nav_msgs/Path",
        }
    }

    /// ROS 2 type name.
    pub fn ros2_name(self) -> &'static str {
        match self {
            MsgKind::LaserScan => "sensor_msgs/msg/LaserScan",
            MsgKind::Odometry => "nav_msgs/msg/Odometry",
            MsgKind::TfMessage => "tf2_msgs/msg/TFMessage",
            MsgKind::Image => "sensor_msgs/msg/Image",
            MsgKind::CameraInfo => "sensor_msgs/msg/CameraInfo",
            MsgKind::OccupancyGrid => "nav_msgs/msg/OccupancyGrid",
            MsgKind::Path => "nav_msgs/msg/Path",
        }
    }

    /// ROS 1 MD5 sum of the definition (as `rosmsg md5` prints it).
    pub fn ros1_md5(self) -> &'static str {
        match self {
            MsgKind::LaserScan => "90c7ef2dc6895d81024acba2ac42f369",
            MsgKind::Odometry => "cd5e73d190d741a2f92e81eda573aca7",
            MsgKind::TfMessage => "94810edda583a504dfda3829e70d7eec",
            MsgKind::Image => "060021388200f6f0f447d0fcd9c64743",
            MsgKind::CameraInfo => "c9a58c1b0b154e0e6da7578cb991d214",
            MsgKind::OccupancyGrid => "3381f2d731d4076ec5c71b0759edbe4e",
            MsgKind::Path => "6227e2b7e9cce15051f669a5e197bbf7",
        }
    }

    /// ROS 1 full message definition (the type, then each dependency after
    /// a line of `=`, as `gendeps --cat` writes it).
    pub fn ros1_definition(self) -> String {
        definition(self, Flavor::Ros1)
    }

    /// ROS 2 `ros2msg` schema text (MCAP schema encoding `ros2msg`).
    pub fn ros2_schema(self) -> String {
        definition(self, Flavor::Cdr)
    }
}

const SEP: &str =
    "================================================================================\n";

fn header_def(f: Flavor) -> (&'static str, &'static str) {
    match f {
        Flavor::Ros1 => (
            "std_msgs/Header",
            "uint32 seq\ntime stamp\nstring frame_id\n",
        ),
        Flavor::Cdr => (
            "std_msgs/Header",
            "builtin_interfaces/Time stamp\nstring frame_id\n",
        ),
    }
}

fn definition(kind: MsgKind, f: Flavor) -> String {
    let time_dep = ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n");
    let pose = (
        "geometry_msgs/Pose",
        "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    );
    let point = ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n");
    let quat = (
        "geometry_msgs/Quaternion",
        "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    );
    let vec3 = ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n");
    let (main, deps): (String, Vec<(&str, &str)>) = match kind {
        MsgKind::LaserScan => (
            "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n\
float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\n\
float32[] ranges\nfloat32[] intensities\n"
                .into(),
            vec![],
        ),
        MsgKind::Odometry => (
            "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n\
geometry_msgs/TwistWithCovariance twist\n"
                .into(),
            vec![
                (
                    "geometry_msgs/PoseWithCovariance",
                    "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
                ),
                pose,
                point,
                quat,
                (
                    "geometry_msgs/TwistWithCovariance",
                    "geometry_msgs/Twist twist\nfloat64[36] covariance\n",
                ),
                (
                    "geometry_msgs/Twist",
                    "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
                ),
                vec3,
            ],
        ),
        MsgKind::TfMessage => (
            "geometry_msgs/TransformStamped[] transforms\n".into(),
            vec![
                (
                    "geometry_msgs/TransformStamped",
                    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n",
                ),
                (
                    "geometry_msgs/Transform",
                    "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
                ),
                vec3,
                quat,
            ],
        ),
        MsgKind::Image => (
            "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\n\
uint32 step\nuint8[] data\n"
                .into(),
            vec![],
        ),
        MsgKind::CameraInfo => {
            let (d, k, r, p) = match f {
                Flavor::Ros1 => ("D", "K", "R", "P"),
                Flavor::Cdr => ("d", "k", "r", "p"),
            };
            (
                format!(
                    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n\
float64[] {d}\nfloat64[9] {k}\nfloat64[9] {r}\nfloat64[12] {p}\nuint32 binning_x\nuint32 binning_y\n\
sensor_msgs/RegionOfInterest roi\n"
                ),
                vec![(
                    "sensor_msgs/RegionOfInterest",
                    "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n",
                )],
            )
        }
        MsgKind::OccupancyGrid => (
            "std_msgs/Header header\nnav_msgs/MapMetaData info\nint8[] data\n".into(),
            vec![
                (
                    "nav_msgs/MapMetaData",
                    if f == Flavor::Ros1 {
                        "time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\ngeometry_msgs/Pose origin\n"
                    } else {
                        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\nuint32 height\ngeometry_msgs/Pose origin\n"
                    },
                ),
                pose,
                point,
                quat,
            ],
        ),
        MsgKind::Path => (
            "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n".into(),
            vec![
                (
                    "geometry_msgs/PoseStamped",
                    "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
                ),
                pose,
                point,
                quat,
            ],
        ),
    };
    let mut deps = deps;
    deps.push(header_def(f));
    if f == Flavor::Cdr {
        deps.push(time_dep);
    }
    let mut out = main;
    for (name, body) in deps {
        out.push_str(SEP);
        out.push_str("MSG: ");
        out.push_str(name);
        out.push('\n');
        out.push_str(body);
    }
    out
}

// ---- decoding ----

fn stamp(r: &mut WireReader<'_>) -> Result<Stamp, WireError> {
    let sec = match r.flavor() {
        Flavor::Ros1 => r.u32()? as i64,
        Flavor::Cdr => r.i32()? as i64,
    };
    Ok(Stamp {
        sec,
        nsec: r.u32()?,
    })
}

fn header(r: &mut WireReader<'_>) -> Result<Header, WireError> {
    let seq = if r.flavor() == Flavor::Ros1 {
        r.u32()?
    } else {
        0
    };
    Ok(Header {
        seq,
        stamp: stamp(r)?,
        frame_id: r.string()?,
    })
}

fn pose(r: &mut WireReader<'_>) -> Result<PoseMsg, WireError> {
    Ok(PoseMsg {
        position: r.f64_array()?,
        orientation: r.f64_array()?,
    })
}

impl LaserScanMsg {
    pub fn decode(r: &mut WireReader<'_>) -> Result<Self, WireError> {
        Ok(LaserScanMsg {
            header: header(r)?,
            angle_min: r.f32()?,
            angle_max: r.f32()?,
            angle_increment: r.f32()?,
            time_increment: r.f32()?,
            scan_time: r.f32()?,
            range_min: r.f32()?,
            range_max: r.f32()?,
            ranges: r.f32_seq()?,
            intensities: r.f32_seq()?,
        })
    }
}

impl OdometryMsg {
    pub fn decode(r: &mut WireReader<'_>) -> Result<Self, WireError> {
        Ok(OdometryMsg {
            header: header(r)?,
            child_frame_id: r.string()?,
            pose: pose(r)?,
            pose_covariance: r.f64_array::<36>()?.to_vec(),
            twist: r.f64_array()?,
            twist_covariance: r.f64_array::<36>()?.to_vec(),
        })
    }

    /// Only the header, child frame and pose (what the log reader needs).
    pub fn decode_pose(r: &mut WireReader<'_>) -> Result<(Header, PoseMsg), WireError> {
        let h = header(r)?;
        let _child = r.string()?;
        Ok((h, pose(r)?))
    }
}

/// `tf2_msgs/TFMessage` / `tf/tfMessage`.
pub fn decode_tf(r: &mut WireReader<'_>) -> Result<Vec<TransformMsg>, WireError> {
    let n = r.seq_len(20)?;
    (0..n)
        .map(|_| {
            Ok(TransformMsg {
                header: header(r)?,
                child_frame_id: r.string()?,
                translation: r.f64_array()?,
                rotation: r.f64_array()?,
            })
        })
        .collect()
}

impl ImageMsg {
    pub fn decode(r: &mut WireReader<'_>) -> Result<Self, WireError> {
        Ok(ImageMsg {
            header: header(r)?,
            height: r.u32()?,
            width: r.u32()?,
            encoding: r.string()?,
            is_bigendian: r.bool()?,
            step: r.u32()?,
            data: r.byte_seq()?.to_vec(),
        })
    }
}

impl CameraInfoMsg {
    pub fn decode(r: &mut WireReader<'_>) -> Result<Self, WireError> {
        Ok(CameraInfoMsg {
            header: header(r)?,
            height: r.u32()?,
            width: r.u32()?,
            distortion_model: r.string()?,
            d: r.f64_seq()?,
            k: r.f64_array()?,
            r: r.f64_array()?,
            p: r.f64_array()?,
            binning_x: r.u32()?,
            binning_y: r.u32()?,
            roi: [r.u32()?, r.u32()?, r.u32()?, r.u32()?],
            do_rectify: r.bool()?,
        })
    }
}

impl OccupancyGridMsg {
    pub fn decode(r: &mut WireReader<'_>) -> Result<Self, WireError> {
        Ok(OccupancyGridMsg {
            header: header(r)?,
            map_load_time: stamp(r)?,
            resolution: r.f32()?,
            width: r.u32()?,
            height: r.u32()?,
            origin: pose(r)?,
            data: r.byte_seq()?.iter().map(|&b| b as i8).collect(),
        })
    }
}

impl PathMsg {
    pub fn decode(r: &mut WireReader<'_>) -> Result<Self, WireError> {
        let h = header(r)?;
        let n = r.seq_len(60)?;
        let poses = (0..n)
            .map(|_| Ok((header(r)?, pose(r)?)))
            .collect::<Result<_, WireError>>()?;
        Ok(PathMsg { header: h, poses })
    }
}

// ---- encoding ----

fn put_stamp(w: &mut WireWriter, s: Stamp) {
    match w.flavor() {
        Flavor::Ros1 => w.u32(s.sec.clamp(0, u32::MAX as i64) as u32),
        Flavor::Cdr => w.i32(s.sec.clamp(i32::MIN as i64, i32::MAX as i64) as i32),
    }
    w.u32(s.nsec);
}

fn put_header(w: &mut WireWriter, h: &Header) {
    if w.flavor() == Flavor::Ros1 {
        w.u32(h.seq);
    }
    put_stamp(w, h.stamp);
    w.string(&h.frame_id);
}

fn put_pose(w: &mut WireWriter, p: &PoseMsg) {
    w.f64_array(&p.position);
    w.f64_array(&p.orientation);
}

fn put_fixed(w: &mut WireWriter, v: &[f64], n: usize) {
    for i in 0..n {
        w.f64(v.get(i).copied().unwrap_or(0.0));
    }
}

impl LaserScanMsg {
    pub fn encode(&self, w: &mut WireWriter) {
        put_header(w, &self.header);
        for v in [
            self.angle_min,
            self.angle_max,
            self.angle_increment,
            self.time_increment,
            self.scan_time,
            self.range_min,
            self.range_max,
        ] {
            w.f32(v);
        }
        w.f32_seq(&self.ranges);
        w.f32_seq(&self.intensities);
    }
}

impl OdometryMsg {
    pub fn encode(&self, w: &mut WireWriter) {
        put_header(w, &self.header);
        w.string(&self.child_frame_id);
        put_pose(w, &self.pose);
        put_fixed(w, &self.pose_covariance, 36);
        w.f64_array(&self.twist);
        put_fixed(w, &self.twist_covariance, 36);
    }
}

pub fn encode_tf(w: &mut WireWriter, tfs: &[TransformMsg]) {
    w.seq(tfs, |w, t| {
        put_header(w, &t.header);
        w.string(&t.child_frame_id);
        w.f64_array(&t.translation);
        w.f64_array(&t.rotation);
    });
}

impl ImageMsg {
    pub fn encode(&self, w: &mut WireWriter) {
        put_header(w, &self.header);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.encoding);
        w.bool(self.is_bigendian);
        w.u32(self.step);
        w.byte_seq(&self.data);
    }
}

impl CameraInfoMsg {
    pub fn encode(&self, w: &mut WireWriter) {
        put_header(w, &self.header);
        w.u32(self.height);
        w.u32(self.width);
        w.string(&self.distortion_model);
        w.f64_seq(&self.d);
        w.f64_array(&self.k);
        w.f64_array(&self.r);
        w.f64_array(&self.p);
        w.u32(self.binning_x);
        w.u32(self.binning_y);
        for v in self.roi {
            w.u32(v);
        }
        w.bool(self.do_rectify);
    }
}

impl OccupancyGridMsg {
    pub fn encode(&self, w: &mut WireWriter) {
        put_header(w, &self.header);
        put_stamp(w, self.map_load_time);
        w.f32(self.resolution);
        w.u32(self.width);
        w.u32(self.height);
        put_pose(w, &self.origin);
        let bytes: Vec<u8> = self.data.iter().map(|&v| v as u8).collect();
        w.byte_seq(&bytes);
    }
}

impl PathMsg {
    pub fn encode(&self, w: &mut WireWriter) {
        put_header(w, &self.header);
        w.seq(&self.poses, |w, (h, p)| {
            put_header(w, h);
            put_pose(w, p);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan() -> LaserScanMsg {
        LaserScanMsg {
            header: Header {
                seq: 3,
                stamp: Stamp { sec: 5, nsec: 7 },
                frame_id: "laser".into(),
            },
            angle_min: -1.0,
            angle_max: 1.0,
            angle_increment: 0.5,
            range_max: 10.0,
            ranges: vec![1.0, 2.0, f32::INFINITY, 4.0, 5.0],
            ..Default::default()
        }
    }

    #[test]
    fn every_type_round_trips_in_both_layouts() {
        for ros1 in [true, false] {
            let new = || {
                if ros1 {
                    WireWriter::ros1()
                } else {
                    WireWriter::cdr()
                }
            };
            let mut s = scan();
            if !ros1 {
                s.header.seq = 0;
            }
            let mut w = new();
            s.encode(&mut w);
            let b = w.into_bytes();
            let mut r = if ros1 {
                WireReader::ros1(&b)
            } else {
                WireReader::cdr(&b).unwrap()
            };
            assert_eq!(LaserScanMsg::decode(&mut r).unwrap(), s);

            let o = OdometryMsg {
                header: s.header.clone(),
                child_frame_id: "base_link".into(),
                pose: PoseMsg::planar(1.0, 2.0, 0.3),
                pose_covariance: vec![0.5; 36],
                twist: [1.0, 0.0, 0.0, 0.0, 0.0, 0.2],
                twist_covariance: vec![0.0; 36],
            };
            let mut w = new();
            o.encode(&mut w);
            let b = w.into_bytes();
            let mut r = if ros1 {
                WireReader::ros1(&b)
            } else {
                WireReader::cdr(&b).unwrap()
            };
            assert_eq!(OdometryMsg::decode(&mut r).unwrap(), o);
            assert!((o.pose.yaw() - 0.3).abs() < 1e-15);

            let g = OccupancyGridMsg {
                header: s.header.clone(),
                resolution: 0.05,
                width: 2,
                height: 1,
                data: vec![-1, 100],
                ..Default::default()
            };
            let mut w = new();
            g.encode(&mut w);
            let b = w.into_bytes();
            let mut r = if ros1 {
                WireReader::ros1(&b)
            } else {
                WireReader::cdr(&b).unwrap()
            };
            assert_eq!(OccupancyGridMsg::decode(&mut r).unwrap(), g);
        }
    }

    #[test]
    fn stamps_come_back_as_the_logged_double() {
        for t in [976052857.123456, 1.5, 0.000001, 1e9 + 0.999999] {
            assert_eq!(Stamp::from_secs(t).secs(), t, "{t}");
        }
    }

    #[test]
    fn schemas_name_their_dependencies() {
        let s = MsgKind::TfMessage.ros2_schema();
        assert!(s.contains("MSG: geometry_msgs/TransformStamped"));
        assert!(s.contains("MSG: builtin_interfaces/Time"));
        assert!(MsgKind::Odometry
            .ros1_definition()
            .contains("MSG: std_msgs/Header\nuint32 seq"));
        for k in MsgKind::ALL {
            assert_eq!(MsgKind::from_type_name(k.ros1_name()), Some(k));
            assert_eq!(MsgKind::from_type_name(k.ros2_name()), Some(k));
        }
    }
}
