//! Scan-to-map matching against a particle's own map.
//!
//! The score is GMapping's endpoint likelihood (Grisetti et al. 2007): each
//! beam endpoint looks for an occupied cell within `kernel_size` cells whose
//! counterpart one cell back along the beam is not occupied (so the beam came
//! from the free side of the wall) and scores `exp(−d²/σ)` with `d` the
//! distance to that cell's mean endpoint. The optimiser first climbs that
//! score greedily (GMapping's scheme: six unit moves, step halved when none
//! improves; every other beam) and then refines with Gauss–Newton steps on
//! every beam: each endpoint's distance to the wall line through its matched
//! mean endpoint (point to line, the normal from the scan's neighbouring
//! beams), which gives sub-centimetre consistency where the discrete climb
//! stops at the step size and lets endpoints slide along walls.

use sweeper_map::{normalize_angle, Pose2};

use crate::tiled_map::{Cell, Cursor, TiledMap};

/// Matcher parameters; defaults are GMapping's ROS defaults where GMapping has
/// the parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct MatcherConfig {
    /// `sigma` (0.05, GMapping): endpoint-match Gaussian, `exp(−d²/sigma)`.
    pub sigma: f64,
    /// `kernelSize` (1, GMapping): cells searched around each endpoint.
    pub kernel_size: i32,
    /// `lstep` (0.05 m, GMapping): initial translational climb step.
    pub lstep_m: f64,
    /// `astep` (0.05 rad, GMapping): initial rotational climb step.
    pub astep_rad: f64,
    /// `iterations` (GMapping 5, ours 2): step halvings of the climb; ours
    /// stops at 1.25 cm / 0.7° since Gauss–Newton takes over from there.
    pub iterations: u32,
    /// `lsigma` (0.075, GMapping): likelihood Gaussian for the weights.
    pub lsigma: f64,
    /// Log-likelihood of an endpoint with no match, before the `1/lsigma`
    /// scaling (GMapping's nullLikelihood −0.5).
    pub null_likelihood: f64,
    /// A cell counts as occupied above this log-odds (0 = p > 0.5).
    pub occupied_log_odds: f32,
    /// Gauss–Newton refinement iterations after the climb (0 = GMapping's
    /// pure climb). Ours: 4.
    pub refine_iterations: u32,
    /// Use every `beam_skip+1`-th beam while climbing. GMapping's `lskip`
    /// is 0 (every beam); ours is 1: the climb only has to land near the
    /// optimum, the refinement and the weight still use every beam, and on
    /// intel910 (seeds 1–5) this scored 0.0324 m against 0.0347 m with every
    /// beam at half the climb's cost.
    pub beam_skip: usize,
    /// Ours: Gauss–Newton iterations with the wide `coarse_kernel` before the
    /// climb, to pull a far guess in cheaply (0 = off).
    pub coarse_iterations: u32,
    /// Ours (2): the kernel of those coarse iterations.
    pub coarse_kernel: i32,
    /// Ours (true): the Gauss–Newton refinement minimises each endpoint's
    /// distance to the wall line through its matched mean endpoint (the
    /// normal taken from the scan's neighbouring beams) instead of the
    /// distance to the mean itself, so endpoints may slide along walls.
    pub point_to_line: bool,
    /// Ours (0.05, = `sigma`): the Gaussian `exp(−d²/refine_sigma)` that
    /// weighs each endpoint pair in the Gauss–Newton refinement.
    pub refine_sigma: f64,
    /// Ours (0.1): point to line falls back to point to point when the
    /// lines constrain the translation this much less in one direction
    /// than in the other (smallest/largest eigenvalue of its normal
    /// equations), as when a depth camera sees a single wall.
    pub line_min_ratio: f64,
    /// Ours (100°): point to line only for scans whose endpoints span at
    /// least this bearing range. A narrow view (a Kinect's 57°) sees few wall
    /// directions, and there point to point, whose matched means also pin
    /// the position along a wall, mapped the simulated room better (demo map
    /// agreement 95.0 % against 92.1 % with lines).
    pub line_min_fov_rad: f64,
}

impl Default for MatcherConfig {
    /// The parameter registry's defaults ([`crate::params::PARAMS`]).
    fn default() -> Self {
        crate::config::SlamConfig::default().matcher
    }
}

impl MatcherConfig {
    /// Every field zero: the blank the registry's defaults are written on.
    pub(crate) const ZERO: MatcherConfig = MatcherConfig {
        sigma: 0.0,
        kernel_size: 0,
        lstep_m: 0.0,
        astep_rad: 0.0,
        iterations: 0,
        lsigma: 0.0,
        null_likelihood: 0.0,
        occupied_log_odds: 0.0,
        refine_iterations: 0,
        beam_skip: 0,
        coarse_iterations: 0,
        coarse_kernel: 0,
        point_to_line: false,
        refine_sigma: 0.0,
        line_min_ratio: 0.0,
        line_min_fov_rad: 0.0,
    };
}

/// Result of matching one scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchResult {
    /// Matched laser pose in the map.
    pub pose: Pose2,
    /// The climb score at `pose` (sum of `exp(−d²/σ)` over endpoints).
    pub score: f64,
    /// Log-likelihood of the scan at `pose` (GMapping's `l`).
    pub log_likelihood: f64,
    /// Endpoints that found a match.
    pub matched: usize,
}

/// A Gaussian prior on the matched laser pose: the motion model's spread
/// about the particle's motion sample. With it the matcher maximises
/// GMapping's proposal, the scan likelihood times the motion prior
/// (Grisetti et al. 2007, eq. 9), instead of the likelihood alone: a
/// direction the scan does not constrain (along the one wall a narrow view
/// sees) stays where the motion put it, and a jump the odometry does not
/// allow must buy its deviation with score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosePrior {
    /// The pose the deviation is measured from.
    pub mean: Pose2,
    /// Inverse covariance of (x, y, yaw), world frame.
    pub information: [[f64; 3]; 3],
}

impl PosePrior {
    /// A prior of covariance `cov` about `mean`; `None` when `cov` is not
    /// positive definite (no motion, or degenerate).
    pub fn new(mean: Pose2, cov: &[[f64; 3]; 3]) -> Option<PosePrior> {
        let info = invert3(cov)?;
        (info[0][0] > 0.0 && info[1][1] > 0.0 && info[2][2] > 0.0).then_some(PosePrior {
            mean,
            information: info,
        })
    }

    /// The deviation of `p` from the mean, with the heading wrapped.
    #[inline]
    fn deviation(&self, p: &Pose2) -> [f64; 3] {
        [
            p.x - self.mean.x,
            p.y - self.mean.y,
            normalize_angle(p.yaw - self.mean.yaw),
        ]
    }

    /// `½·ΔᵀΩΔ`: the negative log of the prior at `p` (up to a constant).
    pub fn cost(&self, p: &Pose2) -> f64 {
        let d = self.deviation(p);
        let mut c = 0.0;
        for a in 0..3 {
            for b in 0..3 {
                c += d[a] * self.information[a][b] * d[b];
            }
        }
        0.5 * c
    }
}

/// The inverse of a symmetric 3×3 matrix; `None` if singular.
fn invert3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let mut inv = [[0.0; 3]; 3];
    for (k, col) in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        .into_iter()
        .enumerate()
    {
        let x = solve3(*m, col)?;
        for r in 0..3 {
            inv[r][k] = x[r];
        }
    }
    Some(inv)
}

/// The score as a log-likelihood: each endpoint term `exp(−d²/σ)` is
/// `1 − d²/σ` near a match, the log of a Gaussian of variance σ/2 in `d`,
/// so the climb's score on every `step`-th beam, times `step`, and the
/// refinement's `Σ w·r²/refine_sigma` are on the scale of `½·ΔᵀΩΔ`.
fn objective(score_every_step: f64, step: usize, prior: Option<&PosePrior>, p: &Pose2) -> f64 {
    score_every_step * step as f64 - prior.map_or(0.0, |q| q.cost(p))
}

/// `floor` as an integer without a libm call (baseline x86-64 has no
/// rounding instruction, and this runs for every endpoint of every pose).
#[inline(always)]
fn floor_i32(v: f64) -> i32 {
    let t = v as i32;
    t - ((t as f64) > v) as i32
}

/// The endpoint search: best (squared distance, mean endpoint) near `e`,
/// among occupied cells within `k` cells whose counterpart one cell back
/// along the beam (`f`) is not occupied.
#[inline]
#[allow(clippy::too_many_arguments)]
fn best_match(
    cur: &mut Cursor,
    inv_res: f64,
    cfg: &MatcherConfig,
    ex: f64,
    ey: f64,
    fx: f64,
    fy: f64,
    k: i32,
) -> Option<(f64, f64, f64)> {
    let (cx, cy) = (floor_i32(ex * inv_res), floor_i32(ey * inv_res));
    let (gx, gy) = (floor_i32(fx * inv_res), floor_i32(fy * inv_res));
    let occ =
        |c: Option<Cell>| c.is_some_and(|c| c.log_odds() > cfg.occupied_log_odds && c.hits() > 0);
    let mut best: Option<(f64, f64, f64)> = None;
    for dy in -k..=k {
        for dx in -k..=k {
            let c = cur.get(cx + dx, cy + dy);
            if !occ(c) {
                continue;
            }
            if occ(cur.get(gx + dx, gy + dy)) {
                continue;
            }
            if let Some((mx, my)) = c.and_then(|c| c.mean_hit(cx + dx, cy + dy, 1.0 / inv_res)) {
                let d2 = (ex - mx) * (ex - mx) + (ey - my) * (ey - my);
                if best.is_none_or(|b| d2 < b.0) {
                    best = Some((d2, mx, my));
                }
            }
        }
    }
    best
}

/// Endpoints of a scan in the laser frame.
#[derive(Debug, Clone, Default)]
pub struct ScanPoints {
    pub pts: Vec<(f64, f64)>,
}

/// A pose's rotation and the per-point data the score needs, computed once
/// per evaluated pose rather than per beam.
struct Placed {
    c: f64,
    s: f64,
    x: f64,
    y: f64,
}

impl Placed {
    #[inline]
    fn new(p: &Pose2) -> Placed {
        let (s, c) = p.yaw.sin_cos();
        Placed {
            c,
            s,
            x: p.x,
            y: p.y,
        }
    }
    /// Endpoint and the point one cell back along the beam, in the map.
    #[inline]
    fn point(&self, px: f64, py: f64, back: (f64, f64)) -> (f64, f64, f64, f64) {
        let ex = self.x + self.c * px - self.s * py;
        let ey = self.y + self.s * px + self.c * py;
        let bx = ex - (self.c * back.0 - self.s * back.1);
        let by = ey - (self.s * back.0 + self.c * back.1);
        (ex, ey, bx, by)
    }
}

/// Per-scan precomputation: the "one cell back" offset of each endpoint.
fn backs(scan: &ScanPoints, res: f64) -> Vec<(f64, f64)> {
    scan.pts
        .iter()
        .map(|&(x, y)| {
            let r = x.hypot(y).max(1e-9);
            (x / r * res, y / r * res)
        })
        .collect()
}

/// Bearing range covered by a scan's endpoints (laser frame).
fn bearing_span_rad(scan: &ScanPoints) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in &scan.pts {
        let b = y.atan2(x);
        lo = lo.min(b);
        hi = hi.max(b);
    }
    (hi - lo).max(0.0)
}

/// Per-scan precomputation: the unit normal (laser frame) of the wall each
/// endpoint lies on, fitted to the endpoint and its neighbours within
/// 0.25 m: at least two beams either side, more until they span 0.1 m (two
/// cells), so that a dense scan (a depth camera's) gets a normal from the
/// same wall length as a 1° laser rather than from its range noise;
/// `(0, 0)` where the neighbourhood is too short or not a line (corners,
/// isolated points).
fn normals(scan: &ScanPoints) -> Vec<(f64, f64)> {
    const RADIUS_SQ: f64 = 0.25 * 0.25;
    const SPAN_SQ: f64 = 0.1 * 0.1;
    let pts = &scan.pts;
    let len = pts.len();
    let mut out = vec![(0.0, 0.0); len];
    for (i, o) in out.iter_mut().enumerate() {
        let (px, py) = pts[i];
        let near = |j: usize| (pts[j].0 - px).powi(2) + (pts[j].1 - py).powi(2) < RADIUS_SQ;
        // Sums relative to the endpoint, for the mean and scatter.
        let (mut n, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut add = |j: usize| {
            let (dx, dy) = (pts[j].0 - px, pts[j].1 - py);
            n += 1.0;
            sx += dx;
            sy += dy;
            sxx += dx * dx;
            sxy += dx * dy;
            syy += dy * dy;
        };
        let (mut lo, mut hi) = (i, i);
        for _ in 0..32 {
            let mut grew = false;
            if lo > 0 && near(lo - 1) {
                lo -= 1;
                add(lo);
                grew = true;
            }
            if hi + 1 < len && near(hi + 1) {
                hi += 1;
                add(hi);
                grew = true;
            }
            let span = (pts[hi].0 - pts[lo].0).powi(2) + (pts[hi].1 - pts[lo].1).powi(2);
            if !grew || (i - lo >= 2 && hi - i >= 2 && span >= SPAN_SQ) {
                break;
            }
        }
        let span = (pts[hi].0 - pts[lo].0).powi(2) + (pts[hi].1 - pts[lo].1).powi(2);
        if n < 3.0 || span < SPAN_SQ {
            continue;
        }
        let (mx, my) = (sx / n, sy / n);
        let cxx = sxx / n - mx * mx;
        let cxy = sxy / n - mx * my;
        let cyy = syy / n - my * my;
        // Eigenvalues of the 2×2 scatter; the normal is perpendicular to
        // the major axis.
        let tr = cxx + cyy;
        let disc = ((cxx - cyy).powi(2) + 4.0 * cxy * cxy).sqrt();
        let (l_max, l_min) = (0.5 * (tr + disc), 0.5 * (tr - disc));
        if l_max <= 0.0 || l_min > 0.1 * l_max {
            continue;
        }
        let a = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
        *o = (-a.sin(), a.cos());
    }
    out
}

fn score_with(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    back: &[(f64, f64)],
    laser: &Pose2,
    step: usize,
) -> f64 {
    let pl = Placed::new(laser);
    let mut cur = map.cursor();
    let inv_res = 1.0 / map.resolution_m();
    let inv_sigma = 1.0 / cfg.sigma;
    let mut s = 0.0;
    let mut i = 0;
    while i < scan.pts.len() {
        let (px, py) = scan.pts[i];
        let (ex, ey, fx, fy) = pl.point(px, py, back[i]);
        if let Some((d2, _, _)) =
            best_match(&mut cur, inv_res, cfg, ex, ey, fx, fy, cfg.kernel_size)
        {
            s += (-d2 * inv_sigma).exp();
        }
        i += step;
    }
    s
}

/// GMapping's score of the laser pose `laser`, every `step`-th beam.
pub fn score(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    laser: &Pose2,
    step: usize,
) -> f64 {
    let back = backs(scan, map.resolution_m());
    score_with(map, cfg, scan, &back, laser, step.max(1))
}

/// Score, log-likelihood and matched count at `laser`, all beams.
fn score_and_likelihood(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    back: &[(f64, f64)],
    laser: &Pose2,
) -> (f64, f64, usize) {
    let pl = Placed::new(laser);
    let mut cur = map.cursor();
    let inv_res = 1.0 / map.resolution_m();
    let inv_sigma = 1.0 / cfg.sigma;
    let (mut s, mut l, mut n) = (0.0, 0.0, 0);
    for (i, &(px, py)) in scan.pts.iter().enumerate() {
        let (ex, ey, fx, fy) = pl.point(px, py, back[i]);
        match best_match(&mut cur, inv_res, cfg, ex, ey, fx, fy, cfg.kernel_size) {
            Some((d2, _, _)) => {
                s += (-d2 * inv_sigma).exp();
                l += -d2 / cfg.lsigma;
                n += 1;
            }
            None => l += cfg.null_likelihood / cfg.lsigma,
        }
    }
    (s, l, n)
}

/// Greedy climb of the score from `init` (GMapping's `optimize`) at steps
/// `(ls, als)`, halved `iterations` times when no move improves; the pose
/// reached and its objective.
#[allow(clippy::too_many_arguments)]
fn climb_steps(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    back: &[(f64, f64)],
    init: &Pose2,
    prior: Option<&PosePrior>,
    steps: (f64, f64),
    iterations: u32,
) -> (Pose2, f64) {
    let step = cfg.beam_skip + 1;
    let mut cur = *init;
    let obj = |p: &Pose2| objective(score_with(map, cfg, scan, back, p, step), step, prior, p);
    let mut cur_score = obj(&cur);
    let (mut ls, mut als) = steps;
    let mut refinement = 0;
    // The move that led to `cur` at the current step size: its reverse
    // leads back to the pose just left, which scored lower, so it is skipped.
    let mut came_by: Option<usize> = None;
    loop {
        let mut best = cur;
        let mut best_score = cur_score;
        let mut best_move = None;
        let (s, c) = cur.yaw.sin_cos();
        let moves = climb_moves(ls, als);
        for (m, (mx, my, ma)) in moves.into_iter().enumerate() {
            if came_by == Some(m ^ 1) {
                continue;
            }
            let cand = Pose2::new(
                cur.x + c * mx - s * my,
                cur.y + s * mx + c * my,
                normalize_angle(cur.yaw + ma),
            );
            let sc = obj(&cand);
            if sc > best_score {
                best_score = sc;
                best = cand;
                best_move = Some(m);
            }
        }
        if best_score > cur_score {
            cur = best;
            cur_score = best_score;
            came_by = best_move;
        } else {
            came_by = None;
            refinement += 1;
            if refinement > iterations {
                break;
            }
            ls *= 0.5;
            als *= 0.5;
        }
    }
    (cur, cur_score)
}

/// Gauss–Newton steps on the matched mean endpoints — point to line where
/// `normals` gives the endpoint's wall normal, point to point otherwise —
/// with a Gaussian (`refine_sigma`) weight per pair so that poor matches
/// pull little.
#[allow(clippy::too_many_arguments)]
fn refine(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    back: &[(f64, f64)],
    normals: Option<&[(f64, f64)]>,
    init: &Pose2,
    kernel: i32,
    iterations: u32,
    prior: Option<&PosePrior>,
) -> Pose2 {
    let mut p = *init;
    for _ in 0..iterations {
        // Normal equations in (dx, dy, dθ) about the laser position.
        let mut h = [[0.0f64; 3]; 3];
        let mut g = [0.0f64; 3];
        // The point-to-point system alongside, for scenes where the lines
        // leave a direction unconstrained.
        let mut hp = [[0.0f64; 3]; 3];
        let mut gp = [0.0f64; 3];
        let mut n = 0;
        let pl = Placed::new(&p);
        let mut cur = map.cursor();
        let inv_res = 1.0 / map.resolution_m();
        for (i, &(px, py)) in scan.pts.iter().enumerate() {
            let (ex, ey, fx, fy) = pl.point(px, py, back[i]);
            let Some((d2, mx, my)) = best_match(&mut cur, inv_res, cfg, ex, ey, fx, fy, kernel)
            else {
                continue;
            };
            let w = (-d2 / cfg.refine_sigma).exp();
            let (rx, ry) = (ex - mx, ey - my);
            // d e / d θ = (−(ey − y), ex − x)
            let (jx, jy) = (-(ey - p.y), ex - p.x);
            let nl = normals.map_or((0.0, 0.0), |v| v[i]);
            let jr = [[1.0, 0.0, jx], [0.0, 1.0, jy]];
            let r = [rx, ry];
            for a in 0..3 {
                for k in 0..2 {
                    gp[a] += w * jr[k][a] * r[k];
                    for b in 0..3 {
                        hp[a][b] += w * jr[k][a] * jr[k][b];
                    }
                }
            }
            if nl != (0.0, 0.0) {
                // Point to line: r = n·(e − m), n rotated into the map.
                let (nx, ny) = (pl.c * nl.0 - pl.s * nl.1, pl.s * nl.0 + pl.c * nl.1);
                let r = nx * rx + ny * ry;
                let j = [nx, ny, nx * jx + ny * jy];
                for a in 0..3 {
                    g[a] += w * j[a] * r;
                    for b in 0..3 {
                        h[a][b] += w * j[a] * j[b];
                    }
                }
            } else {
                for a in 0..3 {
                    for k in 0..2 {
                        g[a] += w * jr[k][a] * r[k];
                        for b in 0..3 {
                            h[a][b] += w * jr[k][a] * jr[k][b];
                        }
                    }
                }
            }
            n += 1;
        }
        if n < 10 {
            break;
        }
        if normals.is_some() {
            // Eigenvalue ratio of the translational block: a scene of one
            // wall (a narrow depth camera's view) constrains nothing along it.
            let (a, b, c) = (h[0][0], h[0][1], h[1][1]);
            let disc = ((a - c) * (a - c) + 4.0 * b * b).sqrt();
            let (l_max, l_min) = (0.5 * (a + c + disc), 0.5 * (a + c - disc));
            let constrained = l_min > cfg.line_min_ratio * l_max;
            if !constrained {
                h = hp;
                g = gp;
            }
        }
        if let Some(q) = prior {
            // Minimising Σ w·r²/ρ + ½·ΔᵀΩΔ: the prior enters the normal
            // equations of Σ w·r² as (ρ/2)·Ω.
            let half_rho = 0.5 * cfg.refine_sigma;
            let dev = q.deviation(&p);
            for a in 0..3 {
                for b in 0..3 {
                    h[a][b] += half_rho * q.information[a][b];
                    g[a] += half_rho * q.information[a][b] * dev[b];
                }
            }
        }
        let Some(d) = solve3(h, [-g[0], -g[1], -g[2]]) else {
            break;
        };
        p = Pose2::new(p.x + d[0], p.y + d[1], normalize_angle(p.yaw + d[2]));
        if d[0].abs() < 1e-4 && d[1].abs() < 1e-4 && d[2].abs() < 1e-4 {
            break;
        }
    }
    p
}

/// Solves a 3×3 system by Cramer's rule; `None` if singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&a);
    if !d.is_finite() || d.abs() < 1e-12 {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *xk = det(&m) / d;
    }
    Some(x)
}

/// Matches `scan` taken at laser pose guess `init` against `map`: the
/// pose of highest score, or with `prior` of highest score times prior
/// ([`PosePrior`]).
pub fn match_scan(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    init: &Pose2,
    prior: Option<&PosePrior>,
) -> MatchResult {
    match_scan_from(map, cfg, scan, init, &[], prior)
}

/// [`match_scan`] from `init` and the `others` guesses too: each climbs at the first step size
/// until no move improves, and only the one that got highest (with the
/// prior's cost counted) goes on to the finer steps and the refinement.
/// Two starts thus cost one match and one coarse climb, not two matches:
/// the finer steps only polish the optimum the coarse climb has reached,
/// so they rarely reorder the starts. From one guess this is exactly
/// [`match_scan`]; the first of equal climbs wins.
pub fn match_scan_from(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    init: &Pose2,
    others: &[Pose2],
    prior: Option<&PosePrior>,
) -> MatchResult {
    let compare = !others.is_empty();
    let mut best: Option<(Pose2, f64)> = None;
    for start in std::iter::once(init).chain(others) {
        let reached = coarse_climb(map, cfg, scan, start, prior, compare);
        if best.is_none_or(|b| reached.1 > b.1) {
            best = Some(reached);
        }
    }
    finish_climb(map, cfg, scan, &best.map_or(*init, |b| b.0), prior)
}

/// The first stage of [`match_scan_from`] from one start: the climb at the
/// first step size (after the coarse Gauss–Newton iterations, when on),
/// and the objective it reached (computed without a climb only when
/// `compare`: with one start nothing is compared).
pub(crate) fn coarse_climb(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    start: &Pose2,
    prior: Option<&PosePrior>,
    compare: bool,
) -> (Pose2, f64) {
    let back = backs(scan, map.resolution_m());
    let mut p = *start;
    if cfg.coarse_iterations > 0 {
        let r = refine(
            map,
            cfg,
            scan,
            &back,
            None,
            &p,
            cfg.coarse_kernel,
            cfg.coarse_iterations,
            prior,
        );
        let obj = |q: &Pose2| objective(score_with(map, cfg, scan, &back, q, 1), 1, prior, q);
        if obj(&r) >= obj(&p) {
            p = r;
        }
    }
    if cfg.iterations > 0 {
        let steps = (cfg.lstep_m, cfg.astep_rad);
        climb_steps(map, cfg, scan, &back, &p, prior, steps, 0)
    } else if compare {
        let step = cfg.beam_skip + 1;
        let s = score_with(map, cfg, scan, &back, &p, step);
        (p, objective(s, step, prior, &p))
    } else {
        (p, 0.0)
    }
}

/// The second stage of [`match_scan_from`]: the finer steps of the climb
/// from `p` (a [`coarse_climb`]'s pose), the refinement and the scores.
pub(crate) fn finish_climb(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    p: &Pose2,
    prior: Option<&PosePrior>,
) -> MatchResult {
    let back = backs(scan, map.resolution_m());
    let mut p = *p;
    if cfg.iterations > 0 {
        let finer = (cfg.lstep_m * 0.5, cfg.astep_rad * 0.5);
        p = climb_steps(map, cfg, scan, &back, &p, prior, finer, cfg.iterations - 1).0;
    }
    finish_match(map, cfg, scan, &back, p, prior)
}

/// The score and likelihood at the climb's pose `p`, after the refinement.
fn finish_match(
    map: &TiledMap,
    cfg: &MatcherConfig,
    scan: &ScanPoints,
    back: &[(f64, f64)],
    p: Pose2,
    prior: Option<&PosePrior>,
) -> MatchResult {
    let mut p = p;
    let mut res = score_and_likelihood(map, cfg, scan, back, &p);
    if cfg.refine_iterations > 0 {
        let lines = cfg.point_to_line && bearing_span_rad(scan) >= cfg.line_min_fov_rad;
        let nrm = lines.then(|| normals(scan));
        let r = refine(
            map,
            cfg,
            scan,
            back,
            nrm.as_deref(),
            &p,
            cfg.kernel_size,
            cfg.refine_iterations,
            prior,
        );
        // Keep the refinement only if it did not lose score (with the
        // prior's cost counted).
        let refined = score_and_likelihood(map, cfg, scan, back, &r);
        let cost = |q: &Pose2| prior.map_or(0.0, |pr| pr.cost(q));
        if refined.0 - cost(&r) >= res.0 * 0.999 - cost(&p) {
            p = r;
            res = refined;
        }
    }
    let (score, log_likelihood, matched) = res;
    MatchResult {
        pose: p,
        score,
        log_likelihood,
        matched,
    }
}

/// The six moves of a hill climb: ±`ls` along x, along y, ±`als` in heading
/// (opposite moves are neighbours, so `m ^ 1` undoes move `m`).
#[inline]
pub(crate) fn climb_moves(ls: f64, als: f64) -> [(f64, f64, f64); 6] {
    [
        (ls, 0.0, 0.0),
        (-ls, 0.0, 0.0),
        (0.0, ls, 0.0),
        (0.0, -ls, 0.0),
        (0.0, 0.0, als),
        (0.0, 0.0, -als),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiled_map::{Beam, LogOddsModel};

    /// A 6 m × 4 m box room seen from `pose` by a 360° ray caster.
    fn room_beams(pose: &Pose2) -> Vec<Beam> {
        // Walls off the cell boundaries, as real walls are.
        let (xmin, xmax, ymin, ymax) = (-3.013, 2.982, -2.021, 1.976);
        (0..360)
            .map(|i| {
                let b = (i as f64).to_radians() - std::f64::consts::PI;
                let a = pose.yaw + b;
                let (s, c) = a.sin_cos();
                let mut t = f64::INFINITY;
                if c > 1e-9 {
                    t = t.min((xmax - pose.x) / c);
                }
                if c < -1e-9 {
                    t = t.min((xmin - pose.x) / c);
                }
                if s > 1e-9 {
                    t = t.min((ymax - pose.y) / s);
                }
                if s < -1e-9 {
                    t = t.min((ymin - pose.y) / s);
                }
                Beam {
                    range_m: t,
                    bearing_rad: b,
                    hit: true,
                    sigma_m: 0.0,
                }
            })
            .collect()
    }

    fn points(beams: &[Beam]) -> ScanPoints {
        ScanPoints {
            pts: beams
                .iter()
                .map(|b| {
                    (
                        b.range_m * b.bearing_rad.cos(),
                        b.range_m * b.bearing_rad.sin(),
                    )
                })
                .collect(),
        }
    }

    #[test]
    fn normals_are_perpendicular_to_walls_and_absent_at_gaps() {
        // A wall along y = 2 seen from the origin, then a far point alone.
        let mut pts: Vec<(f64, f64)> = (0..10).map(|i| (-0.5 + 0.1 * i as f64, 2.0)).collect();
        pts.push((5.0, 5.0));
        let n = normals(&ScanPoints { pts });
        for &(nx, ny) in &n[..10] {
            assert!(
                nx.abs() < 1e-9 && (ny.abs() - 1.0).abs() < 1e-9,
                "{nx} {ny}"
            );
        }
        assert_eq!(n[10], (0.0, 0.0));
    }

    #[test]
    fn with_a_motion_prior_a_view_of_one_wall_keeps_its_position_along_it() {
        let mut map = TiledMap::new(0.05);
        let model = LogOddsModel::default();
        let p0 = Pose2::new(0.1, -0.2, 0.3);
        for _ in 0..3 {
            map.integrate(&p0, &room_beams(&p0), &model);
        }
        // A 57° view straight at the y = 1.976 wall: nothing else in sight.
        let truth = Pose2::new(0.4, 0.2, std::f64::consts::FRAC_PI_2);
        let half = 28.5f64.to_radians();
        let narrow: Vec<Beam> = room_beams(&truth)
            .into_iter()
            .filter(|b| b.bearing_rad.abs() <= half)
            .collect();
        let scan = points(&narrow);
        // The odometry says 6 cm off along the wall and 4 cm towards it.
        let guess = Pose2::new(0.46, 0.24, std::f64::consts::FRAC_PI_2);
        let sd = 0.02f64;
        let cov = [[sd * sd, 0.0, 0.0], [0.0, sd * sd, 0.0], [0.0, 0.0, 1e-4]];
        let prior = PosePrior::new(guess, &cov).unwrap();
        let cfg = MatcherConfig::default();
        let r = match_scan(&map, &cfg, &scan, &guess, Some(&prior));
        // The wall pulls the distance to it towards the truth; the prior
        // keeps where along it.
        assert!(
            (r.pose.y - truth.y).abs() < 0.75 * (guess.y - truth.y).abs(),
            "{:?}",
            r.pose
        );
        assert!((r.pose.x - guess.x).abs() < 0.015, "{:?}", r.pose);
        // The prior costs what it should: nothing at its mean, ½·(d/σ)².
        assert_eq!(prior.cost(&guess), 0.0);
        let off = Pose2::new(guess.x + sd, guess.y, guess.yaw);
        assert!((prior.cost(&off) - 0.5).abs() < 1e-9);
        // A singular covariance gives no prior.
        assert!(PosePrior::new(guess, &[[0.0; 3]; 3]).is_none());
    }

    #[test]
    fn a_motion_prior_does_not_hold_back_a_well_constrained_match() {
        let mut map = TiledMap::new(0.05);
        let model = LogOddsModel::default();
        let p0 = Pose2::new(0.1, -0.2, 0.3);
        for _ in 0..3 {
            map.integrate(&p0, &room_beams(&p0), &model);
        }
        let truth = Pose2::new(0.5, 0.2, 0.35);
        let scan = points(&room_beams(&truth));
        let guess = Pose2::new(0.55, 0.16, 0.37);
        let sd = 0.05f64;
        let cov = [
            [sd * sd, 0.0, 0.0],
            [0.0, sd * sd, 0.0],
            [0.0, 0.0, 0.05 * 0.05],
        ];
        let prior = PosePrior::new(guess, &cov).unwrap();
        let r = match_scan(&map, &MatcherConfig::default(), &scan, &guess, Some(&prior));
        assert!(r.pose.distance(&truth) < 0.02, "{:?}", r.pose);
        assert!(
            normalize_angle(r.pose.yaw - truth.yaw).abs() < 0.01,
            "{:?}",
            r.pose
        );
    }

    #[test]
    fn recovers_a_perturbed_pose() {
        let mut map = TiledMap::new(0.05);
        let model = LogOddsModel::default();
        let p0 = Pose2::new(0.1, -0.2, 0.3);
        for _ in 0..3 {
            map.integrate(&p0, &room_beams(&p0), &model);
        }
        let truth = Pose2::new(0.5, 0.2, 0.35);
        let scan = points(&room_beams(&truth));
        let guess = Pose2::new(0.58, 0.15, 0.38);
        let cfg = MatcherConfig::default();
        let r = match_scan(&map, &cfg, &scan, &guess, None);
        assert!(r.pose.distance(&truth) < 0.02, "{:?}", r.pose);
        assert!(
            normalize_angle(r.pose.yaw - truth.yaw).abs() < 0.01,
            "{:?}",
            r.pose
        );
        // The match scores higher than the guess did.
        assert!(r.score > score(&map, &cfg, &scan, &guess, 1));
        assert!(r.matched > 300);
        // Gauss–Newton alone (no climb) from the same guess.
        let gn = MatcherConfig {
            iterations: 0,
            coarse_iterations: 4,
            ..MatcherConfig::default()
        };
        let r = match_scan(&map, &gn, &scan, &guess, None);
        assert!(r.pose.distance(&truth) < 0.02, "{:?}", r.pose);
        assert!(
            normalize_angle(r.pose.yaw - truth.yaw).abs() < 0.01,
            "{:?}",
            r.pose
        );
    }
}
