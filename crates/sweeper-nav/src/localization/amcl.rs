//! Monte Carlo localisation as ROS amcl does it (Fox, "KLD-Sampling:
//! Adaptive Particle Filters", NIPS 2001; Thrun, Burgard, Fox,
//! "Probabilistic Robotics", ch. 8).
//!
//! The filter waits until the odometry has moved 0.25 m or turned 0.2 rad
//! since its last update (Nav2 amcl's `update_min_d` / `update_min_a`),
//! then moves every particle by a sample of the odometry motion model,
//! weighs it by the likelihood field of the scan, and resamples: a
//! low-variance (systematic) draw of candidates, taken in random order
//! until the KLD bound for the histogram bins they occupy (0.5 m × 0.5 m ×
//! 10°, amcl's kd-tree cells) is met, between `min_particles` and
//! `max_particles`. The estimate is the weighted mean of the heaviest
//! cluster of occupied bins, as amcl publishes. That estimate is then
//! refined against the map with many more of the scan's beams
//! ([`super::scan_to_map`]), bounded, and the particles move with the
//! correction. An update after a turn in place (less translation than
//! `in_place_max_translation_m`) moves the particles without amcl's
//! translation noise from rotation and refines the heading only: the
//! Kinect's 57° view sees one wall or nothing for much of a spin, and
//! amcl's model then walked the cloud, and the matcher the estimate, by
//! 0.2 m while the robot stood still. Between updates the pose follows
//! the odometry (amcl's map → odom correction).

use super::likelihood_field::{BeamCombination, LikelihoodField, LikelihoodFieldConfig};
use super::motion_model::{OdometryIncrement, OdometryMotionConfig};
use super::scan_to_map::{Refinement, ScanToMap, ScanToMapConfig};
use crate::error::{non_negative, positive, NavError};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::collections::{HashMap, HashSet};
use sweeper_map::{normalize_angle, OccupancyGrid, Pose2};
use sweeper_sense::LaserScan;
use sweeper_slam::resample::{low_variance, normalized_weights};

/// amcl parameters. Defaults: the amcl ROS wiki unless noted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AmclConfig {
    /// Fewest particles. 500 (the band; amcl's wiki default is 100).
    pub min_particles: usize,
    /// Most particles. 2000 (the band; amcl's wiki default is 5000).
    pub max_particles: usize,
    /// KLD bound's error ε. `kld_err` 0.01.
    pub kld_err: f64,
    /// KLD bound's normal quantile z, used as amcl uses it. `kld_z` 0.99.
    pub kld_z: f64,
    /// Update after this much translation, m. Nav2 amcl `update_min_d` 0.25.
    pub update_min_d_m: f64,
    /// Update after this much rotation, rad. Nav2 amcl `update_min_a` 0.2.
    pub update_min_a_rad: f64,
    /// Motion since the last update with less translation than this is a
    /// turn in place, m: it is sampled without amcl's translation noise
    /// from rotation ([`OdometryIncrement::in_place`]), so a spin cannot
    /// walk the cloud off the robot's spot. Default 0.05: a cell of the
    /// 5 cm maps, less than the likelihood field can see.
    pub in_place_max_translation_m: f64,
    /// Resample every this many updates. `resample_interval` 1.
    pub resample_interval: usize,
    /// Initial spread, m and rad (standard deviations): `initial_cov_xx` =
    /// `initial_cov_yy` = 0.5², `initial_cov_aa` = (π/12)².
    pub initial_std_xy_m: f64,
    pub initial_std_yaw_rad: f64,
    /// Odometry motion model (amcl `diff`, α = 0.2).
    pub motion: OdometryMotionConfig,
    /// Likelihood-field sensor model.
    pub sensor: LikelihoodFieldConfig,
    /// Scan-to-map refinement of each update's estimate (not in amcl).
    pub refine: ScanToMapConfig,
    /// Histogram bin for KLD and clustering, m and rad: amcl's kd-tree
    /// cells, 0.5 m and 10°.
    pub bin_xy_m: f64,
    pub bin_yaw_rad: f64,
    /// Seed of the filter's random numbers (runs are reproducible).
    pub seed: u64,
}

impl Default for AmclConfig {
    fn default() -> Self {
        AmclConfig {
            min_particles: 500,
            max_particles: 2000,
            kld_err: 0.01,
            kld_z: 0.99,
            update_min_d_m: 0.25,
            update_min_a_rad: 0.2,
            in_place_max_translation_m: 0.05,
            resample_interval: 1,
            initial_std_xy_m: 0.5,
            initial_std_yaw_rad: std::f64::consts::PI / 12.0,
            motion: OdometryMotionConfig::default(),
            sensor: LikelihoodFieldConfig::default(),
            refine: ScanToMapConfig::default(),
            bin_xy_m: 0.5,
            bin_yaw_rad: 10f64.to_radians(),
            seed: 0,
        }
    }
}

impl AmclConfig {
    pub fn check(&self) -> Result<(), NavError> {
        if self.min_particles == 0 || self.max_particles < self.min_particles {
            return Err(NavError::BadParameter {
                name: "max_particles",
                expected: "≥ min_particles ≥ 1",
                value: self.max_particles as f64,
            });
        }
        positive("kld_err", self.kld_err)?;
        positive("kld_z", self.kld_z)?;
        non_negative("update_min_d_m", self.update_min_d_m)?;
        non_negative("update_min_a_rad", self.update_min_a_rad)?;
        non_negative(
            "in_place_max_translation_m",
            self.in_place_max_translation_m,
        )?;
        if self.resample_interval == 0 {
            return Err(NavError::BadParameter {
                name: "resample_interval",
                expected: "at least 1",
                value: 0.0,
            });
        }
        non_negative("initial_std_xy_m", self.initial_std_xy_m)?;
        non_negative("initial_std_yaw_rad", self.initial_std_yaw_rad)?;
        positive("bin_xy_m", self.bin_xy_m)?;
        positive("bin_yaw_rad", self.bin_yaw_rad)?;
        self.motion.check()?;
        self.sensor.check()?;
        self.refine.check()
    }
}

/// One weighted pose hypothesis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    pub pose: Pose2,
    pub weight: f64,
}

/// The filter's estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimate {
    /// The robot's pose in the map frame.
    pub pose: Pose2,
    /// Standard deviations of the estimate's cluster, m and rad.
    pub std_xy_m: f64,
    pub std_yaw_rad: f64,
    /// Particles in the filter.
    pub particles: usize,
}

/// Monte Carlo localisation on a saved map.
#[derive(Debug, Clone)]
pub struct Amcl {
    cfg: AmclConfig,
    field: LikelihoodField,
    matcher: ScanToMap,
    /// The last update's refinement, when it was used.
    refinement: Option<Refinement>,
    particles: Vec<Particle>,
    rng: ChaCha8Rng,
    /// Odometry pose at the last filter update.
    odom_at_update: Pose2,
    /// map ⊕ odom⁻¹: the map pose is this ⊕ the odometry pose.
    map_from_odom: Pose2,
    estimate: PoseEstimate,
    updates: usize,
    /// Beam values per particle (reused buffer).
    values: Vec<f32>,
}

impl Amcl {
    /// A filter on `map`, its particles drawn around `initial` (map frame)
    /// with the configured spread, the odometry reading `odom` then.
    pub fn new(
        map: &OccupancyGrid,
        cfg: AmclConfig,
        initial: Pose2,
        odom: Pose2,
    ) -> Result<Self, NavError> {
        cfg.check()?;
        if !(initial.x.is_finite() && initial.y.is_finite() && initial.yaw.is_finite()) {
            return Err(NavError::OutsideMap {
                x: initial.x,
                y: initial.y,
            });
        }
        let field = LikelihoodField::new(map, cfg.sensor)?;
        let matcher = ScanToMap::new(map, cfg.refine)?;
        let mut amcl = Amcl {
            cfg,
            field,
            matcher,
            refinement: None,
            particles: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            odom_at_update: odom,
            map_from_odom: initial.compose(&odom.inverse()),
            estimate: PoseEstimate {
                pose: initial,
                std_xy_m: cfg.initial_std_xy_m,
                std_yaw_rad: cfg.initial_std_yaw_rad,
                particles: 0,
            },
            updates: 0,
            values: Vec::new(),
        };
        amcl.set_pose(initial, odom);
        Ok(amcl)
    }

    pub fn config(&self) -> &AmclConfig {
        &self.cfg
    }

    /// Re-initialises the particles around `pose` (amcl's `initialpose`).
    pub fn set_pose(&mut self, pose: Pose2, odom: Pose2) {
        let n = self.cfg.max_particles;
        let w = 1.0 / n as f64;
        let sd_xy = Normal::new(0.0, self.cfg.initial_std_xy_m.max(1e-12)).ok();
        let sd_a = Normal::new(0.0, self.cfg.initial_std_yaw_rad.max(1e-12)).ok();
        let rng = &mut self.rng;
        let mut draw = |d: &Option<Normal<f64>>| d.as_ref().map_or(0.0, |d| d.sample(rng));
        self.particles = (0..n)
            .map(|_| Particle {
                pose: Pose2::new(
                    pose.x + draw(&sd_xy),
                    pose.y + draw(&sd_xy),
                    normalize_angle(pose.yaw + draw(&sd_a)),
                ),
                weight: w,
            })
            .collect();
        self.odom_at_update = odom;
        self.map_from_odom = pose.compose(&odom.inverse());
        self.estimate = PoseEstimate {
            pose,
            std_xy_m: self.cfg.initial_std_xy_m,
            std_yaw_rad: self.cfg.initial_std_yaw_rad,
            particles: n,
        };
    }

    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// Filter updates done so far.
    pub fn updates(&self) -> usize {
        self.updates
    }

    /// The estimate at the last filter update.
    pub fn estimate(&self) -> PoseEstimate {
        self.estimate
    }

    /// The last update's scan-to-map refinement, when one was used.
    pub fn refinement(&self) -> Option<Refinement> {
        self.refinement
    }

    /// The robot's map pose for the odometry reading `odom`: the last
    /// estimate carried forward by the odometry since.
    pub fn pose(&self, odom: &Pose2) -> Pose2 {
        self.map_from_odom.compose(odom)
    }

    /// Feeds one odometry reading and (optionally) a scan from a sensor at
    /// `sensor_offset` in the robot frame. The filter updates when the robot
    /// has moved far enough and a scan is present; returns whether it did.
    pub fn update(
        &mut self,
        odom: &Pose2,
        scan: Option<&LaserScan>,
        sensor_offset: &Pose2,
    ) -> Result<bool, NavError> {
        let Some(scan) = scan else {
            return Ok(false);
        };
        if !(odom.x.is_finite() && odom.y.is_finite() && odom.yaw.is_finite()) {
            return Err(NavError::OutsideMap {
                x: odom.x,
                y: odom.y,
            });
        }
        let delta = self.odom_at_update.between(odom);
        let moved = delta.x.abs() > self.cfg.update_min_d_m
            || delta.y.abs() > self.cfg.update_min_d_m
            || delta.yaw.abs() > self.cfg.update_min_a_rad;
        if !moved {
            return Ok(false);
        }
        self.force_update(odom, scan, sensor_offset);
        Ok(true)
    }

    /// Runs one motion + sensor update (and resampling) now, however little
    /// the robot moved.
    pub fn force_update(&mut self, odom: &Pose2, scan: &LaserScan, sensor_offset: &Pose2) {
        let from = &self.odom_at_update;
        let in_place = from.distance(odom) < self.cfg.in_place_max_translation_m;
        let inc = if in_place {
            OdometryIncrement::in_place(from, odom, &self.cfg.motion)
        } else {
            OdometryIncrement::new(from, odom, &self.cfg.motion)
        };
        for p in &mut self.particles {
            p.pose = inc.sample(&p.pose, &mut self.rng);
        }
        self.odom_at_update = *odom;
        self.weigh(scan, sensor_offset);
        self.updates += 1;
        self.estimate = self.cluster_estimate();
        if self.updates.is_multiple_of(self.cfg.resample_interval) {
            self.resample();
        }
        self.refine(scan, sensor_offset, in_place);
        self.map_from_odom = self.estimate.pose.compose(&odom.inverse());
    }

    /// Multiplies each weight by the scan's likelihood (with amcl's beam
    /// skipping when configured) and normalises.
    pub(crate) fn weigh(&mut self, scan: &LaserScan, sensor_offset: &Pose2) {
        let beams = self.field.beams(scan);
        let m = beams.points.len();
        let n = self.particles.len();
        let product = self.field.config().combination == BeamCombination::Product;
        if product {
            self.field.prepare_log_table(&beams);
        }
        let mut values = std::mem::take(&mut self.values);
        values.clear();
        values.resize(n * m, 0.0);
        if m > 0 {
            for (p, out) in self.particles.iter().zip(values.chunks_mut(m)) {
                let sensor = p.pose.compose(sensor_offset);
                if product {
                    self.field.beam_log_values(&sensor, &beams, out);
                } else {
                    self.field.beam_values(&sensor, &beams, out);
                }
            }
        }
        let sensor = self.field.config();
        // Beam skipping judges beams against the particles' consensus, which
        // only means something once they agree where the robot is (spread
        // below half the skip distance); a filter still converging (or
        // lost) uses every beam. The Kinect's recovery from 0.5 m / 20°
        // diverged with skipping from the start.
        let confident = self.estimate.std_xy_m < 0.5 * sensor.beam_skip_distance_m;
        let mask = if sensor.do_beamskip
            && sensor.combination == BeamCombination::Product
            && m > 0
            && confident
        {
            let near = self.field.skip_log_value(&beams);
            let mut agree = vec![0usize; m];
            for row in values.chunks(m) {
                for (a, &g) in agree.iter_mut().zip(row) {
                    *a += usize::from(g > near);
                }
            }
            let keep: Vec<bool> = agree
                .iter()
                .map(|&a| a as f64 / n as f64 > sensor.beam_skip_threshold)
                .collect();
            let skipped = keep.iter().filter(|&&k| !k).count();
            if skipped as f64 / m as f64 >= sensor.beam_skip_error_threshold {
                // Nearly every beam disagrees with a confident filter: what
                // the map lacks fills the view. amcl would use every beam
                // (that made the estimate jump 0.5 rad in front of a box);
                // this update keeps the motion prediction only.
                self.values = values;
                return;
            }
            Some(keep)
        } else {
            None
        };
        let log_w: Vec<f64> = self
            .particles
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let row = if m > 0 {
                    &values[j * m..(j + 1) * m]
                } else {
                    &[][..]
                };
                let log_l = if product {
                    match &mask {
                        Some(keep) => row
                            .iter()
                            .zip(keep)
                            .filter(|(_, &k)| k)
                            .map(|(&v, _)| f64::from(v))
                            .sum::<f64>(),
                        None => row.iter().map(|&v| f64::from(v)).sum::<f64>(),
                    }
                } else {
                    self.field.combine(row, None, &beams)
                };
                p.weight.ln() + log_l
            })
            .collect();
        for (p, w) in self
            .particles
            .iter_mut()
            .zip(normalized_weights(&log_w, 1.0))
        {
            p.weight = w;
        }
        self.values = values;
    }

    /// Refines the estimate against the map and moves every particle by the
    /// same rigid correction, so the cloud keeps its shape and the next
    /// update starts from the refined pose.
    ///
    /// After a turn in place only the heading is refined: the robot has
    /// not moved, and the views of one wall or a corner that a spin gives
    /// moved the matched position by up to 0.2 m from one update to the
    /// next, where the filter alone held it within 4 cm
    /// (`kinect_holds_through_spins_in_place`).
    fn refine(&mut self, scan: &LaserScan, sensor_offset: &Pose2, heading_only: bool) {
        let points = self.matcher.robot_points(scan, sensor_offset);
        let est = self.estimate;
        let (sd_xy, sd_a) = (est.std_xy_m, est.std_yaw_rad);
        self.refinement = if heading_only {
            self.matcher.refine_heading(&points, &est.pose, sd_xy, sd_a)
        } else {
            self.matcher.refine(&points, &est.pose, sd_xy, sd_a)
        };
        let Some(r) = self.refinement else {
            return;
        };
        let correction = r.pose.compose(&est.pose.inverse());
        for p in &mut self.particles {
            p.pose = correction.compose(&p.pose);
        }
        self.estimate.pose = r.pose;
    }

    /// KLD-adaptive low-variance resampling: passes of the low-variance
    /// draw (as many candidates as particles), each taken in random order so
    /// that every prefix is an unbiased sample, until the KLD bound of the
    /// bins filled so far (or `max_particles`) is reached.
    fn resample(&mut self) {
        let weights: Vec<f64> = self.particles.iter().map(|p| p.weight).collect();
        let mut bins: HashSet<(i64, i64, i64)> = HashSet::new();
        let mut next = Vec::with_capacity(self.cfg.max_particles);
        'passes: loop {
            let mut parents = low_variance(&weights, &mut self.rng);
            parents.shuffle(&mut self.rng);
            for &i in &parents {
                let pose = self.particles[i].pose;
                bins.insert(self.bin(&pose));
                next.push(pose);
                if next.len() >= kld_limit(bins.len(), &self.cfg) {
                    break 'passes;
                }
            }
            if parents.is_empty() {
                break;
            }
        }
        let w = 1.0 / next.len().max(1) as f64;
        self.particles = next
            .into_iter()
            .map(|pose| Particle { pose, weight: w })
            .collect();
    }

    fn bin(&self, p: &Pose2) -> (i64, i64, i64) {
        (
            (p.x / self.cfg.bin_xy_m).floor() as i64,
            (p.y / self.cfg.bin_xy_m).floor() as i64,
            (normalize_angle(p.yaw) / self.cfg.bin_yaw_rad).floor() as i64,
        )
    }

    /// The weighted mean of the heaviest cluster of 26-connected bins.
    fn cluster_estimate(&self) -> PoseEstimate {
        let mut bin_of: HashMap<(i64, i64, i64), usize> = HashMap::new();
        let mut keys = Vec::new();
        let mut members: Vec<Vec<usize>> = Vec::new();
        for (i, p) in self.particles.iter().enumerate() {
            let k = self.bin(&p.pose);
            let b = *bin_of.entry(k).or_insert_with(|| {
                keys.push(k);
                members.push(Vec::new());
                keys.len() - 1
            });
            members[b].push(i);
        }
        // Flood-fill bins into clusters (yaw bins wrap around).
        let yaw_bins = (std::f64::consts::TAU / self.cfg.bin_yaw_rad).ceil() as i64;
        let mut cluster = vec![usize::MAX; keys.len()];
        let mut clusters: Vec<Vec<usize>> = Vec::new();
        for start in 0..keys.len() {
            if cluster[start] != usize::MAX {
                continue;
            }
            let id = clusters.len();
            let mut stack = vec![start];
            cluster[start] = id;
            let mut these = Vec::new();
            while let Some(b) = stack.pop() {
                these.push(b);
                let (x, y, a) = keys[b];
                for dx in -1..=1 {
                    for dy in -1..=1 {
                        for da in -1..=1 {
                            let mut na = a + da;
                            let half = yaw_bins / 2;
                            if na >= half {
                                na -= yaw_bins;
                            } else if na < -half {
                                na += yaw_bins;
                            }
                            if let Some(&nb) = bin_of.get(&(x + dx, y + dy, na)) {
                                if cluster[nb] == usize::MAX {
                                    cluster[nb] = id;
                                    stack.push(nb);
                                }
                            }
                        }
                    }
                }
            }
            clusters.push(these);
        }
        let weight_of = |c: &Vec<usize>| -> f64 {
            c.iter()
                .flat_map(|&b| members[b].iter())
                .map(|&i| self.particles[i].weight)
                .sum()
        };
        let best = clusters
            .iter()
            .max_by(|a, b| weight_of(a).total_cmp(&weight_of(b)))
            .cloned()
            .unwrap_or_default();
        let idx: Vec<usize> = best.iter().flat_map(|&b| members[b].clone()).collect();
        mean_of(&self.particles, &idx)
    }
}

/// Weighted mean and spread of the particles `idx`.
fn mean_of(particles: &[Particle], idx: &[usize]) -> PoseEstimate {
    let (mut w, mut x, mut y, mut s, mut c) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &i in idx {
        let p = &particles[i];
        w += p.weight;
        x += p.weight * p.pose.x;
        y += p.weight * p.pose.y;
        s += p.weight * p.pose.yaw.sin();
        c += p.weight * p.pose.yaw.cos();
    }
    if w <= 0.0 {
        return PoseEstimate {
            pose: particles.first().map_or(Pose2::IDENTITY, |p| p.pose),
            std_xy_m: f64::INFINITY,
            std_yaw_rad: f64::INFINITY,
            particles: particles.len(),
        };
    }
    let (mx, my, ma) = (x / w, y / w, s.atan2(c));
    let (mut vxy, mut va) = (0.0, 0.0);
    for &i in idx {
        let p = &particles[i];
        vxy += p.weight * ((p.pose.x - mx).powi(2) + (p.pose.y - my).powi(2));
        va += p.weight * normalize_angle(p.pose.yaw - ma).powi(2);
    }
    PoseEstimate {
        pose: Pose2::new(mx, my, ma),
        std_xy_m: (vxy / w / 2.0).sqrt(),
        std_yaw_rad: (va / w).sqrt(),
        particles: particles.len(),
    }
}

/// amcl's `pf_resample_limit`: particles needed so that the KL divergence
/// between the sample and the true posterior over `k` occupied bins stays
/// below `kld_err` (Fox 2001, with the Wilson–Hilferty approximation of
/// the χ² quantile), clamped to the particle band. As amcl does, `kld_z`
/// enters the formula directly as the normal quantile z.
pub fn kld_limit(k: usize, cfg: &AmclConfig) -> usize {
    if k <= 1 {
        return cfg.min_particles;
    }
    let z = cfg.kld_z;
    let km1 = (k - 1) as f64;
    let b = 2.0 / (9.0 * km1);
    let x = 1.0 - b + b.sqrt() * z;
    let n = (km1 / (2.0 * cfg.kld_err) * x * x * x).ceil();
    (n.max(0.0) as usize).clamp(cfg.min_particles, cfg.max_particles)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kld_bound_grows_with_the_bins() {
        let cfg = AmclConfig::default();
        assert_eq!(kld_limit(1, &cfg), 500);
        // k = 20: 19/0.02 · (1 − 0.011696 + 0.108148·0.99)³ = 1 249.
        assert_eq!(kld_limit(20, &cfg), 1249);
        assert_eq!(kld_limit(100, &cfg), 2000);
        assert_eq!(kld_limit(5, &cfg), 500);
    }

    /// The measurement update multiplies each particle's weight by the
    /// scan's likelihood (Thrun et al., Probabilistic Robotics, Table 8.2),
    /// it does not replace it: particles at one pose see one likelihood, so
    /// their prior weights keep their proportions. (With amcl's default
    /// `resample_interval` 1 the prior is uniform after every resampling;
    /// any larger interval relies on this.)
    #[test]
    fn weighing_multiplies_the_prior_weights() {
        use sweeper_map::{CellState, GridCell};
        let mut map =
            OccupancyGrid::new(80, 80, 0.05, Pose2::new(0.0, 0.0, 0.0), CellState::Free).unwrap();
        for i in 0..80 {
            for cell in [
                GridCell { col: i, row: 0 },
                GridCell { col: i, row: 79 },
                GridCell { col: 0, row: i },
                GridCell { col: 79, row: i },
            ] {
                map.set(cell, CellState::Occupied);
            }
        }
        let pose = Pose2::new(2.0, 2.0, 0.3);
        let mut amcl = Amcl::new(&map, AmclConfig::default(), pose, Pose2::IDENTITY).unwrap();
        let prior = [0.1, 0.2, 0.3, 0.4];
        amcl.particles = prior
            .iter()
            .map(|&weight| Particle { pose, weight })
            .collect();
        let scan = LaserScan {
            angle_min: -1.0,
            angle_max: 1.0,
            angle_increment: 0.2,
            range_min: 0.1,
            range_max: 5.0,
            ranges: vec![1.5; 11],
        };
        amcl.weigh(&scan, &Pose2::IDENTITY);
        for (p, w) in amcl.particles.iter().zip(prior) {
            assert!((p.weight - w).abs() < 1e-12, "{} for prior {w}", p.weight);
        }
    }
}
