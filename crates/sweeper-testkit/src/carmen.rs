//! A small CARMEN log made in code, for tests that exercise reading,
//! converting and error handling and need no real recording.
//!
//! The robot drives along +x through a square room (walls at ±3 m), one
//! scan every 0.1 m and 0.1 s; the laser sees 180 beams over 180° (1°
//! apart, as the Intel log) and its ranges are the exact distance to the
//! walls. The FLASER pose fields carry the true pose (odometry is exact).

/// Half the room's side, in metres.
pub const ROOM_HALF_SIDE_M: f64 = 3.0;

/// `scans` FLASER lines (CARMEN format: count, ranges, laser pose, robot
/// pose, timestamp, host, logger timestamp), newline-terminated.
pub fn square_room_clf(scans: usize) -> String {
    let mut out = String::from("# made by sweeper-testkit: square room, exact ranges\n");
    for i in 0..scans {
        let x = -1.5 + 0.1 * i as f64;
        let (y, yaw) = (0.0, 0.0);
        let t = 1000.0 + 0.1 * i as f64;
        let ranges: Vec<String> = (0..180)
            .map(|k| {
                let a = yaw - std::f64::consts::FRAC_PI_2 + (k as f64).to_radians();
                format!("{:.3}", wall_distance_m(x, y, a))
            })
            .collect();
        out.push_str(&format!(
            "FLASER 180 {} {x:.6} {y:.6} {yaw:.6} {x:.6} {y:.6} {yaw:.6} {t:.6} testkit {t:.6}\n",
            ranges.join(" ")
        ));
    }
    out
}

/// Distance from (x, y) along heading `a` to the room's walls.
fn wall_distance_m(x: f64, y: f64, a: f64) -> f64 {
    let (dx, dy) = (a.cos(), a.sin());
    let along = |p: f64, d: f64| {
        if d > 1e-12 {
            (ROOM_HALF_SIDE_M - p) / d
        } else if d < -1e-12 {
            (-ROOM_HALF_SIDE_M - p) / d
        } else {
            f64::INFINITY
        }
    };
    along(x, dx).min(along(y, dy))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_have_carmen_field_counts_and_wall_ranges() {
        let text = square_room_clf(3);
        let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("FLASER")).collect();
        assert_eq!(lines.len(), 3);
        let f: Vec<&str> = lines[0].split_whitespace().collect();
        assert_eq!(f.len(), 1 + 1 + 180 + 6 + 3);
        // Beam 90 looks straight ahead from x = -1.5: 4.5 m to the wall.
        assert_eq!(f[2 + 90], "4.500");
        // Beam 0 looks right (−y): 3 m.
        assert_eq!(f[2], "3.000");
    }
}
