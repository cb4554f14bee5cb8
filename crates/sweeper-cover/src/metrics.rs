//! Coverage metrics of any path, so planners (ours or others') can be
//! compared on the same terms (issue 7 gives the definitions):
//!
//! - coverable = reachable configuration space dilated by the tool radius,
//!   restricted to free cells;
//! - covered = cells whose centre the tool disc sweeps (exact capsule per
//!   segment, not samples), restricted to free cells;
//! - `coverage` = |covered ∩ coverable| / |coverable|;
//! - `repeat_fraction` = part of the covered area the tool enters in two or
//!   more separate passes (a pass ends when the cell leaves the disc);
//! - `overlap_ratio` = (length × 2 r_t − covered area) / covered area;
//! - `turns` = heading changes above 30° between consecutive segments (as
//!   ipa_coverage_planning's evaluation counts them), `total_rotation_rad`
//!   the sum of all heading changes.

use crate::cspace::{segment_is_clear, Space, EPS_CELLS};
use crate::mask::Mask;
use crate::transit::Pt;
use serde::Serialize;

/// Heading change above which a vertex counts as a turn (ipa's evaluation).
pub const TURN_THRESHOLD_RAD: f64 = std::f64::consts::PI / 6.0;

/// The metrics of one path.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CoverageMetrics {
    pub coverage: f64,
    pub repeat_fraction: f64,
    pub overlap_ratio: f64,
    pub path_length_m: f64,
    pub turns: usize,
    pub total_rotation_rad: f64,
    pub cells: usize,
    pub compute_ms: f64,
    pub coverable_m2: f64,
    pub covered_m2: f64,
    /// Segments that come within the robot radius of an obstacle cell's
    /// centre anywhere along them (exact distance; 0 for a collision-free
    /// path).
    pub segments_in_collision: usize,
}

/// Number of separate passes of the tool over each cell (0 = never covered).
pub fn sweep_passes(path: &[Pt], radius: f64, width: usize, height: usize) -> Vec<u16> {
    let mut passes = vec![0u16; width * height];
    let mut last = vec![u32::MAX; width * height];
    let r2 = radius * radius + EPS_CELLS;
    // The radius with its tolerance, for the row range and the band: the
    // radius itself may sit an ulp below a whole number of cells.
    let re = r2.sqrt();
    let mut k: u32 = 0;
    let mut segs: Vec<(Pt, Pt)> = path
        .windows(2)
        .filter(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1) > 1e-9)
        .map(|w| (w[0], w[1]))
        .collect();
    if segs.is_empty() {
        if let Some(&p) = path.first() {
            segs.push((p, p));
        }
    }
    for (a, b) in segs {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = dx.hypot(dy);
        let (tx, ty) = if len > 0.0 {
            (dx / len, dy / len)
        } else {
            (1.0, 0.0)
        };
        let (nx, ny) = (-ty, tx);
        let r0 = ((a.1.min(b.1) - re - 0.5).ceil()).max(0.0) as i64;
        let r1 = ((a.1.max(b.1) + re - 0.5).floor()).min(height as f64 - 1.0) as i64;
        for row in r0..=r1 {
            let yc = row as f64 + 0.5;
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            for p in [a, b] {
                let d = yc - p.1;
                if d * d <= r2 {
                    let h = (r2 - d * d).sqrt();
                    lo = lo.min(p.0 - h);
                    hi = hi.max(p.0 + h);
                }
            }
            if len > 0.0 {
                // s = tx·x + cs ∈ [0, len], q = nx·x + cq ∈ [−R, R].
                let cs = -a.0 * tx + (yc - a.1) * ty;
                let cq = -a.0 * nx + (yc - a.1) * ny;
                let mut ilo = f64::NEG_INFINITY;
                let mut ihi = f64::INFINITY;
                let mut ok = true;
                for (coef, c, mn, mx) in [(tx, cs, 0.0, len), (nx, cq, -re, re)] {
                    if coef.abs() < 1e-12 {
                        if c < mn || c > mx {
                            ok = false;
                        }
                    } else {
                        let (x1, x2) = ((mn - c) / coef, (mx - c) / coef);
                        ilo = ilo.max(x1.min(x2));
                        ihi = ihi.min(x1.max(x2));
                    }
                }
                if ok && ilo <= ihi {
                    lo = lo.min(ilo);
                    hi = hi.max(ihi);
                }
            }
            if lo > hi {
                continue;
            }
            let c0 = ((lo - 0.5 - 1e-9).ceil()).max(0.0) as i64;
            let c1 = ((hi - 0.5 + 1e-9).floor()).min(width as f64 - 1.0) as i64;
            for col in c0..=c1 {
                let i = row as usize * width + col as usize;
                if last[i] == k {
                    continue;
                }
                let cont = k > 0 && last[i] == k - 1 && {
                    let (ex, ey) = (col as f64 + 0.5 - a.0, yc - a.1);
                    ex * ex + ey * ey <= r2
                };
                if !cont {
                    passes[i] = passes[i].saturating_add(1);
                }
                last[i] = k;
            }
        }
        k += 1;
    }
    passes
}

/// Coverable cells the path leaves uncovered (grid order).
pub fn uncovered_mask(space: &Space, path: &[Pt]) -> Vec<bool> {
    let passes = sweep_passes(path, space.tool_radius_cells, space.width, space.height);
    passes
        .iter()
        .zip(&space.coverable.data)
        .map(|(&p, &c)| c && p == 0)
        .collect()
}

/// Length (cells), turns and total rotation of a polyline.
pub fn path_shape(path: &[Pt]) -> (f64, usize, f64) {
    let mut len = 0.0;
    let mut turns = 0;
    let mut rot = 0.0;
    let mut prev: Option<f64> = None;
    for w in path.windows(2) {
        let (dx, dy) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
        let l = dx.hypot(dy);
        if l <= 1e-9 {
            continue;
        }
        len += l;
        let hd = dy.atan2(dx);
        if let Some(p) = prev {
            let d = sweeper_map::normalize_angle(hd - p).abs();
            rot += d;
            if d > TURN_THRESHOLD_RAD {
                turns += 1;
            }
        }
        prev = Some(hd);
    }
    (len, turns, rot)
}

/// Metrics of `path` (continuous cell coordinates of the space's map).
#[allow(clippy::needless_range_loop)]
pub fn evaluate(space: &Space, path: &[Pt], cells: usize, compute_ms: f64) -> CoverageMetrics {
    let passes = sweep_passes(path, space.tool_radius_cells, space.width, space.height);
    let (mut cov, mut covered, mut repeated) = (0usize, 0usize, 0usize);
    for i in 0..passes.len() {
        if passes[i] > 0 && space.free.data[i] {
            covered += 1;
            if passes[i] >= 2 {
                repeated += 1;
            }
            if space.coverable.data[i] {
                cov += 1;
            }
        }
    }
    let coverable = space.coverable.count();
    let (len, turns, rot) = path_shape(path);
    let a = space.resolution_m * space.resolution_m;
    let len_m = len * space.resolution_m;
    let covered_m2 = covered as f64 * a;
    let obstacles = Mask {
        width: space.width,
        height: space.height,
        data: space.free.data.iter().map(|&f| !f).collect(),
    };
    let rr = space.robot_radius_cells;
    let collisions = path
        .windows(2)
        .filter(|w| !segment_is_clear(&obstacles, w[0], w[1], rr))
        .count()
        + usize::from(path.len() == 1 && !segment_is_clear(&obstacles, path[0], path[0], rr));
    CoverageMetrics {
        coverage: if coverable > 0 {
            cov as f64 / coverable as f64
        } else {
            0.0
        },
        repeat_fraction: if covered > 0 {
            repeated as f64 / covered as f64
        } else {
            0.0
        },
        overlap_ratio: if covered > 0 {
            (len_m * 2.0 * space.tool_radius_cells * space.resolution_m - covered_m2) / covered_m2
        } else {
            0.0
        },
        path_length_m: len_m,
        turns,
        total_rotation_rad: rot,
        cells,
        compute_ms,
        coverable_m2: coverable as f64 * a,
        covered_m2,
        segments_in_collision: collisions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_sweep_covers_a_capsule() {
        // Radius 2 along a 10-cell segment at cell-centre height.
        let p = sweep_passes(&[(5.5, 10.5), (15.5, 10.5)], 2.0, 30, 30);
        let covered = p.iter().filter(|&&x| x > 0).count();
        // 5 rows × 11 columns in the band + the two end caps (disc of radius 2
        // has 13 cells; the caps add 13 − 5 = 8 cells... split into halves:
        // each cap adds 4 cells beyond the band).
        assert_eq!(covered, 5 * 11 + 4 + 4);
        assert!(p.iter().all(|&x| x <= 1));
        assert_eq!(p[10 * 30 + 5], 1);
        assert_eq!(p[12 * 30 + 15], 1);
        assert_eq!(p[13 * 30 + 10], 0);
    }

    #[test]
    fn going_back_is_a_second_pass_and_corners_are_not() {
        // Out and back on the same line: every covered cell is entered twice?
        // No: the tool never leaves the cells near the turning point.
        let p = sweep_passes(&[(5.5, 10.5), (15.5, 10.5), (5.5, 10.5)], 2.0, 30, 30);
        assert_eq!(p[10 * 30 + 15], 1, "cell at the turn stays under the tool");
        assert_eq!(p[10 * 30 + 8], 2, "cell passed on the way out and back");
        // An L-shaped corner: only the three inner cells that one leg merely
        // grazes (exactly at the tool radius), after the other leg left them,
        // count twice.
        let p = sweep_passes(&[(5.5, 5.5), (15.5, 5.5), (15.5, 15.5)], 2.0, 30, 30);
        let twice: Vec<usize> = (0..p.len()).filter(|&i| p[i] >= 2).collect();
        assert_eq!(twice, vec![6 * 30 + 13, 7 * 30 + 13, 7 * 30 + 14]);
    }

    #[test]
    fn shape_counts_turns_and_rotation() {
        // Square-wave lanes: 4 corners of 90°, plus a gentle 20° bend.
        let path = [(0.0, 0.0), (10.0, 0.0), (10.0, 2.0), (0.0, 2.0), (0.0, 4.0)];
        let (len, turns, rot) = path_shape(&path);
        assert!((len - 24.0).abs() < 1e-9);
        assert_eq!(turns, 3);
        assert!((rot - 3.0 * std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        let a = 20f64.to_radians();
        let bend = [(0.0, 0.0), (5.0, 0.0), (5.0 + 5.0 * a.cos(), 5.0 * a.sin())];
        let (_, t, r) = path_shape(&bend);
        assert_eq!(t, 0);
        assert!((r - a).abs() < 1e-9);
        // Zero-length segments do not count.
        let (_, t, _) = path_shape(&[(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (2.0, 0.0)]);
        assert_eq!(t, 0);
    }
}
