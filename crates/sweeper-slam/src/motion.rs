//! GMapping's odometry motion model (`MotionModel::drawFromMotion`).
//!
//! The odometry increment `δ = odom_prev⁻¹ ⊕ odom_now` is perturbed with
//! zero-mean Gaussians whose standard deviations grow with the increment:
//! x and y by `srr·|δ_along| + str·|δθ| + 0.3·srr·|δ_across|`, the heading by
//! `stt·|δθ| + srt·|δ_xy|`, and composed onto the particle's pose.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use sweeper_map::{normalize_angle, Pose2};

/// Odometry noise; the default is GMapping's ROS defaults (slam_gmapping:
/// srr 0.1, srt 0.2, str 0.1, stt 0.2). With the default scan-matched
/// odometry and loop closure, 0.3× those (this crate's earlier default)
/// left MIT CSAIL's big loop open (1.49 m at seed 1 against 0.030 m) and
/// scored no better elsewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionModel {
    /// `srr` (0.1): translation error from translation.
    pub srr: f64,
    /// `srt` (0.2): rotation error from translation.
    pub srt: f64,
    /// `str` (0.1): translation error from rotation.
    pub str: f64,
    /// `stt` (0.2): rotation error from rotation.
    pub stt: f64,
}

impl Default for MotionModel {
    /// The parameter registry's defaults ([`crate::params::PARAMS`]).
    fn default() -> Self {
        crate::config::SlamConfig::default().motion
    }
}

impl MotionModel {
    /// Every field zero: the blank the registry's defaults are written on.
    pub(crate) const ZERO: MotionModel = MotionModel {
        srr: 0.0,
        srt: 0.0,
        str: 0.0,
        stt: 0.0,
    };
}

impl MotionModel {
    /// Scales every coefficient (1.0 = as configured).
    pub fn scaled(&self, k: f64) -> MotionModel {
        MotionModel {
            srr: self.srr * k,
            srt: self.srt * k,
            str: self.str * k,
            stt: self.stt * k,
        }
    }

    /// A sample of the pose after moving `delta` (in the robot frame) from `p`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R, p: &Pose2, delta: &Pose2) -> Pose2 {
        let sxy = 0.3 * self.srr;
        let mut g = || -> f64 { StandardNormal.sample(rng) };
        let sx = self.srr * delta.x.abs() + self.str * delta.yaw.abs() + sxy * delta.y.abs();
        let sy = self.srr * delta.y.abs() + self.str * delta.yaw.abs() + sxy * delta.x.abs();
        let st = self.stt * delta.yaw.abs() + self.srt * delta.x.hypot(delta.y);
        let noisy = Pose2::new(
            delta.x + sx * g(),
            delta.y + sy * g(),
            normalize_angle(delta.yaw + st * g()),
        );
        p.compose(&noisy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn no_motion_means_no_noise_and_spread_grows_with_motion() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let m = MotionModel::default();
        let p = Pose2::new(1.0, 2.0, 0.5);
        assert_eq!(m.sample(&mut rng, &p, &Pose2::IDENTITY), p);
        let d = Pose2::new(1.0, 0.0, 0.0);
        let n = 4000;
        let xs: Vec<Pose2> = (0..n)
            .map(|_| m.sample(&mut rng, &Pose2::IDENTITY, &d))
            .collect();
        let mean_x = xs.iter().map(|q| q.x).sum::<f64>() / n as f64;
        let sd_x = (xs.iter().map(|q| (q.x - mean_x).powi(2)).sum::<f64>() / n as f64).sqrt();
        let sd_t = (xs.iter().map(|q| q.yaw.powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!((mean_x - 1.0).abs() < 0.01, "{mean_x}");
        // srr·1 m = 0.1 m and srt·1 m = 0.2 rad.
        assert!((sd_x - 0.1).abs() < 0.01, "{sd_x}");
        assert!((sd_t - 0.2).abs() < 0.02, "{sd_t}");
    }
}
