//! Loop closure: a pose-graph back end behind the particle filter.
//!
//! The filter keeps a map consistent locally but, on long logs, can come back
//! to a known place off by metres and map it twice. This back end takes the
//! best particle's trajectory and re-estimates it: its nodes are the poses at
//! filter updates (with their scans), consecutive nodes are tied by the
//! filter's relative motion, and loop-closure edges come from matching a
//! node's scan against a submap built from temporally distant nodes that the
//! current estimate puts nearby — a correlative search over a window of
//! positions and headings, exact by two-level branch and bound (Olson 2009,
//! "Real-time correlative scan matching"; Hess et al. 2016), accepted only
//! above a strong score. The graph grows in time order and is re-optimised
//! ([`crate::pose_graph`], Huber kernel on closures) whenever a new closure
//! disagrees with the estimate, so each search only has to bridge the drift
//! since the last closure. Finally closures still inconsistent with the
//! optimum are dropped, every scan's pose is re-anchored to its node (poses
//! between nodes carried by the filter's relative motion), and the map is
//! rebuilt by ray casting the node scans at the optimised poses.

use sweeper_map::{normalize_angle, OccupancyGrid, Pose2};
use sweeper_sense::LaserScan;

use crate::config::SlamConfig;
use crate::error::SlamError;
use crate::pose_graph::{Edge, PoseGraph};
use crate::tiled_map::TiledMap;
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
    /// Scans between nodes are re-matched against the neighbouring nodes'
    /// scans at the optimised poses within ±`scan_window_xy_m` (0.2 m) and
    /// ±`scan_window_yaw_rad` (0.05 rad) (0 = keep the filter's relative pose).
    pub scan_window_xy_m: f64,
    pub scan_window_yaw_rad: f64,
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
}

impl Default for LoopClosureConfig {
    fn default() -> Self {
        LoopClosureConfig {
            enabled: true,
            resolution_m: 0.05,
            sigma_m: 0.05,
            voxel_m: 0.1,
            max_range_m: 15.0,
            min_travel_m: 8.0,
            search_radius_m: 5.0,
            window_xy_m: 3.0,
            window_yaw_rad: 0.35,
            yaw_step_rad: 0.01,
            near_window_xy_m: 0.5,
            near_window_yaw_rad: 0.1,
            min_score: 0.6,
            submap_half_nodes: 5,
            local_nodes: 3,
            local_window_xy_m: 0.3,
            local_window_yaw_rad: 0.1,
            local_min_score: 0.3,
            scan_window_xy_m: 0.2,
            scan_window_yaw_rad: 0.05,
            max_candidates: 2,
            odom_sigma_xy_m: 0.1,
            odom_sigma_yaw_rad: 0.05,
            loop_sigma_xy_m: 0.05,
            loop_sigma_yaw_rad: 0.02,
            huber_c: 1.0,
            second_pass: false,
            outlier_chi: 3.0,
            min_fov_rad: 100f64.to_radians(),
        }
    }
}

/// Names accepted by [`LoopClosureConfig::set`] (also through `SlamConfig::set`).
pub const LOOP_PARAM_NAMES: &[&str] = &[
    "loopClosure",
    "loopMinScore",
    "loopSearchRadius",
    "loopWindowXY",
    "loopWindowYaw",
    "loopMinTravel",
    "loopSigma",
    "loopSubmapNodes",
    "loopLocalNodes",
    "loopScanWindow",
    "loopOdomSigmaXY",
    "loopOdomSigmaYaw",
    "loopClosureSigmaXY",
    "loopClosureSigmaYaw",
    "loopHuber",
    "loopLocalMinScore",
    "loopSecondPass",
    "loopMinFov",
    "loopNearWindow",
];

impl LoopClosureConfig {
    /// Sets one parameter by name (see [`LOOP_PARAM_NAMES`]).
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), SlamError> {
        let p = crate::config::ParamValue { key, value };
        let pos = || p.positive(false);
        let non_neg = || p.non_negative();
        let flag = || p.flag();
        match key {
            "loopClosure" => self.enabled = flag()?,
            "loopMinScore" => self.min_score = pos()?,
            "loopSearchRadius" => self.search_radius_m = pos()?,
            "loopWindowXY" => self.window_xy_m = pos()?,
            "loopWindowYaw" => self.window_yaw_rad = pos()?,
            "loopMinTravel" => self.min_travel_m = pos()?,
            "loopSigma" => self.sigma_m = pos()?,
            "loopSubmapNodes" => self.submap_half_nodes = p.count()?,
            "loopOdomSigmaXY" => self.odom_sigma_xy_m = pos()?,
            "loopOdomSigmaYaw" => self.odom_sigma_yaw_rad = pos()?,
            "loopClosureSigmaXY" => self.loop_sigma_xy_m = pos()?,
            "loopClosureSigmaYaw" => self.loop_sigma_yaw_rad = pos()?,
            "loopHuber" => self.huber_c = pos()?,
            "loopLocalMinScore" => self.local_min_score = pos()?,
            "loopNearWindow" => {
                let v = non_neg()?;
                self.near_window_xy_m = v;
                self.near_window_yaw_rad = v / 5.0;
            }
            "loopMinFov" => self.min_fov_rad = non_neg()?,
            "loopSecondPass" => self.second_pass = flag()?,
            "loopLocalNodes" => self.local_nodes = p.count()?,
            "loopScanWindow" => {
                let v = non_neg()?;
                self.scan_window_xy_m = v;
                self.scan_window_yaw_rad = v / 4.0;
            }
            _ => {
                return Err(SlamError::Param(format!(
                    "unknown loop-closure parameter {key:?}"
                )))
            }
        }
        Ok(())
    }
}

/// Whether the back end should run on these scans: at least half of them
/// span `cfg.min_fov_rad` or more (the sensor's field of view, from the
/// scan's angles).
pub fn wide_enough(scans: &[ScanRef], cfg: &LoopClosureConfig) -> bool {
    let wide = scans
        .iter()
        .filter(|s| {
            let n = s.scan.ranges.len().saturating_sub(1) as f64;
            s.scan.angle_increment.abs() * n >= cfg.min_fov_rad
        })
        .count();
    !scans.is_empty() && 2 * wide >= scans.len()
}

/// A node scan: endpoints in the robot frame, thinned.
#[derive(Debug, Clone, Default)]
pub struct NodeCloud {
    pub pts: Vec<(f64, f64)>,
}

impl NodeCloud {
    /// Endpoints of `scan` taken from laser pose `offset` on the robot.
    pub fn from_scan(scan: &LaserScan, offset: &Pose2, max_range_m: f64, voxel_m: f64) -> Self {
        let max_r = scan.range_max.min(max_range_m);
        let mut seen = std::collections::HashSet::new();
        let mut pts = Vec::new();
        for (i, &r) in scan.ranges.iter().enumerate() {
            let r = r as f64;
            if !r.is_finite() || r <= scan.range_min.max(0.02) || r >= max_r {
                continue;
            }
            let b = scan.angle(i);
            let (x, y) = offset.transform_point(r * b.cos(), r * b.sin());
            let key = ((x / voxel_m).floor() as i64, (y / voxel_m).floor() as i64);
            if seen.insert(key) {
                pts.push((x, y));
            }
        }
        NodeCloud { pts }
    }
}

/// `floor` as an integer without a libm call (as the matcher's).
#[inline(always)]
fn floor_i32(v: f64) -> i32 {
    let t = v as i32;
    t - ((t as f64) > v) as i32
}

/// Endpoint likelihood on a grid: each cell holds `exp(−d²/2σ²)` of the
/// distance to the nearest submap endpoint (0 beyond 3σ).
struct LikelihoodGrid {
    res: f64,
    /// Cell index of `vals[0]`.
    x0: i32,
    y0: i32,
    w: i32,
    h: i32,
    vals: Vec<f32>,
}

impl Clone for LikelihoodGrid {
    fn clone(&self) -> Self {
        LikelihoodGrid {
            vals: self.vals.clone(),
            ..*self
        }
    }
}

impl LikelihoodGrid {
    fn build(points: &[(f64, f64)], res: f64, sigma: f64, margin_m: f64) -> Option<Self> {
        if points.is_empty() {
            return None;
        }
        let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
        for &(x, y) in points {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        let x0 = ((lo.0 - margin_m) / res).floor() as i32;
        let y0 = ((lo.1 - margin_m) / res).floor() as i32;
        let w = ((hi.0 + margin_m) / res).ceil() as i32 - x0 + 1;
        let h = ((hi.1 + margin_m) / res).ceil() as i32 - y0 + 1;
        if w <= 0 || h <= 0 || (w as i64) * (h as i64) > 50_000_000 {
            return None;
        }
        let mut vals = vec![0.0f32; (w * h) as usize];
        let k = (3.0 * sigma / res).ceil() as i32;
        let inv = 1.0 / (2.0 * sigma * sigma);
        // exp(−(dx² + dy²)/2σ²) = exp(−dx²/2σ²)·exp(−dy²/2σ²): 2(2k+1)
        // exponentials per point instead of (2k+1)².
        let side = (2 * k + 1) as usize;
        let mut ex = vec![0.0f64; side];
        let mut ey = vec![0.0f64; side];
        for &(x, y) in points {
            let (cx, cy) = ((x / res).floor() as i32, (y / res).floor() as i32);
            for d in -k..=k {
                let mx = (cx + d) as f64 * res + 0.5 * res;
                let my = (cy + d) as f64 * res + 0.5 * res;
                ex[(d + k) as usize] = (-(mx - x) * (mx - x) * inv).exp();
                ey[(d + k) as usize] = (-(my - y) * (my - y) * inv).exp();
            }
            for dy in -k..=k {
                let iy = cy + dy - y0;
                if iy < 0 || iy >= h {
                    continue;
                }
                let fy = ey[(dy + k) as usize];
                let row = &mut vals[(iy * w) as usize..((iy + 1) * w) as usize];
                for dx in -k..=k {
                    let ix = cx + dx - x0;
                    if ix < 0 || ix >= w {
                        continue;
                    }
                    let v = (fy * ex[(dx + k) as usize]) as f32;
                    let c = &mut row[ix as usize];
                    if v > *c {
                        *c = v;
                    }
                }
            }
        }
        Some(LikelihoodGrid {
            res,
            x0,
            y0,
            w,
            h,
            vals,
        })
    }

    #[inline]
    fn at(&self, ix: i32, iy: i32) -> f32 {
        // One unsigned comparison per axis: negative offsets wrap to large.
        let (x, y) = (
            ix.wrapping_sub(self.x0) as u32,
            iy.wrapping_sub(self.y0) as u32,
        );
        if x >= self.w as u32 || y >= self.h as u32 {
            0.0
        } else {
            self.vals[y as usize * self.w as usize + x as usize]
        }
    }

    /// Bilinear value at a world point (cell values at cell centres).
    fn sample(&self, x: f64, y: f64) -> f64 {
        let fx = x / self.res - 0.5;
        let fy = y / self.res - 0.5;
        let (ix, iy) = (floor_i32(fx), floor_i32(fy));
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let v00 = self.at(ix, iy) as f64;
        let v10 = self.at(ix + 1, iy) as f64;
        let v01 = self.at(ix, iy + 1) as f64;
        let v11 = self.at(ix + 1, iy + 1) as f64;
        (v00 * (1.0 - tx) + v10 * tx) * (1.0 - ty) + (v01 * (1.0 - tx) + v11 * tx) * ty
    }

    /// The next pyramid level: cell (x, y) of level h holds the maximum of
    /// level 0 over the 2ʰ×2ʰ block of cells starting at (x, y), an upper
    /// bound for every offset in that block. `half` = 2ʰ⁻¹.
    fn next_level(&self, half: i32) -> LikelihoodGrid {
        // Separable: the maximum over (x, x + half) along rows, then over
        // (y, y + half) along columns; cells past the edge count as 0, and
        // every value is ≥ 0, so they drop out of the maximum.
        let (w, h, half) = (self.w as usize, self.h as usize, half as usize);
        let mut rows = self.vals.clone();
        if half < w {
            for r in rows.chunks_exact_mut(w) {
                for x in 0..w - half {
                    r[x] = r[x].max(r[x + half]);
                }
            }
        }
        // In place, top to bottom: row y reads row y + half, not yet changed.
        let mut vals = rows;
        if half < h {
            for y in 0..h - half {
                let (cur, below) = vals.split_at_mut((y + half) * w);
                for (o, b) in cur[y * w..(y + 1) * w].iter_mut().zip(&below[..w]) {
                    *o = o.max(*b);
                }
            }
        }
        LikelihoodGrid { vals, ..*self }
    }
}

/// A likelihood grid and its max pyramid (levels 0..=H, block side 2ʰ).
struct Pyramid {
    levels: Vec<LikelihoodGrid>,
}

impl Pyramid {
    /// Levels enough for a search of ±`window_m`.
    fn new(grid: LikelihoodGrid, window_m: f64) -> Pyramid {
        let wc = (window_m / grid.res).ceil().max(1.0) as i32;
        let mut top = 0;
        while (2 << top) <= wc && top < 5 {
            top += 1;
        }
        let mut levels = vec![grid];
        for h in 1..=top {
            let next = levels[h - 1].next_level(1 << (h - 1));
            levels.push(next);
        }
        Pyramid { levels }
    }

    fn fine(&self) -> &LikelihoodGrid {
        &self.levels[0]
    }
}

/// Where a correlative search looks, and what it accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Window {
    xy_m: f64,
    yaw_rad: f64,
    yaw_step_rad: f64,
    min_score: f64,
}

/// Exhaustive correlative search of `pts` (robot frame) on `grid` around
/// `guess`, exact by branch and bound over `block`-cell blocks, then refined
/// below the grid step by a bilinear climb. Returns the pose and its mean
/// likelihood (None when nothing reaches `min_score`).
fn correlative_match(
    pyr: &Pyramid,
    pts: &[(f64, f64)],
    guess: &Pose2,
    cfg: &Window,
) -> Option<(Pose2, f64)> {
    let (p, _) = discrete_search(pyr, pts, guess, cfg)?;
    Some(subcell_climb(pyr.fine(), pts, p, cfg.yaw_step_rad))
}

/// The branch-and-bound part of [`correlative_match`]: the best pose on
/// the search lattice (cell steps, `yaw_step_rad` headings) and its mean
/// cell likelihood.
fn discrete_search(
    pyr: &Pyramid,
    pts: &[(f64, f64)],
    guess: &Pose2,
    cfg: &Window,
) -> Option<(Pose2, f32)> {
    if pts.is_empty() {
        return None;
    }
    let grid = pyr.fine();
    let res = grid.res;
    let wc = (cfg.xy_m / res).ceil() as i32;
    let nyaw = (cfg.yaw_rad / cfg.yaw_step_rad).ceil() as i32;
    let n = pts.len() as f32;
    let top = pyr.levels.len() - 1;
    let step = 1i32 << top;
    // Per heading: each point's cell at the guess position.
    let mut cells: Vec<Vec<(i32, i32)>> = Vec::with_capacity((2 * nyaw + 1) as usize);
    let mut cands: Vec<(f32, usize, i32, i32)> = Vec::new();
    for k in -nyaw..=nyaw {
        let yaw = guess.yaw + k as f64 * cfg.yaw_step_rad;
        let (s, c) = yaw.sin_cos();
        let cl: Vec<(i32, i32)> = pts
            .iter()
            .map(|&(px, py)| {
                let x = guess.x + c * px - s * py;
                let y = guess.y + s * px + c * py;
                (floor_i32(x / res), floor_i32(y / res))
            })
            .collect();
        let ki = cells.len();
        let lv = &pyr.levels[top];
        let mut oy = -wc;
        while oy <= wc {
            let mut ox = -wc;
            while ox <= wc {
                let sc: f32 = cl.iter().map(|&(x, y)| lv.at(x + ox, y + oy)).sum();
                cands.push((sc / n, ki, ox, oy));
                ox += step;
            }
            oy += step;
        }
        cells.push(cl);
    }
    cands.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut best: Option<(f32, usize, i32, i32)> = None;
    // Depth-first branch and bound: a block is split into its four
    // half-size blocks until single offsets, best bound first.
    let min = cfg.min_score as f32;
    let mut stack: Vec<(usize, f32, usize, i32, i32)> = cands
        .iter()
        .rev()
        .map(|&(sc, ki, ox, oy)| (top, sc, ki, ox, oy))
        .collect();
    while let Some((h, bound, ki, ox, oy)) = stack.pop() {
        if bound < min || best.is_some_and(|b| bound <= b.0) {
            continue;
        }
        if h == 0 {
            best = Some((bound, ki, ox, oy));
            continue;
        }
        let half = 1i32 << (h - 1);
        let lv = &pyr.levels[h - 1];
        let mut kids: Vec<(f32, i32, i32)> = Vec::with_capacity(4);
        for (dx, dy) in [(0, 0), (half, 0), (0, half), (half, half)] {
            let (cx, cy) = (ox + dx, oy + dy);
            if cx > wc || cy > wc {
                continue;
            }
            let sc: f32 = cells[ki].iter().map(|&(x, y)| lv.at(x + cx, y + cy)).sum();
            kids.push((sc / n, cx, cy));
        }
        // Push worst first so the best child is expanded next.
        kids.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (sc, cx, cy) in kids {
            stack.push((h - 1, sc, ki, cx, cy));
        }
    }
    let (score, ki, fx, fy) = best?;
    let k = ki as i32 - nyaw;
    let p = Pose2::new(
        guess.x + fx as f64 * res,
        guess.y + fy as f64 * res,
        normalize_angle(guess.yaw + k as f64 * cfg.yaw_step_rad),
    );
    Some((p, score))
}

/// Sub-cell refinement of a lattice pose by a coordinate climb on the
/// bilinear likelihood field; returns the pose and its mean likelihood.
fn subcell_climb(
    grid: &LikelihoodGrid,
    pts: &[(f64, f64)],
    mut p: Pose2,
    yaw_step_rad: f64,
) -> (Pose2, f64) {
    let res = grid.res;
    let score_at = |q: &Pose2| -> f64 {
        let (s, c) = q.yaw.sin_cos();
        pts.iter()
            .map(|&(px, py)| grid.sample(q.x + c * px - s * py, q.y + s * px + c * py))
            .sum::<f64>()
            / pts.len() as f64
    };
    let mut cur = score_at(&p);
    let (mut ls, mut als) = (0.5 * res, 0.5 * yaw_step_rad);
    for _ in 0..4 {
        loop {
            let mut improved = false;
            for (mx, my, ma) in crate::matcher::climb_moves(ls, als) {
                let q = Pose2::new(p.x + mx, p.y + my, normalize_angle(p.yaw + ma));
                let s = score_at(&q);
                if s > cur {
                    cur = s;
                    p = q;
                    improved = true;
                }
            }
            if !improved {
                break;
            }
        }
        ls *= 0.5;
        als *= 0.5;
    }
    (p, cur)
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
}

/// One scan of the recording, as the back end needs it.
pub struct ScanRef<'a> {
    pub scan: &'a LaserScan,
    pub laser_offset: Pose2,
    /// The odometry pose at the scan.
    pub odom: Pose2,
}

/// The best correlative match from several guesses: the lattice search
/// from each (skipping a guess within a cell and a heading step of an
/// earlier one, whose window is nearly the same), then one sub-cell climb
/// from the best lattice pose.
fn best_match(
    pyr: &Pyramid,
    pts: &[(f64, f64)],
    guesses: &[Pose2],
    w: &Window,
) -> Option<(Pose2, f64)> {
    let res = pyr.fine().res;
    let mut best: Option<(Pose2, f32)> = None;
    for (k, g) in guesses.iter().enumerate() {
        let repeat = guesses[..k]
            .iter()
            .any(|e| e.distance(g) < res && normalize_angle(e.yaw - g.yaw).abs() < w.yaw_step_rad);
        if repeat {
            continue;
        }
        if let Some(m) = discrete_search(pyr, pts, g, w) {
            if best.is_none_or(|b| m.1 > b.1) {
                best = Some(m);
            }
        }
    }
    let (p, _) = best?;
    Some(subcell_climb(pyr.fine(), pts, p, w.yaw_step_rad))
}

fn info(sxy: f64, syaw: f64) -> [f64; 3] {
    let a = 1.0 / (sxy * sxy);
    [a, a, 1.0 / (syaw * syaw)]
}

/// Runs the back end. `scans[i]` is the scan whose filter pose is
/// `trajectory.poses[i]`; `nodes` are the scan indices of the filter updates
/// (ascending; scan 0 is added when missing).
pub fn close_loops(
    scans: &[ScanRef],
    trajectory: &Trajectory,
    nodes: &[usize],
    slam: &SlamConfig,
    cfg: &LoopClosureConfig,
) -> LoopClosureResult {
    let t0 = std::time::Instant::now();
    let n_scans = trajectory.len().min(scans.len());
    let mut node_scan: Vec<usize> = Vec::with_capacity(nodes.len() + 1);
    if n_scans > 0 {
        node_scan.push(0);
    }
    for &s in nodes {
        if s < n_scans && node_scan.last().is_none_or(|&l| s > l) {
            node_scan.push(s);
        }
    }
    let filt: Vec<Pose2> = node_scan
        .iter()
        .map(|&s| trajectory.poses[s].pose)
        .collect();
    let clouds: Vec<NodeCloud> = node_scan
        .iter()
        .map(|&s| {
            NodeCloud::from_scan(
                scans[s].scan,
                &scans[s].laser_offset,
                cfg.max_range_m.min(slam.max_urange_m),
                cfg.voxel_m,
            )
        })
        .collect();
    // Travel along the filter trajectory at each node.
    let mut travel = vec![0.0f64; filt.len()];
    for i in 1..filt.len() {
        travel[i] = travel[i - 1] + filt[i - 1].distance(&filt[i]);
    }
    let mut stats = LoopClosureStats {
        nodes: filt.len(),
        ..Default::default()
    };
    let loop_window = Window {
        xy_m: cfg.window_xy_m,
        yaw_rad: cfg.window_yaw_rad,
        yaw_step_rad: cfg.yaw_step_rad,
        min_score: cfg.min_score,
    };
    let local_window = Window {
        xy_m: cfg.local_window_xy_m,
        yaw_rad: cfg.local_window_yaw_rad,
        yaw_step_rad: cfg.yaw_step_rad,
        min_score: cfg.local_min_score,
    };
    let scan_window = Window {
        xy_m: cfg.scan_window_xy_m,
        yaw_rad: cfg.scan_window_yaw_rad,
        yaw_step_rad: (cfg.yaw_step_rad * 0.5).min(cfg.scan_window_yaw_rad.max(1e-3)),
        min_score: cfg.local_min_score,
    };
    let near_window =
        (cfg.near_window_xy_m > 0.0 && cfg.near_window_yaw_rad > 0.0).then_some(Window {
            xy_m: cfg.near_window_xy_m,
            yaw_rad: cfg.near_window_yaw_rad,
            yaw_step_rad: cfg.yaw_step_rad,
            min_score: cfg.min_score,
        });
    let mut prev_closed = false;
    let mut g = PoseGraph::new();
    let mut cache = SubmapCache::default();
    let odom_info = info(cfg.odom_sigma_xy_m, cfg.odom_sigma_yaw_rad);
    for i in 0..filt.len() {
        if i == 0 {
            g.add_node(filt[0]);
            continue;
        }
        let mut z = filt[i - 1].between(&filt[i]);
        if cfg.local_nodes > 0 && clouds[i].pts.len() >= 20 {
            // From the filter's relative motion and from the odometry's: the
            // filter's can slip where its own map is inconsistent.
            let zo = scans[node_scan[i - 1]]
                .odom
                .between(&scans[node_scan[i]].odom);
            let guesses = [g.poses[i - 1].compose(&z), g.poses[i - 1].compose(&zo)];
            let lo = i.saturating_sub(cfg.local_nodes);
            let grid = submap_grid(
                &g.poses,
                &clouds,
                lo..i,
                cfg.resolution_m,
                cfg.sigma_m,
                1.0,
                cfg.local_window_xy_m,
            );
            if let Some((p, _)) =
                grid.and_then(|grid| best_match(&grid, &clouds[i].pts, &guesses, &local_window))
            {
                z = g.poses[i - 1].between(&p);
                stats.local_matches += 1;
            }
        }
        let guess = g.poses[i - 1].compose(&z);
        g.add_node(guess);
        g.add_edge(Edge {
            from: i - 1,
            to: i,
            measurement: z,
            info: odom_info,
            robust: false,
        });
        if clouds[i].pts.len() < 20 {
            prev_closed = false;
            continue;
        }
        let (disagree, closed) = search_closures(
            &mut g,
            i,
            &clouds,
            &travel,
            cfg,
            &loop_window,
            near_window.as_ref().filter(|_| prev_closed),
            &mut cache,
            &mut stats,
        );
        prev_closed = closed;
        if disagree {
            cache.clear();
            g.optimize(10, cfg.huber_c);
            stats.optimizations += 1;
        }
    }
    g.optimize(30, cfg.huber_c);
    cache.clear();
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
            if !has[i] && clouds[i].pts.len() >= 20 {
                let near = i > 0 && has[i - 1];
                let (disagree, closed) = search_closures(
                    &mut g,
                    i,
                    &clouds,
                    &travel,
                    cfg,
                    &loop_window,
                    near_window.as_ref().filter(|_| near),
                    &mut cache,
                    &mut stats,
                );
                added |= disagree;
                has[i] = closed;
            }
        }
        if added {
            g.optimize(30, cfg.huber_c);
            stats.optimizations += 1;
        }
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
        g.optimize(30, cfg.huber_c);
        stats.optimizations += 1;
    }
    stats.kept = g.edges.iter().filter(|e| e.robust).count();

    // Re-anchor every scan to its node, and re-match it against the
    // neighbouring nodes' scans at their optimised poses.
    let mut out = Trajectory::new();
    let mut a = 0;
    let mut grid: Option<(usize, Option<Pyramid>)> = None;
    let mut prev: Option<(Pose2, Pose2)> = None;
    let refine = cfg.scan_window_xy_m > 0.0 && cfg.scan_window_yaw_rad > 0.0;
    #[allow(clippy::needless_range_loop)] // `s` indexes scans, trajectory and nodes
    for s in 0..n_scans {
        while a + 1 < node_scan.len() && node_scan[a + 1] <= s {
            a += 1;
        }
        let tp = &trajectory.poses[s];
        let mut pose = if node_scan.is_empty() {
            tp.pose
        } else {
            g.poses[a].compose(&filt[a].between(&tp.pose))
        };
        if refine && !node_scan.is_empty() && node_scan[a] != s {
            if grid.as_ref().is_none_or(|(k, _)| *k != a) {
                let nodes = a.saturating_sub(1)..(a + 2).min(node_scan.len());
                grid = Some((
                    a,
                    submap_grid(
                        &g.poses,
                        &clouds,
                        nodes,
                        cfg.resolution_m,
                        cfg.sigma_m,
                        0.5,
                        cfg.scan_window_xy_m,
                    ),
                ));
            }
            let cloud = NodeCloud::from_scan(
                scans[s].scan,
                &scans[s].laser_offset,
                cfg.max_range_m.min(slam.max_urange_m),
                cfg.voxel_m,
            );
            if cloud.pts.len() >= 20 {
                if let Some((_, Some(gr))) = &grid {
                    // From the re-anchored filter pose, and from the previous
                    // scan's pose carried by odometry.
                    let mut guesses = vec![pose];
                    if let Some((pp, po)) = prev {
                        guesses.push(pp.compose(&po.between(&scans[s].odom)));
                    }
                    if let Some((p, _)) = best_match(gr, &cloud.pts, &guesses, &scan_window) {
                        pose = p;
                        stats.refined_scans += 1;
                    }
                }
            }
        }
        prev = Some((pose, scans[s].odom));
        out.push(tp.time_s, pose);
    }
    for tp in trajectory.poses.iter().skip(n_scans) {
        out.push(tp.time_s, tp.pose);
    }
    // Rebuild the map from the node scans at their optimised poses.
    let mut map = TiledMap::new(slam.resolution_m);
    for (k, &s) in node_scan.iter().enumerate() {
        let beams = crate::filter::scan_beams(scans[s].scan, slam).0;
        map.integrate(
            &g.poses[k].compose(&scans[s].laser_offset),
            &beams,
            &slam.log_odds,
        );
    }
    stats.seconds = t0.elapsed().as_secs_f64();
    LoopClosureResult {
        trajectory: out,
        map: map.to_grid(slam.occupied_thresh, slam.free_thresh),
        stats,
    }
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
    let xi = g.poses[i];
    let mut runs: Vec<(f64, usize)> = Vec::new();
    let mut run: Option<(f64, usize)> = None;
    for j in 0..i {
        let near = travel[i] - travel[j] >= cfg.min_travel_m
            && g.poses[j].distance(&xi) <= cfg.search_radius_m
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
                poses,
                clouds,
                nodes.iter().copied(),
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

/// Scan-matched odometry: each scan is matched against a submap of the
/// `ODOM_SCANS` scans before its keyframe at their matched poses, from the wheel odometry's
/// increment, within ±0.2 m and ±0.1 rad; the matched pose replaces the
/// odometry where the match scores `cfg.local_min_score` or more, and the
/// wheel increment carries it otherwise. Returns one pose per scan, in the
/// odometry's frame (the first scan's odometry pose is kept). The filter
/// then samples its motion model around these increments, as GMapping is
/// often run on a laser scan matcher's odometry: wheel odometry that slips
/// in a turn otherwise leaves the matcher at the next update to recover a
/// heading error it may not capture (FR079).
pub fn scan_odometry(scans: &[ScanRef], slam: &SlamConfig, cfg: &LoopClosureConfig) -> Vec<Pose2> {
    const ODOM_SCANS: usize = 3;
    // The search window: ±3σ of the motion model for the increment, at
    // least ±0.2 m / ±0.1 rad; an increment whose 3σ exceeds ±0.5 m /
    // ±0.3 rad (scans a metre apart, as in the 910-scan Intel log) keeps
    // the wheel increment, since three scans cannot vouch for a match that
    // far off.
    let (min_xy, min_yaw, max_xy, max_yaw) = (0.2, 0.1, 0.5, 0.3);
    let m = &slam.motion;
    let window = |inc: &Pose2| -> Option<Window> {
        let (d, t) = (inc.x.hypot(inc.y), inc.yaw.abs());
        let xy = (3.0 * (m.srr * d + m.str * t)).max(min_xy);
        let yaw = (3.0 * (m.stt * t + m.srt * d)).max(min_yaw);
        (xy <= max_xy && yaw <= max_yaw).then_some(Window {
            xy_m: xy,
            yaw_rad: yaw,
            yaw_step_rad: 0.01,
            min_score: cfg.local_min_score,
        })
    };
    let max_range = cfg.max_range_m.min(slam.max_urange_m);
    let mut poses: Vec<Pose2> = Vec::with_capacity(scans.len());
    let mut clouds: Vec<NodeCloud> = Vec::with_capacity(scans.len());
    // The submap is rebuilt only once the robot has left the pose it was
    // built at by 0.25 m or 0.15 rad (a keyframe), not for every scan.
    let mut key: Option<(Pose2, Option<Pyramid>)> = None;
    for (i, s) in scans.iter().enumerate() {
        let cloud = NodeCloud::from_scan(s.scan, &s.laser_offset, max_range, cfg.voxel_m);
        let pose = if i == 0 {
            s.odom
        } else {
            let inc = scans[i - 1].odom.between(&s.odom);
            let guess = poses[i - 1].compose(&inc);
            // Standing still: nothing to correct (and no jitter added).
            let still = inc.x.hypot(inc.y) < 0.005 && inc.yaw.abs() < 0.005;
            let stale = key.as_ref().is_none_or(|(k, _)| {
                k.distance(&guess) >= 0.25 || normalize_angle(k.yaw - guess.yaw).abs() >= 0.15
            });
            if stale {
                let lo = i.saturating_sub(ODOM_SCANS);
                let grid = submap_grid(
                    &poses,
                    &clouds,
                    lo..i,
                    cfg.resolution_m,
                    cfg.sigma_m,
                    0.5 + max_xy,
                    min_xy,
                );
                key = Some((poses[i - 1], grid));
            }
            let matched = match (&key, window(&inc)) {
                (Some((_, Some(g))), Some(w)) if cloud.pts.len() >= 20 && !still => {
                    best_match(g, &cloud.pts, &[guess], &w)
                }
                _ => None,
            };
            matched.map_or(guess, |(p, _)| p)
        };
        poses.push(pose);
        clouds.push(cloud);
    }
    poses
}

/// The likelihood pyramid of the clouds of `nodes` at `poses`, for searches
/// of ±`window_m`.
fn submap_grid(
    poses: &[Pose2],
    clouds: &[NodeCloud],
    nodes: impl Iterator<Item = usize>,
    res: f64,
    sigma: f64,
    margin_m: f64,
    window_m: f64,
) -> Option<Pyramid> {
    let mut pts = Vec::new();
    for m in nodes {
        for &(px, py) in &clouds[m].pts {
            pts.push(poses[m].transform_point(px, py));
        }
    }
    LikelihoodGrid::build(&pts, res, sigma, margin_m).map(|g| Pyramid::new(g, window_m))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Endpoints of an L-shaped room corner with a pillar, seen from `pose`.
    fn room_points(pose: &Pose2) -> Vec<(f64, f64)> {
        let mut world = Vec::new();
        for i in 0..200 {
            let t = i as f64 * 0.05;
            world.push((t - 5.0, -3.0));
            world.push((t - 5.0, 4.0));
            world.push((-5.0, t * 0.7 - 3.0));
            world.push((5.0, t * 0.7 - 3.0));
        }
        for i in 0..20 {
            let a = i as f64 * 0.314;
            world.push((1.5 + 0.3 * a.cos(), 1.0 + 0.3 * a.sin()));
        }
        let inv = pose.inverse();
        world
            .iter()
            .map(|&(x, y)| inv.transform_point(x, y))
            .collect()
    }

    #[test]
    fn correlative_search_finds_a_far_offset_pose() {
        let c = LoopClosureConfig::default();
        let cfg = Window {
            xy_m: c.window_xy_m,
            yaw_rad: c.window_yaw_rad,
            yaw_step_rad: c.yaw_step_rad,
            min_score: c.min_score,
        };
        let submap_pose = Pose2::new(0.2, -0.4, 0.1);
        let world: Vec<(f64, f64)> = room_points(&submap_pose)
            .iter()
            .map(|&(x, y)| submap_pose.transform_point(x, y))
            .collect();
        let grid = Pyramid::new(LikelihoodGrid::build(&world, 0.05, 0.05, 4.0).unwrap(), 3.0);
        assert_eq!(grid.levels.len(), 6);
        let truth = Pose2::new(-1.0, 0.5, -0.2);
        let pts = room_points(&truth);
        // A guess 2 m and 0.25 rad off.
        let guess = Pose2::new(0.6, -0.7, 0.05);
        let (p, score) = correlative_match(&grid, &pts, &guess, &cfg).unwrap();
        // Bilinear sampling between cell centres: a perfect fit scores ~0.8.
        assert!(score > 0.75, "{score}");
        assert!(p.distance(&truth) < 0.02, "{p:?}");
        assert!(normalize_angle(p.yaw - truth.yaw).abs() < 0.005, "{p:?}");
    }

    #[test]
    fn pyramid_levels_bound_every_offset_in_their_block() {
        let pts = [(0.1, 0.1), (0.52, 0.33), (1.0, -0.4)];
        let g = LikelihoodGrid::build(&pts, 0.05, 0.05, 0.5).unwrap();
        let p = Pyramid::new(g.clone(), 0.4);
        assert_eq!(p.levels.len(), 4);
        for (h, lv) in p.levels.iter().enumerate() {
            let side = 1 << h;
            for y in g.y0..g.y0 + g.h {
                for x in g.x0..g.x0 + g.w {
                    let mut m = 0.0f32;
                    for d in 0..side * side {
                        m = m.max(g.at(x + d % side, y + d / side));
                    }
                    // Exactly the block maximum.
                    assert_eq!(lv.at(x, y), m, "level {h} at ({x}, {y})");
                }
            }
        }
    }

    /// Walls of a ring corridor around an inner block, with a few
    /// asymmetric features, as segments.
    /// A wall from one end point to the other.
    type Segment = ((f64, f64), (f64, f64));

    fn ring_world() -> Vec<Segment> {
        let rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
            vec![
                ((x0, y0), (x1, y0)),
                ((x1, y0), (x1, y1)),
                ((x1, y1), (x0, y1)),
                ((x0, y1), (x0, y0)),
            ]
        };
        let mut w = rect(-6.0, -4.0, 6.0, 4.0);
        w.extend(rect(-3.5, -1.5, 3.5, 1.5));
        w.extend(rect(-5.2, 3.0, -4.4, 4.0));
        w.extend(rect(1.0, -4.0, 1.6, -3.3));
        w.extend(rect(5.3, -0.5, 6.0, 0.9));
        w.extend(rect(-2.0, 1.5, -1.2, 2.1));
        w
    }

    fn cast(world: &[Segment], laser: &Pose2) -> LaserScan {
        let n = 181;
        let inc = std::f64::consts::PI / 180.0;
        let ranges = (0..n)
            .map(|i| {
                let a = laser.yaw - std::f64::consts::FRAC_PI_2 + i as f64 * inc;
                let (dx, dy) = (a.cos(), a.sin());
                let mut best = f64::INFINITY;
                for &((x0, y0), (x1, y1)) in world {
                    let (ex, ey) = (x1 - x0, y1 - y0);
                    let den = dx * ey - dy * ex;
                    if den.abs() < 1e-12 {
                        continue;
                    }
                    let (wx, wy) = (x0 - laser.x, y0 - laser.y);
                    let t = (wx * ey - wy * ex) / den;
                    let u = (wx * dy - wy * dx) / den;
                    if t > 0.0 && (0.0..=1.0).contains(&u) {
                        best = best.min(t);
                    }
                }
                best as f32
            })
            .collect();
        LaserScan {
            angle_min: -std::f64::consts::FRAC_PI_2,
            angle_max: std::f64::consts::FRAC_PI_2,
            angle_increment: inc,
            range_min: 0.0,
            range_max: 30.0,
            ranges,
        }
    }

    /// Two laps of the ring with a filter trajectory that drifts 0.57° per
    /// metre: the back end pulls the second lap onto the first.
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
        let cfg = LoopClosureConfig {
            enabled: true,
            ..Default::default()
        };
        let end = truth.len() - 1;
        let drift = est[end].distance(&truth[end]);
        assert!(drift > 1.0, "{drift}");
        let r = close_loops(&refs, &traj, &nodes, &slam, &cfg);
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

    /// `truth`'s increments chained with an extra turn of `rad_per_m` per
    /// metre driven: odometry with a heading bias.
    fn heading_biased(truth: &[Pose2], rad_per_m: f64) -> Vec<Pose2> {
        let mut out = vec![truth[0]];
        for w in truth.windows(2) {
            let d = w[0].between(&w[1]);
            let biased = Pose2::new(d.x, d.y, d.yaw + rad_per_m * d.x.hypot(d.y));
            let last = out[out.len() - 1];
            out.push(last.compose(&biased));
        }
        out
    }

    /// The ring lap driven once in `step_m` steps, as the poses.
    fn ring_lap(step_m: f64) -> Vec<Pose2> {
        let corners: [(f64, f64); 4] = [(-4.75, -2.75), (4.75, -2.75), (4.75, 2.25), (-4.75, 2.25)];
        let mut truth = Vec::new();
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let yaw = (b.1 - a.1).atan2(b.0 - a.0);
            let len = (b.0 - a.0).hypot(b.1 - a.1);
            let steps = (len / step_m) as usize;
            for s in 0..steps {
                let f = s as f64 / steps as f64;
                truth.push(Pose2::new(
                    a.0 + f * (b.0 - a.0),
                    a.1 + f * (b.1 - a.1),
                    yaw,
                ));
            }
        }
        truth
    }

    #[test]
    fn scan_odometry_removes_a_heading_bias() {
        let world = ring_world();
        let truth = ring_lap(0.1);
        let scans: Vec<LaserScan> = truth.iter().map(|p| cast(&world, p)).collect();
        // Wheel odometry turning 0.02 rad too much per metre.
        let odom = heading_biased(&truth, 0.02);
        let refs: Vec<ScanRef> = scans
            .iter()
            .zip(&odom)
            .map(|(s, p)| ScanRef {
                scan: s,
                laser_offset: Pose2::IDENTITY,
                odom: *p,
            })
            .collect();
        let cfg = LoopClosureConfig::default();
        assert!(wide_enough(&refs, &cfg));
        let so = scan_odometry(&refs, &SlamConfig::default(), &cfg);
        assert_eq!(so.len(), truth.len());
        let end = truth.len() - 1;
        let yaw_err = |p: &Pose2| normalize_angle(p.yaw - truth[end].yaw).abs();
        // About 0.6 rad of bias over the 30 m lap; the matched chain keeps
        // a small fraction of it.
        assert!(yaw_err(&odom[end]) > 0.5, "{}", yaw_err(&odom[end]));
        assert!(yaw_err(&so[end]) < 0.05, "{}", yaw_err(&so[end]));
        assert!(so[end].distance(&truth[end]) < 0.3, "{:?}", so[end]);
    }

    #[test]
    fn narrow_scans_skip_the_back_end() {
        fn r(s: &LaserScan) -> ScanRef<'_> {
            ScanRef {
                scan: s,
                laser_offset: Pose2::IDENTITY,
                odom: Pose2::IDENTITY,
            }
        }
        let mut narrow = cast(&ring_world(), &Pose2::IDENTITY);
        // A Kinect's 57° as 58 one-degree beams.
        narrow.ranges.truncate(58);
        let wide = cast(&ring_world(), &Pose2::IDENTITY);
        let cfg = LoopClosureConfig::default();
        assert!(!wide_enough(&[r(&narrow), r(&narrow)], &cfg));
        assert!(wide_enough(&[r(&wide), r(&narrow)], &cfg));
        assert!(!wide_enough(&[], &cfg));
    }

    #[test]
    fn parameters_parse_and_reject_garbage() {
        let mut c = LoopClosureConfig::default();
        for k in LOOP_PARAM_NAMES {
            let v = if *k == "loopClosure" || *k == "loopSecondPass" {
                "true"
            } else {
                "2"
            };
            c.set(k, v).unwrap_or_else(|e| panic!("{k}: {e}"));
        }
        assert!(c.enabled);
        // Through the filter's configuration, as `--param` sets it.
        let mut slam = SlamConfig::default();
        assert!(slam.loop_closure.enabled);
        slam.set_pair("loopClosure=false").unwrap();
        assert!(!slam.loop_closure.enabled);
        slam.set_pair("loopClosure=true").unwrap();
        slam.set_pair("loopMinScore=0.7").unwrap();
        assert!(slam.loop_closure.enabled);
        assert_eq!(slam.loop_closure.min_score, 0.7);
        assert!(slam.set_pair("loopWindowXY=-2").is_err());
        assert!(c.set("loopMinScore", "-1").is_err());
        assert!(c.set("loopClosure", "maybe").is_err());
        assert!(c.set("loopNonsense", "1").is_err());
    }
}
