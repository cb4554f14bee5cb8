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

/// Writes poses as CSV (`x,y,yaw` per line, map frame, header first), atomically;
/// `sweeper eval coverage` reads it back.
pub fn write_pose_csv(path: &std::path::Path, poses: &[sweeper_map::Pose2]) -> anyhow::Result<()> {
    use anyhow::Context;
    sweeper_map::atomic::write_atomic(path, |w| {
        writeln!(w, "x,y,yaw")?;
        for p in poses {
            writeln!(w, "{:.4},{:.4},{:.5}", p.x, p.y, p.yaw)?;
        }
        Ok(())
    })
    .with_context(|| format!("{}", path.display()))
}
