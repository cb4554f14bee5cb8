//! Why the robot's software refused an input.

use sweeper_map::costmap::CostmapError;
use sweeper_plan::PlanError;

/// Errors of sweeper-nav. Each message is one line naming the bad input.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum NavError {
    #[error("{name} must be {expected}, got {value}")]
    BadParameter {
        name: &'static str,
        expected: &'static str,
        value: f64,
    },
    #[error("a path needs at least one pose")]
    EmptyPath,
    #[error("pose ({x:.3}, {y:.3}) is not finite or lies outside the map")]
    OutsideMap { x: f64, y: f64 },
    #[error("scan: {0}")]
    BadScan(String),
    #[error("costmap: {0}")]
    Costmap(#[from] CostmapError),
    #[error("planner: {0}")]
    Plan(#[from] PlanError),
}

/// Checks that `value` is finite and positive (`> 0`).
pub(crate) fn positive(name: &'static str, value: f64) -> Result<(), NavError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(NavError::BadParameter {
            name,
            expected: "a finite number > 0",
            value,
        })
    }
}

/// Checks that `value` is finite and not negative (`≥ 0`).
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<(), NavError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(NavError::BadParameter {
            name,
            expected: "a finite number ≥ 0",
            value,
        })
    }
}
