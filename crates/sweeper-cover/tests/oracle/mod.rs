//! Test-only coverage oracle, written plainly and sharing no code with the
//! library: brute-force collision checks against every obstacle cell centre
//! and exact tool capsules over cell centres.

use sweeper_map::{CellState, OccupancyGrid};

/// Relative tolerance on every distance comparison: radii are given in
/// metres and 0.3 / 0.05 is not exactly 6 in floating point, so "within r"
/// means d ≤ r (1 + TOL) and "farther than r" means d > r (1 + TOL).
const TOL: f64 = 1e-6;

/// Coverage of a world-frame polyline by the item-6 definition, plus the
/// number of segments that come within the robot radius of an obstacle
/// cell centre anywhere along them (exact segment-to-point distance).
pub struct Score {
    pub coverage: f64,
    pub coverable: usize,
    pub colliding_segments: usize,
}

fn seg_dist2(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (a.0 + t * dx - p.0, a.1 + t * dy - p.1);
    ex * ex + ey * ey
}

pub fn score(grid: &OccupancyGrid, pts_world: &[(f64, f64)], robot_m: f64, tool_m: f64) -> Score {
    let (w, h) = (grid.width() as i64, grid.height() as i64);
    let res = grid.resolution_m();
    let (rr, rt) = (robot_m / res * (1.0 + TOL), tool_m / res * (1.0 + TOL));
    let free = |c: i64, r: i64| {
        c >= 0 && r >= 0 && c < w && r < h && grid.cells()[(r * w + c) as usize] == CellState::Free
    };
    let obstacle = |c: i64, r: i64| c >= 0 && r >= 0 && c < w && r < h && !free(c, r);
    // Collision-free centres: no obstacle centre within the robot radius.
    let reach = rr.ceil() as i64 + 1;
    let mut safe = vec![false; (w * h) as usize];
    for r in 0..h {
        for c in 0..w {
            if !free(c, r) {
                continue;
            }
            let mut ok = true;
            'o: for dr in -reach..=reach {
                for dc in -reach..=reach {
                    if obstacle(c + dc, r + dr) && ((dc * dc + dr * dr) as f64) <= rr * rr {
                        ok = false;
                        break 'o;
                    }
                }
            }
            safe[(r * w + c) as usize] = ok;
        }
    }
    // Reachable: the 4-connected component of safe centres holding the
    // path's first point (or its nearest safe cell).
    let pts: Vec<(f64, f64)> = pts_world
        .iter()
        .map(|&(x, y)| grid.world_to_grid_f(x, y))
        .collect();
    let (sc, sr) = (pts[0].0.floor() as i64, pts[0].1.floor() as i64);
    let mut seed = None;
    let mut best = i64::MAX;
    for r in 0..h {
        for c in 0..w {
            let d = (c - sc).pow(2) + (r - sr).pow(2);
            if safe[(r * w + c) as usize] && d < best {
                best = d;
                seed = Some((c, r));
            }
        }
    }
    let mut reach_mask = vec![false; (w * h) as usize];
    if let Some((c, r)) = seed {
        let mut stack = vec![(c, r)];
        reach_mask[(r * w + c) as usize] = true;
        while let Some((c, r)) = stack.pop() {
            for (dc, dr) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let (x, y) = (c + dc, r + dr);
                if x >= 0 && y >= 0 && x < w && y < h {
                    let i = (y * w + x) as usize;
                    if safe[i] && !reach_mask[i] {
                        reach_mask[i] = true;
                        stack.push((x, y));
                    }
                }
            }
        }
    }
    // Coverable: free cells within the tool radius of a reachable centre.
    let ti = rt.ceil() as i64;
    let mut coverable = vec![false; (w * h) as usize];
    for r in 0..h {
        for c in 0..w {
            if !reach_mask[(r * w + c) as usize] {
                continue;
            }
            for dr in -ti..=ti {
                for dc in -ti..=ti {
                    if free(c + dc, r + dr) && ((dc * dc + dr * dr) as f64) <= rt * rt {
                        coverable[((r + dr) * w + c + dc) as usize] = true;
                    }
                }
            }
        }
    }
    // Covered: cell centres within the tool radius of some segment.
    let mut covered = vec![false; (w * h) as usize];
    let mut colliding = 0;
    let segs: Vec<((f64, f64), (f64, f64))> = if pts.len() == 1 {
        vec![(pts[0], pts[0])]
    } else {
        pts.windows(2).map(|s| (s[0], s[1])).collect()
    };
    for (a, b) in segs {
        let span = |lo: f64, hi: f64, m: f64| {
            (
                (lo - m - 1.0).floor().max(0.0) as i64,
                (hi + m + 1.0).ceil() as i64,
            )
        };
        let (c0, c1) = span(a.0.min(b.0), a.0.max(b.0), rt.max(rr));
        let (r0, r1) = span(a.1.min(b.1), a.1.max(b.1), rt.max(rr));
        let mut hit = false;
        for r in r0..=r1.min(h - 1) {
            for c in c0..=c1.min(w - 1) {
                let d2 = seg_dist2((c as f64 + 0.5, r as f64 + 0.5), a, b);
                if d2 <= rt * rt {
                    covered[(r * w + c) as usize] = true;
                }
                if obstacle(c, r) && d2 <= rr * rr {
                    hit = true;
                }
            }
        }
        colliding += usize::from(hit);
    }
    let n = coverable.iter().filter(|&&x| x).count();
    let k = coverable
        .iter()
        .zip(&covered)
        .filter(|(&a, &b)| a && b)
        .count();
    Score {
        coverage: if n > 0 { k as f64 / n as f64 } else { 0.0 },
        coverable: n,
        colliding_segments: colliding,
    }
}
