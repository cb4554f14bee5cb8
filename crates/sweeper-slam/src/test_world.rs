//! Test-only synthetic world: a ring corridor with asymmetric features,
//! a laser cast into it, laps driven around it, and odometry with a heading
//! bias. Shared by the scan-odometry and loop-closure tests.

use sweeper_map::Pose2;
use sweeper_sense::LaserScan;

/// Walls of a ring corridor around an inner block, with a few
/// asymmetric features, as segments.
/// A wall from one end point to the other.
pub(crate) type Segment = ((f64, f64), (f64, f64));

pub(crate) fn ring_world() -> Vec<Segment> {
    let rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
        vec![
            ((x0, y0), (x1, y0)),
            ((x1, y0), (x1, y1)),
            ((x1, y1), (x0, y1)),
            ((x0, y1), (x0, y0)),
        ]
    };
    let mut w = rect(-6.0, -4.0, 6.0, 4.0);
    w.extend(rect(-3.5, -1.5, 3.5, 1.5));
    w.extend(rect(-5.2, 3.0, -4.4, 4.0));
    w.extend(rect(1.0, -4.0, 1.6, -3.3));
    w.extend(rect(5.3, -0.5, 6.0, 0.9));
    w.extend(rect(-2.0, 1.5, -1.2, 2.1));
    w
}

pub(crate) fn cast(world: &[Segment], laser: &Pose2) -> LaserScan {
    let n = 181;
    let inc = std::f64::consts::PI / 180.0;
    let ranges = (0..n)
        .map(|i| {
            let a = laser.yaw - std::f64::consts::FRAC_PI_2 + i as f64 * inc;
            let (dx, dy) = (a.cos(), a.sin());
            let mut best = f64::INFINITY;
            for &((x0, y0), (x1, y1)) in world {
                let (ex, ey) = (x1 - x0, y1 - y0);
                let den = dx * ey - dy * ex;
                if den.abs() < 1e-12 {
                    continue;
                }
                let (wx, wy) = (x0 - laser.x, y0 - laser.y);
                let t = (wx * ey - wy * ex) / den;
                let u = (wx * dy - wy * dx) / den;
                if t > 0.0 && (0.0..=1.0).contains(&u) {
                    best = best.min(t);
                }
            }
            best as f32
        })
        .collect();
    LaserScan {
        angle_min: -std::f64::consts::FRAC_PI_2,
        angle_max: std::f64::consts::FRAC_PI_2,
        angle_increment: inc,
        range_min: 0.0,
        range_max: 30.0,
        ranges,
    }
}

/// `truth`'s increments chained with an extra turn of `rad_per_m` per
/// metre driven: odometry with a heading bias.
pub(crate) fn heading_biased(truth: &[Pose2], rad_per_m: f64) -> Vec<Pose2> {
    let mut out = vec![truth[0]];
    for w in truth.windows(2) {
        let d = w[0].between(&w[1]);
        let biased = Pose2::new(d.x, d.y, d.yaw + rad_per_m * d.x.hypot(d.y));
        let last = out[out.len() - 1];
        out.push(last.compose(&biased));
    }
    out
}

/// The ring lap driven once in `step_m` steps, as the poses.
pub(crate) fn ring_lap(step_m: f64) -> Vec<Pose2> {
    let corners: [(f64, f64); 4] = [(-4.75, -2.75), (4.75, -2.75), (4.75, 2.25), (-4.75, 2.25)];
    let mut truth = Vec::new();
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let yaw = (b.1 - a.1).atan2(b.0 - a.0);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let steps = (len / step_m) as usize;
        for s in 0..steps {
            let f = s as f64 / steps as f64;
            truth.push(Pose2::new(
                a.0 + f * (b.0 - a.0),
                a.1 + f * (b.1 - a.1),
                yaw,
            ));
        }
    }
    truth
}
