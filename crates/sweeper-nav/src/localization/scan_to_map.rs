//! Scan-to-map refinement of the particle filter's estimate: a few
//! Gauss–Newton steps that pull the scan's endpoints onto the saved map's
//! obstacle surfaces, fused with the filter's own estimate as a prior.
//!
//! Why: the filter weighs its particles with `laser_max_beams` beams of the
//! scan and a wide `sigma_hit` (0.2 m), and spreads them with amcl's
//! generous odometry noise; its estimate is the mean of a cloud a few
//! decimetres across, and on a SLAM map — walls off by 5–15 cm here and
//! there — that mean wanders by 0.1–0.3 m from update to update. Matching
//! many beams of the same scan to the map's surfaces pins the pose to
//! within the map's own local accuracy wherever the view constrains it;
//! where it does not (one wall in the Kinect's 57° view), the prior keeps
//! the filter's estimate in the unconstrained direction.
//!
//! The cost, in the robot pose `x` (map frame), is
//! `Σᵢ ρ(sᵢ(x))/σ² + (x − x̂)ᵀ P⁻¹ (x − x̂)`: `sᵢ` the map's signed
//! distance at beam i's endpoint (bilinear between cell centres; zero on an
//! obstacle's face, negative inside it), `ρ` Huber's loss, beams whose
//! endpoint lies farther than `outlier_m` from every mapped surface (or in
//! unknown space) left out — they hit what the map lacks — and `x̂`, `P`
//! the filter's estimate and spread (floored at σ). The result is used
//! only when the filter is confident (spread below `max_correction_m`),
//! enough of the beams matched, and the correction stays within the bound
//! and within `gate_sigmas` of the filter's spread; else the filter's
//! estimate stands.
//!
//! The SLAM crate has its own matchers, against the endpoints of its
//! submaps; this one matches against an [`OccupancyGrid`] as saved, the
//! map amcl localises on.

use crate::error::{non_negative, positive, NavError};
use sweeper_map::distance::distance_transform;
use sweeper_map::{normalize_angle, CellState, OccupancyGrid, Pose2};
use sweeper_sense::LaserScan;

/// Refinement parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanToMapConfig {
    /// Refine at all. Default true.
    pub enabled: bool,
    /// Beams used, evenly spread over the scan. Default 160: a quarter of
    /// the Kinect pseudo-scan's 640, every 0.36° (its neighbours see the
    /// same stretch of wall; more beams only repeat it).
    pub max_beams: usize,
    /// Endpoint noise σ, m, before the map's cell is added (the total is
    /// √(σ² + res²/12), the cell's quantisation as a uniform error).
    /// Default 0.05: GMapping's `sigma` for endpoint matches.
    pub sigma_m: f64,
    /// Huber's threshold, in σ: residuals beyond it count linearly.
    /// Default 1.345 (Huber's 95 %-efficiency constant).
    pub huber_k: f64,
    /// A beam whose endpoint is farther than this from the map's surfaces
    /// (at the filter's estimate and at each step) is left out, m.
    /// Default 0.3: larger than the SLAM map's wall errors (5–15 cm) plus
    /// the filter's spread when it is trusted, smaller than the gap to
    /// most things the map lacks.
    pub outlier_m: f64,
    /// Fewest beams that must match for the result to be used, and the
    /// least share of the beams tried. Defaults 20 and 0.5: a view mostly
    /// of what the map lacks (or of nothing: a wall inside the Kinect's
    /// 0.8 m minimum range) does not move the estimate.
    pub min_matched: usize,
    pub min_matched_share: f64,
    /// The correction must lie within this many standard deviations of
    /// the filter's own spread (floored at σ), in position and in yaw: the
    /// scan refines the filter's hypothesis, it does not replace it.
    /// Default 3.
    pub gate_sigmas: f64,
    /// Largest correction used, m and rad; the filter must also be this
    /// confident (its spread below `max_correction_m`). Default 0.25 m
    /// (the filter's update distance) and 0.2 rad (its update angle).
    pub max_correction_m: f64,
    pub max_correction_rad: f64,
    /// Gauss–Newton iterations at most. Default 10 (it converges in 3–5
    /// from within the bound).
    pub iterations: usize,
    /// Count an unknown cell nearer an obstacle cell than any free one
    /// (behind a SLAM map's one- or two-cell wall) as inside the wall, as
    /// the likelihood field does, instead of unusable. Default false: on,
    /// a match from the true pose succeeded at 192 of the 337 updates of
    /// the seed-1 open-loop run instead of 30, but over seeds 1–3 the
    /// filter did no better with it (mean RMSE 0.201 m against 0.189 m, on
    /// the maps of session 9 before its SLAM change). The open-loop
    /// harness's map-floor measurement turns it on, so that the floor
    /// covers most of the route.
    pub behind_walls_inside: bool,
}

impl Default for ScanToMapConfig {
    fn default() -> Self {
        ScanToMapConfig {
            enabled: true,
            max_beams: 160,
            sigma_m: 0.05,
            huber_k: 1.345,
            outlier_m: 0.3,
            min_matched: 20,
            min_matched_share: 0.5,
            gate_sigmas: 3.0,
            max_correction_m: 0.25,
            max_correction_rad: 0.2,
            iterations: 10,
            behind_walls_inside: false,
        }
    }
}

impl ScanToMapConfig {
    pub fn check(&self) -> Result<(), NavError> {
        positive("scan_to_map sigma_m", self.sigma_m)?;
        positive("scan_to_map huber_k", self.huber_k)?;
        positive("scan_to_map outlier_m", self.outlier_m)?;
        non_negative("scan_to_map min_matched_share", self.min_matched_share)?;
        positive("scan_to_map gate_sigmas", self.gate_sigmas)?;
        non_negative("scan_to_map max_correction_m", self.max_correction_m)?;
        non_negative("scan_to_map max_correction_rad", self.max_correction_rad)?;
        if self.max_beams < 3 {
            return Err(NavError::BadParameter {
                name: "scan_to_map max_beams",
                expected: "at least 3",
                value: self.max_beams as f64,
            });
        }
        Ok(())
    }
}

/// What one refinement found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refinement {
    /// The refined robot pose (map frame).
    pub pose: Pose2,
    /// Beams that matched the map at the end.
    pub matched: usize,
    /// Beams tried.
    pub beams: usize,
    /// Root mean square signed distance of the matched beams, m.
    pub rms_m: f64,
}

/// The saved map's signed distance field and the refinement over it.
#[derive(Debug, Clone)]
pub struct ScanToMap {
    cfg: ScanToMapConfig,
    width: usize,
    height: usize,
    resolution_m: f64,
    origin: Pose2,
    to_grid: Pose2,
    /// Signed distance to the nearest obstacle face per cell, m (NaN:
    /// unknown, unless behind a wall and so configured), clamped to
    /// ±(outlier_m + 2 cells).
    sdf: Vec<f32>,
    sigma_total_m: f64,
}

impl ScanToMap {
    pub fn new(map: &OccupancyGrid, cfg: ScanToMapConfig) -> Result<Self, NavError> {
        cfg.check()?;
        let res = map.resolution_m();
        let to_occupied = distance_transform(map, |c| c == CellState::Occupied);
        let to_free = distance_transform(map, |c| c == CellState::Free);
        let cap = (cfg.outlier_m + 2.0 * res) as f32;
        let half = 0.5f32;
        let sdf = map
            .cells()
            .iter()
            .enumerate()
            .map(|(i, &s)| match s {
                // Behind a wall (nearer its cells than any free one): inside
                // it, as the likelihood field counts it, when configured.
                CellState::Unknown if cfg.behind_walls_inside && to_occupied[i] < to_free[i] => {
                    (-(to_free[i] - half) * res as f32).max(-cap)
                }
                CellState::Unknown => f32::NAN,
                // The face lies half a cell from the centre of the
                // obstacle cell next to it.
                CellState::Free => ((to_occupied[i] - half) * res as f32).min(cap),
                CellState::Occupied => (-(to_free[i] - half) * res as f32).max(-cap),
            })
            .collect();
        Ok(ScanToMap {
            cfg,
            width: map.width(),
            height: map.height(),
            resolution_m: res,
            origin: map.origin(),
            to_grid: map.origin().inverse(),
            sdf,
            sigma_total_m: (cfg.sigma_m * cfg.sigma_m + res * res / 12.0).sqrt(),
        })
    }

    pub fn config(&self) -> &ScanToMapConfig {
        &self.cfg
    }

    /// Signed distance and its gradient at grid-frame point (x, y), m;
    /// None off the map or next to unknown space.
    fn sample(&self, x: f64, y: f64) -> Option<(f64, f64, f64)> {
        let inv = 1.0 / self.resolution_m;
        let u = x * inv - 0.5;
        let v = y * inv - 0.5;
        let (i, j) = (u.floor(), v.floor());
        if i < 0.0 || j < 0.0 || i + 1.0 >= self.width as f64 || j + 1.0 >= self.height as f64 {
            return None;
        }
        let (fx, fy) = (u - i, v - j);
        let k = j as usize * self.width + i as usize;
        let v00 = f64::from(self.sdf[k]);
        let v10 = f64::from(self.sdf[k + 1]);
        let v01 = f64::from(self.sdf[k + self.width]);
        let v11 = f64::from(self.sdf[k + self.width + 1]);
        let d = (1.0 - fy) * ((1.0 - fx) * v00 + fx * v10) + fy * ((1.0 - fx) * v01 + fx * v11);
        if !d.is_finite() {
            return None;
        }
        let gx = ((1.0 - fy) * (v10 - v00) + fy * (v11 - v01)) * inv;
        let gy = ((1.0 - fx) * (v01 - v00) + fx * (v11 - v10)) * inv;
        Some((d, gx, gy))
    }

    /// Up to `max_beams` evenly spread endpoints of `scan`, in the robot
    /// frame (the sensor at `sensor_offset`).
    pub fn robot_points(&self, scan: &LaserScan, sensor_offset: &Pose2) -> Vec<(f64, f64)> {
        let hits: Vec<usize> = (0..scan.ranges.len()).filter(|&i| scan.is_hit(i)).collect();
        let used = self.cfg.max_beams.min(hits.len());
        let step = if used > 1 {
            (hits.len() - 1) as f64 / (used - 1) as f64
        } else {
            0.0
        };
        let (s, c) = sensor_offset.yaw.sin_cos();
        (0..used)
            .map(|k| {
                let i = hits[((k as f64 * step).round() as usize).min(hits.len() - 1)];
                let r = f64::from(scan.ranges[i]);
                let (sa, ca) = scan.angle(i).sin_cos();
                let (bx, by) = (r * ca, r * sa);
                (
                    sensor_offset.x + c * bx - s * by,
                    sensor_offset.y + s * bx + c * by,
                )
            })
            .collect()
    }

    /// Refines `prior` (map frame; standard deviations `std_xy_m`,
    /// `std_yaw_rad`) against the scan's robot-frame `points`. None when
    /// the result is not to be used (see the module docs).
    pub fn refine(
        &self,
        points: &[(f64, f64)],
        prior: &Pose2,
        std_xy_m: f64,
        std_yaw_rad: f64,
    ) -> Option<Refinement> {
        self.solve(points, prior, std_xy_m, std_yaw_rad, false)
    }

    /// As [`Self::refine`], the heading only: the position stays the
    /// prior's (a turn in place, where the robot has not moved).
    pub fn refine_heading(
        &self,
        points: &[(f64, f64)],
        prior: &Pose2,
        std_xy_m: f64,
        std_yaw_rad: f64,
    ) -> Option<Refinement> {
        self.solve(points, prior, std_xy_m, std_yaw_rad, true)
    }

    fn solve(
        &self,
        points: &[(f64, f64)],
        prior: &Pose2,
        std_xy_m: f64,
        std_yaw_rad: f64,
        heading_only: bool,
    ) -> Option<Refinement> {
        let cfg = &self.cfg;
        let too_spread = std_xy_m.is_nan() || std_xy_m > cfg.max_correction_m;
        if !cfg.enabled || too_spread || points.len() < cfg.min_matched {
            return None;
        }
        let sigma = self.sigma_total_m;
        // Prior information, floored so a collapsed cloud still lets the
        // scan move it.
        let (sd_xy, sd_a) = (std_xy_m.max(sigma), std_yaw_rad.max(sigma));
        let info_xy = 1.0 / (sd_xy * sd_xy);
        let info_a = 1.0 / (sd_a * sd_a);
        let g0 = self.to_grid.compose(prior);
        let mut g = g0;
        let inv_s2 = 1.0 / (sigma * sigma);
        let k = cfg.huber_k * sigma;
        let mut matched = 0;
        let mut sq = 0.0;
        for _ in 0..cfg.iterations.max(1) {
            let (s, c) = g.yaw.sin_cos();
            let mut h = [[0.0f64; 3]; 3];
            let mut b = [0.0f64; 3];
            matched = 0;
            sq = 0.0;
            for &(qx, qy) in points {
                let (rx, ry) = (c * qx - s * qy, s * qx + c * qy);
                let Some((d, dx, dy)) = self.sample(g.x + rx, g.y + ry) else {
                    continue;
                };
                if d.abs() > cfg.outlier_m {
                    continue;
                }
                matched += 1;
                sq += d * d;
                let w = if d.abs() <= k { 1.0 } else { k / d.abs() } * inv_s2;
                // ∂(endpoint)/∂yaw = (−ry, rx).
                let j = [dx, dy, -dx * ry + dy * rx];
                for (r, jr) in j.iter().enumerate() {
                    b[r] += w * jr * d;
                    for (cc, jc) in j.iter().enumerate() {
                        h[r][cc] += w * jr * jc;
                    }
                }
            }
            if matched < cfg.min_matched
                || (matched as f64) < cfg.min_matched_share * points.len() as f64
            {
                return None;
            }
            let e = [g.x - g0.x, g.y - g0.y, normalize_angle(g.yaw - g0.yaw)];
            for (r, info) in [info_xy, info_xy, info_a].into_iter().enumerate() {
                h[r][r] += info;
                b[r] += info * e[r];
            }
            let step = if heading_only {
                // The yaw row alone: x and y held at the prior's.
                if h[2][2].is_nan() || h[2][2] <= 0.0 {
                    return None;
                }
                [0.0, 0.0, b[2] / h[2][2]]
            } else {
                solve3(&h, &b)?
            };
            g = Pose2::new(
                g.x - step[0],
                g.y - step[1],
                normalize_angle(g.yaw - step[2]),
            );
            if step[0].hypot(step[1]) < 1e-4 && step[2].abs() < 1e-4 {
                break;
            }
        }
        let pose = self.origin.compose(&g);
        let moved = pose.distance(prior);
        let turned = normalize_angle(pose.yaw - prior.yaw).abs();
        let bound_m = cfg.max_correction_m.min(cfg.gate_sigmas * sd_xy);
        let bound_rad = cfg.max_correction_rad.min(cfg.gate_sigmas * sd_a);
        if !(moved <= bound_m && turned <= bound_rad) {
            return None;
        }
        Some(Refinement {
            pose,
            matched,
            beams: points.len(),
            rms_m: (sq / matched.max(1) as f64).sqrt(),
        })
    }
}

/// Solves the symmetric positive definite 3 × 3 system `h · x = b`
/// (Cholesky); None when it is not positive definite.
fn solve3(h: &[[f64; 3]; 3], b: &[f64; 3]) -> Option<[f64; 3]> {
    let mut l = [[0.0f64; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let mut sum = h[i][j];
            for (a, b) in l[i][..j].iter().zip(&l[j][..j]) {
                sum -= a * b;
            }
            if i == j {
                if sum.is_nan() || sum <= 0.0 {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    let mut y = [0.0f64; 3];
    for i in 0..3 {
        let mut sum = b[i];
        for kk in 0..i {
            sum -= l[i][kk] * y[kk];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0f64; 3];
    for i in (0..3).rev() {
        let mut sum = y[i];
        for kk in i + 1..3 {
            sum -= l[kk][i] * x[kk];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use sweeper_map::GridCell;

    /// A 4 m × 3 m room with 1-cell walls and a pillar, at 5 cm.
    fn room() -> OccupancyGrid {
        let (w, h) = (80, 60);
        let mut g = OccupancyGrid::new(w, h, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        for col in 0..w {
            g.set(GridCell { col, row: 0 }, CellState::Occupied);
            g.set(GridCell { col, row: h - 1 }, CellState::Occupied);
        }
        for row in 0..h {
            g.set(GridCell { col: 0, row }, CellState::Occupied);
            g.set(GridCell { col: w - 1, row }, CellState::Occupied);
        }
        for col in 50..54 {
            for row in 20..24 {
                g.set(GridCell { col, row }, CellState::Occupied);
            }
        }
        g
    }

    /// Robot-frame endpoints of a 360° scan from `pose`, ray-marched on the
    /// grid (to the first occupied cell's face, to 1 mm).
    fn scan_points(g: &OccupancyGrid, pose: &Pose2, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .filter_map(|i| {
                let a = i as f64 * std::f64::consts::TAU / n as f64;
                let (s, c) = (pose.yaw + a).sin_cos();
                let mut r = 0.0;
                while r < 6.0 {
                    let (x, y) = (pose.x + r * c, pose.y + r * s);
                    let cell = g.world_to_cell(x, y)?;
                    if g.get(cell) == Some(CellState::Occupied) {
                        return Some((r * a.cos(), r * a.sin()));
                    }
                    r += 0.001;
                }
                None
            })
            .collect()
    }

    /// The room's matcher, a true pose and its 360-beam scan.
    fn room_view() -> (ScanToMap, Pose2, Vec<(f64, f64)>) {
        let g = room();
        let truth = Pose2::new(1.3, 1.6, 0.4);
        let pts = scan_points(&g, &truth, 360);
        (
            ScanToMap::new(&g, ScanToMapConfig::default()).unwrap(),
            truth,
            pts,
        )
    }

    #[test]
    fn pulls_an_offset_estimate_onto_the_map() {
        let (m, truth, pts) = room_view();
        let guess = Pose2::new(1.42, 1.5, 0.45);
        let r = m.refine(&pts, &guess, 0.15, 0.1).expect("a refinement");
        assert!(r.pose.distance(&truth) < 0.01, "{:?}", r.pose);
        assert!(normalize_angle(r.pose.yaw - truth.yaw).abs() < 0.01);
        assert!(r.matched > 300 && r.rms_m < 0.01, "{r:?}");
    }

    #[test]
    fn refines_the_heading_alone_after_a_turn_in_place() {
        let (m, truth, pts) = room_view();
        // The position 3 cm off, the heading 0.05 rad off: the heading is
        // corrected (to what the offset position allows), the position
        // stays exactly the prior's.
        let guess = Pose2::new(1.33, 1.6, 0.45);
        let r = m.refine_heading(&pts, &guess, 0.1, 0.1).expect("a heading");
        assert_eq!((r.pose.x, r.pose.y), (guess.x, guess.y));
        assert!(
            normalize_angle(r.pose.yaw - truth.yaw).abs() < 0.02,
            "{r:?}"
        );
        let full = m.refine(&pts, &guess, 0.1, 0.1).expect("a refinement");
        assert!(full.pose.distance(&truth) < 0.01, "{full:?}");
    }

    #[test]
    fn keeps_the_prior_where_the_view_does_not_constrain_it() {
        // Beams only on the wall x = 0 (a sensor facing it): the pose along
        // the wall is unconstrained and stays at the prior's y.
        let g = room();
        let m = ScanToMap::new(&g, ScanToMapConfig::default()).unwrap();
        let truth = Pose2::new(1.0, 1.5, std::f64::consts::PI);
        let pts: Vec<(f64, f64)> = (-10..=10)
            .map(|i| {
                let a = 0.02 * i as f64;
                // Distance to the wall's face at x = 0.05.
                let r = 0.95 / a.cos();
                (r * a.cos(), r * a.sin())
            })
            .collect();
        let guess = Pose2::new(1.08, 1.6, std::f64::consts::PI);
        let r = m.refine(&pts, &guess, 0.15, 0.1).expect("a refinement");
        assert!((r.pose.x - truth.x).abs() < 0.01, "{:?}", r.pose);
        assert!((r.pose.y - guess.y).abs() < 0.02, "{:?}", r.pose);
    }

    #[test]
    fn refuses_when_unsure_or_when_the_beams_hit_what_the_map_lacks() {
        let g = room();
        let m = ScanToMap::new(&g, ScanToMapConfig::default()).unwrap();
        let truth = Pose2::new(1.3, 1.6, 0.4);
        let pts = scan_points(&g, &truth, 360);
        // The filter is not yet confident.
        assert!(m.refine(&pts, &truth, 0.4, 0.1).is_none());
        // The match lies 0.2 m off a filter sure to 3 cm: more than three
        // of its (floored) standard deviations.
        let guess = Pose2::new(1.46, 1.48, 0.4);
        assert!(m.refine(&pts, &guess, 0.15, 0.1).is_some());
        assert!(m.refine(&pts, &guess, 0.03, 0.1).is_none());
        // Clutter the map lacks all round, 0.8 m away: every endpoint 0.45 m
        // or more from the map's faces.
        let short: Vec<(f64, f64)> = (0..360)
            .map(|i| {
                let a = (i as f64).to_radians();
                (0.8 * a.cos(), 0.8 * a.sin())
            })
            .collect();
        assert!(m.refine(&short, &truth, 0.1, 0.1).is_none());
    }
}
