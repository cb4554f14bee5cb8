//! The robot's configuration space and the coverable floor.
//!
//! One definition, used by planning, `eval coverage` and the mission's
//! scoring alike (issue 15, item 6), on the map as given:
//!
//! - a robot centre (a free cell's centre) is *collision-free* when it is
//!   farther than the robot radius from every obstacle cell's centre (exact
//!   Euclidean distance transform; unknown counts as obstacle);
//! - the *reachable* centres are those the robot can drive to from the start
//!   (or from the largest region) without collision: 4-neighbour steps
//!   between collision-free centres, and diagonal steps where the two
//!   regions touch only at a corner ([`Portal`]s) and the straight step
//!   stays farther than the robot radius from every obstacle centre;
//! - the *configuration space* a plan moves in is the start's 4-connected
//!   part of that; the parts behind portals are planned on their own and
//!   joined through the portal;
//! - the *coverable floor* is the free cells whose centre lies within the
//!   tool radius of some configuration-space centre.
//!
//! No closing or smoothing enters the definition. The planner may decompose a
//! smoothed space ([`Space::smoothed`]: the configuration space after a
//! morphological closing of the obstacles, which only removes cells), but
//! the floor that smoothing hides still counts as missed until some pass
//! (the edge pass, the sweep-up) cleans it.

use crate::config::CoverConfig;
use crate::error::CoverError;
use crate::mask::{close, components, Mask};
use sweeper_map::distance::squared_distance_transform_within;
use sweeper_map::grid_algo::{dilate, DiscStencil};
use sweeper_map::{CellState, OccupancyGrid};

/// Tolerance (cells) on distance comparisons: keeps the configuration space
/// strictly farther than the robot radius despite rounding.
pub const EPS_CELLS: f64 = 1e-6;

/// How far (metres) a start in a wall may be moved to the nearest
/// configuration-space cell before it counts as unreachable (thesis step 5
/// moves it to the nearest reachable free cell; a start deeper than this in a
/// wall is a user error).
pub const MAX_START_SNAP_M: f64 = 1.0;

/// Configuration space, coverable floor and start of one planning problem, in
/// grid cells of the input map.
#[derive(Debug, Clone)]
pub struct Space {
    pub width: usize,
    pub height: usize,
    pub resolution_m: f64,
    /// Free cells of the input map.
    pub free: Mask,
    /// The start's configuration space (one 4-connected component), on the
    /// map as given: every path must stay in it (or cross a portal).
    pub cspace: Mask,
    /// Every reachable collision-free centre: `cspace` and the components
    /// behind portals.
    pub reachable: Mask,
    /// The diagonal steps that join the components of `reachable`, in the
    /// order a breadth-first search from `cspace` finds them: each portal's
    /// `from` lies in `cspace` or behind an earlier portal.
    pub portals: Vec<Portal>,
    /// The part of `cspace` that stays collision-free after the obstacles'
    /// morphological closing ([`CoverConfig::closing_kernel_cells`]): what the
    /// decomposition sweeps. Equal to `cspace` without closing.
    pub smoothed: Mask,
    /// Free cells within the tool radius of `reachable`.
    pub coverable: Mask,
    /// Start cell (col, row) inside `cspace`.
    pub start: (usize, usize),
    /// Robot and tool radius in cells.
    pub robot_radius_cells: f64,
    pub tool_radius_cells: f64,
}

/// A diagonal step between collision-free centres of two 4-connected
/// regions that touch only corner to corner (their shared 4-neighbours are
/// not collision-free), whose straight segment keeps farther than the robot
/// radius from every obstacle centre: the robot can drive through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Portal {
    pub from: (usize, usize),
    pub to: (usize, usize),
}

/// Checks radii (and overlap) of a configuration.
pub fn check_config(cfg: &CoverConfig) -> Result<(), CoverError> {
    if !(cfg.robot_radius_m.is_finite() && cfg.robot_radius_m >= 0.0) {
        return Err(CoverError::BadRobotRadius(cfg.robot_radius_m));
    }
    if !(cfg.tool_radius_m.is_finite() && cfg.tool_radius_m > 0.0) {
        return Err(CoverError::BadToolRadius(cfg.tool_radius_m));
    }
    if !(cfg.overlap_m.is_finite()
        && cfg.overlap_m >= 0.0
        && cfg.overlap_m < 2.0 * cfg.tool_radius_m)
    {
        return Err(CoverError::BadOverlap(cfg.overlap_m));
    }
    Ok(())
}

/// Free-cell mask of a grid (unknown counts as obstacle).
pub fn free_mask(grid: &OccupancyGrid) -> Mask {
    Mask {
        width: grid.width(),
        height: grid.height(),
        data: grid.cells().iter().map(|&s| s == CellState::Free).collect(),
    }
}

/// Builds the space. `start` is in continuous cell coordinates ((0.5, 0.5) =
/// centre of cell (0, 0)); `None` picks the largest component.
pub fn build_space(
    grid: &OccupancyGrid,
    cfg: &CoverConfig,
    start: Option<(f64, f64)>,
) -> Result<Space, CoverError> {
    check_config(cfg)?;
    let (w, h) = (grid.width(), grid.height());
    let res = grid.resolution_m();
    let t0 = std::time::Instant::now();
    let lap = |what: &str| {
        tracing::debug!(target: "sweeper_cover::profile", "    {what}: {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
    };
    let free = free_mask(grid);
    let obstacles = Mask {
        width: w,
        height: h,
        data: free.data.iter().map(|&f| !f).collect(),
    };
    let rc = cfg.robot_radius_m / res;
    let all = collision_free(&obstacles, rc);
    lap("edt");
    let (labels, sizes) = components(&all);
    lap("components");
    if sizes.len() <= 1 {
        return Err(CoverError::NoFreeSpace(cfg.robot_radius_m));
    }
    let start_cell = match start {
        Some((gx, gy)) => {
            if !(gx.is_finite() && gy.is_finite())
                || gx < 0.0
                || gy < 0.0
                || gx >= w as f64
                || gy >= h as f64
            {
                let (x, y) = grid.grid_f_to_world(gx, gy);
                return Err(CoverError::StartOutsideMap { x, y });
            }
            let (c, r) = (gx.floor() as usize, gy.floor() as usize);
            if all.data[r * w + c] {
                (c, r)
            } else {
                let reach = (MAX_START_SNAP_M / res).ceil() as i64;
                nearest_in(&all, c, r, reach).ok_or_else(|| {
                    let (x, y) = grid.grid_f_to_world(gx, gy);
                    CoverError::StartUnreachable { x, y }
                })?
            }
        }
        None => {
            let best = (1..sizes.len()).max_by_key(|&i| sizes[i]).unwrap_or(1) as u32;
            let i = labels.iter().position(|&l| l == best).unwrap_or(0);
            (i % w, i / w)
        }
    };
    let keep = labels[start_cell.1 * w + start_cell.0];
    let cspace = Mask {
        width: w,
        height: h,
        data: labels.iter().map(|&l| l == keep).collect(),
    };
    let (reached, portals) = portals_from(&obstacles, &all, &labels, sizes.len(), keep, rc);
    let reachable = Mask {
        width: w,
        height: h,
        data: labels.iter().map(|&l| reached[l as usize]).collect(),
    };
    lap("portals");
    let tc = cfg.tool_radius_m / res;
    let coverable = dilate_disc(&reachable, tc, Some(&free));
    lap("coverable");
    let smoothed = if cfg.closing_kernel_cells > 1 {
        let closed = collision_free(&close(&obstacles, cfg.closing_kernel_cells), rc);
        Mask {
            width: w,
            height: h,
            data: closed
                .data
                .iter()
                .zip(&cspace.data)
                .map(|(&a, &b)| a && b)
                .collect(),
        }
    } else {
        cspace.clone()
    };
    lap("smoothed");
    Ok(Space {
        width: w,
        height: h,
        resolution_m: res,
        free,
        cspace,
        reachable,
        portals,
        smoothed,
        coverable,
        start: start_cell,
        robot_radius_cells: rc,
        tool_radius_cells: tc,
    })
}

/// The components (labels of `all`) reachable from `start_label` through
/// portals, and the portals of a breadth-first search over them.
fn portals_from(
    obstacles: &Mask,
    all: &Mask,
    labels: &[u32],
    n_labels: usize,
    start_label: u32,
    radius_cells: f64,
) -> (Vec<bool>, Vec<Portal>) {
    let (w, h) = (all.width, all.height);
    let mut links: Vec<Vec<Portal>> = vec![Vec::new(); n_labels];
    for r in 0..h.saturating_sub(1) {
        for c in 0..w {
            let a = r * w + c;
            if !all.data[a] {
                continue;
            }
            for dc in [-1i64, 1] {
                let c2 = c as i64 + dc;
                if c2 < 0 || c2 >= w as i64 {
                    continue;
                }
                let c2 = c2 as usize;
                let b = (r + 1) * w + c2;
                if !all.data[b] || labels[a] == labels[b] {
                    continue;
                }
                let (pa, pb) = (
                    (c as f64 + 0.5, r as f64 + 0.5),
                    (c2 as f64 + 0.5, r as f64 + 1.5),
                );
                if segment_is_clear(obstacles, pa, pb, radius_cells) {
                    let (la, lb) = (labels[a] as usize, labels[b] as usize);
                    links[la].push(Portal {
                        from: (c, r),
                        to: (c2, r + 1),
                    });
                    links[lb].push(Portal {
                        from: (c2, r + 1),
                        to: (c, r),
                    });
                }
            }
        }
    }
    let mut reached = vec![false; n_labels];
    reached[start_label as usize] = true;
    let mut portals = Vec::new();
    let mut queue = std::collections::VecDeque::from([start_label as usize]);
    while let Some(l) = queue.pop_front() {
        for p in &links[l] {
            let t = labels[p.to.1 * w + p.to.0] as usize;
            if !reached[t] {
                reached[t] = true;
                portals.push(*p);
                queue.push_back(t);
            }
        }
    }
    (reached, portals)
}

/// True when every point of the segment `a`–`b` (continuous cell
/// coordinates) is farther than `radius_cells` from the centre of every set
/// cell of `obstacles` (exact point-to-segment distance).
pub fn segment_is_clear(obstacles: &Mask, a: (f64, f64), b: (f64, f64), radius_cells: f64) -> bool {
    let limit = (radius_cells + EPS_CELLS) * (radius_cells + EPS_CELLS);
    let m = radius_cells.ceil() + 1.0;
    let c0 = (a.0.min(b.0) - m).floor().max(0.0) as usize;
    let r0 = (a.1.min(b.1) - m).floor().max(0.0) as usize;
    let c1 = ((a.0.max(b.0) + m).ceil().max(0.0) as usize).min(obstacles.width);
    let r1 = ((a.1.max(b.1) + m).ceil().max(0.0) as usize).min(obstacles.height);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    for r in r0..r1 {
        for c in c0..c1 {
            if !obstacles.data[r * obstacles.width + c] {
                continue;
            }
            let (px, py) = (c as f64 + 0.5, r as f64 + 0.5);
            let t = if l2 > 0.0 {
                (((px - a.0) * dx + (py - a.1) * dy) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (ex, ey) = (a.0 + t * dx - px, a.1 + t * dy - py);
            if ex * ex + ey * ey <= limit {
                return false;
            }
        }
    }
    true
}

/// Cells whose centre is farther than `radius_cells` from the centre of
/// every set cell of `obstacles` (and not an obstacle themselves).
pub fn collision_free(obstacles: &Mask, radius_cells: f64) -> Mask {
    let (w, h) = (obstacles.width, obstacles.height);
    // Only "farther than the radius" matters: the transform bounded just
    // beyond it is exact where the answer is decided.
    let bound = (radius_cells + EPS_CELLS)
        .ceil()
        .clamp(0.0, u32::MAX as f64 - 1.0) as u32
        + 1;
    let d2 = squared_distance_transform_within(w, h, &obstacles.data, bound);
    let limit = (radius_cells + EPS_CELLS) * (radius_cells + EPS_CELLS);
    Mask {
        width: w,
        height: h,
        data: d2
            .iter()
            .zip(&obstacles.data)
            .map(|(&d, &o)| !o && d as f64 > limit)
            .collect(),
    }
}

/// Cells whose centre lies within `radius` cells of a cell of `m`, optionally
/// restricted to `within` (`sweeper_map::grid_algo::dilate`).
pub fn dilate_disc(m: &Mask, radius: f64, within: Option<&Mask>) -> Mask {
    let disc = DiscStencil::centres(radius);
    let mut out = Mask {
        width: m.width,
        height: m.height,
        data: dilate(m.width, m.height, &m.data, &disc),
    };
    if let Some(f) = within {
        for (o, &k) in out.data.iter_mut().zip(&f.data) {
            *o &= k;
        }
    }
    out
}

/// Nearest set cell of `m` to (c, r) within `reach` cells (Euclidean).
pub fn nearest_in(m: &Mask, c: usize, r: usize, reach: i64) -> Option<(usize, usize)> {
    let mut best: Option<((usize, usize), i64)> = None;
    for dy in -reach..=reach {
        for dx in -reach..=reach {
            let d = dx * dx + dy * dy;
            if d > reach * reach || best.is_some_and(|(_, b)| b <= d) {
                continue;
            }
            let (x, y) = (c as i64 + dx, r as i64 + dy);
            if m.get(x, y) {
                best = Some(((x as usize, y as usize), d));
            }
        }
    }
    best.map(|(p, _)| p)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use sweeper_map::Pose2;

    pub(crate) fn room(w: usize, h: usize) -> OccupancyGrid {
        let mut g = OccupancyGrid::new(w, h, 0.05, Pose2::IDENTITY, CellState::Free).unwrap();
        for c in 0..w {
            g.cells_mut()[c] = CellState::Occupied;
            g.cells_mut()[(h - 1) * w + c] = CellState::Occupied;
        }
        for r in 0..h {
            g.cells_mut()[r * w] = CellState::Occupied;
            g.cells_mut()[r * w + w - 1] = CellState::Occupied;
        }
        g
    }

    #[test]
    fn cspace_keeps_cells_beyond_the_radius() {
        let g = room(40, 30);
        let cfg = CoverConfig {
            robot_radius_m: 0.2, // 4 cells
            tool_radius_m: 0.2,
            closing_kernel_cells: 0,
            ..Default::default()
        };
        let s = build_space(&g, &cfg, None).unwrap();
        // Wall at col 0: col 4 is at distance 4 (not > 4), col 5 is in.
        assert!(!s.cspace.get(4, 15) && s.cspace.get(5, 15));
        assert!(s.cspace.get(34, 15) && !s.cspace.get(35, 15));
        // Coverable reaches the free cells next to the walls, not the walls.
        assert!(s.coverable.get(1, 15) && !s.coverable.get(0, 15));
        // Corners are not coverable: (1,1) is √(4²+4²)... beyond 4 of (5,5).
        assert!(!s.coverable.get(1, 1));
    }

    #[test]
    fn too_wide_robot_and_bad_start_are_errors() {
        let g = room(20, 20);
        let cfg = CoverConfig {
            robot_radius_m: 1.0,
            ..Default::default()
        };
        assert!(matches!(
            build_space(&g, &cfg, None),
            Err(CoverError::NoFreeSpace(_))
        ));
        let cfg = CoverConfig {
            robot_radius_m: 0.1,
            tool_radius_m: 0.1,
            ..Default::default()
        };
        assert!(matches!(
            build_space(&g, &cfg, Some((-1.0, 3.0))),
            Err(CoverError::StartOutsideMap { .. })
        ));
        // A start on the wall snaps to the nearest configuration-space cell.
        let s = build_space(&g, &cfg, Some((0.5, 10.5))).unwrap();
        assert_eq!(s.start, (3, 10));
        let bad = CoverConfig {
            tool_radius_m: 0.0,
            ..Default::default()
        };
        assert!(matches!(
            build_space(&g, &bad, None),
            Err(CoverError::BadToolRadius(_))
        ));
    }
}
