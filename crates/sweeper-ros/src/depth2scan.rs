//! `sweeper ros depth2scan`: a drop-in for depthimage_to_laserscan
//! (wiki.ros.org/depthimage_to_laserscan, ROS 1) on sweeper's depth-to-scan
//! conversion ([`DepthToScan`]), the same rows and beams as `sweeper
//! depth2scan`.
//!
//! The interface is the package's:
//! - `image` (sensor_msgs/Image, `16UC1` millimetres or `32FC1` metres) and
//!   its `camera_info` (sensor_msgs/CameraInfo). The package takes them with
//!   image_transport's CameraSubscriber, which reads the camera info from
//!   `camera_info` in the image topic's namespace: with `image` remapped to
//!   `/camera/depth/image_raw` the info comes from
//!   `/camera/depth/camera_info`. This node resolves it the same way (and a
//!   remapping of that resolved name still applies). An image is converted
//!   with the camera info of the same stamp, as CameraSubscriber's exact
//!   time synchroniser pairs them; up to [`PAIR_QUEUE`] of each wait for
//!   their partner.
//! - `scan` (sensor_msgs/LaserScan): the image's header with `frame_id` set
//!   to `~output_frame_id`.
//! - The package's private parameters and defaults (its `Depth.cfg`):
//!   `~scan_height` 1, `~scan_time` 1/30 s, `~range_min` 0.45 m,
//!   `~range_max` 10.0 m, `~output_frame_id` `camera_depth_frame`.
//!
//! Differences, on purpose: beams with no return are +∞ (REP 117, as
//! sweeper's scans), where the package leaves NaN; and the image is
//! subscribed from the start, where the package waits until `scan` has a
//! subscriber.

use std::collections::VecDeque;

use roslibrust::codegen::integral_types::Time;
use roslibrust::ros1::Publisher;
use sweeper_sense::depth::{CameraIntrinsics, DepthToScan, DepthToScanConfig, ScanRows};
use sweeper_sense::LaserScan;

use crate::args::NodeArgs;
use crate::convert::{self, DepthFrame};
use crate::error::RosError;
use crate::lifecycle::{self, fatal, spawn_type_watch, Lifecycle, Throttle};
use crate::msgs::sensor_msgs;
use crate::node;
use crate::params::Params;

/// The node's default name, the package's.
pub const NODE_NAME: &str = "depthimage_to_laserscan";

/// Images (and camera infos) kept waiting for their partner of the same
/// stamp (the package subscribes with a queue of 10).
pub const PAIR_QUEUE: usize = 10;

/// The node's settings; defaults are depthimage_to_laserscan's (`Depth.cfg`).
#[derive(Debug, Clone, PartialEq)]
pub struct Depth2ScanNodeConfig {
    /// `~scan_height`: image rows per beam, chosen as the package does
    /// (default 1).
    pub scan_height: u32,
    /// `~scan_time`: seconds between scans, copied into each scan (default
    /// 1/30).
    pub scan_time_s: f64,
    /// `~range_min`, metres (default 0.45).
    pub range_min_m: f64,
    /// `~range_max`, metres (default 10.0).
    pub range_max_m: f64,
    /// `~output_frame_id` (default `camera_depth_frame`).
    pub output_frame_id: String,
}

impl Default for Depth2ScanNodeConfig {
    fn default() -> Self {
        Depth2ScanNodeConfig {
            scan_height: 1,
            scan_time_s: 1.0 / 30.0,
            range_min_m: 0.45,
            range_max_m: 10.0,
            output_frame_id: "camera_depth_frame".into(),
        }
    }
}

const KEYS: &[&str] = &[
    "scan_height",
    "scan_time",
    "range_min",
    "range_max",
    "output_frame_id",
];

impl Depth2ScanNodeConfig {
    /// The configuration from the node's parameters, with warnings about
    /// parameters it does not know.
    pub fn from_params(p: &Params) -> Result<(Self, Vec<String>), RosError> {
        let d = Depth2ScanNodeConfig::default();
        let scan_height = p.int_or("scan_height", i64::from(d.scan_height), 1)?;
        let cfg = Depth2ScanNodeConfig {
            scan_height: u32::try_from(scan_height).map_err(|_| RosError::Param {
                name: "~scan_height".into(),
                problem: format!("{scan_height} rows is more than any image has"),
            })?,
            scan_time_s: p.non_negative_or("scan_time", d.scan_time_s)?,
            range_min_m: p.non_negative_or("range_min", d.range_min_m)?,
            range_max_m: p.non_negative_or("range_max", d.range_max_m)?,
            output_frame_id: p.str_or("output_frame_id", &d.output_frame_id)?,
        };
        if cfg.range_max_m < cfg.range_min_m {
            return Err(RosError::Param {
                name: "~range_max".into(),
                problem: format!(
                    "{} m is below ~range_min {} m",
                    cfg.range_max_m, cfg.range_min_m
                ),
            });
        }
        let warnings = p
            .unknown_keys(KEYS)
            .map(|k| format!("unknown parameter ~{k}; ignored"))
            .collect();
        Ok((cfg, warnings))
    }

    /// The conversion's settings: the package's rows and one beam per
    /// column, as `sweeper depth2scan` without `--first-row`,
    /// `--center-rows` or `--beams`.
    pub fn scan_config(&self) -> DepthToScanConfig {
        DepthToScanConfig {
            range_min_m: self.range_min_m,
            range_max_m: self.range_max_m,
            rows: ScanRows::Ros {
                scan_height: self.scan_height,
            },
            beams: None,
        }
    }
}

/// The camera info topic image_transport's CameraSubscriber reads for an
/// image topic: `camera_info` beside it (in its parent namespace).
pub fn camera_info_topic(image_topic: &str) -> String {
    match image_topic.rsplit_once('/') {
        Some(("", _)) | None => "/camera_info".into(),
        Some((ns, _)) => format!("{ns}/camera_info"),
    }
}

/// Pairs images with the camera info of the same stamp.
#[derive(Default)]
struct Pairing {
    images: VecDeque<sensor_msgs::Image>,
    infos: VecDeque<sensor_msgs::CameraInfo>,
    /// Images pushed out unpaired.
    dropped: u64,
}

impl Pairing {
    fn image(
        &mut self,
        m: sensor_msgs::Image,
    ) -> Option<(sensor_msgs::Image, sensor_msgs::CameraInfo)> {
        if let Some(i) = self
            .infos
            .iter()
            .position(|c| c.header.stamp == m.header.stamp)
        {
            let info = self.infos.remove(i)?;
            // Older infos can no longer pair (stamps only grow).
            self.infos.drain(..i);
            return Some((m, info));
        }
        self.images.push_back(m);
        if self.images.len() > PAIR_QUEUE {
            self.images.pop_front();
            self.dropped += 1;
        }
        None
    }

    fn info(
        &mut self,
        c: sensor_msgs::CameraInfo,
    ) -> Option<(sensor_msgs::Image, sensor_msgs::CameraInfo)> {
        if let Some(i) = self
            .images
            .iter()
            .position(|m| m.header.stamp == c.header.stamp)
        {
            let image = self.images.remove(i)?;
            self.dropped += i as u64;
            self.images.drain(..i);
            return Some((image, c));
        }
        self.infos.push_back(c);
        if self.infos.len() > PAIR_QUEUE {
            self.infos.pop_front();
        }
        None
    }
}

/// The conversion of the last camera seen (rebuilt when it changes).
struct Converter {
    cfg: Depth2ScanNodeConfig,
    prepared: Option<(CameraIntrinsics, DepthToScan)>,
}

impl Converter {
    fn scan(
        &mut self,
        image: &sensor_msgs::Image,
        info: &sensor_msgs::CameraInfo,
    ) -> Result<LaserScan, String> {
        let camera = convert::camera_of(info).map_err(|e| format!("camera_info: {e}"))?;
        if self.prepared.as_ref().is_none_or(|(c, _)| *c != camera) {
            let conv = DepthToScan::new(&camera, &self.cfg.scan_config())
                .map_err(|e| format!("camera_info: {e}"))?;
            self.prepared = Some((camera, conv));
        }
        let Some((_, conv)) = &self.prepared else {
            return Err("no conversion prepared".into());
        };
        let frame = convert::depth_frame_of(image)?;
        match frame {
            DepthFrame::Millimetres(mm) => conv.convert_mm(&mm),
            DepthFrame::Metres(m) => conv.convert(&m),
        }
        .map_err(|e| e.to_string())
    }

    fn message(&self, scan: &LaserScan, stamp: &Time) -> sensor_msgs::LaserScan {
        let mut m = convert::scan_msg(
            scan,
            &self.cfg.output_frame_id,
            0.0,
            self.cfg.scan_time_s as f32,
        );
        // The image's stamp exactly (seconds as f64 would lose nanoseconds).
        m.header.stamp = stamp.clone();
        m
    }
}

/// Counts reported at the end.
#[derive(Debug, Default)]
struct Stats {
    images: u64,
    infos: u64,
    scans: u64,
    failed: u64,
    unpaired: u64,
    lagged: u64,
}

/// Runs the node until SIGINT/SIGTERM; returns the final counts.
pub fn run(args: &NodeArgs) -> Result<String, RosError> {
    lifecycle::run(args, run_async(args))
}

async fn run_async(args: &NodeArgs) -> Result<String, RosError> {
    let mut life = Lifecycle::new();
    let Some((nh, params, _clock)) = life.start(args).await? else {
        return Ok("stopped before the master was reached".into());
    };
    let (cfg, warnings) = Depth2ScanNodeConfig::from_params(&params)?;
    lifecycle::warn_all(args, &warnings);
    let mw = |what: &str, e: roslibrust::ros1::NodeError| RosError::middleware(what, e);
    let image_topic = args.resolve("image");
    let info_topic = args.resolve(&camera_info_topic(&image_topic));
    let scan_topic = args.resolve("scan");
    let scan_pub: Publisher<sensor_msgs::LaserScan> = nh
        .advertise(&scan_topic, 10, false)
        .await
        .map_err(|e| mw("advertising scan", e))?;
    let mut images = nh
        .subscribe::<sensor_msgs::Image>(&image_topic, PAIR_QUEUE)
        .await
        .map_err(|e| mw("subscribing to image", e))?;
    let mut infos = nh
        .subscribe::<sensor_msgs::CameraInfo>(&info_topic, PAIR_QUEUE)
        .await
        .map_err(|e| mw("subscribing to camera_info", e))?;

    let mut tasks = tokio::task::JoinSet::new();
    // A publisher of another type on the topics read is an error, not a wait.
    {
        let (nh, it, ct) = (nh.clone(), image_topic.clone(), info_topic.clone());
        spawn_type_watch(&mut tasks, life.fatal_tx(), move || {
            let (nh, it, ct) = (nh.clone(), it.clone(), ct.clone());
            async move {
                node::check_topic_type::<sensor_msgs::Image>(&nh, &it).await?;
                node::check_topic_type::<sensor_msgs::CameraInfo>(&nh, &ct).await
            }
        });
    }
    let stats = std::sync::Arc::new(std::sync::Mutex::new(Stats::default()));
    {
        let tx = life.fatal_tx();
        let stats = stats.clone();
        let mut conv = Converter {
            cfg: cfg.clone(),
            prepared: None,
        };
        let name = args.name.clone();
        tasks.spawn(async move {
            let mut pairing = Pairing::default();
            let mut complaint = Throttle::default();
            let mut unpaired = Throttle::default();
            let mut reported_unpaired = 0;
            loop {
                let pair = tokio::select! {
                    m = images.next() => match m {
                        Some(Ok(m)) => {
                            bump(&stats, |s| s.images += 1);
                            pairing.image(m)
                        }
                        Some(Err(e)) => { lagged(&stats, &e); None }
                        None => return,
                    },
                    m = infos.next() => match m {
                        Some(Ok(m)) => {
                            bump(&stats, |s| s.infos += 1);
                            pairing.info(m)
                        }
                        Some(Err(e)) => { lagged(&stats, &e); None }
                        None => return,
                    },
                };
                bump(&stats, |s| s.unpaired = pairing.dropped);
                let Some((image, info)) = pair else { continue };
                match conv.scan(&image, &info) {
                    Ok(scan) => {
                        let msg = conv.message(&scan, &image.header.stamp);
                        if let Err(e) = scan_pub.publish(&msg).await {
                            fatal(&tx, RosError::middleware("publishing scan", e));
                            return;
                        }
                        bump(&stats, |s| s.scans += 1);
                    }
                    Err(e) => {
                        bump(&stats, |s| s.failed += 1);
                        complaint.say(|| {
                            format!("error: {name}: could not convert the depth image to a scan: {e}")
                        });
                    }
                }
                let dropped = pairing.dropped;
                if dropped > reported_unpaired {
                    unpaired.say(|| {
                        format!("warning: {name}: {dropped} images so far had no camera_info of the same stamp")
                    });
                    reported_unpaired = dropped;
                }
            }
        });
    }
    eprintln!(
        "note: {} ready: depth images on {image_topic} with {info_topic}, scans on {scan_topic}",
        args.name
    );
    let result = life.until_stopped().await;
    tasks.abort_all();
    while tasks.join_next().await.is_some() {}
    drop(nh);
    result?;
    let s = stats.lock().unwrap_or_else(|p| p.into_inner());
    Ok(format!(
        "{} images and {} camera infos received, {} scans published, {} images not converted, {} without a camera_info of their stamp, {} skipped by the client's queue",
        s.images, s.infos, s.scans, s.failed, s.unpaired, s.lagged
    ))
}

fn bump(stats: &std::sync::Mutex<Stats>, f: impl FnOnce(&mut Stats)) {
    f(&mut stats.lock().unwrap_or_else(|p| p.into_inner()));
}

fn lagged(stats: &std::sync::Mutex<Stats>, e: &impl std::fmt::Display) {
    if let Some(n) = node::lagged_count(e) {
        bump(stats, |s| s.lagged += n);
    } else {
        eprintln!("warning: a depth image or camera_info message: {e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;

    #[test]
    fn the_packages_parameters_and_defaults() {
        let (d, w) = Depth2ScanNodeConfig::from_params(&Params::default()).unwrap();
        assert_eq!(d, Depth2ScanNodeConfig::default());
        assert!(w.is_empty());
        assert_eq!(d.scan_config(), DepthToScanConfig::default());
        let (c, w) = Depth2ScanNodeConfig::from_params(&Params::from_pairs(&[
            ("scan_height", ParamValue::Int(5)),
            ("range_min", ParamValue::Double(0.8)),
            ("range_max", ParamValue::Int(6)),
            ("output_frame_id", ParamValue::Str("kinect".into())),
            ("scan_offset", ParamValue::Double(0.5)),
        ]))
        .unwrap();
        assert_eq!(c.scan_height, 5);
        assert_eq!((c.range_min_m, c.range_max_m), (0.8, 6.0));
        assert_eq!(c.output_frame_id, "kinect");
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("~scan_offset"), "{w:?}");
        for (k, v) in [
            ("scan_height", ParamValue::Int(0)),
            ("range_min", ParamValue::Double(-1.0)),
            ("range_max", ParamValue::Double(0.1)),
            ("output_frame_id", ParamValue::Int(3)),
        ] {
            let e = Depth2ScanNodeConfig::from_params(&Params::from_pairs(&[(k, v)]))
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("~{k}")), "{e}");
        }
    }

    #[test]
    fn camera_info_sits_beside_the_image_topic() {
        assert_eq!(camera_info_topic("/image"), "/camera_info");
        assert_eq!(
            camera_info_topic("/camera/depth/image_raw"),
            "/camera/depth/camera_info"
        );
    }

    fn stamped_image(secs: i32) -> sensor_msgs::Image {
        sensor_msgs::Image {
            header: convert::header("cam", f64::from(secs)),
            ..Default::default()
        }
    }

    fn stamped_info(secs: i32) -> sensor_msgs::CameraInfo {
        sensor_msgs::CameraInfo {
            header: convert::header("cam", f64::from(secs)),
            ..Default::default()
        }
    }

    #[test]
    fn images_pair_with_the_camera_info_of_their_stamp() {
        let mut p = Pairing::default();
        assert!(p.image(stamped_image(1)).is_none());
        assert!(p.image(stamped_image(2)).is_none());
        // The info of 2 pairs with image 2; image 1 can no longer pair.
        let (i, c) = p.info(stamped_info(2)).unwrap();
        assert_eq!((i.header.stamp.secs, c.header.stamp.secs), (2, 2));
        assert_eq!(p.dropped, 1);
        assert!(p.images.is_empty());
        // Info first, then its image.
        assert!(p.info(stamped_info(3)).is_none());
        assert!(p.image(stamped_image(3)).is_some());
        // Unpaired images beyond the queue are dropped and counted.
        for t in 10..(10 + PAIR_QUEUE as i32 + 2) {
            assert!(p.image(stamped_image(t)).is_none());
        }
        assert_eq!(p.dropped, 3);
    }
}
