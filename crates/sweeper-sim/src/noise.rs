//! Noise models and the presets `off`, `low`, `kobuki`, `high`.
//!
//! Odometry errs the way wheel odometry does (Borenstein & Feng 1996, "Measurement
//! and correction of systematic odometry errors in mobile robots", IEEE T-RA 12(6)):
//! *systematic* errors — each wheel's true radius differs from the nominal one the
//! odometry assumes, and so does the effective wheel base — and *non-systematic*
//! slip, a random difference between what a wheel turned and what it rolled, whose
//! variance grows with the distance rolled.
//!
//! # Thrun's α1…α4 and GMapping's srr/srt/str/stt
//! Thrun, Burgard & Fox's odometry motion model (Probabilistic Robotics, table 5.6)
//! gives variances: rotation α1·δrot² + α2·δtrans², translation α3·δtrans² +
//! α4·(δrot1² + δrot2²). GMapping's `MotionModel::drawFromMotion` (openslam_gmapping)
//! draws standard deviations linear in the motion: translation
//! srr·|Δx| + str·|Δθ| (+ 0.3·srr·|Δy|), rotation stt·|Δθ| + srt·|Δρ|.
//! (That is what the code does; the ROS wiki describes srt and str the other way
//! round.) So, matching standard deviations,
//! `srr = √α3` (translation from translation), `str = √α4` (translation from
//! rotation), `srt = √α2` (rotation from translation), `stt = √α1` (rotation from
//! rotation). [`OdometryNoise::gmapping_equivalent`] computes the values that
//! reproduce a preset's error over GMapping's update step (linearUpdate 1 m,
//! angularUpdate 0.5 rad, its defaults).

/// Why a noise configuration is invalid.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum NoiseError {
    #[error("noise parameter {name} must be a finite number >= 0, got {value}")]
    Negative { name: &'static str, value: f64 },
    #[error("noise parameter {name} must lie in ({min}, {max}), got {value}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("unknown noise preset {0:?} (use off, low, kobuki or high)")]
    UnknownPreset(String),
}

/// A rate-gyro for heading, as Kobuki's factory-calibrated one-axis gyro.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroNoise {
    /// Constant bias, rad/s.
    pub bias_radps: f64,
    /// White rate noise density, rad/s/√Hz.
    pub noise_density: f64,
}

/// Errors of the wheel odometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryNoise {
    /// True left wheel radius = nominal × (1 + this).
    pub left_radius_error: f64,
    /// True right wheel radius = nominal × (1 + this).
    pub right_radius_error: f64,
    /// True wheel base = nominal × (1 + this).
    pub wheel_base_error: f64,
    /// Slip: standard deviation of (distance rolled − distance the wheel
    /// turned) per √m turned, per wheel, m/√m.
    pub slip_per_sqrt_m: f64,
    /// Heading from a gyro instead of the wheels, when set.
    pub gyro: Option<GyroNoise>,
}

impl OdometryNoise {
    /// No error at all.
    pub const OFF: OdometryNoise = OdometryNoise {
        left_radius_error: 0.0,
        right_radius_error: 0.0,
        wheel_base_error: 0.0,
        slip_per_sqrt_m: 0.0,
        gyro: None,
    };

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), NoiseError> {
        for (name, v) in [
            ("left_radius_error", self.left_radius_error),
            ("right_radius_error", self.right_radius_error),
            ("wheel_base_error", self.wheel_base_error),
        ] {
            if !(v.is_finite() && v > -0.5 && v < 0.5) {
                return Err(NoiseError::OutOfRange {
                    name,
                    value: v,
                    min: -0.5,
                    max: 0.5,
                });
            }
        }
        non_negative("slip_per_sqrt_m", self.slip_per_sqrt_m)?;
        if let Some(g) = self.gyro {
            if !g.bias_radps.is_finite() {
                return Err(NoiseError::Negative {
                    name: "gyro bias",
                    value: g.bias_radps,
                });
            }
            non_negative("gyro noise density", g.noise_density)?;
        }
        Ok(())
    }

    /// GMapping motion-model parameters (srr, srt, str, stt) with the same
    /// standard deviation as this odometry's error over one GMapping update
    /// (a 1 m straight move, a 0.5 rad turn in place), for a robot of wheel
    /// base `wheel_base_m`. Slip and systematic errors add in quadrature.
    pub fn gmapping_equivalent(&self, wheel_base_m: f64) -> GmappingParams {
        let (d, a, l) = (1.0f64, 0.5f64, wheel_base_m);
        let k2 = self.slip_per_sqrt_m * self.slip_per_sqrt_m;
        let scale = (self.left_radius_error + self.right_radius_error) / 2.0;
        let mismatch = self.right_radius_error - self.left_radius_error;
        // Straight move of d: translation var k²d/2, rotation var 2k²d/L².
        let srr = (k2 * d / 2.0 + (scale * d).powi(2)).sqrt() / d;
        let srt = (2.0 * k2 * d / (l * l) + (mismatch * d / l).powi(2)).sqrt() / d;
        // Spin by a: each wheel rolls L·a/2.
        let roll = l * a / 2.0;
        let str_ = (k2 * roll / 2.0).sqrt() / a;
        let stt = (2.0 * k2 * roll / (l * l) + (self.wheel_base_error * a).powi(2)).sqrt() / a;
        GmappingParams {
            srr,
            srt,
            str_,
            stt,
        }
    }
}

/// GMapping's odometry noise parameters (standard deviations per unit motion)
/// and Thrun's α1…α4 they correspond to (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmappingParams {
    pub srr: f64,
    pub srt: f64,
    /// `str` (a Rust keyword).
    pub str_: f64,
    pub stt: f64,
}

impl GmappingParams {
    /// Thrun's (α1, α2, α3, α4) = (stt², srt², srr², str²).
    pub fn thrun_alphas(&self) -> [f64; 4] {
        [
            self.stt * self.stt,
            self.srt * self.srt,
            self.srr * self.srr,
            self.str_ * self.str_,
        ]
    }
    /// From Thrun's (α1, α2, α3, α4).
    pub fn from_thrun_alphas(alpha: [f64; 4]) -> Result<GmappingParams, NoiseError> {
        for (i, a) in alpha.iter().enumerate() {
            non_negative(["alpha1", "alpha2", "alpha3", "alpha4"][i], *a)?;
        }
        Ok(GmappingParams {
            stt: alpha[0].sqrt(),
            srt: alpha[1].sqrt(),
            srr: alpha[2].sqrt(),
            str_: alpha[3].sqrt(),
        })
    }
}

/// Depth-camera noise (Nguyen, Izadi & Lovell 2012, "Modeling Kinect sensor
/// noise for improved 3D reconstruction and tracking", 3DIMPVT): axial
/// σ(z) = a + b·(z − c)² m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthNoise {
    /// Scale of Nguyen's axial model (1 = as published, 0 = none).
    pub axial_scale: f64,
    /// a, m (Nguyen 2012: 0.0012).
    pub axial_a_m: f64,
    /// b, 1/m (Nguyen 2012: 0.0019).
    pub axial_b_per_m: f64,
    /// c, m (Nguyen 2012: 0.4).
    pub axial_c_m: f64,
    /// Round depths to the driver's 1 mm steps (OpenNI 16-bit millimetres).
    pub quantize_mm: bool,
    /// Probability that a pixel with a surface in range returns nothing.
    pub dropout: f64,
    /// Kinect v1 disparity steps: inverse depth snaps to
    /// `disparity_offset_per_m − disparity_step_per_m · D` for integer raw
    /// disparities D, i.e. depth steps of ≈ step·z² (0 = no steps). The
    /// OpenKinect calibration of the raw 11-bit value,
    /// z = 1/(3.3309 − 0.00307·D) m, gives step 0.00307 /m: 12 mm at 2 m,
    /// 77 mm at 5 m. Nguyen's σ(z) already contains the steps' spread, so
    /// the Gaussian drawn before them is narrowed to keep the output's σ at
    /// σ(z) (Sheppard's correction; see the [`crate::kinect`] docs).
    pub disparity_step_per_m: f64,
    /// Offset of the disparity steps, 1/m (OpenKinect: 3.3309).
    pub disparity_offset_per_m: f64,
}

impl DepthNoise {
    pub const OFF: DepthNoise = DepthNoise {
        axial_scale: 0.0,
        axial_a_m: 0.0012,
        axial_b_per_m: 0.0019,
        axial_c_m: 0.4,
        quantize_mm: false,
        dropout: 0.0,
        disparity_step_per_m: 0.0,
        disparity_offset_per_m: 3.3309,
    };
    /// The Kinect v1's disparity steps (OpenKinect calibration, see the fields).
    pub const KINECT_DISPARITY_STEP_PER_M: f64 = 0.00307;

    /// This noise with the Kinect v1's disparity steps.
    pub fn with_disparity_steps(self) -> DepthNoise {
        DepthNoise {
            disparity_step_per_m: Self::KINECT_DISPARITY_STEP_PER_M,
            ..self
        }
    }
    /// Axial standard deviation at depth `z_m`, m.
    #[inline]
    pub fn sigma_m(&self, z_m: f64) -> f64 {
        let d = z_m - self.axial_c_m;
        self.axial_scale * (self.axial_a_m + self.axial_b_per_m * d * d)
    }
    pub fn validate(&self) -> Result<(), NoiseError> {
        non_negative("kinect axial scale", self.axial_scale)?;
        non_negative("kinect axial a", self.axial_a_m)?;
        non_negative("kinect axial b", self.axial_b_per_m)?;
        non_negative("kinect disparity step", self.disparity_step_per_m)?;
        if !(self.disparity_offset_per_m.is_finite() && self.disparity_offset_per_m > 0.0) {
            return Err(NoiseError::Negative {
                name: "kinect disparity offset",
                value: self.disparity_offset_per_m,
            });
        }
        probability("kinect dropout", self.dropout)
    }
}

/// Planar lidar noise: Gaussian range error and missing returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LidarNoise {
    /// Range standard deviation, m.
    pub sigma_m: f64,
    /// Probability that a beam with a surface in range returns nothing.
    pub dropout: f64,
}

impl LidarNoise {
    pub const OFF: LidarNoise = LidarNoise {
        sigma_m: 0.0,
        dropout: 0.0,
    };
    pub fn validate(&self) -> Result<(), NoiseError> {
        non_negative("lidar sigma", self.sigma_m)?;
        probability("lidar dropout", self.dropout)
    }
}

/// Every noise source of the simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseConfig {
    pub odometry: OdometryNoise,
    pub depth: DepthNoise,
    pub lidar: LidarNoise,
}

impl NoiseConfig {
    /// No noise anywhere: odometry equals the truth up to encoder resolution,
    /// sensors give exact ranges.
    pub const OFF: NoiseConfig = NoiseConfig {
        odometry: OdometryNoise::OFF,
        depth: DepthNoise::OFF,
        lidar: LidarNoise::OFF,
    };

    /// A preset by name: `off`, `low`, `kobuki`, `high`.
    ///
    /// - `kobuki`: wheel radii 0.15 % and 0.05 % larger than nominal (a 0.1 %
    ///   left/right mismatch: Borenstein & Feng 1996's wheel-diameter ratio
    ///   error E_d), the effective wheel base 0.5 % wider (their E_b, from
    ///   the tyre contact width), slip 0.003 m/√m — chosen values, not
    ///   measurements of a Kobuki (the crate's drift tests check them against
    ///   real wheel odometry); Kinect noise as Nguyen 2012 with 1 mm
    ///   rounding and 1 % dropout, without the disparity steps (with them:
    ///   [`DepthNoise::with_disparity_steps`], `sweeper demo
    ///   --disparity-steps`); lidar
    ///   σ = 1 cm (the ±1 %-of-range figure
    ///   of low-cost 12 m lidars such as RPLIDAR A2, at 1 m), 1 % dropout. One
    ///   lap of the conference room (≈ 32 m) then drifts about 2.5–3.3 % of the
    ///   distance driven, within the 1.9–22 % (p10–p90) of real Pioneer wheel
    ///   odometry on the Intel, FR079 and MIT CSAIL logs (tests/real_drift.rs).
    /// - `low`: a calibrated base: a tenth of kobuki's systematic errors and
    ///   half its slip; sensor noise as kobuki.
    /// - `high`: carpet and worn tyres: three times kobuki's odometry errors,
    ///   twice the depth noise, 5 % dropout.
    pub fn preset(name: &str) -> Result<NoiseConfig, NoiseError> {
        let kobuki = NoiseConfig {
            odometry: OdometryNoise {
                left_radius_error: 0.0015,
                right_radius_error: 0.0005,
                wheel_base_error: 0.005,
                slip_per_sqrt_m: 0.003,
                gyro: None,
            },
            depth: DepthNoise {
                axial_scale: 1.0,
                quantize_mm: true,
                dropout: 0.01,
                ..DepthNoise::OFF
            },
            lidar: LidarNoise {
                sigma_m: 0.01,
                dropout: 0.01,
            },
        };
        Ok(match name {
            "off" | "none" => NoiseConfig::OFF,
            "kobuki" => kobuki,
            "low" => NoiseConfig {
                odometry: OdometryNoise {
                    left_radius_error: 0.0003,
                    right_radius_error: -0.0001,
                    wheel_base_error: 0.001,
                    slip_per_sqrt_m: 0.0025,
                    gyro: None,
                },
                ..kobuki
            },
            "high" => NoiseConfig {
                odometry: OdometryNoise {
                    left_radius_error: 0.009,
                    right_radius_error: -0.003,
                    wheel_base_error: 0.03,
                    slip_per_sqrt_m: 0.015,
                    gyro: None,
                },
                depth: DepthNoise {
                    axial_scale: 2.0,
                    dropout: 0.05,
                    ..kobuki.depth
                },
                lidar: LidarNoise {
                    sigma_m: 0.02,
                    dropout: 0.05,
                },
            },
            other => return Err(NoiseError::UnknownPreset(other.to_string())),
        })
    }

    pub fn validate(&self) -> Result<(), NoiseError> {
        self.odometry.validate()?;
        self.depth.validate()?;
        self.lidar.validate()
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), NoiseError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(NoiseError::Negative { name, value })
    }
}

fn probability(name: &'static str, value: f64) -> Result<(), NoiseError> {
    if value.is_finite() && (0.0..1.0).contains(&value) {
        Ok(())
    } else {
        Err(NoiseError::OutOfRange {
            name,
            value,
            min: 0.0,
            max: 1.0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_negative_noise_is_refused() {
        for p in ["off", "low", "kobuki", "high"] {
            NoiseConfig::preset(p).unwrap().validate().unwrap();
        }
        assert!(NoiseConfig::preset("loud").is_err());
        let mut n = NoiseConfig::preset("kobuki").unwrap();
        n.odometry.slip_per_sqrt_m = -0.1;
        assert!(matches!(n.validate(), Err(NoiseError::Negative { .. })));
        let mut n = NoiseConfig::OFF;
        n.lidar.sigma_m = f64::NAN;
        assert!(n.validate().is_err());
    }

    #[test]
    fn alphas_round_trip_and_grow_with_noise() {
        let low = NoiseConfig::preset("low")
            .unwrap()
            .odometry
            .gmapping_equivalent(0.23);
        let high = NoiseConfig::preset("high")
            .unwrap()
            .odometry
            .gmapping_equivalent(0.23);
        assert!(high.srr > low.srr && high.stt > low.stt && high.srt > low.srt);
        let back = GmappingParams::from_thrun_alphas(high.thrun_alphas()).unwrap();
        assert!((back.srr - high.srr).abs() < 1e-12 && (back.str_ - high.str_).abs() < 1e-12);
        assert!(GmappingParams::from_thrun_alphas([0.1, -0.1, 0.0, 0.0]).is_err());
    }

    #[test]
    fn nguyen_sigma_at_known_depths() {
        let d = DepthNoise {
            axial_scale: 1.0,
            ..DepthNoise::OFF
        };
        assert!((d.sigma_m(0.4) - 0.0012).abs() < 1e-15);
        assert!((d.sigma_m(3.4) - (0.0012 + 0.0019 * 9.0)).abs() < 1e-12);
    }
}
