//! A planar 2D lidar: one ray cast per beam at the scan plane's height; a
//! beam ends at the first cell whose obstacle contains that height, at the
//! distance where it enters that cell.

use crate::noise::LidarNoise;
use crate::raycast::{cast_at_height, RayStart};
use crate::world::World;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use sweeper_map::Pose2;
use sweeper_sense::LaserScan;

/// A lidar's geometry. Defaults: a 360-beam, 0.12–12 m, 10 Hz scanner (the
/// class of RPLIDAR A2 / YDLIDAR on TurtleBots) mounted at the robot centre
/// at the Kinect's height, so the two sensors see the same slice of the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarConfig {
    pub beams: usize,
    pub range_min_m: f64,
    pub range_max_m: f64,
    /// Scans per second.
    pub rate_hz: f64,
    /// Pose of the lidar in the robot frame.
    pub offset: Pose2,
    /// Height of the scan plane above the floor, m.
    pub height_m: f64,
}

impl Default for LidarConfig {
    fn default() -> Self {
        LidarConfig {
            beams: 360,
            range_min_m: 0.12,
            range_max_m: 12.0,
            rate_hz: 10.0,
            offset: Pose2::IDENTITY,
            height_m: 0.287,
        }
    }
}

impl LidarConfig {
    /// An empty scan with this geometry (beam i at −π + i·2π/beams).
    pub fn empty_scan(&self) -> LaserScan {
        let inc = std::f64::consts::TAU / self.beams as f64;
        LaserScan {
            angle_min: -std::f64::consts::PI,
            angle_max: -std::f64::consts::PI + inc * (self.beams as f64 - 1.0),
            angle_increment: inc,
            range_min: self.range_min_m,
            range_max: self.range_max_m,
            ranges: vec![f32::INFINITY; self.beams],
        }
    }

    /// Scans `world` from robot pose `robot`; noise drawn from `rng`.
    pub fn scan(
        &self,
        world: &World,
        robot: &Pose2,
        noise: &LidarNoise,
        rng: &mut ChaCha8Rng,
    ) -> LaserScan {
        let mut scan = self.empty_scan();
        let sensor = robot.compose(&self.offset);
        let n = self.beams;
        let h = self.height_m;
        let mut buf = Vec::new();
        let from = RayStart::new(world, (sensor.x, sensor.y));
        let hits = (0..n).map(|i| {
            let (s, c) = (sensor.yaw + scan.angle(i)).sin_cos();
            cast_at_height(world, &from, (c, s), h, self.range_max_m, &mut buf)
        });
        let hits: Vec<Option<f64>> = hits.collect();
        for (i, hit) in hits.into_iter().enumerate() {
            // Draw the same numbers for every beam so one beam's outcome
            // never shifts another's noise.
            let nrm: f64 = StandardNormal.sample(rng);
            let u: f64 = rng.random();
            let Some(r) = hit else { continue };
            if u < noise.dropout {
                continue;
            }
            let r = r + noise.sigma_m * nrm;
            if r >= self.range_min_m && r < self.range_max_m {
                if let Some(out) = scan.ranges.get_mut(i) {
                    *out = r as f32;
                }
            }
        }
        scan
    }
}
