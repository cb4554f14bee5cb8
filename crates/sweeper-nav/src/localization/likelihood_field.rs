//! AMCL's likelihood-field sensor model (Thrun, Burgard, Fox, "Probabilistic
//! Robotics", §6.4; amcl's `AMCLLaser::LikelihoodFieldModel`).
//!
//! Each beam's endpoint is looked up in a field of distances to the map's
//! nearest occupied cell (sweeper-map's exact distance transform, capped at
//! `laser_likelihood_max_dist`); the beam scores
//! `pz = z_hit · exp(−d²/2σ²) + z_rand / range_max`. The beams combine as
//! amcl's `likelihood_field_prob` model does, as the product `Π pz` (the
//! textbook likelihood field), or as its `likelihood_field` model does,
//! `1 + Σ pz³` (an ad hoc sum that barely tells 0.1 m off from on target:
//! 22.5 against 25.5 on the conference room's first lidar scan, so the
//! filter's spread settles near 0.25 m). Beams without a return (+∞, or at/after `range_max`) are
//! skipped, as amcl skips max-range readings. Endpoints off the map or in
//! unknown space score as `max_dist` away.
//!
//! Two departures from amcl, both about where beams end — on the faces of
//! obstacles:
//! - a free cell's distance is taken to the nearest obstacle cell's square,
//!   not its centre (the centre distance less half a cell);
//! - inside an obstacle the distance is to its free surface (amcl uses 0
//!   for every occupied cell). With thick walls, as a saved map of a
//!   simulated or floor-plan world has, amcl's field lets an endpoint sink
//!   into the wall for free while one short of it costs, which pulls a
//!   forward-looking sensor's estimate forwards: with perfect odometry and
//!   depth the Kinect's lap estimate ran a median 0.09 m ahead. An unknown
//!   cell nearer an obstacle cell than any free one lies behind a wall (a
//!   SLAM map's walls are one or two cells thick, unexplored behind) and
//!   counts as inside it; other unknown cells score as `max_dist` away.

use crate::error::{non_negative, positive, NavError};
use sweeper_map::distance::distance_transform;
use sweeper_map::{CellState, OccupancyGrid, Pose2};
use sweeper_sense::LaserScan;

/// Sensor model parameters: the amcl ROS wiki defaults, except the mix of
/// hits and random readings, which is Nav2 amcl's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LikelihoodFieldConfig {
    /// `laser_z_hit`: Nav2 amcl 0.5 (the ROS 1 wiki's 0.95 with the
    /// product model lets a few beams on an unmapped box outvote the rest:
    /// the estimate jumped 1 m in front of one in the navigator's tests).
    pub z_hit: f64,
    /// `laser_z_rand`: Nav2 amcl 0.5 (ROS 1 wiki 0.05).
    pub z_rand: f64,
    /// `laser_sigma_hit` 0.2 m.
    pub sigma_hit_m: f64,
    /// `laser_likelihood_max_dist` 2.0 m.
    pub max_dist_m: f64,
    /// `laser_max_beams` 30: beams used per update, evenly spread.
    pub max_beams: usize,
    /// How the beams combine. Default [`BeamCombination::Product`] (amcl
    /// `laser_model_type: likelihood_field_prob`).
    pub combination: BeamCombination,
    /// amcl's beam skipping (`do_beamskip`, product model only): a beam is
    /// left out of an update when fewer than `beam_skip_threshold` of the
    /// particles put its endpoint within `beam_skip_distance_m` of a mapped
    /// obstacle — it most likely hit something the map lacks. When more
    /// than `beam_skip_error_threshold` of the beams would go, amcl uses
    /// them all; [`crate::Amcl`] skips that scan instead (see there).
    /// amcl's default is off; on here,
    /// because a box the map lacks fills much of the Kinect's 57° view
    /// (the estimate jumped 1.2 m at the first update in front of one).
    pub do_beamskip: bool,
    /// amcl `beam_skip_distance` 0.5 m.
    pub beam_skip_distance_m: f64,
    /// amcl `beam_skip_threshold` 0.3.
    pub beam_skip_threshold: f64,
    /// amcl `beam_skip_error_threshold` 0.9.
    pub beam_skip_error_threshold: f64,
}

/// amcl's two likelihood-field models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BeamCombination {
    /// `likelihood_field_prob`: the product of the beams' pz.
    Product,
    /// `likelihood_field`: 1 + Σ pz³.
    SumOfCubes,
}

impl Default for LikelihoodFieldConfig {
    fn default() -> Self {
        LikelihoodFieldConfig {
            z_hit: 0.5,
            z_rand: 0.5,
            sigma_hit_m: 0.2,
            max_dist_m: 2.0,
            max_beams: 30,
            combination: BeamCombination::Product,
            do_beamskip: true,
            beam_skip_distance_m: 0.5,
            beam_skip_threshold: 0.3,
            beam_skip_error_threshold: 0.9,
        }
    }
}

impl LikelihoodFieldConfig {
    pub fn check(&self) -> Result<(), NavError> {
        non_negative("z_hit", self.z_hit)?;
        non_negative("z_rand", self.z_rand)?;
        positive("sigma_hit_m", self.sigma_hit_m)?;
        positive("max_dist_m", self.max_dist_m)?;
        non_negative("beam_skip_distance_m", self.beam_skip_distance_m)?;
        non_negative("beam_skip_threshold", self.beam_skip_threshold)?;
        non_negative("beam_skip_error_threshold", self.beam_skip_error_threshold)?;
        if self.max_beams < 2 {
            return Err(NavError::BadParameter {
                name: "max_beams",
                expected: "at least 2",
                value: self.max_beams as f64,
            });
        }
        Ok(())
    }
}

/// The precomputed field over one map.
#[derive(Debug, Clone)]
pub struct LikelihoodField {
    cfg: LikelihoodFieldConfig,
    width: usize,
    height: usize,
    resolution_m: f64,
    /// Map frame → grid frame (metres, cell (0, 0)'s corner at 0).
    to_grid: Pose2,
    /// exp(−d²/2σ²) per cell, d capped at max_dist (unknown: max_dist).
    gauss: Vec<f32>,
    /// The same for points off the map.
    gauss_far: f32,
    /// ln pz per cell for the scan's `z_rand / range_max` in `log_for`
    /// (the product model's per-beam term, looked up instead of computed).
    log_pz: Vec<f32>,
    log_pz_far: f32,
    log_for: f64,
}

/// Beam endpoints of one scan in the sensor frame, the ones the model uses.
#[derive(Debug, Clone, Default)]
pub struct BeamSet {
    pub points: Vec<(f64, f64)>,
    /// z_rand / range_max of the scan.
    rand_term: f64,
}

impl LikelihoodField {
    pub fn new(map: &OccupancyGrid, cfg: LikelihoodFieldConfig) -> Result<Self, NavError> {
        cfg.check()?;
        let res = map.resolution_m();
        let to_occupied = distance_transform(map, |c| c == CellState::Occupied);
        // Inside an obstacle: the distance to its free surface.
        let to_free = distance_transform(map, |c| c == CellState::Free);
        let two_s2 = 2.0 * cfg.sigma_hit_m * cfg.sigma_hit_m;
        let g = |d_m: f64| (-(d_m * d_m) / two_s2).exp() as f32;
        let gauss_far = g(cfg.max_dist_m);
        let gauss = map
            .cells()
            .iter()
            .enumerate()
            .map(|(i, &s)| {
                let d = match s {
                    // Behind a wall (nearer its cells than any free one):
                    // inside it. Elsewhere unexplored: as far as can be.
                    CellState::Unknown if to_occupied[i] < to_free[i] => to_free[i],
                    CellState::Unknown => return gauss_far,
                    CellState::Free => to_occupied[i],
                    CellState::Occupied => to_free[i],
                };
                g(((f64::from(d) - 0.5).max(0.0) * res).min(cfg.max_dist_m))
            })
            .collect();
        Ok(LikelihoodField {
            cfg,
            width: map.width(),
            height: map.height(),
            resolution_m: res,
            to_grid: map.origin().inverse(),
            gauss,
            gauss_far,
            log_pz: Vec::new(),
            log_pz_far: 0.0,
            log_for: f64::NAN,
        })
    }

    /// Tabulates ln pz for the beams' random term (once per sensor).
    pub fn prepare_log_table(&mut self, beams: &BeamSet) {
        if self.log_for == beams.rand_term {
            return;
        }
        let (z_hit, r) = (self.cfg.z_hit, beams.rand_term);
        let ln = |g: f32| (z_hit * f64::from(g) + r).max(1e-300).ln() as f32;
        self.log_pz = self.gauss.iter().map(|&g| ln(g)).collect();
        self.log_pz_far = ln(self.gauss_far);
        self.log_for = r;
    }

    /// ln pz of each beam's endpoint for a sensor at `sensor` (map frame),
    /// into `out`, from the table of [`Self::prepare_log_table`] (which
    /// must have been called for these beams).
    pub fn beam_log_values(&self, sensor: &Pose2, beams: &BeamSet, out: &mut [f32]) {
        debug_assert_eq!(self.log_for, beams.rand_term);
        let g = self.to_grid.compose(sensor);
        let (s, c) = g.yaw.sin_cos();
        let inv = 1.0 / self.resolution_m;
        let (w, h) = (self.width as i64, self.height as i64);
        let (gx0, gy0) = (g.x * inv, g.y * inv);
        let (cs, sn) = (c * inv, s * inv);
        for (o, &(bx, by)) in out.iter_mut().zip(&beams.points) {
            let gx = (gx0 + cs * bx - sn * by).floor() as i64;
            let gy = (gy0 + sn * bx + cs * by).floor() as i64;
            *o = if gx >= 0 && gy >= 0 && gx < w && gy < h {
                self.log_pz[(gy * w + gx) as usize]
            } else {
                self.log_pz_far
            };
        }
    }

    /// The ln pz below which an endpoint is farther than
    /// `beam_skip_distance_m` from the map's obstacles.
    pub fn skip_log_value(&self, beams: &BeamSet) -> f32 {
        (self.cfg.z_hit * f64::from(self.skip_value()) + beams.rand_term)
            .max(1e-300)
            .ln() as f32
    }

    pub fn config(&self) -> &LikelihoodFieldConfig {
        &self.cfg
    }

    /// Picks up to `max_beams` evenly spread beams with a return and turns
    /// them into sensor-frame points (amcl's `step = (n − 1)/(max_beams − 1)`).
    pub fn beams(&self, scan: &LaserScan) -> BeamSet {
        let n = scan.ranges.len();
        let mut points = Vec::with_capacity(self.cfg.max_beams);
        if n > 0 {
            let used = self.cfg.max_beams.min(n);
            let step = if used > 1 {
                (n - 1) as f64 / (used - 1) as f64
            } else {
                0.0
            };
            for k in 0..used {
                let i = ((k as f64 * step).round() as usize).min(n - 1);
                if scan.is_hit(i) {
                    let r = f64::from(scan.ranges[i]);
                    let (s, c) = scan.angle(i).sin_cos();
                    points.push((r * c, r * s));
                }
            }
        }
        let rand_term = if scan.range_max > 0.0 && scan.range_max.is_finite() {
            self.cfg.z_rand / scan.range_max
        } else {
            0.0
        };
        BeamSet { points, rand_term }
    }

    /// exp(−d²/2σ²) of each beam's endpoint for a sensor at `sensor` (map
    /// frame), into `out` (one value per beam).
    pub fn beam_values(&self, sensor: &Pose2, beams: &BeamSet, out: &mut [f32]) {
        let g = self.to_grid.compose(sensor);
        let (s, c) = g.yaw.sin_cos();
        let inv = 1.0 / self.resolution_m;
        let (w, h) = (self.width as i64, self.height as i64);
        for (o, &(bx, by)) in out.iter_mut().zip(&beams.points) {
            let gx = ((g.x + c * bx - s * by) * inv).floor() as i64;
            let gy = ((g.y + s * bx + c * by) * inv).floor() as i64;
            *o = if gx >= 0 && gy >= 0 && gx < w && gy < h {
                self.gauss[(gy * w + gx) as usize]
            } else {
                self.gauss_far
            };
        }
    }

    /// The value of [`Self::beam_values`] below which an endpoint is
    /// farther than `beam_skip_distance_m` from the map's obstacles.
    pub fn skip_value(&self) -> f32 {
        let d = self.cfg.beam_skip_distance_m;
        (-(d * d) / (2.0 * self.cfg.sigma_hit_m * self.cfg.sigma_hit_m)).exp() as f32
    }

    /// The log-likelihood from beam values, using the beams whose `mask`
    /// entry is true (all without a mask).
    pub fn combine(&self, values: &[f32], mask: Option<&[bool]>, beams: &BeamSet) -> f64 {
        let z_hit = self.cfg.z_hit;
        let pz = |g: f32| z_hit * f64::from(g) + beams.rand_term;
        let used = |i: usize| mask.is_none_or(|m| m[i]);
        match self.cfg.combination {
            BeamCombination::Product => values
                .iter()
                .enumerate()
                .filter(|&(i, _)| used(i))
                .map(|(_, &g)| pz(g).max(1e-300).ln())
                .sum(),
            BeamCombination::SumOfCubes => (1.0
                + values
                    .iter()
                    .enumerate()
                    .filter(|&(i, _)| used(i))
                    .map(|(_, &g)| pz(g).powi(3))
                    .sum::<f64>())
            .ln(),
        }
    }

    /// The log of the scan's likelihood for a sensor at `sensor` (map
    /// frame), every beam used: Σ ln pz, or ln(1 + Σ pz³).
    pub fn log_score(&self, sensor: &Pose2, beams: &BeamSet) -> f64 {
        let g = self.to_grid.compose(sensor);
        let (s, c) = g.yaw.sin_cos();
        let inv = 1.0 / self.resolution_m;
        let (w, h) = (self.width as i64, self.height as i64);
        let z_hit = self.cfg.z_hit;
        let product = self.cfg.combination == BeamCombination::Product;
        let mut p = if product { 0.0 } else { 1.0 };
        for &(bx, by) in &beams.points {
            let gx = ((g.x + c * bx - s * by) * inv).floor() as i64;
            let gy = ((g.y + s * bx + c * by) * inv).floor() as i64;
            let gauss = if gx >= 0 && gy >= 0 && gx < w && gy < h {
                self.gauss[(gy * w + gx) as usize]
            } else {
                self.gauss_far
            };
            let pz = z_hit * f64::from(gauss) + beams.rand_term;
            p += if product {
                pz.max(1e-300).ln()
            } else {
                pz * pz * pz
            };
        }
        if product {
            p
        } else {
            p.ln()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sweeper_map::GridCell;

    #[test]
    fn scores_peak_where_the_beams_meet_the_wall() {
        let mut g = OccupancyGrid::new(60, 60, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        for row in 0..60 {
            g.set(GridCell { col: 50, row }, CellState::Occupied);
        }
        let wiki = LikelihoodFieldConfig {
            z_hit: 0.95,
            z_rand: 0.05,
            ..LikelihoodFieldConfig::default()
        };
        let cfg = LikelihoodFieldConfig {
            combination: BeamCombination::SumOfCubes,
            ..wiki
        };
        let field = LikelihoodField::new(&g, cfg).unwrap();
        let product = LikelihoodField::new(&g, wiki).unwrap();
        // A sensor at x = 1.0 facing the wall (centre x 2.525): 1.525 m.
        let scan = LaserScan {
            angle_min: -0.2,
            angle_max: 0.2,
            angle_increment: 0.1,
            range_min: 0.1,
            range_max: 6.0,
            ranges: (0..5)
                .map(|i| (1.525 / (-0.2 + 0.1 * i as f64).cos()) as f32)
                .collect(),
        };
        let beams = field.beams(&scan);
        assert_eq!(beams.points.len(), 5);
        let at = |x: f64| field.log_score(&Pose2::new(x, 1.5, 0.0), &beams).exp();
        assert!(at(1.0) > at(1.1) && at(1.0) > at(0.9));
        assert!(at(1.1) > at(1.4));
        // The endpoints are the wall cell's centre, 0.025 m inside its free
        // face: 1 + 5·(0.95·e^(−0.025²/(2·0.2²)) + 0.05/6)³.
        let g_in = (-(0.025f64 * 0.025) / (2.0 * 0.2 * 0.2)).exp();
        let pz_in = 0.95 * g_in + 0.05 / 6.0;
        let best = 1.0 + 5.0 * pz_in.powi(3);
        assert!((at(1.0) - best).abs() < 0.01, "{} vs {best}", at(1.0));
        // Off the map: every beam scores as max_dist away.
        let far = at(100.0);
        assert!(far < 1.01);
        // The product: 5 · ln pz on target, far sharper off it.
        let lp = |x: f64| product.log_score(&Pose2::new(x, 1.5, 0.0), &beams);
        assert!((lp(1.0) - 5.0 * pz_in.ln()).abs() < 0.01);
        assert!(lp(1.0) - lp(1.1) > (at(1.0) / at(1.1)).ln());
    }

    #[test]
    fn keeps_at_most_max_beams_and_skips_no_returns() {
        let g = OccupancyGrid::new(10, 10, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        let field = LikelihoodField::new(&g, LikelihoodFieldConfig::default()).unwrap();
        let mut ranges = vec![2.0f32; 640];
        ranges[0] = f32::INFINITY;
        let scan = LaserScan {
            angle_min: -0.5,
            angle_max: 0.5,
            angle_increment: 1.0 / 639.0,
            range_min: 0.8,
            range_max: 6.0,
            ranges,
        };
        assert_eq!(field.beams(&scan).points.len(), 29);
    }

    /// An 80 × 20 grid at 5 cm whose column `col` is `state(col)`.
    fn strip(state: impl Fn(usize) -> CellState) -> OccupancyGrid {
        let mut g = OccupancyGrid::new(80, 20, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        for row in 0..20 {
            for col in 0..80 {
                g.set(GridCell { col, row }, state(col));
            }
        }
        g
    }

    /// One beam straight ahead, 1.5 m.
    fn ahead_1_5_m() -> LaserScan {
        LaserScan {
            angle_min: 0.0,
            angle_max: 0.0,
            angle_increment: 0.1,
            range_min: 0.1,
            range_max: 6.0,
            ranges: vec![1.5],
        }
    }

    #[test]
    fn a_thin_wall_with_unknown_behind_scores_as_a_wall() {
        // A SLAM map's wall: one cell (x 2.5..2.55), unexplored behind it,
        // and an unexplored strip far from it (x < 0.5).
        let g = strip(|col| match col {
            50 => CellState::Occupied,
            0..10 | 51.. => CellState::Unknown,
            _ => CellState::Free,
        });
        let field = LikelihoodField::new(&g, LikelihoodFieldConfig::default()).unwrap();
        let beams = field.beams(&ahead_1_5_m());
        let at = |x: f64| field.log_score(&Pose2::new(x, 0.5, 0.0), &beams);
        // Endpoints 0.075 m short of the face and 0.075 m past it (in the
        // unknown cell behind the wall): scored alike, not as max_dist.
        let (short, past) = (at(0.925), at(1.075));
        assert!((short - past).abs() < 1e-6, "{short} {past}");
        // An endpoint in the unexplored strip: max_dist away.
        let far = field.log_score(&Pose2::new(1.5, 0.5, std::f64::consts::PI), &beams);
        assert!(past > far + 0.1 && far < at(0.5));
    }

    #[test]
    fn thick_walls_cost_as_much_inside_as_in_front() {
        // A wall 10 cells thick (x 2.5..3.0): an endpoint 0.2 m inside it
        // scores as one 0.2 m in front of it (amcl would score it perfect).
        let g = strip(|col| {
            if (50..60).contains(&col) {
                CellState::Occupied
            } else {
                CellState::Free
            }
        });
        let field = LikelihoodField::new(&g, LikelihoodFieldConfig::default()).unwrap();
        let beams = field.beams(&ahead_1_5_m());
        let at = |x: f64| field.log_score(&Pose2::new(x, 0.5, 0.0), &beams);
        // Endpoints at x 2.5 (the face), 2.725 (0.225 m in), 2.275 (0.225 m short).
        assert!(at(1.0) > at(1.225) + 0.1);
        assert!(
            (at(1.225) - at(0.775)).abs() < 1e-6,
            "{} {}",
            at(1.225),
            at(0.775)
        );
    }
}
