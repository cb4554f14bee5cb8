//! Loop closure: a pose-graph back end behind the particle filter.
//!
//! The filter keeps a map consistent locally but, on long logs, can come back
//! to a known place off by metres and map it twice. This back end takes the
//! best particle's trajectory and re-estimates it: its nodes are the poses at
//! filter updates (with their scans), consecutive nodes are tied by the
//! filter's relative motion, and loop-closure edges come from matching a
//! node's scan against a submap built from temporally distant nodes that the
//! current estimate puts nearby — a correlative search over a window of
//! positions and headings, exact by branch and bound over a likelihood
//! pyramid (Olson 2009, "Real-time correlative scan matching"; Hess et al.
//! 2016), accepted only above a strong score. The window and the candidate
//! radius grow with the travel since the last closure (the chain's
//! uncertainty), up to what a scan can see. The graph grows in time order
//! and is re-optimised ([`crate::pose_graph`], Huber kernel on closures)
//! whenever a new closure disagrees with the estimate, so each search only
//! has to bridge the drift since the last closure. Finally the settled
//! graph is re-optimised under dynamic covariance scaling, which switches
//! off closures the pulled-in loops disagree with, closures still
//! inconsistent with the optimum are dropped, every scan's pose is
//! re-anchored to its node (poses between nodes carried by the filter's
//! relative motion, re-matched within a few centimetres), and the map is
//! rebuilt by ray casting the node scans at the optimised poses.

use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_sense::LaserScan;

use crate::config::SlamConfig;
use crate::pose_graph::{Edge, Kernel, PoseGraph};
use crate::scan_matching::branch_and_bound::{best_match, correlative_match, Window};
use crate::scan_matching::likelihood_grid::{submap_grid, Pyramid};
use crate::scan_matching::point_cloud::NodeCloud;
use crate::trajectory::Trajectory;

/// Back-end parameters. Ours unless stated; the search window and score
/// follow Cartographer's global constraint search (Hess et al. 2016:
/// min_score 0.6, 0.05 m grid) scaled to this project's drift.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopClosureConfig {
    /// Whether the back end runs at all (true; `loopClosure`). It is skipped
    /// anyway on scans narrower than `min_fov_rad`.
    pub enabled: bool,
    /// Likelihood-grid resolution (0.05 m, the map's).
    pub resolution_m: f64,
    /// Endpoint likelihood `exp(−d²/2σ²)` width (0.05 m, the matcher's sigma).
    pub sigma_m: f64,
    /// Scan endpoints are thinned to one per cell of this size (0.1 m).
    pub voxel_m: f64,
    /// Endpoints farther than this are not used for closures (15 m).
    pub max_range_m: f64,
    /// A submap node must lie this much travel before the query (8 m).
    pub min_travel_m: f64,
    /// Submap nodes must be estimated within this distance of the query (5 m).
    pub search_radius_m: f64,
    /// Half-width of the searched positions around the estimate (3 m).
    pub window_xy_m: f64,
    /// The position window and the candidate radius grow by
    /// `window_growth` (0.03 m per metre) of the travel since the last
    /// closure, up to `window_max_xy_m` (15 m, the closure matcher's
    /// `max_range_m`: a scan matches only what it sees): the uncertainty of
    /// an estimate carried by the chain alone grows with its length (a
    /// heading error of 1.7° turns into 3 cm per metre), and the search
    /// must still cover it when a long loop comes back (0 = fixed window).
    /// Branch and bound over the likelihood pyramid keeps a wide window
    /// cheap where nothing matches: its coarse bounds fall below
    /// `min_score` and prune whole blocks.
    pub window_growth: f64,
    pub window_max_xy_m: f64,
    /// Half-width of the searched headings (0.35 rad ≈ 20°).
    pub window_yaw_rad: f64,
    /// Heading step of the search (0.01 rad).
    pub yaw_step_rad: f64,
    /// After a node closed a loop, the next node searches first within
    /// ±`near_window_xy_m` (0.5 m) and ±`near_window_yaw_rad` (0.1 rad) of
    /// its estimate, and the full window only when that finds nothing: the
    /// previous closure already bridged the drift, and the narrow search
    /// costs about a twentieth of the full one (0 = always the full window).
    pub near_window_xy_m: f64,
    pub near_window_yaw_rad: f64,
    /// A closure is accepted at this mean endpoint likelihood or more (0.6).
    pub min_score: f64,
    /// Nodes on each side of the submap centre (5, about ±5 m of travel).
    pub submap_half_nodes: usize,
    /// Candidate submaps tried per query node, nearest first (2).
    pub max_candidates: usize,
    /// Consecutive edges: each node is re-matched against the previous
    /// `local_nodes` (3) within ±`local_window_xy_m` (0.3 m) and
    /// ±`local_window_yaw_rad` (0.1 rad) of the filter's relative motion; at
    /// `local_min_score` (0.3) or more the match replaces it. The filter's own
    /// map can pull it astray exactly where a loop closes.
    pub local_nodes: usize,
    pub local_window_xy_m: f64,
    pub local_window_yaw_rad: f64,
    pub local_min_score: f64,
    /// The local match is taken only when it lies within
    /// `local_agree_m` (0.1 m) of the filter's motion or of the
    /// odometry's: a match that both disagree with is the matcher sliding
    /// along a corridor or spinning with the robot (MIT CSAIL: every
    /// relation off by more than 0.3 m along the chain came from such a
    /// match), so two agreeing estimates outvote it (0 = never take it).
    pub local_agree_m: f64,
    /// Scans between nodes are re-matched against the neighbouring nodes'
    /// scans at the optimised poses within ±`scan_window_xy_m` (0.2 m) and
    /// ±`scan_window_yaw_rad` (0.05 rad) (0 = keep the filter's relative pose).
    pub scan_window_xy_m: f64,
    pub scan_window_yaw_rad: f64,
    /// The re-matched pose is taken only within `scan_agree_m` (0.1 m, as
    /// `local_agree_m`) of the scan's pose re-anchored to its node: over
    /// one filter update's travel the scan-matched odometry drifts by
    /// centimetres, while a match in a corridor can slide along it by the
    /// whole window, and the next scan's odometry-carried guess carries the
    /// slide on (on full Intel, scans jumped 0.2–0.45 m along corridors
    /// from one scan to the next, two of the four relations off by more
    /// than 0.5 m). 0 = take every match.
    pub scan_agree_m: f64,
    /// Standard deviations of a consecutive edge (0.1 m, 0.05 rad: looser
    /// than a closure, so closures win where they disagree with the chain;
    /// on FR079 0.0708 m against 0.0769 m with 0.05 m, 0.02 rad).
    pub odom_sigma_xy_m: f64,
    pub odom_sigma_yaw_rad: f64,
    /// Standard deviations of a closure edge (0.05 m, 0.02 rad).
    pub loop_sigma_xy_m: f64,
    pub loop_sigma_yaw_rad: f64,
    /// Huber kernel scale on closures, in standard deviations (1).
    pub huber_c: f64,
    /// Dynamic covariance scaling's Φ (1, Agarwal et al. 2013, who found
    /// results insensitive over Φ ∈ [1, 10]): once the Huber optimisation
    /// has pulled the loops in, the settled graph is optimised again with
    /// each closure's information scaled by s² = min(1, 2Φ/(Φ+χ²))², so a
    /// closure the rest of the graph disagrees with is switched off rather
    /// than bent towards (0 = Huber only).
    pub dcs_phi: f64,
    /// After the first optimisation, nodes without a closure search again
    /// from the corrected estimate (false: on the full Intel log it
    /// doubled the full-window searches, 2403 against 1301, for the same
    /// score, 0.0374 m).
    pub second_pass: bool,
    /// Closures with χ above this at the optimum are dropped (3).
    pub outlier_chi: f64,
    /// The back end runs only when most scans span at least this field of
    /// view (100°, the matcher's `lineMinFov`). A narrow view — a Kinect's
    /// 57° pseudo-scan — sees one or two walls, whose match is ambiguous
    /// along them: on the simulated conference room the back end accepted
    /// false closures there and made the map worse.
    pub min_fov_rad: f64,
    /// Filter updates a scan waits before it reaches the back end
    /// (`loopLag`, 20, ours): its pose is then read from the best
    /// particle's history, which resampling has mostly settled by then.
    pub lag_updates: usize,
}

impl Default for LoopClosureConfig {
    /// The parameter registry's defaults ([`crate::params::PARAMS`]).
    fn default() -> Self {
        crate::config::SlamConfig::default().loop_closure
    }
}

impl LoopClosureConfig {
    /// Every field zero: the blank the registry's defaults are written on.
    pub(crate) const ZERO: LoopClosureConfig = LoopClosureConfig {
        enabled: false,
        resolution_m: 0.0,
        sigma_m: 0.0,
        voxel_m: 0.0,
        max_range_m: 0.0,
        min_travel_m: 0.0,
        search_radius_m: 0.0,
        window_xy_m: 0.0,
        window_growth: 0.0,
        window_max_xy_m: 0.0,
        window_yaw_rad: 0.0,
        yaw_step_rad: 0.0,
        near_window_xy_m: 0.0,
        near_window_yaw_rad: 0.0,
        min_score: 0.0,
        submap_half_nodes: 0,
        max_candidates: 0,
        local_nodes: 0,
        local_window_xy_m: 0.0,
        local_window_yaw_rad: 0.0,
        local_min_score: 0.0,
        local_agree_m: 0.0,
        scan_window_xy_m: 0.0,
        scan_window_yaw_rad: 0.0,
        scan_agree_m: 0.0,
        odom_sigma_xy_m: 0.0,
        odom_sigma_yaw_rad: 0.0,
        loop_sigma_xy_m: 0.0,
        loop_sigma_yaw_rad: 0.0,
        huber_c: 0.0,
        dcs_phi: 0.0,
        second_pass: false,
        outlier_chi: 0.0,
        min_fov_rad: 0.0,
        lag_updates: 0,
    };
}

/// Whether a scan spans `cfg.min_fov_rad` or more (the sensor's field of
/// view, from the scan's own angles).
pub fn is_wide(scan: &LaserScan, cfg: &LoopClosureConfig) -> bool {
    let n = scan.ranges.len().saturating_sub(1) as f64;
    scan.angle_increment.abs() * n >= cfg.min_fov_rad
}

/// What the back end did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoopClosureStats {
    pub nodes: usize,
    /// Correlative searches run (full window), and narrow ones after a
    /// closure.
    pub searches: usize,
    pub near_searches: usize,
    /// Closures accepted by score, and kept after the outlier check.
    pub accepted: usize,
    pub kept: usize,
    /// Graph optimisations run.
    pub optimizations: usize,
    /// Consecutive edges taken from the back end's own local match.
    pub local_matches: usize,
    /// Scans between nodes whose pose was re-matched.
    pub refined_scans: usize,
    /// Wall-clock seconds the back end took (it runs on one thread).
    pub seconds: f64,
}

/// The optimised trajectory and map.
pub struct LoopClosureResult {
    pub trajectory: Trajectory,
    pub map: Option<OccupancyGrid>,
    pub stats: LoopClosureStats,
    /// The optimised node poses, and the kept closures as (older, newer)
    /// node indices: the pose graph, for drawing it.
    pub nodes: Vec<Pose2>,
    pub closures: Vec<(usize, usize)>,
}

/// One scan as the back end keeps it.
#[derive(Clone)]
struct ScanEntry {
    time_s: f64,
    /// The node it hangs off: the last node at or before it.
    node: usize,
    /// The filter's pose of the scan relative to the filter's pose at `node`.
    since_node: Pose2,
    /// Odometry (scan-matched where that ran) at the scan.
    odom: Pose2,
    cloud: NodeCloud,
}

/// The search windows, from the configuration.
#[derive(Clone)]
struct Windows {
    loop_closure: Window,
    local: Window,
    scan: Window,
    near: Option<Window>,
}

impl Windows {
    fn new(cfg: &LoopClosureConfig) -> Windows {
        Windows {
            loop_closure: Window {
                xy_m: cfg.window_xy_m,
                yaw_rad: cfg.window_yaw_rad,
                yaw_step_rad: cfg.yaw_step_rad,
                min_score: cfg.min_score,
            },
            local: Window {
                xy_m: cfg.local_window_xy_m,
                yaw_rad: cfg.local_window_yaw_rad,
                yaw_step_rad: cfg.yaw_step_rad,
                min_score: cfg.local_min_score,
            },
            scan: Window {
                xy_m: cfg.scan_window_xy_m,
                yaw_rad: cfg.scan_window_yaw_rad,
                yaw_step_rad: (cfg.yaw_step_rad * 0.5).min(cfg.scan_window_yaw_rad.max(1e-3)),
                min_score: cfg.local_min_score,
            },
            near: (cfg.near_window_xy_m > 0.0 && cfg.near_window_yaw_rad > 0.0).then_some(Window {
                xy_m: cfg.near_window_xy_m,
                yaw_rad: cfg.near_window_yaw_rad,
                yaw_step_rad: cfg.yaw_step_rad,
                min_score: cfg.min_score,
            }),
        }
    }
}

fn info(sxy: f64, syaw: f64) -> [f64; 3] {
    let a = 1.0 / (sxy * sxy);
    [a, a, 1.0 / (syaw * syaw)]
}

/// The back end, fed one scan at a time ([`LoopCloser::push`]).
///
/// Its nodes are the scans at filter updates (and the first scan);
/// consecutive nodes are tied by the filter's relative motion (re-matched
/// against the previous nodes), and each new node searches for closures
/// against older nodes the current estimate puts nearby; the graph is
/// re-optimised when a closure disagrees with the estimate. The work per
/// scan is one thinning of its endpoints, and per node one local match, at
/// most `max_candidates` correlative searches and, after a disagreeing
/// closure, one optimisation. [`LoopCloser::finish`] settles a copy of the
/// graph (final optimisation, outlier closures dropped), re-anchors every
/// scan to its node and rebuilds the map; it leaves the incremental state
/// as it was, so asking for the map mid-run does not change what follows.
#[derive(Clone)]
pub struct LoopCloser {
    slam: SlamConfig,
    cfg: LoopClosureConfig,
    windows: Windows,
    g: PoseGraph,
    /// Per node: its scan index, cloud, travel along the filter's path up
    /// to it, its odometry pose, and its scan (for the map).
    node_scan: Vec<usize>,
    node_clouds: Vec<NodeCloud>,
    travel: Vec<f64>,
    node_odom: Vec<Pose2>,
    node_scans: Vec<(LaserScan, Pose2)>,
    scans: Vec<ScanEntry>,
    cache: SubmapCache,
    prev_closed: bool,
    /// Travel up to the last node that closed a loop.
    closed_travel_m: f64,
    stats: LoopClosureStats,
}

impl LoopCloser {
    pub fn new(slam: &SlamConfig) -> LoopCloser {
        let cfg = slam.loop_closure.clone();
        LoopCloser {
            windows: Windows::new(&cfg),
            slam: slam.clone(),
            cfg,
            g: PoseGraph::new(),
            node_scan: Vec::new(),
            node_clouds: Vec::new(),
            travel: Vec::new(),
            node_odom: Vec::new(),
            node_scans: Vec::new(),
            scans: Vec::new(),
            cache: SubmapCache::default(),
            prev_closed: false,
            closed_travel_m: 0.0,
            stats: LoopClosureStats::default(),
        }
    }

    fn max_range_m(&self) -> f64 {
        self.cfg.max_range_m.min(self.slam.max_urange_m)
    }

    /// The current estimate of the newest node's pose.
    pub fn last_node_pose(&self) -> Pose2 {
        self.g.poses.last().copied().unwrap_or(Pose2::IDENTITY)
    }

    /// Scans taken so far.
    pub fn len(&self) -> usize {
        self.scans.len()
    }

    pub fn is_empty(&self) -> bool {
        self.scans.is_empty()
    }

    /// Feeds the next scan with the filter's view of it: `filter_pose`, its
    /// pose relative to the filter's pose at the last update
    /// (`since_node`), and on an update the filter's motion since the
    /// previous one (`node_motion`; the first scan is always a node).
    /// Returns the scan's pose in the current graph estimate.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        time_s: f64,
        scan: &LaserScan,
        laser_offset: Pose2,
        odom: Pose2,
        filter_pose: Pose2,
        since_node: Pose2,
        node_motion: Option<Pose2>,
    ) -> Pose2 {
        let t0 = std::time::Instant::now();
        let cloud = NodeCloud::from_scan(scan, &laser_offset, self.max_range_m(), self.cfg.voxel_m);
        let s = self.scans.len();
        let first = s == 0;
        if first || node_motion.is_some() {
            let z = node_motion.unwrap_or(Pose2::IDENTITY);
            self.add_node(s, &cloud, odom, z, first.then_some(filter_pose));
            self.node_scans.push((scan.clone(), laser_offset));
        }
        let node = self.node_scan.len() - 1;
        let since = if self.node_scan[node] == s {
            Pose2::IDENTITY
        } else {
            since_node
        };
        self.scans.push(ScanEntry {
            time_s,
            node,
            since_node: since,
            odom,
            cloud,
        });
        self.stats.seconds += t0.elapsed().as_secs_f64();
        self.g.poses[node].compose(&since)
    }

    /// Adds node `i` (scan `s`), its consecutive edge and its closures.
    fn add_node(
        &mut self,
        s: usize,
        cloud: &NodeCloud,
        odom: Pose2,
        z: Pose2,
        first: Option<Pose2>,
    ) {
        let cfg = &self.cfg;
        let i = self.node_scan.len();
        self.node_scan.push(s);
        self.node_clouds.push(cloud.clone());
        self.node_odom.push(odom);
        self.stats.nodes += 1;
        if let Some(p) = first {
            self.travel.push(0.0);
            self.g.add_node(p);
            return;
        }
        self.travel.push(self.travel[i - 1] + z.x.hypot(z.y));
        let mut z = z;
        if cfg.local_nodes > 0 && cloud.pts.len() >= 20 {
            // From the filter's relative motion and from the odometry's: the
            // filter's can slip where its own map is inconsistent.
            let zo = self.node_odom[i - 1].between(&odom);
            let prev = self.g.poses[i - 1];
            let guesses = [prev.compose(&z), prev.compose(&zo)];
            let lo = i.saturating_sub(cfg.local_nodes);
            let grid = submap_grid(
                (lo..i).map(|m| (self.g.poses[m], &self.node_clouds[m])),
                cfg.resolution_m,
                cfg.sigma_m,
                1.0,
                cfg.local_window_xy_m,
            );
            if let Some((p, _)) =
                grid.and_then(|grid| best_match(&grid, &cloud.pts, &guesses, &self.windows.local))
            {
                if guesses.iter().any(|g| g.distance(&p) <= cfg.local_agree_m) {
                    z = prev.between(&p);
                    self.stats.local_matches += 1;
                }
            }
        }
        let guess = self.g.poses[i - 1].compose(&z);
        self.g.add_node(guess);
        self.g.add_edge(Edge {
            from: i - 1,
            to: i,
            measurement: z,
            info: info(cfg.odom_sigma_xy_m, cfg.odom_sigma_yaw_rad),
            robust: false,
        });
        if cloud.pts.len() < 20 {
            self.prev_closed = false;
            return;
        }
        let near = self.windows.near.as_ref().filter(|_| self.prev_closed);
        let grown = (cfg.window_growth * (self.travel[i] - self.closed_travel_m))
            .min(cfg.window_max_xy_m - cfg.window_xy_m)
            .max(0.0);
        let (disagree, closed) = search_closures(
            &mut self.g,
            i,
            &self.node_clouds,
            &self.travel,
            cfg,
            &Window {
                xy_m: self.windows.loop_closure.xy_m + grown,
                ..self.windows.loop_closure
            },
            near,
            &mut self.cache,
            &mut self.stats,
        );
        self.prev_closed = closed;
        if closed {
            self.closed_travel_m = self.travel[i];
        }
        if disagree {
            self.cache.clear();
            self.g.optimize(10, Kernel::Huber(cfg.huber_c));
            self.stats.optimizations += 1;
        }
    }

    /// The optimised trajectory (one pose per scan) and the map rebuilt
    /// from the node scans at their optimised poses.
    pub fn finish(&self) -> LoopClosureResult {
        let (g, stats, trajectory) = self.settle();
        self.result(g, stats, trajectory)
    }

    /// [`LoopCloser::finish`] at the end of a run: the scans' endpoint
    /// clouds and the submap cache are freed before the map is built, so
    /// the two are never held at once (on the 17 480-scan MIT Killian log
    /// the final map build is the peak of the run).
    pub fn into_result(mut self) -> LoopClosureResult {
        let (g, stats, trajectory) = self.settle();
        self.scans = Vec::new();
        self.node_clouds = Vec::new();
        self.cache.clear();
        self.result(g, stats, trajectory)
    }

    /// The final map at the settled poses, and the result around it.
    fn result(
        &self,
        g: PoseGraph,
        mut stats: LoopClosureStats,
        trajectory: Trajectory,
    ) -> LoopClosureResult {
        let t0 = std::time::Instant::now();
        let slam = &self.slam;
        // Rebuild the map from the node scans at their optimised poses.
        let map = crate::final_map::map_at_poses(
            self.node_scans
                .iter()
                .enumerate()
                .map(|(k, (scan, offset))| (scan, g.poses[k].compose(offset))),
            slam,
        );
        stats.seconds += t0.elapsed().as_secs_f64();
        LoopClosureResult {
            trajectory,
            map,
            stats,
            closures: g
                .edges
                .iter()
                .filter(|e| e.robust)
                .map(|e| (e.from, e.to))
                .collect(),
            nodes: g.poses,
        }
    }

    /// The final optimisation (with the outlier check) and every scan's
    /// pose re-anchored to its node and re-matched.
    fn settle(&self) -> (PoseGraph, LoopClosureStats, Trajectory) {
        let t0 = std::time::Instant::now();
        let cfg = &self.cfg;
        let mut g = self.g.clone();
        let mut stats = self.stats;
        let mut cache = SubmapCache::default();
        g.optimize(30, Kernel::Huber(cfg.huber_c));
        stats.optimizations += 1;
        // Second pass: nodes that found no closure look again from the
        // corrected estimate (drift before a loop's first closure is gone now).
        if cfg.second_pass {
            let mut has: Vec<bool> = vec![false; g.poses.len()];
            for e in g.edges.iter().filter(|e| e.robust) {
                has[e.to] = true;
            }
            let mut added = false;
            for i in 0..has.len() {
                if !has[i] && self.node_clouds[i].pts.len() >= 20 {
                    let near = i > 0 && has[i - 1];
                    let (disagree, closed) = search_closures(
                        &mut g,
                        i,
                        &self.node_clouds,
                        &self.travel,
                        cfg,
                        &self.windows.loop_closure,
                        self.windows.near.as_ref().filter(|_| near),
                        &mut cache,
                        &mut stats,
                    );
                    added |= disagree;
                    has[i] = closed;
                }
            }
            if added {
                g.optimize(30, Kernel::Huber(cfg.huber_c));
                stats.optimizations += 1;
            }
        }
        // Switch off the closures the loops, once pulled in, disagree with.
        if cfg.dcs_phi > 0.0 {
            g.optimize(30, Kernel::Dcs(cfg.dcs_phi));
            stats.optimizations += 1;
        }
        // Drop closures the optimum still disagrees with, and settle again.
        let limit = cfg.outlier_chi * cfg.outlier_chi;
        let before = g.edges.len();
        let chis: Vec<f64> = g.edges.iter().map(|e| g.chi2(e)).collect();
        let mut k = 0;
        g.edges.retain(|e| {
            let keep = !e.robust || chis[k] <= limit;
            k += 1;
            keep
        });
        if g.edges.len() < before {
            g.optimize(30, Kernel::Huber(cfg.huber_c));
            stats.optimizations += 1;
        }
        stats.kept = g.edges.iter().filter(|e| e.robust).count();

        // Re-anchor every scan to its node, and re-match it against the
        // neighbouring nodes' scans at their optimised poses.
        let mut out = Trajectory::new();
        let mut grid: Option<(usize, Option<Pyramid>)> = None;
        let mut prev: Option<(Pose2, Pose2)> = None;
        let refine = cfg.scan_window_xy_m > 0.0 && cfg.scan_window_yaw_rad > 0.0;
        let n_nodes = self.node_scan.len();
        for (s, e) in self.scans.iter().enumerate() {
            let a = e.node;
            let anchored = g.poses[a].compose(&e.since_node);
            let mut pose = anchored;
            if refine && self.node_scan[a] != s {
                if grid.as_ref().is_none_or(|(k, _)| *k != a) {
                    let nodes = a.saturating_sub(1)..(a + 2).min(n_nodes);
                    grid = Some((
                        a,
                        submap_grid(
                            nodes.map(|m| (g.poses[m], &self.node_clouds[m])),
                            cfg.resolution_m,
                            cfg.sigma_m,
                            0.5,
                            cfg.scan_window_xy_m,
                        ),
                    ));
                }
                if e.cloud.pts.len() >= 20 {
                    if let Some((_, Some(gr))) = &grid {
                        // From the re-anchored filter pose, and from the previous
                        // scan's pose carried by odometry.
                        let mut guesses = vec![pose];
                        if let Some((pp, po)) = prev {
                            guesses.push(pp.compose(&po.between(&e.odom)));
                        }
                        if let Some((p, _)) =
                            best_match(gr, &e.cloud.pts, &guesses, &self.windows.scan)
                        {
                            if cfg.scan_agree_m <= 0.0 || p.distance(&anchored) <= cfg.scan_agree_m
                            {
                                pose = p;
                                stats.refined_scans += 1;
                            }
                        }
                    }
                }
            }
            prev = Some((pose, e.odom));
            out.push(e.time_s, pose);
        }
        stats.seconds += t0.elapsed().as_secs_f64();
        (g, stats, out)
    }
}

/// Runs the back end over a whole trajectory at once: `scans[i]` is the
/// scan whose filter pose is `trajectory.poses[i]`; `nodes` are the scan
/// indices of the filter updates (ascending; scan 0 is always a node).
pub fn close_loops(
    scans: &[ScanRef],
    trajectory: &Trajectory,
    nodes: &[usize],
    slam: &SlamConfig,
) -> LoopClosureResult {
    let mut lc = LoopCloser::new(slam);
    let mut last_node = 0;
    for (s, (r, tp)) in scans.iter().zip(&trajectory.poses).enumerate() {
        let node = s > 0 && nodes.binary_search(&s).is_ok();
        let anchor = trajectory.poses[last_node].pose;
        let motion = node.then(|| anchor.between(&tp.pose));
        if node {
            last_node = s;
        }
        let since = trajectory.poses[last_node].pose.between(&tp.pose);
        lc.push(
            tp.time_s,
            r.scan,
            r.laser_offset,
            r.odom,
            tp.pose,
            since,
            motion,
        );
    }
    lc.finish()
}

/// One scan of a recording, as [`close_loops`] needs it.
pub struct ScanRef<'a> {
    pub scan: &'a LaserScan,
    pub laser_offset: Pose2,
    /// The odometry pose at the scan.
    pub odom: Pose2,
}

/// Searches closures for node `i` against older nodes the estimate puts
/// near it; adds the accepted ones to `g`. Returns whether one disagreed
/// with the estimate (χ² > 1).
#[allow(clippy::too_many_arguments)]
fn search_closures(
    g: &mut PoseGraph,
    i: usize,
    clouds: &[NodeCloud],
    travel: &[f64],
    cfg: &LoopClosureConfig,
    loop_window: &Window,
    near_window: Option<&Window>,
    cache: &mut SubmapCache,
    stats: &mut LoopClosureStats,
) -> (bool, bool) {
    let loop_info = info(cfg.loop_sigma_xy_m, cfg.loop_sigma_yaw_rad);
    // Candidate runs of old nodes near the estimate; nearest of each run.
    // The radius grows as the window has grown beyond its base.
    let radius = cfg.search_radius_m + (loop_window.xy_m - cfg.window_xy_m).max(0.0);
    let xi = g.poses[i];
    let mut runs: Vec<(f64, usize)> = Vec::new();
    let mut run: Option<(f64, usize)> = None;
    for j in 0..i {
        let near = travel[i] - travel[j] >= cfg.min_travel_m
            && g.poses[j].distance(&xi) <= radius
            && clouds[j].pts.len() >= 20;
        if near {
            let d = g.poses[j].distance(&xi);
            if run.is_none_or(|r| d < r.0) {
                run = Some((d, j));
            }
        } else if let Some(r) = run.take() {
            runs.push(r);
        }
    }
    if let Some(r) = run.take() {
        runs.push(r);
    }
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut disagree, mut closed) = (false, false);
    for &(_, c) in runs.iter().take(cfg.max_candidates) {
        let lo = c.saturating_sub(cfg.submap_half_nodes);
        let hi = (c + cfg.submap_half_nodes).min(i - 1);
        let old: Vec<usize> = (lo..=hi)
            .filter(|&m| travel[i] - travel[m] >= cfg.min_travel_m)
            .collect();
        let poses = &g.poses;
        let Some(grid) = cache.get(old, |nodes| {
            submap_grid(
                nodes.iter().map(|&m| (poses[m], &clouds[m])),
                cfg.resolution_m,
                cfg.sigma_m,
                cfg.window_xy_m + 1.0,
                cfg.window_xy_m,
            )
        }) else {
            continue;
        };
        let mut found = None;
        if let Some(w) = near_window {
            stats.near_searches += 1;
            found = correlative_match(grid, &clouds[i].pts, &xi, w);
        }
        if found.is_none() {
            stats.searches += 1;
            found = correlative_match(grid, &clouds[i].pts, &xi, loop_window);
        }
        let Some((p, score)) = found else {
            continue;
        };
        if score < cfg.min_score {
            continue;
        }
        stats.accepted += 1;
        let e = Edge {
            from: c,
            to: i,
            measurement: g.poses[c].between(&p),
            info: loop_info,
            robust: true,
        };
        if g.chi2(&e) > 1.0 {
            disagree = true;
        }
        closed = true;
        g.add_edge(e);
    }
    (disagree, closed)
}

/// Loop-closure submaps built since the poses last changed, keyed by their
/// nodes: consecutive query nodes along a revisited stretch mostly pick the
/// same old stretch, and rebuilding its pyramid each time dominated the
/// back end's cost. Cleared whenever the graph is re-optimised.
#[derive(Default)]
struct SubmapCache {
    entries: Vec<(Vec<usize>, Option<Pyramid>)>,
}

impl Clone for SubmapCache {
    /// A copy starts empty: the cache only saves rebuilding pyramids (a
    /// rebuilt one is the same), and a copied one would double its memory.
    fn clone(&self) -> Self {
        SubmapCache::default()
    }
}

impl SubmapCache {
    /// At most this many submaps are kept (each a few MB), newest last.
    const CAPACITY: usize = 4;

    fn clear(&mut self) {
        self.entries.clear();
    }

    /// The submap of `nodes`, built by `build` unless cached.
    fn get(
        &mut self,
        nodes: Vec<usize>,
        build: impl FnOnce(&[usize]) -> Option<Pyramid>,
    ) -> Option<&Pyramid> {
        let k = match self.entries.iter().position(|(n, _)| *n == nodes) {
            Some(k) => k,
            None => {
                let pyr = build(&nodes);
                if self.entries.len() >= Self::CAPACITY {
                    self.entries.remove(0);
                }
                self.entries.push((nodes, pyr));
                self.entries.len() - 1
            }
        };
        self.entries[k].1.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_world::{cast, heading_biased, ring_lap, ring_world};

    #[test]
    fn closes_a_drifted_ring_corridor() {
        let world = ring_world();
        // The middle of the ring, driven twice, 0.25 m steps.
        let truth = ring_lap(0.25).repeat(2);
        let scans: Vec<LaserScan> = truth.iter().map(|p| cast(&world, p)).collect();
        // The drifting estimate: true increments with a heading bias.
        let est = heading_biased(&truth, 0.01);
        let mut traj = Trajectory::new();
        for (i, p) in est.iter().enumerate() {
            traj.push(i as f64 * 0.2, *p);
        }
        let refs: Vec<ScanRef> = scans
            .iter()
            .zip(&est)
            .map(|(s, p)| ScanRef {
                scan: s,
                laser_offset: Pose2::IDENTITY,
                odom: *p,
            })
            .collect();
        // Nodes every 4 scans (1 m), as filter updates would be.
        let nodes: Vec<usize> = (1..truth.len()).filter(|i| i % 4 == 0).collect();
        let slam = SlamConfig::default();
        let end = truth.len() - 1;
        let drift = est[end].distance(&truth[end]);
        assert!(drift > 1.0, "{drift}");
        let r = close_loops(&refs, &traj, &nodes, &slam);
        assert!(r.stats.kept > 0, "{:?}", r.stats);
        assert_eq!(r.trajectory.len(), truth.len());
        assert!(r.map.is_some());
        // Relative poses between the laps (same place, one lap apart) agree.
        let lap = truth.len() / 2;
        let (mut worst, mut sum, mut count) = (0.0f64, 0.0, 0);
        for i in (0..lap).step_by(7) {
            let t = truth[i].between(&truth[i + lap]);
            let e = r.trajectory.poses[i]
                .pose
                .between(&r.trajectory.poses[i + lap].pose);
            let err = t.between(&e).x.hypot(t.between(&e).y);
            worst = worst.max(err);
            sum += err;
            count += 1;
        }
        let mean = sum / count as f64;
        assert!(
            mean < 0.05 && worst < 0.25,
            "lap-to-lap error mean {mean} worst {worst} m (drift {drift} m), {:?}",
            r.stats
        );
    }

    #[test]
    fn a_kinect_wide_view_is_narrow_and_a_laser_is_wide() {
        let mut narrow = cast(&ring_world(), &Pose2::IDENTITY);
        // A Kinect's 57° as 58 one-degree beams.
        narrow.ranges.truncate(58);
        let wide = cast(&ring_world(), &Pose2::IDENTITY);
        let cfg = LoopClosureConfig::default();
        assert!(!is_wide(&narrow, &cfg));
        assert!(is_wide(&wide, &cfg));
    }
}
