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

    /// Standard deviations (x, y, yaw; robot frame) of the noise on an
    /// odometry increment `delta`.
    fn sigmas(&self, delta: &Pose2) -> (f64, f64, f64) {
        let sxy = 0.3 * self.srr;
        let sx = self.srr * delta.x.abs() + self.str * delta.yaw.abs() + sxy * delta.y.abs();
        let sy = self.srr * delta.y.abs() + self.str * delta.yaw.abs() + sxy * delta.x.abs();
        let st = self.stt * delta.yaw.abs() + self.srt * delta.x.hypot(delta.y);
        (sx, sy, st)
    }

    /// A sample of the pose after moving `delta` (in the robot frame) from `p`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R, p: &Pose2, delta: &Pose2) -> Pose2 {
        let mut g = || -> f64 { StandardNormal.sample(rng) };
        let (sx, sy, st) = self.sigmas(delta);
        let noisy = Pose2::new(
            delta.x + sx * g(),
            delta.y + sy * g(),
            normalize_angle(delta.yaw + st * g()),
        );
        p.compose(&noisy)
    }

    /// Carries `cov`, the covariance (x, y, yaw in the world frame) that
    /// [`MotionModel::sample`] has spread a pose by, through one more
    /// increment `delta` from `p`: first-order propagation
    /// `F·cov·Fᵀ + G·Q·Gᵀ`, with `F` and `G` the Jacobians of `p ⊕ delta`
    /// in `p` and in `delta` and `Q` the increment's noise. Summed over the
    /// increments since a scan match, it is the spread of the particles'
    /// motion samples about the odometry's prediction: the motion prior of
    /// the next match.
    pub fn propagate(&self, cov: &mut PoseCovariance, p: &Pose2, delta: &Pose2) {
        let (s, c) = p.yaw.sin_cos();
        let (sx, sy, st) = self.sigmas(delta);
        // The increment's translation in the world frame.
        let (wx, wy) = (c * delta.x - s * delta.y, s * delta.x + c * delta.y);
        let f = [[1.0, 0.0, -wy], [0.0, 1.0, wx], [0.0, 0.0, 1.0]];
        let g = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let q = [sx * sx, sy * sy, st * st];
        let mut out = [[0.0; 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, o) in row.iter_mut().enumerate() {
                let mut v = 0.0;
                for a in 0..3 {
                    v += g[i][a] * q[a] * g[j][a];
                    for b in 0..3 {
                        v += f[i][a] * cov.0[a][b] * f[j][b];
                    }
                }
                *o = v;
            }
        }
        cov.0 = out;
    }
}

/// A 3×3 pose covariance (x, y, yaw), world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PoseCovariance(pub [[f64; 3]; 3]);

impl PoseCovariance {
    /// The covariance of `T(pose)` for the rigid change `pose ↦ pose ⊕
    /// offset` applied at heading `yaw` after the world frame is turned by
    /// `turn_rad`: `J·R·cov·Rᵀ·Jᵀ`. Used to carry the robot's covariance
    /// (propagated along the odometry) to a particle's laser pose.
    pub fn at_offset(&self, turn_rad: f64, yaw: f64, offset: &Pose2) -> PoseCovariance {
        let (s, c) = turn_rad.sin_cos();
        let r = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let (sy, cy) = yaw.sin_cos();
        let j = [
            [1.0, 0.0, -sy * offset.x - cy * offset.y],
            [0.0, 1.0, cy * offset.x - sy * offset.y],
            [0.0, 0.0, 1.0],
        ];
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (k, o) in row.iter_mut().enumerate() {
                *o = (0..3).map(|a| j[i][a] * r[a][k]).sum();
            }
        }
        let mut out = [[0.0; 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (k, o) in row.iter_mut().enumerate() {
                let mut v = 0.0;
                for a in 0..3 {
                    for b in 0..3 {
                        v += m[i][a] * self.0[a][b] * m[k][b];
                    }
                }
                *o = v;
            }
        }
        PoseCovariance(out)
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

    #[test]
    fn propagated_covariance_matches_the_spread_of_the_samples() {
        // A quarter circle in 40 small steps, sampled step by step as the
        // filter does, against the covariance propagated along the way.
        let m = MotionModel::default();
        let step = Pose2::new(0.05, 0.0, std::f64::consts::FRAC_PI_2 / 40.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let n = 4000;
        let mut ends = Vec::with_capacity(n);
        for _ in 0..n {
            let mut p = Pose2::IDENTITY;
            for _ in 0..40 {
                p = m.sample(&mut rng, &p, &step);
            }
            ends.push(p);
        }
        let mut cov = PoseCovariance::default();
        let mut p = Pose2::IDENTITY;
        for _ in 0..40 {
            m.propagate(&mut cov, &p, &step);
            p = p.compose(&step);
        }
        let mean = |f: &dyn Fn(&Pose2) -> f64| ends.iter().map(f).sum::<f64>() / n as f64;
        let (mx, my) = (mean(&|q| q.x), mean(&|q| q.y));
        let vx = mean(&|q| (q.x - mx).powi(2));
        let vy = mean(&|q| (q.y - my).powi(2));
        let vt = mean(&|q| normalize_angle(q.yaw - p.yaw).powi(2));
        for (sampled, model) in [(vx, cov.0[0][0]), (vy, cov.0[1][1]), (vt, cov.0[2][2])] {
            assert!(
                (sampled / model - 1.0).abs() < 0.15,
                "sampled {sampled:.3e}, propagated {model:.3e}"
            );
        }
        // No motion, no spread.
        let mut z = PoseCovariance::default();
        m.propagate(&mut z, &p, &Pose2::IDENTITY);
        assert_eq!(z, PoseCovariance::default());
    }
}
