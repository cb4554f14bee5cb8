//! Helpers shared by several commands.

/// Parses "X,Y" into two finite numbers.
pub fn parse_xy(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("expected X,Y but got {s:?}"))?;
    let x: f64 = a
        .trim()
        .parse()
        .map_err(|_| format!("{a:?} is not a number"))?;
    let y: f64 = b
        .trim()
        .parse()
        .map_err(|_| format!("{b:?} is not a number"))?;
    if !(x.is_finite() && y.is_finite()) {
        return Err(format!("coordinates must be finite, got {s:?}"));
    }
    Ok((x, y))
}

pub use super::clock::{peak_rss_mb, process_cpu_seconds as cpu_seconds};

/// Writes poses as the path CSV ([`sweeper_map::path`]), atomically.
pub fn write_pose_csv(path: &std::path::Path, poses: &[sweeper_map::Pose2]) -> anyhow::Result<()> {
    sweeper_map::Path::new(poses.to_vec()).save_csv(path)?;
    Ok(())
}
