//! A planar 2D lidar: one ray cast per beam at the scan plane's height.
//!
//! The beams are walked together with the jumping walk
//! ([`walk_hits_many_band`], as the Kinect's columns, the stop band being
//! the scan plane's height): a beam ends at the first
//! cell whose obstacle contains the scan plane's height, at the distance
//! where it enters that cell (the cell-by-cell [`crate::raycast::cast_at_height`]'s
//! answer to rounding, tested).

use crate::noise::LidarNoise;
use crate::raycast::{walk_hits_many_band, RayHits, RaySpec, StopBand};
use crate::world::World;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::cell::RefCell;
use sweeper_map::Pose2;
use sweeper_sense::LaserScan;

thread_local! {
    /// The beams' walk storage, kept across scans (setting up a fresh one
    /// each scan cost about a tenth of it).
    static WALK: RefCell<RayHits> = RefCell::new(RayHits::default());
}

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
        let specs: Vec<RaySpec> = (0..n)
            .map(|i| {
                let (s, c) = (sensor.yaw + scan.angle(i)).sin_cos();
                RaySpec {
                    x: sensor.x,
                    y: sensor.y,
                    dir: (c, s),
                    max_m: self.range_max_m,
                }
            })
            .collect();
        let hits: Vec<Option<f64>> = WALK.with_borrow_mut(|walk| {
            let band = StopBand {
                bottom_m: h,
                top_m: h,
            };
            walk_hits_many_band(world, &specs, band, walk);
            (0..n)
                .map(|i| {
                    walk.ray(i)
                        .iter()
                        .find(|(_, e)| e.contains_height(h))
                        .map(|(c, _)| c.enter_m)
                })
                .collect()
        });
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raycast::cast_at_height;
    use rand::SeedableRng;

    #[test]
    fn lockstep_jumping_beams_equal_the_cell_by_cell_cast() {
        let world = crate::worlds::builtin("conference_room").unwrap();
        let cfg = LidarConfig::default();
        let mut pick = ChaCha8Rng::seed_from_u64(5);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (mut poses, mut hits) = (0, 0);
        while poses < 60 {
            let (x, y) = (
                pick.random::<f64>() * world.width() as f64 * world.resolution_m(),
                pick.random::<f64>() * world.height() as f64 * world.resolution_m(),
            );
            let cell = world.grid().world_to_cell(x, y);
            let free = cell.is_some_and(|c| {
                world
                    .extent(c.col as i64, c.row as i64)
                    .is_some_and(|e| e.is_empty())
            });
            if !free {
                continue;
            }
            poses += 1;
            let p = Pose2::new(x, y, pick.random::<f64>() * 6.0 - 3.0);
            let scan = cfg.scan(&world, &p, &LidarNoise::OFF, &mut rng);
            for (i, &r) in scan.ranges.iter().enumerate() {
                let want = cast_at_height(
                    &world,
                    p.x,
                    p.y,
                    p.yaw + scan.angle(i),
                    cfg.height_m,
                    cfg.range_max_m,
                )
                .filter(|&d| d >= cfg.range_min_m && d < cfg.range_max_m);
                match want {
                    Some(d) => {
                        hits += 1;
                        assert!((r as f64 - d).abs() < 1e-5, "beam {i} at {p:?}: {r} vs {d}");
                    }
                    None => assert!(r.is_infinite(), "beam {i} at {p:?}: {r}, want none"),
                }
            }
        }
        assert!(hits > 15_000, "{hits} beams hit");
    }
}
