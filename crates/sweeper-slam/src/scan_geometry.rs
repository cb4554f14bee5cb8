//! What a scan stream says about its sensor: field of view, beam count,
//! range limits, rate and how its range noise grows with range.
//!
//! SLAM has one default configuration ([`SlamConfig::default`]); a sensor
//! changes it only through these properties, by the documented rules of the
//! parameter registry ([`crate::params::ADAPTATIONS`]), applied by
//! [`SlamConfig::adapted_to`]. A laser log and a Kinect's pseudo-scan thus
//! run the same code with the same parameters wherever their sensors agree,
//! and no caller carries per-dataset numbers.

use sweeper_log::Recording;
use sweeper_sense::{LaserScan, RangeNoise};

use crate::config::SlamConfig;
use crate::error::SlamError;

/// The sensor's geometry, as its scans report it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanGeometry {
    /// Bearing range the beams span (rad): `angle_max − angle_min`.
    pub fov_rad: f64,
    /// Beams per scan.
    pub beams: usize,
    /// Nearest range the sensor reports (m).
    pub range_min_m: f64,
    /// Farthest range the sensor reports (m).
    pub range_max_m: f64,
    /// Scans per second (the median interval's inverse; `None` with fewer
    /// than two stamped scans).
    pub rate_hz: Option<f64>,
    /// Range noise as the scans show it ([`RangeNoise::estimate`]).
    pub range_noise: RangeNoise,
}

impl ScanGeometry {
    /// The geometry of one scan, at `rate_hz` when known (its range noise
    /// read from that one scan).
    pub fn of_scan(scan: &LaserScan, rate_hz: Option<f64>) -> ScanGeometry {
        ScanGeometry {
            fov_rad: (scan.angle_max - scan.angle_min).abs(),
            beams: scan.ranges.len(),
            range_min_m: scan.range_min.max(0.0),
            range_max_m: scan.range_max,
            rate_hz,
            range_noise: RangeNoise::estimate([scan]),
        }
    }

    /// The geometry of a recording's scans: the first scan's, with the
    /// median interval between scans as the rate and the range noise of all
    /// its scans. Fails when the recording holds no scan.
    pub fn of_recording(rec: &Recording) -> Result<ScanGeometry, SlamError> {
        let first = rec
            .scans()
            .find_map(|f| f.scan.as_ref())
            .ok_or_else(|| SlamError::Input("the recording holds no laser scans".into()))?;
        let stamps: Vec<f64> = rec.scans().map(|f| f.time_s).collect();
        let mut dt: Vec<f64> = stamps
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| d.is_finite() && *d > 0.0)
            .collect();
        dt.sort_by(f64::total_cmp);
        let rate_hz = dt.get(dt.len() / 2).map(|d| 1.0 / d);
        Ok(ScanGeometry {
            range_noise: RangeNoise::estimate(rec.scans().filter_map(|f| f.scan.as_ref())),
            ..ScanGeometry::of_scan(first, rate_hz)
        })
    }
}

impl SlamConfig {
    /// This configuration with every rule of
    /// [`crate::params::ADAPTATIONS`] applied for a sensor of geometry `g`.
    /// Explicit settings (`--param`) go on top of the result.
    pub fn adapted_to(&self, g: &ScanGeometry) -> SlamConfig {
        let mut c = self.clone();
        for a in crate::params::ADAPTATIONS {
            (a.apply)(&mut c, g);
        }
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scan(fov_deg: f64, beams: usize, range_min: f64, range_max: f64) -> LaserScan {
        let fov = fov_deg.to_radians();
        LaserScan {
            angle_min: -fov / 2.0,
            angle_max: fov / 2.0,
            angle_increment: fov / (beams - 1) as f64,
            range_min,
            range_max,
            ranges: vec![1.0; beams],
        }
    }

    #[test]
    fn the_geometry_is_read_from_the_scans() {
        let mut rec = Recording::default();
        for i in 0..5 {
            rec.frames.push(sweeper_log::Frame {
                time_s: 0.1 * i as f64,
                odom: sweeper_map::Pose2::IDENTITY,
                scan: Some(scan(180.0, 181, 0.0, 80.0)),
                laser_offset: sweeper_map::Pose2::IDENTITY,
                true_pose: None,
                source_line: i + 1,
            });
        }
        let g = ScanGeometry::of_recording(&rec).unwrap();
        assert_eq!(g.beams, 181);
        assert!((g.fov_rad - std::f64::consts::PI).abs() < 1e-12);
        assert_eq!((g.range_min_m, g.range_max_m), (0.0, 80.0));
        assert!((g.rate_hz.unwrap() - 10.0).abs() < 1e-9);
        assert!(ScanGeometry::of_recording(&Recording::default()).is_err());
    }

    #[test]
    fn a_wide_laser_keeps_the_defaults_and_a_kinect_changes_only_by_rule() {
        let d = SlamConfig::default();
        // 180° and 360° lasers of the logs in ../shared: nothing changes.
        for (fov, beams) in [(180.0, 181), (180.0, 361), (360.0, 360)] {
            let g = ScanGeometry::of_scan(&scan(fov, beams, 0.0, 80.0), Some(10.0));
            assert_eq!(d.adapted_to(&g), d, "{fov}° {beams} beams");
        }
        // A Kinect v1 pseudo-scan (57°, 640 beams, 0.8–6 m, 30 Hz).
        let g = ScanGeometry::of_scan(&scan(57.0, 640, 0.8, 6.0), Some(30.0));
        let k = d.adapted_to(&g);
        assert_ne!(k, d);
        // Adapting twice is adapting once.
        assert_eq!(k.adapted_to(&g), k);
    }
}
