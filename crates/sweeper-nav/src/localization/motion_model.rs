//! AMCL's odometry motion model for a differential drive
//! (`odom_model_type: diff`; Thrun, Burgard, Fox, "Probabilistic Robotics",
//! Table 5.6, `sample_motion_model_odometry`).
//!
//! The odometry increment is split into a first rotation, a translation and
//! a second rotation; each is perturbed with a zero-mean Gaussian whose
//! standard deviation grows with the motion (α1 rotation from rotation, α2
//! rotation from translation, α3 translation from translation, α4
//! translation from rotation). As amcl, the rotations' noise is taken from
//! the smaller of the angle and its supplement, so driving backwards is not
//! mistaken for a half turn.
//!
//! A turn in place ([`OdometryIncrement::in_place`]) leaves out α4's
//! translation: amcl draws it along the particle's heading, so each 0.2 rad
//! of a spin pushes every particle ±9 cm (σ = √α4 · 0.2 rad with the
//! default α4) back or forth, and two turns random-walk the cloud by
//! 0.7 m, while a differential drive turning on the spot stays where it is
//! (its wheels' errors turn it by a wrong angle: α1's term, kept).

use crate::error::{non_negative, NavError};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use sweeper_map::{normalize_angle, Pose2};

/// α1…α4. Defaults: amcl ROS wiki `odom_alpha1` … `odom_alpha4` = 0.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryMotionConfig {
    pub alpha1: f64,
    pub alpha2: f64,
    pub alpha3: f64,
    pub alpha4: f64,
}

impl Default for OdometryMotionConfig {
    fn default() -> Self {
        OdometryMotionConfig {
            alpha1: 0.2,
            alpha2: 0.2,
            alpha3: 0.2,
            alpha4: 0.2,
        }
    }
}

impl OdometryMotionConfig {
    pub fn check(&self) -> Result<(), NavError> {
        non_negative("odom alpha1", self.alpha1)?;
        non_negative("odom alpha2", self.alpha2)?;
        non_negative("odom alpha3", self.alpha3)?;
        non_negative("odom alpha4", self.alpha4)
    }
}

/// One odometry increment, decomposed once for all particles.
#[derive(Debug, Clone, Copy)]
pub struct OdometryIncrement {
    rot1: f64,
    trans: f64,
    rot2: f64,
    sd_rot1: f64,
    sd_trans: f64,
    sd_rot2: f64,
}

impl OdometryIncrement {
    /// The motion from odometry pose `from` to `to`.
    pub fn new(from: &Pose2, to: &Pose2, cfg: &OdometryMotionConfig) -> Self {
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        let trans = dx.hypot(dy);
        // amcl: below 1 cm the direction of travel is noise; no first turn.
        let rot1 = if trans < 0.01 {
            0.0
        } else {
            normalize_angle(dy.atan2(dx) - from.yaw)
        };
        let rot2 = normalize_angle(to.yaw - from.yaw - rot1);
        let unsigned = |a: f64| a.abs().min(normalize_angle(a - std::f64::consts::PI).abs());
        let (n1, n2) = (unsigned(rot1), unsigned(rot2));
        OdometryIncrement {
            rot1,
            trans,
            rot2,
            sd_rot1: (cfg.alpha1 * n1 * n1 + cfg.alpha2 * trans * trans).sqrt(),
            sd_trans: (cfg.alpha3 * trans * trans + cfg.alpha4 * (n1 * n1 + n2 * n2)).sqrt(),
            sd_rot2: (cfg.alpha1 * n2 * n2 + cfg.alpha2 * trans * trans).sqrt(),
        }
    }

    /// The motion from `from` to `to` when it is a turn in place: as
    /// [`Self::new`], without the translation noise from rotation (α4).
    pub fn in_place(from: &Pose2, to: &Pose2, cfg: &OdometryMotionConfig) -> Self {
        let mut inc = Self::new(from, to, cfg);
        inc.sd_trans = cfg.alpha3.sqrt() * inc.trans;
        inc
    }

    /// A sample of where a particle at `pose` ends up.
    pub fn sample<R: Rng + ?Sized>(&self, pose: &Pose2, rng: &mut R) -> Pose2 {
        let draw = |sd: f64, rng: &mut R| {
            if sd > 0.0 {
                Normal::new(0.0, sd).map_or(0.0, |n| n.sample(rng))
            } else {
                0.0
            }
        };
        let rot1 = normalize_angle(self.rot1 - draw(self.sd_rot1, rng));
        let trans = self.trans - draw(self.sd_trans, rng);
        let rot2 = normalize_angle(self.rot2 - draw(self.sd_rot2, rng));
        let heading = pose.yaw + rot1;
        Pose2::new(
            pose.x + trans * heading.cos(),
            pose.y + trans * heading.sin(),
            normalize_angle(heading + rot2),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn noiseless_model_reproduces_the_odometry_in_the_particle_frame() {
        let cfg = OdometryMotionConfig {
            alpha1: 0.0,
            alpha2: 0.0,
            alpha3: 0.0,
            alpha4: 0.0,
        };
        let from = Pose2::new(1.0, 2.0, 0.3);
        let to = from.compose(&Pose2::new(0.4, 0.1, 0.2));
        let inc = OdometryIncrement::new(&from, &to, &cfg);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let p = Pose2::new(-3.0, 0.5, 2.0);
        let q = inc.sample(&p, &mut rng);
        let expect = p.compose(&Pose2::new(0.4, 0.1, 0.2));
        assert!(q.distance(&expect) < 1e-12 && (q.yaw - expect.yaw).abs() < 1e-12);
    }

    #[test]
    fn a_turn_in_place_does_not_spread_the_position() {
        let cfg = OdometryMotionConfig::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let to = Pose2::new(0.0, 0.0, 0.2);
        let amcl = OdometryIncrement::new(&Pose2::IDENTITY, &to, &cfg);
        let spin = OdometryIncrement::in_place(&Pose2::IDENTITY, &to, &cfg);
        let spread = |inc: &OdometryIncrement, rng: &mut rand_chacha::ChaCha8Rng| {
            let (mut sq, mut sq_yaw) = (0.0, 0.0);
            for _ in 0..2000 {
                let p = inc.sample(&Pose2::IDENTITY, rng);
                sq += p.x * p.x + p.y * p.y;
                sq_yaw += (p.yaw - 0.2).powi(2);
            }
            ((sq / 2000.0).sqrt(), (sq_yaw / 2000.0).sqrt())
        };
        let (d_amcl, a_amcl) = spread(&amcl, &mut rng);
        let (d_spin, a_spin) = spread(&spin, &mut rng);
        // amcl: σ = √0.2 · 0.2 = 0.089 m of translation; in place: none.
        assert!((d_amcl - 0.089).abs() < 0.01, "{d_amcl}");
        assert!(d_spin < 1e-9, "{d_spin}");
        // The rotation noise is amcl's in both (σ = 0.089 rad).
        assert!((a_amcl - 0.089).abs() < 0.01 && (a_spin - 0.089).abs() < 0.01);
    }

    #[test]
    fn spread_grows_with_motion_and_backwards_is_not_a_half_turn() {
        let cfg = OdometryMotionConfig::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let spread = |to: Pose2, rng: &mut rand_chacha::ChaCha8Rng| {
            let inc = OdometryIncrement::new(&Pose2::IDENTITY, &to, &cfg);
            let n = 2000;
            let xs: Vec<Pose2> = (0..n).map(|_| inc.sample(&Pose2::IDENTITY, rng)).collect();
            // Signed distance travelled (negative when backwards).
            let d = |p: &Pose2| p.x.signum() * p.x.hypot(p.y);
            let mx = xs.iter().map(d).sum::<f64>() / n as f64;
            let var = xs.iter().map(|p| (d(p) - mx).powi(2)).sum::<f64>() / n as f64;
            (mx, var.sqrt())
        };
        let (m1, s1) = spread(Pose2::new(0.25, 0.0, 0.0), &mut rng);
        let (m2, s2) = spread(Pose2::new(1.0, 0.0, 0.0), &mut rng);
        assert!((m1 - 0.25).abs() < 0.01 && (m2 - 1.0).abs() < 0.03);
        // σ_trans = sqrt(α3)·trans: 0.112 and 0.447.
        assert!((s1 - 0.112).abs() < 0.01, "{s1}");
        assert!((s2 - 0.447).abs() < 0.03, "{s2}");
        let (mb, sb) = spread(Pose2::new(-0.25, 0.0, 0.0), &mut rng);
        assert!(
            (mb + 0.25).abs() < 0.01 && (sb - s1).abs() < 0.01,
            "{mb} {sb}"
        );
    }
}
