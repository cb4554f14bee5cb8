//! The Rao-Blackwellized particle filter (Grisetti, Stachniss, Burgard 2007),
//! fed one (time, odometry, scan) frame at a time.
//!
//! Per scan every particle moves by a sample of GMapping's motion model and is
//! scan-matched against its own map (between updates too, when
//! `track_every_scan`), so every scan gets a corrected pose. After
//! `linearUpdate`/`angularUpdate` of travel the filter updates: each particle's
//! log-weight gains the scan likelihood at its matched pose, the scan is ray
//! cast into its map, and when `N_eff < resampleThreshold·N` the particles are
//! resampled (low variance). Resampled copies share map tiles and trajectory
//! history.

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sweeper_map::{OccupancyGrid, Pose2};
use sweeper_sense::LaserScan;

use crate::config::SlamConfig;
use crate::matcher::{coarse_climb, finish_climb, MatchResult, PosePrior, ScanPoints};
use crate::motion::PoseCovariance;
use crate::resample::{low_variance, n_eff, normalized_weights};
use crate::tiled_map::{Beam, TiledMap};
use crate::trajectory::Trajectory;

/// One input frame: the stream interface every log format feeds.
#[derive(Debug, Clone, Copy)]
pub struct SlamFrame<'a> {
    pub time_s: f64,
    /// Odometry pose of the robot.
    pub odom: Pose2,
    pub scan: &'a LaserScan,
    /// Laser pose in the robot frame (`robot_frontlaser_offset`).
    pub laser_offset: Pose2,
}

/// A node of a particle's trajectory: poses shared between resampled copies.
struct TrajNode {
    time_s: f64,
    pose: Pose2,
    parent: Option<Arc<TrajNode>>,
}

impl Drop for TrajNode {
    /// Drops long chains iteratively (the default recursion would overflow
    /// the stack on logs of tens of thousands of scans).
    fn drop(&mut self) {
        let mut next = self.parent.take();
        while let Some(node) = next {
            match Arc::try_unwrap(node) {
                Ok(mut n) => next = n.parent.take(),
                Err(_) => break,
            }
        }
    }
}

#[derive(Clone)]
struct Particle {
    pose: Pose2,
    /// Pose after the last scan match, and the odometry then: scans that are
    /// not matched are reported at `anchor ⊕ (anchor_odom⁻¹ ⊕ odom)`, i.e.
    /// carried by the odometry itself rather than by the noisy motion sample.
    anchor: Pose2,
    anchor_odom: Pose2,
    /// Whether the current scan was matched.
    matched: bool,
    log_w: f64,
    map: TiledMap,
    /// Particles of equal `state` hold the same map, anchor and anchor
    /// odometry (copies from a resampling that have since made the same
    /// choices), so their predictions match alike.
    state: u64,
    traj: Option<Arc<TrajNode>>,
}

/// What happened on one scan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Corrected pose of the currently best particle.
    pub pose: Pose2,
    pub updated: bool,
    pub resampled: bool,
    pub n_eff: f64,
}

/// Counters over the run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlamStats {
    pub scans: usize,
    pub updates: usize,
    pub resamplings: usize,
    /// Scans with no usable beam (poses carried by odometry).
    pub empty_scans: usize,
}

/// The filter.
pub struct ParticleFilter {
    cfg: SlamConfig,
    rng: ChaCha8Rng,
    particles: Vec<Particle>,
    last_odom: Option<Pose2>,
    moved_m: f64,
    turned_rad: f64,
    /// Travel since the last scan match (tracking between updates).
    track_moved_m: f64,
    track_turned_rad: f64,
    /// Spread of the motion samples since the last scan match, propagated
    /// along the odometry (world frame of the odometry): the matcher's
    /// motion prior.
    match_cov: PoseCovariance,
    n_eff: f64,
    stats: SlamStats,
    /// The last [`Particle::state`] handed out.
    next_state: u64,
}

impl ParticleFilter {
    pub fn new(cfg: SlamConfig, seed: u64) -> ParticleFilter {
        let n = cfg.particles.max(1);
        let map = TiledMap::new(cfg.resolution_m);
        let p = Particle {
            pose: Pose2::IDENTITY,
            anchor: Pose2::IDENTITY,
            anchor_odom: Pose2::IDENTITY,
            matched: true,
            log_w: 0.0,
            map,
            state: 0,
            traj: None,
        };
        ParticleFilter {
            rng: ChaCha8Rng::seed_from_u64(seed),
            particles: vec![p; n],
            last_odom: None,
            moved_m: 0.0,
            turned_rad: 0.0,
            track_moved_m: 0.0,
            track_turned_rad: 0.0,
            match_cov: PoseCovariance::default(),
            n_eff: n as f64,
            stats: SlamStats::default(),
            next_state: 0,
            cfg,
        }
    }

    /// Tells the filter that the odometry it is fed is scan-matched
    /// ([`crate::scan_odometry`]) rather than wheel odometry: its increments
    /// are already a match of the same scans, so a motion prior built on
    /// them would count each scan twice, and the matcher goes without it
    /// (`motionPrior` applies to wheel odometry only).
    pub fn odometry_is_scan_matched(&mut self) {
        self.cfg.motion_prior = false;
    }

    pub fn config(&self) -> &SlamConfig {
        &self.cfg
    }

    pub fn stats(&self) -> SlamStats {
        self.stats
    }

    /// Beams to ray cast and endpoints to match, from a scan.
    fn prepare(&self, scan: &LaserScan) -> (Vec<Beam>, ScanPoints) {
        scan_beams(scan, &self.cfg)
    }

    /// Feeds one frame; returns the corrected pose of the best particle.
    pub fn process(&mut self, f: &SlamFrame) -> StepInfo {
        let (beams, pts) = self.prepare(f.scan);
        let off = f.laser_offset;
        let first = self.last_odom.is_none();
        let delta = self
            .last_odom
            .map_or(Pose2::IDENTITY, |o| o.between(&f.odom));
        if let Some(o) = self.last_odom {
            self.cfg.motion.propagate(&mut self.match_cov, &o, &delta);
        }
        self.last_odom = Some(f.odom);
        self.stats.scans += 1;
        let cfg = &self.cfg;
        let mut updated = false;
        let mut resampled = false;
        if first {
            // Start at the odometry pose with the first scan in the (shared) map.
            let mut map = TiledMap::new(cfg.resolution_m);
            map.integrate(&f.odom.compose(&off), &beams, &cfg.log_odds);
            for p in &mut self.particles {
                p.pose = f.odom;
                p.anchor = f.odom;
                p.anchor_odom = f.odom;
                p.matched = true;
                p.map = map.clone();
            }
        } else {
            self.moved_m += delta.x.hypot(delta.y);
            self.turned_rad += delta.yaw.abs();
            self.track_moved_m += delta.x.hypot(delta.y);
            self.track_turned_rad += delta.yaw.abs();
            let update =
                self.moved_m >= cfg.linear_update_m || self.turned_rad >= cfg.angular_update_rad;
            let track = cfg.track_every_scan
                && (self.track_moved_m >= cfg.track_linear_m
                    || self.track_turned_rad >= cfg.track_angular_rad);
            for p in &mut self.particles {
                p.pose = cfg.motion.sample(&mut self.rng, &p.pose, &delta);
                p.matched = false;
            }
            let enough = pts.pts.len() >= 10;
            if !enough {
                self.stats.empty_scans += 1;
            }
            if enough && (update || track) {
                self.track_moved_m = 0.0;
                self.track_turned_rad = 0.0;
                let cfg = &self.cfg;
                let inv_off = off.inverse();
                let odom = f.odom;
                let cov = std::mem::take(&mut self.match_cov);
                let odom_yaw = f.odom.yaw;
                let parts = &mut self.particles;
                let n = parts.len();
                // Particles of one state (copies since the last resampling,
                // or since they last chose the same match) hold the same map
                // and prediction: that start's work is done once per state.
                let mut leader = vec![0usize; n];
                let mut first_of: std::collections::HashMap<u64, usize> =
                    std::collections::HashMap::new();
                for (i, p) in parts.iter().enumerate() {
                    leader[i] = *first_of.entry(p.state).or_insert(i);
                }
                // Per particle: its motion sample's laser pose, and its
                // noise-free prediction (the last matched pose carried by
                // the odometry since), the motion prior's mean.
                let starts: Vec<(Pose2, Pose2, Option<PosePrior>)> = parts
                    .iter()
                    .map(|p| {
                        let guess = p.pose.compose(&off);
                        let pred = p
                            .anchor
                            .compose(&p.anchor_odom.between(&odom))
                            .compose(&off);
                        let prior = cfg
                            .motion_prior
                            .then(|| {
                                let c = cov.at_offset(pred.yaw - odom_yaw, pred.yaw, &off);
                                PosePrior::new(pred, &c.0)
                            })
                            .flatten();
                        (guess, pred, prior)
                    })
                    .collect();
                let mc = &cfg.matcher;
                // From the motion sample and, with `odomStart`, from the
                // prediction too: both climb the same objective at the first
                // step size, and the higher one is finished (as
                // `match_scan_from`, whose stages these are).
                let pred_climb: Vec<Option<(Pose2, f64)>> = (0..n)
                    .into_par_iter()
                    .map(|i| {
                        (cfg.odometry_start && leader[i] == i).then(|| {
                            let (_, pred, prior) = &starts[i];
                            coarse_climb(&parts[i].map, mc, &pts, pred, prior.as_ref(), true)
                        })
                    })
                    .collect();
                // Each particle's chosen start: its own climb's pose, or
                // (None) its state's prediction climb.
                let chosen: Vec<Option<Pose2>> = (0..n)
                    .into_par_iter()
                    .map(|i| {
                        let (guess, _, prior) = &starts[i];
                        let own = coarse_climb(
                            &parts[i].map,
                            mc,
                            &pts,
                            guess,
                            prior.as_ref(),
                            cfg.odometry_start,
                        );
                        match pred_climb[leader[i]] {
                            Some((_, v)) if v > own.1 => None,
                            _ => Some(own.0),
                        }
                    })
                    .collect();
                // The finishes: one per particle that keeps its own start,
                // one per state whose prediction won (held by the first
                // particle of the state that took it).
                let mut holder: Vec<usize> = (0..n).collect();
                for i in 0..n {
                    if chosen[i].is_none() {
                        holder[i] = (0..i)
                            .find(|&k| leader[k] == leader[i] && chosen[k].is_none())
                            .unwrap_or(i);
                    }
                }
                let finishes: Vec<Option<MatchResult>> = (0..n)
                    .into_par_iter()
                    .map(|i| {
                        let start = match chosen[i] {
                            Some(own) => own,
                            None if holder[i] == i => {
                                pred_climb[leader[i]].map_or(starts[i].1, |c| c.0)
                            }
                            None => return None,
                        };
                        let prior = starts[i].2.as_ref();
                        Some(finish_climb(&parts[i].map, mc, &pts, &start, prior))
                    })
                    .collect();
                let results: Vec<MatchResult> =
                    (0..n).filter_map(|i| finishes[holder[i]]).collect();
                debug_assert_eq!(results.len(), n, "every holder finishes");
                for (p, m) in parts.iter_mut().zip(&results) {
                    if m.score > cfg.minimum_score {
                        p.pose = m.pose.compose(&inv_off);
                        p.matched = true;
                    }
                    if update {
                        p.log_w += m.log_likelihood;
                    }
                }
                // Particles of one state that end at the same pose stay one
                // state: one ray cast, and their maps share every tile.
                let mut group_of: std::collections::HashMap<(u64, [u64; 3], bool), usize> =
                    std::collections::HashMap::new();
                let mut rep = vec![0usize; n];
                for (i, p) in parts.iter().enumerate() {
                    let key = (
                        p.state,
                        [p.pose.x.to_bits(), p.pose.y.to_bits(), p.pose.yaw.to_bits()],
                        p.matched,
                    );
                    rep[i] = *group_of.entry(key).or_insert(i);
                }
                if update {
                    parts
                        .par_iter_mut()
                        .enumerate()
                        .filter(|(i, _)| rep[*i] == *i)
                        .for_each(|(_, p)| {
                            p.map
                                .integrate(&p.pose.compose(&off), &beams, &cfg.log_odds);
                        });
                }
                for i in 0..n {
                    if rep[i] == i {
                        self.next_state += 1;
                        parts[i].state = self.next_state;
                    } else {
                        let (state, map) = (parts[rep[i]].state, parts[rep[i]].map.clone());
                        parts[i].state = state;
                        if update {
                            parts[i].map = map;
                        }
                    }
                }
            }
            if update {
                updated = true;
                self.stats.updates += 1;
                self.moved_m = 0.0;
                self.turned_rad = 0.0;
                let lw: Vec<f64> = self.particles.iter().map(|p| p.log_w).collect();
                let gain = 1.0 / (self.cfg.ogain * self.particles.len() as f64);
                let w = normalized_weights(&lw, gain);
                self.n_eff = n_eff(&w);
                if self.n_eff < self.cfg.resample_threshold * self.particles.len() as f64 {
                    let idx = low_variance(&w, &mut self.rng);
                    let old = std::mem::take(&mut self.particles);
                    self.particles = idx.iter().map(|&i| old[i].clone()).collect();
                    for p in &mut self.particles {
                        p.log_w = 0.0;
                    }
                    self.stats.resamplings += 1;
                    resampled = true;
                    self.n_eff = self.particles.len() as f64;
                }
            }
        }
        for p in &mut self.particles {
            let reported = if p.matched {
                p.anchor = p.pose;
                p.anchor_odom = f.odom;
                p.pose
            } else {
                p.anchor.compose(&p.anchor_odom.between(&f.odom))
            };
            p.traj = Some(Arc::new(TrajNode {
                time_s: f.time_s,
                pose: reported,
                parent: p.traj.take(),
            }));
        }
        let best = &self.particles[self.best_index()];
        let pose = best.traj.as_ref().map_or(f.odom, |n| n.pose);
        StepInfo {
            pose,
            updated,
            resampled,
            n_eff: self.n_eff,
        }
    }

    /// N_eff after the last update.
    pub fn n_eff(&self) -> f64 {
        self.n_eff
    }

    fn best_index(&self) -> usize {
        let mut b = 0;
        for (i, p) in self.particles.iter().enumerate() {
            if p.log_w > self.particles[b].log_w {
                b = i;
            }
        }
        b
    }

    /// The best particle's trajectory: one pose per processed scan.
    pub fn best_trajectory(&self) -> Trajectory {
        let mut poses = Vec::with_capacity(self.stats.scans);
        let mut node = self.particles[self.best_index()].traj.as_deref();
        while let Some(n) = node {
            poses.push((n.time_s, n.pose));
            node = n.parent.as_deref();
        }
        let mut t = Trajectory::new();
        for (s, p) in poses.into_iter().rev() {
            t.push(s, p);
        }
        t
    }

    /// The best particle's poses at the last `n` scans, oldest first (fewer
    /// when fewer were processed).
    pub fn best_recent(&self, n: usize) -> Vec<Pose2> {
        let mut poses = Vec::with_capacity(n);
        let mut node = self.particles[self.best_index()].traj.as_deref();
        while let Some(t) = node {
            if poses.len() == n {
                break;
            }
            poses.push(t.pose);
            node = t.parent.as_deref();
        }
        poses.reverse();
        poses
    }

    /// The best particle's map as an occupancy grid (None before any scan).
    pub fn best_map(&self) -> Option<OccupancyGrid> {
        self.particles[self.best_index()]
            .map
            .to_grid(self.cfg.occupied_thresh, self.cfg.free_thresh)
    }

    /// A copy of the best particle's map (it shares the particle's tiles,
    /// so it is cheap), to turn into a grid elsewhere.
    pub fn best_tiled_map(&self) -> TiledMap {
        self.particles[self.best_index()].map.clone()
    }

    /// Distinct map tiles held by all particles, and their bytes.
    pub fn map_memory(&self) -> (usize, usize) {
        let ids: std::collections::HashMap<usize, usize> = self
            .particles
            .iter()
            .flat_map(|p| p.map.tile_bytes())
            .collect();
        (ids.len(), ids.values().sum())
    }
}

/// What a cell of a `resolution_m` grid resolves: the standard deviation
/// of a position uniform over the cell, `resolution_m/√12`.
pub fn cell_sigma_m(resolution_m: f64) -> f64 {
    resolution_m / 12f64.sqrt()
}

/// Beams to ray cast and endpoints to match, from a scan: max-range
/// readings clear `no_return_free_m` and give no endpoint, beams longer than
/// `maxUrange` are cropped to it and give no endpoint. Each hit carries its
/// range noise ([`SlamConfig::range_noise`]), which [`TiledMap::integrate`]
/// ray casts it by.
pub fn scan_beams(scan: &LaserScan, cfg: &SlamConfig) -> (Vec<Beam>, ScanPoints) {
    let max_range = scan.range_max.min(cfg.max_range_m);
    let mut beams = Vec::with_capacity(scan.ranges.len());
    let mut pts = Vec::with_capacity(scan.ranges.len());
    for (i, &r) in scan.ranges.iter().enumerate() {
        let r = r as f64;
        let b = scan.angle(i);
        if r.is_nan() || r < scan.range_min.max(0.0) || r <= 0.0 {
            continue;
        }
        if !r.is_finite() || r >= max_range {
            if cfg.no_return_free_m > 0.0 {
                beams.push(Beam {
                    range_m: cfg.no_return_free_m.min(cfg.max_urange_m),
                    bearing_rad: b,
                    hit: false,
                    sigma_m: 0.0,
                });
            }
            continue;
        }
        if r > cfg.max_urange_m {
            beams.push(Beam {
                range_m: cfg.max_urange_m,
                bearing_rad: b,
                hit: false,
                sigma_m: 0.0,
            });
            continue;
        }
        beams.push(Beam {
            range_m: r,
            bearing_rad: b,
            hit: true,
            sigma_m: cfg.range_noise.sigma_at(r),
        });
        pts.push((r * b.cos(), r * b.sin()));
    }
    (beams, ScanPoints { pts })
}
