//! Correlative scan matching, exact by branch and bound over the
//! likelihood pyramid (Olson 2009, "Real-time correlative scan matching";
//! Hess et al. 2016, "Real-time loop closure in 2D LIDAR SLAM"): every
//! position on the cell lattice and every heading step within a window is
//! scored, whole blocks of positions pruned by their pyramid bound, then the
//! best lattice pose is refined below the grid step by a bilinear climb.

use sweeper_map::{normalize_angle, Pose2};

use super::likelihood_grid::{floor_i32, LikelihoodGrid, Pyramid};

/// Where a correlative search looks, and what it accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Window {
    pub(crate) xy_m: f64,
    pub(crate) yaw_rad: f64,
    pub(crate) yaw_step_rad: f64,
    pub(crate) min_score: f64,
}

/// Exhaustive correlative search of `pts` (robot frame) on `grid` around
/// `guess`, exact by branch and bound over `block`-cell blocks, then refined
/// below the grid step by a bilinear climb. Returns the pose and its mean
/// likelihood (None when nothing reaches `min_score`).
pub(crate) fn correlative_match(
    pyr: &Pyramid,
    pts: &[(f64, f64)],
    guess: &Pose2,
    cfg: &Window,
) -> Option<(Pose2, f64)> {
    let (p, _) = discrete_search(pyr, pts, guess, cfg)?;
    Some(subcell_climb(pyr.fine(), pts, p, cfg.yaw_step_rad))
}

/// The branch-and-bound part of [`correlative_match`]: the best pose on
/// the search lattice (cell steps, `yaw_step_rad` headings) and its mean
/// cell likelihood.
pub(crate) fn discrete_search(
    pyr: &Pyramid,
    pts: &[(f64, f64)],
    guess: &Pose2,
    cfg: &Window,
) -> Option<(Pose2, f32)> {
    if pts.is_empty() {
        return None;
    }
    let grid = pyr.fine();
    let res = grid.res;
    let wc = (cfg.xy_m / res).ceil() as i32;
    let nyaw = (cfg.yaw_rad / cfg.yaw_step_rad).ceil() as i32;
    let n = pts.len() as f32;
    let top = pyr.levels.len() - 1;
    let step = 1i32 << top;
    // Per heading: each point's cell at the guess position.
    let mut cells: Vec<Vec<(i32, i32)>> = Vec::with_capacity((2 * nyaw + 1) as usize);
    let mut cands: Vec<(f32, usize, i32, i32)> = Vec::new();
    for k in -nyaw..=nyaw {
        let yaw = guess.yaw + k as f64 * cfg.yaw_step_rad;
        let (s, c) = yaw.sin_cos();
        let cl: Vec<(i32, i32)> = pts
            .iter()
            .map(|&(px, py)| {
                let x = guess.x + c * px - s * py;
                let y = guess.y + s * px + c * py;
                (floor_i32(x / res), floor_i32(y / res))
            })
            .collect();
        let ki = cells.len();
        let lv = &pyr.levels[top];
        let mut oy = -wc;
        while oy <= wc {
            let mut ox = -wc;
            while ox <= wc {
                let sc: f32 = cl.iter().map(|&(x, y)| lv.at(x + ox, y + oy)).sum();
                cands.push((sc / n, ki, ox, oy));
                ox += step;
            }
            oy += step;
        }
        cells.push(cl);
    }
    cands.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut best: Option<(f32, usize, i32, i32)> = None;
    // Depth-first branch and bound: a block is split into its four
    // half-size blocks until single offsets, best bound first.
    let min = cfg.min_score as f32;
    let mut stack: Vec<(usize, f32, usize, i32, i32)> = cands
        .iter()
        .rev()
        .map(|&(sc, ki, ox, oy)| (top, sc, ki, ox, oy))
        .collect();
    while let Some((h, bound, ki, ox, oy)) = stack.pop() {
        if bound < min || best.is_some_and(|b| bound <= b.0) {
            continue;
        }
        if h == 0 {
            best = Some((bound, ki, ox, oy));
            continue;
        }
        let half = 1i32 << (h - 1);
        let lv = &pyr.levels[h - 1];
        let mut kids: Vec<(f32, i32, i32)> = Vec::with_capacity(4);
        for (dx, dy) in [(0, 0), (half, 0), (0, half), (half, half)] {
            let (cx, cy) = (ox + dx, oy + dy);
            if cx > wc || cy > wc {
                continue;
            }
            let sc: f32 = cells[ki].iter().map(|&(x, y)| lv.at(x + cx, y + cy)).sum();
            kids.push((sc / n, cx, cy));
        }
        // Push worst first so the best child is expanded next.
        kids.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (sc, cx, cy) in kids {
            stack.push((h - 1, sc, ki, cx, cy));
        }
    }
    let (score, ki, fx, fy) = best?;
    let k = ki as i32 - nyaw;
    let p = Pose2::new(
        guess.x + fx as f64 * res,
        guess.y + fy as f64 * res,
        normalize_angle(guess.yaw + k as f64 * cfg.yaw_step_rad),
    );
    Some((p, score))
}

/// Sub-cell refinement of a lattice pose by a coordinate climb on the
/// bilinear likelihood field; returns the pose and its mean likelihood.
pub(crate) fn subcell_climb(
    grid: &LikelihoodGrid,
    pts: &[(f64, f64)],
    mut p: Pose2,
    yaw_step_rad: f64,
) -> (Pose2, f64) {
    let res = grid.res;
    let score_at = |q: &Pose2| -> f64 {
        let (s, c) = q.yaw.sin_cos();
        pts.iter()
            .map(|&(px, py)| grid.sample(q.x + c * px - s * py, q.y + s * px + c * py))
            .sum::<f64>()
            / pts.len() as f64
    };
    let mut cur = score_at(&p);
    let (mut ls, mut als) = (0.5 * res, 0.5 * yaw_step_rad);
    for _ in 0..4 {
        loop {
            let mut improved = false;
            for (mx, my, ma) in crate::matcher::climb_moves(ls, als) {
                let q = Pose2::new(p.x + mx, p.y + my, normalize_angle(p.yaw + ma));
                let s = score_at(&q);
                if s > cur {
                    cur = s;
                    p = q;
                    improved = true;
                }
            }
            if !improved {
                break;
            }
        }
        ls *= 0.5;
        als *= 0.5;
    }
    (p, cur)
}

/// The best correlative match from several guesses: the lattice search
/// from each (skipping a guess within a cell and a heading step of an
/// earlier one, whose window is nearly the same), then one sub-cell climb
/// from the best lattice pose.
pub(crate) fn best_match(
    pyr: &Pyramid,
    pts: &[(f64, f64)],
    guesses: &[Pose2],
    w: &Window,
) -> Option<(Pose2, f64)> {
    let res = pyr.fine().res;
    let mut best: Option<(Pose2, f32)> = None;
    for (k, g) in guesses.iter().enumerate() {
        let repeat = guesses[..k]
            .iter()
            .any(|e| e.distance(g) < res && normalize_angle(e.yaw - g.yaw).abs() < w.yaw_step_rad);
        if repeat {
            continue;
        }
        if let Some(m) = discrete_search(pyr, pts, g, w) {
            if best.is_none_or(|b| m.1 > b.1) {
                best = Some(m);
            }
        }
    }
    let (p, _) = best?;
    Some(subcell_climb(pyr.fine(), pts, p, w.yaw_step_rad))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loop_closure::LoopClosureConfig;

    /// Endpoints of an L-shaped room corner with a pillar, seen from `pose`.
    fn room_points(pose: &Pose2) -> Vec<(f64, f64)> {
        let mut world = Vec::new();
        for i in 0..200 {
            let t = i as f64 * 0.05;
            world.push((t - 5.0, -3.0));
            world.push((t - 5.0, 4.0));
            world.push((-5.0, t * 0.7 - 3.0));
            world.push((5.0, t * 0.7 - 3.0));
        }
        for i in 0..20 {
            let a = i as f64 * 0.314;
            world.push((1.5 + 0.3 * a.cos(), 1.0 + 0.3 * a.sin()));
        }
        let inv = pose.inverse();
        world
            .iter()
            .map(|&(x, y)| inv.transform_point(x, y))
            .collect()
    }

    #[test]
    fn correlative_search_finds_a_far_offset_pose() {
        let c = LoopClosureConfig::default();
        let cfg = Window {
            xy_m: c.window_xy_m,
            yaw_rad: c.window_yaw_rad,
            yaw_step_rad: c.yaw_step_rad,
            min_score: c.min_score,
        };
        let submap_pose = Pose2::new(0.2, -0.4, 0.1);
        let world: Vec<(f64, f64)> = room_points(&submap_pose)
            .iter()
            .map(|&(x, y)| submap_pose.transform_point(x, y))
            .collect();
        let grid = Pyramid::new(LikelihoodGrid::build(&world, 0.05, 0.05, 4.0).unwrap(), 3.0);
        assert_eq!(grid.levels.len(), 6);
        let truth = Pose2::new(-1.0, 0.5, -0.2);
        let pts = room_points(&truth);
        // A guess 2 m and 0.25 rad off.
        let guess = Pose2::new(0.6, -0.7, 0.05);
        let (p, score) = correlative_match(&grid, &pts, &guess, &cfg).unwrap();
        // Bilinear sampling between cell centres: a perfect fit scores ~0.8.
        assert!(score > 0.75, "{score}");
        assert!(p.distance(&truth) < 0.02, "{p:?}");
        assert!(normalize_angle(p.yaw - truth.yaw).abs() < 0.005, "{p:?}");
    }
}
