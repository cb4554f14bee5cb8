//! `sweeper ros slam`: a drop-in for slam_gmapping (wiki.ros.org/gmapping)
//! on sweeper's online SLAM ([`OnlineSlam`]).
//!
//! The interface is slam_gmapping's: scans on `scan`; odometry from tf
//! (`~odom_frame` → `~base_frame`, and `~base_frame` → the scan's frame for
//! the laser's mounting), or from `odom` (nav_msgs/Odometry) with
//! `~odom_source:=topic`; the map on `map` (latched) and `map_metadata`
//! every `~map_update_interval` seconds of scan time; `~map_frame` →
//! `~odom_frame` on tf every `~transform_publish_period`; the map served as
//! `dynamic_map`. slam_gmapping's private parameters set the filter through
//! sweeper's parameter registry (the same names, [`sweeper_slam::params`]),
//! so sweeper's own (loop closure, …) are set the same way.
//!
//! Each scan waits for the tf it needs, as slam_gmapping's tf message
//! filter does; scans that arrive while the queue (`~scan_queue`) is full
//! push out the oldest, and those drops are counted and reported. Every
//! scan processed is fed exactly as `sweeper slam` feeds a log (its
//! odometry, then the scan), so the same messages give the same map.
//!
//! The map is built off the scan path: when one is due, the SLAM thread
//! takes a snapshot of what it is made from ([`MapSnapshot`]: the back
//! end with its pending scans fed, or the best particle's map) and a map
//! thread settles the graph, rebuilds the grid and publishes it, while
//! scans go on being processed. A map build costs more as the map grows,
//! so the map thread's share of the wall time is bounded
//! (`~map_time_share`), and a periodic snapshot is only taken when the map
//! thread is free to build it.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use roslibrust::ros1::Publisher;
use sweeper_map::Pose2;
use sweeper_sense::LaserScan;
use sweeper_slam::{MapSnapshot, OnlineSlam, SlamConfig};

use crate::args::NodeArgs;
use crate::convert;
use crate::error::RosError;
use crate::lifecycle::{self, fatal, spawn_type_watch, Lifecycle, Throttle};
use crate::msgs::{nav_msgs, sensor_msgs, tf2_msgs};
use crate::node;
use crate::params::{ParamValue, Params};
use crate::tf::{TfBuffer, TfError};

/// The node's default name, slam_gmapping's.
pub const NODE_NAME: &str = "slam_gmapping";

/// slam_gmapping's parameters that sweeper's filter has no use for: read,
/// reported once, and otherwise ignored.
const UNUSED_GMAPPING: &[&str] = &[
    "throttle_scans",
    "temporalUpdate",
    "minRange",
    "xmin",
    "ymin",
    "xmax",
    "ymax",
    "lskip",
    "llsamplerange",
    "llsamplestep",
    "lasamplerange",
    "lasamplestep",
    "occ_thresh",
    "tf_delay",
    "debug",
];

/// The node's own settings; the filter's are in `slam`.
#[derive(Debug, Clone, PartialEq)]
pub struct SlamNodeConfig {
    /// `~base_frame` (slam_gmapping: `base_link`).
    pub base_frame: String,
    /// `~odom_frame` (slam_gmapping: `odom`).
    pub odom_frame: String,
    /// `~map_frame` (slam_gmapping: `map`).
    pub map_frame: String,
    /// `~map_update_interval`: seconds of scan time between map
    /// publications (slam_gmapping: 5.0).
    pub map_update_interval_s: f64,
    /// `~transform_publish_period`: seconds between map → odom broadcasts,
    /// 0 for none (slam_gmapping: 0.05).
    pub transform_publish_period_s: f64,
    /// `~scan_queue`: scans waiting for processing or tf before the oldest
    /// is dropped (slam_gmapping's tf message filter holds 5).
    pub scan_queue: usize,
    /// `~map_time_share`: the largest share of wall time that building maps
    /// may take. A map costs more as the map grows (slam_gmapping, too,
    /// rebuilds it from the whole trajectory), so when scans come faster
    /// than `~map_update_interval` allows at that cost (a bag played fast,
    /// a big building) the next map waits until this share is respected,
    /// leaving the rest of a shared core to the scans (sweeper's; 0.25).
    pub map_time_share: f64,
    /// `~map_nice`: the map thread's nice value (0–19; Linux, where it is
    /// per thread). On a core shared with the SLAM thread the scheduler
    /// then gives the scans about three quarters of the time while a map is
    /// built (CFS weights 1024 : 335 at 5), instead of half, and the map
    /// still gets its share on a busy machine (sweeper's; 5).
    pub map_nice: i32,
    /// `~idle_map`: wall seconds with no scan waiting after which the map
    /// of every scan so far is published, if newer than the last one (so
    /// the end of a bag or a robot at rest shows the whole map; sweeper's).
    pub idle_map_s: f64,
    /// `~odom_source`: odometry from `tf` (slam_gmapping) or the `odom`
    /// topic (`topic`).
    pub odom_from_topic: bool,
    /// `~seed`: the particle filter's random seed (sweeper's; `sweeper slam
    /// --seed`, default 1).
    pub seed: u64,
    pub slam: SlamConfig,
}

impl Default for SlamNodeConfig {
    fn default() -> Self {
        SlamNodeConfig {
            base_frame: "base_link".into(),
            odom_frame: "odom".into(),
            map_frame: "map".into(),
            map_update_interval_s: 5.0,
            transform_publish_period_s: 0.05,
            scan_queue: 5,
            map_time_share: 0.25,
            map_nice: 5,
            idle_map_s: 1.0,
            odom_from_topic: false,
            seed: 1,
            slam: SlamConfig::default(),
        }
    }
}

impl SlamNodeConfig {
    /// The configuration from the node's parameters; returns it with the
    /// warnings about parameters it did not use.
    pub fn from_params(p: &Params) -> Result<(SlamNodeConfig, Vec<String>), RosError> {
        let d = SlamNodeConfig::default();
        let mut warnings = Vec::new();
        let bad = |name: &str, problem: String| RosError::Param {
            name: format!("~{name}"),
            problem,
        };
        let count = |name: &str, default: usize| -> Result<usize, RosError> {
            match p.private.get(name) {
                None => Ok(default),
                Some(ParamValue::Int(i)) if *i >= 1 => Ok(*i as usize),
                Some(v) => Err(bad(name, format!("expected a whole number ≥ 1, got {v}"))),
            }
        };
        let non_negative = |name: &str, default: f64| -> Result<f64, RosError> {
            let v = p.f64_or(name, default)?;
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(bad(name, format!("expected a number ≥ 0, got {v}")))
            }
        };
        let odom_source = p.str_or("odom_source", "tf")?;
        let odom_from_topic = match odom_source.as_str() {
            "tf" => false,
            "topic" => true,
            o => return Err(bad("odom_source", format!("expected tf or topic, got {o}"))),
        };
        let seed = match p.private.get("seed") {
            None => d.seed,
            Some(ParamValue::Int(i)) if *i >= 0 => *i as u64,
            Some(v) => return Err(bad("seed", format!("expected a whole number ≥ 0, got {v}"))),
        };
        let node_keys = [
            "base_frame",
            "odom_frame",
            "map_frame",
            "map_update_interval",
            "transform_publish_period",
            "scan_queue",
            "idle_map",
            "map_time_share",
            "map_nice",
            "odom_source",
            "seed",
        ];
        let mut slam = SlamConfig::default();
        for (k, v) in &p.private {
            if node_keys.contains(&k.as_str()) {
                continue;
            }
            if sweeper_slam::params::find(k).is_some() {
                slam.set(k, &v.to_string())
                    .map_err(|e| bad(k, e.to_string()))?;
            } else if UNUSED_GMAPPING.contains(&k.as_str()) {
                warnings.push(format!(
                    "parameter ~{k} is slam_gmapping's but sweeper's filter does not use it; ignored"
                ));
            } else {
                warnings.push(format!("unknown parameter ~{k}; ignored"));
            }
        }
        let cfg = SlamNodeConfig {
            base_frame: p.str_or("base_frame", &d.base_frame)?,
            odom_frame: p.str_or("odom_frame", &d.odom_frame)?,
            map_frame: p.str_or("map_frame", &d.map_frame)?,
            map_update_interval_s: non_negative("map_update_interval", d.map_update_interval_s)?,
            transform_publish_period_s: non_negative(
                "transform_publish_period",
                d.transform_publish_period_s,
            )?,
            scan_queue: count("scan_queue", d.scan_queue)?,
            map_time_share: {
                let v = p.f64_or("map_time_share", d.map_time_share)?;
                if !(v > 0.0 && v <= 1.0) {
                    return Err(bad(
                        "map_time_share",
                        format!("expected a share in (0, 1], got {v}"),
                    ));
                }
                v
            },
            map_nice: match p.private.get("map_nice") {
                None => d.map_nice,
                Some(ParamValue::Int(i)) if (0..=19).contains(i) => *i as i32,
                Some(v) => return Err(bad("map_nice", format!("expected 0 to 19, got {v}"))),
            },
            idle_map_s: non_negative("idle_map", d.idle_map_s)?,
            odom_from_topic,
            seed,
            slam,
        };
        Ok((cfg, warnings))
    }
}

/// A scan waiting for its turn.
struct QueuedScan {
    stamp_s: f64,
    frame: String,
    scan: LaserScan,
}

#[derive(Default)]
struct ScanQueue {
    items: VecDeque<QueuedScan>,
    /// When the queue last became empty.
    idle_since: Option<Instant>,
}

/// What the node counts; reported at the end and on drops.
#[derive(Debug, Default)]
pub struct SlamNodeStats {
    pub received: AtomicU64,
    pub processed: AtomicU64,
    /// Pushed out of a full queue (or skipped by the client's own buffer).
    pub dropped: AtomicU64,
    /// Older than the tf cache, or out of time order.
    pub skipped: AtomicU64,
    pub map_updates: AtomicU64,
    /// Wall milliseconds per scan processed (all the SLAM thread does for
    /// it, a map snapshot included), and per map built (on the map thread).
    pub scan_ms: Mutex<Vec<f64>>,
    pub map_ms: Mutex<Vec<f64>>,
}

/// The median and the 99th percentile (nearest rank) of `v`.
fn median_p99(v: &[f64]) -> Option<(f64, f64)> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let rank = |q: f64| s[((q * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1];
    Some((rank(0.5), rank(0.99)))
}

impl SlamNodeStats {
    fn get(c: &AtomicU64) -> u64 {
        c.load(Ordering::Relaxed)
    }

    /// One line: received, processed, dropped, skipped, map updates, and
    /// the wall time per scan and per map.
    pub fn summary(&self) -> String {
        let t = |v: &Mutex<Vec<f64>>| {
            median_p99(&lock(v)).map_or("-".to_string(), |(m, p)| {
                format!("median {m:.1} ms, p99 {p:.1} ms")
            })
        };
        format!(
            "{} scans received, {} processed, {} dropped (queue full), {} skipped (no tf or out of order), {} map updates; per scan {}; per map {}",
            Self::get(&self.received),
            Self::get(&self.processed),
            Self::get(&self.dropped),
            Self::get(&self.skipped),
            Self::get(&self.map_updates),
            t(&self.scan_ms),
            t(&self.map_ms),
        )
    }
}

/// A map to build: the snapshot, and the stamp of its last scan.
struct MapJob {
    snapshot: MapSnapshot,
    stamp_s: f64,
}

/// The hand-over between the SLAM thread and the map thread.
#[derive(Default)]
struct MapState {
    /// The newest snapshot not yet taken up (a newer one replaces it).
    job: Option<MapJob>,
    /// The map thread is building a map.
    building: bool,
    /// When the next periodic map may start (`~map_time_share`).
    next_at: Option<Instant>,
}

impl MapState {
    /// Whether a periodic snapshot would be built right away.
    fn ready(&self) -> bool {
        !self.building && self.job.is_none() && self.next_at.is_none_or(|t| Instant::now() >= t)
    }
}

struct Shared {
    cfg: SlamNodeConfig,
    queue: Mutex<ScanQueue>,
    wake: Condvar,
    maps: Mutex<MapState>,
    map_wake: Condvar,
    tf: Arc<Mutex<TfBuffer>>,
    map_to_odom: Mutex<Option<Pose2>>,
    map: Mutex<Option<nav_msgs::OccupancyGrid>>,
    stop: AtomicBool,
    stats: SlamNodeStats,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Shared {
    fn new(cfg: SlamNodeConfig) -> Shared {
        Shared {
            cfg,
            queue: Mutex::new(ScanQueue::default()),
            wake: Condvar::new(),
            maps: Mutex::new(MapState::default()),
            map_wake: Condvar::new(),
            tf: Arc::new(Mutex::new(TfBuffer::default())),
            map_to_odom: Mutex::new(None),
            map: Mutex::new(None),
            stop: AtomicBool::new(false),
            stats: SlamNodeStats::default(),
        }
    }

    fn push_scan(&self, s: QueuedScan) {
        self.stats.received.fetch_add(1, Ordering::Relaxed);
        let mut q = lock(&self.queue);
        q.items.push_back(s);
        while q.items.len() > self.cfg.scan_queue {
            q.items.pop_front();
            self.stats.dropped.fetch_add(1, Ordering::Relaxed);
        }
        // The oldest scan waiting keeps the tf it needs.
        lock(&self.tf).hold(q.items.front().map(|s| s.stamp_s));
        q.idle_since = None;
        self.wake.notify_one();
    }
}

/// The publishers the worker thread uses.
struct MapOut {
    rt: tokio::runtime::Handle,
    map: Publisher<nav_msgs::OccupancyGrid>,
    metadata: Publisher<nav_msgs::MapMetaData>,
}

impl MapOut {
    /// Builds and publishes the map of `job`; returns the wall time the
    /// build took.
    fn publish(&self, shared: &Shared, job: MapJob) -> Result<Duration, RosError> {
        let t0 = Instant::now();
        let Some(grid) = job.snapshot.build() else {
            return Ok(t0.elapsed());
        };
        let took = t0.elapsed();
        lock(&shared.stats.map_ms).push(1e3 * took.as_secs_f64());
        let msg = convert::grid_msg(&grid, &shared.cfg.map_frame, job.stamp_s);
        self.rt
            .block_on(self.metadata.publish(&msg.info))
            .map_err(|e| RosError::middleware("publishing map_metadata", e))?;
        self.rt
            .block_on(self.map.publish(&msg))
            .map_err(|e| RosError::middleware("publishing map", e))?;
        *lock(&shared.map) = Some(msg);
        shared.stats.map_updates.fetch_add(1, Ordering::Relaxed);
        Ok(took)
    }
}

/// The odometry and laser mounting a scan needs, from tf.
fn scan_tf(shared: &Shared, s: &QueuedScan) -> Result<(Pose2, Pose2), TfError> {
    let tf = lock(&shared.tf);
    let c = &shared.cfg;
    let odom = tf.lookup(&c.odom_frame, &c.base_frame, s.stamp_s)?;
    let laser = if s.frame.is_empty() || s.frame.trim_start_matches('/') == c.base_frame {
        Pose2::IDENTITY
    } else {
        tf.lookup(&c.base_frame, &s.frame, s.stamp_s)?
    };
    Ok((odom, laser))
}

/// The map thread: builds and publishes each snapshot handed over, then
/// waits as `~map_time_share` asks before the next periodic one.
fn mapper(shared: &Shared, out: &MapOut) -> Result<(), RosError> {
    lower_priority(shared.cfg.map_nice);
    loop {
        let mut st = lock(&shared.maps);
        let job = loop {
            if shared.stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            if let Some(job) = st.job.take() {
                break job;
            }
            st = shared
                .map_wake
                .wait_timeout(st, Duration::from_millis(50))
                .unwrap_or_else(|p| p.into_inner())
                .0;
        };
        st.building = true;
        drop(st);
        let built = out.publish(shared, job);
        let mut st = lock(&shared.maps);
        st.building = false;
        let took = built?;
        st.next_at = Some(Instant::now() + took.mul_f64(1.0 / shared.cfg.map_time_share - 1.0));
    }
}

/// Sets the calling thread's nice value to `nice` (`~map_nice`), on Linux;
/// a refusal is a warning, not an error.
fn lower_priority(nice: i32) {
    #[cfg(target_os = "linux")]
    if nice > 0 {
        let tid = rustix::thread::gettid();
        if let Err(e) = rustix::process::setpriority_process(Some(tid), nice) {
            eprintln!("warning: the map thread's nice value stays as it was ({e})");
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = nice;
}

/// Hands the map of everything `slam` has seen (its last scan at
/// `stamp_s`) to the map thread.
fn hand_over(shared: &Shared, slam: &OnlineSlam, stamp_s: f64) {
    let job = MapJob {
        snapshot: slam.map_snapshot(),
        stamp_s,
    };
    lock(&shared.maps).job = Some(job);
    shared.map_wake.notify_one();
}

/// The SLAM thread: takes scans in order once their tf is there, runs the
/// filter, keeps map → odom current and hands maps to the map thread.
fn worker(shared: &Shared) -> Result<(), RosError> {
    let cfg = &shared.cfg;
    let mut slam = OnlineSlam::new(cfg.slam.clone(), cfg.seed);
    let mut last_scan_s: Option<f64> = None;
    // The stamp of the last scan whose map was handed over.
    let mut last_map_s: Option<f64> = None;
    let mut tf_wait = Throttle::default();
    let mut drop_report = Throttle::default();
    let mut reported_drops = 0;
    loop {
        let mut q = lock(&shared.queue);
        let next = loop {
            if shared.stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            let Some(front) = q.items.front() else {
                let idle = *q.idle_since.get_or_insert_with(Instant::now);
                if let Some(t) = last_scan_s {
                    if last_map_s != Some(t) && idle.elapsed().as_secs_f64() >= cfg.idle_map_s {
                        drop(q);
                        hand_over(shared, &slam, t);
                        last_map_s = Some(t);
                        q = lock(&shared.queue);
                        continue;
                    }
                }
                q = shared
                    .wake
                    .wait_timeout(q, Duration::from_millis(50))
                    .unwrap_or_else(|p| p.into_inner())
                    .0;
                continue;
            };
            if last_scan_s.is_some_and(|t| front.stamp_s <= t) {
                q.items.pop_front();
                shared.stats.skipped.fetch_add(1, Ordering::Relaxed);
                continue;
            }
            lock(&shared.tf).hold(Some(front.stamp_s));
            match scan_tf(shared, front) {
                Ok(tfs) => break (q.items.pop_front(), tfs),
                Err(TfError::TooOld { edge, oldest_s }) => {
                    let s = q.items.pop_front();
                    shared.stats.skipped.fetch_add(1, Ordering::Relaxed);
                    eprintln!(
                        "warning: scan at {:.3} s skipped: {edge} is kept only from {oldest_s:.3} s",
                        s.map_or(0.0, |s| s.stamp_s)
                    );
                }
                Err(e) => {
                    let wait = if matches!(e, TfError::NotYet { .. }) {
                        2
                    } else {
                        20
                    };
                    if !matches!(e, TfError::NotYet { .. }) {
                        tf_wait.say(|| {
                            format!(
                                "warning: waiting for tf for the scan at {:.3} s: {e}",
                                front.stamp_s
                            )
                        });
                    }
                    q = shared
                        .wake
                        .wait_timeout(q, Duration::from_millis(wait))
                        .unwrap_or_else(|p| p.into_inner())
                        .0;
                }
            }
        };
        lock(&shared.tf).hold(q.items.front().map(|s| s.stamp_s));
        drop(q);
        let (Some(s), (odom, laser)) = next else {
            continue;
        };
        let t0 = Instant::now();
        slam.set_laser_offset(laser);
        slam.push_odometry(s.stamp_s, odom)?;
        let pose = slam.push_scan(s.stamp_s, &s.scan)?;
        last_scan_s = Some(s.stamp_s);
        *lock(&shared.map_to_odom) = Some(pose.compose(&odom.inverse()));
        let due = last_map_s.is_none_or(|t| s.stamp_s - t > cfg.map_update_interval_s);
        if due && lock(&shared.maps).ready() {
            hand_over(shared, &slam, s.stamp_s);
            last_map_s = Some(s.stamp_s);
        }
        lock(&shared.stats.scan_ms).push(1e3 * t0.elapsed().as_secs_f64());
        shared.stats.processed.fetch_add(1, Ordering::Relaxed);
        let dropped = SlamNodeStats::get(&shared.stats.dropped);
        if dropped > reported_drops {
            drop_report.say(|| {
                format!("warning: {dropped} scans dropped so far (they arrive faster than they are processed)")
            });
            reported_drops = dropped;
        }
    }
}

/// What the SLAM thread and the map thread run.
type ThreadBody = dyn FnOnce(&Shared) -> Result<(), RosError> + Send;

/// Runs the node until SIGINT/SIGTERM; returns the final counts.
pub fn run(args: &NodeArgs) -> Result<String, RosError> {
    lifecycle::run(args, run_async(args))
}

async fn run_async(args: &NodeArgs) -> Result<String, RosError> {
    let mut life = Lifecycle::new();
    let Some((nh, params, clock)) = life.start(args).await? else {
        return Ok("stopped before the master was reached".into());
    };
    let (cfg, warnings) = SlamNodeConfig::from_params(&params)?;
    lifecycle::warn_all(args, &warnings);
    let shared = Arc::new(Shared::new(cfg.clone()));
    let err_tx = life.fatal_tx();
    let mw = |what: &str, e: roslibrust::ros1::NodeError| RosError::middleware(what, e);

    let map_topic = args.resolve("map");
    let out = MapOut {
        rt: tokio::runtime::Handle::current(),
        map: nh
            .advertise::<nav_msgs::OccupancyGrid>(&map_topic, 1, true)
            .await
            .map_err(|e| mw("advertising map", e))?,
        metadata: nh
            .advertise::<nav_msgs::MapMetaData>(&args.resolve("map_metadata"), 1, true)
            .await
            .map_err(|e| mw("advertising map_metadata", e))?,
    };
    let tf_pub = nh
        .advertise::<tf2_msgs::TFMessage>(&args.resolve("/tf"), 100, false)
        .await
        .map_err(|e| mw("advertising /tf", e))?;
    let served = shared.clone();
    let _map_service = nh
        .advertise_service::<nav_msgs::GetMap, _>(&args.resolve("dynamic_map"), move |_req| {
            match lock(&served.map).clone() {
                Some(map) => Ok(nav_msgs::GetMapResponse { map }),
                None => Err(roslibrust::ServiceError::msg("no map has been built yet")),
            }
        })
        .await
        .map_err(|e| mw("serving dynamic_map", e))?;

    let mut tasks = tokio::task::JoinSet::new();
    // Each transform wakes the SLAM thread: a scan may be waiting for it.
    let wake = {
        let sh = shared.clone();
        move || sh.wake.notify_one()
    };
    lifecycle::feed_tf(&nh, args, &mut tasks, &shared.tf, wake.clone()).await?;
    lifecycle::follow_clock(&nh, args, &mut tasks, &clock).await?;
    let odom_topic = args.resolve("odom");
    if cfg.odom_from_topic {
        // The odometry topic stands for odom -> base on tf.
        let (tf, c) = (shared.tf.clone(), cfg.clone());
        lifecycle::on_each(
            &nh,
            &mut tasks,
            &odom_topic,
            1000,
            move |m: nav_msgs::Odometry| {
                lock(&tf).insert(
                    &c.odom_frame,
                    &c.base_frame,
                    convert::stamp_s(&m.header.stamp),
                    convert::pose_of(&m.pose.pose),
                    false,
                );
                wake();
            },
        )
        .await?;
    }
    let scan_topic = args.resolve("scan");
    let mut scans = nh
        .subscribe::<sensor_msgs::LaserScan>(&scan_topic, 1000)
        .await
        .map_err(|e| mw("subscribing to scan", e))?;
    {
        let sh = shared.clone();
        let tx = err_tx.clone();
        tasks.spawn(async move {
            let mut angles = std::collections::HashMap::new();
            while let Some(m) = scans.next().await {
                match m {
                    Ok(m) => sh.push_scan(QueuedScan {
                        stamp_s: convert::stamp_s(&m.header.stamp),
                        frame: m.header.frame_id.clone(),
                        scan: convert::scan_of(&m, &mut angles),
                    }),
                    Err(e) => match node::lagged_count(&e) {
                        Some(n) => {
                            sh.stats.dropped.fetch_add(n, Ordering::Relaxed);
                        }
                        None => fatal(&tx, RosError::middleware("a scan message", e)),
                    },
                }
            }
        });
    }
    // A publisher of another type on the topics read is an error, not a wait.
    {
        let (nh, st, ot) = (nh.clone(), scan_topic.clone(), odom_topic.clone());
        let odom = cfg.odom_from_topic;
        spawn_type_watch(&mut tasks, err_tx.clone(), move || {
            let (nh, st, ot) = (nh.clone(), st.clone(), ot.clone());
            async move {
                node::check_topic_type::<sensor_msgs::LaserScan>(&nh, &st).await?;
                if odom {
                    node::check_topic_type::<nav_msgs::Odometry>(&nh, &ot).await?;
                }
                Ok(())
            }
        });
    }
    if cfg.transform_publish_period_s > 0.0 {
        let sh = shared.clone();
        let c = clock.clone();
        let tx = err_tx.clone();
        let period = Duration::from_secs_f64(cfg.transform_publish_period_s);
        tasks.spawn(async move {
            let mut tick = tokio::time::interval(period);
            loop {
                tick.tick().await;
                let (Some(m2o), Some(now)) = (*lock(&sh.map_to_odom), c.now_s()) else {
                    continue;
                };
                // Stamped ahead by one period, as slam_gmapping's tf_delay.
                let t = convert::transform_stamped(
                    &sh.cfg.map_frame,
                    &sh.cfg.odom_frame,
                    now + sh.cfg.transform_publish_period_s,
                    &m2o,
                );
                let msg = tf2_msgs::TFMessage {
                    transforms: vec![t],
                };
                if let Err(e) = tf_pub.publish(&msg).await {
                    fatal(&tx, RosError::middleware("publishing /tf", e));
                    return;
                }
            }
        });
    }

    let spawn = |name: &str, f: Box<ThreadBody>| {
        let sh = shared.clone();
        let tx = err_tx.clone();
        std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                if let Err(e) = f(&sh) {
                    fatal(&tx, e);
                }
            })
            .map_err(|e| RosError::middleware(&format!("starting the {name} thread"), e))
    };
    let work = [
        spawn("slam", Box::new(worker))?,
        spawn("map", Box::new(move |sh| mapper(sh, &out)))?,
    ];
    eprintln!(
        "note: {} ready: scans on {scan_topic}, odometry from {}, map on {map_topic}{}",
        args.name,
        if cfg.odom_from_topic {
            odom_topic.clone()
        } else {
            format!("tf {} -> {}", cfg.odom_frame, cfg.base_frame)
        },
        if clock.is_simulated() {
            " (sim time)"
        } else {
            ""
        }
    );

    let result = life.until_stopped().await;
    shared.stop.store(true, Ordering::Relaxed);
    shared.wake.notify_all();
    shared.map_wake.notify_all();
    tasks.abort_all();
    let joined =
        tokio::task::spawn_blocking(move || work.into_iter().all(|t| t.join().is_ok())).await;
    if !matches!(joined, Ok(true)) {
        return Err(RosError::Middleware(
            "the SLAM or map thread panicked".into(),
        ));
    }
    // Errors the threads sent while stopping.
    let result = result.and_then(|()| life.pending_error().map_or(Ok(()), Err));
    drop(nh);
    result.map(|()| shared.stats.summary())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(kv: &[(&str, ParamValue)]) -> Params {
        Params::from_private(kv)
    }

    #[test]
    fn slam_gmapping_parameter_names_reach_the_filter() {
        let (c, w) = SlamNodeConfig::from_params(&params(&[
            ("particles", ParamValue::Int(40)),
            ("delta", ParamValue::Double(0.1)),
            ("srr", ParamValue::Double(0.2)),
            ("base_frame", ParamValue::Str("base_footprint".into())),
            ("map_update_interval", ParamValue::Double(2.0)),
            ("loopClosure", ParamValue::Bool(false)),
            ("xmin", ParamValue::Double(-100.0)),
            ("bogus", ParamValue::Int(1)),
        ]))
        .unwrap();
        assert_eq!(c.slam.particles, 40);
        assert_eq!(c.slam.resolution_m, 0.1);
        assert!(!c.slam.loop_closure.enabled);
        assert_eq!(c.base_frame, "base_footprint");
        assert_eq!(c.map_update_interval_s, 2.0);
        assert_eq!(c.odom_frame, "odom");
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(w[0].contains("~bogus") && w[1].contains("~xmin"), "{w:?}");
        let d = SlamNodeConfig::from_params(&Params::default()).unwrap().0;
        assert_eq!(d, SlamNodeConfig::default());
    }

    #[test]
    fn bad_parameter_values_name_the_parameter() {
        for (k, v) in [
            ("particles", ParamValue::Int(0)),
            ("scan_queue", ParamValue::Int(0)),
            ("odom_source", ParamValue::Str("wheels".into())),
            ("map_update_interval", ParamValue::Str("often".into())),
        ] {
            let e = SlamNodeConfig::from_params(&params(&[(k, v)]))
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("~{k}")), "{e}");
        }
    }

    #[test]
    fn a_full_queue_drops_the_oldest_and_counts_it() {
        let cfg = SlamNodeConfig {
            scan_queue: 2,
            ..SlamNodeConfig::default()
        };
        let sh = Shared::new(cfg);
        for t in 0..5 {
            sh.push_scan(QueuedScan {
                stamp_s: t as f64,
                frame: "laser".into(),
                scan: LaserScan {
                    angle_min: -1.0,
                    angle_max: 1.0,
                    angle_increment: 1.0,
                    range_min: 0.1,
                    range_max: 10.0,
                    ranges: vec![1.0; 3],
                },
            });
        }
        let q = lock(&sh.queue);
        let kept: Vec<f64> = q.items.iter().map(|s| s.stamp_s).collect();
        assert_eq!(kept, vec![3.0, 4.0]);
        assert_eq!(SlamNodeStats::get(&sh.stats.dropped), 3);
        assert!(sh
            .stats
            .summary()
            .contains("5 scans received, 0 processed, 3 dropped"));
    }
}
