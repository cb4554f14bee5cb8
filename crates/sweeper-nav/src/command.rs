//! The velocity command the robot's software sends to the base.

/// Body velocity, as ROS `geometry_msgs/Twist` for a differential drive:
/// forward speed and counter-clockwise yaw rate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VelocityCommand {
    pub v_mps: f64,
    pub w_radps: f64,
}

impl VelocityCommand {
    pub const STOP: VelocityCommand = VelocityCommand {
        v_mps: 0.0,
        w_radps: 0.0,
    };

    pub fn new(v_mps: f64, w_radps: f64) -> Self {
        VelocityCommand { v_mps, w_radps }
    }
}

/// The base's velocity and acceleration limits. Defaults are the Kobuki's:
/// 0.7 m/s and 180°/s (Kobuki datasheet); accelerations as kobuki_driver's
/// `AccelerationLimiter` (0.5 m/s² up, 0.6 m/s² down; 3.5 rad/s² up, 4.2
/// rad/s² down) — the figures sweeper-sim's Kobuki enforces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityLimits {
    pub max_linear_mps: f64,
    pub max_angular_radps: f64,
    pub linear_accel_mps2: f64,
    pub linear_decel_mps2: f64,
    pub angular_accel_radps2: f64,
    pub angular_decel_radps2: f64,
}

impl Default for VelocityLimits {
    fn default() -> Self {
        VelocityLimits {
            max_linear_mps: 0.7,
            max_angular_radps: std::f64::consts::PI,
            linear_accel_mps2: 0.5,
            linear_decel_mps2: 0.6,
            angular_accel_radps2: 3.5,
            angular_decel_radps2: 4.2,
        }
    }
}

impl VelocityLimits {
    pub(crate) fn check(&self) -> Result<(), crate::NavError> {
        use crate::error::positive;
        positive("max_linear_mps", self.max_linear_mps)?;
        positive("max_angular_radps", self.max_angular_radps)?;
        positive("linear_accel_mps2", self.linear_accel_mps2)?;
        positive("linear_decel_mps2", self.linear_decel_mps2)?;
        positive("angular_accel_radps2", self.angular_accel_radps2)?;
        positive("angular_decel_radps2", self.angular_decel_radps2)
    }

    /// The speed reachable from `current` towards `target` in `dt_s`
    /// (accelerating away from zero, decelerating towards it).
    pub fn ramp(current: f64, target: f64, accel: f64, decel: f64, dt_s: f64) -> f64 {
        let speeding_up = target.abs() > current.abs() && target * current >= 0.0;
        let step = if speeding_up { accel } else { decel } * dt_s;
        target.clamp(current - step, current + step)
    }
}
