//! Online SLAM: one value fed odometry and scans in time order, as a log
//! reader, a bag player or a live robot delivers them.
//!
//! Each scan goes through the three stages in turn, each incremental:
//! scan-matched odometry ([`crate::scan_odometry`]) on views wide enough
//! to match on their own, the particle filter ([`crate::filter`]), and the
//! loop-closure back end ([`crate::loop_closure`]). Whether a view is wide
//! is read from the first scan's own angles (a Kinect's 57° pseudo-scan is
//! not; a laser's 180° is), never from a per-dataset setting. Everything is
//! deterministic for a seed (the particles' random draws come from one
//! seeded generator in a fixed order), so a log fed message by message
//! gives what `sweeper slam` writes for it.

use std::collections::VecDeque;

use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_sense::LaserScan;

use crate::config::SlamConfig;
use crate::error::SlamError;
use crate::filter::{ParticleFilter, SlamFrame, SlamStats, StepInfo};
use crate::loop_closure::{is_wide, LoopCloser, LoopClosureStats};
use crate::scan_odometry::ScanOdometry;
use crate::tiled_map::TiledMap;
use crate::trajectory::Trajectory;

/// Odometry samples kept for interpolation at scan stamps.
const ODOM_BUFFER: usize = 256;

/// What [`OnlineSlam::result`] produces.
pub struct SlamResult {
    /// One pose per scan pushed: the optimised trajectory when the back
    /// end ran, the best particle's otherwise.
    pub trajectory: Trajectory,
    /// The map: rebuilt from the optimised node poses when the back end
    /// ran, the best particle's otherwise (None before a usable scan).
    pub map: Option<OccupancyGrid>,
    pub stats: SlamStats,
    pub loop_closure: Option<LoopClosureStats>,
    /// Node positions and the loop-closure edges between them (node
    /// indices), for drawing the pose graph; empty without a back end.
    pub graph_nodes: Vec<(f64, f64)>,
    pub graph_closures: Vec<(usize, usize)>,
    /// Distinct filter map tiles and their bytes.
    pub map_tiles: (usize, usize),
}

/// The stages that are chosen by the first scan's field of view.
struct Stages {
    scan_odometry: Option<ScanOdometry>,
    back_end: Option<BackEnd>,
}

/// A scan waiting for the back end.
#[derive(Clone)]
struct Pending {
    time_s: f64,
    scan: LaserScan,
    laser_offset: Pose2,
    odom: Pose2,
    /// A filter update (or the first scan): a graph node.
    node: bool,
}

/// The back end behind a fixed lag: a scan reaches it once `loopLag`
/// filter updates have followed it, with its pose taken from the best
/// particle's history then. Particles that survive resampling share their
/// past, so by then the history rarely changes any more, and every node's
/// motion and every scan's pose relative to its node come from one
/// particle's consistent path (the best particle of the moment can change
/// at every update, and its latest pose is its least settled).
#[derive(Clone)]
struct BackEnd {
    lc: LoopCloser,
    pending: VecDeque<Pending>,
    pending_nodes: usize,
    /// Scans fed since the last node fed, that node included (0: none fed).
    fed_since_node: usize,
    lag: usize,
}

impl BackEnd {
    /// Feeds the pending scans while more than `lag` nodes wait (all of
    /// them when `lag` is None), with poses from `filter`'s best particle.
    fn feed(&mut self, filter: &ParticleFilter, lag: Option<usize>) {
        let keep = lag.unwrap_or(0);
        if self.pending_nodes <= keep && lag.is_some() {
            return;
        }
        self.feed_from(&self.history(filter), lag);
    }

    /// The best particle's poses from the last node fed to the newest scan.
    fn history(&self, filter: &ParticleFilter) -> Vec<Pose2> {
        filter.best_recent(self.fed_since_node + self.pending.len())
    }

    /// [`BackEnd::feed`] with the best particle's poses `hist` (from
    /// [`BackEnd::history`]).
    fn feed_from(&mut self, hist: &[Pose2], lag: Option<usize>) {
        let keep = lag.unwrap_or(0);
        let base = hist.len() - self.pending.len();
        let mut node_pose = (self.fed_since_node > 0).then(|| hist[0]);
        let mut k = 0;
        while let Some(p) = self.pending.front() {
            if lag.is_some() && self.pending_nodes <= keep {
                break;
            }
            let pose = hist[base + k];
            let motion = if p.node {
                let m = node_pose.map(|n| n.between(&pose));
                node_pose = Some(pose);
                self.pending_nodes -= 1;
                self.fed_since_node = 0;
                m
            } else {
                None
            };
            let since = node_pose.map_or(Pose2::IDENTITY, |n| n.between(&pose));
            self.lc.push(
                p.time_s,
                &p.scan,
                p.laser_offset,
                p.odom,
                pose,
                since,
                motion,
            );
            self.fed_since_node += 1;
            self.pending.pop_front();
            k += 1;
        }
    }
}

/// Online SLAM over a stream of odometry and scans.
pub struct OnlineSlam {
    cfg: SlamConfig,
    filter: ParticleFilter,
    stages: Option<Stages>,
    laser_offset: Pose2,
    odom: VecDeque<(f64, Pose2)>,
    last_scan_s: Option<f64>,
    /// Poses of the best particle at each scan (used when no back end runs).
    scans: usize,
}

impl OnlineSlam {
    /// A new run with `cfg` and the random `seed` of the particle filter.
    pub fn new(cfg: SlamConfig, seed: u64) -> OnlineSlam {
        OnlineSlam {
            filter: ParticleFilter::new(cfg.clone(), seed),
            cfg,
            stages: None,
            laser_offset: Pose2::IDENTITY,
            odom: VecDeque::new(),
            last_scan_s: None,
            scans: 0,
        }
    }

    pub fn config(&self) -> &SlamConfig {
        &self.cfg
    }

    /// Sets the laser's pose on the robot (the base → laser transform;
    /// identity unless set). Applies to the scans pushed after it.
    pub fn set_laser_offset(&mut self, offset: Pose2) {
        self.laser_offset = offset;
    }

    /// Feeds one odometry pose of the robot at `stamp_s`. Stamps must not
    /// go back in time.
    pub fn push_odometry(&mut self, stamp_s: f64, pose: Pose2) -> Result<(), SlamError> {
        if !(stamp_s.is_finite()
            && pose.x.is_finite()
            && pose.y.is_finite()
            && pose.yaw.is_finite())
        {
            return Err(SlamError::Input(format!(
                "odometry at {stamp_s}: not a finite stamp and pose"
            )));
        }
        if let Some(&(t, _)) = self.odom.back() {
            if stamp_s < t {
                return Err(SlamError::Input(format!(
                    "odometry at {stamp_s} s arrived after odometry at {t} s (stamps must not go back)"
                )));
            }
        }
        if self.odom.len() == ODOM_BUFFER {
            self.odom.pop_front();
        }
        self.odom.push_back((stamp_s, pose));
        Ok(())
    }

    /// Odometry at `t`: interpolated between the samples around it, the
    /// nearest sample's when `t` lies outside them.
    fn odom_at(&self, t: f64) -> Option<Pose2> {
        let k = self.odom.partition_point(|&(s, _)| s < t);
        match (k.checked_sub(1).map(|j| self.odom[j]), self.odom.get(k)) {
            (_, Some(&(s, p))) if s == t => Some(p),
            (Some((s0, p0)), Some(&(s1, p1))) => {
                let f = (t - s0) / (s1 - s0);
                let d = p0.between(&p1);
                Some(p0.compose(&Pose2::new(f * d.x, f * d.y, f * d.yaw)))
            }
            (Some((_, p)), None) | (None, Some(&(_, p))) => Some(p),
            (None, None) => None,
        }
    }

    /// Feeds one scan taken at `stamp_s` and returns the robot's pose at
    /// it (the current estimate; later closures may still move it, see
    /// [`OnlineSlam::trajectory`]). Needs odometry pushed before it.
    pub fn push_scan(&mut self, stamp_s: f64, scan: &LaserScan) -> Result<Pose2, SlamError> {
        if !stamp_s.is_finite() {
            return Err(SlamError::Input(format!(
                "scan at {stamp_s}: not a finite stamp"
            )));
        }
        if let Some(t) = self.last_scan_s {
            if stamp_s < t {
                return Err(SlamError::Input(format!(
                    "scan at {stamp_s} s arrived after a scan at {t} s (stamps must not go back)"
                )));
            }
        }
        let wheel = self.odom_at(stamp_s).ok_or_else(|| {
            SlamError::Input(format!("scan at {stamp_s} s: no odometry pushed before it"))
        })?;
        self.last_scan_s = Some(stamp_s);
        let off = self.laser_offset;
        let cfg = &self.cfg;
        let first = self.stages.is_none();
        let stages = self.stages.get_or_insert_with(|| {
            let wide = is_wide(scan, &cfg.loop_closure);
            Stages {
                scan_odometry: (wide && cfg.scan_odometry).then(|| ScanOdometry::new(cfg)),
                back_end: (wide && cfg.loop_closure.enabled).then(|| BackEnd {
                    lc: LoopCloser::new(cfg),
                    pending: VecDeque::new(),
                    pending_nodes: 0,
                    fed_since_node: 0,
                    lag: cfg.loop_closure.lag_updates,
                }),
            }
        });
        if first && stages.scan_odometry.is_some() {
            self.filter.odometry_is_scan_matched();
        }
        let odom = match &mut stages.scan_odometry {
            Some(so) => so.push(scan, &off, wheel),
            None => wheel,
        };
        let info: StepInfo = self.filter.process(&SlamFrame {
            time_s: stamp_s,
            odom,
            scan,
            laser_offset: off,
        });
        self.scans += 1;
        let Some(be) = &mut stages.back_end else {
            return Ok(info.pose);
        };
        let node = first || info.updated;
        be.pending.push_back(Pending {
            time_s: stamp_s,
            scan: scan.clone(),
            laser_offset: off,
            odom,
            node,
        });
        be.pending_nodes += usize::from(node);
        be.feed(&self.filter, Some(be.lag));
        // The newest scan: the graph's estimate of the last node fed,
        // carried to the scan by the best particle's motion since it.
        if be.fed_since_node == 0 {
            return Ok(info.pose);
        }
        let hist = self
            .filter
            .best_recent(be.fed_since_node + be.pending.len());
        let since = hist[0].between(&info.pose);
        Ok(be.lc.last_node_pose().compose(&since))
    }

    /// Scans pushed so far.
    pub fn scans(&self) -> usize {
        self.scans
    }

    /// N_eff after the last filter update.
    pub fn n_eff(&self) -> f64 {
        self.filter.n_eff()
    }

    /// The back end with every pending scan fed (on a copy when `self`
    /// must stay as it is).
    fn settled_back_end(&self) -> Option<LoopCloser> {
        let be = self.stages.as_ref()?.back_end.as_ref()?;
        let mut be = be.clone();
        be.feed(&self.filter, None);
        Some(be.lc)
    }

    /// Everything at once: the trajectory (one pose per scan), the map and
    /// the counters. The back end's settling runs on a copy, so this may be
    /// asked at any time without changing what follows.
    pub fn result(&self) -> SlamResult {
        let stats = self.filter.stats();
        let map_tiles = self.filter.map_memory();
        match self.settled_back_end() {
            Some(lc) => {
                let r = lc.finish();
                SlamResult {
                    graph_nodes: r.nodes.iter().map(|p| (p.x, p.y)).collect(),
                    graph_closures: r.closures,
                    trajectory: r.trajectory,
                    map: r.map,
                    stats,
                    loop_closure: Some(r.stats),
                    map_tiles,
                }
            }
            None => SlamResult {
                trajectory: self.filter.best_trajectory(),
                map: self.filter.best_map(),
                stats,
                loop_closure: None,
                graph_nodes: Vec::new(),
                graph_closures: Vec::new(),
                map_tiles,
            },
        }
    }

    /// [`OnlineSlam::result`] at the end of a run: the back end settles in
    /// place, and the particles' maps are freed before the final map is
    /// built (the two need not be held at once).
    pub fn finish(mut self) -> SlamResult {
        let stats = self.filter.stats();
        let map_tiles = self.filter.map_memory();
        let Some(mut be) = self.stages.as_mut().and_then(|s| s.back_end.take()) else {
            return self.result();
        };
        be.feed(&self.filter, None);
        drop(self);
        let r = be.lc.into_result();
        SlamResult {
            graph_nodes: r.nodes.iter().map(|p| (p.x, p.y)).collect(),
            graph_closures: r.closures,
            trajectory: r.trajectory,
            map: r.map,
            stats,
            loop_closure: Some(r.stats),
            map_tiles,
        }
    }

    /// The trajectory so far, one pose per scan.
    pub fn trajectory(&self) -> Trajectory {
        match self.settled_back_end() {
            Some(lc) => lc.finish().trajectory,
            None => self.filter.best_trajectory(),
        }
    }

    /// The map so far (None before a usable scan).
    pub fn map(&self) -> Option<OccupancyGrid> {
        self.map_snapshot().build()
    }

    /// What the map so far is built from, taken now and built later
    /// ([`MapSnapshot::build`]), possibly on another thread while scans
    /// keep coming: a copy of the back end with the best particle's recent
    /// poses (feeding it the pending scans, settling the graph and
    /// rebuilding the map, the expensive part, happen in `build`), or the
    /// best particle's map. `snapshot.build()` is what [`Self::map`]
    /// returns at the moment the snapshot was taken.
    pub fn map_snapshot(&self) -> MapSnapshot {
        let be = self.stages.as_ref().and_then(|s| s.back_end.as_ref());
        match be {
            Some(be) => MapSnapshot(Snapshot::Graph {
                history: be.history(&self.filter),
                back_end: Box::new(be.clone()),
            }),
            None => MapSnapshot(Snapshot::Particle {
                map: self.filter.best_tiled_map(),
                occupied_thresh: self.cfg.occupied_thresh,
                free_thresh: self.cfg.free_thresh,
            }),
        }
    }
}

/// The inputs of the map at one moment of an [`OnlineSlam`] run
/// ([`OnlineSlam::map_snapshot`]), independent of the run from then on.
pub struct MapSnapshot(Snapshot);

enum Snapshot {
    Graph {
        back_end: Box<BackEnd>,
        history: Vec<Pose2>,
    },
    Particle {
        map: TiledMap,
        occupied_thresh: f64,
        free_thresh: f64,
    },
}

impl MapSnapshot {
    /// The map (None before a usable scan): for a run with a back end the
    /// graph's settling and the rebuild from the node scans, as
    /// [`LoopCloser::finish`]; otherwise the best particle's grid.
    pub fn build(self) -> Option<OccupancyGrid> {
        match self.0 {
            Snapshot::Graph {
                mut back_end,
                history,
            } => {
                back_end.feed_from(&history, None);
                back_end.lc.into_result().map
            }
            Snapshot::Particle {
                map,
                occupied_thresh,
                free_thresh,
            } => map.to_grid(occupied_thresh, free_thresh),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_world::{cast, heading_biased, ring_lap, ring_world};

    #[test]
    fn odometry_is_interpolated_at_the_scan_stamp_and_order_is_enforced() {
        let mut s = OnlineSlam::new(SlamConfig::default(), 1);
        let scan = cast(&ring_world(), &Pose2::new(-4.75, -2.75, 0.0));
        assert!(
            s.push_scan(0.0, &scan).is_err(),
            "a scan before any odometry"
        );
        s.push_odometry(0.0, Pose2::new(0.0, 0.0, 0.0)).unwrap();
        s.push_odometry(1.0, Pose2::new(1.0, 0.0, 0.2)).unwrap();
        let p = s.odom_at(0.5).unwrap();
        assert!(
            (p.x - 0.5).abs() < 0.02 && (p.yaw - 0.1).abs() < 1e-9,
            "{p:?}"
        );
        assert!(s.push_odometry(0.5, Pose2::IDENTITY).is_err());
        s.push_scan(1.0, &scan).unwrap();
        assert!(s.push_scan(0.9, &scan).is_err());
        assert_eq!(s.scans(), 1);
    }

    /// Two laps of the ring corridor on odometry with a heading bias: the
    /// online value keeps the laps on top of each other, and asking for the
    /// result midway does not change the end result.
    #[test]
    fn closes_the_ring_online_and_a_midway_query_changes_nothing() {
        let world = ring_world();
        let truth = ring_lap(0.1).repeat(2);
        let odom = heading_biased(&truth, 0.02);
        let run = |query_at: Option<usize>| {
            let mut snapshot = None;
            let mut s = OnlineSlam::new(SlamConfig::default(), 7);
            for (k, (t, o)) in truth.iter().zip(&odom).enumerate() {
                let stamp = k as f64 * 0.1;
                s.push_odometry(stamp, *o).unwrap();
                s.push_scan(stamp, &cast(&world, t)).unwrap();
                if Some(k) == query_at {
                    assert_eq!(s.trajectory().len(), k + 1);
                    let now = s.map();
                    assert!(now.is_some());
                    snapshot = Some((s.map_snapshot(), now));
                }
            }
            // A snapshot built after more scans came is the map of its moment.
            if let Some((snap, then)) = snapshot {
                assert!(
                    snap.build() == then,
                    "the snapshot's map is not the map when taken"
                );
                assert!(s.map_snapshot().build() == s.map());
            }
            s.result()
        };
        let a = run(None);
        let b = run(Some(truth.len() / 3));
        assert_eq!(a.trajectory, b.trajectory);
        assert_eq!(a.trajectory.len(), truth.len());
        let lap = truth.len() / 2;
        let (mut worst, mut sum, mut count) = (0.0f64, 0.0, 0);
        for i in (0..lap).step_by(11) {
            let t = truth[i].between(&truth[i + lap]);
            let e = a.trajectory.poses[i]
                .pose
                .between(&a.trajectory.poses[i + lap].pose);
            let d = t.between(&e);
            worst = worst.max(d.x.hypot(d.y));
            sum += d.x.hypot(d.y);
            count += 1;
        }
        let mean = sum / count as f64;
        // Odometry alone ends the second lap metres off.
        assert!(
            mean < 0.05 && worst < 0.25,
            "lap-to-lap error mean {mean} m, worst {worst} m"
        );
        assert!(!a.graph_nodes.is_empty());
    }
}
