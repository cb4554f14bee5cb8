//! What a scan or a bumper hit tells the costmaps, in the map frame.
//!
//! As costmap_2d's obstacle layer: a beam that returns marks its endpoint
//! when it is within `obstacle_range` and clears the cells on the way to it
//! (or to `raytrace_range`); a beam with no return (+∞, REP 117: beyond the
//! sensor's range or closer than its minimum) is skipped, as costmap_2d does
//! with `inf_is_valid: false` — the Kinect reports an obstacle closer than
//! 0.8 m as no return, so it must not clear anything.

use crate::error::{non_negative, NavError};
use sweeper_map::Pose2;
use sweeper_sense::LaserScan;

/// Marking and clearing ranges. Defaults are costmap_2d's obstacle layer:
/// `obstacle_range` 2.5 m, `raytrace_range` 3.0 m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanObservationConfig {
    pub obstacle_range_m: f64,
    pub raytrace_range_m: f64,
}

impl Default for ScanObservationConfig {
    fn default() -> Self {
        ScanObservationConfig {
            obstacle_range_m: 2.5,
            raytrace_range_m: 3.0,
        }
    }
}

impl ScanObservationConfig {
    pub fn check(&self) -> Result<(), NavError> {
        non_negative("obstacle_range_m", self.obstacle_range_m)?;
        non_negative("raytrace_range_m", self.raytrace_range_m)
    }
}

/// One scan in the map frame: where the sensor was, the points to mark and
/// the ends of the rays to clear along.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObstacleObservation {
    pub sensor_x: f64,
    pub sensor_y: f64,
    /// Endpoints of returns within the obstacle range.
    pub marks: Vec<(f64, f64)>,
    /// Ends of clearing rays (the return, or the raytrace range).
    pub clear_to: Vec<(f64, f64)>,
}

impl ObstacleObservation {
    /// A scan taken by a sensor at `sensor_offset` on a robot at `robot`
    /// (map frame).
    pub fn from_scan(
        robot: &Pose2,
        sensor_offset: &Pose2,
        scan: &LaserScan,
        cfg: &ScanObservationConfig,
    ) -> Self {
        let sensor = robot.compose(sensor_offset);
        let mut obs = ObstacleObservation {
            sensor_x: sensor.x,
            sensor_y: sensor.y,
            marks: Vec::new(),
            clear_to: Vec::new(),
        };
        for (i, &r) in scan.ranges.iter().enumerate() {
            let r = f64::from(r);
            if !r.is_finite() || r < scan.range_min {
                continue;
            }
            let bearing = scan.angle(i);
            let (s, c) = (sensor.yaw + bearing).sin_cos();
            let hit = r < scan.range_max;
            if hit && r <= cfg.obstacle_range_m {
                obs.marks.push((sensor.x + r * c, sensor.y + r * s));
            }
            let reach = r.min(cfg.raytrace_range_m);
            obs.clear_to
                .push((sensor.x + reach * c, sensor.y + reach * s));
        }
        obs
    }
}

/// Where a front bumper contact is marked for a robot of `body_radius_m` at
/// `robot`: three points just outside the body, straight ahead and 30° to
/// either side (the Kobuki's left, centre and right bumpers).
pub fn bumper_points(robot: &Pose2, body_radius_m: f64, cell_m: f64) -> [(f64, f64); 3] {
    let r = body_radius_m + 0.5 * cell_m;
    let at = |a: f64| {
        let (s, c) = (robot.yaw + a).sin_cos();
        (robot.x + r * c, robot.y + r * s)
    };
    let side = 30f64.to_radians();
    [at(-side), at(0.0), at(side)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_returns_and_skips_no_returns() {
        let scan = LaserScan {
            angle_min: -0.1,
            angle_max: 0.1,
            angle_increment: 0.1,
            range_min: 0.8,
            range_max: 6.0,
            ranges: vec![2.0, f32::INFINITY, 4.0],
        };
        let obs = ObstacleObservation::from_scan(
            &Pose2::new(1.0, 1.0, 0.0),
            &Pose2::new(-0.1, 0.0, 0.0),
            &scan,
            &ScanObservationConfig::default(),
        );
        assert_eq!(obs.marks.len(), 1, "4 m is beyond the obstacle range");
        assert_eq!(obs.clear_to.len(), 2);
        let (x, y) = obs.marks[0];
        assert!((x - (0.9 + 2.0 * 0.1f64.cos())).abs() < 1e-9);
        assert!((y - (1.0 - 2.0 * 0.1f64.sin())).abs() < 1e-9);
        // The 4 m ray clears only to the raytrace range.
        let (cx, _) = obs.clear_to[1];
        assert!((cx - (0.9 + 3.0 * 0.1f64.cos())).abs() < 1e-9);
    }

    #[test]
    fn bumper_marks_in_front_of_the_body() {
        let p = bumper_points(
            &Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            0.177,
            0.05,
        );
        assert!((p[1].0).abs() < 1e-12 && (p[1].1 - 0.202).abs() < 1e-12);
        assert!(p[0].0 > 0.0 && p[2].0 < 0.0);
    }
}
